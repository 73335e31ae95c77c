//! The `simd` strategy: every pixel evaluated in `f32` (S0–S22) with the
//! approximations of [`super::approx`], vectorised by blocks and dispatched at
//! run time ([`super::fast::dispatch_map`]).
//!
//! Error (measured in `tests/kernels.rs` against the `f64` reference on the
//! hard cases): display luminance within 2·10⁻⁴ relative (the κ and v
//! exponentials and the quadratic in `f32`), ΔE₀₀ of display-linear output
//! below 0.02; encoded 8-bit output differs by at most one code.

use super::fast::{Consts, Direct, base_decisions, dispatch_map};
use super::{Kernel, KernelDecisions, OutputBuffer, PreparedKernel};
use crate::io::PixelSpace;
use crate::model::FrameParams;

/// The `f32` SIMD per-pixel strategy.
#[derive(Clone, Copy, Debug, Default)]
pub struct Simd;

/// [`Simd`] prepared for one frame.
pub struct PreparedSimd {
    pub consts: Consts,
    pub decisions: KernelDecisions,
}

impl PreparedSimd {
    /// Maps with a chosen instruction set (tests: every set gives the same bits).
    pub fn map_isa(&self, isa: super::fast::Isa, input: &[[f32; 3]], out: OutputBuffer<'_>) {
        super::fast::dispatch_map_isa(isa, &self.consts, &Direct, input, out)
    }

    pub fn new(fp: &FrameParams, space: &PixelSpace) -> Self {
        let consts = Consts::new(fp, space);
        let decisions = base_decisions(&consts, fp, "simd");
        PreparedSimd { consts, decisions }
    }
}

impl Kernel for Simd {
    fn name(&self) -> &'static str {
        "simd"
    }

    fn prepare(&self, fp: &FrameParams, space: &PixelSpace) -> Box<dyn PreparedKernel> {
        Box::new(PreparedSimd::new(fp, space))
    }
}

impl PreparedKernel for PreparedSimd {
    fn map(&self, input: &[[f32; 3]], out: OutputBuffer<'_>) {
        dispatch_map(&self.consts, &Direct, input, out)
    }

    fn map_yuv420_8(
        &self,
        input: &[[f32; 3]],
        width: usize,
        height: usize,
        out: &mut crate::io::YuvPlanes8,
    ) -> bool {
        super::yuv420::map_linear_420(&self.consts, &Direct, input, width, height, out);
        true
    }

    fn decisions(&self) -> KernelDecisions {
        self.decisions
    }
}

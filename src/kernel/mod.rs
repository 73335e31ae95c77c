//! Tone-mapping kernels: the per-pixel part of the model applied to a whole
//! frame. A kernel is *prepared* once per frame from the frame's parameters
//! (tables, constants folded for the input's colour space) and then
//! evaluated on any slice of pixels, from any thread.
//!
//! [`reference::Reference`] is the `f64` model itself, the oracle every fast
//! strategy is measured against.

pub mod approx;
pub mod auto;
pub mod decode;
pub mod fast;
pub mod interp420;
pub mod lut;
pub mod oetf;
pub mod pairs;
pub mod reference;
pub mod simd;
pub mod statistic;
pub mod yuv;
pub mod yuv420;

pub use auto::{Auto, KernelConfig, KernelMode, kernel_for};

use crate::io::PixelSpace;
use crate::model::{Encoding, FrameParams, OutputEncoding};

/// Where a kernel writes, and in which form.
pub enum OutputBuffer<'a> {
    /// Encoded 8-bit RGB (full range).
    Encoded8(&'a mut [[u8; 3]], Encoding),
    /// Encoded 16-bit RGB (full range), SDR or HDR (PQ, HLG: the fast
    /// strategies hand these to the reference, see `docs/PERFORMANCE.md`).
    Encoded16(&'a mut [[u16; 3]], OutputEncoding),
    /// Linear BT.709 RGB relative to the display (1 = peak), after gamut
    /// mapping, before encoding.
    DisplayLinear(&'a mut [[f32; 3]]),
}

impl OutputBuffer<'_> {
    pub fn len(&self) -> usize {
        match self {
            OutputBuffer::Encoded8(b, _) => b.len(),
            OutputBuffer::Encoded16(b, _) => b.len(),
            OutputBuffer::DisplayLinear(b) => b.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A tone-mapping strategy.
pub trait Kernel: Send + Sync {
    /// Short name used in configuration, traces and reports.
    fn name(&self) -> &'static str;
    /// Prepares the kernel for one frame whose pixels are in `space`.
    fn prepare(&self, fp: &FrameParams, space: &PixelSpace) -> Box<dyn PreparedKernel>;
}

/// A kernel ready for one frame. `map` may be called on disjoint slices of
/// the frame from several threads; results never depend on the split.
pub trait PreparedKernel: Send + Sync {
    /// Maps `input` (linear pixels in the prepared space, cd/m²) into `out`
    /// (same length).
    fn map(&self, input: &[[f32; 3]], out: OutputBuffer<'_>);

    /// Maps a whole linear frame (`width × height`) straight into 8-bit
    /// BT.709 limited-range 4:2:0 planes with BT.1886
    /// ([`yuv420::map_linear_420`]), if this kernel has that pass (the fast
    /// strategies do); `false`: it has not, and `out` is untouched. Only for
    /// an SDR BT.709 display (the caller checks).
    fn map_yuv420_8(
        &self,
        _input: &[[f32; 3]],
        _width: usize,
        _height: usize,
        _out: &mut crate::io::YuvPlanes8,
    ) -> bool {
        false
    }

    /// What was decided for this frame (for the pipeline's trace).
    fn decisions(&self) -> KernelDecisions {
        KernelDecisions::reference()
    }
}

/// What a prepared kernel decided for one frame (issue 5, item 3), small and
/// `Copy` so that a pipeline can write it to its trace.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct KernelDecisions {
    /// The strategy that maps the frame: `reference`, `simd` or `lut`.
    pub strategy: &'static str,
    /// Scene rods modelled; false when `|slope|·B_rod < fast::ROD_EPS`
    /// (daylight: B_rod ≈ 4·10⁻⁵), a shortcut of the fast strategies.
    pub rods: bool,
    /// Cones-only colour path: the achromatic rod share f is 0 (no blend, S18).
    pub cones_only_colour: bool,
    /// von Kries applied (false: scene white = display white, exact identity; S19).
    pub von_kries: bool,
    /// 0: no table; 1: table over Y; 2: table over (Y, Y′/(Y + Y′)).
    pub lut_dims: u8,
    /// Table nodes per octave of Y (0 without a table).
    pub lut_per_octave: u16,
    /// Table nodes along Y′/(Y + Y′) (0 without a table).
    pub lut_t_nodes: u16,
    /// Instruction set of the fast paths (`f64` scalar for the reference).
    pub isa: &'static str,
    /// Auto mode: the largest ΔE₀₀ measured on the probe colours for the
    /// chosen strategy (`None` when the strategy was forced).
    pub probe_max_delta_e: Option<f32>,
}

impl KernelDecisions {
    /// The decisions of the reference kernel: everything modelled.
    pub fn reference() -> Self {
        KernelDecisions {
            strategy: "reference",
            rods: true,
            cones_only_colour: false,
            von_kries: true,
            lut_dims: 0,
            lut_per_octave: 0,
            lut_t_nodes: 0,
            isa: "f64 scalar",
            probe_max_delta_e: None,
        }
    }
}

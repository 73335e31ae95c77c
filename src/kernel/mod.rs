//! Tone-mapping kernels: the per-pixel part of the model applied to a whole
//! frame. A kernel is *prepared* once per frame from the frame's parameters
//! (tables, constants folded for the input's colour space) and then
//! evaluated on any slice of pixels, from any thread.
//!
//! [`reference::Reference`] is the `f64` model itself, the oracle every fast
//! strategy is measured against.

pub mod reference;

use crate::io::PixelSpace;
use crate::model::{Encoding, FrameParams};

/// Where a kernel writes, and in which form.
pub enum OutputBuffer<'a> {
    /// Encoded 8-bit RGB (full range).
    Encoded8(&'a mut [[u8; 3]], Encoding),
    /// Encoded 16-bit RGB (full range).
    Encoded16(&'a mut [[u16; 3]], Encoding),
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
}

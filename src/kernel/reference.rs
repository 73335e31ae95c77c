//! The reference kernel: the `f64` model, pixel by pixel, exactly as in
//! [`crate::model`]. Slow and simple on purpose.

use super::{Kernel, KernelDecisions, OutputBuffer, PreparedKernel};
use crate::colour::{Mat3, mat3_vec, matrix::IDENTITY};
use crate::io::PixelSpace;
use crate::model::{FrameParams, output, pixel};

/// The `f64` reference strategy.
#[derive(Clone, Copy, Debug, Default)]
pub struct Reference;

struct Prepared {
    fp: FrameParams,
    to_xyz: Option<Mat3>,
}

impl Kernel for Reference {
    fn name(&self) -> &'static str {
        "reference"
    }

    fn prepare(&self, fp: &FrameParams, space: &PixelSpace) -> Box<dyn PreparedKernel> {
        let m = space.to_xyz();
        Box::new(Prepared {
            fp: *fp,
            to_xyz: (m != IDENTITY).then_some(m),
        })
    }
}

impl Prepared {
    #[inline]
    fn linear(&self, px: &[f32; 3]) -> [f64; 3] {
        let v = px.map(f64::from);
        let xyz = match &self.to_xyz {
            Some(m) => mat3_vec(m, v),
            None => v,
        };
        output::display_linear(&self.fp, pixel::evaluate(&self.fp, xyz))
    }
}

impl PreparedKernel for Prepared {
    fn decisions(&self) -> KernelDecisions {
        KernelDecisions {
            von_kries: self.fp.von_kries.is_some(),
            ..KernelDecisions::reference()
        }
    }

    fn map(&self, input: &[[f32; 3]], out: OutputBuffer<'_>) {
        match out {
            OutputBuffer::Encoded8(dst, enc) => {
                for (o, px) in dst.iter_mut().zip(input) {
                    let e = output::encode_rgb(self.linear(px), enc);
                    *o = e.map(|v| output::quantize(v, 8) as u8);
                }
            }
            OutputBuffer::Encoded16(dst, enc) => {
                for (o, px) in dst.iter_mut().zip(input) {
                    let e = output::encode_output(self.linear(px), enc, &self.fp.display);
                    *o = e.map(|v| output::quantize(v, 16));
                }
            }
            OutputBuffer::DisplayLinear(dst) => {
                for (o, px) in dst.iter_mut().zip(input) {
                    *o = self.linear(px).map(|v| v as f32);
                }
            }
        }
    }
}

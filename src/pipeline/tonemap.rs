//! The tone-mapping stage's per-frame work ([`ToneMap`]): which kernel or
//! fused pass maps a frame into the sink's format, and what it decided (the
//! trace's kernel columns). The stage's thread loop is
//! `pipeline::run::tonemap_stage`.

use crate::colour::Primaries;
use crate::colour::ycbcr::{Signal, Transfer, YuvRange, rgb16_to_planes};
use crate::io::{Chroma, Frame, FramePixels, OutputFormat, OutputPixels, YuvPlanes, YuvPlanes8};
use crate::kernel::auto::{KernelConfig, KernelMode};
use crate::kernel::{Kernel, KernelDecisions, OutputBuffer};
use crate::model::FrameParams;
use crate::model::{Encoding, OutputEncoding};
use anyhow::anyhow;

/// How the tone-mapping stage maps frames.
#[derive(Clone, Copy)]
pub struct ToneMap<'a> {
    pub kernel: &'a dyn Kernel,
    /// What the sink takes.
    pub format: OutputFormat,
    /// Display peak, cd/m² (the output signal's white).
    pub peak: f64,
    pub config: KernelConfig,
}

impl ToneMap<'_> {
    /// What SDR video sinks take: 8-bit BT.1886 4:2:0 Y'CbCr.
    const SDR_420: OutputFormat = OutputFormat::Yuv {
        bits: 8,
        chroma: Chroma::Cs420,
        encoding: OutputEncoding::Sdr(Encoding::Bt1886),
    };

    /// Whether frames going to a sink of `format` can be mapped into
    /// recycled planes (the 8-bit 4:2:0 passes; [`Self::frame`]'s `reuse`).
    pub fn maps_into_recycled(format: OutputFormat) -> bool {
        format == Self::SDR_420
    }

    /// The planes of a frame the fused Y'CbCr pass maps, if it does.
    fn fused<'f>(&self, params: &FrameParams, frame: &'f Frame) -> Option<&'f YuvPlanes> {
        match &frame.pixels {
            FramePixels::Yuv(planes)
                if self.config.mode != KernelMode::Reference
                    && params.display.is_sdr_bt709()
                    && self.format == Self::SDR_420 =>
            {
                Some(planes)
            }
            _ => None,
        }
    }

    /// Whether the fused pass interpolates within smooth blocks: for 4:2:0
    /// input from [`crate::kernel::yuv::INTERP_MIN_BUDGET`] up (other
    /// input, and smaller budgets, evaluate every pixel).
    fn interpolates(&self, planes: &YuvPlanes) -> bool {
        planes.chroma == Chroma::Cs420
            && self.config.max_delta_e >= crate::kernel::yuv::INTERP_MIN_BUDGET
    }

    /// The fused pass of this budget and input ([`Self::interpolates`]).
    fn fused_pass(&self, params: &FrameParams, planes: &YuvPlanes) -> crate::kernel::yuv::FusedYuv {
        use crate::kernel::yuv::FusedYuv;
        if self.interpolates(planes) {
            FusedYuv::interpolating(params, planes.signal)
        } else {
            FusedYuv::new(params, planes.signal)
        }
    }

    /// What [`ToneMap::frame`] decides for this frame, without mapping a
    /// pixel (the kernel is prepared, its decisions read): a split run's
    /// plan pass writes the same trace as a full run.
    pub fn decisions(&self, params: &FrameParams, frame: &Frame) -> KernelDecisions {
        if let Some(planes) = self.fused(params, frame) {
            use crate::kernel::yuv::FusedYuv;
            return KernelDecisions {
                strategy: if self.interpolates(planes) {
                    FusedYuv::NAME_INTERP
                } else {
                    FusedYuv::NAME
                },
                ..fused_decisions(params)
            };
        }
        let space = match &frame.pixels {
            FramePixels::Linear { space, .. } => *space,
            FramePixels::Yuv(p) => crate::io::PixelSpace::LinearRgb(p.signal.primaries),
        };
        self.kernel.prepare(params, &space).decisions()
    }

    /// Tone-maps one frame into the sink's format; also returns what the kernel
    /// decided. Unless the mode is `reference`, Y'CbCr input going to 8-bit
    /// 4:2:0 BT.1886 video takes the fused pass (`kernel::yuv::FusedYuv`: one
    /// pass, no linear frame). The 8-bit 4:2:0 passes write into `reuse`'s
    /// planes if given (a buffer the sink handed back,
    /// [`super::recycle::PlanePool`]: resized, every sample overwritten, so
    /// the result does not depend on it).
    pub fn frame(
        &self,
        params: &FrameParams,
        frame: &Frame,
        reuse: Option<YuvPlanes8>,
    ) -> anyhow::Result<(OutputPixels, KernelDecisions)> {
        let ToneMap {
            kernel,
            format,
            peak,
            config: _,
        } = *self;
        if let Some(planes) = self.fused(params, frame) {
            let fused = self.fused_pass(params, planes);
            let mut out = reuse.unwrap_or_else(|| fused.output_for(planes));
            fused.map_into(planes, &mut out, 1);
            // The sink tags BT.1886 with the display's white.
            out.signal.transfer = Transfer::Bt1886 { white: peak };
            let decisions = KernelDecisions {
                strategy: fused.name(),
                ..fused_decisions(params)
            };
            return Ok((OutputPixels::Yuv8(out), decisions));
        }
        let (space, input) = frame.linear();
        let n = frame.width * frame.height;
        if input.len() != n {
            return Err(anyhow!(
                "frame has {} pixels, expected {}×{}",
                input.len(),
                frame.width,
                frame.height
            ));
        }
        let prepared = kernel.prepare(params, &space);
        let decisions = prepared.decisions();
        // The fast strategies map a linear frame straight into the 8-bit
        // 4:2:0 planes of an SDR BT.709 video (`kernel::yuv420`); the
        // reference kernel has no such pass and takes the general arm below.
        if format == Self::SDR_420 && params.display.is_sdr_bt709() {
            // Empty planes unless recycled: the pass sizes them, the
            // reference allocates nothing.
            let mut out =
                reuse.unwrap_or_else(|| crate::kernel::yuv::FusedYuv::empty_output(0, 0, peak));
            out.signal = crate::kernel::yuv::bt709_out_signal(peak);
            if prepared.map_yuv420_8(&input, frame.width, frame.height, &mut out) {
                return Ok((OutputPixels::Yuv8(out), decisions));
            }
        }
        let pixels = match format {
            OutputFormat::Rgb8(enc) => {
                let mut out = vec![[0u8; 3]; n];
                prepared.map(&input, OutputBuffer::Encoded8(&mut out, enc));
                OutputPixels::Rgb8(out)
            }
            OutputFormat::Rgb16(enc) => {
                let mut out = vec![[0u16; 3]; n];
                prepared.map(&input, OutputBuffer::Encoded16(&mut out, enc));
                OutputPixels::Rgb16(out)
            }
            OutputFormat::DisplayLinear => {
                let mut out = vec![[0f32; 3]; n];
                prepared.map(&input, OutputBuffer::DisplayLinear(&mut out));
                OutputPixels::Linear(out)
            }
            OutputFormat::Yuv {
                bits,
                chroma,
                encoding,
            } => {
                let mut rgb = vec![[0u16; 3]; n];
                prepared.map(&input, OutputBuffer::Encoded16(&mut rgb, encoding));
                // The display's signal primaries (BT.709 for SDR by default,
                // BT.2020 for PQ/HLG) and their matrix, as the sink tags them.
                let container = params.display.container;
                let (matrix, range) = (container.yuv_matrix(), YuvRange::Limited);
                let (mut y, u, v) = rgb16_to_planes(
                    &rgb,
                    frame.width,
                    frame.height,
                    matrix,
                    range,
                    bits,
                    chroma.shifts(),
                );
                if encoding == OutputEncoding::Pq {
                    // Shared chroma must not decode above the display's peak.
                    let e_peak = crate::colour::transfer::pq_encode(params.display.peak);
                    crate::colour::ycbcr::limit_luma(
                        &mut y,
                        &u,
                        &v,
                        frame.width,
                        frame.height,
                        matrix,
                        range,
                        bits,
                        chroma.shifts(),
                        e_peak,
                    );
                }
                let transfer = encoding.transfer(peak);
                OutputPixels::Yuv(YuvPlanes {
                    signal: Signal {
                        matrix,
                        range,
                        transfer,
                        primaries: container.primaries(),
                        bits,
                    },
                    chroma,
                    width: frame.width,
                    height: frame.height,
                    y: y.into(),
                    u: u.into(),
                    v: v.into(),
                })
            }
        };
        Ok((pixels, decisions))
    }
}

/// The decisions of the fused pass: the simd strategy's shortcuts.
fn fused_decisions(params: &FrameParams) -> KernelDecisions {
    let space = crate::io::PixelSpace::LinearRgb(Primaries::BT2020);
    crate::kernel::simd::Simd
        .prepare(params, &space)
        .decisions()
}

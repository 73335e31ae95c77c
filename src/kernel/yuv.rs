//! Fused passes over decoded video (issue 5, item 2):
//!
//! - [`fast_statistic_yuv`]: the frame statistic (MODEL_NOTES S3) straight
//!   from decoded Y'CbCr planes, with the same fixed reduction order as
//!   [`crate::model::statistic::frame_statistic`] (per-row `f64` sums added
//!   in row order, so any split by rows gives the same bits), but with the
//!   `f32` decode of [`super::decode::DecodeTable`] and the `f32` log2 of
//!   [`super::approx`] instead of the `f64` reference decode, each row
//!   summed in `LANES` (32) `f32` lane sums added in `f64` at the row's end. **Difference**:
//!   not bit-identical. Each channel decodes within 5·10⁻⁵ relative, so a
//!   sample's luminance Σ w_c·C_c moves by at most about 10⁻⁴·Σ|w_c|·C_c:
//!   10⁻⁴ of itself for the cone luminance (positive weights), but more
//!   for the rod luminance of saturated colours, whose weights (−0.702·X +
//!   1.039·Y + 0.433·Z) cancel; and a sample that close to the 10⁻⁶ cd/m²
//!   validity floor can fall on its other side. |G_fast/G_ref − 1| ≤
//!   5·10⁻⁴ on the real crops (PQ 10-bit); on random codes the bound that
//!   follows from the per-sample one is tested (`tests/kernels.rs`,
//!   `fast_statistic_any_stride_and_size`).
//! - [`FusedYuv`]: **one pass** from decoded planes (e.g. 10-bit PQ BT.2020
//!   4:2:0) to encoded BT.709 Y'CbCr 4:2:0 (8-bit, limited range, BT.1886):
//!   per 2×2 block, 4 lumas + 1 chroma pair in, 4 lumas + 1 chroma pair out,
//!   in strips of 8 blocks (`LANES` = 32 pixels), with no intermediate full-frame buffer.
//!
//! **The reference of the fused path** ([`reference_yuv420`]): every pixel
//! decoded by [`YuvPlanes::to_linear`] (nearest chroma, rounded to `f32`), the
//! `f64` model ([`crate::model::reference_display_linear`]), encoded with
//! [`crate::model::output::encode_rgb`] (BT.1886, clamped to [0, 1]), then
//! `YuvMatrix::Bt709.from_rgb`; Y' quantised per pixel with
//! `YuvRange::Limited.quantise(·, 8)`; Cb and Cr are the **mean of the
//! (unquantised) Cb, Cr of the block's pixels inside the picture**, then
//! quantised the same way. The fused kernel computes the same in `f32` with
//! the fast strategy's error plus the decode and encode tables': codes
//! differ from the reference by at most ±1 (tested in `tests/kernels.rs`
//! on real images as HDR10).

// Lane loops index several arrays in lock step on purpose (they vectorise).
#![allow(clippy::needless_range_loop)]

use super::decode::Decoder;
use super::fast::{Consts, Direct, LANES, Tone};
use crate::colour::ycbcr::{Signal, Transfer, YuvMatrix, YuvRange};
use crate::colour::{Primaries, mat3_vec};
use crate::io::{Chroma, PixelSpace, YuvPlanes, YuvPlanes8};
use crate::model::statistic::{FrameStatistic, cell_pixel, next_cell_pixel};
use crate::model::{Encoding, FrameParams, ModelParams, output, reference_display_linear};

/// The frame statistic (S3) of decoded planes, fast (see the module docs for
/// how it differs from the reference). Each row is summed in blocks of
/// [`LANES`] pixels (lanes added left to right, then the block in `f64`);
/// rows are added in row order, so the result never depends on threads.
/// `stride` N > 1 samples one pixel per N × N cell, the pixels
/// [`crate::model::statistic::frame_statistic`] samples
/// ([`crate::model::statistic::cell_pixel`]; a row of cells is a row).
pub fn fast_statistic_yuv(planes: &YuvPlanes, stride: usize, p: &ModelParams) -> FrameStatistic {
    let stride = stride.max(1);
    match super::fast::isa() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `isa()` reported AVX2 and FMA (or more) on this CPU.
        super::fast::Isa::Avx2 => unsafe { statistic_avx2(planes, stride, p) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `isa()` reported every feature `statistic_avx512` is compiled for.
        super::fast::Isa::Avx512 => unsafe { statistic_avx512(planes, stride, p) },
        _ => statistic_generic(planes, stride, p),
    }
}

/// Lane masks of [`cells_2x2`]: all ones where cell i takes the bottom row,
/// bit 1 of i, flipped on odd rows of cells (`[flip]`).
static DOWN_2X2: [[u16; LANES]; 2] = {
    let mut m = [[0u16; LANES]; 2];
    let mut i = 0;
    while i < LANES {
        let down = (i >> 1) & 1 == 1;
        m[0][i] = if down { u16::MAX } else { 0 };
        m[1][i] = if down { 0 } else { u16::MAX };
        i += 1;
    }
    m
};

/// The codes of one strip of [`LANES`] 2 × 2 cells of a horizontally
/// subsampled frame at stride 2 (`cell_pixel`'s pattern, which repeats every
/// 4 cells): cell i takes pixel x = 2i + (i mod 2) of the top row when bit 1
/// of i, flipped on odd rows of cells, is 0, of the bottom row when it is
/// 1; and the chroma under that row (`u`, `v`: top, bottom).
///
/// Both rows are loaded whole and blended by a mask read at run time
/// ([`DOWN_2X2`]): with the choice known per lane, or made per lane, LLVM
/// loaded each lane's code on its own (a scalar load and insert per lane).
#[inline(always)]
fn cells_2x2(
    flip: bool,
    top: &[u16],
    bottom: &[u16],
    u: [&[u16]; 2],
    v: [&[u16]; 2],
) -> [[u16; LANES]; 3] {
    let (top, bottom) = (&top[..2 * LANES], &bottom[..2 * LANES]);
    let (ut, ub, vt, vb) = (
        &u[0][..LANES],
        &u[1][..LANES],
        &v[0][..LANES],
        &v[1][..LANES],
    );
    let m = &DOWN_2X2[usize::from(flip)];
    let blend = |t: u16, b: u16, m: u16| t ^ ((t ^ b) & m);
    let mut c = [[0u16; LANES]; 3];
    for i in 0..LANES {
        // The pair's even sample for even lanes, its odd one for odd lanes.
        let sh = 16 * (i as u32 & 1);
        let t = ((u32::from(top[2 * i]) | (u32::from(top[2 * i + 1]) << 16)) >> sh) as u16;
        let b = ((u32::from(bottom[2 * i]) | (u32::from(bottom[2 * i + 1]) << 16)) >> sh) as u16;
        c[0][i] = blend(t, b, m[i]);
        c[1][i] = blend(ut[i], ub[i], m[i]);
        c[2][i] = blend(vt[i], vb[i], m[i]);
    }
    c
}

#[inline(always)]
fn statistic_generic(planes: &YuvPlanes, stride: usize, p: &ModelParams) -> FrameStatistic {
    let dec = Decoder::new(planes.signal);
    let to_xyz = planes.signal.primaries.rgb_to_xyz();
    let yrow = to_xyz[1].map(|v| v as f32);
    let rod = crate::model::input::ROD_FROM_XYZ;
    let rrow: [f32; 3] =
        std::array::from_fn(|j| (0..3).map(|i| rod[i] * to_xyz[i][j]).sum::<f64>() as f32);
    let (floor, ceil) = (p.l_floor as f32, p.l_ceil as f32);
    let (w, h) = (planes.width, planes.height);
    let (sx, sy) = planes.chroma.shifts();
    let (cw, _) = planes.chroma.plane_size(w, h);
    let k = StatConsts {
        dec: &dec,
        yrow,
        rrow,
        floor,
        ceil,
    };
    if stride > 1 {
        // One pixel per cell: its codes gathered lane by lane.
        let cells = w.div_ceil(stride);
        let mut rows = Vec::with_capacity(h.div_ceil(stride));
        for cyc in 0..h.div_ceil(stride) {
            let mut sums = super::statistic::LaneSums::default();
            for j0 in (0..cells).step_by(LANES) {
                let (y0, y1) = (2 * cyc, 2 * cyc + 1);
                if stride == 2 && sx == 1 && 2 * (j0 + LANES) <= w && y1 < h {
                    // Horizontally subsampled, a whole strip inside: the
                    // pattern of `cell_pixel` with constant lanes (it
                    // repeats every 4 cells; `j0` is a multiple of 4).
                    // Cell i takes pixel dx = i mod 2 of the top row when
                    // bit 1 of i + 2·cy is 0, of the bottom row when it is 1.
                    let (top, bottom) = (
                        &planes.y[y0 * w + 2 * j0..][..2 * LANES],
                        &planes.y[y1 * w + 2 * j0..][..2 * LANES],
                    );
                    let (ct, cb) = ((y0 >> sy) * cw + j0, (y1 >> sy) * cw + j0);
                    let (ut, ub) = (&planes.u[ct..][..LANES], &planes.u[cb..][..LANES]);
                    let (vt, vb) = (&planes.v[ct..][..LANES], &planes.v[cb..][..LANES]);
                    let c = cells_2x2(cyc & 1 == 1, top, bottom, [ut, ub], [vt, vb]);
                    k.add(&mut sums, &c, &[true; LANES]);
                    continue;
                }
                let mut c = [[0u16; LANES]; 3];
                let mut live = [false; LANES];
                // `cell_pixel` of the strip's first cell, then stepped
                // cell by cell (no division per lane).
                let (mut dx, mut dy) = cell_pixel(stride, j0, cyc);
                for i in 0..LANES.min(cells - j0) {
                    let cx = j0 + i;
                    let (x, y) = (cx * stride + dx, cyc * stride + dy);
                    (dx, dy) = next_cell_pixel(stride, (dx, dy));
                    if x < w && y < h {
                        let ci = (y >> sy) * cw + (x >> sx);
                        (c[0][i], c[1][i], c[2][i]) =
                            (planes.y[y * w + x], planes.u[ci], planes.v[ci]);
                        live[i] = true;
                    }
                }
                k.add(&mut sums, &c, &live);
            }
            rows.push(sums.row(0));
        }
        return FrameStatistic::from_rows(rows, p);
    }
    // A plain loop (not an iterator consumed elsewhere), so that the body is
    // compiled with the caller's target features.
    let mut rows = Vec::with_capacity(h);
    for y in 0..h {
        let mut sums = super::statistic::LaneSums::default();
        let yrow_codes = &planes.y[y * w..(y + 1) * w];
        let crow = (y >> sy) * cw;
        for x0 in (0..w).step_by(LANES) {
            let n = LANES.min(w - x0);
            let (mut cy, mut cu, mut cv) = ([0u16; LANES], [0u16; LANES], [0u16; LANES]);
            if n == LANES && sx == 1 {
                // A whole block of a horizontally subsampled row: contiguous.
                cy.copy_from_slice(&yrow_codes[x0..x0 + LANES]);
                let (u, v) = (
                    &planes.u[crow + x0 / 2..][..LANES / 2],
                    &planes.v[crow + x0 / 2..][..LANES / 2],
                );
                for i in 0..LANES {
                    (cu[i], cv[i]) = (u[i / 2], v[i / 2]);
                }
            } else {
                for i in 0..n {
                    let x = x0 + i;
                    let ci = crow + (x >> sx);
                    (cy[i], cu[i], cv[i]) = (yrow_codes[x], planes.u[ci], planes.v[ci]);
                }
            }
            let mut live = [false; LANES];
            for i in 0..LANES {
                live[i] = i < n;
            }
            k.add(&mut sums, &[cy, cu, cv], &live);
        }
        rows.push(sums.row(0));
    }
    FrameStatistic::from_rows(rows, p)
}

/// What the fast statistic of planes needs per block of lanes.
struct StatConsts<'a> {
    dec: &'a Decoder,
    /// Rows of Y and of the rod luminance from the signal's RGB.
    yrow: [f32; 3],
    rrow: [f32; 3],
    floor: f32,
    ceil: f32,
}

impl StatConsts<'_> {
    /// Adds the logs of one block of codes (`live`: the lanes that hold a pixel).
    #[inline(always)]
    fn add(
        &self,
        sums: &mut super::statistic::LaneSums,
        c: &[[u16; LANES]; 3],
        live: &[bool; LANES],
    ) {
        let (yrow, rrow) = (self.yrow, self.rrow);
        let c = self.dec.decode_block_planar(&c[0], &c[1], &c[2]);
        // Lane loops without branches or scalar counters, so that the
        // decode, the two log2 and the sums vectorise.
        let (mut ya, mut yb) = ([0f32; LANES], [0f32; LANES]);
        for i in 0..LANES {
            ya[i] = yrow[0] * c[0][i] + yrow[1] * c[1][i] + yrow[2] * c[2][i];
            yb[i] = (rrow[0] * c[0][i] + rrow[1] * c[1][i] + rrow[2] * c[2][i]).max(0.0);
        }
        let (mut va, mut vb) = ([false; LANES], [false; LANES]);
        for i in 0..LANES {
            va[i] = live[i] & (ya[i] >= self.floor);
            vb[i] = live[i] & (yb[i] >= self.floor);
            (ya[i], yb[i]) = (ya[i].min(self.ceil), yb[i].min(self.ceil));
        }
        sums.add(&ya, &yb, &va, &vb);
    }
}

/// Output signal of the fused pass: BT.709 matrix and primaries, limited
/// range, 8 bits, BT.1886 at the display's peak.
pub fn bt709_out_signal(peak: f64) -> Signal {
    Signal {
        matrix: YuvMatrix::Bt709,
        range: YuvRange::Limited,
        transfer: Transfer::Bt1886 { white: peak },
        primaries: Primaries::BT709,
        bits: 8,
    }
}

/// The smallest `kernel.max_delta_e` for which the pipeline takes
/// [`FusedYuv::interpolating`] (the default budget, 0.5, does; smaller
/// budgets evaluate every pixel).
pub const INTERP_MIN_BUDGET: f32 = 0.5;

/// The one-pass Y'CbCr → BT.709 Y'CbCr 4:2:0 kernel, prepared for one frame:
/// every pixel in `f32` (the `simd` tone), codes within ±1 of
/// [`reference_yuv420`].
///
/// Its one variant, [`FusedYuv::interpolating`], evaluates smooth blocks at
/// their luma ends only. Per-frame 2-D tables of the tone
/// (`fused-lut2d`, for budgets ≥ 3.5) were measured slower than it end to
/// end (61 against 49 CPU-ms per 1080p frame, `scripts/bench-curve.sh`)
/// and less accurate, and were removed; so was a 3-D table of the whole
/// chain before them (docs/PERFORMANCE.md, "3-D tables on the video path").
pub struct FusedYuv {
    consts: Consts,
    decoder: Decoder,
    peak: f64,
    /// Smooth 4:2:0 blocks evaluated at their luma ends only
    /// ([`Self::interpolating`]).
    interp: bool,
}

impl FusedYuv {
    /// The name the trace's `kernel` column gives the fused pass.
    pub const NAME: &'static str = "fused-simd";
    /// The name of the interpolating pass ([`Self::interpolating`]).
    pub const NAME_INTERP: &'static str = "fused-simd-interp";

    /// The pass for one frame's parameters, decoding `signal`: every pixel
    /// evaluated.
    pub fn new(fp: &FrameParams, signal: Signal) -> Self {
        let space = PixelSpace::LinearRgb(signal.primaries);
        FusedYuv {
            consts: Consts::new(fp, &space),
            decoder: Decoder::new(signal),
            peak: fp.display.peak,
            interp: false,
        }
    }

    /// [`Self::new`], but 4:2:0 input's 2×2 blocks whose luma codes span at
    /// most [`super::interp420::INTERP_RANGE_10BIT`] 10-bit codes are evaluated
    /// at their smallest and largest luma only, block by block, and each
    /// pixel's encoded R'G'B' is interpolated linearly in Y' between them
    /// (docs/MODEL.md, "Interpolation within smooth blocks"). Other input
    /// takes [`Self::new`]'s pass.
    pub fn interpolating(fp: &FrameParams, signal: Signal) -> Self {
        FusedYuv {
            interp: true,
            ..Self::new(fp, signal)
        }
    }

    /// The trace's name of this pass (the pipeline makes the interpolating
    /// pass for 4:2:0 input only, where it interpolates).
    pub fn name(&self) -> &'static str {
        if self.interp {
            Self::NAME_INTERP
        } else {
            Self::NAME
        }
    }

    /// An empty output frame for `input`'s size.
    pub fn output_for(&self, input: &YuvPlanes) -> YuvPlanes8 {
        Self::empty_output(input.width, input.height, self.peak)
    }

    /// An empty BT.709 8-bit 4:2:0 frame of `width × height` for a display
    /// of `peak` cd/m² (what the fused passes write).
    pub fn empty_output(width: usize, height: usize, peak: f64) -> YuvPlanes8 {
        let (cw, ch) = Chroma::Cs420.plane_size(width, height);
        YuvPlanes8 {
            signal: bt709_out_signal(peak),
            chroma: Chroma::Cs420,
            width,
            height,
            y: vec![0; width * height],
            u: vec![0; cw * ch],
            v: vec![0; cw * ch],
        }
    }

    /// Maps the whole frame with `threads` workers (bands of whole 2-row
    /// block rows; the result does not depend on `threads`).
    pub fn map8(&self, input: &YuvPlanes, threads: usize) -> YuvPlanes8 {
        let mut out = self.output_for(input);
        self.map_into(input, &mut out, threads);
        out
    }

    /// [`Self::map8`] with the codes widened to `u16` samples
    /// ([`YuvPlanes8::widen`]), for comparing with the reference.
    pub fn map(&self, input: &YuvPlanes, threads: usize) -> YuvPlanes {
        self.map8(input, threads).widen()
    }

    /// [`Self::map8`] into an existing output frame (resized if its size
    /// differs), so that a pipeline can recycle output buffers instead of
    /// allocating (and page-faulting) 1.5 bytes per pixel every frame.
    pub fn map_into(&self, input: &YuvPlanes, out: &mut YuvPlanes8, threads: usize) {
        let (w, h) = (input.width, input.height);
        let (cw, ch) = Chroma::Cs420.plane_size(w, h);
        out.signal = bt709_out_signal(self.peak);
        out.chroma = Chroma::Cs420;
        out.width = w;
        out.height = h;
        out.y.resize(w * h, 0);
        out.u.resize(cw * ch, 0);
        out.v.resize(cw * ch, 0);
        let threads = threads.clamp(1, ch.max(1));
        if threads == 1 {
            // On the caller's thread (a pipeline worker: its CPU time is the
            // tone-mapping stage's), without a thread spawn per frame.
            return self.map_block_rows(input, 0, &mut out.y, &mut out.u, &mut out.v);
        }
        let band = ch.div_ceil(threads).max(1);
        std::thread::scope(|s| {
            let ys = out.y.chunks_mut(2 * w * band);
            let us = out.u.chunks_mut(cw * band);
            let vs = out.v.chunks_mut(cw * band);
            for (b, ((yo, uo), vo)) in ys.zip(us).zip(vs).enumerate() {
                s.spawn(move || self.map_block_rows(input, b * band, yo, uo, vo));
            }
        });
    }

    /// Maps chroma rows `cy0 ..` (block rows; as many as `u_out` holds) into
    /// the given slices of the output planes (luma rows `2·cy0 ..`).
    pub fn map_block_rows(
        &self,
        input: &YuvPlanes,
        cy0: usize,
        y_out: &mut [u8],
        u_out: &mut [u8],
        v_out: &mut [u8],
    ) {
        self.rows_with(&Direct, input, cy0, y_out, u_out, v_out)
    }

    fn strip<'a>(&'a self, input: &'a YuvPlanes) -> super::yuv420::YuvStrip<'a> {
        super::yuv420::YuvStrip {
            decoder: &self.decoder,
            input,
        }
    }

    /// The luma range of the blocks the pass interpolates, in `input`'s
    /// codes; `None` for the exact pass and for input other than 4:2:0.
    fn interp_range(&self, input: &YuvPlanes) -> Option<u16> {
        (self.interp && input.chroma == Chroma::Cs420)
            .then(|| super::interp420::interp_range(input.signal.bits))
    }

    /// The row loop for `input`: the interpolating one where it applies.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn rows_of<C: super::interp420::Compact, B: Fn(&[[f32; LANES]; 3]) -> [[f32; LANES]; 3]>(
        &self,
        compact: C,
        block: B,
        input: &YuvPlanes,
        cy0: usize,
        y_out: &mut [u8],
        u_out: &mut [u8],
        v_out: &mut [u8],
    ) {
        let strip = self.strip(input);
        match self.interp_range(input) {
            Some(range) => {
                super::interp420::rows(compact, &strip, block, range, cy0, y_out, u_out, v_out)
            }
            None => super::yuv420::rows(&strip, block, cy0, y_out, u_out, v_out),
        }
    }

    fn rows_with<T: Tone>(
        &self,
        tone: &T,
        input: &YuvPlanes,
        cy0: usize,
        y_out: &mut [u8],
        u_out: &mut [u8],
        v_out: &mut [u8],
    ) {
        match super::fast::isa() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `isa()` reported AVX2 and FMA (or more) on this CPU.
            super::fast::Isa::Avx2 => unsafe {
                rows_avx2(self, tone, input, cy0, y_out, u_out, v_out)
            },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `isa()` reported every feature `rows_avx512` is compiled for.
            super::fast::Isa::Avx512 => unsafe {
                rows_avx512(self, tone, input, cy0, y_out, u_out, v_out)
            },
            _ => self.rows_of(
                super::interp420::Scalar,
                |px: &[[f32; LANES]; 3]| super::fast::planar_baseline(&self.consts, tone, px),
                input,
                cy0,
                y_out,
                u_out,
                v_out,
            ),
        }
    }
}

/// The fused pass and the statistic compiled for one instruction set: the
/// bodies are the generic ones, inlined under `$feat`.
macro_rules! fused_isa_variant {
    ($rows:ident, $statistic:ident, $block:ident, $compact:expr, $feat:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $feat)]
        fn $rows<T: Tone>(
            k: &FusedYuv,
            tone: &T,
            input: &YuvPlanes,
            cy0: usize,
            y_out: &mut [u8],
            u_out: &mut [u8],
            v_out: &mut [u8],
        ) {
            // The block is a separate function for this ISA: inlined into
            // this loop, LLVM does not vectorise it.
            let block = |px: &[[f32; LANES]; 3]| super::fast::$block(&k.consts, tone, px);
            k.rows_of($compact, block, input, cy0, y_out, u_out, v_out)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $feat)]
        fn $statistic(planes: &YuvPlanes, stride: usize, p: &ModelParams) -> FrameStatistic {
            statistic_generic(planes, stride, p)
        }
    };
}

fused_isa_variant!(
    rows_avx2,
    statistic_avx2,
    planar_avx2,
    super::interp420::Scalar,
    "avx2,fma"
);
fused_isa_variant!(
    rows_avx512,
    statistic_avx512,
    planar_avx512,
    super::interp420::Avx512,
    "avx512f,avx512bw,avx512dq,avx512vl,avx2,fma"
);

/// The reference of the fused path (see the module docs), `f64`, slow.
pub fn reference_yuv420(fp: &FrameParams, input: &YuvPlanes) -> YuvPlanes {
    let (w, h) = (input.width, input.height);
    let (cw, ch) = Chroma::Cs420.plane_size(w, h);
    let to_xyz = input.signal.primaries.rgb_to_xyz();
    let mut out = YuvPlanes {
        signal: bt709_out_signal(fp.display.peak),
        chroma: Chroma::Cs420,
        width: w,
        height: h,
        y: vec![0; w * h].into(),
        u: vec![0; cw * ch].into(),
        v: vec![0; cw * ch].into(),
    };
    let mut acc = vec![([0.0f64; 2], 0u32); cw * ch];
    for y in 0..h {
        for x in 0..w {
            let lin = input
                .signal
                .decode(input.sample(x, y))
                .map(|v| v as f32 as f64);
            let rgb = reference_display_linear(fp, mat3_vec(&to_xyz, lin));
            let ycc = YuvMatrix::Bt709.from_rgb(output::encode_rgb(rgb, Encoding::Bt1886));
            out.y[y * w + x] = YuvRange::Limited.quantise(ycc, 8)[0];
            let a = &mut acc[(y / 2) * cw + x / 2];
            a.0[0] += ycc[1];
            a.0[1] += ycc[2];
            a.1 += 1;
        }
    }
    for (i, (c, n)) in acc.iter().enumerate() {
        let q = YuvRange::Limited.quantise([0.0, c[0] / *n as f64, c[1] / *n as f64], 8);
        out.u[i] = q[1];
        out.v[i] = q[2];
    }
    out
}

/// ΔE₀₀ per pixel between two BT.709 8-bit limited-range Y'CbCr frames
/// (the fused path's output): each decoded with nearest chroma, the BT.709
/// matrix and BT.1886, clipped to [0, 1], as CIELAB (D65) — the error a
/// viewer sees, quantisation included. Also returns the largest code
/// difference over the three planes.
pub fn delta_e_yuv(a: &YuvPlanes, b: &YuvPlanes) -> (Vec<f64>, u16) {
    let lab = |p: &YuvPlanes, x: usize, y: usize| {
        let c = p.sample(x, y).map(f64::from);
        let n = p.signal.range.normalise(c, p.signal.bits);
        let rgb = YuvMatrix::Bt709
            .to_rgb(n)
            .map(|v| crate::colour::transfer::bt1886_decode(v.clamp(0.0, 1.0)));
        crate::metrics::linear_rgb_to_lab(rgb)
    };
    let mut de = Vec::with_capacity(a.width * a.height);
    for y in 0..a.height.min(b.height) {
        for x in 0..a.width.min(b.width) {
            de.push(crate::metrics::ciede2000(lab(a, x, y), lab(b, x, y)));
        }
    }
    let worst = [(&a.y, &b.y), (&a.u, &b.u), (&a.v, &b.v)]
        .iter()
        .flat_map(|(p, q)| p.iter().zip(q.iter()).map(|(x, y)| x.abs_diff(*y)))
        .max()
        .unwrap_or(0);
    (de, worst)
}

/// The reference frame statistic of decoded planes: `frame_statistic` of
/// [`YuvPlanes::to_linear`] at `stride` (for tests and the bench).
pub fn reference_statistic_yuv(
    planes: &YuvPlanes,
    stride: usize,
    p: &ModelParams,
) -> FrameStatistic {
    let lin = planes.to_linear();
    let m = planes.signal.primaries.rgb_to_xyz();
    crate::model::statistic::frame_statistic(&lin, planes.width, Some(&m), stride, p)
}

/// Encodes linear RGB (cd/m², in `signal`'s primaries) as Y'CbCr planes with
/// the reference encode (test and benchmark input: real images as HDR10).
pub fn encode_planes(
    pixels: &[[f32; 3]],
    width: usize,
    height: usize,
    signal: Signal,
    chroma: Chroma,
) -> YuvPlanes {
    let (sx, sy) = chroma.shifts();
    let (cw, ch) = chroma.plane_size(width, height);
    let mut y = vec![0u16; width * height];
    let mut acc = vec![([0.0f64; 3], 0u32); cw * ch];
    for yy in 0..height {
        for xx in 0..width {
            let p = pixels[yy * width + xx].map(|v| {
                if v.is_finite() {
                    v.max(0.0) as f64
                } else {
                    0.0
                }
            });
            let c = signal.encode(p);
            y[yy * width + xx] = c[0];
            let a = &mut acc[(yy >> sy) * cw + (xx >> sx)];
            a.0[1] += c[1] as f64;
            a.0[2] += c[2] as f64;
            a.1 += 1;
        }
    }
    let u = acc
        .iter()
        .map(|(c, n)| (c[1] / *n as f64).round() as u16)
        .collect();
    let v = acc
        .iter()
        .map(|(c, n)| (c[2] / *n as f64).round() as u16)
        .collect();
    YuvPlanes {
        signal,
        chroma,
        width,
        height,
        y: y.into(),
        u,
        v,
    }
}

/// The HDR10 signal: BT.2020 non-constant luminance, limited range, PQ, 10 bits.
pub fn hdr10_signal() -> Signal {
    Signal {
        matrix: YuvMatrix::Bt2020Ncl,
        range: YuvRange::Limited,
        transfer: Transfer::Pq,
        primaries: Primaries::BT2020,
        bits: 10,
    }
}

//! The 4:2:0 output stage shared by the fused passes (issue 13): strips of
//! [`BLOCKS`] 2×2 blocks ([`LANES`] pixels, lane `(2·dy + dx)·BLOCKS + b`:
//! pixel `d = 2·dy + dx` of every block is one contiguous run of lanes, so
//! that the block means and the stores vectorise) from a
//! [`Strip`] source (decoded Y'CbCr planes, or a linear frame), through the
//! tone block, the BT.1886 encode table and the BT.709 matrix into 8-bit
//! limited-range Y' per pixel and Cb/Cr as the mean of the block's
//! unquantised Cb/Cr (the definition of [`super::yuv::reference_yuv420`]).
//!
//! Interior strips (all `LANES` pixels inside the picture) take branch-free lane
//! loops; strips on the right and bottom edges take the checked loops. Both
//! compute every value with the same operations in the same order, so a
//! pixel's codes never depend on which loop wrote them (or on the threads).

// Lane loops index several arrays in lock step on purpose (they vectorise).
#![allow(clippy::needless_range_loop)]

use super::decode::Decoder;
use super::fast::{Consts, Encoders, LANES, Tone};
use super::oetf::OetfF;
use crate::io::{YuvPlanes, YuvPlanes8};
use crate::model::Encoding;

/// 2×2 blocks per strip.
pub(crate) const BLOCKS: usize = LANES / 4;

/// The lane of pixel `d = 2·dy + dx` of block `b` of a strip.
#[inline(always)]
pub(crate) const fn lane(b: usize, d: usize) -> usize {
    d * BLOCKS + b
}

/// Block and pixel of a lane (the inverse of [`lane`]).
#[inline(always)]
const fn block_pixel(i: usize) -> (usize, usize) {
    (i % BLOCKS, i / BLOCKS)
}

/// Luma and chroma weights of the BT.709 output in `f32`.
const KR: f32 = 0.2126;
const KB: f32 = 0.0722;

/// Where the strips' linear pixels come from.
pub(crate) trait Strip {
    /// Picture size in pixels.
    fn size(&self) -> (usize, usize);
    /// Linear RGB (cd/m², in the source's primaries) of the `LANES` pixels of
    /// blocks `bx0 .. bx0 + BLOCKS` of block row `cy`; all inside the picture.
    /// As planes (`[R, G, B]`, each over the lanes).
    fn interior(&self, cy: usize, bx0: usize) -> [[f32; LANES]; 3];
    /// The same for a strip on an edge: lanes outside the picture are black
    /// and `false` in the mask.
    fn edge(&self, cy: usize, bx0: usize) -> ([[f32; LANES]; 3], [bool; LANES]);
}

/// Decoded Y'CbCr planes of any chroma subsampling (4:2:0 and 4:2:2
/// interiors are gathered from contiguous rows, others per lane).
pub(crate) struct YuvStrip<'a> {
    pub(crate) decoder: &'a Decoder,
    pub(crate) input: &'a YuvPlanes,
}

impl YuvStrip<'_> {
    #[inline(always)]
    fn codes(&self, cy: usize, bx0: usize, lanes: &[bool; LANES]) -> [[u16; LANES]; 3] {
        let p = self.input;
        let (w, h) = (p.width, p.height);
        let (sx, sy) = p.chroma.shifts();
        let (icw, _) = p.chroma.plane_size(w, h);
        let mut c = [[0u16; LANES]; 3];
        for i in 0..LANES {
            if lanes[i] {
                let (b, d) = block_pixel(i);
                let (x, y) = (2 * (bx0 + b) + (d & 1), 2 * cy + (d >> 1));
                let ci = (y >> sy) * icw + (x >> sx);
                c[0][i] = p.y[y * w + x];
                c[1][i] = p.u[ci];
                c[2][i] = p.v[ci];
            }
        }
        c
    }
}

impl Strip for YuvStrip<'_> {
    fn size(&self) -> (usize, usize) {
        (self.input.width, self.input.height)
    }

    #[inline(always)]
    fn interior(&self, cy: usize, bx0: usize) -> [[f32; LANES]; 3] {
        let p = self.input;
        // The chroma rows under the strip's top and bottom luma rows (the
        // same one for 4:2:0), when they are contiguous planes of half width.
        let rows = match p.chroma {
            crate::io::Chroma::Cs420 => Some((cy, cy)),
            crate::io::Chroma::Cs422 => Some((2 * cy, 2 * cy + 1)),
            crate::io::Chroma::Cs444 => None,
        };
        let c = if let Some((rt, rb)) = rows {
            // Contiguous rows: two luma rows of `2·BLOCKS`, a chroma row of `BLOCKS` under each.
            let w = p.width;
            let cw = w.div_ceil(2);
            let top = &p.y[2 * cy * w + 2 * bx0..][..2 * BLOCKS];
            let bottom = &p.y[(2 * cy + 1) * w + 2 * bx0..][..2 * BLOCKS];
            let (ut, ub) = (
                &p.u[rt * cw + bx0..][..BLOCKS],
                &p.u[rb * cw + bx0..][..BLOCKS],
            );
            let (vt, vb) = (
                &p.v[rt * cw + bx0..][..BLOCKS],
                &p.v[rb * cw + bx0..][..BLOCKS],
            );
            let mut c = [[0u16; LANES]; 3];
            for b in 0..BLOCKS {
                c[0][lane(b, 0)] = top[2 * b];
                c[0][lane(b, 1)] = top[2 * b + 1];
                c[0][lane(b, 2)] = bottom[2 * b];
                c[0][lane(b, 3)] = bottom[2 * b + 1];
                for d in 0..2 {
                    (c[1][lane(b, d)], c[2][lane(b, d)]) = (ut[b], vt[b]);
                    (c[1][lane(b, 2 + d)], c[2][lane(b, 2 + d)]) = (ub[b], vb[b]);
                }
            }
            c
        } else {
            self.codes(cy, bx0, &[true; LANES])
        };
        self.decoder.decode_block_planar(&c[0], &c[1], &c[2])
    }

    #[inline(always)]
    fn edge(&self, cy: usize, bx0: usize) -> ([[f32; LANES]; 3], [bool; LANES]) {
        let valid = edge_mask(self.size(), cy, bx0);
        let c = self.codes(cy, bx0, &valid);
        let mut px = self.decoder.decode_block_planar(&c[0], &c[1], &c[2]);
        for i in 0..LANES {
            if !valid[i] {
                (px[0][i], px[1][i], px[2][i]) = (0.0, 0.0, 0.0);
            }
        }
        (px, valid)
    }
}

/// A linear frame, row-major.
pub(crate) struct LinearStrip<'a> {
    pub(crate) pixels: &'a [[f32; 3]],
    pub(crate) width: usize,
    pub(crate) height: usize,
}

impl Strip for LinearStrip<'_> {
    fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    #[inline(always)]
    fn interior(&self, cy: usize, bx0: usize) -> [[f32; LANES]; 3] {
        let w = self.width;
        let x0 = 2 * bx0;
        let top = &self.pixels[2 * cy * w + x0..][..2 * BLOCKS];
        let bottom = &self.pixels[(2 * cy + 1) * w + x0..][..2 * BLOCKS];
        let mut px = [[0.0f32; LANES]; 3];
        for b in 0..BLOCKS {
            for (d, p) in [top[2 * b], top[2 * b + 1], bottom[2 * b], bottom[2 * b + 1]]
                .iter()
                .enumerate()
            {
                for c in 0..3 {
                    px[c][lane(b, d)] = p[c];
                }
            }
        }
        px
    }

    #[inline(always)]
    fn edge(&self, cy: usize, bx0: usize) -> ([[f32; LANES]; 3], [bool; LANES]) {
        let valid = edge_mask(self.size(), cy, bx0);
        let mut px = [[0.0f32; LANES]; 3];
        for i in 0..LANES {
            if valid[i] {
                let (b, d) = block_pixel(i);
                let (x, y) = (2 * (bx0 + b) + (d & 1), 2 * cy + (d >> 1));
                let p = self.pixels[y * self.width + x];
                for c in 0..3 {
                    px[c][i] = p[c];
                }
            }
        }
        (px, valid)
    }
}

/// Which lanes of a strip lie inside a `w × h` picture.
#[inline(always)]
fn edge_mask((w, h): (usize, usize), cy: usize, bx0: usize) -> [bool; LANES] {
    let mut valid = [false; LANES];
    for i in 0..LANES {
        let (b, d) = block_pixel(i);
        let (x, y) = (2 * (bx0 + b) + (d & 1), 2 * cy + (d >> 1));
        valid[i] = x < w && y < h;
    }
    valid
}

#[inline(always)]
fn q8(v: f32) -> u8 {
    let v = if v.is_nan() { 0.0 } else { v };
    let q = (v + 0.5).floor().clamp(0.0, 255.0);
    // SAFETY: `q` is an integer in [0, 255] (NaN became 0 above), so the
    // conversion is exact. (The checked `as` conversion does not vectorise:
    // its saturation is scalarised, 16 scalar conversions per strip row.)
    unsafe { q.to_int_unchecked::<i32>() as u8 }
}

/// The BT.1886 signal of a strip's display-linear RGB. A function, not a
/// closure or `rgb.map(..)`: inlined, it takes the caller's target features
/// (`array::map`'s closure wrapper is compiled without them: a third of the
/// row loop's time once went to software `fmaf` calls).
#[inline(always)]
pub(crate) fn encode3(oetf: &OetfF, rgb: &[[f32; LANES]; 3]) -> [[f32; LANES]; 3] {
    [
        oetf.encode_block(&rgb[0]),
        oetf.encode_block(&rgb[1]),
        oetf.encode_block(&rgb[2]),
    ]
}

/// Y' codes and the unquantised Cb and Cr of each lane's encoded R'G'B'.
#[inline(always)]
fn ycbcr(e: &[[f32; LANES]; 3]) -> ([u8; LANES], [f32; LANES], [f32; LANES]) {
    let (mut yq, mut cbl, mut crl) = ([0u8; LANES], [0f32; LANES], [0f32; LANES]);
    for i in 0..LANES {
        let (rr, gg, bb) = (e[0][i], e[1][i], e[2][i]);
        let yy = KR * rr + (1.0 - KR - KB) * gg + KB * bb;
        // Multiplied by the reciprocals (a division per lane costs
        // more than the rest of the matrix).
        cbl[i] = (bb - yy) * (1.0 / (2.0 * (1.0 - KB)));
        crl[i] = (rr - yy) * (1.0 / (2.0 * (1.0 - KR)));
        yq[i] = q8(16.0 + 219.0 * yy);
    }
    (yq, cbl, crl)
}

/// Output slices of the row loop, and the picture's width.
pub(crate) struct Out<'o> {
    pub(crate) w: usize,
    pub(crate) y: &'o mut [u8],
    pub(crate) u: &'o mut [u8],
    pub(crate) v: &'o mut [u8],
}

impl Out<'_> {
    /// Stores an interior strip (blocks `bx0 ..`, block row `r` of the
    /// slices) from its encoded R'G'B' per lane.
    #[inline(always)]
    pub(crate) fn interior(&mut self, e: &[[f32; LANES]; 3], r: usize, bx0: usize) {
        let (yq, cbl, crl) = ycbcr(e);
        let w = self.w;
        let cw = w.div_ceil(2);
        // Both luma rows interleaved in registers, then stored as slices
        // (one bounds check each, not one scalar store and check per pixel).
        let base = 2 * r * w + 2 * bx0;
        let (mut top, mut bottom) = ([0u8; 2 * BLOCKS], [0u8; 2 * BLOCKS]);
        for b in 0..BLOCKS {
            top[2 * b] = yq[lane(b, 0)];
            top[2 * b + 1] = yq[lane(b, 1)];
            bottom[2 * b] = yq[lane(b, 2)];
            bottom[2 * b + 1] = yq[lane(b, 3)];
        }
        self.y[base..base + 2 * BLOCKS].copy_from_slice(&top);
        self.y[base + w..base + w + 2 * BLOCKS].copy_from_slice(&bottom);
        let (mut u, mut v) = ([0u8; BLOCKS], [0u8; BLOCKS]);
        for b in 0..BLOCKS {
            // Summed in lane order from 0, as the edge loop does.
            let cb = 0.0 + cbl[lane(b, 0)] + cbl[lane(b, 1)] + cbl[lane(b, 2)] + cbl[lane(b, 3)];
            let cr = 0.0 + crl[lane(b, 0)] + crl[lane(b, 1)] + crl[lane(b, 2)] + crl[lane(b, 3)];
            u[b] = q8(128.0 + 224.0 * cb / 4.0);
            v[b] = q8(128.0 + 224.0 * cr / 4.0);
        }
        let ci = r * cw + bx0;
        self.u[ci..ci + BLOCKS].copy_from_slice(&u);
        self.v[ci..ci + BLOCKS].copy_from_slice(&v);
    }

    /// Stores a strip on an edge: only its lanes inside the picture.
    #[inline(always)]
    pub(crate) fn edge(
        &mut self,
        e: &[[f32; LANES]; 3],
        valid: &[bool; LANES],
        r: usize,
        bx0: usize,
    ) {
        let (yq, cbl, crl) = ycbcr(e);
        let w = self.w;
        let cw = w.div_ceil(2);
        for b in 0..BLOCKS {
            let bx = bx0 + b;
            if bx >= cw {
                break;
            }
            let (mut cb, mut cr, mut n) = (0.0f32, 0.0f32, 0.0f32);
            for d in 0..4 {
                let i = lane(b, d);
                if !valid[i] {
                    continue;
                }
                cb += cbl[i];
                cr += crl[i];
                n += 1.0;
                let (x, y) = (2 * bx + (d & 1), 2 * r + (d >> 1));
                self.y[y * w + x] = yq[i];
            }
            let ci = r * cw + bx;
            self.u[ci] = q8(128.0 + 224.0 * cb / n);
            self.v[ci] = q8(128.0 + 224.0 * cr / n);
        }
    }
}

/// The fused passes' row loop: block rows `cy0 ..` (as many as `u_out`
/// holds) of `src` into the given slices of the output planes (luma rows
/// `2·cy0 ..`); `block` computes a strip's display-linear RGB.
/// (The interpolating pass has its own: [`super::interp420::rows`].)
#[inline(always)]
pub(crate) fn rows<S: Strip, B: Fn(&[[f32; LANES]; 3]) -> [[f32; LANES]; 3]>(
    src: &S,
    block: B,
    cy0: usize,
    y_out: &mut [u8],
    u_out: &mut [u8],
    v_out: &mut [u8],
) {
    let (w, h) = src.size();
    let cw = w.div_ceil(2);
    let rows = u_out.len() / cw.max(1);
    let oetf = Encoders::get().table_f(Encoding::Bt1886);
    let mut out = Out {
        w,
        y: y_out,
        u: u_out,
        v: v_out,
    };
    for r in 0..rows {
        let cy = cy0 + r;
        let mut bx0 = 0;
        while bx0 < cw {
            if 2 * (bx0 + BLOCKS) <= w && 2 * cy + 1 < h {
                out.interior(&encode3(oetf, &block(&src.interior(cy, bx0))), r, bx0);
            } else {
                let (px, valid) = src.edge(cy, bx0);
                out.edge(&encode3(oetf, &block(&px)), &valid, r, bx0);
            }
            bx0 += BLOCKS;
        }
    }
}

/// A linear frame (`width × height`, cd/m², in the space `k` was prepared
/// for) mapped with `tone` straight into 8-bit BT.709 limited-range 4:2:0
/// planes (`out`, resized to fit; BT.1886 at the display's peak): what the
/// video sinks take, without the 16-bit RGB frame and its `f64` conversion.
/// Only for an SDR BT.709 display (the caller checks).
pub fn map_linear_420<T: Tone>(
    k: &Consts,
    tone: &T,
    pixels: &[[f32; 3]],
    width: usize,
    height: usize,
    out: &mut YuvPlanes8,
) {
    let (cw, ch) = crate::io::Chroma::Cs420.plane_size(width, height);
    out.chroma = crate::io::Chroma::Cs420;
    out.width = width;
    out.height = height;
    out.y.resize(width * height, 0);
    out.u.resize(cw * ch, 0);
    out.v.resize(cw * ch, 0);
    let src = LinearStrip {
        pixels,
        width,
        height,
    };
    let (y, u, v) = (&mut out.y[..], &mut out.u[..], &mut out.v[..]);
    match super::fast::isa() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `isa()` reported AVX2 and FMA (or more) on this CPU.
        super::fast::Isa::Avx2 => unsafe { linear_avx2(k, tone, &src, y, u, v) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `isa()` reported every feature `linear_avx512` is compiled for.
        super::fast::Isa::Avx512 => unsafe { linear_avx512(k, tone, &src, y, u, v) },
        _ => rows(
            &src,
            |px: &[[f32; LANES]; 3]| super::fast::planar_baseline(k, tone, px),
            0,
            y,
            u,
            v,
        ),
    }
}

macro_rules! linear_isa_variant {
    ($rows:ident, $block:ident, $feat:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $feat)]
        fn $rows<T: Tone>(
            k: &Consts,
            tone: &T,
            src: &LinearStrip<'_>,
            y_out: &mut [u8],
            u_out: &mut [u8],
            v_out: &mut [u8],
        ) {
            let block = |px: &[[f32; LANES]; 3]| super::fast::$block(k, tone, px);
            rows(src, block, 0, y_out, u_out, v_out)
        }
    };
}

linear_isa_variant!(linear_avx2, planar_avx2, "avx2,fma");
linear_isa_variant!(
    linear_avx512,
    planar_avx512,
    "avx512f,avx512bw,avx512dq,avx512vl,avx2,fma"
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{AdaptationState, Display, DisplayParams, FrameParams, ModelParams};

    /// Pixels 16…29 of each row lie in an interior strip of a 40-pixel-wide
    /// frame and in an edge strip of a 30-pixel-wide one: their codes agree.
    #[test]
    fn interior_and_edge_strips_give_the_same_codes() {
        let p = ModelParams::default();
        let d = DisplayParams::new(&Display::default(), &p);
        let fp = FrameParams::from_state(AdaptationState::steady(20.0, 18.0, &p), &d, &p);
        let space = crate::io::PixelSpace::LinearRgb(crate::colour::Primaries::BT709);
        let k = Consts::new(&fp, &space);
        let h = 6;
        let px = |w: usize| -> Vec<[f32; 3]> {
            (0..w * h)
                .map(|i| {
                    let (x, y) = ((i % w) as f32, (i / w) as f32);
                    [0.5 + 3.0 * x, 40.0 / (1.0 + y), 0.1 + (x * y) % 7.0]
                })
                .collect()
        };
        let map = |w: usize| {
            // The same picture content: a 40-wide frame's left 30 columns.
            let full = px(40);
            let pixels: Vec<[f32; 3]> = (0..w * h).map(|i| full[(i / w) * 40 + i % w]).collect();
            let mut out = super::super::yuv::FusedYuv::empty_output(1, 1, 100.0);
            map_linear_420(&k, &super::super::fast::Direct, &pixels, w, h, &mut out);
            out
        };
        let (wide, narrow) = (map(40), map(30));
        for y in 0..h {
            assert_eq!(
                wide.y[y * 40 + 16..y * 40 + 30],
                narrow.y[y * 30 + 16..y * 30 + 30]
            );
        }
        for cy in 0..h / 2 {
            assert_eq!(
                wide.u[cy * 20 + 8..cy * 20 + 15],
                narrow.u[cy * 15 + 8..cy * 15 + 15]
            );
            assert_eq!(
                wide.v[cy * 20 + 8..cy * 20 + 15],
                narrow.v[cy * 15 + 8..cy * 15 + 15]
            );
        }
        assert!(wide.y.iter().any(|&c| c > 16), "not all black");
    }

    /// The contiguous-row gathers of 4:2:0 and 4:2:2 interiors give the same
    /// decoded pixels as the per-lane path (`codes`) that edges take.
    #[test]
    fn interior_gathers_match_the_per_lane_path_for_every_chroma() {
        use crate::io::Chroma;
        let (w, h) = (48, 10);
        let mut s: u64 = 7;
        let mut next = || {
            s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            64 + ((s >> 40) % 877) as u16
        };
        for chroma in [Chroma::Cs420, Chroma::Cs422, Chroma::Cs444] {
            let (cw, ch) = chroma.plane_size(w, h);
            let planes = YuvPlanes {
                signal: super::super::yuv::hdr10_signal(),
                chroma,
                width: w,
                height: h,
                y: (0..w * h).map(|_| next()).collect(),
                u: (0..cw * ch).map(|_| next()).collect(),
                v: (0..cw * ch).map(|_| next()).collect(),
            };
            let decoder = Decoder::new(planes.signal);
            let strip = YuvStrip {
                decoder: &decoder,
                input: &planes,
            };
            for cy in 0..h / 2 {
                for bx0 in (0..w / 2 - BLOCKS + 1).step_by(BLOCKS) {
                    let (edge, valid) = strip.edge(cy, bx0);
                    assert_eq!(valid, [true; LANES]);
                    assert_eq!(strip.interior(cy, bx0), edge, "{chroma:?} {cy} {bx0}");
                }
            }
        }
    }
}

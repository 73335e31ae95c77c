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
use crate::io::YuvPlanes;
use crate::model::Encoding;

/// 2×2 blocks per strip.
pub(crate) const BLOCKS: usize = LANES / 4;

/// The lane of pixel `d = 2·dy + dx` of block `b` of a strip.
#[inline(always)]
const fn lane(b: usize, d: usize) -> usize {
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
    /// The two strips at blocks `bx0 .. bx0 + 2·BLOCKS` of block row `cy`
    /// (all inside the picture) as a [`Pair`], when the source interpolates
    /// and every block of both is smooth; `None` otherwise (the default).
    fn pair(&self, _cy: usize, _bx0: usize) -> Option<Pair> {
        None
    }
}

/// Two strips of smooth 4:2:0 blocks, to be evaluated at their blocks' ends
/// only (the `fused-simd-interp` pass; docs/MODEL.md, "Interpolation
/// within smooth blocks").
pub(crate) struct Pair {
    /// Linear RGB of the `LANES` end lanes: lane `j < 2·BLOCKS` is block `j`
    /// of the pair at its smallest luma code, lane `2·BLOCKS + j` at its
    /// largest (the block's chroma codes at both).
    px: [[f32; LANES]; 3],
    /// Each pixel's place between its block's ends, `(Y' − Y'min)/(Y'max −
    /// Y'min)` (0 where they are equal), per strip in the strips' lane order.
    t: [[f32; LANES]; 2],
}

/// Decoded Y'CbCr planes of any chroma subsampling (4:2:0 and 4:2:2
/// interiors are gathered from contiguous rows, others per lane).
pub(crate) struct YuvStrip<'a> {
    pub(crate) decoder: &'a Decoder,
    pub(crate) input: &'a YuvPlanes,
    /// Largest luma-code range of a block that [`Strip::pair`] accepts
    /// (in the input's codes); 0: never pairs.
    pub(crate) pair_range: u16,
}

/// The luma-code range of a smooth block for [`YuvStrip::pair_range`], in
/// 10-bit codes (scaled to the input's depth, at least 1 code).
pub const INTERP_RANGE_10BIT: u16 = 8;

/// The largest ratio of a channel's linear light between a smooth block's
/// two luma ends (larger ranges of light are evaluated pixel by pixel).
pub const INTERP_RATIO: f32 = 1.25;

/// [`INTERP_RANGE_10BIT`] in codes of `bits`-bit input.
pub fn interp_range(bits: u32) -> u16 {
    let bits = bits.clamp(8, 16);
    if bits >= 10 {
        INTERP_RANGE_10BIT << (bits - 10)
    } else {
        (INTERP_RANGE_10BIT >> (10 - bits)).max(1)
    }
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
    fn pair(&self, cy: usize, bx0: usize) -> Option<Pair> {
        let p = self.input;
        if self.pair_range == 0 || p.chroma != crate::io::Chroma::Cs420 {
            return None;
        }
        const N: usize = 2 * BLOCKS;
        let w = p.width;
        let cw = w.div_ceil(2);
        let top = &p.y[2 * cy * w + 2 * bx0..][..2 * N];
        let bottom = &p.y[(2 * cy + 1) * w + 2 * bx0..][..2 * N];
        let (mut lo, mut hi) = ([0u16; N], [0u16; N]);
        let mut smooth = true;
        for j in 0..N {
            let (a, b) = (top[2 * j], top[2 * j + 1]);
            let (c, d) = (bottom[2 * j], bottom[2 * j + 1]);
            lo[j] = a.min(b).min(c.min(d));
            hi[j] = a.max(b).max(c.max(d));
            smooth &= hi[j] - lo[j] <= self.pair_range;
        }
        if !smooth {
            return None;
        }
        let u = &p.u[cy * cw + bx0..][..N];
        let v = &p.v[cy * cw + bx0..][..N];
        let mut c = [[0u16; LANES]; 3];
        for j in 0..N {
            (c[0][j], c[0][N + j]) = (lo[j], hi[j]);
            (c[1][j], c[1][N + j]) = (u[j], u[j]);
            (c[2][j], c[2][N + j]) = (v[j], v[j]);
        }
        let px = self.decoder.decode_block_planar(&c[0], &c[1], &c[2]);
        // Near black a few codes span a large ratio of light (PQ: codes 68
        // and 76 are 7× apart), where the output is far from linear in Y':
        // every channel's light must be within INTERP_RATIO at the two ends.
        let mut close = true;
        for ch in &px {
            for j in 0..N {
                close &= ch[N + j] <= ch[j] * INTERP_RATIO;
            }
        }
        if !close {
            return None;
        }
        let mut t = [[0f32; LANES]; 2];
        for (s, ts) in t.iter_mut().enumerate() {
            for b in 0..BLOCKS {
                let j = s * BLOCKS + b;
                let range = hi[j] - lo[j];
                let inv = if range > 0 { 1.0 / range as f32 } else { 0.0 };
                let q = [top[2 * j], top[2 * j + 1], bottom[2 * j], bottom[2 * j + 1]];
                for (d, &y) in q.iter().enumerate() {
                    ts[lane(b, d)] = (y - lo[j]) as f32 * inv;
                }
            }
        }
        Some(Pair { px, t })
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
fn q8(v: f32) -> u16 {
    let v = if v.is_nan() { 0.0 } else { v };
    let q = (v + 0.5).floor().clamp(0.0, 255.0);
    // SAFETY: `q` is an integer in [0, 255] (NaN became 0 above), so the
    // conversion is exact. (The checked `as` conversion does not vectorise:
    // its saturation is scalarised, 16 scalar conversions per strip row.)
    unsafe { q.to_int_unchecked::<i32>() as u16 }
}

/// The BT.1886 signal of a strip's display-linear RGB. A function, not a
/// closure or `rgb.map(..)`: inlined, it takes the caller's target features
/// (`array::map`'s closure wrapper is compiled without them: a third of the
/// row loop's time once went to software `fmaf` calls).
#[inline(always)]
fn encode3(oetf: &OetfF, rgb: &[[f32; LANES]; 3]) -> [[f32; LANES]; 3] {
    [
        oetf.encode_block(&rgb[0]),
        oetf.encode_block(&rgb[1]),
        oetf.encode_block(&rgb[2]),
    ]
}

/// Y' codes and the unquantised Cb and Cr of each lane's encoded R'G'B'.
#[inline(always)]
fn ycbcr(e: &[[f32; LANES]; 3]) -> ([u16; LANES], [f32; LANES], [f32; LANES]) {
    let (mut yq, mut cbl, mut crl) = ([0u16; LANES], [0f32; LANES], [0f32; LANES]);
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
struct Out<'o> {
    w: usize,
    y: &'o mut [u16],
    u: &'o mut [u16],
    v: &'o mut [u16],
}

impl Out<'_> {
    /// Stores an interior strip (blocks `bx0 ..`, block row `r` of the
    /// slices) from its encoded R'G'B' per lane.
    #[inline(always)]
    fn interior(&mut self, e: &[[f32; LANES]; 3], r: usize, bx0: usize) {
        let (yq, cbl, crl) = ycbcr(e);
        let w = self.w;
        let cw = w.div_ceil(2);
        // Both luma rows interleaved in registers, then stored as slices
        // (one bounds check each, not one scalar store and check per pixel).
        let base = 2 * r * w + 2 * bx0;
        let (mut top, mut bottom) = ([0u16; 2 * BLOCKS], [0u16; 2 * BLOCKS]);
        for b in 0..BLOCKS {
            top[2 * b] = yq[lane(b, 0)];
            top[2 * b + 1] = yq[lane(b, 1)];
            bottom[2 * b] = yq[lane(b, 2)];
            bottom[2 * b + 1] = yq[lane(b, 3)];
        }
        self.y[base..base + 2 * BLOCKS].copy_from_slice(&top);
        self.y[base + w..base + w + 2 * BLOCKS].copy_from_slice(&bottom);
        let (mut u, mut v) = ([0u16; BLOCKS], [0u16; BLOCKS]);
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
    fn edge(&mut self, e: &[[f32; LANES]; 3], valid: &[bool; LANES], r: usize, bx0: usize) {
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

/// Whether every channel of every block of a [`Pair`] is on the same side
/// of the encoder's clips at both of the block's ends (encoded R'G'B', end
/// lanes `j` and `LANES/2 + j`): exactly 0 at both or at neither, exactly 1
/// at both or at neither. A block whose ends differ may cross a clip or
/// the gamut mapping's boundary (which puts a channel at 0 or 1), where
/// the output is not smooth in Y'.
#[inline(always)]
fn ends_agree(e: &[[f32; LANES]; 3]) -> bool {
    let mut ok = true;
    for ch in e {
        for j in 0..LANES / 2 {
            let (a, b) = (ch[j], ch[LANES / 2 + j]);
            ok &= ((a <= 0.0) == (b <= 0.0)) & ((a >= 1.0) == (b >= 1.0));
        }
    }
    ok
}

/// The fused passes' row loop: block rows `cy0 ..` (as many as `u_out`
/// holds) of `src` into the given slices of the output planes (luma rows
/// `2·cy0 ..`); `block` computes a strip's display-linear RGB.
///
/// Where `src` pairs strips ([`Strip::pair`]: two interior strips whose
/// 2×2 blocks all have a small luma range), the pair's blocks are
/// evaluated at their two ends only, in one strip's lanes, and each pixel's
/// encoded R'G'B' is interpolated between its block's ends in Y'; unless an
/// end sits on a clip the other does not ([`ends_agree`]), when both strips
/// are evaluated pixel by pixel. Which strips pair depends only on the
/// row's codes, so the output never depends on the threads.
#[inline(always)]
pub(crate) fn rows<S: Strip, B: Fn(&[[f32; LANES]; 3]) -> [[f32; LANES]; 3]>(
    src: &S,
    block: B,
    cy0: usize,
    y_out: &mut [u16],
    u_out: &mut [u16],
    v_out: &mut [u16],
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
            if 2 * (bx0 + 2 * BLOCKS) <= w
                && 2 * cy + 1 < h
                && let Some(pair) = src.pair(cy, bx0)
            {
                let e = encode3(oetf, &block(&pair.px));
                if ends_agree(&e) {
                    for (s, t) in pair.t.iter().enumerate() {
                        let mut ep = [[0f32; LANES]; 3];
                        for c in 0..3 {
                            for i in 0..LANES {
                                let j = s * BLOCKS + block_pixel(i).0;
                                let (e0, e1) = (e[c][j], e[c][LANES / 2 + j]);
                                ep[c][i] = (e1 - e0).mul_add(t[i], e0);
                            }
                        }
                        out.interior(&ep, r, bx0 + s * BLOCKS);
                    }
                    bx0 += 2 * BLOCKS;
                    continue;
                }
            }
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
    out: &mut YuvPlanes,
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
            y_out: &mut [u16],
            u_out: &mut [u16],
            v_out: &mut [u16],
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
    use crate::io::Chroma;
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
                pair_range: 0,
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

    /// `pair` takes two strips of 4:2:0 blocks whose luma codes span at most
    /// the range and whose ends' light is within the ratio, with each
    /// pixel's place between its block's ends; it refuses a block one code
    /// too wide, light too far apart near black, other chroma layouts, and
    /// a source that does not pair.
    #[test]
    fn pairs_take_smooth_blocks_only() {
        let (w, h) = (4 * BLOCKS, 2);
        let make = |y: Vec<u16>, chroma: Chroma| {
            let (cw, ch) = chroma.plane_size(w, h);
            YuvPlanes {
                signal: super::super::yuv::hdr10_signal(),
                chroma,
                width: w,
                height: h,
                y: y.into(),
                u: vec![480; cw * ch].into(),
                v: vec![530; cw * ch].into(),
            }
        };
        // Mid-grey codes, each block spanning its index mod 9 codes.
        let luma = |x: usize, row: usize, base: u16| {
            let b = (x / 2) as u16;
            base + (b % 9) * ((x % 2 + row) % 2) as u16
        };
        let plane = |base| {
            (0..w * h)
                .map(|i| luma(i % w, i / w, base))
                .collect::<Vec<_>>()
        };
        let planes = make(plane(500), Chroma::Cs420);
        let decoder = Decoder::new(planes.signal);
        fn strip<'a>(decoder: &'a Decoder, input: &'a YuvPlanes, pair_range: u16) -> YuvStrip<'a> {
            YuvStrip {
                decoder,
                input,
                pair_range,
            }
        }
        let got = strip(&decoder, &planes, 8)
            .pair(0, 0)
            .expect("every block within 8 codes");
        for s in 0..2 {
            for i in 0..LANES {
                let (b, d) = block_pixel(i);
                let j = s * BLOCKS + b;
                let (x, row) = (2 * j + (d & 1), d >> 1);
                let span = (j % 9) as f32;
                let want = if span > 0.0 {
                    (luma(x, row, 500) - 500) as f32 / span
                } else {
                    0.0
                };
                assert_eq!(got.t[s][i], want, "strip {s} lane {i}");
            }
        }
        // The ends: the smallest and largest code of each block, its chroma.
        let lo = decoder.decode([500, 480, 530]);
        let hi = decoder.decode([508, 480, 530]);
        for c in 0..3 {
            assert_eq!(got.px[c][8], lo[c]);
            assert_eq!(got.px[c][LANES / 2 + 8], hi[c]);
        }
        // Block 9 of 16 spans 8 codes: a range of 7 refuses the pair.
        assert!(strip(&decoder, &planes, 7).pair(0, 0).is_none());
        assert!(strip(&decoder, &planes, 0).pair(0, 0).is_none());
        // Near black, 8 codes are far more than 25 % of light apart.
        assert!(
            strip(&decoder, &make(plane(70), Chroma::Cs420), 8)
                .pair(0, 0)
                .is_none()
        );
        assert!(
            strip(&decoder, &make(plane(500), Chroma::Cs422), 8)
                .pair(0, 0)
                .is_none()
        );
        assert!(
            LinearStrip {
                pixels: &[],
                width: 0,
                height: 0
            }
            .pair(0, 0)
            .is_none()
        );
        assert_eq!(
            (interp_range(8), interp_range(10), interp_range(12)),
            (2, 8, 32)
        );
    }
}

//! The row loop of the interpolating fused pass for 4:2:0 input
//! (`fused-simd-interp`; docs/MODEL.md, "Interpolation within smooth
//! blocks"), packed block by block.
//!
//! A 2×2 block of 4:2:0 shares its Cb and Cr, so its four pixels differ only
//! in Y'. Each block row is taken in three passes:
//!
//! 1. **Pack.** Every interior block is classified: *smooth* when its luma
//!    codes span at most [`YuvStrip::pair_range`] and each channel's light
//!    at its largest luma is within [`INTERP_RATIO`] of that at its
//!    smallest; then its two ends (smallest and largest luma, with the
//!    block's chroma) take 2 lanes of the row's packed lanes, and any other
//!    block its 4 pixels. A smooth block's ends are always lanes `2q` and
//!    `2q + 1` (every block takes an even number).
//! 2. **Evaluate** the packed lanes, [`LANES`] at a time, into encoded
//!    R'G'B' (the model's display-linear RGB through the BT.1886 table).
//! 3. **Store** each strip of [`BLOCKS`] blocks: a pixel of a smooth block
//!    is interpolated linearly in Y' between its block's ends, a pixel of
//!    another block is its own lane (`e0 + 0·(e0 − e0)`, the exact pass's
//!    value). A strip where a smooth block's ends are on different sides of
//!    a clip (exactly 0 or 1 at one end and not at the other: the encoder's
//!    clips, or S21's gamut mapping, which puts a channel at 0 or 1) is
//!    evaluated again pixel by pixel, as `fused-simd` does.
//!
//! Which lanes a block takes depends only on the row's codes, and a lane's
//! value never depends on its neighbours, so the output is the same for any
//! thread split and instruction set. Right and bottom edge strips take the
//! checked per-pixel loop of [`super::yuv420`].

// Lane loops index several arrays in lock step on purpose (they vectorise).
#![allow(clippy::needless_range_loop)]

use super::fast::{Encoders, LANES};
use super::yuv420::{BLOCKS, Out, Strip, YuvStrip, encode3, lane};
use crate::model::Encoding;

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

/// Blocks classified at once: their two ends fill one strip of lanes.
const CHUNK: usize = LANES / 2;

/// One block row's packed lanes and each block's place in them (allocated
/// once per band of rows, reused row by row).
pub(crate) struct Packed {
    /// Codes of the packed lanes (Y', Cb, Cr), with a strip of slack so
    /// that the last batch reads whole strips.
    codes: [Vec<u16>; 3],
    /// Encoded R'G'B' of the packed lanes.
    e: [Vec<f32>; 3],
    /// Lanes in use.
    n: usize,
    /// Per block: its first lane.
    off: Vec<u32>,
    /// Per block: 1 when its 4 pixels have a lane each, 0 when its 2 ends do.
    rough: Vec<u32>,
    /// Per smooth block: its smallest luma code and `1/(Y'max − Y'min)`
    /// (0 where they are equal, and for other blocks).
    lo: Vec<u16>,
    inv: Vec<f32>,
}

impl Packed {
    /// Room for a row of `blocks` blocks.
    pub(crate) fn new(blocks: usize) -> Self {
        let lanes = 4 * blocks + LANES;
        Self {
            codes: std::array::from_fn(|_| vec![0; lanes]),
            e: std::array::from_fn(|_| vec![0.0; lanes]),
            n: 0,
            off: vec![0; blocks],
            rough: vec![0; blocks],
            lo: vec![0; blocks],
            inv: vec![0.0; blocks],
        }
    }

    /// Pass 1 for blocks `0 .. nb` of block row `cy` (all interior).
    #[inline(always)]
    fn pack(&mut self, src: &YuvStrip<'_>, cy: usize, nb: usize) {
        let p = src.input;
        let w = p.width;
        let cw = w.div_ceil(2);
        let top = &p.y[2 * cy * w..][..2 * nb];
        let bottom = &p.y[(2 * cy + 1) * w..][..2 * nb];
        let (ur, vr) = (&p.u[cy * cw..][..nb], &p.v[cy * cw..][..nb]);
        self.n = 0;
        let mut j0 = 0;
        while j0 < nb {
            let m = (nb - j0).min(CHUNK);
            // The chunk's rows; a short last chunk repeats its first block.
            let (mut t, mut b) = ([0u16; 2 * CHUNK], [0u16; 2 * CHUNK]);
            let (mut u, mut v) = ([0u16; CHUNK], [0u16; CHUNK]);
            if m == CHUNK {
                t.copy_from_slice(&top[2 * j0..][..2 * CHUNK]);
                b.copy_from_slice(&bottom[2 * j0..][..2 * CHUNK]);
                u.copy_from_slice(&ur[j0..][..CHUNK]);
                v.copy_from_slice(&vr[j0..][..CHUNK]);
            } else {
                for k in 0..CHUNK {
                    let j = j0 + if k < m { k } else { 0 };
                    (t[2 * k], t[2 * k + 1]) = (top[2 * j], top[2 * j + 1]);
                    (b[2 * k], b[2 * k + 1]) = (bottom[2 * j], bottom[2 * j + 1]);
                    (u[k], v[k]) = (ur[j], vr[j]);
                }
            }
            let smooth = classify(src, &t, &b, &u, &v);
            // Each block's fields, branch-free over the chunk (they vectorise),
            // then its lanes at the running offset.
            let (mut lo, mut inv, mut rough) = ([0u16; CHUNK], [0f32; CHUNK], [0u32; CHUNK]);
            let mut ys = [[0u16; 4]; CHUNK];
            for k in 0..CHUNK {
                let q = [t[2 * k], t[2 * k + 1], b[2 * k], b[2 * k + 1]];
                let l = q[0].min(q[1]).min(q[2].min(q[3]));
                let h = q[0].max(q[1]).max(q[2].max(q[3]));
                let sm = smooth[k];
                lo[k] = if sm { l } else { 0 };
                let span = if sm { (h - l) as f32 } else { 0.0 };
                inv[k] = if span > 0.0 { 1.0 / span } else { 0.0 };
                rough[k] = (!sm) as u32;
                ys[k] = if sm { [l, h, l, h] } else { q };
            }
            self.lo[j0..j0 + m].copy_from_slice(&lo[..m]);
            self.inv[j0..j0 + m].copy_from_slice(&inv[..m]);
            self.rough[j0..j0 + m].copy_from_slice(&rough[..m]);
            let mut o = self.n;
            for k in 0..m {
                self.off[j0 + k] = o as u32;
                self.codes[0][o..o + 4].copy_from_slice(&ys[k]);
                self.codes[1][o..o + 4].copy_from_slice(&[u[k]; 4]);
                self.codes[2][o..o + 4].copy_from_slice(&[v[k]; 4]);
                o += 2 + 2 * rough[k] as usize;
            }
            self.n = o;
            j0 += m;
        }
    }

    /// Pass 2: the packed lanes' encoded R'G'B'.
    #[inline(always)]
    fn evaluate<B: Fn(&[[f32; LANES]; 3]) -> [[f32; LANES]; 3]>(
        &mut self,
        src: &YuvStrip<'_>,
        block: &B,
    ) {
        let oetf = Encoders::get().table_f(Encoding::Bt1886);
        let mut s = 0;
        while s < self.n {
            let c = |k: usize| -> &[u16; LANES] {
                self.codes[k][s..s + LANES].try_into().expect("a strip")
            };
            let px = src.decoder.decode_block_planar(c(0), c(1), c(2));
            let e = encode3(oetf, &block(&px));
            for k in 0..3 {
                self.e[k][s..s + LANES].copy_from_slice(&e[k]);
            }
            s += LANES;
        }
    }

    /// Pass 3 for the strip of blocks `bx0 ..` of block row `cy`: each
    /// pixel's encoded R'G'B', or `None` when a smooth block's ends are on
    /// different sides of a clip.
    #[inline(always)]
    fn strip(&self, src: &YuvStrip<'_>, cy: usize, bx0: usize) -> Option<[[f32; LANES]; 3]> {
        let p = src.input;
        let w = p.width;
        let top = &p.y[2 * cy * w + 2 * bx0..][..2 * BLOCKS];
        let bottom = &p.y[(2 * cy + 1) * w + 2 * bx0..][..2 * BLOCKS];
        let (off, rough) = (&self.off[bx0..][..BLOCKS], &self.rough[bx0..][..BLOCKS]);
        let (lo, inv) = (&self.lo[bx0..][..BLOCKS], &self.inv[bx0..][..BLOCKS]);
        let mut t = [0f32; LANES];
        for d in 0..4 {
            let row = if d < 2 { top } else { bottom };
            for b in 0..BLOCKS {
                t[lane(b, d)] = row[2 * b + (d & 1)].wrapping_sub(lo[b]) as f32 * inv[b];
            }
        }
        let base = off[0] as usize;
        let n_rough: u32 = rough.iter().sum();
        let mut ep = [[0f32; LANES]; 3];
        if n_rough == BLOCKS as u32 {
            // Every block's pixels, in order from `base`: its own lanes
            // (`e0 + 0·(e0 − e0)` is `e0`).
            for c in 0..3 {
                let e = &self.e[c][base..][..LANES];
                for b in 0..BLOCKS {
                    for d in 0..4 {
                        ep[c][lane(b, d)] = e[4 * b + d];
                    }
                }
            }
            return Some(ep);
        }
        let (mut e0, mut e1) = ([[0f32; BLOCKS]; 3], [[0f32; BLOCKS]; 3]);
        let mut agree = true;
        if n_rough == 0 {
            // Every block's two ends, in order from `base`.
            for c in 0..3 {
                let e = &self.e[c][base..][..2 * BLOCKS];
                for b in 0..BLOCKS {
                    (e0[c][b], e1[c][b]) = (e[2 * b], e[2 * b + 1]);
                    agree &= ends_agree(e0[c][b], e1[c][b]);
                }
            }
            for c in 0..3 {
                for d in 0..4 {
                    for b in 0..BLOCKS {
                        let i = lane(b, d);
                        ep[c][i] = (e1[c][b] - e0[c][b]).mul_add(t[i], e0[c][b]);
                    }
                }
            }
            return agree.then_some(ep);
        }
        // Mixed: a smooth block's ends are lanes `off` and `off + 1`; a
        // rough block's pixel `d` is lane `off + d` (both ends).
        let n = self.n.max(1);
        let es = [&self.e[0][..n], &self.e[1][..n], &self.e[2][..n]];
        for c in 0..3 {
            let e = es[c];
            for d in 0..4 {
                for b in 0..BLOCKS {
                    let i0 = (off[b] + d as u32 * rough[b]) as usize;
                    let i1 = i0 + (1 - rough[b]) as usize;
                    let (a, z) = (e[i0.min(n - 1)], e[i1.min(n - 1)]);
                    agree &= ends_agree(a, z);
                    let i = lane(b, d);
                    ep[c][i] = (z - a).mul_add(t[i], a);
                }
            }
        }
        agree.then_some(ep)
    }
}

/// Whether the encoded channel at a block's two ends is on the same side of
/// the encoder's clips: exactly 0 at both or at neither, exactly 1 at both or
/// at neither.
#[inline(always)]
fn ends_agree(e0: f32, e1: f32) -> bool {
    ((e0 <= 0.0) == (e1 <= 0.0)) & ((e0 >= 1.0) == (e1 >= 1.0))
}

/// Which of a chunk's blocks are smooth (rows `t` and `b` of its
/// [`CHUNK`] blocks, their chroma `u` and `v`): luma within the range and
/// each channel's light at the largest luma within [`INTERP_RATIO`] of that
/// at the smallest (near black a few codes span a large ratio of light,
/// PQ codes 68 and 76 are 7× apart, where the output is far from linear in
/// Y').
#[inline(always)]
fn classify(
    src: &YuvStrip<'_>,
    t: &[u16; 2 * CHUNK],
    b: &[u16; 2 * CHUNK],
    u: &[u16; CHUNK],
    v: &[u16; CHUNK],
) -> [bool; CHUNK] {
    let mut c = [[0u16; LANES]; 3];
    let mut smooth = [false; CHUNK];
    for k in 0..CHUNK {
        let q = [t[2 * k], t[2 * k + 1], b[2 * k], b[2 * k + 1]];
        let lo = q[0].min(q[1]).min(q[2].min(q[3]));
        let hi = q[0].max(q[1]).max(q[2].max(q[3]));
        smooth[k] = hi - lo <= src.pair_range;
        (c[0][k], c[0][CHUNK + k]) = (lo, hi);
        (c[1][k], c[1][CHUNK + k]) = (u[k], u[k]);
        (c[2][k], c[2][CHUNK + k]) = (v[k], v[k]);
    }
    let px = src.decoder.decode_block_planar(&c[0], &c[1], &c[2]);
    for ch in &px {
        for k in 0..CHUNK {
            smooth[k] &= ch[CHUNK + k] <= ch[k] * INTERP_RATIO;
        }
    }
    smooth
}

/// The interpolating pass's row loop: block rows `cy0 ..` (as many as
/// `u_out` holds) of 4:2:0 `src` into the given slices of the output planes
/// (luma rows `2·cy0 ..`); `block` computes a strip's display-linear RGB.
/// The same contract as [`super::yuv420::rows`].
#[inline(always)]
pub(crate) fn rows<B: Fn(&[[f32; LANES]; 3]) -> [[f32; LANES]; 3]>(
    src: &YuvStrip<'_>,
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
    // Interior blocks of a row: whole strips inside the picture.
    let nb = w / (2 * BLOCKS) * BLOCKS;
    let mut packed = Packed::new(nb);
    let mut out = Out::new(w, y_out, u_out, v_out);
    for r in 0..rows {
        let cy = cy0 + r;
        let mut bx0 = 0;
        if 2 * cy + 1 < h && nb > 0 {
            packed.pack(src, cy, nb);
            packed.evaluate(src, &block);
            while bx0 < nb {
                let e = match packed.strip(src, cy, bx0) {
                    Some(e) => e,
                    None => encode3(oetf, &block(&src.interior(cy, bx0))),
                };
                out.interior(&e, r, bx0);
                bx0 += BLOCKS;
            }
        }
        while bx0 < cw {
            let (px, valid) = src.edge(cy, bx0);
            out.edge(&encode3(oetf, &block(&px)), &valid, r, bx0);
            bx0 += BLOCKS;
        }
    }
}

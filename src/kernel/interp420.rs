//! The interpolating 4:2:0 pass, `fused-simd-interp` (issue 13;
//! docs/MODEL.md, "Interpolation within smooth blocks"): a smooth 2×2 block
//! is evaluated at its smallest and largest luma code only, and each of its
//! pixels' encoded R'G'B' is interpolated in Y' between the two.
//!
//! Each block qualifies on its own. A block row is read in groups of
//! [`GROUP`] blocks, whose ends fill one strip of lanes. The ends of the
//! smooth blocks and the pixels of the others are packed, in the row's
//! order, into two queues ([`Queues`]), which the model evaluates a full
//! strip of [`LANES`] lanes at a time; their results go to two streams of
//! the row, from which each output strip unpacks its blocks' values. The
//! packing and unpacking are AVX-512's compress and expand where the CPU
//! has them ([`Compact`]). Every lane of the model is computed on its own
//! (its per-strip shortcuts are exact per lane: `fast::block_planar`), so a
//! pixel's codes depend only on its own block's codes: not on where the
//! queues put it, on the threads, or on the instruction set.

// Lane loops index several arrays in lock step on purpose (they vectorise).
#![allow(clippy::needless_range_loop)]

use super::fast::LANES;
use super::yuv420::{BLOCKS, Out, Strip, YuvStrip, encode3, lane};
use crate::io::Chroma;
#[cfg(target_arch = "x86_64")]
use std::arch::x86_64 as arch;

/// Blocks per group: their `2 · GROUP` ends fill one strip of lanes.
pub(crate) const GROUP: usize = 2 * BLOCKS;

/// The luma-code range of a smooth block, in 10-bit codes (scaled to the
/// input's depth by [`interp_range`]).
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

/// One group of [`GROUP`] interior blocks, read for the queues.
pub(crate) struct Group {
    /// Bit `j`: block `j` is interpolated. Its luma range is within the
    /// pass's range, and every channel's light at its larger end is within
    /// [`INTERP_RATIO`] of the smaller end's.
    pub(crate) smooth: u16,
    /// Linear RGB of the end lanes (read where `smooth` is not 0): lane
    /// `j < GROUP` is block `j` at its smallest luma code, lane `GROUP + j`
    /// at its largest (the block's chroma codes at both).
    pub(crate) px: [[f32; LANES]; 3],
    /// Each pixel's place between its block's ends, `(Y' − Y'min)/(Y'max −
    /// Y'min)` (0 where they are equal), per strip `s` of the group in the
    /// strips' lane order: pixel `d = 2·dy + dx` of block `s·BLOCKS + b` at
    /// `t[s][lane(b, d)]`.
    pub(crate) t: [[f32; LANES]; 2],
    /// The blocks' codes: luma of pixel `d` of block `j` at `y[d][j]`,
    /// chroma at `u[j]`, `v[j]`.
    pub(crate) y: [[u32; GROUP]; 4],
    pub(crate) u: [u32; GROUP],
    pub(crate) v: [u32; GROUP],
}

impl YuvStrip<'_> {
    /// Blocks `bx0 .. bx0 + GROUP` of block row `cy` (all inside the
    /// picture; 4:2:0 only), with smooth blocks' luma range within `range`.
    #[inline(always)]
    pub(crate) fn group(&self, cy: usize, bx0: usize, range: u16) -> Group {
        let p = self.input;
        let w = p.width;
        let cw = w.div_ceil(2);
        let top = &p.y[2 * cy * w + 2 * bx0..][..2 * GROUP];
        let bottom = &p.y[(2 * cy + 1) * w + 2 * bx0..][..2 * GROUP];
        let u = &p.u[cy * cw + bx0..][..GROUP];
        let v = &p.v[cy * cw + bx0..][..GROUP];
        let mut g = Group {
            smooth: 0,
            px: [[0.0; LANES]; 3],
            t: [[0.0; LANES]; 2],
            y: [[0; GROUP]; 4],
            u: [0; GROUP],
            v: [0; GROUP],
        };
        // Lane masks are u32 lanes (all ones or 0) throughout, so that
        // every loop is one vector op per step (bool lanes were scalarised).
        let (mut lo, mut hi, mut ok) = ([0u16; GROUP], [0u16; GROUP], [0u32; GROUP]);
        for j in 0..GROUP {
            let (a, b) = (top[2 * j], top[2 * j + 1]);
            let (c, d) = (bottom[2 * j], bottom[2 * j + 1]);
            lo[j] = a.min(b).min(c.min(d));
            hi[j] = a.max(b).max(c.max(d));
            ok[j] = if hi[j] - lo[j] <= range { u32::MAX } else { 0 };
        }
        for j in 0..GROUP {
            g.y[0][j] = top[2 * j] as u32;
            g.y[1][j] = top[2 * j + 1] as u32;
            g.y[2][j] = bottom[2 * j] as u32;
            g.y[3][j] = bottom[2 * j + 1] as u32;
            (g.u[j], g.v[j]) = (u[j] as u32, v[j] as u32);
        }
        let mut any = 0;
        for j in 0..GROUP {
            any |= ok[j];
        }
        if any == 0 {
            return g;
        }
        let mut c = [[0u16; LANES]; 3];
        for j in 0..GROUP {
            (c[0][j], c[0][GROUP + j]) = (lo[j], hi[j]);
            (c[1][j], c[1][GROUP + j]) = (u[j], u[j]);
            (c[2][j], c[2][GROUP + j]) = (v[j], v[j]);
        }
        g.px = self.decoder.decode_block_planar(&c[0], &c[1], &c[2]);
        // Near black a few codes span a large ratio of light (PQ: codes 68
        // and 76 are 7× apart), where the output is far from linear in Y':
        // every channel's light must be within INTERP_RATIO at the two ends.
        // (Lanes outermost, as in `ends_agree`.)
        let px = &g.px;
        for j in 0..GROUP {
            let close = (px[0][GROUP + j] <= px[0][j] * INTERP_RATIO)
                & (px[1][GROUP + j] <= px[1][j] * INTERP_RATIO)
                & (px[2][GROUP + j] <= px[2][j] * INTERP_RATIO);
            ok[j] &= if close { u32::MAX } else { 0 };
        }
        let mut inv = [0f32; GROUP];
        for j in 0..GROUP {
            let range = hi[j] - lo[j];
            inv[j] = if range > 0 { 1.0 / range as f32 } else { 0.0 };
        }
        // Per pixel of the group, one statement per pixel of the block (a
        // loop over `d` inside was vectorised across `d`, by gathers and
        // scatters); then in the strips' lane order (the eight lanes of a
        // pixel `d` are contiguous in both).
        let mut t = [[0f32; GROUP]; 4];
        for j in 0..GROUP {
            let l = lo[j] as i32;
            t[0][j] = (top[2 * j] as i32 - l) as f32 * inv[j];
            t[1][j] = (top[2 * j + 1] as i32 - l) as f32 * inv[j];
            t[2][j] = (bottom[2 * j] as i32 - l) as f32 * inv[j];
            t[3][j] = (bottom[2 * j + 1] as i32 - l) as f32 * inv[j];
        }
        for s in 0..2 {
            for d in 0..4 {
                g.t[s][lane(0, d)..][..BLOCKS].copy_from_slice(&t[d][s * BLOCKS..][..BLOCKS]);
            }
        }
        g.smooth = mask16(&ok);
        g
    }
}

/// Bit `j` set where lane `j` of the mask `b` is (all ones or 0).
#[inline(always)]
fn mask16(b: &[u32; GROUP]) -> u16 {
    let mut m = 0u16;
    for j in 0..GROUP {
        m |= ((b[j] >> 31) as u16) << j;
    }
    m
}

/// Packing and unpacking of lanes: the values of the lanes whose mask bit
/// is set, moved to the front in order ([`Self::compress`]; the lanes past
/// the packed ones are unspecified), and an output strip's channel
/// unpacked from the streams ([`Self::compose`], every lane specified).
/// Every implementation gives the same values.
pub(crate) trait Compact: Copy {
    fn compress(v: &[u32; GROUP], m: u16) -> [u32; GROUP];
    /// One channel of an output strip: lane `lane(b, d)` is, where bit `b`
    /// of `m` is set, `lo[k] + (hi[k] − lo[k])·t[lane]` (one fused
    /// multiply-add) with `k` the number of set bits below `b`; elsewhere
    /// `px[d][k']` with `k'` the number of unset bits below `b`.
    fn compose(
        lo: &[f32; BLOCKS],
        hi: &[f32; BLOCKS],
        px: [&[f32; BLOCKS]; 4],
        t: &[f32; LANES],
        m: u8,
    ) -> [f32; LANES];
}

/// `v` expanded by `m` by a lane loop.
#[inline(always)]
fn expand_scalar(v: &[u32; BLOCKS], m: u8) -> [u32; BLOCKS] {
    let (mut o, mut n) = ([0u32; BLOCKS], 0);
    for b in 0..BLOCKS {
        o[b] = v[n];
        n += ((m >> b) & 1) as usize;
        n = n.min(BLOCKS - 1);
    }
    o
}

/// [`Compact`] by lane loops (any CPU).
#[derive(Clone, Copy)]
pub(crate) struct Scalar;

impl Compact for Scalar {
    #[inline(always)]
    fn compress(v: &[u32; GROUP], m: u16) -> [u32; GROUP] {
        let (mut o, mut n) = ([0u32; GROUP], 0);
        for j in 0..GROUP {
            o[n] = v[j];
            n += ((m >> j) & 1) as usize;
            n = n.min(GROUP - 1);
        }
        o
    }

    #[inline(always)]
    fn compose(
        lo: &[f32; BLOCKS],
        hi: &[f32; BLOCKS],
        px: [&[f32; BLOCKS]; 4],
        t: &[f32; LANES],
        m: u8,
    ) -> [f32; LANES] {
        let bits = |v: &[f32; BLOCKS]| {
            let mut o = [0u32; BLOCKS];
            for b in 0..BLOCKS {
                o[b] = v[b].to_bits();
            }
            o
        };
        let (lo, hi) = (expand_scalar(&bits(lo), m), expand_scalar(&bits(hi), m));
        let mut o = [0f32; LANES];
        for d in 0..4 {
            let p = expand_scalar(&bits(px[d]), !m);
            for b in 0..BLOCKS {
                let i = lane(b, d);
                o[i] = if (m >> b) & 1 == 1 {
                    let (e0, e1) = (f32::from_bits(lo[b]), f32::from_bits(hi[b]));
                    (e1 - e0).mul_add(t[i], e0)
                } else {
                    f32::from_bits(p[b])
                };
            }
        }
        o
    }
}

/// [`Compact`] by AVX-512's `vpcompressd` and `vexpandps`. Only for code
/// compiled with AVX-512F, VL and DQ (the caller's target features).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Avx512;

#[cfg(target_arch = "x86_64")]
impl Compact for Avx512 {
    #[inline(always)]
    fn compress(v: &[u32; GROUP], m: u16) -> [u32; GROUP] {
        let mut o = [0u32; GROUP];
        // SAFETY: `Avx512` is used only in functions compiled for (and run
        // on a CPU with) AVX-512F; both pointers are 16 `u32`s.
        unsafe {
            let x = arch::_mm512_loadu_si512(v.as_ptr().cast());
            let c = arch::_mm512_maskz_compress_epi32(m, x);
            arch::_mm512_storeu_si512(o.as_mut_ptr().cast(), c);
        }
        o
    }

    #[inline(always)]
    fn compose(
        lo: &[f32; BLOCKS],
        hi: &[f32; BLOCKS],
        px: [&[f32; BLOCKS]; 4],
        t: &[f32; LANES],
        m: u8,
    ) -> [f32; LANES] {
        let mut o = [0f32; LANES];
        // SAFETY: as above, with AVX-512VL and DQ; every pointer is to as
        // many `f32`s as its load or store takes.
        unsafe {
            let ld8 = |v: &[f32; BLOCKS]| {
                arch::_mm256_maskz_expand_ps(m, arch::_mm256_loadu_ps(v.as_ptr()))
            };
            let both = |a, b| arch::_mm512_insertf32x8::<1>(arch::_mm512_castps256_ps512(a), b);
            let (l, h) = (ld8(lo), ld8(hi));
            let (lo16, hi16) = (both(l, l), both(h, h));
            let slope = arch::_mm512_sub_ps(hi16, lo16);
            let m16 = m as u16 | ((m as u16) << 8);
            for half in 0..2 {
                let pd = |d: usize| {
                    arch::_mm256_maskz_expand_ps(!m, arch::_mm256_loadu_ps(px[d].as_ptr()))
                };
                let p16 = both(pd(2 * half), pd(2 * half + 1));
                let t16 = arch::_mm512_loadu_ps(t.as_ptr().add(GROUP * half));
                let interp = arch::_mm512_fmadd_ps(slope, t16, lo16);
                let v = arch::_mm512_mask_blend_ps(m16, p16, interp);
                arch::_mm512_storeu_ps(o.as_mut_ptr().add(GROUP * half), v);
            }
        }
        o
    }
}

/// `GROUP` values from `v[at ..]`, as bits.
#[inline(always)]
fn bits16(v: &[f32], at: usize) -> [u32; GROUP] {
    let s: &[f32; GROUP] = v[at..at + GROUP].try_into().expect("GROUP values");
    let mut o = [0u32; GROUP];
    for j in 0..GROUP {
        o[j] = s[j].to_bits();
    }
    o
}

/// The `f32`s of `GROUP` bit patterns.
#[inline(always)]
fn floats16(v: &[u32; GROUP]) -> [f32; GROUP] {
    let mut o = [0f32; GROUP];
    for j in 0..GROUP {
        o[j] = f32::from_bits(v[j]);
    }
    o
}

/// Stores `n ≤ GROUP` packed values at `v[at ..]` (all `GROUP` are
/// written: the slice has room).
#[inline(always)]
fn put_bits<T: Copy>(v: &mut [T], at: usize, x: &[T; GROUP]) {
    v[at..at + GROUP].copy_from_slice(x);
}

/// The [`BLOCKS`] values of a row array from `at` (one bounds check, so
/// that the loops over them vectorise).
#[inline(always)]
fn strip_of<T>(v: &[T], at: usize) -> &[T; BLOCKS] {
    v[at..at + BLOCKS].try_into().expect("BLOCKS values")
}

/// Whether a block's encoded ends (lanes `j` and `GROUP + j` of `e`) are
/// on the same side of the encoder's clips in every channel: exactly 0 at
/// both or at neither, exactly 1 at both or at neither. A block whose ends
/// differ may cross a clip or the gamut mapping's boundary (which puts a
/// channel at 0 or 1), where the output is not smooth in Y'.
#[inline(always)]
fn ends_agree(e: &[[f32; LANES]; 3]) -> u16 {
    // The lanes outermost, one statement per channel (a loop over the
    // channels inside was vectorised across the three, by gathers).
    let differ = |a: f32, b: f32| ((a <= 0.0) != (b <= 0.0)) | ((a >= 1.0) != (b >= 1.0));
    let mut ok = [0u32; GROUP];
    for j in 0..GROUP {
        let d = differ(e[0][j], e[0][GROUP + j])
            | differ(e[1][j], e[1][GROUP + j])
            | differ(e[2][j], e[2][GROUP + j]);
        ok[j] = if d { 0 } else { u32::MAX };
    }
    mask16(&ok)
}

/// The two queues of a block row, in the row's order: the ends of smooth
/// blocks (linear RGB: the low ends in `lo`, the high ends in `hi`),
/// and the codes of the pixels of the other blocks (luma of pixel `d` in
/// `y[d]`). Each holds up to one group more than one evaluation takes.
struct Queues {
    lo: [[f32; 2 * GROUP]; 3],
    hi: [[f32; 2 * GROUP]; 3],
    /// The block of each queued end.
    at: [u32; 2 * GROUP],
    n_ends: usize,
    y: [[u32; BLOCKS + GROUP]; 4],
    u: [u32; BLOCKS + GROUP],
    v: [u32; BLOCKS + GROUP],
    n_codes: usize,
}

/// One block row's results, in the queues' order: the encoded R'G'B' of
/// the smooth blocks' ends (`lo[c]`, `hi[c]`), and of the other blocks'
/// pixels (`px[4·c + d]`), each a stream with a group's room at its end.
struct Streams {
    lo: [Vec<f32>; 3],
    hi: [Vec<f32>; 3],
    n_ends: usize,
    px: [Vec<f32>; 12],
    n_px: usize,
    /// The blocks whose ends failed the clip test (evaluated pixel by
    /// pixel at the row's end, in `fixed`).
    refused: Vec<usize>,
    fixed: Vec<[[f32; 4]; 3]>,
}

/// What the row loop's steps share. Its steps are methods, not closures:
/// inlined into an instruction set's variant, a closure's body is compiled
/// without its target features (software `fmaf`, no AVX).
struct Pass<'a, 's, B, C> {
    src: &'a YuvStrip<'s>,
    block: B,
    oetf: &'a super::oetf::OetfF,
    compact: std::marker::PhantomData<C>,
}

impl<B: Fn(&[[f32; LANES]; 3]) -> [[f32; LANES]; 3], C: Compact> Pass<'_, '_, B, C> {
    /// Queues a group: its smooth blocks' ends and the other blocks'
    /// pixels, evaluating each queue while it holds a full strip of lanes.
    #[inline(always)]
    fn push(&self, q: &mut Queues, st: &mut Streams, g: &Group, bx0: usize) {
        let m = g.smooth;
        if m != 0 {
            let n = q.n_ends;
            for c in 0..3 {
                let v = C::compress(&bits16(&g.px[c], 0), m);
                put_bits(&mut q.lo[c], n, &floats16(&v));
                let v = C::compress(&bits16(&g.px[c], GROUP), m);
                put_bits(&mut q.hi[c], n, &floats16(&v));
            }
            let mut at = [0u32; GROUP];
            for j in 0..GROUP {
                at[j] = (bx0 + j) as u32;
            }
            put_bits(&mut q.at, n, &C::compress(&at, m));
            q.n_ends += m.count_ones() as usize;
            if q.n_ends >= GROUP {
                self.eval_ends(q, st);
            }
        }
        let m = !m;
        if m != 0 {
            let n = q.n_codes;
            for d in 0..4 {
                put_bits(&mut q.y[d], n, &C::compress(&g.y[d], m));
            }
            put_bits(&mut q.u, n, &C::compress(&g.u, m));
            put_bits(&mut q.v, n, &C::compress(&g.v, m));
            q.n_codes += m.count_ones() as usize;
            while q.n_codes >= BLOCKS {
                self.eval_codes(q, st);
            }
        }
    }

    /// Evaluates the first (up to) `GROUP` queued ends into the streams.
    #[inline(always)]
    fn eval_ends(&self, q: &mut Queues, st: &mut Streams) {
        let n = q.n_ends.min(GROUP);
        let mut px = [[0f32; LANES]; 3];
        for c in 0..3 {
            px[c][..GROUP].copy_from_slice(&q.lo[c][..GROUP]);
            px[c][GROUP..].copy_from_slice(&q.hi[c][..GROUP]);
        }
        let e = encode3(self.oetf, &(self.block)(&px));
        let s = st.n_ends;
        for c in 0..3 {
            st.lo[c][s..s + GROUP].copy_from_slice(&e[c][..GROUP]);
            st.hi[c][s..s + GROUP].copy_from_slice(&e[c][GROUP..]);
        }
        let bad = !ends_agree(&e) & ((1u32 << n) - 1) as u16;
        if bad != 0 {
            for j in 0..n {
                if (bad >> j) & 1 == 1 {
                    st.refused.push(q.at[j] as usize);
                }
            }
        }
        st.n_ends += n;
        q.n_ends -= n;
        for c in 0..3 {
            q.lo[c].copy_within(GROUP.., 0);
            q.hi[c].copy_within(GROUP.., 0);
        }
        q.at.copy_within(GROUP.., 0);
    }

    /// Evaluates the first (up to) `BLOCKS` queued blocks' pixels into the
    /// streams.
    #[inline(always)]
    fn eval_codes(&self, q: &mut Queues, st: &mut Streams) {
        let n = q.n_codes.min(BLOCKS);
        let mut c = [[0u16; LANES]; 3];
        for d in 0..4 {
            for k in 0..BLOCKS {
                let i = lane(k, d);
                (c[0][i], c[1][i], c[2][i]) = (q.y[d][k] as u16, q.u[k] as u16, q.v[k] as u16);
            }
        }
        let lin = self.src.decoder.decode_block_planar(&c[0], &c[1], &c[2]);
        let e = encode3(self.oetf, &(self.block)(&lin));
        let s = st.n_px;
        for ch in 0..3 {
            for d in 0..4 {
                st.px[4 * ch + d][s..s + BLOCKS].copy_from_slice(&e[ch][d * BLOCKS..][..BLOCKS]);
            }
        }
        st.n_px += n;
        q.n_codes -= n;
        for d in 0..4 {
            q.y[d].copy_within(BLOCKS.., 0);
        }
        q.u.copy_within(BLOCKS.., 0);
        q.v.copy_within(BLOCKS.., 0);
    }

    /// Evaluates the refused blocks pixel by pixel (rare: ends on two sides
    /// of a clip).
    fn eval_refused(&self, st: &mut Streams, cy: usize) {
        st.fixed.clear();
        for chunk in st.refused.chunks(BLOCKS) {
            let p = self.src.input;
            let (w, cw) = (p.width, p.width.div_ceil(2));
            let mut c = [[512u16; LANES]; 3];
            for (k, &bx) in chunk.iter().enumerate() {
                let (t, b) = (2 * cy * w + 2 * bx, (2 * cy + 1) * w + 2 * bx);
                let q = [p.y[t], p.y[t + 1], p.y[b], p.y[b + 1]];
                for d in 0..4 {
                    let i = lane(k, d);
                    (c[0][i], c[1][i], c[2][i]) = (q[d], p.u[cy * cw + bx], p.v[cy * cw + bx]);
                }
            }
            let lin = self.src.decoder.decode_block_planar(&c[0], &c[1], &c[2]);
            let e = encode3(self.oetf, &(self.block)(&lin));
            for k in 0..chunk.len() {
                let mut f = [[0f32; 4]; 3];
                for ch in 0..3 {
                    for d in 0..4 {
                        f[ch][d] = e[ch][lane(k, d)];
                    }
                }
                st.fixed.push(f);
            }
        }
    }
}

/// Channel `c` of the output strip whose blocks' values start at `se` in
/// the ends' streams and at `sp` in the pixels' ([`Compact::compose`]).
#[inline(always)]
fn compose_channel<C: Compact>(
    st: &Streams,
    c: usize,
    se: usize,
    sp: usize,
    t: &[f32; LANES],
    m: u8,
) -> [f32; LANES] {
    let px = [
        strip_of(&st.px[4 * c], sp),
        strip_of(&st.px[4 * c + 1], sp),
        strip_of(&st.px[4 * c + 2], sp),
        strip_of(&st.px[4 * c + 3], sp),
    ];
    C::compose(strip_of(&st.lo[c], se), strip_of(&st.hi[c], se), px, t, m)
}

/// The row loop of the interpolating pass over a 4:2:0 source (see the
/// module docs), in place of [`super::yuv420::rows`]: block rows `cy0 ..`
/// (as many as `u_out` holds) into the given slices of the output planes;
/// `block` computes a strip's display-linear RGB; `range` is the smooth
/// blocks' luma range in the input's codes ([`interp_range`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn rows<C: Compact, B: Fn(&[[f32; LANES]; 3]) -> [[f32; LANES]; 3]>(
    _compact: C,
    src: &YuvStrip<'_>,
    block: B,
    range: u16,
    cy0: usize,
    y_out: &mut [u8],
    u_out: &mut [u8],
    v_out: &mut [u8],
) {
    debug_assert_eq!(src.input.chroma, Chroma::Cs420);
    let (w, h) = src.size();
    let cw = w.div_ceil(2);
    let rows = u_out.len() / cw.max(1);
    let oetf = super::fast::Encoders::get().table_f(crate::model::Encoding::Bt1886);
    let mut out = Out {
        w,
        y: y_out,
        u: u_out,
        v: v_out,
    };
    // Blocks in whole groups, and in whole strips, of an interior row.
    let groups = (w / 2) / GROUP * GROUP;
    let strips = (w / 2) / BLOCKS * BLOCKS;
    let room = groups + GROUP;
    let mut st = Streams {
        lo: std::array::from_fn(|_| vec![0.0; room]),
        hi: std::array::from_fn(|_| vec![0.0; room]),
        n_ends: 0,
        px: std::array::from_fn(|_| vec![0.0; room]),
        n_px: 0,
        refused: Vec::new(),
        fixed: Vec::new(),
    };
    let mut q = Queues {
        lo: [[0.0; 2 * GROUP]; 3],
        hi: [[0.0; 2 * GROUP]; 3],
        at: [0; 2 * GROUP],
        n_ends: 0,
        // Mid-grey codes: any valid input would do.
        y: [[512; BLOCKS + GROUP]; 4],
        u: [512; BLOCKS + GROUP],
        v: [512; BLOCKS + GROUP],
        n_codes: 0,
    };
    let mut smooth = vec![0u16; groups / GROUP];
    // Each interior strip's t (`Group::t`), strip after strip.
    let mut t = vec![0f32; 4 * groups];
    let pass: Pass<'_, '_, B, C> = Pass {
        src,
        block,
        oetf,
        compact: std::marker::PhantomData,
    };
    for r in 0..rows {
        let cy = cy0 + r;
        if 2 * cy + 1 >= h {
            // The bottom row of an odd height: edge strips only.
            let mut bx0 = 0;
            while bx0 < cw {
                let (px, valid) = pass.src.edge(cy, bx0);
                out.edge(&encode3(oetf, &(pass.block)(&px)), &valid, r, bx0);
                bx0 += BLOCKS;
            }
            continue;
        }
        (st.n_ends, st.n_px) = (0, 0);
        st.refused.clear();
        for (gi, bx0) in (0..groups).step_by(GROUP).enumerate() {
            let g = pass.src.group(cy, bx0, range);
            smooth[gi] = g.smooth;
            if g.smooth != 0 {
                t[4 * bx0..][..2 * LANES].copy_from_slice(g.t.as_flattened());
            }
            pass.push(&mut q, &mut st, &g, bx0);
        }
        if q.n_ends > 0 {
            pass.eval_ends(&mut q, &mut st);
        }
        if q.n_codes > 0 {
            pass.eval_codes(&mut q, &mut st);
        }
        if !st.refused.is_empty() {
            pass.eval_refused(&mut st, cy);
        }
        let (mut se, mut sp, mut fi) = (0usize, 0usize, 0usize);
        for bx0 in (0..groups).step_by(BLOCKS) {
            let m = (smooth[bx0 / GROUP] >> (bx0 % GROUP)) as u8;
            let ts: &[f32; LANES] = t[4 * bx0..][..LANES].try_into().expect("a strip");
            let mut e = [
                compose_channel::<C>(&st, 0, se, sp, ts, m),
                compose_channel::<C>(&st, 1, se, sp, ts, m),
                compose_channel::<C>(&st, 2, se, sp, ts, m),
            ];
            se += m.count_ones() as usize;
            sp += (!m).count_ones() as usize;
            while fi < st.refused.len() && st.refused[fi] < bx0 + BLOCKS {
                let b = st.refused[fi] - bx0;
                for c in 0..3 {
                    for d in 0..4 {
                        e[c][lane(b, d)] = st.fixed[fi][c][d];
                    }
                }
                fi += 1;
            }
            out.interior(&e, r, bx0);
        }
        // A whole strip past the last group, then the strip on the right
        // edge, pixel by pixel.
        let mut bx0 = groups;
        while bx0 < strips {
            out.interior(
                &encode3(oetf, &(pass.block)(&pass.src.interior(cy, bx0))),
                r,
                bx0,
            );
            bx0 += BLOCKS;
        }
        while bx0 < cw {
            let (px, valid) = pass.src.edge(cy, bx0);
            out.edge(&encode3(oetf, &(pass.block)(&px)), &valid, r, bx0);
            bx0 += BLOCKS;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::YuvPlanes;
    use crate::kernel::decode::Decoder;

    fn planes(y: Vec<u16>, w: usize, h: usize) -> YuvPlanes {
        let (cw, ch) = Chroma::Cs420.plane_size(w, h);
        YuvPlanes {
            signal: crate::kernel::yuv::hdr10_signal(),
            chroma: Chroma::Cs420,
            width: w,
            height: h,
            y: y.into(),
            u: vec![480; cw * ch].into(),
            v: vec![530; cw * ch].into(),
        }
    }

    /// `group` marks each block on its own: a block whose luma codes span
    /// more than the range, or whose ends' light is too far apart near
    /// black, is left out without its neighbours; each pixel's t is its
    /// place between its block's ends, in the strips' lane order; the ends
    /// are the decoded smallest and largest codes.
    #[test]
    fn group_marks_each_block_on_its_own() {
        let (w, h) = (2 * GROUP, 2);
        // Block j spans j mod 9 codes (pixels 1 and 2 of the block at the top).
        let luma = |x: usize, row: usize, base: u16| {
            let b = (x / 2) as u16;
            base + (b % 9) * ((x % 2 + row) % 2) as u16
        };
        let plane = |base| {
            (0..w * h)
                .map(|i| luma(i % w, i / w, base))
                .collect::<Vec<_>>()
        };
        let p = planes(plane(500), w, h);
        let decoder = Decoder::new(p.signal);
        let strip = YuvStrip {
            decoder: &decoder,
            input: &p,
        };
        let g = strip.group(0, 0, 8);
        assert_eq!(g.smooth, u16::MAX, "every block within 8 codes");
        for s in 0..2 {
            for i in 0..LANES {
                let (b, d) = (i % BLOCKS, i / BLOCKS);
                let j = s * BLOCKS + b;
                let (x, row) = (2 * j + (d & 1), d >> 1);
                let span = (j % 9) as f32;
                let want = if span > 0.0 {
                    (luma(x, row, 500) - 500) as f32 / span
                } else {
                    0.0
                };
                assert_eq!(g.t[s][i], want, "strip {s} lane {i}");
                assert_eq!(g.y[d][j], luma(x, row, 500) as u32);
            }
        }
        let (lo, hi) = (
            decoder.decode([500, 480, 530]),
            decoder.decode([508, 480, 530]),
        );
        for c in 0..3 {
            assert_eq!(g.px[c][8], lo[c]);
            assert_eq!(g.px[c][GROUP + 8], hi[c]);
        }
        // Block 8 spans 8 codes: a range of 7 leaves out that block only.
        assert_eq!(strip.group(0, 0, 7).smooth, !(1 << 8));
        assert_eq!(strip.group(0, 0, 0).smooth, 1 | (1 << 9));
        // Near black, a few codes are far more than 25 % of light apart:
        // only the flat blocks (0 and 9) qualify.
        let dark = planes(plane(70), w, h);
        let strip = YuvStrip {
            decoder: &decoder,
            input: &dark,
        };
        assert_eq!(strip.group(0, 0, 8).smooth, 1 | (1 << 9));
    }

    /// The two [`Compact`] implementations move the same values: the
    /// packed lanes of `compress`, and every lane of `compose` (pseudo-random
    /// values and masks, including all and none).
    #[test]
    fn compact_implementations_agree() {
        #[cfg(target_arch = "x86_64")]
        {
            if !(std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("avx512dq"))
            {
                eprintln!("no AVX-512 here: nothing to compare");
                return;
            }
            let mut s: u64 = 11;
            let mut next = || {
                s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                (s >> 33) as u32
            };
            for round in 0..2000 {
                let m16 = match round {
                    0 => 0,
                    1 => u16::MAX,
                    _ => next() as u16,
                };
                let v: [u32; GROUP] = std::array::from_fn(|_| next());
                let (a, b) = (Scalar::compress(&v, m16), Avx512::compress(&v, m16));
                let n = m16.count_ones() as usize;
                assert_eq!(a[..n], b[..n], "compress, mask {m16:#06x}");
                let packed: Vec<u32> = (0..GROUP)
                    .filter(|j| (m16 >> j) & 1 == 1)
                    .map(|j| v[j])
                    .collect();
                assert_eq!(a[..n], packed[..]);
                let m = m16 as u8;
                let mut f = || (next() % 2000) as f32 / 1000.0 - 0.5;
                let lo: [f32; BLOCKS] = std::array::from_fn(|_| f());
                let hi: [f32; BLOCKS] = std::array::from_fn(|_| f());
                let px: [[f32; BLOCKS]; 4] = std::array::from_fn(|_| std::array::from_fn(|_| f()));
                let t: [f32; LANES] = std::array::from_fn(|_| (next() % 1000) as f32 / 999.0);
                let refs = [&px[0], &px[1], &px[2], &px[3]];
                let (x, y) = (
                    Scalar::compose(&lo, &hi, refs, &t, m),
                    Avx512::compose(&lo, &hi, refs, &t, m),
                );
                assert_eq!(
                    x.map(f32::to_bits),
                    y.map(f32::to_bits),
                    "compose, mask {m:#04x}"
                );
                // The first smooth block takes the first ends; the first
                // other block the first pixels.
                if m & 1 == 1 {
                    assert_eq!(x[0], (hi[0] - lo[0]).mul_add(t[0], lo[0]));
                } else {
                    assert_eq!(x[lane(0, 3)], px[3][0]);
                }
            }
        }
    }
}

//! Per-frame 3-D lookup tables for the fused video path (the `lut3d`
//! strategy): the **whole** chain of one frame — decode (S0 input), the
//! tone mapping S1–S21 and the output encoding S22 to BT.1886 BT.709
//! Y'CbCr — tabulated once per frame over the decoded signal's own code
//! domain, and interpolated per pixel.
//!
//! **Domain.** The non-linear R'G'B' of the input (for HDR10: PQ-coded
//! BT.2020, from the codes by the signal's matrix and range, clamped to
//! [0, 1] as the PQ decode clamps), the same axis for the three channels so
//! that greys lie on the cube's main diagonal (an edge of every
//! tetrahedron). The axis is uniform in [`slog2`]`(E + c)`, a smooth log of
//! the signal plus a per-frame offset `c` (half the signal of the eye's
//! adaptation luminance A_cone, [`signal_offset`]): logarithmic below the
//! adaptation level, nearly uniform above it. A uniform grid in the codes
//! themselves was measured first and fails in dark states (PQ is uniform for
//! a display-adapted eye, not for one adapted to 0.01 cd/m²); see
//! `docs/PERFORMANCE.md`. Cells whose nodes are too curved (CIELAB second
//! differences above [`Lut3dShape::curv`]) are evaluated directly.
//!
//! **Range.** Each node holds the output in 8-bit code units, before
//! rounding: `16 + 219·Y'`, `128 + 224·Cb`, `128 + 224·Cr` (BT.709 matrix on
//! the BT.1886-encoded display RGB, as [`super::yuv::reference_yuv420`]
//! defines it). These are linear in the encoded output, so the 2×2 chroma
//! mean of the reference (mean of the unquantised Cb, Cr) is the mean of the
//! interpolated values.
//!
//! **Build** (every frame, from the frame's parameters only — never from
//! earlier frames): nodes decoded by [`DecodeTable`] (or the
//! `f64` reference decode for HLG, whose OOTF mixes the channels — a 3-D
//! table does not care), tone-mapped by the `simd` strategy
//! ([`super::fast::block_linear`] with [`super::fast::Direct`]; L_d within
//! 2·10⁻⁴) or by the `f64` reference ([`NodeEval::Reference`]), encoded
//! with the BT.1886 table. Nodes are independent, so building on several
//! threads gives the same bits.
//!
//! **Interpolation**: tetrahedral (4 nodes per pixel, the six tetrahedra
//! around the cell's main diagonal) or trilinear (8 nodes, stored in pairs
//! along R' so that a pixel loads 4 cells). Errors against the reference are
//! measured in `tests/kernels.rs` and `adaptone bench` (docs/PERFORMANCE.md).

// Lane loops index several arrays in lock step on purpose (they vectorise).
#![allow(clippy::needless_range_loop)]

use super::decode::CodeNorm as Norm;
use super::decode::{DecodeTable, Decoder};
use super::fast::{self, Consts, Direct, Encoders, LANES};
use crate::colour::mat3_vec;
use crate::colour::ycbcr::{Signal, YuvMatrix};
use crate::io::PixelSpace;
use crate::model::{Encoding, FrameParams, output, reference_display_linear};

/// How a cell is interpolated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Interp {
    /// 4 nodes: the tetrahedron of the cell that holds the pixel (Sakamoto).
    Tetrahedral,
    /// 8 nodes: the cell's corners.
    Trilinear,
}

/// How the nodes of a table are evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum NodeEval {
    /// The `simd` strategy's `f32` evaluation (fast; L_d within 2·10⁻⁴).
    Simd,
    /// The `f64` reference (about 7× slower to build).
    Reference,
}

/// Geometry of a 3-D table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Lut3dShape {
    /// Nodes along each axis, 2…257.
    pub n: u16,
    pub interp: Interp,
    /// Cells any of whose corners has a second difference (along any axis,
    /// any CIELAB component of the output) above `curv` are not
    /// interpolated: their pixels are evaluated directly (`simd`). Linear
    /// interpolation errs by about an eighth of the second difference per
    /// axis, and the model has cliffs no grid resolves (the rod-ratio
    /// dependence of S15 in dark states), so this bounds the table's own
    /// error where it matters. `u16::MAX`: interpolate everywhere.
    pub curv: u16,
}

/// Default curvature limit of [`Lut3dShape::new`] (CIELAB units).
pub const DEFAULT_CURV: u16 = 8;

impl Lut3dShape {
    pub const fn new(n: u16, interp: Interp) -> Self {
        Lut3dShape {
            n,
            interp,
            curv: DEFAULT_CURV,
        }
    }

    pub const fn with_curv(self, curv: u16) -> Self {
        Lut3dShape { curv, ..self }
    }

    fn clamped(self) -> Self {
        Lut3dShape {
            n: self.n.clamp(2, 257),
            ..self
        }
    }

    pub fn nodes(&self) -> usize {
        (self.clamped().n as usize).pow(3)
    }

    /// `"33³ tetra"`-style label.
    pub fn label(&self) -> String {
        let i = match self.interp {
            Interp::Tetrahedral => "tetra",
            Interp::Trilinear => "trilin",
        };
        if self.curv == u16::MAX {
            format!("{}³ {i}", self.n)
        } else {
            format!("{}³ {i} c{}", self.n, self.curv)
        }
    }
}

/// A smooth log2 of positive `f32` values from their bits: exponent plus
/// `x·(4 − x)/3` of the mantissa fraction `x ∈ [0, 1)`. Exact at powers of
/// two, monotone, and C¹ (the slopes at both ends of an octave are in the
/// ratio 2 : 1, as log2's are), so that a table uniform in it has no kink at
/// octave boundaries; within 0.011 of log2. Cheap: integer ops and two
/// multiply-adds. Input must be positive and finite.
#[inline(always)]
pub fn slog2(x: f32) -> f32 {
    let b = x.to_bits();
    let e = (b >> 23) as f32;
    let m = f32::from_bits((b & 0x007f_ffff) | 0x3f80_0000) - 1.0;
    let third = 1.0 / 3.0;
    (m * (-third)).mul_add(m, m.mul_add(4.0 * third, e))
}

/// The inverse of [`slog2`] (for the node positions).
pub fn slog2_inv(t: f64) -> f64 {
    let e = t.floor();
    let y = t - e;
    let x = 2.0 - (4.0 - 3.0 * y).max(0.0).sqrt();
    (1.0 + x) * 2f64.powi(e as i32 - 127)
}

/// One axis over values `x ∈ [lo, hi]`, uniform in [`slog2`]`(x + c)` (a
/// smooth log of the value plus an offset `c > 0`: logarithmic for `x ≪ c`,
/// nearly uniform for `x ≫ c`); values below `lo` (and NaN) clamp to `lo`,
/// above `hi` to `hi`.
#[derive(Clone, Copy, Debug)]
pub struct LogAxis {
    pub lo: f32,
    pub hi: f32,
    pub c: f32,
    pub t_lo: f32,
    pub inv_h: f32,
    pub h: f64,
    pub n: u32,
}

impl LogAxis {
    /// `n` nodes from `lo` to `hi` (finite, `lo + c > 0`).
    pub fn new(lo: f32, hi: f32, c: f32, n: u32) -> Self {
        let c = if c.is_finite() && c > 0.0 { c } else { 1e-3 };
        let lo = if lo.is_finite() && lo + c > 0.0 {
            lo
        } else {
            0.0
        };
        let hi = if hi.is_finite() && hi > lo {
            hi
        } else {
            lo + 1.0
        };
        let t_lo = slog2(lo + c);
        let h = (slog2(hi + c) as f64 - t_lo as f64) / (n - 1) as f64;
        LogAxis {
            lo,
            hi,
            c,
            t_lo,
            inv_h: (1.0 / h) as f32,
            h,
            n,
        }
    }

    /// The value at node `k`.
    pub fn node(&self, k: u32) -> f32 {
        let v = slog2_inv(self.t_lo as f64 + self.h * k as f64) - self.c as f64;
        (v as f32).clamp(self.lo, self.hi)
    }

    /// Cell and fraction of `x` (any `f32`).
    #[inline(always)]
    pub fn locate(&self, x: f32) -> (u32, f32) {
        // max/min send NaN to `lo`.
        let x = x.max(self.lo).min(self.hi);
        let t = ((slog2(x + self.c) - self.t_lo) * self.inv_h).clamp(0.0, (self.n - 1) as f32);
        let i = (t as u32).min(self.n - 2);
        (i, t - i as f32)
    }
}

/// A per-frame 3-D table from decoded Y'CbCr codes to BT.709 8-bit
/// Y'CbCr code values (unrounded), see the module docs.
#[derive(Clone, Debug)]
pub struct YuvLut3d {
    pub shape: Lut3dShape,
    /// The R'G'B' axis (the same for the three channels, so that greys lie
    /// on the main diagonal, an edge of every tetrahedron).
    pub axis: LogAxis,
    pub(crate) dec: Norm,
    /// Node strides (R' fastest).
    pub s: [u32; 3],
    /// Tetrahedral: one node per entry, `[Y, Cb, Cr, 0]` in code units.
    pub nodes: Vec<[f32; 4]>,
    /// Trilinear: entry `i` holds node `i` and node `i + 1` (next R').
    pub(crate) pairs: Vec<[f32; 8]>,
    /// Cells evaluated directly (see [`Lut3dShape::curv`]), out of `(n − 1)³`.
    pub direct_cells: usize,
    /// The direct evaluation of flagged cells.
    pub(crate) consts: Consts,
    pub(crate) decoder: Decoder,
    /// Wall time of the build (ms), for reports.
    pub build_ms: f64,
}

/// The output of one input node, in 8-bit code units.
#[inline(always)]
fn out_codes(e: [f32; 3]) -> [f32; 4] {
    const KR: f32 = 0.2126;
    const KB: f32 = 0.0722;
    let y = KR * e[0] + (1.0 - KR - KB) * e[1] + KB * e[2];
    let cb = (e[2] - y) / (2.0 * (1.0 - KB));
    let cr = (e[0] - y) / (2.0 * (1.0 - KR));
    [
        219.0f32.mul_add(y, 16.0),
        224.0f32.mul_add(cb, 128.0),
        224.0f32.mul_add(cr, 128.0),
        0.0,
    ]
}

/// The offset `c` of the signal axis for one frame: half the signal of the
/// eye's adaptation luminance A_cone (S4), at least 2⁻¹⁰ — so that the axis
/// is about logarithmic in the signal below the adaptation level (where the
/// eye of a dark state resolves luminance ratios) and about uniform above
/// it (where PQ already is perceptually uniform). Depends on the frame's
/// parameters only.
pub fn signal_offset(fp: &FrameParams, signal: Signal) -> f32 {
    let a = fp.state.a_cone.clamp(1e-6, 1e8);
    let e = signal.transfer.encode([a; 3])[0];
    let e = if e.is_finite() {
        e.clamp(0.0, 1.0)
    } else {
        0.5
    };
    (0.5 * e).max(1.0 / 1024.0) as f32
}

impl YuvLut3d {
    /// Builds the table of one frame for input `signal` (nodes on `threads`
    /// threads; the result does not depend on `threads`).
    pub fn build(
        fp: &FrameParams,
        signal: Signal,
        shape: Lut3dShape,
        eval: NodeEval,
        threads: usize,
    ) -> Self {
        let t0 = std::time::Instant::now();
        let shape = shape.clamped();
        let n = shape.n as usize;
        let axis = LogAxis::new(0.0, 1.0, signal_offset(fp, signal), n as u32);
        let s = [1u32, n as u32, (n * n) as u32];
        let total = n * n * n;
        let mut nodes = vec![[0.0f32; 4]; total];
        let table = DecodeTable::new(signal.transfer);
        let consts = Consts::new(fp, &PixelSpace::LinearRgb(signal.primaries));
        let consts_ref = &consts;
        // Slabs of constant B' (contiguous in `nodes`).
        let slab = n * n;
        let threads = threads.clamp(1, n);
        let per = n.div_ceil(threads);
        std::thread::scope(|sc| {
            for (t, chunk) in nodes.chunks_mut(slab * per).enumerate() {
                let (consts, table) = (consts_ref, &table);
                sc.spawn(move || {
                    for (k, out) in chunk.chunks_mut(slab).enumerate() {
                        let ib = t * per + k;
                        build_slab(fp, signal, &axis, ib, consts, table.as_ref(), eval, out);
                    }
                });
            }
        });
        let direct_cells = flag_cells(&mut nodes, n, s, shape.curv as f32);
        let pairs = match shape.interp {
            Interp::Trilinear => (0..total)
                .map(|i| {
                    let a = nodes[i];
                    let b = nodes[(i + 1).min(total - 1)];
                    [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]
                })
                .collect(),
            Interp::Tetrahedral => Vec::new(),
        };
        let nodes = match shape.interp {
            Interp::Tetrahedral => nodes,
            Interp::Trilinear => Vec::new(),
        };
        YuvLut3d {
            shape,
            axis,
            dec: Norm::new(signal),
            s,
            nodes,
            pairs,
            direct_cells,
            consts,
            decoder: Decoder::new(signal),
            build_ms: t0.elapsed().as_secs_f64() * 1e3,
        }
    }

    /// The unrounded output codes of one pixel (any codes; never NaN).
    #[inline(always)]
    pub fn eval(&self, y: u16, cb: u16, cr: u16) -> [f32; 4] {
        let v = self.interpolate(y, cb, cr);
        if v[3] != 0.0 {
            let mut c = [[0u16; LANES]; 3];
            (c[0][0], c[1][0], c[2][0]) = (y, cb, cr);
            return self.direct(&c)[0];
        }
        v
    }

    /// True when the pixel's cell is evaluated directly (not interpolated).
    pub fn is_direct(&self, y: u16, cb: u16, cr: u16) -> bool {
        self.interpolate(y, cb, cr)[3] != 0.0
    }

    /// Direct evaluation (`simd`) of a block of code triples, in code units.
    #[inline(always)]
    pub(crate) fn direct(&self, c: &[[u16; LANES]; 3]) -> [[f32; 4]; LANES] {
        let px = self.decoder.decode_block(&c[0], &c[1], &c[2]);
        let rgb = block(&self.consts, &px);
        let enc = Encoders::get().table_f(Encoding::Bt1886);
        let e = rgb.map(|ch| enc.encode_block(&ch));
        std::array::from_fn(|i| out_codes([e[0][i], e[1][i], e[2][i]]))
    }

    /// The interpolated output of one pixel; element 3 is the cell's flag
    /// (non-zero: evaluate directly instead).
    #[inline(always)]
    fn interpolate(&self, y: u16, cb: u16, cr: u16) -> [f32; 4] {
        let [r, g, b] = self.dec.rgb(y, cb, cr);
        let (i0, f0) = self.axis.locate(r);
        let (i1, f1) = self.axis.locate(g);
        let (i2, f2) = self.axis.locate(b);
        let base = (i0 * self.s[0] + i1 * self.s[1] + i2 * self.s[2]) as usize;
        match self.shape.interp {
            Interp::Tetrahedral => {
                let (o1, o2, w) = tetra(f0, f1, f2, self.s);
                let sall = (self.s[0] + self.s[1] + self.s[2]) as usize;
                let n = &self.nodes;
                tetra_sum(
                    [
                        n[base],
                        n[base + o1 as usize],
                        n[base + o2 as usize],
                        n[base + sall],
                    ],
                    w,
                )
            }
            Interp::Trilinear => {
                let w = bilinear(f1, f2);
                let (s1, s2) = (self.s[1] as usize, self.s[2] as usize);
                let p = &self.pairs;
                trilin_sum(
                    [p[base], p[base + s1], p[base + s2], p[base + s1 + s2]],
                    w,
                    f0,
                )
            }
        }
    }
}

/// Offsets of the 2nd and 3rd vertex and the four weights of the
/// tetrahedron holding fractions `(f0, f1, f2)` (strides `s`). Branch-free
/// (selects only), so that lane loops vectorise.
#[inline(always)]
pub fn tetra(f0: f32, f1: f32, f2: f32, s: [u32; 3]) -> (u32, u32, [f32; 4]) {
    // Largest axis (ties: lowest index) and smallest axis (ties: highest);
    // never the same axis (see the tests).
    let max0 = (f0 >= f1) & (f0 >= f2);
    let max1 = !max0 & (f1 >= f2);
    let min2 = (f2 <= f1) & (f2 <= f0);
    let min1 = !min2 & (f1 <= f0);
    let a = if max0 {
        f0
    } else if max1 {
        f1
    } else {
        f2
    };
    let c = if min2 {
        f2
    } else if min1 {
        f1
    } else {
        f0
    };
    let smax = if max0 {
        s[0]
    } else if max1 {
        s[1]
    } else {
        s[2]
    };
    let smin = if min2 {
        s[2]
    } else if min1 {
        s[1]
    } else {
        s[0]
    };
    let b = (f0 + f1 + f2 - a) - c;
    let sall = s[0] + s[1] + s[2];
    (smax, sall - smin, [1.0 - a, a - b, b - c, c])
}

/// The weighted sum of the tetrahedron's nodes; element 3 is the flag of
/// the cell (that of its base node).
#[inline(always)]
fn tetra_sum(n: [[f32; 4]; 4], w: [f32; 4]) -> [f32; 4] {
    let mut o: [f32; 4] = std::array::from_fn(|k| {
        let v = n[0][k] * w[0];
        let v = n[1][k].mul_add(w[1], v);
        let v = n[2][k].mul_add(w[2], v);
        n[3][k].mul_add(w[3], v)
    });
    o[3] = n[0][3];
    o
}

/// Bilinear weights of the corners (0,0), (1,0), (0,1), (1,1).
#[inline(always)]
pub(crate) fn bilinear(f1: f32, f2: f32) -> [f32; 4] {
    let (g1, g2) = (1.0 - f1, 1.0 - f2);
    [g1 * g2, f1 * g2, g1 * f2, f1 * f2]
}

#[inline(always)]
fn trilin_sum(p: [[f32; 8]; 4], w: [f32; 4], f0: f32) -> [f32; 4] {
    let mut acc = [0.0f32; 8];
    for k in 0..8 {
        let v = p[0][k] * w[0];
        let v = p[1][k].mul_add(w[1], v);
        let v = p[2][k].mul_add(w[2], v);
        acc[k] = p[3][k].mul_add(w[3], v);
    }
    let mut o: [f32; 4] = std::array::from_fn(|k| (acc[k + 4] - acc[k]).mul_add(f0, acc[k]));
    o[3] = p[0][3];
    o
}

/// The nodes of one slab (constant B' index `ib`): `n × n` nodes.
#[allow(clippy::too_many_arguments)]
fn build_slab(
    fp: &FrameParams,
    signal: Signal,
    axis: &LogAxis,
    ib: usize,
    consts: &Consts,
    table: Option<&DecodeTable>,
    eval: NodeEval,
    out: &mut [[f32; 4]],
) {
    let n = axis.n;
    let e = |k: usize| axis.node(k as u32);
    let b = e(ib);
    // Linear RGB (cd/m², rounded to f32 as the reference rounds it).
    let mut lin = Vec::with_capacity((n * n) as usize);
    for ig in 0..n as usize {
        for ir in 0..n as usize {
            let rgb = [e(ir), e(ig), b];
            let l = match table {
                Some(t) => rgb.map(|v| t.decode(v)),
                None => signal.transfer.decode(rgb.map(f64::from)).map(|v| v as f32),
            };
            lin.push(l);
        }
    }
    match eval {
        NodeEval::Simd => {
            let enc = Encoders::get().table_f(Encoding::Bt1886);
            for (src, dst) in lin.chunks(LANES).zip(out.chunks_mut(LANES)) {
                let rgb = block(consts, src);
                let e = rgb.map(|ch| enc.encode_block(&ch));
                for (i, o) in dst.iter_mut().enumerate() {
                    *o = out_codes([e[0][i], e[1][i], e[2][i]]);
                }
            }
        }
        NodeEval::Reference => {
            let m = signal.primaries.rgb_to_xyz();
            for (l, o) in lin.iter().zip(out.iter_mut()) {
                let rgb = reference_display_linear(fp, mat3_vec(&m, l.map(f64::from)));
                let e = output::encode_rgb(rgb, Encoding::Bt1886);
                let ycc = YuvMatrix::Bt709.from_rgb(e);
                *o = [
                    (16.0 + 219.0 * ycc[0]) as f32,
                    (128.0 + 224.0 * ycc[1]) as f32,
                    (128.0 + 224.0 * ycc[2]) as f32,
                    0.0,
                ];
            }
        }
    }
}

/// Display-linear RGB of up to [`LANES`] pixels with the `simd` strategy,
/// under the best instruction set.
pub(crate) fn block(consts: &Consts, src: &[[f32; 3]]) -> [[f32; LANES]; 3] {
    match fast::isa() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `isa()` reported AVX2 and FMA (or more) on this CPU.
        fast::Isa::Avx2 | fast::Isa::Avx512 => unsafe { fast::block_avx2(consts, &Direct, src) },
        _ => fast::block_baseline(consts, &Direct, src),
    }
}

/// Round half up to an 8-bit code (NaN → 0).
#[inline(always)]
pub(crate) fn q8(v: f32) -> u16 {
    let v = if v.is_nan() { 0.0 } else { v };
    (v + 0.5).floor().clamp(0.0, 255.0) as u16
}

/// Blocks of 2×2 pixels per chunk of the 4:2:0 fast path.
const CB: usize = 4;

/// Maps block rows `cy0 ..` of a 4:2:0 input (see
/// [`super::yuv::FusedYuv::map_block_rows`]) with the table.
pub(crate) fn rows_420(
    lut: &YuvLut3d,
    input: &crate::io::YuvPlanes,
    cy0: usize,
    y_out: &mut [u16],
    u_out: &mut [u16],
    v_out: &mut [u16],
) {
    match fast::isa() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `isa()` reported AVX2 and FMA (or more) on this CPU.
        fast::Isa::Avx2 | fast::Isa::Avx512 => unsafe {
            rows_avx2(lut, input, cy0, y_out, u_out, v_out)
        },
        _ => rows_generic(lut, input, cy0, y_out, u_out, v_out),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn rows_avx2(
    lut: &YuvLut3d,
    input: &crate::io::YuvPlanes,
    cy0: usize,
    y_out: &mut [u16],
    u_out: &mut [u16],
    v_out: &mut [u16],
) {
    rows_generic(lut, input, cy0, y_out, u_out, v_out)
}

#[inline(always)]
fn rows_generic(
    lut: &YuvLut3d,
    input: &crate::io::YuvPlanes,
    cy0: usize,
    y_out: &mut [u16],
    u_out: &mut [u16],
    v_out: &mut [u16],
) {
    let (w, h) = (input.width, input.height);
    let cw = w.div_ceil(2);
    let rows = u_out.len() / cw.max(1);
    let (sx, sy) = input.chroma.shifts();
    let (icw, _) = input.chroma.plane_size(w, h);
    let is420 = (sx, sy) == (1, 1);
    for r in 0..rows {
        let cy = cy0 + r;
        let (y0, y1) = (2 * cy, 2 * cy + 1);
        let mut bx = 0;
        if is420 && y1 < h {
            let row0 = &input.y[y0 * w..(y0 + 1) * w];
            let row1 = &input.y[y1 * w..(y1 + 1) * w];
            let crow = cy * icw;
            let (o0, o1) = y_out[2 * r * w..(2 * r + 2) * w].split_at_mut(w);
            while 2 * (bx + CB) <= w {
                let x0 = 2 * bx;
                let ys: [u16; 4 * CB] = std::array::from_fn(|l| {
                    if l < 2 * CB {
                        row0[x0 + l]
                    } else {
                        row1[x0 + l - 2 * CB]
                    }
                });
                let cbs: [u16; CB] = std::array::from_fn(|b| input.u[crow + bx + b]);
                let crs: [u16; CB] = std::array::from_fn(|b| input.v[crow + bx + b]);
                let (yo, cbo, cro) = chunk_420(lut, &ys, &cbs, &crs);
                o0[x0..x0 + 2 * CB].copy_from_slice(&yo[..2 * CB]);
                o1[x0..x0 + 2 * CB].copy_from_slice(&yo[2 * CB..]);
                let ci = r * cw + bx;
                u_out[ci..ci + CB].copy_from_slice(&cbo);
                v_out[ci..ci + CB].copy_from_slice(&cro);
                bx += CB;
            }
        }
        // Remaining blocks (edges, other subsamplings): pixel by pixel.
        for bx in bx..cw {
            let (mut cb, mut cr, mut n) = (0.0f32, 0.0f32, 0.0f32);
            for d in 0..4 {
                let (x, y) = (2 * bx + (d & 1), 2 * cy + (d >> 1));
                if x >= w || y >= h {
                    continue;
                }
                let ci = (y >> sy) * icw + (x >> sx);
                let v = lut.eval(input.y[y * w + x], input.u[ci], input.v[ci]);
                y_out[(2 * r + (d >> 1)) * w + x] = q8(v[0]);
                cb += v[1];
                cr += v[2];
                n += 1.0;
            }
            let ci = r * cw + bx;
            let inv = 1.0 / n;
            u_out[ci] = q8(cb * inv);
            v_out[ci] = q8(cr * inv);
        }
    }
}

/// One chunk of [`CB`] complete 2×2 blocks: lanes `0..2·CB` are the top row,
/// `2·CB..4·CB` the bottom row; block `b` is lanes `2b, 2b+1` of each row.
/// Same arithmetic as [`YuvLut3d::eval`] lane by lane (same bits).
#[inline(always)]
fn chunk_420(
    lut: &YuvLut3d,
    ys: &[u16; 4 * CB],
    cbs: &[u16; CB],
    crs: &[u16; CB],
) -> ([u16; 4 * CB], [u16; CB], [u16; CB]) {
    const N: usize = 4 * CB;
    let s = lut.s;
    let blk = |l: usize| (l % (2 * CB)) / 2;
    let (mut i0, mut i1, mut i2) = ([0u32; N], [0u32; N], [0u32; N]);
    let (mut f0, mut f1, mut f2) = ([0f32; N], [0f32; N], [0f32; N]);
    for l in 0..N {
        let b = blk(l);
        let [r, g, bb] = lut.dec.rgb(ys[l], cbs[b], crs[b]);
        (i0[l], f0[l]) = lut.axis.locate(r);
        (i1[l], f1[l]) = lut.axis.locate(g);
        (i2[l], f2[l]) = lut.axis.locate(bb);
    }
    let mut base = [0usize; N];
    for l in 0..N {
        base[l] = (i0[l] * s[0] + i1[l] * s[1] + i2[l] * s[2]) as usize;
    }
    let mut v = [[0f32; 4]; N];
    match lut.shape.interp {
        Interp::Tetrahedral => {
            let (mut o1, mut o2, mut w) = ([0u32; N], [0u32; N], [[0f32; 4]; N]);
            for l in 0..N {
                (o1[l], o2[l], w[l]) = tetra(f0[l], f1[l], f2[l], s);
            }
            let sall = (s[0] + s[1] + s[2]) as usize;
            let n = &lut.nodes[..];
            for l in 0..N {
                let b = base[l];
                v[l] = tetra_sum(
                    [
                        n[b],
                        n[b + o1[l] as usize],
                        n[b + o2[l] as usize],
                        n[b + sall],
                    ],
                    w[l],
                );
            }
        }
        Interp::Trilinear => {
            let p = &lut.pairs[..];
            let (s1, s2) = (s[1] as usize, s[2] as usize);
            for l in 0..N {
                let i = base[l];
                let wb = bilinear(f1[l], f2[l]);
                v[l] = trilin_sum([p[i], p[i + s1], p[i + s2], p[i + s1 + s2]], wb, f0[l]);
            }
        }
    }
    let mut any = false;
    for l in 0..N {
        any |= v[l][3] != 0.0;
    }
    if any {
        let mut c = [[0u16; LANES]; 3];
        for l in 0..N {
            (c[0][l], c[1][l], c[2][l]) = (ys[l], cbs[blk(l)], crs[blk(l)]);
        }
        let d = lut.direct(&c);
        for l in 0..N {
            if v[l][3] != 0.0 {
                v[l] = d[l];
            }
        }
    }
    let yo: [u16; N] = std::array::from_fn(|l| q8(v[l][0]));
    let mut cbo = [0u16; CB];
    let mut cro = [0u16; CB];
    for b in 0..CB {
        let ls = [2 * b, 2 * b + 1, 2 * CB + 2 * b, 2 * CB + 2 * b + 1];
        let (mut a, mut c) = (0.0f32, 0.0f32);
        for &l in &ls {
            a += v[l][1];
            c += v[l][2];
        }
        cbo[b] = q8(a * 0.25);
        cro[b] = q8(c * 0.25);
    }
    (yo, cbo, cro)
}

/// CIELAB (D65) of a node's output codes (BT.709 limited 8-bit, BT.1886),
/// in `f32`: the space in which the table's curvature is judged.
fn node_lab(v: [f32; 4]) -> [f32; 3] {
    let y = (v[0] - 16.0) / 219.0;
    let cb = (v[1] - 128.0) / 224.0;
    let cr = (v[2] - 128.0) / 224.0;
    let r = y + 1.5748 * cr;
    let b = y + 1.8556 * cb;
    let g = (y - 0.2126 * r - 0.0722 * b) / 0.7152;
    // The approximations of `approx` (a few 10⁻⁷): this only judges curvature.
    let lin = [r, g, b].map(|c| super::approx::pow(c.clamp(0.0, 1.0), 2.4));
    let xyz: [f32; 3] = std::array::from_fn(|i| {
        let m = [
            [0.412_390_8, 0.357_584_3, 0.180_480_8],
            [0.212_639, 0.715_168_7, 0.072_192_3],
            [0.019_330_8, 0.119_194_8, 0.950_532_2],
        ];
        m[i][0] * lin[0] + m[i][1] * lin[1] + m[i][2] * lin[2]
    });
    let wn = [0.950_455_9f32, 1.0, 1.089_057_8];
    let f = |t: f32| {
        if t > 216.0 / 24389.0 {
            super::approx::pow(t, 1.0 / 3.0)
        } else {
            (24389.0 / 27.0 * t + 16.0) / 116.0
        }
    };
    let (fx, fy, fz) = (f(xyz[0] / wn[0]), f(xyz[1]), f(xyz[2] / wn[2]));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// Flags (element 3 = 1) every cell one of whose corners has a second
/// difference above `curv` (CIELAB units, any axis and component); returns
/// how many.
fn flag_cells(nodes: &mut [[f32; 4]], n: usize, s: [u32; 3], curv: f32) -> usize {
    let s = s.map(|v| v as usize);
    let idx = |i: [usize; 3]| i[0] * s[0] + i[1] * s[1] + i[2] * s[2];
    let lab: Vec<[f32; 3]> = nodes.iter().map(|v| node_lab(*v)).collect();
    let mut c = vec![0.0f32; nodes.len()];
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let p = [i, j, k];
                let at = idx(p);
                let mut m = 0.0f32;
                for a in 0..3 {
                    if p[a] == 0 || p[a] + 1 >= n {
                        continue;
                    }
                    let (lo, hi) = (lab[at - s[a]], lab[at + s[a]]);
                    for ch in 0..3 {
                        m = m.max((lo[ch] - 2.0 * lab[at][ch] + hi[ch]).abs());
                    }
                }
                c[at] = m;
            }
        }
    }
    let mut count = 0;
    for k in 0..n - 1 {
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let at = idx([i, j, k]);
                let mut m = 0.0f32;
                for corner in 0..8 {
                    let q = [i + (corner & 1), j + ((corner >> 1) & 1), k + (corner >> 2)];
                    m = m.max(c[idx(q)]);
                }
                let flag = m > curv;
                nodes[at][3] = if flag { 1.0 } else { 0.0 };
                count += flag as usize;
            }
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slog2_is_exact_at_powers_of_two_monotone_and_inverted() {
        for e in -20..20 {
            let x = 2f32.powi(e);
            assert_eq!(slog2(x), (e + 127) as f32);
        }
        let mut prev = f32::NEG_INFINITY;
        let mut x = 1e-6f32;
        while x < 4.0 {
            let t = slog2(x);
            assert!(t >= prev, "{x}");
            assert!((t - 127.0 - x.log2()).abs() < 0.011, "{x}");
            let back = slog2_inv(t as f64);
            // `t` is an f32 near 127: its ulp is 7.6·10⁻⁶.
            assert!((back / x as f64 - 1.0).abs() < 3e-5, "{x} {back}");
            prev = t;
            x *= 1.0137;
        }
    }

    #[test]
    fn tetrahedra_pick_distinct_axes_and_weights_sum_to_one() {
        let s = [1u32, 10, 100];
        let fs = [0.0f32, 0.25, 0.5, 0.5, 1.0];
        for &a in &fs {
            for &b in &fs {
                for &c in &fs {
                    let (o1, o2, w) = tetra(a, b, c, s);
                    assert!(w.iter().all(|v| *v >= 0.0), "{a} {b} {c} {w:?}");
                    assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6);
                    assert!([1, 10, 100].contains(&o1));
                    assert!([11, 101, 110].contains(&o2) && o2 > o1 && (o2 - o1) != o1);
                    // The interpolated position equals the pixel's.
                    let pos = |o: u32| [o % 10, (o / 10) % 10, o / 100].map(|v| v as f32);
                    let p: [f32; 3] = std::array::from_fn(|k| {
                        w[1] * pos(o1)[k] + w[2] * pos(o2)[k] + w[3] * pos(111)[k]
                    });
                    assert!(
                        (p[0] - a).abs() < 1e-6
                            && (p[1] - b).abs() < 1e-6
                            && (p[2] - c).abs() < 1e-6
                    );
                }
            }
        }
    }

    #[test]
    fn axis_locates_nodes_and_clamps_anything() {
        let a = LogAxis::new(0.0, 1.0, 0.05, 33);
        for k in 0..33 {
            let (i, f) = a.locate(a.node(k));
            assert!((i as f32 + f - k as f32).abs() < 1e-3, "{k}: {i} {f}");
        }
        for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1.0, 2.0, 0.0] {
            let (i, f) = a.locate(x);
            assert!(i <= 31 && (0.0..=1.0).contains(&f), "{x}");
        }
    }
}

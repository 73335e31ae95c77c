//! Per-frame lookup tables (the `lut` strategy).
//!
//! The per-frame parameters are global, so the three per-pixel quantities
//! that cost transcendental functions — display luminance `L_d` (S15), colour
//! exponent `e` (S17) and achromatic rod share `f` (S18) — depend only on the
//! pixel's cone and rod luminance (Y, Y′). They are tabulated once per frame,
//! in `f64`, from the reference formulas ([`reference_tone`], which mirrors
//! [`crate::model::pixel::trace`] and is tested against it), and interpolated
//! per pixel:
//!
//! - axis u: log-spaced in Y by the bits of the `f32` (exponent and the top
//!   `m` mantissa bits: 2^m nodes per octave), from 2⁻²⁴ to 2²⁷ cd/m²
//!   (values below clamp to the first node; sanitised input never exceeds
//!   L_ceil = 10⁸ < 2²⁷); linear interpolation in Y within a node interval;
//! - axis q = Y′/Y, log-spaced the same way (2^b nodes per octave) from
//!   2⁻¹² to 2³ (D65 grey: 0.843; BT.2020 blue: 6.8), plus a column at q = 0
//!   (no rod signal, the cone-only inverse of S15) reached by linear
//!   interpolation in q below 2⁻¹²; the rod response is smooth in log q, which
//!   a uniform axis in q is not near 0. 1-D tables (one column at the D65
//!   grey ratio) when the frame's quantities hardly depend on q.
//!
//! The error of a table is not assumed: [`crate::kernel::auto`] measures it
//! per frame against the reference on probe colours, and the tests bound it
//! on real images; `docs/PERFORMANCE.md` lists the sizes.

// Lane loops index several arrays in lock step on purpose (they vectorise).
#![allow(clippy::needless_range_loop)]

use super::fast::{Consts, LANES, Tone, base_decisions, dispatch_map};
use super::{KernelDecisions, OutputBuffer, PreparedKernel};
use crate::model::FrameParams;
use crate::model::hunt::{ln_lum, unit_response};
use crate::model::inverse::display_luminance;

/// The first u node, 2⁻²⁴ cd/m².
pub const Y_LO: f32 = 5.960_464_5e-8;
/// Octaves covered by the u axis (2⁻²⁴ … 2²⁷).
pub const OCTAVES: u32 = 51;
/// t of a D65 grey (Y′/Y = 0.8433), the column of a 1-D table.
pub const T_GREY: f64 = 0.843_3 / 1.843_3;

/// `(L_d, e, f)` of a pixel with cone and rod luminance `(y, y_rod)`, in
/// `f64`, exactly as [`crate::model::pixel::trace`] computes them (S10–S18).
/// Where `L_d = 0`, `e` and `f` are those of the limit `L_d → 0⁺`.
pub fn reference_tone(fp: &FrameParams, y: f64, y_rod: f64) -> (f64, f64, f64) {
    let n = fp.n;
    let s = &fp.state;
    let d = &fp.display;
    let (ln_y, ln_yr) = (ln_lum(y), ln_lum(y_rod));
    let rc_unit = unit_response(ln_y, fp.ln_sigma_cone, n);
    let r_cone = s.b_cone * rc_unit;
    let r_rod = s.b_rod * unit_response(ln_yr, fp.ln_sigma_rod, n);
    let r_lum = r_cone + r_rod;
    let r_mapped = fp.map_response(r_lum);
    let l_d = display_luminance(r_mapped, y, y_rod, d, n);
    // At L_d = 0 evaluate e and f at a vanishing luminance instead.
    let l_e = if l_d > 0.0 { l_d } else { 1e-30 };
    let (e, f) = crate::model::pixel::colour_terms(fp, y, y_rod, rc_unit, r_cone, r_lum, l_e);
    (l_d, e, f)
}

/// Table geometry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LutShape {
    /// log2 of the nodes per octave along Y (0–7).
    pub m: u32,
    /// `None`: a 1-D table (the D65-grey ratio). `Some(b)`: a 2-D table with
    /// 2^b nodes per octave of the ratio q = Y′/Y from 2⁻¹² to 2³, plus a
    /// column at q = 0 (no rod signal).
    pub ratio_bits: Option<u32>,
}

impl LutShape {
    /// Nodes along the ratio axis.
    pub fn nt(&self) -> usize {
        match self.ratio_bits {
            None => 1,
            Some(b) => 2 + (Q_OCTAVES as usize) * (1 << b.min(4)),
        }
    }

    pub fn nodes(&self) -> usize {
        (OCTAVES as usize * (1 << self.m.min(7)) + 1) * self.nt()
    }
}

/// Smallest tabulated positive ratio q = Y′/Y (2⁻¹²); below it the table
/// interpolates linearly in q towards the q = 0 column.
pub const Q_LO: f32 = 2.441_406_3e-4;
/// Octaves of q covered (2⁻¹² … 2³; q = 8 is beyond the BT.2020 blue
/// primary's 6.8, larger q clamps).
pub const Q_OCTAVES: u32 = 15;

/// A per-frame table.
#[derive(Clone, Debug)]
pub struct Lut {
    pub shape: LutShape,
    base_bits: u32,
    shift: u32,
    nu: usize,
    nt: usize,
    q_shift: u32,
    /// `L_d`, `e`, `f` per node, index `iu·nt + it`.
    ld: Vec<f32>,
    e: Vec<f32>,
    f: Vec<f32>,
    /// The same, as cells for one-load interpolation: cell `iu·nt + it`
    /// holds `[L_d, L_d′, e, e′, f, f′, 0, 0]` of nodes `it` and `it + 1`
    /// (1-D tables: of nodes `iu` and `iu + 1`).
    cells: Vec<[f32; 8]>,
}

impl Lut {
    /// Builds the table of one frame from the reference formulas.
    pub fn build(fp: &FrameParams, shape: LutShape) -> Self {
        let m = shape.m.min(7);
        let shape = LutShape {
            m,
            ratio_bits: shape.ratio_bits.map(|b| b.min(4)),
        };
        let nt = shape.nt();
        let shift = 23 - m;
        let q_shift = 23 - shape.ratio_bits.unwrap_or(0);
        let nu = OCTAVES as usize * (1 << m) + 1;
        let base_bits = Y_LO.to_bits();
        let qs: Vec<f64> = match shape.ratio_bits {
            None => vec![T_GREY / (1.0 - T_GREY)],
            Some(_) => std::iter::once(0.0)
                .chain(
                    (0..nt - 1)
                        .map(|j| f32::from_bits(Q_LO.to_bits() + ((j as u32) << q_shift)) as f64),
                )
                .collect(),
        };
        let n = nu * nt;
        let (mut ld, mut ev, mut fv) = (vec![0.0f32; n], vec![1.0f32; n], vec![0.0f32; n]);
        for (it, &q) in qs.iter().enumerate() {
            let mut above = (1.0f32, 0.0f32);
            for iu in (0..nu).rev() {
                let y = f32::from_bits(base_bits + ((iu as u32) << shift)) as f64;
                let (l, e, f) = if fp.black {
                    (0.0, 1.0, 0.0)
                } else {
                    reference_tone(fp, y, y * q)
                };
                // Where L_d = 0, carry e and f of the next brighter node
                // (they only matter for interpolation next to it).
                if l > 0.0 {
                    above = (e as f32, f as f32);
                }
                let i = iu * nt + it;
                ld[i] = l as f32;
                ev[i] = above.0;
                fv[i] = above.1;
            }
        }
        let cells = (0..n)
            .map(|i| {
                let j = (i + 1).min(n - 1);
                [ld[i], ld[j], ev[i], ev[j], fv[i], fv[j], 0.0, 0.0]
            })
            .collect();
        Lut {
            shape,
            base_bits,
            shift,
            nu,
            nt,
            q_shift,
            ld,
            e: ev,
            f: fv,
            cells,
        }
    }

    /// Node index and weights of one pixel: `(i00, wu, wt)`; the four nodes
    /// are `i00`, `i00 + 1` (next ratio), `i00 + nt`, `i00 + nt + 1`.
    #[inline(always)]
    fn locate(&self, y: f32, yr: f32) -> (usize, f32, f32) {
        let d = if y >= Y_LO {
            y.to_bits() - self.base_bits
        } else {
            0
        };
        let iu = ((d >> self.shift) as usize).min(self.nu - 2);
        let wu = ((d & ((1 << self.shift) - 1)) as f32 * f32::from_bits((127 - self.shift) << 23))
            .min(1.0);
        if self.nt == 1 {
            return (iu, wu, 0.0);
        }
        let q = yr / y;
        let lo = q < Q_LO;
        let dq = if lo { 0 } else { q.to_bits() - Q_LO.to_bits() };
        let jq = 1 + (dq >> self.q_shift) as usize;
        let wq =
            (dq & ((1 << self.q_shift) - 1)) as f32 * f32::from_bits((127 - self.q_shift) << 23);
        let (it, wt) = if lo { (0, q * (1.0 / Q_LO)) } else { (jq, wq) };
        let top = it >= self.nt - 1;
        let (it, wt) = if top { (self.nt - 2, 1.0) } else { (it, wt) };
        (iu * self.nt + it, wu, wt.max(0.0))
    }

    /// Interpolated `(L_d, e, f)` of one pixel.
    #[inline(always)]
    pub fn lookup(&self, y: f32, yr: f32) -> (f32, f32, f32) {
        let (i, wu, wt) = self.locate(y, yr);
        let tabs = [&self.ld, &self.e, &self.f];
        let v = tabs.map(|t| {
            if self.nt == 1 {
                (t[i + 1] - t[i]).mul_add(wu, t[i])
            } else {
                let a = (t[i + 1] - t[i]).mul_add(wt, t[i]);
                let b = (t[i + self.nt + 1] - t[i + self.nt]).mul_add(wt, t[i + self.nt]);
                (b - a).mul_add(wu, a)
            }
        });
        (v[0], v[1], v[2])
    }
}

impl Tone for Lut {
    #[inline(always)]
    fn tone_block(&self, _k: &Consts, y: &[f32; LANES], yr: &[f32; LANES]) -> [[f32; LANES]; 3] {
        let (mut idx, mut wu, mut wt) = ([0usize; LANES], [0f32; LANES], [0f32; LANES]);
        for i in 0..LANES {
            (idx[i], wu[i], wt[i]) = self.locate(y[i], yr[i]);
        }
        let mut out = [[0f32; LANES]; 3];
        let nt = self.nt;
        let cells = &self.cells[..];
        if nt == 1 {
            // One 32-byte cell per pixel: [v(iu), v(iu+1)] for the three quantities.
            for i in 0..LANES {
                let c = cells[idx[i]];
                for q in 0..3 {
                    out[q][i] = (c[2 * q + 1] - c[2 * q]).mul_add(wu[i], c[2 * q]);
                }
            }
        } else {
            // Two cells per pixel (rows iu and iu + 1); lerp in u on all
            // eight values at once, then in the ratio within each pair.
            for i in 0..LANES {
                let a = cells[idx[i]];
                let b = cells[(idx[i] + nt).min(cells.len() - 1)];
                let mut r = [0f32; 8];
                for k in 0..8 {
                    r[k] = (b[k] - a[k]).mul_add(wu[i], a[k]);
                }
                for q in 0..3 {
                    out[q][i] = (r[2 * q + 1] - r[2 * q]).mul_add(wt[i], r[2 * q]);
                }
            }
        }
        out
    }
}

/// The `lut` strategy prepared for one frame.
pub struct PreparedLut {
    pub consts: Consts,
    pub lut: Lut,
    pub decisions: KernelDecisions,
}

impl PreparedLut {
    pub fn new(fp: &FrameParams, space: &crate::io::PixelSpace, shape: LutShape) -> Self {
        let consts = Consts::new(fp, space);
        let lut = Lut::build(fp, shape);
        let mut decisions = base_decisions(&consts, fp, "lut");
        decisions.lut_dims = if lut.shape.ratio_bits.is_none() { 1 } else { 2 };
        decisions.lut_per_octave = 1 << lut.shape.m;
        decisions.lut_t_nodes = lut.shape.nt() as u16;
        PreparedLut {
            consts,
            lut,
            decisions,
        }
    }
}

impl PreparedKernel for PreparedLut {
    fn map(&self, input: &[[f32; 3]], out: OutputBuffer<'_>) {
        dispatch_map(&self.consts, &self.lut, input, out)
    }

    fn map_yuv420_8(
        &self,
        input: &[[f32; 3]],
        width: usize,
        height: usize,
        out: &mut crate::io::YuvPlanes8,
    ) -> bool {
        super::yuv420::map_linear_420(&self.consts, &self.lut, input, width, height, out);
        true
    }

    fn decisions(&self) -> KernelDecisions {
        self.decisions
    }
}

/// The `lut` strategy with a fixed table shape (benchmarks and tests; the
/// configuration's `mode: lut` picks the shape from the budget instead, see
/// [`super::auto`]).
#[derive(Clone, Copy, Debug)]
pub struct LutKernel(pub LutShape);

impl super::Kernel for LutKernel {
    fn name(&self) -> &'static str {
        "lut"
    }

    /// Declines PQ and HLG displays to `simd` (the decisions say so): see
    /// [`super::auto::Auto::prepare`].
    fn prepare(&self, fp: &FrameParams, space: &crate::io::PixelSpace) -> Box<dyn PreparedKernel> {
        if super::auto::hdr_display(fp) {
            return Box::new(super::simd::PreparedSimd::new(fp, space));
        }
        Box::new(PreparedLut::new(fp, space, self.0))
    }
}

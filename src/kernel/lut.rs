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
//! - axis t = Y′/(Y + Y′) ∈ [0, 0.95] (t = 0: no rod signal, the cone-only
//!   inverse; 0.457: D65 grey; 0.87: the BT.2020 blue primary), uniform
//!   nodes; 1-D tables (one column at the D65 grey value of t) when the
//!   frame's quantities hardly depend on t.
//!
//! The error of a table is not assumed: [`crate::kernel::auto`] measures it
//! per frame against the reference on probe colours, and the tests bound it
//! on real images; `docs/PERFORMANCE.md` lists the sizes.

use super::fast::{Consts, Tone, base_decisions, dispatch_map};
use super::{KernelDecisions, OutputBuffer, PreparedKernel};
use crate::model::FrameParams;
use crate::model::hunt::{ln_lum, unit_response, unit_response_complement};
use crate::model::inverse::display_luminance;

/// The first u node, 2⁻²⁴ cd/m².
pub const Y_LO: f32 = 5.960_464_5e-8;
/// Octaves covered by the u axis (2⁻²⁴ … 2²⁷).
pub const OCTAVES: u32 = 51;
/// Largest tabulated t; larger t (Y′ > 19·Y, no physical colour) clamps.
pub const T_MAX: f32 = 0.95;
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
    let s_scene = n * s.b_cone * rc_unit * unit_response_complement(ln_y, fp.ln_sigma_cone, n);
    let ln_ld = l_e.ln();
    let rd = unit_response(ln_ld, d.ln_sigma_cd, n);
    let s_disp = n * d.b_cd * rd * unit_response_complement(ln_ld, d.ln_sigma_cd, n);
    let e = (s_scene / s_disp.max(1e-30)).min(fp.e_max);
    let f_s = if r_lum > 0.0 { r_rod / r_lum } else { 0.0 };
    let l_rod_d = if y_rod > 0.0 { l_e * y_rod / y } else { 0.0 };
    let r_cd = d.b_cd * rd;
    let r_rd = d.b_rd * unit_response(ln_lum(l_rod_d), d.ln_sigma_rd, n);
    let f_d = r_rd / (r_cd + r_rd);
    let f = ((f_s - f_d) / (1.0 - f_d)).clamp(0.0, 1.0);
    (l_d, e, if f.is_nan() { 0.0 } else { f })
}

/// Table geometry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LutShape {
    /// log2 of the nodes per octave along Y (0–7).
    pub m: u32,
    /// Nodes along t (1 = a 1-D table).
    pub nt: usize,
}

impl LutShape {
    pub fn nodes(&self) -> usize {
        (OCTAVES as usize * (1 << self.m) + 1) * self.nt
    }
}

/// A per-frame table.
#[derive(Clone, Debug)]
pub struct Lut {
    pub shape: LutShape,
    base_bits: u32,
    shift: u32,
    nu: usize,
    t_scale: f32,
    /// `(L_d, e, f, 0)` per node, index `iu·nt + it`.
    nodes: Vec<[f32; 4]>,
}

impl Lut {
    /// Builds the table of one frame from the reference formulas.
    pub fn build(fp: &FrameParams, shape: LutShape) -> Self {
        let m = shape.m.min(7);
        let nt = shape.nt.max(1);
        let shift = 23 - m;
        let nu = OCTAVES as usize * (1 << m) + 1;
        let base_bits = Y_LO.to_bits();
        let ts: Vec<f64> = if nt == 1 {
            vec![T_GREY]
        } else {
            (0..nt).map(|i| T_MAX as f64 * i as f64 / (nt - 1) as f64).collect()
        };
        let mut nodes = vec![[0.0f32; 4]; nu * nt];
        for (it, &t) in ts.iter().enumerate() {
            let q = t / (1.0 - t);
            let mut above = (0.0f32, 1.0f32, 0.0f32);
            for iu in (0..nu).rev() {
                let y = f32::from_bits(base_bits + ((iu as u32) << shift)) as f64;
                let (l, e, f) = if fp.black {
                    (0.0, 1.0, 0.0)
                } else {
                    reference_tone(fp, y, y * q)
                };
                let (e, f) = if l > 0.0 {
                    above = (l as f32, e as f32, f as f32);
                    (e as f32, f as f32)
                } else {
                    (above.1, above.2)
                };
                nodes[iu * nt + it] = [l as f32, e, f, 0.0];
            }
        }
        Lut {
            shape: LutShape { m, nt },
            base_bits,
            shift,
            nu,
            t_scale: if nt == 1 { 0.0 } else { (nt - 1) as f32 / T_MAX },
            nodes,
        }
    }

    /// Interpolated `(L_d, e, f)`.
    #[inline(always)]
    pub fn lookup(&self, y: f32, yr: f32) -> (f32, f32, f32) {
        let d = if y >= Y_LO { y.to_bits() - self.base_bits } else { 0 };
        let iu = ((d >> self.shift) as usize).min(self.nu - 2);
        let wu = ((d & ((1 << self.shift) - 1)) as f32 * f32::from_bits((127 - self.shift) << 23))
            .min(1.0);
        let nt = self.shape.nt;
        if nt == 1 {
            let a = self.nodes[iu];
            let b = self.nodes[iu + 1];
            let l = |k: usize| (b[k] - a[k]).mul_add(wu, a[k]);
            return (l(0), l(1), l(2));
        }
        let t = yr / (y + yr);
        let tf = (t.min(T_MAX) * self.t_scale).max(0.0);
        let it = (tf as usize).min(nt - 2);
        let wt = tf - it as f32;
        let i00 = (iu * nt + it).min(self.nodes.len() - nt - 2);
        let (n00, n01) = (self.nodes[i00], self.nodes[i00 + 1]);
        let (n10, n11) = (self.nodes[i00 + nt], self.nodes[i00 + nt + 1]);
        let l = |k: usize| {
            let a = (n01[k] - n00[k]).mul_add(wt, n00[k]);
            let b = (n11[k] - n10[k]).mul_add(wt, n10[k]);
            (b - a).mul_add(wu, a)
        };
        (l(0), l(1), l(2))
    }
}

impl Tone for Lut {
    #[inline(always)]
    fn tone(&self, _k: &Consts, y: f32, yr: f32) -> (f32, f32, f32) {
        self.lookup(y, yr)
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
        decisions.lut_dims = if lut.shape.nt == 1 { 1 } else { 2 };
        decisions.lut_per_octave = 1 << lut.shape.m;
        decisions.lut_t_nodes = lut.shape.nt as u16;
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

    fn prepare(&self, fp: &FrameParams, space: &crate::io::PixelSpace) -> Box<dyn PreparedKernel> {
        Box::new(PreparedLut::new(fp, space, self.0))
    }
}

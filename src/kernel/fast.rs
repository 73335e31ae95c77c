//! The shared `f32` machinery of the fast strategies: per-frame constants,
//! the block loop (blocks of [`LANES`] pixels in structure-of-arrays form,
//! written as branch-free lane loops so that they vectorise), the colour
//! recomposition (S17–S21) and the encoders (S22), and runtime dispatch
//! (AVX-512 / AVX2+FMA / baseline, chosen once per process by CPUID).
//!
//! A strategy only supplies the three per-pixel quantities that depend on the
//! pixel's cone and rod luminance (Y, Y′): display luminance `L_d` (S15),
//! colour exponent `e` (S17) and achromatic rod share `f` (S18) — see
//! [`Tone`]. Everything else is common.
//!
//! Guards (MODEL_NOTES §7): S0 sanitising in `f32` (NaN → 0, −∞/negative → 0,
//! +∞ → L_ceil, chromaticity-preserving scale above L_ceil); Y ≤ 0 → black;
//! chroma ratios clamped to [0, 10⁶] (larger ratios need X or Z ≥ 10⁶·Y, which
//! no physical stimulus has) so that nothing overflows; `pow` with `c = 0`
//! special-cased; a final non-finite → 0 safety net before encoding.
//! Every per-pixel result depends only on that pixel (block-level shortcuts
//! are exact per lane), so output never depends on how a frame is split.

// Lane loops index several arrays in lock step on purpose (they vectorise).
#![allow(clippy::needless_range_loop)]

use super::approx::{exp2_clamped, log2_pos, pow_clamped};
use super::oetf::{Oetf8, OetfF};
use super::{KernelDecisions, OutputBuffer};
use crate::colour::gamut::BT709_Y;
use crate::colour::{D65, Mat3, mat3_mul, matrix::IDENTITY};
use crate::io::PixelSpace;
use crate::model::{Encoding, FrameParams, OutputEncoding};
use std::sync::{Arc, OnceLock};

/// Pixels per block.
pub const LANES: usize = 32;

/// Largest white-relative chroma ratio the fast paths carry (S17).
pub const CHROMA_MAX: f32 = 1e6;

/// Scene rods are dropped when their largest possible contribution to the
/// mapped response, `|slope|·B_rod`, is below this (response units). The
/// display response changes by at least 7·10⁻³ per unit ln L at display
/// black (n·B_cd·r·(1−r) at 1 cd/m²), so the dropped term moves L_d by
/// < 0.1% at display black and < 0.01% at mid-grey; and with f_s ≤ B_rod/R
/// below the display's own rod share, the achromatic share f is 0 (S18).
pub const ROD_EPS: f64 = 5e-5;

/// `f32` constants of one frame.
#[derive(Clone, Debug)]
pub struct Consts {
    pub black: bool,
    pub to_xyz: [[f32; 3]; 3],
    pub l_ceil: f32,
    pub n: f32,
    pub inv_n: f32,
    pub log2_sigma_c: f32,
    pub log2_sigma_r: f32,
    pub b_c: f32,
    pub b_r: f32,
    pub slope: f32,
    pub offset: f32,
    pub r_max: f32,
    pub b_cd: f32,
    pub b_rd: f32,
    /// log2(s_r/s_c) = n·(log2 σ_rd − log2 σ_cd) (S15's κ without the pixel ratio).
    pub log2_kappa0: f32,
    pub log2_sigma_cd: f32,
    /// `v` of L_clip: (L_clip/σ_cd)^n.
    pub v_clip: f32,
    pub e_max: f32,
    pub w_x: f32,
    pub w_z: f32,
    pub inv_wx: f32,
    pub inv_wz: f32,
    /// Display XYZ (cd/m², before von Kries) → linear RGB of the display's
    /// gamut (BT.709 by default) relative to the display: `rgb = q·xyz + o`
    /// (S19 + S20 folded).
    pub q: [[f32; 3]; 3],
    pub o: [f32; 3],
    /// The Y row of the gamut's RGB → XYZ matrix (S21's luminance).
    pub gamut_w: [f32; 3],
    /// Gamut RGB → the signal's primaries, when they differ (P3 in BT.2020).
    pub to_container: Option<[[f32; 3]; 3]>,
    /// Scene rods modelled (false: `|slope|·B_rod < ROD_EPS`).
    pub rods: bool,
    /// The display (for the `f64` encoding of HLG output, see [`dispatch_map_isa`]).
    pub display: crate::model::DisplayParams,
    /// The PQ signal table of this display, for a PQ display.
    pub pq: Option<Arc<super::oetf::PqTable>>,
}

fn m32(m: &Mat3) -> [[f32; 3]; 3] {
    m.map(|r| r.map(|v| v as f32))
}

impl Consts {
    pub fn new(fp: &FrameParams, space: &PixelSpace) -> Self {
        let d = &fp.display;
        let n = fp.n;
        let vk = fp.von_kries.unwrap_or(IDENTITY);
        let span = d.peak - d.black;
        // The display's gamut matrix (for BT.709 the very constant of S20).
        let g = &d.xyz_to_gamut;
        let m = mat3_mul(g, &vk).map(|r| r.map(|v| v / span));
        let w65 = D65.to_xyz_unit_y();
        let o: [f64; 3] = std::array::from_fn(|i| {
            -d.black * (0..3).map(|j| g[i][j] * w65[j]).sum::<f64>() / span
        });
        let w = fp.scene_white;
        Consts {
            black: fp.black,
            to_xyz: m32(&space.to_xyz()),
            l_ceil: fp.model.l_ceil as f32,
            n: n as f32,
            inv_n: (1.0 / n) as f32,
            log2_sigma_c: fp.sigma_cone.log2() as f32,
            log2_sigma_r: fp.sigma_rod.log2() as f32,
            b_c: fp.state.b_cone as f32,
            b_r: fp.state.b_rod as f32,
            slope: fp.slope as f32,
            offset: fp.offset as f32,
            r_max: ((d.b_cd + d.b_rd) * (1.0 - 1e-6)) as f32,
            b_cd: d.b_cd as f32,
            b_rd: d.b_rd as f32,
            log2_kappa0: (n * (d.sigma_rd.log2() - d.sigma_cd.log2())) as f32,
            log2_sigma_cd: d.sigma_cd.log2() as f32,
            v_clip: (d.l_clip / d.sigma_cd).powf(n) as f32,
            e_max: fp.e_max as f32,
            w_x: w[0] as f32,
            w_z: w[2] as f32,
            inv_wx: (1.0 / w[0]) as f32,
            inv_wz: (1.0 / w[2]) as f32,
            q: m32(&m),
            o: o.map(|v| v as f32),
            gamut_w: d.gamut_y.map(|v| v as f32),
            to_container: d.gamut_to_container.as_ref().map(m32),
            rods: fp.slope.abs() * fp.state.b_rod >= ROD_EPS,
            display: *d,
            pq: (d.transfer == Some(crate::model::DisplayTransfer::Pq))
                .then(|| Arc::new(super::oetf::PqTable::new(d.peak, d.black))),
        }
    }

    /// S0 in `f32`: input pixel → sanitised XYZ.
    #[inline(always)]
    pub fn sanitized_xyz(&self, p: [f32; 3]) -> [f32; 3] {
        let m = &self.to_xyz;
        let v: [f32; 3] = std::array::from_fn(|i| {
            let c = m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2];
            let c = if c == f32::INFINITY {
                self.l_ceil
            } else {
                c.max(0.0)
            };
            if c.is_nan() { 0.0 } else { c }
        });
        v
    }

    /// The chromaticity-preserving scale of S0 for a pixel above L_ceil.
    #[inline(always)]
    pub fn ceil_scaled(&self, v: [f32; 3]) -> [f32; 3] {
        let mx = v[0].max(v[1]).max(v[2]);
        let s = if mx > self.l_ceil {
            self.l_ceil / mx
        } else {
            1.0
        };
        v.map(|c| (c * s).min(self.l_ceil))
    }
}

/// S2: rod luminance `Y′ = max(0, −0.702X + 1.039Y + 0.433Z)` (seed eq. 4).
#[inline(always)]
pub fn rod(x: f32, y: f32, z: f32) -> f32 {
    (-0.702f32)
        .mul_add(x, 1.039f32.mul_add(y, 0.433 * z))
        .max(0.0)
}

/// The per-pixel quantities a strategy computes from (Y, Y′), for a block.
pub trait Tone: Send + Sync {
    /// `(L_d, e, f)` of each lane, for `Y > 0`, `Y′ ≥ 0` (finite,
    /// sanitised); `L_d = 0` means display black.
    fn tone_block(&self, k: &Consts, y: &[f32; LANES], yr: &[f32; LANES]) -> [[f32; LANES]; 3];
}

/// Direct `f32` evaluation of S10–S18 with the approximations of
/// [`super::approx`] (the `simd` strategy).
#[derive(Clone, Copy, Debug, Default)]
pub struct Direct;

impl Tone for Direct {
    #[inline(always)]
    fn tone_block(&self, k: &Consts, y: &[f32; LANES], yr: &[f32; LANES]) -> [[f32; LANES]; 3] {
        if k.rods {
            direct_tone::<true>(k, y, yr)
        } else {
            direct_tone::<false>(k, y, yr)
        }
    }
}

/// One step of a lane loop: `[f32; LANES]` whose lane `i` is `e`.
macro_rules! lanes {
    ($i:ident => $e:expr) => {{
        let mut o = [0.0f32; LANES];
        for $i in 0..LANES {
            o[$i] = $e;
        }
        o
    }};
}

/// S10–S18 in `f32` for a block (see [`Direct`]); `RODS = false` drops the
/// scene rods (and with them the achromatic share, f = 0; see [`ROD_EPS`]).
///
/// Written step by step over the lanes (each step one loop, the values of a
/// lane computed by the same operations in the same order as a scalar
/// evaluation would): with [`LANES`] = 32 each step is two independent
/// vectors, so the CPU overlaps the long-latency divisions, square root and
/// log2/exp2 polynomials of both, where one loop over whole lanes ran a
/// single chain per vector.
#[inline(always)]
pub fn direct_tone<const RODS: bool>(
    k: &Consts,
    y: &[f32; LANES],
    yr: &[f32; LANES],
) -> [[f32; LANES]; 3] {
    // The logs without log2's special-value selects: y > 0 and y' ≥ 0 are
    // finite here; subnormal luminances (< 1.2·10⁻³⁸ cd/m²) count as the
    // smallest normal one, and y' = 0 keeps its log of −∞.
    let ly = lanes!(i => log2_pos(y[i]));
    let lyr = lanes!(i => if yr[i] > 0.0 {
        log2_pos(yr[i])
    } else {
        f32::NEG_INFINITY
    });
    // S10, S11 (eqs. 1, 2, 5), logistic form: q = (σ/L)^n, r = 1/(1+q), 1−r = q/(1+q).
    // The argument is finite (ly is). Within [−126, 127] the clamped exp2
    // is exp2; beyond it (a luminance some 40 decades from σ) it keeps
    // 2^127, so r ≈ 6·10⁻³⁹ where exp2's ∞ gave 0 (and q·r stays finite).
    let qc = lanes!(i => exp2_clamped(k.n * (k.log2_sigma_c - ly[i])));
    let rc = lanes!(i => 1.0 / (1.0 + qc[i]));
    let r_rod = if RODS {
        // Y′ = 0 (log −∞) has no rod response: the full exp2's +∞ gave 0
        // there; elsewhere the argument is finite and in range.
        lanes!(i => if yr[i] > 0.0 {
            k.b_r / (1.0 + exp2_clamped(k.n * (k.log2_sigma_r - lyr[i])))
        } else {
            0.0
        })
    } else {
        [0.0; LANES]
    };
    let r_lum = lanes!(i => k.b_c.mul_add(rc[i], r_rod[i]));
    // S14 (eqs. 24, 25, compress rule), clamped to [0, R_max,d).
    let rp = lanes!(i => k.slope.mul_add(r_lum[i], k.offset).max(0.0).min(k.r_max));
    // S15 (eqs. 28–33), normalised by max(κ, 1) so that f32 never overflows:
    // κ·s = min(κ, 1), s = 1/max(κ, 1); s = 0 is the cone-only case (Y′ = 0).
    // One exp2 for both: 2^min(lk, 0) and 2^−max(lk, 0) are 2^−|lk| and 1.
    let lk = lanes!(i => k.n.mul_add(ly[i] - lyr[i], k.log2_kappa0).clamp(-99.657, 99.657));
    let t = lanes!(i => exp2_clamped(-lk[i].abs()));
    let ks = lanes!(i => if lk[i] < 0.0 { t[i] } else { 1.0 });
    let s = lanes!(i => if yr[i] > 0.0 {
        if lk[i] < 0.0 { 1.0 } else { t[i] }
    } else {
        0.0
    });
    // The root of the quadratic without cancellation for the sign of b
    // (one division).
    let v = lanes!(i => {
        let (rp, s, ks) = (rp[i], s[i], ks[i]);
        let a = (k.b_cd + k.b_rd - rp) * s;
        let b = k.b_cd * ks + (k.b_rd - rp) * s - rp * ks;
        let c = rp * ks;
        let sd = (b * b + 4.0 * a * c).sqrt();
        let pos = b >= 0.0;
        let num = if pos { 2.0 * c } else { sd - b };
        let den = if pos { b + sd } else { 2.0 * a };
        num / den
    });
    let v = lanes!(i => if rp[i] > 0.0 && v[i] > 0.0 {
        v[i].min(k.v_clip)
    } else {
        0.0
    });
    let ld = lanes!(i => {
        // Below 2^−126 cd/m² the clamp keeps 2^−126: display black either way.
        let ld = exp2_clamped(log2_pos(v[i]).mul_add(k.inv_n, k.log2_sigma_cd));
        if v[i] > 0.0 { ld } else { 0.0 }
    });
    // S17 (eq. 7): S_s = n·B_c·r(1−r); at the display (σ_cd/L_d)^n = 1/v, so
    // r_d = v/(1+v), 1 − r_d = 1/(1+v) and S_d = n·B_cd·v/(1+v)².
    // e = S_s/max(S_d, 10⁻³⁰) with the (1+v)² moved to the numerator: one
    // division (v ≤ v_clip, so (1+v)² stays finite).
    let e = lanes!(i => {
        let s_s = k.b_c * rc[i] * (qc[i] * rc[i]);
        let sq = (1.0 + v[i]) * (1.0 + v[i]);
        let den = (k.b_cd * v[i]).max(1e-30 * sq);
        (s_s * sq / den).min(k.e_max)
    });
    // S18 (eq. 34, D11): display rod response r(L_d·Y′/Y; σ_rd) = v/(v + κ).
    let f = if RODS {
        // f = (f_s − f_d)/(1 − f_d) in the 0/0-free form of
        // model::pixel::colour_terms: 1 − (R_cone/R_lum)·(1 + r_rd/r_cd),
        // with R_cone = B_c·r_c and, for v > 0, r_rd/r_cd =
        // (B_rd/B_cd)·s(1+v)/(vs + κs) (r_cd = B_cd·v/(1+v), r_rd =
        // B_rd·vs/(vs + κs)); for v = 0 the rod term is 0. Over one
        // denominator, one division where there were three. R_lum = 0 gives
        // +∞ or NaN, that is f = 0 after the clamp, as before.
        // B_cd = I0/(I0 + A_d) > 0 for the display's finite adaptation
        // (model::display), so the ratio is finite.
        let rd_cd = k.b_rd / k.b_cd;
        lanes!(i => {
            let vs = v[i] * s[i];
            let d = vs + ks[i];
            let rod = if v[i] > 0.0 { rd_cd * s[i] * (1.0 + v[i]) } else { 0.0 };
            let f = 1.0 - (k.b_c * rc[i]) * (d + rod) / (r_lum[i] * d);
            if f.is_nan() { 0.0 } else { f.clamp(0.0, 1.0) }
        })
    } else {
        [0.0; LANES]
    };
    let mut o = [[0.0f32; LANES]; 3];
    for i in 0..LANES {
        (o[0][i], o[1][i], o[2][i]) = if ld[i] > 0.0 {
            (ld[i], e[i], f[i])
        } else {
            (0.0, 1.0, 0.0)
        };
    }
    o
}

/// Which encoders a prepared fast kernel carries (built once per process).
#[derive(Clone, Debug)]
pub struct Encoders {
    pub srgb8: Arc<Oetf8>,
    pub bt1886_8: Arc<Oetf8>,
    pub srgb_f: Arc<OetfF>,
    pub bt1886_f: Arc<OetfF>,
}

impl Encoders {
    /// The process-wide tables (a few tens of kB, built on first use).
    pub fn get() -> &'static Encoders {
        static E: OnceLock<Encoders> = OnceLock::new();
        E.get_or_init(|| Encoders {
            srgb8: Arc::new(Oetf8::new(Encoding::Srgb)),
            bt1886_8: Arc::new(Oetf8::new(Encoding::Bt1886)),
            srgb_f: Arc::new(OetfF::new(Encoding::Srgb)),
            bt1886_f: Arc::new(OetfF::new(Encoding::Bt1886)),
        })
    }

    pub fn table8(&self, enc: Encoding) -> &Oetf8 {
        match enc {
            Encoding::Srgb => &self.srgb8,
            Encoding::Bt1886 => &self.bt1886_8,
        }
    }

    pub fn table_f(&self, enc: Encoding) -> &OetfF {
        match enc {
            Encoding::Srgb => &self.srgb_f,
            Encoding::Bt1886 => &self.bt1886_f,
        }
    }
}

/// Display-linear RGB of one block of pixels (S0–S21).
///
/// `input` holds at most [`LANES`] pixels; lanes past its end are zero (black).
#[inline(always)]
pub fn block_linear<T: Tone>(k: &Consts, tone: &T, input: &[[f32; 3]]) -> [[f32; LANES]; 3] {
    let mut c = [[0.0f32; LANES]; 3];
    for (i, p) in input.iter().take(LANES).enumerate() {
        (c[0][i], c[1][i], c[2][i]) = (p[0], p[1], p[2]);
    }
    block_planar(k, tone, &c)
}

/// [`block_linear`] of a block given as planes (`[R, G, B]` or `[X, Y, Z]`,
/// each over the lanes), as the Y'CbCr decode delivers it: no transposition.
#[inline(always)]
pub fn block_planar<T: Tone>(k: &Consts, tone: &T, c: &[[f32; LANES]; 3]) -> [[f32; LANES]; 3] {
    let (mut x, mut y, mut z, mut yr) = ([0.0f32; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    let mut over = false;
    for i in 0..LANES {
        let s = k.sanitized_xyz([c[0][i], c[1][i], c[2][i]]);
        x[i] = s[0];
        y[i] = s[1];
        z[i] = s[2];
        over |= s[0].max(s[1]).max(s[2]) > k.l_ceil;
    }
    if over {
        for i in 0..LANES {
            [x[i], y[i], z[i]] = k.ceil_scaled([x[i], y[i], z[i]]);
        }
    }
    for i in 0..LANES {
        yr[i] = rod(x[i], y[i], z[i]);
    }
    // Y ≤ 0 (S15/S17) is black: the tone of a positive stand-in is
    // computed for such lanes and discarded, keeping the loops branch-free.
    let mut yt = [1.0f32; LANES];
    for i in 0..LANES {
        yt[i] = if y[i] > 0.0 { y[i] } else { 1.0 };
    }
    let [mut ld, e, f] = tone.tone_block(k, &yt, &yr);
    for i in 0..LANES {
        ld[i] = if y[i] > 0.0 && !k.black { ld[i] } else { 0.0 };
    }
    // Chroma ratios c (S17), raised to e unless e = 1 for the whole block
    // (per lane `c^1 = c` exactly, so the shortcut never changes a result).
    let (mut cx, mut cz) = ([0.0f32; LANES], [0.0f32; LANES]);
    for i in 0..LANES {
        let inv_y = if y[i] > 0.0 { 1.0 / y[i] } else { 0.0 };
        cx[i] = (x[i] * inv_y * k.inv_wx).min(CHROMA_MAX);
        cz[i] = (z[i] * inv_y * k.inv_wz).min(CHROMA_MAX);
    }
    let mut all_one = true;
    for v in &e {
        all_one &= *v == 1.0;
    }
    if !all_one {
        for i in 0..LANES {
            let one = e[i] == 1.0;
            let px = pow_clamped(cx[i], e[i]);
            let pz = pow_clamped(cz[i], e[i]);
            cx[i] = if one { cx[i] } else { px };
            cz[i] = if one { cz[i] } else { pz };
        }
    }
    // S18 recomposition, S19 + S20 (one matrix), S21 gamut mapping.
    let mut rgb = [[0.0f32; LANES]; 3];
    let q = &k.q;
    for i in 0..LANES {
        let fc = 1.0 - f[i];
        let xd = ld[i] * k.w_x * fc.mul_add(cx[i], f[i]);
        let zd = ld[i] * k.w_z * fc.mul_add(cz[i], f[i]);
        let yd = ld[i];
        for c in 0..3 {
            rgb[c][i] = q[c][0].mul_add(xd, q[c][1].mul_add(yd, q[c][2].mul_add(zd, k.o[c])));
        }
    }
    // Lane by lane with non-short-circuit `&` (NaN is outside): in the
    // criterion bench's build, the loop over channels then lanes with `&&`
    // was vectorised across the three channels, one 3-element gather per
    // lane (a tenth of this function; docs/PERFORMANCE.md, sixth session).
    let mut inside = true;
    for i in 0..LANES {
        for ch in &rgb {
            inside &= (ch[i] >= 0.0) & (ch[i] <= 1.0);
        }
    }
    if !inside {
        for i in 0..LANES {
            let g = gamut_with([rgb[0][i], rgb[1][i], rgb[2][i]], k.gamut_w);
            for c in 0..3 {
                rgb[c][i] = g[c];
            }
        }
    }
    if let Some(m) = &k.to_container {
        // A gamut inside the signal's (P3 in BT.2020): exact up to rounding.
        for i in 0..LANES {
            let v = [rgb[0][i], rgb[1][i], rgb[2][i]];
            for c in 0..3 {
                rgb[c][i] = m[c][0]
                    .mul_add(v[0], m[c][1].mul_add(v[1], m[c][2] * v[2]))
                    .clamp(0.0, 1.0);
            }
        }
    }
    rgb
}

/// S21 in `f32`: desaturate toward the grey of equal BT.709 luminance; in-gamut
/// colours unchanged; non-finite → black.
#[inline(always)]
pub fn gamut(rgb: [f32; 3]) -> [f32; 3] {
    gamut_with(rgb, BT709_Y.map(|v| v as f32))
}

/// [`gamut`] with the luminance weights `w` of the display's primaries.
#[inline(always)]
pub fn gamut_with(rgb: [f32; 3], w: [f32; 3]) -> [f32; 3] {
    let inside = (rgb[0] >= 0.0 && rgb[0] <= 1.0)
        & (rgb[1] >= 0.0 && rgb[1] <= 1.0)
        & (rgb[2] >= 0.0 && rgb[2] <= 1.0);
    let y = w[0].mul_add(rgb[0], w[1].mul_add(rgb[1], w[2] * rgb[2]));
    let mut t = 1.0f32;
    for &c in &rgb {
        let tc = if c > 1.0 {
            (1.0 - y) / (c - y)
        } else if c < 0.0 {
            y / (y - c)
        } else {
            1.0
        };
        t = t.min(tc);
    }
    let mapped = rgb.map(|c| t.mul_add(c - y, y).clamp(0.0, 1.0));
    let out = if inside { rgb } else { mapped };
    let out = if !inside && y >= 1.0 { [1.0; 3] } else { out };
    if !inside && !(y > 0.0) { [0.0; 3] } else { out }
}

/// The generic frame loop: blocks of [`LANES`] pixels into `out`; `block`
/// computes one block's display-linear RGB.
#[inline(always)]
fn map_frame<F: Fn(&[[f32; 3]]) -> [[f32; LANES]; 3]>(
    block: F,
    input: &[[f32; 3]],
    out: OutputBuffer<'_>,
) {
    let enc = Encoders::get();
    match out {
        OutputBuffer::Encoded8(dst, e) => {
            let t = enc.table8(e);
            for (src, dst) in input.chunks(LANES).zip(dst.chunks_mut(LANES)) {
                let rgb = block(src);
                // Not `rgb.map(..)`: see `kernel::yuv::rows_generic`.
                let c = [
                    t.encode_block(&rgb[0]),
                    t.encode_block(&rgb[1]),
                    t.encode_block(&rgb[2]),
                ];
                for (i, o) in dst.iter_mut().enumerate() {
                    *o = [c[0][i], c[1][i], c[2][i]];
                }
            }
        }
        OutputBuffer::Encoded16(dst, e) => {
            // HDR encodings were handled by `dispatch_map_isa`.
            let t = enc.table_f(e.sdr().unwrap_or(Encoding::Bt1886));
            for (src, dst) in input.chunks(LANES).zip(dst.chunks_mut(LANES)) {
                let rgb = block(src);
                let q = |ch: &[f32; LANES]| {
                    let e = t.encode_block(ch);
                    let mut o = [0u16; LANES];
                    for i in 0..LANES {
                        o[i] = e[i].mul_add(65535.0, 0.5) as u16;
                    }
                    o
                };
                let c = [q(&rgb[0]), q(&rgb[1]), q(&rgb[2])];
                for (i, o) in dst.iter_mut().enumerate() {
                    *o = [c[0][i], c[1][i], c[2][i]];
                }
            }
        }
        OutputBuffer::DisplayLinear(dst) => {
            for (src, dst) in input.chunks(LANES).zip(dst.chunks_mut(LANES)) {
                let rgb = block(src);
                for (i, o) in dst.iter_mut().enumerate() {
                    *o = [rgb[0][i], rgb[1][i], rgb[2][i]];
                }
            }
        }
    }
}

/// The instruction sets the fast paths are compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// x86-64 baseline (SSE2), or any other architecture.
    Baseline,
    /// x86-64-v3: AVX2 + FMA.
    Avx2,
    /// x86-64-v4: AVX-512 (F, BW, DQ, VL) + AVX2 + FMA.
    Avx512,
}

impl Isa {
    pub fn name(self) -> &'static str {
        match self {
            Isa::Baseline => "baseline",
            Isa::Avx2 => "avx2+fma",
            Isa::Avx512 => "avx512",
        }
    }
}

/// The best instruction set of this CPU (CPUID, once per process; the
/// environment variable `ADAPTONE_ISA=baseline|avx2` caps it, for tests and
/// benchmarks).
pub fn isa() -> Isa {
    static I: OnceLock<Isa> = OnceLock::new();
    *I.get_or_init(|| {
        #[allow(unused_mut)]
        let mut best = Isa::Baseline;
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                best = Isa::Avx2;
                if std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512bw")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl")
                {
                    best = Isa::Avx512;
                }
            }
        }
        match std::env::var("ADAPTONE_ISA").as_deref() {
            Ok("baseline") => Isa::Baseline,
            Ok("avx2") if best != Isa::Baseline => Isa::Avx2,
            _ => best,
        }
    })
}

/// Name of the instruction set [`dispatch_map`] uses here.
pub fn arch_name() -> &'static str {
    isa().name()
}

macro_rules! isa_variant {
    ($block:ident, $planar:ident, $map:ident, $feat:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[inline(never)]
        #[target_feature(enable = $feat)]
        pub(crate) fn $block<T: Tone>(k: &Consts, tone: &T, src: &[[f32; 3]]) -> [[f32; LANES]; 3] {
            block_linear(k, tone, src)
        }

        #[cfg(target_arch = "x86_64")]
        #[inline(never)]
        #[target_feature(enable = $feat)]
        pub(crate) fn $planar<T: Tone>(
            k: &Consts,
            tone: &T,
            c: &[[f32; LANES]; 3],
        ) -> [[f32; LANES]; 3] {
            block_planar(k, tone, c)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $feat)]
        fn $map<T: Tone>(k: &Consts, tone: &T, input: &[[f32; 3]], out: OutputBuffer<'_>) {
            // The closure inherits `$feat`, so calling `$block` is safe here.
            map_frame(|src| $block(k, tone, src), input, out)
        }
    };
}

isa_variant!(block_avx2, planar_avx2, map_avx2, "avx2,fma");
isa_variant!(
    block_avx512,
    planar_avx512,
    map_avx512,
    "avx512f,avx512bw,avx512dq,avx512vl,avx2,fma"
);

#[inline(never)]
pub(crate) fn block_baseline<T: Tone>(k: &Consts, tone: &T, src: &[[f32; 3]]) -> [[f32; LANES]; 3] {
    block_linear(k, tone, src)
}

#[inline(never)]
pub(crate) fn planar_baseline<T: Tone>(
    k: &Consts,
    tone: &T,
    c: &[[f32; LANES]; 3],
) -> [[f32; LANES]; 3] {
    block_planar(k, tone, c)
}

/// Runs the frame loop under the best instruction set of this CPU (runtime
/// dispatch: AVX-512 when present, else AVX2+FMA, else the baseline).
pub fn dispatch_map<T: Tone>(k: &Consts, tone: &T, input: &[[f32; 3]], out: OutputBuffer<'_>) {
    dispatch_map_isa(isa(), k, tone, input, out)
}

/// [`dispatch_map`] with a chosen instruction set (capped at what this CPU
/// has). Every set gives the same bits: `mul_add` is a fused multiply-add
/// everywhere (on the baseline through the C library's `fmaf`, correctly
/// rounded but slow — a known cost of CPUs without FMA).
pub fn dispatch_map_isa<T: Tone>(
    want: Isa,
    k: &Consts,
    tone: &T,
    input: &[[f32; 3]],
    out: OutputBuffer<'_>,
) {
    // PQ: the display's PQ table on the display-linear result. HLG (its
    // OOTF mixes channels), or PQ for a display whose table was not built:
    // the `f64` encoding.
    let out = match out {
        OutputBuffer::Encoded16(dst, OutputEncoding::Pq) if k.pq.is_some() => {
            let t = k.pq.as_deref().expect("checked");
            let mut lin = vec![[0f32; 3]; dst.len()];
            dispatch_map_isa(want, k, tone, input, OutputBuffer::DisplayLinear(&mut lin));
            for (src, dst) in lin.chunks(LANES).zip(dst.chunks_mut(LANES)) {
                let mut ch = [[0f32; LANES]; 3];
                for (i, p) in src.iter().enumerate() {
                    for c in 0..3 {
                        ch[c][i] = p[c];
                    }
                }
                let e = ch.map(|c| t.encode_block(&c));
                for (i, o) in dst.iter_mut().enumerate() {
                    *o = [0, 1, 2].map(|c| e[c][i].clamp(0.0, 1.0).mul_add(65535.0, 0.5) as u16);
                }
            }
            return;
        }
        OutputBuffer::Encoded16(dst, enc) if enc.is_hdr() => {
            let mut lin = vec![[0f32; 3]; dst.len()];
            dispatch_map_isa(want, k, tone, input, OutputBuffer::DisplayLinear(&mut lin));
            for (o, l) in dst.iter_mut().zip(&lin) {
                let e = crate::model::output::encode_output(l.map(f64::from), enc, &k.display);
                *o = e.map(|v| crate::model::output::quantize(v, 16));
            }
            return;
        }
        other => other,
    };
    let have = isa();
    let use_isa = match (want, have) {
        (Isa::Avx512, Isa::Avx512) => Isa::Avx512,
        (Isa::Avx512 | Isa::Avx2, Isa::Avx512 | Isa::Avx2) => Isa::Avx2,
        _ => Isa::Baseline,
    };
    match use_isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: Avx512 is used only when `isa()` detected every feature
        // `map_avx512` is compiled for.
        Isa::Avx512 => unsafe { map_avx512(k, tone, input, out) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: Avx2 is used only when `isa()` detected AVX2 and FMA.
        Isa::Avx2 => unsafe { map_avx2(k, tone, input, out) },
        _ => map_frame(|src| block_baseline(k, tone, src), input, out),
    }
}

/// Decisions common to both fast strategies.
pub fn base_decisions(k: &Consts, fp: &FrameParams, strategy: &'static str) -> KernelDecisions {
    KernelDecisions {
        strategy,
        rods: k.rods,
        cones_only_colour: !k.rods,
        von_kries: fp.von_kries.is_some(),
        lut_dims: 0,
        lut_per_octave: 0,
        lut_t_nodes: 0,
        isa: arch_name(),
        probe_max_delta_e: None,
    }
}

//! The per-pixel reference evaluation in `f64` (MODEL_NOTES S10, S11, S14,
//! S15, S17, S18): scene XYZ in cd/m² → display XYZ in cd/m² (before von
//! Kries). Simple and equation-shaped: this is the oracle every fast kernel
//! is measured against.

use super::frame::FrameParams;
use super::hunt::{ln_lum, unit_response, unit_response_complement};
use super::input::{rod_luminance, sanitize_xyz};
use super::inverse::display_luminance;

/// The intermediate values of one pixel (for tests and diagnostics).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelTrace {
    /// Sanitised input (S0).
    pub xyz: [f64; 3],
    pub y: f64,
    pub y_rod: f64,
    /// Scene responses (S11; eqs. 2, 5).
    pub r_cone: f64,
    pub r_rod: f64,
    /// Mapped response R' (S14; eqs. 24, 25).
    pub r_mapped: f64,
    /// Display luminance (S15; eq. 28), cd/m².
    pub l_d: f64,
    /// Colour exponent e = min(e_max, S_s/S_d) (S17; eq. 7).
    pub e: f64,
    /// Achromatic (rod) share f (S18; eq. 34).
    pub f: f64,
    /// Display XYZ, cd/m² (before von Kries).
    pub out: [f64; 3],
}

/// S17 and S18 for a pixel shown at display luminance `l_d` > 0: the colour
/// exponent `e` and the achromatic (rod) share `f`. `rc_unit` is the scene
/// cone unit response r(Y; σ_cone), `r_cone`/`r_lum` the scene responses.
#[inline]
pub fn colour_terms(
    fp: &FrameParams,
    y: f64,
    y_rod: f64,
    rc_unit: f64,
    r_cone: f64,
    r_lum: f64,
    l_d: f64,
) -> (f64, f64) {
    let n = fp.n;
    let s = &fp.state;
    let d = &fp.display;
    let ln_y = ln_lum(y);
    // S17 (eqs. 6, 7): S = n·B·r·(1 − r) for scene and display.
    let s_scene = n * s.b_cone * rc_unit * unit_response_complement(ln_y, fp.ln_sigma_cone, n);
    let ln_ld = l_d.ln();
    let rd = unit_response(ln_ld, d.ln_sigma_cd, n);
    let s_disp = n * d.b_cd * rd * unit_response_complement(ln_ld, d.ln_sigma_cd, n);
    let e = (s_scene / s_disp.max(1e-30)).min(fp.e_max);

    // S18 (eq. 34, D11): the excess rod share is shown achromatic,
    // f = (f_s − f_d)/(1 − f_d) with f_s = R_rod/R_lum and f_d the display
    // observer's rod share at (L_d, L_d/ρ_L). Written as
    // f = 1 − (1 − f_s)/(1 − f_d) = 1 − (R_cone/R_lum)·(1 + r_rd/r_cd), which
    // is the same number without the 0/0 of f_d → 1 (pixels whose rod signal
    // dwarfs their cone signal; MODEL_NOTES' "f_d ≪ 1" holds only near
    // neutral ratios).
    let l_rod_d = if y_rod > 0.0 { l_d * y_rod / y } else { 0.0 };
    let r_cd = d.b_cd * rd;
    let r_rd = d.b_rd * unit_response(ln_lum(l_rod_d), d.ln_sigma_rd, n);
    let cone_share = if r_lum > 0.0 { r_cone / r_lum } else { 1.0 };
    let f = if cone_share <= 0.0 {
        1.0
    } else if r_cd > 0.0 {
        let excess = 1.0 - cone_share * (1.0 + r_rd / r_cd);
        if excess.is_nan() {
            0.0
        } else {
            excess.clamp(0.0, 1.0)
        }
    } else {
        // No cone response on the display at all: everything left is rod.
        1.0 - cone_share
    };
    (e, f)
}

/// Evaluates one pixel and returns its display XYZ (cd/m², before von Kries).
#[inline]
pub fn evaluate(fp: &FrameParams, xyz: [f64; 3]) -> [f64; 3] {
    trace(fp, xyz).out
}

/// Evaluates one pixel, keeping every intermediate value.
pub fn trace(fp: &FrameParams, xyz_in: [f64; 3]) -> PixelTrace {
    let xyz = sanitize_xyz(xyz_in, &fp.model);
    let y = xyz[1];
    let y_rod = rod_luminance(xyz);
    let mut t = PixelTrace {
        xyz,
        y,
        y_rod,
        r_cone: 0.0,
        r_rod: 0.0,
        r_mapped: 0.0,
        l_d: 0.0,
        e: 0.0,
        f: 0.0,
        out: [0.0; 3],
    };
    // Display black before any exposure (D6), and Y = 0 (S15: black; also
    // S17: the chroma ratios are undefined).
    if fp.black || !(y > 0.0) {
        return t;
    }
    let n = fp.n;
    let s = &fp.state;
    let d = &fp.display;
    let (ln_y, ln_yr) = (ln_lum(y), ln_lum(y_rod));

    // S10, S11 (eqs. 1, 2, 5).
    let rc_unit = unit_response(ln_y, fp.ln_sigma_cone, n);
    t.r_cone = s.b_cone * rc_unit;
    t.r_rod = s.b_rod * unit_response(ln_yr, fp.ln_sigma_rod, n);
    let r_lum = t.r_cone + t.r_rod;

    // S14 (eqs. 24, 25 and the compress rule).
    t.r_mapped = fp.map_response(r_lum);

    // S15 (eqs. 28–33).
    t.l_d = display_luminance(t.r_mapped, y, y_rod, d, n);
    if t.l_d <= 0.0 {
        return t;
    }

    let (e, f) = colour_terms(fp, y, y_rod, rc_unit, t.r_cone, r_lum, t.l_d);
    t.e = e;
    t.f = f;

    // White-relative chroma ratios c = (X/(Y·w_x), 1, Z/(Y·w_z)) raised to e.
    let w = fp.scene_white;
    let cx = (xyz[0] / (y * w[0])).powf(t.e);
    let cz = (xyz[2] / (y * w[2])).powf(t.e);
    let (fc, fa) = (1.0 - t.f, t.f);
    t.out = [
        t.l_d * w[0] * (fc * cx + fa),
        t.l_d,
        t.l_d * w[2] * (fc * cz + fa),
    ];
    t
}

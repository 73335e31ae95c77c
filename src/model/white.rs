//! The scene's adapting white, estimated from a frame (issue 10; ADDED: the
//! paper takes the scene white as given, eqs. 35–36).
//!
//! # The estimator ([`Estimator::USED`] = [`Estimator::NeutralShades`], chosen by measurement)
//!
//! 1. **Samples.** The frame is decimated to at most [`MAX_SAMPLES`] pixels
//!    on a regular grid ([`sample_stride`]); a pixel counts when it is finite
//!    and its luminance is at least `l_floor`, the same pixels the luminance
//!    statistic (S3) averages.
//! 2. **Near-neutral pixels only.** A pixel enters the estimate only when its
//!    chromaticity lies within [`PIXEL_DUV`] of the Planckian locus (CIE 1960
//!    uv) between [`CCT_MIN`] and [`CCT_MAX`]: what a neutral surface can look
//!    like under a thermal or daylight source. A saturated surface (a red
//!    wall, foliage, sky) is far from the locus and is left out, so one
//!    coloured surface filling the frame cannot pull the white towards itself
//!    (the "grey pixels" idea of camera white balance; Yang, Gao & Li 2015).
//! 3. **Shades of grey** (Finlayson & Trezzi 2004) over those pixels, in cone
//!    (HPE LMS) space: `LMS_w = (mean LMS⁶)^(1/6)`, each counted pixel once,
//!    as the luminance statistic counts it. The Minkowski norm p = 6 sits
//!    between grey world (p = 1) and white patch (p = ∞): bright near-neutral
//!    surfaces count most, without one highlight deciding. It does not depend
//!    on the exposure (a common scale of all pixels cancels).
//! 4. **Bound.** The estimate's (CCT, Duv) is clamped to `[CCT_MIN, CCT_MAX]`
//!    and `|Duv| ≤ `[`WHITE_DUV`], so the white the eye adapts to is always a
//!    plausible illuminant.
//! 5. **No evidence.** With fewer than [`MIN_NEUTRAL_SHARE`] of the counted
//!    pixels near the locus, the frame gives no estimate (`None`): the eye
//!    keeps the white it is adapted to.
//!
//! `adaptone bench white` measures every [`Estimator`] on the same synthetic
//! scenes (the 24 ColorChecker colours under nine illuminants, and scenes
//! dominated by one saturated colour) and prints the table that chose this
//! one; docs/MODEL.md keeps the figures.

use super::chromatic::HPE_D65;
use crate::colour::{Mat3, Xy, mat3_inverse, mat3_vec};
use std::sync::OnceLock;

/// At most this many pixels of a frame are sampled (a regular grid).
pub const MAX_SAMPLES: usize = 1 << 16;
/// Lowest correlated colour temperature of a white, K (candle and oil-lamp
/// flames are 1800–2000 K).
pub const CCT_MIN: f64 = 1600.0;
/// Highest correlated colour temperature of a white, K (north-sky light).
pub const CCT_MAX: f64 = 15000.0;
/// A pixel is near-neutral when its distance to the Planckian locus is at
/// most this (CIE 1960 uv).
pub const PIXEL_DUV: f64 = 0.02;
/// The estimated white's largest distance to the Planckian locus (the
/// daylight locus is at Duv ≈ +0.003; ANSI C78.377 calls lamps within
/// ±0.006 white).
pub const WHITE_DUV: f64 = 0.01;
/// Fewer near-neutral pixels than this share of the counted ones: no estimate.
pub const MIN_NEUTRAL_SHARE: f64 = 0.02;

/// CIE 1960 UCS (u, v) of a chromaticity.
pub fn uv_of_xy(c: Xy) -> [f64; 2] {
    let d = -2.0 * c.x + 12.0 * c.y + 3.0;
    [4.0 * c.x / d, 6.0 * c.y / d]
}

/// The chromaticity of CIE 1960 (u, v).
pub fn xy_of_uv(uv: [f64; 2]) -> Xy {
    let d = 2.0 * uv[0] - 8.0 * uv[1] + 4.0;
    Xy::new(3.0 * uv[0] / d, 2.0 * uv[1] / d)
}

/// The chromaticity of XYZ (`None` for black or non-finite values).
pub fn xy_of_xyz(v: [f64; 3]) -> Option<Xy> {
    let s = v[0] + v[1] + v[2];
    (s.is_finite() && s > 0.0 && v[1] > 0.0).then(|| Xy::new(v[0] / s, v[1] / s))
}

/// The Planckian locus in CIE 1960 uv, Krystek's rational approximation
/// (Krystek 1985, *Color Res. Appl.* 10(1); |Δuv| < 10⁻⁴ for 1000–15 000 K).
pub fn planck_uv(t: f64) -> [f64; 2] {
    let u = (0.860117757 + 1.54118254e-4 * t + 1.28641212e-7 * t * t)
        / (1.0 + 8.42420235e-4 * t + 7.08145163e-7 * t * t);
    let v = (0.317398726 + 4.22806245e-5 * t + 4.20481691e-8 * t * t)
        / (1.0 - 2.89741816e-5 * t + 1.61456053e-7 * t * t);
    [u, v]
}

/// The unit normal of the locus at `t`, pointing to +v (the green side:
/// positive Duv, where the daylight locus lies).
fn planck_normal(t: f64) -> [f64; 2] {
    let h = t * 1e-4;
    let (a, b) = (planck_uv(t - h), planck_uv(t + h));
    let (du, dv) = (b[0] - a[0], b[1] - a[1]);
    let n = (du * du + dv * dv).sqrt();
    let (nu, nv) = (-dv / n, du / n);
    if nv >= 0.0 { [nu, nv] } else { [-nu, -nv] }
}

/// Correlated colour temperature (K) and Duv (signed distance to the locus
/// in uv, + on the green side) of a chromaticity: the closest point of the
/// locus between 1000 and 15 000 K, found by a scan in mired and a
/// golden-section refinement.
pub fn cct_duv(c: Xy) -> (f64, f64) {
    let uv = uv_of_xy(c);
    let d2 = |mired: f64| {
        let p = planck_uv(1e6 / mired);
        (p[0] - uv[0]).powi(2) + (p[1] - uv[1]).powi(2)
    };
    let (lo, hi) = (1e6 / 15000.0, 1e6 / 1000.0);
    let steps = 120;
    let step = (hi - lo) / steps as f64;
    let best = (0..=steps)
        .map(|k| lo + k as f64 * step)
        .min_by(|a, b| d2(*a).total_cmp(&d2(*b)))
        .unwrap_or(lo);
    let (mut a, mut b) = ((best - step).max(lo), (best + step).min(hi));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (m1, m2) = (b - g * (b - a), a + g * (b - a));
        if d2(m1) < d2(m2) {
            b = m2;
        } else {
            a = m1;
        }
    }
    let t = 1e6 / (0.5 * (a + b));
    let p = planck_uv(t);
    let n = planck_normal(t);
    let duv = (uv[0] - p[0]) * n[0] + (uv[1] - p[1]) * n[1];
    (t, duv)
}

/// The chromaticity at `duv` from the locus at `t` K.
pub fn from_cct_duv(t: f64, duv: f64) -> Xy {
    let p = planck_uv(t);
    let n = planck_normal(t);
    xy_of_uv([p[0] + duv * n[0], p[1] + duv * n[1]])
}

/// Step 4: the nearest plausible white (CCT in `[CCT_MIN, CCT_MAX]`,
/// `|Duv| ≤ WHITE_DUV`); a chromaticity already inside is returned as is.
pub fn bound_white(c: Xy) -> Xy {
    let (t, duv) = cct_duv(c);
    if (CCT_MIN..=CCT_MAX).contains(&t) && duv.abs() <= WHITE_DUV {
        return c;
    }
    from_cct_duv(t.clamp(CCT_MIN, CCT_MAX), duv.clamp(-WHITE_DUV, WHITE_DUV))
}

/// The near-neutral region of the uv plane as a grid of cells (built once).
struct NeutralGrid {
    cells: Vec<bool>,
}

const GRID_U: (f64, f64, usize) = (0.12, 0.42, 300);
const GRID_V: (f64, f64, usize) = (0.24, 0.40, 160);

impl NeutralGrid {
    fn get() -> &'static NeutralGrid {
        static GRID: OnceLock<NeutralGrid> = OnceLock::new();
        GRID.get_or_init(|| {
            let mut cells = vec![false; GRID_U.2 * GRID_V.2];
            for j in 0..GRID_V.2 {
                for i in 0..GRID_U.2 {
                    let u = GRID_U.0 + (i as f64 + 0.5) * (GRID_U.1 - GRID_U.0) / GRID_U.2 as f64;
                    let v = GRID_V.0 + (j as f64 + 0.5) * (GRID_V.1 - GRID_V.0) / GRID_V.2 as f64;
                    let (t, duv) = cct_duv(xy_of_uv([u, v]));
                    cells[j * GRID_U.2 + i] =
                        (CCT_MIN..=CCT_MAX).contains(&t) && duv.abs() <= PIXEL_DUV;
                }
            }
            NeutralGrid { cells }
        })
    }

    /// Whether a chromaticity (as uv) is near the locus (to a cell, 10⁻³).
    fn contains(&self, uv: [f64; 2]) -> bool {
        let fi = (uv[0] - GRID_U.0) / (GRID_U.1 - GRID_U.0) * GRID_U.2 as f64;
        let fj = (uv[1] - GRID_V.0) / (GRID_V.1 - GRID_V.0) * GRID_V.2 as f64;
        if !(fi >= 0.0 && fj >= 0.0 && fi < GRID_U.2 as f64 && fj < GRID_V.2 as f64) {
            return false;
        }
        self.cells[fj as usize * GRID_U.2 + fi as usize]
    }
}

/// Whether a pixel's chromaticity is near-neutral (step 2).
pub fn is_near_neutral(xyz: [f64; 3]) -> bool {
    xy_of_xyz(xyz).is_some_and(|c| NeutralGrid::get().contains(uv_of_xy(c)))
}

/// The grid step of [`MAX_SAMPLES`]: every `s`-th pixel of every `s`-th row.
pub fn sample_stride(width: usize, height: usize) -> usize {
    let n = width.max(1) * height.max(1);
    let mut s = 1;
    while n.div_ceil(s * s) > MAX_SAMPLES {
        s += 1;
    }
    s
}

/// The estimators `adaptone bench white` compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Estimator {
    /// Mean XYZ of every pixel (Buchsbaum 1980).
    GreyWorld,
    /// Geometric mean of LMS of every pixel.
    LogGreyWorld,
    /// Minkowski mean, p = 6, of LMS (Finlayson & Trezzi 2004).
    ShadesOfGrey,
    /// Mean XYZ of the brightest 2 % of pixels (white patch, Land's retinex).
    WhitePatch,
    /// Mean XYZ of the near-neutral pixels.
    NeutralMean,
    /// Geometric mean of LMS of the near-neutral pixels.
    NeutralLog,
    /// Minkowski mean, p = 6, of LMS of the near-neutral pixels.
    NeutralShades,
    /// Mean XYZ of the brightest 5 % of the near-neutral pixels.
    NeutralBright,
    /// [`Estimator::NeutralShades`] without the brightest 1 % of the
    /// near-neutral pixels (light sources and specular highlights).
    NeutralShadesTrim,
}

impl Estimator {
    /// The estimator the pipeline uses (chosen by `adaptone bench white`).
    pub const USED: Estimator = Estimator::NeutralShadesTrim;

    pub const ALL: [Estimator; 9] = [
        Estimator::GreyWorld,
        Estimator::LogGreyWorld,
        Estimator::ShadesOfGrey,
        Estimator::WhitePatch,
        Estimator::NeutralMean,
        Estimator::NeutralLog,
        Estimator::NeutralShades,
        Estimator::NeutralBright,
        Estimator::NeutralShadesTrim,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Estimator::GreyWorld => "grey world",
            Estimator::LogGreyWorld => "grey world, log",
            Estimator::ShadesOfGrey => "shades of grey p=6",
            Estimator::WhitePatch => "white patch 2 %",
            Estimator::NeutralMean => "near-neutral, mean",
            Estimator::NeutralLog => "near-neutral, log",
            Estimator::NeutralShades => "near-neutral, p=6",
            Estimator::NeutralBright => "near-neutral, brightest 5 %",
            Estimator::NeutralShadesTrim => "near-neutral, p=6, top 1 % out (used)",
        }
    }
}

fn hpe_inv() -> &'static Mat3 {
    static INV: OnceLock<Mat3> = OnceLock::new();
    INV.get_or_init(|| mat3_inverse(&HPE_D65).expect("HPE is invertible"))
}

/// HPE LMS → chromaticity.
pub fn xy_of_lms(lms: [f64; 3]) -> Option<Xy> {
    xy_of_xyz(mat3_vec(hpe_inv(), lms))
}

/// The counted pixels of one frame (sanitised XYZ, cd/m²), in a fixed order.
#[derive(Clone, Debug, Default)]
pub struct WhiteSamples {
    xyz: Vec<[f64; 3]>,
}

impl WhiteSamples {
    pub fn with_capacity(n: usize) -> Self {
        WhiteSamples {
            xyz: Vec::with_capacity(n.min(MAX_SAMPLES)),
        }
    }

    /// Adds a sanitised pixel; counted only if `Y ≥ l_floor` (step 1).
    #[inline]
    pub fn push(&mut self, xyz: [f64; 3], l_floor: f64) {
        if xyz[1] >= l_floor && xyz.iter().all(|v| v.is_finite() && *v >= 0.0) {
            self.xyz.push(xyz);
        }
    }

    pub fn len(&self) -> usize {
        self.xyz.len()
    }

    pub fn is_empty(&self) -> bool {
        self.xyz.is_empty()
    }

    /// The bounded estimate of `e` (steps 2–5 for the near-neutral ones),
    /// `None` without enough evidence.
    pub fn estimate(&self, e: Estimator) -> Option<Xy> {
        self.estimate_unbounded(e).map(bound_white)
    }

    /// The estimate before step 4's bound.
    pub fn estimate_unbounded(&self, e: Estimator) -> Option<Xy> {
        if self.xyz.is_empty() {
            return None;
        }
        let neutral = || -> Option<Vec<[f64; 3]>> {
            let v: Vec<[f64; 3]> = self
                .xyz
                .iter()
                .copied()
                .filter(|p| is_near_neutral(*p))
                .collect();
            (v.len() as f64 >= MIN_NEUTRAL_SHARE * self.xyz.len() as f64 && !v.is_empty())
                .then_some(v)
        };
        match e {
            Estimator::GreyWorld => xy_of_xyz(mean(&self.xyz)),
            Estimator::LogGreyWorld => xy_of_lms(log_mean_lms(&self.xyz)?),
            Estimator::ShadesOfGrey => xy_of_lms(minkowski_lms(&self.xyz, 6.0)),
            Estimator::WhitePatch => xy_of_xyz(mean(&brightest(&self.xyz, 0.02))),
            Estimator::NeutralMean => xy_of_xyz(mean(&neutral()?)),
            Estimator::NeutralLog => xy_of_lms(log_mean_lms(&neutral()?)?),
            Estimator::NeutralShades => xy_of_lms(minkowski_lms(&neutral()?, 6.0)),
            Estimator::NeutralBright => xy_of_xyz(mean(&brightest(&neutral()?, 0.05))),
            Estimator::NeutralShadesTrim => {
                xy_of_lms(minkowski_lms(&trimmed(neutral()?, 0.01), 6.0))
            }
        }
    }
}

/// `(mean LMS^p)^(1/p)`, LMS scaled by the largest Y first (no overflow).
fn minkowski_lms(v: &[[f64; 3]], p: f64) -> [f64; 3] {
    let scale = v.iter().map(|c| c[1]).fold(0.0f64, f64::max).max(1e-300);
    let mut s = [0.0; 3];
    for c in v {
        let lms = mat3_vec(&HPE_D65, c.map(|x| x / scale));
        for k in 0..3 {
            s[k] += lms[k].max(0.0).powf(p);
        }
    }
    s.map(|c| (c / v.len().max(1) as f64).powf(1.0 / p))
}

/// The pixels whose Y is in the top `share` (at least one).
fn brightest(v: &[[f64; 3]], share: f64) -> Vec<[f64; 3]> {
    let mut ys: Vec<f64> = v.iter().map(|c| c[1]).collect();
    ys.sort_by(f64::total_cmp);
    let k = ((ys.len() as f64) * (1.0 - share)) as usize;
    let thr = ys[k.min(ys.len() - 1)];
    v.iter().copied().filter(|c| c[1] >= thr).collect()
}

/// The pixels without the top `share` by Y.
fn trimmed(v: Vec<[f64; 3]>, share: f64) -> Vec<[f64; 3]> {
    let mut ys: Vec<f64> = v.iter().map(|c| c[1]).collect();
    ys.sort_by(f64::total_cmp);
    let k = ((ys.len() as f64) * (1.0 - share)) as usize;
    let thr = ys[k.min(ys.len() - 1)];
    let kept: Vec<[f64; 3]> = v.iter().copied().filter(|c| c[1] < thr).collect();
    if kept.is_empty() { v } else { kept }
}

fn mean(v: &[[f64; 3]]) -> [f64; 3] {
    let mut s = [0.0; 3];
    for p in v {
        for k in 0..3 {
            s[k] += p[k];
        }
    }
    s.map(|c| c / v.len().max(1) as f64)
}

/// `exp(mean ln LMS)` over pixels whose three cone signals are > 0.
fn log_mean_lms(v: &[[f64; 3]]) -> Option<[f64; 3]> {
    let mut s = [0.0; 3];
    let mut n = 0u64;
    for p in v {
        let lms = mat3_vec(&HPE_D65, *p);
        if lms.iter().all(|c| *c > 0.0) {
            for k in 0..3 {
                s[k] += lms[k].ln();
            }
            n += 1;
        }
    }
    (n > 0).then(|| s.map(|c| (c / n as f64).exp()))
}

/// Distance of two chromaticities in CIE 1976 u′v′.
pub fn delta_uv_prime(a: Xy, b: Xy) -> f64 {
    let up = |c: Xy| {
        let d = -2.0 * c.x + 12.0 * c.y + 3.0;
        [4.0 * c.x / d, 9.0 * c.y / d]
    };
    let (p, q) = (up(a), up(b));
    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
}

/// Angle in degrees between two whites as HPE LMS vectors (the colour
/// constancy literature's "angular error", here in cone space).
pub fn angular_error(a: Xy, b: Xy) -> f64 {
    let (p, q) = (
        mat3_vec(&HPE_D65, a.to_xyz_unit_y()),
        mat3_vec(&HPE_D65, b.to_xyz_unit_y()),
    );
    let dot: f64 = (0..3).map(|k| p[k] * q[k]).sum();
    let n = |v: [f64; 3]| v.iter().map(|c| c * c).sum::<f64>().sqrt();
    (dot / (n(p) * n(q))).clamp(-1.0, 1.0).acos().to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::D65;

    #[test]
    fn locus_matches_published_points() {
        // D65: CCT 6504 K, Duv +0.0032 (CIE 15:2004 / Ohno 2014).
        let (t, duv) = cct_duv(D65);
        assert!((t - 6504.0).abs() < 15.0, "{t}");
        assert!((duv - 0.0032).abs() < 3e-4, "{duv}");
        // Illuminant A is a 2856 K Planckian radiator: Duv ≈ 0.
        let (t, duv) = cct_duv(Xy::new(0.44757, 0.40745));
        assert!((t - 2856.0).abs() < 10.0, "{t}");
        assert!(duv.abs() < 3e-4, "{duv}");
        // from_cct_duv inverts cct_duv.
        let c = from_cct_duv(4000.0, -0.006);
        let (t, duv) = cct_duv(c);
        assert!(
            (t - 4000.0).abs() < 1.0 && (duv + 0.006).abs() < 1e-6,
            "{t} {duv}"
        );
    }

    #[test]
    fn bound_keeps_whites_and_pulls_colours_to_the_band() {
        assert_eq!(bound_white(D65), D65);
        let red = Xy::new(0.60, 0.32);
        let b = bound_white(red);
        let (_, duv) = cct_duv(b);
        assert!((duv.abs() - WHITE_DUV).abs() < 1e-6, "{duv}");
        let blue = bound_white(Xy::new(0.2, 0.2));
        let (t, _) = cct_duv(blue);
        assert!(t <= CCT_MAX + 1.0, "{t}");
    }

    #[test]
    fn near_neutral_band() {
        let px = |c: Xy, y: f64| c.to_xyz_unit_y().map(|v| v * y);
        assert!(is_near_neutral(px(D65, 10.0)));
        assert!(is_near_neutral(px(Xy::new(0.44757, 0.40745), 3.0)));
        assert!(!is_near_neutral(px(Xy::new(0.60, 0.32), 3.0)), "red");
        assert!(!is_near_neutral(px(Xy::new(0.30, 0.60), 3.0)), "green");
        assert!(!is_near_neutral([0.0; 3]));
    }

    #[test]
    fn grey_scene_under_a_gives_a_and_no_evidence_gives_none() {
        let a = Xy::new(0.44757, 0.40745);
        let mut s = WhiteSamples::default();
        for k in 1..100 {
            s.push(a.to_xyz_unit_y().map(|v| v * k as f64), 1e-6);
        }
        let w = s.estimate(Estimator::NeutralLog).unwrap();
        assert!(delta_uv_prime(w, a) < 1e-9, "{w:?}");
        let mut red = WhiteSamples::default();
        for k in 1..100 {
            red.push(
                Xy::new(0.6, 0.32).to_xyz_unit_y().map(|v| v * k as f64),
                1e-6,
            );
        }
        assert_eq!(red.estimate(Estimator::NeutralLog), None);
        assert!(red.estimate(Estimator::GreyWorld).is_some());
    }

    #[test]
    fn stride_bounds_the_samples() {
        assert_eq!(sample_stride(320, 200), 1);
        for (w, h) in [(1920, 1080), (3840, 2160), (1240, 846), (7, 100_000)] {
            let s = sample_stride(w, h);
            assert!(
                w.div_ceil(s) * h.div_ceil(s) <= MAX_SAMPLES + w + h,
                "{w}×{h}: {s}"
            );
            assert!(s == 1 || (w * h).div_ceil((s - 1) * (s - 1)) > MAX_SAMPLES);
        }
    }

    /// A red wall filling 80 % of a D65-lit frame, with grey and coloured
    /// objects in the rest: the estimate stays within 0.005 (u′v′) of D65,
    /// while grey world is pulled far towards red.
    #[test]
    fn a_red_wall_keeps_its_colour() {
        let chart = crate::metrics::white::chart_xyz();
        let mut s = WhiteSamples::default();
        let mut k = 0u32;
        let mut px = |xyz: [f64; 3], n: usize, s: &mut WhiteSamples| {
            for _ in 0..n {
                k = k.wrapping_mul(1664525).wrapping_add(1013904223);
                let shade = 20.0 + 80.0 * (k >> 8) as f64 / (1u32 << 24) as f64;
                s.push(xyz.map(|c| c * shade), 1e-6);
            }
        };
        px(chart[14], 8000, &mut s); // red
        for i in [18, 19, 20, 21, 22, 2, 3, 10] {
            px(chart[i], 250, &mut s);
        }
        let w = s.estimate(Estimator::USED).unwrap();
        assert!(
            delta_uv_prime(w, D65) < 0.005,
            "{w:?}: {}",
            delta_uv_prime(w, D65)
        );
        let g = s.estimate(Estimator::GreyWorld).unwrap();
        assert!(delta_uv_prime(g, D65) > 0.03, "grey world {g:?}");
    }

    /// The measurement that chose the estimator: its figures hold.
    #[test]
    fn chosen_estimator_beats_grey_world_on_the_synthetic_scenes() {
        let rows = crate::metrics::white::measure();
        let get = |e: Estimator| rows.iter().find(|r| r.estimator == e).unwrap();
        let (used, grey) = (get(Estimator::USED), get(Estimator::GreyWorld));
        assert!(used.median < 2.0 && used.median < grey.median, "{used:?}");
        assert!(used.mean < grey.mean, "{used:?} {grey:?}");
        assert!(used.dominated_median < 0.01, "{used:?}");
        assert!(grey.dominated_median > 0.03, "{grey:?}");
        // Every estimate is a plausible white.
        assert!(crate::metrics::white::assume_d65_median() > 5.0);
    }
}

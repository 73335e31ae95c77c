//! The inverse adaptation model: display luminance from a display response
//! (MODEL_NOTES S15; seed eqs. 28–33; D10).
//!
//! With `u = L_d^n`, the display observer's response to a pixel whose rod
//! luminance is `L_d/ρ_L` (ρ_L = Y/Y' of the scene pixel) is
//! `R' = B_cd·u/(u + s_c) + B_rd·u/(u + ρ·s_r)`, `s = σ^n`, `ρ = ρ_L^n`.
//! Clearing denominators gives seed eq. 28, `a·u² + b·u + c = 0`, with
//! eqs. 29–33 exactly as printed (derived in docs/MODEL.md). It is solved
//! here in the normalised unknown `v = u/s_c` with `κ = ρ·s_r/s_c`:
//!
//! `a = B_cd + B_rd − R'`, `b = B_cd·κ + B_rd − R'(1 + κ)`, `c = −R'·κ`.

use super::display::DisplayParams;

/// Bounds of κ, so that b² and 4a|c| stay finite even in f32 (S15).
pub const KAPPA_MIN: f64 = 1e-30;
pub const KAPPA_MAX: f64 = 1e30;

/// The positive root `v` of `a·v² + b·v + c = 0` for a response `r` and a
/// normalised rod weight `kappa` (`None` = no rod signal, ρ_L = ∞).
///
/// Stable in every case: `D = b² + 4a|c|` is a sum of non-negatives, and the
/// root is taken in the form without cancellation for the sign of `b`.
/// `r ≤ 0` gives 0; `r ≥` the largest response gives +∞.
#[inline]
pub fn solve_v(r: f64, kappa: Option<f64>, b_cd: f64, b_rd: f64) -> f64 {
    if !(r > 0.0) {
        return 0.0;
    }
    match kappa {
        None => {
            // Cone-only: R' = B_cd·v/(v + 1).
            if r < b_cd {
                r / (b_cd - r)
            } else {
                f64::INFINITY
            }
        }
        Some(k) => {
            let k = k.clamp(KAPPA_MIN, KAPPA_MAX);
            let a = b_cd + b_rd - r; // eq. 29 (normalised)
            if !(a > 0.0) {
                return f64::INFINITY;
            }
            let b = b_cd * k + b_rd - r * (1.0 + k); // eqs. 30–32
            let c_abs = r * k; // eq. 33: c = −R'·κ
            let d = b * b + 4.0 * a * c_abs;
            let sd = d.sqrt();
            if b >= 0.0 {
                2.0 * c_abs / (b + sd)
            } else {
                (sd - b) / (2.0 * a)
            }
        }
    }
}

/// `κ = (σ_rd/σ_cd)^n · (Y/Y')^n`, or `None` when the pixel has no rod signal.
#[inline]
pub fn kappa(y: f64, y_rod: f64, d: &DisplayParams, n: f64) -> Option<f64> {
    if y_rod > 0.0 {
        Some((n * (y.ln() - y_rod.ln() + d.ln_sigma_rd - d.ln_sigma_cd)).exp())
    } else {
        None
    }
}

/// Display luminance `L_d = σ_cd·v^{1/n}` in cd/m² for the mapped response
/// `r` of a pixel with cone and rod luminance `y`, `y_rod`; clamped to
/// `[0, l_clip]`.
#[inline]
pub fn display_luminance(r: f64, y: f64, y_rod: f64, d: &DisplayParams, n: f64) -> f64 {
    let v = solve_v(r, kappa(y, y_rod, d, n), d.b_cd, d.b_rd);
    if v == 0.0 {
        return 0.0;
    }
    (d.sigma_cd * v.powf(1.0 / n)).min(d.l_clip)
}

/// The literal quadratic formula `(−b + √(b² − 4ac))/(2a)` (oracle 12 only:
/// it loses every digit in f32 when `b² ≫ 4ac`).
pub fn solve_v_naive_f32(r: f32, k: f32, b_cd: f32, b_rd: f32) -> f32 {
    let a = b_cd + b_rd - r;
    let b = b_cd * k + b_rd - r * (1.0 + k);
    let c = -r * k;
    (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)
}

/// The stable solution in f32 (oracle 12).
pub fn solve_v_stable_f32(r: f32, k: f32, b_cd: f32, b_rd: f32) -> f32 {
    let a = b_cd + b_rd - r;
    let b = b_cd * k + b_rd - r * (1.0 + k);
    let c_abs = r * k;
    let sd = (b * b + 4.0 * a * c_abs).sqrt();
    if b >= 0.0 {
        2.0 * c_abs / (b + sd)
    } else {
        (sd - b) / (2.0 * a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Display, ModelParams};

    fn resp_v(v: f64, k: Option<f64>, b_cd: f64, b_rd: f64) -> f64 {
        match k {
            None => b_cd * v / (v + 1.0),
            Some(k) => b_cd * v / (v + 1.0) + b_rd * v / (v + k.clamp(KAPPA_MIN, KAPPA_MAX)),
        }
    }

    /// Oracle 11: residual of the stable root over ratios and responses.
    #[test]
    fn oracle11_quadratic_residual() {
        let p = ModelParams::default();
        let d = DisplayParams::new(&Display::default(), &p);
        let ratios = [
            1e-12,
            1e-6,
            0.5,
            1.0,
            1.186,
            2.0,
            1e3,
            1e6,
            1e12,
            f64::INFINITY,
        ];
        let r_max = d.b_cd + d.b_rd;
        let mut worst: f64 = 0.0;
        for &ratio in &ratios {
            let k = if ratio.is_finite() {
                Some(((d.s_r / d.s_c).ln() + p.n * ratio.ln()).exp())
            } else {
                None
            };
            let top = match k {
                None => d.b_cd,
                Some(_) => r_max,
            } * (1.0 - 1e-9);
            let mut r: f64 = 1e-12;
            while r < top {
                for rr in [r, top] {
                    let v = solve_v(rr, k, d.b_cd, d.b_rd);
                    assert!(v.is_finite() && v > 0.0, "ratio {ratio} r {rr}: v {v}");
                    let res = (resp_v(v, k, d.b_cd, d.b_rd) - rr).abs() / rr;
                    worst = worst.max(res);
                }
                r *= 1.7;
            }
        }
        assert!(worst <= 1e-12, "worst residual {worst:e}");
        // Reference points.
        let w = display_luminance(d.w_d, 1.0, 1.0, &d, p.n);
        assert!((w - 100.0).abs() < 1e-9, "{w}");
        let k = display_luminance(d.k_d, 1.0, 1.0, &d, p.n);
        assert!((k - 1.0).abs() < 1e-12, "{k}");
    }

    /// Oracle 11: agrees with bisection on R_d(L, L/ρ_L) = R'.
    #[test]
    fn oracle11_matches_bisection() {
        let p = ModelParams::default();
        let d = DisplayParams::new(&Display::default(), &p);
        for (y, yr) in [(1.0, 0.8433), (1.0, 2.0), (1.0, 1e-4), (5.0, 0.0)] {
            for target in [1e-6, 1e-3, 0.05, 0.15, 0.2230357, 0.5] {
                let ratio = if yr > 0.0 { y / yr } else { f64::INFINITY };
                let resp = |l: f64| d.response(l, l / ratio, p.n);
                if target >= resp(d.l_clip) {
                    continue;
                }
                let (mut lo, mut hi) = (0.0, d.l_clip);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if resp(mid) < target {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                let l = display_luminance(target, y, yr, &d, p.n);
                assert!(
                    (l - lo).abs() <= 1e-9 * lo.max(1e-300),
                    "{y},{yr},{target}: {l} vs {lo}"
                );
            }
        }
    }

    /// Oracle 12: the stable root in f32 at R' = 1e-7, ratio 1.
    #[test]
    fn oracle12_stable_root_in_f32() {
        let p = ModelParams::default();
        let d = DisplayParams::new(&Display::default(), &p);
        let k = (d.s_r / d.s_c) as f32;
        let exact = solve_v(1e-7, Some(k as f64), d.b_cd, d.b_rd);
        let stable = solve_v_stable_f32(1e-7, k, d.b_cd as f32, d.b_rd as f32) as f64;
        let naive = solve_v_naive_f32(1e-7, k, d.b_cd as f32, d.b_rd as f32) as f64;
        let err = |v: f64| (v - exact).abs() / exact;
        assert!(err(stable) <= 1e-5, "stable {:e}", err(stable));
        assert!(err(naive) > 1e-2, "naive should fail, {:e}", err(naive));
    }

    #[test]
    fn degenerate_inputs() {
        assert_eq!(solve_v(0.0, Some(1.0), 1.0, 0.002), 0.0);
        assert_eq!(solve_v(-1.0, None, 1.0, 0.002), 0.0);
        assert_eq!(solve_v(f64::NAN, Some(1.0), 1.0, 0.002), 0.0);
        assert_eq!(solve_v(1.0, None, 1.0, 0.002), f64::INFINITY);
        assert_eq!(solve_v(1.002, Some(1.0), 1.0, 0.002), f64::INFINITY);
        // a → 0 with b ≥ 0 stays finite (linear root).
        let v = solve_v(1.0 + 0.002 - 1e-15, Some(1e30), 1.0, 0.002);
        assert!(v.is_finite());
    }
}

//! Hunt's half-saturation constants and the photoreceptor response
//! (MODEL_NOTES S8, S10; seed eqs. 1, 2, 18–23).

/// Seed eq. 18 numerator constant, `5·2^{1/n}` for n = 0.73 (Hunt's F_L).
pub const SIGMA_CONE_NUM: f64 = 12.9223;
/// Seed eq. 19 constant, `0.1·5^{1/3}`.
pub const SIGMA_CONE_GAMMA: f64 = 0.171;
/// Seed eq. 20 numerator constant (Hunt's 2^{1/n} = 2.58446; the paper,
/// pfstmo and HDR Toolbox print 2.5874; KEPT as printed).
pub const SIGMA_ROD_NUM: f64 = 2.5874;
/// Seed eq. 20 linear term, 3800·5.
pub const SIGMA_ROD_LIN: f64 = 19000.0;
/// Seed eq. 21 constant, `0.2·5^{1/6}`.
pub const SIGMA_ROD_GAMMA: f64 = 0.2615;
/// Seed eq. 23: `par_rod = 1/(5·10⁵·A + 1)` (pfstmo's 5·10⁴ is a deviation).
pub const ROD_PAR_SCALE: f64 = 5e5;

/// σ_cone(A), seed eqs. 18, 19, 22:
/// `σ = 12.9223·A / (k⁴·A + 0.171·(1−k⁴)²·A^{1/3})`, `k = 1/(5A + 1)`.
///
/// Evaluated without cancellation: `k⁴ = exp(−4·ln1p(5A))` and
/// `1 − k⁴ = −expm1(−4·ln1p(5A))`. `A` must be > 0 (the state is floored at
/// 10⁻⁶); the limit for A → 0⁺ is 12.9223 cd/m².
#[inline]
pub fn sigma_cone(a: f64) -> f64 {
    let l = -4.0 * (5.0 * a).ln_1p();
    let k4 = l.exp();
    let one_minus_k4 = -l.exp_m1();
    SIGMA_CONE_NUM * a / (k4 * a + SIGMA_CONE_GAMMA * one_minus_k4 * one_minus_k4 * a.cbrt())
}

/// σ_rod(A), seed eqs. 20, 21, 23:
/// `σ = 2.5874·A / (19000·j²·A + 0.2615·(1−j²)⁴·A^{1/6})`, `j = 1/(5·10⁵A + 1)`.
///
/// `j² = exp(−2·ln1p(5e5·A))`, `1 − j² = −expm1(−2·ln1p(5e5·A))`. Limit for
/// A → 0⁺: 2.5874/19000 = 1.36179·10⁻⁴ cd/m².
#[inline]
pub fn sigma_rod(a: f64) -> f64 {
    let l = -2.0 * (ROD_PAR_SCALE * a).ln_1p();
    let j2 = l.exp();
    let q = -l.exp_m1();
    let q2 = q * q;
    SIGMA_ROD_NUM * a / (SIGMA_ROD_LIN * j2 * a + SIGMA_ROD_GAMMA * q2 * q2 * a.powf(1.0 / 6.0))
}

/// The unit response `r = L^n/(L^n + σ^n)` (seed eq. 1 with R_max = 1), in
/// logistic form `1/(1 + exp(n·(ln σ − ln L)))` (S10): never overflows, and
/// `r(0) = 0` exactly (exp(+∞) = ∞).
#[inline]
pub fn unit_response(ln_l: f64, ln_sigma: f64, n: f64) -> f64 {
    1.0 / (1.0 + (n * (ln_sigma - ln_l)).exp())
}

/// `1 − r`, computed directly (no subtraction).
#[inline]
pub fn unit_response_complement(ln_l: f64, ln_sigma: f64, n: f64) -> f64 {
    1.0 / (1.0 + (n * (ln_l - ln_sigma)).exp())
}

/// `ln L`, with `ln 0 = −∞` (so that the logistic gives exactly 0).
#[inline]
pub fn ln_lum(l: f64) -> f64 {
    if l > 0.0 { l.ln() } else { f64::NEG_INFINITY }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle 7: Hunt constants and limits.
    #[test]
    fn oracle7_hunt_constants() {
        let n = 0.73f64;
        assert!((5.0 * 2f64.powf(1.0 / n) - 12.92230).abs() < 1e-4);
        assert!((0.1 * 5f64.cbrt() - SIGMA_CONE_GAMMA).abs() < 1e-3);
        assert!((0.2 * 5f64.powf(1.0 / 6.0) - SIGMA_ROD_GAMMA).abs() < 1e-4);
        assert!(
            (sigma_cone(25.0) - 646.106).abs() < 0.01,
            "{}",
            sigma_cone(25.0)
        );
        assert!((sigma_cone(1e-12) - 12.9223).abs() < 1e-6);
        // σ_rod(A → 0⁺) = 2.5874/19000 = 1.36179e-4, reached only for
        // A ≪ 2·10⁻⁶; at A = 10⁻⁹ eq. 20 itself gives 1.36315e-4 (+0.1%).
        let lim = sigma_rod(1e-13);
        assert!((lim / (2.5874 / 19000.0) - 1.0).abs() < 1e-6, "{lim}");
        let at = sigma_rod(1e-9);
        assert!((at - 1.36315e-4).abs() / 1.36315e-4 < 1e-5, "{at}");
    }

    /// MODEL_NOTES §8.2 σ table (prototype values, printed to 6 s.f.).
    #[test]
    fn sigma_table() {
        let table = [
            (1e-3, 13.0936, 0.0312609),
            (0.01, 13.7690, 0.213156),
            (1.0, 75.3453, 9.89445),
            (20.0, 556.797, 120.111),
            (25.0, 646.106, 144.658),
            (1000.0, 7556.90, 3128.90),
            (1e4, 35076.0, 21317.0),
            (1e8, 1.62808e7, 4.5926e7),
        ];
        for (a, sc, sr) in table {
            assert!(
                (sigma_cone(a) / sc - 1.0).abs() < 2e-5,
                "σ_cone({a}) = {}",
                sigma_cone(a)
            );
            assert!(
                (sigma_rod(a) / sr - 1.0).abs() < 5e-5,
                "σ_rod({a}) = {}",
                sigma_rod(a)
            );
        }
    }

    #[test]
    fn response_is_stable_at_the_extremes() {
        let n = 0.73;
        assert_eq!(unit_response(ln_lum(0.0), 1.0f64.ln(), n), 0.0);
        assert_eq!(unit_response_complement(ln_lum(0.0), 1.0f64.ln(), n), 1.0);
        let r = unit_response(1e300f64.ln(), 1e-300f64.ln(), n);
        assert_eq!(r, 1.0);
        // Half response at σ.
        assert!((unit_response(5f64.ln(), 5f64.ln(), n) - 0.5).abs() < 1e-15);
        // Agrees with the algebraic form where that form is safe.
        let (l, s) = (37.0f64, 120.0f64);
        let direct = l.powf(n) / (l.powf(n) + s.powf(n));
        assert!((unit_response(l.ln(), s.ln(), n) - direct).abs() < 1e-15);
    }
}

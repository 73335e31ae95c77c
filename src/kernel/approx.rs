//! Branch-free `f32` approximations of log2, exp2 and pow for the fast
//! kernels (MODEL_NOTES §10). They are written as scalar functions without
//! data-dependent branches (only selects), so that a loop over a block of
//! lanes vectorises inside a runtime-dispatched SIMD context.
//!
//! Accuracy (measured by the unit tests below over dense sweeps):
//! - [`log2`]: Cephes' `logf` form, ln(1+t) = t − t²/2 + t³·P(t) on a
//!   mantissa in [√½, √2), with a degree-5 P (fitted to the maximum error by
//!   reweighted least squares; Cephes' degree 8 is more than `f32` can hold:
//!   the longer polynomial measured 0.6·10⁻⁷, this one 1.5·10⁻⁷, for three
//!   fewer FMAs); error ≤ 3·10⁻⁷·max(1, |log2 x|) for any positive finite
//!   input (subnormals included), i.e. a few ulp of the result.
//! - [`exp2`]: 2^f = 1 + f·Q(f) on [−½, ½] with a degree-4 Q fitted the same
//!   way (Cephes' `exp2f` has degree 5: 0.8·10⁻⁷ measured, this one
//!   1.6·10⁻⁷, one FMA fewer); relative error ≤ 2·10⁻⁷ on [−126, 127].
//! - [`pow`] `= exp2(e·log2 c)`: relative error ≤ 2·10⁻⁷ + |e·log2 c|·2·10⁻⁷
//!   (≤ 5·10⁻⁶ for the chroma ratios of S17, which the kernels clamp to
//!   [0, 10⁶]).
//!
//! Special values (the guards of MODEL_NOTES §7, S17): `log2(0) = −∞`,
//! `log2(+∞) = +∞`, `log2(x < 0 or NaN) = NaN`; `exp2(−∞) = 0`,
//! `exp2(x ≥ 128) = +∞`, `exp2(x < −126) = 0`; `pow(0, 0) = 1` and
//! `pow(0, e > 0) = 0` (never `exp2(0·(−∞)) = NaN`).
//!
//! The kernels call [`log2_pos`], [`exp2_clamped`] and [`pow_clamped`]:
//! the same bits on the arguments they pass (positive normal, and within
//! [−126, 127] for exp2), without the selects for the special values.

// The polynomial coefficients are written with more digits than f32 holds.
#![allow(clippy::excessive_precision)]

#[cfg(test)]
const SQRT_HALF: f32 = std::f32::consts::FRAC_1_SQRT_2;
const MIN_NORMAL: f32 = f32::MIN_POSITIVE;

/// log2(x), see the module docs for the error bound and special values.
#[inline(always)]
pub fn log2(x: f32) -> f32 {
    // Subnormals: scale into the normal range first.
    let sub = x < MIN_NORMAL;
    let xs = if sub { x * 8_388_608.0 } else { x }; // 2^23
    let (e, ln_m) = log2_parts(xs);
    let e = e - if sub { 23.0 } else { 0.0 };
    let r = ln_m.mul_add(std::f32::consts::LOG2_E, e);
    let r = if x == f32::INFINITY { f32::INFINITY } else { r };
    let r = if x == 0.0 { f32::NEG_INFINITY } else { r };
    if x < 0.0 || x.is_nan() { f32::NAN } else { r }
}

/// [`log2`] of a **positive normal finite** `x`, without the special-value
/// selects: the same bits as [`log2`] there; any other input gives a finite
/// but meaningless value (the kernels call it through [`log2_pos`]). Eleven
/// fewer vector operations per call, five calls per pixel in the fast
/// kernels.
#[inline(always)]
pub fn log2_normal(x: f32) -> f32 {
    let (e, ln_m) = log2_parts(x);
    ln_m.mul_add(std::f32::consts::LOG2_E, e)
}

/// [`log2_normal`] of `max(x, f32::MIN_POSITIVE)`: for the kernels' finite
/// `x ≥ 0` whose logs feed the model or the statistic, values below the
/// smallest normal number (≤ 1.2·10⁻³⁸, physically black) count as it.
/// The same bits as [`log2`] for every normal `x`.
#[inline(always)]
pub fn log2_pos(x: f32) -> f32 {
    log2_normal(x.max(MIN_NORMAL))
}

/// `x = m·2^e` with `m` in [√½, √2) (√½ rounded to `f32`, as Cephes
/// compares it) for a positive normal `x`: the exponent and the mantissa.
///
/// One integer add moves the boundary of the mantissa's interval from 1 to
/// √½ before the exponent is read (as musl's `logf` does), where Cephes
/// takes the mantissa in [½, 1) and doubles it below √½ (a compare and two
/// selects more per call). The decomposition on a half-open interval one
/// octave wide is unique, so both give the same `(m, e)`, bit for bit
/// (tested against the Cephes form).
#[inline(always)]
fn reduce(x: f32) -> (i32, f32) {
    const OFFSET: u32 = 0x3f80_0000 - SQRT_HALF_BITS;
    let ix = x.to_bits().wrapping_add(OFFSET);
    let e = (ix >> 23) as i32 - 127;
    let m = f32::from_bits((ix & 0x007f_ffff) + SQRT_HALF_BITS);
    (e, m)
}

/// The bits of √½ rounded to `f32`.
const SQRT_HALF_BITS: u32 = std::f32::consts::FRAC_1_SQRT_2.to_bits();

/// The exponent (as `f32`) and ln of the mantissa in [√½, √2) of a
/// positive normal `x` (Cephes `logf`).
#[inline(always)]
fn log2_parts(x: f32) -> (f32, f32) {
    let (e, m) = reduce(x);
    let t = m - 1.0;
    let z = t * t;
    let mut p = -1.022_422_016e-1_f32;
    p = p.mul_add(t, 1.614_118_069e-1);
    p = p.mul_add(t, -1.716_690_361e-1);
    p = p.mul_add(t, 1.991_023_868e-1);
    p = p.mul_add(t, -2.498_057_485e-1);
    p = p.mul_add(t, 3.333_469_033e-1);
    let y = (p * t * z) - 0.5 * z;
    (e as f32, t + y)
}

/// 2^x, see the module docs for the error bound and special values.
#[inline(always)]
pub fn exp2(x: f32) -> f32 {
    let r = exp2_clamped(x);
    let r = if x >= 128.0 { f32::INFINITY } else { r };
    let r = if x < -126.0 { 0.0 } else { r };
    if x.is_nan() { f32::NAN } else { r }
}

/// [`exp2`] without its special values: 2^x for x in [−126, 127], the
/// same bits as [`exp2`] there; x outside clamps to that range (2^−126 and
/// 2^127, never 0 or +∞), and NaN gives a meaningless finite value. For
/// the kernels' arguments that are finite by construction: three compares
/// and three selects fewer per call.
#[inline(always)]
pub fn exp2_clamped(x: f32) -> f32 {
    let xc = x.clamp(-126.0, 127.0);
    let i = xc.round_ties_even();
    let f = xc - i; // [−0.5, 0.5]
    let mut p = 1.326_470_869e-3_f32;
    p = p.mul_add(f, 9.671_511_129e-3);
    p = p.mul_add(f, 5.550_733_954e-2);
    p = p.mul_add(f, 2.402_224_243e-1);
    p = p.mul_add(f, 6.931_470_037e-1);
    let two_f = p.mul_add(f, 1.0);
    // 2^i from the bits of i + 127 + 1.5·2²³ (exact for integers in range;
    // avoids a float → int conversion, which does not vectorise).
    let biased = (i + (127.0 + 12_582_912.0))
        .to_bits()
        .wrapping_sub(0x4b40_0000);
    let scale = f32::from_bits(biased << 23);
    two_f * scale
}

/// c^e for c ≥ 0 as `exp2(e·log2 c)`, with c = 0 special-cased
/// (`0^0 = 1`, `0^e = 0` for e > 0; MODEL_NOTES S17).
#[inline(always)]
pub fn pow(c: f32, e: f32) -> f32 {
    zero_base(c, e, exp2(e * log2_pos(c)))
}

/// [`pow`] for finite `e ≥ 0` with [`exp2_clamped`]: the same bits as
/// [`pow`] unless `c^e` is below 2^−126 (then 2^−126, not 0) or above 2^127.
/// The kernels raise chroma ratios ≤ 10⁶ to exponents ≤ their clamp.
#[inline(always)]
pub fn pow_clamped(c: f32, e: f32) -> f32 {
    zero_base(c, e, exp2_clamped(e * log2_pos(c)))
}

/// `r` (c^e computed from the logs) for c > 0; for c = 0, `0^0 = 1` and
/// `0^e = 0`.
#[inline(always)]
fn zero_base(c: f32, e: f32, r: f32) -> f32 {
    if c > 0.0 {
        r
    } else if e == 0.0 {
        1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log2_error_bound() {
        let mut worst: f64 = 0.0;
        let mut x = 1e-44f32;
        while x < 3e38 {
            let got = log2(x) as f64;
            let want = (x as f64).log2();
            worst = worst.max((got - want).abs() / want.abs().max(1.0));
            // Multiply, but always advance (subnormals round back otherwise).
            x = (x * 1.000_37).max(f32::from_bits(x.to_bits() + 1));
        }
        assert!(worst <= 3e-7, "log2 error {worst:e}");
        assert_eq!(log2(0.0), f32::NEG_INFINITY);
        assert_eq!(log2(f32::INFINITY), f32::INFINITY);
        assert!(log2(-1.0).is_nan() && log2(f32::NAN).is_nan());
        assert_eq!(log2(1.0), 0.0);
    }

    /// On positive normal finite input `log2_normal` is `log2`, bit for bit.
    #[test]
    fn log2_normal_is_log2_on_normal_numbers() {
        let mut x = MIN_NORMAL;
        while x < 3e38 {
            assert_eq!(log2_normal(x).to_bits(), log2(x).to_bits(), "{x:e}");
            x = x * 1.000_91 + f32::from_bits(1);
        }
        assert_eq!(log2_normal(f32::MAX).to_bits(), log2(f32::MAX).to_bits());
    }

    #[test]
    fn exp2_error_bound() {
        let mut worst: f64 = 0.0;
        let mut x = -126.0f32;
        while x < 127.0 {
            let got = exp2(x) as f64;
            let want = (x as f64).exp2();
            worst = worst.max((got / want - 1.0).abs());
            x += 0.000_731;
        }
        assert!(worst <= 2e-7, "exp2 rel error {worst:e}");
        assert_eq!(exp2(f32::NEG_INFINITY), 0.0);
        assert_eq!(exp2(f32::INFINITY), f32::INFINITY);
        assert_eq!(exp2(200.0), f32::INFINITY);
        assert_eq!(exp2(-200.0), 0.0);
        assert_eq!(exp2(0.0), 1.0);
        assert!(exp2(f32::NAN).is_nan());
    }

    /// The integer reduction gives the mantissa and exponent of the Cephes
    /// form (mantissa in [½, 1), doubled below √½), bit for bit, over every
    /// exponent of the positive normal numbers.
    #[test]
    fn reduction_matches_the_cephes_form() {
        let cephes = |x: f32| {
            let bits = x.to_bits();
            let mut e = ((bits >> 23) & 0xff) as i32 - 126;
            let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f00_0000);
            let small = m < SQRT_HALF;
            e -= small as i32;
            m = if small { m + m } else { m };
            (e, m)
        };
        let mut n = 0u32;
        let mut x = MIN_NORMAL;
        while x.is_finite() {
            let (a, b) = (reduce(x), cephes(x));
            assert_eq!((a.0, a.1.to_bits()), (b.0, b.1.to_bits()), "{x:e}");
            n += 1;
            x = f32::from_bits(x.to_bits() + 1 + (n % 4093) * 3);
        }
        // Both sides of the boundary at √½ in every octave, and the ends.
        for k in -126..128 {
            let s = SQRT_HALF * 2f32.powi(k);
            for v in [
                s,
                f32::from_bits(s.to_bits() - 1),
                f32::from_bits(s.to_bits() + 1),
            ] {
                if v.is_normal() {
                    let (a, b) = (reduce(v), cephes(v));
                    assert_eq!((a.0, a.1.to_bits()), (b.0, b.1.to_bits()), "{v:e}");
                }
            }
        }
        assert!(n > 200_000);
        for v in [MIN_NORMAL, f32::MAX, 1.0, 2.0, 0.5] {
            let (a, b) = (reduce(v), cephes(v));
            assert_eq!((a.0, a.1.to_bits()), (b.0, b.1.to_bits()), "{v:e}");
        }
    }

    /// On [−126, 127] the clamped forms are the full ones, bit for bit;
    /// outside they clamp.
    #[test]
    fn clamped_forms_are_the_full_ones_in_range() {
        let mut x = -126.0f32;
        while x <= 127.0 {
            assert_eq!(exp2_clamped(x).to_bits(), exp2(x).to_bits(), "{x}");
            x += 0.000_913;
        }
        assert_eq!(exp2_clamped(200.0), 2f32.powi(127));
        assert_eq!(exp2_clamped(f32::INFINITY), 2f32.powi(127));
        assert_eq!(exp2_clamped(-200.0), f32::MIN_POSITIVE);
        for i in 0..2000 {
            let c = 10f32.powf(-6.0 + 12.0 * i as f32 / 2000.0);
            for e in [0.0f32, 0.01, 0.14, 0.5, 0.9, 1.0, 1.7] {
                assert_eq!(
                    pow_clamped(c, e).to_bits(),
                    pow(c, e).to_bits(),
                    "{c:e}^{e}"
                );
            }
        }
        assert_eq!(pow_clamped(0.0, 0.0), 1.0);
        assert_eq!(pow_clamped(0.0, 0.5), 0.0);
    }

    #[test]
    fn pow_special_cases_and_error() {
        assert_eq!(pow(0.0, 0.0), 1.0);
        assert_eq!(pow(0.0, 0.3), 0.0);
        assert_eq!(pow(5.0, 0.0), 1.0);
        let mut worst: f64 = 0.0;
        for i in 0..2000 {
            let c = 10f32.powf(-6.0 + 12.0 * i as f32 / 2000.0);
            for e in [0.01f32, 0.14, 0.5, 0.9, 1.0] {
                let got = pow(c, e) as f64;
                let want = (c as f64).powf(e as f64);
                worst = worst.max((got / want - 1.0).abs());
            }
        }
        assert!(worst <= 5e-6, "pow rel error {worst:e}");
    }
}

//! The output encoding (MODEL_NOTES S22) as small tables indexed by the bits
//! of the `f32` linear value: the exponent and the top 7 mantissa bits pick
//! one of 128 buckets per octave, so a bucket spans a relative width of
//! 2^(1/128) − 1 = 0.54%.
//!
//! - [`Oetf8`]: **exact** 8-bit quantisation. Consecutive 8-bit code
//!   thresholds of sRGB and BT.1886 are at least 0.89% apart in linear light,
//!   so a bucket holds at most one threshold (checked when the table is built):
//!   the table stores the code at the bucket's start and the first `f32` at
//!   which the code steps up. The result equals the reference
//!   `quantize(encode(x), 8)` for every finite `f32` x (tested exhaustively
//!   over the bucket edges and thresholds in `tests/kernels.rs`).
//! - [`OetfF`]: the signal value by linear interpolation between bucket
//!   edges; relative error ≤ 3·10⁻⁵ of the signal (at the sRGB knee, where
//!   the two pieces meet with a small kink; about 10⁻⁶ elsewhere; measured in
//!   the unit test), i.e. < 0.06 of a 16-bit code; used for 16-bit and
//!   Y'CbCr output.

// Lane loops index several arrays in lock step on purpose (they vectorise).
#![allow(clippy::needless_range_loop)]

use crate::model::Encoding;
use crate::model::output::quantize;

/// Mantissa bits used for the index (128 buckets per octave).
const MBITS: u32 = 7;
const SHIFT: u32 = 23 - MBITS;

fn lowest_octave(enc: Encoding) -> i32 {
    match enc {
        // Code 1 of sRGB starts at 1.5e-4 = 2^-12.7; the linear segment is
        // exact under interpolation.
        Encoding::Srgb => 24,
        // x^(1/2.4) is steep near 0: 2^-40 encodes to 1e-5 (0.6 of a 16-bit code).
        Encoding::Bt1886 => 40,
    }
}

#[inline(always)]
fn index(x: f32, base_bits: u32) -> (usize, f32) {
    let d = x.to_bits().wrapping_sub(base_bits);
    (
        (d >> SHIFT) as usize,
        (d & ((1 << SHIFT) - 1)) as f32 * (1.0 / (1 << SHIFT) as f32),
    )
}

/// Exact 8-bit encoding table.
#[derive(Clone, Debug)]
pub struct Oetf8 {
    base: f32,
    base_bits: u32,
    code: Vec<u32>,
    step: Vec<f32>,
}

impl Oetf8 {
    pub fn new(enc: Encoding) -> Self {
        let base = 2f32.powi(-lowest_octave(enc));
        let base_bits = base.to_bits();
        let n = (1.0f32.to_bits() - base_bits) >> SHIFT;
        let q = |x: f32| quantize(enc.encode(x as f64), 8) as u32;
        let mut code = Vec::with_capacity(n as usize);
        let mut step = Vec::with_capacity(n as usize);
        for b in 0..n {
            let lo_bits = base_bits + (b << SHIFT);
            let hi_bits = lo_bits + (1 << SHIFT) - 1;
            let c0 = q(f32::from_bits(lo_bits));
            let c1 = q(f32::from_bits(hi_bits));
            debug_assert!(c1 <= c0 + 1, "two thresholds in one bucket");
            let thr = if c1 > c0 {
                // First bits value whose code is above c0 (monotone).
                let (mut lo, mut hi) = (lo_bits, hi_bits);
                while lo < hi {
                    let mid = lo + (hi - lo) / 2;
                    if q(f32::from_bits(mid)) > c0 {
                        hi = mid
                    } else {
                        lo = mid + 1
                    }
                }
                f32::from_bits(lo)
            } else {
                f32::INFINITY
            };
            code.push(c0);
            step.push(thr);
        }
        Oetf8 {
            base,
            base_bits,
            code,
            step,
        }
    }

    /// The 8-bit code of a linear value (NaN and ≤ 0 → 0, ≥ 1 → 255).
    #[inline(always)]
    pub fn encode(&self, x: f32) -> u8 {
        let (i, _) = index(x, self.base_bits);
        let i = i.min(self.code.len() - 1);
        let c = self.code[i] + (x >= self.step[i]) as u32;
        let c = if x >= 1.0 { 255 } else { c };
        // +∞ → 0, as the reference's final safety net (S22) does.
        if x >= self.base && x < f32::INFINITY {
            c as u8
        } else {
            0
        }
    }

    /// [`Self::encode`] of a block: index arithmetic and compares vectorise;
    /// only the table loads are scalar.
    #[inline(always)]
    pub fn encode_block<const N: usize>(&self, x: &[f32; N]) -> [u8; N] {
        let last = self.code.len() - 1;
        let mut idx = [0usize; N];
        for i in 0..N {
            idx[i] = (index(x[i], self.base_bits).0).min(last);
        }
        let (mut code, mut step) = ([0u32; N], [0f32; N]);
        for i in 0..N {
            code[i] = self.code[idx[i]];
            step[i] = self.step[idx[i]];
        }
        let mut out = [0u8; N];
        for i in 0..N {
            let c = code[i] + (x[i] >= step[i]) as u32;
            let c = if x[i] >= 1.0 { 255 } else { c };
            out[i] = if x[i] >= self.base && x[i] < f32::INFINITY {
                c as u8
            } else {
                0
            };
        }
        out
    }
}

/// Interpolated encoding table (signal value in [0, 1]).
#[derive(Clone, Debug)]
pub struct OetfF {
    base: f32,
    base_bits: u32,
    /// Slope of the encoding below `base` (sRGB: 12.92; BT.1886: 0).
    below: f32,
    v: super::pairs::NodePairs,
}

impl OetfF {
    pub fn new(enc: Encoding) -> Self {
        let base = 2f32.powi(-lowest_octave(enc));
        let base_bits = base.to_bits();
        let n = (1.0f32.to_bits() - base_bits) >> SHIFT;
        let v: Vec<f32> = (0..=n)
            .map(|b| enc.encode(f32::from_bits(base_bits + (b << SHIFT)) as f64) as f32)
            .collect();
        let v = super::pairs::NodePairs::new(&v);
        OetfF {
            base,
            base_bits,
            below: match enc {
                Encoding::Srgb => 12.92,
                Encoding::Bt1886 => 0.0,
            },
            v,
        }
    }

    /// The signal of a linear value in [0, 1] (NaN and ≤ 0 → 0, ≥ 1 → 1).
    #[inline(always)]
    pub fn encode(&self, x: f32) -> f32 {
        let (i, w) = index(x, self.base_bits);
        let (a, b) = self.v.pair(i);
        let r = (b - a).mul_add(w, a);
        let r = if x >= 1.0 { 1.0 } else { r };
        let r = if x >= self.base {
            r
        } else {
            self.below * x.max(0.0)
        };
        if x.is_nan() || x == f32::INFINITY {
            0.0
        } else {
            r
        }
    }

    /// [`Self::encode`] of a block (scalar table loads only).
    #[inline(always)]
    pub fn encode_block<const N: usize>(&self, x: &[f32; N]) -> [f32; N] {
        // Read unconditionally (see `DecodeTable::decode`: a field read only
        // in a select becomes a masked gather per vector).
        let below = self.below;
        let (mut idx, mut w) = ([0usize; N], [0f32; N]);
        for i in 0..N {
            let (j, ww) = index(x[i], self.base_bits);
            idx[i] = j;
            w[i] = ww;
        }
        let (mut a, mut b) = ([0f32; N], [0f32; N]);
        for i in 0..N {
            // Both nodes in one load (a gather where the ISA has them).
            (a[i], b[i]) = self.v.pair(idx[i]);
        }
        let mut out = [0f32; N];
        for i in 0..N {
            let r = (b[i] - a[i]).mul_add(w[i], a[i]);
            let r = if x[i] >= 1.0 { 1.0 } else { r };
            let r = if x[i] >= self.base {
                r
            } else {
                below * x[i].max(0.0)
            };
            out[i] = if x[i].is_nan() || x[i] == f32::INFINITY {
                0.0
            } else {
                r
            };
        }
        out
    }
}

/// Interpolated table of the PQ signal of display-linear light on one
/// display: `x ∈ [0, 1]` → `PQ(black + (peak − black)·x)` (SMPTE ST 2084
/// inverse EOTF, absolute), built per frame for the fast paths' 16-bit
/// output. Log-spaced nodes as [`OetfF`] (128 per octave down to 2⁻⁴⁰,
/// linear interpolation); below 2⁻⁴⁰ the value at 0, at and above 1 the
/// value at 1.
#[derive(Clone, Debug)]
pub struct PqTable {
    base: f32,
    base_bits: u32,
    at_zero: f32,
    at_one: f32,
    v: Vec<f32>,
}

impl PqTable {
    pub fn new(peak: f64, black: f64) -> Self {
        let f = |x: f64| crate::colour::transfer::pq_encode(black + (peak - black) * x);
        let base = 2f32.powi(-40);
        let base_bits = base.to_bits();
        let n = (1.0f32.to_bits() - base_bits) >> SHIFT;
        let v = (0..=n)
            .map(|b| f(f32::from_bits(base_bits + (b << SHIFT)) as f64) as f32)
            .collect();
        PqTable {
            base,
            base_bits,
            at_zero: f(0.0) as f32,
            at_one: f(1.0) as f32,
            v,
        }
    }

    /// The signal of display-linear `x` (NaN → the value at 0).
    #[inline(always)]
    pub fn encode_block<const N: usize>(&self, x: &[f32; N]) -> [f32; N] {
        let last = self.v.len() - 2;
        // Read unconditionally (a field read only in a select becomes a
        // masked gather per vector).
        let (at_zero, at_one) = (self.at_zero, self.at_one);
        let mut out = [0f32; N];
        for i in 0..N {
            let (j, w) = index(x[i], self.base_bits);
            let j = j.min(last);
            let (a, b) = (self.v[j], self.v[j + 1]);
            let r = (b - a).mul_add(w, a);
            let r = if x[i] >= 1.0 { at_one } else { r };
            out[i] = if x[i] >= self.base { r } else { at_zero };
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The PQ table against the `f64` encoding: within 2·10⁻⁶ of signal
    /// (a thirtieth of a 16-bit code) from 0 to the peak, for a black of 0
    /// (PQ at its steepest) and of 0.005 cd/m².
    #[test]
    fn pq_table_error_bound() {
        for (peak, black) in [(1000.0, 0.005), (1000.0, 0.0), (4000.0, 0.005)] {
            let t = PqTable::new(peak, black);
            let f = |x: f64| crate::colour::transfer::pq_encode(black + (peak - black) * x);
            let mut worst: f64 = 0.0;
            let mut x = 1e-9f32;
            while x < 1.0 {
                let got = t.encode_block(&[x])[0] as f64;
                worst = worst.max((got - f(x as f64)).abs());
                x *= 1.000_71;
            }
            assert!(worst <= 2e-6, "{peak} {black}: {worst:e}");
            assert_eq!(
                t.encode_block(&[0.0, 1.0, 2.0, f32::NAN]),
                [f(0.0) as f32, f(1.0) as f32, f(1.0) as f32, f(0.0) as f32]
            );
        }
    }

    #[test]
    fn interpolated_error_bound() {
        for enc in [Encoding::Srgb, Encoding::Bt1886] {
            let t = OetfF::new(enc);
            let mut worst: f64 = 0.0;
            let mut x = 1e-12f32;
            while x < 1.0 {
                let want = enc.encode(x as f64);
                let got = t.encode(x) as f64;
                worst = worst.max((got - want).abs() / want.max(1e-5));
                x *= 1.000_71;
            }
            assert!(worst <= 3e-5, "{enc:?}: {worst:e}");
            assert_eq!(t.encode(f32::NAN), 0.0);
            assert_eq!(t.encode(2.0), 1.0);
            assert_eq!(t.encode(f32::INFINITY), 0.0);
            assert_eq!(t.encode(-1.0), 0.0);
        }
    }
}

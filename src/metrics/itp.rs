//! ΔE_ITP (ITU-R BT.2124-0): the colour difference of HDR (and wide-gamut)
//! signals, where CIEDE2000, defined for SDR reflective colours, does not
//! apply. Light is absolute (cd/m²) linear BT.2020 RGB; `ΔE_ITP = 1` is about
//! one just-noticeable difference.
//!
//! ICtCp is BT.2100's (its PQ variant): BT.2020 RGB → LMS with the
//! crosstalk matrix, PQ inverse EOTF on each of L, M, S (absolute, 10 000
//! cd/m² = 1), then I, Ct, Cp. BT.2124 §2: `T = 0.5·Ct`, `P = Cp`,
//! `ΔE_ITP = 720·√(ΔI² + ΔT² + ΔP²)`.

use crate::colour::transfer::pq_encode;

/// ICtCp of linear BT.2020 RGB in cd/m² (ITU-R BT.2100, PQ variant).
pub fn ictcp(rgb: [f64; 3]) -> [f64; 3] {
    let [r, g, b] = rgb.map(|c| c.max(0.0));
    let l = (1688.0 * r + 2146.0 * g + 262.0 * b) / 4096.0;
    let m = (683.0 * r + 2951.0 * g + 462.0 * b) / 4096.0;
    let s = (99.0 * r + 309.0 * g + 3688.0 * b) / 4096.0;
    let (l, m, s) = (pq_encode(l), pq_encode(m), pq_encode(s));
    [
        0.5 * l + 0.5 * m,
        (6610.0 * l - 13613.0 * m + 7003.0 * s) / 4096.0,
        (17933.0 * l - 17390.0 * m - 543.0 * s) / 4096.0,
    ]
}

/// ΔE_ITP (BT.2124 eq. 1) between two colours given as linear BT.2020 RGB
/// in cd/m².
pub fn delta_e_itp(a: [f64; 3], b: [f64; 3]) -> f64 {
    let (x, y) = (ictcp(a), ictcp(b));
    let di = x[0] - y[0];
    let dt = 0.5 * (x[1] - y[1]);
    let dp = x[2] - y[2];
    720.0 * (di * di + dt * dt + dp * dp).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// D65 greys have Ct = Cp = 0 (the LMS matrix keeps R = G = B equal and
    /// the Ct, Cp rows add up to 0), and I is the PQ signal of the luminance.
    #[test]
    fn greys_are_achromatic_and_i_is_pq() {
        for y in [0.1, 100.0, 1000.0] {
            let c = ictcp([y; 3]);
            assert!(c[1].abs() < 1e-12 && c[2].abs() < 1e-12, "{c:?}");
            assert!((c[0] - pq_encode(y)).abs() < 1e-12);
        }
        // BT.2100 reference: 1000 cd/m² → PQ 0.7518.
        assert!((ictcp([1000.0; 3])[0] - 0.751_827).abs() < 1e-5);
    }

    /// One 10-bit PQ code of luminance near 100 cd/m² (ΔI = 1/876 in narrow
    /// range) is 720/876 ≈ 0.82 ΔE_ITP: BT.2124's scale puts a
    /// just-noticeable difference near 1, and 10-bit PQ just under it.
    #[test]
    fn one_pq_code_is_below_one_jnd() {
        let e = pq_encode(100.0);
        let up = crate::colour::transfer::pq_decode(e + 1.0 / 876.0);
        let d = delta_e_itp([100.0; 3], [up; 3]);
        assert!((d - 720.0 / 876.0).abs() < 1e-9, "{d}");
        assert_eq!(delta_e_itp([5.0, 20.0, 1.0], [5.0, 20.0, 1.0]), 0.0);
        // A hue change at constant luminance registers.
        assert!(delta_e_itp([100.0, 50.0, 50.0], [50.0, 100.0 * 0.9, 50.0]) > 10.0);
    }
}

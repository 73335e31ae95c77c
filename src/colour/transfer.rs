//! Transfer functions (opto-electronic and electro-optical), in `f64`.
//!
//! Conventions: "encode" maps linear light to a signal in [0, 1]; "decode"
//! maps a signal back to linear light. Linear values are relative to the
//! display or reference white (1.0) except for PQ, which is absolute
//! (cd/m², 10 000 cd/m² full scale).

/// sRGB OETF (IEC 61966-2-1), MODEL_NOTES S22: linear [0, 1] → signal.
#[inline]
pub fn srgb_encode(x: f64) -> f64 {
    if x <= 0.0031308 {
        12.92 * x.max(0.0)
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// Inverse of [`srgb_encode`]: signal → linear.
#[inline]
pub fn srgb_decode(v: f64) -> f64 {
    if v <= 0.04045 {
        v.max(0.0) / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Inverse BT.1886 EOTF with zero black (pure γ 2.4): linear [0, 1] → signal.
#[inline]
pub fn bt1886_encode(x: f64) -> f64 {
    x.max(0.0).powf(1.0 / 2.4)
}

/// BT.1886 EOTF with zero black: signal → display-linear.
#[inline]
pub fn bt1886_decode(v: f64) -> f64 {
    v.max(0.0).powf(2.4)
}

/// BT.709 camera OETF (scene-linear [0, 1] → signal).
#[inline]
pub fn bt709_oetf(x: f64) -> f64 {
    let x = x.max(0.0);
    if x < 0.018 {
        4.5 * x
    } else {
        1.099 * x.powf(0.45) - 0.099
    }
}

/// Inverse of [`bt709_oetf`].
#[inline]
pub fn bt709_inverse_oetf(v: f64) -> f64 {
    let v = v.max(0.0);
    if v < 0.081 {
        v / 4.5
    } else {
        ((v + 0.099) / 1.099).powf(1.0 / 0.45)
    }
}

/// SMPTE ST 2084 (PQ) constants (MODEL_NOTES §1, libplacebo `colorspace.h`).
pub mod pq {
    pub const M1: f64 = 2610.0 / 16384.0;
    pub const M2: f64 = 2523.0 / 4096.0 * 128.0;
    pub const C1: f64 = 3424.0 / 4096.0;
    pub const C2: f64 = 2413.0 / 4096.0 * 32.0;
    pub const C3: f64 = 2392.0 / 4096.0 * 32.0;
    /// Full scale in cd/m².
    pub const PEAK: f64 = 10_000.0;
}

/// PQ EOTF: signal [0, 1] → absolute luminance in cd/m².
#[inline]
pub fn pq_decode(v: f64) -> f64 {
    let v = v.clamp(0.0, 1.0);
    let p = v.powf(1.0 / pq::M2);
    let num = (p - pq::C1).max(0.0);
    let den = pq::C2 - pq::C3 * p;
    pq::PEAK * (num / den).powf(1.0 / pq::M1)
}

/// Inverse PQ EOTF: absolute luminance in cd/m² → signal [0, 1].
#[inline]
pub fn pq_encode(l: f64) -> f64 {
    let y = (l / pq::PEAK).clamp(0.0, 1.0);
    let ym = y.powf(pq::M1);
    ((pq::C1 + pq::C2 * ym) / (1.0 + pq::C3 * ym)).powf(pq::M2)
}

/// ARIB STD-B67 / BT.2100 HLG constants.
pub mod hlg {
    pub const A: f64 = 0.178_832_77;
    pub const B: f64 = 1.0 - 4.0 * A;
    pub const C: f64 = 0.559_910_73; // 0.5 − a·ln(4a)
}

/// HLG OETF: scene-linear [0, 1] → signal.
#[inline]
pub fn hlg_oetf(e: f64) -> f64 {
    let e = e.max(0.0);
    if e <= 1.0 / 12.0 {
        (3.0 * e).sqrt()
    } else {
        hlg::A * (12.0 * e - hlg::B).ln() + hlg::C
    }
}

/// Inverse HLG OETF: signal → scene-linear [0, 1].
#[inline]
pub fn hlg_inverse_oetf(v: f64) -> f64 {
    let v = v.max(0.0);
    if v <= 0.5 {
        v * v / 3.0
    } else {
        (((v - hlg::C) / hlg::A).exp() + hlg::B) / 12.0
    }
}

/// BT.2100's luminance weights of BT.2020 RGB, which HLG's OOTF uses.
pub const HLG_Y: [f64; 3] = [0.2627, 0.6780, 0.0593];

/// The BT.2100 HLG system gamma for a display of nominal peak `l_w` cd/m²:
/// γ = 1.2 + 0.42·log10(L_W / 1000).
#[inline]
pub fn hlg_system_gamma(l_w: f64) -> f64 {
    1.2 + 0.42 * (l_w / 1000.0).log10()
}

/// BT.2100 HLG OOTF (zero black): scene-linear BT.2020 RGB in [0, 1] →
/// display light in cd/m², F_D = L_W · Y_s^(γ−1) · E.
pub fn hlg_ootf(rgb: [f64; 3], l_w: f64) -> [f64; 3] {
    let gamma = hlg_system_gamma(l_w);
    let ys = HLG_Y[0] * rgb[0] + HLG_Y[1] * rgb[1] + HLG_Y[2] * rgb[2];
    if ys <= 0.0 {
        return [0.0; 3];
    }
    let g = l_w * ys.powf(gamma - 1.0);
    [g * rgb[0], g * rgb[1], g * rgb[2]]
}

/// Inverse of [`hlg_ootf`]: display light in cd/m² → scene-linear [0, 1].
pub fn hlg_inverse_ootf(fd: [f64; 3], l_w: f64) -> [f64; 3] {
    let gamma = hlg_system_gamma(l_w);
    let yd = HLG_Y[0] * fd[0] + HLG_Y[1] * fd[1] + HLG_Y[2] * fd[2];
    if yd <= 0.0 {
        return [0.0; 3];
    }
    // Y_d = L_W·Y_s^γ ⇒ Y_s = (Y_d/L_W)^(1/γ); E = F_D / (L_W·Y_s^(γ−1)).
    let ys = (yd / l_w).powf(1.0 / gamma);
    let g = 1.0 / (l_w * ys.powf(gamma - 1.0));
    [fd[0] * g, fd[1] * g, fd[2] * g]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trip_and_knots() {
        for i in 0..=1000 {
            let x = i as f64 / 1000.0;
            assert!((srgb_decode(srgb_encode(x)) - x).abs() < 1e-12);
        }
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-15);
        assert!((srgb_encode(0.0031308) - 0.040449936).abs() < 1e-8);
        // Continuity of the two pieces at the knot.
        let k: f64 = 0.0031308;
        assert!((12.92 * k - (1.055 * k.powf(1.0 / 2.4) - 0.055)).abs() < 1e-7);
    }

    #[test]
    fn pq_reference_points() {
        // 10 000 cd/m² is full scale; 100 cd/m² is signal 0.5081 (BT.2100 table).
        assert!((pq_encode(10_000.0) - 1.0).abs() < 1e-12);
        assert!((pq_encode(100.0) - 0.508_078).abs() < 1e-5);
        assert!((pq_encode(1000.0) - 0.751_827).abs() < 1e-5);
        assert_eq!(pq_encode(0.0), pq::C1.powf(pq::M2));
        for l in [0.005, 0.1, 1.0, 10.0, 203.0, 1000.0, 4000.0, 10_000.0] {
            let r = pq_decode(pq_encode(l));
            assert!((r - l).abs() / l < 1e-10, "{l} -> {r}");
        }
    }

    #[test]
    fn hlg_reference_points() {
        // E = 1/12 ↔ 0.5; E = 1 ↔ 1.0 (BT.2100 Table 5).
        assert!((hlg_oetf(1.0 / 12.0) - 0.5).abs() < 1e-12);
        assert!((hlg_oetf(1.0) - 1.0).abs() < 1e-7);
        for i in 0..=100 {
            let e = i as f64 / 100.0;
            assert!((hlg_inverse_oetf(hlg_oetf(e)) - e).abs() < 1e-9);
        }
        assert!((hlg_system_gamma(1000.0) - 1.2).abs() < 1e-15);
        // Peak white maps to L_W; the OOTF and its inverse round-trip.
        let w = hlg_ootf([1.0, 1.0, 1.0], 1000.0);
        assert!((w[1] - 1000.0).abs() < 1e-9);
        let e = [0.3, 0.1, 0.05];
        let back = hlg_inverse_ootf(hlg_ootf(e, 1500.0), 1500.0);
        for k in 0..3 {
            assert!((back[k] - e[k]).abs() < 1e-12);
        }
    }

    /// ITU-R BT.2408 Table 1 (nominal signal levels for PQ and HLG
    /// production; HLG on a 1000 cd/m² display, γ = 1.2): 18% grey 26 cd/m²
    /// at 38% PQ and 38% HLG; 83% reflectance 162 cd/m² at 56% PQ and 71%
    /// HLG; HDR reference white 203 cd/m² at 58% PQ and 75% HLG. The table
    /// rounds to whole percent, hence the tolerance of half a percent.
    #[test]
    fn bt2408_reference_levels() {
        for (l, pq_pct, hlg_pct) in [(26.0, 38.0, 38.0), (162.0, 56.0, 71.0), (203.0, 58.0, 75.0)] {
            let pq = 100.0 * pq_encode(l);
            assert!((pq - pq_pct).abs() <= 0.5, "PQ({l}) = {pq}%");
            // HLG of an achromatic display light l: the inverse OOTF and the OETF.
            let e = hlg_inverse_ootf([l; 3], 1000.0);
            let hlg = 100.0 * hlg_oetf(e[1]);
            assert!((hlg - hlg_pct).abs() <= 0.5, "HLG({l}) = {hlg}%");
        }
        // The HDR reference white is exactly 75% HLG to 4 digits.
        let e = hlg_inverse_ootf([203.0; 3], 1000.0);
        assert!((hlg_oetf(e[1]) - 0.75).abs() < 2e-4);
    }

    /// SMPTE ST 2084 code values as HDR10 tooling lists them: 100 cd/m² is
    /// 10-bit code 520 full range (1023·E′) and 509 narrow (64 + 876·E′);
    /// 1000 cd/m² is 769 and 723; 10 000 cd/m² is 1023 and 940.
    #[test]
    fn st2084_ten_bit_codes() {
        let full = |l: f64| (1023.0 * pq_encode(l)).round() as u32;
        let narrow = |l: f64| (64.0 + 876.0 * pq_encode(l)).round() as u32;
        assert_eq!((full(100.0), narrow(100.0)), (520, 509));
        assert_eq!((full(1000.0), narrow(1000.0)), (769, 723));
        assert_eq!((full(10_000.0), narrow(10_000.0)), (1023, 940));
        // Zero light is not code 0: c₁^m₂ = 7.31·10⁻⁷ (ST 2084's offset).
        assert!((pq_encode(0.0) - 7.3096e-7).abs() < 1e-10);
    }

    /// BT.2100 HLG system gamma: 1.2 at 1000 cd/m²; the formula's
    /// 1.2 + 0.42·log10(L_W/1000) at 2000 and 600 cd/m².
    #[test]
    fn hlg_system_gamma_of_bt2100() {
        assert!((hlg_system_gamma(2000.0) - 1.326_43).abs() < 1e-5);
        assert!((hlg_system_gamma(600.0) - 1.106_83).abs() < 1e-5);
    }

    #[test]
    fn bt709_and_bt1886_round_trip() {
        for i in 0..=200 {
            let x = i as f64 / 200.0;
            assert!((bt709_inverse_oetf(bt709_oetf(x)) - x).abs() < 1e-9);
            assert!((bt1886_decode(bt1886_encode(x)) - x).abs() < 1e-12);
        }
    }
}

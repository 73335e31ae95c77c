//! The display observer: static adaptation and reference responses
//! (MODEL_NOTES S9, S13; seed eqs. 26, 27, §4.4, §4.5).

use super::ModelParams;
use super::adaptation::bleach_steady;
use super::hunt::{ln_lum, sigma_cone, sigma_rod, unit_response};
use serde::{Deserialize, Serialize};

/// The viewing condition of the display.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Display {
    /// Peak (reference white) luminance, cd/m². REF white of §4.4.
    pub peak: f64,
    /// Physical black of the panel, cd/m² (used in the display model of S20).
    pub black: f64,
    /// Viewing flare as a fraction of the peak (D8; sRGB encoding flare 1%).
    pub flare: f64,
    /// Work luminance `ld` as a fraction of the peak: A_display = ld·peak (S9).
    pub adaptation: f64,
}

impl Default for Display {
    fn default() -> Self {
        Display {
            peak: 100.0,
            black: 0.0,
            flare: 0.01,
            adaptation: 0.2,
        }
    }
}

impl Display {
    /// Checks that the display is physically possible.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.peak.is_finite() && self.peak > 0.0) {
            return Err(format!(
                "display.peak must be a luminance > 0 cd/m², got {}",
                self.peak
            ));
        }
        if !(self.black.is_finite() && self.black >= 0.0 && self.black < self.peak) {
            return Err(format!(
                "display.black must be in [0, peak = {}) cd/m², got {}",
                self.peak, self.black
            ));
        }
        if !(self.flare.is_finite() && (0.0..1.0).contains(&self.flare)) {
            return Err(format!(
                "display.flare must be a fraction in [0, 1), got {}",
                self.flare
            ));
        }
        if !(self.adaptation.is_finite() && self.adaptation > 0.0 && self.adaptation <= 1.0) {
            return Err(format!(
                "display.adaptation must be a fraction of the peak in (0, 1], got {}",
                self.adaptation
            ));
        }
        Ok(())
    }

    /// The effective black the display observer sees: `max(black, flare·peak)` (D8).
    pub fn black_reference(&self) -> f64 {
        self.black.max(self.flare * self.peak)
    }
}

/// Everything about the display that the per-pixel evaluation needs,
/// computed once per run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisplayParams {
    pub peak: f64,
    pub black: f64,
    /// A_cone,display = A_rod,display = ld·peak (S9).
    pub a_d: f64,
    /// Seed eq. 26.
    pub b_cd: f64,
    /// Seed eq. 27.
    pub b_rd: f64,
    pub sigma_cd: f64,
    pub sigma_rd: f64,
    pub ln_sigma_cd: f64,
    pub ln_sigma_rd: f64,
    /// `σ_cd^n`, `σ_rd^n` (eqs. 30–33).
    pub s_c: f64,
    pub s_r: f64,
    /// REF white and black of the display as responses (S13).
    pub w_d: f64,
    pub k_d: f64,
    /// Largest response the inverse accepts: `(B_cd + B_rd)·(1 − 1e-12)` (S14).
    pub r_max: f64,
    /// The effective black luminance used for K_d.
    pub l_black_ref: f64,
    /// Ceiling of the inverse's output, cd/m² (10·peak; above the peak clips later).
    pub l_clip: f64,
}

impl DisplayParams {
    pub fn new(d: &Display, p: &ModelParams) -> Self {
        let a_d = d.adaptation * d.peak;
        let b_cd = bleach_steady(a_d, p.i0_cone);
        let b_rd = bleach_steady(a_d, p.i0_rod);
        let sigma_cd = sigma_cone(a_d);
        let sigma_rd = sigma_rod(a_d);
        let (ln_sigma_cd, ln_sigma_rd) = (sigma_cd.ln(), sigma_rd.ln());
        let l_black_ref = d.black_reference();
        let mut dp = DisplayParams {
            peak: d.peak,
            black: d.black,
            a_d,
            b_cd,
            b_rd,
            sigma_cd,
            sigma_rd,
            ln_sigma_cd,
            ln_sigma_rd,
            s_c: sigma_cd.powf(p.n),
            s_r: sigma_rd.powf(p.n),
            w_d: 0.0,
            k_d: 0.0,
            r_max: (b_cd + b_rd) * (1.0 - 1e-12),
            l_black_ref,
            l_clip: 10.0 * d.peak,
        };
        dp.w_d = dp.response(d.peak, d.peak, p.n);
        dp.k_d = dp.response(l_black_ref, l_black_ref, p.n);
        dp
    }

    /// The display observer's response `R_d(L, L_r) = B_cd·r(L; σ_cd) + B_rd·r(L_r; σ_rd)` (S13).
    #[inline]
    pub fn response(&self, l: f64, l_rod: f64, n: f64) -> f64 {
        self.b_cd * unit_response(ln_lum(l), self.ln_sigma_cd, n)
            + self.b_rd * unit_response(ln_lum(l_rod), self.ln_sigma_rd, n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// MODEL_NOTES §8.1 display constants.
    #[test]
    fn display_constants() {
        let p = ModelParams::default();
        let d = DisplayParams::new(&Display::default(), &p);
        assert!((d.sigma_cd - 556.7970).abs() < 1e-3, "{}", d.sigma_cd);
        assert!((d.sigma_rd - 120.1112).abs() < 1e-3, "{}", d.sigma_rd);
        assert!((d.b_cd - 0.9999900).abs() < 1e-7);
        assert!((d.b_rd - 0.0019960).abs() < 1e-7);
        assert!((d.w_d - 0.2230357).abs() < 1e-7, "{}", d.w_d);
        assert!((d.k_d - 0.0098617).abs() < 1e-7, "{}", d.k_d);
        assert_eq!(d.l_black_ref, 1.0);
    }

    /// Oracle 7: pfstmo's display slope S_d = 0.13831 per decade: the span of
    /// the display references (A = 25, white 125, dark 25/6.4) per log10 unit
    /// (pfstmo `tmo_pattanaik00.cpp`, cone-only, B = 1).
    #[test]
    fn pfstmo_display_slope() {
        let n = 0.73;
        let ln_s = sigma_cone(25.0).ln();
        let (white, dark): (f64, f64) = (125.0, 25.0 / 6.4);
        let span = unit_response(white.ln(), ln_s, n) - unit_response(dark.ln(), ln_s, n);
        let per_decade = span / (white.log10() - dark.log10());
        assert!((per_decade - 0.13831).abs() < 1e-5, "{per_decade}");
    }

    #[test]
    fn validation_rejects_impossible_displays() {
        let ok = Display::default();
        assert!(ok.validate().is_ok());
        for bad in [
            Display { peak: -1.0, ..ok },
            Display {
                peak: f64::NAN,
                ..ok
            },
            Display { black: 200.0, ..ok },
            Display { flare: 1.5, ..ok },
            Display {
                adaptation: 0.0,
                ..ok
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }
}

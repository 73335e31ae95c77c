//! The display observer: static adaptation and reference responses
//! (MODEL_NOTES S9, S13; seed eqs. 26, 27, §4.4, §4.5).

use super::ModelParams;
use super::adaptation::bleach_steady;
use super::hunt::{ln_lum, sigma_cone, sigma_rod, unit_response};
use super::output::{Encoding, OutputEncoding, XYZ_TO_BT709};
use crate::colour::gamut::BT709_Y;
use crate::colour::{Mat3, Primaries, mat3_mul};
use serde::{Deserialize, Serialize};

/// The primaries of the display's panel (its gamut). The white is D65 for
/// all three, so the von Kries destination does not depend on them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DisplayPrimaries {
    /// ITU-R BT.709 / sRGB (the default).
    #[default]
    Bt709,
    /// Display P3 (SMPTE EG 432-1, D65 white).
    #[serde(alias = "p3-d65", alias = "display-p3")]
    P3,
    /// ITU-R BT.2020 / BT.2100.
    Bt2020,
}

impl DisplayPrimaries {
    pub fn primaries(self) -> Primaries {
        match self {
            DisplayPrimaries::Bt709 => Primaries::BT709,
            DisplayPrimaries::P3 => Primaries::P3_D65,
            DisplayPrimaries::Bt2020 => Primaries::BT2020,
        }
    }

    /// The Y'CbCr matrix video in these primaries is written with:
    /// BT.2020 non-constant luminance for BT.2020, else BT.709.
    pub fn yuv_matrix(self) -> crate::colour::ycbcr::YuvMatrix {
        match self {
            DisplayPrimaries::Bt2020 => crate::colour::ycbcr::YuvMatrix::Bt2020Ncl,
            _ => crate::colour::ycbcr::YuvMatrix::Bt709,
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            DisplayPrimaries::Bt709 => "BT.709",
            DisplayPrimaries::P3 => "P3-D65",
            DisplayPrimaries::Bt2020 => "BT.2020",
        }
    }
}

/// The display's signal transfer (`display.transfer`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DisplayTransfer {
    /// Inverse BT.1886 (γ 2.4), relative to the peak.
    Bt1886,
    /// sRGB (IEC 61966-2-1), relative to the peak.
    Srgb,
    /// SMPTE ST 2084 / BT.2100 PQ, absolute.
    Pq,
    /// BT.2100 HLG, nominal peak = `display.peak`.
    Hlg,
}

impl DisplayTransfer {
    pub fn encoding(self) -> OutputEncoding {
        match self {
            DisplayTransfer::Bt1886 => OutputEncoding::Sdr(Encoding::Bt1886),
            DisplayTransfer::Srgb => OutputEncoding::Sdr(Encoding::Srgb),
            DisplayTransfer::Pq => OutputEncoding::Pq,
            DisplayTransfer::Hlg => OutputEncoding::Hlg,
        }
    }

    pub fn is_hdr(self) -> bool {
        self.encoding().is_hdr()
    }
}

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
    /// The panel's primaries (gamut mapping maps into them).
    pub primaries: DisplayPrimaries,
    /// The signal's transfer; `None`: the output's own SDR encoding (sRGB for
    /// PNG, BT.1886 for video), as before HDR targets existed.
    pub transfer: Option<DisplayTransfer>,
}

impl Default for Display {
    fn default() -> Self {
        Display {
            peak: 100.0,
            black: 0.0,
            flare: 0.01,
            adaptation: 0.2,
            primaries: DisplayPrimaries::Bt709,
            transfer: None,
        }
    }
}

/// The named displays of `display.preset`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DisplayPreset {
    /// The default SDR display: BT.709, 100 cd/m², the output's SDR encoding.
    Sdr,
    /// HDR10: BT.2020 container and gamut, PQ, 1000 cd/m² peak, 0.005 black.
    #[serde(rename = "hdr10-1000")]
    Hdr10_1000,
    /// HLG: BT.2020, nominal peak 1000 cd/m² (system gamma 1.2), 0.005 black.
    #[serde(rename = "hlg-1000")]
    Hlg1000,
}

impl DisplayPreset {
    /// The preset's display. For the HDR presets the viewing flare is 1 cd/m²
    /// (0.001 of the peak: the same absolute flare as the SDR default, 0.01 of
    /// 100 cd/m²) and the viewer adapts to 40 cd/m² (0.04 of the peak: 0.2 of
    /// BT.2408's HDR reference white of 203 cd/m², as the SDR default adapts
    /// to 0.2 of its 100 cd/m² white).
    pub fn display(self) -> Display {
        let hdr = |transfer| Display {
            peak: 1000.0,
            black: 0.005,
            flare: 0.001,
            adaptation: 0.04,
            primaries: DisplayPrimaries::Bt2020,
            transfer: Some(transfer),
        };
        match self {
            DisplayPreset::Sdr => Display::default(),
            DisplayPreset::Hdr10_1000 => hdr(DisplayTransfer::Pq),
            DisplayPreset::Hlg1000 => hdr(DisplayTransfer::Hlg),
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
        if self.transfer == Some(DisplayTransfer::Pq) && self.peak > 10_000.0 {
            return Err(format!(
                "display.peak: PQ (ST 2084) codes at most 10000 cd/m², got {}",
                self.peak
            ));
        }
        Ok(())
    }

    /// PQ or HLG.
    pub fn is_hdr(&self) -> bool {
        self.transfer.is_some_and(|t| t.is_hdr())
    }

    /// The primaries of the output signal: BT.2020 for PQ and HLG (BT.2100's
    /// container, whatever the panel's gamut), else the panel's own.
    pub fn container(&self) -> DisplayPrimaries {
        if self.is_hdr() {
            DisplayPrimaries::Bt2020
        } else {
            self.primaries
        }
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
    /// The panel's primaries (the gamut S21 maps into) and the signal's (S20).
    pub gamut: DisplayPrimaries,
    pub container: DisplayPrimaries,
    /// XYZ → linear RGB in the gamut's primaries.
    pub xyz_to_gamut: Mat3,
    /// The Y row of the gamut's RGB → XYZ matrix (S21's luminance).
    pub gamut_y: [f64; 3],
    /// Gamut RGB → container RGB, when they differ (P3 in BT.2020).
    pub gamut_to_container: Option<Mat3>,
    /// The signal's transfer, if the display fixes it (`None`: the output's SDR default).
    pub transfer: Option<DisplayTransfer>,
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
            gamut: d.primaries,
            container: d.container(),
            // BT.709 keeps the constants of S20/S21 bit for bit (SDR goldens).
            xyz_to_gamut: match d.primaries {
                DisplayPrimaries::Bt709 => *XYZ_TO_BT709,
                p => p.primaries().xyz_to_rgb(),
            },
            gamut_y: match d.primaries {
                DisplayPrimaries::Bt709 => BT709_Y,
                p => p.primaries().rgb_to_xyz()[1],
            },
            gamut_to_container: (d.container() != d.primaries).then(|| {
                mat3_mul(
                    &d.container().primaries().xyz_to_rgb(),
                    &d.primaries.primaries().rgb_to_xyz(),
                )
            }),
            transfer: d.transfer,
        };
        dp.w_d = dp.response(d.peak, d.peak, p.n);
        dp.k_d = dp.response(l_black_ref, l_black_ref, p.n);
        dp
    }

    /// True for the default target of the fast paths: SDR (or unset
    /// transfer) in BT.709, which their constants and tables assume.
    pub fn is_sdr_bt709(&self) -> bool {
        self.gamut == DisplayPrimaries::Bt709
            && self.container == DisplayPrimaries::Bt709
            && !self.transfer.is_some_and(|t| t.is_hdr())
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

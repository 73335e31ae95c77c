//! From display XYZ to encoded display RGB (MODEL_NOTES S19–S22): von Kries,
//! the display model, the display's primaries, gamut mapping and encoding
//! (SDR relative encodings, and the absolute HDR ones of BT.2100: PQ and HLG).

use super::display::DisplayParams;
use super::frame::FrameParams;
use crate::colour::gamut::desaturate_into_gamut;
use crate::colour::transfer::{bt1886_encode, hlg_inverse_ootf, hlg_oetf, srgb_encode};
use crate::colour::ycbcr::Transfer;
use crate::colour::{D65, Mat3, Primaries, mat3_vec};
use serde::{Deserialize, Serialize};
use std::sync::LazyLock;

/// The signal encoding of the output (S22).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Encoding {
    /// sRGB OETF (IEC 61966-2-1), the default.
    #[default]
    Srgb,
    /// Inverse BT.1886 EOTF with zero black (γ 2.4), for BT.709 video.
    Bt1886,
}

impl Encoding {
    #[inline]
    pub fn encode(self, x: f64) -> f64 {
        match self {
            Encoding::Srgb => srgb_encode(x),
            Encoding::Bt1886 => bt1886_encode(x),
        }
    }
}

/// The transfer of an output signal: an SDR encoding (relative to the
/// display's peak), or one of the two HDR transfers of ITU-R BT.2100, which
/// are absolute and so need the display's peak and black
/// ([`encode_output`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(from = "Encoding")]
pub enum OutputEncoding {
    /// sRGB or BT.1886, relative to the peak (S22).
    Sdr(Encoding),
    /// SMPTE ST 2084 / BT.2100 PQ: the signal codes absolute luminance.
    Pq,
    /// BT.2100 HLG for a display of nominal peak = the display's peak.
    Hlg,
}

impl OutputEncoding {
    /// PQ or HLG.
    pub fn is_hdr(self) -> bool {
        !matches!(self, OutputEncoding::Sdr(_))
    }

    /// The SDR encoding, if it is one.
    pub fn sdr(self) -> Option<Encoding> {
        match self {
            OutputEncoding::Sdr(e) => Some(e),
            _ => None,
        }
    }

    /// The signal's transfer as the video and PNG tags describe it, with
    /// the display's peak (SDR code white, HLG nominal peak).
    pub fn transfer(self, peak: f64) -> Transfer {
        match self {
            OutputEncoding::Sdr(Encoding::Srgb) => Transfer::Srgb { white: peak },
            OutputEncoding::Sdr(Encoding::Bt1886) => Transfer::Bt1886 { white: peak },
            OutputEncoding::Pq => Transfer::Pq,
            OutputEncoding::Hlg => Transfer::Hlg { peak },
        }
    }

    /// Short name (traces, logs).
    pub fn name(self) -> &'static str {
        match self {
            OutputEncoding::Sdr(Encoding::Srgb) => "srgb",
            OutputEncoding::Sdr(Encoding::Bt1886) => "bt1886",
            OutputEncoding::Pq => "pq",
            OutputEncoding::Hlg => "hlg",
        }
    }
}

impl Default for OutputEncoding {
    fn default() -> Self {
        OutputEncoding::Sdr(Encoding::default())
    }
}

impl From<Encoding> for OutputEncoding {
    fn from(e: Encoding) -> Self {
        OutputEncoding::Sdr(e)
    }
}

/// XYZ → linear display RGB (BT.709 primaries, D65 white), computed once.
pub static XYZ_TO_BT709: LazyLock<Mat3> = LazyLock::new(|| Primaries::BT709.xyz_to_rgb());

/// S19 + S20 + S21: display XYZ (cd/m², before von Kries) → linear RGB
/// relative to the display (0 = black, 1 = peak), inside [0, 1]³, in the
/// display's output primaries ([`DisplayParams::container`]: BT.709 for the
/// default SDR display, BT.2020 for a PQ/HLG signal).
///
/// S20's display model: emission = black·white + (peak − black)·RGB, so
/// `RGB = M_gamut⁻¹ · (XYZ − black·w_D65)/(peak − black)`; S21 maps that into
/// the cube of the display's own primaries (its gamut); a gamut narrower than
/// the signal's container (P3 in BT.2020) is then re-expressed in the
/// container's primaries, exactly and inside its cube (a subset).
#[inline]
pub fn display_linear(fp: &FrameParams, xyz_d: [f64; 3]) -> [f64; 3] {
    let xyz = match &fp.von_kries {
        Some(m) => mat3_vec(m, xyz_d),
        None => xyz_d,
    };
    let d = &fp.display;
    let w = D65.to_xyz_unit_y();
    let span = d.peak - d.black;
    let rel = [
        (xyz[0] - d.black * w[0]) / span,
        (xyz[1] - d.black * w[1]) / span,
        (xyz[2] - d.black * w[2]) / span,
    ];
    let rgb = desaturate_into_gamut(mat3_vec(&d.xyz_to_gamut, rel), d.gamut_y);
    match &d.gamut_to_container {
        Some(m) => mat3_vec(m, rgb).map(|c| c.clamp(0.0, 1.0)),
        None => rgb,
    }
}

/// S22: encodes linear display RGB and applies the final safety net
/// (a non-finite value becomes 0; it never fires on sanitised input).
#[inline]
pub fn encode_rgb(rgb: [f64; 3], enc: Encoding) -> [f64; 3] {
    rgb.map(|c| {
        let v = enc.encode(c);
        if v.is_finite() {
            v.clamp(0.0, 1.0)
        } else {
            0.0
        }
    })
}

/// S22 for any output: SDR as [`encode_rgb`]; PQ and HLG (BT.2100) encode
/// the absolute light of the S20 display model, `F = black + (peak − black)·RGB`
/// cd/m² per channel:
///
/// * PQ: `E′ = ((c₁ + c₂·Y^m₁)/(1 + c₃·Y^m₁))^m₂` with `Y = F/10000`
///   (the inverse EOTF of SMPTE ST 2084 and BT.2100 Table 4);
/// * HLG: the inverse of BT.2100's HLG EOTF with nominal peak `L_W = peak`
///   and `L_B = 0` (the panel's black is in `F`): scene light
///   `E = F / (L_W·Y_S^(γ−1))`, `Y_S = (Y_D/L_W)^(1/γ)` (inverse OOTF, Table 5,
///   `γ = 1.2 + 0.42·log10(L_W/1000)`), then the OETF
///   `E′ = √(3E)` for `E ≤ 1/12`, else `a·ln(12E − b) + c`. A colour whose
///   scene light leaves [0, 1] (bright and saturated: the OOTF scales by
///   luminance) is scaled into it, keeping its chromaticity.
///
/// The result is clamped to [0, 1]; a non-finite value becomes 0.
#[inline]
pub fn encode_output(rgb: [f64; 3], enc: OutputEncoding, d: &DisplayParams) -> [f64; 3] {
    let light = || {
        let span = d.peak - d.black;
        rgb.map(|c| d.black + span * c.clamp(0.0, 1.0))
    };
    let e = match enc {
        OutputEncoding::Sdr(e) => return encode_rgb(rgb, e),
        OutputEncoding::Pq => Transfer::Pq.encode(light()),
        OutputEncoding::Hlg => {
            // A bright saturated colour can need scene light E > 1 (the OOTF
            // brightens by luminance, not by channel): scale it down to the
            // signal's range, keeping its hue and saturation.
            let e = hlg_inverse_ootf(light(), d.peak);
            let m = e[0].max(e[1]).max(e[2]);
            let e = if m > 1.0 { e.map(|c| c / m) } else { e };
            e.map(hlg_oetf)
        }
    };
    e.map(|v| {
        if v.is_finite() {
            v.clamp(0.0, 1.0)
        } else {
            0.0
        }
    })
}

/// Quantises a signal in [0, 1] to `bits` (≤ 16) with round-half-up, full range.
#[inline]
pub fn quantize(v: f64, bits: u32) -> u16 {
    let max = ((1u32 << bits) - 1) as f64;
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    (v * max + 0.5).floor() as u16
}

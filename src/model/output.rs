//! From display XYZ to encoded display RGB (MODEL_NOTES S19–S22): von Kries,
//! the display model, BT.709 primaries, gamut mapping and encoding.

use super::frame::FrameParams;
use crate::colour::gamut::{BT709_Y, desaturate_into_gamut};
use crate::colour::transfer::{bt1886_encode, srgb_encode};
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

/// XYZ → linear display RGB (BT.709 primaries, D65 white), computed once.
pub static XYZ_TO_BT709: LazyLock<Mat3> = LazyLock::new(|| Primaries::BT709.xyz_to_rgb());

/// S19 + S20 + S21: display XYZ (cd/m², before von Kries) → linear BT.709
/// RGB relative to the display (0 = black, 1 = peak), inside [0, 1]³.
///
/// S20's display model: emission = black·white + (peak − black)·RGB, so
/// `RGB = M₇₀₉⁻¹ · (XYZ − black·w_D65)/(peak − black)`.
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
    desaturate_into_gamut(mat3_vec(&XYZ_TO_BT709, rel), BT709_Y)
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

//! Error measurement between a fast kernel's output and the `f64` reference
//! (issue 5, item 1): CIEDE2000 between two encoded display frames, PSNR, and
//! the absolute error of the displayed luminance in cd/m².
//!
//! Encoded frames are decoded with the exact inverse of their encoding
//! (sRGB EOTF or BT.1886 γ 2.4, MODEL_NOTES S22), to linear BT.709 RGB
//! relative to the display, then to CIE XYZ (D65, display white Y = 1) and to
//! CIELAB relative to D65. Displayed luminance is `black + (peak − black)·Y`
//! (the display model of S20).

pub mod ciede2000;
pub mod itp;
pub mod scenes;
pub mod white;

pub use ciede2000::{Lab, ciede2000};

use crate::colour::transfer::{bt1886_decode, srgb_decode};
use crate::colour::{D65, Primaries, mat3_vec};
use crate::model::Encoding;
use std::sync::LazyLock;

static RGB709_TO_XYZ: LazyLock<crate::colour::Mat3> =
    LazyLock::new(|| Primaries::BT709.rgb_to_xyz());

/// CIE 1976 L*a*b* of XYZ relative to the white `wn` (CIE 15:2004 §8.2.1).
pub fn xyz_to_lab(xyz: [f64; 3], wn: [f64; 3]) -> Lab {
    const E: f64 = 216.0 / 24389.0;
    const K: f64 = 24389.0 / 27.0;
    let f = |t: f64| {
        if t > E {
            t.cbrt()
        } else {
            (K * t + 16.0) / 116.0
        }
    };
    let (fx, fy, fz) = (f(xyz[0] / wn[0]), f(xyz[1] / wn[1]), f(xyz[2] / wn[2]));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// Linear BT.709 RGB relative to the display (1 = peak) → CIELAB (D65).
pub fn linear_rgb_to_lab(rgb: [f64; 3]) -> Lab {
    xyz_to_lab(mat3_vec(&RGB709_TO_XYZ, rgb), D65.to_xyz_unit_y())
}

/// Decodes one signal value in [0, 1] to display-linear light.
#[inline]
pub fn decode(v: f64, enc: Encoding) -> f64 {
    match enc {
        Encoding::Srgb => srgb_decode(v),
        Encoding::Bt1886 => bt1886_decode(v),
    }
}

/// The 256 display-linear values of the 8-bit codes of `enc`.
pub fn decode_table8(enc: Encoding) -> [f64; 256] {
    std::array::from_fn(|i| decode(i as f64 / 255.0, enc))
}

/// Summary of per-pixel ΔE₀₀ values.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DeltaEStats {
    pub mean: f64,
    /// 99th percentile (nearest rank).
    pub p99: f64,
    pub max: f64,
    pub pixels: usize,
}

impl DeltaEStats {
    /// Summarises `values` (reorders them).
    pub fn from_values(values: &mut [f64]) -> Self {
        let n = values.len();
        if n == 0 {
            return DeltaEStats::default();
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let max = values.iter().copied().fold(0.0, f64::max);
        let k = ((0.99 * n as f64).ceil() as usize).clamp(1, n) - 1;
        let (_, p99, _) = values.select_nth_unstable_by(k, f64::total_cmp);
        DeltaEStats {
            mean,
            p99: *p99,
            max,
            pixels: n,
        }
    }

    /// The worst of two summaries, field by field (mean weighted by pixels).
    pub fn merge(self, o: DeltaEStats) -> DeltaEStats {
        let n = self.pixels + o.pixels;
        if n == 0 {
            return self;
        }
        DeltaEStats {
            mean: (self.mean * self.pixels as f64 + o.mean * o.pixels as f64) / n as f64,
            p99: self.p99.max(o.p99),
            max: self.max.max(o.max),
            pixels: n,
        }
    }
}

/// Absolute error of the displayed luminance, cd/m².
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LuminanceError {
    pub max_abs: f64,
    pub mean_abs: f64,
}

/// Everything measured between a reference frame and a test frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameComparison {
    pub delta_e: DeltaEStats,
    /// PSNR over all code values, dB (`f64::INFINITY` when identical).
    pub psnr_db: f64,
    pub luminance: LuminanceError,
}

/// The display a frame is shown on, for luminance errors (S20).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisplayLight {
    pub peak: f64,
    pub black: f64,
}

impl DisplayLight {
    #[inline]
    fn luminance(&self, rgb: [f64; 3]) -> f64 {
        let y = crate::colour::gamut::BT709_Y;
        self.black + (self.peak - self.black) * (y[0] * rgb[0] + y[1] * rgb[1] + y[2] * rgb[2])
    }
}

/// ΔE₀₀ of every pixel between two 8-bit encoded frames (same length).
pub fn delta_e_values8(reference: &[[u8; 3]], test: &[[u8; 3]], enc: Encoding) -> Vec<f64> {
    let lut = decode_table8(enc);
    let lab = |c: [u8; 3]| linear_rgb_to_lab(c.map(|v| lut[v as usize]));
    reference
        .iter()
        .zip(test)
        .map(|(a, b)| {
            if a == b {
                0.0
            } else {
                ciede2000(lab(*a), lab(*b))
            }
        })
        .collect()
}

/// PSNR (dB) over all channels of two frames of `bits`-bit codes.
pub fn psnr<T: Copy + Into<f64>>(reference: &[[T; 3]], test: &[[T; 3]], bits: u32) -> f64 {
    let mut se = 0.0;
    let mut n = 0usize;
    for (a, b) in reference.iter().zip(test) {
        for k in 0..3 {
            let d = a[k].into() - b[k].into();
            se += d * d;
            n += 1;
        }
    }
    if n == 0 || se == 0.0 {
        return f64::INFINITY;
    }
    let max = ((1u64 << bits) - 1) as f64;
    10.0 * (max * max / (se / n as f64)).log10()
}

/// Compares two 8-bit encoded frames: ΔE₀₀ summary, PSNR and the displayed
/// luminance error (decoded codes, cd/m²).
pub fn compare8(
    reference: &[[u8; 3]],
    test: &[[u8; 3]],
    enc: Encoding,
    display: DisplayLight,
) -> FrameComparison {
    let mut de = delta_e_values8(reference, test, enc);
    let lut = decode_table8(enc);
    let lum = |c: &[u8; 3]| display.luminance(c.map(|v| lut[v as usize]));
    FrameComparison {
        delta_e: DeltaEStats::from_values(&mut de),
        psnr_db: psnr(reference, test, 8),
        luminance: luminance_error(reference.iter().map(lum), test.iter().map(lum)),
    }
}

/// Compares two 16-bit encoded frames (as [`compare8`]).
pub fn compare16(
    reference: &[[u16; 3]],
    test: &[[u16; 3]],
    enc: Encoding,
    display: DisplayLight,
) -> FrameComparison {
    let lin = |c: &[u16; 3]| c.map(|v| decode(v as f64 / 65535.0, enc));
    let mut de: Vec<f64> = reference
        .iter()
        .zip(test)
        .map(|(a, b)| {
            if a == b {
                0.0
            } else {
                ciede2000(linear_rgb_to_lab(lin(a)), linear_rgb_to_lab(lin(b)))
            }
        })
        .collect();
    let lum = |c: &[u16; 3]| display.luminance(lin(c));
    FrameComparison {
        delta_e: DeltaEStats::from_values(&mut de),
        psnr_db: psnr(reference, test, 16),
        luminance: luminance_error(reference.iter().map(lum), test.iter().map(lum)),
    }
}

/// Displayed-luminance error between two display-linear frames (1 = peak;
/// before encoding, so without quantisation), cd/m².
pub fn luminance_error_linear(
    reference: &[[f32; 3]],
    test: &[[f32; 3]],
    display: DisplayLight,
) -> LuminanceError {
    let lum = |c: &[f32; 3]| display.luminance(c.map(f64::from));
    luminance_error(reference.iter().map(lum), test.iter().map(lum))
}

fn luminance_error(a: impl Iterator<Item = f64>, b: impl Iterator<Item = f64>) -> LuminanceError {
    let (mut max, mut sum, mut n) = (0.0f64, 0.0, 0usize);
    for (x, y) in a.zip(b) {
        let d = (x - y).abs();
        let d = if d.is_nan() { f64::INFINITY } else { d };
        max = max.max(d);
        sum += d;
        n += 1;
    }
    LuminanceError {
        max_abs: max,
        mean_abs: if n == 0 { 0.0 } else { sum / n as f64 },
    }
}

//! OpenEXR input (via the `exr` crate): scanline or tiled, half or float
//! samples (a `uint` colour channel, EXR's type for object IDs, is refused,
//! and so are subsampled channels), any compression the crate reads; RGB(A), XYZ or Y channels; the
//! `chromaticities`, `whiteLuminance`, `adoptedNeutral` and
//! `framesPerSecond` attributes. Chromaticities within 1e-4 of BT.709,
//! BT.2020 or P3-D65 are taken as exactly that standard (the attribute
//! stores 32-bit floats).

use super::IoError;
use super::frame::PixelSpace;
use crate::colour::{Primaries, Xy};
use std::path::Path;

/// An HDR image as stored: linear values in the file's units.
#[derive(Clone, Debug)]
pub struct HdrImage {
    pub width: usize,
    pub height: usize,
    /// What the values are (RGB in the file's primaries, or XYZ).
    pub space: PixelSpace,
    /// Row-major pixels in file units.
    pub pixels: Vec<[f32; 3]>,
    /// cd/m² of one file unit when the file says so (EXR `whiteLuminance`).
    pub white_luminance: Option<f64>,
    /// The scene's neutral (EXR `adoptedNeutral`, else the primaries' white).
    pub white: Option<Xy>,
    /// EXR `framesPerSecond` (numerator, denominator).
    pub frames_per_second: Option<(i64, i64)>,
}

impl HdrImage {
    /// Converts the values to absolute cd/m² with `scale` cd/m² per unit.
    pub fn scaled(mut self, scale: f64) -> Self {
        let s = scale as f32;
        if s != 1.0 {
            for px in &mut self.pixels {
                *px = px.map(|c| c * s);
            }
        }
        self
    }
}

/// The largest image [`read_exr`] decodes: 2²⁶ pixels (e.g. 8192 × 8192; an
/// 8K UHD frame is 33 megapixels), with up to 4 channels' worth of samples.
pub const MAX_EXR_PIXELS: usize = 1 << 26;

const SUPPORTED_CHANNELS: &str = "R,G,B[,A] | X,Y,Z | Y (luminance only)";

/// Reads the first valid layer of an OpenEXR file at its largest resolution.
pub fn read_exr(path: &Path) -> Result<HdrImage, IoError> {
    use exr::prelude::*;
    // Open first so that a missing file reports the OS error.
    std::fs::File::open(path).map_err(|e| IoError::open(path, e))?;
    let decode = |reason: String| IoError::Decode {
        path: path.to_path_buf(),
        format: "OpenEXR",
        reason,
    };
    // A corrupt header can claim a huge image, and allocating for it would
    // abort the process: check the sizes before decoding.
    let meta = std::panic::catch_unwind(|| exr::meta::MetaData::read_from_file(path, false));
    match meta {
        Ok(Ok(meta)) => {
            for h in &meta.headers {
                let (w, hh) = (h.layer_size.width(), h.layer_size.height());
                let samples = w
                    .checked_mul(hh)
                    .and_then(|a| a.checked_mul(h.channels.list.len().max(1)));
                if w.saturating_mul(hh) > MAX_EXR_PIXELS
                    || samples.is_none_or(|s| s > 4 * MAX_EXR_PIXELS)
                {
                    return Err(decode(format!(
                        "the header claims a {w}×{hh} image with {} channels, more than this \
                         reader accepts ({MAX_EXR_PIXELS} pixels of up to 4 channels)",
                        h.channels.list.len()
                    )));
                }
            }
        }
        Ok(Err(e)) => return Err(decode(e.to_string())),
        Err(_) => return Err(decode("the decoder failed on this file's header".into())),
    }
    // The exr crate does not panic by design; the guard keeps that promise
    // ours even for inputs it has never seen.
    let result = std::panic::catch_unwind(|| {
        read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
    });
    let image = match result {
        Ok(Ok(img)) => img,
        Ok(Err(e)) => return Err(decode(e.to_string())),
        Err(_) => return Err(decode("the decoder failed on this file".into())),
    };
    let layer = &image.layer_data;
    let (width, height) = (layer.size.width(), layer.size.height());
    let n = width * height;

    let find = |name: &str| {
        layer.channel_data.list.iter().find(|c| {
            let full = c.name.to_string();
            // Accept a layer prefix ("beauty.R") as well as the bare name.
            full == name || full.rsplit('.').next() == Some(name)
        })
    };
    let values =
        |c: &AnyChannel<FlatSamples>| -> Vec<f32> { c.sample_data.values_as_f32().collect() };

    let attrs = &image.attributes;
    let primaries = match &attrs.chromaticities {
        None => None,
        Some(c) => Some(primaries_from(c).map_err(|reason| IoError::Attribute {
            path: path.to_path_buf(),
            field: "chromaticities",
            reason,
        })?),
    };

    // Every colour channel used must be half or float with one sample per
    // pixel: a uint channel holds IDs, not light, and a subsampled channel
    // (x/y sampling > 1) has fewer samples than the image has pixels.
    let channel = |name: &str| -> std::result::Result<Option<&AnyChannel<FlatSamples>>, IoError> {
        let Some(c) = find(name) else {
            return Ok(None);
        };
        if matches!(c.sample_data, FlatSamples::U32(_)) {
            return Err(IoError::Unsupported {
                path: path.to_path_buf(),
                what: "sample type of channel",
                found: format!("{} (uint)", c.name),
                supported: "half, float",
            });
        }
        if c.sample_data.len() != n {
            return Err(IoError::Unsupported {
                path: path.to_path_buf(),
                what: "subsampled channel",
                found: format!(
                    "{} ({} samples for {width}×{height} pixels)",
                    c.name,
                    c.sample_data.len()
                ),
                supported: "one sample per pixel",
            });
        }
        Ok(Some(c))
    };
    let (space, pixels) = match (
        channel("R")?,
        channel("G")?,
        channel("B")?,
        channel("X")?,
        channel("Y")?,
        channel("Z")?,
    ) {
        (Some(r), Some(g), Some(b), ..) => {
            let (r, g, b) = (values(r), values(g), values(b));
            let px = (0..n).map(|i| [r[i], g[i], b[i]]).collect();
            (
                PixelSpace::LinearRgb(primaries.unwrap_or(Primaries::BT709)),
                px,
            )
        }
        (.., Some(x), Some(y), Some(z)) => {
            let (x, y, z) = (values(x), values(y), values(z));
            (
                PixelSpace::Xyz,
                (0..n).map(|i| [x[i], y[i], z[i]]).collect(),
            )
        }
        (_, _, _, None, Some(y), None) => {
            // Luminance only: a grey of the file's white.
            let w = primaries
                .map(|p| p.white)
                .unwrap_or(crate::colour::D65)
                .to_xyz_unit_y();
            let y = values(y);
            let px = y
                .iter()
                .map(|&v| [w[0] as f32 * v, v, w[2] as f32 * v])
                .collect();
            (PixelSpace::Xyz, px)
        }
        _ => {
            let names: Vec<String> = layer
                .channel_data
                .list
                .iter()
                .map(|c| c.name.to_string())
                .collect();
            return Err(IoError::Unsupported {
                path: path.to_path_buf(),
                what: "channel set",
                found: names.join(","),
                supported: SUPPORTED_CHANNELS,
            });
        }
    };

    let white_luminance = match layer.attributes.white_luminance {
        None => None,
        Some(w) if w.is_finite() && w > 0.0 => Some(w as f64),
        Some(w) => {
            return Err(IoError::Attribute {
                path: path.to_path_buf(),
                field: "whiteLuminance",
                reason: format!("must be a luminance > 0 cd/m², found {w}"),
            });
        }
    };
    let neutral = layer
        .attributes
        .adopted_neutral
        .map(|v| Xy::new(v.x() as f64, v.y() as f64))
        .filter(|w| valid_xy(*w));
    let frames_per_second = layer
        .attributes
        .frames_per_second
        .filter(|(n, d)| *n > 0 && *d > 0)
        .map(|(n, d)| (n as i64, d as i64));

    Ok(HdrImage {
        width,
        height,
        space,
        pixels,
        white_luminance,
        white: neutral.or(primaries.map(|p| p.white)),
        frames_per_second,
    })
}

fn valid_xy(c: Xy) -> bool {
    c.x.is_finite() && c.y.is_finite() && c.y > 1e-6 && c.x >= 0.0 && c.x + c.y <= 1.0 + 1e-6
}

fn primaries_from(c: &exr::meta::attribute::Chromaticities) -> Result<Primaries, String> {
    let xy = |v: exr::math::Vec2<f32>| Xy::new(v.x() as f64, v.y() as f64);
    let p = Primaries {
        red: xy(c.red),
        green: xy(c.green),
        blue: xy(c.blue),
        white: xy(c.white),
    };
    for (name, v) in [
        ("red", p.red),
        ("green", p.green),
        ("blue", p.blue),
        ("white", p.white),
    ] {
        if !valid_xy(v) {
            return Err(format!(
                "{name} ({}, {}) is not a valid chromaticity",
                v.x, v.y
            ));
        }
    }
    if crate::colour::mat3_inverse(&p.rgb_to_xyz()).is_none()
        || p.rgb_to_xyz().iter().flatten().any(|v| !v.is_finite())
    {
        return Err("the primaries are collinear (no RGB → XYZ matrix)".into());
    }
    // The attribute holds 32-bit floats: give the exact standard set when the
    // file means one, so that equal spaces compare equal.
    for std in [Primaries::BT709, Primaries::BT2020, Primaries::P3_D65] {
        if p.approx_eq(&std) {
            return Ok(std);
        }
    }
    Ok(p)
}

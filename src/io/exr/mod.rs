//! OpenEXR input: scanline or tiled, half/float/uint, any compression the
//! `exr` crate decodes, single- or multi-part, single- or multi-view.
//!
//! * **Channels**: RGB(A), XYZ, luminance/chroma `Y,RY,BY` (chroma
//!   subsampled 2×2, as OpenEXR's `RgbaOutputFile` writes it: reconstructed
//!   as OpenEXR reads it, see [`yc`]), luminance `Y` alone, or a lone channel
//!   of any name, read as luminance (with a note). Which part, view and
//!   layer: [`parts`].
//! * **Attributes**: `chromaticities` (any primaries that give a finite,
//!   invertible RGB → XYZ matrix, imaginary ones included, like ACES AP0's;
//!   the white must be a real chromaticity), `whiteLuminance`,
//!   `adoptedNeutral`, `framesPerSecond`. Chromaticities within 1e-4 of
//!   BT.709, BT.2020, P3-D65, ACES AP0 or AP1 are taken as exactly that
//!   standard (the attribute stores 32-bit floats); the XYZ convention (red
//!   (1, 0), green (0, 1), blue (0, 0)) gives XYZ pixels.
//! * **Scene white** ([`HdrImage::white`]): `adoptedNeutral`, else the
//!   chromaticities' white, except for XYZ pixels, whose conventional white
//!   (⅓, ⅓) only scales the encoding and says nothing of the scene.
//! * **Not read**: deep images (an error that says so); lower mip/rip
//!   levels (the largest is read); the data window is the image (the display
//!   window is ignored).
//!
//! Sizes are checked before anything is decoded ([`MAX_EXR_PIXELS`]), and
//! the decoders run under `catch_unwind`: no input makes the reader panic.

mod decode;
pub mod parts;
mod rgb_half;
pub mod yc;

pub(crate) use decode::count_bad;
pub use parts::{ExrSelect, part_name};

use super::IoError;
use super::frame::PixelSpace;
use crate::colour::{Primaries, Xy};
use decode::Plane;
use parts::{ChooseError, ColourSet};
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
    /// The scene's neutral (EXR `adoptedNeutral`, else the primaries' white
    /// unless the pixels are XYZ; `None`: unknown, D65 is assumed).
    pub white: Option<Xy>,
    /// EXR `framesPerSecond` (numerator, denominator).
    pub frames_per_second: Option<(i64, i64)>,
    /// The part and/or view read, when the file has several and the caller
    /// did not choose ("part 0 'rgba_right' (view 'right') of 10"): callers
    /// report it together with how to choose ([`ExrSelect`]).
    pub selection: Option<String>,
    /// Other things the reader assumed, to report as warnings (a lone channel
    /// read as luminance, one layer chosen among several).
    pub notes: Vec<String>,
    /// (non-finite, negative) pixels, when the reader counted them while
    /// writing `pixels` (saves the caller a pass over the frame).
    pub bad_pixels: Option<(u64, u64)>,
}

impl HdrImage {
    /// Converts the values to absolute cd/m² with `scale` cd/m² per unit.
    pub fn scaled(mut self, scale: f64) -> Self {
        decode::scale_pixels(&mut self.pixels, scale as f32);
        self
    }
}

/// The largest image [`read_exr`] decodes: 2²⁶ pixels (e.g. 8192 × 8192; an
/// 8K UHD frame is 33 megapixels), with up to 4 channels' worth of samples.
pub const MAX_EXR_PIXELS: usize = 1 << 26;

const SUPPORTED_CHANNELS: &str =
    "R,G,B[,A] | X,Y,Z | Y,RY,BY (luminance/chroma) | Y | a single channel (as luminance)";

/// How many cd/m² one unit of a file is: the one `given` (a pipeline's
/// `luminance_scale`), else the file's own (EXR `whiteLuminance`), else
/// `default`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitScale {
    pub given: Option<f64>,
    pub default: f64,
}

impl UnitScale {
    /// File units as they are (one cd/m² per unit whatever the file says).
    pub const NONE: UnitScale = UnitScale {
        given: Some(1.0),
        default: 1.0,
    };

    /// The scale for a file whose own is `white_luminance`.
    pub fn of(&self, white_luminance: Option<f64>) -> f64 {
        self.given.or(white_luminance).unwrap_or(self.default)
    }
}

/// Reads an OpenEXR file at its largest resolution: the part and view
/// chosen automatically ([`read_exr_with`] with no choice).
pub fn read_exr(path: &Path) -> Result<HdrImage, IoError> {
    read_exr_with(path, &ExrSelect::default())
}

/// Reads an OpenEXR file at its largest resolution, from the part and view
/// `select` asks for (rules in [`parts`]).
pub fn read_exr_with(path: &Path, select: &ExrSelect) -> Result<HdrImage, IoError> {
    read_exr_scaled(path, select, UnitScale::NONE)
}

/// [`read_exr_with`], the pixels multiplied by `scale`'s factor for this
/// file ([`UnitScale::of`] its `whiteLuminance`): the same values as
/// [`HdrImage::scaled`] afterwards, without a second pass over the frame
/// (the usual half RGB frame is scaled while its rows are in cache). The
/// bad-pixel counts are of the file's values; a positive scale keeps signs
/// and finiteness.
pub fn read_exr_scaled(
    path: &Path,
    select: &ExrSelect,
    scale: UnitScale,
) -> Result<HdrImage, IoError> {
    // Open first so that a missing file reports the OS error.
    std::fs::File::open(path).map_err(|e| IoError::open(path, e))?;
    let decode = |reason: String| IoError::Decode {
        path: path.to_path_buf(),
        format: "OpenEXR",
        reason,
    };
    // The headers, not validated: the crate's validation refuses subsampled
    // channels and deep parts, which are told apart below.
    let meta = std::panic::catch_unwind(|| exr::meta::MetaData::read_from_file(path, false));
    let meta = match meta {
        Ok(Ok(meta)) => meta,
        Ok(Err(e)) => return Err(decode(e.to_string())),
        Err(_) => return Err(decode("the decoder failed on this file's header".into())),
    };
    if meta.headers.is_empty() {
        return Err(decode("the file has no header".into()));
    }
    // A corrupt header can claim a huge image, and allocating for it would
    // abort the process: check the sizes before decoding.
    for h in &meta.headers {
        let (w, hh) = (h.layer_size.width(), h.layer_size.height());
        let samples = w
            .checked_mul(hh)
            .and_then(|a| a.checked_mul(h.channels.list.len().max(1)));
        if w.saturating_mul(hh) > MAX_EXR_PIXELS || samples.is_none_or(|s| s > 4 * MAX_EXR_PIXELS) {
            return Err(decode(format!(
                "the header claims a {w}×{hh} image with {} channels, more than this \
                 reader accepts ({MAX_EXR_PIXELS} pixels of up to 4 channels)",
                h.channels.list.len()
            )));
        }
    }

    let plan = parts::choose(&meta.headers, select).map_err(|e| match e {
        ChooseError::Select { field, reason } => IoError::Select {
            path: path.to_path_buf(),
            field,
            reason,
        },
        ChooseError::Deep { what } => IoError::Unsupported {
            path: path.to_path_buf(),
            what: "image type",
            found: what,
            supported: "flat scanline or tiled images; a deep image holds a list of samples \
                        per pixel: flatten (composite) it first",
        },
        ChooseError::SampleType { channel } => IoError::Unsupported {
            path: path.to_path_buf(),
            what: "sample type of channel",
            found: format!("{channel} (uint)"),
            supported: "half, float (uint channels hold IDs, not light)",
        },
        ChooseError::Channels { found } => IoError::Unsupported {
            path: path.to_path_buf(),
            what: "channel set",
            found,
            supported: SUPPORTED_CHANNELS,
        },
    })?;
    let header = &meta.headers[plan.part];
    check_sampling(header, &plan.set).map_err(|found| IoError::Unsupported {
        path: path.to_path_buf(),
        what: "channel sampling",
        found,
        supported: "1×1, and 2×2 for the chroma channels RY, BY",
    })?;
    let attrs = Attributes::of(header).map_err(|(field, reason)| IoError::Attribute {
        path: path.to_path_buf(),
        field,
        reason,
    })?;

    // The exr crate does not panic by design; the guard keeps that promise
    // ours even for inputs it has never seen.
    let (width, height) = (header.layer_size.width(), header.layer_size.height());
    let factor = scale.of(attrs.white_luminance) as f32;
    // The usual frame, half RGB that the crate reads: straight into pixels.
    if let ColourSet::Rgb(rgb) = plan.set
        && !decode::crate_refuses(&meta)
    {
        match std::panic::catch_unwind(|| {
            decode::read_rgb_half_with_crate(path, header, plan.part, rgb, factor)
        }) {
            Ok(Ok(Some((pixels, bad)))) => {
                let decoded = (attrs.rgb_space(), pixels, Some(bad));
                return Ok(image(width, height, decoded, &attrs, plan));
            }
            Ok(Ok(None)) => {}
            Ok(Err(e)) => return Err(decode(e)),
            Err(_) => return Err(decode("the decoder failed on this file".into())),
        }
    }
    let wanted = plan.set.channels();
    let planes = std::panic::catch_unwind(|| {
        if decode::crate_refuses(&meta) {
            decode::read_scanline_part(path, plan.part, &wanted)
        } else {
            decode::read_with_crate(path, header, plan.part, &wanted)
        }
    });
    let planes = match planes {
        Ok(Ok(p)) => p,
        Ok(Err(e)) => return Err(decode(e)),
        Err(_) => return Err(decode("the decoder failed on this file".into())),
    };
    let (space, pixels, bad_pixels) =
        match std::panic::catch_unwind(|| pixels_of(&plan.set, &planes, &attrs)) {
            Ok(Ok(p)) => p,
            Ok(Err(PixelsError::Weights(reason))) => {
                return Err(IoError::Attribute {
                    path: path.to_path_buf(),
                    field: "chromaticities",
                    reason,
                });
            }
            Ok(Err(PixelsError::Chroma(reason))) => return Err(decode(reason)),
            Err(_) => return Err(decode("the luminance/chroma conversion failed".into())),
        };
    debug_assert_eq!(pixels.len(), width * height);
    Ok(image(width, height, (space, pixels, bad_pixels), &attrs, plan).scaled(f64::from(factor)))
}

/// RGB, XYZ and luminance channels at full resolution; chroma at full or half.
fn check_sampling(h: &exr::meta::header::Header, set: &ColourSet) -> Result<(), String> {
    let list = &h.channels.list;
    let s = |i: usize| (list[i].sampling.x(), list[i].sampling.y());
    let full: Vec<usize> = match *set {
        ColourSet::Yc { y, ry, by } => {
            for c in [ry, by] {
                if !matches!(s(c), (1, 1) | (2, 2)) || s(c) != s(ry) {
                    return Err(format!(
                        "{} {}×{}, {} {}×{}",
                        list[ry].name,
                        s(ry).0,
                        s(ry).1,
                        list[by].name,
                        s(by).0,
                        s(by).1
                    ));
                }
            }
            vec![y]
        }
        _ => set.channels(),
    };
    for c in full {
        if s(c) != (1, 1) {
            return Err(format!("{} {}×{}", list[c].name, s(c).0, s(c).1));
        }
    }
    Ok(())
}

/// The attributes of the part that is read.
struct Attributes {
    /// `chromaticities`, when present.
    primaries: Option<Primaries>,
    white_luminance: Option<f64>,
    /// The scene white (module docs).
    neutral: Option<Xy>,
    frames_per_second: Option<(i64, i64)>,
}

impl Attributes {
    fn of(h: &exr::meta::header::Header) -> Result<Self, (&'static str, String)> {
        let primaries = match &h.shared_attributes.chromaticities {
            None => None,
            Some(c) => Some(primaries_from(c).map_err(|r| ("chromaticities", r))?),
        };
        let layer = &h.own_attributes;
        let white_luminance = match layer.white_luminance {
            None => None,
            Some(w) if w.is_finite() && w > 0.0 => Some(w as f64),
            Some(w) => {
                return Err((
                    "whiteLuminance",
                    format!("must be a luminance > 0 cd/m², found {w}"),
                ));
            }
        };
        let adopted = layer
            .adopted_neutral
            .map(|v| Xy::new(v.x() as f64, v.y() as f64))
            .filter(|w| valid_xy(*w));
        let encoding_white = primaries.filter(|p| *p != Primaries::XYZ).map(|p| p.white);
        let frames_per_second = layer
            .frames_per_second
            .filter(|(n, d)| *n > 0 && *d > 0)
            .map(|(n, d)| (n as i64, d as i64));
        Ok(Attributes {
            primaries,
            white_luminance,
            neutral: adopted.or(encoding_white),
            frames_per_second,
        })
    }

    /// What RGB values are in this file (BT.709 without `chromaticities`).
    fn rgb_space(&self) -> PixelSpace {
        match self.primaries {
            Some(p) if p == Primaries::XYZ => PixelSpace::Xyz,
            p => PixelSpace::LinearRgb(p.unwrap_or(Primaries::BT709)),
        }
    }
}

enum PixelsError {
    /// The chromaticities give no luminance weights for Y, RY, BY.
    Weights(String),
    /// The chroma planes do not fit the luminance.
    Chroma(String),
}

/// The image of `decoded` pixels with the file's attributes and the plan's
/// selection notes.
fn image(
    width: usize,
    height: usize,
    (space, pixels, bad_pixels): DecodedPixels,
    attrs: &Attributes,
    plan: parts::Plan,
) -> HdrImage {
    HdrImage {
        width,
        height,
        space,
        pixels,
        white_luminance: attrs.white_luminance,
        white: attrs.neutral,
        frames_per_second: attrs.frames_per_second,
        selection: plan.selection,
        notes: plan.notes,
        bad_pixels,
    }
}

/// The pixels' space, the pixels, and their bad-pixel counts if taken.
type DecodedPixels = (PixelSpace, Vec<[f32; 3]>, Option<decode::BadPixels>);

/// The image's pixels from the planes of `set` (in its channel order).
fn pixels_of(
    set: &ColourSet,
    planes: &[Plane],
    attrs: &Attributes,
) -> Result<DecodedPixels, PixelsError> {
    // The RGB planes zipped and counted a few thousand pixels at a time
    // (counted while they are in cache).
    let zip3 = |p: &[Plane]| -> (Vec<[f32; 3]>, decode::BadPixels) {
        let (a, b, c) = (&p[0].data, &p[1].data, &p[2].data);
        let n = a.len().min(b.len()).min(c.len());
        let (a, b, c) = (&a[..n], &b[..n], &c[..n]);
        let mut out = Vec::with_capacity(n);
        let mut bad = (0, 0);
        for at in (0..n).step_by(4096) {
            let end = (at + 4096).min(n);
            decode::push_counted(&mut out, &mut bad, &a[at..end], &b[at..end], &c[at..end]);
        }
        (out, bad)
    };
    Ok(match set {
        ColourSet::Rgb(_) => {
            let (px, bad) = zip3(planes);
            (attrs.rgb_space(), px, Some(bad))
        }
        ColourSet::Xyz(_) => {
            let (px, bad) = zip3(planes);
            (PixelSpace::Xyz, px, Some(bad))
        }
        ColourSet::Luminance(_) | ColourSet::Lone(_) => {
            // A grey of the scene's white.
            let w = attrs.neutral.unwrap_or(crate::colour::D65).to_xyz_unit_y();
            let (wx, wz) = (w[0] as f32, w[2] as f32);
            let px = planes[0]
                .data
                .iter()
                .map(|&v| [wx * v, v, wz * v])
                .collect();
            (PixelSpace::Xyz, px, None)
        }
        ColourSet::Yc { .. } => {
            let space = attrs.rgb_space();
            let yw = yc::luminance_weights(&space.to_xyz()).ok_or(PixelsError::Weights(
                "its luminance weights cannot give green back from Y, RY, BY".to_string(),
            ))?;
            let rgb =
                yc::to_rgb(&planes[0], &planes[1], &planes[2], yw).map_err(PixelsError::Chroma)?;
            (space, rgb, None)
        }
    })
}

/// A real chromaticity (a white or neutral): finite, y > 0, inside the
/// triangle x ≥ 0, x + y ≤ 1.
fn valid_xy(c: Xy) -> bool {
    c.x.is_finite() && c.y.is_finite() && c.y > 1e-6 && c.x >= 0.0 && c.x + c.y <= 1.0 + 1e-6
}

/// The primaries of a `chromaticities` attribute: any that give a finite,
/// invertible RGB → XYZ matrix, imaginary ones (y ≤ 0, y = 1, outside the
/// spectral locus) included; the white must be a real chromaticity.
fn primaries_from(c: &exr::meta::attribute::Chromaticities) -> Result<Primaries, String> {
    let xy = |v: exr::math::Vec2<f32>| Xy::new(v.x() as f64, v.y() as f64);
    let p = Primaries {
        red: xy(c.red),
        green: xy(c.green),
        blue: xy(c.blue),
        white: xy(c.white),
    };
    for (name, v) in [("red", p.red), ("green", p.green), ("blue", p.blue)] {
        if !(v.x.is_finite() && v.y.is_finite()) {
            return Err(format!("{name} ({}, {}) is not a number", v.x, v.y));
        }
    }
    if !valid_xy(p.white) {
        return Err(format!(
            "white ({}, {}) is not a valid chromaticity",
            p.white.x, p.white.y
        ));
    }
    if p.try_rgb_to_xyz().is_none() {
        return Err(format!(
            "red ({}, {}), green ({}, {}), blue ({}, {}) with white ({}, {}) give no \
             RGB → XYZ matrix (collinear primaries, or a white on an edge of their triangle)",
            p.red.x, p.red.y, p.green.x, p.green.y, p.blue.x, p.blue.y, p.white.x, p.white.y
        ));
    }
    // The attribute holds 32-bit floats: give the exact standard set when the
    // file means one, so that equal spaces compare equal.
    for std in [
        Primaries::BT709,
        Primaries::BT2020,
        Primaries::P3_D65,
        Primaries::ACES_AP0,
        Primaries::ACES_AP1,
        Primaries::XYZ,
    ] {
        if p.approx_eq(&std) {
            return Ok(std);
        }
    }
    Ok(p)
}

#[cfg(test)]
mod tests;

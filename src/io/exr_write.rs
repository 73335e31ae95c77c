//! OpenEXR output (via the `exr` crate): one scanline layer of three
//! channels, half or float, lossless compression, written atomically.
//!
//! RGB is written as channels `R,G,B` with the `chromaticities` attribute of
//! its primaries; XYZ as channels `X,Y,Z` (which [`read_exr`](super::exr::read_exr)
//! reads back as XYZ). `whiteLuminance` (cd/m² of RGB (1,1,1), or of Y = 1),
//! `adoptedNeutral` and `framesPerSecond` are written when given.

use super::IoError;
use super::atomic::write_atomically;
use super::frame::PixelSpace;
use super::timestamps::FrameRate;
use crate::colour::{Primaries, Xy};
use serde::Deserialize;
use std::path::Path;

/// The sample type of the written channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SampleType {
    /// 16-bit float (range ±65504, 11 significant bits): the usual choice.
    #[default]
    Half,
    /// 32-bit float.
    Float,
}

/// Lossless OpenEXR compressions (the lossy B44/DWA ones are not offered).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExrCompression {
    /// No compression: largest files, fastest.
    None,
    /// Run-length encoding: fast, weak.
    Rle,
    /// zlib per scanline (`ZIPS`).
    Zips,
    /// zlib per block of 16 scanlines (`ZIP`): the default; small files that
    /// read fast.
    #[default]
    Zip,
    /// Wavelet (`PIZ`): fast to write for half data, slower to read.
    Piz,
}

impl ExrCompression {
    fn to_exr(self) -> exr::compression::Compression {
        use exr::compression::Compression as C;
        match self {
            ExrCompression::None => C::Uncompressed,
            ExrCompression::Rle => C::RLE,
            ExrCompression::Zips => C::ZIP1,
            ExrCompression::Zip => C::ZIP16,
            ExrCompression::Piz => C::PIZ,
        }
    }
}

/// How [`write_exr`] writes a file.
#[derive(Clone, Debug, PartialEq)]
pub struct ExrWriteOptions {
    pub sample_type: SampleType,
    pub compression: ExrCompression,
    /// What the three values are: RGB in these primaries (written as
    /// channels R,G,B with the `chromaticities` attribute), or XYZ (channels
    /// X,Y,Z, no chromaticities).
    pub space: PixelSpace,
    /// `whiteLuminance`: cd/m² of the value 1 (RGB (1,1,1) or Y = 1). `None`
    /// leaves the attribute out (relative data).
    pub white_luminance: Option<f64>,
    /// `adoptedNeutral`: the scene's white.
    pub adopted_neutral: Option<Xy>,
    /// `framesPerSecond`, for frames of a constant-rate sequence.
    pub frames_per_second: Option<FrameRate>,
    /// `comments`.
    pub comments: Option<String>,
}

impl Default for ExrWriteOptions {
    /// Half, ZIP, linear BT.709 RGB, no optional attributes.
    fn default() -> Self {
        ExrWriteOptions {
            sample_type: SampleType::Half,
            compression: ExrCompression::Zip,
            space: PixelSpace::LinearRgb(Primaries::BT709),
            white_luminance: None,
            adopted_neutral: None,
            frames_per_second: None,
            comments: None,
        }
    }
}

/// The largest finite half value.
const HALF_MAX: f32 = 65504.0;

/// Writes `pixels` (row-major, `width × height`) as an OpenEXR file.
/// Nothing appears at `path` unless the whole file was written. Non-finite
/// values are stored as they are; a finite value beyond the half range with
/// [`SampleType::Half`] is an error (it would silently become infinity).
pub fn write_exr(
    path: &Path,
    width: usize,
    height: usize,
    pixels: &[[f32; 3]],
    options: &ExrWriteOptions,
) -> Result<(), IoError> {
    use exr::prelude::{
        AnyChannel, AnyChannels, Blocks, Encoding, FlatSamples, Image, Layer, LayerAttributes,
        LineOrder, SmallVec, Text, Vec2, WritableImage, f16,
    };
    if width == 0 || height == 0 {
        return Err(IoError::write(
            path,
            format!("cannot write an empty {width}×{height} image"),
        ));
    }
    if width.checked_mul(height) != Some(pixels.len()) {
        return Err(IoError::write(
            path,
            format!(
                "{} pixels do not make a {width}×{height} image",
                pixels.len()
            ),
        ));
    }
    if let Some(w) = options.white_luminance
        && !(w.is_finite() && w > 0.0)
    {
        return Err(IoError::write(
            path,
            format!("whiteLuminance must be > 0 cd/m², got {w}"),
        ));
    }
    let names = match options.space {
        PixelSpace::Xyz => ["X", "Y", "Z"],
        PixelSpace::LinearRgb(_) => ["R", "G", "B"],
    };
    let channel = |c: usize| -> Result<AnyChannel<FlatSamples>, IoError> {
        let samples = match options.sample_type {
            SampleType::Float => FlatSamples::F32(pixels.iter().map(|p| p[c]).collect()),
            SampleType::Half => {
                let over = pixels
                    .iter()
                    .filter(|p| p[c].is_finite() && p[c].abs() > HALF_MAX)
                    .count();
                if over > 0 {
                    return Err(IoError::write(
                        path,
                        format!(
                            "{over} values of channel {} exceed the half range (±65504); \
                             write float samples instead",
                            names[c]
                        ),
                    ));
                }
                FlatSamples::F16(pixels.iter().map(|p| f16::from_f32(p[c])).collect())
            }
        };
        Ok(AnyChannel::new(names[c], samples))
    };
    let channels = AnyChannels::sort(SmallVec::from_vec(vec![
        channel(0)?,
        channel(1)?,
        channel(2)?,
    ]));

    let frames_per_second = match options.frames_per_second {
        None => None,
        Some(r) => Some((
            i32::try_from(r.num())
                .map_err(|_| IoError::write(path, "framesPerSecond out of range"))?,
            u32::try_from(r.den())
                .map_err(|_| IoError::write(path, "framesPerSecond out of range"))?,
        )),
    };
    let mut attrs = LayerAttributes {
        white_luminance: options.white_luminance.map(|w| w as f32),
        adopted_neutral: options
            .adopted_neutral
            .map(|w| Vec2(w.x as f32, w.y as f32)),
        frames_per_second,
        software_name: Some(Text::from(concat!("adaptone ", env!("CARGO_PKG_VERSION")))),
        ..LayerAttributes::default()
    };
    if let Some(c) = &options.comments {
        attrs.comments = Some(Text::new_or_none(c.as_str()).ok_or_else(|| {
            IoError::write(
                path,
                "the comment cannot be stored (it must be Latin-1 text)",
            )
        })?);
    }
    let encoding = Encoding {
        compression: options.compression.to_exr(),
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    };
    let layer = Layer::new((width, height), attrs, encoding, channels);
    let mut image = Image::from_layer(layer);
    if let PixelSpace::LinearRgb(p) = options.space {
        let v = |c: Xy| Vec2(c.x as f32, c.y as f32);
        image.attributes.chromaticities = Some(exr::meta::attribute::Chromaticities {
            red: v(p.red),
            green: v(p.green),
            blue: v(p.blue),
            white: v(p.white),
        });
    }
    write_atomically(
        path,
        |tmp| {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                image.write().to_file(tmp)
            }));
            match r {
                Ok(Ok(())) => Ok(()),
                Ok(Err(e)) => Err(IoError::write(path, e)),
                Err(_) => Err(IoError::write(path, "the OpenEXR encoder failed")),
            }
        },
        |reason| IoError::write(path, reason),
    )
}

//! Radiance RGBE (`.hdr`) input via the `image` crate.

use super::IoError;
use super::exr::HdrImage;
use super::frame::PixelSpace;
use crate::colour::Primaries;
use std::path::Path;

/// Radiance's luminous efficacy of its RGB radiance unit (WHTEFFICACY, lm/W):
/// cd/m² = 179 × radiance. The default scale for `.hdr` files.
pub const RADIANCE_EFFICACY: f64 = 179.0;

/// The largest image [`read_hdr`] decodes: the same 2²⁶ pixels as
/// [`MAX_EXR_PIXELS`](super::exr::MAX_EXR_PIXELS) (e.g. 8192 × 8192). The
/// header's size is checked before any pixel is allocated.
pub const MAX_HDR_PIXELS: usize = super::exr::MAX_EXR_PIXELS;

/// Reads a Radiance `.hdr` file. Values are in the file's radiance units;
/// primaries are taken as BT.709 (the `image` crate does not read the
/// PRIMARIES header line).
pub fn read_hdr(path: &Path) -> Result<HdrImage, IoError> {
    let file = std::fs::File::open(path).map_err(|e| IoError::open(path, e))?;
    let decode = |reason: String| IoError::Decode {
        path: path.to_path_buf(),
        format: "Radiance HDR",
        reason,
    };
    use image::ImageDecoder;
    let decoder = image::codecs::hdr::HdrDecoder::new(std::io::BufReader::new(file))
        .map_err(|e| decode(e.to_string()))?;
    let (w, h) = decoder.dimensions();
    if (w as usize).saturating_mul(h as usize) > MAX_HDR_PIXELS {
        return Err(decode(format!(
            "the header claims a {w}×{h} image, more than this reader accepts \
             ({MAX_HDR_PIXELS} pixels, MAX_HDR_PIXELS)"
        )));
    }
    let img = image::DynamicImage::from_decoder(decoder)
        .map_err(|e| decode(e.to_string()))?
        .into_rgb32f();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let pixels = img.pixels().map(|p| p.0).collect();
    Ok(HdrImage {
        width: w,
        height: h,
        space: PixelSpace::LinearRgb(Primaries::BT709),
        pixels,
        white_luminance: None,
        white: None,
        frames_per_second: None,
        selection: None,
        notes: Vec::new(),
        bad_pixels: None,
    })
}

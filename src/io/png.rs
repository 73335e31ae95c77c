//! PNG output (8- or 16-bit RGB) via the `image` crate, written atomically,
//! and PNG input for the trace tools ([`read_png_rgb8`]).
//! The pixel values are written as given (already encoded, e.g. sRGB); no
//! colour chunk is added, and PNG viewers assume sRGB.

use super::IoError;
use super::atomic::write_atomically;
use std::path::Path;

/// The largest PNG [`read_png_rgb8`] decodes: 2²⁶ pixels, as for EXR and
/// Radiance input. The header's size is checked before decoding.
pub const MAX_PNG_PIXELS: usize = super::exr::MAX_EXR_PIXELS;

/// Reads a PNG file as 8-bit RGB (for comparing and showing frames).
pub fn read_png_rgb8(path: &Path) -> Result<image::RgbImage, IoError> {
    use image::ImageDecoder;
    let file = std::fs::File::open(path).map_err(|e| IoError::open(path, e))?;
    let decode = |reason: String| IoError::Decode {
        path: path.to_path_buf(),
        format: "PNG",
        reason,
    };
    let mut decoder = image::codecs::png::PngDecoder::new(std::io::BufReader::new(file))
        .map_err(|e| decode(e.to_string()))?;
    let (w, h) = decoder.dimensions();
    if (w as usize).saturating_mul(h as usize) > MAX_PNG_PIXELS {
        return Err(decode(format!(
            "the header claims a {w}×{h} image, more than this reader accepts \
             ({MAX_PNG_PIXELS} pixels, MAX_PNG_PIXELS)"
        )));
    }
    // Also bound what the decoder allocates besides the image.
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(16 * MAX_PNG_PIXELS as u64);
    decoder
        .set_limits(limits)
        .map_err(|e| decode(e.to_string()))?;
    Ok(image::DynamicImage::from_decoder(decoder)
        .map_err(|e| decode(e.to_string()))?
        .into_rgb8())
}

fn dims(path: &Path, width: usize, height: usize, len: usize) -> Result<(u32, u32), IoError> {
    let w = u32::try_from(width).map_err(|_| IoError::write(path, "image too wide"))?;
    let h = u32::try_from(height).map_err(|_| IoError::write(path, "image too tall"))?;
    if width == 0 || height == 0 || width.checked_mul(height) != Some(len) {
        return Err(IoError::write(
            path,
            format!("{len} pixels do not make a {width}×{height} image"),
        ));
    }
    Ok((w, h))
}

fn save<P, C>(path: &Path, img: image::ImageBuffer<P, C>) -> Result<(), IoError>
where
    P: image::Pixel + image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    write_atomically(
        path,
        |tmp| {
            img.save_with_format(tmp, image::ImageFormat::Png)
                .map_err(|e| IoError::write(path, e))
        },
        |reason| IoError::write(path, reason),
    )
}

/// Writes an 8-bit RGB PNG. Nothing appears at `path` unless the whole file
/// was written.
pub fn write_png8(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[[u8; 3]],
) -> Result<(), IoError> {
    let (w, h) = dims(path, width, height, rgb.len())?;
    let bytes: Vec<u8> = rgb.iter().flatten().copied().collect();
    let img = image::RgbImage::from_raw(w, h, bytes)
        .ok_or_else(|| IoError::write(path, "pixel count does not match the size"))?;
    save(path, img)
}

/// Writes a 16-bit RGB PNG. Nothing appears at `path` unless the whole file
/// was written.
pub fn write_png16(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[[u16; 3]],
) -> Result<(), IoError> {
    let (w, h) = dims(path, width, height, rgb.len())?;
    let samples: Vec<u16> = rgb.iter().flatten().copied().collect();
    let img = image::ImageBuffer::<image::Rgb<u16>, Vec<u16>>::from_raw(w, h, samples)
        .ok_or_else(|| IoError::write(path, "pixel count does not match the size"))?;
    save(path, img)
}

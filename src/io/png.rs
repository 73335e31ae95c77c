//! PNG output (8- or 16-bit RGB) via the `image` crate, written atomically.
//! The pixel values are written as given (already encoded, e.g. sRGB); no
//! colour chunk is added, and PNG viewers assume sRGB.

use super::IoError;
use super::atomic::write_atomically;
use std::path::Path;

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

//! PNG output (8-bit sRGB) via the `image` crate, written atomically.

use super::IoError;
use super::atomic::write_atomically;
use std::path::Path;

/// Writes an 8-bit RGB PNG. Nothing appears at `path` unless the whole file
/// was written.
pub fn write_png8(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[[u8; 3]],
) -> Result<(), IoError> {
    let bytes: Vec<u8> = rgb.iter().flatten().copied().collect();
    let w = u32::try_from(width).map_err(|_| IoError::write(path, "image too wide"))?;
    let h = u32::try_from(height).map_err(|_| IoError::write(path, "image too tall"))?;
    let img = image::RgbImage::from_raw(w, h, bytes)
        .ok_or_else(|| IoError::write(path, "pixel count does not match the size"))?;
    write_atomically(
        path,
        |tmp| {
            img.save_with_format(tmp, image::ImageFormat::Png)
                .map_err(|e| IoError::write(path, e))
        },
        |reason| IoError::write(path, reason),
    )
}

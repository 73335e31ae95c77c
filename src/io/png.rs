//! PNG output (8- or 16-bit RGB) via the `image` crate, written atomically,
//! and PNG input for the trace tools ([`read_png_rgb8`]).
//! The pixel values are written as given (already encoded, e.g. sRGB). SDR
//! BT.709 frames carry no colour chunk (viewers assume sRGB); PQ, HLG and
//! wide-gamut frames carry a `cICP` chunk (PNG Third Edition, §11.3.2.6:
//! ITU-T H.273 colour primaries, transfer characteristics, matrix 0 = RGB,
//! full range), before `IDAT`.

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

/// The four bytes of a PNG `cICP` chunk (ITU-T H.273 code points).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cicp {
    pub primaries: u8,
    pub transfer: u8,
    /// 0: RGB (PNG allows no other).
    pub matrix: u8,
    /// 1: full range.
    pub full_range: u8,
}

impl Cicp {
    /// H.273: primaries 1 BT.709, 9 BT.2020, 12 P3-D65 (SMPTE EG 432-1);
    /// transfer 1 BT.709 (the BT.1886 display of SDR video), 13 sRGB
    /// (IEC 61966-2-1), 16 PQ (SMPTE ST 2084), 18 HLG (ARIB STD-B67).
    pub fn of(p: crate::model::DisplayPrimaries, e: crate::model::OutputEncoding) -> Self {
        use crate::model::{DisplayPrimaries as P, Encoding, OutputEncoding as E};
        Cicp {
            primaries: match p {
                P::Bt709 => 1,
                P::Bt2020 => 9,
                P::P3 => 12,
            },
            transfer: match e {
                E::Sdr(Encoding::Bt1886) => 1,
                E::Sdr(Encoding::Srgb) => 13,
                E::Pq => 16,
                E::Hlg => 18,
            },
            matrix: 0,
            full_range: 1,
        }
    }
}

/// CRC-32 (ISO 3309, the PNG chunk CRC) of `bytes`.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// Inserts a `cICP` chunk right after `IHDR` (before `PLTE`/`IDAT`, as the
/// PNG specification requires) into an encoded PNG.
fn insert_cicp(png: &mut Vec<u8>, cicp: Cicp) -> Result<(), String> {
    // Signature (8) + IHDR: length (4), type (4), 13 bytes, CRC (4).
    const AFTER_IHDR: usize = 8 + 4 + 4 + 13 + 4;
    if png.len() < AFTER_IHDR || &png[12..16] != b"IHDR" {
        return Err("the encoder's PNG does not start with IHDR".into());
    }
    let mut chunk = Vec::with_capacity(16);
    chunk.extend_from_slice(&4u32.to_be_bytes());
    chunk.extend_from_slice(b"cICP");
    chunk.extend_from_slice(&[cicp.primaries, cicp.transfer, cicp.matrix, cicp.full_range]);
    let crc = crc32(&chunk[4..]);
    chunk.extend_from_slice(&crc.to_be_bytes());
    png.splice(AFTER_IHDR..AFTER_IHDR, chunk);
    Ok(())
}

/// The `cICP` chunk of a PNG file's bytes, if it has one.
pub fn find_cicp(png: &[u8]) -> Option<Cicp> {
    let mut at = 8;
    while at + 12 <= png.len() {
        let len = u32::from_be_bytes(png[at..at + 4].try_into().ok()?) as usize;
        let kind = &png[at + 4..at + 8];
        if kind == b"cICP" && len == 4 && at + 12 <= png.len() {
            let d = &png[at + 8..at + 12];
            return Some(Cicp {
                primaries: d[0],
                transfer: d[1],
                matrix: d[2],
                full_range: d[3],
            });
        }
        if kind == b"IDAT" {
            return None;
        }
        at = at.checked_add(12 + len)?;
    }
    None
}

/// Encodes in memory, adds the chunk, writes atomically.
fn save_cicp<P, C>(path: &Path, img: image::ImageBuffer<P, C>, cicp: Cicp) -> Result<(), IoError>
where
    P: image::Pixel + image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .map_err(|e| IoError::write(path, e))?;
    insert_cicp(&mut bytes, cicp).map_err(|e| IoError::write(path, e))?;
    write_atomically(
        path,
        |tmp| std::fs::write(tmp, &bytes).map_err(|e| IoError::write(path, e)),
        |reason| IoError::write(path, reason),
    )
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

/// [`write_png8`], with a `cICP` chunk when given.
pub fn write_png8_cicp(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[[u8; 3]],
    cicp: Option<Cicp>,
) -> Result<(), IoError> {
    let Some(cicp) = cicp else {
        return write_png8(path, width, height, rgb);
    };
    let (w, h) = dims(path, width, height, rgb.len())?;
    let bytes: Vec<u8> = rgb.iter().flatten().copied().collect();
    let img = image::RgbImage::from_raw(w, h, bytes)
        .ok_or_else(|| IoError::write(path, "pixel count does not match the size"))?;
    save_cicp(path, img, cicp)
}

/// [`write_png16`], with a `cICP` chunk when given.
pub fn write_png16_cicp(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[[u16; 3]],
    cicp: Option<Cicp>,
) -> Result<(), IoError> {
    let Some(cicp) = cicp else {
        return write_png16(path, width, height, rgb);
    };
    let (w, h) = dims(path, width, height, rgb.len())?;
    let samples: Vec<u16> = rgb.iter().flatten().copied().collect();
    let img = image::ImageBuffer::<image::Rgb<u16>, Vec<u16>>::from_raw(w, h, samples)
        .ok_or_else(|| IoError::write(path, "pixel count does not match the size"))?;
    save_cicp(path, img, cicp)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CRC of the PNG specification's example: "IEND" with no data.
    #[test]
    fn crc_of_iend() {
        assert_eq!(crc32(b"IEND"), 0xae42_6082);
    }

    #[test]
    fn cicp_chunk_is_written_before_idat_and_the_image_still_decodes() {
        let dir = std::env::temp_dir().join(format!("adaptone-cicp-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("pq.png");
        let px = vec![[0u16, 30_000, 65_535]; 6];
        let cicp = Cicp::of(
            crate::model::DisplayPrimaries::Bt2020,
            crate::model::OutputEncoding::Pq,
        );
        assert_eq!((cicp.primaries, cicp.transfer, cicp.matrix), (9, 16, 0));
        write_png16_cicp(&path, 3, 2, &px, Some(cicp)).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(find_cicp(&bytes), Some(cicp));
        // A CRC error would make the decoder refuse the file.
        let img = image::open(&path).unwrap().into_rgb16();
        assert_eq!(img.get_pixel(2, 1).0, [0, 30_000, 65_535]);
        // No chunk without one.
        write_png16_cicp(&path, 3, 2, &px, None).unwrap();
        assert_eq!(find_cicp(&std::fs::read(&path).unwrap()), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

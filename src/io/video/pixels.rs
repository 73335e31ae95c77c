//! Pixel formats: which ones are handed over as they are, which go through
//! swscale, and the plane copies between `AVFrame`s and tightly packed
//! `u16` planes.

use crate::io::frame::Chroma;
use ffmpeg_next as ffmpeg;
use ffmpeg_next::format::Pixel;
use ffmpeg_next::frame;
use ffmpeg_next::software::scaling;

/// How decoded pictures of a pixel format become [`YuvPlanes`](crate::io::YuvPlanes)
/// or linear RGB.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Layout {
    /// Planar Y'CbCr in native (little-endian) samples: planes copied as
    /// they are. `full_range` marks the JPEG (`yuvj*`) formats.
    Planar {
        chroma: Chroma,
        bits: u32,
        full_range: bool,
    },
    /// Luma only: copied, chroma planes filled with the neutral code.
    Gray { bits: u32 },
    /// Other Y'CbCr layouts (semi-planar, packed, big-endian, with alpha,
    /// odd subsampling): repacked by swscale into `target` first (same
    /// samples, same range; no matrix involved).
    Repack {
        target: Pixel,
        chroma: Chroma,
        bits: u32,
    },
    /// RGB-family formats: swscale to 16-bit RGB (or planar float), then the
    /// transfer function gives linear RGB.
    Rgb { float: bool },
}

/// What the video source takes, for error messages.
pub(crate) const SUPPORTED_PIXELS: &str = "planar Y'CbCr 4:2:0/4:2:2/4:4:4 at 8–16 bits (yuv420p, yuv420p10le, yuv422p12le, yuvj444p, …) and grey, handed over as they are; \
     other Y'CbCr layouts (nv12, p010le, yuyv422, yuva420p, big-endian, …) repacked by swscale; RGB formats (rgb24, gbrp10le, rgb48le, gbrpf32le, …) decoded to linear RGB";

/// The planar format with this subsampling and depth (8, 10, 12 or 16 bits).
pub(crate) fn planar_format(chroma: Chroma, bits: u32) -> Pixel {
    use Pixel as P;
    match (chroma, bits) {
        (Chroma::Cs420, 8) => P::YUV420P,
        (Chroma::Cs422, 8) => P::YUV422P,
        (Chroma::Cs444, 8) => P::YUV444P,
        (Chroma::Cs420, 10) => P::YUV420P10LE,
        (Chroma::Cs422, 10) => P::YUV422P10LE,
        (Chroma::Cs444, 10) => P::YUV444P10LE,
        (Chroma::Cs420, 12) => P::YUV420P12LE,
        (Chroma::Cs422, 12) => P::YUV422P12LE,
        (Chroma::Cs444, 12) => P::YUV444P12LE,
        (Chroma::Cs420, _) => P::YUV420P16LE,
        (Chroma::Cs422, _) => P::YUV422P16LE,
        (Chroma::Cs444, _) => P::YUV444P16LE,
    }
}

/// Classifies a decoder's pixel format. `Err` carries FFmpeg's name.
pub(crate) fn classify(fmt: Pixel) -> Result<Layout, String> {
    use Chroma::*;
    use Pixel as P;
    let planar = |chroma, bits, full_range| {
        Ok(Layout::Planar {
            chroma,
            bits,
            full_range,
        })
    };
    match fmt {
        P::YUV420P => return planar(Cs420, 8, false),
        P::YUVJ420P => return planar(Cs420, 8, true),
        P::YUV422P => return planar(Cs422, 8, false),
        P::YUVJ422P => return planar(Cs422, 8, true),
        P::YUV444P => return planar(Cs444, 8, false),
        P::YUVJ444P => return planar(Cs444, 8, true),
        P::YUV420P9LE => return planar(Cs420, 9, false),
        P::YUV422P9LE => return planar(Cs422, 9, false),
        P::YUV444P9LE => return planar(Cs444, 9, false),
        P::YUV420P10LE => return planar(Cs420, 10, false),
        P::YUV422P10LE => return planar(Cs422, 10, false),
        P::YUV444P10LE => return planar(Cs444, 10, false),
        P::YUV420P12LE => return planar(Cs420, 12, false),
        P::YUV422P12LE => return planar(Cs422, 12, false),
        P::YUV444P12LE => return planar(Cs444, 12, false),
        P::YUV420P14LE => return planar(Cs420, 14, false),
        P::YUV422P14LE => return planar(Cs422, 14, false),
        P::YUV444P14LE => return planar(Cs444, 14, false),
        P::YUV420P16LE => return planar(Cs420, 16, false),
        P::YUV422P16LE => return planar(Cs422, 16, false),
        P::YUV444P16LE => return planar(Cs444, 16, false),
        P::GRAY8 => return Ok(Layout::Gray { bits: 8 }),
        P::GRAY9LE => return Ok(Layout::Gray { bits: 9 }),
        P::GRAY10LE => return Ok(Layout::Gray { bits: 10 }),
        P::GRAY12LE => return Ok(Layout::Gray { bits: 12 }),
        P::GRAY14LE => return Ok(Layout::Gray { bits: 14 }),
        P::GRAY16LE => return Ok(Layout::Gray { bits: 16 }),
        P::None => return Err("none".into()),
        _ => {}
    }
    let Some(desc) = fmt.descriptor() else {
        return Err(format!("{fmt:?}"));
    };
    // SAFETY: `Descriptor` is only built from a non-null pointer returned by
    // av_pix_fmt_desc_get, which points into libavutil's static, immutable
    // table of descriptors, valid for the life of the process.
    let (flags, depth) = unsafe {
        let d = &*desc.as_ptr();
        (d.flags, d.comp[0].depth as u32)
    };
    let has = |f: std::ffi::c_int| flags & f as u64 != 0;
    use ffmpeg::ffi::{
        AV_PIX_FMT_FLAG_BAYER, AV_PIX_FMT_FLAG_BITSTREAM, AV_PIX_FMT_FLAG_FLOAT,
        AV_PIX_FMT_FLAG_HWACCEL, AV_PIX_FMT_FLAG_PAL, AV_PIX_FMT_FLAG_RGB,
    };
    if has(AV_PIX_FMT_FLAG_HWACCEL) {
        return Err(desc.name().to_owned());
    }
    if has(AV_PIX_FMT_FLAG_RGB)
        || has(AV_PIX_FMT_FLAG_PAL)
        || has(AV_PIX_FMT_FLAG_BAYER)
        || has(AV_PIX_FMT_FLAG_BITSTREAM)
        || has(AV_PIX_FMT_FLAG_FLOAT)
        || desc.nb_components() < 3
    {
        // Grey formats not listed above (big-endian, with alpha, float) take
        // the RGB path too: R = G = B.
        return Ok(Layout::Rgb {
            float: has(AV_PIX_FMT_FLAG_FLOAT),
        });
    }
    let chroma = match (desc.log2_chroma_w(), desc.log2_chroma_h()) {
        (1, 1) => Cs420,
        (1, 0) => Cs422,
        _ => Cs444,
    };
    let bits = match depth {
        0..=8 => 8,
        9..=10 => 10,
        11..=12 => 12,
        _ => 16,
    };
    Ok(Layout::Repack {
        target: planar_format(chroma, bits),
        chroma,
        bits,
    })
}

/// A swscale context that may move between threads.
pub(crate) struct Scaler(pub scaling::Context);

// SAFETY: an SwsContext is plain heap state with no thread affinity (no
// thread-local storage, no thread handles); ffmpeg-next marks it !Send only
// because it holds a raw pointer. `Scaler` owns it exclusively and all use
// goes through `&mut self`, so it is never used from two threads at once.
unsafe impl Send for Scaler {}

impl Scaler {
    /// A same-size converter that keeps sample values: point sampling, and
    /// source and destination range both set to "limited" so swscale never
    /// rescales codes (the range tag is applied later, by the exact decode).
    pub fn new(src: Pixel, dst: Pixel, width: u32, height: u32) -> Result<Self, ffmpeg::Error> {
        let flags = scaling::Flags::POINT | scaling::Flags::ACCURATE_RND | scaling::Flags::BITEXACT;
        let mut ctx = scaling::Context::get(src, width, height, dst, width, height, flags)?;
        // SAFETY: `ctx` holds a valid, initialised SwsContext;
        // sws_getCoefficients returns a pointer to a static table.
        unsafe {
            let table = ffmpeg::ffi::sws_getCoefficients(ffmpeg::ffi::SWS_CS_DEFAULT);
            ffmpeg::ffi::sws_setColorspaceDetails(
                ctx.as_mut_ptr(),
                table,
                0,
                table,
                0,
                0,
                1 << 16,
                1 << 16,
            );
        }
        Ok(Scaler(ctx))
    }
}

/// The `linesize` of plane `i`, or `None` when the plane is absent or its
/// rows run bottom-up (negative linesize).
pub(crate) fn linesize(f: &frame::Video, i: usize) -> Option<usize> {
    if i >= f.planes() {
        return None;
    }
    // SAFETY: reading a field of the AVFrame the wrapper owns.
    let l = unsafe { (*f.as_ptr()).linesize[i] };
    usize::try_from(l).ok().filter(|&l| l > 0)
}

/// Copies plane `i` (`w × h` samples of 1 or 2 bytes) into a tight `u16`
/// buffer.
pub(crate) fn read_plane(
    f: &frame::Video,
    i: usize,
    w: usize,
    h: usize,
    two_bytes: bool,
) -> Result<Vec<u16>, String> {
    let stride =
        linesize(f, i).ok_or_else(|| format!("plane {i} is missing or stored bottom-up"))?;
    let bps = if two_bytes { 2 } else { 1 };
    let data = f.data(i);
    if stride < w * bps || data.len() < stride * h.saturating_sub(1) + w * bps {
        return Err(format!("plane {i} is smaller than {w}×{h} samples"));
    }
    let mut out = Vec::with_capacity(w * h);
    for row in data.chunks(stride).take(h) {
        let row = &row[..w * bps];
        if two_bytes {
            out.extend(
                row.chunks_exact(2)
                    .map(|c| u16::from_le_bytes([c[0], c[1]])),
            );
        } else {
            out.extend(row.iter().map(|&b| b as u16));
        }
    }
    Ok(out)
}

/// Writes a tight `u16` plane into plane `i` of `f` (1 or 2 bytes a sample).
/// Samples above `max` are clipped to it.
pub(crate) fn write_plane(
    f: &mut frame::Video,
    i: usize,
    src: &[u16],
    w: usize,
    h: usize,
    two_bytes: bool,
    max: u16,
) -> Result<(), String> {
    let stride = linesize(f, i).ok_or_else(|| format!("plane {i} was not allocated"))?;
    let bps = if two_bytes { 2 } else { 1 };
    if src.len() < w * h {
        return Err(format!(
            "plane {i} has {} samples, {w}×{h} needed",
            src.len()
        ));
    }
    let data = f.data_mut(i);
    if stride < w * bps || data.len() < stride * h.saturating_sub(1) + w * bps {
        return Err(format!("plane {i} buffer is smaller than {w}×{h} samples"));
    }
    for (row, line) in data.chunks_mut(stride).take(h).zip(src.chunks_exact(w)) {
        let row = &mut row[..w * bps];
        if two_bytes {
            for (d, &s) in row.chunks_exact_mut(2).zip(line) {
                d.copy_from_slice(&s.min(max).to_le_bytes());
            }
        } else {
            for (d, &s) in row.iter_mut().zip(line) {
                *d = s.min(max).min(255) as u8;
            }
        }
    }
    Ok(())
}

/// Reads a packed RGB48LE picture as normalised [0, 1] RGB.
pub(crate) fn read_rgb48(f: &frame::Video, w: usize, h: usize) -> Result<Vec<[f64; 3]>, String> {
    let samples = read_plane(f, 0, 3 * w, h, true)?;
    Ok(samples
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]].map(|v| v as f64 / 65535.0))
        .collect())
}

/// Reads a planar GBRPF32LE picture as RGB (float values as stored).
pub(crate) fn read_gbrpf32(f: &frame::Video, w: usize, h: usize) -> Result<Vec<[f64; 3]>, String> {
    // Planes are G, B, R; each sample is 4 bytes: read as pairs of u16.
    let plane = |i: usize| -> Result<Vec<f32>, String> {
        let raw = read_plane(f, i, 2 * w, h, true)?;
        Ok(raw
            .chunks_exact(2)
            .map(|c| f32::from_bits(c[0] as u32 | (c[1] as u32) << 16))
            .collect())
    };
    let (g, b, r) = (plane(0)?, plane(1)?, plane(2)?);
    Ok((0..w * h)
        .map(|k| [r[k] as f64, g[k] as f64, b[k] as f64])
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classification() {
        assert_eq!(
            classify(Pixel::YUV420P10LE),
            Ok(Layout::Planar {
                chroma: Chroma::Cs420,
                bits: 10,
                full_range: false
            })
        );
        assert_eq!(
            classify(Pixel::YUVJ422P),
            Ok(Layout::Planar {
                chroma: Chroma::Cs422,
                bits: 8,
                full_range: true
            })
        );
        assert_eq!(
            classify(Pixel::NV12),
            Ok(Layout::Repack {
                target: Pixel::YUV420P,
                chroma: Chroma::Cs420,
                bits: 8
            })
        );
        assert_eq!(
            classify(Pixel::P010LE),
            Ok(Layout::Repack {
                target: Pixel::YUV420P10LE,
                chroma: Chroma::Cs420,
                bits: 10
            })
        );
        assert_eq!(
            classify(Pixel::YUV420P10BE),
            Ok(Layout::Repack {
                target: Pixel::YUV420P10LE,
                chroma: Chroma::Cs420,
                bits: 10
            })
        );
        assert_eq!(classify(Pixel::RGB24), Ok(Layout::Rgb { float: false }));
        assert_eq!(classify(Pixel::GBRP10LE), Ok(Layout::Rgb { float: false }));
        assert_eq!(classify(Pixel::GBRPF32LE), Ok(Layout::Rgb { float: true }));
        assert_eq!(classify(Pixel::GRAY10LE), Ok(Layout::Gray { bits: 10 }));
        assert!(classify(Pixel::VAAPI).is_err());
        assert!(classify(Pixel::None).is_err());
    }

    #[test]
    fn planes_round_trip_through_an_avframe() {
        crate::io::video::init();
        for (fmt, two, w, h) in [
            (Pixel::YUV420P, false, 7usize, 5usize),
            (Pixel::YUV420P10LE, true, 64, 48),
        ] {
            let mut f = frame::Video::new(fmt, w as u32, h as u32);
            let y: Vec<u16> = (0..w * h)
                .map(|k| (k * 37 % 1000) as u16 % if two { 1024 } else { 256 })
                .collect();
            write_plane(&mut f, 0, &y, w, h, two, u16::MAX).unwrap();
            assert_eq!(read_plane(&f, 0, w, h, two).unwrap(), y);
            assert!(write_plane(&mut f, 0, &y[..3], w, h, two, u16::MAX).is_err());
            assert!(read_plane(&f, 5, w, h, two).is_err());
        }
    }
}

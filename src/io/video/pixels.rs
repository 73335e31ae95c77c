//! Pixel formats: which ones are handed over as they are, which go through
//! swscale, and the plane copies between `AVFrame`s and tightly packed
//! `u16` planes.

use crate::io::frame::Chroma;
use ffmpeg_next as ffmpeg;
use ffmpeg_next::format::Pixel;
use ffmpeg_next::frame;
use ffmpeg_next::software::scaling;

/// How the pixels of a decoded (or repacked) picture are laid out.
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
    /// Packed RGB: `step` samples a pixel, red, green, blue at `idx`.
    PackedRgb {
        step: usize,
        idx: [usize; 3],
        bits: u32,
    },
    /// Planar G, B, R (then alpha) integer planes.
    PlanarRgb { bits: u32 },
    /// Planar G, B, R (then alpha) `f32` planes.
    FloatRgb,
}

impl Layout {
    /// True for the RGB layouts (decoded to linear light, no matrix).
    pub fn is_rgb(self) -> bool {
        matches!(
            self,
            Layout::PackedRgb { .. } | Layout::PlanarRgb { .. } | Layout::FloatRgb
        )
    }

    /// Bits per sample of the integer layouts (32 for float).
    pub fn bits(self) -> u32 {
        match self {
            Layout::Planar { bits, .. }
            | Layout::Gray { bits }
            | Layout::PackedRgb { bits, .. }
            | Layout::PlanarRgb { bits } => bits,
            Layout::FloatRgb => 32,
        }
    }
}

/// How to read a decoder's pixel format: as it is, or after swscale
/// repacks it into `repack` (same samples: byte order, interleaving,
/// palettes, dropping alpha; no matrix, no range change).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Plan {
    pub repack: Option<Pixel>,
    pub layout: Layout,
}

/// What the video source takes, for error messages.
pub(crate) const SUPPORTED_PIXELS: &str = "planar Y'CbCr 4:2:0/4:2:2/4:4:4 at 8–16 bits (yuv420p, yuv420p10le, yuv422p12le, yuvj444p, …), grey, \
     and 8/16-bit packed or planar RGB (rgb24, bgr0, rgb48le, gbrp10le, gbrpf32le, …), read as they are; \
     other layouts (nv12, p010le, yuyv422, yuva420p, big-endian, pal8, …) repacked by swscale first";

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

/// The formats read as they are.
fn native(fmt: Pixel) -> Option<Layout> {
    use Chroma::*;
    use Pixel as P;
    let planar = |chroma, bits, full_range| {
        Some(Layout::Planar {
            chroma,
            bits,
            full_range,
        })
    };
    let packed = |step, idx, bits| Some(Layout::PackedRgb { step, idx, bits });
    match fmt {
        P::YUV420P => planar(Cs420, 8, false),
        P::YUVJ420P => planar(Cs420, 8, true),
        P::YUV422P => planar(Cs422, 8, false),
        P::YUVJ422P => planar(Cs422, 8, true),
        P::YUV444P => planar(Cs444, 8, false),
        P::YUVJ444P => planar(Cs444, 8, true),
        P::YUV420P9LE => planar(Cs420, 9, false),
        P::YUV422P9LE => planar(Cs422, 9, false),
        P::YUV444P9LE => planar(Cs444, 9, false),
        P::YUV420P10LE => planar(Cs420, 10, false),
        P::YUV422P10LE => planar(Cs422, 10, false),
        P::YUV444P10LE => planar(Cs444, 10, false),
        P::YUV420P12LE => planar(Cs420, 12, false),
        P::YUV422P12LE => planar(Cs422, 12, false),
        P::YUV444P12LE => planar(Cs444, 12, false),
        P::YUV420P14LE => planar(Cs420, 14, false),
        P::YUV422P14LE => planar(Cs422, 14, false),
        P::YUV444P14LE => planar(Cs444, 14, false),
        P::YUV420P16LE => planar(Cs420, 16, false),
        P::YUV422P16LE => planar(Cs422, 16, false),
        P::YUV444P16LE => planar(Cs444, 16, false),
        P::GRAY8 => Some(Layout::Gray { bits: 8 }),
        P::GRAY9LE => Some(Layout::Gray { bits: 9 }),
        P::GRAY10LE => Some(Layout::Gray { bits: 10 }),
        P::GRAY12LE => Some(Layout::Gray { bits: 12 }),
        P::GRAY14LE => Some(Layout::Gray { bits: 14 }),
        P::GRAY16LE => Some(Layout::Gray { bits: 16 }),
        P::RGB24 => packed(3, [0, 1, 2], 8),
        P::BGR24 => packed(3, [2, 1, 0], 8),
        P::RGBA | P::RGBZ => packed(4, [0, 1, 2], 8),
        P::BGRA | P::BGRZ => packed(4, [2, 1, 0], 8),
        P::ARGB | P::ZRGB => packed(4, [1, 2, 3], 8),
        P::ABGR | P::ZBGR => packed(4, [3, 2, 1], 8),
        P::RGB48LE => packed(3, [0, 1, 2], 16),
        P::BGR48LE => packed(3, [2, 1, 0], 16),
        P::RGBA64LE => packed(4, [0, 1, 2], 16),
        P::BGRA64LE => packed(4, [2, 1, 0], 16),
        P::GBRP | P::GBRAP => Some(Layout::PlanarRgb { bits: 8 }),
        P::GBRP9LE => Some(Layout::PlanarRgb { bits: 9 }),
        P::GBRP10LE | P::GBRAP10LE => Some(Layout::PlanarRgb { bits: 10 }),
        P::GBRP12LE | P::GBRAP12LE => Some(Layout::PlanarRgb { bits: 12 }),
        P::GBRP14LE => Some(Layout::PlanarRgb { bits: 14 }),
        P::GBRP16LE | P::GBRAP16LE => Some(Layout::PlanarRgb { bits: 16 }),
        P::GBRPF32LE | P::GBRAPF32LE => Some(Layout::FloatRgb),
        _ => None,
    }
}

/// How to read a decoder's pixel format. `Err` carries FFmpeg's name.
pub(crate) fn classify(fmt: Pixel) -> Result<Plan, String> {
    if let Some(layout) = native(fmt) {
        return Ok(Plan {
            repack: None,
            layout,
        });
    }
    if fmt == Pixel::None {
        return Err("none".into());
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
    let target = if has(AV_PIX_FMT_FLAG_FLOAT) {
        Pixel::GBRPF32LE
    } else if has(AV_PIX_FMT_FLAG_RGB)
        || has(AV_PIX_FMT_FLAG_PAL)
        || has(AV_PIX_FMT_FLAG_BAYER)
        || has(AV_PIX_FMT_FLAG_BITSTREAM)
    {
        if depth <= 8 {
            Pixel::RGB24
        } else {
            Pixel::RGB48LE
        }
    } else if desc.nb_components() < 3 {
        match depth {
            0..=8 => Pixel::GRAY8,
            9..=10 => Pixel::GRAY10LE,
            11..=12 => Pixel::GRAY12LE,
            _ => Pixel::GRAY16LE,
        }
    } else {
        let chroma = match (desc.log2_chroma_w(), desc.log2_chroma_h()) {
            (1, 1) => Chroma::Cs420,
            (1, 0) => Chroma::Cs422,
            _ => Chroma::Cs444,
        };
        let bits = match depth {
            0..=8 => 8,
            9..=10 => 10,
            11..=12 => 12,
            _ => 16,
        };
        planar_format(chroma, bits)
    };
    let layout = native(target).ok_or_else(|| desc.name().to_owned())?;
    Ok(Plan {
        repack: Some(target),
        layout,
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

/// A reference of its own to a decoded picture's buffers, which the planes
/// read in place ([`share_plane`]) keep alive.
pub(crate) struct Picture(frame::Video);

impl Picture {
    /// A new reference to `f`'s buffers (`av_frame_clone`: no sample is
    /// copied when they are reference-counted, as a decoder's are).
    pub(crate) fn of(f: &frame::Video) -> Option<std::sync::Arc<Picture>> {
        // SAFETY: `f` is a valid AVFrame; `av_frame_clone` returns a new
        // frame referencing its buffers, or null (then nothing is kept).
        let p = unsafe { ffmpeg::ffi::av_frame_clone(f.as_ptr()) };
        // SAFETY: `p` is a frame of our own, freed when the wrapper drops.
        (!p.is_null()).then(|| std::sync::Arc::new(Picture(unsafe { frame::Video::wrap(p) })))
    }
}

/// Plane `i` of `pic` read in place, without a copy, when it holds tight
/// rows (`linesize` = `w` samples, or one row) of 2-byte native-endian
/// samples (a little-endian machine reads the little-endian `*le` formats);
/// `None` otherwise, for [`read_plane`] to copy.
///
/// A decoder never writes a picture it has delivered (it reads it as a
/// reference for later ones); `pic` holds a reference to its buffers, so
/// they outlive the plane.
pub(crate) fn share_plane(
    pic: &std::sync::Arc<Picture>,
    i: usize,
    w: usize,
    h: usize,
) -> Option<crate::io::Plane> {
    if !cfg!(target_endian = "little") || w == 0 || h == 0 {
        return None;
    }
    let f = &pic.0;
    let stride = linesize(f, i)?;
    if h > 1 && stride != 2 * w {
        return None;
    }
    let data = f.data(i);
    let ptr = data.as_ptr();
    if data.len() < 2 * w * h || !(ptr as usize).is_multiple_of(std::mem::align_of::<u16>()) {
        return None;
    }
    let keep: std::sync::Arc<dyn std::any::Any + Send + Sync> = pic.clone();
    // SAFETY: `ptr` is aligned and `data` holds `w · h` 2-byte samples;
    // `keep` holds the frame's reference to the buffers, which nobody
    // writes (see above) while it lives.
    Some(unsafe { crate::io::Plane::shared(ptr.cast::<u16>(), w * h, keep) })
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

/// The rows of plane `i` of `f` that `w × h` samples of `bps` bytes fill,
/// each cut to its `w · bps` bytes, once `src_len` samples are known to
/// cover them and the picture's buffer to hold them (none for an empty
/// size).
fn plane_rows(
    f: &mut frame::Video,
    i: usize,
    src_len: usize,
    (w, h): (usize, usize),
    bps: usize,
) -> Result<impl Iterator<Item = &mut [u8]>, String> {
    let stride = linesize(f, i).ok_or_else(|| format!("plane {i} was not allocated"))?;
    if src_len < w * h {
        return Err(format!("plane {i} has {src_len} samples, {w}×{h} needed"));
    }
    let rows = if w == 0 { 0 } else { h };
    let data = f.data_mut(i);
    if rows > 0 && (stride < w * bps || data.len() < stride * (rows - 1) + w * bps) {
        return Err(format!("plane {i} buffer is smaller than {w}×{h} samples"));
    }
    Ok(data
        .chunks_mut(stride)
        .take(rows)
        .map(move |r| &mut r[..w * bps]))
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
    let bps = if two_bytes { 2 } else { 1 };
    let rows = plane_rows(f, i, src.len(), (w, h), bps)?;
    for (row, line) in rows.zip(src.chunks_exact(w.max(1))) {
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

/// Copies a tight 8-bit plane into plane `i` of `f` (1 byte a sample), row
/// by row.
pub(crate) fn copy_plane8(
    f: &mut frame::Video,
    i: usize,
    src: &[u8],
    w: usize,
    h: usize,
) -> Result<(), String> {
    let rows = plane_rows(f, i, src.len(), (w, h), 1)?;
    for (row, line) in rows.zip(src.chunks_exact(w.max(1))) {
        row.copy_from_slice(line);
    }
    Ok(())
}

/// Reads an RGB picture of `layout` as normalised RGB (integer codes over
/// their maximum; float values as stored).
pub(crate) fn read_rgb(
    f: &frame::Video,
    layout: Layout,
    w: usize,
    h: usize,
) -> Result<Vec<[f64; 3]>, String> {
    match layout {
        Layout::PackedRgb { step, idx, bits } => {
            let max = ((1u32 << bits) - 1) as f64;
            let s = read_plane(f, 0, step * w, h, bits > 8)?;
            Ok(s.chunks_exact(step)
                .map(|c| [c[idx[0]], c[idx[1]], c[idx[2]]].map(|v| v as f64 / max))
                .collect())
        }
        Layout::PlanarRgb { bits } => {
            let max = ((1u32 << bits) - 1) as f64;
            let two = bits > 8;
            let (g, b, r) = (
                read_plane(f, 0, w, h, two)?,
                read_plane(f, 1, w, h, two)?,
                read_plane(f, 2, w, h, two)?,
            );
            Ok((0..w * h)
                .map(|k| [r[k], g[k], b[k]].map(|v| v as f64 / max))
                .collect())
        }
        Layout::FloatRgb => {
            // Each 4-byte sample read as two little-endian u16 halves.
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
        _ => Err("internal: not an RGB layout".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classification() {
        let native = |l| {
            Ok(Plan {
                repack: None,
                layout: l,
            })
        };
        let repack = |p, l| {
            Ok(Plan {
                repack: Some(p),
                layout: l,
            })
        };
        let c420_10 = Layout::Planar {
            chroma: Chroma::Cs420,
            bits: 10,
            full_range: false,
        };
        assert_eq!(classify(Pixel::YUV420P10LE), native(c420_10));
        assert_eq!(
            classify(Pixel::YUVJ422P),
            native(Layout::Planar {
                chroma: Chroma::Cs422,
                bits: 8,
                full_range: true
            })
        );
        assert_eq!(
            classify(Pixel::NV12),
            repack(
                Pixel::YUV420P,
                Layout::Planar {
                    chroma: Chroma::Cs420,
                    bits: 8,
                    full_range: false
                }
            )
        );
        assert_eq!(classify(Pixel::P010LE), repack(Pixel::YUV420P10LE, c420_10));
        assert_eq!(
            classify(Pixel::YUV420P10BE),
            repack(Pixel::YUV420P10LE, c420_10)
        );
        assert_eq!(
            classify(Pixel::RGB24),
            native(Layout::PackedRgb {
                step: 3,
                idx: [0, 1, 2],
                bits: 8
            })
        );
        assert_eq!(
            classify(Pixel::BGRZ),
            native(Layout::PackedRgb {
                step: 4,
                idx: [2, 1, 0],
                bits: 8
            })
        );
        assert_eq!(
            classify(Pixel::GBRP10LE),
            native(Layout::PlanarRgb { bits: 10 })
        );
        assert_eq!(classify(Pixel::GBRPF32LE), native(Layout::FloatRgb));
        assert_eq!(
            classify(Pixel::RGB48BE),
            repack(
                Pixel::RGB48LE,
                Layout::PackedRgb {
                    step: 3,
                    idx: [0, 1, 2],
                    bits: 16
                }
            )
        );
        assert_eq!(
            classify(Pixel::PAL8),
            repack(
                Pixel::RGB24,
                Layout::PackedRgb {
                    step: 3,
                    idx: [0, 1, 2],
                    bits: 8
                }
            )
        );
        assert_eq!(classify(Pixel::GRAY10LE), native(Layout::Gray { bits: 10 }));
        assert_eq!(
            classify(Pixel::GRAY16BE),
            repack(Pixel::GRAY16LE, Layout::Gray { bits: 16 })
        );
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

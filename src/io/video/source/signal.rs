//! From tags and decoded pictures to the pipeline's signal and pixels.

use super::*;
use crate::io::Plane;

/// The pixels of a picture of `layout` (`w × h`) under `signal`. With
/// `in_place` (the decoder's own picture, never written again) 2-byte
/// planes are read in place where their layout allows
/// ([`pixels::share_plane`]), others copied.
pub(super) fn to_pixels(
    f: &frame::Video,
    layout: Layout,
    signal: Signal,
    w: usize,
    h: usize,
    in_place: bool,
) -> Result<FramePixels, String> {
    let yuv = |chroma: Chroma, y: Plane, u: Plane, v: Plane| {
        FramePixels::Yuv(YuvPlanes {
            signal,
            chroma,
            width: w,
            height: h,
            y,
            u,
            v,
        })
    };
    match layout {
        Layout::Planar { chroma, bits, .. } => {
            let two = bits > 8;
            let (cw, ch) = chroma.plane_size(w, h);
            let pic = (in_place && two).then(|| pixels::Picture::of(f)).flatten();
            let plane = |i: usize, pw: usize, ph: usize| -> Result<Plane, String> {
                match pic.as_ref().and_then(|p| pixels::share_plane(p, i, pw, ph)) {
                    Some(p) => Ok(p),
                    None => pixels::read_plane(f, i, pw, ph, two).map(Plane::from),
                }
            };
            Ok(yuv(
                chroma,
                plane(0, w, h)?,
                plane(1, cw, ch)?,
                plane(2, cw, ch)?,
            ))
        }
        Layout::Gray { bits } => {
            let (cw, ch) = Chroma::Cs420.plane_size(w, h);
            let mid = 1u16 << (bits - 1);
            Ok(yuv(
                Chroma::Cs420,
                pixels::read_plane(f, 0, w, h, bits > 8)?.into(),
                vec![mid; cw * ch].into(),
                vec![mid; cw * ch].into(),
            ))
        }
        _ => {
            let rgb = pixels::read_rgb(f, layout, w, h)?;
            let limited = signal.range == YuvRange::Limited && layout != Layout::FloatRgb;
            let data = rgb
                .into_iter()
                .map(|mut c| {
                    if limited {
                        // Codes over their maximum → (code − 16)/219 at any depth.
                        let max = ((1u32 << layout.bits()) - 1) as f64;
                        let k = (1u32 << (layout.bits() - 8)) as f64;
                        c = c.map(|v| (v * max - 16.0 * k) / (219.0 * k));
                    }
                    signal.transfer.decode(c).map(|v| v as f32)
                })
                .collect();
            Ok(FramePixels::Linear {
                space: PixelSpace::LinearRgb(signal.primaries),
                data,
            })
        }
    }
}

/// Works out the signal from the stream's tags, the options and the
/// documented defaults.
pub(super) fn resolve_signal(
    path: &Path,
    opts: &VideoSourceOptions,
    (space, range, trc, prim): (
        color::Space,
        color::Range,
        color::TransferCharacteristic,
        color::Primaries,
    ),
    layout: Layout,
    width: u32,
    height: u32,
    notes: &mut Vec<String>,
) -> Result<Signal, IoError> {
    let unsupported =
        |what: &'static str, found: String, supported: &'static str| IoError::Unsupported {
            path: path.to_path_buf(),
            what,
            found,
            supported,
        };
    let mut assumed = |what: &str, value: String| {
        tracing::warn!("{}: {what} is not tagged; assuming {value}", path.display());
        notes.push(format!("{what} not tagged: assumed {value}"));
    };
    let is_rgb = layout.is_rgb();

    let transfer = match opts.transfer {
        Some(t) => t,
        None => match tags::transfer_tag(trc) {
            Tag::Known(t) => t,
            Tag::Unspecified => {
                assumed("transfer", "SDR BT.1886".into());
                TransferName::Bt1886
            }
            Tag::Unsupported(n) => {
                return Err(unsupported(
                    "transfer characteristic",
                    n,
                    tags::SUPPORTED_TRANSFERS,
                ));
            }
        },
    };
    let primaries = match opts.primaries {
        Some(p) => p,
        None => match tags::primaries_tag(prim) {
            Tag::Known(p) => p,
            Tag::Unspecified => {
                let p = if transfer.is_hdr() {
                    PrimariesName::Bt2020
                } else {
                    PrimariesName::Bt709
                };
                assumed("primaries", p.label().into());
                p
            }
            Tag::Unsupported(n) => {
                return Err(unsupported(
                    "colour primaries",
                    n,
                    tags::SUPPORTED_PRIMARIES,
                ));
            }
        },
    };
    let matrix = match opts.matrix {
        Some(m) => m,
        None if is_rgb => YuvMatrix::Bt709, // not used: RGB pixels have no matrix
        None => match tags::matrix_tag(space) {
            Tag::Known(m) => m,
            Tag::Unspecified => {
                let m = if transfer.is_hdr() || primaries == PrimariesName::Bt2020 {
                    YuvMatrix::Bt2020Ncl
                } else if width >= 1280 || height >= 720 {
                    YuvMatrix::Bt709
                } else {
                    YuvMatrix::Bt601
                };
                assumed("Y'CbCr matrix", tags::matrix_label(m).into());
                m
            }
            Tag::Unsupported(n) => {
                return Err(unsupported("Y'CbCr matrix", n, tags::SUPPORTED_MATRICES));
            }
        },
    };
    let implied_full = is_rgb
        || matches!(
            layout,
            Layout::Planar {
                full_range: true,
                ..
            }
        );
    let range = match opts.range {
        Some(r) => r,
        None => match tags::range_tag(range) {
            Tag::Known(r) => r,
            _ if implied_full => YuvRange::Full,
            _ => {
                assumed("range", "limited".into());
                YuvRange::Limited
            }
        },
    };
    let bits = match layout {
        Layout::FloatRgb => 16, // no codes: the range is not used
        other => other.bits(),
    };
    Ok(Signal {
        matrix,
        range,
        transfer: transfer.with_scale(opts.hlg_peak, opts.sdr_white),
        primaries: primaries.primaries(),
        bits,
    })
}
/// `a`, unless it is the unspecified value: then `b`.
pub(super) fn pick<T: PartialEq>(a: T, b: T, unspecified: T) -> T {
    if a == unspecified { b } else { a }
}

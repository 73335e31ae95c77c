//! HDR video in and out through `ffmpeg-next` (FFmpeg 5.1 and later).
//!
//! - [`VideoSource`] decodes the best video stream of any file FFmpeg reads
//!   into [`Frame`](super::Frame)s that carry the decoder's Y'CbCr planes
//!   untouched ([`FramePixels::Yuv`](super::FramePixels::Yuv)) with the
//!   [`Signal`](crate::colour::ycbcr::Signal) the stream's colour tags
//!   describe, and each frame's exact presentation time in the stream's own
//!   time base.
//! - [`VideoSink`] encodes with libx264 or libx265 into MP4, Matroska or
//!   QuickTime, keeping every input timestamp (variable frame rate included),
//!   writing to a temporary name and renaming on success.
//! - [`probe`] reads back what a file holds: its frames' timestamps and its
//!   colour tags.
//!
//! All calls block (FFmpeg is synchronous); run them on a dedicated thread.
//! Sources and sinks are `Send`, so they can be built on one thread and
//! driven from another.

mod pixels;
mod probe;
mod sink;
mod source;
pub mod tags;

pub use probe::{ColourTags, ProbeReport, probe};
pub use sink::{
    Container, MasteringDisplayOptions, OutputSignal, VideoCodec, VideoSink, VideoSinkOptions,
};
pub use source::{ErrorPolicy, VideoSource, VideoSourceOptions, VideoStats};
pub use tags::{Hdr10Metadata, MasteringDisplay, PrimariesName, TransferName};

use super::IoError;
use super::frame::TimeBase;
use ffmpeg_next as ffmpeg;
use std::path::Path;

/// Initialises FFmpeg once per process. Quiets FFmpeg's own log to errors
/// only: everything this module detects is reported through its errors and
/// `tracing`. Called by every entry point here; calling it again is free.
pub fn init() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if let Err(e) = ffmpeg::init() {
            tracing::warn!("FFmpeg initialisation reported: {e}");
        }
        ffmpeg::log::set_level(ffmpeg::log::Level::Error);
    });
}

/// The path as FFmpeg takes it (UTF-8, no NUL byte); ffmpeg-next would
/// panic on anything else.
fn ffmpeg_path(path: &Path) -> Result<&str, IoError> {
    match path.to_str() {
        Some(s) if !s.contains('\0') => Ok(s),
        _ => Err(IoError::Unsupported {
            path: path.to_path_buf(),
            what: "file name",
            found: path.to_string_lossy().into_owned(),
            supported: "UTF-8 names without NUL bytes (FFmpeg takes paths as C strings)",
        }),
    }
}

/// An FFmpeg rational as a time base, when both parts are positive.
fn time_base_of(r: ffmpeg::Rational) -> Option<TimeBase> {
    TimeBase::new(r.numerator() as i64, r.denominator() as i64)
}

/// A time base as an FFmpeg rational, when both parts fit in `i32`.
fn rational_of(tb: TimeBase) -> Option<ffmpeg::Rational> {
    let num = i32::try_from(tb.num).ok()?;
    let den = i32::try_from(tb.den).ok()?;
    Some(ffmpeg::Rational::new(num, den))
}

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
//! driven from another. A source holds one decoded frame at a time (plus
//! what the decoder itself buffers).
//!
//! # Timestamps
//! A frame's `pts` is its `best_effort_timestamp` in the stream's own time
//! base, exact; a frame without one is an error (nothing is invented from a
//! frame rate). Timestamps must increase; equal ones are an error unless
//! `allow_duplicate_pts`. The sink uses the first frame's time base as the
//! encoder time base and gives every packet its frame's duration (the next
//! timestamp minus this one; the last frame repeats the previous interval).
//! MP4 and MOV keep that time base (their movie time scale is set to the
//! track's so a late first timestamp is exact too); Matroska stores
//! milliseconds, so other timestamps are rounded there, counted by
//! [`VideoSink::rounded_timestamps`].
//!
//! # Damaged input
//! With the default policy `fail`, a file that is truncated or corrupt gives
//! [`IoError::VideoFrame`] naming the file and the
//! index of the first frame not delivered, after every frame the decoder
//! could produce before it. Truncation is recognised from demuxer errors,
//! damaged packets, frames the decoder flags, fewer packets than the
//! container's frame count (MP4/MOV), fewer pictures than packets, an end
//! more than half a frame before the container's stated duration
//! (Matroska), or — streams without a frame count — a hole among the last
//! four intervals of an otherwise regular frame rate, which is what a cut
//! leaves when the B-frames after it in decode order are lost. (A regular
//! stream that really has such a gap at its very end is reported too; use
//! `skip` for it.) With `skip`,
//! damaged frames are dropped with a warning and the stream ends normally;
//! [`VideoStats`] (`incomplete`, `skipped_*`, `expected_frames`,
//! `expected_end`, `complete()`) tells the pipeline that frames are missing.
//! Two limits: with B-frames, frames whose packets survived a cut can follow
//! one that did not (at most the reorder depth; their timestamps are exact);
//! and damage the decoder itself does not notice (random bytes inside HEVC
//! slice data can decode "cleanly") cannot be reported.
//!
//! # Colour
//! The signal comes from the stream's tags (the first picture's, else the
//! container's), each overridable in [`VideoSourceOptions`]. Unspecified
//! tags get defaults, with a `tracing` warning and a note in `SourceInfo`:
//! transfer SDR BT.1886; primaries BT.2020 for PQ/HLG, else BT.709; matrix
//! BT.2020nc for PQ/HLG or BT.2020 primaries, BT.709 for HD (≥ 1280 wide or
//! ≥ 720 high), BT.601 for SD; range limited (full for `yuvj*` and RGB).
//! Tags outside [`tags::SUPPORTED_TRANSFERS`], [`tags::SUPPORTED_PRIMARIES`]
//! and [`tags::SUPPORTED_MATRICES`] are errors listing those.

mod dict;
mod pixels;
mod probe;
pub mod remux;
mod sink;
mod source;
pub mod tags;

pub use probe::{ColourTags, ProbeReport, probe};
pub use remux::{Pick, StreamKey, StreamPlan, StreamsOptions};
pub use sink::{
    ConcatSummary, Container, MasteringDisplayOptions, OutputSignal, VideoCodec, VideoSink,
    VideoSinkOptions, concat_segments,
};
pub use source::{
    ErrorPolicy, MAX_VIDEO_DIMENSION, MAX_VIDEO_PIXELS, VideoSource, VideoSourceOptions, VideoStats,
};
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

//! Errors of frame I/O. Every message names the file, and the frame and
//! field where that is known.

use super::frame::Timestamp;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error("{}: cannot open", path.display())]
    Open {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: not a readable {format} file: {reason}", path.display())]
    Decode {
        path: PathBuf,
        format: &'static str,
        reason: String,
    },
    #[error("{}: {what} '{found}' is not supported (supported: {supported})", path.display())]
    Unsupported {
        path: PathBuf,
        what: &'static str,
        found: String,
        supported: &'static str,
    },
    #[error("{}: attribute '{field}': {reason}", path.display())]
    Attribute {
        path: PathBuf,
        field: &'static str,
        reason: String,
    },
    #[error("{}: cannot write: {reason}", path.display())]
    Write { path: PathBuf, reason: String },
    // --- video (src/io/video) ---
    /// A video frame could not be decoded (corrupt or truncated data), or the
    /// stream ended before what its container promised. `frame` is the
    /// index (presentation order, from 0) of the first frame not delivered;
    /// the frames before it were delivered (see `io::video` on B-frames).
    #[error("{}: frame {frame}: {reason}", path.display())]
    VideoFrame {
        path: PathBuf,
        frame: u64,
        reason: String,
    },
    /// Presentation timestamps that do not increase (a broken container).
    #[error(
        "{}: frame {frame}: timestamp {} is {} the previous frame's {}",
        path.display(),
        describe_ts(found),
        if found.cmp_exact(previous).is_eq() { "the same as" } else { "earlier than" },
        describe_ts(previous)
    )]
    Timestamp {
        path: PathBuf,
        frame: u64,
        previous: Timestamp,
        found: Timestamp,
    },
    /// The encoder or muxer failed.
    #[error(
        "{}: encoding{}: {reason}",
        path.display(),
        frame.map(|f| format!(" frame {f}")).unwrap_or_default()
    )]
    Encode {
        path: PathBuf,
        frame: Option<u64>,
        reason: String,
    },
}

/// "0.5 s (12 × 1/24 s)".
fn describe_ts(t: &Timestamp) -> String {
    format!(
        "{} s ({} × {}/{} s)",
        t.seconds(),
        t.ticks,
        t.base.num,
        t.base.den
    )
}

impl IoError {
    pub fn open(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        IoError::Open {
            path: path.into(),
            source,
        }
    }

    pub fn write(path: impl Into<PathBuf>, reason: impl ToString) -> Self {
        IoError::Write {
            path: path.into(),
            reason: reason.to_string(),
        }
    }
}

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
    /// A source could not be positioned at a frame (a split run's chunk).
    #[error("{what}: cannot seek to frame {frame}: {reason}")]
    Seek {
        what: String,
        frame: u64,
        reason: String,
    },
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
    /// An input stream the output container cannot hold, or another
    /// stream-selection problem found before any frame is processed.
    #[error("{}: {reason}", path.display())]
    Streams { path: PathBuf, reason: String },
    /// Another run is writing the same output (it holds the output's lock
    /// file `.NAME.lock`).
    #[error(
        "{}: another run (process {}) is writing this output (it holds {}); wait for it to finish or choose another name",
        path.display(),
        pid.map(|p| p.to_string()).unwrap_or_else(|| "unknown".into()),
        lock.display()
    )]
    InUse {
        path: PathBuf,
        lock: PathBuf,
        pid: Option<u32>,
    },
    /// The output would overwrite the input (or one of its frames).
    #[error("{}: {reason}", path.display())]
    WouldOverwriteInput { path: PathBuf, reason: String },
    /// A frame file of a sequence does not exist.
    #[error("{pattern}: frame {index} is missing: {} does not exist", path.display())]
    MissingFrame {
        /// The sequence's file name pattern, as given.
        pattern: String,
        /// The frame number (the number in the file name).
        index: u64,
        /// The file that was expected.
        path: PathBuf,
    },
    /// No file matches a sequence pattern.
    #[error("{pattern}: no file in {} matches the pattern", dir.display())]
    NoFrames { pattern: String, dir: PathBuf },
    /// A file name pattern that cannot be used.
    #[error("file name pattern '{pattern}': {reason}")]
    Pattern { pattern: String, reason: String },
    /// A timestamps file that cannot be used (line numbers from 1).
    #[error("{}: line {line}: {reason}", path.display())]
    Timestamps {
        path: PathBuf,
        line: usize,
        reason: String,
    },
    /// A timestamps file with fewer rows than the sequence has frames.
    #[error(
        "{}: {rows} timestamp rows for {frames} frames (no timestamp for frame {rows}, {})",
        path.display(),
        first_untimed.display()
    )]
    TooFewTimestamps {
        path: PathBuf,
        rows: usize,
        frames: u64,
        /// The file of the first frame without a timestamp.
        first_untimed: PathBuf,
    },
    /// A timestamp earlier than the one before it (times in seconds, exact text).
    #[error(
        "{}{}: frame {frame} at {s} s comes before frame {prev_frame} at {prev_s} s (timestamps must increase)",
        path.display(),
        line.map(|l| format!(": line {l}")).unwrap_or_default()
    )]
    NonMonotonic {
        /// Where the timestamps come from (the CSV file, or the source).
        path: PathBuf,
        /// The line of the CSV file, when they come from one.
        line: Option<usize>,
        frame: u64,
        prev_frame: u64,
        s: String,
        prev_s: String,
    },
    /// Two frames with the same timestamp, when duplicates are not allowed.
    #[error(
        "{}{}: frame {frame} has the same timestamp as frame {prev_frame}, {s} s \
         (set allow_duplicate_timestamps to accept equal timestamps)",
        path.display(),
        line.map(|l| format!(": line {l}")).unwrap_or_default()
    )]
    DuplicateTimestamp {
        path: PathBuf,
        line: Option<usize>,
        frame: u64,
        prev_frame: u64,
        s: String,
    },
    /// A frame whose size differs from the first frame's.
    #[error(
        "{}: frame {frame} is {width}×{height}, but the sequence is {expected_width}×{expected_height}",
        path.display()
    )]
    SizeChanged {
        path: PathBuf,
        frame: u64,
        width: usize,
        height: usize,
        expected_width: usize,
        expected_height: usize,
    },
    /// An option (of a source, sink or scene) with a value that cannot be used.
    #[error("option '{field}': {reason}")]
    Options { field: &'static str, reason: String },
    /// The part or view asked for (`field`: `part` or `view`) is not in a
    /// multi-part or multi-view file; `reason` lists what is.
    #[error("{}: {field}: {reason}", path.display())]
    Select {
        path: PathBuf,
        field: &'static str,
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

impl IoError {
    /// An [`IoError::Options`] error.
    pub fn options(field: &'static str, reason: impl ToString) -> Self {
        IoError::Options {
            field,
            reason: reason.to_string(),
        }
    }
}

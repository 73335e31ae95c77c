//! Shared run control: the first error, the stop and abort flags.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

/// The stage a failure happened in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    Source,
    Statistics,
    Adaptation,
    ToneMap,
    Sink,
    Trace,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stage::Source => "source",
            Stage::Statistics => "statistics",
            Stage::Adaptation => "adaptation",
            Stage::ToneMap => "tone mapping",
            Stage::Sink => "sink",
            Stage::Trace => "trace",
        })
    }
}

/// A failure in one stage, with the frame it concerns.
#[derive(Debug, thiserror::Error)]
#[error("{stage} stage{}: {error:#}", frame_desc(*frame, *pts_s))]
pub struct StageError {
    pub stage: Stage,
    pub frame: Option<u64>,
    pub pts_s: Option<f64>,
    /// The cause (shown in the message; not repeated as a `source`).
    pub error: anyhow::Error,
}

fn frame_desc(frame: Option<u64>, pts: Option<f64>) -> String {
    match (frame, pts) {
        (Some(f), Some(t)) => format!(", frame {f} (t = {t} s)"),
        (Some(f), None) => format!(", frame {f}"),
        _ => String::new(),
    }
}

/// State shared by every stage of one run.
#[derive(Default)]
pub struct Control {
    /// Stop reading new frames; drain and finish what is in flight (Ctrl-C).
    stop: AtomicBool,
    /// Drop everything and stop now (an error happened somewhere).
    abort: AtomicBool,
    first_error: Mutex<Option<StageError>>,
}

impl Control {
    pub fn stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    pub fn stopping(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    pub fn aborted(&self) -> bool {
        self.abort.load(Ordering::SeqCst)
    }

    /// Records a failure (the first one wins) and aborts the run.
    pub fn fail(&self, e: StageError) {
        if let Ok(mut slot) = self.first_error.lock()
            && slot.is_none()
        {
            *slot = Some(e);
        }
        self.abort.store(true, Ordering::SeqCst);
    }

    /// Records a failure of the source: nothing more is read, but every frame
    /// already read is still processed and written (a truncated input keeps
    /// every frame before the failure).
    pub fn fail_after_drain(&self, e: StageError) {
        if let Ok(mut slot) = self.first_error.lock()
            && slot.is_none()
        {
            *slot = Some(e);
        }
        self.stop.store(true, Ordering::SeqCst);
    }

    /// True when a failure has been recorded.
    pub fn failed(&self) -> bool {
        self.first_error.lock().map(|s| s.is_some()).unwrap_or(true)
    }

    pub fn take_error(&self) -> Option<StageError> {
        self.first_error.lock().ok().and_then(|mut s| s.take())
    }
}

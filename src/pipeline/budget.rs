//! The frame budget: how many frames a run holds at once, from their size.
//!
//! The channels between stages are bounded in frames (`queue`), which at
//! 2160p still let about 17 frames of 25–37 MB live at once beside FFmpeg's
//! own decoder (issue 13: peak RSS 723 MiB to null, goal 500). So the source
//! admits a frame only while fewer than [`FrameBudget::limit`] frames are
//! between it and the sink: [`FRAME_BUDGET_BYTES`] divided by the bytes of
//! one frame (its input pixels and its output), at least [`MIN_FRAMES`] (two
//! tone-mapping workers, the statistics and the sink each have one to work
//! on), at most the channels' own bound (`frames_in_flight_bound`). At
//! 1080p that is the channels' bound, as before; at 2160p, 4 frames.
//!
//! The sink gives a frame's place back when the frame is written, in order,
//! so frames waiting in its reorder buffer keep theirs. That cannot stall:
//! the frame the sink waits for was admitted before every later one.

use crate::io::{Frame, FramePixels, OutputFormat};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

/// Bytes of frames a run may hold at once (input pixels and output).
pub const FRAME_BUDGET_BYTES: usize = 160 << 20;

/// The fewest frames in flight, whatever their size.
pub const MIN_FRAMES: usize = 4;

/// The bytes a frame holds from the source to the sink: its input pixels
/// and its output in `format`.
pub fn frame_bytes(frame: &Frame, format: OutputFormat) -> usize {
    let input = match &frame.pixels {
        FramePixels::Linear { data, .. } => std::mem::size_of_val(data.as_slice()),
        FramePixels::Yuv(p) => 2 * (p.y.len() + p.u.len() + p.v.len()),
    };
    let px = frame.width * frame.height;
    let output = match format {
        OutputFormat::Rgb8(_) => 3 * px,
        OutputFormat::Rgb16(_) => 6 * px,
        OutputFormat::DisplayLinear => 12 * px,
        OutputFormat::Yuv { bits, chroma, .. } => {
            let (cw, ch) = chroma.plane_size(frame.width, frame.height);
            let samples = px + 2 * cw * ch;
            if bits > 8 { 2 * samples } else { samples }
        }
    };
    input + output
}

/// The frames admitted at once for frames of `bytes` bytes, with the
/// channels' own bound `bound`.
pub fn frames_for(bytes: usize, bound: usize) -> usize {
    (FRAME_BUDGET_BYTES / bytes.max(1))
        .max(MIN_FRAMES)
        .min(bound.max(1))
}

#[derive(Debug, Default)]
struct State {
    in_flight: usize,
    limit: Option<usize>,
    closed: bool,
}

/// Counts the frames between the source and the sink (see the module docs).
#[derive(Debug)]
pub struct FrameBudget {
    bound: usize,
    state: Mutex<State>,
    cv: Condvar,
}

impl FrameBudget {
    /// A budget under the channels' bound of `bound` frames.
    pub fn new(bound: usize) -> Self {
        FrameBudget {
            bound,
            state: Mutex::new(State::default()),
            cv: Condvar::new(),
        }
    }

    /// The frame limit, set by the first frame admitted.
    pub fn limit(&self) -> Option<usize> {
        self.lock().limit
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Admits a frame of `bytes` bytes, waiting while the limit is reached.
    /// `false` (the frame is not admitted) once the budget is closed or
    /// `stop()` says to stop.
    pub fn admit(&self, bytes: usize, stop: impl Fn() -> bool) -> bool {
        let mut s = self.lock();
        let limit = *s.limit.get_or_insert_with(|| frames_for(bytes, self.bound));
        while s.in_flight >= limit && !s.closed {
            if stop() {
                return false;
            }
            s = self
                .cv
                .wait_timeout(s, Duration::from_millis(50))
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
        if s.closed {
            return false;
        }
        s.in_flight += 1;
        true
    }

    /// Gives back the place of a frame that was written.
    pub fn release(&self) {
        let mut s = self.lock();
        s.in_flight = s.in_flight.saturating_sub(1);
        self.cv.notify_all();
    }

    /// No frame is taken any more (the sink has ended): `admit` returns
    /// `false` from now on.
    pub fn close(&self) {
        self.lock().closed = true;
        self.cv.notify_all();
    }
}

/// Closes the budget when dropped (the sink's end, however it ends).
pub struct CloseOnDrop<'a>(pub &'a FrameBudget);

impl Drop for CloseOnDrop<'_> {
    fn drop(&mut self) {
        self.0.close();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, Ordering};

    #[test]
    fn the_limit_follows_the_frame_size() {
        // 2160p HDR10 (10-bit 4:2:0 in u16) to 8-bit 4:2:0: 37 MB a frame.
        let k4 = 2 * (3840 * 2160 * 3 / 2) + 3840 * 2160 * 3 / 2;
        assert_eq!(frames_for(k4, 22), 4);
        // 1080p: the channels' bound.
        assert_eq!(frames_for(k4 / 4, 22), 17);
        assert_eq!(frames_for(k4 / 16, 22), 22);
        // Huge frames still get MIN_FRAMES, a tiny bound wins.
        assert_eq!(frames_for(1 << 40, 22), MIN_FRAMES);
        assert_eq!(frames_for(1, 3), 3);
    }

    #[test]
    fn admission_waits_for_a_release_and_ends_on_close() {
        let b = FrameBudget::new(4);
        let bytes = FRAME_BUDGET_BYTES; // limit MIN_FRAMES = 4
        for _ in 0..4 {
            assert!(b.admit(bytes, || false));
        }
        assert_eq!(b.limit(), Some(4));
        let passed = AtomicBool::new(false);
        std::thread::scope(|s| {
            let h = s.spawn(|| {
                let ok = b.admit(bytes, || false);
                passed.store(true, Ordering::SeqCst);
                ok
            });
            std::thread::sleep(Duration::from_millis(100));
            assert!(!passed.load(Ordering::SeqCst), "a fifth frame was admitted");
            b.release();
            assert!(h.join().unwrap());
        });
        // Full again: a waiting admission ends, refused, when the sink closes.
        std::thread::scope(|s| {
            let h = s.spawn(|| b.admit(bytes, || false));
            std::thread::sleep(Duration::from_millis(50));
            b.close();
            assert!(!h.join().unwrap());
        });
        assert!(!b.admit(bytes, || false));
        // And `stop` ends a wait too.
        let c = FrameBudget::new(4);
        for _ in 0..4 {
            assert!(c.admit(bytes, || false));
        }
        assert!(!c.admit(bytes, || true));
    }
}

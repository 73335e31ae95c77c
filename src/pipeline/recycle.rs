//! Output buffers handed back by the sink for later frames (issue 13).
//!
//! A fused frame's output planes are 1.5 bytes per pixel, allocated and
//! zeroed (or page-faulted) anew for every frame unless they are reused:
//! about 2–3 % of a 1080p run's CPU in the profile
//! (`docs/PERFORMANCE.md`, "Issue 13, eighth session"). The sink stage gives
//! back what [`crate::io::FrameSink::write_returning`] returns; a
//! tone-mapping worker takes one before mapping. The pool holds at most
//! `capacity` buffers and drops the rest, so the memory it keeps is bounded
//! by its capacity, not by the length of the input; an empty pool means a
//! fresh allocation, never a wait.

use crate::io::{OutputPixels, YuvPlanes8};
use crossbeam_channel as cb;

/// A bounded pool of output Y'CbCr planes (see the module docs).
#[derive(Clone)]
pub struct PlanePool {
    tx: cb::Sender<YuvPlanes8>,
    rx: cb::Receiver<YuvPlanes8>,
}

impl PlanePool {
    /// A pool keeping at most `capacity` buffers (0: keeps none, every
    /// [`Self::give`] drops its planes).
    pub fn new(capacity: usize) -> Self {
        // With capacity 0 a send succeeds only into a waiting receive, and
        // `take` never waits: nothing is ever kept.
        let (tx, rx) = cb::bounded(capacity);
        PlanePool { tx, rx }
    }

    /// A buffer handed back earlier, if any (its size and contents are
    /// whatever the last frame left; the passes that take it resize and
    /// overwrite every sample).
    pub fn take(&self) -> Option<YuvPlanes8> {
        self.rx.try_recv().ok()
    }

    /// Keeps `pixels`' planes for a later frame if they are 8-bit Y'CbCr
    /// (what the fused passes write) and the pool has room; drops them
    /// otherwise.
    pub fn give(&self, pixels: OutputPixels) {
        if let OutputPixels::Yuv8(planes) = pixels {
            let _ = self.tx.try_send(planes);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::yuv::FusedYuv;

    #[test]
    fn keeps_at_most_its_capacity_and_only_planes() {
        let pool = PlanePool::new(2);
        assert!(pool.take().is_none());
        // RGB and 16-bit planes are not what the passes write into.
        pool.give(OutputPixels::Yuv(
            FusedYuv::empty_output(4, 2, 100.0).widen(),
        ));
        pool.give(OutputPixels::Rgb8(vec![[0; 3]; 8]));
        assert!(pool.take().is_none(), "RGB or 16-bit planes kept");
        for _ in 0..3 {
            pool.give(OutputPixels::Yuv8(FusedYuv::empty_output(4, 2, 100.0)));
        }
        let p = pool.take().expect("a buffer");
        assert_eq!((p.width, p.height, p.y.len()), (4, 2, 8));
        assert!(pool.take().is_some());
        assert!(pool.take().is_none(), "more than its capacity kept");
        let none = PlanePool::new(0);
        none.give(OutputPixels::Yuv8(FusedYuv::empty_output(4, 2, 100.0)));
        assert!(none.take().is_none(), "a pool of capacity 0 kept planes");
    }
}

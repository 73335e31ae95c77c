//! Seeking to a frame (a split run's chunk, `docs/SCALE.md`).

use super::*;

impl VideoSource {
    /// Seeks the demuxer to the last keyframe at or before `pts`, then
    /// decodes up to it (frames before it are dropped). The frame reached
    /// must have exactly `pts`, else the seek is an error.
    pub(super) fn seek_to(&mut self, index: u64, pts: Timestamp) -> Result<(), IoError> {
        let what = self.path.display().to_string();
        let err = |reason: String| IoError::Seek {
            what: what.clone(),
            frame: index,
            reason,
        };
        let target = pts.rescale_exact(self.time_base).ok_or_else(|| {
            err(format!(
                "its timestamp {} s is not exact in the stream's time base {}/{}",
                pts.seconds(),
                self.time_base.num,
                self.time_base.den
            ))
        })?;
        // SAFETY: the input context is open and owned by self; the stream
        // index is the video stream's.
        let r = unsafe {
            ffmpeg::ffi::av_seek_frame(
                self.input.as_mut_ptr(),
                self.stream_index as i32,
                target.ticks,
                ffmpeg::ffi::AVSEEK_FLAG_BACKWARD,
            )
        };
        if r < 0 {
            return Err(err(format!(
                "the demuxer cannot seek to {} s: {}",
                pts.seconds(),
                ffmpeg::Error::from(r)
            )));
        }
        self.decoder.flush();
        self.peeked = None;
        self.phase = Phase::Reading;
        self.deferred = None;
        self.last_pts = None;
        self.last_interval = None;
        self.cadence = Cadence::default();
        self.stats.finished = false;
        self.stats.incomplete = false;
        loop {
            self.stats.delivered = index;
            let Some(f) = self.decode_next()? else {
                return Err(err(format!(
                    "the stream ends before {} s (after the seek)",
                    pts.seconds()
                )));
            };
            match f.pts.ticks.cmp(&target.ticks) {
                std::cmp::Ordering::Less => continue,
                std::cmp::Ordering::Equal => {
                    self.peeked = Some(f);
                    return Ok(());
                }
                std::cmp::Ordering::Greater => {
                    return Err(err(format!(
                        "after the seek the first frame at or after {} s is at {} s \
                         (the file differs from the one planned, or is damaged)",
                        pts.seconds(),
                        f.pts.seconds()
                    )));
                }
            }
        }
    }
}

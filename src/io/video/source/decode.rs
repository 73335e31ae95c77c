//! Feeding the decoder and accepting its pictures.

use super::complete::discarded;
use super::signal::to_pixels;
use super::*;

impl VideoSource {
    /// Feeds the decoder until it returns a picture into `self.decoded`.
    /// `Ok(false)` at the end of the stream (a deferred error may be waiting).
    pub(super) fn receive_picture(&mut self) -> Result<bool, IoError> {
        loop {
            if self.phase == Phase::Done {
                return Ok(false);
            }
            match self.decoder.receive_frame(&mut self.decoded) {
                Ok(()) => {
                    self.consecutive_errors = 0;
                    return Ok(true);
                }
                Err(ffmpeg::Error::Other { errno }) if errno == ffmpeg::error::EAGAIN => {
                    if self.phase == Phase::Draining {
                        // A drained decoder should not ask for more input.
                        self.phase = Phase::Done;
                        return Ok(false);
                    }
                    self.feed()?;
                }
                Err(ffmpeg::Error::Eof) => {
                    self.phase = Phase::Done;
                    return Ok(false);
                }
                Err(e) => {
                    // The decoder failed on data sent earlier.
                    self.damaged(format!("the decoder failed: {e}"))?;
                }
            }
        }
    }

    /// Records damage: under `fail` the stream stops (after draining), under
    /// `skip` it is counted and reading goes on.
    pub(super) fn damaged(&mut self, reason: String) -> Result<(), IoError> {
        self.consecutive_errors += 1;
        match self.opts.on_error {
            ErrorPolicy::Fail => {
                if self.deferred.is_none() {
                    self.deferred = Some(reason);
                }
                self.start_draining();
            }
            ErrorPolicy::Skip => {
                self.stats.skipped_packets += 1;
                tracing::warn!(
                    "{}: frame {}: {reason}; skipped",
                    self.path.display(),
                    self.stats.delivered
                );
                if self.consecutive_errors >= MAX_CONSECUTIVE_ERRORS {
                    self.deferred = Some(format!(
                        "{reason} ({MAX_CONSECUTIVE_ERRORS} errors in a row; giving up)"
                    ));
                    self.start_draining();
                }
            }
        }
        Ok(())
    }

    pub(super) fn start_draining(&mut self) {
        if self.phase == Phase::Reading {
            self.phase = Phase::Draining;
            if self.decoder.send_eof().is_err() {
                self.phase = Phase::Done;
            }
        }
    }

    /// Sends the next packet of the stream, or the end of input.
    pub(super) fn feed(&mut self) -> Result<(), IoError> {
        loop {
            let mut packet = ffmpeg::Packet::empty();
            match packet.read(&mut self.input) {
                Ok(()) => {
                    if packet.stream() != self.stream_index {
                        continue;
                    }
                    self.packets_read += 1;
                    if packet.is_corrupt() {
                        let at = packet
                            .pts()
                            .map(|t| {
                                format!(" at {:.3} s", Timestamp::new(t, self.time_base).seconds())
                            })
                            .unwrap_or_default();
                        let reason = format!(
                            "the container marks the packet{at} as damaged (truncated or corrupt file?)"
                        );
                        self.damaged(reason)?;
                        if self.phase != Phase::Reading {
                            return Ok(());
                        }
                        continue;
                    }
                    match self.decoder.send_packet(&packet) {
                        Ok(()) => {
                            if !discarded(&packet) {
                                self.packets_sent += 1;
                            }
                            return Ok(());
                        }
                        Err(ffmpeg::Error::Eof) => {
                            self.phase = Phase::Draining;
                            return Ok(());
                        }
                        Err(e) => {
                            self.damaged(format!("the decoder rejected a packet: {e}"))?;
                            if self.phase != Phase::Reading {
                                return Ok(());
                            }
                        }
                    }
                }
                Err(ffmpeg::Error::Eof) => {
                    self.start_draining();
                    return Ok(());
                }
                Err(e) => {
                    // InvalidData is resumable (the demuxer resyncs); other
                    // errors are sticky in the I/O context, so reading ends.
                    let resumable = e == ffmpeg::Error::InvalidData;
                    self.damaged(format!(
                        "reading the file failed: {e} (truncated or corrupt file?)"
                    ))?;
                    if !resumable {
                        if self.opts.on_error == ErrorPolicy::Skip {
                            self.stats.incomplete = true;
                        }
                        self.start_draining();
                    }
                    if self.phase != Phase::Reading {
                        return Ok(());
                    }
                }
            }
        }
    }

    /// Checks and converts the picture in `self.decoded`. `Ok(None)` when it
    /// was skipped as damaged.
    pub(super) fn accept_picture(&mut self) -> Result<Option<Frame>, IoError> {
        let index = self.stats.delivered;
        let path = self.path.clone();
        let frame_err = |reason: String| IoError::VideoFrame {
            path: path.clone(),
            frame: index,
            reason,
        };
        let f = &self.decoded;
        if f.width() != self.width || f.height() != self.height || f.format() != self.pix_fmt {
            self.phase = Phase::Done;
            self.stats.finished = true;
            return Err(frame_err(format!(
                "the picture changed from {}×{} {} to {}×{} {} mid-stream (not supported)",
                self.width,
                self.height,
                pix_name(self.pix_fmt),
                f.width(),
                f.height(),
                pix_name(f.format())
            )));
        }
        if f.is_corrupt() || f.has_decode_errors() {
            let reason = format!(
                "the decoder reports damaged data in this frame ({:?})",
                f.decode_error_flags()
            );
            match self.opts.on_error {
                ErrorPolicy::Fail => {
                    self.phase = Phase::Done;
                    self.stats.finished = true;
                    return Err(frame_err(reason));
                }
                ErrorPolicy::Skip => {
                    tracing::warn!("{}: frame {index}: {reason}; skipped", self.path.display());
                    self.stats.skipped_frames += 1;
                    return Ok(None);
                }
            }
        }
        let Some(ticks) = f.timestamp() else {
            self.phase = Phase::Done;
            self.stats.finished = true;
            return Err(frame_err(
                "the frame has no timestamp (neither the container nor the stream gives one)"
                    .into(),
            ));
        };
        let pts = Timestamp::new(ticks, self.time_base);
        if let Some(prev) = self.last_pts {
            let dup = ticks == prev.ticks;
            if ticks < prev.ticks || (dup && !self.opts.allow_duplicate_pts) {
                self.phase = Phase::Done;
                self.stats.finished = true;
                return Err(IoError::Timestamp {
                    path,
                    frame: index,
                    previous: prev,
                    found: pts,
                });
            }
            self.last_interval = Some(ticks - prev.ticks)
                .filter(|&d| d > 0)
                .or(self.last_interval);
            self.cadence.push(ticks - prev.ticks);
        }
        self.last_duration = f.packet().duration;
        let pixels = self.convert().map_err(&frame_err)?;
        self.last_pts = Some(pts);
        self.last_key = self.decoded.is_key();
        self.stats.delivered += 1;
        Ok(Some(Frame {
            index,
            pts,
            width: self.width as usize,
            height: self.height as usize,
            pixels,
            white: Some(self.signal.primaries.white),
        }))
    }

    pub(super) fn convert(&mut self) -> Result<FramePixels, String> {
        // The decoder's own picture may be read in place; the scaler's
        // output frame is rewritten for the next picture and is copied.
        let in_place = matches!(self.converter, Converter::Direct(_));
        let (picture, layout) = match &mut self.converter {
            Converter::Direct(layout) => (&self.decoded, *layout),
            Converter::Scaled {
                layout,
                scaler,
                out,
            } => {
                scaler
                    .0
                    .run(&self.decoded, out)
                    .map_err(|e| format!("swscale failed: {e}"))?;
                (&*out, *layout)
            }
        };
        to_pixels(
            picture,
            layout,
            self.signal,
            self.width as usize,
            self.height as usize,
            in_place,
        )
    }

    /// The next good frame, skipping damaged ones under `skip`.
    pub(super) fn decode_next(&mut self) -> Result<Option<Frame>, IoError> {
        loop {
            if self.receive_picture()? {
                match self.accept_picture()? {
                    Some(f) => return Ok(Some(f)),
                    None => continue,
                }
            }
            return self.end_of_stream().map(|()| None);
        }
    }
}

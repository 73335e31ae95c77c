//! The encoder and muxer: opening them on the first frames' time base,
//! sending pictures, draining packets in order, closing the file.

use super::timebase::{movie_timescale, mp4_track_base};
use super::*;

/// ENOMEM as FFmpeg's error code.
fn libc_enomem() -> i32 {
    12
}

fn ferr_s(path: &Path, reason: String) -> IoError {
    IoError::Encode {
        path: path.to_path_buf(),
        frame: None,
        reason,
    }
}

impl VideoSink {
    /// Opens the encoder and writes the header, with the input time base.
    pub(super) fn start(
        &mut self,
        time_base: TimeBase,
        first_interval: Option<i64>,
    ) -> Result<(), IoError> {
        let rate = self
            .frame_rate_hint
            .or_else(|| first_interval.map(|d| reduce(time_base.den, time_base.num * d)))
            .and_then(|(n, d)| {
                Some(Rational::new(
                    i32::try_from(n).ok()?,
                    i32::try_from(d).ok()?,
                ))
            });
        let enc_rational = rational_of(time_base).ok_or_else(|| {
            self.encode_err(
                None,
                format!(
                    "time base {}/{} does not fit FFmpeg",
                    time_base.num, time_base.den
                ),
            )
        })?;
        let opts = self.opts.clone();
        let codec = encoder::find_by_name(opts.codec.encoder_name()).ok_or_else(|| {
            self.encode_err(None, format!("no {} encoder", opts.codec.encoder_name()))
        })?;
        let path = self.path.clone();
        let ferr = |what: &str, e: ffmpeg::Error| IoError::Encode {
            path: path.clone(),
            frame: None,
            reason: format!("{what}: {e}"),
        };
        let open = self
            .open
            .as_mut()
            .ok_or_else(|| ferr("sink", ffmpeg::Error::InvalidData))?;

        let mut enc = codec::context::Context::new_with_codec(codec)
            .encoder()
            .video()
            .map_err(|e| ferr("cannot set up the encoder", e))?;
        enc.set_width(self.width as u32);
        enc.set_height(self.height as u32);
        enc.set_format(planar_format(opts.codec.chroma(), opts.bits));
        enc.set_time_base(enc_rational);
        enc.set_frame_rate(rate);
        enc.set_color_primaries(opts.signal.primaries.to_ffmpeg());
        enc.set_color_transfer_characteristic(opts.signal.transfer.to_ffmpeg());
        enc.set_colorspace(tags::matrix_to_ffmpeg(opts.signal.matrix));
        enc.set_color_range(tags::range_to_ffmpeg(opts.signal.range));
        if open
            .octx
            .format()
            .flags()
            .contains(format::Flags::GLOBAL_HEADER)
        {
            enc.set_flags(codec::Flags::GLOBAL_HEADER);
        }
        let mut dict = Dictionary::new();
        dict.set("preset", &opts.preset);
        dict.set(
            "threads",
            &if opts.threads == 0 {
                "auto".to_string()
            } else {
                opts.threads.to_string()
            },
        );
        match opts.codec {
            VideoCodec::Libx264 => {
                if opts.lossless {
                    dict.set("qp", "0");
                } else {
                    dict.set("crf", &opts.crf.to_string());
                }
            }
            VideoCodec::Prores => {
                // 422 HQ, with the encoder's own vendor tag (players accept it).
                dict.set("profile", "3");
                dict.set("vendor", "apl0");
            }
            VideoCodec::Libx265 => {
                let mut params = vec!["log-level=error".to_string()];
                if opts.lossless {
                    params.push("lossless=1".into());
                } else {
                    dict.set("crf", &opts.crf.to_string());
                }
                if let Some(m) = &opts.mastering_display {
                    let p = m.primaries.primaries();
                    let c = |v: f64| (v * 50_000.0).round() as i64;
                    let l = |v: f64| (v * 10_000.0).round() as i64;
                    params.push(format!(
                        "master-display=G({},{})B({},{})R({},{})WP({},{})L({},{})",
                        c(p.green.x),
                        c(p.green.y),
                        c(p.blue.x),
                        c(p.blue.y),
                        c(p.red.x),
                        c(p.red.y),
                        c(p.white.x),
                        c(p.white.y),
                        l(m.max_luminance),
                        l(m.min_luminance)
                    ));
                }
                if let (Some(cll), Some(fall)) = (opts.max_cll, opts.max_fall) {
                    params.push(format!("max-cll={cll},{fall}"));
                }
                if opts.signal.transfer == TransferName::Pq && opts.bits == 10 {
                    // HDR10: the SEI (master-display, max-cll) signalled
                    // (`hdr10`), and x265's HDR10 luma/chroma QP tuning.
                    params.push("hdr10=1".into());
                    params.push("hdr10-opt=1".into());
                }
                dict.set("x265-params", &params.join(":"));
            }
        }
        let encoder = enc
            .open_with(dict)
            .map_err(|e| ferr("cannot open the encoder", e))?;
        let mut stream = open
            .octx
            .add_stream_with(&encoder)
            .map_err(|e| ferr("cannot add the stream", e))?;
        // MP4/MOV keep the input time base, up to MP4_MAX_TIMESCALE.
        let track_base = match self.container {
            Container::Matroska | Container::Nut => time_base,
            Container::Mp4 | Container::Mov => mp4_track_base(time_base),
        };
        stream.set_time_base(rational_of(track_base).unwrap_or(enc_rational));
        if let Some(r) = rate {
            stream.set_avg_frame_rate(r);
        }
        // HDR10 static metadata as container side data (MKV MasteringMetadata
        // and MaxCLL/MaxFALL elements, MP4/MOV `mdcv`/`clli` boxes), besides
        // the HEVC SEI that x265 writes from its parameters.
        let side: [(ffmpeg::ffi::AVPacketSideDataType, Option<Vec<u8>>); 2] = [
            (
                ffmpeg::ffi::AVPacketSideDataType::AV_PKT_DATA_MASTERING_DISPLAY_METADATA,
                opts.mastering_display.as_ref().map(|m| {
                    tags::mastering_display_bytes(
                        &m.primaries.primaries(),
                        m.min_luminance,
                        m.max_luminance,
                    )
                }),
            ),
            (
                ffmpeg::ffi::AVPacketSideDataType::AV_PKT_DATA_CONTENT_LIGHT_LEVEL,
                opts.max_cll
                    .zip(opts.max_fall)
                    .map(|(c, f)| tags::content_light_bytes(c, f)),
            ),
        ];
        for (kind, bytes) in side {
            let Some(bytes) = bytes else { continue };
            // SAFETY: the stream was just created and the header is not
            // written; av_stream_new_side_data allocates `len` zeroed bytes
            // owned by the stream (NULL on failure), and `bytes` is exactly
            // the size of the FFmpeg struct of that kind (22 or 2 ints).
            unsafe {
                let dst =
                    ffmpeg::ffi::av_stream_new_side_data(stream.as_mut_ptr(), kind, bytes.len());
                if dst.is_null() {
                    return Err(ferr(
                        "cannot add the HDR10 side data",
                        ffmpeg::Error::Other {
                            errno: libc_enomem(),
                        },
                    ));
                }
                std::ptr::copy_nonoverlapping(bytes.as_ptr(), dst, bytes.len());
            }
        }
        if opts.codec == VideoCodec::Libx265
            && matches!(self.container, Container::Mp4 | Container::Mov)
        {
            // SAFETY: the stream was just created by avformat_new_stream and its
            // codecpar is allocated; the header is not written yet, so setting
            // the tag is what `-tag:v hvc1` does. hvc1 (parameter sets in the
            // sample description only) is what Apple players require.
            unsafe {
                let par = (*stream.as_mut_ptr()).codecpar;
                if !par.is_null() {
                    (*par).codec_tag = u32::from_le_bytes(*b"hvc1");
                }
            }
        }
        let extra = self.tags.clone();
        match &self.plan {
            Some(plan) => {
                let pass = Passthrough::open(plan, &mut open.octx, 0, &extra)
                    .map_err(|e| ferr_s(&path, e))?;
                open.pass = Some(pass);
            }
            None if !extra.is_empty() => {
                let mut tags = Dictionary::new();
                for (k, v) in &extra {
                    tags.set(k, v);
                }
                open.octx.set_metadata(tags);
            }
            None => {}
        }
        // The video stream names its encoder (MOV/MP4 keep it as the
        // compressor name; the container's `encoder` tag is libavformat's
        // own, which it writes over any other).
        let mut md = open
            .octx
            .stream(0)
            .map(|s| s.metadata().to_owned())
            .unwrap_or_default();
        md.set(
            "encoder",
            &format!(
                "adaptone {} {}",
                env!("CARGO_PKG_VERSION"),
                opts.codec.encoder_name()
            ),
        );
        if let Some(mut st) = open.octx.stream_mut(0) {
            st.set_metadata(md);
        }
        let mut hopts = Dictionary::new();
        if matches!(self.container, Container::Mp4 | Container::Mov) {
            if opts.faststart {
                hopts.set("movflags", "+faststart");
            }
            // The edit list that shifts a stream starting after 0 (and the B-frame
            // delay) is in the movie time scale, 1/1000 s by default: use the
            // track's own so the first timestamp is kept exactly too.
            hopts.set("movie_timescale", &movie_timescale(track_base).to_string());
        }
        open.octx
            .write_header_with(hopts)
            .map_err(|e| ferr("cannot write the header", e))?;
        let stream_rational = open
            .octx
            .stream(0)
            .map(|s| s.time_base())
            .unwrap_or(enc_rational);
        let stream_base = time_base_of(stream_rational).unwrap_or(time_base);
        open.enc = Some(EncState {
            encoder,
            time_base,
            enc_rational,
            stream_rational,
            stream_base,
        });
        Ok(())
    }

    /// Sends a picture with pts `ticks` and writes what the encoder returns.
    pub(super) fn send(
        &mut self,
        mut picture: frame::Video,
        ticks: i64,
        index: u64,
    ) -> Result<(), IoError> {
        let path = self.path.clone();
        let ferr = |e: ffmpeg::Error| IoError::Encode {
            path: path.clone(),
            frame: Some(index),
            reason: e.to_string(),
        };
        let open = self
            .open
            .as_mut()
            .ok_or_else(|| ferr(ffmpeg::Error::InvalidData))?;
        let Some(enc) = open.enc.as_mut() else {
            return Err(ferr(ffmpeg::Error::InvalidData));
        };
        let ts = Timestamp::new(ticks, enc.time_base);
        if ts.rescale_exact(enc.stream_base).is_none() {
            self.rounded += 1;
            let exact = ts.seconds();
            let stored = Timestamp::new(
                ticks.rescale_with(
                    enc.enc_rational,
                    enc.stream_rational,
                    ffmpeg::Rounding::NearInfinity,
                ),
                enc.stream_base,
            )
            .seconds();
            self.max_rounding = self.max_rounding.max((stored - exact).abs());
            if self.rounded == 1 {
                tracing::warn!(
                    "{}: the container stores time in units of {}/{} s; frame {index} at {exact} s is rounded (and others may be)",
                    self.path.display(),
                    enc.stream_base.num,
                    enc.stream_base.den
                );
            }
        }
        picture.set_pts(Some(ticks));
        enc.encoder.send_frame(&picture).map_err(ferr)?;
        Self::drain(open, false).map_err(ferr)?;
        self.spare = Some(picture);
        Ok(())
    }

    /// Moves finished packets from the encoder to the queue, and from the
    /// queue to the muxer once their durations are known. With `flush`,
    /// everything goes out (the last frame's duration = the previous one's).
    pub(super) fn drain(open: &mut Open, flush: bool) -> Result<(), ffmpeg::Error> {
        let Some(enc) = open.enc.as_mut() else {
            return Ok(());
        };
        loop {
            let mut packet = ffmpeg::Packet::empty();
            match enc.encoder.receive_packet(&mut packet) {
                Ok(()) => open.queue.push_back(packet),
                Err(ffmpeg::Error::Other { errno }) if errno == ffmpeg::error::EAGAIN => break,
                Err(ffmpeg::Error::Eof) => break,
                Err(e) => return Err(e),
            }
        }
        let fallback = open.last_interval.unwrap_or(1).max(1);
        while let Some(front) = open.queue.front() {
            let pts = front.pts().unwrap_or(i64::MIN);
            let duration = match open.durations.remove(&pts) {
                Some(d) => d,
                None if flush => fallback,
                None => break,
            };
            let Some(mut packet) = open.queue.pop_front() else {
                break;
            };
            packet.set_duration(duration);
            packet.set_stream(0);
            packet.rescale_ts(enc.enc_rational, enc.stream_rational);
            if let Some(pass) = open.pass.as_mut() {
                // The other streams' packets up to this one's decode time.
                let t = packet
                    .dts()
                    .or(packet.pts())
                    .map(|d| d as f64 * f64::from(enc.stream_rational));
                pass.pump(&mut open.octx, Some(t.unwrap_or(f64::NEG_INFINITY)))?;
            }
            packet.write_interleaved(&mut open.octx)?;
        }
        Ok(())
    }

    /// Flushes the encoder, writes the trailer, closes the file and moves it
    /// to `target`. The other streams go in whole when `complete`, else up
    /// to the end of the last video frame (a partial output).
    pub(super) fn close(&mut self, target: &Path, complete: bool) -> Result<SinkSummary, IoError> {
        let Some(mut open) = self.open.take() else {
            return Err(self.encode_err(None, "the sink was already closed"));
        };
        let mut result = Ok(());
        if let Some(held) = open.held.take() {
            // One frame only: its duration from the hint, else 1/25 s.
            let tb = open.time_base.unwrap_or(TimeBase { num: 1, den: 25 });
            let (n, d) = self.frame_rate_hint.unwrap_or((25, 1));
            let dur =
                ((tb.den as i128 * d as i128) / (tb.num as i128 * n as i128).max(1)).max(1) as i64;
            open.last_interval = Some(dur);
            let ticks = open.last_ticks.unwrap_or(0);
            self.open = Some(open);
            result = self
                .start(tb, Some(dur))
                .and_then(|()| self.send(held.picture, ticks, held.index));
            open = match self.open.take() {
                Some(o) => o,
                None => return Err(self.encode_err(None, "the sink was lost while closing")),
            };
        }
        if open.enc.is_some() {
            if let Some(last) = open.last_ticks {
                open.durations.insert(last, open.last_interval.unwrap_or(1));
            }
            let flushed = open
                .enc
                .as_mut()
                .map(|e| e.encoder.send_eof())
                .unwrap_or(Ok(()))
                .and_then(|()| Self::drain(&mut open, true))
                .and_then(|()| {
                    let end = open.last_ticks.map(|t| {
                        let tb = open.time_base.unwrap_or(TimeBase { num: 1, den: 1 });
                        Timestamp::new(t + open.last_interval.unwrap_or(0), tb).seconds()
                    });
                    match open.pass.as_mut() {
                        Some(pass) => pass.pump(&mut open.octx, if complete { None } else { end }),
                        None => Ok(()),
                    }
                })
                .and_then(|()| open.octx.write_trailer());
            if let Err(e) = flushed {
                result = result.and(Err(
                    self.encode_err(None, format!("finishing the file: {e}"))
                ));
            }
        }
        drop(open); // closes the file
        let moved = std::fs::rename(&self.temp, target).map_err(|e| {
            IoError::write(
                target,
                format!("cannot move {} into place: {e}", self.temp.display()),
            )
        });
        result?;
        moved?;
        if let (Some((cll, fall)), Some(bound_cll), Some(bound_fall)) =
            (self.light, self.opts.max_cll, self.opts.max_fall)
        {
            tracing::info!(
                "{}: HDR10 MaxCLL/MaxFALL written as {bound_cll}/{bound_fall} cd/m², an upper \
                 bound (the display's peak: the stream is written in one pass); measured over \
                 the {} frames written: MaxCLL {cll:.1}, MaxFALL {fall:.1} cd/m²",
                target.display(),
                self.frames
            );
        }
        Ok(SinkSummary {
            path: target.to_path_buf(),
            frames: self.frames,
        })
    }
}

//! Whether the stream ended where the file says it should (truncation).

use super::*;

impl VideoSource {
    /// At the end: a deferred error, or a check that nothing is missing.
    pub(super) fn end_of_stream(&mut self) -> Result<(), IoError> {
        if self.stats.finished {
            return Ok(());
        }
        self.stats.finished = true;
        self.phase = Phase::Done;
        let frame = self.stats.delivered;
        if let Some(reason) = self.deferred.take() {
            return Err(IoError::VideoFrame {
                path: self.path.clone(),
                frame,
                reason,
            });
        }
        if let Some(reason) = self.missing_frames() {
            match self.opts.on_error {
                ErrorPolicy::Fail => {
                    return Err(IoError::VideoFrame {
                        path: self.path.clone(),
                        frame,
                        reason,
                    });
                }
                ErrorPolicy::Skip => {
                    tracing::warn!("{}: {reason}", self.path.display());
                    self.stats.incomplete = true;
                }
            }
        }
        Ok(())
    }

    /// Why the stream looks incomplete, if it does.
    pub(super) fn missing_frames(&self) -> Option<String> {
        let got = self.stats.delivered + self.stats.skipped_frames;
        if let Some((declared, actual)) = self.short_file {
            return Some(format!(
                "the file ends after {actual} bytes, but its Matroska segment says {declared} (truncated file?)"
            ));
        }
        if let Some(n) = self.stats.expected_frames
            && self.packets_read < n
        {
            return Some(format!(
                "the stream ended after {got} frames: the container lists {n}, {} could be read (truncated or damaged file?)",
                self.packets_read
            ));
        }
        // Invisible VP8 alt-ref frames are packets without a picture;
        // interlaced streams may carry a field per packet.
        if self.codec_id != codec::Id::VP8 && !self.interlaced && got < self.packets_sent {
            return Some(format!(
                "the decoder returned {got} frames for {} packets: {} frames were lost (damaged data?)",
                self.packets_sent,
                self.packets_sent - got
            ));
        }
        // A regular frame rate with a hole among the last few frames: what a
        // cut leaves when B-frames after it in decode order were lost.
        if self.stats.expected_frames.is_none()
            && let Some((gap, base)) = self.cadence.tail_gap()
        {
            let s = |t| Timestamp::new(t, self.time_base).seconds();
            return Some(format!(
                "frames are missing before the last ones: a {:.3} s gap in a {:.3} s cadence at the end of the stream (truncated file?)",
                s(gap),
                s(base)
            ));
        }
        if let (Some(end), Some(last)) = (self.stats.expected_end, self.last_pts) {
            let step = self
                .last_interval
                .unwrap_or(0)
                .max(self.last_duration.max(0));
            let step_s = Timestamp::new(step, self.time_base).seconds();
            let last_end = last.seconds() + step_s;
            // Half a frame of slack (plus Matroska's millisecond rounding):
            // the last frame's own duration is the uncertain part.
            if last_end < end - (0.5 * step_s + 0.002) {
                return Some(format!(
                    "the stream ended at {last_end:.3} s, but the container says it lasts until {end:.3} s (truncated file?)"
                ));
            }
        }
        None
    }
}

/// The end of the video stream in seconds, as the container states it for
/// this stream alone, when it can be trusted not to overstate it: never
/// another stream's length, audio priming or a bitrate estimate.
///
/// - A per-stream duration (MP4/MOV track durations; MPEG-TS ends measured
///   from the stream's own last timestamps) counts from the stream's start.
/// - Matroska's `DURATION` tag means different things to its writers:
///   FFmpeg's muxer writes the track's *end* time, mkvmerge the span from
///   the track's first timestamp. The tag alone is taken as the end, which
///   never overstates either (a stream starting at `s` > 0 and written by
///   mkvmerge then has `s` seconds less sensitivity). A tag that outlasts
///   the segment's own duration is stale (copied from an earlier file by a
///   tool that cut it) and is ignored.
/// - A file with a single stream: the container's duration.
pub(super) fn expected_end(
    input: &format::context::Input,
    stream: &ffmpeg::Stream,
    tb: TimeBase,
) -> Option<f64> {
    let start = if stream.start_time() != ffmpeg::ffi::AV_NOPTS_VALUE {
        Timestamp::new(stream.start_time(), tb).seconds()
    } else {
        0.0
    };
    // SAFETY: reads a field of the format context that `input` owns.
    let method = unsafe { (*input.as_ptr()).duration_estimation_method };
    let measured = method != ffmpeg::ffi::AVDurationEstimationMethod::AVFMT_DURATION_FROM_BITRATE;
    if stream.duration() > 0 && measured {
        return Some(start + Timestamp::new(stream.duration(), tb).seconds());
    }
    if let Some(d) = stream_tag(stream, "DURATION")
        .as_deref()
        .and_then(parse_hms)
    {
        if matroska_stats_stale(input, d) {
            return None;
        }
        return Some(if start < 0.0 { start + d } else { d });
    }
    if input.nb_streams() == 1 && input.duration() > 0 && measured {
        return Some(start + input.duration() as f64 / ffmpeg::ffi::AV_TIME_BASE as f64);
    }
    None
}

/// The frame count mkvmerge records in a track's statistics tags
/// (`NUMBER_OF_FRAMES`), when they are this file's own.
pub(super) fn matroska_frame_count(
    input: &format::context::Input,
    stream: &ffmpeg::Stream,
) -> Option<u64> {
    stream_tag(stream, "_STATISTICS_WRITING_APP")?;
    let d = stream_tag(stream, "DURATION")
        .as_deref()
        .and_then(parse_hms)?;
    if matroska_stats_stale(input, d) {
        return None;
    }
    stream_tag(stream, "NUMBER_OF_FRAMES")?
        .trim()
        .parse()
        .ok()
        .filter(|&n| n > 0)
}

/// True when a track's `DURATION` tag says more than the segment lasts
/// (with half a second of slack): the tag was copied from another file.
fn matroska_stats_stale(input: &format::context::Input, tag_duration: f64) -> bool {
    let segment = input.duration();
    segment > 0 && tag_duration > segment as f64 / ffmpeg::ffi::AV_TIME_BASE as f64 + 0.5
}

/// The rhythm of frame intervals, to spot a hole at the very end.
#[derive(Clone, Debug, Default)]
pub(super) struct Cadence {
    /// The most recent intervals (ticks), at most [`Cadence::TAIL`].
    tail: std::collections::VecDeque<i64>,
    /// The interval all earlier ones had (within 5 %), if they all agreed.
    base: Option<i64>,
    regular: bool,
    earlier: u64,
}

impl Cadence {
    /// How many final intervals may show a hole: a B-frame reorder window.
    const TAIL: usize = 4;

    pub(super) fn push(&mut self, interval: i64) {
        self.tail.push_back(interval);
        if self.tail.len() > Self::TAIL
            && let Some(old) = self.tail.pop_front()
        {
            match self.base {
                None => {
                    self.base = Some(old);
                    self.regular = true;
                }
                Some(b) if (old - b).abs() <= (b / 20).max(1) => {}
                Some(_) => self.regular = false,
            }
            self.earlier += 1;
        }
    }

    /// (the gap, the regular interval) when at least 8 earlier intervals were
    /// regular and one of the last ones is 1.5 times longer.
    pub(super) fn tail_gap(&self) -> Option<(i64, i64)> {
        let b = self.base?;
        if !self.regular || self.earlier < 8 {
            return None;
        }
        self.tail
            .iter()
            .copied()
            .find(|&d| 2 * d >= 3 * b)
            .map(|d| (d, b))
    }
}

/// True for a packet an edit list marks as decoded but not shown.
pub(super) fn discarded(p: &ffmpeg::Packet) -> bool {
    use ffmpeg::packet::Ref;
    // SAFETY: reads a field of the AVPacket that `p` owns and keeps alive.
    // (ffmpeg-next's `flags()` drops the DISCARD bit it does not know.)
    unsafe { (*p.as_ptr()).flags & ffmpeg::ffi::AV_PKT_FLAG_DISCARD != 0 }
}
/// A stream's tag, `None` when absent or not UTF-8. ffmpeg-next's
/// `metadata().get()` makes a `&str` of the tag's bytes without checking
/// them, and a file's tags are whatever bytes it holds: found by fuzzing
/// (`tests/data/fuzz/video/`), a corrupt Matroska tag then broke `str`'s
/// invariants inside `parse_hms`.
fn stream_tag(stream: &ffmpeg::Stream, key: &str) -> Option<String> {
    let key = std::ffi::CString::new(key).ok()?;
    // SAFETY: the stream's dictionary is owned by the open input; the
    // entry's value is a NUL-terminated C string that lives as long.
    unsafe {
        let dict = (*stream.as_ptr()).metadata;
        let e = ffmpeg::ffi::av_dict_get(dict, key.as_ptr(), std::ptr::null(), 0);
        if e.is_null() || (*e).value.is_null() {
            return None;
        }
        std::ffi::CStr::from_ptr((*e).value)
            .to_str()
            .ok()
            .map(str::to_owned)
    }
}

/// "HH:MM:SS.fff…" → seconds.
pub(super) fn parse_hms(s: &str) -> Option<f64> {
    let mut parts = s.trim().split(':');
    let h: f64 = parts.next()?.parse().ok()?;
    let m: f64 = parts.next()?.parse().ok()?;
    let sec: f64 = parts.next()?.parse().ok()?;
    (parts.next().is_none() && h >= 0.0 && m >= 0.0 && sec >= 0.0)
        .then_some(h * 3600.0 + m * 60.0 + sec)
}

/// `(declared end, actual length)` in bytes when a Matroska/WebM file is
/// shorter than its Segment element says: an end in the middle of the file,
/// whatever the streams' tags (muxers that can seek back, FFmpeg's and
/// mkvmerge's, write the Segment's size; a live stream of unknown size is
/// not judged).
pub(super) fn matroska_short_file(path: &Path) -> Option<(u64, u64)> {
    use std::io::Read;
    let mut f = std::fs::File::open(path).ok()?;
    let actual = f.metadata().ok()?.len();
    let mut head = [0u8; 4096];
    let n = f.read(&mut head).ok()?;
    let head = &head[..n];
    let mut at = 0usize;
    // EBML header: ID 1A 45 DF A3, size, content.
    let (id, len) = ebml_id(head.get(at..)?)?;
    if id != 0x1A45_DFA3 {
        return None;
    }
    at += len;
    let (size, len) = ebml_size(head.get(at..)?)?;
    at += len + usize::try_from(size?).ok()?;
    // Segment: ID 18 53 80 67, size.
    let (id, len) = ebml_id(head.get(at..)?)?;
    if id != 0x1853_8067 {
        return None;
    }
    at += len;
    let (size, len) = ebml_size(head.get(at..)?)?;
    let declared = (at + len) as u64 + size?;
    (actual < declared).then_some((declared, actual))
}

/// An EBML element ID (with its length marker) and its length in bytes.
fn ebml_id(b: &[u8]) -> Option<(u32, usize)> {
    let first = *b.first()?;
    let len = first.leading_zeros() as usize + 1;
    if len > 4 {
        return None;
    }
    let id = b.get(..len)?.iter().fold(0u32, |a, &x| (a << 8) | x as u32);
    Some((id, len))
}

/// An EBML size (`None` inside when "unknown": all value bits set) and its
/// length in bytes.
fn ebml_size(b: &[u8]) -> Option<(Option<u64>, usize)> {
    let first = *b.first()?;
    let len = first.leading_zeros() as usize + 1;
    if len > 8 {
        return None;
    }
    let mask = if len == 8 { 0 } else { 0xFFu8 >> len };
    let mut v = (first & mask) as u64;
    for &x in b.get(1..len)? {
        v = (v << 8) | x as u64;
    }
    let unknown = v == (1u64 << (7 * len)) - 1;
    Some(((!unknown).then_some(v), len))
}

#[cfg(test)]
mod ebml_tests {
    use super::*;

    #[test]
    fn ebml_numbers() {
        assert_eq!(ebml_id(&[0x1A, 0x45, 0xDF, 0xA3]), Some((0x1A45DFA3, 4)));
        assert_eq!(ebml_size(&[0x81]), Some((Some(1), 1)));
        assert_eq!(ebml_size(&[0x40, 0x02]), Some((Some(2), 2)));
        assert_eq!(ebml_size(&[0xFF]), Some((None, 1)));
        assert_eq!(
            ebml_size(&[0x01, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF]),
            Some((None, 8))
        );
        assert_eq!(ebml_size(&[0x00]), None);
    }

    #[test]
    fn a_cut_matroska_file_is_short() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.mkv");
        // EBML header (4 bytes of content), then a Segment of 100 bytes.
        let mut bytes = vec![
            0x1A, 0x45, 0xDF, 0xA3, 0x84, 1, 2, 3, 4, 0x18, 0x53, 0x80, 0x67, 0xE4,
        ];
        bytes.extend(std::iter::repeat_n(0u8, 100));
        std::fs::write(&p, &bytes).unwrap();
        assert_eq!(matroska_short_file(&p), None);
        std::fs::write(&p, &bytes[..60]).unwrap();
        assert_eq!(matroska_short_file(&p), Some((114, 60)));
        std::fs::write(&p, b"not matroska").unwrap();
        assert_eq!(matroska_short_file(&p), None);
    }
}

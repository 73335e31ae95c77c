//! The video sink: libx264 / libx265 into MP4, Matroska or QuickTime, with
//! the input's timestamps kept exactly.

use super::pixels::{self, planar_format};
use super::tags::{self, PrimariesName, TransferName};
use super::{ffmpeg_path, init, rational_of, time_base_of};
use crate::colour::ycbcr::Signal;
use crate::io::frame::{Chroma, TimeBase, Timestamp, YuvPlanes, YuvPlanes8};
use crate::io::{FrameSink, IoError, OutputFormat, OutputFrame, OutputPixels, SinkSummary, atomic};
use ffmpeg_next as ffmpeg;
use ffmpeg_next::{Dictionary, Rational, codec, encoder, format, frame};
use std::collections::{HashMap, VecDeque};
use std::path::{Path, PathBuf};

mod concat;
mod encode;
mod options;
mod picture;
mod timebase;

pub use concat::{ConcatSummary, concat_segments};
use options::SUPPORTED_CONTAINERS;
pub use options::{Container, MasteringDisplayOptions, OutputSignal, VideoCodec, VideoSinkOptions};

use super::remux::{Passthrough, StreamPlan};
#[allow(unused_imports)] // named by the docs of `Container`
pub use timebase::MP4_MAX_TIMESCALE;
#[cfg(test)]
use timebase::mp4_track_base;
use timebase::reduce;

/// The encoder and muxer, once the first frames have fixed the time base.
struct EncState {
    encoder: encoder::video::Encoder,
    /// Encoder time base = the input frames' time base.
    time_base: TimeBase,
    enc_rational: Rational,
    stream_rational: Rational,
    stream_base: TimeBase,
}

/// A frame held back until the next one fixes the time base and frame rate.
struct Held {
    picture: frame::Video,
    index: u64,
}

/// An open output file (temporary name until finished).
struct Open {
    octx: format::context::Output,
    enc: Option<EncState>,
    held: Option<Held>,
    /// pts → duration of frames sent, for the packets still to come.
    durations: HashMap<i64, i64>,
    /// Packets waiting for their frame's duration (known once the next
    /// frame arrives), in the encoder's output order.
    queue: VecDeque<ffmpeg::Packet>,
    last_ticks: Option<i64>,
    last_interval: Option<i64>,
    time_base: Option<TimeBase>,
    /// The input's other streams, once the header is written.
    pass: Option<Passthrough>,
}

/// Writes frames into a video file (see the [module docs](super)).
pub struct VideoSink {
    path: PathBuf,
    temp: PathBuf,
    container: Container,
    opts: VideoSinkOptions,
    signal: Signal,
    width: usize,
    height: usize,
    frame_rate_hint: Option<(i64, i64)>,
    open: Option<Open>,
    frames: u64,
    rounded: u64,
    max_rounding: f64,
    /// What of the input goes through besides the video (and the shift of
    /// every timestamp), when the input is a video file.
    plan: Option<StreamPlan>,
    /// Container tags to write (the tool and its settings).
    tags: Vec<(String, String)>,
    /// The plan's shift in the video's time base (ticks), once known.
    video_shift: i64,
    /// Measured content light level of the frames written (max over frames
    /// of the brightest pixel's largest channel, of the frame averages), cd/m².
    light: Option<(f64, f64)>,
    /// The shift of every timestamp without a stream plan (a split run's
    /// segment gets the whole run's, so the segments join in place).
    shift: Option<Timestamp>,
    /// The last picture sent, for the next frame to write into when the
    /// encoder kept no reference to its buffers ([`Self::picture`]).
    spare: Option<frame::Video>,
}

impl VideoSink {
    /// Creates the sink for `width × height` frames, writing to a temporary
    /// file next to `path` (renamed to `path` by `finish`). The container
    /// comes from the extension.
    pub fn create(
        path: &Path,
        width: usize,
        height: usize,
        opts: &VideoSinkOptions,
    ) -> Result<Self, IoError> {
        init();
        let bad = |field: &'static str, reason: String| IoError::Attribute {
            path: path.to_path_buf(),
            field,
            reason,
        };
        let container = Container::from_path(path).ok_or_else(|| IoError::Unsupported {
            path: path.to_path_buf(),
            what: "video container",
            found: path
                .extension()
                .map(|e| format!(".{}", e.to_string_lossy()))
                .unwrap_or_else(|| "(no extension)".into()),
            supported: SUPPORTED_CONTAINERS,
        })?;
        if width == 0
            || height == 0
            || !width.is_multiple_of(2)
            || !height.is_multiple_of(2)
            || width > 16384
            || height > 16384
        {
            return Err(bad(
                "size",
                format!("{width}×{height}: 4:2:0 video needs even sizes from 2 to 16384"),
            ));
        }
        if opts.bits != 8 && opts.bits != 10 {
            return Err(bad("bits", format!("{} (supported: 8, 10)", opts.bits)));
        }
        if !(opts.crf >= 0.0 && opts.crf <= 51.0) {
            return Err(bad("crf", format!("{} (supported: 0 to 51)", opts.crf)));
        }
        if opts.preset.is_empty() || !opts.preset.chars().all(|c| c.is_ascii_alphanumeric()) {
            return Err(bad(
                "preset",
                format!("'{}' (ultrafast … veryslow, placebo)", opts.preset),
            ));
        }
        let s = &opts.signal;
        if !(s.hlg_peak > 0.0
            && s.hlg_peak.is_finite()
            && s.sdr_white > 0.0
            && s.sdr_white.is_finite())
        {
            return Err(bad(
                "signal",
                "hlg_peak and sdr_white must be positive cd/m²".into(),
            ));
        }
        let hdr10 =
            opts.mastering_display.is_some() || opts.max_cll.is_some() || opts.max_fall.is_some();
        if hdr10 && opts.codec == VideoCodec::Libx264 {
            return Err(bad(
                "mastering_display",
                "HDR10 metadata is written with libx265 (SEI and container) or prores (container)"
                    .into(),
            ));
        }
        if opts.max_cll.is_some() != opts.max_fall.is_some() {
            return Err(bad("max_cll", "max_cll and max_fall go together".into()));
        }
        if let Some(m) = &opts.mastering_display
            && !(m.min_luminance >= 0.0
                && m.max_luminance > m.min_luminance
                && m.max_luminance <= 10_000.0)
        {
            return Err(bad(
                "mastering_display",
                "need 0 ≤ min_luminance < max_luminance ≤ 10000 cd/m²".into(),
            ));
        }
        // The encoder must exist and take the pixel format before any file is made.
        let codec =
            encoder::find_by_name(opts.codec.encoder_name()).ok_or_else(|| IoError::Encode {
                path: path.to_path_buf(),
                frame: None,
                reason: format!(
                    "this FFmpeg build has no {} encoder",
                    opts.codec.encoder_name()
                ),
            })?;
        if opts.codec == VideoCodec::Prores && opts.bits != 10 {
            return Err(bad("bits", "ProRes 422 HQ is written with 10 bits".into()));
        }
        if opts.codec == VideoCodec::Prores && container == Container::Mp4 {
            return Err(bad(
                "codec",
                "ProRes goes into .mov or .mkv, not MP4".into(),
            ));
        }
        let pix = planar_format(opts.codec.chroma(), opts.bits);
        if let Ok(v) = codec.video()
            && let Some(mut fmts) = v.formats()
            && !fmts.any(|f| f == pix)
        {
            return Err(bad(
                "bits",
                format!(
                    "{} cannot encode {}-bit 4:2:0 in this build",
                    opts.codec.encoder_name(),
                    opts.bits
                ),
            ));
        }
        let temp = atomic::temp_path(path);
        let octx = format::output_as(ffmpeg_path(&temp)?, container.muxer())
            .map_err(|e| IoError::write(path, format!("cannot create {}: {e}", temp.display())))?;
        let signal = Signal {
            matrix: s.matrix,
            range: s.range,
            transfer: s.transfer.with_scale(s.hlg_peak, s.sdr_white),
            primaries: s.primaries.primaries(),
            bits: opts.bits,
        };
        Ok(VideoSink {
            path: path.to_path_buf(),
            temp,
            container,
            opts: opts.clone(),
            signal,
            width,
            height,
            frame_rate_hint: None,
            open: Some(Open {
                octx,
                enc: None,
                held: None,
                durations: HashMap::new(),
                queue: VecDeque::new(),
                last_ticks: None,
                last_interval: None,
                time_base: None,
                pass: None,
            }),
            frames: 0,
            spare: None,
            rounded: 0,
            max_rounding: 0.0,
            plan: None,
            tags: Vec::new(),
            video_shift: 0,
            light: None,
            shift: None,
        })
    }

    /// The nominal frame rate (frames per second, `num/den`) to write as
    /// the stream's average rate and give the encoder's rate control. Without
    /// it, the first two frames' interval is used. Timestamps are not
    /// affected. Takes effect if called before the second frame.
    pub fn set_frame_rate_hint(&mut self, num: i64, den: i64) {
        if num > 0 && den > 0 {
            self.frame_rate_hint = Some((num, den));
        }
    }

    /// Carries the input's other streams, chapters and metadata into the
    /// output as `plan` says, and shifts every timestamp by its `shift`.
    /// Takes effect if called before the first frame.
    pub fn set_streams(&mut self, plan: StreamPlan) {
        self.plan = Some(plan);
    }

    /// Container tags to write (for example `comment`; libavformat writes
    /// its own `encoder` tag over any given here).
    /// Shifts every timestamp by `shift` (rounded down to a tick), as a
    /// stream plan's shift would, without carrying other streams.
    pub fn set_shift(&mut self, shift: Timestamp) {
        self.shift = Some(shift);
    }

    pub fn set_tags(&mut self, tags: Vec<(String, String)>) {
        self.tags = tags;
    }

    /// The signal of the Y'CbCr planes this sink takes (and tags).
    pub fn signal(&self) -> Signal {
        self.signal
    }

    /// The chroma subsampling of the planes this sink takes.
    pub fn chroma(&self) -> Chroma {
        self.opts.codec.chroma()
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The container.
    pub fn container(&self) -> Container {
        self.container
    }

    /// How many timestamps the container could not store exactly (Matroska
    /// keeps milliseconds), and the largest rounding in seconds.
    pub fn rounded_timestamps(&self) -> (u64, f64) {
        (self.rounded, self.max_rounding)
    }

    fn encode_err(&self, frame: Option<u64>, reason: impl ToString) -> IoError {
        IoError::Encode {
            path: self.path.clone(),
            frame,
            reason: reason.to_string(),
        }
    }

    /// The content light level of the frames written so far (CTA-861.3
    /// MaxCLL, MaxFALL in cd/m², of the planes as written: chroma taken from
    /// the sample above-left, no filtering), when
    /// [`VideoSinkOptions::measure_light_level`] is set.
    pub fn light_level(&self) -> Option<(f64, f64)> {
        self.light
    }

    /// Encodes one frame (see [`FrameSink::write`]).
    fn encode(&mut self, frame: &OutputFrame) -> Result<(), IoError> {
        let (picture, light) = self.picture(frame)?;
        if let Some((max, avg)) = light {
            let (m, a) = self.light.get_or_insert((0.0, 0.0));
            *m = m.max(max);
            *a = a.max(avg);
        }
        let index = frame.index;
        let Some(open) = self.open.as_mut() else {
            return Err(self.encode_err(Some(index), "the sink is closed"));
        };
        let first = open.time_base.is_none();
        let tb = *open.time_base.get_or_insert(frame.pts.base);
        if first {
            self.video_shift = self
                .plan
                .as_ref()
                .map(|p| p.shift)
                .or(self.shift)
                .map(|s| super::remux::rescale_floor(s, tb))
                .unwrap_or(0);
        }
        let ticks = match frame.pts.rescale_exact(tb) {
            Some(t) => t.ticks - self.video_shift,
            None => {
                return Err(self.encode_err(
                    Some(index),
                    format!(
                        "timestamp {} s ({}/{}) is not exact in the stream's time base {}/{}",
                        frame.pts.seconds(),
                        frame.pts.base.num,
                        frame.pts.base.den,
                        tb.num,
                        tb.den
                    ),
                ));
            }
        };
        if let Some(prev) = open.last_ticks {
            if ticks <= prev {
                return Err(IoError::Timestamp {
                    path: self.path.clone(),
                    frame: index,
                    previous: Timestamp::new(prev, tb),
                    found: Timestamp::new(ticks, tb),
                });
            }
            open.durations.insert(prev, ticks - prev);
            open.last_interval = Some(ticks - prev);
        }
        let prev = open.last_ticks.replace(ticks);
        if open.enc.is_none() {
            match (open.held.take(), prev) {
                (None, _) => {
                    open.held = Some(Held { picture, index });
                    self.frames += 1;
                    return Ok(());
                }
                (Some(held), Some(p)) => {
                    self.start(tb, Some(ticks - p))?;
                    self.send(held.picture, p, held.index)?;
                }
                (Some(_), None) => {
                    return Err(self.encode_err(Some(index), "internal: held frame without time"));
                }
            }
        }
        self.send(picture, ticks, index)?;
        self.frames += 1;
        Ok(())
    }

    fn discard(&mut self) {
        self.open = None;
        let _ = std::fs::remove_file(&self.temp);
    }
}

impl FrameSink for VideoSink {
    fn format(&self) -> OutputFormat {
        self.opts.format()
    }

    /// Encodes one frame. Its timestamp is kept exactly: the first frame's
    /// time base becomes the encoder's, and every later timestamp must be
    /// exactly representable in it and later than the previous one.
    fn write(&mut self, frame: OutputFrame) -> Result<(), IoError> {
        self.encode(&frame)
    }

    /// The encoder has its own copy of the pixels ([`Self::picture`]), so
    /// the frame's planes go back to the pipeline.
    fn write_returning(&mut self, frame: OutputFrame) -> Result<Option<OutputPixels>, IoError> {
        self.encode(&frame)?;
        Ok(Some(frame.pixels))
    }

    /// Completes the file and renames it to the final path. With no frame
    /// written there is nothing to complete: an error, and no file.
    fn finish(mut self: Box<Self>) -> Result<SinkSummary, IoError> {
        if self.frames == 0 {
            self.discard();
            return Err(self.encode_err(None, "no frame was written"));
        }
        let path = self.path.clone();
        match self.close(&path, true) {
            Ok(s) => Ok(s),
            Err(e) => {
                // Never leave a broken file at the final path.
                let partial = atomic::partial_path(&path);
                if path.exists() {
                    let _ = std::fs::rename(&path, &partial);
                } else if self.temp.exists() {
                    let _ = std::fs::rename(&self.temp, &partial);
                }
                Err(e)
            }
        }
    }

    /// Completes what was written (encoder flushed, trailer written) and keeps
    /// it as `NAME.partial.EXT`. With no frame written, no file is kept.
    fn abort(mut self: Box<Self>) -> Result<SinkSummary, IoError> {
        let partial = atomic::partial_path(&self.path);
        if self.frames == 0 {
            self.discard();
            return Ok(SinkSummary {
                path: partial,
                frames: 0,
            });
        }
        self.close(&partial, false)
    }
}

impl Drop for VideoSink {
    /// Dropped without `finish` or `abort` (an error path, a panic): what
    /// was written is kept as a partial file, never at the final path.
    fn drop(&mut self) {
        if self.open.is_none() {
            return;
        }
        if self.frames == 0 {
            self.discard();
            return;
        }
        let partial = atomic::partial_path(&self.path);
        tracing::warn!(
            "{}: sink dropped unfinished; keeping {}",
            self.path.display(),
            partial.display()
        );
        if let Err(e) = self.close(&partial, false) {
            tracing::warn!("{e}");
        }
    }
}

use ffmpeg::Rescale;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::ycbcr::YuvRange;

    #[test]
    fn mp4_track_base_caps_fine_time_bases() {
        let tb = |n, d| TimeBase::new(n, d).unwrap();
        // Coarse enough: unchanged.
        assert_eq!(mp4_track_base(tb(1, 600)), tb(1, 600));
        assert_eq!(mp4_track_base(tb(1, 10_000_000)), tb(1, 10_000_000));
        assert_eq!(mp4_track_base(tb(1001, 30_000)), tb(1001, 30_000));
        // Nanoseconds: the largest divisor of 10⁹ under the cap.
        assert_eq!(mp4_track_base(tb(1, 1_000_000_000)), tb(1, 10_000_000));
        // 2·3·10⁷: divided by its smallest factor ≥ 6.
        assert_eq!(mp4_track_base(tb(1, 60_000_000)), tb(1, 10_000_000));
        // A prime denominator has no divisor under the cap: 1/10⁷.
        assert_eq!(mp4_track_base(tb(1, 1_000_000_007)), tb(1, 10_000_000));
        // Not a whole number of ticks per second: 1/10⁷.
        assert_eq!(mp4_track_base(tb(7, 1_000_000_000)), tb(1, 10_000_000));
    }

    #[test]
    fn options_from_yaml() {
        let o: VideoSinkOptions = serde_saphyr::from_str(
            "codec: hevc\ncrf: 20\npreset: slow\nbits: 10\nsignal:\n  transfer: pq\n  primaries: bt2020\n  matrix: bt2020-ncl\nmax_cll: 1000\nmax_fall: 400\n",
        )
        .unwrap();
        assert_eq!(o.codec, VideoCodec::Libx265);
        assert_eq!(o.bits, 10);
        assert_eq!(o.signal.transfer, TransferName::Pq);
        assert_eq!(o.signal.range, YuvRange::Limited);
        assert_eq!(o.max_cll, Some(1000));
        assert!(serde_saphyr::from_str::<VideoSinkOptions>("crf: 18\nprest: fast\n").is_err());
        assert_eq!(
            serde_saphyr::from_str::<VideoSinkOptions>("{}").unwrap(),
            VideoSinkOptions::default()
        );
    }

    #[test]
    fn containers() {
        assert_eq!(
            Container::from_path(Path::new("a/b.MP4")),
            Some(Container::Mp4)
        );
        assert_eq!(
            Container::from_path(Path::new("b.mkv")),
            Some(Container::Matroska)
        );
        assert_eq!(
            Container::from_path(Path::new("b.mov")),
            Some(Container::Mov)
        );
        assert_eq!(Container::from_path(Path::new("b.avi")), None);
        assert_eq!(reduce(15360, 640), (24, 1));
    }
}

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

    /// The frame's pixels as an `AVFrame` of the encoder's format, and its
    /// light level (largest, average of the pixels' largest channel) when measured.
    fn picture(&mut self, f: &OutputFrame) -> Result<(frame::Video, Option<(f64, f64)>), IoError> {
        let (w, h) = (self.width, self.height);
        let spare = self.spare.take();
        let err = |reason: String| self.encode_err(Some(f.index), reason);
        if f.width != w || f.height != h {
            return Err(err(format!(
                "frame is {}×{}, the video {w}×{h}",
                f.width, f.height
            )));
        }
        let planes = match &f.pixels {
            OutputPixels::Yuv(p) => {
                self.check_planes(p).map_err(&err)?;
                std::borrow::Cow::Borrowed(p)
            }
            OutputPixels::Yuv8(p) => return self.picture8(p, spare).map_err(err),
            OutputPixels::Rgb8(rgb) => {
                if rgb.len() != w * h {
                    return Err(err(format!("{} pixels, {} expected", rgb.len(), w * h)));
                }
                std::borrow::Cow::Owned(rgb_to_planes(self.signal, self.chroma(), w, h, |i| {
                    rgb[i].map(|v| v as f64 / 255.0)
                }))
            }
            OutputPixels::Rgb16(rgb) => {
                if rgb.len() != w * h {
                    return Err(err(format!("{} pixels, {} expected", rgb.len(), w * h)));
                }
                std::borrow::Cow::Owned(rgb_to_planes(self.signal, self.chroma(), w, h, |i| {
                    rgb[i].map(|v| v as f64 / 65535.0)
                }))
            }
            OutputPixels::Linear(_) => {
                return Err(err("the video sink takes Y'CbCr planes or encoded RGB (Rgb8/Rgb16), not linear light".into()));
            }
        };
        let chroma = self.chroma();
        let mut pic = self.new_picture(spare).map_err(&err)?;
        let two = self.opts.bits > 8;
        let (cw, ch) = chroma.plane_size(w, h);
        let max = ((1u32 << self.opts.bits) - 1) as u16;
        pixels::write_plane(&mut pic, 0, &planes.y, w, h, two, max).map_err(&err)?;
        pixels::write_plane(&mut pic, 1, &planes.u, cw, ch, two, max).map_err(&err)?;
        pixels::write_plane(&mut pic, 2, &planes.v, cw, ch, two, max).map_err(&err)?;
        self.tag(&mut pic);
        let light = self.opts.measure_light_level.then(|| light_level(&planes));
        Ok((pic, light))
    }

    /// [`Self::picture`] of 8-bit planes: their rows copied as they are.
    fn picture8(
        &self,
        p: &YuvPlanes8,
        spare: Option<frame::Video>,
    ) -> Result<(frame::Video, Option<(f64, f64)>), String> {
        let sizes = [p.y.len(), p.u.len(), p.v.len()];
        self.check_layout(&p.signal, p.chroma, p.width, p.height, sizes)?;
        let (w, h) = (self.width, self.height);
        let mut pic = self.new_picture(spare)?;
        let (cw, ch) = self.chroma().plane_size(w, h);
        pixels::copy_plane8(&mut pic, 0, &p.y, w, h)?;
        pixels::copy_plane8(&mut pic, 1, &p.u, cw, ch)?;
        pixels::copy_plane8(&mut pic, 2, &p.v, cw, ch)?;
        self.tag(&mut pic);
        // Measured on 16-bit planes (a sink that measures writes HDR, never
        // 8-bit planes; this keeps it right if one did).
        let light = self
            .opts
            .measure_light_level
            .then(|| light_level(&p.widen()));
        Ok((pic, light))
    }

    /// The picture the next frame is written into: `spare` when it can be
    /// reused ([`reusable`]), else a new one.
    fn new_picture(&self, spare: Option<frame::Video>) -> Result<frame::Video, String> {
        let fmt = planar_format(self.chroma(), self.opts.bits);
        let (w, h) = (self.width, self.height);
        let pic = spare
            .filter(|p| reusable(p, fmt, w, h))
            .unwrap_or_else(|| frame::Video::new(fmt, w as u32, h as u32));
        if pic.planes() < 3 {
            return Err("cannot allocate the picture".into());
        }
        Ok(pic)
    }

    /// The colour tags of the sink's signal on `pic`.
    fn tag(&self, pic: &mut frame::Video) {
        pic.set_color_primaries(self.opts.signal.primaries.to_ffmpeg());
        pic.set_color_transfer_characteristic(self.opts.signal.transfer.to_ffmpeg());
        pic.set_color_space(tags::matrix_to_ffmpeg(self.signal.matrix));
        pic.set_color_range(tags::range_to_ffmpeg(self.signal.range));
    }

    fn check_planes(&self, p: &YuvPlanes) -> Result<(), String> {
        let sizes = [p.y.len(), p.u.len(), p.v.len()];
        self.check_layout(&p.signal, p.chroma, p.width, p.height, sizes)
    }

    /// Planes of `s`, `chroma`, `width × height` and `sizes` samples (Y,
    /// Cb, Cr) are what this sink writes, with the signal it tags.
    fn check_layout(
        &self,
        s: &Signal,
        chroma: Chroma,
        width: usize,
        height: usize,
        sizes: [usize; 3],
    ) -> Result<(), String> {
        let want = &self.signal;
        if chroma != self.chroma() {
            return Err(format!(
                "planes are {:?}; the sink writes {:?}",
                chroma,
                self.chroma()
            ));
        }
        if width != self.width || height != self.height {
            return Err(format!(
                "planes are {}×{}, the video {}×{}",
                width, height, self.width, self.height
            ));
        }
        if s.bits != want.bits
            || s.matrix != want.matrix
            || s.range != want.range
            || TransferName::of(s.transfer) != TransferName::of(want.transfer)
            || !s.primaries.approx_eq(&want.primaries)
        {
            return Err(format!(
                "planes are {}-bit {} {:?} {} {}, the sink writes {}-bit {} {:?} {} {} (its tags would be wrong)",
                s.bits,
                tags::matrix_label(s.matrix),
                s.range,
                tags::transfer_label(s.transfer),
                PrimariesName::of(&s.primaries)
                    .map(|n| n.label())
                    .unwrap_or("custom primaries"),
                want.bits,
                tags::matrix_label(want.matrix),
                want.range,
                tags::transfer_label(want.transfer),
                self.opts.signal.primaries.label(),
            ));
        }
        let (cw, ch) = self.chroma().plane_size(width, height);
        if sizes != [width * height, cw * ch, cw * ch] {
            return Err("plane sizes do not match the picture size".into());
        }
        Ok(())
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

/// Whether `p` can take the next frame's samples in place: a picture of
/// `fmt` and `w × h` whose buffers nobody else references any more (an
/// encoder that copies its input, as libx264 does, lets go of them in
/// `send_frame`; one that keeps a reference does not, and then the next
/// frame gets buffers of its own). Reusing them spares an allocation of
/// 3 MB a 1080p frame and the page faults of its first write.
fn reusable(p: &frame::Video, fmt: ffmpeg::format::Pixel, w: usize, h: usize) -> bool {
    // SAFETY: `p` wraps a valid AVFrame; `av_frame_is_writable` only reads
    // its buffers' reference counts.
    p.format() == fmt
        && p.width() as usize == w
        && p.height() as usize == h
        && unsafe { ffmpeg::ffi::av_frame_is_writable(p.as_ptr() as *mut _) } > 0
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

/// The light level of one frame of planes: (largest, average) over pixels of
/// the largest of R, G, B in cd/m² (CTA-861.3's definitions of MaxCLL and
/// FALL), with the signal's exact decode.
fn light_level(p: &YuvPlanes) -> (f64, f64) {
    let (sx, sy) = p.chroma.shifts();
    let (cw, _) = p.chroma.plane_size(p.width, p.height);
    let (mut max, mut sum) = (0.0f64, 0.0f64);
    for y in 0..p.height {
        for x in 0..p.width {
            let c = (y >> sy) * cw + (x >> sx);
            let rgb = p.signal.decode([p.y[y * p.width + x], p.u[c], p.v[c]]);
            let m = rgb[0].max(rgb[1]).max(rgb[2]).max(0.0);
            let m = if m.is_finite() { m } else { 0.0 };
            max = max.max(m);
            sum += m;
        }
    }
    (max, sum / (p.width * p.height).max(1) as f64)
}

/// Encoded R'G'B' in [0, 1] → 4:2:0 planes: the exact reference matrix per
/// pixel, chroma averaged over each 2×2 block, then quantised.
fn rgb_to_planes(
    signal: Signal,
    chroma: Chroma,
    w: usize,
    h: usize,
    rgb: impl Fn(usize) -> [f64; 3],
) -> YuvPlanes {
    let (y, u, v) = crate::colour::ycbcr::rgb_to_planes(
        w,
        h,
        signal.matrix,
        signal.range,
        signal.bits,
        chroma.shifts(),
        rgb,
    );
    YuvPlanes {
        signal,
        chroma,
        width: w,
        height: h,
        y: y.into(),
        u: u.into(),
        v: v.into(),
    }
}

use ffmpeg::Rescale;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::ycbcr::{YuvMatrix, YuvRange};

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
    fn rgb_conversion_uses_the_reference_matrix() {
        let signal = Signal {
            matrix: YuvMatrix::Bt709,
            range: YuvRange::Limited,
            transfer: crate::colour::ycbcr::Transfer::Bt1886 { white: 100.0 },
            primaries: crate::colour::Primaries::BT709,
            bits: 8,
        };
        // Left half white, right half pure red, 4×2.
        let px = |i: usize| {
            if i % 4 < 2 {
                [1.0, 1.0, 1.0]
            } else {
                [1.0, 0.0, 0.0]
            }
        };
        let p = rgb_to_planes(signal, Chroma::Cs420, 4, 2, px);
        assert_eq!(&p.y[..2], &[235, 235]);
        assert_eq!(p.u[0], 128);
        assert_eq!(p.v[0], 128);
        // BT.709 red: Y' 0.2126 → 16 + 219·0.2126 = 62.56 → 63; Cr +0.5 → 240.
        assert_eq!(p.y[2], 63);
        assert_eq!(p.v[1], 240);
        // Averaging a white and a red column gives the mean chroma.
        let mixed = rgb_to_planes(signal, Chroma::Cs420, 2, 2, |i| {
            if i % 2 == 0 {
                [1.0, 1.0, 1.0]
            } else {
                [1.0, 0.0, 0.0]
            }
        });
        assert_eq!(mixed.v[0], 184); // 128 + 224·0.25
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

    /// A picture is written in place only while nobody else holds its
    /// buffers, and only for the size and format it was made for.
    #[test]
    fn a_picture_is_reused_only_when_nobody_else_holds_it() {
        init();
        let fmt = planar_format(Chroma::Cs420, 8);
        let p = frame::Video::new(fmt, 16, 8);
        assert!(reusable(&p, fmt, 16, 8));
        assert!(!reusable(&p, fmt, 16, 10), "another size");
        assert!(
            !reusable(&p, planar_format(Chroma::Cs420, 10), 16, 8),
            "another format"
        );
        // A second reference to the buffers (as an encoder that keeps its
        // input holds one) makes it read-only until it goes.
        // SAFETY: `p` is a valid frame; `av_frame_clone` returns a new one
        // referencing its buffers (checked non-null), owned by the wrapper.
        let held = unsafe { ffmpeg::ffi::av_frame_clone(p.as_ptr()) };
        assert!(!held.is_null());
        let held = unsafe { frame::Video::wrap(held) };
        assert!(!reusable(&p, fmt, 16, 8), "reused while referenced");
        drop(held);
        assert!(reusable(&p, fmt, 16, 8));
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

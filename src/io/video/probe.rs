//! Reading back what a video file holds, for tests and checks: the colour
//! tags of its video stream and the timestamps of every decoded frame.

use super::tags::{self, Hdr10Metadata};
use super::{ffmpeg_path, init, time_base_of};
use crate::io::IoError;
use crate::io::frame::{TimeBase, Timestamp};
use ffmpeg_next as ffmpeg;
use ffmpeg_next::{codec, color, format, frame, media};
use std::path::{Path, PathBuf};

/// Colour tags by FFmpeg's names ("bt2020", "smpte2084", "bt2020nc", "tv"),
/// "unspecified" where unset.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ColourTags {
    pub primaries: String,
    pub transfer: String,
    pub matrix: String,
    pub range: String,
}

impl ColourTags {
    fn of(
        s: color::Space,
        r: color::Range,
        t: color::TransferCharacteristic,
        p: color::Primaries,
    ) -> Self {
        ColourTags {
            primaries: tags::name_or_unspecified(p.name()),
            transfer: tags::name_or_unspecified(t.name()),
            matrix: tags::name_or_unspecified(s.name()),
            range: tags::name_or_unspecified(r.name()),
        }
    }
}

/// What [`probe`] found.
#[derive(Clone, Debug)]
pub struct ProbeReport {
    pub path: PathBuf,
    /// FFmpeg's demuxer name ("mov,mp4,m4a,3gp,3g2,mj2", "matroska,webm").
    pub container: String,
    /// Codec name ("hevc", "h264").
    pub codec: String,
    pub width: u32,
    pub height: u32,
    /// Pixel format of the decoded frames ("yuv420p10le").
    pub pixel_format: String,
    /// The video stream's time base (every `pts` is in it).
    pub time_base: TimeBase,
    /// The stream's average frame rate (num, den), when set.
    pub avg_frame_rate: Option<(i64, i64)>,
    /// Frame count from the container header, when it has one.
    pub nb_frames: Option<u64>,
    /// The stream's duration from the container, in `time_base` ticks, when
    /// it has one (MP4/MOV: end of the last frame minus the first timestamp).
    pub duration: Option<i64>,
    /// Tags on the stream (container and codec parameters).
    pub stream_tags: ColourTags,
    /// Tags on the first decoded frame.
    pub frame_tags: Option<ColourTags>,
    /// HDR10 metadata from the stream and the first frame.
    pub hdr10: Hdr10Metadata,
    /// Number of frames decoded.
    pub frames: u64,
    /// Best-effort timestamp of every decoded frame, in output order.
    pub pts: Vec<Timestamp>,
    /// Packet duration of every decoded frame, in time-base ticks (0 if unset).
    pub durations: Vec<i64>,
    /// Decoder or demuxer errors met on the way (decoding went on).
    pub errors: Vec<String>,
}

impl ProbeReport {
    /// The frame timestamps in seconds.
    pub fn seconds(&self) -> Vec<f64> {
        self.pts.iter().map(Timestamp::seconds).collect()
    }
}

/// Decodes the best video stream of `path` and reports its tags and every
/// frame's timestamp. Damaged data is listed in `errors`, not fatal.
pub fn probe(path: &Path) -> Result<ProbeReport, IoError> {
    init();
    std::fs::File::open(path).map_err(|e| IoError::open(path, e))?;
    let decode_err = |reason: String| IoError::Decode {
        path: path.to_path_buf(),
        format: "video",
        reason,
    };
    let mut input = format::input(ffmpeg_path(path)?)
        .map_err(|e| decode_err(format!("FFmpeg cannot read it: {e}")))?;
    let stream = input
        .streams()
        .best(media::Type::Video)
        .ok_or_else(|| decode_err("no video stream".into()))?;
    let index = stream.index();
    let time_base =
        time_base_of(stream.time_base()).ok_or_else(|| decode_err("invalid time base".into()))?;
    let avg = stream.avg_frame_rate();
    let avg_frame_rate = (avg.numerator() > 0 && avg.denominator() > 0)
        .then(|| (avg.numerator() as i64, avg.denominator() as i64));
    let nb_frames = u64::try_from(stream.frames()).ok().filter(|&n| n > 0);
    let duration = (stream.duration() > 0).then(|| stream.duration());
    let hdr10 = Hdr10Metadata::of_stream(&stream);
    let ctx = codec::context::Context::from_parameters(stream.parameters())
        .map_err(|e| decode_err(format!("cannot set up a decoder: {e}")))?;
    let mut decoder = ctx
        .decoder()
        .video()
        .map_err(|e| decode_err(format!("no decoder: {e}")))?;
    let codec = decoder
        .codec()
        .map(|c| c.name().to_owned())
        .unwrap_or_default();
    let (sp, rg, trc, pr) = tags::context_colour_tags(&decoder);
    let stream_tags = ColourTags::of(sp, rg, trc, pr);
    let mut report = ProbeReport {
        path: path.to_path_buf(),
        container: input.format().name().to_owned(),
        codec,
        width: decoder.width(),
        height: decoder.height(),
        pixel_format: String::new(),
        time_base,
        avg_frame_rate,
        nb_frames,
        duration,
        stream_tags,
        frame_tags: None,
        hdr10,
        frames: 0,
        pts: Vec::new(),
        durations: Vec::new(),
        errors: Vec::new(),
    };
    let mut picture = frame::Video::empty();
    let mut drain = |decoder: &mut ffmpeg::decoder::Video, report: &mut ProbeReport| loop {
        match decoder.receive_frame(&mut picture) {
            Ok(()) => {
                if report.frames == 0 {
                    report.pixel_format = picture
                        .format()
                        .descriptor()
                        .map(|d| d.name())
                        .unwrap_or("?")
                        .to_owned();
                    let (sp, rg, trc, pr) = tags::frame_colour_tags(&picture);
                    report.frame_tags = Some(ColourTags::of(sp, rg, trc, pr));
                    let mut h = Hdr10Metadata::default();
                    if let Some(sd) =
                        picture.side_data(frame::side_data::Type::MasteringDisplayMetadata)
                    {
                        h.mastering = tags::parse_mastering_display(sd.data());
                    }
                    if let Some(sd) = picture.side_data(frame::side_data::Type::ContentLightLevel)
                        && let Some((c, f)) = tags::parse_content_light(sd.data())
                    {
                        h.max_cll = Some(c);
                        h.max_fall = Some(f);
                    }
                    report.hdr10.merge(h);
                }
                if picture.is_corrupt() || picture.has_decode_errors() {
                    report
                        .errors
                        .push(format!("frame {}: decoded with errors", report.frames));
                }
                report.frames += 1;
                match picture.timestamp() {
                    Some(t) => report.pts.push(Timestamp::new(t, time_base)),
                    None => report
                        .errors
                        .push(format!("frame {}: no timestamp", report.frames - 1)),
                }
                report.durations.push(picture.packet().duration);
            }
            Err(ffmpeg::Error::Other { errno }) if errno == ffmpeg::error::EAGAIN => return,
            Err(ffmpeg::Error::Eof) => return,
            Err(e) => {
                report.errors.push(format!("decoder: {e}"));
                return;
            }
        }
    };
    let mut read_errors = 0;
    loop {
        let mut packet = ffmpeg::Packet::empty();
        match packet.read(&mut input) {
            Ok(()) => {
                if packet.stream() != index {
                    continue;
                }
                if let Err(e) = decoder.send_packet(&packet) {
                    report.errors.push(format!("packet rejected: {e}"));
                }
                drain(&mut decoder, &mut report);
            }
            Err(ffmpeg::Error::Eof) => break,
            Err(e) => {
                report.errors.push(format!("demuxer: {e}"));
                read_errors += 1;
                if e != ffmpeg::Error::InvalidData || read_errors > 1000 {
                    break;
                }
            }
        }
    }
    let _ = decoder.send_eof();
    drain(&mut decoder, &mut report);
    Ok(report)
}

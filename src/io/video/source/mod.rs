//! The video source: decodes one frame at a time, in presentation order.
//!
//! `decode` feeds the decoder and checks each picture, `complete` decides
//! whether the stream ended where the file says it should, `signal` turns
//! tags and pictures into the pipeline's signal and pixels.

mod complete;
mod decode;
mod seek;
mod signal;

#[cfg(test)]
use complete::parse_hms;
use complete::{Cadence, expected_end};
use signal::{pick, resolve_signal};

use super::pixels::{self, Layout, Scaler};
use super::tags::{self, Hdr10Metadata, PrimariesName, Tag, TransferName};
use super::{ffmpeg_path, init, time_base_of};
use crate::colour::ycbcr::{Signal, YuvMatrix, YuvRange};
use crate::io::frame::{Chroma, Frame, FramePixels, PixelSpace, TimeBase, Timestamp, YuvPlanes};
use crate::io::{FrameSource, IoError, SourceInfo};
use ffmpeg_next as ffmpeg;
use ffmpeg_next::{codec, color, decoder, format, frame, media};
use std::path::{Path, PathBuf};

/// What the source does with a frame or packet the decoder cannot decode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ErrorPolicy {
    /// Stop: deliver every good frame before the damage, then return an
    /// error naming the frame index (the default).
    #[default]
    Fail,
    /// Drop the damaged frames or packets with a warning, count them in
    /// [`VideoStats`], and go on.
    Skip,
}

/// Options of [`VideoSource`], as the pipeline's YAML gives them.
///
/// Every colour field overrides the stream's own tag; left out, the tag is
/// used, and a tag the stream does not set gets the documented default
/// (with a warning).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VideoSourceOptions {
    /// Y'CbCr matrix: `bt709`, `bt601` or `bt2020-ncl`. Default: the stream's
    /// tag; if unspecified, BT.2020nc for PQ/HLG or BT.2020 primaries,
    /// BT.709 for HD (width ≥ 1280 or height ≥ 720), BT.601 for SD.
    pub matrix: Option<YuvMatrix>,
    /// Code range: `limited` or `full`. Default: the stream's tag; if
    /// unspecified, full for the JPEG (`yuvj*`) and RGB pixel formats,
    /// limited otherwise.
    pub range: Option<YuvRange>,
    /// Transfer function: `pq`, `hlg`, `bt1886` (SDR BT.709/BT.601/BT.2020),
    /// `srgb` or `linear`. Default: the stream's tag; if unspecified, SDR
    /// BT.1886.
    pub transfer: Option<TransferName>,
    /// Primaries: `bt709`, `bt2020`, `p3-d65`, `bt601-625` or `bt601-525`.
    /// Default: the stream's tag; if unspecified, BT.2020 for PQ/HLG and
    /// BT.709 otherwise.
    pub primaries: Option<PrimariesName>,
    /// Nominal peak luminance (cd/m²) of the HLG display, which sets the
    /// BT.2100 OOTF. Default 1000.
    pub hlg_peak: f64,
    /// Luminance (cd/m²) of code white for SDR, sRGB and linear video.
    /// Default 100.
    pub sdr_white: f64,
    /// `fail` (default): a corrupt or truncated stream is an error after
    /// every good frame before it; `skip`: drop damaged frames and go on.
    pub on_error: ErrorPolicy,
    /// Accept a frame whose timestamp equals the previous frame's (it is
    /// delivered with that timestamp). Default false: an error.
    pub allow_duplicate_pts: bool,
    /// Decoder threads; 0 (the default): [`auto_decoder_threads`].
    pub threads: u32,
}

impl Default for VideoSourceOptions {
    fn default() -> Self {
        VideoSourceOptions {
            matrix: None,
            range: None,
            transfer: None,
            primaries: None,
            hlg_peak: crate::colour::ycbcr::Transfer::HLG_DEFAULT_PEAK,
            sdr_white: crate::colour::ycbcr::Transfer::SDR_DEFAULT_WHITE,
            on_error: ErrorPolicy::Fail,
            allow_duplicate_pts: false,
            threads: 0,
        }
    }
}

/// Decoder threads when the pipeline says `threads: 0`: a quarter of the
/// cores, at least one. The pipeline already spreads frames over the cores
/// (decoding runs beside the statistics and tone-mapping pools), and each
/// FFmpeg frame thread keeps its own frames: at 2160p HEVC, FFmpeg's own
/// choice (cores + 1) cost about 40 MiB of peak memory per thread over one,
/// for no speed on 2 cores (issue 13, docs/PERFORMANCE.md). Decoding is
/// about a sixth of a 2160p frame's CPU, so a quarter of the cores keeps
/// it from limiting larger machines.
pub fn auto_decoder_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    (cores / 4).max(1)
}

/// What a source has read so far, and what its container promised.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VideoStats {
    /// Frames delivered by `next_frame`.
    pub delivered: u64,
    /// Frames dropped as damaged (policy `skip`).
    pub skipped_frames: u64,
    /// Packets the decoder rejected (policy `skip`), or the demuxer could
    /// not read.
    pub skipped_packets: u64,
    /// Frame count from the container header, when it has one (MP4, MOV).
    pub expected_frames: Option<u64>,
    /// End of the stream (seconds) as the container states it, when known.
    pub expected_end: Option<f64>,
    /// True when reading stopped on an error, or (policy `skip`) the stream
    /// ended before what the container promised or the decoder lost frames.
    pub incomplete: bool,
    /// True once `next_frame` has returned `Ok(None)` or an error.
    pub finished: bool,
}

impl VideoStats {
    /// True when every frame the file holds was delivered: the stream was
    /// read to its end, nothing was skipped, and nothing was missing.
    pub fn complete(&self) -> bool {
        self.finished && !self.incomplete && self.skipped_frames == 0 && self.skipped_packets == 0
    }
}

/// Where the decoder loop stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// Packets are being fed.
    Reading,
    /// End of input (or a fatal error) sent to the decoder; draining.
    Draining,
    /// Nothing more will be delivered.
    Done,
}

/// How pictures become pixels, with what that needs.
enum Converter {
    Direct(Layout),
    Scaled {
        layout: Layout,
        scaler: Scaler,
        out: frame::Video,
    },
}

/// A video file decoded frame by frame (see the [module docs](super)).
pub struct VideoSource {
    path: PathBuf,
    info: SourceInfo,
    input: format::context::Input,
    stream_index: usize,
    decoder: decoder::Video,
    time_base: TimeBase,
    signal: Signal,
    hdr10: Hdr10Metadata,
    frame_rate: Option<(i64, i64)>,
    codec_id: codec::Id,
    width: u32,
    height: u32,
    pix_fmt: format::Pixel,
    converter: Converter,
    opts: VideoSourceOptions,
    phase: Phase,
    /// Why the stream stops early (policy `fail`), reported once the
    /// frames still inside the decoder have been delivered.
    deferred: Option<String>,
    decoded: frame::Video,
    /// The first frame, decoded while opening.
    peeked: Option<Frame>,
    last_pts: Option<Timestamp>,
    last_interval: Option<i64>,
    last_duration: i64,
    /// Packets of the stream read from the container.
    packets_read: u64,
    /// Packets the decoder took that should give a picture (not marked
    /// "discard" by an edit list).
    packets_sent: u64,
    interlaced: bool,
    cadence: Cadence,
    consecutive_errors: u32,
    stats: VideoStats,
    /// A Matroska file shorter than its Segment says (declared, actual bytes).
    short_file: Option<(u64, u64)>,
    /// The decoder marked the picture last accepted as a keyframe.
    last_key: bool,
}

/// The widest and tallest video picture accepted: 16384 samples (FFmpeg's
/// HEVC and AV1 levels stop at 8192 × 4320 and 16384 × 8704).
pub const MAX_VIDEO_DIMENSION: u32 = 16384;

/// The most pixels in one video picture: 2²⁶, as for image files
/// ([`MAX_EXR_PIXELS`](crate::io::exr::MAX_EXR_PIXELS)). The stream's
/// declared size is checked before any packet is decoded, and each decoded
/// picture's size again before it is converted.
pub const MAX_VIDEO_PIXELS: u64 = 1 << 26;

/// Why a `width`×`height` picture is refused, if it is.
fn oversized(width: u32, height: u32) -> Option<String> {
    (width > MAX_VIDEO_DIMENSION
        || height > MAX_VIDEO_DIMENSION
        || u64::from(width) * u64::from(height) > MAX_VIDEO_PIXELS)
        .then(|| {
            format!(
                "the video is {width}×{height}, larger than this reader accepts (at most \
                 {MAX_VIDEO_DIMENSION} per side, MAX_VIDEO_DIMENSION, and {MAX_VIDEO_PIXELS} \
                 pixels, MAX_VIDEO_PIXELS)"
            )
        })
}

/// Consecutive decoder errors after which even `skip` gives up.
const MAX_CONSECUTIVE_ERRORS: u32 = 64;

impl VideoSource {
    /// Opens `path` and decodes its first frame (so that the colour tags,
    /// pixel format and HDR10 side data are known and checked before the
    /// pipeline starts).
    pub fn open(path: &Path, opts: &VideoSourceOptions) -> Result<Self, IoError> {
        init();
        let p = path.to_path_buf();
        let attr = |field: &'static str, reason: String| IoError::Attribute {
            path: p.clone(),
            field,
            reason,
        };
        if !(opts.hlg_peak > 0.0 && opts.hlg_peak.is_finite()) {
            return Err(attr(
                "hlg_peak",
                format!("must be a positive number of cd/m², got {}", opts.hlg_peak),
            ));
        }
        if !(opts.sdr_white > 0.0 && opts.sdr_white.is_finite()) {
            return Err(attr(
                "sdr_white",
                format!("must be a positive number of cd/m², got {}", opts.sdr_white),
            ));
        }
        // A missing or unreadable file reports the OS error.
        std::fs::File::open(path).map_err(|e| IoError::open(path, e))?;
        let name = ffmpeg_path(path)?;
        let decode_err = |reason: String| IoError::Decode {
            path: p.clone(),
            format: "video",
            reason,
        };
        let input = format::input(name)
            .map_err(|e| decode_err(format!("FFmpeg cannot read it as a media file: {e}")))?;

        let stream = input.streams().best(media::Type::Video).ok_or_else(|| {
            let kinds: Vec<String> = input
                .streams()
                .map(|s| format!("{:?}", s.parameters().medium()).to_lowercase())
                .collect();
            decode_err(format!(
                "no video stream (container {}, streams: {})",
                input.format().name(),
                if kinds.is_empty() {
                    "none".into()
                } else {
                    kinds.join(", ")
                }
            ))
        })?;
        let stream_index = stream.index();
        let time_base = time_base_of(stream.time_base()).ok_or_else(|| {
            decode_err(format!(
                "the video stream has an invalid time base {}",
                stream.time_base()
            ))
        })?;
        let frame_rate = [stream.avg_frame_rate(), stream.rate()]
            .into_iter()
            .find(|r| r.numerator() > 0 && r.denominator() > 0)
            .map(|r| (r.numerator() as i64, r.denominator() as i64));
        let expected_frames = u64::try_from(stream.frames())
            .ok()
            .filter(|&n| n > 0)
            .or_else(|| complete::matroska_frame_count(&input, &stream));
        let expected_end = expected_end(&input, &stream, time_base);
        let hdr10 = Hdr10Metadata::of_stream(&stream);

        let mut ctx = codec::context::Context::from_parameters(stream.parameters())
            .map_err(|e| decode_err(format!("cannot set up a decoder: {e}")))?;
        ctx.set_threading(codec::threading::Config {
            kind: codec::threading::Type::Frame,
            count: match opts.threads {
                0 => auto_decoder_threads(),
                n => n as usize,
            },
            ..Default::default()
        });
        let codec_id = ctx.id();
        let decoder = ctx.decoder().video().map_err(|e| {
            decode_err(format!(
                "no decoder for codec {} in this FFmpeg build: {e}",
                codec_name(codec_id)
            ))
        })?;
        // A hostile header can declare a huge picture: refuse it before the
        // decoder allocates anything for it.
        if let Some(reason) = oversized(decoder.width(), decoder.height()) {
            return Err(IoError::Attribute {
                path: p.clone(),
                field: "width/height",
                reason,
            });
        }
        // The container's tags, before the bitstream can override them.
        let container_tags = tags::context_colour_tags(&decoder);

        let input_format = input.format().name().to_string();
        let mut src = VideoSource {
            path: p.clone(),
            info: SourceInfo::default(),
            input,
            stream_index,
            decoder,
            time_base,
            signal: Signal {
                matrix: YuvMatrix::Bt709,
                range: YuvRange::Limited,
                transfer: crate::colour::ycbcr::Transfer::Bt1886 {
                    white: opts.sdr_white,
                },
                primaries: crate::colour::Primaries::BT709,
                bits: 8,
            },
            hdr10,
            frame_rate,
            codec_id,
            width: 0,
            height: 0,
            pix_fmt: format::Pixel::None,
            converter: Converter::Direct(Layout::Gray { bits: 8 }),
            opts: opts.clone(),
            phase: Phase::Reading,
            deferred: None,
            decoded: frame::Video::empty(),
            peeked: None,
            last_pts: None,
            last_interval: None,
            last_duration: 0,
            packets_read: 0,
            packets_sent: 0,
            interlaced: false,
            cadence: Cadence::default(),
            consecutive_errors: 0,
            short_file: if input_format.contains("matroska") {
                complete::matroska_short_file(path)
            } else {
                None
            },
            stats: VideoStats {
                expected_frames,
                expected_end,
                ..Default::default()
            },
            last_key: false,
        };

        // Decode up to the first picture; set up conversion from it.
        if !src.receive_picture()? {
            let why = src
                .deferred
                .take()
                .unwrap_or_else(|| "the stream holds no decodable frame".into());
            return Err(IoError::VideoFrame {
                path: p,
                frame: 0,
                reason: why,
            });
        }
        src.setup(container_tags)?;
        let first = src.accept_picture()?;
        src.peeked = first;
        if src.peeked.is_none() {
            // The first picture was damaged and skipped: find the next one.
            src.peeked = src.decode_next()?;
            if src.peeked.is_none() {
                return Err(IoError::VideoFrame {
                    path: p,
                    frame: 0,
                    reason: "the stream holds no decodable frame".into(),
                });
            }
        }
        Ok(src)
    }

    /// The signal every delivered Y'CbCr frame carries.
    pub fn signal(&self) -> Signal {
        self.signal
    }

    /// HDR10 static metadata from the stream and its first frame.
    pub fn hdr10(&self) -> &Hdr10Metadata {
        &self.hdr10
    }

    /// The stream's time base: every frame's `pts.base`.
    pub fn time_base(&self) -> TimeBase {
        self.time_base
    }

    /// The stream's nominal frame rate (average, else the container's base
    /// rate), frames per second as `(num, den)`. Only a hint: timestamps come
    /// from the frames.
    pub fn frame_rate(&self) -> Option<(i64, i64)> {
        self.frame_rate
    }

    /// What has been read so far.
    pub fn stats(&self) -> &VideoStats {
        &self.stats
    }

    /// The file being read.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Fixes the signal and the pixel conversion from the first picture.
    fn setup(
        &mut self,
        container: (
            color::Space,
            color::Range,
            color::TransferCharacteristic,
            color::Primaries,
        ),
    ) -> Result<(), IoError> {
        let f = &self.decoded;
        self.width = f.width();
        self.height = f.height();
        self.pix_fmt = f.format();
        let path = self.path.clone();
        if self.width == 0 || self.height == 0 {
            return Err(IoError::Decode {
                path,
                format: "video",
                reason: format!("the decoder gives {}×{} pictures", self.width, self.height),
            });
        }
        if let Some(reason) = oversized(self.width, self.height) {
            return Err(IoError::Attribute {
                path,
                field: "width/height",
                reason,
            });
        }
        let plan = pixels::classify(self.pix_fmt).map_err(|found| IoError::Unsupported {
            path: path.clone(),
            what: "pixel format",
            found,
            supported: pixels::SUPPORTED_PIXELS,
        })?;
        // The picture's tags where it sets them, else the container's.
        let own = tags::frame_colour_tags(f);
        let space = pick(own.0, container.0, color::Space::Unspecified);
        let range = pick(own.1, container.1, color::Range::Unspecified);
        let trc = pick(
            own.2,
            container.2,
            color::TransferCharacteristic::Unspecified,
        );
        let prim = pick(own.3, container.3, color::Primaries::Unspecified);
        let mut notes = Vec::new();
        let layout = plan.layout;
        let signal = resolve_signal(
            &path,
            &self.opts,
            (space, range, trc, prim),
            layout,
            self.width,
            self.height,
            &mut notes,
        )?;
        self.signal = signal;

        // HDR10 in the first frame's side data (HEVC/AV1 SEI / OBUs).
        let mut from_frame = Hdr10Metadata::default();
        if let Some(sd) = f.side_data(frame::side_data::Type::MasteringDisplayMetadata) {
            from_frame.mastering = tags::parse_mastering_display(sd.data());
        }
        if let Some(sd) = f.side_data(frame::side_data::Type::ContentLightLevel)
            && let Some((cll, fall)) = tags::parse_content_light(sd.data())
        {
            from_frame.max_cll = Some(cll);
            from_frame.max_fall = Some(fall);
        }
        self.hdr10.merge(from_frame);

        self.converter =
            match plan.repack {
                None => Converter::Direct(layout),
                Some(target) => {
                    let scaler = Scaler::new(self.pix_fmt, target, self.width, self.height)
                        .map_err(|e| IoError::Unsupported {
                            path: path.clone(),
                            what: "pixel format conversion",
                            found: format!(
                                "{} → {} ({e})",
                                pix_name(self.pix_fmt),
                                pix_name(target)
                            ),
                            supported: pixels::SUPPORTED_PIXELS,
                        })?;
                    notes.push(format!(
                        "pixels converted from {} to {} by swscale (samples kept)",
                        pix_name(self.pix_fmt),
                        pix_name(target)
                    ));
                    Converter::Scaled {
                        layout,
                        scaler,
                        out: frame::Video::empty(),
                    }
                }
            };
        self.interlaced = f.is_interlaced();
        if f.is_interlaced() {
            notes.push("interlaced pictures: delivered as decoded (frames, not fields)".into());
        }

        let codec = codec_name(self.codec_id);
        let file = self
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut description = format!(
            "{file}: {codec} {}×{} {} {} {} {} {}-bit {}",
            self.width,
            self.height,
            pix_name(self.pix_fmt),
            tags::transfer_label(signal.transfer),
            PrimariesName::of(&signal.primaries)
                .map(|n| n.label())
                .unwrap_or("custom primaries"),
            tags::matrix_label(signal.matrix),
            signal.bits,
            match signal.range {
                YuvRange::Limited => "limited range",
                YuvRange::Full => "full range",
            },
        );
        if let Some((n, d)) = self.frame_rate {
            description += &format!(", {} fps", fmt_rate(n, d));
        }
        description += &format!(", time base {}/{}", self.time_base.num, self.time_base.den);
        if let Some(m) = self.hdr10.mastering.and_then(|m| m.luminance) {
            description += &format!(", mastered {}–{} cd/m²", m.0, m.1);
        }
        if let Some(cll) = self.hdr10.max_cll {
            description += &format!(", MaxCLL {cll}");
        }
        notes.extend(self.hdr10.notes());
        self.info = SourceInfo {
            description,
            width: self.width as usize,
            height: self.height as usize,
            frame_count: self.stats.expected_frames,
            notes,
        };
        Ok(())
    }
}

impl FrameSource for VideoSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    /// The next frame in presentation order. After an error, or `Ok(None)`,
    /// every further call returns `Ok(None)`.
    fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        if let Some(f) = self.peeked.take() {
            return Ok(Some(f));
        }
        if self.stats.finished {
            return Ok(None);
        }
        let r = self.decode_next();
        if r.is_err() {
            self.stats.incomplete = true;
            self.stats.finished = true;
            self.phase = Phase::Done;
        }
        r
    }

    fn seek_point(&self) -> bool {
        self.last_key
    }

    /// Seeks to frame `index` at `pts` (see [`VideoSource::seek_to`]).
    fn seek_frame(&mut self, index: u64, pts: Timestamp) -> Result<(), IoError> {
        self.seek_to(index, pts)
    }
}
fn codec_name(id: codec::Id) -> String {
    ffmpeg::decoder::find(id)
        .map(|c| c.name().to_owned())
        .unwrap_or_else(|| format!("{id:?}").to_lowercase())
}

fn pix_name(p: format::Pixel) -> &'static str {
    p.descriptor().map(|d| d.name()).unwrap_or("none")
}

fn fmt_rate(n: i64, d: i64) -> String {
    if d == 1 {
        n.to_string()
    } else {
        format!("{n}/{d} (≈{:.3})", n as f64 / d as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_from_yaml() {
        let o: VideoSourceOptions = serde_saphyr::from_str(
            "transfer: hlg\nhlg_peak: 1500\nmatrix: bt2020-ncl\nprimaries: p3-d65\non_error: skip\nallow_duplicate_pts: true\n",
        )
        .unwrap();
        assert_eq!(o.transfer, Some(TransferName::Hlg));
        assert_eq!(o.hlg_peak, 1500.0);
        assert_eq!(o.sdr_white, 100.0);
        assert_eq!(o.primaries, Some(PrimariesName::P3D65));
        assert_eq!(o.matrix, Some(YuvMatrix::Bt2020Ncl));
        assert_eq!(o.on_error, ErrorPolicy::Skip);
        assert!(o.allow_duplicate_pts);
        assert!(serde_saphyr::from_str::<VideoSourceOptions>("transfr: pq\n").is_err());
        let d: VideoSourceOptions = serde_saphyr::from_str("{}").unwrap();
        assert_eq!(d, VideoSourceOptions::default());
    }

    #[test]
    fn defaults_for_untagged_streams() {
        let u = (
            color::Space::Unspecified,
            color::Range::Unspecified,
            color::TransferCharacteristic::Unspecified,
            color::Primaries::Unspecified,
        );
        let planar = Layout::Planar {
            chroma: Chroma::Cs420,
            bits: 8,
            full_range: false,
        };
        let mut notes = vec![];
        let o = VideoSourceOptions::default();
        let p = Path::new("x.mkv");
        let hd = resolve_signal(p, &o, u, planar, 1920, 1080, &mut notes).unwrap();
        assert_eq!((hd.matrix, hd.range), (YuvMatrix::Bt709, YuvRange::Limited));
        assert_eq!(
            hd.transfer,
            crate::colour::ycbcr::Transfer::Bt1886 { white: 100.0 }
        );
        assert_eq!(notes.len(), 4);
        let sd = resolve_signal(p, &o, u, planar, 720, 576, &mut notes).unwrap();
        assert_eq!(sd.matrix, YuvMatrix::Bt601);
        let pq = (u.0, u.1, color::TransferCharacteristic::SMPTE2084, u.3);
        let s = resolve_signal(p, &o, pq, planar, 720, 576, &mut notes).unwrap();
        assert_eq!(
            (s.matrix, s.primaries),
            (YuvMatrix::Bt2020Ncl, crate::colour::Primaries::BT2020)
        );
        let jpeg = Layout::Planar {
            chroma: Chroma::Cs420,
            bits: 8,
            full_range: true,
        };
        assert_eq!(
            resolve_signal(p, &o, u, jpeg, 64, 48, &mut notes)
                .unwrap()
                .range,
            YuvRange::Full
        );
        let bad = (u.0, u.1, color::TransferCharacteristic::GAMMA28, u.3);
        let e = resolve_signal(p, &o, bad, planar, 64, 48, &mut notes)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.mkv") && e.contains("GAMMA28") && e.contains("smpte2084"),
            "{e}"
        );
        // Options override tags, and unsupported tags are then irrelevant.
        let o2 = VideoSourceOptions {
            transfer: Some(TransferName::Hlg),
            hlg_peak: 2000.0,
            ..o
        };
        let s = resolve_signal(p, &o2, bad, planar, 64, 48, &mut notes).unwrap();
        assert_eq!(
            s.transfer,
            crate::colour::ycbcr::Transfer::Hlg { peak: 2000.0 }
        );
    }

    #[test]
    fn cadence_finds_a_hole_at_the_end_only() {
        let run = |intervals: &[i64]| {
            let mut c = Cadence::default();
            intervals.iter().for_each(|&d| c.push(d));
            c.tail_gap()
        };
        // 24 fps in milliseconds (41/42), then a hole of 3 frames near the end.
        let mut ms: Vec<i64> = (0..20).map(|k| if k % 3 == 0 { 41 } else { 42 }).collect();
        assert_eq!(run(&ms), None);
        ms.extend([42, 167, 41]);
        assert_eq!(run(&ms), Some((167, 41)));
        // A gap earlier on makes the stream irregular: no guess.
        let mut vfr = vec![42; 10];
        vfr.push(500);
        vfr.extend(vec![42; 10]);
        vfr.push(167);
        assert_eq!(run(&vfr), None);
        // Too short to tell.
        assert_eq!(run(&[42, 42, 42, 167]), None);
    }

    #[test]
    fn hms() {
        assert_eq!(parse_hms("00:00:02.000000000"), Some(2.0));
        assert_eq!(parse_hms("01:02:03.5"), Some(3723.5));
        assert_eq!(parse_hms("garbage"), None);
    }
}

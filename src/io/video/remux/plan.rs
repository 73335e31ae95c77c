//! Deciding, before any frame, what goes through and whether the output
//! container can hold it.

use super::super::{dict, ffmpeg_path, init};
use super::options::StreamsOptions;
use crate::io::IoError;
use crate::io::frame::{TimeBase, Timestamp};
use ffmpeg_next as ffmpeg;
use ffmpeg_next::{ffi, format, media};
use std::fmt;
use std::path::{Path, PathBuf};

/// One input stream that goes through.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedStream {
    /// Its index in the input.
    pub index: usize,
    /// `audio`, `subtitle` or `attachment`.
    pub kind: &'static str,
    /// FFmpeg's codec name (`aac`, `ac3`, `subrip`, `ttf`, …).
    pub codec: String,
    pub language: Option<String>,
    pub title: Option<String>,
}

impl fmt::Display for PlannedStream {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "stream {} ({} {}", self.index, self.kind, self.codec)?;
        if let Some(l) = &self.language {
            write!(f, ", {l}")?;
        }
        if let Some(t) = &self.title {
            write!(f, ", \"{t}\"")?;
        }
        write!(f, ")")
    }
}

/// What goes from the input into the output besides the video, decided
/// before any frame is processed.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamPlan {
    pub input: PathBuf,
    /// The input's video stream (the one that is tone-mapped).
    pub video: usize,
    /// The streams copied, in input order; they follow the video in the output.
    pub kept: Vec<PlannedStream>,
    /// Streams and items not carried over, each with the reason.
    pub dropped: Vec<String>,
    /// Chapters copied.
    pub chapters: usize,
    /// Whether container and stream metadata are copied.
    pub metadata: bool,
    /// Subtracted from every stream's timestamps (see the module docs).
    pub shift: Timestamp,
}

impl StreamPlan {
    /// One line for people: what is kept.
    pub fn describe(&self) -> String {
        let mut parts: Vec<String> = self.kept.iter().map(|s| s.to_string()).collect();
        if self.chapters > 0 {
            parts.push(format!("{} chapters", self.chapters));
        }
        if parts.is_empty() {
            parts.push("video only".into());
        }
        let shift = if self.shift.ticks == 0 {
            String::new()
        } else {
            format!("; timestamps shifted by {:.6} s", -self.shift.seconds())
        };
        format!("{}{shift}", parts.join(", "))
    }

    /// The one warning line naming what is not carried over, if anything.
    pub fn dropped_warning(&self) -> Option<String> {
        (!self.dropped.is_empty()).then(|| format!("not carried over: {}", self.dropped.join("; ")))
    }
}

fn kind_name(m: media::Type) -> &'static str {
    match m {
        media::Type::Video => "video",
        media::Type::Audio => "audio",
        media::Type::Subtitle => "subtitle",
        media::Type::Attachment => "attachment",
        media::Type::Data => "data",
        media::Type::Unknown => "unknown",
    }
}

fn codec_name(id: ffmpeg::codec::Id) -> String {
    // SAFETY: avcodec_get_name returns a static string for any id.
    unsafe {
        let p = ffi::avcodec_get_name(id.into());
        if p.is_null() {
            return format!("{id:?}").to_lowercase();
        }
        std::ffi::CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

fn stream_base(s: &ffmpeg::Stream) -> Option<TimeBase> {
    let r = s.time_base();
    TimeBase::new(r.numerator() as i64, r.denominator() as i64)
}

/// `ts` in `to`, rounded down to a tick.
pub fn rescale_floor(ts: Timestamp, to: TimeBase) -> i64 {
    let num = ts.ticks as i128 * ts.base.num as i128 * to.den as i128;
    let den = ts.base.den as i128 * to.num as i128;
    num.div_euclid(den)
        .clamp(i64::MIN as i128, i64::MAX as i128) as i64
}

/// Decides what of `input` besides its video goes into `output` (container
/// `container`), checking that the container can hold each stream.
pub fn plan(
    input: &Path,
    output: &Path,
    container: super::super::Container,
    opts: &StreamsOptions,
    keep_start_time: bool,
) -> Result<StreamPlan, IoError> {
    init();
    let decode_err = |reason: String| IoError::Decode {
        path: input.to_path_buf(),
        format: "video",
        reason,
    };
    let ictx = format::input(ffmpeg_path(input)?)
        .map_err(|e| decode_err(format!("FFmpeg cannot read it as a media file: {e}")))?;
    let video = ictx
        .streams()
        .best(media::Type::Video)
        .ok_or_else(|| decode_err("no video stream".into()))?;
    let video_index = video.index();
    let muxer = container.muxer();
    let ofmt = output_format(muxer).ok_or_else(|| IoError::Encode {
        path: output.to_path_buf(),
        frame: None,
        reason: format!("this FFmpeg build has no {muxer} muxer"),
    })?;
    let label = match container {
        super::super::Container::Mp4 => "MP4",
        super::super::Container::Matroska => "Matroska",
        super::super::Container::Mov => "QuickTime (MOV)",
        super::super::Container::Nut => "NUT",
    };
    let mut kept = Vec::new();
    let mut dropped = Vec::new();
    let mut starts = vec![(video.start_time(), stream_base(&video))];
    for s in ictx.streams() {
        if s.index() == video_index {
            continue;
        }
        let par = s.parameters();
        let medium = par.medium();
        // SAFETY: the stream's dictionary, alive with the input.
        let tags = unsafe { dict::entries((*s.as_ptr()).metadata) };
        let tag = |key: &str| dict::get(&tags, key);
        let language = tag("language").map(str::to_string);
        let title = tag("title")
            .or_else(|| {
                (medium == media::Type::Attachment)
                    .then(|| tag("filename"))
                    .flatten()
            })
            .map(str::to_string);
        let codec = match (medium, tag("mimetype")) {
            (media::Type::Attachment, Some(m)) => m.to_string(),
            _ => codec_name(par.id()),
        };
        let planned = PlannedStream {
            index: s.index(),
            kind: kind_name(medium),
            codec,
            language: language.clone(),
            title,
        };
        let pick = match medium {
            media::Type::Audio => &opts.audio,
            media::Type::Subtitle => &opts.subtitles,
            media::Type::Attachment => &opts.attachments,
            media::Type::Video => {
                let why = if s
                    .disposition()
                    .contains(format::stream::Disposition::ATTACHED_PIC)
                {
                    "cover image"
                } else {
                    "a second video stream is not tone-mapped"
                };
                dropped.push(format!("{planned}: {why}"));
                continue;
            }
            media::Type::Data if planned.codec == "timecode" || tag("timecode").is_some() => {
                dropped.push(format!(
                    "{planned}: a timecode track; its start is kept as the video's timecode tag"
                ));
                continue;
            }
            _ => {
                dropped.push(format!(
                    "{planned}: {} streams are not copied",
                    planned.kind
                ));
                continue;
            }
        };
        if !pick.keeps(s.index(), language.as_deref()) {
            dropped.push(format!(
                "{planned}: not selected (streams.{})",
                selector_key(medium)
            ));
            continue;
        }
        let storable = if medium == media::Type::Attachment {
            // Matroska keeps any file with its name and MIME type (the codec
            // id is only a guess from the MIME type); MP4 and MOV keep none.
            container == super::super::Container::Matroska
                && tag("filename").is_some()
                && tag("mimetype").is_some()
        } else {
            // SAFETY: a registered muxer and any codec id.
            #[allow(clippy::unnecessary_cast)]
            // the constant's type differs between FFmpeg versions
            let q = unsafe {
                ffi::avformat_query_codec(ofmt, par.id().into(), ffi::FF_COMPLIANCE_NORMAL as i32)
            };
            q == 1 || q < 0
        };
        if !storable {
            let other_way = if container == super::super::Container::Matroska {
                "give it a file name and MIME type"
            } else {
                "write a .mkv file"
            };
            return Err(IoError::Streams {
                path: output.to_path_buf(),
                reason: format!(
                    "{planned} of {} cannot be stored in {label}: drop it \
                     (streams.{}: none, or a list without {}) or {other_way}",
                    input.display(),
                    selector_key(medium),
                    s.index()
                ),
            });
        }
        if medium != media::Type::Attachment {
            starts.push((played_start(&s), stream_base(&s)));
        }
        kept.push(planned);
    }
    let chapters = if opts.chapters {
        ictx.chapters().count()
    } else {
        let n = ictx.chapters().count();
        if n > 0 {
            dropped.push(format!("{n} chapters (streams.chapters: false)"));
        }
        0
    };
    if !opts.metadata {
        dropped.push("metadata (streams.metadata: false)".into());
    }
    let zero = Timestamp::new(0, TimeBase { num: 1, den: 1 });
    let shift = if keep_start_time {
        zero
    } else {
        starts
            .into_iter()
            .filter_map(|(t, b)| (t != ffi::AV_NOPTS_VALUE).then_some(Timestamp::new(t, b?)))
            .min_by(|a, b| a.cmp_exact(b))
            .unwrap_or(zero)
    };
    Ok(StreamPlan {
        input: input.to_path_buf(),
        video: video_index,
        kept,
        dropped,
        chapters,
        metadata: opts.metadata,
        shift,
    })
}

/// The longest audio priming: a negative audio start of less than this is
/// encoder delay (AAC 1024–2112 samples, Opus pre-skip, MP3 1105 samples:
/// 6–50 ms), not content before the video.
pub const MAX_PRIMING_S: f64 = 0.1;

/// A stream's start time, for audio the first sample played: a negative
/// start within [`MAX_PRIMING_S`] counts as 0 (FFmpeg's Matroska demuxer
/// reports Opus pre-skip so), else the start plus the codec's
/// `initial_padding` where the demuxer gives it, so that priming never
/// moves the other streams.
fn played_start(s: &ffmpeg::Stream) -> i64 {
    let start = s.start_time();
    if start == ffi::AV_NOPTS_VALUE {
        return start;
    }
    if s.parameters().medium() != media::Type::Audio {
        return start;
    }
    if start < 0 && (start as f64 * f64::from(s.time_base())) >= -MAX_PRIMING_S {
        return 0;
    }
    // SAFETY: reads two fields of the stream's codec parameters.
    let (pad, rate) = unsafe {
        let par = (*s.as_ptr()).codecpar;
        if par.is_null() {
            return start;
        }
        ((*par).initial_padding as i64, (*par).sample_rate as i64)
    };
    let tb = s.time_base();
    if pad <= 0 || rate <= 0 || tb.numerator() <= 0 {
        return start;
    }
    let ticks = (pad as i128 * tb.denominator() as i128) / (rate as i128 * tb.numerator() as i128);
    if start < 0 {
        (start + ticks as i64).min(0)
    } else {
        start
    }
}

fn selector_key(m: media::Type) -> &'static str {
    match m {
        media::Type::Audio => "audio",
        media::Type::Subtitle => "subtitles",
        media::Type::Attachment => "attachments",
        _ => "audio",
    }
}

fn output_format(name: &str) -> Option<*const ffi::AVOutputFormat> {
    let c = std::ffi::CString::new(name).ok()?;
    // SAFETY: a NUL-terminated name; the result is a static muxer or null.
    let f = unsafe { ffi::av_guess_format(c.as_ptr(), std::ptr::null(), std::ptr::null()) };
    (!f.is_null()).then_some(f as *const _)
}

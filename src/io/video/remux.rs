//! The input's other streams carried into the output by stream copy: audio,
//! subtitles, attachments (Matroska fonts), chapters and metadata, with the
//! same offsets to the video as in the input.
//!
//! [`plan`] decides, before any frame is processed, which streams go
//! through and whether the output container can hold each of them
//! ([`IoError::Streams`] names the stream and the two ways out when it
//! cannot). [`Passthrough`] then runs inside the video sink: it opens the
//! input a second time, adds the kept streams after the video stream,
//! copies chapters and metadata before the header is written, and feeds
//! the muxer the kept packets in step with the video packets (so the
//! muxer's interleaving queue stays small, whatever the file's length).
//!
//! # Timestamps
//! Every stream is shifted by the same amount, [`StreamPlan::shift`]: the
//! earliest start time among the video and the kept streams, so that the
//! output starts at 0 as FFmpeg's CLI does (or 0 with `keep_start_time`).
//! The shift is exact in the time base of the stream it comes from and
//! rounded down to a tick in the others (at most one tick of change in an
//! offset between two streams). Packets keep everything else: durations,
//! audio priming ("skip samples"), key flags.

use super::{ffmpeg_path, init};
use crate::io::IoError;
use crate::io::frame::{TimeBase, Timestamp};
use ffmpeg_next as ffmpeg;
use ffmpeg_next::{Dictionary, Rational, ffi, format, media};
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::ser::{SerializeSeq, Serializer};
use std::fmt;
use std::path::{Path, PathBuf};

/// Which streams of one kind go through.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Pick {
    /// Every stream of the kind (the default).
    #[default]
    All,
    /// None of them.
    None,
    /// Those matching one of the keys (input stream index, or language).
    Only(Vec<StreamKey>),
}

/// A stream named in a [`Pick::Only`] list.
#[derive(Clone, Debug, PartialEq)]
pub enum StreamKey {
    /// The input's stream index, as `ffprobe` numbers them (`0:2` → 2).
    Index(usize),
    /// A language tag (ISO 639-2 as containers store it: `eng`, `fre`),
    /// compared without regard to case.
    Language(String),
}

impl Pick {
    fn keeps(&self, index: usize, language: Option<&str>) -> bool {
        match self {
            Pick::All => true,
            Pick::None => false,
            Pick::Only(keys) => keys.iter().any(|k| match k {
                StreamKey::Index(i) => *i == index,
                StreamKey::Language(l) => language.is_some_and(|x| x.eq_ignore_ascii_case(l)),
            }),
        }
    }
}

impl<'de> serde::Deserialize<'de> for Pick {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Pick;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("`all`, `none`, or a list of stream indices and languages ([1, eng])")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Pick, E> {
                match v {
                    "all" => Ok(Pick::All),
                    "none" => Ok(Pick::None),
                    other => Err(E::custom(format!(
                        "expected `all`, `none` or a list such as [1, eng], got '{other}'"
                    ))),
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Pick, A::Error> {
                let mut keys = Vec::new();
                while let Some(k) = a.next_element::<StreamKey>()? {
                    keys.push(k);
                }
                Ok(Pick::Only(keys))
            }
        }
        d.deserialize_any(V)
    }
}

impl serde::Serialize for Pick {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Pick::All => s.serialize_str("all"),
            Pick::None => s.serialize_str("none"),
            Pick::Only(keys) => {
                let mut seq = s.serialize_seq(Some(keys.len()))?;
                for k in keys {
                    seq.serialize_element(k)?;
                }
                seq.end()
            }
        }
    }
}

impl<'de> serde::Deserialize<'de> for StreamKey {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = StreamKey;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a stream index (0, 1, …) or a language tag (eng)")
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<StreamKey, E> {
                usize::try_from(v)
                    .map(StreamKey::Index)
                    .map_err(|_| E::custom("stream index too large"))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<StreamKey, E> {
                usize::try_from(v)
                    .map(StreamKey::Index)
                    .map_err(|_| E::custom(format!("a stream index is 0 or more, got {v}")))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<StreamKey, E> {
                if let Ok(i) = v.parse::<usize>() {
                    return Ok(StreamKey::Index(i));
                }
                if v.is_empty()
                    || v.len() > 16
                    || !v.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')
                {
                    return Err(E::custom(format!(
                        "'{v}' is neither a stream index nor a language tag such as eng"
                    )));
                }
                Ok(StreamKey::Language(v.to_string()))
            }
        }
        d.deserialize_any(V)
    }
}

impl serde::Serialize for StreamKey {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            StreamKey::Index(i) => s.serialize_u64(*i as u64),
            StreamKey::Language(l) => s.serialize_str(l),
        }
    }
}

/// The pipeline's `streams:` section: what goes into a video output besides
/// the tone-mapped video.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StreamsOptions {
    /// Audio streams: `all` (default), `none`, or a list (`[1, eng]`).
    pub audio: Pick,
    /// Subtitle streams: `all` (default), `none`, or a list.
    pub subtitles: Pick,
    /// Attachments (Matroska fonts, cover images): `all` (default) or `none`.
    pub attachments: Pick,
    /// Copy the chapters. Default true.
    pub chapters: bool,
    /// Copy container and stream metadata (titles, languages, flags,
    /// rotation, timecode). Default true.
    pub metadata: bool,
}

impl Default for StreamsOptions {
    fn default() -> Self {
        StreamsOptions {
            audio: Pick::All,
            subtitles: Pick::All,
            attachments: Pick::All,
            chapters: true,
            metadata: true,
        }
    }
}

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

/// The muxer name for an output path's container.
pub fn muxer_name(container: super::Container) -> &'static str {
    match container {
        super::Container::Mp4 => "mp4",
        super::Container::Matroska => "matroska",
        super::Container::Mov => "mov",
    }
}

/// Decides what of `input` besides its video goes into `output` (container
/// `container`), checking that the container can hold each stream.
pub fn plan(
    input: &Path,
    output: &Path,
    container: super::Container,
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
    let muxer = muxer_name(container);
    let ofmt = output_format(muxer).ok_or_else(|| IoError::Encode {
        path: output.to_path_buf(),
        frame: None,
        reason: format!("this FFmpeg build has no {muxer} muxer"),
    })?;
    let label = match container {
        super::Container::Mp4 => "MP4",
        super::Container::Matroska => "Matroska",
        super::Container::Mov => "QuickTime (MOV)",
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
        let tags = s.metadata();
        let language = tags.get("language").map(str::to_string);
        let title = tags.get("title").map(str::to_string);
        let planned = PlannedStream {
            index: s.index(),
            kind: kind_name(medium),
            codec: codec_name(par.id()),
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
            media::Type::Data if planned.codec == "timecode" || tags.get("timecode").is_some() => {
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
        // SAFETY: a registered muxer and any codec id.
        #[allow(clippy::unnecessary_cast)] // the constant's type differs between FFmpeg versions
        let storable = unsafe {
            ffi::avformat_query_codec(ofmt, par.id().into(), ffi::FF_COMPLIANCE_NORMAL as i32)
        };
        if storable != 1 && !(storable < 0 && medium != media::Type::Attachment) {
            return Err(IoError::Streams {
                path: output.to_path_buf(),
                reason: format!(
                    "{planned} of {} cannot be stored in {label}: drop it \
                     (streams.{}: none, or a list without {}) or write a .mkv file",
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

/// Stream tags that describe the input's encoding of the video (its bitrate,
/// length, encoder), not the re-encoded output.
fn stale_video_tag(key: &str) -> bool {
    let k = key.to_ascii_uppercase();
    matches!(
        k.as_str(),
        "BPS" | "DURATION" | "NUMBER_OF_FRAMES" | "NUMBER_OF_BYTES" | "ENCODER" | "VENDOR_ID"
    ) || k.starts_with("_STATISTICS_")
}

/// Container tags the muxer writes itself.
fn muxer_tag(key: &str) -> bool {
    let k = key.to_ascii_lowercase();
    matches!(
        k.as_str(),
        "encoder" | "major_brand" | "minor_version" | "compatible_brands"
    )
}

/// Where a copied input stream goes.
struct Route {
    out: usize,
    in_base: Rational,
    /// The plan's shift in this stream's time base (ticks, rounded down).
    shift: i64,
    /// Packets the muxer refused (counted, warned once).
    refused: u64,
}

/// The running copy of the kept streams (see the module docs).
pub struct Passthrough {
    input: format::context::Input,
    routes: Vec<Option<Route>>,
    /// The next kept packet, read but not yet due.
    pending: Option<ffmpeg::Packet>,
    /// The input is exhausted (or unreadable from here on).
    done: bool,
    path: PathBuf,
    /// Packets written.
    pub written: u64,
}

impl Passthrough {
    /// Opens the input again, adds the kept streams to `octx` after the
    /// video stream `video_out`, copies the chapters and metadata (container
    /// tags merged with `extra_tags`), and the video stream's own tags,
    /// flags and display matrix. Call before the header is written.
    pub fn open(
        plan: &StreamPlan,
        octx: &mut format::context::Output,
        video_out: usize,
        extra_tags: &[(String, String)],
    ) -> Result<Passthrough, String> {
        let input = format::input(ffmpeg_path(&plan.input).map_err(|e| e.to_string())?)
            .map_err(|e| format!("cannot reopen {}: {e}", plan.input.display()))?;
        let mut routes: Vec<Option<Route>> = (0..input.nb_streams()).map(|_| None).collect();
        let shift_in = |b: Rational| {
            TimeBase::new(b.numerator() as i64, b.denominator() as i64)
                .map(|tb| rescale_floor(plan.shift, tb))
                .unwrap_or(0)
        };
        // Container tags, then ours.
        let mut tags = Dictionary::new();
        if plan.metadata {
            for (k, v) in input.metadata().iter() {
                if !muxer_tag(k) {
                    tags.set(k, v);
                }
            }
        }
        for (k, v) in extra_tags {
            tags.set(k, v);
        }
        octx.set_metadata(tags);

        for s in plan.kept.iter() {
            let Some(ist) = input.stream(s.index) else {
                return Err(format!("input stream {} disappeared", s.index));
            };
            // SAFETY: avformat_new_stream on the output context, then the
            // codec parameters, disposition and side data copied from the
            // input stream (both alive for the whole block); the header is
            // not written yet, as these calls require.
            let out = unsafe {
                let o = octx.as_mut_ptr();
                let ost = ffi::avformat_new_stream(o, std::ptr::null());
                if ost.is_null() {
                    return Err("cannot add an output stream".into());
                }
                let ip = ist.as_ptr();
                if ffi::avcodec_parameters_copy((*ost).codecpar, (*ip).codecpar) < 0 {
                    return Err(format!("cannot copy the parameters of {s}"));
                }
                // Let the muxer pick its own tag for the codec.
                (*(*ost).codecpar).codec_tag = 0;
                (*ost).time_base = (*ip).time_base;
                (*ost).disposition = (*ip).disposition;
                (*ost).avg_frame_rate = (*ip).avg_frame_rate;
                (*ost).r_frame_rate = (*ip).r_frame_rate;
                copy_side_data(ip, ost, |_| true);
                (*ost).index as usize
            };
            if plan.metadata {
                let mut md = Dictionary::new();
                for (k, v) in ist.metadata().iter() {
                    md.set(k, v);
                }
                if let Some(mut ost) = octx.stream_mut(out) {
                    ost.set_metadata(md);
                }
            }
            routes[s.index] = Some(Route {
                out,
                in_base: ist.time_base(),
                shift: shift_in(ist.time_base()),
                refused: 0,
            });
        }

        // The video stream: its language, title, flags, timecode, rotation.
        if let Some(ist) = input.stream(plan.video) {
            if plan.metadata {
                let mut md = Dictionary::new();
                for (k, v) in ist.metadata().iter() {
                    if !stale_video_tag(k) {
                        md.set(k, v);
                    }
                }
                if let Some(mut ost) = octx.stream_mut(video_out) {
                    ost.set_metadata(md);
                }
            }
            // SAFETY: both streams exist; the header is not written yet.
            unsafe {
                let o = octx.as_mut_ptr();
                if (video_out as u32) < (*o).nb_streams {
                    let ost = *(*o).streams.add(video_out);
                    let ip = ist.as_ptr();
                    (*ost).disposition = (*ip).disposition;
                    copy_side_data(ip, ost, |t| {
                        t == ffi::AVPacketSideDataType::AV_PKT_DATA_DISPLAYMATRIX
                            || t == ffi::AVPacketSideDataType::AV_PKT_DATA_STEREO3D
                            || t == ffi::AVPacketSideDataType::AV_PKT_DATA_SPHERICAL
                    });
                }
            }
        }

        if plan.chapters > 0 {
            let chapters: Vec<_> = input
                .chapters()
                .map(|c| {
                    let md: Vec<(String, String)> = c
                        .metadata()
                        .iter()
                        .map(|(k, v)| (k.to_string(), v.to_string()))
                        .collect();
                    (c.id(), c.time_base(), c.start(), c.end(), md)
                })
                .collect();
            for (id, tb, start, end, md) in chapters {
                let shift = shift_in(tb);
                let (start, end) = ((start - shift).max(0), (end - shift).max(0));
                let title = md
                    .iter()
                    .find(|(k, _)| k.eq_ignore_ascii_case("title"))
                    .map(|(_, v)| v.clone())
                    .unwrap_or_default();
                let mut ch = octx
                    .add_chapter(id, tb, start, end.max(start), &title)
                    .map_err(|e| format!("cannot add chapter {id}: {e}"))?;
                for (k, v) in &md {
                    if !k.eq_ignore_ascii_case("title") {
                        ch.set_metadata(k, v);
                    }
                }
            }
        }
        let done = plan.kept.is_empty();
        Ok(Passthrough {
            input,
            routes,
            pending: None,
            done,
            path: plan.input.clone(),
            written: 0,
        })
    }

    /// Writes every kept packet due at or before `until` seconds of output
    /// time (all that are left with `None`). Packets the muxer refuses are
    /// counted and warned about once per stream; they do not stop the video.
    pub fn pump(
        &mut self,
        octx: &mut format::context::Output,
        until: Option<f64>,
    ) -> Result<(), ffmpeg::Error> {
        loop {
            if self.pending.is_none() {
                if self.done {
                    return Ok(());
                }
                let mut p = ffmpeg::Packet::empty();
                match p.read(&mut self.input) {
                    Ok(()) => {
                        if self.routes.get(p.stream()).is_some_and(|r| r.is_some()) {
                            self.pending = Some(p);
                        }
                        continue;
                    }
                    Err(ffmpeg::Error::Eof) => {
                        self.done = true;
                        return Ok(());
                    }
                    Err(ffmpeg::Error::InvalidData) => continue,
                    Err(e) => {
                        tracing::warn!(
                            "{}: reading the other streams stopped: {e}",
                            self.path.display()
                        );
                        self.done = true;
                        return Ok(());
                    }
                }
            }
            let Some(packet) = self.pending.as_ref() else {
                continue;
            };
            let Some(route) = self.routes.get(packet.stream()).and_then(|r| r.as_ref()) else {
                self.pending = None;
                continue;
            };
            let t = packet
                .dts()
                .or(packet.pts())
                .map(|ticks| (ticks - route.shift) as f64 * f64::from(route.in_base));
            if let (Some(until), Some(t)) = (until, t)
                && t > until
            {
                return Ok(());
            }
            let Some(mut packet) = self.pending.take() else {
                continue;
            };
            let index = packet.stream();
            let Some(route) = self.routes.get_mut(index).and_then(|r| r.as_mut()) else {
                continue;
            };
            packet.set_pts(packet.pts().map(|v| v - route.shift));
            packet.set_dts(packet.dts().map(|v| v - route.shift));
            let out_base = octx
                .stream(route.out)
                .map(|s| s.time_base())
                .unwrap_or(route.in_base);
            packet.rescale_ts(route.in_base, out_base);
            packet.set_stream(route.out);
            packet.set_position(-1);
            match packet.write_interleaved(octx) {
                Ok(()) => self.written += 1,
                Err(e) => {
                    route.refused += 1;
                    if route.refused == 1 {
                        tracing::warn!(
                            "{}: stream {index}: the muxer refused a packet ({e}); such packets are left out",
                            self.path.display()
                        );
                    }
                }
            }
        }
    }
}

/// Copies the stream side data of `from` to `to` whose type `keep` accepts.
///
/// # Safety
/// Both pointers are live streams; `to`'s muxer header is not written yet.
unsafe fn copy_side_data(
    from: *const ffi::AVStream,
    to: *mut ffi::AVStream,
    keep: impl Fn(ffi::AVPacketSideDataType) -> bool,
) {
    unsafe {
        for i in 0..(*from).nb_side_data.max(0) as usize {
            let sd = &*(*from).side_data.add(i);
            if !keep(sd.type_) || sd.data.is_null() {
                continue;
            }
            let dst = ffi::av_stream_new_side_data(to, sd.type_, sd.size as _);
            if !dst.is_null() {
                #[allow(clippy::unnecessary_cast)] // int or size_t, by FFmpeg version
                std::ptr::copy_nonoverlapping(sd.data, dst, sd.size as usize);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_from_yaml() {
        let o: StreamsOptions =
            serde_saphyr::from_str("audio: [1, eng]\nsubtitles: none\nchapters: false\n").unwrap();
        assert_eq!(
            o.audio,
            Pick::Only(vec![StreamKey::Index(1), StreamKey::Language("eng".into())])
        );
        assert_eq!(o.subtitles, Pick::None);
        assert_eq!(o.attachments, Pick::All);
        assert!(!o.chapters && o.metadata);
        assert!(o.audio.keeps(1, None));
        assert!(o.audio.keeps(4, Some("ENG")));
        assert!(!o.audio.keeps(2, Some("fre")));
        assert!(serde_saphyr::from_str::<StreamsOptions>("audio: some\n").is_err());
        assert!(serde_saphyr::from_str::<StreamsOptions>("audio: [-1]\n").is_err());
        assert!(serde_saphyr::from_str::<StreamsOptions>("video: all\n").is_err());
        let d: StreamsOptions = serde_saphyr::from_str("{}").unwrap();
        assert_eq!(d, StreamsOptions::default());
    }

    #[test]
    fn floor_rescale() {
        let s = Timestamp::new(1001, TimeBase { num: 1, den: 24000 });
        assert_eq!(rescale_floor(s, TimeBase { num: 1, den: 1000 }), 41);
        assert_eq!(rescale_floor(s, TimeBase { num: 1, den: 24000 }), 1001);
        let neg = Timestamp::new(-1, TimeBase { num: 1, den: 3 });
        assert_eq!(rescale_floor(neg, TimeBase { num: 1, den: 1 }), -1);
    }
}

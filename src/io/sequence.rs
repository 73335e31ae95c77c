//! Image sequences in: OpenEXR or Radiance `.hdr` frames named by a pattern
//! ([`FramePattern`]), read one frame at a time, in absolute cd/m², with
//! exact timestamps.
//!
//! # Which files
//! * `start` is the number of the first frame. Default: the lowest number
//!   among the files in the folder that match the pattern.
//! * Without `count` or `end`, the sequence runs from `start` to the
//!   highest-numbered matching file, and **every number in between must
//!   exist**: a gap is reported as a missing frame (naming the file), never
//!   skipped. Files numbered below `start` are ignored.
//! * With `count` (or `end`, inclusive), exactly those frames are read, and
//!   each must exist; files numbered after them are ignored.
//! * The folder is checked when the source is opened, so a missing frame is
//!   an error before any work is done.
//! * Frame indices ([`Frame::index`]) count from 0 whatever the file numbers:
//!   frame 0 is the file numbered `start`.
//!
//! # Timing (never invented when the source has it)
//! In order of precedence:
//! 1. `timestamps`: a CSV file with a `pts_s` column, row k for frame k
//!    (see [`timestamps`](super::timestamps)); nanosecond ticks;
//! 2. `fps` (e.g. `24`, `"24000/1001"`): frame k at k/fps s, in the time base
//!    1/fps, exact;
//! 3. the OpenEXR `framesPerSecond` attribute of the first frame, the same way.
//!
//! `fps` and `timestamps` together are an error; without any of the three,
//! opening fails and says what to set. Frame 0 is at 0 s with a rate;
//! a CSV gives its own times (which may start anywhere, even below 0).
//! Timestamps must increase; equal timestamps are an error unless
//! `allow_duplicate_timestamps` is set.
//!
//! # Values
//! Frames are [`FramePixels::Linear`] in absolute cd/m²: the file's values
//! times the luminance scale, which is `luminance_scale` when set (it
//! overrides the file), else the OpenEXR `whiteLuminance` attribute, else
//! 100 cd/m² per unit for OpenEXR ([`DEFAULT_EXR_SCALE`]) and 179 for Radiance
//! ([`RADIANCE_EFFICACY`]). RGB keeps the file's primaries (the
//! `chromaticities` attribute, else BT.709); XYZ and Y-only files give XYZ.
//! In multi-part and multi-view OpenEXR frames, `part` and `view` choose
//! what is read (rules in [`exr`](super::exr)); without them the reader's
//! automatic choice is reported in the source's notes.
//! Non-finite and negative values are passed through unchanged, for the
//! model's sanitiser, and counted ([`SequenceSource::bad_pixels`]).

use super::exr::{ExrSelect, HdrImage, UnitScale};
use super::hdr::RADIANCE_EFFICACY;
use super::pattern::FramePattern;
use super::timestamps::{FrameRate, MonotonicCheck, read_timestamps_csv, seconds_text};
use super::{Frame, FramePixels, FrameSource, IoError, SourceInfo, Timestamp};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// cd/m² per unit assumed for relative OpenEXR data (1.0 = 100 cd/m², the SDR
/// reference white) when neither the file nor the options say.
pub const DEFAULT_EXR_SCALE: f64 = 100.0;

/// Options of an image sequence source (for the pipeline's YAML; the field
/// names are the keys).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SequenceSourceOptions {
    /// File name pattern: `frames/frame_%04d.exr`, `frame_%d.exr` or
    /// `frame_####.exr` (`.exr` OpenEXR, `.hdr` Radiance).
    pub pattern: String,
    /// Number of the first frame file. Default: the lowest-numbered file that
    /// matches the pattern.
    #[serde(default)]
    pub start: Option<u64>,
    /// Number of frames. Default: every frame from `start` up to the
    /// highest-numbered matching file (a gap is an error).
    #[serde(default)]
    pub count: Option<u64>,
    /// Number of the last frame file (inclusive), instead of `count`.
    #[serde(default)]
    pub end: Option<u64>,
    /// Constant frame rate, frames per second: `24`, `25`, `"24000/1001"`
    /// (a decimal such as `29.97` is exact: 2997/100). Frame k is at k/fps s.
    #[serde(default)]
    pub fps: Option<FrameRate>,
    /// A CSV file of per-frame timestamps (a `pts_s` column of seconds, one
    /// row per frame), instead of `fps`.
    #[serde(default)]
    pub timestamps: Option<PathBuf>,
    /// cd/m² per unit of the files' values. Overrides the OpenEXR
    /// `whiteLuminance` attribute. Default: `whiteLuminance` if present, else
    /// 100 for OpenEXR and 179 for Radiance `.hdr`.
    #[serde(default)]
    pub luminance_scale: Option<f64>,
    /// Accept frames with equal timestamps (the model then sees zero elapsed
    /// time). Default: false, an error.
    #[serde(default)]
    pub allow_duplicate_timestamps: bool,
    /// OpenEXR: the part of multi-part frames to read, by its `name`
    /// attribute or its index from 0. Default: the first part with colour
    /// channels (reported as a note and a warning when there are several).
    #[serde(default, deserialize_with = "super::exr::part_name")]
    pub part: Option<String>,
    /// OpenEXR: the view of multi-view (stereo) frames to read, e.g. `left`.
    /// Default: the file's default view (the first of its `multiView`
    /// attribute), else the first part's.
    #[serde(default)]
    pub view: Option<String>,
}

impl SequenceSourceOptions {
    /// Options for `pattern`, everything else default.
    pub fn new(pattern: impl Into<String>) -> Self {
        SequenceSourceOptions {
            pattern: pattern.into(),
            ..Default::default()
        }
    }

    /// The part and view to read from OpenEXR frames.
    pub fn exr_select(&self) -> ExrSelect {
        ExrSelect {
            part: self.part.clone(),
            view: self.view.clone(),
        }
    }

    /// The options with relative paths (pattern, timestamps) taken relative
    /// to `dir` (e.g. the folder of the YAML file that holds them).
    pub fn relative_to(mut self, dir: &Path) -> Self {
        if Path::new(&self.pattern).is_relative() {
            self.pattern = dir.join(&self.pattern).to_string_lossy().into_owned();
        }
        if let Some(t) = &self.timestamps
            && t.is_relative()
        {
            self.timestamps = Some(dir.join(t));
        }
        self
    }
}

/// Pixels the model's sanitiser will have to deal with, counted over the
/// frames read so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BadPixelCounts {
    /// Pixels with a NaN or infinite component.
    pub nonfinite: u64,
    /// Pixels with all components finite and at least one negative.
    pub negative: u64,
    /// Frames with at least one such pixel.
    pub frames: u64,
}

/// Reads one file of a sequence (any thread), its values in cd/m²
/// (`scale`; an EXR frame is scaled while it is decoded).
fn read_file(
    format: Format,
    path: &Path,
    select: &ExrSelect,
    scale: UnitScale,
) -> Result<HdrImage, IoError> {
    match format {
        Format::Exr => super::exr::read_exr_scaled(path, select, scale),
        Format::Hdr => super::hdr::read_hdr(path).map(|img| {
            let factor = scale.of(img.white_luminance);
            img.scaled(factor)
        }),
    }
}

/// Files read ahead of the consumer, each on its own thread. With one, the
/// two cores of the bench machine were 90 % busy on an EXR DWAA sequence to
/// null (a file's decode waited for the consumer's, and the reverse); with
/// two, 98 %, and the run took 8 % less time (docs/PERFORMANCE.md, seventh
/// session).
pub const READ_AHEAD: usize = 2;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Exr,
    Hdr,
}

#[derive(Clone, Debug)]
enum Timing {
    Rate(FrameRate),
    List(Vec<Timestamp>),
}

/// An image sequence as a [`FrameSource`] (rules in the [module docs](self)).
/// Holds at most [`READ_AHEAD`] + 1 decoded frames at a time: the one being
/// delivered and the files being read ahead.
///
/// After an error from [`next_frame`](FrameSource::next_frame), the next call
/// moves on to the following file, so a caller with a skip policy can go on.
pub struct SequenceSource {
    pattern: FramePattern,
    format: Format,
    first: u64,
    count: u64,
    timing: Timing,
    scale_override: Option<f64>,
    select: ExrSelect,
    width: usize,
    height: usize,
    next: u64,
    pending: Option<Frame>,
    /// The next [`READ_AHEAD`] files after the last one delivered, each being
    /// read on its own thread (so that decoding overlaps the consumer's
    /// work), oldest first.
    ahead: std::collections::VecDeque<(u64, std::thread::JoinHandle<Result<HdrImage, IoError>>)>,
    info: SourceInfo,
    bad: BadPixelCounts,
    reported: bool,
}

impl SequenceSource {
    /// Opens a sequence: checks the options, finds the frames (every one must
    /// exist), reads the timing and the first frame.
    pub fn open(opts: &SequenceSourceOptions) -> Result<Self, IoError> {
        let pattern = FramePattern::parse(&opts.pattern)?;
        let format = match pattern.extension().as_deref() {
            Some("exr") => Format::Exr,
            Some("hdr" | "pic" | "rgbe") => Format::Hdr,
            other => {
                return Err(IoError::Unsupported {
                    path: PathBuf::from(&opts.pattern),
                    what: "file type",
                    found: other
                        .map(|e| format!(".{e}"))
                        .unwrap_or_else(|| "(no extension)".into()),
                    supported: ".exr (OpenEXR), .hdr (Radiance RGBE)",
                });
            }
        };
        if let Some(s) = opts.luminance_scale
            && !(s.is_finite() && s > 0.0)
        {
            return Err(IoError::options(
                "luminance_scale",
                format!("must be a number > 0 (cd/m² per unit), got {s}"),
            ));
        }
        if opts.count.is_some() && opts.end.is_some() {
            return Err(IoError::options("count", "give count or end, not both"));
        }
        if opts.fps.is_some() && opts.timestamps.is_some() {
            return Err(IoError::options(
                "fps",
                "give fps or timestamps, not both (the timestamps file already times every frame)",
            ));
        }
        if opts.count == Some(0) {
            return Err(IoError::options("count", "must be at least 1"));
        }
        if format == Format::Hdr && (opts.part.is_some() || opts.view.is_some()) {
            return Err(IoError::options(
                if opts.part.is_some() { "part" } else { "view" },
                "part and view choose within OpenEXR files; Radiance .hdr frames have one image",
            ));
        }

        let found = pattern.scan()?;
        let no_frames = || IoError::NoFrames {
            pattern: opts.pattern.clone(),
            dir: if pattern.dir().as_os_str().is_empty() {
                PathBuf::from(".")
            } else {
                pattern.dir().to_path_buf()
            },
        };
        let missing = |index: u64| IoError::MissingFrame {
            pattern: opts.pattern.clone(),
            index,
            path: pattern.path(index),
        };
        let first = match opts.start {
            Some(s) => s,
            None => *found.iter().next().ok_or_else(no_frames)?,
        };
        let last = if let Some(c) = opts.count {
            first
                .checked_add(c - 1)
                .ok_or_else(|| IoError::options("count", "start + count is out of range"))?
        } else if let Some(e) = opts.end {
            if e < first {
                return Err(IoError::options(
                    "end",
                    format!("end {e} is before start {first}"),
                ));
            }
            e
        } else {
            match found.range(first..).next_back() {
                Some(&l) => l,
                None if found.is_empty() => return Err(no_frames()),
                None => return Err(missing(first)),
            }
        };
        // Every number first..=last must exist; report the first gap.
        let mut expect = first as u128;
        for &n in found.range(first..=last) {
            if n as u128 != expect {
                return Err(missing(expect as u64));
            }
            expect += 1;
        }
        if expect <= last as u128 {
            return Err(missing(expect as u64));
        }
        let count = last - first + 1;

        let mut src = SequenceSource {
            pattern,
            format,
            first,
            count,
            timing: Timing::List(Vec::new()),
            scale_override: opts.luminance_scale,
            select: opts.exr_select(),
            width: 0,
            height: 0,
            next: 0,
            pending: None,
            ahead: std::collections::VecDeque::new(),
            info: SourceInfo::default(),
            bad: BadPixelCounts::default(),
            reported: false,
        };
        let first_path = src.pattern.path(first);
        let img = src.read_image(&first_path)?;
        src.width = img.width;
        src.height = img.height;
        let file_fps = img
            .frames_per_second
            .and_then(|(n, d)| FrameRate::new(n, d));

        let (timing, timing_text) = if let Some(csv) = &opts.timestamps {
            let rows = read_timestamps_csv(csv)?;
            if (rows.len() as u64) < count {
                return Err(IoError::TooFewTimestamps {
                    path: csv.clone(),
                    rows: rows.len(),
                    frames: count,
                    first_untimed: src.pattern.path(first + rows.len() as u64),
                });
            }
            if rows.len() as u64 > count {
                tracing::info!(
                    "{}: {} rows, {count} frames: the last {} rows are not used",
                    csv.display(),
                    rows.len(),
                    rows.len() as u64 - count
                );
            }
            let mut check = MonotonicCheck::new(csv, opts.allow_duplicate_timestamps);
            let mut pts = Vec::with_capacity(count as usize);
            for (k, row) in rows.iter().take(count as usize).enumerate() {
                check.check(k as u64, row.pts, Some(row.line))?;
                pts.push(row.pts);
            }
            let text = format!(
                "timestamps from {} ({} … {} s)",
                csv.display(),
                seconds_text(&pts[0]),
                seconds_text(&pts[pts.len() - 1])
            );
            (Timing::List(pts), text)
        } else if let Some(fps) = opts.fps {
            if let Some(hint) = fps.ntsc_hint() {
                tracing::warn!(
                    "fps {fps} is taken exactly ({:.6} frames/s); if you meant the NTSC rate, write {hint}",
                    fps.as_f64()
                );
            }
            if let Some(f) = file_fps
                && f != fps
            {
                tracing::info!("fps {fps} overrides the files' framesPerSecond {f}");
            }
            (Timing::Rate(fps), format!("{fps} frames/s (fps option)"))
        } else if let Some(fps) = file_fps {
            (
                Timing::Rate(fps),
                format!("{fps} frames/s (framesPerSecond attribute)"),
            )
        } else {
            return Err(IoError::options(
                "fps",
                format!(
                    "{}: the sequence has no timing (no framesPerSecond attribute); set fps \
                     (e.g. 24 or \"24000/1001\") or timestamps (a CSV file with a pts_s column)",
                    first_path.display()
                ),
            ));
        };
        src.timing = timing;

        let scale_text = match (opts.luminance_scale, img.white_luminance) {
            (Some(s), Some(w)) => {
                tracing::info!(
                    "{}: luminance_scale {s} overrides the file's whiteLuminance {w}",
                    first_path.display()
                );
                format!("{s} cd/m² per unit (luminance_scale)")
            }
            (Some(s), None) => format!("{s} cd/m² per unit (luminance_scale)"),
            (None, Some(w)) => format!("{w} cd/m² per unit (whiteLuminance)"),
            (None, None) => format!(
                "{} cd/m² per unit (default for relative data)",
                src.default_scale()
            ),
        };
        let kind = match format {
            Format::Exr => "OpenEXR",
            Format::Hdr => "Radiance HDR",
        };
        src.info = SourceInfo {
            description: format!(
                "{}: {count} {kind} frames ({} … {}), {}×{}, {timing_text}",
                opts.pattern,
                src.pattern.file_name(first),
                src.pattern.file_name(last),
                src.width,
                src.height
            ),
            width: src.width,
            height: src.height,
            frame_count: Some(count),
            notes: vec![format!("luminance: {scale_text}")],
        };
        // What the reader chose or assumed, from the first frame (the other
        // frames are read the same way; saying it once is enough).
        if let Some(sel) = &img.selection {
            let note =
                format!("reading {sel}, in every frame; choose with input.part / input.view");
            tracing::warn!("{}: {note}", first_path.display());
            src.info.notes.push(note);
        }
        for note in &img.notes {
            tracing::warn!("{}: {note}", first_path.display());
            src.info.notes.push(note.clone());
        }
        let frame = src.make_frame(0, &first_path, img)?;
        src.pending = Some(frame);
        Ok(src)
    }

    /// The constant frame rate, when the timing is one (`fps` or the
    /// `framesPerSecond` attribute).
    pub fn frame_rate(&self) -> Option<FrameRate> {
        match self.timing {
            Timing::Rate(r) => Some(r),
            Timing::List(_) => None,
        }
    }

    /// The file of frame `index` (0 = the first frame).
    pub fn frame_path(&self, index: u64) -> PathBuf {
        self.pattern.path(self.first + index)
    }

    /// The number in the file name of the first frame.
    pub fn first_number(&self) -> u64 {
        self.first
    }

    /// The number of frames.
    pub fn len(&self) -> u64 {
        self.count
    }

    /// Always false: a sequence has at least one frame.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The timestamp of frame `index`.
    pub fn timestamp(&self, index: u64) -> Option<Timestamp> {
        if index >= self.count {
            return None;
        }
        match &self.timing {
            Timing::Rate(r) => Some(r.timestamp(index as i64)),
            Timing::List(v) => v.get(index as usize).copied(),
        }
    }

    /// Non-finite and negative pixels seen so far (passed through unchanged).
    pub fn bad_pixels(&self) -> BadPixelCounts {
        self.bad
    }

    fn default_scale(&self) -> f64 {
        match self.format {
            Format::Exr => DEFAULT_EXR_SCALE,
            Format::Hdr => RADIANCE_EFFICACY,
        }
    }

    /// cd/m² per file unit: `luminance_scale`, else the file's, else the
    /// format's default.
    fn unit_scale(&self) -> UnitScale {
        UnitScale {
            given: self.scale_override,
            default: self.default_scale(),
        }
    }

    fn read_image(&self, path: &Path) -> Result<HdrImage, IoError> {
        read_file(self.format, path, &self.select, self.unit_scale())
    }

    /// File `k` of the sequence: the one read ahead if it is `k`, else read
    /// now; then the files after it start on their own threads.
    fn image_ahead(&mut self, k: u64, path: &Path) -> Result<HdrImage, IoError> {
        let img = match self.ahead.pop_front() {
            Some((i, handle)) if i == k => handle.join().unwrap_or_else(|_| {
                Err(IoError::Decode {
                    path: path.to_path_buf(),
                    format: "image",
                    reason: "the reading thread failed".into(),
                })
            }),
            // A seek moved away from them: the threads finish on their own.
            _ => {
                self.ahead.clear();
                self.read_image(path)
            }
        };
        self.start_ahead(k + 1);
        img
    }

    /// Keeps files `k ..` being read ahead, [`READ_AHEAD`] of them (nothing
    /// past the end; no thread, no read-ahead).
    fn start_ahead(&mut self, k: u64) {
        // Both callers leave only reads of `k ..` in flight: `image_ahead`
        // drops them on a mismatch, and the pending frame 0 is delivered
        // before any read ahead starts.
        debug_assert!(self.ahead.front().is_none_or(|&(i, _)| i == k));
        let mut next = self.ahead.back().map_or(k, |&(i, _)| i + 1);
        while self.ahead.len() < READ_AHEAD && next < self.count {
            let (format, path, select) = (self.format, self.frame_path(next), self.select.clone());
            let scale = self.unit_scale();
            match std::thread::Builder::new()
                .name("source-ahead".into())
                .spawn(move || read_file(format, &path, &select, scale))
            {
                Ok(h) => self.ahead.push_back((next, h)),
                Err(_) => break,
            }
            next += 1;
        }
    }

    /// Scales the image to cd/m², counts bad pixels and makes the frame.
    fn make_frame(&mut self, index: u64, path: &Path, img: HdrImage) -> Result<Frame, IoError> {
        if (img.width, img.height) != (self.width, self.height) {
            return Err(IoError::SizeChanged {
                path: path.to_path_buf(),
                frame: index,
                width: img.width,
                height: img.height,
                expected_width: self.width,
                expected_height: self.height,
            });
        }
        // In cd/m² already (`read_file`).
        let data = img.pixels;
        // Counted by the reader where it could (a positive scale keeps signs
        // and finiteness; a value it overflows to +∞ is the sanitiser's).
        let (nonfinite, negative) = img
            .bad_pixels
            .unwrap_or_else(|| super::exr::count_bad(&data));
        if nonfinite + negative > 0 {
            self.bad.nonfinite += nonfinite;
            self.bad.negative += negative;
            self.bad.frames += 1;
            tracing::debug!(
                "{}: {nonfinite} non-finite and {negative} negative pixels, passed to the model's sanitiser",
                path.display()
            );
        }
        let pts = self.timestamp(index).ok_or_else(|| {
            IoError::options("timestamps", format!("no timestamp for frame {index}"))
        })?;
        Ok(Frame {
            index,
            pts,
            width: img.width,
            height: img.height,
            pixels: FramePixels::Linear {
                space: img.space,
                data,
            },
            white: img.white,
        })
    }
}

impl FrameSource for SequenceSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        if self.next >= self.count {
            if !self.reported {
                self.reported = true;
                let b = self.bad;
                if b.frames > 0 {
                    tracing::info!(
                        "{}: {} non-finite and {} negative pixels in {} of {} frames, passed to the model's sanitiser",
                        self.pattern,
                        b.nonfinite,
                        b.negative,
                        b.frames,
                        self.count
                    );
                }
            }
            return Ok(None);
        }
        let k = self.next;
        self.next += 1;
        if let Some(f) = self.pending.take() {
            self.start_ahead(k + 1);
            return Ok(Some(f));
        }
        let path = self.frame_path(k);
        let img = self.image_ahead(k, &path)?;
        self.make_frame(k, &path, img).map(Some)
    }

    /// Any frame: the next one read is file `start + index`.
    fn seek_frame(&mut self, index: u64, _pts: Timestamp) -> Result<(), IoError> {
        if index >= self.count {
            return Err(IoError::Seek {
                what: self.pattern.to_string(),
                frame: index,
                reason: format!("the sequence has {} frames", self.count),
            });
        }
        if index > 0 {
            self.pending = None;
        }
        self.next = index;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `part` takes a name or an index; `view` a name; both default to none.
    #[test]
    fn part_and_view_keys() {
        let o: SequenceSourceOptions =
            serde_saphyr::from_str("pattern: f_%04d.exr\npart: 4\nview: left\n").unwrap();
        assert_eq!(o.part.as_deref(), Some("4"));
        assert_eq!(o.view.as_deref(), Some("left"));
        let o: SequenceSourceOptions =
            serde_saphyr::from_str("pattern: f_%04d.exr\npart: rgba_left\n").unwrap();
        assert_eq!(o.exr_select().part.as_deref(), Some("rgba_left"));
        let o: SequenceSourceOptions = serde_saphyr::from_str("pattern: f_%04d.exr\n").unwrap();
        assert!(o.exr_select().is_automatic());
        assert!(
            serde_saphyr::from_str::<SequenceSourceOptions>("pattern: x\npart: [1]\n").is_err()
        );
    }
}

//! Image sequences out: OpenEXR ([`ExrSequenceSink`]) and PNG
//! ([`PngSequenceSink`]) frames named by a pattern, with a timestamps CSV.
//!
//! * **Numbering.** The file of an output frame is numbered
//!   `start + frame.index` (`start` defaults to 0), so by default the first
//!   frame of a source is `frame_0000`. Set `start` to the input's first
//!   number to keep the input numbering. Frame indices must increase (a
//!   repeated index would overwrite a frame and is an error).
//! * **Atomic frames.** Each frame is written to a temporary name in the same
//!   folder and renamed into place, so nothing half-written ever sits at a
//!   frame's name.
//! * **Timing.** [`finish`](FrameSink::finish) writes the timestamps CSV
//!   (default `timestamps.csv` in the frames' folder; columns `pts_s` (exact
//!   decimal when the time is a whole number of nanoseconds, else rounded to
//!   1 ns), `file`, and the exact `pts_ticks`, `time_base`), readable by the
//!   sequence source. OpenEXR frames also carry `framesPerSecond` when the
//!   `frames_per_second` option is set and the timestamps are on that rate's
//!   grid.
//! * **Abort.** [`abort`](FrameSink::abort) keeps every frame written so far
//!   (each is complete) and writes their timing to `timestamps.partial.csv`
//!   instead, and removes a `timestamps.csv` left by an earlier run, so that
//!   the folder never looks like a finished sequence. It logs what it kept.
//! * Files matching the pattern that this run does not overwrite are left
//!   alone; the sink warns about them when it is created.

use super::atomic::partial_path;
use super::exr_write::{ExrCompression, ExrWriteOptions, SampleType, write_exr};
use super::pattern::FramePattern;
use super::timestamps::{FrameRate, write_timestamps_csv};
use super::{FrameSink, IoError, OutputFormat, OutputFrame, OutputPixels, SinkSummary, Timestamp};
use crate::io::frame::PixelSpace;
use crate::model::{DisplayPrimaries, Encoding, OutputEncoding};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The file name of the timestamps CSV written next to the frames.
pub const TIMESTAMPS_FILE: &str = "timestamps.csv";

/// Numbering, atomic frame files and the timestamps CSV of an output
/// sequence; the format-specific sinks (and `adaptone sample`) build on it.
#[derive(Debug)]
pub struct SequenceWriter {
    pattern: FramePattern,
    start: u64,
    timestamps: PathBuf,
    rows: Vec<(String, Timestamp)>,
    last_index: Option<u64>,
}

impl SequenceWriter {
    /// Prepares to write frames named by `pattern` (creating its folder),
    /// numbered from `start`, with the timestamps CSV at `timestamps`
    /// (default: [`TIMESTAMPS_FILE`] in the frames' folder). `extensions` are
    /// the file extensions the format accepts (lower case).
    pub fn create(
        pattern: &str,
        start: u64,
        timestamps: Option<&Path>,
        extensions: &[&str],
    ) -> Result<Self, IoError> {
        let pattern = FramePattern::parse(pattern)?;
        let ext = pattern.extension().unwrap_or_default();
        if !extensions.contains(&ext.as_str()) {
            return Err(IoError::Pattern {
                pattern: pattern.as_str().to_string(),
                reason: format!(
                    "the file extension must be {}",
                    extensions
                        .iter()
                        .map(|e| format!(".{e}"))
                        .collect::<Vec<_>>()
                        .join(" or ")
                ),
            });
        }
        let dir = pattern.dir().to_path_buf();
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(&dir).map_err(|e| IoError::write(&dir, e))?;
        }
        let timestamps = timestamps
            .map(Path::to_path_buf)
            .unwrap_or_else(|| dir.join(TIMESTAMPS_FILE));
        if let Ok(existing) = pattern.scan() {
            let stale = existing.range(start..).count();
            if stale > 0 {
                tracing::warn!(
                    "{}: {stale} file(s) already match this pattern; those this run does not \
                     overwrite will remain",
                    pattern
                );
            }
        }
        Ok(SequenceWriter {
            pattern,
            start,
            timestamps,
            rows: Vec::new(),
            last_index: None,
        })
    }

    /// Where the timestamps CSV goes on [`finish`](Self::finish).
    pub fn timestamps_path(&self) -> &Path {
        &self.timestamps
    }

    /// The file of output frame `index`.
    pub fn path(&self, index: u64) -> Result<PathBuf, IoError> {
        let n = self.start.checked_add(index).ok_or_else(|| {
            IoError::write(
                self.pattern.as_str(),
                format!("frame number {} + {index} is out of range", self.start),
            )
        })?;
        Ok(self.pattern.path(n))
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.rows.len() as u64
    }

    /// Writes frame `index` at `pts` through `write`, which is given the final
    /// path and must write it atomically (the writers of this module do).
    /// Returns the path.
    pub fn write(
        &mut self,
        index: u64,
        pts: Timestamp,
        write: impl FnOnce(&Path) -> Result<(), IoError>,
    ) -> Result<PathBuf, IoError> {
        let path = self.path(index)?;
        if let Some(last) = self.last_index
            && index <= last
        {
            return Err(IoError::write(
                &path,
                format!(
                    "frame index {index} comes after frame {last}; output indices must increase"
                ),
            ));
        }
        write(&path)?;
        self.last_index = Some(index);
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        self.rows.push((name, pts));
        Ok(path)
    }

    /// Writes the timestamps CSV; returns its path and the frame count.
    pub fn finish(self) -> Result<SinkSummary, IoError> {
        if let Err(e) = write_timestamps_csv(&self.timestamps, &self.rows) {
            // Every frame is complete; keep their timing as partial if we can.
            let partial = partial_path(&self.timestamps);
            if write_timestamps_csv(&partial, &self.rows).is_ok() {
                tracing::warn!(
                    "{}: {} complete frames; their timestamps are in {}",
                    self.pattern,
                    self.rows.len(),
                    partial.display()
                );
            }
            return Err(e);
        }
        let _ = std::fs::remove_file(partial_path(&self.timestamps));
        tracing::info!(
            "{}: {} frames, timestamps in {}",
            self.pattern,
            self.rows.len(),
            self.timestamps.display()
        );
        Ok(SinkSummary {
            path: self.timestamps,
            frames: self.rows.len() as u64,
        })
    }

    /// Keeps the frames written so far, writes their timing to the partial
    /// CSV and removes a finished-looking CSV of an earlier run.
    pub fn abort(self) -> Result<SinkSummary, IoError> {
        let partial = partial_path(&self.timestamps);
        write_timestamps_csv(&partial, &self.rows)?;
        if self.timestamps.exists() {
            match std::fs::remove_file(&self.timestamps) {
                Ok(()) => tracing::info!("removed {} of an earlier run", self.timestamps.display()),
                Err(e) => tracing::warn!(
                    "cannot remove {} of an earlier run: {e}",
                    self.timestamps.display()
                ),
            }
        }
        match (self.rows.first(), self.rows.last()) {
            (Some(a), Some(b)) => tracing::warn!(
                "{}: output stopped after {} complete frames ({} … {}); their timestamps are in {}",
                self.pattern,
                self.rows.len(),
                a.0,
                b.0,
                partial.display()
            ),
            _ => tracing::warn!("{}: output stopped before the first frame", self.pattern),
        }
        Ok(SinkSummary {
            path: partial,
            frames: self.rows.len() as u64,
        })
    }
}

/// What the values of an OpenEXR output sequence are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExrValues {
    /// Linear BT.709 RGB relative to the display (0 = black, 1 = peak), with
    /// BT.709 chromaticities: for compositing or further grading.
    #[default]
    DisplayLinear,
    /// The encoded display signal (`encoding`), 0…1 from 16-bit code values:
    /// what a PNG would hold, as floats. Not linear light.
    Encoded,
}

/// Options of an OpenEXR output sequence (for the pipeline's YAML).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExrSequenceSinkOptions {
    /// File name pattern of the frames, e.g. `out/frame_%04d.exr` (`.exr`).
    pub pattern: String,
    /// Number of the first file; frame index i is written as `start + i`.
    /// Default 0.
    #[serde(default)]
    pub start: u64,
    /// `display-linear` (default) or `encoded`.
    #[serde(default)]
    pub values: ExrValues,
    /// Signal encoding for `values: encoded`: `srgb` (default) or `bt1886`
    /// (PQ and HLG come from the display, `display.transfer`).
    #[serde(default)]
    pub encoding: OutputEncoding,
    /// Primaries of the RGB values, written as `chromaticities`: the
    /// display's signal primaries (default BT.709).
    #[serde(default)]
    pub primaries: DisplayPrimaries,
    /// `half` (default) or `float`.
    #[serde(default)]
    pub sample_type: SampleType,
    /// Lossless compression: `zip` (default), `zips`, `piz`, `rle`, `none`.
    #[serde(default)]
    pub compression: ExrCompression,
    /// cd/m² of display-linear 1.0 (the display peak), written as
    /// `whiteLuminance`. Default: not written.
    #[serde(default)]
    pub white_luminance: Option<f64>,
    /// Frame rate written as `framesPerSecond` on frames whose timestamps are
    /// on its grid (frame i at t₀ + i/fps). Default: not written (the CSV
    /// has the timing).
    #[serde(default)]
    pub frames_per_second: Option<FrameRate>,
    /// Path of the timestamps CSV. Default: `timestamps.csv` in the frames'
    /// folder.
    #[serde(default)]
    pub timestamps: Option<PathBuf>,
}

impl ExrSequenceSinkOptions {
    /// What the sink made from these options takes.
    pub fn format(&self) -> OutputFormat {
        match self.values {
            ExrValues::DisplayLinear => OutputFormat::DisplayLinear,
            ExrValues::Encoded => OutputFormat::Rgb16(self.encoding),
        }
    }

    /// Options for `pattern`, everything else default.
    pub fn new(pattern: impl Into<String>) -> Self {
        ExrSequenceSinkOptions {
            pattern: pattern.into(),
            start: 0,
            values: ExrValues::default(),
            encoding: OutputEncoding::default(),
            primaries: DisplayPrimaries::default(),
            sample_type: SampleType::default(),
            compression: ExrCompression::default(),
            white_luminance: None,
            frames_per_second: None,
            timestamps: None,
        }
    }
}

/// True when `pts` is exactly `first + k/fps`.
fn on_grid(first: &Timestamp, pts: &Timestamp, k: u64, fps: FrameRate) -> bool {
    // (a − b)·fps.num == k·fps.den, over the common denominator a.den·b.den.
    let (a, b) = (pts, first);
    let lhs = (a.ticks as i128)
        .checked_mul(a.base.num as i128)
        .and_then(|v| v.checked_mul(b.base.den as i128))
        .and_then(|l| {
            (b.ticks as i128)
                .checked_mul(b.base.num as i128)
                .and_then(|v| v.checked_mul(a.base.den as i128))
                .and_then(|r| l.checked_sub(r))
        })
        .and_then(|d| d.checked_mul(fps.num() as i128));
    let rhs = (k as i128)
        .checked_mul(fps.den() as i128)
        .and_then(|v| v.checked_mul(a.base.den as i128))
        .and_then(|v| v.checked_mul(b.base.den as i128));
    matches!((lhs, rhs), (Some(l), Some(r)) if l == r)
}

/// OpenEXR frames out (see the [module docs](self)).
pub struct ExrSequenceSink {
    writer: SequenceWriter,
    opts: ExrSequenceSinkOptions,
    first: Option<(u64, Timestamp)>,
    fps: Option<FrameRate>,
}

impl ExrSequenceSink {
    /// Checks the options and creates the output folder.
    pub fn create(opts: &ExrSequenceSinkOptions) -> Result<Self, IoError> {
        if let Some(w) = opts.white_luminance
            && !(w.is_finite() && w > 0.0)
        {
            return Err(IoError::options(
                "white_luminance",
                format!("must be > 0 cd/m², got {w}"),
            ));
        }
        let writer = SequenceWriter::create(
            &opts.pattern,
            opts.start,
            opts.timestamps.as_deref(),
            &["exr"],
        )?;
        Ok(ExrSequenceSink {
            writer,
            opts: opts.clone(),
            first: None,
            fps: opts.frames_per_second,
        })
    }
}

fn pixels_name(p: &OutputPixels) -> &'static str {
    match p {
        OutputPixels::Rgb8(_) => "8-bit RGB",
        OutputPixels::Rgb16(_) => "16-bit RGB",
        OutputPixels::Linear(_) => "display-linear",
        OutputPixels::Yuv(_) => "Y'CbCr",
        OutputPixels::Yuv8(_) => "8-bit Y'CbCr",
    }
}

impl FrameSink for ExrSequenceSink {
    fn format(&self) -> OutputFormat {
        self.opts.format()
    }

    fn write(&mut self, frame: OutputFrame) -> Result<(), IoError> {
        let path = self.writer.path(frame.index)?;
        let pixels: Vec<[f32; 3]> = match (self.opts.values, frame.pixels) {
            (ExrValues::DisplayLinear, OutputPixels::Linear(v)) => v,
            (ExrValues::Encoded, OutputPixels::Rgb16(v)) => {
                v.iter().map(|p| p.map(|c| c as f32 / 65535.0)).collect()
            }
            (_, other) => {
                let want = match self.opts.values {
                    ExrValues::DisplayLinear => "display-linear",
                    ExrValues::Encoded => "16-bit RGB",
                };
                return Err(IoError::write(
                    &path,
                    format!("this sink takes {want} pixels, got {}", pixels_name(&other)),
                ));
            }
        };
        let (first_index, first_pts) = *self.first.get_or_insert((frame.index, frame.pts));
        if let Some(fps) = self.fps
            && !on_grid(
                &first_pts,
                &frame.pts,
                frame.index.saturating_sub(first_index),
                fps,
            )
        {
            tracing::warn!(
                "{}: frame {} is not on the {fps} frames/s grid; framesPerSecond is not written \
                 from here on (the timestamps CSV has the timing)",
                path.display(),
                frame.index
            );
            self.fps = None;
        }
        let options = ExrWriteOptions {
            sample_type: self.opts.sample_type,
            compression: self.opts.compression,
            space: PixelSpace::LinearRgb(self.opts.primaries.primaries()),
            white_luminance: match self.opts.values {
                ExrValues::DisplayLinear => self.opts.white_luminance,
                ExrValues::Encoded => None,
            },
            adopted_neutral: None,
            frames_per_second: self.fps,
            comments: match self.opts.values {
                ExrValues::DisplayLinear => None,
                ExrValues::Encoded => Some(format!(
                    "encoded display signal ({}), not linear light",
                    self.opts.encoding.name()
                )),
            },
        };
        let (w, h) = (frame.width, frame.height);
        self.writer.write(frame.index, frame.pts, |p| {
            write_exr(p, w, h, &pixels, &options)
        })?;
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<SinkSummary, IoError> {
        self.writer.finish()
    }

    fn abort(self: Box<Self>) -> Result<SinkSummary, IoError> {
        self.writer.abort()
    }
}

/// Options of a PNG output sequence (for the pipeline's YAML).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PngSequenceSinkOptions {
    /// File name pattern of the frames, e.g. `out/frame_%04d.png` (`.png`).
    pub pattern: String,
    /// Number of the first file; frame index i is written as `start + i`.
    /// Default 0.
    #[serde(default)]
    pub start: u64,
    /// Bits per channel: 8 (default) or 16.
    #[serde(default = "default_bits")]
    pub bits: u32,
    /// Signal encoding: `srgb` (default) or `bt1886`; PQ or HLG (16 bits)
    /// come from the display (`display.transfer`).
    #[serde(default)]
    pub encoding: OutputEncoding,
    /// Primaries of the RGB values (the display's signal primaries).
    /// Default BT.709.
    #[serde(default)]
    pub primaries: DisplayPrimaries,
    /// Path of the timestamps CSV. Default: `timestamps.csv` in the frames'
    /// folder.
    #[serde(default)]
    pub timestamps: Option<PathBuf>,
}

impl PngSequenceSinkOptions {
    /// The `cICP` chunk (ITU-T H.273 code points) the frames carry: written
    /// when viewers' sRGB assumption would be wrong (PQ, HLG, or primaries
    /// other than BT.709); `None` for SDR BT.709, which stays as before.
    pub fn cicp(&self) -> Option<super::png::Cicp> {
        let hdr = self.encoding.is_hdr();
        (hdr || self.primaries != DisplayPrimaries::Bt709)
            .then(|| super::png::Cicp::of(self.primaries, self.encoding))
    }
}

fn default_bits() -> u32 {
    8
}

fn png_format(bits: u32, encoding: OutputEncoding) -> OutputFormat {
    match encoding {
        e if bits == 16 => OutputFormat::Rgb16(e),
        OutputEncoding::Sdr(e) => OutputFormat::Rgb8(e),
        // Refused by `create`.
        _ => OutputFormat::Rgb8(Encoding::default()),
    }
}

impl PngSequenceSinkOptions {
    /// What the sink made from these options takes.
    pub fn format(&self) -> OutputFormat {
        png_format(self.bits, self.encoding)
    }

    /// Options for `pattern`, everything else default (8-bit sRGB).
    pub fn new(pattern: impl Into<String>) -> Self {
        PngSequenceSinkOptions {
            pattern: pattern.into(),
            start: 0,
            bits: 8,
            encoding: OutputEncoding::default(),
            primaries: DisplayPrimaries::default(),
            timestamps: None,
        }
    }
}

/// PNG frames out, 8 or 16 bits per channel (see the [module docs](self)).
pub struct PngSequenceSink {
    writer: SequenceWriter,
    bits: u32,
    encoding: OutputEncoding,
    cicp: Option<super::png::Cicp>,
}

impl PngSequenceSink {
    /// Checks the options and creates the output folder.
    pub fn create(opts: &PngSequenceSinkOptions) -> Result<Self, IoError> {
        if opts.bits != 8 && opts.bits != 16 {
            return Err(IoError::options(
                "bits",
                format!("must be 8 or 16, got {}", opts.bits),
            ));
        }
        if opts.bits != 16 && opts.encoding.is_hdr() {
            return Err(IoError::options(
                "bits",
                format!(
                    "{} PNG frames are 16-bit (8 bits band visibly over 10 000 cd/m²), got {}",
                    opts.encoding.name(),
                    opts.bits
                ),
            ));
        }
        let writer = SequenceWriter::create(
            &opts.pattern,
            opts.start,
            opts.timestamps.as_deref(),
            &["png"],
        )?;
        Ok(PngSequenceSink {
            writer,
            bits: opts.bits,
            encoding: opts.encoding,
            cicp: opts.cicp(),
        })
    }
}

impl FrameSink for PngSequenceSink {
    fn format(&self) -> OutputFormat {
        png_format(self.bits, self.encoding)
    }

    fn write(&mut self, frame: OutputFrame) -> Result<(), IoError> {
        let (w, h) = (frame.width, frame.height);
        let pixels = frame.pixels;
        let cicp = self.cicp;
        match (self.bits, &pixels) {
            (8, OutputPixels::Rgb8(v)) => {
                self.writer.write(frame.index, frame.pts, |p| {
                    super::png::write_png8_cicp(p, w, h, v, cicp)
                })?;
            }
            (16, OutputPixels::Rgb16(v)) => {
                self.writer.write(frame.index, frame.pts, |p| {
                    super::png::write_png16_cicp(p, w, h, v, cicp)
                })?;
            }
            (bits, other) => {
                return Err(IoError::write(
                    self.writer.path(frame.index)?,
                    format!(
                        "this sink takes {bits}-bit RGB pixels, got {}",
                        pixels_name(other)
                    ),
                ));
            }
        }
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<SinkSummary, IoError> {
        self.writer.finish()
    }

    fn abort(self: Box<Self>) -> Result<SinkSummary, IoError> {
        self.writer.abort()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::TimeBase;

    #[test]
    fn grid() {
        let fps = FrameRate::new(24000, 1001).unwrap();
        let t0 = fps.timestamp(0);
        assert!(on_grid(&t0, &fps.timestamp(5), 5, fps));
        assert!(!on_grid(&t0, &fps.timestamp(6), 5, fps));
        // The same instants in another base are on the grid too.
        let ms = TimeBase::new(1, 1000).unwrap();
        let r = FrameRate::new(25, 1).unwrap();
        assert!(on_grid(
            &Timestamp::new(1000, ms),
            &Timestamp::new(1080, ms),
            2,
            r
        ));
        assert!(!on_grid(
            &Timestamp::new(0, ms),
            &Timestamp::new(41, ms),
            1,
            fps
        ));
    }
}

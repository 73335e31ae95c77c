//! From a validated [`PipelineSpec`] to the concrete source, sink and kernel.

use super::config::{InputSpec, OutputSpec, PipelineSpec};
use crate::io::guard::{self, Inputs};
use crate::io::lock::OutputLock;
use crate::io::sequence::SequenceSource;
use crate::io::sequence_sink::{ExrSequenceSink, ExrValues, PngSequenceSink};
use crate::io::timestamps::FrameRate;
use crate::io::video::{Container, StreamPlan, VideoSink, VideoSource, remux};
use crate::io::{
    FrameSink, FrameSource, IoError, OutputFormat, OutputFrame, OutputPixels, SinkSummary,
    SourceInfo,
};
use crate::kernel::Kernel;
use std::path::Path;
use std::sync::Arc;

/// An opened input and what is known of it before the first frame.
pub struct OpenedSource {
    pub source: Box<dyn FrameSource>,
    pub info: SourceInfo,
    /// The constant frame rate, when the source has one (a hint for sinks;
    /// timestamps always come from the frames).
    pub frame_rate: Option<FrameRate>,
}

/// What is known before any frame is read: the checks passed, and what of
/// a video input goes into a video output besides the video.
#[derive(Clone, Debug, Default)]
pub struct Preflight {
    pub streams: Option<StreamPlan>,
}

impl Preflight {
    /// The one warning line naming what is not carried over, if anything.
    pub fn warning(&self) -> Option<String> {
        self.streams.as_ref().and_then(|p| p.dropped_warning())
    }
}

/// The timestamps CSV a sequence output writes.
pub(crate) fn sequence_timestamps(
    pattern: &str,
    explicit: &Option<std::path::PathBuf>,
) -> std::path::PathBuf {
    explicit.clone().unwrap_or_else(|| {
        Path::new(pattern)
            .parent()
            .unwrap_or(Path::new(""))
            .join("timestamps.csv")
    })
}

/// The checks of a pipeline before anything is opened for writing: no
/// output is one of the inputs (by device and inode: links and `..` are
/// seen through), and the input's other streams fit the output container
/// (video to video). These are configuration errors (exit 2).
pub fn preflight(spec: &PipelineSpec) -> Result<Preflight, IoError> {
    let mut inputs = Inputs::default();
    match &spec.input {
        InputSpec::Video { path, .. } => inputs.add(path),
        InputSpec::Sequence(o) => {
            inputs.add_sequence(&o.pattern);
            if let Some(t) = &o.timestamps {
                inputs.add(t);
            }
        }
        InputSpec::Synthetic(_) => {}
    }
    if let Some(t) = &spec.trace {
        inputs.refuse("trace", t)?;
    }
    if let Some(p) = &spec.plot {
        inputs.refuse("plot", p)?;
    }
    let mut streams = None;
    match &spec.output {
        OutputSpec::Video { path, options } => {
            inputs.refuse("output.path", path)?;
            if let InputSpec::Video { path: input, .. } = &spec.input
                && let Some(container) = Container::from_path(path)
            {
                streams = Some(remux::plan(
                    input,
                    path,
                    container,
                    &spec.streams,
                    options.keep_start_time,
                )?);
            }
        }
        OutputSpec::ExrSequence(o) => {
            inputs.refuse_pattern("output.path", &o.pattern)?;
            inputs.refuse(
                "output.timestamps",
                &sequence_timestamps(&o.pattern, &o.timestamps),
            )?;
        }
        OutputSpec::PngSequence(o) => {
            inputs.refuse_pattern("output.path", &o.pattern)?;
            inputs.refuse(
                "output.timestamps",
                &sequence_timestamps(&o.pattern, &o.timestamps),
            )?;
        }
        OutputSpec::Null => {}
    }
    Ok(Preflight { streams })
}

/// The names a run writes, each to be claimed for the run's duration (see
/// [`crate::io::lock`]): the video file, or a sequence's pattern and its
/// timestamps CSV; and the trace.
pub fn output_names(spec: &PipelineSpec) -> Vec<std::path::PathBuf> {
    let mut names = Vec::new();
    match &spec.output {
        OutputSpec::Video { path, .. } => names.push(path.clone()),
        OutputSpec::ExrSequence(o) => {
            names.push(std::path::PathBuf::from(&o.pattern));
            names.push(sequence_timestamps(&o.pattern, &o.timestamps));
        }
        OutputSpec::PngSequence(o) => {
            names.push(std::path::PathBuf::from(&o.pattern));
            names.push(sequence_timestamps(&o.pattern, &o.timestamps));
        }
        OutputSpec::Null => {}
    }
    if let Some(t) = &spec.trace {
        names.push(t.clone());
    }
    names
}

/// Claims every output of a run ([`output_names`]): fails with
/// [`IoError::InUse`] naming the other run's process when one of them is
/// being written by another run, before anything is touched.
pub fn claim_outputs(spec: &PipelineSpec) -> Result<Vec<OutputLock>, IoError> {
    let names = output_names(spec);
    crate::io::lock::claim_all(names.iter().map(|p| p.as_path()))
}

/// The container tags every video output gets: the tool and its settings
/// (the video stream's `encoder` tag is the sink's own).
pub fn output_tags(spec: &PipelineSpec) -> Vec<(String, String)> {
    let tool = format!("adaptone {}", env!("CARGO_PKG_VERSION"));
    let file = Path::new(&spec.source)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| spec.source.clone());
    let output = match &spec.output {
        OutputSpec::Video { options, .. } => format!(
            "{:?} {}-bit{}",
            options.codec,
            options.bits,
            match options.codec {
                crate::io::video::VideoCodec::Prores => " 422 HQ".to_string(),
                _ if options.lossless => " lossless".to_string(),
                _ => format!(" crf {} preset {}", options.crf, options.preset),
            }
        )
        .to_lowercase(),
        other => other.describe(),
    };
    let comment = format!(
        "tone-mapped by {tool} (time-dependent eye model of Artusi, Faisstnauer and Wilkie): pipeline {file}; \
         display peak {} cd/m², adaptation {}; kernel {:?} (max ΔE00 {}); {output}",
        spec.display.peak, spec.display.adaptation, spec.kernel.mode, spec.kernel.max_delta_e
    );
    // Non-default displays say which (SDR BT.709 files keep their tag as before).
    let comment = match display_note(spec) {
        Some(_) => format!(
            "{comment}; display {} {} in {}, black {} cd/m²",
            spec.display.primaries.label(),
            spec.display
                .transfer
                .map(|t| t.encoding().name())
                .unwrap_or("sdr"),
            spec.display.container().label(),
            spec.display.black
        ),
        None => comment,
    };
    vec![("comment".into(), comment)]
}

/// One line about a display other than the default SDR BT.709 one: what
/// the output signal is, and what of the fast paths declines it (the
/// trace's `kernel` column says what mapped each frame).
pub fn display_note(spec: &PipelineSpec) -> Option<String> {
    let d = &spec.display;
    if d.transfer.is_none() && d.primaries == crate::model::DisplayPrimaries::Bt709 {
        return None;
    }
    let t = d
        .transfer
        .map(|t| t.encoding().name())
        .unwrap_or("the output's SDR encoding");
    let fast = if spec.kernel.mode == crate::kernel::KernelMode::Reference {
        String::new()
    } else if d.is_hdr() {
        format!(
            "; kernel {}: the fused Y'CbCr pass and the tables decline PQ/HLG displays, \
             simd maps them (PQ through a table of the display, HLG in f64)",
            format!("{:?}", spec.kernel.mode).to_lowercase()
        )
    } else {
        "; the fused Y'CbCr pass declines a wide-gamut display (tables and simd map it)".into()
    };
    Some(format!(
        "display: {} gamut in a {} signal, {t}, peak {} cd/m², black {} cd/m²{fast}",
        d.primaries.label(),
        d.container().label(),
        d.peak,
        d.black
    ))
}

/// Opens the input of a pipeline.
pub fn open_source(spec: &PipelineSpec) -> Result<OpenedSource, IoError> {
    let (source, frame_rate): (Box<dyn FrameSource>, Option<FrameRate>) = match &spec.input {
        InputSpec::Video { path, options } => {
            let s = VideoSource::open(path, options)?;
            let rate = s.frame_rate().and_then(|(n, d)| FrameRate::new(n, d));
            (Box::new(s), rate)
        }
        InputSpec::Sequence(options) => {
            let s = SequenceSource::open(options)?;
            let rate = s.frame_rate();
            (Box::new(s), rate)
        }
        InputSpec::Synthetic(scene) => {
            // Rendering is the source stage's work: give it the same threads
            // as a worker pool (the scenes are bit-identical for any count).
            let s = scene.open()?.with_threads(spec.workers);
            let rate = s.frame_rate();
            (Box::new(s), rate)
        }
    };
    let info = source.info().clone();
    Ok(OpenedSource {
        source,
        info,
        frame_rate,
    })
}

fn make_parent(path: &Path) -> Result<(), IoError> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => std::fs::create_dir_all(dir)
            .map_err(|e| IoError::write(dir, format!("cannot create the folder: {e}"))),
        _ => Ok(()),
    }
}

/// Creates the output of a pipeline for an opened source.
/// Creates the output of a pipeline for an opened source; `streams` is the
/// plan of [`preflight`] (what of a video input goes through). Temporary
/// files that a killed earlier run of the same output left are removed
/// first (named in a warning).
pub fn create_sink(
    spec: &PipelineSpec,
    src: &OpenedSource,
    streams: Option<StreamPlan>,
) -> Result<Box<dyn FrameSink>, IoError> {
    let (w, h) = (src.info.width, src.info.height);
    match &spec.output {
        OutputSpec::Video { path, .. } => {
            guard::remove_stale_temps_of(path);
        }
        OutputSpec::ExrSequence(o) => {
            guard::remove_stale_temps_of_pattern(&o.pattern);
        }
        OutputSpec::PngSequence(o) => {
            guard::remove_stale_temps_of_pattern(&o.pattern);
        }
        OutputSpec::Null => {}
    }
    if let Some(t) = &spec.trace {
        guard::remove_stale_temps_of(t);
    }
    match &spec.output {
        OutputSpec::Video { path, options } => {
            make_parent(path)?;
            let mut sink = VideoSink::create(path, w, h, options)?;
            sink.set_tags(output_tags(spec));
            if let Some(plan) = streams {
                sink.set_streams(plan);
            }
            if let Some(r) = src.frame_rate {
                sink.set_frame_rate_hint(r.num(), r.den());
            }
            Ok(Box::new(sink))
        }
        OutputSpec::ExrSequence(options) => {
            make_parent(Path::new(&options.pattern))?;
            let mut o = options.clone();
            o.frames_per_second = src.frame_rate;
            if o.values == ExrValues::DisplayLinear && o.white_luminance.is_none() {
                // Display-linear 1.0 is the display's peak.
                o.white_luminance = Some(spec.display.peak);
            }
            Ok(Box::new(ExrSequenceSink::create(&o)?))
        }
        OutputSpec::PngSequence(options) => {
            make_parent(Path::new(&options.pattern))?;
            Ok(Box::new(PngSequenceSink::create(options)?))
        }
        OutputSpec::Null => Ok(Box::new(NullSink::for_display(&spec.display))),
    }
}

/// What the pipeline's output takes from the tone-mapping stage (the
/// format of the sink [`create_sink`] makes), known without creating it.
pub fn output_format(spec: &PipelineSpec) -> OutputFormat {
    match &spec.output {
        OutputSpec::Video { options, .. } => options.format(),
        OutputSpec::ExrSequence(o) => o.format(),
        OutputSpec::PngSequence(o) => o.format(),
        OutputSpec::Null => NullSink::default().format(),
    }
}

/// The kernel of a pipeline (`kernel:` section; default `auto`).
pub fn kernel(spec: &PipelineSpec) -> Arc<dyn Kernel> {
    Arc::from(crate::kernel::auto::kernel_for(spec.kernel))
}

/// Discards every frame (benchmarks: the pipeline without an encoder). It
/// asks for what the video sink takes (8-bit BT.709 4:2:0 Y'CbCr; 10-bit
/// PQ/HLG for an HDR display), so a run to null does the same work as a run
/// to video, minus the encoder.
#[derive(Debug, Default)]
pub struct NullSink {
    frames: u64,
    /// The HDR display's encoding, if any.
    hdr: Option<crate::model::OutputEncoding>,
}

impl NullSink {
    /// The null sink of a run on `display`.
    pub fn for_display(display: &crate::model::Display) -> Self {
        NullSink {
            frames: 0,
            hdr: display
                .transfer
                .map(|t| t.encoding())
                .filter(|e| e.is_hdr()),
        }
    }
}

impl FrameSink for NullSink {
    fn format(&self) -> OutputFormat {
        match self.hdr {
            Some(encoding) => OutputFormat::Yuv {
                bits: 10,
                chroma: crate::io::Chroma::Cs420,
                encoding,
            },
            None => OutputFormat::Yuv {
                bits: 8,
                chroma: crate::io::Chroma::Cs420,
                encoding: crate::model::Encoding::Bt1886.into(),
            },
        }
    }
    fn write(&mut self, _frame: OutputFrame) -> Result<(), IoError> {
        self.frames += 1;
        Ok(())
    }
    fn write_returning(&mut self, frame: OutputFrame) -> Result<Option<OutputPixels>, IoError> {
        self.frames += 1;
        Ok(Some(frame.pixels))
    }
    fn finish(self: Box<Self>) -> Result<SinkSummary, IoError> {
        Ok(SinkSummary {
            path: "(null)".into(),
            frames: self.frames,
        })
    }
    fn abort(self: Box<Self>) -> Result<SinkSummary, IoError> {
        self.finish()
    }
}

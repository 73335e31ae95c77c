//! From a validated [`PipelineSpec`] to the concrete source, sink and kernel.

use super::config::{InputSpec, OutputSpec, PipelineSpec};
use crate::io::sequence::SequenceSource;
use crate::io::sequence_sink::{ExrSequenceSink, ExrValues, PngSequenceSink};
use crate::io::timestamps::FrameRate;
use crate::io::video::{VideoSink, VideoSource};
use crate::io::{
    FrameSink, FrameSource, IoError, OutputFormat, OutputFrame, SinkSummary, SourceInfo,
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
pub fn create_sink(spec: &PipelineSpec, src: &OpenedSource) -> Result<Box<dyn FrameSink>, IoError> {
    let (w, h) = (src.info.width, src.info.height);
    match &spec.output {
        OutputSpec::Video { path, options } => {
            make_parent(path)?;
            let mut sink = VideoSink::create(path, w, h, options)?;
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
        OutputSpec::Null => Ok(Box::new(NullSink::default())),
    }
}

/// The kernel of a pipeline (`kernel:` section; default `auto`).
pub fn kernel(spec: &PipelineSpec) -> Arc<dyn Kernel> {
    Arc::from(crate::kernel::auto::kernel_for(spec.kernel))
}

/// Discards every frame (benchmarks: the pipeline without an encoder). It
/// asks for what the video sink takes (8-bit BT.709 4:2:0 Y'CbCr), so a run
/// to null does the same work as a run to video, minus the encoder.
#[derive(Debug, Default)]
pub struct NullSink {
    frames: u64,
}

impl FrameSink for NullSink {
    fn format(&self) -> OutputFormat {
        OutputFormat::Yuv {
            bits: 8,
            chroma: crate::io::Chroma::Cs420,
            encoding: crate::model::Encoding::Bt1886,
        }
    }
    fn write(&mut self, _frame: OutputFrame) -> Result<(), IoError> {
        self.frames += 1;
        Ok(())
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

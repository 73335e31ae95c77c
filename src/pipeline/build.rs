//! From a validated [`PipelineSpec`] to the concrete source, sink and kernel.

use super::config::{InputSpec, OutputSpec, PipelineSpec};
use crate::io::{FrameSink, FrameSource, SourceInfo};
use crate::kernel::Kernel;
use std::sync::Arc;

/// Opens the input of a pipeline.
pub fn open_source(spec: &PipelineSpec) -> anyhow::Result<Box<dyn FrameSource>> {
    match &spec.input {
        InputSpec::Video { .. } => anyhow::bail!("video input is not wired yet"),
        InputSpec::Sequence { .. } => anyhow::bail!("sequence input is not wired yet"),
        InputSpec::Synthetic { .. } => anyhow::bail!("synthetic input is not wired yet"),
    }
}

/// Creates the output of a pipeline for a source.
pub fn create_sink(spec: &PipelineSpec, _info: &SourceInfo) -> anyhow::Result<Box<dyn FrameSink>> {
    match &spec.output {
        OutputSpec::Video { .. } => anyhow::bail!("video output is not wired yet"),
        OutputSpec::ExrSequence { .. } | OutputSpec::PngSequence { .. } => {
            anyhow::bail!("sequence output is not wired yet")
        }
        OutputSpec::Null => Ok(Box::new(NullSink::default())),
    }
}

/// The kernel of a pipeline.
pub fn kernel(_spec: &PipelineSpec) -> Arc<dyn Kernel> {
    Arc::new(crate::kernel::reference::Reference)
}

/// Discards every frame (benchmarks: the pipeline without an encoder).
#[derive(Debug, Default)]
pub struct NullSink {
    frames: u64,
}

impl FrameSink for NullSink {
    fn format(&self) -> crate::io::OutputFormat {
        crate::io::OutputFormat::Rgb8(crate::model::Encoding::Srgb)
    }
    fn write(&mut self, _frame: crate::io::OutputFrame) -> Result<(), crate::io::IoError> {
        self.frames += 1;
        Ok(())
    }
    fn finish(self: Box<Self>) -> Result<crate::io::SinkSummary, crate::io::IoError> {
        Ok(crate::io::SinkSummary {
            path: "(null)".into(),
            frames: self.frames,
        })
    }
    fn abort(self: Box<Self>) -> Result<crate::io::SinkSummary, crate::io::IoError> {
        self.finish()
    }
}

//! The streaming pipeline: YAML configuration, the stages and their wiring
//! (`docs/ARCHITECTURE.md`).

pub mod actor;
pub mod budget;
pub mod build;
pub mod checkpoint;
pub mod config;
pub mod control;
pub mod recycle;
pub mod run;
pub mod split;
pub mod stats;
pub mod tonemap;
pub mod usage;
pub mod white;

pub use control::{Control, Stage, StageError};
pub use run::{Progress, RunError, RunReport, RunSettings, frames_in_flight_bound, run};

use std::sync::Arc;

/// Why a pipeline did not complete.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// A check before anything is written failed: the output would
    /// overwrite the input, or a stream cannot go into the output container
    /// (a configuration error).
    #[error("{0}")]
    Preflight(crate::io::IoError),
    /// The input could not be opened or the output created.
    #[error("{0}")]
    Open(#[from] crate::io::IoError),
    /// The run failed or was interrupted (its partial outputs are kept).
    #[error("{0}")]
    Run(#[from] RunError),
}

/// Opens a validated pipeline's source, sink and kernel and runs it;
/// `on_open` sees the source's description before the first frame.
pub fn run_spec(
    spec: &config::PipelineSpec,
    progress: Progress,
    handle_signals: bool,
    on_open: impl FnOnce(&crate::io::SourceInfo),
) -> Result<RunReport, PipelineError> {
    let pre = build::preflight(spec).map_err(PipelineError::Preflight)?;
    if let Some(w) = pre.warning() {
        tracing::warn!("{w}");
    }
    // Held until the run is over: a second run on the same output fails here.
    let _claims = build::claim_outputs(spec)?;
    let opened = build::open_source(spec)?;
    on_open(&opened.info);
    let sink = build::create_sink(spec, &opened, pre.streams)?;
    let kernel = build::kernel(spec);
    let settings = RunSettings {
        model: spec.model.clone(),
        display: spec.display,
        trace: spec.trace.clone(),
        workers: spec.workers,
        queue: spec.queue,
        progress,
        handle_signals,
        kernel: spec.kernel,
        resume: None,
    };
    Ok(run(
        opened.source,
        sink,
        kernel,
        settings,
        Arc::new(Control::default()),
    )?)
}

//! The streaming pipeline: YAML configuration, the stages and their wiring
//! (`docs/ARCHITECTURE.md`).

pub mod actor;
pub mod build;
pub mod config;
pub mod control;
pub mod run;

pub use control::{Control, Stage, StageError};
pub use run::{Progress, RunError, RunReport, RunSettings, frames_in_flight_bound, run};

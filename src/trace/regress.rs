//! Frame-timing regression runs (`adaptone regress FILE`): run a list of
//! pipelines and compare each trace with a golden one kept in the repository.
//!
//! ```yaml
//! tolerances: { "*": { rel: 1e-9 } }      # for every run (default: trace diff's)
//! runs:
//!   - name: tunnel
//!     pipeline: tunnel.yaml                # relative to this file
//!     set: ["input.width=96", "input.height=54", "output={kind: null}"]
//!     golden: ../tests/golden/tunnel.trace.csv
//!     tolerances: { a_cone: { rel: 1e-6 } }  # optional, per run
//! ```

use super::Trace;
use super::diff::{DiffOptions, DiffReport, Tolerance, diff};
use super::frames::{FrameTolerance, FramesReport, compare_frames};
use crate::pipeline::config;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct RegressFile {
    #[serde(default)]
    pub tolerances: BTreeMap<String, Tolerance>,
    pub runs: Vec<RegressRun>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct RegressRun {
    pub name: String,
    pub pipeline: PathBuf,
    #[serde(default)]
    pub set: Vec<String>,
    pub golden: PathBuf,
    #[serde(default)]
    pub tolerances: BTreeMap<String, Tolerance>,
    /// Golden output frames (a folder of PNG files): the run's output is
    /// redirected to a PNG sequence and compared frame by frame (ΔE₀₀,
    /// default limits mean 0.3 / p99 1 / max 2).
    pub frames: Option<PathBuf>,
}

/// The outcome of one run.
#[derive(Debug)]
pub enum RunOutcome {
    /// Compared with the golden trace (and frames, when the run has them).
    Compared(Box<DiffReport>, Option<Box<FramesReport>>),
    /// `--bless`: the golden trace was (re)written.
    Blessed { frames: usize },
    /// The pipeline could not run, or a trace could not be read.
    Error(String),
}

impl RunOutcome {
    pub fn passed(&self) -> bool {
        match self {
            RunOutcome::Compared(r, f) => r.passed() && f.as_ref().is_none_or(|f| f.passed()),
            RunOutcome::Blessed { .. } => true,
            RunOutcome::Error(_) => false,
        }
    }
}

/// Reads a regression file (errors with line:column, like pipeline files).
pub fn load(path: &Path) -> Result<RegressFile, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    serde_saphyr::from_str(&text).map_err(|e| {
        let name = path.display().to_string();
        let opts = serde_saphyr::render_options! { source_name: Some(&name) };
        e.render_with_options(opts)
    })
}

/// Runs every entry; `bless` rewrites the golden traces instead of comparing.
pub fn run_all(
    path: &Path,
    file: &RegressFile,
    bless: bool,
    scratch: &Path,
) -> Vec<(String, RunOutcome)> {
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    file.runs
        .iter()
        .map(|r| (r.name.clone(), run_one(&base, file, r, bless, scratch)))
        .collect()
}

fn run_one(
    base: &Path,
    file: &RegressFile,
    r: &RegressRun,
    bless: bool,
    scratch: &Path,
) -> RunOutcome {
    let trace = scratch.join(format!("{}.trace.csv", sanitize(&r.name)));
    let mut sets = r.set.clone();
    sets.push(format!("trace={}", trace.display()));
    sets.push("plot=null".into());
    let frames_dir = scratch.join(format!("{}-frames", sanitize(&r.name)));
    if r.frames.is_some() {
        sets.push(format!(
            "output={{kind: png-sequence, path: '{}'}}",
            frames_dir.join("frame_%04d.png").display()
        ));
    }
    let pipeline = base.join(&r.pipeline);
    let spec = match config::load(&pipeline, &sets) {
        Ok(s) => s,
        Err(e) => return RunOutcome::Error(e.to_string()),
    };
    if let Err(e) =
        crate::pipeline::run_spec(&spec, crate::pipeline::Progress::Quiet, false, |_| {})
    {
        return RunOutcome::Error(format!("{}: {e}", pipeline.display()));
    }
    let golden_path = base.join(&r.golden);
    let new = match Trace::read(&trace) {
        Ok(t) => t,
        Err(e) => return RunOutcome::Error(e.to_string()),
    };
    if bless {
        if let Some(dir) = golden_path.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        if let Err(e) = std::fs::copy(&trace, &golden_path) {
            return RunOutcome::Error(format!("{}: cannot write: {e}", golden_path.display()));
        }
        if let Some(gf) = &r.frames {
            let gf = base.join(gf);
            let _ = std::fs::remove_dir_all(&gf);
            if let Err(e) = copy_dir(&frames_dir, &gf) {
                return RunOutcome::Error(format!("{}: cannot write: {e}", gf.display()));
            }
        }
        return RunOutcome::Blessed { frames: new.len() };
    }
    let golden = match Trace::read(&golden_path) {
        Ok(t) => t,
        Err(e) => return RunOutcome::Error(format!("{e} (make it with --bless)")),
    };
    let mut tolerances = file.tolerances.clone();
    tolerances.extend(r.tolerances.clone());
    let report = diff(
        &golden,
        &new,
        &DiffOptions {
            tolerances,
            params: None,
        },
    );
    let frames = match &r.frames {
        None => None,
        Some(gf) => match compare_frames(
            &base.join(gf),
            &golden,
            &frames_dir,
            &new,
            crate::model::Encoding::Srgb,
            FrameTolerance::default(),
            false,
        ) {
            Ok(f) => Some(Box::new(f)),
            Err(e) => return RunOutcome::Error(format!("frames: {e}")),
        },
    };
    RunOutcome::Compared(Box::new(report), frames)
}

fn copy_dir(from: &Path, to: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(to)?;
    for e in std::fs::read_dir(from)? {
        let p = e?.path();
        if p.is_file()
            && let Some(name) = p.file_name()
        {
            std::fs::copy(&p, to.join(name))?;
        }
    }
    Ok(())
}

fn sanitize(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

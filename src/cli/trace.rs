//! `adaptone trace diff GOLDEN.csv NEW.csv`

use super::{CliResult, Failure};
use adaptone::trace::Trace;
use adaptone::trace::diff::{DiffOptions, Tolerance, diff};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(clap::Subcommand, Debug)]
pub enum TraceCommand {
    /// Compare a trace against a golden one, aligned by presentation time.
    /// Exit 0 within tolerance, 1 when not, 2 on unreadable input.
    Diff(DiffArgs),
}

#[derive(clap::Args, Debug)]
pub struct DiffArgs {
    pub golden: PathBuf,
    pub new: PathBuf,
    /// Tolerance of a column: `COL=rel:1e-3`, `COL=abs:1e-9,rel:1e-6`, or
    /// `*=…` for every continuous column (repeatable).
    #[arg(long = "tol", value_name = "COL=SPEC")]
    pub tol: Vec<String>,
    /// A YAML file mapping column names to `{abs: …, rel: …}`.
    #[arg(long, value_name = "FILE")]
    pub tolerances: Option<PathBuf>,
}

pub fn run(cmd: TraceCommand) -> CliResult {
    match cmd {
        TraceCommand::Diff(a) => run_diff(a),
    }
}

/// Tolerances from `--tolerances FILE` then `--tol` flags (flags win).
pub fn tolerances(
    file: Option<&PathBuf>,
    flags: &[String],
) -> Result<BTreeMap<String, Tolerance>, Failure> {
    let mut t = BTreeMap::new();
    if let Some(f) = file {
        let text = std::fs::read_to_string(f)
            .map_err(|e| Failure::usage(anyhow::anyhow!("{}: cannot read: {e}", f.display())))?;
        let m: BTreeMap<String, Tolerance> = serde_saphyr::from_str(&text)
            .map_err(|e| Failure::usage(anyhow::anyhow!("{}: {e}", f.display())))?;
        t.extend(m);
    }
    for flag in flags {
        let (col, spec) = flag
            .split_once('=')
            .ok_or_else(|| Failure::usage(anyhow::anyhow!("--tol {flag}: expected COL=SPEC")))?;
        let tol = Tolerance::parse(spec)
            .map_err(|e| Failure::usage(anyhow::anyhow!("--tol {flag}: {e}")))?;
        t.insert(col.trim().to_string(), tol);
    }
    Ok(t)
}

fn run_diff(a: DiffArgs) -> CliResult {
    let opts = DiffOptions {
        tolerances: tolerances(a.tolerances.as_ref(), &a.tol)?,
        params: None,
    };
    let golden = Trace::read(&a.golden).map_err(Failure::usage)?;
    let new = Trace::read(&a.new).map_err(Failure::usage)?;
    let report = diff(&golden, &new, &opts);
    print!(
        "{}",
        report.render(
            &a.golden.display().to_string(),
            &a.new.display().to_string()
        )
    );
    if report.passed() {
        Ok(())
    } else {
        Err(Failure {
            code: 1,
            error: anyhow::anyhow!("traces differ beyond tolerance"),
        })
    }
}

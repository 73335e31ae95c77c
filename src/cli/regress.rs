//! `adaptone regress FILE [--bless]`

use super::{CliResult, Failure};
use adaptone::trace::regress::{self, RunOutcome};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The regression file (YAML): pipelines and their golden traces.
    pub file: PathBuf,
    /// Rewrite the golden traces from this run (on purpose, after a change
    /// whose effect was checked).
    #[arg(long)]
    pub bless: bool,
    /// Print the full diff of every run, not only of the failing ones.
    #[arg(long, short)]
    pub verbose: bool,
}

pub fn run(a: Args) -> CliResult {
    let file = regress::load(&a.file).map_err(|e| Failure::usage(anyhow::anyhow!(e)))?;
    let scratch = tempfile_dir()?;
    let results = regress::run_all(&a.file, &file, a.bless, scratch.path());
    let mut failed = 0;
    for (name, outcome) in &results {
        match outcome {
            RunOutcome::Compared(r, frames) => {
                let verdict = if outcome.passed() { "ok" } else { "DIFFERENT" };
                let pixels = frames
                    .as_ref()
                    .map(|f| {
                        format!(
                            ", frames ΔE₀₀ worst max {:.3}",
                            f.worst.as_ref().map_or(0.0, |w| w.delta_e.max)
                        )
                    })
                    .unwrap_or_default();
                println!(
                    "{name}: {verdict} ({} frames, {} matched, {} interpolated{pixels})",
                    r.golden_frames, r.matched, r.interpolated
                );
                if !r.passed() || a.verbose {
                    println!("{}", r.render("golden", "new"));
                }
                if let Some(f) = frames
                    && (!f.passed() || a.verbose)
                {
                    println!("{}", f.render());
                }
            }
            RunOutcome::Blessed { frames } => {
                println!("{name}: golden rewritten ({frames} frames)")
            }
            RunOutcome::Error(e) => println!("{name}: ERROR {e}"),
        }
        if !outcome.passed() {
            failed += 1;
        }
    }
    println!("{} runs, {} failed", results.len(), failed);
    if failed > 0 {
        return Err(Failure {
            code: 1,
            error: anyhow::anyhow!("{failed} regression runs failed"),
        });
    }
    Ok(())
}

/// A scratch folder for the runs' traces, removed afterwards.
fn tempfile_dir() -> Result<TempDir, Failure> {
    let p = std::env::temp_dir().join(format!("adaptone-regress-{}", std::process::id()));
    std::fs::create_dir_all(&p)
        .map_err(|e| Failure::processing(anyhow::anyhow!("{}: {e}", p.display())))?;
    Ok(TempDir(p))
}

struct TempDir(PathBuf);

impl TempDir {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

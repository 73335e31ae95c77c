//! `adaptone run FILE` and `adaptone check FILE`.

use super::{CliResult, Failure};
use adaptone::model::statistic::{StatStride, cell_count};
use adaptone::pipeline::config::{self, PipelineSpec};
use adaptone::pipeline::{self as pl, PipelineError, Progress, RunError};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The pipeline file (YAML).
    pub file: PathBuf,
    /// Override a key of the file, e.g. `--set display.peak=200` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// The pipeline file (YAML).
    pub file: PathBuf,
    /// Override a key of the file, e.g. `--set display.peak=200` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

fn load(file: &std::path::Path, sets: &[String]) -> Result<PipelineSpec, Failure> {
    config::load(file, sets).map_err(Failure::usage)
}

pub fn check(args: CheckArgs) -> CliResult {
    let spec = load(&args.file, &args.sets)?;
    let pre = pl::build::preflight(&spec).map_err(Failure::usage)?;
    println!("{}: ok", args.file.display());
    println!("  input:   {}", spec.input.describe());
    let init = match spec.model.init {
        adaptone::model::Init::Steady => "steady (adapted to the first frame)".to_string(),
        adaptone::model::Init::Dark => "dark-adapted".to_string(),
        adaptone::model::Init::Given(s) => {
            format!(
                "given (A {} / {} cd/m², B {} / {})",
                s.a_cone, s.a_rod, s.b_cone, s.b_rod
            )
        }
    };
    println!("  model:   {init}");
    println!(
        "  display: peak {} cd/m², flare {}, adaptation {}",
        spec.display.peak, spec.display.flare, spec.display.adaptation
    );
    if let Some(note) = adaptone::pipeline::build::display_note(&spec) {
        println!("           {}", note.trim_start_matches("display: "));
    }
    println!("  output:  {}", spec.output.describe());
    if let Some(plan) = &pre.streams {
        println!("  streams: {}", plan.describe());
        if let Some(w) = plan.dropped_warning() {
            println!("           {w}");
        }
    }
    if let Some(t) = &spec.trace {
        println!("  trace:   {}", t.display());
    }
    println!("  workers: {}, queue: {}", spec.workers, spec.queue);
    Ok(())
}

pub fn run(args: RunArgs, quiet: bool) -> CliResult {
    let spec = load(&args.file, &args.sets)?;
    if matches!(
        spec.output,
        adaptone::pipeline::config::OutputSpec::Video { .. }
    ) {
        no_huge_pages_for_the_encoder();
    }
    let progress = if quiet {
        Progress::Quiet
    } else if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        Progress::Bar
    } else {
        Progress::Log
    };
    // The plot is drawn after the run: claim its name for the whole run too.
    let _plot_claim = match &spec.plot {
        Some(p) => Some(adaptone::io::lock::OutputLock::claim(p).map_err(Failure::processing)?),
        None => None,
    };
    let result = pl::run_spec(&spec, progress, true, |info| {
        if !quiet {
            tracing::info!(
                "input: {}",
                if info.description.is_empty() {
                    "(source)"
                } else {
                    &info.description
                }
            );
            for n in &info.notes {
                tracing::info!("  {n}");
            }
            if let Some(line) = adaptone::pipeline::build::display_note(&spec) {
                tracing::info!("{line}");
            }
            if spec.model.stat_stride == StatStride::Auto && info.width > 0 && info.height > 0 {
                let n = StatStride::Auto.for_size(info.width, info.height);
                let samples = cell_count(n, info.width, info.height);
                let cells = if n == 1 {
                    "every pixel".to_string()
                } else {
                    format!("one pixel per {n}×{n} cell")
                };
                tracing::info!(
                    "statistic: {cells} ({samples} samples a frame; model.stat_stride: auto)"
                );
            }
        }
    });
    let report = match &result {
        Ok(r) => Some(r),
        Err(PipelineError::Run(
            RunError::Interrupted { report } | RunError::Failed { report, .. },
        )) => Some(report.as_ref()),
        Err(PipelineError::Open(_) | PipelineError::Preflight(_)) => None,
    };
    let plot_error = match (&spec.plot, report.and_then(|r| r.trace.as_ref())) {
        (Some(plot), Some(trace)) => draw_plot(trace, plot, &spec.source, quiet).err(),
        _ => None,
    };
    match result {
        Ok(r) => {
            if !quiet {
                summary(&r, "done");
            }
            match plot_error {
                // The other outputs are complete; the plot asked for is not.
                Some(e) => Err(Failure::processing(anyhow::anyhow!("{e}"))),
                None => Ok(()),
            }
        }
        Err(PipelineError::Preflight(e)) => Err(Failure::usage(e)),
        Err(PipelineError::Open(e)) => Err(Failure::processing(e)),
        Err(PipelineError::Run(RunError::Interrupted { report })) => {
            summary(&report, "interrupted");
            Err(Failure {
                code: 130,
                error: anyhow::anyhow!("interrupted; partial output kept"),
            })
        }
        Err(PipelineError::Run(RunError::Failed { error, report })) => {
            summary(&report, "failed");
            Err(Failure::processing(anyhow::Error::new(error)))
        }
    }
}

/// Plots the run's trace. A failed plot is an error naming the plot (the
/// run's other outputs stand, complete); nothing is left at its name.
fn draw_plot(
    trace: &std::path::Path,
    plot: &std::path::Path,
    title: &str,
    quiet: bool,
) -> Result<(), String> {
    use adaptone::trace::{Trace, plot};
    let drawn = Trace::read(trace).map_err(|e| e.to_string()).and_then(|t| {
        let spec = plot::PlotSpec {
            traces: vec![&t],
            shaded: Vec::new(),
            title: format!("{title}: adaptation over time"),
            width: 1200,
            height: 900,
        };
        plot::write_png(&spec, plot).map_err(|e| e.to_string())
    });
    match drawn {
        Ok(()) => {
            if !quiet {
                tracing::info!("plot: {}", plot.display());
            }
            Ok(())
        }
        Err(e) => {
            tracing::warn!("no plot: {e}");
            Err(format!("no plot: {e}"))
        }
    }
}

fn summary(r: &pl::RunReport, what: &str) {
    let secs = r.elapsed.as_secs_f64();
    let fps = r.frames_written as f64 / secs.max(1e-9);
    let out = r
        .output
        .as_ref()
        .map(|o| o.path.display().to_string())
        .unwrap_or_else(|| "(none)".into());
    let rss = r
        .peak_rss_kib
        .map(|k| format!("{:.1} MiB", k as f64 / 1024.0))
        .unwrap_or_else(|| "?".into());
    tracing::info!(
        "{what}: {} frames in {secs:.2} s ({fps:.1} fps) → {out}; peak RSS {rss}; {} non-finite input pixels",
        r.frames_written,
        r.nonfinite
    );
    if r.usage.wall_s > 0.0 {
        tracing::info!("{}", r.usage.line());
    }
    if let Some(t) = &r.trace {
        tracing::info!("trace: {}", t.display());
    }
}

/// Transparent huge pages off for this process (`PR_SET_THP_DISABLE`) when
/// it encodes video (`run`, and `render` of a video plan's chunks), unless
/// `ADAPTONE_HUGE_PAGES=1`. libx264 asks for huge pages on its large
/// buffers (`madvise`). On the bench machine (THP in `madvise` mode) 11 % of
/// an encode's CPU went to the kernel zeroing 2 MiB pages at first touch,
/// in the ffmpeg CLI's x264 encode as in ours; with them off an HDR10 →
/// x264 veryfast run took 13 % less CPU. Runs without an encoder keep them:
/// an EXR sequence to null took 4 % more CPU without (docs/PERFORMANCE.md,
/// issue 13, eighth session). A failure (an old kernel) changes nothing.
pub(crate) fn no_huge_pages_for_the_encoder() {
    #[cfg(target_os = "linux")]
    if std::env::var_os("ADAPTONE_HUGE_PAGES").is_none_or(|v| v != "1") {
        // SAFETY: prctl with PR_SET_THP_DISABLE only sets a flag of this
        // process, before the pipeline's threads start.
        unsafe {
            libc::prctl(libc::PR_SET_THP_DISABLE, 1, 0, 0, 0);
        }
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    /// The flag is this test process's own from then on (harmless here).
    #[test]
    fn an_encoding_run_turns_huge_pages_off() {
        // SAFETY: prctl with PR_GET_THP_DISABLE only reads a flag of this process.
        let get = || unsafe { libc::prctl(libc::PR_GET_THP_DISABLE, 0, 0, 0, 0) };
        let keep = std::env::var_os("ADAPTONE_HUGE_PAGES").is_some_and(|v| v == "1");
        super::no_huge_pages_for_the_encoder();
        assert_eq!(get(), if keep { 0 } else { 1 });
    }
}

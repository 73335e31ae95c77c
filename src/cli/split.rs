//! `adaptone plan`, `adaptone render`, `adaptone join`: one input on many
//! machines (`docs/SCALE.md`).

use super::{CliResult, Failure};
use adaptone::pipeline::Progress;
use adaptone::pipeline::split::{self, SplitError, plan::Chunking, render::RenderOptions};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// The pipeline file (YAML).
    pub file: PathBuf,
    /// Override a key of the file, e.g. `--set input.path=film.mkv` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Cut into this many chunks of about equal length.
    #[arg(
        long,
        conflicts_with = "chunk_seconds",
        required_unless_present = "chunk_seconds"
    )]
    pub chunks: Option<u32>,
    /// Cut into chunks of about this many seconds.
    #[arg(long)]
    pub chunk_seconds: Option<f64>,
    /// The plan folder (plan.json, trace.csv, chunks/).
    #[arg(short = 'o', long = "out")]
    pub dir: PathBuf,
    /// Also write job scripts for a batch engine: `slurm` (render.sbatch, join.sbatch).
    #[arg(long, value_name = "ENGINE")]
    pub emit: Option<String>,
}

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The plan folder.
    pub dir: PathBuf,
    /// The chunk to render (0-based).
    #[arg(long, conflicts_with = "all", required_unless_present = "all")]
    pub chunk: Option<u32>,
    /// Render every chunk not yet done, on this machine.
    #[arg(long)]
    pub all: bool,
    /// With --all: chunks rendered at once.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Worker threads per chunk (default: the pipeline's `workers`).
    #[arg(long)]
    pub workers: Option<usize>,
}

#[derive(clap::Args, Debug)]
pub struct JoinArgs {
    /// The plan folder.
    pub dir: PathBuf,
    /// The output video (default: the pipeline's output.path).
    #[arg(short = 'o', long = "out")]
    pub out: Option<PathBuf>,
}

fn fail(e: SplitError) -> Failure {
    if let SplitError::Run(adaptone::pipeline::RunError::Interrupted { .. }) = e {
        return Failure {
            code: 130,
            error: e.into(),
        };
    }
    if e.is_usage() {
        Failure::usage(e)
    } else {
        Failure::processing(e)
    }
}

pub fn plan(args: PlanArgs) -> CliResult {
    let chunking = match (args.chunks, args.chunk_seconds) {
        (Some(n), _) => Chunking::Count(n),
        (None, Some(s)) => Chunking::Seconds(s),
        (None, None) => {
            return Err(Failure::usage(anyhow::anyhow!(
                "give --chunks or --chunk-seconds"
            )));
        }
    };
    if let Some(e) = &args.emit
        && e != "slurm"
    {
        return Err(Failure::usage(anyhow::anyhow!(
            "--emit {e}: unknown engine (supported: slurm)"
        )));
    }
    let source = split::PipelineSource::load(&args.file, &args.sets).map_err(fail)?;
    let report = split::plan::plan(source, chunking, &args.dir).map_err(fail)?;
    let plan = &report.plan;
    println!(
        "{}: {} frames in {} chunks ({} seek points), plan pass {:.2} s ({:.2} ms/frame)",
        split::Plan::path(&args.dir).display(),
        report.frames,
        plan.chunks.len(),
        report.seek_points,
        report.elapsed_s,
        1000.0 * report.elapsed_s / report.frames.max(1) as f64
    );
    for c in &plan.chunks {
        println!(
            "  chunk {}: frames {}–{} ({} … {} s)",
            c.index,
            c.first_frame,
            c.first_frame + c.frames - 1,
            c.first_pts_s,
            c.last_pts_s
        );
    }
    if args.emit.is_some() {
        let spec = plan.pipeline.spec().map_err(fail)?;
        let written = split::slurm::emit(&args.dir, plan, &spec).map_err(fail)?;
        for w in written {
            println!("  wrote {}", w.display());
        }
    }
    Ok(())
}

pub fn render(args: RenderArgs, quiet: bool) -> CliResult {
    // Chunks of a video output are encoded here (an unreadable plan is
    // reported by the render below).
    if let Ok(spec) = split::Plan::read(&args.dir).and_then(|p| p.pipeline.spec())
        && matches!(
            spec.output,
            adaptone::pipeline::config::OutputSpec::Video { .. }
        )
    {
        super::run::no_huge_pages_for_the_encoder();
    }
    let opts = RenderOptions {
        progress: if quiet {
            Progress::Quiet
        } else if std::io::IsTerminal::is_terminal(&std::io::stderr()) && !args.all {
            Progress::Bar
        } else {
            Progress::Log
        },
        workers: args.workers,
        handle_signals: true,
    };
    let outcomes = match args.chunk {
        Some(k) => vec![(k, split::render::render(&args.dir, k, &opts).map_err(fail)?)],
        None => split::render::render_all(&args.dir, args.jobs, &opts)
            .map_err(fail)?
            .into_iter()
            .enumerate()
            .map(|(k, o)| (k as u32, o))
            .collect(),
    };
    for (k, o) in outcomes {
        match o {
            split::render::RenderOutcome::Skipped => {
                println!("chunk {k}: already rendered for this plan (checksums match), skipped")
            }
            split::render::RenderOutcome::Rendered { frames, seconds } => {
                println!("chunk {k}: {frames} frames in {seconds:.2} s")
            }
        }
    }
    Ok(())
}

pub fn join(args: JoinArgs) -> CliResult {
    let r = split::join::join(&args.dir, args.out.as_deref()).map_err(fail)?;
    println!(
        "{}: {} frames from {} chunks in {:.2} s{}",
        r.output.display(),
        r.frames,
        r.chunks,
        r.seconds,
        if r.other_packets > 0 {
            format!(", {} packets of other streams copied", r.other_packets)
        } else {
            String::new()
        }
    );
    if let Some(t) = r.trace {
        println!("  trace: {}", t.display());
    }
    Ok(())
}

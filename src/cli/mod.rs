//! Argument parsing (clap) and dispatch to the subcommands.

mod bench;
mod bench_read;
mod regress;
mod run;
mod sample;
mod split;
mod still;
mod trace;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Time-dependent HDR tone mapping: how an adapting human eye would see it.
#[derive(Parser, Debug)]
#[command(name = "adaptone", version, about, long_about = None)]
pub struct Cli {
    /// Print only errors.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Tone-map one HDR still (OpenEXR or Radiance .hdr) to an 8-bit sRGB PNG,
    /// with the eye adapted to the image itself (steady state).
    Still(still::Args),
    /// Run a pipeline file: input → adapting eye → output video or frames.
    Run(run::RunArgs),
    /// Validate a pipeline file without running it.
    Check(run::CheckArgs),
    /// Split run, step 1: the cheap sequential pass (decode, statistic,
    /// adaptation) writing the trace and DIR/plan.json with the chunks.
    Plan(split::PlanArgs),
    /// Split run, step 2: render one chunk (or all) of a plan from its checkpoint.
    Render(split::RenderArgs),
    /// Split run, step 3: check the chunks and join them into the output.
    Join(split::JoinArgs),
    /// Work with traces (per-frame adaptation state).
    #[command(subcommand)]
    Trace(trace::TraceCommand),
    /// Plot adaptation over time from one or two traces.
    Plot(trace::PlotArgs),
    /// A contact sheet of chosen frames of an output video or PNG folder.
    Sheet(trace::SheetArgs),
    /// Run a list of pipelines and compare their traces with golden ones.
    Regress(regress::Args),
    /// Write a built-in synthetic scene (tunnel, dark-room) as an OpenEXR
    /// sequence in absolute cd/m², with a timestamps CSV.
    Sample(sample::Args),
    /// Speed against error of every tone-mapping strategy on the real test
    /// images and synthetic hard cases; writes a markdown table and a PNG plot.
    Bench(bench::Args),
}

/// An error that exits with a given status and no extra decoration.
#[derive(Debug)]
pub struct Failure {
    pub code: u8,
    pub error: anyhow::Error,
}

impl Failure {
    /// Bad arguments or configuration (exit 2).
    pub fn usage(error: impl Into<anyhow::Error>) -> Self {
        Failure {
            code: 2,
            error: error.into(),
        }
    }
    /// A processing error (exit 1).
    pub fn processing(error: impl Into<anyhow::Error>) -> Self {
        Failure {
            code: 1,
            error: error.into(),
        }
    }
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure::processing(e)
    }
}

pub type CliResult = Result<(), Failure>;

fn init_logging(quiet: bool) {
    use tracing_subscriber::EnvFilter;
    let default = if quiet { "error" } else { "info" };
    let filter = EnvFilter::try_from_env("RUST_LOG").unwrap_or_else(|_| EnvFilter::new(default));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .without_time()
        .try_init();
}

pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // clap prints help/version to stdout and errors to stderr.
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    init_logging(cli.quiet);
    let result = match cli.command {
        Command::Still(args) => still::run(args),
        Command::Run(args) => run::run(args, cli.quiet),
        Command::Check(args) => run::check(args),
        Command::Plan(args) => split::plan(args),
        Command::Render(args) => split::render(args, cli.quiet),
        Command::Join(args) => split::join(args),
        Command::Trace(cmd) => trace::run(cmd),
        Command::Plot(args) => trace::plot(args),
        Command::Regress(args) => regress::run(args),
        Command::Sheet(args) => trace::sheet(args),
        Command::Sample(args) => sample::run(args),
        Command::Bench(args) => bench::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {:#}", f.error);
            ExitCode::from(f.code)
        }
    }
}

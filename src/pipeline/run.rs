//! The stages and their wiring.
//!
//! ```text
//!  source thread ──frames──▶ statistics pool ──stats──▶ adaptation actor ──params──▶ tone-map pool ──▶ sink thread
//!  (blocking)     crossbeam   (N threads)     tokio mpsc  (tokio task, in    crossbeam   (N threads)  crossbeam (reorders,
//!                 bounded                     bounded      frame order)      bounded                  bounded    writes)
//! ```
//!
//! Every channel holds at most `queue` frames, so the frames alive at any
//! time are bounded by the queue sizes and worker counts, never by the
//! length of the input (see [`frames_in_flight_bound`]). The sink hands the
//! output planes it is done with back to the tone-mapping pool through a
//! [`PlanePool`] of `workers + 1` buffers (`recycle`), so a run keeps at most
//! that many output frames more than it has in flight.

use super::actor::{self, ActorSettings, ActorState, Stated};
use super::budget::{CloseOnDrop, FrameBudget, frame_bytes};
use super::checkpoint::ActorCheckpoint;
use super::control::{Control, Stage, StageError};
use super::recycle::PlanePool;
use super::stats::StatMsg;
use super::tonemap::ToneMap;
use super::usage::{StageUsage, UsageStage};
use crate::io::{Frame, FrameSink, FrameSource, OutputFormat, OutputFrame, SinkSummary};
use crate::kernel::Kernel;
use crate::kernel::auto::{KernelConfig, KernelMode};
use crate::model::{Display, DisplayParams};
use crate::pipeline::config::ModelSpec;
use crate::trace::{TraceFile, TraceRow};
use anyhow::anyhow;
use crossbeam_channel as cb;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How progress is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// An indicatif bar (frames, fps, ETA) on a terminal.
    Bar,
    /// A log line every few seconds (not a terminal).
    Log,
    /// Nothing.
    Quiet,
}

/// Everything a run needs besides its source, sink and kernel.
#[derive(Clone, Debug)]
pub struct RunSettings {
    pub model: ModelSpec,
    pub display: Display,
    pub trace: Option<PathBuf>,
    /// Threads of each worker pool (statistics, tone mapping).
    pub workers: usize,
    /// Capacity of every channel, in frames.
    pub queue: usize,
    pub progress: Progress,
    /// Install Ctrl-C / SIGTERM handlers for the run.
    pub handle_signals: bool,
    /// Which strategy maps the pixels (`reference` also keeps the reference
    /// decode and statistic of video frames; the others take the fast
    /// Y'CbCr paths where the input and output allow).
    pub kernel: KernelConfig,
    /// Start from this actor checkpoint instead of a fresh state (a chunk of
    /// a split run, `docs/SCALE.md`): the source must then deliver the
    /// frames from its `next_frame` on, with their indices in the whole run.
    pub resume: Option<ActorCheckpoint>,
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct RunReport {
    pub frames_read: u64,
    pub frames_written: u64,
    pub output: Option<SinkSummary>,
    /// Where the trace is (the final path, or the partial one).
    pub trace: Option<PathBuf>,
    pub interrupted: bool,
    pub elapsed: Duration,
    /// Peak resident memory of the process (Linux VmHWM), KiB.
    pub peak_rss_kib: Option<u64>,
    /// Non-finite input pixels seen (sanitised by the model).
    pub nonfinite: u64,
    /// CPU time by stage.
    pub usage: super::usage::UsageReport,
    /// The most frames admitted at once (`pipeline::budget`).
    pub frame_limit: Option<usize>,
}

/// A run that did not complete.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A stage failed; what was written up to then is kept as partial output.
    #[error("{error}")]
    Failed {
        error: StageError,
        report: Box<RunReport>,
    },
    /// Ctrl-C or SIGTERM: frames in flight were finished and kept as partial output.
    #[error("interrupted after {} frames", report.frames_written)]
    Interrupted { report: Box<RunReport> },
}

/// The most frames that the channels let be alive at once in a run with
/// these settings: each of the four channels (`queue` each), each worker of
/// the two pools (one frame each), the two reorder buffers (at most
/// `workers + queue` each), the source's and the sink's frame in hand. The
/// frame budget (`pipeline::budget`) lowers it for large frames.
pub fn frames_in_flight_bound(workers: usize, queue: usize) -> usize {
    4 * queue + 2 * workers + 2 * (workers + queue) + 2
}

/// Runs source → sink through the model. Blocks until done.
pub fn run(
    source: Box<dyn FrameSource>,
    sink: Box<dyn FrameSink>,
    kernel: Arc<dyn Kernel>,
    settings: RunSettings,
    control: Arc<Control>,
) -> Result<RunReport, RunError> {
    let started = Instant::now();
    let workers = settings.workers.max(1);
    let queue = settings.queue.max(1);
    let frame_count = source.info().frame_count;
    let format = sink.format();
    let p = settings.model.params;
    let dp = DisplayParams::new(&settings.display, &p);

    let (frame_tx, frame_rx) = cb::bounded::<StatMsg>(queue);
    let (stat_tx, stat_rx) = tokio::sync::mpsc::channel::<Stated<Frame>>(queue);
    let (job_tx, job_rx) = cb::bounded::<actor::Adapted<Frame>>(queue);
    let (out_tx, out_rx) = cb::bounded::<Written>(queue);
    let fast = settings.kernel.mode != KernelMode::Reference;
    let trace_file = match &settings.trace {
        None => None,
        Some(path) => match TraceFile::create(path) {
            Ok(t) => Some(t),
            Err(e) => {
                let error = anyhow!("{}: cannot create the trace: {e}", path.display());
                return Err(RunError::Failed {
                    error: StageError {
                        stage: Stage::Trace,
                        frame: None,
                        pts_s: None,
                        error,
                    },
                    report: Box::default(),
                });
            }
        },
    };

    let progress = ProgressSink::new(settings.progress, frame_count);
    let start = match &settings.resume {
        None => ActorState::new(&settings.model),
        Some(c) => match ActorState::resume(&settings.model, c) {
            Ok(s) => s,
            Err(e) => {
                return Err(RunError::Failed {
                    error: StageError {
                        stage: Stage::Adaptation,
                        frame: Some(c.next_frame),
                        pts_s: None,
                        error: anyhow!("cannot resume from the checkpoint: {e}"),
                    },
                    report: Box::default(),
                });
            }
        },
    };
    let first_index = start.next_frame();
    let usage = StageUsage::default();
    let usage = &usage;
    let budget = FrameBudget::new(frames_in_flight_bound(workers, queue));
    let budget = &budget;
    // Output planes the sink hands back, for later frames: at most one per
    // tone-mapping worker and one more (`recycle`); none kept for sinks
    // whose planes no pass maps into (10-bit HDR video).
    let pool = PlanePool::new(if ToneMap::maps_into_recycled(format) {
        workers + 1
    } else {
        0
    });

    let result = std::thread::scope(|scope| {
        // 1. Source (FFmpeg and file reads block: a plain thread).
        let c = control.clone();
        let source_handle = std::thread::Builder::new()
            .name("source".into())
            .spawn_scoped(scope, move || {
                usage.timed(UsageStage::Source, || {
                    source_stage(source, frame_tx, &c, budget, format)
                })
            })
            .expect("spawning the source thread");

        // 2. Statistics pool.
        let stride = settings.model.stat_stride;
        let policy = settings.model.scene_white;
        for i in 0..workers {
            let (rx, tx, c) = (frame_rx.clone(), stat_tx.clone(), control.clone());
            std::thread::Builder::new()
                .name(format!("stats-{i}"))
                .spawn_scoped(scope, move || {
                    usage.timed(UsageStage::Statistics, || {
                        super::stats::stats_stage(rx, tx, &c, &p, stride, fast, policy)
                    })
                })
                .expect("spawning a statistics thread");
        }
        drop(frame_rx);
        drop(stat_tx);

        // 4. Tone-mapping pool.
        for i in 0..workers {
            let (rx, tx, c, k, pool) = (
                job_rx.clone(),
                out_tx.clone(),
                control.clone(),
                kernel.clone(),
                pool.clone(),
            );
            let (peak, kernel_config) = (settings.display.peak, settings.kernel);
            std::thread::Builder::new()
                .name(format!("tonemap-{i}"))
                .spawn_scoped(scope, move || {
                    let tm = ToneMap {
                        kernel: k.as_ref(),
                        format,
                        peak,
                        config: kernel_config,
                    };
                    usage.timed(UsageStage::ToneMapping, || {
                        tonemap_stage(rx, tx, &c, &tm, &pool)
                    })
                })
                .expect("spawning a tone-mapping thread");
        }
        drop(job_rx);
        drop(out_tx);

        // 5. Sink.
        let c = control.clone();
        let prog = &progress;
        let sink_handle = std::thread::Builder::new()
            .name("sink".into())
            .spawn_scoped(scope, move || {
                usage.timed(UsageStage::Sink, || {
                    let _close = CloseOnDrop(budget);
                    sink_stage(
                        sink,
                        trace_file,
                        out_rx,
                        &c,
                        prog,
                        first_index,
                        Upstream {
                            budget,
                            pool: &pool,
                        },
                    )
                })
            })
            .expect("spawning the sink thread");

        // 3. The adaptation actor, on a small tokio runtime, with the signal handlers.
        let actor_settings = ActorSettings {
            model: settings.model.clone(),
            display: dp,
            trace: settings.trace.is_some(),
        };
        let trace_result = tokio_runtime().and_then(|rt| {
            // The actor runs on this thread, inside `block_on`.
            usage.timed(UsageStage::Adaptation, || {
                rt.block_on(async {
                    let signals = settings
                        .handle_signals
                        .then(|| tokio::spawn(watch_signals(control.clone())));
                    let r =
                        actor::run(stat_rx, job_tx, actor_settings, control.clone(), start).await;
                    if let Some(s) = signals {
                        s.abort();
                    }
                    Ok(r)
                })
            })
        });

        let frames_read = source_handle.join().unwrap_or(0);
        let (summary, frames_written, trace, completed) =
            sink_handle.join().unwrap_or((None, 0, None, false));
        progress.finish();
        let nonfinite = match trace_result {
            Ok(t) => t.nonfinite,
            Err(e) => {
                control.fail(StageError {
                    stage: Stage::Adaptation,
                    frame: None,
                    pts_s: None,
                    error: e,
                });
                0
            }
        };
        let report = RunReport {
            frames_read,
            frames_written,
            output: summary,
            trace,
            interrupted: control.stopping() && !control.failed() && !completed,
            elapsed: started.elapsed(),
            peak_rss_kib: peak_rss_kib(),
            nonfinite,
            usage: Default::default(),
            frame_limit: budget.limit(),
        };
        if let Some(error) = control.take_error() {
            Err(RunError::Failed {
                error,
                report: Box::new(report),
            })
        } else if control.stopping() && !completed {
            // A stop that came after the sink completed every output (while
            // it wrote the trailer or renamed) changes nothing: the run is
            // complete, and says so (exit 0).
            Err(RunError::Interrupted {
                report: Box::new(report),
            })
        } else {
            Ok(report)
        }
    });
    // Every stage thread has ended (the scope joined them), so each has
    // added its CPU time.
    let u = usage.report(started.elapsed());
    match result {
        Ok(mut r) => {
            r.usage = u;
            Ok(r)
        }
        Err(RunError::Failed { error, mut report }) => {
            report.usage = u;
            Err(RunError::Failed { error, report })
        }
        Err(RunError::Interrupted { mut report }) => {
            report.usage = u;
            Err(RunError::Interrupted { report })
        }
    }
}

fn tokio_runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .thread_name("actor")
        .enable_all()
        .build()
        .map_err(|e| anyhow!("cannot start the async runtime: {e}"))
}

/// Ctrl-C or SIGTERM: stop reading, finish what is in flight. A second one aborts.
async fn watch_signals(control: Arc<Control>) {
    #[cfg(unix)]
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).ok();
    for n in 0.. {
        #[cfg(unix)]
        let got = match term.as_mut() {
            Some(t) => {
                tokio::select! { r = tokio::signal::ctrl_c() => r.is_ok(), r = t.recv() => r.is_some() }
            }
            None => tokio::signal::ctrl_c().await.is_ok(),
        };
        #[cfg(not(unix))]
        let got = tokio::signal::ctrl_c().await.is_ok();
        if !got {
            return;
        }
        if n == 0 {
            tracing::warn!("interrupted: finishing the frames in flight (again to abort)");
            control.stop();
        } else {
            control.fail(StageError {
                stage: Stage::Source,
                frame: None,
                pts_s: None,
                error: anyhow!("aborted by a second interrupt"),
            });
            return;
        }
    }
}

fn source_stage(
    mut source: Box<dyn FrameSource>,
    tx: cb::Sender<StatMsg>,
    c: &Control,
    budget: &FrameBudget,
    format: OutputFormat,
) -> u64 {
    let mut n = 0u64;
    loop {
        if c.stopping() || c.aborted() {
            break;
        }
        match source.next_frame() {
            Ok(Some(frame)) => {
                let bytes = frame_bytes(&frame, format);
                if !budget.admit(bytes, || c.stopping() || c.aborted()) {
                    break;
                }
                if n == 0 {
                    tracing::debug!(
                        "at most {} frames in flight ({:.1} MB each)",
                        budget.limit().unwrap_or(0),
                        bytes as f64 / 1e6
                    );
                }
                n += 1;
                if tx.send(StatMsg { frame }).is_err() {
                    break;
                }
            }
            Ok(None) => break,
            Err(e) => {
                c.fail_after_drain(StageError {
                    stage: Stage::Source,
                    frame: Some(n),
                    pts_s: None,
                    error: e.into(),
                });
                break;
            }
        }
    }
    n
}

/// A tone-mapped frame and its trace row, on their way to the sink.
type Written = (OutputFrame, Option<TraceRow>);

fn tonemap_stage(
    rx: cb::Receiver<actor::Adapted<Frame>>,
    tx: cb::Sender<Written>,
    c: &Control,
    tm: &ToneMap<'_>,
    pool: &PlanePool,
) {
    for job in rx {
        if c.aborted() {
            break;
        }
        let frame = job.payload;
        let (index, pts) = (frame.index, frame.pts);
        let out = match tm.frame(&job.params, &frame, pool.take()) {
            Ok((pixels, decisions)) => {
                let trace = job.trace.map(|mut r| {
                    r.decisions = Some(decisions);
                    r
                });
                (
                    OutputFrame {
                        index,
                        pts,
                        width: frame.width,
                        height: frame.height,
                        pixels,
                    },
                    trace,
                )
            }
            Err(e) => {
                c.fail(StageError {
                    stage: Stage::ToneMap,
                    frame: Some(index),
                    pts_s: Some(pts.seconds()),
                    error: e,
                });
                break;
            }
        };
        drop(frame);
        if tx.send(out).is_err() {
            break;
        }
    }
}

/// What the sink stage gives back upstream for each frame it writes: its
/// place in the frame budget, and its output planes to the tone-mapping pool.
#[derive(Clone, Copy)]
struct Upstream<'a> {
    budget: &'a FrameBudget,
    pool: &'a PlanePool,
}

fn sink_stage(
    mut sink: Box<dyn FrameSink>,
    mut trace: Option<TraceFile>,
    rx: cb::Receiver<Written>,
    c: &Control,
    progress: &ProgressSink,
    first_index: u64,
    upstream: Upstream<'_>,
) -> (Option<SinkSummary>, u64, Option<std::path::PathBuf>, bool) {
    let Upstream { budget, pool } = upstream;
    let mut pending: BTreeMap<u64, Written> = BTreeMap::new();
    let mut next = first_index;
    let mut written = 0u64;
    let mut failed = false;
    'recv: for w in rx {
        if c.aborted() {
            break;
        }
        pending.insert(w.0.index, w);
        while let Some((f, row)) = pending.remove(&next) {
            let (index, pts) = (f.index, f.pts);
            match sink.write_returning(f) {
                Ok(Some(pixels)) => pool.give(pixels),
                Ok(None) => {}
                Err(e) => {
                    c.fail(StageError {
                        stage: Stage::Sink,
                        frame: Some(index),
                        pts_s: Some(pts.seconds()),
                        error: e.into(),
                    });
                    failed = true;
                    break 'recv;
                }
            }
            // The row goes in after its frame: the trace matches the output.
            if let (Some(t), Some(row)) = (trace.as_mut(), row)
                && let Err(e) = t.row(&row)
            {
                let error = anyhow!("{}: cannot write the trace: {e}", t.path().display());
                c.fail(StageError {
                    stage: Stage::Trace,
                    frame: Some(index),
                    pts_s: Some(pts.seconds()),
                    error,
                });
                failed = true;
                break 'recv;
            }
            next += 1;
            written += 1;
            budget.release();
            progress.tick(written);
        }
    }
    let complete = !failed && !c.aborted() && !c.stopping() && pending.is_empty();
    let result = if complete {
        sink.finish()
    } else {
        sink.abort()
    };
    let summary = match result {
        Ok(s) => Some(s),
        Err(e) => {
            c.fail(StageError {
                stage: Stage::Sink,
                frame: None,
                pts_s: None,
                error: e.into(),
            });
            None
        }
    };
    let trace_path = trace.and_then(|t| {
        let path = t.path().to_path_buf();
        match t.finish(complete && summary.is_some()) {
            Ok(p) => Some(p),
            Err(e) => {
                let error = anyhow!("{}: cannot finish the trace: {e}", path.display());
                c.fail(StageError {
                    stage: Stage::Trace,
                    frame: None,
                    pts_s: None,
                    error,
                });
                None
            }
        }
    });
    let completed = complete && summary.is_some() && !c.failed();
    (summary, written, trace_path, completed)
}

/// Peak resident set size of this process in KiB (Linux), if known.
pub fn peak_rss_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Progress display, updated by the sink.
struct ProgressSink {
    mode: Progress,
    bar: Option<indicatif::ProgressBar>,
    started: Instant,
    last_log: std::sync::Mutex<Instant>,
    total: Option<u64>,
}

impl ProgressSink {
    fn new(mode: Progress, total: Option<u64>) -> Self {
        let bar = (mode == Progress::Bar).then(|| {
            let b = match total {
                Some(t) => indicatif::ProgressBar::new(t),
                None => indicatif::ProgressBar::new_spinner(),
            };
            let style = indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} frames, {per_sec}, ETA {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
            b.set_style(style);
            b
        });
        ProgressSink {
            mode,
            bar,
            started: Instant::now(),
            last_log: std::sync::Mutex::new(Instant::now()),
            total,
        }
    }

    fn tick(&self, written: u64) {
        match self.mode {
            Progress::Bar => {
                if let Some(b) = &self.bar {
                    b.set_position(written);
                }
            }
            Progress::Log => {
                let Ok(mut last) = self.last_log.lock() else {
                    return;
                };
                if last.elapsed() >= Duration::from_secs(2) {
                    *last = Instant::now();
                    let fps = written as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
                    match self.total {
                        Some(t) => tracing::info!("frame {written}/{t}, {fps:.1} fps"),
                        None => tracing::info!("frame {written}, {fps:.1} fps"),
                    }
                }
            }
            Progress::Quiet => {}
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

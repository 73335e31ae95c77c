//! The plan pass: decode, statistic and adaptation of every frame, in
//! order, on one machine; no tone mapping, no encoding. It writes the whole
//! trace (the kernel is prepared for each frame to record its decisions, as
//! a full run's trace does) and `plan.json` with the chunks.

use super::{Chunk, PLAN_TRACE, PLAN_VERSION, PipelineSource, Plan, SplitError, write_json};
use crate::io::{Frame, FrameSource, Timestamp};
use crate::model::chromatic::WhiteGoal;
use crate::model::{DisplayParams, FrameStatistic};
use crate::pipeline::actor::{ActorSettings, ActorState};
use crate::pipeline::checkpoint::{ActorCheckpoint, Pts};
use crate::pipeline::config::{OutputSpec, PipelineSpec};
use crate::pipeline::stats::frame_stat;
use crate::pipeline::tonemap::ToneMap;
use crate::pipeline::{Stage, StageError, build};
use crate::trace::TraceFile;
use anyhow::anyhow;
use std::path::Path;
use std::time::Instant;

/// How the frames are cut into chunks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Chunking {
    /// This many chunks of about equal frame counts.
    Count(u32),
    /// Chunks of about this many seconds of input.
    Seconds(f64),
}

/// What the plan pass found.
#[derive(Clone, Debug)]
pub struct PlanReport {
    pub plan: Plan,
    pub frames: u64,
    /// Frames where a chunk could start (keyframes of a video).
    pub seek_points: u64,
    pub elapsed_s: f64,
}

/// A frame where a chunk can start.
struct SeekPoint {
    index: u64,
    pts: Timestamp,
    checkpoint: ActorCheckpoint,
}

/// Runs the plan pass of `pipeline` into `dir` (created if needed):
/// `dir/trace.csv` and `dir/plan.json`.
pub fn plan(
    pipeline: PipelineSource,
    chunking: Chunking,
    dir: &Path,
) -> Result<PlanReport, SplitError> {
    let started = Instant::now();
    match chunking {
        Chunking::Count(0) => return Err(SplitError::Usage("--chunks must be at least 1".into())),
        Chunking::Seconds(s) if !(s > 0.0 && s.is_finite()) => {
            return Err(SplitError::Usage(format!(
                "--chunk-seconds must be a positive number, got {s}"
            )));
        }
        _ => {}
    }
    let spec = pipeline.spec()?;
    if matches!(spec.output, OutputSpec::Null) {
        return Err(SplitError::Usage(format!(
            "{}: output.kind null has nothing to split (a split run needs a video or sequence output)",
            spec.source
        )));
    }
    build::preflight(&spec).map_err(|e| SplitError::Usage(e.to_string()))?;
    std::fs::create_dir_all(dir).map_err(|e| crate::io::IoError::write(dir, e))?;
    let opened = build::open_source(&spec)?;
    let (width, height) = (opened.info.width, opened.info.height);
    let (points, pts, trace_result) = pass(&spec, opened.source, &dir.join(PLAN_TRACE))?;
    trace_result?;
    let frames = pts.len() as u64;
    if frames == 0 {
        return Err(SplitError::Usage(format!(
            "{}: the input has no frame",
            spec.source
        )));
    }
    let starts = choose_starts(&points, &pts, chunking);
    let mut chunks = Vec::new();
    for (k, &p) in starts.iter().enumerate() {
        let sp = &points[p];
        let end = starts
            .get(k + 1)
            .map(|&q| points[q].index)
            .unwrap_or(frames);
        let last = pts[(end - 1) as usize];
        chunks.push(Chunk {
            index: k as u32,
            first_frame: sp.index,
            frames: end - sp.index,
            first_pts: Pts::from(sp.pts),
            last_pts: Pts::from(last),
            first_pts_s: sp.pts.seconds(),
            last_pts_s: last.seconds(),
            checkpoint: sp.checkpoint.clone(),
        });
    }
    let input = super::input_identity(&spec, frames)?;
    let mut plan = Plan {
        version: PLAN_VERSION,
        id: String::new(),
        resolved: vec![
            format!("input:   {}", spec.input.describe()),
            format!("output:  {}", spec.output.describe()),
            format!(
                "trace:   {}",
                spec.trace
                    .as_ref()
                    .map(|t| t.display().to_string())
                    .unwrap_or_else(|| "(none)".into())
            ),
            format!("workers: {}, kernel {:?}", spec.workers, spec.kernel.mode),
        ],
        pipeline,
        input,
        frames,
        width,
        height,
        chunks,
        plan_seconds: 0.0,
    };
    plan.id = plan.compute_id();
    plan.plan_seconds = started.elapsed().as_secs_f64();
    write_json(&Plan::path(dir), &plan)?;
    Ok(PlanReport {
        frames,
        seek_points: points.len() as u64,
        elapsed_s: plan.plan_seconds,
        plan,
    })
}

type PassResult = (Vec<SeekPoint>, Vec<Timestamp>, Result<(), SplitError>);

/// Reads every frame (the source on its own thread), computes its
/// statistic and advances the actor; writes the trace.
fn pass(
    spec: &PipelineSpec,
    mut source: Box<dyn FrameSource>,
    trace_path: &Path,
) -> Result<PassResult, SplitError> {
    let p = spec.model.params;
    let settings = ActorSettings {
        model: spec.model.clone(),
        display: DisplayParams::new(&spec.display, &p),
        trace: true,
    };
    let kernel = build::kernel(spec);
    let tm = ToneMap {
        kernel: kernel.as_ref(),
        format: build::output_format(spec),
        peak: spec.display.peak,
        config: spec.kernel,
    };
    let fast = spec.kernel.mode != crate::kernel::auto::KernelMode::Reference;
    let stride = spec.model.stat_stride;
    let policy = spec.model.scene_white;
    let mut trace = TraceFile::create(trace_path).map_err(|e| {
        crate::io::IoError::write(trace_path, format!("cannot create the trace: {e}"))
    })?;
    let mut state = ActorState::new(&spec.model);
    let mut points = Vec::new();
    let mut all_pts = Vec::new();
    // source thread → statistics pool (the pipeline's `workers`, each frame
    // on one thread as in a run) → here, in frame order: actor and trace.
    let workers = spec.workers.max(1);
    let (tx, rx) = crossbeam_channel::bounded::<(Frame, bool)>(spec.queue.max(1));
    let (stx, srx) =
        crossbeam_channel::bounded::<(Frame, bool, (FrameStatistic, WhiteGoal))>(workers + 1);
    let result = std::thread::scope(|scope| {
        let reader = scope.spawn(move || -> Result<(), crate::io::IoError> {
            while let Some(f) = source.next_frame()? {
                let key = source.seek_point();
                if tx.send((f, key)).is_err() {
                    break;
                }
            }
            Ok(())
        });
        for _ in 0..workers {
            let (rx, stx) = (rx.clone(), stx.clone());
            scope.spawn(move || {
                for (mut frame, key) in rx {
                    let stat = frame_stat(&mut frame, &p, stride, fast, policy);
                    if stx.send((frame, key, stat)).is_err() {
                        break;
                    }
                }
            });
        }
        drop((rx, stx));
        let mut result: Result<(), SplitError> = Ok(());
        let (started, mut last_log) = (Instant::now(), Instant::now());
        let mut pending = std::collections::BTreeMap::new();
        'recv: for (frame, key, stat) in srx.iter() {
            pending.insert(frame.index, (frame, key, stat));
            while let Some((frame, key, (stat, white))) = pending.remove(&state.next_frame()) {
                if last_log.elapsed().as_secs() >= 10 {
                    last_log = Instant::now();
                    let n = frame.index;
                    tracing::info!(
                        "plan: frame {n}, {:.1} frames/s",
                        n as f64 / started.elapsed().as_secs_f64().max(1e-9)
                    );
                }
                if key || frame.index == 0 {
                    points.push(SeekPoint {
                        index: frame.index,
                        pts: frame.pts,
                        checkpoint: state.checkpoint(),
                    });
                }
                let step = match state.step(&settings, frame.pts, &stat, white) {
                    Ok(s) => s,
                    Err(e) => {
                        result = Err(e.into());
                        break 'recv;
                    }
                };
                let mut row = ActorState::row(frame.index, frame.pts, stat, &step);
                row.decisions = Some(tm.decisions(&step.params, &frame));
                if let Err(e) = trace.row(&row) {
                    result = Err(crate::io::IoError::write(trace_path, e).into());
                    break 'recv;
                }
                all_pts.push(frame.pts);
            }
        }
        if result.is_ok()
            && let Some(&k) = pending.keys().next()
        {
            result = Err(StageError {
                stage: Stage::Source,
                frame: Some(state.next_frame()),
                pts_s: None,
                error: anyhow!(
                    "frame {} never arrived (the source went on at frame {k})",
                    state.next_frame()
                ),
            }
            .into());
        }
        drop(srx);
        let read = reader
            .join()
            .unwrap_or_else(|_| Err(crate::io::IoError::write(trace_path, "the reader panicked")));
        result.and(read.map_err(SplitError::from))
    });
    let finished = trace.finish(result.is_ok());
    let result = result.and(
        finished
            .map(|_| ())
            .map_err(|e| crate::io::IoError::write(trace_path, e).into()),
    );
    Ok((points, all_pts, result))
}

/// The seek points (indices into `points`) where chunks start: the first
/// frame, then the seek point nearest to each cut.
fn choose_starts(points: &[SeekPoint], pts: &[Timestamp], chunking: Chunking) -> Vec<usize> {
    let frames = pts.len() as u64;
    let targets: Vec<u64> = match chunking {
        Chunking::Count(n) => (1..n as u64)
            .map(|k| (k * frames).div_ceil(n as u64))
            .collect(),
        Chunking::Seconds(s) => {
            let t0 = pts[0].seconds();
            let mut cuts = Vec::new();
            let mut k = 1.0;
            for (i, t) in pts.iter().enumerate() {
                if t.seconds() - t0 >= k * s {
                    cuts.push(i as u64);
                    while t.seconds() - t0 >= k * s {
                        k += 1.0;
                    }
                }
            }
            cuts
        }
    };
    let mut starts = vec![0usize];
    for t in targets {
        // The seek point nearest to the cut, after the last start.
        let last = points[*starts.last().unwrap_or(&0)].index;
        let best = points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.index > last)
            .min_by_key(|(_, p)| p.index.abs_diff(t));
        if let Some((i, _)) = best
            && !starts.contains(&i)
        {
            starts.push(i);
        }
    }
    starts.sort_unstable();
    starts.dedup();
    starts
}

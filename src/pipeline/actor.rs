//! The adaptation actor ("actors with Tokio"): a task that owns the only
//! mutable adaptation state. It receives frame statistics (in any order),
//! puts them back in frame order, advances the state by each frame's real
//! elapsed time `t_k − t_{k−1}` from its timestamp, computes the frame's
//! parameters, writes the trace, and sends the parameters on.
//!
//! It is generic over the payload that travels with a frame, so it cannot
//! touch pixels: it only moves them.

use super::config::ModelSpec;
use super::control::{Control, Stage, StageError};
use super::run::scene_white;
use crate::colour::Xy;
use crate::io::Timestamp;
use crate::io::atomic::{partial_path, temp_path};
use crate::model::{Adaptation, DisplayParams, FrameParams, FrameStatistic, TimeError};
use crate::trace::{TraceRow, TraceWriter};
use anyhow::anyhow;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

/// A frame's statistic, on its way to the actor.
pub struct Stated<P> {
    pub index: u64,
    pub pts: Timestamp,
    pub stat: FrameStatistic,
    /// The source's scene white, if any.
    pub white: Option<Xy>,
    pub payload: P,
}

/// A frame's parameters, on their way to the tone-mapping pool.
pub struct Adapted<P> {
    pub index: u64,
    pub params: FrameParams,
    pub payload: P,
}

#[derive(Clone, Debug)]
pub struct ActorSettings {
    pub model: ModelSpec,
    pub display: DisplayParams,
    pub trace: Option<PathBuf>,
    /// Written to the trace's `kernel` column.
    pub kernel_name: String,
}

/// What the actor reports at the end.
#[derive(Clone, Debug, Default)]
pub struct ActorOutcome {
    pub frames: u64,
    pub nonfinite: u64,
    /// Where the trace ended up (final path, or partial path if the run did not complete).
    pub trace_path: Option<PathBuf>,
}

/// Runs the actor until its input closes or the run aborts.
pub async fn run<P: Send + 'static>(
    mut rx: tokio::sync::mpsc::Receiver<Stated<P>>,
    tx: crossbeam_channel::Sender<Adapted<P>>,
    s: ActorSettings,
    control: Arc<Control>,
) -> ActorOutcome {
    let p = s.model.params;
    let mut adaptation = Adaptation::new(p, s.model.init);
    let mut pending: BTreeMap<u64, Stated<P>> = BTreeMap::new();
    let mut next = 0u64;
    let mut prev: Option<Timestamp> = None;
    let mut out = ActorOutcome::default();

    let mut trace = match &s.trace {
        None => None,
        Some(path) => match open_trace(path) {
            Ok(w) => Some((path.clone(), w)),
            Err(e) => {
                control.fail(StageError {
                    stage: Stage::Trace,
                    frame: None,
                    pts_s: None,
                    error: e,
                });
                return out;
            }
        },
    };

    'outer: while let Some(msg) = rx.recv().await {
        if control.aborted() {
            break;
        }
        pending.insert(msg.index, msg);
        while let Some(m) = pending.remove(&next) {
            let t = m.pts.seconds();
            let dt = match prev {
                None => s.model.onset,
                Some(p) => m.pts.since(&p),
            };
            let adapted = match adaptation.advance(&m.stat, dt) {
                Ok(a) => a,
                Err(e) => {
                    let error = match (e, prev) {
                        (TimeError::Negative(_), Some(p)) => anyhow!(
                            "timestamps go backwards: {t} s comes after frame {} at {} s",
                            next.saturating_sub(1),
                            p.seconds()
                        ),
                        (e, _) => anyhow!(e),
                    };
                    control.fail(StageError {
                        stage: Stage::Adaptation,
                        frame: Some(m.index),
                        pts_s: Some(t),
                        error,
                    });
                    break 'outer;
                }
            };
            let white = scene_white(s.model.scene_white, m.white);
            let params = FrameParams::new(&adapted, &s.display, white, &p);
            out.nonfinite += m.stat.nonfinite;
            if let Some((path, w)) = trace.as_mut() {
                let row = TraceRow {
                    frame: m.index,
                    pts_s: t,
                    dt_s: dt.get(),
                    stat: m.stat,
                    adapted,
                    params,
                    kernel: s.kernel_name.clone(),
                };
                if let Err(e) = w.row(&row) {
                    let error = anyhow!("{}: cannot write the trace: {e}", path.display());
                    control.fail(StageError {
                        stage: Stage::Trace,
                        frame: Some(m.index),
                        pts_s: Some(t),
                        error,
                    });
                    break 'outer;
                }
            }
            let job = Adapted {
                index: m.index,
                params,
                payload: m.payload,
            };
            // The tone-mapping pool's channel is a blocking crossbeam channel.
            if tokio::task::block_in_place(|| tx.send(job).is_err()) {
                break 'outer;
            }
            prev = Some(m.pts);
            next += 1;
            out.frames += 1;
        }
    }
    drop(tx);
    if !control.aborted() && !pending.is_empty() {
        control.fail(StageError {
            stage: Stage::Adaptation,
            frame: Some(next),
            pts_s: None,
            error: anyhow!(
                "frame {next} never arrived ({} later frames waiting)",
                pending.len()
            ),
        });
    }
    if let Some((path, w)) = trace {
        let complete = !control.aborted() && !control.stopping();
        out.trace_path = finish_trace(&path, w, complete, &control);
    }
    out
}

type TraceFile = TraceWriter<std::io::BufWriter<std::fs::File>>;

fn open_trace(path: &std::path::Path) -> anyhow::Result<TraceFile> {
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow!("{}: cannot create the trace folder: {e}", dir.display()))?;
    }
    let tmp = temp_path(path);
    let f = std::fs::File::create(&tmp)
        .map_err(|e| anyhow!("{}: cannot create the trace: {e}", path.display()))?;
    TraceWriter::new(std::io::BufWriter::new(f))
        .map_err(|e| anyhow!("{}: cannot write the trace: {e}", path.display()))
}

/// Flushes the trace and moves it to its final name (complete run) or to
/// its partial name.
fn finish_trace(
    path: &std::path::Path,
    w: TraceFile,
    complete: bool,
    control: &Control,
) -> Option<PathBuf> {
    let tmp = temp_path(path);
    let target = if complete {
        path.to_path_buf()
    } else {
        partial_path(path)
    };
    let done = w
        .finish()
        .and_then(|b| b.into_inner().map_err(|e| e.into_error()))
        .and_then(|f| f.sync_all())
        .and_then(|_| std::fs::rename(&tmp, &target));
    match done {
        Ok(()) => Some(target),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            control.fail(StageError {
                stage: Stage::Trace,
                frame: None,
                pts_s: None,
                error: anyhow!("{}: cannot finish the trace: {e}", path.display()),
            });
            None
        }
    }
}

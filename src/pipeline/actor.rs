//! The adaptation actor ("actors with Tokio"): a task that owns the only
//! mutable adaptation state. It receives frame statistics (in any order),
//! puts them back in frame order, advances the state by each frame's real
//! elapsed time `t_k − t_{k−1}` from its timestamp, computes the frame's
//! parameters and its trace row, and sends them on. (The tone-mapping stage
//! adds the kernel's decisions to the row, and the sink writes it when it
//! writes the frame, so the trace always matches the output, up to the last
//! frame written.)
//!
//! It is generic over the payload that travels with a frame, so it cannot
//! touch pixels: it only moves them.

use super::config::ModelSpec;
use super::control::{Control, Stage, StageError};
use crate::io::Timestamp;
use crate::model::chromatic::{WhiteGoal, WhiteState};
use crate::model::{Adaptation, DisplayParams, FrameParams, FrameStatistic, TimeError};
use crate::trace::TraceRow;
use anyhow::anyhow;
use std::collections::BTreeMap;
use std::sync::Arc;

/// A frame's statistic, on its way to the actor.
pub struct Stated<P> {
    pub index: u64,
    pub pts: Timestamp,
    pub stat: FrameStatistic,
    /// The frame's white: fixed, or estimated from its pixels
    /// ([`super::white::SceneWhite`] decides which, in the statistic stage).
    pub white: WhiteGoal,
    pub payload: P,
}

/// A frame's parameters, on their way to the tone-mapping pool.
pub struct Adapted<P> {
    pub index: u64,
    pub params: FrameParams,
    /// The frame's trace row (when the run keeps a trace).
    pub trace: Option<TraceRow>,
    pub payload: P,
}

#[derive(Clone, Debug)]
pub struct ActorSettings {
    pub model: ModelSpec,
    pub display: DisplayParams,
    /// Make trace rows.
    pub trace: bool,
}

/// What the actor reports at the end.
#[derive(Clone, Debug, Default)]
pub struct ActorOutcome {
    pub frames: u64,
    pub nonfinite: u64,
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
    let mut white = WhiteState::default();
    let mut pending: BTreeMap<u64, Stated<P>> = BTreeMap::new();
    let mut next = 0u64;
    let mut prev: Option<Timestamp> = None;
    let mut out = ActorOutcome::default();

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
            let fw = white.advance(m.white, dt.get(), adapted.state.a_cone, &s.model.chromatic);
            let params = FrameParams::new(&adapted, &s.display, fw.rendered, &p);
            out.nonfinite += m.stat.nonfinite;
            let trace = s.trace.then(|| TraceRow {
                frame: m.index,
                pts_s: t,
                dt_s: dt.get(),
                stat: m.stat,
                adapted,
                params,
                white: fw,
                decisions: None,
            });
            let job = Adapted {
                index: m.index,
                params,
                trace,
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
    out
}

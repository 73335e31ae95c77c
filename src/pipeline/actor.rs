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

use super::checkpoint::{ActorCheckpoint, Bits};
use super::config::ModelSpec;
use super::control::{Control, Stage, StageError};
use crate::io::Timestamp;
use crate::model::chromatic::{FrameWhite, WhiteGoal, WhiteState};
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

/// The actor's whole mutable state between two frames: the adaptation
/// filter, the previous frame's timestamp and the next frame's index.
/// [`ActorState::checkpoint`] and [`ActorState::resume`] are the only ways
/// it goes out and comes back (a split run's chunks start from them).
#[derive(Clone, Debug)]
pub struct ActorState {
    adaptation: Adaptation,
    /// The adapted white (issue 10).
    white: WhiteState,
    prev: Option<Timestamp>,
    next: u64,
}

/// One frame through the actor.
#[derive(Clone, Copy, Debug)]
pub struct Step {
    pub adapted: crate::model::AdaptedFrame,
    pub params: FrameParams,
    pub dt: crate::units::Seconds,
    pub white: FrameWhite,
}

impl ActorState {
    /// The state before the first frame.
    pub fn new(model: &ModelSpec) -> Self {
        ActorState {
            adaptation: Adaptation::new(model.params, model.init),
            white: WhiteState::default(),
            prev: None,
            next: 0,
        }
    }

    /// Resumes from a checkpoint made by [`ActorState::checkpoint`] in a run
    /// with the same model settings.
    pub fn resume(model: &ModelSpec, c: &ActorCheckpoint) -> Result<Self, String> {
        let prev =
            match c.prev_pts {
                None => None,
                Some(p) => Some(p.timestamp().ok_or_else(|| {
                    format!("prev_pts has an invalid time base {}/{}", p.num, p.den)
                })?),
            };
        Ok(ActorState {
            adaptation: Adaptation::resume(
                model.params,
                model.init,
                c.adaptation.as_ref().map(Into::into),
                c.exposure.0,
            ),
            white: WhiteState {
                filter: c.white.as_ref().map(Into::into),
            },
            prev,
            next: c.next_frame,
        })
    }

    /// The state before the next frame.
    pub fn checkpoint(&self) -> ActorCheckpoint {
        let (state, exposure) = self.adaptation.raw();
        ActorCheckpoint {
            next_frame: self.next,
            adaptation: state.map(Into::into),
            exposure: Bits(exposure),
            white: self.white.filter.map(Into::into),
            prev_pts: self.prev.map(Into::into),
        }
    }

    /// The index of the next frame.
    pub fn next_frame(&self) -> u64 {
        self.next
    }

    /// Advances by one frame (the next one, at `pts`): its `dt` from the
    /// previous frame's timestamp (`model.onset` for the first), its state
    /// and its parameters.
    pub fn step(
        &mut self,
        s: &ActorSettings,
        pts: Timestamp,
        stat: &FrameStatistic,
        white: WhiteGoal,
    ) -> Result<Step, StageError> {
        let t = pts.seconds();
        let dt = match self.prev {
            None => s.model.onset,
            Some(p) => pts.since(&p),
        };
        let adapted = self.adaptation.advance(stat, dt).map_err(|e| {
            let error = match (e, self.prev) {
                (TimeError::Negative(_), Some(p)) => anyhow!(
                    "timestamps go backwards: {t} s comes after frame {} at {} s",
                    self.next.saturating_sub(1),
                    p.seconds()
                ),
                (e, _) => anyhow!(e),
            };
            StageError {
                stage: Stage::Adaptation,
                frame: Some(self.next),
                pts_s: Some(t),
                error,
            }
        })?;
        let white = self
            .white
            .advance(white, dt.get(), adapted.state.a_cone, &s.model.chromatic);
        let params = FrameParams::new(&adapted, &s.display, white.rendered, &s.model.params);
        self.prev = Some(pts);
        self.next += 1;
        Ok(Step {
            adapted,
            params,
            dt,
            white,
        })
    }

    /// The trace row of a frame that went through [`ActorState::step`].
    pub fn row(index: u64, pts: Timestamp, stat: FrameStatistic, step: &Step) -> TraceRow {
        TraceRow {
            frame: index,
            pts_s: pts.seconds(),
            dt_s: step.dt.get(),
            stat,
            adapted: step.adapted,
            params: step.params,
            white: step.white,
            decisions: None,
        }
    }
}

/// Runs the actor until its input closes or the run aborts, from `start`
/// (a fresh [`ActorState::new`], or a resumed checkpoint: frame indices then
/// start at its `next_frame`).
pub async fn run<P: Send + 'static>(
    mut rx: tokio::sync::mpsc::Receiver<Stated<P>>,
    tx: crossbeam_channel::Sender<Adapted<P>>,
    s: ActorSettings,
    control: Arc<Control>,
    start: ActorState,
) -> ActorOutcome {
    let mut state = start;
    let mut pending: BTreeMap<u64, Stated<P>> = BTreeMap::new();
    let mut out = ActorOutcome::default();

    'outer: while let Some(msg) = rx.recv().await {
        if control.aborted() {
            break;
        }
        pending.insert(msg.index, msg);
        while let Some(m) = pending.remove(&state.next_frame()) {
            let step = match state.step(&s, m.pts, &m.stat, m.white) {
                Ok(st) => st,
                Err(e) => {
                    control.fail(e);
                    break 'outer;
                }
            };
            out.nonfinite += m.stat.nonfinite;
            let trace = s
                .trace
                .then(|| ActorState::row(m.index, m.pts, m.stat, &step));
            let job = Adapted {
                index: m.index,
                params: step.params,
                trace,
                payload: m.payload,
            };
            // The tone-mapping pool's channel is a blocking crossbeam channel.
            if tokio::task::block_in_place(|| tx.send(job).is_err()) {
                break 'outer;
            }
            out.frames += 1;
        }
    }
    let next = state.next_frame();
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

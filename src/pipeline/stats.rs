//! The statistics stage (a pool of threads): each frame's luminance
//! statistic (MODEL_NOTES S3) and its white goal (issue 10), computed in
//! parallel and sent to the adaptation actor. The split runs' plan pass
//! calls [`frame_stat`] too, so both compute the same numbers.

use super::actor::Stated;
use super::control::Control;
use crate::io::{Frame, FramePixels};
use crate::model::statistic::{StatStride, frame_statistic};
use crossbeam_channel as cb;

/// A decoded frame on its way to the statistics pool.
pub(super) struct StatMsg {
    pub(super) frame: Frame,
}

pub(super) fn stats_stage(
    rx: cb::Receiver<StatMsg>,
    tx: tokio::sync::mpsc::Sender<Stated<Frame>>,
    c: &Control,
    p: &crate::model::ModelParams,
    stride: StatStride,
    fast: bool,
    policy: super::white::SceneWhite,
) {
    for StatMsg { mut frame } in rx {
        if c.aborted() {
            break;
        }
        let (stat, white) = frame_stat(&mut frame, p, stride, fast, policy);
        let msg = Stated {
            index: frame.index,
            pts: frame.pts,
            stat,
            white,
            payload: frame,
        };
        if tx.blocking_send(msg).is_err() {
            break;
        }
    }
}

/// The statistic and the white goal of a frame as the statistics stage
/// computes them (the split runs' plan pass calls the same). Unless
/// the fast path takes the frame (it stays Y'CbCr), a Y'CbCr frame is
/// decoded to linear light here and handed on so (the tone-mapping stage
/// would decode it again).
pub fn frame_stat(
    frame: &mut Frame,
    p: &crate::model::ModelParams,
    stride: StatStride,
    fast: bool,
    policy: super::white::SceneWhite,
) -> (crate::model::FrameStatistic, super::white::WhiteGoal) {
    let stride = stride.for_size(frame.width, frame.height);
    let stat = luminance_stat(frame, p, stride, fast);
    // After the statistic: a frame it decoded is read as linear light.
    (stat, super::white::frame_goal(policy, frame, p))
}

/// The luminance part of [`frame_stat`].
fn luminance_stat(
    frame: &mut Frame,
    p: &crate::model::ModelParams,
    stride: usize,
    fast: bool,
) -> crate::model::FrameStatistic {
    match &frame.pixels {
        // Fast path: the statistic straight from the planes (within
        // 5·10⁻⁴ of the reference, `kernel::yuv`; any chroma subsampling,
        // transfer and stride, HLG included), and the frame stays Y'CbCr for
        // the fused tone-mapping pass.
        FramePixels::Yuv(planes) if fast => {
            crate::kernel::yuv::fast_statistic_yuv(planes, stride, p)
        }
        _ => {
            if let FramePixels::Yuv(_) = &frame.pixels {
                let (space, data) = frame.linear();
                let data = data.into_owned();
                frame.pixels = FramePixels::Linear { space, data };
            }
            let (space, data) = frame.linear();
            let m = space.to_xyz();
            let to_xyz = matches!(space, crate::io::PixelSpace::LinearRgb(_)).then_some(&m);
            if fast {
                // Within 10⁻⁴ of the reference (`kernel::statistic`).
                crate::kernel::statistic::fast_statistic_linear(
                    &data,
                    frame.width,
                    to_xyz,
                    stride,
                    p,
                )
            } else {
                frame_statistic(&data, frame.width, to_xyz, stride, p)
            }
        }
    }
}

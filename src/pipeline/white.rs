//! Which white a frame is rendered with (issue 10): the `model.scene_white`
//! policy, the frame's white goal (stated or estimated from its pixels), and
//! how it is estimated from the frame's pixels. (The adapted white itself is
//! model state: [`crate::model::chromatic::WhiteState`].)

use crate::colour::{D65, Xy, mat3_vec};
use crate::io::{Frame, FramePixels, PixelSpace};
use crate::model::white::{Estimator, WhiteSamples, sample_stride};
use crate::model::{ModelParams, input::sanitize_xyz};

pub use crate::model::chromatic::WhiteGoal;

/// `model.scene_white`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum SceneWhite {
    /// The white the source states (EXR `adoptedNeutral` or
    /// `chromaticities`; a graded video's D65), else estimated from each
    /// frame and adapted to over time (the default).
    #[default]
    Auto,
    /// Always estimated from the frames, whatever the source states.
    Estimate,
    /// The paper's mode: the source's white, else D65, applied at once.
    File,
    /// One white for every frame, applied at once (`d65` or `[x, y]`).
    Fixed(Xy),
}

impl SceneWhite {
    /// Whether a frame's white is estimated from its pixels, given the
    /// white its source states (a video source states its primaries' white:
    /// graded video is balanced for its mastering display's D65).
    pub fn estimates(self, stated: Option<Xy>) -> bool {
        match self {
            SceneWhite::Auto => stated.is_none(),
            SceneWhite::Estimate => true,
            SceneWhite::File | SceneWhite::Fixed(_) => false,
        }
    }

    /// The white of a frame that is not estimated.
    pub fn fixed(self, stated: Option<Xy>) -> Xy {
        match self {
            SceneWhite::Fixed(w) => w,
            _ => stated.unwrap_or(D65),
        }
    }
}

/// The white goal of a frame under `policy`.
pub fn frame_goal(policy: SceneWhite, frame: &Frame, p: &ModelParams) -> WhiteGoal {
    if policy.estimates(frame.white) {
        WhiteGoal::Estimated(estimate_frame(frame, p))
    } else {
        WhiteGoal::Fixed(policy.fixed(frame.white))
    }
}

/// The estimate of a frame's white ([`Estimator::USED`] on a grid of
/// at most `MAX_SAMPLES` pixels).
pub fn estimate_frame(frame: &Frame, p: &ModelParams) -> Option<Xy> {
    let (w, h) = (frame.width, frame.height);
    let s = sample_stride(w, h);
    let mut samples = WhiteSamples::with_capacity(w.div_ceil(s) * h.div_ceil(s));
    match &frame.pixels {
        FramePixels::Yuv(planes) => {
            let dec = crate::kernel::decode::Decoder::new(planes.signal);
            let m = planes.signal.primaries.rgb_to_xyz();
            for y in (0..h).step_by(s) {
                for x in (0..w).step_by(s) {
                    let rgb = dec.decode(planes.sample(x, y)).map(f64::from);
                    samples.push(sanitize_xyz(mat3_vec(&m, rgb), p), p.l_floor);
                }
            }
        }
        _ => {
            let (space, data) = frame.linear();
            return estimate_linear(&data, w, h, space, p);
        }
    }
    samples.estimate(Estimator::USED)
}

/// [`estimate_frame`] of linear pixels (row-major, `width` per row).
pub fn estimate_linear(
    data: &[[f32; 3]],
    width: usize,
    height: usize,
    space: PixelSpace,
    p: &ModelParams,
) -> Option<Xy> {
    let s = sample_stride(width, height);
    let mut samples = WhiteSamples::with_capacity(width.div_ceil(s) * height.div_ceil(s));
    let m = space.to_xyz();
    let rgb = matches!(space, PixelSpace::LinearRgb(_));
    for y in (0..height).step_by(s) {
        for x in (0..width).step_by(s) {
            let Some(px) = data.get(y * width + x) else {
                continue;
            };
            let v = px.map(f64::from);
            let xyz = if rgb { mat3_vec(&m, v) } else { v };
            if xyz.iter().all(|c| c.is_finite()) {
                samples.push(sanitize_xyz(xyz, p), p.l_floor);
            }
        }
    }
    samples.estimate(Estimator::USED)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn policy() {
        let w = Xy::new(0.4, 0.4);
        let a = Some(w);
        assert!(SceneWhite::Auto.estimates(None));
        assert!(!SceneWhite::Auto.estimates(a));
        assert!(SceneWhite::Estimate.estimates(a));
        assert!(!SceneWhite::File.estimates(None));
        assert_eq!(SceneWhite::File.fixed(None), D65);
        assert_eq!(SceneWhite::File.fixed(a), w);
        assert_eq!(SceneWhite::Fixed(D65).fixed(a), D65);
    }
}

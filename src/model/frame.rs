//! Per-frame parameters (MODEL_NOTES S8, S12, S14, S16): everything the
//! per-pixel evaluation needs, computed once per frame in `f64` from the
//! adaptation state, and kept apart from the evaluation (as libplacebo keeps
//! a curve's parameters apart from its evaluation).

use super::ModelParams;
use super::adaptation::{AdaptationState, AdaptedFrame};
use super::chromatic::von_kries_matrix;
use super::display::DisplayParams;
use super::hunt::{sigma_cone, sigma_rod, unit_response};
use crate::colour::{D65, Mat3, Xy};

/// Which rule of the inverse appearance model (seed §4.4) maps the frame (D9).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MappingCase {
    /// 1: `[K_s, W_s] ⊆ [K_d, W_d]`: `R' = R` ("no operation").
    Contained = 1,
    /// 2: scene span larger than the display's: affine map of `[K_s, W_s]` onto `[K_d, W_d]`.
    Compress = 2,
    /// 3: seed eq. 24, `R' = R − W_s + W_d`.
    ShiftWhite = 3,
    /// 4: seed eq. 25, `R' = R + K_d − K_s`.
    ShiftBlack = 4,
}

impl MappingCase {
    /// The case number used in the trace (1–4).
    pub fn number(self) -> u8 {
        self as u8
    }
}

/// Seed §4.4 with D9: the case and its affine coefficients `R' = slope·R + offset`.
///
/// Case 2's `slope = span_d/span_s` divides by the scene span; a span below
/// 1e-30 (impossible for B > 0, but cheap to guard) falls through to 3/4.
/// The map is continuous across case boundaries (oracle 9).
pub fn mapping(w_s: f64, k_s: f64, w_d: f64, k_d: f64) -> (MappingCase, f64, f64) {
    let (span_s, span_d) = (w_s - k_s, w_d - k_d);
    let (mid_s, mid_d) = (0.5 * (w_s + k_s), 0.5 * (w_d + k_d));
    if w_s <= w_d && k_s >= k_d {
        (MappingCase::Contained, 1.0, 0.0)
    } else if span_s > span_d && span_s > 1e-30 {
        let slope = span_d / span_s;
        (MappingCase::Compress, slope, k_d - k_s * slope)
    } else if mid_s > mid_d {
        (MappingCase::ShiftWhite, 1.0, w_d - w_s)
    } else {
        (MappingCase::ShiftBlack, 1.0, k_d - k_s)
    }
}

/// The per-frame scalars of one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameParams {
    pub n: f64,
    pub state: AdaptationState,
    pub sigma_cone: f64,
    pub sigma_rod: f64,
    pub ln_sigma_cone: f64,
    pub ln_sigma_rod: f64,
    /// Scene REF white and black as responses (S12).
    pub w_s: f64,
    pub k_s: f64,
    pub case: MappingCase,
    pub slope: f64,
    pub offset: f64,
    pub display: DisplayParams,
    /// Scene white as `(X/Y, 1, Z/Y)` (S17; D65 by default).
    pub scene_white: [f64; 3],
    /// Combined von Kries matrix, `None` when the whites are equal (S19).
    pub von_kries: Option<Mat3>,
    pub e_max: f64,
    /// The frame renders as display black (`Init::Dark`, no exposure yet).
    pub black: bool,
    pub model: ModelParams,
}

impl FrameParams {
    /// Computes the frame's scalars from its adapted state.
    pub fn new(
        frame: &AdaptedFrame,
        display: &DisplayParams,
        scene_white: Xy,
        p: &ModelParams,
    ) -> Self {
        let s = frame.state;
        let sigma_c = sigma_cone(s.a_cone);
        let sigma_r = sigma_rod(s.a_rod);
        let (lsc, lsr) = (sigma_c.ln(), sigma_r.ln());
        let refr = |k: f64| {
            s.b_cone * unit_response((k * s.a_cone).ln(), lsc, p.n)
                + s.b_rod * unit_response((k * s.a_rod).ln(), lsr, p.n)
        };
        let (w_s, k_s) = (refr(p.k_white), refr(p.k_black));
        let (case, slope, offset) = mapping(w_s, k_s, display.w_d, display.k_d);
        FrameParams {
            n: p.n,
            state: s,
            sigma_cone: sigma_c,
            sigma_rod: sigma_r,
            ln_sigma_cone: lsc,
            ln_sigma_rod: lsr,
            w_s,
            k_s,
            case,
            slope,
            offset,
            display: *display,
            scene_white: scene_white.to_xyz_unit_y(),
            von_kries: von_kries_matrix(scene_white, D65),
            e_max: p.e_max,
            black: frame.black,
            model: *p,
        }
    }

    /// Convenience: the parameters of a given state (not black), D65 scene white.
    pub fn from_state(state: AdaptationState, display: &DisplayParams, p: &ModelParams) -> Self {
        let f = AdaptedFrame {
            state,
            exposure: crate::units::Seconds(f64::INFINITY),
            black: false,
        };
        Self::new(&f, display, D65, p)
    }

    /// The mapped response `R'` (S14), clamped to `[0, R_max,d]`.
    #[inline]
    pub fn map_response(&self, r: f64) -> f64 {
        (self.slope * r + self.offset).clamp(0.0, self.display.r_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle 9: the map R' is continuous across the case boundaries.
    #[test]
    fn oracle9_continuity() {
        let (w_d, k_d) = (0.2230357, 0.0098617);
        let r_probe = [0.0, 0.005, 0.05, 0.15, 0.3];
        let eval = |w_s: f64, k_s: f64, r: f64| {
            let (_, s, o) = mapping(w_s, k_s, w_d, k_d);
            s * r + o
        };
        for eps in [1e-3, 1e-6, 1e-9] {
            // W_s = W_d (1 ↔ 3), with K_s inside.
            let jumps = [
                (w_d - eps, 0.02, w_d + eps, 0.02),
                // K_s = K_d (1 ↔ 4).
                (0.15, k_d + eps, 0.15, k_d - eps),
                // span_s = span_d, shifted up (2 ↔ 3).
                (w_d + 0.05 + eps, k_d + 0.05, w_d + 0.05 - eps, k_d + 0.05),
                // span_s = span_d, shifted down (2 ↔ 4).
                (
                    w_d - 0.005 + eps,
                    k_d - 0.005,
                    w_d - 0.005 - eps,
                    k_d - 0.005,
                ),
            ];
            for (wa, ka, wb, kb) in jumps {
                let (ca, _, _) = mapping(wa, ka, w_d, k_d);
                let (cb, _, _) = mapping(wb, kb, w_d, k_d);
                assert_ne!(ca, cb, "the probe must straddle a boundary");
                for r in r_probe {
                    let d = (eval(wa, ka, r) - eval(wb, kb, r)).abs();
                    assert!(d <= 4.0 * eps, "eps {eps}, r {r}: {ca:?}→{cb:?} jump {d}");
                }
            }
        }
    }
}

//! The adaptation state and its update over elapsed time (MODEL_NOTES S4–S7).
//!
//! Four global `f64` scalars carry the eye across frames (D1): the neural
//! adaptation luminances `A_cone`, `A_rod` (cd/m²) and the unbleached pigment
//! fractions `B_cone`, `B_rod` ∈ [0, 1]. The paper's pixel index `i` in eqs.
//! 11–17 is read as the frame index.
//!
//! Both filters are solved **exactly** for a goal held over the interval, so
//! the state after a given span of time does not depend on how the span is cut
//! into frames (oracle 3). The paper's eqs. 13–17 are the forward-Euler step of
//! the same bleaching ODE; see [`euler_bleach_step`] for why it is not used.

use super::ModelParams;
use super::statistic::FrameStatistic;
use crate::units::Seconds;

/// The four adaptation scalars.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptationState {
    /// Neural adaptation luminance of the cones, cd/m² (seed eqs. 8, 10–12).
    pub a_cone: f64,
    /// Neural adaptation luminance of the rods, cd/m² (seed eqs. 8, 9, 11, 12).
    pub a_rod: f64,
    /// Unbleached cone pigment fraction (seed eqs. 13, 16, 17).
    pub b_cone: f64,
    /// Unbleached rod pigment fraction (seed eqs. 13–15).
    pub b_rod: f64,
}

/// Steady-state unbleached fraction `B∞ = I0/(I0 + G)` (seed eqs. 26, 27).
#[inline]
pub fn bleach_steady(g: f64, i0: f64) -> f64 {
    i0 / (i0 + g)
}

/// S4: exact neural filter, `A ← A·e + G·(1 − e)` with `e = exp(−T/t0)`.
///
/// This is seed eqs. 8, 11, 12 (`A_i = A_{i−1} + F·(L_i − A_{i−1})`, `F = 1 −
/// exp(−T/t0)`) written as a convex combination of two non-negative terms, so
/// it never cancels; `1 − e` is `−expm1(−T/t0)`. `T = 0` returns `A` exactly.
#[inline]
pub fn neural_step(a: f64, g: f64, dt: f64, t0: f64) -> f64 {
    let x = -dt / t0;
    a * x.exp() + g * (-x.exp_m1())
}

/// S5b: exact solution of the bleaching ODE (S5a)
/// `dB/dt = (1 − B)/τ − B·G/(τ·I0)` for `G` held over `T`:
/// `λ = 1 + G/I0`, `B∞ = 1/λ`, `B ← B·e + B∞·(1 − e)`, `e = exp(−λT/τ)`.
/// A convex combination of values in [0, 1], so it stays in [0, 1] for any T.
#[inline]
pub fn bleach_step(b: f64, g: f64, dt: f64, tau: f64, i0: f64) -> f64 {
    let lambda = 1.0 + g / i0;
    let x = -lambda * dt / tau;
    let b_inf = bleach_steady(g, i0);
    (b * x.exp() + b_inf * (-x.exp_m1())).clamp(0.0, 1.0)
}

/// The paper's literal bleaching update, seed eqs. 13–17 (forward Euler),
/// with `const` read as the previous B: `B ← B + T(1−B)/τ − T·B·G/(τ·I0)`.
///
/// Kept **only** to document oracle 6: it is stable only for `T < 2τ/λ`
/// (rods at 1000 cd/m²: 32 ms) and drives B negative at pfstmo's 16 fps.
pub fn euler_bleach_step(b: f64, g: f64, dt: f64, tau: f64, i0: f64) -> f64 {
    let k = dt * (1.0 - b) / tau; // eq. 14 / 16
    let j = dt * (b / (tau * i0)) * g; // eq. 15 / 17 (16 = 400·0.04, 2.2e8 = 110·2e6)
    b + (k - j) // eq. 13
}

impl AdaptationState {
    /// The state fully adapted to the goals (S6 `Init::SteadyState`).
    pub fn steady(g_cone: f64, g_rod: f64, p: &ModelParams) -> Self {
        let (gc, gr) = (clean_goal(g_cone, p), clean_goal(g_rod, p));
        AdaptationState {
            a_cone: gc.max(p.l_floor),
            a_rod: gr.max(p.l_floor),
            b_cone: bleach_steady(gc, p.i0_cone),
            b_rod: bleach_steady(gr, p.i0_rod),
        }
    }

    /// The dark-adapted state (S6 `Init::Dark`): A at the floor, pigments fully regenerated.
    pub fn dark(p: &ModelParams) -> Self {
        AdaptationState {
            a_cone: p.l_floor,
            a_rod: p.l_floor,
            b_cone: 1.0,
            b_rod: 1.0,
        }
    }

    /// The state after `dt` seconds of the held goals (S4, S5b). `dt` must be
    /// finite and ≥ 0 (checked by [`Adaptation::advance`]); `dt = 0` returns
    /// the state unchanged, bit for bit.
    pub fn advanced(&self, g_cone: f64, g_rod: f64, dt: f64, p: &ModelParams) -> Self {
        if dt == 0.0 {
            return *self;
        }
        let (gc, gr) = (clean_goal(g_cone, p), clean_goal(g_rod, p));
        AdaptationState {
            a_cone: neural_step(self.a_cone, gc, dt, p.t0_cone).max(p.l_floor),
            a_rod: neural_step(self.a_rod, gr, dt, p.t0_rod).max(p.l_floor),
            b_cone: bleach_step(self.b_cone, gc, dt, p.tau_cone, p.i0_cone),
            b_rod: bleach_step(self.b_rod, gr, dt, p.tau_rod, p.i0_rod),
        }
    }

    /// Checks a user-given state: A finite and > 0, B in [0, 1].
    pub fn validate(&self) -> Result<(), String> {
        for (name, a) in [("a_cone", self.a_cone), ("a_rod", self.a_rod)] {
            if !(a.is_finite() && a > 0.0) {
                return Err(format!(
                    "{name} must be a finite luminance > 0 cd/m², got {a}"
                ));
            }
        }
        for (name, b) in [("b_cone", self.b_cone), ("b_rod", self.b_rod)] {
            if !(0.0..=1.0).contains(&b) {
                return Err(format!("{name} must be in [0, 1], got {b}"));
            }
        }
        Ok(())
    }
}

/// A goal as the filters accept it: NaN → floor, clamped to [0, l_ceil].
#[inline]
fn clean_goal(g: f64, p: &ModelParams) -> f64 {
    if g.is_nan() {
        p.l_floor
    } else {
        g.clamp(0.0, p.l_ceil)
    }
}

/// How the eye starts (S6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Init {
    /// Adapted to the first frame: no transient at frame 0 (default).
    Steady,
    /// Dark-adapted, no light seen yet. A frame rendered before any exposure
    /// time has accumulated is display black (paper §6: "T = 0 … black").
    Dark,
    /// An explicit state (tests, resuming a run).
    Given(AdaptationState),
}

/// A time step the model cannot take (S7).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimeError {
    #[error("elapsed time {0} s is negative (timestamps go backwards)")]
    Negative(f64),
    #[error("elapsed time {0} s is not a finite number")]
    NonFinite(f64),
}

/// The state of one frame as the actor emits it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptedFrame {
    pub state: AdaptationState,
    /// Total light exposure time since the start, seconds (`Init::Dark` clock).
    pub exposure: Seconds,
    /// True when the frame must render as display black: `Init::Dark` and no
    /// exposure yet (D6).
    pub black: bool,
}

/// The adaptation filter: the only mutable state of the model.
#[derive(Clone, Debug)]
pub struct Adaptation {
    params: ModelParams,
    init: Init,
    state: Option<AdaptationState>,
    exposure: f64,
}

impl Adaptation {
    pub fn new(params: ModelParams, init: Init) -> Self {
        Adaptation {
            params,
            init,
            state: None,
            exposure: 0.0,
        }
    }

    /// Resumes a filter from what [`Adaptation::raw`] returned: the state
    /// after the last frame (`None` before the first frame) and the exposure
    /// clock. With the same `params` and `init`, the resumed filter advances
    /// exactly as the original would have.
    pub fn resume(
        params: ModelParams,
        init: Init,
        state: Option<AdaptationState>,
        exposure: f64,
    ) -> Self {
        Adaptation {
            params,
            init,
            state,
            exposure,
        }
    }

    /// The filter's own mutable state, for a checkpoint: the state after the
    /// last frame (`None` before the first) and the exposure clock (s).
    pub fn raw(&self) -> (Option<AdaptationState>, f64) {
        (self.state, self.exposure)
    }

    pub fn params(&self) -> &ModelParams {
        &self.params
    }

    /// The current state, `None` before the first frame of a `Steady` start.
    pub fn state(&self) -> Option<AdaptationState> {
        self.state.or(match self.init {
            Init::Steady => None,
            Init::Dark => Some(AdaptationState::dark(&self.params)),
            Init::Given(s) => Some(s),
        })
    }

    /// Discards the state (seek, splice, source change); the next frame is
    /// frame 0 of the init mode.
    pub fn reset(&mut self) {
        self.state = None;
        self.exposure = 0.0;
    }

    /// Advances by `dt` seconds with the frame's goals held over the interval
    /// (D3), and returns the state that renders this frame.
    ///
    /// For the first frame, `dt` is the time since stimulus onset: ignored by
    /// `Steady`, applied from the dark or given state otherwise.
    pub fn advance(
        &mut self,
        stat: &FrameStatistic,
        dt: Seconds,
    ) -> Result<AdaptedFrame, TimeError> {
        let dt = dt.get();
        if !dt.is_finite() {
            return Err(TimeError::NonFinite(dt));
        }
        if dt < 0.0 {
            return Err(TimeError::Negative(dt));
        }
        let p = &self.params;
        let next = match self.state() {
            None => AdaptationState::steady(stat.g_cone, stat.g_rod, p),
            Some(prev) => {
                self.exposure += dt;
                prev.advanced(stat.g_cone, stat.g_rod, dt, p)
            }
        };
        self.state = Some(next);
        Ok(AdaptedFrame {
            state: next,
            exposure: Seconds(self.exposure),
            black: matches!(self.init, Init::Dark) && self.exposure == 0.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> ModelParams {
        ModelParams::default()
    }

    fn rel(a: f64, b: f64) -> f64 {
        if a == b {
            0.0
        } else {
            (a - b).abs() / a.abs().max(b.abs())
        }
    }

    fn state_rel(a: &AdaptationState, b: &AdaptationState) -> f64 {
        rel(a.a_cone, b.a_cone)
            .max(rel(a.a_rod, b.a_rod))
            .max(rel(a.b_cone, b.b_cone))
            .max(rel(a.b_rod, b.b_rod))
    }

    /// Oracle 1: step response at the time constant.
    #[test]
    fn oracle1_step_response_at_tau() {
        let p = p();
        let a0 = 1e-6;
        let a = neural_step(a0, 100.0, p.t0_cone, p.t0_cone);
        let e1 = (-1.0f64).exp();
        // Exact: 1 − e⁻¹ plus the start value's share A0/G·e⁻¹ (3.7e-9).
        assert!((a / 100.0 - (1.0 - e1 * (1.0 - a0 / 100.0))).abs() < 1e-12);
        assert!((a / 100.0 - 0.6321206).abs() < 5e-8, "{}", a / 100.0);
        // Rods from B = 0 in the dark (G = 0) for τ_rod = 400 s.
        let b = bleach_step(0.0, 0.0, 400.0, p.tau_rod, p.i0_rod);
        assert!((b - (1.0 - e1)).abs() < 1e-12, "{b}");
    }

    /// Oracle 2: half bleach at G = I0.
    #[test]
    fn oracle2_half_bleach() {
        let p = p();
        let s = AdaptationState::steady(2e6, 0.04, &p);
        assert_eq!(s.b_cone, 0.5);
        assert_eq!(s.b_rod, 0.5);
        // And the exact update converges to it.
        let long = AdaptationState::dark(&p).advanced(2e6, 0.04, 1e5, &p);
        assert!((long.b_cone - 0.5).abs() < 1e-12 && (long.b_rod - 0.5).abs() < 1e-12);
    }

    /// Oracle 3: frame-rate invariance for a held goal.
    #[test]
    fn oracle3_frame_rate_invariance() {
        let p = p();
        let start = AdaptationState::steady(0.01, 0.008, &p);
        let (gc, gr) = (500.0, 420.0);
        let one = start.advanced(gc, gr, 2.0, &p);
        for fps in [24.0, 30.0, 60.0, 144.0] {
            let n = (2.0 * fps) as usize;
            let mut s = start;
            for _ in 0..n {
                s = s.advanced(gc, gr, 1.0 / fps, &p);
            }
            assert!(
                state_rel(&s, &one) <= 1e-12,
                "{fps} fps: {}",
                state_rel(&s, &one)
            );
        }
        // Irregular steps summing to 2 s (deterministic pseudo-random).
        let mut steps = Vec::new();
        let mut x = 12345u64;
        let mut total = 0.0;
        while total < 1.9 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let dt = 0.001 + (x >> 11) as f64 / (1u64 << 53) as f64 * 0.07;
            steps.push(dt);
            total += dt;
        }
        steps.push(2.0 - total);
        let mut s = start;
        for dt in steps {
            s = s.advanced(gc, gr, dt, &p);
        }
        assert!(state_rel(&s, &one) <= 1e-12, "vfr: {}", state_rel(&s, &one));
    }

    /// Oracle 5: B stays in [0, 1].
    #[test]
    fn oracle5_b_bounds() {
        let p = p();
        for dt in [0.0, 1e-6, 1.0 / 30.0, 10.0, 1e6] {
            for g in [0.0, 1e-6, 1.0, 1e8] {
                for b0 in [0.0, 0.3, 1.0] {
                    for (tau, i0) in [(p.tau_cone, p.i0_cone), (p.tau_rod, p.i0_rod)] {
                        let b = bleach_step(b0, g, dt, tau, i0);
                        assert!((0.0..=1.0).contains(&b), "{b} at dt {dt} g {g}");
                    }
                }
            }
        }
    }

    /// Oracle 6: the paper's forward-Euler bleaching diverges; the exact update does not.
    #[test]
    fn oracle6_euler_regression() {
        let p = p();
        let (mut euler, mut exact) = (1.0, 1.0);
        for _ in 0..5 {
            euler = euler_bleach_step(euler, 1000.0, 1.0 / 16.0, p.tau_rod, p.i0_rod);
            exact = bleach_step(exact, 1000.0, 1.0 / 16.0, p.tau_rod, p.i0_rod);
        }
        assert!(euler < 0.0, "Euler B_rod = {euler}");
        assert!((euler - -207.4).abs() < 0.1, "Euler B_rod = {euler}");
        assert!((exact - 4.0e-5).abs() < 1e-6, "exact B_rod = {exact}");
        // For T ≪ τ/λ the two agree to O(T²).
        let e = euler_bleach_step(0.8, 1.0, 1e-3, p.tau_cone, p.i0_cone);
        let x = bleach_step(0.8, 1.0, 1e-3, p.tau_cone, p.i0_cone);
        assert!((e - x).abs() < 1e-10);
    }

    /// Oracle 13: T = 0 semantics and the dark-room numbers.
    #[test]
    fn oracle13_zero_time() {
        let p = p();
        let stat = FrameStatistic::from_goals(1000.0, 843.0);
        let mut dark = Adaptation::new(p, Init::Dark);
        let f0 = dark.advance(&stat, Seconds(0.0)).unwrap();
        assert!(f0.black);
        let f1 = dark.advance(&stat, Seconds(0.3)).unwrap();
        assert!(!f1.black);
        assert!(
            (f1.state.a_cone - 976.48).abs() < 0.01,
            "{}",
            f1.state.a_cone
        );
        assert!((f1.state.a_rod - 728.91).abs() < 0.01, "{}", f1.state.a_rod);
        assert!(
            (f1.state.b_rod - 4.76e-5).abs() < 0.01e-5,
            "{}",
            f1.state.b_rod
        );
        // A later frame with T = 0 keeps the state bit for bit.
        let f2 = dark.advance(&stat, Seconds(0.0)).unwrap();
        assert_eq!(f2.state, f1.state);
        assert!(!f2.black);
        // Steady: frame 0 is never black, and is adapted to the frame.
        let mut steady = Adaptation::new(p, Init::Steady);
        let s0 = steady.advance(&stat, Seconds(0.0)).unwrap();
        assert!(!s0.black);
        assert_eq!(s0.state.a_cone, 1000.0);
    }

    #[test]
    fn negative_or_nonfinite_dt_is_an_error() {
        let mut a = Adaptation::new(p(), Init::Steady);
        let stat = FrameStatistic::from_goals(10.0, 8.0);
        a.advance(&stat, Seconds(0.0)).unwrap();
        assert_eq!(
            a.advance(&stat, Seconds(-0.01)),
            Err(TimeError::Negative(-0.01))
        );
        assert!(matches!(
            a.advance(&stat, Seconds(f64::NAN)),
            Err(TimeError::NonFinite(_))
        ));
        assert!(matches!(
            a.advance(&stat, Seconds(f64::INFINITY)),
            Err(TimeError::NonFinite(_))
        ));
    }

    #[test]
    fn given_state_is_used_and_reset_restarts() {
        let p = p();
        let g = AdaptationState {
            a_cone: 3.0,
            a_rod: 2.0,
            b_cone: 0.9,
            b_rod: 0.5,
        };
        let mut a = Adaptation::new(p, Init::Given(g));
        let stat = FrameStatistic::from_goals(100.0, 80.0);
        assert_eq!(a.advance(&stat, Seconds(0.0)).unwrap().state, g);
        let moved = a.advance(&stat, Seconds(0.1)).unwrap().state;
        assert!(moved.a_cone > 3.0);
        a.reset();
        assert_eq!(a.advance(&stat, Seconds(0.0)).unwrap().state, g);
    }
}

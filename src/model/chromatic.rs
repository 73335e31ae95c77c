//! Chromatic adaptation: the von Kries transform (MODEL_NOTES S19; seed
//! eqs. 35, 36; D13), and, ADDED (issue 10), the white the eye is adapted to
//! over time ([`WhiteFilter`]) and its degree of adaptation ([`degree_cat16`]).

use crate::colour::{D65, Mat3, Xy, mat3_inverse, mat3_mul, mat3_vec};
use serde::{Deserialize, Serialize};

/// The Hunt–Pointer–Estévez matrix, D65-normalised, to the 5 digits of
/// colour-science `CAT_VON_KRIES` (rounds to the seed's eq. 35).
pub const HPE_D65: Mat3 = [
    [0.40024, 0.70760, -0.08081],
    [-0.22630, 1.16532, 0.04570],
    [0.00000, 0.00000, 0.91822],
];

/// Seed eq. 36: `XYZ₂ = M⁻¹ · diag(LMS_w2 / LMS_w1) · M · XYZ₁`, as one matrix.
/// Index 1 is the scene, 2 the display; both whites normalised to `Y = 1` so
/// the white's luminance is preserved. Returns `None` when the whites are
/// bit-identical (the transform is then exactly the identity and is skipped).
/// The seed's "normalise to [0, 1] … denormalise" does not change a linear map
/// and is dropped.
pub fn von_kries_matrix(scene_white: Xy, display_white: Xy) -> Option<Mat3> {
    if scene_white == display_white {
        return None;
    }
    let m_inv = mat3_inverse(&HPE_D65)?;
    let lms1 = mat3_vec(&HPE_D65, scene_white.to_xyz_unit_y());
    let lms2 = mat3_vec(&HPE_D65, display_white.to_xyz_unit_y());
    let d = [
        [lms2[0] / lms1[0], 0.0, 0.0],
        [0.0, lms2[1] / lms1[1], 0.0],
        [0.0, 0.0, lms2[2] / lms1[2]],
    ];
    Some(mat3_mul(&m_inv, &mat3_mul(&d, &HPE_D65)))
}

/// Constants of the chromatic adaptation over time (issue 10).
///
/// The adapted white is the sum of two exponential filters of the frame's
/// estimated white in cone (HPE LMS) space: a fast share that follows within
/// [`ChromaticParams::fast_half_life`] and a slow one with
/// [`ChromaticParams::slow_half_life`]. Rinner & Gegenfurtner (2000, *Vision
/// Res.* 40; ARVO 1999 abstract) separate an appearance component faster than
/// 10 ms from a slow exponential with a half-life of 25–30 s; Fairchild &
/// Reniff (1995, *JOSA A* 12(5)) find adaptation about 90 % complete after
/// one minute. A fast share of ½ and a slow half-life of 27.5 s give
/// ½ + ½·(1 − 2^(−60/27.5)) = 89 % at 60 s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChromaticParams {
    /// Share of the fast component, in [0, 1].
    pub fast_share: f64,
    /// Half-life of the fast component, seconds (> 0).
    pub fast_half_life: f64,
    /// Half-life of the slow component, seconds (> 0).
    pub slow_half_life: f64,
    /// Degree of adaptation: `cat16` (a function of the adapting luminance)
    /// or a number in [0, 1] (`1`: the paper's full von Kries).
    pub degree: Degree,
}

/// The degree of adaptation `D`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Degree {
    /// [`degree_cat16`] of the frame's `A_cone`.
    Cat16,
    /// A fixed `D` in [0, 1].
    Fixed(f64),
}

impl Degree {
    /// `D` for a frame whose cones are adapted to `a_cone` cd/m².
    pub fn at(self, a_cone: f64) -> f64 {
        match self {
            Degree::Cat16 => degree_cat16(a_cone),
            Degree::Fixed(d) => d,
        }
    }
}

impl Serialize for Degree {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Degree::Cat16 => s.serialize_str("cat16"),
            Degree::Fixed(d) => s.serialize_f64(*d),
        }
    }
}

impl<'de> Deserialize<'de> for Degree {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{Error, Visitor};
        struct V;
        impl Visitor<'_> for V {
            type Value = Degree;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("`cat16` or a number in [0, 1]")
            }
            fn visit_str<E: Error>(self, v: &str) -> Result<Degree, E> {
                match v {
                    "cat16" => Ok(Degree::Cat16),
                    _ => Err(E::custom(format!(
                        "'{v}': expected `cat16` or a number in [0, 1]"
                    ))),
                }
            }
            fn visit_f64<E: Error>(self, v: f64) -> Result<Degree, E> {
                if (0.0..=1.0).contains(&v) {
                    Ok(Degree::Fixed(v))
                } else {
                    Err(E::custom(format!(
                        "degree {v}: expected a number in [0, 1]"
                    )))
                }
            }
            fn visit_u64<E: Error>(self, v: u64) -> Result<Degree, E> {
                self.visit_f64(v as f64)
            }
            fn visit_i64<E: Error>(self, v: i64) -> Result<Degree, E> {
                self.visit_f64(v as f64)
            }
        }
        d.deserialize_any(V)
    }
}

impl Default for ChromaticParams {
    fn default() -> Self {
        ChromaticParams {
            fast_share: 0.5,
            fast_half_life: 0.01,
            slow_half_life: 27.5,
            degree: Degree::Cat16,
        }
    }
}

impl ChromaticParams {
    pub fn validate(&self) -> Result<(), String> {
        if !(0.0..=1.0).contains(&self.fast_share) {
            return Err(format!(
                "fast_share must be in [0, 1], got {}",
                self.fast_share
            ));
        }
        for (k, v) in [
            ("fast_half_life", self.fast_half_life),
            ("slow_half_life", self.slow_half_life),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{k} must be a time > 0 s, got {v}"));
            }
        }
        Ok(())
    }
}

/// The degree of adaptation `D` (CIECAM02 / CAT16, CIE 159:2004 eq. 7.4;
/// Li et al. 2017): `D = F·(1 − (1/3.6)·exp((−L_A − 42)/92))`, `F = 1`
/// (average surround), with `L_A` the adapting luminance in cd/m² (here the
/// cones' adaptation luminance `A_cone`). It runs from 0.82 in the dark to 1
/// in daylight: the eye never fully discounts a coloured illuminant in dim
/// light.
pub fn degree_cat16(l_a: f64) -> f64 {
    let l_a = if l_a.is_finite() { l_a.max(0.0) } else { 0.0 };
    (1.0 - (1.0 / 3.6) * ((-l_a - 42.0) / 92.0).exp()).clamp(0.0, 1.0)
}

/// The white the frame is rendered with: the adapted white `w_a` taken only
/// to degree `d`: CAT16's `D` applied to the von Kries gains (CIE 159 eq.
/// 7.5, `g = D·(w_d/w_a) + 1 − D` per cone), written as the white those
/// gains map to the display white, `1/LMS_eff = D/LMS_a + (1 − D)/LMS_D65`.
/// `d = 1` returns `w_a` exactly; `d = 0` returns D65.
pub fn effective_white(w_a: Xy, d: f64) -> Xy {
    if d >= 1.0 {
        return w_a;
    }
    let a = mat3_vec(&HPE_D65, w_a.to_xyz_unit_y());
    let w = mat3_vec(&HPE_D65, D65.to_xyz_unit_y());
    let lms: [f64; 3] = std::array::from_fn(|k| 1.0 / (d / a[k] + (1.0 - d) / w[k]));
    crate::model::white::xy_of_lms(lms).unwrap_or(w_a)
}

/// The adapted white over time: two exponential filters (fast, slow) of the
/// log von Kries gains `−ln LMS` of the frames' white goals (HPE LMS of the
/// white with Y = 1), each solved exactly for a goal held over the interval
/// (as A, S4), so that any cut of a span into frames gives the same white.
///
/// Log gains, not LMS, are filtered: von Kries is additive in log cone
/// signals and the colour exponent of S17 scales log ratios, so the rendered
/// log chromaticity of a fixed surface approaches its adapted value
/// exponentially with the stated half-lives. (Filtering LMS, the output's
/// approach was 27 % slower than stated on the illuminant-switch scene, since
/// `1/x` is not linear; filtering gains, 13 % faster; log gains, within 6 %.)
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WhiteFilter {
    /// Log gains `−ln LMS` of the fast component.
    pub fast: [f64; 3],
    /// Log gains `−ln LMS` of the slow component.
    pub slow: [f64; 3],
}

/// The log von Kries gains `−ln LMS` of a white (Y = 1).
fn gains(w: Xy) -> [f64; 3] {
    mat3_vec(&HPE_D65, w.to_xyz_unit_y()).map(|c| -c.ln())
}

impl WhiteFilter {
    /// Fully adapted to `w`.
    pub fn steady(w: Xy) -> Self {
        let g = gains(w);
        WhiteFilter { fast: g, slow: g }
    }

    /// After `dt` ≥ 0 seconds of the goal `w`; `dt = 0` changes nothing.
    pub fn advanced(&self, w: Xy, dt: f64, p: &ChromaticParams) -> Self {
        if dt == 0.0 {
            return *self;
        }
        let g = gains(w);
        let step = |a: [f64; 3], half: f64| -> [f64; 3] {
            let x = -dt * std::f64::consts::LN_2 / half;
            let (e, f) = (x.exp(), -x.exp_m1());
            std::array::from_fn(|k| a[k] * e + g[k] * f)
        };
        WhiteFilter {
            fast: step(self.fast, p.fast_half_life),
            slow: step(self.slow, p.slow_half_life),
        }
    }

    /// The adapted white: log gains `share·fast + (1 − share)·slow`.
    pub fn white(&self, p: &ChromaticParams) -> Xy {
        let s = p.fast_share;
        let lms: [f64; 3] =
            std::array::from_fn(|k| (-(s * self.fast[k] + (1.0 - s) * self.slow[k])).exp());
        crate::model::white::xy_of_lms(lms).unwrap_or(D65)
    }
}

/// A frame's white, on its way to the actor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WhiteGoal {
    /// Stated or configured: rendered as is, at once (the paper's S19).
    Fixed(Xy),
    /// Estimated from the frame (`None`: no near-neutral evidence).
    Estimated(Option<Xy>),
}

/// The white of one rendered frame, for the trace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameWhite {
    /// The frame's goal (`None`: estimated, without evidence).
    pub goal: Option<Xy>,
    /// The white the eye is adapted to.
    pub adapted: Xy,
    /// The degree of adaptation applied (1 for a fixed white).
    pub degree: f64,
    /// The white the frame is rendered with (`adapted` taken to `degree`).
    pub rendered: Xy,
}

impl FrameWhite {
    /// A white applied as given (the paper's S19): goal, adapted and
    /// rendered white all `w`, degree 1.
    pub fn fixed(w: Xy) -> Self {
        FrameWhite {
            goal: Some(w),
            adapted: w,
            degree: 1.0,
            rendered: w,
        }
    }
}

/// The actor's chromatic state: the filter of estimated whites.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WhiteState {
    pub filter: Option<WhiteFilter>,
}

impl WhiteState {
    /// Advances by `dt` seconds to a frame's goal; `a_cone` is the frame's
    /// cone adaptation luminance (for the degree of adaptation).
    pub fn advance(
        &mut self,
        goal: WhiteGoal,
        dt: f64,
        a_cone: f64,
        p: &ChromaticParams,
    ) -> FrameWhite {
        match goal {
            WhiteGoal::Fixed(w) => FrameWhite::fixed(w),
            WhiteGoal::Estimated(est) => {
                // Without evidence the eye keeps the white it is adapted to.
                let target = est.or(self.filter.map(|f| f.white(p))).unwrap_or(D65);
                let f = match self.filter {
                    None => WhiteFilter::steady(target),
                    Some(f) => f.advanced(target, dt, p),
                };
                self.filter = Some(f);
                let adapted = f.white(p);
                let degree = p.degree.at(a_cone);
                FrameWhite {
                    goal: est,
                    adapted,
                    degree,
                    rendered: effective_white(adapted, degree),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hpe_inverse_and_d65_lms() {
        let inv = mat3_inverse(&HPE_D65).unwrap();
        let expect = [
            [1.8599364, -1.1293816, 0.2198974],
            [0.3611914, 0.6388125, -0.0000064],
            [0.0, 0.0, 1.0890636],
        ];
        for i in 0..3 {
            for j in 0..3 {
                assert!((inv[i][j] - expect[i][j]).abs() < 1e-7, "{inv:?}");
            }
        }
        let lms = mat3_vec(&HPE_D65, D65.to_xyz_unit_y());
        assert!((lms[0] - 1.0000037).abs() < 1e-7);
        assert!((lms[1] - 1.0000018).abs() < 1e-7);
        assert!((lms[2] - 0.9999946).abs() < 1e-7);
    }

    #[test]
    fn equal_whites_skip_and_white_maps_to_white() {
        assert!(von_kries_matrix(D65, D65).is_none());
        let illum_a = Xy::new(0.44757, 0.40745);
        let m = von_kries_matrix(illum_a, D65).unwrap();
        let out = mat3_vec(&m, illum_a.to_xyz_unit_y());
        let w = D65.to_xyz_unit_y();
        for k in 0..3 {
            assert!((out[k] - w[k]).abs() < 1e-12, "{out:?}");
        }
    }

    const ILLUM_A: Xy = Xy::new(0.44757, 0.40745);

    #[test]
    fn degree_of_adaptation_is_cat16s() {
        // CIE 159 / CAT16 values: D(0) = 0.8243, D(20) ≈ 0.8581, D(1000) ≈ 1.
        assert!((degree_cat16(0.0) - 0.82403).abs() < 1e-4);
        assert!((degree_cat16(20.0) - 0.85841).abs() < 1e-4);
        assert!(degree_cat16(1000.0) > 0.9999);
        assert!(degree_cat16(f64::NAN) > 0.8 && degree_cat16(-5.0) > 0.8);
    }

    #[test]
    fn effective_white_blends_to_d65() {
        assert_eq!(effective_white(ILLUM_A, 1.0), ILLUM_A);
        let w0 = effective_white(ILLUM_A, 0.0);
        assert!((w0.x - D65.x).abs() < 1e-9 && (w0.y - D65.y).abs() < 1e-9);
        // Monotone in D: the white moves from D65 towards A.
        let mut last = 0.0;
        for d in [0.2, 0.5, 0.8, 0.9] {
            let w = effective_white(ILLUM_A, d);
            let dist = crate::model::white::delta_uv_prime(w, D65);
            assert!(dist > last, "{d}: {dist}");
            last = dist;
        }
    }

    /// Frame-rate invariance: a span cut into any frames gives the same white.
    #[test]
    fn white_filter_is_frame_rate_invariant() {
        let p = ChromaticParams::default();
        let f0 = WhiteFilter::steady(D65);
        let whole = f0.advanced(ILLUM_A, 10.0, &p);
        for n in [3usize, 24, 240, 1001] {
            let mut f = f0;
            for _ in 0..n {
                f = f.advanced(ILLUM_A, 10.0 / n as f64, &p);
            }
            for k in 0..3 {
                let r = (f.slow[k] - whole.slow[k]).abs();
                assert!(r < 1e-12, "{n} frames: {r}");
            }
        }
        assert_eq!(f0.advanced(ILLUM_A, 0.0, &p), f0);
    }

    /// The slow component's half-life is the configured one.
    #[test]
    fn white_filter_half_life() {
        let p = ChromaticParams::default();
        let (a, w) = (gains(ILLUM_A), gains(D65));
        let f = WhiteFilter::steady(D65).advanced(ILLUM_A, p.slow_half_life, &p);
        for k in 0..3 {
            let done = (f.slow[k] - w[k]) / (a[k] - w[k]);
            assert!((done - 0.5).abs() < 1e-12, "{done}");
            let fast = (f.fast[k] - w[k]) / (a[k] - w[k]);
            assert!(fast > 0.999999, "{fast}");
        }
    }
    #[test]
    fn fixed_whites_are_rendered_as_is_and_evidence_is_held() {
        let p = ChromaticParams::default();
        let mut s = WhiteState::default();
        let w = Xy::new(0.35, 0.36);
        let f = s.advance(WhiteGoal::Fixed(w), 1.0, 10.0, &p);
        assert_eq!((f.rendered, f.degree), (w, 1.0));
        assert_eq!(s.filter, None);
        let a = Xy::new(0.44757, 0.40745);
        let f1 = s.advance(WhiteGoal::Estimated(Some(a)), 0.0, 1e4, &p);
        assert!(crate::model::white::delta_uv_prime(f1.adapted, a) < 1e-12);
        let f2 = s.advance(WhiteGoal::Estimated(None), 100.0, 1e4, &p);
        assert!(crate::model::white::delta_uv_prime(f2.adapted, a) < 1e-12);
        assert_eq!(f2.goal, None);
    }
}

//! A change of illuminant at constant luminance (issue 10): a grey-card room
//! lit by D65 daylight; at `switch_s` a door closes and only tungsten
//! (CIE illuminant A) lights it, at the same log-average luminance; at
//! `back_s` the door opens again. The scene states no white, so that the eye
//! model has to estimate it (`scene_white: auto`).
//!
//! The room: a neutral wall (reflectance 0.35) and floor (0.2), a large
//! grey card (0.18) in the middle and the 24 colours of the ColorChecker on
//! the left. A surface under A is its D65 colour taken through the von Kries
//! (HPE) transform from D65 to A (a stand-in for spectral rendering; the
//! grey card and the walls are exactly the illuminant's chromaticity).

use super::{
    SCENE_PRIMARIES, SynthTiming, SyntheticSource, check_positive, check_size, log_average,
};
use crate::colour::{D65, Xy, mat3_mul, mat3_vec};
use crate::io::IoError;
use crate::io::timestamps::{ExactSeconds, FrameRate};
use crate::model::chromatic::von_kries_matrix;
use serde::Deserialize;

/// Default frame rate (the changes take minutes).
pub const DEFAULT_FPS: FrameRate = match FrameRate::new(10, 1) {
    Some(f) => f,
    None => panic!("10/1 is a valid frame rate"),
};

/// CIE illuminant A (2856 K).
pub const ILLUMINANT_A: Xy = Xy::new(0.44757, 0.40745);

/// Parameters of the illuminant-switch scene (all optional; defaults shown).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IlluminantParams {
    /// Frame width, pixels. Default 640.
    pub width: usize,
    /// Frame height, pixels. Default 360.
    pub height: usize,
    /// Log-average luminance of the room, cd/m², under either light. Default
    /// 50 (CAT16's degree of adaptation is 0.90 there).
    pub room_cd_m2: f64,
    /// When the door closes (daylight → tungsten), s. Default 10.
    pub switch_s: f64,
    /// When it opens again (tungsten → daylight), s. Default 190.
    pub back_s: f64,
    /// Frame rate. Default 10.
    pub fps: Option<FrameRate>,
    /// Length, s. Default 250.
    pub duration_s: Option<ExactSeconds>,
    /// Explicit frame times instead of `fps` and `duration_s`.
    pub timestamps_s: Option<Vec<ExactSeconds>>,
}

impl Default for IlluminantParams {
    fn default() -> Self {
        IlluminantParams {
            width: 640,
            height: 360,
            room_cd_m2: 50.0,
            switch_s: 10.0,
            back_s: 190.0,
            fps: None,
            duration_s: None,
            timestamps_s: None,
        }
    }
}

/// The scene: two pictures, chosen by time.
pub struct IlluminantScene {
    params: IlluminantParams,
    daylight: Vec<[f32; 3]>,
    tungsten: Vec<[f32; 3]>,
}

/// Where the grey card is, as fractions of the frame: x0, y0, x1, y1.
pub const GREY_CARD: [f64; 4] = [0.45, 0.25, 0.8, 0.75];

impl IlluminantScene {
    pub fn new(params: &IlluminantParams) -> Result<Self, IoError> {
        check_size(params.width, params.height)?;
        check_positive("room_cd_m2", params.room_cd_m2)?;
        if !(params.switch_s.is_finite() && params.back_s.is_finite())
            || params.back_s <= params.switch_s
        {
            return Err(IoError::options(
                "back_s",
                format!(
                    "must be a time after switch_s ({} s), got {}",
                    params.switch_s, params.back_s
                ),
            ));
        }
        let daylight = picture(params, D65);
        let tungsten = picture(params, ILLUMINANT_A);
        Ok(IlluminantScene {
            params: params.clone(),
            daylight,
            tungsten,
        })
    }

    pub fn source(params: &IlluminantParams) -> Result<SyntheticSource, IoError> {
        let timing = SynthTiming::from_options(
            params.fps,
            params.duration_s,
            params.timestamps_s.as_deref(),
            DEFAULT_FPS,
            ExactSeconds(crate::io::Timestamp::new(
                250_000_000_000,
                crate::io::TimeBase::NANOS,
            )),
        )?;
        let scene = IlluminantScene::new(params)?;
        let description = format!(
            "synthetic grey-card room {}×{}, {}: D65 daylight, tungsten (illuminant A) from {} s, \
             daylight again from {} s, log-average {} cd/m²",
            params.width,
            params.height,
            timing.describe(),
            params.switch_s,
            params.back_s,
            params.room_cd_m2
        );
        let notes = vec![
            "the scene states no white: use scene_white: auto (or estimate) to see the eye \
             re-balance"
                .into(),
            "pixels: linear BT.2020 RGB, absolute cd/m²".into(),
        ];
        Ok(SyntheticSource::new(
            Box::new(scene),
            timing,
            description,
            notes,
        ))
    }

    /// The light at `t`: true for daylight.
    pub fn daylight_at(&self, t: f64) -> bool {
        t < self.params.switch_s || t >= self.params.back_s
    }
}

/// The room lit by `illum`, scaled to the log-average `room_cd_m2`.
fn picture(p: &IlluminantParams, illum: Xy) -> Vec<[f32; 3]> {
    let (w, h) = (p.width, p.height);
    let chart = crate::metrics::white::chart_xyz();
    let to_rgb = SCENE_PRIMARIES.xyz_to_rgb();
    let m = match von_kries_matrix(D65, illum) {
        Some(vk) => mat3_mul(&to_rgb, &vk),
        None => to_rgb,
    };
    let grey = D65.to_xyz_unit_y();
    let neutral = |r: f64| mat3_vec(&m, grey.map(|c| c * r));
    let (wall, floor, card) = (neutral(0.35), neutral(0.2), neutral(0.18));
    let patches: Vec<[f64; 3]> = chart.iter().map(|c| mat3_vec(&m, *c)).collect();
    let mut px = vec![[0f32; 3]; w * h];
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = ((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
            let c = if (GREY_CARD[0]..GREY_CARD[2]).contains(&fx)
                && (GREY_CARD[1]..GREY_CARD[3]).contains(&fy)
            {
                card
            } else if (0.05..0.41).contains(&fx) && (0.3..0.7).contains(&fy) {
                // The chart: 6 × 4 patches with thin dark gaps.
                let (u, v) = ((fx - 0.05) / 0.36 * 6.0, (fy - 0.3) / 0.4 * 4.0);
                if u.fract() < 0.1 || v.fract() < 0.1 {
                    neutral(0.03)
                } else {
                    patches[(v as usize).min(3) * 6 + (u as usize).min(5)]
                }
            } else if fy > 0.8 {
                floor
            } else {
                wall
            };
            px[y * w + x] = c.map(|v| v.max(0.0) as f32);
        }
    }
    let k = (p.room_cd_m2 / log_average(&px)) as f32;
    for v in &mut px {
        *v = v.map(|c| c * k);
    }
    px
}

impl super::Scene for IlluminantScene {
    fn width(&self) -> usize {
        self.params.width
    }
    fn height(&self) -> usize {
        self.params.height
    }
    fn render_rows(&self, t: f64, y0: usize, out: &mut [[f32; 3]]) {
        let src = if self.daylight_at(t) {
            &self.daylight
        } else {
            &self.tungsten
        };
        super::copy_rows(src, self.params.width, y0, out);
    }
    fn white(&self) -> Option<Xy> {
        None
    }
}

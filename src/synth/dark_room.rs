//! The paper's §6 protocol: a constant daylight scene (a sunlit road, the
//! paper's Fig. 3 "Road") viewed by someone who comes out of a dark room at
//! t = 0, with frames at chosen times up to full adaptation; and the
//! reverse, daylight → a dim room (≈ 0.01–1 cd/m²), over minutes, to show the
//! slow regeneration of the pigments.
//!
//! * `dark-to-light` (default): every frame at t ≥ 0 shows the daylight
//!   scene (log-average `daylight_cd_m2`); frames at t < 0, if listed, show
//!   the dim room. Start the model **dark-adapted** (its dark initial state):
//!   the t = 0 frame, with no light integrated yet, is then black, the
//!   paper's "T = 0" image; t = 0.3 s is its second image. Default times: 0,
//!   0.3, 1, 3, 10, 30, 100, 300 s.
//! * `light-to-dark`: frames at t ≤ 0 show the daylight scene, later frames
//!   the dim room (log-average `room_cd_m2`). With the model's default
//!   steady-state start, frame 0 adapts the viewer to daylight; the viewer
//!   enters the room at t = 0. Default times: 0, 1, 10, 30, 60, 120, 300,
//!   600, 1200, 1800 s.
//!
//! Both pictures are rendered once (they do not change) and scaled so that
//! their log-average luminance is exactly the one asked for.

use super::tunnel::{DEFAULT_FPS, End, TunnelParams, World};
use super::{SynthTiming, SyntheticSource, check_positive, check_size, log_average};
use crate::io::IoError;
use crate::io::timestamps::{ExactSeconds, FrameRate};
use serde::Deserialize;

/// Which way the viewer goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DarkRoomDirection {
    /// From a dark room into daylight at t = 0 (the paper's §6 figure).
    #[default]
    DarkToLight,
    /// From daylight into a dim room at t = 0 (slow dark adaptation).
    LightToDark,
}

/// Parameters of the dark-room scene (all optional in YAML; defaults shown).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DarkRoomParams {
    /// Frame width, pixels. Default 1280.
    pub width: usize,
    /// Frame height, pixels. Default 720.
    pub height: usize,
    /// `dark-to-light` (default) or `light-to-dark`.
    pub direction: DarkRoomDirection,
    /// Log-average luminance of the daylight scene, cd/m². Default 1000.
    pub daylight_cd_m2: f64,
    /// Log-average luminance of the dim room, cd/m². Default 0.1.
    pub room_cd_m2: f64,
    /// Frame times in seconds, strictly increasing. Default: 0, 0.3, 1, 3,
    /// 10, 30, 100, 300 (dark-to-light) or 0, 1, 10, 30, 60, 120, 300, 600,
    /// 1200, 1800 (light-to-dark).
    pub timestamps_s: Option<Vec<ExactSeconds>>,
    /// A constant frame rate instead of `timestamps_s` (with `duration_s`).
    pub fps: Option<FrameRate>,
    /// Length at `fps`, seconds. Default 10.
    pub duration_s: Option<ExactSeconds>,
}

impl Default for DarkRoomParams {
    fn default() -> Self {
        DarkRoomParams {
            width: 1280,
            height: 720,
            direction: DarkRoomDirection::DarkToLight,
            daylight_cd_m2: 1000.0,
            room_cd_m2: 0.1,
            timestamps_s: None,
            fps: None,
            duration_s: None,
        }
    }
}

/// Default frame times, seconds (exact decimals).
const DARK_TO_LIGHT_TIMES: [&str; 8] = ["0", "0.3", "1", "3", "10", "30", "100", "300"];
const LIGHT_TO_DARK_TIMES: [&str; 10] = [
    "0", "1", "10", "30", "60", "120", "300", "600", "1200", "1800",
];

impl DarkRoomParams {
    /// The frame times these parameters give.
    pub fn timing(&self) -> Result<SynthTiming, IoError> {
        let defaults: Vec<ExactSeconds>;
        let list = match (&self.timestamps_s, self.fps, self.duration_s) {
            (Some(v), _, _) => Some(v.as_slice()),
            (None, None, None) => {
                let times: &[&str] = match self.direction {
                    DarkRoomDirection::DarkToLight => &DARK_TO_LIGHT_TIMES,
                    DarkRoomDirection::LightToDark => &LIGHT_TO_DARK_TIMES,
                };
                defaults = times
                    .iter()
                    .filter_map(|t| ExactSeconds::parse(t).ok())
                    .collect();
                Some(defaults.as_slice())
            }
            _ => None,
        };
        SynthTiming::from_options(
            self.fps,
            self.duration_s,
            list,
            DEFAULT_FPS,
            ExactSeconds(crate::io::Timestamp::new(
                10_000_000_000,
                crate::io::TimeBase::NANOS,
            )),
        )
    }
}

/// The dark-room scene: two constant pictures, switched at t = 0.
pub struct DarkRoomScene {
    params: DarkRoomParams,
    daylight: Vec<[f32; 3]>,
    room: Vec<[f32; 3]>,
}

/// Renders `world` from `cam_z` and scales it to the log-average `target`.
fn render_scaled(world: &World, cam_z: f64, target: f64) -> Vec<[f32; 3]> {
    let mut px = vec![[0f32; 3]; world.width * world.height];
    world.render_rows(cam_z, 0, &mut px);
    let k = (target / log_average(&px)) as f32;
    for p in &mut px {
        *p = p.map(|c| c * k);
    }
    px
}

impl DarkRoomScene {
    /// The scene of `params` (validated); renders both pictures.
    pub fn new(params: &DarkRoomParams) -> Result<DarkRoomScene, IoError> {
        check_size(params.width, params.height)?;
        check_positive("daylight_cd_m2", params.daylight_cd_m2)?;
        check_positive("room_cd_m2", params.room_cd_m2)?;
        // Daylight: the tunnel world seen from 6 m beyond its exit.
        let road = TunnelParams {
            width: params.width,
            height: params.height,
            ..TunnelParams::default()
        };
        let daylight = render_scaled(
            &World::new(&road, End::Open),
            road.exit_distance_m + 6.0,
            params.daylight_cd_m2,
        );
        // The room: a closed box 5 × 3 m, 8 m deep, lit by dim ceiling lamps.
        let room = TunnelParams {
            width: params.width,
            height: params.height,
            exit_distance_m: 8.0,
            tunnel_width_m: 5.0,
            tunnel_height_m: 3.0,
            tunnel_cd_m2: 1.0,
            lamp_cd_m2: 6.0,
            lamp_spacing_m: 4.0,
            ..TunnelParams::default()
        };
        let room = render_scaled(&World::new(&room, End::Closed), 0.0, params.room_cd_m2);
        Ok(DarkRoomScene {
            params: params.clone(),
            daylight,
            room,
        })
    }

    /// The scene as a frame source, timed by the parameters.
    pub fn source(params: &DarkRoomParams) -> Result<SyntheticSource, IoError> {
        let timing = params.timing()?;
        let scene = DarkRoomScene::new(params)?;
        let p = &scene.params;
        let (description, note) = match p.direction {
            DarkRoomDirection::DarkToLight => (
                format!(
                    "synthetic dark room → daylight {}×{}, {}: daylight log-average {} cd/m² from t = 0",
                    p.width,
                    p.height,
                    timing.describe(),
                    p.daylight_cd_m2
                ),
                "start the model dark-adapted: the viewer comes out of a dark room at t = 0 \
                 (with no light integrated yet the t = 0 frame is black, paper §6)",
            ),
            DarkRoomDirection::LightToDark => (
                format!(
                    "synthetic daylight → dim room {}×{}, {}: daylight ({} cd/m²) until t = 0, \
                     then the room (log-average {} cd/m²)",
                    p.width,
                    p.height,
                    timing.describe(),
                    p.daylight_cd_m2,
                    p.room_cd_m2
                ),
                "start the model steady-state adapted to the first (daylight) frame; the viewer \
                 enters the dim room at t = 0",
            ),
        };
        let notes = vec![
            note.into(),
            "pixels: linear BT.2020 RGB, absolute cd/m²".into(),
        ];
        Ok(SyntheticSource::new(
            Box::new(scene),
            timing,
            description,
            notes,
        ))
    }

    /// Which picture a frame at `t` seconds shows: true for daylight.
    pub fn shows_daylight(&self, t: f64) -> bool {
        match self.params.direction {
            DarkRoomDirection::DarkToLight => t >= 0.0,
            DarkRoomDirection::LightToDark => t <= 0.0,
        }
    }
}

impl super::Scene for DarkRoomScene {
    fn width(&self) -> usize {
        self.params.width
    }
    fn height(&self) -> usize {
        self.params.height
    }
    fn render_rows(&self, t: f64, y0: usize, out: &mut [[f32; 3]]) {
        let src = if self.shows_daylight(t) {
            &self.daylight
        } else {
            &self.room
        };
        super::copy_rows(src, self.params.width, y0, out);
    }
}

//! Walking out of a tunnel: a dim, lamp-lit tunnel (walls and road at about
//! 1–100 cd/m², lamp fixtures brighter) whose sunlit exit (road ≈ 4,000,
//! sky ≈ 7,000–12,000 cd/m²) grows as the viewer walks toward it, until the
//! viewer steps out and stands on the sunlit road. A dark-adapted viewer
//! sees glare at the exit, then recovers.
//!
//! Geometry (metres): a box tunnel `tunnel_width_m × tunnel_height_m`, the
//! viewer's eye 1.7 m above the road, 0.8 m left of the centre line, looking
//! straight along the tunnel with a horizontal field of view
//! `field_of_view_deg`. At t = 0 the exit is `exit_distance_m` ahead; the
//! viewer walks at `walking_speed_m_s` and stops `stop_beyond_exit_m` past
//! the exit. Ceiling lamps every `lamp_spacing_m`, the last 3 m before the
//! exit; daylight spills a few metres into the tunnel.
//!
//! Saturated colours for chroma tests: inside, self-luminous signs (green,
//! red, blue, inside BT.709; one near BT.2020 red); outside, sunlit cars and
//! signs (red, green, blue inside BT.709; a billboard near BT.2020 red,
//! outside BT.709).

use super::{SynthTiming, SyntheticSource, check_positive, check_size, chroma, hash3};
use crate::colour::{Mat3, Primaries};
use crate::io::IoError;
use crate::io::timestamps::{ExactSeconds, FrameRate};
use serde::Deserialize;

/// Parameters of the tunnel scene (all optional in YAML; defaults shown).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TunnelParams {
    /// Frame width, pixels. Default 1280.
    pub width: usize,
    /// Frame height, pixels. Default 720.
    pub height: usize,
    /// Frame rate, frames per second (`30`, `"24000/1001"`). Default 30.
    pub fps: Option<FrameRate>,
    /// Length of the sequence, seconds (frames at k/fps < duration).
    /// Default 12 (the exit is reached at 10 s with the default walk).
    pub duration_s: Option<ExactSeconds>,
    /// Explicit frame times in seconds, strictly increasing, instead of `fps`
    /// and `duration_s`.
    pub timestamps_s: Option<Vec<ExactSeconds>>,
    /// Walking speed, m/s. Default 1.5.
    pub walking_speed_m_s: f64,
    /// Distance from the viewer to the tunnel exit at t = 0, m. Default 15.
    pub exit_distance_m: f64,
    /// The viewer stops this far past the exit, m. Default 2.
    pub stop_beyond_exit_m: f64,
    /// Inside width of the tunnel, m. Default 6.
    pub tunnel_width_m: f64,
    /// Inside height of the tunnel, m. Default 4.
    pub tunnel_height_m: f64,
    /// Horizontal field of view, degrees. Default 75.
    pub field_of_view_deg: f64,
    /// Typical luminance of the lamp-lit tunnel walls, cd/m² (the road is
    /// darker, the tiles near a lamp brighter). Default 15.
    pub tunnel_cd_m2: f64,
    /// Luminance of the lamp fixtures, cd/m². Default 2000.
    pub lamp_cd_m2: f64,
    /// Distance between ceiling lamps, m. Default 6.
    pub lamp_spacing_m: f64,
    /// Luminance of the sunlit road outside, cd/m² (verges, cars and signs
    /// are set relative to it). Default 4000.
    pub road_cd_m2: f64,
    /// Luminance of the sky at the horizon, cd/m² (the zenith is 0.6 of it).
    /// Default 12000.
    pub sky_cd_m2: f64,
}

impl Default for TunnelParams {
    fn default() -> Self {
        TunnelParams {
            width: 1280,
            height: 720,
            fps: None,
            duration_s: None,
            timestamps_s: None,
            walking_speed_m_s: 1.5,
            exit_distance_m: 15.0,
            stop_beyond_exit_m: 2.0,
            tunnel_width_m: 6.0,
            tunnel_height_m: 4.0,
            field_of_view_deg: 75.0,
            tunnel_cd_m2: 15.0,
            lamp_cd_m2: 2000.0,
            lamp_spacing_m: 6.0,
            road_cd_m2: 4000.0,
            sky_cd_m2: 12000.0,
        }
    }
}

/// Default frame rate of the synthetic scenes.
pub const DEFAULT_FPS: FrameRate = match FrameRate::new(30, 1) {
    Some(r) => r,
    None => unreachable!(),
};

/// Eye height above the road, m.
pub const EYE_HEIGHT_M: f64 = 1.7;
/// The viewer's offset from the tunnel's centre line (left), m.
pub const VIEWER_X_M: f64 = -0.8;

impl TunnelParams {
    fn validate(&self) -> Result<(), IoError> {
        check_size(self.width, self.height)?;
        check_positive("walking_speed_m_s", self.walking_speed_m_s)?;
        check_positive("exit_distance_m", self.exit_distance_m)?;
        if !(self.stop_beyond_exit_m.is_finite() && self.stop_beyond_exit_m >= 0.0) {
            return Err(IoError::options("stop_beyond_exit_m", "must be ≥ 0"));
        }
        check_positive("tunnel_width_m", self.tunnel_width_m)?;
        check_positive("tunnel_height_m", self.tunnel_height_m)?;
        if self.tunnel_height_m <= EYE_HEIGHT_M {
            return Err(IoError::options(
                "tunnel_height_m",
                format!("must be above the eye height, {EYE_HEIGHT_M} m"),
            ));
        }
        if self.tunnel_width_m / 2.0 <= VIEWER_X_M.abs() {
            return Err(IoError::options(
                "tunnel_width_m",
                format!(
                    "must leave room for the viewer, {} m from the centre",
                    VIEWER_X_M.abs()
                ),
            ));
        }
        if !(self.field_of_view_deg > 1.0 && self.field_of_view_deg < 170.0) {
            return Err(IoError::options(
                "field_of_view_deg",
                "must be between 1 and 170 degrees",
            ));
        }
        for (f, v) in [
            ("tunnel_cd_m2", self.tunnel_cd_m2),
            ("lamp_cd_m2", self.lamp_cd_m2),
            ("lamp_spacing_m", self.lamp_spacing_m),
            ("road_cd_m2", self.road_cd_m2),
            ("sky_cd_m2", self.sky_cd_m2),
        ] {
            check_positive(f, v)?;
        }
        Ok(())
    }

    /// Where the viewer's eye is along the tunnel at `t` seconds (0 at t = 0,
    /// the exit at `exit_distance_m`).
    pub fn viewer_z(&self, t: f64) -> f64 {
        (self.walking_speed_m_s * t.max(0.0)).min(self.exit_distance_m + self.stop_beyond_exit_m)
    }
}

/// What the far end of the box is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum End {
    /// The tunnel exit: the outside world beyond.
    Open,
    /// A wall (a closed room).
    Closed,
}

/// A coloured rectangle: on a wall (`x` = ±half width, spans in z and y) or,
/// outside, upright facing the viewer (at `z`, spans in x and y).
#[derive(Clone, Copy, Debug)]
struct Patch {
    /// Left wall (−1) or right wall (+1) inside; 0 outside.
    side: i8,
    /// Plane position: z outside (relative to the exit); unused on walls.
    z: f64,
    /// Spans: along z (walls, relative to the exit) or x (outside).
    a0: f64,
    a1: f64,
    y0: f64,
    y1: f64,
    /// Linear BT.2020 RGB with Y = 1.
    rgb: [f64; 3],
    /// Luminance, cd/m² (self-luminous) or relative to the road (outside).
    lum: f64,
}

/// The renderable world: a box tunnel (or room), its lamps, and the sunlit
/// outside. Shared by the tunnel and the dark-room scenes.
#[derive(Clone, Debug)]
pub(crate) struct World {
    pub width: usize,
    pub height: usize,
    half_w: f64,
    ceil_h: f64,
    /// tan(horizontal fov / 2) / (width / 2): ray slope per pixel.
    slope: f64,
    /// z of the exit (or end wall).
    z_end: f64,
    pub end: End,
    tunnel_l: f64,
    lamp_l: f64,
    lamp_spacing: f64,
    inv_lamp_spacing: f64,
    road_l: f64,
    sky_l: f64,
    /// Daylight spill into the tunnel, as a fraction of the road luminance.
    spill: f64,
    inside: Vec<Patch>,
    outside: Vec<Patch>,
    /// Posters on the end wall of a closed box (spans in x and y; `lum` is
    /// the albedo).
    end_patches: Vec<Patch>,
    c_tile: [f64; 3],
    c_band: [f64; 3],
    c_concrete: [f64; 3],
    c_asphalt: [f64; 3],
    c_paint: [f64; 3],
    c_lamp: [f64; 3],
    c_grass: [f64; 3],
    c_sky_low: [f64; 3],
    c_sky_high: [f64; 3],
}

// Colours (CIE xy) of the saturated test objects.
/// Red inside BT.709 (BT.709 red is 0.64, 0.33).
pub const RED_709: (f64, f64) = (0.62, 0.33);
/// Green inside BT.709 (BT.709 green is 0.30, 0.60).
pub const GREEN_709: (f64, f64) = (0.31, 0.57);
/// Blue inside BT.709 (BT.709 blue is 0.15, 0.06).
pub const BLUE_709: (f64, f64) = (0.16, 0.08);
/// Red near BT.2020 red (0.708, 0.292), outside BT.709.
pub const RED_2020: (f64, f64) = (0.69, 0.30);

impl World {
    /// The world of the tunnel parameters (the end at `exit_distance_m`).
    pub fn new(p: &TunnelParams, end: End) -> World {
        let m: Mat3 = Primaries::BT2020.xyz_to_rgb();
        let c = |xy: (f64, f64)| chroma(&m, xy.0, xy.1);
        let ze = p.exit_distance_m;
        let inside = vec![
            // Green emergency-exit sign, left wall.
            Patch {
                side: -1,
                z: 0.0,
                a0: -9.6,
                a1: -8.4,
                y0: 2.6,
                y1: 3.1,
                rgb: c(GREEN_709),
                lum: 80.0,
            },
            // Red SOS sign, right wall.
            Patch {
                side: 1,
                z: 0.0,
                a0: -5.8,
                a1: -5.0,
                y0: 2.2,
                y1: 2.8,
                rgb: c(RED_709),
                lum: 60.0,
            },
            // Blue information sign, left wall.
            Patch {
                side: -1,
                z: 0.0,
                a0: -13.0,
                a1: -11.8,
                y0: 2.0,
                y1: 2.6,
                rgb: c(BLUE_709),
                lum: 25.0,
            },
            // Deep red marker light (near BT.2020 red), right wall.
            Patch {
                side: 1,
                z: 0.0,
                a0: -12.4,
                a1: -12.0,
                y0: 1.0,
                y1: 1.3,
                rgb: c(RED_2020),
                lum: 40.0,
            },
        ];
        // Sunlit objects beyond the exit, nearest first; luminance relative to the road.
        let outside = vec![
            Patch {
                side: 0,
                z: 12.0,
                a0: -2.9,
                a1: -0.9,
                y0: 0.25,
                y1: 1.45,
                rgb: c(RED_709),
                lum: 0.9,
            },
            Patch {
                side: 0,
                z: 20.0,
                a0: 3.6,
                a1: 5.4,
                y0: 2.0,
                y1: 3.2,
                rgb: c(GREEN_709),
                lum: 1.0,
            },
            Patch {
                side: 0,
                z: 20.0,
                a0: 4.45,
                a1: 4.55,
                y0: 0.0,
                y1: 2.0,
                rgb: c((0.3127, 0.329)),
                lum: 0.8,
            },
            Patch {
                side: 0,
                z: 30.0,
                a0: 0.7,
                a1: 2.7,
                y0: 0.25,
                y1: 1.45,
                rgb: c(BLUE_709),
                lum: 0.35,
            },
            Patch {
                side: 0,
                z: 45.0,
                a0: -9.0,
                a1: -5.0,
                y0: 1.2,
                y1: 4.2,
                rgb: c(RED_2020),
                lum: 0.7,
            },
        ];
        World {
            width: p.width,
            height: p.height,
            half_w: p.tunnel_width_m / 2.0,
            ceil_h: p.tunnel_height_m,
            slope: (p.field_of_view_deg.to_radians() / 2.0).tan() / (p.width as f64 / 2.0),
            z_end: ze,
            end,
            tunnel_l: p.tunnel_cd_m2,
            lamp_l: p.lamp_cd_m2,
            lamp_spacing: p.lamp_spacing_m,
            inv_lamp_spacing: 1.0 / p.lamp_spacing_m,
            road_l: p.road_cd_m2,
            sky_l: p.sky_cd_m2,
            spill: if end == End::Open { 0.04 } else { 0.0 },
            inside,
            outside,
            end_patches: vec![
                Patch {
                    side: 0,
                    z: 0.0,
                    a0: -2.1,
                    a1: -1.1,
                    y0: 1.1,
                    y1: 2.0,
                    rgb: c(RED_709),
                    lum: 0.5,
                },
                Patch {
                    side: 0,
                    z: 0.0,
                    a0: 1.2,
                    a1: 2.0,
                    y0: 1.2,
                    y1: 1.9,
                    rgb: c(BLUE_709),
                    lum: 0.5,
                },
                Patch {
                    side: 0,
                    z: 0.0,
                    a0: -0.9,
                    a1: -0.4,
                    y0: 1.5,
                    y1: 1.9,
                    rgb: c(GREEN_709),
                    lum: 0.5,
                },
            ],
            c_tile: c((0.3175, 0.335)),
            c_band: c((0.29, 0.31)),
            c_concrete: c((0.322, 0.335)),
            c_asphalt: c((0.3127, 0.329)),
            c_paint: c((0.33, 0.345)),
            c_lamp: c((0.38, 0.38)),
            c_grass: c((0.36, 0.47)),
            c_sky_low: c((0.305, 0.322)),
            c_sky_high: c((0.245, 0.26)),
        }
    }

    /// The camera: eye position (x, y, z).
    fn eye(z: f64) -> [f64; 3] {
        [VIEWER_X_M, EYE_HEIGHT_M, z]
    }

    /// The ray direction (dz = 1) through the centre of pixel (px, py).
    #[inline]
    fn ray(&self, px: usize, py: usize) -> (f64, f64) {
        let u = (px as f64 + 0.5 - self.width as f64 / 2.0) * self.slope;
        let v = (self.height as f64 / 2.0 - py as f64 - 0.5) * self.slope;
        (u, v)
    }

    /// Renders rows `y0..` with the viewer at `cam_z` into `out`.
    pub fn render_rows(&self, cam_z: f64, y0: usize, out: &mut [[f32; 3]]) {
        let w = self.width;
        let eye = Self::eye(cam_z);
        // Per-column and per-row reciprocals: the ray slopes are separable.
        let cols: Vec<(f64, f64)> = (0..w)
            .map(|x| {
                let u = self.ray(x, 0).0;
                (u, 1.0 / u)
            })
            .collect();
        for (r, row) in out.chunks_mut(w).enumerate() {
            let v = self.ray(0, y0 + r).1;
            let ray_v = (v, 1.0 / v);
            for (px, &ray_u) in row.iter_mut().zip(&cols) {
                let c = self.shade(eye, ray_u, ray_v);
                *px = [c[0] as f32, c[1] as f32, c[2] as f32];
            }
        }
    }

    /// The pixel rectangle (x0, y0, x1, y1) of the opening at the end of the
    /// tunnel seen from `cam_z`, if the viewer is inside.
    pub fn end_rect_px(&self, cam_z: f64) -> Option<[f64; 4]> {
        let d = self.z_end - cam_z;
        if d <= 0.0 {
            return None;
        }
        let e = Self::eye(cam_z);
        let to_px = |u: f64| u / self.slope + self.width as f64 / 2.0;
        let to_py = |v: f64| self.height as f64 / 2.0 - v / self.slope;
        Some([
            to_px((-self.half_w - e[0]) / d),
            to_py((self.ceil_h - e[1]) / d),
            to_px((self.half_w - e[0]) / d),
            to_py(-e[1] / d),
        ])
    }

    /// The luminance and colour seen along (u, v, 1) from `eye`: linear
    /// BT.2020 RGB, cd/m².
    #[inline]
    fn shade(&self, eye: [f64; 3], (u, inv_u): (f64, f64), (v, inv_v): (f64, f64)) -> [f64; 3] {
        if eye[2] >= self.z_end && self.end == End::Open {
            return self.outside(eye, u, (v, inv_v));
        }
        let tx = if u > 0.0 {
            (self.half_w - eye[0]) * inv_u
        } else if u < 0.0 {
            (-self.half_w - eye[0]) * inv_u
        } else {
            f64::INFINITY
        };
        let ty = if v > 0.0 {
            (self.ceil_h - eye[1]) * inv_v
        } else if v < 0.0 {
            -eye[1] * inv_v
        } else {
            f64::INFINITY
        };
        let t = tx.min(ty);
        let z = eye[2] + t;
        if z >= self.z_end {
            let t_end = self.z_end - eye[2];
            return match self.end {
                End::Open => self.outside(eye, u, (v, inv_v)),
                End::Closed => {
                    let p = [eye[0] + t_end * u, eye[1] + t_end * v, self.z_end];
                    self.end_wall(p)
                }
            };
        }
        if tx < ty {
            let side = if u > 0.0 { 1 } else { -1 };
            let p = [side as f64 * self.half_w, eye[1] + t * v, z];
            self.wall(side, p)
        } else if v < 0.0 {
            self.floor([eye[0] + t * u, 0.0, z])
        } else {
            self.ceiling([eye[0] + t * u, self.ceil_h, z])
        }
    }

    /// Lamp light on an interior surface point: about 1 on average, more
    /// near a lamp. Lamps at z_end − 3 − k·spacing, k ≥ 0, on the ceiling's
    /// centre line.
    #[inline]
    fn lamp_light(&self, p: [f64; 3]) -> f64 {
        let back = self.z_end - 3.0 - p[2];
        let k0 = (ffloor(back * self.inv_lamp_spacing) as f64).max(0.0);
        let dy = p[1] - self.ceil_h;
        let base = 9.0 + p[0] * p[0] + dy * dy;
        let za = p[2] - (self.z_end - 3.0 - k0 * self.lamp_spacing);
        let zb = za + self.lamp_spacing;
        // 9/(9 + d_a²) + 9/(9 + d_b²) with one division.
        let (a, b) = (base + za * za, base + zb * zb);
        9.0 * (a + b) / (a * b)
    }

    /// Daylight entering through the exit, as a luminance factor of the road.
    #[inline]
    fn spill_light(&self, p: [f64; 3]) -> f64 {
        if self.spill == 0.0 {
            return 0.0;
        }
        let d = (self.z_end - p[2]) / 2.0;
        self.spill / (1.0 + d * d)
    }

    /// A lit interior surface of relative albedo `albedo`.
    #[inline]
    fn lit(&self, p: [f64; 3], albedo: f64, colour: [f64; 3]) -> [f64; 3] {
        let l = albedo
            * (self.tunnel_l * (0.25 + 1.1 * self.lamp_light(p))
                + self.road_l * self.spill_light(p));
        colour.map(|c| c * l)
    }

    fn wall(&self, side: i8, p: [f64; 3]) -> [f64; 3] {
        let rel_z = p[2] - self.z_end;
        for s in &self.inside {
            if s.side == side && rel_z >= s.a0 && rel_z < s.a1 && p[1] >= s.y0 && p[1] < s.y1 {
                return s.rgb.map(|c| c * s.lum);
            }
        }
        // Tiles of 0.25 m.
        let (ty, tz) = (p[1] * 4.0, p[2] * 4.0);
        let (iy, iz) = (ffloor(ty), ffloor(tz));
        let (fy, fz) = (ty - iy as f64, tz - iz as f64);
        let (albedo, colour) = if p[1] < 1.0 {
            // Painted dado band along the bottom.
            (
                0.55 * (1.0 + 0.05 * hash3(side as i64, ffloor(p[2] * 20.0), 1)),
                self.c_band,
            )
        } else if fy < 0.06 || fz < 0.06 {
            (0.6, self.c_concrete)
        } else {
            (1.1 * (1.0 + 0.06 * hash3(side as i64, iy, iz)), self.c_tile)
        };
        self.lit(p, albedo, colour)
    }

    fn floor(&self, p: [f64; 3]) -> [f64; 3] {
        let x = p[0];
        let n = hash3(ffloor(x * 10.0), ffloor(p[2] * 10.0), 2);
        let (albedo, colour) = if x < -self.half_w + 1.2 {
            // Raised walkway, concrete.
            (0.7 * (1.0 + 0.05 * n), self.c_concrete)
        } else if self.end == End::Open && (x - 0.6).abs() < 0.06 && frac(p[2] / 3.0) < 0.5 {
            (1.0, self.c_paint)
        } else {
            (0.35 * (1.0 + 0.1 * n), self.c_asphalt)
        };
        self.lit(p, albedo, colour)
    }

    fn ceiling(&self, p: [f64; 3]) -> [f64; 3] {
        let back = self.z_end - 3.0 - p[2];
        let k = (ffloor(back * self.inv_lamp_spacing + 0.5) as f64).max(0.0);
        let zl = self.z_end - 3.0 - k * self.lamp_spacing;
        if p[0].abs() < 0.3 && (p[2] - zl).abs() < 0.6 {
            return self.c_lamp.map(|c| c * self.lamp_l);
        }
        let n = hash3(ffloor(p[0] * 4.0), ffloor(p[2] * 4.0), 3);
        // The ceiling faces away from the lamps: dimmer.
        self.lit(p, 0.3 * (1.0 + 0.05 * n), self.c_concrete)
    }

    fn end_wall(&self, p: [f64; 3]) -> [f64; 3] {
        for s in &self.end_patches {
            if p[0] >= s.a0 && p[0] < s.a1 && p[1] >= s.y0 && p[1] < s.y1 {
                return self.lit(p, s.lum, s.rgb);
            }
        }
        let n = hash3(ffloor(p[0] * 4.0), ffloor(p[1] * 4.0), 4);
        let door = (p[0] - 0.2).abs() < 0.5 && p[1] < 2.1;
        let (albedo, colour) = if door {
            (0.45, self.c_band)
        } else {
            (0.9 * (1.0 + 0.05 * n), self.c_tile)
        };
        self.lit(p, albedo, colour)
    }

    /// The sunlit world beyond the exit.
    fn outside(&self, eye: [f64; 3], u: f64, (v, inv_v): (f64, f64)) -> [f64; 3] {
        for o in &self.outside {
            let t = self.z_end + o.z - eye[2];
            if t <= 0.0 {
                continue;
            }
            let (x, y) = (eye[0] + t * u, eye[1] + t * v);
            if x >= o.a0 && x < o.a1 && y >= o.y0 && y < o.y1 {
                // Lighter towards the top (facing the sky), slight texture.
                let k = (y - o.y0) / (o.y1 - o.y0);
                let n = hash3(ffloor(x * 8.0), ffloor(y * 8.0), 5);
                let l = self.road_l * o.lum * (0.9 + 0.2 * k) * (1.0 + 0.03 * n);
                return o.rgb.map(|c| c * l);
            }
        }
        if v < 0.0 {
            let t = -eye[1] * inv_v;
            let (x, z) = (eye[0] + t * u, eye[2] + t);
            let n = hash3(ffloor(x * 10.0), ffloor(z * 10.0), 6);
            let (l, colour) = if x.abs() < 3.5 {
                let centre = x.abs() < 0.07 && frac(z / 4.0) < 0.5;
                let edge = (x.abs() - 3.3).abs() < 0.07;
                if centre || edge {
                    (1.5, self.c_paint)
                } else {
                    (1.0 + 0.08 * n, self.c_asphalt)
                }
            } else {
                (0.85 * (1.0 + 0.1 * n), self.c_grass)
            };
            // Aerial perspective: far ground tends to the horizon sky.
            let haze = t / (t + 600.0);
            let g = colour.map(|c| c * l * self.road_l);
            let s = self.c_sky_low.map(|c| c * self.sky_l);
            return [0, 1, 2].map(|i| g[i] * (1.0 - haze) + s[i] * haze);
        }
        // Sky: brightest at the horizon, bluer and 0.6× at the zenith.
        let sin_el = v / (u * u + v * v + 1.0).sqrt();
        let k = sin_el.clamp(0.0, 1.0);
        let l = self.sky_l * (1.0 - 0.4 * k.sqrt());
        [0, 1, 2].map(|i| (self.c_sky_low[i] * (1.0 - k) + self.c_sky_high[i] * k) * l)
    }
}

/// ⌊x⌋ as an integer, without a libm call (x well inside the i64 range).
#[inline]
fn ffloor(x: f64) -> i64 {
    let i = x as i64;
    if (i as f64) > x { i - 1 } else { i }
}

/// x − ⌊x⌋.
#[inline]
fn frac(x: f64) -> f64 {
    x - ffloor(x) as f64
}

/// The tunnel scene: a [`World`] with an open end and a walking viewer.
pub struct TunnelScene {
    params: TunnelParams,
    world: World,
}

impl TunnelScene {
    /// The scene of `params` (validated).
    pub fn new(params: &TunnelParams) -> Result<TunnelScene, IoError> {
        params.validate()?;
        Ok(TunnelScene {
            params: params.clone(),
            world: World::new(params, End::Open),
        })
    }

    /// The scene as a frame source, timed by the parameters.
    pub fn source(params: &TunnelParams) -> Result<SyntheticSource, IoError> {
        let scene = TunnelScene::new(params)?;
        let timing = SynthTiming::from_options(
            params.fps,
            params.duration_s,
            params.timestamps_s.as_deref(),
            DEFAULT_FPS,
            ExactSeconds(crate::io::Timestamp::new(
                12_000_000_000,
                crate::io::TimeBase::NANOS,
            )),
        )?;
        let p = &scene.params;
        let exit_t = p.exit_distance_m / p.walking_speed_m_s;
        let description = format!(
            "synthetic tunnel {}×{}, {}: walk {} m to the exit at {} m/s (out at {:.3} s)",
            p.width,
            p.height,
            timing.describe(),
            p.exit_distance_m,
            p.walking_speed_m_s,
            exit_t
        );
        let notes = vec![
            format!(
                "luminances: tunnel walls ≈ {} cd/m², lamps {} cd/m², sunlit road {} cd/m², sky {} cd/m² at the horizon",
                p.tunnel_cd_m2, p.lamp_cd_m2, p.road_cd_m2, p.sky_cd_m2
            ),
            "pixels: linear BT.2020 RGB, absolute cd/m²".into(),
        ];
        Ok(SyntheticSource::new(
            Box::new(scene),
            timing,
            description,
            notes,
        ))
    }

    /// The parameters.
    pub fn params(&self) -> &TunnelParams {
        &self.params
    }

    /// The pixel rectangle (x0, y0, x1, y1) of the exit at `t` seconds, while
    /// the viewer is inside (for tests and plots).
    pub fn exit_rect_px(&self, t: f64) -> Option<[f64; 4]> {
        self.world.end_rect_px(self.params.viewer_z(t))
    }
}

impl super::Scene for TunnelScene {
    fn width(&self) -> usize {
        self.world.width
    }
    fn height(&self) -> usize {
        self.world.height
    }
    fn render_rows(&self, t: f64, y0: usize, out: &mut [[f32; 3]]) {
        self.world.render_rows(self.params.viewer_z(t), y0, out);
    }
}

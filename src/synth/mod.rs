//! Built-in synthetic scenes: procedural, deterministic (the same parameters
//! give bit-identical frames on any number of threads), in absolute cd/m²,
//! with exact timestamps. For the main job, the tests, and users who want
//! files (`adaptone sample`).
//!
//! * [`tunnel`]: walking out of a dim tunnel into sunlight.
//! * [`dark_room`]: the paper's §6 protocol, a constant daylight scene entered
//!   from darkness at t = 0, and the reverse (daylight → a dim room).
//!
//! Pixels are linear **BT.2020** RGB ([`SCENE_PRIMARIES`]), so that the
//! saturated test colours outside BT.709 have no negative components; RGB
//! (1, 1, 1) has Y = 1 cd/m².
//!
//! Timing: a rational frame rate with a duration (frame k at k/fps s, in the
//! time base 1/fps, for every k/fps < duration), or an explicit list of
//! timestamps in seconds (exact decimals, nanosecond ticks), strictly
//! increasing.

pub mod dark_room;
pub mod illuminant;
pub mod tunnel;

use crate::colour::{Mat3, Primaries, Xy, mat3_vec};
use crate::io::timestamps::{ExactSeconds, FrameRate, seconds_text};
use crate::io::{Frame, FramePixels, FrameSource, IoError, PixelSpace, SourceInfo, Timestamp};
use serde::Deserialize;

pub use dark_room::{DarkRoomDirection, DarkRoomParams, DarkRoomScene};
pub use illuminant::{IlluminantParams, IlluminantScene};
pub use tunnel::{TunnelParams, TunnelScene};

/// The primaries of every synthetic scene's pixels.
pub const SCENE_PRIMARIES: Primaries = Primaries::BT2020;

/// The pixel space of every synthetic scene's frames.
pub const SCENE_SPACE: PixelSpace = PixelSpace::LinearRgb(SCENE_PRIMARIES);

/// The most frames a synthetic source makes (a guard against a typo such as
/// a duration in milliseconds).
pub const MAX_FRAMES: u64 = 1_000_000;

/// Largest frame side, pixels.
pub const MAX_SIDE: usize = 16384;

/// A built-in scene and its parameters, as the pipeline's YAML names them:
/// `tunnel: {…}` or `dark-room: {…}`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum SyntheticScene {
    /// Walking out of a tunnel ([`TunnelParams`]).
    Tunnel(TunnelParams),
    /// The dark-room protocol ([`DarkRoomParams`]).
    DarkRoom(DarkRoomParams),
    /// Daylight → tungsten → daylight at constant luminance ([`IlluminantParams`]).
    IlluminantSwitch(IlluminantParams),
}

impl SyntheticScene {
    /// The scene as a frame source.
    pub fn open(&self) -> Result<SyntheticSource, IoError> {
        match self {
            SyntheticScene::Tunnel(p) => TunnelScene::source(p),
            SyntheticScene::DarkRoom(p) => DarkRoomScene::source(p),
            SyntheticScene::IlluminantSwitch(p) => IlluminantScene::source(p),
        }
    }

    /// The scene's name: `tunnel`, `dark-room` or `illuminant-switch`.
    pub fn name(&self) -> &'static str {
        match self {
            SyntheticScene::Tunnel(_) => "tunnel",
            SyntheticScene::DarkRoom(_) => "dark-room",
            SyntheticScene::IlluminantSwitch(_) => "illuminant-switch",
        }
    }
}

/// When the frames of a synthetic source are.
#[derive(Clone, Debug, PartialEq)]
pub enum SynthTiming {
    /// Frame k at k/fps s, k = 0 … frames − 1.
    Rate { fps: FrameRate, frames: u64 },
    /// Frame k at the k-th timestamp.
    List(Vec<Timestamp>),
}

impl SynthTiming {
    /// Timing from scene options: `timestamps` (exclusive with `fps` and
    /// `duration`), else `fps` (default `default_fps`) for `duration`
    /// (default `default_duration`).
    pub fn from_options(
        fps: Option<FrameRate>,
        duration: Option<ExactSeconds>,
        timestamps: Option<&[ExactSeconds]>,
        default_fps: FrameRate,
        default_duration: ExactSeconds,
    ) -> Result<Self, IoError> {
        if let Some(list) = timestamps {
            if fps.is_some() || duration.is_some() {
                return Err(IoError::options(
                    "timestamps_s",
                    "give timestamps_s, or fps and duration_s, not both",
                ));
            }
            if list.is_empty() {
                return Err(IoError::options("timestamps_s", "the list is empty"));
            }
            if list.len() as u64 > MAX_FRAMES {
                return Err(IoError::options(
                    "timestamps_s",
                    format!("more than {MAX_FRAMES} frames"),
                ));
            }
            for (k, w) in list.windows(2).enumerate() {
                if w[1].0.cmp_exact(&w[0].0) != std::cmp::Ordering::Greater {
                    return Err(IoError::options(
                        "timestamps_s",
                        format!(
                            "timestamps must increase: frame {} at {} s follows frame {k} at {} s",
                            k + 1,
                            seconds_text(&w[1].0),
                            seconds_text(&w[0].0)
                        ),
                    ));
                }
            }
            return Ok(SynthTiming::List(list.iter().map(|s| s.0).collect()));
        }
        let fps = fps.unwrap_or(default_fps);
        let d = duration.unwrap_or(default_duration).0;
        // frames = ceil(duration·fps) = ceil(ns·num / (1e9·den)).
        let num = d.ticks as i128 * d.base.num as i128 * fps.num() as i128;
        let den = d.base.den as i128 * fps.den() as i128;
        if num <= 0 {
            return Err(IoError::options("duration_s", "must be > 0"));
        }
        let frames = (num + den - 1) / den;
        if frames > MAX_FRAMES as i128 {
            return Err(IoError::options(
                "duration_s",
                format!("{frames} frames at {fps} frames/s is more than {MAX_FRAMES}"),
            ));
        }
        Ok(SynthTiming::Rate {
            fps,
            frames: frames as u64,
        })
    }

    /// Number of frames.
    pub fn len(&self) -> u64 {
        match self {
            SynthTiming::Rate { frames, .. } => *frames,
            SynthTiming::List(v) => v.len() as u64,
        }
    }

    /// True when there are no frames (never, for timing made by `from_options`).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The timestamp of frame `k`.
    pub fn timestamp(&self, k: u64) -> Option<Timestamp> {
        match self {
            SynthTiming::Rate { fps, frames } => (k < *frames).then(|| fps.timestamp(k as i64)),
            SynthTiming::List(v) => v.get(k as usize).copied(),
        }
    }

    /// The constant frame rate, if the timing is one.
    pub fn frame_rate(&self) -> Option<FrameRate> {
        match self {
            SynthTiming::Rate { fps, .. } => Some(*fps),
            SynthTiming::List(_) => None,
        }
    }

    /// "300 frames at 30 frames/s (0 … 9.966666667 s)" or "5 timestamps (0 … 600 s)".
    pub fn describe(&self) -> String {
        let (a, b) = (
            self.timestamp(0),
            self.len().checked_sub(1).and_then(|k| self.timestamp(k)),
        );
        let range = match (a, b) {
            (Some(a), Some(b)) => format!("{} … {} s", seconds_text(&a), seconds_text(&b)),
            _ => "no frames".into(),
        };
        match self {
            SynthTiming::Rate { fps, frames } => {
                format!("{frames} frames at {fps} frames/s ({range})")
            }
            SynthTiming::List(v) => format!("{} timestamps ({range})", v.len()),
        }
    }
}

/// A procedural picture: every pixel a pure function of its position and
/// the time, so rows can be rendered in any order on any thread.
pub trait Scene: Send + Sync {
    /// Frame width, pixels.
    fn width(&self) -> usize;
    /// Frame height, pixels.
    fn height(&self) -> usize;
    /// Renders rows `y0 .. y0 + out.len() / width` of the picture at `t`
    /// seconds into `out` (row-major linear BT.2020 RGB, cd/m²).
    fn render_rows(&self, t: f64, y0: usize, out: &mut [[f32; 3]]);
    /// The white the scene states (default: the pixels' D65); `None` for a
    /// scene whose illuminant the eye has to estimate.
    fn white(&self) -> Option<Xy> {
        Some(SCENE_PRIMARIES.white)
    }
}

/// A synthetic scene as a [`FrameSource`].
pub struct SyntheticSource {
    scene: Box<dyn Scene>,
    timing: SynthTiming,
    info: SourceInfo,
    next: u64,
    threads: usize,
}

impl SyntheticSource {
    /// A source of `scene` at the times of `timing`, rendering on one thread.
    pub fn new(
        scene: Box<dyn Scene>,
        timing: SynthTiming,
        description: String,
        notes: Vec<String>,
    ) -> Self {
        let info = SourceInfo {
            description,
            width: scene.width(),
            height: scene.height(),
            frame_count: Some(timing.len()),
            notes,
        };
        SyntheticSource {
            scene,
            timing,
            info,
            next: 0,
            threads: 1,
        }
    }

    /// Renders each frame on `threads` threads (≥ 1); the frames are the same
    /// whatever the number.
    pub fn with_threads(mut self, threads: usize) -> Self {
        self.threads = threads.max(1);
        self
    }

    /// The frame times.
    pub fn timing(&self) -> &SynthTiming {
        &self.timing
    }

    /// The constant frame rate, if the timing is one.
    pub fn frame_rate(&self) -> Option<FrameRate> {
        self.timing.frame_rate()
    }

    /// Renders frame `k` (any order; `None` past the end).
    pub fn render(&self, k: u64) -> Option<Frame> {
        let pts = self.timing.timestamp(k)?;
        let (w, h) = (self.scene.width(), self.scene.height());
        let mut data = vec![[0f32; 3]; w * h];
        render_parallel(self.scene.as_ref(), pts.seconds(), &mut data, self.threads);
        Some(Frame {
            index: k,
            pts,
            width: w,
            height: h,
            pixels: FramePixels::Linear {
                space: SCENE_SPACE,
                data,
            },
            white: self.scene.white(),
        })
    }

    /// The white the scene states ([`Scene::white`]).
    pub fn white(&self) -> Option<Xy> {
        self.scene.white()
    }
}

impl FrameSource for SyntheticSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        let f = self.render(self.next);
        if f.is_some() {
            self.next += 1;
        }
        Ok(f)
    }
}

/// Rows `y0 …` of a pre-rendered picture (`width` pixels per row) into `out`
/// (a scene made of fixed pictures).
pub(crate) fn copy_rows(picture: &[[f32; 3]], width: usize, y0: usize, out: &mut [[f32; 3]]) {
    let start = y0 * width;
    let n = out.len().min(picture.len().saturating_sub(start));
    out[..n].copy_from_slice(&picture[start..start + n]);
}

/// Renders the whole picture, splitting the rows among `threads` threads.
pub fn render_parallel(scene: &dyn Scene, t: f64, out: &mut [[f32; 3]], threads: usize) {
    let (w, h) = (scene.width(), scene.height());
    if w == 0 || h == 0 {
        return;
    }
    let rows_per = h.div_ceil(threads.max(1));
    if threads <= 1 || rows_per >= h {
        scene.render_rows(t, 0, out);
        return;
    }
    std::thread::scope(|s| {
        for (i, chunk) in out.chunks_mut(rows_per * w).enumerate() {
            s.spawn(move || scene.render_rows(t, i * rows_per, chunk));
        }
    });
}

/// Luminance Y (cd/m²) of a scene pixel (BT.2020 RGB).
#[inline]
pub fn luminance(px: [f32; 3]) -> f64 {
    let y = &BT2020_Y;
    y[0] * px[0] as f64 + y[1] * px[1] as f64 + y[2] * px[2] as f64
}

/// The Y row of the BT.2020 RGB → XYZ matrix.
const BT2020_Y: [f64; 3] = [0.2627002120112671, 0.6779980715188708, 0.05930171646986196];

/// The log-average (geometric mean) luminance of scene pixels, cd/m²; each
/// luminance is floored at 1e-6 cd/m².
pub fn log_average(pixels: &[[f32; 3]]) -> f64 {
    if pixels.is_empty() {
        return 0.0;
    }
    let s: f64 = pixels.iter().map(|&p| luminance(p).max(1e-6).ln()).sum();
    (s / pixels.len() as f64).exp()
}

/// Linear BT.2020 RGB of the chromaticity `(x, y)` with Y = 1.
pub(crate) fn chroma(m: &Mat3, x: f64, y: f64) -> [f64; 3] {
    mat3_vec(m, Xy::new(x, y).to_xyz_unit_y())
}

/// A deterministic hash of three integers to [−1, 1).
#[inline]
pub(crate) fn hash3(a: i64, b: i64, c: i64) -> f64 {
    let mut h = (a as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (b as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (c as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    h ^= h >> 33;
    h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    h ^= h >> 33;
    h = h.wrapping_mul(0xC4CE_B9FE_1A85_EC53);
    h ^= h >> 33;
    (h >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Checks a frame size option.
pub(crate) fn check_size(width: usize, height: usize) -> Result<(), IoError> {
    for (field, v) in [("width", width), ("height", height)] {
        if v == 0 || v > MAX_SIDE {
            return Err(IoError::options(
                field,
                format!("must be 1 … {MAX_SIDE} pixels, got {v}"),
            ));
        }
    }
    Ok(())
}

/// Checks a positive, finite option.
pub(crate) fn check_positive(field: &'static str, v: f64) -> Result<(), IoError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(IoError::options(
            field,
            format!("must be a number > 0, got {v}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bt2020_y_row() {
        let m = Primaries::BT2020.rgb_to_xyz();
        for c in 0..3 {
            assert!((m[1][c] - BT2020_Y[c]).abs() < 1e-12, "{c}: {}", m[1][c]);
        }
    }

    #[test]
    fn hash_range_and_spread() {
        let mut sum = 0.0;
        for i in 0..10_000 {
            let h = hash3(i, -i, 7);
            assert!((-1.0..1.0).contains(&h));
            sum += h;
        }
        assert!((sum / 10_000.0).abs() < 0.05);
        assert_eq!(hash3(1, 2, 3), hash3(1, 2, 3));
        assert_ne!(hash3(1, 2, 3), hash3(1, 2, 4));
    }

    #[test]
    fn timing() {
        let fps = FrameRate::new(30, 1).unwrap();
        let d = |s: &str| ExactSeconds::parse(s).unwrap();
        let t = SynthTiming::from_options(None, Some(d("1")), None, fps, d("5")).unwrap();
        assert_eq!(t.len(), 30);
        let t = SynthTiming::from_options(None, Some(d("1.01")), None, fps, d("5")).unwrap();
        assert_eq!(t.len(), 31);
        let ntsc = FrameRate::new(24000, 1001).unwrap();
        let t = SynthTiming::from_options(Some(ntsc), Some(d("1.001")), None, fps, d("5")).unwrap();
        assert_eq!(t.len(), 24);
        assert_eq!(t.timestamp(23), Some(ntsc.timestamp(23)));
        assert_eq!(t.timestamp(24), None);
        let list = [d("0"), d("0.3"), d("600")];
        let t = SynthTiming::from_options(None, None, Some(&list), fps, d("5")).unwrap();
        assert_eq!(t.len(), 3);
        assert_eq!(t.timestamp(1).unwrap().ticks, 300_000_000);
        assert!(SynthTiming::from_options(Some(fps), None, Some(&list), fps, d("5")).is_err());
        assert!(
            SynthTiming::from_options(None, None, Some(&[d("1"), d("1")]), fps, d("5")).is_err()
        );
        assert!(SynthTiming::from_options(None, None, Some(&[]), fps, d("5")).is_err());
        assert!(SynthTiming::from_options(None, Some(d("0")), None, fps, d("5")).is_err());
        assert!(SynthTiming::from_options(None, Some(d("100000")), None, fps, d("5")).is_err());
    }
}

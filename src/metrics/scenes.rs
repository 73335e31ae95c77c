//! The scenes the fast strategies are measured on (issue 5, item 4): the real
//! OpenEXR images (the full sample images of the project's shared data
//! folder, or the committed crops of `tests/data/`) at stated luminance
//! scales, synthetic hard cases generated here, and the adaptation states they
//! are shown in.

use crate::colour::{Primaries, mat3_vec};
use crate::io::PixelSpace;
use crate::io::exr::read_exr;
use crate::model::statistic::frame_statistic;
use crate::model::{AdaptationState, DisplayParams, FrameParams, ModelParams};
use std::path::{Path, PathBuf};

/// One test image: linear pixels in absolute cd/m².
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub width: usize,
    pub height: usize,
    pub space: PixelSpace,
    pub pixels: Vec<[f32; 3]>,
    /// A photograph (the targets are stated on these).
    pub real: bool,
    /// How it was made (file and scale, or the generator).
    pub note: String,
}

/// The real images and their luminance scales (cd/m² per file unit): scene
/// name, file stem, scale. `Tree.exr` carries `whiteLuminance = 621`; the
/// others are relative and are given scales that make their content
/// plausible: Desk, a desk lit by a stained-glass window, as an indoor scene
/// (1 unit = 150 cd/m²); StillLife, an interior lit by two oil lamps, as a dim
/// interior (1 unit = 30 cd/m²) and as a night scene (1 unit = 0.3 cd/m²).
pub const REAL: [(&str, &str, f64); 4] = [
    ("Tree", "Tree", 621.0),
    ("Desk", "Desk", 150.0),
    ("StillLife", "StillLife", 30.0),
    ("StillLife-night", "StillLife", 0.3),
];

/// The committed crops of the real images and the two small test patterns
/// (`tests/data/` of this source tree; `tests/data/SOURCES.md`).
pub fn test_data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// Loads the real images found in `dir`: `STEM.exr` (the full image), else
/// `STEM_crop.exr` (a committed crop; its scene is named `STEM-crop`…).
/// Missing files are skipped.
pub fn real_scenes(dir: &Path) -> Vec<Scene> {
    let mut out = Vec::new();
    for (name, stem, scale) in REAL {
        let (file, crop) = if dir.join(format!("{stem}.exr")).exists() {
            (format!("{stem}.exr"), false)
        } else {
            (format!("{stem}_crop.exr"), true)
        };
        let Ok(img) = read_exr(&dir.join(&file)) else {
            continue;
        };
        let space = img.space;
        let (width, height) = (img.width, img.height);
        let img = img.scaled(scale);
        out.push(Scene {
            name: if crop {
                name.replacen(stem, &format!("{stem}-crop"), 1)
            } else {
                name.into()
            },
            width,
            height,
            space,
            pixels: img.pixels,
            real: true,
            note: format!("{file} × {scale} cd/m² per unit"),
        });
    }
    out
}

/// `AllHalfValues.exr` (every f16 bit pattern: NaN, ±Inf, denormals,
/// negatives, 65504) read as-is, 1 unit = 1 cd/m²; from `dir/badvalues/`
/// (the shared data folder's layout) or `dir/` (`tests/data/`).
pub fn all_half_values(dir: &Path) -> Option<Scene> {
    let (path, note) = ["badvalues/AllHalfValues.exr", "AllHalfValues.exr"]
        .into_iter()
        .map(|f| (dir.join(f), f))
        .find(|(p, _)| p.exists())?;
    let img = read_exr(&path).ok()?;
    Some(Scene {
        name: "AllHalfValues".into(),
        width: img.width,
        height: img.height,
        space: img.space,
        pixels: img.pixels,
        real: false,
        note: format!("{note} × 1 cd/m² per unit"),
    })
}

fn smooth_noise(x: f32, y: f32) -> f32 {
    (0.5 + 0.25 * ((x * 0.071).sin() + (y * 0.053 + x * 0.011).cos())).clamp(0.0, 1.0)
}

/// Synthetic hard cases, `w × h` pixels each, linear BT.709 RGB (cd/m²):
/// - `tunnel`: a dim textured interior (≈ 3 cd/m²) around a bright exit
///   (≈ 4 000 cd/m²) with a soft edge;
/// - `night`: a night street at ≈ 0.01 cd/m² with a few lamps at 50 cd/m²;
/// - `primaries`: BT.709 and BT.2020 primaries and secondaries (BT.2020 red
///   included), in vertical bands, over a luminance ramp 0.01 … 10 000 cd/m²;
/// - `gradient`: a grey and colour ramp over 12 decades (10⁻⁴ … 10⁸ cd/m²).
pub fn synthetic_scenes(w: usize, h: usize) -> Vec<Scene> {
    let rgb709 = PixelSpace::LinearRgb(Primaries::BT709);
    let to709 = Primaries::BT709.xyz_to_rgb();
    let m2020 = Primaries::BT2020.rgb_to_xyz();
    let grey = |l: f32| [l, l, l];
    let mut out = Vec::new();
    let make = |f: &dyn Fn(usize, usize) -> [f32; 3]| -> Vec<[f32; 3]> {
        (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| f(x, y))
            .collect()
    };
    let (cx, cy, r0) = (w as f32 * 0.55, h as f32 * 0.45, w.min(h) as f32 * 0.18);
    out.push(Scene {
        name: "tunnel".into(),
        width: w,
        height: h,
        space: rgb709,
        pixels: make(&|x, y| {
            let d = ((x as f32 - cx).hypot(y as f32 - cy) - r0) / (0.05 * r0);
            let t = 1.0 / (1.0 + d.clamp(-30.0, 30.0).exp());
            let n = smooth_noise(x as f32, y as f32);
            let inside = [3.0 * n + 0.3, 2.6 * n + 0.3, 2.0 * n + 0.25];
            let exit = [4000.0 * (0.8 + 0.2 * n), 4200.0, 4500.0];
            std::array::from_fn(|c| inside[c] * (1.0 - t) + exit[c] * t)
        }),
        real: false,
        note: "synthetic: dim interior ≈ 3 cd/m², bright exit ≈ 4000 cd/m²".into(),
    });
    out.push(Scene {
        name: "night".into(),
        width: w,
        height: h,
        space: rgb709,
        pixels: make(&|x, y| {
            let n = smooth_noise(x as f32 * 1.7, y as f32 * 1.3);
            let mut p = [0.012 * n, 0.010 * n, 0.014 * n];
            for (lx, ly) in [(0.2, 0.3), (0.5, 0.25), (0.8, 0.35)] {
                let d = (x as f32 - lx * w as f32).hypot(y as f32 - ly * h as f32);
                let g = 50.0 / (1.0 + (d / 3.0).powi(2));
                p = [p[0] + g, p[1] + 0.8 * g, p[2] + 0.5 * g];
            }
            p
        }),
        real: false,
        note: "synthetic: night at ≈ 0.01 cd/m², lamps 50 cd/m²".into(),
    });
    let bands: Vec<[f32; 3]> = {
        let mut v = Vec::new();
        for rgb in [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 1.0],
            [1.0, 0.0, 1.0],
        ] {
            v.push(rgb.map(|c: f64| c as f32));
            let x = mat3_vec(&m2020, rgb);
            v.push(mat3_vec(&to709, x).map(|c| c as f32));
        }
        v.push(grey(1.0));
        v
    };
    out.push(Scene {
        name: "primaries".into(),
        width: w,
        height: h,
        space: rgb709,
        pixels: make(&|x, y| {
            let b = bands[x * bands.len() / w];
            let l = 10f32.powf(-2.0 + 6.0 * y as f32 / h as f32);
            // Normalise to luminance l (BT.709 Y of these RGBs is > 0).
            let yb = 0.2126 * b[0] + 0.7152 * b[1] + 0.0722 * b[2];
            b.map(|c| c * l / yb)
        }),
        real: false,
        note: "synthetic: BT.709 + BT.2020 primaries/secondaries, 0.01…10⁴ cd/m²".into(),
    });
    out.push(Scene {
        name: "gradient".into(),
        width: w,
        height: h,
        space: rgb709,
        pixels: make(&|x, y| {
            let l = 10f32.powf(-4.0 + 12.0 * x as f32 / w as f32);
            let c = y as f32 / h as f32;
            [l * (1.0 + c), l, l * (1.0 - 0.8 * c)]
        }),
        real: false,
        note: "synthetic: ramp 10⁻⁴…10⁸ cd/m², grey to orange".into(),
    });
    out
}

/// The adaptation state a scene is shown in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateKind {
    /// Adapted to the frame itself (S6 steady state).
    Steady,
    /// Dark-adapted just after a cut: steady at 0.01 cd/m², then 1/30 s of this frame.
    AfterCut,
    /// A mesopic eye (steady at 0.3 cd/m²) seeing this frame.
    Mesopic,
}

impl StateKind {
    pub const ALL: [StateKind; 3] = [StateKind::Steady, StateKind::AfterCut, StateKind::Mesopic];

    pub fn name(self) -> &'static str {
        match self {
            StateKind::Steady => "steady",
            StateKind::AfterCut => "after-cut",
            StateKind::Mesopic => "mesopic",
        }
    }
}

/// The frame parameters of `scene` in `kind` (default model, given display).
pub fn frame_params(scene: &Scene, kind: StateKind, display: &DisplayParams) -> FrameParams {
    let p = ModelParams::default();
    let m = scene.space.to_xyz();
    let to_xyz = matches!(scene.space, PixelSpace::LinearRgb(_)).then_some(&m);
    let st = frame_statistic(&scene.pixels, scene.width, to_xyz, 1, &p);
    let state = match kind {
        StateKind::Steady => AdaptationState::steady(st.g_cone, st.g_rod, &p),
        StateKind::AfterCut => {
            AdaptationState::steady(0.01, 0.0084, &p).advanced(st.g_cone, st.g_rod, 1.0 / 30.0, &p)
        }
        StateKind::Mesopic => AdaptationState::steady(0.3, 0.25, &p),
    };
    FrameParams::from_state(state, display, &p)
}

/// `scene` tiled (repeated) to `w × h`.
pub fn tile(scene: &Scene, w: usize, h: usize) -> Vec<[f32; 3]> {
    let mut out = Vec::with_capacity(w * h);
    for y in 0..h {
        let row = &scene.pixels[(y % scene.height) * scene.width..][..scene.width];
        for x in 0..w {
            out.push(row[x % scene.width]);
        }
    }
    out
}

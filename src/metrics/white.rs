//! How well each white estimator finds the illuminant (issue 10, item 1):
//! the measurement behind the choice of [`Estimator::NeutralLog`]
//! (`adaptone bench white`).
//!
//! **Scenes.** The 24 colours of the ColorChecker (sRGB values of the
//! chart's published D65 rendering, BabelColor's average) as surfaces, lit
//! by nine illuminants from 2000 K to 10 000 K (Planckian, daylight, a
//! fluorescent F2 above the locus and a LED below it). A surface under an
//! illuminant is its D65 colour taken through the von Kries (HPE) transform
//! from D65 to that illuminant, a stand-in for spectral rendering. Each scene
//! is a random choice (fixed seed) of 4–24 surfaces with random areas and a
//! random shading per pixel over two decades of luminance, 4096 pixels.
//!
//! **Dominated scenes**: one saturated surface (red, green, blue, yellow,
//! magenta, cyan, orange, purplish blue) covers 80 % of a D65-lit frame and
//! random others the rest; a good estimator still says D65.
//!
//! **Errors**: the angle between estimated and true white as LMS vectors
//! (degrees; the colour-constancy literature's measure) and, for the
//! dominated scenes, the distance from D65 in u′v′.

use crate::colour::{D65, Primaries, Xy, mat3_vec};
use crate::model::chromatic::von_kries_matrix;
use crate::model::white::{Estimator, WhiteSamples, angular_error, delta_uv_prime, from_cct_duv};

/// The ColorChecker's 24 colours, 8-bit sRGB (D65), row by row.
pub const COLORCHECKER_SRGB: [[u8; 3]; 24] = [
    [115, 82, 68],
    [194, 150, 130],
    [98, 122, 157],
    [87, 108, 67],
    [133, 128, 177],
    [103, 189, 170],
    [214, 126, 44],
    [80, 91, 166],
    [193, 90, 99],
    [94, 60, 108],
    [157, 188, 64],
    [224, 163, 46],
    [56, 61, 150],
    [70, 148, 73],
    [175, 54, 60],
    [231, 199, 31],
    [187, 86, 149],
    [8, 133, 161],
    [243, 243, 242],
    [200, 200, 200],
    [160, 160, 160],
    [122, 122, 121],
    [85, 85, 85],
    [52, 52, 52],
];

/// The saturated patches used for the dominated scenes (indices above): red,
/// green, blue, magenta, cyan, purplish blue, far from the Planckian locus;
/// then orange and yellow, which lie near it (a warm surface under D65 looks
/// like a neutral one under a warm lamp: no estimator of this kind can tell).
pub const SATURATED: [usize; 8] = [14, 13, 12, 16, 17, 7, 6, 15];
/// How many of [`SATURATED`] are far from the locus.
pub const FAR_FROM_LOCUS: usize = 6;

/// The test illuminants.
pub fn illuminants() -> Vec<(&'static str, Xy)> {
    vec![
        ("2000 K", from_cct_duv(2000.0, 0.0)),
        ("A 2856 K", Xy::new(0.44757, 0.40745)),
        ("3500 K", from_cct_duv(3500.0, 0.0)),
        ("F2 4230 K", Xy::new(0.37208, 0.37529)),
        ("LED 4000 K −0.006", from_cct_duv(4000.0, -0.006)),
        ("D50", Xy::new(0.34567, 0.35850)),
        ("D65", D65),
        ("D75", Xy::new(0.29902, 0.31485)),
        ("10000 K", from_cct_duv(10000.0, 0.0)),
    ]
}

/// The XYZ (Y ≤ 1) of the chart's colours under D65.
pub fn chart_xyz() -> Vec<[f64; 3]> {
    let m = Primaries::BT709.rgb_to_xyz();
    COLORCHECKER_SRGB
        .iter()
        .map(|c| {
            let lin = c.map(|v| crate::colour::transfer::srgb_decode(v as f64 / 255.0));
            mat3_vec(&m, lin)
        })
        .collect()
}

/// A small deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.next() * n as f64) as usize).min(n - 1)
    }
}

const PIXELS: usize = 4096;

/// One scene's pixels: `surfaces` with their areas, lit by `illum` at 100 cd/m².
fn render(surfaces: &[([f64; 3], f64)], illum: Xy, rng: &mut Rng) -> WhiteSamples {
    let vk = von_kries_matrix(D65, illum);
    let total: f64 = surfaces.iter().map(|s| s.1).sum();
    let mut out = WhiteSamples::with_capacity(PIXELS);
    for (xyz, area) in surfaces {
        let lit = vk.map_or(*xyz, |m| mat3_vec(&m, *xyz));
        let n = ((area / total) * PIXELS as f64).round() as usize;
        // One light level per surface over a decade (some in shadow), and a
        // ±20 % texture per pixel.
        let level = 100.0 * 10f64.powf(-rng.next());
        for _ in 0..n {
            let shade = level * (0.8 + 0.4 * rng.next());
            out.push(lit.map(|c| c * shade), 1e-6);
        }
    }
    out
}

/// The error figures of one estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorErrors {
    pub estimator: Estimator,
    /// Angular error over the mixed scenes, degrees: median, mean, p95, max.
    pub median: f64,
    pub mean: f64,
    pub p95: f64,
    pub max: f64,
    /// Mixed scenes without an estimate (no near-neutral pixels).
    pub none: usize,
    /// Dominated scenes, colours far from the locus: distance of the
    /// estimate from D65 in u′v′ (median, max).
    pub dominated_median: f64,
    pub dominated_max: f64,
    /// Dominated scenes, orange and yellow: the same (median, max).
    pub warm_median: f64,
    pub warm_max: f64,
}

/// Scenes per illuminant, and dominated scenes per saturated colour.
pub const SCENES: usize = 60;

/// Measures every estimator on the same scenes.
pub fn measure() -> Vec<EstimatorErrors> {
    let chart = chart_xyz();
    let mut rng = Rng(0x5EED_0010);
    let mut mixed: Vec<(WhiteSamples, Xy)> = Vec::new();
    for (_, illum) in illuminants() {
        for _ in 0..SCENES {
            let k = 4 + rng.below(21);
            let mut idx: Vec<usize> = (0..24).collect();
            for i in 0..24 {
                let j = i + rng.below(24 - i);
                idx.swap(i, j);
            }
            let surfaces: Vec<([f64; 3], f64)> = idx[..k]
                .iter()
                .map(|&i| (chart[i], 0.2 + rng.next()))
                .collect();
            mixed.push((render(&surfaces, illum, &mut rng), illum));
        }
    }
    let mut dominated: Vec<(bool, WhiteSamples)> = Vec::new();
    for (n, &sat) in SATURATED.iter().enumerate() {
        for _ in 0..SCENES / 4 {
            let mut surfaces = vec![(chart[sat], 0.8)];
            let k = 2 + rng.below(6);
            for _ in 0..k {
                surfaces.push((chart[rng.below(24)], 0.2 / k as f64));
            }
            dominated.push((n < FAR_FROM_LOCUS, render(&surfaces, D65, &mut rng)));
        }
    }
    Estimator::ALL
        .iter()
        .map(|&e| {
            let mut errs: Vec<f64> = Vec::new();
            let mut none = 0;
            for (s, truth) in &mixed {
                match s.estimate(e) {
                    Some(w) => errs.push(angular_error(w, *truth)),
                    None => {
                        // The eye keeps its white: D65 here.
                        none += 1;
                        errs.push(angular_error(D65, *truth));
                    }
                }
            }
            let dist = |far: bool| {
                let mut v: Vec<f64> = dominated
                    .iter()
                    .filter(|(f, _)| *f == far)
                    .map(|(_, s)| delta_uv_prime(s.estimate(e).unwrap_or(D65), D65))
                    .collect();
                v.sort_by(f64::total_cmp);
                v
            };
            let (dom, warm) = (dist(true), dist(false));
            errs.sort_by(f64::total_cmp);
            let q = |v: &[f64], f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
            EstimatorErrors {
                estimator: e,
                median: q(&errs, 0.5),
                mean: errs.iter().sum::<f64>() / errs.len() as f64,
                p95: q(&errs, 0.95),
                max: q(&errs, 1.0),
                none,
                dominated_median: q(&dom, 0.5),
                dominated_max: q(&dom, 1.0),
                warm_median: q(&warm, 0.5),
                warm_max: q(&warm, 1.0),
            }
        })
        .collect()
}

/// The errors of assuming D65 whatever the scene (the paper's mode).
pub fn assume_d65_median() -> f64 {
    let mut e: Vec<f64> = illuminants()
        .iter()
        .map(|(_, w)| angular_error(D65, *w))
        .collect();
    e.sort_by(f64::total_cmp);
    e[e.len() / 2]
}

/// The table as markdown.
pub fn markdown(rows: &[EstimatorErrors]) -> String {
    let mut s = format!(
        "{} mixed scenes ({} illuminants × {SCENES}), {} dominated scenes; \
         assuming D65 everywhere: median {:.2}°\n\n\
         | estimator | median ° | mean ° | p95 ° | max ° | no estimate | dominated: median Δu′v′ | max | orange/yellow: median Δu′v′ | max |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        illuminants().len() * SCENES,
        illuminants().len(),
        SATURATED.len() * (SCENES / 4),
        assume_d65_median()
    );
    for r in rows {
        s += &format!(
            "| {} | {:.2} | {:.2} | {:.2} | {:.2} | {} | {:.4} | {:.4} | {:.4} | {:.4} |\n",
            r.estimator.name(),
            r.median,
            r.mean,
            r.p95,
            r.max,
            r.none,
            r.dominated_median,
            r.dominated_max,
            r.warm_median,
            r.warm_max
        );
    }
    s
}

//! The frame statistic that drives adaptation (MODEL_NOTES S3, ADDED; D2).
//!
//! `G = exp(mean ln L)` over the valid pixels: finite input and `L ≥ l_floor`
//! (black pixels are excluded, not offset). With no valid pixel, `G = l_floor`.
//!
//! The sums are accumulated in `f64` in a fixed order: each row is summed
//! left to right, and row sums are added in row order. Any parallel split by
//! whole rows therefore gives bit-identical results ([`RowSums`] can be
//! computed anywhere and [`FrameStatistic::from_rows`] combines them in order).

use super::ModelParams;
use super::input::{cone_luminance, is_finite_xyz, rod_luminance, sanitize_xyz};

/// Partial sums over some pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RowSums {
    pub ln_cone: f64,
    pub n_cone: u64,
    pub ln_rod: f64,
    pub n_rod: u64,
    /// Pixels with a NaN or ±Inf component (left out of both sums).
    pub nonfinite: u64,
}

impl RowSums {
    /// Adds one input pixel (raw XYZ in cd/m², before sanitising).
    #[inline]
    pub fn add_xyz(&mut self, xyz: [f64; 3], p: &ModelParams) {
        if !is_finite_xyz(xyz) {
            self.nonfinite += 1;
            return;
        }
        let s = sanitize_xyz(xyz, p);
        self.add_luminances(cone_luminance(s), rod_luminance(s), p);
    }

    /// Adds the cone and rod luminances of one finite, sanitised pixel.
    #[inline]
    pub fn add_luminances(&mut self, y: f64, y_rod: f64, p: &ModelParams) {
        if y >= p.l_floor {
            self.ln_cone += y.min(p.l_ceil).ln();
            self.n_cone += 1;
        }
        if y_rod >= p.l_floor {
            self.ln_rod += y_rod.min(p.l_ceil).ln();
            self.n_rod += 1;
        }
    }

    /// `self` followed by `other`, in that order.
    #[inline]
    pub fn then(self, other: RowSums) -> RowSums {
        RowSums {
            ln_cone: self.ln_cone + other.ln_cone,
            n_cone: self.n_cone + other.n_cone,
            ln_rod: self.ln_rod + other.ln_rod,
            n_rod: self.n_rod + other.n_rod,
            nonfinite: self.nonfinite + other.nonfinite,
        }
    }
}

/// The statistic of one frame: goal luminances for cones and rods.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameStatistic {
    /// G_cone = log-average of Y over valid pixels, cd/m².
    pub g_cone: f64,
    /// G_rod = log-average of Y' over valid pixels, cd/m².
    pub g_rod: f64,
    /// Pixels that entered each average.
    pub valid_cone: u64,
    pub valid_rod: u64,
    /// Pixels with a non-finite component (diagnostic; MODEL_NOTES S0).
    pub nonfinite: u64,
}

impl FrameStatistic {
    /// Combines per-row sums in row order (the fixed reduction order).
    pub fn from_rows<I: IntoIterator<Item = RowSums>>(rows: I, p: &ModelParams) -> Self {
        let total = rows.into_iter().fold(RowSums::default(), RowSums::then);
        Self::from_sums(total, p)
    }

    /// The statistic from totals.
    pub fn from_sums(s: RowSums, p: &ModelParams) -> Self {
        let avg = |sum: f64, n: u64| {
            if n == 0 {
                p.l_floor
            } else {
                (sum / n as f64).exp()
            }
        };
        FrameStatistic {
            g_cone: avg(s.ln_cone, s.n_cone),
            g_rod: avg(s.ln_rod, s.n_rod),
            valid_cone: s.n_cone,
            valid_rod: s.n_rod,
            nonfinite: s.nonfinite,
        }
    }

    /// A statistic for a frame whose goals are known (tests, the dark-room protocol).
    pub fn from_goals(g_cone: f64, g_rod: f64) -> Self {
        FrameStatistic {
            g_cone,
            g_rod,
            valid_cone: 1,
            valid_rod: 1,
            nonfinite: 0,
        }
    }
}

/// How many pixels the frame statistic samples (`model.stat_stride`):
/// one per N × N cell ([`cell_pixel`]), N fixed or chosen from the frame's
/// size (docs/MODEL.md, "The frame statistic, decimated").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatStride {
    /// Always N (1 = every pixel, the model's definition).
    Every(usize),
    /// The largest N whose cells number at least [`AUTO_STAT_SAMPLES`]
    /// (1 for smaller frames): the sampling error of a log-average
    /// depends on how many samples it takes, not on the frame's size, so
    /// a 1080p frame (N = 2) and a 2160p frame (N = 4) are sampled alike.
    Auto,
}

/// The samples [`StatStride::Auto`] keeps at least: 1080p gets N = 2
/// (518 400 cells), 2160p N = 4, 720p and smaller every pixel. About
/// 130 000 samples (1080p at N = 4, 2160p at N = 8) moved the state by
/// 0.1 % and one frame's ΔE₀₀ p99 past 1 (docs/MODEL.md).
pub const AUTO_STAT_SAMPLES: usize = 500_000;

/// The N × N cells of a `width × height` frame: the samples a statistic at
/// stride N takes (at most; a cell past the edge may give none).
pub fn cell_count(stride: usize, width: usize, height: usize) -> usize {
    let n = stride.max(1);
    width.div_ceil(n) * height.div_ceil(n)
}

impl StatStride {
    /// N for a `width × height` frame.
    pub fn for_size(self, width: usize, height: usize) -> usize {
        match self {
            StatStride::Every(n) => n.max(1),
            StatStride::Auto => {
                let mut n = 1;
                while n < 64 && cell_count(n + 1, width, height) >= AUTO_STAT_SAMPLES {
                    n += 1;
                }
                n
            }
        }
    }
}

/// The pixel that cell `(cx, cy)` contributes to a statistic sampled at
/// `stride` N ≥ 1, as offsets `(dx, dy)` inside the cell (docs/MODEL.md,
/// "The frame statistic, decimated"). The picture is cut into N × N cells
/// and each cell gives one pixel, the `k`-th of its N² in row order with
/// `k = (cx + N·cy) mod N²`. Along a cell row, any N² consecutive cells take
/// every position once, so stripes and checkers down to one pixel wide are
/// sampled in proportion; a regular grid (the same position in every cell)
/// would see only one phase of them. N = 1 is every pixel.
#[inline(always)]
pub fn cell_pixel(stride: usize, cx: usize, cy: usize) -> (usize, usize) {
    let k = (cx + stride * cy) % (stride * stride);
    (k % stride, k / stride)
}

/// The [`cell_pixel`] of cell `cx + 1` from that of cell `cx` (same row of
/// cells), without a division: the fast statistics step along a row with it.
#[inline(always)]
pub fn next_cell_pixel(stride: usize, (dx, dy): (usize, usize)) -> (usize, usize) {
    if dx + 1 < stride {
        (dx + 1, dy)
    } else {
        (0, if dy + 1 < stride { dy + 1 } else { 0 })
    }
}

/// The statistic of an image (row-major, `width` pixels per row) whose
/// pixels become XYZ through `to_xyz` (`None`: they are XYZ), in the fixed
/// reduction order. `stride` ≥ 1 samples one pixel per `stride` × `stride`
/// cell ([`cell_pixel`]; cells whose pixel falls outside the picture give
/// none); the sums of a row of cells count as one row.
pub fn frame_statistic(
    pixels: &[[f32; 3]],
    width: usize,
    to_xyz: Option<&crate::colour::Mat3>,
    stride: usize,
    p: &ModelParams,
) -> FrameStatistic {
    let stride = stride.max(1);
    let width = width.max(1);
    let height = pixels.len().div_ceil(width);
    let rows = (0..height.div_ceil(stride)).map(|cy| {
        let mut s = RowSums::default();
        for cx in 0..width.div_ceil(stride) {
            let (dx, dy) = cell_pixel(stride, cx, cy);
            let (x, y) = (cx * stride + dx, cy * stride + dy);
            if let (true, Some(px)) = (x < width, pixels.get(y * width + x)) {
                let v = px.map(f64::from);
                let xyz = match to_xyz {
                    Some(m) => crate::colour::mat3_vec(m, v),
                    None => v,
                };
                s.add_xyz(xyz, p);
            }
        }
        s
    });
    FrameStatistic::from_rows(rows, p)
}

/// [`frame_statistic`] for XYZ pixels.
pub fn frame_statistic_xyz(
    xyz: &[[f32; 3]],
    width: usize,
    stride: usize,
    p: &ModelParams,
) -> FrameStatistic {
    frame_statistic(xyz, width, None, stride, p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_average_of_known_values() {
        let p = ModelParams::default();
        // Neutral grey (rod ratio of a D65 grey is 0.8433…).
        let w = crate::colour::D65.to_xyz_unit_y();
        let px = |y: f32| [w[0] as f32 * y, y, w[2] as f32 * y];
        let img = vec![px(1.0), px(100.0), px(10.0), px(0.0)];
        let s = frame_statistic_xyz(&img, 2, 1, &p);
        assert!((s.g_cone - 10.0).abs() < 1e-5, "{s:?}");
        assert_eq!(s.valid_cone, 3, "the black pixel is excluded");
        assert!((s.g_rod / s.g_cone - 0.8433).abs() < 1e-3);
    }

    /// Oracle 14 (statistic part): all-zero, all-NaN, one valid pixel.
    #[test]
    fn degenerate_frames() {
        let p = ModelParams::default();
        let zero = vec![[0.0f32; 3]; 16];
        let s = frame_statistic_xyz(&zero, 4, 1, &p);
        assert_eq!((s.g_cone, s.g_rod, s.nonfinite), (1e-6, 1e-6, 0));
        let nan = vec![[f32::NAN; 3]; 16];
        let s = frame_statistic_xyz(&nan, 4, 1, &p);
        assert_eq!((s.g_cone, s.g_rod, s.nonfinite), (1e-6, 1e-6, 16));
        let mut one = vec![[0.0f32; 3]; 16];
        one[7] = [40.0, 42.0, 45.0];
        let s = frame_statistic_xyz(&one, 4, 1, &p);
        assert!((s.g_cone - 42.0).abs() < 1e-12);
        assert!((s.g_rod - rod_luminance([40.0, 42.0, 45.0])).abs() < 1e-12);
    }

    /// `auto` keeps at least AUTO_STAT_SAMPLES cells, with the largest N
    /// that does; a fixed N is kept as given.
    #[test]
    fn auto_stride_by_frame_size() {
        for ((w, h), n) in [
            ((1920, 1080), 2),
            ((3840, 2160), 4),
            ((7680, 4320), 8),
            ((1280, 720), 1),
            ((640, 360), 1),
            ((1, 1), 1),
            ((0, 0), 1),
            ((100_000, 100_000), 64),
        ] {
            let got = StatStride::Auto.for_size(w, h);
            assert_eq!(got, n, "{w}×{h}");
            let cells = |n: usize| cell_count(n, w, h);
            if n > 1 {
                assert!(cells(n) >= AUTO_STAT_SAMPLES, "{w}×{h}");
            }
            if n < 64 {
                assert!(cells(n + 1) < AUTO_STAT_SAMPLES, "{w}×{h}");
            }
        }
        assert_eq!(StatStride::Every(3).for_size(1920, 1080), 3);
        assert_eq!(StatStride::Every(0).for_size(1920, 1080), 1);
    }

    /// Decimated (stride 2 and 4), one-pixel stripes and checkers are
    /// sampled in proportion: the statistic equals the full one, where a
    /// regular grid would have seen only the bright or only the dark phase.
    #[test]
    fn decimated_statistic_sees_one_pixel_patterns_in_proportion() {
        let p = ModelParams::default();
        let w = crate::colour::D65.to_xyz_unit_y();
        let px = |y: f32| [w[0] as f32 * y, y, w[2] as f32 * y];
        let (width, height) = (64, 48);
        type Pattern = fn(usize, usize) -> bool;
        let patterns: [(&str, Pattern); 4] = [
            ("columns", |x, _| x % 2 == 0),
            ("rows", |_, y| y % 2 == 0),
            ("checker", |x, y| (x + y) % 2 == 0),
            ("two-pixel columns", |x, _| x / 2 % 2 == 0),
        ];
        for (name, bright) in patterns {
            let img: Vec<[f32; 3]> = (0..width * height)
                .map(|i| {
                    px(if bright(i % width, i / width) {
                        1000.0
                    } else {
                        0.1
                    })
                })
                .collect();
            let full = frame_statistic_xyz(&img, width, 1, &p);
            assert!((full.g_cone / 10.0 - 1.0).abs() < 1e-6, "{name}: {full:?}");
            for stride in [2, 4] {
                let d = frame_statistic_xyz(&img, width, stride, &p);
                assert_eq!(d.valid_cone as usize, width * height / (stride * stride));
                assert!(
                    (d.g_cone / full.g_cone - 1.0).abs() < 1e-12,
                    "{name}, stride {stride}: {d:?} vs {full:?}"
                );
            }
        }
    }

    /// Each cell's pixel lies inside it, N² consecutive cells of a cell
    /// row take all N² positions, and `next_cell_pixel` steps to the next cell.
    #[test]
    fn cell_pixels_cycle_through_the_cell() {
        for n in 1..=5 {
            for cy in 0..7 {
                for cx0 in 0..9 {
                    let mut seen = vec![false; n * n];
                    for cx in cx0..cx0 + n * n {
                        let (dx, dy) = cell_pixel(n, cx, cy);
                        assert!(dx < n && dy < n);
                        seen[dy * n + dx] = true;
                    }
                    assert!(seen.iter().all(|&s| s), "n {n}, cy {cy}, cx0 {cx0}");
                    assert_eq!(
                        next_cell_pixel(n, cell_pixel(n, cx0, cy)),
                        cell_pixel(n, cx0 + 1, cy),
                        "n {n}, cy {cy}, cx0 {cx0}"
                    );
                }
            }
        }
    }

    #[test]
    fn row_split_is_order_fixed() {
        let p = ModelParams::default();
        let img: Vec<[f32; 3]> = (0..997)
            .map(|i| {
                let y = 1.0 + (i as f32 * 0.37).sin().abs() * 1000.0;
                [y * 0.95, y, y * 1.09]
            })
            .collect();
        let a = frame_statistic_xyz(&img, 37, 1, &p);
        // Sum rows in separate "threads" and combine in row order.
        let rows: Vec<RowSums> = img
            .chunks(37)
            .map(|r| {
                let mut s = RowSums::default();
                r.iter().for_each(|px| s.add_xyz(px.map(f64::from), &p));
                s
            })
            .collect();
        let b = FrameStatistic::from_rows(rows, &p);
        assert_eq!(a.g_cone.to_bits(), b.g_cone.to_bits());
        assert_eq!(a.g_rod.to_bits(), b.g_rod.to_bits());
    }
}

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

/// The statistic of an image (row-major, `width` pixels per row) whose
/// pixels become XYZ through `to_xyz` (`None`: they are XYZ), in the fixed
/// reduction order. `stride` ≥ 1 samples every `stride`-th pixel of every
/// `stride`-th row (1 in tests).
pub fn frame_statistic(
    pixels: &[[f32; 3]],
    width: usize,
    to_xyz: Option<&crate::colour::Mat3>,
    stride: usize,
    p: &ModelParams,
) -> FrameStatistic {
    let stride = stride.max(1);
    let width = width.max(1);
    let rows = pixels
        .chunks(width)
        .step_by(stride)
        .map(|row| row_sums(row, to_xyz, stride, p));
    FrameStatistic::from_rows(rows, p)
}

/// The sums of one row (every `stride`-th pixel).
#[inline]
pub fn row_sums(
    row: &[[f32; 3]],
    to_xyz: Option<&crate::colour::Mat3>,
    stride: usize,
    p: &ModelParams,
) -> RowSums {
    let mut s = RowSums::default();
    for px in row.iter().step_by(stride.max(1)) {
        let v = px.map(f64::from);
        let xyz = match to_xyz {
            Some(m) => crate::colour::mat3_vec(m, v),
            None => v,
        };
        s.add_xyz(xyz, p);
    }
    s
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

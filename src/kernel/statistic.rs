//! The frame statistic (MODEL_NOTES S3) of a linear frame, fast (issue 13):
//! the same sums as [`crate::model::statistic::frame_statistic`] in the same
//! fixed order of rows, but each row in blocks of [`LANES`] pixels with an
//! `f32` matrix, the `f32` S0 guards and the `f32` log2 of
//! [`super::approx`], summed in [`LANES`] `f32` lane sums added in `f64` at the
//! row's end (as [`super::yuv::fast_statistic_yuv`] does for planes).
//!
//! **Difference**: not bit-identical to the reference; |G_fast/G_ref − 1| ≤
//! 10⁻⁴ (tested on hard pixels, strides 1–4), and a pixel within that
//! margin of the validity floor (10⁻⁶ cd/m²) can fall on the other side of
//! it. Non-finite pixels are counted and left out exactly as the reference
//! does. Any split of the frame by rows gives the same bits.

// Lane loops index several arrays in lock step on purpose (they vectorise).
#![allow(clippy::needless_range_loop)]

use super::approx::log2_pos;
use super::fast::LANES;
use crate::colour::Mat3;
use crate::model::ModelParams;
use crate::model::input::ROD_FROM_XYZ;
use crate::model::statistic::{FrameStatistic, RowSums, cell_pixel, next_cell_pixel};

/// Per-lane `f32` sums of one row's logs and counts (|ln| ≤ 27 over ≤ a
/// few hundred blocks: relative rounding ≤ 10⁻⁶), added lane by lane in
/// `f64` at the row's end: a fixed order, no serial `f64` chain. Shared by
/// the fast statistics of linear frames and of Y'CbCr planes.
#[derive(Default)]
pub(crate) struct LaneSums {
    acc_a: [f32; LANES],
    acc_b: [f32; LANES],
    cnt_a: [u32; LANES],
    cnt_b: [u32; LANES],
}

impl LaneSums {
    /// Adds `log2` of the cone (`a`) and rod (`b`) luminances of the lanes
    /// marked valid (branch-free, so that it vectorises).
    #[inline(always)]
    pub(crate) fn add(
        &mut self,
        a: &[f32; LANES],
        b: &[f32; LANES],
        va: &[bool; LANES],
        vb: &[bool; LANES],
    ) {
        for i in 0..LANES {
            // The lanes summed are ≥ the floor (positive, normal, finite);
            // the others' logs are discarded, so no special-value selects.
            let la = log2_pos(a[i]);
            let lb = log2_pos(b[i]);
            self.acc_a[i] += if va[i] { la } else { 0.0 };
            self.acc_b[i] += if vb[i] { lb } else { 0.0 };
            self.cnt_a[i] += va[i] as u32;
            self.cnt_b[i] += vb[i] as u32;
        }
    }

    /// The row's sums (natural logs), with `nonfinite` pixels.
    #[inline(always)]
    pub(crate) fn row(&self, nonfinite: u64) -> RowSums {
        let ln2 = std::f64::consts::LN_2;
        let lc: f64 = self.acc_a.iter().map(|&v| v as f64).sum();
        let lr: f64 = self.acc_b.iter().map(|&v| v as f64).sum();
        RowSums {
            ln_cone: lc * ln2,
            n_cone: self.cnt_a.iter().map(|&v| v as u64).sum(),
            ln_rod: lr * ln2,
            n_rod: self.cnt_b.iter().map(|&v| v as u64).sum(),
            nonfinite,
        }
    }
}

/// The statistic of `pixels` (row-major, `width` per row) whose values
/// become XYZ through `to_xyz` (`None`: they are XYZ); one pixel per
/// `stride` × `stride` cell, the pixels the reference samples
/// ([`cell_pixel`]).
pub fn fast_statistic_linear(
    pixels: &[[f32; 3]],
    width: usize,
    to_xyz: Option<&Mat3>,
    stride: usize,
    p: &ModelParams,
) -> FrameStatistic {
    let m = to_xyz.copied().unwrap_or(crate::colour::matrix::IDENTITY);
    let m: [[f32; 3]; 3] = m.map(|r| r.map(|v| v as f32));
    match super::fast::isa() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `isa()` reported AVX2 and FMA (or more) on this CPU.
        super::fast::Isa::Avx2 => unsafe { linear_avx2(pixels, width, &m, stride, p) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `isa()` reported every feature `linear_avx512` is compiled for.
        super::fast::Isa::Avx512 => unsafe { linear_avx512(pixels, width, &m, stride, p) },
        _ => linear_generic(pixels, width, &m, stride, p),
    }
}

#[inline(always)]
fn linear_generic(
    pixels: &[[f32; 3]],
    width: usize,
    m: &[[f32; 3]; 3],
    stride: usize,
    p: &ModelParams,
) -> FrameStatistic {
    let (stride, width) = (stride.max(1), width.max(1));
    let (floor, ceil) = (p.l_floor as f32, p.l_ceil as f32);
    let rod = ROD_FROM_XYZ.map(|v| v as f32);
    let k = LinearConsts {
        m: *m,
        rod,
        floor,
        ceil,
    };
    let height = pixels.len().div_ceil(width);
    let mut rows = Vec::with_capacity(height.div_ceil(stride));
    // A plain loop (not an iterator consumed elsewhere), so that the body is
    // compiled with the caller's target features. One row of cells
    // (`cell_pixel`) at a time; with stride 1 a row of pixels.
    for cy in 0..height.div_ceil(stride) {
        let mut sums = LaneSums::default();
        let mut nonfinite = [0u32; LANES];
        let row = &pixels[cy * width..pixels.len().min((cy + 1) * width)];
        let n_row = if stride == 1 {
            row.len()
        } else {
            width.div_ceil(stride)
        };
        for j0 in (0..n_row).step_by(LANES) {
            let n = LANES.min(n_row - j0);
            if stride == 1 && n == LANES {
                // A whole block of the row, read in place (no copy).
                let px: &[[f32; 3]; LANES] = row[j0..j0 + LANES].try_into().expect("a whole block");
                k.add(px, &[true; LANES], &mut sums, &mut nonfinite);
                continue;
            }
            let mut px = [[0f32; 3]; LANES];
            let mut live = [false; LANES];
            if stride == 1 {
                px[..n].copy_from_slice(&row[j0..j0 + n]);
                for i in 0..LANES {
                    live[i] = i < n;
                }
            } else {
                // `cell_pixel` of the block's first cell, then stepped cell
                // by cell (no division per lane).
                let (mut dx, mut dy) = cell_pixel(stride, j0, cy);
                for i in 0..n {
                    let cx = j0 + i;
                    let (x, y) = (cx * stride + dx, cy * stride + dy);
                    (dx, dy) = next_cell_pixel(stride, (dx, dy));
                    if let (true, Some(v)) = (x < width, pixels.get(y * width + x)) {
                        (px[i], live[i]) = (*v, true);
                    }
                }
            }
            k.add(&px, &live, &mut sums, &mut nonfinite);
        }
        rows.push(sums.row(nonfinite.iter().map(|&v| v as u64).sum()));
    }
    FrameStatistic::from_rows(rows, p)
}

/// What the linear statistic needs per block of lanes.
struct LinearConsts {
    m: [[f32; 3]; 3],
    rod: [f32; 3],
    floor: f32,
    ceil: f32,
}

impl LinearConsts {
    /// Adds one block of pixels (`live`: the lanes that hold one) to the
    /// row's sums and non-finite counts.
    #[inline(always)]
    fn add(
        &self,
        px: &[[f32; 3]; LANES],
        live: &[bool; LANES],
        sums: &mut LaneSums,
        nonfinite: &mut [u32; LANES],
    ) {
        let LinearConsts {
            m,
            rod,
            floor,
            ceil,
        } = *self;
        let (mut ya, mut yb, mut fin) = ([0f32; LANES], [0f32; LANES], [false; LANES]);
        for i in 0..LANES {
            let c = px[i];
            fin[i] = c[0].is_finite() & c[1].is_finite() & c[2].is_finite();
            let c = if fin[i] { c } else { [0.0; 3] };
            // S0: negative components → 0, chromaticity-preserving
            // scale when one exceeds the ceiling.
            let xyz: [f32; 3] = std::array::from_fn(|r| {
                m[r][0]
                    .mul_add(c[0], m[r][1].mul_add(c[1], m[r][2] * c[2]))
                    .max(0.0)
            });
            let big = xyz[0].max(xyz[1]).max(xyz[2]);
            let s = if big > ceil { ceil / big } else { 1.0 };
            let (x, y, z) = (xyz[0] * s, xyz[1] * s, xyz[2] * s);
            ya[i] = y.min(ceil);
            yb[i] = rod[0]
                .mul_add(x, rod[1].mul_add(y, rod[2] * z))
                .max(0.0)
                .min(ceil);
        }
        let (mut va, mut vb) = ([false; LANES], [false; LANES]);
        for i in 0..LANES {
            va[i] = live[i] & fin[i] & (ya[i] >= floor);
            vb[i] = live[i] & fin[i] & (yb[i] >= floor);
            nonfinite[i] += (live[i] & !fin[i]) as u32;
        }
        sums.add(&ya, &yb, &va, &vb);
    }
}

macro_rules! statistic_isa_variant {
    ($name:ident, $feat:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $feat)]
        fn $name(
            pixels: &[[f32; 3]],
            width: usize,
            m: &[[f32; 3]; 3],
            stride: usize,
            p: &ModelParams,
        ) -> FrameStatistic {
            linear_generic(pixels, width, m, stride, p)
        }
    };
}

statistic_isa_variant!(linear_avx2, "avx2,fma");
statistic_isa_variant!(linear_avx512, "avx512f,avx512bw,avx512dq,avx512vl,avx2,fma");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::statistic::frame_statistic;

    /// Hard pixels: NaN, ±Inf, negative, zero, below the floor, above the
    /// ceiling, saturated primaries over 12 decades.
    fn hard_frame() -> (Vec<[f32; 3]>, usize) {
        let mut px = Vec::new();
        let specials = [
            [f32::NAN, 1.0, 1.0],
            [f32::INFINITY, 1.0, 1.0],
            [1.0, f32::NEG_INFINITY, 1.0],
            [-5.0, 2.0, 3.0],
            [0.0; 3],
            [1e-9, 1e-9, 1e-9],
            [5e8, 1e8, 1e3],
            [f32::MAX, 1.0, 1.0],
        ];
        px.extend_from_slice(&specials);
        for k in 0..997 {
            let l = 10f32.powf(-4.0 + 12.0 * k as f32 / 997.0);
            let c = match k % 4 {
                0 => [l, 0.0, 0.0],
                1 => [0.0, l, 0.0],
                2 => [0.0, 0.0, l],
                _ => [l, 0.9 * l, 0.7 * l],
            };
            px.push(c);
        }
        (px, 67)
    }

    #[test]
    fn matches_the_reference_on_hard_pixels() {
        let p = ModelParams::default();
        let (px, w) = hard_frame();
        let m = crate::colour::Primaries::BT2020.rgb_to_xyz();
        for stride in [1, 2, 3, 4] {
            for to_xyz in [None, Some(&m)] {
                let r = frame_statistic(&px, w, to_xyz, stride, &p);
                let f = fast_statistic_linear(&px, w, to_xyz, stride, &p);
                assert_eq!(f.nonfinite, r.nonfinite, "stride {stride}");
                assert!(f.valid_cone.abs_diff(r.valid_cone) <= 1, "{f:?} {r:?}");
                assert!(f.valid_rod.abs_diff(r.valid_rod) <= 1, "{f:?} {r:?}");
                assert!((f.g_cone / r.g_cone - 1.0).abs() < 1e-4, "{f:?} {r:?}");
                assert!((f.g_rod / r.g_rod - 1.0).abs() < 1e-4, "{f:?} {r:?}");
            }
        }
    }

    /// Oracle 14 (statistic part), as the reference: all-zero and all-NaN
    /// frames fall back to the floor.
    #[test]
    fn degenerate_frames() {
        let p = ModelParams::default();
        let s = fast_statistic_linear(&[[0.0f32; 3]; 40], 8, None, 1, &p);
        assert_eq!(
            (s.g_cone, s.g_rod, s.nonfinite, s.valid_cone),
            (1e-6, 1e-6, 0, 0)
        );
        let s = fast_statistic_linear(&[[f32::NAN; 3]; 40], 8, None, 1, &p);
        assert_eq!((s.g_cone, s.g_rod, s.nonfinite), (1e-6, 1e-6, 40));
    }
}

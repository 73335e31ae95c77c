//! Luminance/chroma (`Y`, `RY`, `BY`) to RGB, the way OpenEXR's
//! `RgbaInputFile` reads such files (its `RgbaYca` functions).
//!
//! OpenEXR's `RgbaOutputFile` can store an RGB image as luminance
//! `Y = yw · RGB` (weights `yw`: the Y row of the RGB → XYZ matrix of the
//! file's chromaticities, normalised to sum 1) and the chroma differences
//! `RY = (R − Y)/Y`, `BY = (B − Y)/Y`, sampled on every second pixel of every
//! second row (x and y sampling 2). Reading:
//! 1. The missing chroma samples are interpolated, first along the rows that
//!    have chroma (the odd columns), then down the columns (the odd rows),
//!    with OpenEXR's 27-tap interpolation filter: the 14 known neighbours at
//!    odd distances ±1, ±3, …, ±13, weighted [`TAPS`]. Beyond an edge the
//!    last sampled column or row repeats (OpenEXR pads the same way).
//! 2. `R = (RY + 1)·Y`, `B = (BY + 1)·Y`, `G = (Y − yw_R·R − yw_B·B)/yw_G`;
//!    where both chroma values are 0, `R = G = B = Y` exactly.
//! 3. A pixel much more saturated than its four diagonal neighbours (mean
//!    saturation `s̄`, saturation `1 − min/max`) is desaturated to
//!    `min(1, 1 − (1 − s̄)/4)` at the same luminance: interpolated chroma
//!    overshoots next to thin coloured lines (OpenEXR's `fixSaturation`).
//!
//! OpenEXR rounds each intermediate to half precision; this computes in
//! `f32`, so results agree with OpenEXR's to a few half-float ulps.
//! Full-resolution chroma (sampling 1) needs only step 2.

use super::decode::Plane;
use crate::colour::Mat3;

/// The interpolation filter's weights for the neighbours at distance 1, 3,
/// 5, …, 13 (each applied to both sides); they sum to ½ per side (to the
/// six digits OpenEXR gives them).
pub const TAPS: [f32; 7] = [
    0.627123, -0.186077, 0.087929, -0.043159, 0.019597, -0.007540, 0.002128,
];

/// The luminance weights of the RGB → XYZ matrix `to_xyz` (its Y row,
/// normalised to sum 1), or `None` when they cannot give G back.
pub(super) fn luminance_weights(to_xyz: &Mat3) -> Option<[f32; 3]> {
    let r = to_xyz[1];
    let sum = r[0] + r[1] + r[2];
    let w = r.map(|v| v / sum);
    (sum.abs() > 1e-12 && w[1].abs() > 1e-9 && w.iter().all(|v| v.is_finite()))
        .then(|| w.map(|v| v as f32))
}

#[inline]
fn yca_to_rgb(y: f32, c: [f32; 2], yw: [f32; 3]) -> [f32; 3] {
    if c[0] == 0.0 && c[1] == 0.0 {
        return [y; 3];
    }
    let r = (c[0] + 1.0) * y;
    let b = (c[1] + 1.0) * y;
    [r, (y - r * yw[0] - b * yw[2]) / yw[1], b]
}

#[inline]
fn saturation(p: [f32; 3]) -> f32 {
    let max = p[0].max(p[1]).max(p[2]);
    let min = p[0].min(p[1]).min(p[2]);
    if max > 0.0 { 1.0 - min / max } else { 0.0 }
}

fn desaturate(p: [f32; 3], f: f32, yw: [f32; 3]) -> [f32; 3] {
    let max = p[0].max(p[1]).max(p[2]);
    let mut out = p.map(|c| (max - (max - c) * f).max(0.0));
    let lum = |q: [f32; 3]| q[0] * yw[0] + q[1] * yw[1] + q[2] * yw[2];
    let (y_in, y_out) = (lum(p), lum(out));
    if y_out > 0.0 {
        out = out.map(|c| c * (y_in / y_out));
    }
    out
}

/// RGB from luminance and chroma planes (chroma at full or at half
/// resolution both ways), row-major `y.width × y.height`.
pub(super) fn to_rgb(
    y: &Plane,
    ry: &Plane,
    by: &Plane,
    yw: [f32; 3],
) -> Result<Vec<[f32; 3]>, String> {
    let (w, h) = (y.width, y.height);
    let dims = |p: &Plane| (p.width, p.height);
    if dims(ry) != dims(by) {
        return Err("RY and BY have different sizes".into());
    }
    if dims(ry) == (w, h) {
        return Ok((0..w * h)
            .map(|i| yca_to_rgb(y.data[i], [ry.data[i], by.data[i]], yw))
            .collect());
    }
    if w % 2 != 0 || h % 2 != 0 || dims(ry) != (w / 2, h / 2) || w == 0 || h == 0 {
        return Err(format!(
            "chroma of {}×{} for a {w}×{h} image (only full or half resolution both ways is read)",
            ry.width, ry.height
        ));
    }
    let (cw, ch) = (w / 2, h / 2);
    // 1a. Along the rows that have chroma.
    let mut rows = vec![[0.0f32; 2]; ch * w];
    for r in 0..ch {
        let at = |i: isize| {
            let i = i.clamp(0, cw as isize - 1) as usize + r * cw;
            [ry.data[i], by.data[i]]
        };
        let out = &mut rows[r * w..(r + 1) * w];
        for (x, o) in out.iter_mut().enumerate() {
            let i = (x / 2) as isize;
            *o = if x % 2 == 0 {
                at(i)
            } else {
                let mut s = [0.0f32; 2];
                for (k, t) in TAPS.iter().enumerate() {
                    let (a, b) = (at(i - k as isize), at(i + 1 + k as isize));
                    s[0] += t * (a[0] + b[0]);
                    s[1] += t * (a[1] + b[1]);
                }
                s
            };
        }
    }
    // Rows above and below the image repeat the first and the last row that
    // has chroma (OpenEXR reads row h − 2 for every row past the end).
    let clamp_row = |r: isize| -> usize {
        if r < 0 {
            0
        } else if r >= h as isize {
            h - 2
        } else {
            r as usize
        }
    };
    let chroma_row = |r: isize| &rows[clamp_row(r) / 2 * w..][..w];
    // 1b + 2: row r (−1 ≤ r ≤ h) in RGB, with each pixel's saturation.
    let rgb_row = |r: isize| -> (Vec<[f32; 3]>, Vec<f32>) {
        let lum = &y.data[clamp_row(r) * w..][..w];
        let px: Vec<[f32; 3]> = if r.rem_euclid(2) == 0 {
            let c = chroma_row(r);
            (0..w).map(|x| yca_to_rgb(lum[x], c[x], yw)).collect()
        } else {
            let mut c = vec![[0.0f32; 2]; w];
            for (k, t) in TAPS.iter().enumerate() {
                let d = 2 * k as isize + 1;
                let (a, b) = (chroma_row(r - d), chroma_row(r + d));
                for x in 0..w {
                    c[x][0] += t * (a[x][0] + b[x][0]);
                    c[x][1] += t * (a[x][1] + b[x][1]);
                }
            }
            (0..w).map(|x| yca_to_rgb(lum[x], c[x], yw)).collect()
        };
        let sat = px.iter().map(|&p| saturation(p)).collect();
        (px, sat)
    };
    // 3. Against the diagonal neighbours in the rows above and below.
    let mut out = Vec::with_capacity(w * h);
    let (mut above, mut here, mut below) = (rgb_row(-1), rgb_row(0), rgb_row(1));
    for r in 0..h {
        for x in 0..w {
            let (l, rr) = (x.saturating_sub(1), (x + 1).min(w - 1));
            let mean = (0.25 * (above.1[l] + above.1[rr] + below.1[l] + below.1[rr])).min(1.0);
            let (p, s) = (here.0[x], here.1[x]);
            let max = (1.0 - (1.0 - mean) * 0.25).min(1.0);
            out.push(if s > mean && s > max {
                desaturate(p, max / s, yw)
            } else {
                p
            });
        }
        if r + 1 < h {
            above = std::mem::replace(&mut here, std::mem::take(&mut below));
            below = rgb_row(r as isize + 2);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(width: usize, height: usize, f: impl Fn(usize, usize) -> f32) -> Plane {
        Plane {
            width,
            height,
            data: (0..width * height)
                .map(|i| f(i % width, i / width))
                .collect(),
        }
    }

    const YW: [f32; 3] = [0.2126, 0.7152, 0.0722];

    #[test]
    fn taps_sum_to_one_half_per_side() {
        let s: f32 = TAPS.iter().sum();
        assert!((s - 0.5).abs() < 2e-6, "{s}");
    }

    /// Constant chroma stays exactly itself everywhere (the taps sum to 1),
    /// and RGB comes back from it.
    #[test]
    fn constant_chroma_reconstructs_the_colour() {
        let rgb = [0.8f32, 0.3, 0.1];
        let yv = rgb[0] * YW[0] + rgb[1] * YW[1] + rgb[2] * YW[2];
        let (ryv, byv) = ((rgb[0] - yv) / yv, (rgb[2] - yv) / yv);
        let (w, h) = (34, 30);
        let out = to_rgb(
            &plane(w, h, |_, _| yv),
            &plane(w / 2, h / 2, |_, _| ryv),
            &plane(w / 2, h / 2, |_, _| byv),
            YW,
        )
        .unwrap();
        for p in out {
            for k in 0..3 {
                assert!((p[k] - rgb[k]).abs() < 2e-6, "{p:?}");
            }
        }
    }

    /// Zero chroma is grey exactly: R = G = B = Y.
    #[test]
    fn zero_chroma_is_exact_grey() {
        let out = to_rgb(
            &plane(4, 4, |x, y| (x + 4 * y) as f32 * 0.37),
            &plane(2, 2, |_, _| 0.0),
            &plane(2, 2, |_, _| 0.0),
            YW,
        )
        .unwrap();
        for (i, p) in out.iter().enumerate() {
            assert_eq!(*p, [i as f32 * 0.37; 3]);
        }
    }

    /// A linear ramp of chroma along x is interpolated to the midpoint at
    /// the odd columns away from the edges (the filter is exact on lines).
    #[test]
    fn odd_columns_interpolate_a_ramp() {
        let (w, h) = (64, 4);
        let ry = plane(w / 2, h / 2, |x, _| 0.01 * x as f32);
        let out = to_rgb(
            &plane(w, h, |_, _| 1.0),
            &ry,
            &plane(w / 2, h / 2, |_, _| 0.0),
            YW,
        )
        .unwrap();
        for x in [29usize, 31, 33] {
            let r = out[w + x][0] - 1.0; // R = (RY + 1)·Y with Y = 1
            let expect = 0.01 * x as f32 / 2.0;
            assert!((r - expect).abs() < 1e-5, "x {x}: {r} vs {expect}");
        }
    }

    #[test]
    fn sizes_that_are_not_half_or_full_are_refused() {
        let y = plane(6, 4, |_, _| 1.0);
        let c = plane(2, 2, |_, _| 0.0);
        assert!(to_rgb(&y, &c, &c, YW).is_err());
    }
}

//! Input conditioning and the receptor luminances (MODEL_NOTES S0–S2).

use super::ModelParams;

/// S0 (ADDED): makes an input XYZ safe for the model.
///
/// NaN → 0, negative → 0, +Inf → l_ceil; then, if any component exceeds
/// l_ceil, the whole triple is scaled by `l_ceil / max(X, Y, Z)`, so a finite
/// non-negative pixel keeps its chromaticity. (MODEL_NOTES scales only when
/// Y > l_ceil and clamps X and Z on their own; that changes the chromaticity,
/// and with it the rod ratio, of saturated pixels just below the ceiling and
/// breaks the monotonic tone curve of oracle 8. Deviation recorded in
/// docs/MODEL.md.) The NaN test comes first because `clamp` keeps NaN.
#[inline]
pub fn sanitize_xyz(xyz: [f64; 3], p: &ModelParams) -> [f64; 3] {
    let v = xyz.map(|c| {
        if c.is_nan() {
            0.0
        } else if c == f64::INFINITY {
            p.l_ceil
        } else {
            c.max(0.0)
        }
    });
    let m = v[0].max(v[1]).max(v[2]);
    if m > p.l_ceil {
        let s = p.l_ceil / m;
        v.map(|c| (c * s).min(p.l_ceil))
    } else {
        v
    }
}

/// True when every component is finite (the statistic skips the others).
#[inline]
pub fn is_finite_xyz(xyz: [f64; 3]) -> bool {
    xyz.iter().all(|c| c.is_finite())
}

/// Rod luminance regression coefficients of seed eq. 4 (Pattanaik et al. 1998).
pub const ROD_FROM_XYZ: [f64; 3] = [-0.702, 1.039, 0.433];

/// Seed eq. 3: the cone luminance is CIE Y.
#[inline]
pub fn cone_luminance(xyz: [f64; 3]) -> f64 {
    xyz[1]
}

/// Seed eq. 4 (KEPT, including "clip negative to zero"):
/// `Y' = max(0, −0.702·X + 1.039·Y + 0.433·Z)`.
#[inline]
pub fn rod_luminance(xyz: [f64; 3]) -> f64 {
    (ROD_FROM_XYZ[0] * xyz[0] + ROD_FROM_XYZ[1] * xyz[1] + ROD_FROM_XYZ[2] * xyz[2]).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::{D65, Primaries, mat3_vec};

    #[test]
    fn sanitize_handles_every_special_value() {
        let p = ModelParams::default();
        assert_eq!(sanitize_xyz([f64::NAN, 1.0, -2.0], &p), [0.0, 1.0, 0.0]);
        assert_eq!(
            sanitize_xyz([f64::INFINITY, f64::NEG_INFINITY, 5.0], &p),
            [1e8, 0.0, 5.0]
        );
        // Y above the ceiling scales the whole triple.
        let s = sanitize_xyz([2e8, 4e8, 1e8], &p);
        assert_eq!(s, [0.5e8, 1e8, 0.25e8]);
        // Any component above the ceiling scales the triple (chromaticity kept).
        let s = sanitize_xyz([3e8, 1.5e8, 0.3e8], &p);
        assert_eq!(s, [1e8, 0.5e8, 0.1e8]);
        assert_eq!(sanitize_xyz([1.0, 2.0, 3.0], &p), [1.0, 2.0, 3.0]);
    }

    #[test]
    fn rod_ratio_of_whites_and_red_primaries() {
        let w = D65.to_xyz_unit_y();
        assert!((rod_luminance(w) - 0.8433).abs() < 1e-4);
        // Saturated reds have a negative regression value (Y' of RGB (1, 0, 0),
        // MODEL_NOTES S2), clipped to zero.
        let red709 = mat3_vec(&Primaries::BT709.rgb_to_xyz(), [1.0, 0.0, 0.0]);
        let raw = ROD_FROM_XYZ
            .iter()
            .zip(red709)
            .map(|(a, b)| a * b)
            .sum::<f64>();
        assert!((raw - -0.0602).abs() < 1e-3, "{raw}");
        assert_eq!(rod_luminance(red709), 0.0);
        let red2020 = mat3_vec(&Primaries::BT2020.rgb_to_xyz(), [1.0, 0.0, 0.0]);
        let raw = ROD_FROM_XYZ
            .iter()
            .zip(red2020)
            .map(|(a, b)| a * b)
            .sum::<f64>();
        assert!((raw - -0.1742).abs() < 1e-3, "{raw}");
    }
}

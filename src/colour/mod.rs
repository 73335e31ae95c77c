//! Colour science that is not the eye model: primaries and RGB↔XYZ matrices,
//! transfer functions (sRGB, BT.1886, BT.709, PQ, HLG), and the gamut mapping
//! of the display output (MODEL_NOTES S20–S22).
//!
//! Everything here is pure `f64` math; the fast kernels have their own `f32`
//! versions and are tested against these.

pub mod gamut;
pub mod matrix;
pub mod transfer;
pub mod ycbcr;

pub use matrix::{Mat3, mat3_inverse, mat3_mul, mat3_vec};

/// CIE 1931 xy chromaticity coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Xy {
    pub x: f64,
    pub y: f64,
}

impl Xy {
    pub const fn new(x: f64, y: f64) -> Self {
        Xy { x, y }
    }

    /// XYZ of this chromaticity with `Y = 1`.
    pub fn to_xyz_unit_y(self) -> [f64; 3] {
        [self.x / self.y, 1.0, (1.0 - self.x - self.y) / self.y]
    }
}

/// D65 white, as used by BT.709, sRGB, BT.2020 and P3-D65 (x 0.3127, y 0.3290).
pub const D65: Xy = Xy::new(0.3127, 0.3290);

/// The chromaticities of an RGB colour space's primaries and white.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Primaries {
    pub red: Xy,
    pub green: Xy,
    pub blue: Xy,
    pub white: Xy,
}

impl Primaries {
    /// ITU-R BT.709 / sRGB.
    pub const BT709: Primaries = Primaries {
        red: Xy::new(0.640, 0.330),
        green: Xy::new(0.300, 0.600),
        blue: Xy::new(0.150, 0.060),
        white: D65,
    };
    /// ITU-R BT.2020 / BT.2100.
    pub const BT2020: Primaries = Primaries {
        red: Xy::new(0.708, 0.292),
        green: Xy::new(0.170, 0.797),
        blue: Xy::new(0.131, 0.046),
        white: D65,
    };
    /// Display P3 (SMPTE EG 432-1, D65 white).
    pub const P3_D65: Primaries = Primaries {
        red: Xy::new(0.680, 0.320),
        green: Xy::new(0.265, 0.690),
        blue: Xy::new(0.150, 0.060),
        white: D65,
    };

    /// The matrix from linear RGB in these primaries to CIE XYZ, normalised
    /// so that RGB (1, 1, 1) maps to the white with `Y = 1`.
    pub fn rgb_to_xyz(&self) -> Mat3 {
        let col = |c: Xy| c.to_xyz_unit_y();
        let (r, g, b) = (col(self.red), col(self.green), col(self.blue));
        let m = [[r[0], g[0], b[0]], [r[1], g[1], b[1]], [r[2], g[2], b[2]]];
        let w = self.white.to_xyz_unit_y();
        // Solve m·s = w for the per-primary scales s. The three chromaticities
        // of real primaries are never collinear, so m is invertible.
        let s = mat3_vec(&mat3_inverse(&m).unwrap_or(matrix::IDENTITY), w);
        [
            [m[0][0] * s[0], m[0][1] * s[1], m[0][2] * s[2]],
            [m[1][0] * s[0], m[1][1] * s[1], m[1][2] * s[2]],
            [m[2][0] * s[0], m[2][1] * s[1], m[2][2] * s[2]],
        ]
    }

    /// The matrix from CIE XYZ to linear RGB in these primaries.
    pub fn xyz_to_rgb(&self) -> Mat3 {
        mat3_inverse(&self.rgb_to_xyz()).unwrap_or(matrix::IDENTITY)
    }

    /// True when the primaries and white are the same as `other`'s to 1e-4 in xy
    /// (file headers often round the standard values).
    pub fn approx_eq(&self, other: &Primaries) -> bool {
        let c = |a: Xy, b: Xy| (a.x - b.x).abs() < 1e-4 && (a.y - b.y).abs() < 1e-4;
        c(self.red, other.red)
            && c(self.green, other.green)
            && c(self.blue, other.blue)
            && c(self.white, other.white)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Mat3, b: &Mat3, tol: f64) -> bool {
        (0..3).all(|i| (0..3).all(|j| (a[i][j] - b[i][j]).abs() <= tol))
    }

    /// MODEL_NOTES §6 and S20 print these to 7 digits.
    #[test]
    fn bt709_matrices_match_model_notes() {
        let m = Primaries::BT709.rgb_to_xyz();
        let expect = [
            [0.4123908, 0.3575843, 0.1804808],
            [0.2126390, 0.7151687, 0.0721923],
            [0.0193308, 0.1191948, 0.9505322],
        ];
        assert!(close(&m, &expect, 6e-8), "{m:?}");
        let inv = Primaries::BT709.xyz_to_rgb();
        let expect_inv = [
            [3.2409699, -1.5373832, -0.4986108],
            [-0.9692436, 1.8759675, 0.0415551],
            [0.0556301, -0.2039770, 1.0569715],
        ];
        assert!(close(&inv, &expect_inv, 6e-8), "{inv:?}");
    }

    #[test]
    fn bt2020_matrix_matches_model_notes() {
        let m = Primaries::BT2020.rgb_to_xyz();
        let expect = [
            [0.6369580, 0.1446169, 0.1688810],
            [0.2627002, 0.6779981, 0.0593017],
            [0.0, 0.0280727, 1.0609851],
        ];
        assert!(close(&m, &expect, 6e-8), "{m:?}");
    }

    #[test]
    fn d65_white_xyz() {
        let w = D65.to_xyz_unit_y();
        assert!((w[0] - 0.9504559).abs() < 1e-7 && (w[2] - 1.0890578).abs() < 1e-7);
        // RGB white maps to the white point for every space.
        for p in [Primaries::BT709, Primaries::BT2020, Primaries::P3_D65] {
            let x = mat3_vec(&p.rgb_to_xyz(), [1.0, 1.0, 1.0]);
            for k in 0..3 {
                assert!((x[k] - w[k]).abs() < 1e-12);
            }
        }
    }
}

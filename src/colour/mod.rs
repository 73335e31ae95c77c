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

    /// ACES2065-1 (SMPTE ST 2065-1, "AP0"): imaginary green and blue
    /// primaries (green y = 1, blue y < 0) that enclose the spectral locus;
    /// ACES white (x 0.32168, y 0.33767, near D60).
    pub const ACES_AP0: Primaries = Primaries {
        red: Xy::new(0.7347, 0.2653),
        green: Xy::new(0.0, 1.0),
        blue: Xy::new(0.0001, -0.0770),
        white: Xy::new(0.32168, 0.33767),
    };
    /// ACEScg (SMPTE S-2014-004, "AP1"), ACES white.
    pub const ACES_AP1: Primaries = Primaries {
        red: Xy::new(0.713, 0.293),
        green: Xy::new(0.165, 0.830),
        blue: Xy::new(0.128, 0.044),
        white: Xy::new(0.32168, 0.33767),
    };
    /// The OpenEXR convention for pixels that are CIE XYZ: red (1, 0),
    /// green (0, 1), blue (0, 0), so that R, G, B are X, Y, Z; equal-energy
    /// white (⅓, ⅓), which then maps RGB (1, 1, 1) to XYZ (1, 1, 1).
    pub const XYZ: Primaries = Primaries {
        red: Xy::new(1.0, 0.0),
        green: Xy::new(0.0, 1.0),
        blue: Xy::new(0.0, 0.0),
        white: Xy::new(1.0 / 3.0, 1.0 / 3.0),
    };

    /// The matrix from linear RGB in these primaries to CIE XYZ, normalised
    /// so that RGB (1, 1, 1) maps to the white with `Y = 1`.
    ///
    /// Each column is a primary's `(x, y, 1 − x − y)` times a scale chosen so
    /// that the columns add up to the white, so no primary's `y` is divided
    /// by: imaginary primaries with `y ≤ 0` (ACES AP0's blue, the XYZ
    /// convention's red and blue) work like real ones. Only the white needs
    /// `y > 0`. Primaries whose chromaticities are collinear have no such
    /// matrix (see [`try_rgb_to_xyz`](Self::try_rgb_to_xyz)); for them this
    /// returns the unscaled chromaticity columns, which are not a colour
    /// space's matrix (readers reject such primaries first).
    pub fn rgb_to_xyz(&self) -> Mat3 {
        self.try_rgb_to_xyz()
            .unwrap_or_else(|| self.columns_scaled_by([1.0; 3]))
    }

    /// [`rgb_to_xyz`](Self::rgb_to_xyz), or `None` when it does not exist as
    /// a finite, invertible matrix (collinear primaries, a white with
    /// `y ≤ 0`, a white on the edge of the primaries' triangle, non-finite
    /// coordinates).
    pub fn try_rgb_to_xyz(&self) -> Option<Mat3> {
        let m = self.columns_scaled_by([1.0; 3]);
        if !(self.white.y > 0.0) {
            return None;
        }
        // det(m) is twice the signed area of the primaries' triangle in xy:
        // 0 when they are collinear, about 0.11 for BT.709. Below 1e-6 (a
        // triangle of sides about 1e-3) they are collinear but for the
        // rounding of the 32-bit floats that files store them in.
        let inv = mat3_inverse(&m)?;
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        if !(det.abs() > 1e-6) {
            return None;
        }
        // Solve m·s = w for the per-primary scales s.
        let s = mat3_vec(&inv, self.white.to_xyz_unit_y());
        if s.iter().any(|v| !(v.abs() > 1e-9 && v.is_finite())) {
            return None;
        }
        let out = self.columns_scaled_by(s);
        let ok = out.iter().flatten().all(|v| v.is_finite())
            && mat3_inverse(&out).is_some_and(|i| i.iter().flatten().all(|v| v.is_finite()));
        ok.then_some(out)
    }

    /// The matrix whose column k is primary k's `(x, y, 1 − x − y)` times `s[k]`.
    fn columns_scaled_by(&self, s: [f64; 3]) -> Mat3 {
        let col = |c: Xy| [c.x, c.y, 1.0 - c.x - c.y];
        let (r, g, b) = (col(self.red), col(self.green), col(self.blue));
        [
            [r[0] * s[0], g[0] * s[1], b[0] * s[2]],
            [r[1] * s[0], g[1] * s[1], b[1] * s[2]],
            [r[2] * s[0], g[2] * s[1], b[2] * s[2]],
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

    /// SMPTE ST 2065-1 (ACES2065-1) publishes the AP0 → XYZ matrix to 10
    /// digits; AP0's blue has y < 0 and its green y = 1.
    #[test]
    fn aces_ap0_matrix_matches_st_2065_1() {
        let m = Primaries::ACES_AP0.rgb_to_xyz();
        let expect = [
            [0.9525523959, 0.0000000000, 0.0000936786],
            [0.3439664498, 0.7281660966, -0.0721325464],
            [0.0000000000, 0.0000000000, 1.0088251844],
        ];
        assert!(close(&m, &expect, 1e-9), "{m:?}");
        assert_eq!(Primaries::ACES_AP0.try_rgb_to_xyz(), Some(m));
    }

    /// The ACEScg (AP1) matrix of the ACES documentation (S-2014-004).
    #[test]
    fn aces_ap1_matrix_matches_s_2014_004() {
        let m = Primaries::ACES_AP1.rgb_to_xyz();
        let expect = [
            [0.6624541811, 0.1340042065, 0.1561876870],
            [0.2722287168, 0.6740817658, 0.0536895174],
            [-0.0055746495, 0.0040607335, 1.0103391003],
        ];
        assert!(close(&m, &expect, 1e-9), "{m:?}");
    }

    /// The XYZ convention (red (1,0), green (0,1), blue (0,0), white E)
    /// has two primaries with y = 0 and gives the identity.
    #[test]
    fn xyz_convention_gives_the_identity() {
        let m = Primaries::XYZ.try_rgb_to_xyz().unwrap();
        assert!(close(&m, &matrix::IDENTITY, 1e-15), "{m:?}");
    }

    #[test]
    fn no_matrix_for_collinear_primaries_or_an_unreal_white() {
        let line = Primaries {
            red: Xy::new(0.6, 0.3),
            green: Xy::new(0.4, 0.4),
            blue: Xy::new(0.2, 0.5),
            white: D65,
        };
        assert_eq!(line.try_rgb_to_xyz(), None);
        for white in [
            Xy::new(0.3, 0.0),
            Xy::new(0.3, -0.1),
            Xy::new(f64::NAN, 0.3),
        ] {
            let p = Primaries {
                white,
                ..Primaries::BT709
            };
            assert_eq!(p.try_rgb_to_xyz(), None, "{white:?}");
        }
        // A white on an edge of the triangle gives a zero scale: singular.
        let p = Primaries {
            white: Xy::new(0.47, 0.3),
            ..Primaries::BT709
        };
        assert!(p.try_rgb_to_xyz().is_some());
        let edge = Primaries {
            white: Xy::new(0.47, 0.465),
            ..Primaries::BT709
        };
        assert_eq!(edge.try_rgb_to_xyz(), None);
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

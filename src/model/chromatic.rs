//! von Kries chromatic adaptation (MODEL_NOTES S19; seed eqs. 35, 36; D13).

use crate::colour::{Mat3, Xy, mat3_inverse, mat3_mul, mat3_vec};

/// The Hunt–Pointer–Estévez matrix, D65-normalised, to the 5 digits of
/// colour-science `CAT_VON_KRIES` (rounds to the seed's eq. 35).
pub const HPE_D65: Mat3 = [
    [0.40024, 0.70760, -0.08081],
    [-0.22630, 1.16532, 0.04570],
    [0.00000, 0.00000, 0.91822],
];

/// Seed eq. 36: `XYZ₂ = M⁻¹ · diag(LMS_w2 / LMS_w1) · M · XYZ₁`, as one matrix.
/// Index 1 is the scene, 2 the display; both whites normalised to `Y = 1` so
/// the white's luminance is preserved. Returns `None` when the whites are
/// bit-identical (the transform is then exactly the identity and is skipped).
/// The seed's "normalise to [0, 1] … denormalise" does not change a linear map
/// and is dropped.
pub fn von_kries_matrix(scene_white: Xy, display_white: Xy) -> Option<Mat3> {
    if scene_white == display_white {
        return None;
    }
    let m_inv = mat3_inverse(&HPE_D65)?;
    let lms1 = mat3_vec(&HPE_D65, scene_white.to_xyz_unit_y());
    let lms2 = mat3_vec(&HPE_D65, display_white.to_xyz_unit_y());
    let d = [
        [lms2[0] / lms1[0], 0.0, 0.0],
        [0.0, lms2[1] / lms1[1], 0.0],
        [0.0, 0.0, lms2[2] / lms1[2]],
    ];
    Some(mat3_mul(&m_inv, &mat3_mul(&d, &HPE_D65)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::D65;

    #[test]
    fn hpe_inverse_and_d65_lms() {
        let inv = mat3_inverse(&HPE_D65).unwrap();
        let expect = [
            [1.8599364, -1.1293816, 0.2198974],
            [0.3611914, 0.6388125, -0.0000064],
            [0.0, 0.0, 1.0890636],
        ];
        for i in 0..3 {
            for j in 0..3 {
                assert!((inv[i][j] - expect[i][j]).abs() < 1e-7, "{inv:?}");
            }
        }
        let lms = mat3_vec(&HPE_D65, D65.to_xyz_unit_y());
        assert!((lms[0] - 1.0000037).abs() < 1e-7);
        assert!((lms[1] - 1.0000018).abs() < 1e-7);
        assert!((lms[2] - 0.9999946).abs() < 1e-7);
    }

    #[test]
    fn equal_whites_skip_and_white_maps_to_white() {
        assert!(von_kries_matrix(D65, D65).is_none());
        let illum_a = Xy::new(0.44757, 0.40745);
        let m = von_kries_matrix(illum_a, D65).unwrap();
        let out = mat3_vec(&m, illum_a.to_xyz_unit_y());
        let w = D65.to_xyz_unit_y();
        for k in 0..3 {
            assert!((out[k] - w[k]).abs() < 1e-12, "{out:?}");
        }
    }
}

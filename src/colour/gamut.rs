//! Luminance-preserving gamut mapping into the display cube (MODEL_NOTES S21,
//! ADDED: the paper claims "a new technique of gamut mapping" but describes none).

/// BT.709 luminance weights (the Y row of the BT.709 RGB → XYZ matrix).
pub const BT709_Y: [f64; 3] = [0.2126390, 0.7151687, 0.0721923];

/// Maps linear display RGB (1.0 = display peak) into [0, 1]³ by desaturating
/// toward the grey of the same luminance `Y_r = w·RGB`, keeping hue in linear
/// RGB. Luminance above the peak clips to white, at or below zero to black.
/// Colours already inside the cube are returned unchanged. `weights` is the
/// Y row of the display's RGB → XYZ matrix.
#[inline]
pub fn desaturate_into_gamut(rgb: [f64; 3], weights: [f64; 3]) -> [f64; 3] {
    if rgb.iter().all(|c| (0.0..=1.0).contains(c)) {
        return rgb;
    }
    let y = weights[0] * rgb[0] + weights[1] * rgb[1] + weights[2] * rgb[2];
    // `!(y > 0)` also sends a NaN luminance to black.
    if y >= 1.0 {
        return [1.0; 3];
    }
    if y.is_nan() || y <= 0.0 {
        return [0.0; 3];
    }
    let mut t: f64 = 1.0;
    for &c in &rgb {
        if c > 1.0 {
            t = t.min((1.0 - y) / (c - y));
        } else if c < 0.0 {
            t = t.min(y / (y - c));
        }
    }
    let mut out = [0.0; 3];
    for k in 0..3 {
        // The clamp only removes rounding residue of the order of 1 ulp.
        out[k] = (y + t * (rgb[k] - y)).clamp(0.0, 1.0);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lum(c: [f64; 3]) -> f64 {
        BT709_Y[0] * c[0] + BT709_Y[1] * c[1] + BT709_Y[2] * c[2]
    }

    #[test]
    fn in_gamut_is_untouched() {
        let c = [0.2, 0.5, 0.9];
        assert_eq!(desaturate_into_gamut(c, BT709_Y), c);
    }

    #[test]
    fn out_of_gamut_keeps_luminance_and_lands_on_the_boundary() {
        for c in [
            [1.4, 0.3, 0.1],
            [-0.2, 0.6, 0.4],
            [0.1, 1.2, -0.05],
            [2.0, 0.0, 0.0],
        ] {
            let y = lum(c);
            assert!(y > 0.0 && y < 1.0);
            let m = desaturate_into_gamut(c, BT709_Y);
            assert!((lum(m) - y).abs() < 1e-12, "{c:?} -> {m:?}");
            assert!(m.iter().all(|v| (0.0..=1.0).contains(v)));
            // At least one channel touches the boundary.
            assert!(m.iter().any(|v| *v < 1e-12 || *v > 1.0 - 1e-12), "{m:?}");
        }
        assert_eq!(desaturate_into_gamut([3.0, 3.0, 0.5], BT709_Y), [1.0; 3]);
        assert_eq!(desaturate_into_gamut([-1.0, 0.1, 0.0], BT709_Y), [0.0; 3]);
        assert_eq!(
            desaturate_into_gamut([f64::NAN, 0.1, 0.0], BT709_Y),
            [0.0; 3]
        );
    }
}

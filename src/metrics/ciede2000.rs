//! CIEDE2000 colour difference (CIE 142-2001), implemented from the formula as
//! written out in G. Sharma, W. Wu, E. N. Dalal, "The CIEDE2000 Color-Difference
//! Formula: Implementation Notes, Supplementary Test Data, and Mathematical
//! Observations", Color Res. Appl. 30(1), 2005, eqs. (1)–(22), with
//! k_L = k_C = k_H = 1. Tested against the paper's 34 pairs in `tests/metrics.rs`.

/// CIELAB (L*, a*, b*).
pub type Lab = [f64; 3];

/// ΔE₀₀ between two CIELAB colours (Sharma et al. 2005, eqs. 1–22).
///
/// The notes' conventions are followed exactly: the hue angle of a neutral
/// colour (a′ = b = 0) is 0 (eq. 7), Δh′ is 0 when either chroma is 0
/// (eq. 10), and the mean hue h̄′ is the plain sum when either chroma is 0
/// (eq. 14). Never panics; any finite input gives a finite result.
pub fn ciede2000(lab1: Lab, lab2: Lab) -> f64 {
    let deg = |r: f64| r.to_degrees();
    let rad = |d: f64| d.to_radians();
    let [l1, a1, b1] = lab1;
    let [l2, a2, b2] = lab2;
    // eqs. 2–3
    let c1 = a1.hypot(b1);
    let c2 = a2.hypot(b2);
    let c_bar = 0.5 * (c1 + c2);
    let c7 = c_bar.powi(7);
    let g = 0.5 * (1.0 - (c7 / (c7 + 25f64.powi(7))).sqrt());
    // eqs. 4–7
    let a1p = (1.0 + g) * a1;
    let a2p = (1.0 + g) * a2;
    let c1p = a1p.hypot(b1);
    let c2p = a2p.hypot(b2);
    let hue = |b: f64, ap: f64| {
        if b == 0.0 && ap == 0.0 {
            0.0
        } else {
            let h = deg(b.atan2(ap));
            if h < 0.0 { h + 360.0 } else { h }
        }
    };
    let h1p = hue(b1, a1p);
    let h2p = hue(b2, a2p);
    // eqs. 8–11
    let dlp = l2 - l1;
    let dcp = c2p - c1p;
    let cc = c1p * c2p;
    let dhp = if cc == 0.0 {
        0.0
    } else {
        let d = h2p - h1p;
        if d > 180.0 {
            d - 360.0
        } else if d < -180.0 {
            d + 360.0
        } else {
            d
        }
    };
    let d_hp = 2.0 * cc.sqrt() * rad(0.5 * dhp).sin();
    // eqs. 12–14
    let lp_bar = 0.5 * (l1 + l2);
    let cp_bar = 0.5 * (c1p + c2p);
    let hp_bar = if cc == 0.0 {
        h1p + h2p
    } else if (h1p - h2p).abs() <= 180.0 {
        0.5 * (h1p + h2p)
    } else if h1p + h2p < 360.0 {
        0.5 * (h1p + h2p + 360.0)
    } else {
        0.5 * (h1p + h2p - 360.0)
    };
    // eqs. 15–21
    let t = 1.0 - 0.17 * rad(hp_bar - 30.0).cos()
        + 0.24 * rad(2.0 * hp_bar).cos()
        + 0.32 * rad(3.0 * hp_bar + 6.0).cos()
        - 0.20 * rad(4.0 * hp_bar - 63.0).cos();
    let d_theta = 30.0 * (-((hp_bar - 275.0) / 25.0).powi(2)).exp();
    let cp7 = cp_bar.powi(7);
    let r_c = 2.0 * (cp7 / (cp7 + 25f64.powi(7))).sqrt();
    let l50 = (lp_bar - 50.0).powi(2);
    let s_l = 1.0 + 0.015 * l50 / (20.0 + l50).sqrt();
    let s_c = 1.0 + 0.045 * cp_bar;
    let s_h = 1.0 + 0.015 * cp_bar * t;
    let r_t = -(2.0 * rad(d_theta)).sin() * r_c;
    // eq. 22 (k_L = k_C = k_H = 1)
    let (x, y, z) = (dlp / s_l, dcp / s_c, d_hp / s_h);
    (x * x + y * y + z * z + r_t * y * z).max(0.0).sqrt()
}

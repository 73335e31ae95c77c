//! Prints every MODEL_NOTES §9 oracle: the expected value next to the one the
//! f64 reference measures. `cargo run --release --example oracle_report`
//! (the tests assert the same numbers; this shows them).

use adaptone::colour::{D65, Primaries, mat3_vec};
use adaptone::model::adaptation::{bleach_step, euler_bleach_step, neural_step};
use adaptone::model::hunt::{sigma_cone, sigma_rod};
use adaptone::model::inverse::{display_luminance, solve_v, solve_v_naive_f32, solve_v_stable_f32};
use adaptone::model::*;
use adaptone::units::Seconds;

fn grey(y: f64) -> [f64; 3] {
    let w = D65.to_xyz_unit_y();
    [w[0] * y, y, w[2] * y]
}

fn main() {
    let p = ModelParams::default();
    let d = DisplayParams::new(&Display::default(), &p);
    let row = |n: u32, what: &str, expected: String, measured: String| {
        println!("| {n} | {what} | {expected} | {measured} |");
    };
    println!("| # | oracle | expected | measured |\n|---|---|---|---|");
    let e1 = (-1f64).exp();
    row(
        1,
        "A_cone/G at t0 from A=1e-6, G=100",
        "0.6321206".into(),
        format!("{:.9}", neural_step(1e-6, 100.0, 0.08, 0.08) / 100.0),
    );
    row(
        1,
        "B_rod after 400 s dark from 0",
        format!("{:.9}", 1.0 - e1),
        format!("{:.9}", bleach_step(0.0, 0.0, 400.0, 400.0, 0.04)),
    );
    let h = AdaptationState::steady(2e6, 0.04, &p);
    row(
        2,
        "B at G = I0 (cone, rod)",
        "0.5, 0.5".into(),
        format!("{}, {}", h.b_cone, h.b_rod),
    );
    let start = AdaptationState::steady(0.01, 0.008, &p);
    let one = start.advanced(500.0, 420.0, 2.0, &p);
    let mut worst: f64 = 0.0;
    for fps in [24.0, 30.0, 60.0, 144.0] {
        let mut s = start;
        for _ in 0..(2.0 * fps) as usize {
            s = s.advanced(500.0, 420.0, 1.0 / fps, &p);
        }
        for (a, b) in [
            (s.a_cone, one.a_cone),
            (s.a_rod, one.a_rod),
            (s.b_cone, one.b_cone),
            (s.b_rod, one.b_rod),
        ] {
            worst = worst.max((a - b).abs() / a.abs().max(b.abs()));
        }
    }
    row(
        3,
        "2 s held goal at 24/30/60/144 fps vs one step (max rel.)",
        "≤ 1e-12".into(),
        format!("{worst:.1e}"),
    );
    let split = start
        .advanced(500.0, 420.0, 0.7, &p)
        .advanced(500.0, 420.0, 1.3, &p);
    row(
        4,
        "update(0.7)+update(1.3) vs update(2) (a_cone rel.)",
        "≤ 1e-12".into(),
        format!("{:.1e}", (split.a_cone - one.a_cone).abs() / one.a_cone),
    );
    let mut bmin: f64 = 1.0;
    let mut bmax: f64 = 0.0;
    for dt in [0.0, 1e-6, 1.0 / 30.0, 10.0, 1e6] {
        for g in [0.0, 1e-6, 1.0, 1e8] {
            for b0 in [0.0, 1.0] {
                let b = bleach_step(b0, g, dt, 400.0, 0.04);
                bmin = bmin.min(b);
                bmax = bmax.max(b);
            }
        }
    }
    row(
        5,
        "B over dt × G grid",
        "[0, 1]".into(),
        format!("[{bmin}, {bmax}]"),
    );
    let (mut eu, mut ex) = (1.0, 1.0);
    for _ in 0..5 {
        eu = euler_bleach_step(eu, 1000.0, 1.0 / 16.0, 400.0, 0.04);
        ex = bleach_step(ex, 1000.0, 1.0 / 16.0, 400.0, 0.04);
    }
    row(
        6,
        "B_rod, 5 steps at 16 fps, G = 1000: Euler / exact",
        "−207.4 / 4.0e-5".into(),
        format!("{eu:.1} / {ex:.2e}"),
    );
    row(
        7,
        "σ_cone(25); σ_cone(→0); σ_rod(→0) (limit 2.5874/19000, reached for A ≪ 2e-6)",
        "646.106; 12.9223; 1.36179e-4".into(),
        format!(
            "{:.3}; {:.4}; {:.5e}",
            sigma_cone(25.0),
            sigma_cone(1e-12),
            sigma_rod(1e-13)
        ),
    );
    // 8: monotonic — count violations over a log grid for each case.
    let mut violations = 0;
    for a in [0.01, 1.0, 1000.0] {
        let fp = FrameParams::from_state(AdaptationState::steady(a, 0.8433 * a, &p), &d, &p);
        let mut prev = -1.0;
        let mut y: f64 = 1e-6;
        while y < 1e8 {
            let l = pixel::trace(&fp, grey(y)).l_d;
            if l < prev {
                violations += 1;
            }
            prev = l;
            y *= 1.05;
        }
    }
    row(
        8,
        "decreasing steps of L_d(Y) on a log grid (cases 1–3)",
        "0".into(),
        violations.to_string(),
    );
    let jump = {
        let (wd, kd) = (d.w_d, d.k_d);
        let e = 1e-9;
        let (_, s1, o1) = frame::mapping(wd - e, 0.02, wd, kd);
        let (_, s2, o2) = frame::mapping(wd + e, 0.02, wd, kd);
        ((s1 * 0.1 + o1) - (s2 * 0.1 + o2)).abs()
    };
    row(
        9,
        "|ΔR'| across W_s = W_d at ±1e-9",
        "→ 0".into(),
        format!("{jump:.1e}"),
    );
    let id = FrameParams::from_state(AdaptationState::steady(d.a_d, d.a_d, &p), &d, &p);
    let mut iw: f64 = 0.0;
    for rgb in [
        [0.2, 0.5, 0.9],
        [1.0, 1.0, 1.0],
        [0.05, 0.01, 0.3],
        [0.7, 0.2, 0.1],
    ] {
        let xyz = mat3_vec(&Primaries::BT709.rgb_to_xyz(), rgb).map(|c| c * 100.0);
        let out = pixel::evaluate(&id, xyz);
        for k in 0..3 {
            iw = iw.max((out[k] - xyz[k]).abs() / xyz[1]);
        }
    }
    row(
        10,
        "identity at display adaptation (max rel. XYZ error)",
        "≤ 1e-12 (prototype 1.0e-15)".into(),
        format!("{iw:.1e}"),
    );
    let k = (d.s_r / d.s_c) * 1.0;
    let mut res: f64 = 0.0;
    for r in [1e-12, 1e-6, 1e-3, 0.1, 0.2, 0.5, 1.0] {
        let v = solve_v(r, Some(k), d.b_cd, d.b_rd);
        res = res.max(((d.b_cd * v / (v + 1.0) + d.b_rd * v / (v + k)) - r).abs() / r);
    }
    row(
        11,
        "quadratic residual (ratio 1); L_d(W_d); L_d(K_d)",
        "≤ 1e-12; 100.000; 1.000".into(),
        format!(
            "{res:.1e}; {:.6}; {:.6}",
            display_luminance(d.w_d, 1.0, 1.0, &d, p.n),
            display_luminance(d.k_d, 1.0, 1.0, &d, p.n)
        ),
    );
    let exact = solve_v(1e-7, Some((k as f32) as f64), d.b_cd, d.b_rd);
    let st = solve_v_stable_f32(1e-7, k as f32, d.b_cd as f32, d.b_rd as f32) as f64;
    let nv = solve_v_naive_f32(1e-7, k as f32, d.b_cd as f32, d.b_rd as f32) as f64;
    row(
        12,
        "f32 root at R' = 1e-7: stable / naive rel. error",
        "≤ 1e-5 / 4.7e-2".into(),
        format!(
            "{:.1e} / {:.1e}",
            (st - exact).abs() / exact,
            (nv - exact).abs() / exact
        ),
    );
    let stat = FrameStatistic::from_goals(1000.0, 843.0);
    let mut dark = Adaptation::new(p, Init::Dark);
    let f0 = dark.advance(&stat, Seconds(0.0)).unwrap();
    let f1 = dark.advance(&stat, Seconds(0.3)).unwrap();
    row(
        13,
        "Dark: T=0 black; T=0.3 s A_cone, A_rod",
        "black; 976.48, 728.91".into(),
        format!(
            "{}; {:.2}, {:.2}",
            if f0.black { "black" } else { "NOT black" },
            f1.state.a_cone,
            f1.state.a_rod
        ),
    );
    let zero = vec![[0.0f32; 3]; 16];
    let nan = vec![[f32::NAN; 3]; 16];
    let sz = statistic::frame_statistic_xyz(&zero, 4, 1, &p);
    let sn = statistic::frame_statistic_xyz(&nan, 4, 1, &p);
    row(
        14,
        "all-zero G; all-NaN G and count",
        "1e-6; 1e-6, 16".into(),
        format!("{:e}; {:e}, {}", sz.g_cone, sn.g_cone, sn.nonfinite),
    );
    let m = Primaries::BT709.rgb_to_xyz();
    let red = mat3_vec(&m, [100.0 / m[1][0], 0.0, 0.0]);
    let t = pixel::trace(
        &FrameParams::from_state(AdaptationState::steady(100.0, 84.33, &p), &d, &p),
        red,
    );
    row(
        15,
        "sRGB red at 100 cd/m²: Y', f, L_d finite",
        "0, 0, yes".into(),
        format!("{}, {}, {}", t.y_rod, t.f, t.l_d.is_finite()),
    );
    let t = pixel::trace(
        &FrameParams::from_state(AdaptationState::steady(10.0, 8.0, &p), &d, &p),
        [30.0, 20.0, 5.0],
    );
    row(
        16,
        "Y_out − L_d before von Kries",
        "0 (≤ 1e-12 rel.)".into(),
        format!("{:e}", t.out[1] - t.l_d),
    );
    let fin = [1e-12, 1e-6, 1e8, 1e10, f64::INFINITY].iter().all(|&y| {
        reference_display_linear(&id, grey(y))
            .iter()
            .all(|c| c.is_finite())
    });
    row(
        17,
        "inputs 1e-12, 1e-6, 1e8, 1e10, +Inf finite",
        "yes".into(),
        if fin { "yes".into() } else { "NO".into() },
    );
    let settle = |from: f64, to: f64, secs: f64| -> Option<f64> {
        let target = pixel::trace(
            &FrameParams::from_state(AdaptationState::steady(to, 0.8433 * to, &p), &d, &p),
            grey(to),
        )
        .l_d;
        let mut a = Adaptation::new(
            p,
            Init::Given(AdaptationState::steady(from, 0.8433 * from, &p)),
        );
        let stat = FrameStatistic::from_goals(to, 0.8433 * to);
        let mut first = None;
        for k in 0..=(secs * 30.0) as usize {
            let fr = a
                .advance(&stat, Seconds(if k == 0 { 0.0 } else { 1.0 / 30.0 }))
                .unwrap();
            let l = pixel::trace(&FrameParams::new(&fr, &d, D65, &p), grey(to)).l_d;
            let close = (l - target).abs() <= 0.1 * target;
            match (close, first) {
                (true, None) => first = Some(k as f64 / 30.0),
                (false, Some(_)) => first = None,
                _ => {}
            }
        }
        first
    };
    let up = settle(0.01, 1000.0, 5.0);
    let down = settle(1000.0, 0.01, 900.0);
    row(
        18,
        "time to within 10% of steady: 0.01→1000 / 1000→0.01",
        "< 1 s / > 60 s".into(),
        format!(
            "{:.3} s / {} ",
            up.unwrap_or(f64::NAN),
            down.map(|t| format!("{t:.1} s"))
                .unwrap_or("> 900 s".into())
        ),
    );
    let fp = FrameParams::from_state(AdaptationState::steady(1000.0, 843.3, &p), &d, &p);
    row(
        19,
        "§8.3 A=1000: L_d(0.5A), L_d(A), L_d(2A)",
        "9.122, 21.34, 44.07".into(),
        format!(
            "{:.3}, {:.2}, {:.2}",
            pixel::trace(&fp, grey(500.0)).l_d,
            pixel::trace(&fp, grey(1000.0)).l_d,
            pixel::trace(&fp, grey(2000.0)).l_d
        ),
    );
    println!(
        "| 20 | output bits with 1 and N threads | identical | see `oracle20_thread_count_invariance` |"
    );
}

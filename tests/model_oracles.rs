//! The test oracles of MODEL_NOTES §9 that need more than one module, and the
//! golden values of §8 (tone curves, reference-black choice, transients).
//! Oracles 1–7, 9, 11–13 live next to their code (unit tests in src/model/).

use adaptone::colour::{D65, Primaries, mat3_vec, transfer::srgb_decode};
use adaptone::model::{
    Adaptation, AdaptationState, Display, DisplayParams, Encoding, FrameParams, FrameStatistic,
    Init, MappingCase, ModelParams,
    output::{display_linear, encode_rgb, quantize},
    pixel,
    statistic::frame_statistic_xyz,
};
use adaptone::units::Seconds;

const ROD_RATIO_D65: f64 = 0.8433;

fn params() -> (ModelParams, DisplayParams) {
    let p = ModelParams::default();
    (p, DisplayParams::new(&Display::default(), &p))
}

fn grey(y: f64) -> [f64; 3] {
    let w = D65.to_xyz_unit_y();
    [w[0] * y, y, w[2] * y]
}

/// Steady state for a grey scene whose log-average is `a` (rods see 0.8433·a).
fn steady(a: f64, p: &ModelParams) -> AdaptationState {
    AdaptationState::steady(a, ROD_RATIO_D65 * a, p)
}

fn l_d(fp: &FrameParams, y: f64) -> f64 {
    pixel::trace(fp, grey(y)).l_d
}

/// Oracle 19: the §8.3 steady-state tone curves to ±1e-3 relative, with the
/// state set directly (the statistic is not involved).
#[test]
fn oracle19_golden_tone_curves() {
    let (p, d) = params();
    let mult = [1.0 / 32.0, 0.1, 0.5, 1.0, 2.0, 5.0, 10.0];
    #[rustfmt::skip]
    let table: [(f64, u8, [f64; 7]); 6] = [
        (0.01, 3, [0.3414, 1.635, 9.649, 19.78, 39.99, 100.0, 199.0]),
        (1.0, 1, [0.2922, 0.9332, 4.633, 9.211, 18.27, 45.05, 89.16]),
        (10.0, 1, [0.5028, 1.609, 8.039, 16.07, 32.13, 80.27, 160.5]),
        (100.0, 2, [0.0, 0.1711, 7.731, 18.29, 39.45, 100.0, 191.7]),
        (1000.0, 2, [0.0, 0.06167, 9.122, 21.34, 44.07, 100.0, 168.3]),
        (1e4, 2, [0.0, 0.0, 11.39, 25.98, 50.34, 100.0, 148.0]),
    ];
    for (a, case, row) in table {
        let fp = FrameParams::from_state(steady(a, &p), &d, &p);
        assert_eq!(fp.case.number(), case, "A = {a}");
        for (m, want) in mult.iter().zip(row) {
            let got = l_d(&fp, a * m);
            if want == 0.0 {
                assert_eq!(got, 0.0, "A = {a}, Y = {m}·A");
            } else {
                // The table prints 4 significant figures: allow 1e-3 relative
                // plus half a unit of the last printed digit.
                let tol = 1e-3 * want;
                assert!(
                    (got - want).abs() <= tol,
                    "A = {a}, Y = {m}·A: {got} vs {want}"
                );
            }
        }
    }
}

/// §8.4: the reference-black choice (flare) at day and dim adaptation.
#[test]
fn reference_black_table() {
    let p = ModelParams::default();
    // (L_black_ref as flare·peak, day L_d at 50/100/156.25/300, dim A=1 black, dim A=10 black)
    #[rustfmt::skip]
    let rows: [(f64, [f64; 4], f64, f64); 4] = [
        (0.001, [0.0, 0.0, 0.100, 2.75], 0.0, 0.0),
        (0.01, [0.0, 0.062, 1.001, 4.23], 0.0, 0.0),
        (1.0 / 32.0, [0.47, 1.68, 3.128, 6.91], 0.94, 0.22),
        (0.05, [1.85, 3.36, 5.00, 9.05], 2.36, 1.33),
    ];
    for (flare, day, dim1, dim10) in rows {
        let disp = Display {
            flare,
            ..Display::default()
        };
        let d = DisplayParams::new(&disp, &p);
        let fp = FrameParams::from_state(steady(1000.0, &p), &d, &p);
        for (y, want) in [50.0, 100.0, 156.25, 300.0].iter().zip(day) {
            let got = l_d(&fp, *y);
            let tol = if want == 0.0 {
                0.0
            } else {
                0.006 * want.max(1.0)
            };
            assert!(
                (got - want).abs() <= tol,
                "flare {flare}: L_d({y}) = {got} vs {want}"
            );
        }
        for (a, want) in [(1.0, dim1), (10.0, dim10)] {
            let fp = FrameParams::from_state(steady(a, &p), &d, &p);
            let got = l_d(&fp, 1e-9 * a);
            let tol = 0.006 * want.max(1.0);
            assert!(
                (got - want).abs() <= tol,
                "flare {flare}: dim A={a} black {got} vs {want}"
            );
            let lifted = want > 0.0;
            assert_eq!(
                fp.case == MappingCase::ShiftBlack,
                lifted,
                "flare {flare}, A {a}"
            );
        }
    }
}

/// Drives `Adaptation` with a held grey goal at 30 fps for `secs`, calling
/// `f(t, frame params)` after every frame.
fn run_cut(from: f64, to: f64, secs: f64, mut f: impl FnMut(f64, &FrameParams)) {
    let (p, d) = params();
    let mut a = Adaptation::new(p, Init::Given(steady(from, &p)));
    let stat = FrameStatistic::from_goals(to, ROD_RATIO_D65 * to);
    let frames = (secs * 30.0).round() as usize;
    for k in 0..=frames {
        let dt = if k == 0 { 0.0 } else { 1.0 / 30.0 };
        let fr = a.advance(&stat, Seconds(dt)).unwrap();
        let fp = FrameParams::new(&fr, &d, D65, &p);
        f(k as f64 / 30.0, &fp);
    }
}

/// §8.5 night → day cut at 30 fps.
#[test]
fn transient_night_to_day() {
    let mut seen = Vec::new();
    run_cut(0.01, 1000.0, 1.0, |t, fp| {
        seen.push((t, fp.state, l_d(fp, 1000.0)))
    });
    let (_, _, l0) = seen[0];
    assert_eq!(
        l0, 1000.0,
        "frame 0 still dark-adapted: white (clamped at 10·peak)"
    );
    let (_, s1, l1) = seen[1];
    assert!((s1.a_cone - 341.0).abs() < 0.5, "{}", s1.a_cone);
    assert!((s1.b_rod - 0.143).abs() < 0.001, "{}", s1.b_rod);
    assert!((l1 - 66.8).abs() < 0.1, "{l1}");
    let (_, _, l10) = seen[10];
    assert!((l10 - 21.70).abs() < 0.01, "{l10}");
    let steady_l = 21.34;
    let (_, _, l21) = seen[21];
    assert!((l21 - steady_l).abs() / steady_l < 1e-3, "0.7 s: {l21}");
}

/// §8.5 day → night cut: black first, then minutes of recovery.
#[test]
fn transient_day_to_night() {
    let mut at = std::collections::BTreeMap::new();
    run_cut(1000.0, 0.01, 600.0, |t, fp| {
        let key = (t * 30.0).round() as i64;
        if [0, 1, 2, 3, 30, 1800, 9000, 18000].contains(&key) {
            at.insert(key, (l_d(fp, 0.001), l_d(fp, 0.01), l_d(fp, 0.05)));
        }
    });
    for k in [0, 1, 2, 3] {
        assert_eq!(at[&k].1, 0.0, "black at {} s", k as f64 / 30.0);
    }
    let (a, b, c) = at[&30];
    assert!(
        (a - 0.89).abs() < 0.01 && (b - 1.49).abs() < 0.01 && (c - 3.51).abs() < 0.01,
        "1 s: {a} {b} {c}"
    );
    assert!((at[&1800].1 - 3.26).abs() < 0.01, "60 s: {}", at[&1800].1);
    assert!((at[&9000].1 - 10.3).abs() < 0.05, "300 s: {}", at[&9000].1);
    assert!(
        (at[&18000].1 - 16.25).abs() < 0.01,
        "600 s: {}",
        at[&18000].1
    );
}

/// Oracle 18: light adaptation takes < 1 s, dark adaptation > 60 s.
#[test]
fn oracle18_asymmetry() {
    let (p, d) = params();
    let time_to_settle = |from: f64, to: f64, secs: f64| {
        let target = l_d(&FrameParams::from_state(steady(to, &p), &d, &p), to);
        let mut first = None;
        run_cut(from, to, secs, |t, fp| {
            let close = (l_d(fp, to) - target).abs() <= 0.1 * target;
            match (close, first) {
                (true, None) => first = Some(t),
                (false, Some(_)) => first = None,
                _ => {}
            }
        });
        first
    };
    let up = time_to_settle(0.01, 1000.0, 5.0).expect("light adaptation settles");
    assert!(up < 1.0, "light adaptation took {up} s");
    let down = time_to_settle(1000.0, 0.01, 120.0);
    assert!(
        down.is_none_or(|t| t > 60.0),
        "dark adaptation took {down:?} s"
    );
}

/// Oracle 10: at display adaptation with equal whites the model is the identity.
#[test]
fn oracle10_identity() {
    let (p, d) = params();
    let a_d = d.a_d;
    let fp = FrameParams::from_state(AdaptationState::steady(a_d, a_d, &p), &d, &p);
    assert_eq!(fp.case, MappingCase::Contained);
    assert!(fp.von_kries.is_none());
    let to_xyz = Primaries::BT709.rgb_to_xyz();
    let mut worst: f64 = 0.0;
    let steps = 9;
    for r in 0..=steps {
        for g in 0..=steps {
            for b in 0..=steps {
                let rgb = [r, g, b].map(|c| c as f64 / steps as f64);
                if rgb == [0.0; 3] {
                    continue;
                }
                let xyz = mat3_vec(&to_xyz, rgb).map(|c| c * d.peak);
                let out = pixel::evaluate(&fp, xyz);
                for k in 0..3 {
                    worst = worst.max((out[k] - xyz[k]).abs() / xyz[1]);
                }
                // Encoded output round-trips through the sRGB decoder within quantisation.
                let enc = encode_rgb(display_linear(&fp, out), Encoding::Srgb);
                for k in 0..3 {
                    let q = quantize(enc[k], 8) as f64 / 255.0;
                    let want = adaptone::colour::transfer::srgb_encode(rgb[k]);
                    assert!((q - want).abs() <= 0.5 / 255.0 + 1e-9, "{rgb:?}");
                    assert!((srgb_decode(enc[k]) - rgb[k]).abs() < 1e-9, "{rgb:?}");
                }
            }
        }
    }
    assert!(worst <= 1e-12, "identity error {worst:e}");
}

fn states_for_every_case(p: &ModelParams) -> Vec<(MappingCase, DisplayParams, AdaptationState)> {
    let d = DisplayParams::new(&Display::default(), p);
    let d32 = DisplayParams::new(
        &Display {
            flare: 1.0 / 32.0,
            ..Display::default()
        },
        p,
    );
    vec![
        (MappingCase::Contained, d, steady(1.0, p)),
        (MappingCase::Compress, d, steady(1000.0, p)),
        (MappingCase::ShiftWhite, d, steady(0.01, p)),
        (MappingCase::ShiftBlack, d32, steady(1.0, p)),
    ]
}

/// Oracle 8: L_d(Y) is non-decreasing on a log grid, in every mapping case,
/// for several chromaticities (fixed ratio Y/Y').
#[test]
fn oracle8_monotonic_tone_curve() {
    let p = ModelParams::default();
    for (case, d, s) in states_for_every_case(&p) {
        let fp = FrameParams::from_state(s, &d, &p);
        assert_eq!(fp.case, case);
        for chroma in [
            [0.95, 1.0, 1.09],
            [0.64 / 0.33, 1.0, 0.03 / 0.33],
            [0.3, 1.0, 2.5],
            [1.2, 1.0, 0.0],
        ] {
            let mut prev = -1.0;
            let mut y: f64 = 1e-6;
            while y <= 1e8 {
                let l = pixel::trace(&fp, chroma.map(|c| c * y)).l_d;
                assert!(l >= prev, "{case:?} {chroma:?}: L_d({y}) = {l} < {prev}");
                prev = l;
                y *= 1.05;
            }
        }
    }
}

/// Oracle 14: degenerate frames through the whole chain.
#[test]
fn oracle14_degenerate_frames() {
    let (p, d) = params();
    for (img, nonfinite) in [(vec![[0.0f32; 3]; 64], 0), (vec![[f32::NAN; 3]; 64], 64)] {
        let stat = frame_statistic_xyz(&img, 8, 1, &p);
        assert_eq!(
            (stat.g_cone, stat.g_rod, stat.nonfinite),
            (1e-6, 1e-6, nonfinite)
        );
        let mut a = Adaptation::new(p, Init::Steady);
        let fp = FrameParams::new(&a.advance(&stat, Seconds(0.0)).unwrap(), &d, D65, &p);
        for px in &img {
            let out = adaptone::model::reference_encoded_u8(&fp, px.map(f64::from), Encoding::Srgb);
            assert_eq!(out, [0, 0, 0]);
        }
    }
}

/// Oracle 15: the sRGB red primary has no rod signal (Y' < 0 → 0).
#[test]
fn oracle15_red_primary() {
    let (p, d) = params();
    let m = Primaries::BT709.rgb_to_xyz();
    let red = mat3_vec(&m, [100.0 / m[1][0], 0.0, 0.0]);
    assert!((red[1] - 100.0).abs() < 1e-9);
    for a in [0.01, 1.0, 100.0, 1e4] {
        let fp = FrameParams::from_state(steady(a, &p), &d, &p);
        let t = pixel::trace(&fp, red);
        assert_eq!(t.y_rod, 0.0);
        assert_eq!(t.r_rod, 0.0);
        assert_eq!(t.f, 0.0, "f_s = 0 ⇒ no achromatic share");
        assert!(t.l_d.is_finite() && t.l_d >= 0.0);
        // Visible unless the eye is adapted so bright that 100 cd/m² is below
        // the scene reference black (A = 1e4: 0.01·A).
        assert_eq!(t.l_d > 0.0, a <= 100.0, "A = {a}: L_d = {}", t.l_d);
        assert!(t.out.iter().all(|c| c.is_finite()));
    }
}

/// Oracle 16: before von Kries the output luminance is L_d.
#[test]
fn oracle16_luminance_preservation() {
    let p = ModelParams::default();
    for (_, d, s) in states_for_every_case(&p) {
        let fp = FrameParams::from_state(s, &d, &p);
        for xyz in [
            [30.0, 20.0, 5.0],
            [1.0, 2.0, 3.0],
            [0.001, 0.001, 0.002],
            [500.0, 400.0, 100.0],
        ] {
            let t = pixel::trace(&fp, xyz);
            assert!((t.out[1] - t.l_d).abs() <= 1e-12 * t.l_d, "{xyz:?}");
        }
    }
}

/// Oracle 17: extreme inputs give finite encoded output.
#[test]
fn oracle17_extremes() {
    let p = ModelParams::default();
    for (_, d, s) in states_for_every_case(&p) {
        let fp = FrameParams::from_state(s, &d, &p);
        for y in [1e-12, 1e-6, 1e8, 1e10, f64::INFINITY] {
            for chroma in [[0.95, 1.0, 1.09], [2.0, 1.0, 0.0], [0.0, 1.0, 0.0]] {
                let xyz = chroma.map(|c| c * y);
                let lin = adaptone::model::reference_display_linear(&fp, xyz);
                assert!(
                    lin.iter().all(|c| c.is_finite() && (0.0..=1.0).contains(c)),
                    "{xyz:?}: {lin:?}"
                );
            }
        }
    }
}

/// Oracle 20 (model part): splitting the work across threads by whole rows
/// gives the same statistic and output bits as one thread.
#[test]
fn oracle20_thread_count_invariance() {
    let (p, d) = params();
    let (w, h) = (61usize, 37usize);
    let img: Vec<[f32; 3]> = (0..w * h)
        .map(|i| {
            let y = (1e-3 * 1.013f64.powi(i as i32 % 1500)) as f32;
            [y * 0.9, y, y * (0.5 + (i % 7) as f32 * 0.2)]
        })
        .collect();
    let one = frame_statistic_xyz(&img, w, 1, &p);
    for threads in [2usize, 3, 4] {
        let rows_per = h.div_ceil(threads);
        let parts: Vec<_> = std::thread::scope(|sc| {
            let hs: Vec<_> = img
                .chunks(rows_per * w)
                .map(|chunk| {
                    sc.spawn(move || {
                        chunk
                            .chunks(w)
                            .map(|row| {
                                let mut s = adaptone::model::statistic::RowSums::default();
                                row.iter().for_each(|px| s.add_xyz(px.map(f64::from), &p));
                                s
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            hs.into_iter().flat_map(|h| h.join().unwrap()).collect()
        });
        let many = FrameStatistic::from_rows(parts, &p);
        assert_eq!(
            one.g_cone.to_bits(),
            many.g_cone.to_bits(),
            "{threads} threads"
        );
        assert_eq!(
            one.g_rod.to_bits(),
            many.g_rod.to_bits(),
            "{threads} threads"
        );
    }
    let mut a = Adaptation::new(p, Init::Steady);
    let fp = FrameParams::new(&a.advance(&one, Seconds(0.0)).unwrap(), &d, D65, &p);
    let seq: Vec<[u8; 3]> = img
        .iter()
        .map(|px| adaptone::model::reference_encoded_u8(&fp, px.map(f64::from), Encoding::Srgb))
        .collect();
    let par: Vec<[u8; 3]> = std::thread::scope(|sc| {
        let hs: Vec<_> = img
            .chunks(w * 10)
            .map(|c| {
                let fp = &fp;
                sc.spawn(move || {
                    c.iter()
                        .map(|px| {
                            adaptone::model::reference_encoded_u8(
                                fp,
                                px.map(f64::from),
                                Encoding::Srgb,
                            )
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        hs.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(seq, par);
}

//! Property tests of the f64 reference model (issue: the model).

use adaptone::model::{
    AdaptationState, Display, DisplayParams, Encoding, FrameParams, ModelParams, pixel,
    reference_display_linear, reference_encoded_u8,
};
use proptest::prelude::*;

fn any_state() -> impl Strategy<Value = AdaptationState> {
    (-6.0f64..8.0, -6.0f64..8.0, 0.0f64..=1.0, 0.0f64..=1.0).prop_map(|(lc, lr, bc, br)| {
        AdaptationState {
            a_cone: 10f64.powf(lc),
            a_rod: 10f64.powf(lr),
            // B = 0 exactly would make every response 0; keep the bleached
            // extreme of the model (B_cone ≥ 0.0196 at 1e8) and beyond.
            b_cone: bc.max(1e-3),
            b_rod: br.max(1e-12),
        }
    })
}

fn any_display() -> impl Strategy<Value = Display> {
    (1.0f64..4.0, 0.0f64..0.05, 0.02f64..1.0).prop_map(|(lp, flare, ld)| Display {
        peak: 10f64.powf(lp),
        black: 0.0,
        flare,
        adaptation: ld,
        ..Display::default()
    })
}

proptest! {
    // 2000 cases by default; `PROPTEST_CASES=N` for a deeper run.
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(2000),
        ..ProptestConfig::default()
    })]

    /// Any 32-bit pattern as X, Y, Z (NaN, ±Inf, subnormals, negatives,
    /// 65504, 1e30) gives finite output in range.
    #[test]
    fn any_bit_pattern_gives_finite_in_range_output(
        bits in proptest::array::uniform3(any::<u32>()),
        state in any_state(),
        disp in any_display(),
    ) {
        let p = ModelParams::default();
        let d = DisplayParams::new(&disp, &p);
        let fp = FrameParams::from_state(state, &d, &p);
        let xyz = bits.map(|b| f32::from_bits(b) as f64);
        let t = pixel::trace(&fp, xyz);
        prop_assert!(t.out.iter().all(|c| c.is_finite() && *c >= 0.0), "{xyz:?} → {:?}", t.out);
        prop_assert!(t.l_d.is_finite() && t.l_d >= 0.0 && t.l_d <= d.l_clip);
        let lin = reference_display_linear(&fp, xyz);
        prop_assert!(lin.iter().all(|c| (0.0..=1.0).contains(c)), "{xyz:?} → {lin:?}");
        let _ = reference_encoded_u8(&fp, xyz, Encoding::Srgb);
    }

    /// The same for the special values users hit in practice.
    #[test]
    fn special_values_give_finite_output(
        xs in proptest::array::uniform3(prop_oneof![
            Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(0.0), Just(-0.0),
            Just(f64::from(f32::from_bits(1))), Just(65504.0), Just(1e30), Just(-1.0), Just(1e-45),
            0.0f64..1e9,
        ]),
        state in any_state(),
    ) {
        let p = ModelParams::default();
        let d = DisplayParams::new(&Display::default(), &p);
        let fp = FrameParams::from_state(state, &d, &p);
        let lin = reference_display_linear(&fp, xs);
        prop_assert!(lin.iter().all(|c| (0.0..=1.0).contains(c)), "{xs:?} → {lin:?}");
    }

    /// The tone curve is non-decreasing in Y for any state (every mapping
    /// case is reached) and any fixed chromaticity.
    #[test]
    fn tone_curve_is_non_decreasing(
        state in any_state(),
        disp in any_display(),
        cx in 0.0f64..3.0, cz in 0.0f64..3.0,
        ly1 in -6.0f64..8.0, ly2 in -6.0f64..8.0,
    ) {
        let p = ModelParams::default();
        let d = DisplayParams::new(&disp, &p);
        let fp = FrameParams::from_state(state, &d, &p);
        let (lo, hi) = if ly1 <= ly2 { (ly1, ly2) } else { (ly2, ly1) };
        // Stay below the ceiling for every component (S0 scales above it).
        let cap = 1e8 / cx.max(cz).max(1.0);
        let (ylo, yhi) = (10f64.powf(lo).min(cap), 10f64.powf(hi).min(cap));
        let l1 = pixel::trace(&fp, [cx * ylo, ylo, cz * ylo]).l_d;
        let l2 = pixel::trace(&fp, [cx * yhi, yhi, cz * yhi]).l_d;
        prop_assert!(l1 <= l2, "{:?}: L_d({ylo}) = {l1} > L_d({yhi}) = {l2}", fp.case);
    }

    /// update(t1) then update(t2) equals update(t1 + t2) for held goals.
    #[test]
    fn split_invariance(
        state in any_state(),
        lgc in -6.0f64..8.0, lgr in -6.0f64..8.0,
        t1 in 0.0f64..50.0, t2 in 0.0f64..50.0,
    ) {
        let p = ModelParams::default();
        let (gc, gr) = (10f64.powf(lgc), 10f64.powf(lgr));
        let a = state.advanced(gc, gr, t1, &p).advanced(gc, gr, t2, &p);
        let b = state.advanced(gc, gr, t1 + t2, &p);
        for (x, y) in [(a.a_cone, b.a_cone), (a.a_rod, b.a_rod), (a.b_cone, b.b_cone), (a.b_rod, b.b_rod)] {
            prop_assert!((x - y).abs() <= 1e-12 * x.abs().max(y.abs()), "{a:?} vs {b:?}");
        }
    }

    /// The state after 2 s of a held goal is the same at 24, 30, 60, 144 fps
    /// and with random variable steps (≤ 1e-12 relative).
    #[test]
    fn frame_rate_invariance(
        state in any_state(),
        lgc in -6.0f64..8.0, lgr in -6.0f64..8.0,
        steps in proptest::collection::vec(0.0f64..1.0, 1..200),
    ) {
        let p = ModelParams::default();
        let (gc, gr) = (10f64.powf(lgc), 10f64.powf(lgr));
        let one = state.advanced(gc, gr, 2.0, &p);
        let close = |s: &AdaptationState| {
            [(s.a_cone, one.a_cone), (s.a_rod, one.a_rod), (s.b_cone, one.b_cone), (s.b_rod, one.b_rod)]
                .iter()
                .all(|(x, y)| (x - y).abs() <= 1e-12 * x.abs().max(y.abs()))
        };
        for fps in [24u32, 30, 60, 144] {
            let mut s = state;
            for _ in 0..2 * fps {
                s = s.advanced(gc, gr, 1.0 / fps as f64, &p);
            }
            prop_assert!(close(&s), "{fps} fps: {s:?} vs {one:?}");
        }
        let total: f64 = steps.iter().sum();
        let mut s = state;
        for w in &steps {
            s = s.advanced(gc, gr, 2.0 * w / total, &p);
        }
        prop_assert!(close(&s), "VFR: {s:?} vs {one:?}");
    }
}

//! Fast kernels against the `f64` reference: error bounds on the hard cases,
//! no NaN/Inf for any input, split invariance, the auto mode's budget, the
//! fused Y'CbCr path and the fast statistic.

use adaptone::colour::Primaries;
use adaptone::colour::ycbcr::Signal;
use adaptone::io::{Chroma, PixelSpace, YuvPlanes};
use adaptone::kernel::lut::{LutKernel, LutShape, reference_tone};
use adaptone::kernel::oetf::Oetf8;
use adaptone::kernel::simd::Simd;
use adaptone::kernel::yuv::{
    FusedYuv, encode_planes, fast_statistic_yuv, hdr10_signal, reference_statistic_yuv,
    reference_yuv420,
};
use adaptone::kernel::{Auto, Kernel, OutputBuffer, reference::Reference};
use adaptone::metrics::scenes::{self, Scene, StateKind};
use adaptone::metrics::{ciede2000, linear_rgb_to_lab};
use adaptone::model::{
    AdaptationState, Display, DisplayParams, Encoding, FrameParams, ModelParams,
};
use proptest::prelude::*;
use std::path::PathBuf;

/// The committed crops of the real images and the test patterns
/// (`tests/data/SOURCES.md`).
fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// Tree, Desk, StillLife, StillLife-night: the four real scenes, from the crops.
fn real_scenes() -> Vec<Scene> {
    let real = scenes::real_scenes(&data_dir());
    let names: Vec<&str> = real.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "Tree-crop",
            "Desk-crop",
            "StillLife-crop",
            "StillLife-crop-night"
        ],
        "the crops of tests/data/ are needed"
    );
    real
}

fn display() -> DisplayParams {
    DisplayParams::new(&Display::default(), &ModelParams::default())
}

/// How far the fast Y'CbCr statistic may be from the reference, cone
/// `[0]` and rod `[1]`, from the error of its decode: the table decodes
/// each channel within 5·10⁻⁵ relative (`kernel::decode`'s test), taken
/// as `EPS` = 10⁻⁴ with the `f32` arithmetic. A sample's luminance
/// Σ w_c·C_c then moves by at most EPS·Σ|w_c|·C_c: relative to itself
/// for the cone's positive weights, but far more for the rod's
/// (−0.702·X + …), whose sum cancels for saturated colours.
///
/// - `ambiguous`: samples that close to the validity floor, which one
///   statistic may count and the other not.
/// - `ln`: the largest |ln G_fast − ln G_ref|: the mean of the sure
///   samples' log errors, plus, for each ambiguous sample, twice its
///   largest distance in log from the sure samples' mean over their count
///   (counting or dropping it moves the mean by at most that), plus 10⁻⁵
///   for the `f32` logs and sums.
#[derive(Debug)]
struct StatTolerance {
    ambiguous: [u64; 2],
    ln: [f64; 2],
}

fn stat_tolerance(planes: &YuvPlanes, stride: usize, p: &ModelParams) -> StatTolerance {
    const EPS: f64 = 1e-4;
    let lin = planes.to_linear();
    let m = planes.signal.primaries.rgb_to_xyz();
    let rod = adaptone::model::input::ROD_FROM_XYZ;
    let rows: [[f64; 3]; 2] = [
        m[1],
        std::array::from_fn(|j| (0..3).map(|i| rod[i] * m[i][j]).sum()),
    ];
    let (w, h) = (planes.width, planes.height);
    // Per luminance: the sure samples' (log, log error), the ambiguous ones' largest log.
    let mut sure: [Vec<(f64, f64)>; 2] = Default::default();
    let mut amb: [Vec<f64>; 2] = Default::default();
    for cy in 0..h.div_ceil(stride) {
        for cx in 0..w.div_ceil(stride) {
            let (dx, dy) = adaptone::model::statistic::cell_pixel(stride, cx, cy);
            let (x, y) = (cx * stride + dx, cy * stride + dy);
            if x >= w || y >= h {
                continue;
            }
            let c = lin[y * w + x].map(f64::from);
            for (k, row) in rows.iter().enumerate() {
                let v = (0..3).map(|i| row[i] * c[i]).sum::<f64>().max(0.0);
                let e = EPS * (0..3).map(|i| row[i].abs() * c[i]).sum::<f64>();
                if v - e >= p.l_floor {
                    let err = -(1.0 - e / v).ln();
                    sure[k].push((v.min(p.l_ceil).ln(), err));
                } else if v + e >= p.l_floor {
                    amb[k].push((v + e).min(p.l_ceil).ln());
                }
            }
        }
    }
    let ln = std::array::from_fn(|k| {
        let n = sure[k].len() as f64;
        if n == 0.0 {
            return f64::INFINITY;
        }
        let mean = sure[k].iter().map(|s| s.0).sum::<f64>() / n;
        let err = sure[k].iter().map(|s| s.1).sum::<f64>() / n;
        let floor = p.l_floor.ln();
        let moved: f64 = amb[k]
            .iter()
            .map(|&hi| (hi - mean).abs().max((floor - mean).abs()) + err)
            .sum();
        err + 2.0 * moved / n + 1e-5
    });
    StatTolerance {
        ambiguous: [amb[0].len() as u64, amb[1].len() as u64],
        ln,
    }
}

/// ΔE₀₀ (mean, p99) between the `f64` model's display-linear pictures of
/// `px` (in `scene`'s space) under two frames' parameters.
fn picture_delta_e(a: &FrameParams, b: &FrameParams, scene: &Scene, px: &[[f32; 3]]) -> (f64, f64) {
    let a = linear(&Reference, a, scene, px);
    let b = linear(&Reference, b, scene, px);
    let mut de: Vec<f64> = a
        .iter()
        .zip(&b)
        .map(|(x, y)| {
            ciede2000(
                linear_rgb_to_lab(x.map(f64::from)),
                linear_rgb_to_lab(y.map(f64::from)),
            )
        })
        .collect();
    let adaptone::metrics::DeltaEStats { mean, p99, .. } =
        adaptone::metrics::DeltaEStats::from_values(&mut de);
    (mean, p99)
}

/// Display-linear output of `k` (mapped in chunks of odd size, to exercise tails).
fn linear(k: &dyn Kernel, fp: &FrameParams, s: &Scene, px: &[[f32; 3]]) -> Vec<[f32; 3]> {
    let p = k.prepare(fp, &s.space);
    let mut out = vec![[0.0f32; 3]; px.len()];
    for (a, b) in px.chunks(1003).zip(out.chunks_mut(1003)) {
        p.map(a, OutputBuffer::DisplayLinear(b));
    }
    out
}

/// Every `step`-th pixel of a scene (keeps the f64 reference cheap in tests).
fn sample(s: &Scene, step: usize) -> Vec<[f32; 3]> {
    s.pixels.iter().step_by(step).copied().collect()
}

struct Err {
    max_de: f64,
    mean_de: f64,
    max_rel_l: f64,
}

fn compare(a: &[[f32; 3]], b: &[[f32; 3]]) -> Err {
    let (mut max_de, mut sum, mut max_rel_l) = (0.0f64, 0.0, 0.0f64);
    let w = adaptone::colour::gamut::BT709_Y;
    for (x, y) in a.iter().zip(b) {
        let (x, y) = (x.map(f64::from), y.map(f64::from));
        let d = ciede2000(linear_rgb_to_lab(x), linear_rgb_to_lab(y));
        max_de = max_de.max(d);
        sum += d;
        let lx = w[0] * x[0] + w[1] * x[1] + w[2] * x[2];
        let ly = w[0] * y[0] + w[1] * y[1] + w[2] * y[2];
        max_rel_l = max_rel_l.max((lx - ly).abs() / lx.max(1e-3));
    }
    Err {
        max_de,
        mean_de: sum / a.len().max(1) as f64,
        max_rel_l,
    }
}

fn all_scenes() -> Vec<Scene> {
    let mut all = real_scenes();
    all.extend(scenes::synthetic_scenes(96, 54));
    all
}

/// `simd`: display luminance within 2·10⁻⁴ relative and ΔE₀₀ ≤ 0.02
/// (display-linear) on every hard case, in every adaptation state.
#[test]
fn simd_within_its_bound_on_the_hard_cases() {
    let d = display();
    for s in &all_scenes() {
        let px = sample(s, 17);
        for kind in StateKind::ALL {
            let fp = scenes::frame_params(s, kind, &d);
            let r = linear(&Reference, &fp, s, &px);
            let e = compare(&r, &linear(&Simd, &fp, s, &px));
            assert!(
                e.max_de <= 0.02 && e.max_rel_l <= 2e-4,
                "{} {}: ΔE {} L {}",
                s.name,
                kind.name(),
                e.max_de,
                e.max_rel_l
            );
            assert!(e.mean_de <= 1e-3);
        }
    }
}

/// The auto mode's choice respects `max_delta_e` (measured on the scene's
/// pixels, display-linear); at these budgets it never needs the reference
/// (`simd` meets them) and never picks a 2-D table (they map no faster than
/// `simd` since issue 13's fourth session, docs/PERFORMANCE.md).
#[test]
fn auto_respects_max_delta_e() {
    let d = display();
    for s in &all_scenes() {
        let px = sample(s, 23);
        for kind in StateKind::ALL {
            let fp = scenes::frame_params(s, kind, &d);
            let r = linear(&Reference, &fp, s, &px);
            for budget in [0.25f32, 0.5, 2.0] {
                let auto = Auto {
                    max_delta_e: budget,
                    lut_only: false,
                };
                let prepared = auto.prepare(&fp, &s.space);
                let dec = prepared.decisions();
                let mut out = vec![[0.0f32; 3]; px.len()];
                prepared.map(&px, OutputBuffer::DisplayLinear(&mut out));
                let e = compare(&r, &out);
                assert!(
                    e.max_de <= budget as f64,
                    "{} {} budget {budget}: {} chose {dec:?}",
                    s.name,
                    kind.name(),
                    e.max_de
                );
                assert!(
                    dec.strategy != "reference" && dec.lut_dims != 2,
                    "{} {} budget {budget}: chose {dec:?}",
                    s.name,
                    kind.name()
                );
            }
        }
    }
}

/// Issue 10: the white changes per frame and the kernels take it as a
/// frame parameter; with a tungsten white (von Kries on) the auto mode still
/// keeps its budget, and every strategy says it applied von Kries.
#[test]
fn auto_respects_max_delta_e_with_a_tungsten_white() {
    let d = display();
    let white = adaptone::model::chromatic::effective_white(
        adaptone::colour::Xy::new(0.44757, 0.40745),
        0.85,
    );
    for s in &all_scenes()[..4] {
        let px = sample(s, 29);
        for kind in StateKind::ALL {
            let base = scenes::frame_params(s, kind, &d);
            let frame = adaptone::model::AdaptedFrame {
                state: base.state,
                exposure: adaptone::units::Seconds(f64::INFINITY),
                black: false,
            };
            let fp = FrameParams::new(&frame, &d, white, &base.model);
            assert!(fp.von_kries.is_some());
            let r = linear(&Reference, &fp, s, &px);
            for budget in [0.5f32, 2.0] {
                let auto = Auto {
                    max_delta_e: budget,
                    lut_only: false,
                };
                let prepared = auto.prepare(&fp, &s.space);
                let dec = prepared.decisions();
                assert!(dec.von_kries, "{dec:?}");
                let mut out = vec![[0.0f32; 3]; px.len()];
                prepared.map(&px, OutputBuffer::DisplayLinear(&mut out));
                let e = compare(&r, &out);
                assert!(
                    e.max_de <= budget as f64,
                    "{} {} budget {budget}: {} chose {dec:?}",
                    s.name,
                    kind.name(),
                    e.max_de
                );
            }
        }
    }
}

/// Scene rods are dropped in daylight (B_rod ≈ 4·10⁻⁵) and kept in mesopic
/// states; von Kries is skipped for a D65 scene.
#[test]
fn per_frame_decisions() {
    let d = display();
    let tree = &real_scenes()[0];
    let p = ModelParams::default();
    let day = FrameParams::from_state(AdaptationState::steady(1000.0, 843.0, &p), &d, &p);
    let dec = Simd.prepare(&day, &tree.space).decisions();
    assert!(
        !dec.rods && dec.cones_only_colour && !dec.von_kries,
        "{dec:?}"
    );
    let meso = scenes::frame_params(tree, StateKind::Mesopic, &d);
    let dec = Simd.prepare(&meso, &tree.space).decisions();
    assert!(dec.rods && !dec.cones_only_colour, "{dec:?}");
    let dec = LutKernel(LutShape {
        m: 5,
        ratio_bits: Some(1),
    })
    .prepare(&meso, &tree.space)
    .decisions();
    assert_eq!(
        (dec.strategy, dec.lut_dims, dec.lut_per_octave),
        ("lut", 2, 32)
    );
    assert_eq!(
        Reference.prepare(&day, &tree.space).decisions().strategy,
        "reference"
    );
}

/// The tabulated formulas are exactly the reference's.
#[test]
fn reference_tone_is_the_reference() {
    let d = display();
    for s in &all_scenes()[..4] {
        let fp = scenes::frame_params(s, StateKind::AfterCut, &d);
        let m = s.space.to_xyz();
        for p in sample(s, 997) {
            let xyz = adaptone::model::input::sanitize_xyz(
                adaptone::colour::mat3_vec(&m, p.map(f64::from)),
                &fp.model,
            );
            let t = adaptone::model::pixel::trace(&fp, xyz);
            if t.l_d > 0.0 {
                let (l, e, f) = reference_tone(&fp, t.y, t.y_rod);
                assert_eq!((l, e, f), (t.l_d, t.e, t.f));
            }
        }
    }
}

/// The 8-bit encode table equals the reference quantisation.
#[test]
fn oetf8_table_is_exact() {
    use adaptone::model::output::quantize;
    for enc in [Encoding::Srgb, Encoding::Bt1886] {
        let t = Oetf8::new(enc);
        let mut x = 1e-9f32;
        while x < 1.5 {
            for v in [
                x,
                f32::from_bits(x.to_bits() + 1),
                f32::from_bits(x.to_bits() - 1),
            ] {
                assert_eq!(
                    t.encode(v) as u16,
                    quantize(enc.encode(v as f64), 8),
                    "{enc:?} {v:e}"
                );
            }
            x *= 1.000_9;
        }
        // Every code threshold, and one ulp below it.
        for k in 0..255u32 {
            let th = enc_decode(enc, (k as f64 + 0.5) / 255.0) as f32;
            for v in [
                th,
                f32::from_bits(th.to_bits() - 1),
                f32::from_bits(th.to_bits() + 1),
            ] {
                assert_eq!(
                    t.encode(v) as u16,
                    quantize(enc.encode(v as f64), 8),
                    "{enc:?} {v:e}"
                );
            }
        }
        for v in [f32::NAN, f32::INFINITY, -1.0, 0.0, -0.0] {
            assert_eq!(t.encode(v) as u16, quantize(enc.encode(v as f64), 8), "{v}");
        }
    }
}

fn enc_decode(enc: Encoding, v: f64) -> f64 {
    adaptone::metrics::decode(v, enc)
}

/// Map as a whole or in pieces split anywhere: identical bits.
#[test]
fn results_do_not_depend_on_the_split() {
    let d = display();
    let all = all_scenes();
    for s in [&all[0], &all[3]] {
        let fp = scenes::frame_params(s, StateKind::Mesopic, &d);
        let px = &s.pixels[..20_011];
        let kernels: Vec<Box<dyn Kernel>> = vec![
            Box::new(Simd),
            Box::new(LutKernel(LutShape {
                m: 4,
                ratio_bits: Some(0),
            })),
        ];
        for k in &kernels {
            let p = k.prepare(&fp, &s.space);
            let mut whole = vec![[0u8; 3]; px.len()];
            p.map(px, OutputBuffer::Encoded8(&mut whole, Encoding::Srgb));
            for cut in [1usize, 7, 9_999, 20_000] {
                let mut parts = vec![[0u8; 3]; px.len()];
                let (a, b) = parts.split_at_mut(cut);
                p.map(&px[..cut], OutputBuffer::Encoded8(a, Encoding::Srgb));
                p.map(&px[cut..], OutputBuffer::Encoded8(b, Encoding::Srgb));
                assert_eq!(whole, parts, "{} cut {cut}", k.name());
            }
            let mut lin_whole = vec![[0f32; 3]; px.len()];
            p.map(px, OutputBuffer::DisplayLinear(&mut lin_whole));
            let mut lin_parts = vec![[0f32; 3]; px.len()];
            for (a, b) in px.chunks(333).zip(lin_parts.chunks_mut(333)) {
                p.map(a, OutputBuffer::DisplayLinear(b));
            }
            assert!(
                lin_whole
                    .iter()
                    .zip(&lin_parts)
                    .all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits))
            );
        }
    }
}

fn assert_sane(out: &[[f32; 3]], what: &str) {
    for o in out {
        assert!(
            o.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v)),
            "{what}: {o:?}"
        );
    }
}

/// Every f16 value (NaN, ±Inf, denormals, negatives, 65504) through every
/// strategy: finite output in [0, 1].
#[test]
fn all_half_values_stay_finite() {
    let Some(s) = scenes::all_half_values(&data_dir()) else {
        panic!("AllHalfValues.exr missing")
    };
    let d = display();
    for kind in StateKind::ALL {
        let fp = scenes::frame_params(&s, kind, &d);
        for k in [
            &Simd as &dyn Kernel,
            &LutKernel(LutShape {
                m: 4,
                ratio_bits: Some(0),
            }),
            &Auto {
                max_delta_e: 0.5,
                lut_only: false,
            },
        ] {
            let out = linear(k, &fp, &s, &s.pixels);
            assert_sane(&out, k.name());
        }
    }
}

fn bits_pixel() -> impl Strategy<Value = [f32; 3]> {
    prop::array::uniform3(any::<u32>()).prop_map(|b| b.map(f32::from_bits))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// No NaN or Inf out of any fast strategy for any input bit pattern, in
    /// any pixel space and adaptation state; encoded output never panics.
    #[test]
    fn no_nan_or_inf_for_any_bits(px in prop::collection::vec(bits_pixel(), 1..70), st in 0usize..3, xyz in any::<bool>()) {
        let d = display();
        let p = ModelParams::default();
        let state = [
            AdaptationState::steady(1000.0, 843.0, &p),
            AdaptationState::steady(0.01, 0.0084, &p).advanced(500.0, 420.0, 1.0 / 30.0, &p),
            AdaptationState::steady(0.3, 0.25, &p),
        ][st];
        let fp = FrameParams::from_state(state, &d, &p);
        let space = if xyz { PixelSpace::Xyz } else { PixelSpace::LinearRgb(Primaries::BT2020) };
        for k in [&Simd as &dyn Kernel, &LutKernel(LutShape { m: 4, ratio_bits: Some(0) })] {
            let pk = k.prepare(&fp, &space);
            let mut out = vec![[0f32; 3]; px.len()];
            pk.map(&px, OutputBuffer::DisplayLinear(&mut out));
            for o in &out {
                prop_assert!(o.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v)), "{}: {:?}", k.name(), o);
            }
            let mut o8 = vec![[0u8; 3]; px.len()];
            pk.map(&px, OutputBuffer::Encoded8(&mut o8, Encoding::Bt1886));
            let mut o16 = vec![[0u16; 3]; px.len()];
            pk.map(&px, OutputBuffer::Encoded16(&mut o16, Encoding::Srgb.into()));
        }
    }

    /// The fast Y'CbCr statistic samples the reference's pixels at any
    /// stride, size and chroma layout (narrow, short and odd frames: partial
    /// cells, the per-lane path and the constant-lane path of 2 × 2 cells),
    /// within what its decode's error allows ([`stat_tolerance`]): the
    /// codes keep every cone luminance well above the validity floor, so
    /// the cone counts are equal, but saturated pixels' rod luminances
    /// cancel, down to 0 (issue 13: such a case failed the old fixed bound
    /// of 5·10⁻⁴ about once in a few thousand cases).
    #[test]
    fn fast_statistic_any_stride_and_size(
        w in 1usize..140,
        h in 1usize..8,
        chroma in 0usize..3,
        stride in 1usize..5,
        luma in prop::collection::vec(200u16..940, 140 * 8),
        chr in prop::collection::vec(448u16..576, 2 * 140 * 8),
    ) {
        let p = ModelParams::default();
        let chroma = [Chroma::Cs420, Chroma::Cs422, Chroma::Cs444][chroma];
        let (cw, ch) = chroma.plane_size(w, h);
        let planes = YuvPlanes {
            signal: hdr10_signal(),
            chroma,
            width: w,
            height: h,
            y: luma[..w * h].to_vec().into(),
            u: chr[..cw * ch].to_vec().into(),
            v: chr[cw * ch..2 * cw * ch].to_vec().into(),
        };
        let f = fast_statistic_yuv(&planes, stride, &p);
        let r = reference_statistic_yuv(&planes, stride, &p);
        prop_assert_eq!(f.valid_cone, r.valid_cone);
        prop_assert_eq!(f.valid_cone as usize, w.div_ceil(stride) * h.div_ceil(stride) - {
            // Cells whose pixel falls outside the picture give none.
            let mut out = 0;
            for cy in 0..h.div_ceil(stride) {
                for cx in 0..w.div_ceil(stride) {
                    let (dx, dy) = adaptone::model::statistic::cell_pixel(stride, cx, cy);
                    out += usize::from(cx * stride + dx >= w || cy * stride + dy >= h);
                }
            }
            out
        });
        let tol = stat_tolerance(&planes, stride, &p);
        prop_assert_eq!(tol.ambiguous[0], 0, "cone luminances near the floor: {:?}", tol);
        prop_assert!(f.valid_rod.abs_diff(r.valid_rod) <= tol.ambiguous[1], "{:?} vs {:?}, {:?}", f, r, tol);
        prop_assert!((f.g_cone / r.g_cone).ln().abs() <= tol.ln[0], "{:?} vs {:?}, {:?}", f, r, tol);
        prop_assert!((f.g_rod / r.g_rod).ln().abs() <= tol.ln[1], "{:?} vs {:?}, {:?}", f, r, tol);
    }

    /// The fused Y'CbCr pass accepts any u16 codes (even above the bit
    /// depth) and writes codes within 8 bits.
    #[test]
    fn fused_yuv_any_codes(codes in prop::collection::vec(any::<u16>(), 6 * 5 + 2 * 3 * 3), st in 0usize..3) {
        let d = display();
        let p = ModelParams::default();
        let state = [
            AdaptationState::steady(100.0, 84.0, &p),
            AdaptationState::dark(&p),
            AdaptationState::steady(0.3, 0.25, &p),
        ][st];
        let fp = FrameParams::from_state(state, &d, &p);
        let planes = YuvPlanes {
            signal: hdr10_signal(),
            chroma: Chroma::Cs420,
            width: 6,
            height: 5,
            y: codes[..30].to_vec().into(),
            u: codes[30..39].to_vec().into(),
            v: codes[39..48].to_vec().into(),
        };
        let out = FusedYuv::new(&fp, planes.signal).map(&planes, 2);
        prop_assert!(out.y.iter().chain(out.u.iter()).chain(out.v.iter()).all(|&c| c <= 255));
        let st = fast_statistic_yuv(&planes, 1, &p);
        prop_assert!(st.g_cone.is_finite() && st.g_rod.is_finite());
    }
}

/// HLG (BT.2100, nominal peak 1000 cd/m²) in the HDR10 signal's primaries and matrix.
fn hlg_signal() -> Signal {
    Signal {
        transfer: adaptone::colour::ycbcr::Transfer::Hlg { peak: 1000.0 },
        ..hdr10_signal()
    }
}

/// HDR10 planes of a real image, `w × h` (a crop), at its luminance scale.
fn hdr10_crop(s: &Scene, w: usize, h: usize) -> YuvPlanes {
    crop_planes(s, w, h, hdr10_signal(), Chroma::Cs420)
}

/// A real image as Y'CbCr planes of `signal` (BT.2020) and `chroma`.
fn crop_planes(s: &Scene, w: usize, h: usize, signal: Signal, chroma: Chroma) -> YuvPlanes {
    let to2020 = adaptone::colour::mat3_mul(&Primaries::BT2020.xyz_to_rgb(), &s.space.to_xyz());
    let mut px = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let p = s.pixels[(y * s.height / h) * s.width + x * s.width / w];
            px.push(adaptone::colour::mat3_vec(&to2020, p.map(f64::from)).map(|v| v as f32));
        }
    }
    encode_planes(&px, w, h, signal, chroma)
}

/// HDR10 4:2:0 planes of `w × h` from their codes.
fn hdr10_420(w: usize, h: usize, y: Vec<u16>, u: Vec<u16>, v: Vec<u16>) -> YuvPlanes {
    YuvPlanes {
        signal: hdr10_signal(),
        chroma: Chroma::Cs420,
        width: w,
        height: h,
        y: y.into(),
        u: u.into(),
        v: v.into(),
    }
}

/// The largest difference between two planes' codes, sample by sample.
fn max_code_diff(a: &[u16], b: &[u16]) -> u16 {
    a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap()
}

/// The fast statistic agrees with the reference statistic to 5·10⁻⁴.
#[test]
fn fast_statistic_matches_the_reference() {
    let p = ModelParams::default();
    let all = real_scenes();
    for s in &all {
        let planes = hdr10_crop(s, 201, 133);
        let a = fast_statistic_yuv(&planes, 1, &p);
        let b = reference_statistic_yuv(&planes, 1, &p);
        assert!(
            (a.g_cone / b.g_cone - 1.0).abs() <= 5e-4,
            "{}: {a:?} vs {b:?}",
            s.name
        );
        assert!(
            (a.g_rod / b.g_rod - 1.0).abs() <= 5e-4,
            "{}: {a:?} vs {b:?}",
            s.name
        );
        assert!(a.valid_cone.abs_diff(b.valid_cone) <= 2);
        assert_eq!(a, fast_statistic_yuv(&planes, 1, &p));
    }
}

/// The decimated statistic (`model.stat_stride`, docs/MODEL.md "The frame
/// statistic, decimated"): the fast one samples the reference's pixels
/// (within 5·10⁻⁴ of it, every chroma layout, odd sizes), and its effect on
/// the state and the picture stays within what docs/MODEL.md states: on the
/// real crops (321 × 321, a twentieth of a 1080p frame's pixels: the
/// sampling error is larger than on a whole frame) as HDR10 and HLG, G
/// moves by at most 3 % at stride 2 and 10 % at strides 3 and 4, and the
/// steady-state output (the `f64` reference model, display-linear) by ΔE₀₀
/// p99 ≤ 1 and mean ≤ 0.1 at stride 2 (the kernel budget's p99 and a third
/// of its mean). The max is not bounded: near-white highlights the gamut
/// mapping desaturates move by up to ΔE 3.4 for a G 0.75 % off.
#[test]
fn decimated_statistic_keeps_its_bounds() {
    let d = display();
    let p = ModelParams::default();
    let hlg = hlg_signal();
    let mut report = String::new();
    let (mut worst_p99, mut worst_mean) = (0.0f64, 0.0f64);
    let mut worst_g = Vec::new();
    for s in &real_scenes() {
        for (signal, chroma) in [
            (hdr10_signal(), Chroma::Cs420),
            (hdr10_signal(), Chroma::Cs422),
            (hdr10_signal(), Chroma::Cs444),
            (hlg, Chroma::Cs420),
        ] {
            // Odd sizes: partial cells and the per-lane path at the edges.
            let planes = crop_planes(s, s.width | 1, s.height | 1, signal, chroma);
            let full = reference_statistic_yuv(&planes, 1, &p);
            for (stride, bound) in [(2, 0.03), (3, 0.1), (4, 0.1)] {
                let what = format!(
                    "{} {:?} {chroma:?} stride {stride}",
                    s.name, signal.transfer
                );
                let r = reference_statistic_yuv(&planes, stride, &p);
                let f = fast_statistic_yuv(&planes, stride, &p);
                assert!(
                    (f.g_cone / r.g_cone - 1.0).abs() <= 5e-4
                        && (f.g_rod / r.g_rod - 1.0).abs() <= 5e-4,
                    "{what}: fast {f:?} vs reference {r:?}"
                );
                assert!(f.valid_cone.abs_diff(r.valid_cone) <= 2, "{what}");
                let moved = (r.g_cone / full.g_cone - 1.0)
                    .abs()
                    .max((r.g_rod / full.g_rod - 1.0).abs());
                report += &format!("{what}: G moved {moved:.2e}\n");
                worst_g.push((moved <= bound, what));
            }
        }
        // The picture at the steady state of each statistic.
        let planes = hdr10_crop(s, s.width | 1, s.height | 1);
        let px = planes.to_linear();
        let scene = Scene {
            space: PixelSpace::LinearRgb(Primaries::BT2020),
            pixels: px.clone(),
            ..s.clone()
        };
        let full = reference_statistic_yuv(&planes, 1, &p);
        let dec = reference_statistic_yuv(&planes, 2, &p);
        let fp = |st: adaptone::model::FrameStatistic| {
            FrameParams::from_state(AdaptationState::steady(st.g_cone, st.g_rod, &p), &d, &p)
        };
        let (mean, p99) = picture_delta_e(&fp(full), &fp(dec), &scene, &px);
        report += &format!("{}: ΔE mean {mean:.4} p99 {p99:.3}\n", s.name);
        worst_p99 = worst_p99.max(p99);
        worst_mean = worst_mean.max(mean);
    }
    eprintln!("{report}");
    assert!(
        worst_p99 <= 1.0 && worst_mean <= 0.1,
        "ΔE p99 {worst_p99} mean {worst_mean}"
    );
    for (ok, what) in worst_g {
        assert!(ok, "{what}: G moved past its bound");
    }
}

/// `model.stat_stride: auto` (docs/MODEL.md, "The frame statistic,
/// decimated") on a whole 2160p frame: the four real crops tiled 12 × 7
/// (each scene beside the others, the night one beside the day ones: a
/// frame of wide log range), as HDR10 4:2:0. Auto takes N = 4 there
/// (518 400 samples, as many as 1080p's N = 2). G moves by at most 3 %
/// from the full statistic, and the steady-state picture of each crop by
/// ΔE₀₀ p99 ≤ 1 and mean ≤ 0.1: the bounds of stride 2 on a crop
/// (measured: G 1.3 %, the rod's; p99 ≤ 0.26, mean ≤ 0.045).
#[test]
fn auto_stat_stride_keeps_its_bounds_on_a_2160p_frame() {
    use adaptone::model::statistic::StatStride;
    let (w, h) = (3840, 2160);
    let n = StatStride::Auto.for_size(w, h);
    assert_eq!(n, 4);
    let d = display();
    let p = ModelParams::default();
    let all = real_scenes();
    // Each scene in BT.2020, then tiled: tile (tx, ty) shows scene (tx + ty) mod 4.
    let bt2020: Vec<Vec<[f32; 3]>> = all
        .iter()
        .map(|s| {
            let m = adaptone::colour::mat3_mul(&Primaries::BT2020.xyz_to_rgb(), &s.space.to_xyz());
            s.pixels
                .iter()
                .map(|px| adaptone::colour::mat3_vec(&m, px.map(f64::from)).map(|v| v as f32))
                .collect()
        })
        .collect();
    let (tw, th) = (all[0].width, all[0].height);
    assert!(all.iter().all(|s| (s.width, s.height) == (tw, th)));
    let mut px = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let k = (x / tw + y / th) % all.len();
            px.push(bt2020[k][(y % th) * tw + x % tw]);
        }
    }
    let planes = encode_planes(&px, w, h, hdr10_signal(), Chroma::Cs420);
    let full = reference_statistic_yuv(&planes, 1, &p);
    let auto = reference_statistic_yuv(&planes, n, &p);
    let moved = (auto.g_cone / full.g_cone - 1.0)
        .abs()
        .max((auto.g_rod / full.g_rod - 1.0).abs());
    let fast = fast_statistic_yuv(&planes, n, &p);
    assert!(
        (fast.g_cone / auto.g_cone - 1.0).abs() <= 5e-4
            && (fast.g_rod / auto.g_rod - 1.0).abs() <= 5e-4,
        "fast {fast:?} vs reference {auto:?}"
    );
    let fp = |st: adaptone::model::FrameStatistic| {
        FrameParams::from_state(AdaptationState::steady(st.g_cone, st.g_rod, &p), &d, &p)
    };
    let (fa, fb) = (fp(full), fp(auto));
    let mut report = format!("2160p tiles, stride {n}: G moved {moved:.2e}\n");
    let (mut worst_p99, mut worst_mean) = (0.0f64, 0.0f64);
    for (s, lin) in all.iter().zip(&bt2020) {
        let scene = Scene {
            space: PixelSpace::LinearRgb(Primaries::BT2020),
            pixels: lin.clone(),
            ..s.clone()
        };
        let (mean, p99) = picture_delta_e(&fa, &fb, &scene, lin);
        report += &format!("{}: ΔE mean {mean:.4} p99 {p99:.3}\n", s.name);
        worst_p99 = worst_p99.max(p99);
        worst_mean = worst_mean.max(mean);
    }
    eprintln!("{report}");
    assert!(moved <= 0.03, "{report}");
    assert!(worst_p99 <= 1.0 && worst_mean <= 0.1, "{report}");
}

/// The fused 4:2:0 pass matches its reference: codes within ±1 (bound
/// stated in `kernel::yuv`), identical whatever the thread count.
#[test]
fn fused_yuv_matches_its_reference() {
    let d = display();
    let p = ModelParams::default();
    let all = real_scenes();
    for s in &all {
        let planes = hdr10_crop(s, 95, 63); // odd: partial blocks at the edges
        let st = reference_statistic_yuv(&planes, 1, &p);
        for state in [
            AdaptationState::steady(st.g_cone, st.g_rod, &p),
            AdaptationState::steady(0.3, 0.25, &p),
        ] {
            let fp = FrameParams::from_state(state, &d, &p);
            let r = reference_yuv420(&fp, &planes);
            let k = FusedYuv::new(&fp, planes.signal);
            let f = k.map(&planes, 1);
            assert_eq!(f, k.map(&planes, 3), "thread split");
            for (name, a, b) in [("Y", &r.y, &f.y), ("Cb", &r.u, &f.u), ("Cr", &r.v, &f.v)] {
                let worst = max_code_diff(a, b);
                assert!(worst <= 1, "{} {name}: off by {worst}", s.name);
            }
        }
    }
}

/// HLG (its OOTF per pixel in `f32`) and 4:2:2 / 4:4:4 input take the same
/// fused pass and fast statistic as PQ 4:2:0 (issue 13), within the same
/// bounds: codes within ±1 of `reference_yuv420` (which decodes every pixel
/// with the `f64` reference, nearest chroma) and the statistic within
/// 5·10⁻⁴, on odd-sized crops in two states.
#[test]
fn fused_pass_takes_hlg_and_every_chroma_within_its_bounds() {
    let d = display();
    let p = ModelParams::default();
    let hlg = hlg_signal();
    for s in &real_scenes() {
        for (signal, chroma) in [
            (hlg, Chroma::Cs420),
            (hlg, Chroma::Cs422),
            (hdr10_signal(), Chroma::Cs422),
            (hdr10_signal(), Chroma::Cs444),
        ] {
            let what = format!("{} {:?} {:?}", s.name, signal.transfer, chroma);
            let planes = crop_planes(s, 95, 63, signal, chroma);
            let st = fast_statistic_yuv(&planes, 1, &p);
            let rs = reference_statistic_yuv(&planes, 1, &p);
            assert!(
                (st.g_cone / rs.g_cone - 1.0).abs() <= 5e-4
                    && (st.g_rod / rs.g_rod - 1.0).abs() <= 5e-4,
                "{what}: {st:?} vs {rs:?}"
            );
            for state in [
                AdaptationState::steady(rs.g_cone, rs.g_rod, &p),
                AdaptationState::steady(0.3, 0.25, &p),
            ] {
                let fp = FrameParams::from_state(state, &d, &p);
                let r = reference_yuv420(&fp, &planes);
                let k = FusedYuv::new(&fp, planes.signal);
                let f = k.map(&planes, 1);
                assert_eq!(f, k.map(&planes, 3), "{what}: thread split");
                for (name, a, b) in [("Y", &r.y, &f.y), ("Cb", &r.u, &f.u), ("Cr", &r.v, &f.v)] {
                    assert_eq!(a.len(), b.len(), "{what} {name}");
                    let worst = max_code_diff(a, b);
                    assert!(worst <= 1, "{what} {name}: off by {worst}");
                }
            }
        }
    }
}

/// `kernel: { mode: auto, max_delta_e: 0.5 }` deserialises; unknown keys are errors.
#[test]
fn kernel_config_from_yaml() {
    use adaptone::kernel::{KernelConfig, KernelMode};
    let c: KernelConfig = serde_saphyr::from_str("mode: auto\nmax_delta_e: 0.5\n").unwrap();
    assert_eq!(
        c,
        KernelConfig {
            mode: KernelMode::Auto,
            max_delta_e: 0.5
        }
    );
    let c: KernelConfig = serde_saphyr::from_str("mode: lut\n").unwrap();
    assert_eq!(c.mode, KernelMode::Lut);
    assert_eq!(c.max_delta_e, 0.5);
    assert!(serde_saphyr::from_str::<KernelConfig>("mode: simd\nmax_de: 1\n").is_err());
    assert!(serde_saphyr::from_str::<KernelConfig>("mode: fastest\n").is_err());
    assert!(
        KernelConfig {
            mode: KernelMode::Auto,
            max_delta_e: -1.0
        }
        .validate()
        .is_err()
    );
}

/// The baseline build of the fast paths gives the same bits as the
/// dispatched one (AVX2+FMA here).
#[test]
fn every_instruction_set_gives_the_same_bits() {
    use adaptone::kernel::fast::Isa;
    use adaptone::kernel::simd::PreparedSimd;
    let d = display();
    let all = all_scenes();
    for s in [&all[0], &all[3], &all[6]] {
        let fp = scenes::frame_params(s, StateKind::AfterCut, &d);
        let p = PreparedSimd::new(&fp, &s.space);
        let px = sample(s, 41);
        let mut a = vec![[0f32; 3]; px.len()];
        let mut b = vec![[0f32; 3]; px.len()];
        p.map_isa(Isa::Baseline, &px, OutputBuffer::DisplayLinear(&mut a));
        p.map_isa(Isa::Avx512, &px, OutputBuffer::DisplayLinear(&mut b));
        assert!(
            a.iter()
                .zip(&b)
                .all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits)),
            "{}",
            s.name
        );
    }
}

/// The linear frame's one pass into 8-bit 4:2:0 (`kernel::yuv420`, taken
/// by EXR and other linear frames going to SDR video) matches the fused pass's
/// reference within ±1 code on odd-sized crops (edge strips included), for
/// `simd` and the 2-D table (±3).
#[test]
fn linear_420_pass_matches_its_reference() {
    let d = display();
    let p = ModelParams::default();
    for s in &real_scenes() {
        let planes = hdr10_crop(s, 97, 61);
        let linear = planes.to_linear();
        let space = PixelSpace::LinearRgb(Primaries::BT2020);
        let st = reference_statistic_yuv(&planes, 1, &p);
        for state in [
            AdaptationState::steady(st.g_cone, st.g_rod, &p),
            AdaptationState::steady(0.3, 0.25, &p),
        ] {
            let fp = FrameParams::from_state(state, &d, &p);
            let r = reference_yuv420(&fp, &planes);
            for (kernel, bound) in [
                (&Simd as &dyn Kernel, 1u16),
                (
                    &LutKernel(LutShape {
                        m: 5,
                        ratio_bits: Some(1),
                    }) as &dyn Kernel,
                    3,
                ),
            ] {
                let prepared = kernel.prepare(&fp, &space);
                let mut out = FusedYuv::empty_output(1, 1, fp.display.peak);
                assert!(prepared.map_yuv420_8(&linear, planes.width, planes.height, &mut out));
                let out = out.widen();
                for (name, a, b) in [
                    ("Y", &r.y, &out.y),
                    ("Cb", &r.u, &out.u),
                    ("Cr", &r.v, &out.v),
                ] {
                    assert_eq!(a.len(), b.len());
                    let worst = max_code_diff(a, b);
                    assert!(
                        worst <= bound,
                        "{} {name} {}: off by {worst}",
                        s.name,
                        kernel.name()
                    );
                }
            }
        }
        // The reference kernel has no such pass.
        let fp = FrameParams::from_state(AdaptationState::steady(1.0, 1.0, &p), &d, &p);
        let mut out = FusedYuv::empty_output(1, 1, 100.0);
        assert!(
            !Reference
                .prepare(&fp, &space)
                .map_yuv420_8(&linear, 97, 61, &mut out)
        );
    }
}

/// The linear 4:2:0 pass on the hard cases, against the `f64` model per
/// pixel (BT.1886, BT.709 matrix, Cb/Cr the mean of the block's unquantised
/// values): NaN/±Inf/negative blocks, PQ's 10 000 cd/m² and beyond,
/// saturated BT.2020 primaries and secondaries over 0.01 … 10⁴ cd/m², and
/// near-black, in a steady, a dark (0.01 cd/m²) and a bright (10⁴ cd/m²)
/// state: `simd` stays within ±1 code (the bound of the fused pass).
#[test]
fn linear_420_pass_keeps_its_bound_on_the_hard_cases() {
    use adaptone::colour::ycbcr::{YuvMatrix, YuvRange};
    use adaptone::model::output::encode_rgb;
    let p = ModelParams::default();
    let d = display();
    let (w, h) = (64, 48);
    let prim = [
        [1.0f32, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
    ];
    let px: Vec<[f32; 3]> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            match y / 8 {
                // NaN / Inf / negative blocks, next to ordinary pixels.
                0 => match x % 8 {
                    0 => [f32::NAN, 1.0, 1.0],
                    1 => [f32::INFINITY, 5.0, 5.0],
                    2 => [1.0, f32::NEG_INFINITY, 1.0],
                    3 => [-3.0, 10.0, 10.0],
                    4 => [0.0; 3],
                    _ => [20.0, 20.0, 20.0],
                },
                // 10 000 cd/m² and beyond.
                1 => [1e4 * (1.0 + x as f32), 1e4, 5e3],
                // Near black.
                2 => [1e-4 * (1 + x) as f32; 3],
                // Saturated BT.2020 primaries and secondaries, 0.01 … 10⁴.
                _ => {
                    let l = 10f32.powf(-2.0 + 6.0 * x as f32 / (w - 1) as f32);
                    prim[(y - 24) % 7].map(|c| c * l)
                }
            }
        })
        .collect();
    let space = PixelSpace::LinearRgb(Primaries::BT2020);
    let to_xyz = space.to_xyz();
    let mut worst = 0u16;
    for (g_cone, g_rod) in [(50.0, 45.0), (0.01, 0.012), (1e4, 9e3)] {
        let fp = FrameParams::from_state(AdaptationState::steady(g_cone, g_rod, &p), &d, &p);
        // The reference, per pixel.
        let (cw, ch) = (w / 2, h / 2);
        let mut ry = vec![0u16; w * h];
        let mut acc = vec![[0.0f64; 2]; cw * ch];
        for (i, q) in px.iter().enumerate() {
            let xyz = adaptone::colour::mat3_vec(&to_xyz, q.map(f64::from));
            let rgb = adaptone::model::reference_display_linear(&fp, xyz);
            let ycc = YuvMatrix::Bt709.from_rgb(encode_rgb(rgb, Encoding::Bt1886));
            ry[i] = YuvRange::Limited.quantise(ycc, 8)[0];
            let a = &mut acc[(i / w / 2) * cw + (i % w) / 2];
            a[0] += ycc[1] / 4.0;
            a[1] += ycc[2] / 4.0;
        }
        let prepared = Simd.prepare(&fp, &space);
        let mut out = FusedYuv::empty_output(1, 1, fp.display.peak);
        assert!(prepared.map_yuv420_8(&px, w, h, &mut out));
        let out = out.widen();
        let mut off = max_code_diff(&ry, &out.y);
        for (i, a) in acc.iter().enumerate() {
            let q = YuvRange::Limited.quantise([0.0, a[0], a[1]], 8);
            off = off
                .max(q[1].abs_diff(out.u[i]))
                .max(q[2].abs_diff(out.v[i]));
        }
        assert!(off <= 1, "state G = {g_cone}: codes off by {off}");
        worst = worst.max(off);
    }
    eprintln!("linear 4:2:0 pass on the hard cases: codes within ±{worst}");
}

/// The interpolating pass decides block by block: on a frame whose smooth
/// and textured 2×2 blocks are mixed at random (so that most groups of
/// blocks are partly smooth, and the pass packs their lanes), every
/// textured block's codes equal the exact pass's bit for bit (packing moves
/// lanes, never their values); the smooth blocks stay within ±2 codes of
/// the reference, and some of them are interpolated; the result does not
/// depend on the thread split. Tiny and odd sizes (no whole group of
/// blocks, edges only) stay within ±2 too.
#[test]
fn interpolating_pass_decides_block_by_block() {
    let d = display();
    let p = ModelParams::default();
    let (w, h) = (257, 131);
    let (cw, ch) = Chroma::Cs420.plane_size(w, h);
    let mut s: u64 = 5;
    let mut next = move || {
        s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        (s >> 33) as u32
    };
    // Per block: smooth (spans ≤ 7 codes) seven times in ten, else 30–69 codes.
    let spans: Vec<u16> = (0..cw * ch)
        .map(|_| {
            if next() % 10 < 7 {
                (next() % 8) as u16
            } else {
                30 + (next() % 40) as u16
            }
        })
        .collect();
    let offs: Vec<u32> = (0..w * h).map(|_| next() % 4).collect();
    let y: Vec<u16> = (0..w * h)
        .map(|i| {
            let (x, yy) = (i % w, i / w);
            let span = spans[(yy / 2) * cw + x / 2];
            // A ramp from dark to bright across the row, each pixel at
            // 0, ⅓, ⅔ or all of its block's span above the block's base.
            let base = 120 + (x / 2 * 2 * 700 / w) as u16;
            base + (span as u32 * offs[i] / 3) as u16
        })
        .collect();
    let u: Vec<u16> = (0..cw * ch)
        .map(|i| 380 + ((i / cw) * 260 / ch) as u16)
        .collect();
    let v: Vec<u16> = (0..cw * ch)
        .map(|i| 640 - ((i % cw) * 260 / cw) as u16)
        .collect();
    let planes = hdr10_420(w, h, y, u, v);
    let st = reference_statistic_yuv(&planes, 1, &p);
    let fp = FrameParams::from_state(AdaptationState::steady(st.g_cone, st.g_rod, &p), &d, &p);
    let r = reference_yuv420(&fp, &planes);
    let exact = FusedYuv::new(&fp, planes.signal).map(&planes, 1);
    let k = FusedYuv::interpolating(&fp, planes.signal);
    let f = k.map(&planes, 1);
    assert_eq!(f, k.map(&planes, 2), "thread split");
    let (mut textured, mut interpolated) = (0, 0);
    for by in 0..ch {
        for bx in 0..cw {
            let px: Vec<usize> = [(0, 0), (1, 0), (0, 1), (1, 1)]
                .iter()
                .map(|(dx, dy)| (2 * by + dy).min(h - 1) * w + (2 * bx + dx).min(w - 1))
                .collect();
            let ci = by * cw + bx;
            let same = px.iter().all(|&i| f.y[i] == exact.y[i])
                && f.u[ci] == exact.u[ci]
                && f.v[ci] == exact.v[ci];
            if spans[ci] >= 30 {
                textured += 1;
                assert!(
                    same,
                    "textured block ({bx}, {by}) differs from the exact pass"
                );
            } else if !same {
                interpolated += 1;
            }
            for &i in &px {
                assert!(
                    f.y[i].abs_diff(r.y[i]) <= 2,
                    "block ({bx}, {by}): Y off the reference"
                );
            }
            assert!(f.u[ci].abs_diff(r.u[ci]) <= 2 && f.v[ci].abs_diff(r.v[ci]) <= 2);
        }
    }
    // Tiny and odd sizes: no whole group, one, a group and a strip, edges.
    for (w, h) in [
        (1, 1),
        (2, 2),
        (3, 1),
        (31, 3),
        (32, 2),
        (33, 5),
        (48, 4),
        (66, 7),
    ] {
        let (cw, ch) = Chroma::Cs420.plane_size(w, h);
        let y = (0..w * h)
            .map(|i| 300 + (i % 7) as u16 + 3 * (i / w) as u16)
            .collect();
        let small = hdr10_420(w, h, y, vec![470; cw * ch], vec![560; cw * ch]);
        let r = reference_yuv420(&fp, &small);
        let f = k.map(&small, 1);
        assert_eq!(f, k.map(&small, 2), "{w}×{h}: thread split");
        for (a, b) in [(&f.y, &r.y), (&f.u, &r.u), (&f.v, &r.v)] {
            assert!(max_code_diff(a, b) <= 2, "{w}×{h}: off the reference");
        }
    }
    println!(
        "{textured} textured blocks equal the exact pass; {interpolated} smooth blocks differ from it"
    );
    assert!(textured > 1000, "too few textured blocks: {textured}");
    assert!(interpolated > 0, "nothing was interpolated");
}

/// The interpolating fused pass (`FusedYuv::interpolating`, the pipeline's
/// at the default budget): smooth 2×2 blocks are evaluated at their luma
/// ends and interpolated in Y'. On the real crops as HDR10 and HLG 4:2:0 (in two
/// states) and on smooth ramps that cross the display's clips and gamut
/// boundary, its codes stay within ±2 of `reference_yuv420` and differ from
/// the exact pass's in at most 1 % of the samples (by at most 2 codes); it
/// gives the same bits for any thread split; and on the ramps it does
/// interpolate (some of their codes differ from the exact pass's).
#[test]
fn interpolating_fused_pass_keeps_its_bounds() {
    let d = display();
    let p = ModelParams::default();
    let (w, h) = (257, 131); // odd: edge strips and an odd strip count
    let mut frames: Vec<(String, YuvPlanes)> = Vec::new();
    for s in &real_scenes() {
        frames.push((s.name.clone(), hdr10_crop(s, w, h)));
        let hlg = crop_planes(s, w, h, hlg_signal(), Chroma::Cs420);
        frames.push((format!("{} HLG", s.name), hlg));
    }
    // Ramps: luma rising across the row from near black to bright, with a
    // checker of 7 codes on top (every 2×2 block spans 7 codes, inside the
    // pass's range of 8), and saturated and neutral chroma per band of rows;
    // the bright saturated bands leave the BT.709 gamut and clip.
    let (cw, ch) = Chroma::Cs420.plane_size(w, h);
    let chroma = [
        (512u16, 512u16),
        (420, 880),
        (880, 420),
        (300, 300),
        (700, 200),
    ];
    let band = |cy: usize| chroma[cy * chroma.len() / ch];
    for (lo, span) in [(64u16, 300usize), (380, 420)] {
        let y: Vec<u16> = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                lo + (x * span / w) as u16 + 7 * ((x + y) % 2) as u16
            })
            .collect();
        let u = (0..cw * ch).map(|i| band(i / cw).0).collect();
        let v = (0..cw * ch).map(|i| band(i / cw).1).collect();
        let planes = hdr10_420(w, h, y, u, v);
        frames.push((format!("ramp from code {lo}"), planes));
    }
    let mut ramp_differ = 0;
    for (name, planes) in &frames {
        let st = reference_statistic_yuv(planes, 1, &p);
        for state in [
            AdaptationState::steady(st.g_cone, st.g_rod, &p),
            AdaptationState::steady(0.3, 0.25, &p),
        ] {
            let fp = FrameParams::from_state(state, &d, &p);
            let r = reference_yuv420(&fp, planes);
            let exact = FusedYuv::new(&fp, planes.signal).map(planes, 1);
            let k = FusedYuv::interpolating(&fp, planes.signal);
            assert_eq!(k.name(), "fused-simd-interp");
            let f = k.map(planes, 1);
            assert_eq!(f, k.map(planes, 3), "{name}: thread split");
            let (mut differ, mut n, mut worst_exact) = (0usize, 0usize, 0u16);
            for (plane, a, b, e) in [
                ("Y", &r.y, &f.y, &exact.y),
                ("Cb", &r.u, &f.u, &exact.u),
                ("Cr", &r.v, &f.v, &exact.v),
            ] {
                let worst = max_code_diff(a, b);
                assert!(worst <= 2, "{name} {plane}: off the reference by {worst}");
                worst_exact = worst_exact.max(max_code_diff(e, b));
                differ += b.iter().zip(e.iter()).filter(|(x, y)| x != y).count();
                n += b.len();
            }
            println!(
                "{name}, A {:.3}: {differ} of {n} codes differ from the exact pass, by at most {worst_exact}",
                state.a_cone
            );
            assert!(
                worst_exact <= 2,
                "{name}: off the exact pass by {worst_exact}"
            );
            assert!(differ * 100 <= n, "{name}: {differ} of {n} codes differ");
            if name.starts_with("ramp") {
                ramp_differ += differ;
            }
        }
    }
    assert!(ramp_differ > 0, "nothing was interpolated on the ramps");
}

//! HDR display targets in the `f64` model (issue 11): the PQ/HLG encodings,
//! the gamut of the target, the round trip of a PQ 1000 cd/m² input on a
//! 1000 cd/m² display (ΔE_ITP, BT.2124), and the order of a 4000 cd/m²
//! master's highlights on a 1000 cd/m² display.

use adaptone::colour::transfer::{pq_decode, pq_encode};
use adaptone::colour::ycbcr::Transfer;
use adaptone::colour::{Primaries, mat3_vec};
use adaptone::metrics::itp::delta_e_itp;
use adaptone::model::output::{encode_output, quantize};
use adaptone::model::{
    AdaptationState, Display, DisplayParams, DisplayPreset, DisplayPrimaries, FrameParams,
    ModelParams, OutputEncoding, pixel, reference_display_linear,
};

const ROD_RATIO_D65: f64 = 0.8433;

fn hdr10() -> Display {
    DisplayPreset::Hdr10_1000.display()
}

fn frame(d: &Display, a: f64) -> FrameParams {
    let p = ModelParams::default();
    let dp = DisplayParams::new(d, &p);
    FrameParams::from_state(AdaptationState::steady(a, ROD_RATIO_D65 * a, &p), &dp, &p)
}

/// Display light (cd/m², BT.2020 RGB) of display-linear container RGB (S20).
fn light(fp: &FrameParams, rgb: [f64; 3]) -> [f64; 3] {
    let d = &fp.display;
    rgb.map(|c| d.black + (d.peak - d.black) * c)
}

/// Scene XYZ of absolute BT.2020 RGB.
fn xyz_of_2020(rgb: [f64; 3]) -> [f64; 3] {
    mat3_vec(&Primaries::BT2020.rgb_to_xyz(), rgb)
}

#[test]
fn presets_are_what_the_docs_say() {
    let d = hdr10();
    assert_eq!((d.peak, d.black), (1000.0, 0.005));
    assert_eq!(d.primaries, DisplayPrimaries::Bt2020);
    assert!(d.is_hdr() && d.validate().is_ok());
    assert_eq!(DisplayPreset::Sdr.display(), Display::default());
    let h = DisplayPreset::Hlg1000.display();
    assert!(h.is_hdr() && h.validate().is_ok());
    // PQ cannot code more than 10 000 cd/m².
    assert!(
        Display {
            peak: 12_000.0,
            ..d
        }
        .validate()
        .is_err()
    );
}

/// White (display-linear 1) is the peak's PQ signal, black the black's; HLG
/// white on its nominal peak is signal 1 (BT.2100); the decoders give the
/// light back.
#[test]
fn pq_and_hlg_encode_the_display_model_light() {
    for preset in [DisplayPreset::Hdr10_1000, DisplayPreset::Hlg1000] {
        let fp = frame(&preset.display(), 40.0);
        let enc = preset.display().transfer.unwrap().encoding();
        let d = &fp.display;
        let w = encode_output([1.0; 3], enc, d);
        let k = encode_output([0.0; 3], enc, d);
        let t = enc.transfer(d.peak);
        match enc {
            OutputEncoding::Pq => {
                assert_eq!(w, [pq_encode(1000.0); 3]);
                assert_eq!(k, [pq_encode(0.005); 3]);
            }
            OutputEncoding::Hlg => assert!(w.iter().all(|v| (v - 1.0).abs() < 1e-7), "{w:?}"),
            _ => unreachable!(),
        }
        // Colours inside HLG's signal range too ([1, 0.5, 0] at the peak is
        // not: see `hlg_and_pq_targets_show_the_same_light`).
        for rgb in [[0.3, 0.1, 0.02], [0.8, 0.4, 0.0], [0.001, 0.002, 0.5]] {
            let back = t.decode(encode_output(rgb, enc, d));
            let want = light(&fp, rgb);
            for c in 0..3 {
                assert!(
                    (back[c] - want[c]).abs() <= 1e-9 * want[c].max(1.0),
                    "{rgb:?}: {back:?} vs {want:?}"
                );
            }
        }
    }
}

/// A saturated BT.2020 green is outside BT.709: the SDR display desaturates
/// it, the BT.2020 display keeps it; a P3 panel in the BT.2020 container
/// lands inside P3 (its BT.2020 RGB maps back into P3's cube).
#[test]
fn gamut_mapping_maps_into_the_targets_primaries() {
    let green = xyz_of_2020([0.0, 20.0, 0.0]);
    let sdr = frame(&Display::default(), 40.0);
    let hdr = frame(&hdr10(), 40.0);
    let p3 = frame(
        &Display {
            primaries: DisplayPrimaries::P3,
            ..hdr10()
        },
        40.0,
    );
    let out_sdr = reference_display_linear(&sdr, green);
    let out_hdr = reference_display_linear(&hdr, green);
    let out_p3 = reference_display_linear(&p3, green);
    // In BT.2020 the mapped green stays a primary: R, B only what the
    // display's black (0.005 of 1000 cd/m²) costs in saturation.
    assert!(
        out_hdr[0] < 1e-4 && out_hdr[2] < 1e-4 && out_hdr[1] > 0.01,
        "{out_hdr:?}"
    );
    // BT.709 cannot show it: desaturated toward grey until R reaches 0,
    // which lifts blue.
    assert!(out_sdr[0].abs() < 1e-12 && out_sdr[2] > 1e-3, "{out_sdr:?}");
    // P3: a BT.2020 container value whose P3 coordinates are inside [0, 1].
    let to_p3 = adaptone::colour::mat3_mul(
        &Primaries::P3_D65.xyz_to_rgb(),
        &Primaries::BT2020.rgb_to_xyz(),
    );
    let in_p3 = mat3_vec(&to_p3, out_p3);
    assert!(
        in_p3.iter().all(|c| (-1e-9..=1.0 + 1e-9).contains(c)),
        "{in_p3:?}"
    );
    // P3's green is not BT.2020's: it has some blue in BT.2020 coordinates.
    assert!(
        out_p3[2] > 1e-3,
        "P3 green is not BT.2020 green: {out_p3:?}"
    );
}

/// The default SDR display keeps the BT.709 constants of S20/S21 bit for bit
/// (the regression goldens depend on it).
#[test]
fn the_sdr_display_keeps_its_constants() {
    let d = DisplayParams::new(&Display::default(), &ModelParams::default());
    assert_eq!(d.xyz_to_gamut, *adaptone::model::output::XYZ_TO_BT709);
    assert_eq!(d.gamut_y, adaptone::colour::gamut::BT709_Y);
    assert!(d.gamut_to_container.is_none() && d.is_sdr_bt709());
    assert!(!DisplayParams::new(&hdr10(), &ModelParams::default()).is_sdr_bt709());
}

/// Test colours of a PQ 1000 cd/m² master: greys from 0.05 to 1000 cd/m²
/// (half-octave steps) and BT.2020 colours (primaries, secondaries and their
/// half-saturated mixes) at 1, 10, 100 and 500 cd/m² of luminance, as
/// absolute BT.2020 RGB with no channel above the master's 1000 cd/m²
/// (a pure blue of 500 cd/m² would need 8457), each quantised to 10-bit PQ
/// as the input video would be.
fn master_colours() -> Vec<[f64; 3]> {
    let q = |rgb: [f64; 3]| rgb.map(|c| pq_decode((pq_encode(c) * 1023.0).round() / 1023.0));
    let mut out = Vec::new();
    let mut y: f64 = 0.05;
    while y <= 1000.0 {
        out.push(q([y; 3]));
        y *= 2f64.sqrt();
    }
    let dirs = [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 1.0],
        [1.0, 0.0, 1.0],
    ];
    let w = Primaries::BT2020.rgb_to_xyz()[1];
    for lum in [1.0, 10.0, 100.0, 500.0] {
        for d in dirs {
            for sat in [1.0, 0.5] {
                let rgb = d.map(|c| (1.0 - sat) + sat * c);
                let yy = w[0] * rgb[0] + w[1] * rgb[1] + w[2] * rgb[2];
                let c = rgb.map(|c| c * lum / yy);
                if c.iter().all(|v| *v <= 1000.0) {
                    out.push(q(c));
                }
            }
        }
    }
    out
}

/// ΔE_ITP statistics (median, 95th percentile, max) of the model's output
/// light, 10-bit PQ quantised, against the master.
fn round_trip(a: f64) -> (f64, f64, f64) {
    let fp = frame(&hdr10(), a);
    let mut de: Vec<f64> = master_colours()
        .iter()
        .map(|rgb| {
            let out = reference_display_linear(&fp, xyz_of_2020(*rgb));
            let sig = encode_output(out, OutputEncoding::Pq, &fp.display);
            let shown = sig.map(|v| pq_decode(quantize(v, 10) as f64 / 1023.0));
            delta_e_itp(*rgb, shown)
        })
        .collect();
    de.sort_by(f64::total_cmp);
    let n = de.len();
    (de[n / 2], de[(n * 95) / 100], de[n - 1])
}

/// Round trip (issue 11): a PQ 1000 cd/m² master on the 1000 cd/m² HDR10
/// display, the eye steadily adapted. Adapted as the display's observer is
/// (40 cd/m²), the scene and display responses coincide (mapping case
/// `contained`, slope 1, offset 0) and the model is an identity but for the
/// display's black and the mesopic desaturation of the rods: ΔE_ITP median
/// 0.00, 95th percentile 0.69, max 1.63 (saturated colours), see
/// docs/SIMULATIONS.md. Adapted to 200 cd/m², the eye sees everything
/// 2.9× darker than the display's observer would: median 61.
#[test]
fn pq_1000_round_trip_differs_by_the_documented_delta_e_itp() {
    let (med, p95, max) = round_trip(40.0);
    eprintln!("A = 40 cd/m²: ΔE_ITP median {med:.2}, p95 {p95:.2}, max {max:.2}");
    assert!(med <= 0.1 && p95 <= 1.0 && max <= 2.0, "{med} {p95} {max}");
    let (med, p95, max) = round_trip(200.0);
    eprintln!("A = 200 cd/m²: ΔE_ITP median {med:.1}, p95 {p95:.1}, max {max:.1}");
    assert!((40.0..=80.0).contains(&med), "{med}");
    // Greys: the darkening factor is the same at every level (slope 1 in
    // response, the same σ ratio), 0.341 of the input.
    let fp = frame(&hdr10(), 200.0);
    for l in [1.0, 20.0, 400.0] {
        let y = light(&fp, reference_display_linear(&fp, xyz_of_2020([l; 3])))[1];
        assert!((y / l - 0.341).abs() < 0.01, "{l} -> {y}");
    }
    // The display observer's own state reproduces a mid grey's luminance
    // more closely than a state adapted far away (the model's premise).
    let grey = |a: f64| {
        let fp = frame(&hdr10(), a);
        let out = reference_display_linear(&fp, xyz_of_2020([40.0; 3]));
        light(&fp, out)[1]
    };
    let (near, far) = (grey(40.0), grey(4000.0));
    assert!((near - 40.0).abs() < (far - 40.0).abs(), "{near} vs {far}");
}

/// Output luminance of display-linear container RGB.
fn out_y(fp: &FrameParams, rgb: [f64; 3]) -> f64 {
    let l = light(fp, rgb);
    let w = Primaries::BT2020.rgb_to_xyz()[1];
    w[0] * l[0] + w[1] * l[1] + w[2] * l[2]
}

/// A 4000 cd/m² master on a 1000 cd/m² display keeps its highlights
/// ordered: output luminance never decreases as input luminance rises
/// (greys and saturated BT.2020 colours, 0.01 to 4000 cd/m²), for eyes
/// adapted from dim to bright, and stays at or below the peak.
#[test]
fn a_4000_master_keeps_its_highlights_ordered_on_1000() {
    let w = Primaries::BT2020.rgb_to_xyz()[1];
    for a in [1.0, 40.0, 400.0, 4000.0] {
        let fp = frame(&hdr10(), a);
        for dir in [
            [1.0, 1.0, 1.0],
            [1.0, 0.2, 0.1],
            [0.1, 1.0, 0.2],
            [0.2, 0.3, 1.0],
        ] {
            let yy = w[0] * dir[0] + w[1] * dir[1] + w[2] * dir[2];
            let mut prev = f64::NEG_INFINITY;
            let mut distinct_above_1000 = 0;
            let mut last = None;
            for k in 0..=1200 {
                let lum = 0.01 * (4000.0f64 / 0.01).powf(k as f64 / 1200.0);
                let rgb = dir.map(|c| c * lum / yy);
                let out = reference_display_linear(&fp, xyz_of_2020(rgb));
                let y = out_y(&fp, out);
                assert!(
                    y >= prev - 1e-9,
                    "A {a}, {dir:?}: {lum} cd/m² → {y} < {prev}"
                );
                assert!(y <= 1000.0 * (1.0 + 1e-12), "above the peak: {y}");
                if lum > 1000.0 && last.is_some_and(|l| y > l) {
                    distinct_above_1000 += 1;
                }
                last = Some(y);
                prev = y;
            }
            // A bright-adapted eye keeps detail in the highlights (not all clipped).
            if a >= 400.0 {
                assert!(
                    distinct_above_1000 > 100,
                    "A {a}, {dir:?}: {distinct_above_1000}"
                );
            }
        }
    }
    // The per-pixel model itself is monotone too (the S15 inverse): the
    // scene response of the brightest grey maps to the display's white.
    let fp = frame(&hdr10(), 4000.0);
    let t = pixel::trace(&fp, xyz_of_2020([4000.0; 3]));
    assert!(t.l_d <= fp.display.l_clip);
}

/// The HLG target's decoded display light matches the PQ target's for the
/// same scene (the same display model, another encoding), within the 10-bit
/// quantisation of either.
#[test]
fn hlg_and_pq_targets_show_the_same_light() {
    let pq = frame(&hdr10(), 40.0);
    let hlg = frame(&DisplayPreset::Hlg1000.display(), 40.0);
    let h = Transfer::Hlg { peak: 1000.0 };
    for rgb in master_colours() {
        let a = reference_display_linear(&pq, xyz_of_2020(rgb));
        let b = reference_display_linear(&hlg, xyz_of_2020(rgb));
        assert_eq!(a, b, "same display model");
        let sp = encode_output(a, OutputEncoding::Pq, &pq.display)
            .map(|v| pq_decode(quantize(v, 10) as f64 / 1023.0));
        let sh = h.decode(
            encode_output(b, OutputEncoding::Hlg, &hlg.display)
                .map(|v| quantize(v, 10) as f64 / 1023.0),
        );
        let de = delta_e_itp(sp, sh);
        // Where HLG's signal range cuts (bright saturated colours), it keeps
        // the chromaticity and loses light; elsewhere the two agree.
        let e = adaptone::colour::transfer::hlg_inverse_ootf(light(&hlg, b), 1000.0);
        if e.iter().all(|c| *c <= 1.0) {
            assert!(de < 3.0, "{rgb:?}: {sp:?} vs {sh:?}: ΔE_ITP {de}");
        } else {
            let lum = |c: [f64; 3]| out_y(&pq, c.map(|v| v / 1000.0));
            assert!(lum(sh) < lum(sp), "{rgb:?}");
            let ratio = |c: [f64; 3]| [c[0] / c[1].max(1e-9), c[2] / c[1].max(1e-9)];
            let (rp, rh) = (ratio(sp), ratio(sh));
            assert!(
                (rp[0] - rh[0]).abs() < 0.05 * rp[0].max(0.05) + 0.02,
                "{sp:?} {sh:?}"
            );
        }
    }
}

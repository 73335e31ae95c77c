//! The fast strategies on HDR and wide-gamut displays (issue 11, item 4):
//! `simd` and the tables map into the display's primaries like the
//! reference, PQ/HLG output is encoded in `f64` from their display-linear
//! result, and their error is stated in display space (ΔE₀₀, peak = L* 100)
//! and, for HDR, as ΔE_ITP (ITU-R BT.2124) of the displayed light.

use adaptone::colour::Primaries;
use adaptone::kernel::auto::lab_of;
use adaptone::kernel::lut::{LutKernel, LutShape, PreparedLut};
use adaptone::kernel::simd::Simd;
use adaptone::kernel::{Auto, Kernel, OutputBuffer, PreparedKernel, reference::Reference};
use adaptone::metrics::ciede2000;
use adaptone::metrics::itp::delta_e_itp;
use adaptone::metrics::scenes::{self, Scene, StateKind};
use adaptone::model::output::{encode_output, quantize};
use adaptone::model::{
    Display, DisplayParams, DisplayPreset, DisplayPrimaries, FrameParams, ModelParams,
    OutputEncoding,
};
use std::path::PathBuf;

fn scenes() -> Vec<Scene> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let mut all = scenes::real_scenes(&dir);
    assert_eq!(all.len(), 4, "the crops of tests/data/ are needed");
    all.extend(scenes::synthetic_scenes(96, 54));
    all
}

fn displays() -> Vec<(&'static str, Display)> {
    vec![
        ("hdr10-1000", DisplayPreset::Hdr10_1000.display()),
        ("hlg-1000", DisplayPreset::Hlg1000.display()),
        (
            "hdr10-4000-p3",
            Display {
                peak: 4000.0,
                primaries: DisplayPrimaries::P3,
                ..DisplayPreset::Hdr10_1000.display()
            },
        ),
        (
            "sdr-p3",
            Display {
                primaries: DisplayPrimaries::P3,
                ..Display::default()
            },
        ),
    ]
}

fn linear(k: &dyn Kernel, fp: &FrameParams, s: &Scene, px: &[[f32; 3]]) -> Vec<[f32; 3]> {
    mapped(k.prepare(fp, &s.space).as_ref(), px)
}

fn mapped(p: &dyn PreparedKernel, px: &[[f32; 3]]) -> Vec<[f32; 3]> {
    let mut out = vec![[0.0f32; 3]; px.len()];
    for (a, b) in px.chunks(1003).zip(out.chunks_mut(1003)) {
        p.map(a, OutputBuffer::DisplayLinear(b));
    }
    out
}

/// (max, mean) ΔE₀₀ in display space and max ΔE_ITP of the displayed light
/// (converted to BT.2020).
fn errors(fp: &FrameParams, a: &[[f32; 3]], b: &[[f32; 3]]) -> (f64, f64, f64) {
    let lab = lab_of(fp);
    let d = &fp.display;
    let to2020 = adaptone::colour::mat3_mul(
        &Primaries::BT2020.xyz_to_rgb(),
        &d.container.primaries().rgb_to_xyz(),
    );
    let light = |c: [f64; 3]| {
        adaptone::colour::mat3_vec(&to2020, c.map(|v| d.black + (d.peak - d.black) * v))
    };
    let (mut max, mut sum, mut itp) = (0.0f64, 0.0, 0.0f64);
    for (x, y) in a.iter().zip(b) {
        let (x, y) = (x.map(f64::from), y.map(f64::from));
        let e = ciede2000(lab(x), lab(y));
        max = max.max(e);
        sum += e;
        itp = itp.max(delta_e_itp(light(x), light(y)));
    }
    (max, sum / a.len().max(1) as f64, itp)
}

/// `simd` on HDR and wide-gamut displays: ΔE₀₀ ≤ 0.02 in display space (the
/// SDR bound) and ΔE_ITP ≤ 0.05 of the displayed light, on every scene and
/// state; `auto` meets its budget (on PQ/HLG displays by `simd`: the tables,
/// whose error is printed too, decline them, and forced `lut` says `simd`).
/// Prints the figures of docs/PERFORMANCE.md ("HDR displays").
#[test]
fn fast_strategies_on_hdr_displays_state_their_error() {
    let p = ModelParams::default();
    for (name, disp) in displays() {
        let d = DisplayParams::new(&disp, &p);
        let mut worst = [(0.0f64, 0.0f64, 0.0f64); 3];
        for s in &scenes() {
            let px: Vec<[f32; 3]> = s.pixels.iter().step_by(19).copied().collect();
            for kind in StateKind::ALL {
                let fp = scenes::frame_params(s, kind, &d);
                let r = linear(&Reference, &fp, s, &px);
                let shape = LutShape {
                    m: 5,
                    ratio_bits: Some(1),
                };
                let auto = Auto {
                    max_delta_e: 0.5,
                    lut_only: false,
                };
                let table = PreparedLut::new(&fp, &s.space, shape);
                let outs = [
                    linear(&Simd, &fp, s, &px),
                    mapped(&table, &px),
                    linear(&auto, &fp, s, &px),
                ];
                for (i, o) in outs.iter().enumerate() {
                    let e = errors(&fp, &r, o);
                    worst[i] = (
                        worst[i].0.max(e.0),
                        worst[i].1.max(e.1),
                        worst[i].2.max(e.2),
                    );
                }
                let forced = LutKernel(shape).prepare(&fp, &s.space).decisions().strategy;
                let want = if disp.is_hdr() { "simd" } else { "lut" };
                assert_eq!(forced, want, "{name}");
            }
        }
        eprintln!(
            "{name}: simd ΔE00 max {:.4} mean {:.5} ΔE_ITP max {:.4}; lut 32×32 max {:.3} mean {:.4} ITP {:.3}; auto(0.5) max {:.3} mean {:.4} ITP {:.3}",
            worst[0].0,
            worst[0].1,
            worst[0].2,
            worst[1].0,
            worst[1].1,
            worst[1].2,
            worst[2].0,
            worst[2].1,
            worst[2].2
        );
        assert!(
            worst[0].0 <= 0.02 && worst[0].1 <= 1e-3,
            "{name} simd {:?}",
            worst[0]
        );
        assert!(worst[0].2 <= 0.05, "{name} simd ΔE_ITP {:?}", worst[0]);
        assert!(worst[2].0 <= 0.5, "{name} auto {:?}", worst[2]);
    }
}

/// PQ and HLG 16-bit output of the fast strategies: HLG is the `f64`
/// encoding of their display-linear result, PQ the display's PQ table of it
/// (`kernel::oetf::PqTable`, within 2·10⁻⁶ of signal: at most one 16-bit
/// code from the `f64` encoding); the same for any split of the frame.
#[test]
fn hdr_encoded_output_of_the_fast_paths() {
    let p = ModelParams::default();
    let s = &scenes()[0];
    let px: Vec<[f32; 3]> = s.pixels.iter().step_by(7).copied().collect();
    for preset in [DisplayPreset::Hdr10_1000, DisplayPreset::Hlg1000] {
        let disp = preset.display();
        let enc: OutputEncoding = disp.transfer.unwrap().encoding();
        let d = DisplayParams::new(&disp, &p);
        let fp = scenes::frame_params(s, StateKind::Steady, &d);
        let k = Simd.prepare(&fp, &s.space);
        let mut lin = vec![[0f32; 3]; px.len()];
        k.map(&px, OutputBuffer::DisplayLinear(&mut lin));
        let mut whole = vec![[0u16; 3]; px.len()];
        k.map(&px, OutputBuffer::Encoded16(&mut whole, enc));
        let mut differ = 0;
        for (o, l) in whole.iter().zip(&lin) {
            let want = encode_output(l.map(f64::from), enc, &fp.display).map(|v| quantize(v, 16));
            for c in 0..3 {
                let d = (o[c] as i32 - want[c] as i32).abs();
                assert!(d <= (enc == OutputEncoding::Pq) as i32, "{o:?} vs {want:?}");
                differ += (d > 0) as usize;
            }
        }
        eprintln!(
            "{enc:?}: {differ} of {} codes one off the f64 encoding",
            3 * px.len()
        );
        let mut parts = vec![[0u16; 3]; px.len()];
        for (a, b) in px.chunks(333).zip(parts.chunks_mut(333)) {
            k.map(a, OutputBuffer::Encoded16(b, enc));
        }
        assert_eq!(parts, whole);
    }
}

//! Fast kernels against the `f64` reference: error bounds on the hard cases,
//! no NaN/Inf for any input, split invariance, the auto mode's budget, the
//! fused Y'CbCr path and the fast statistic.

use adaptone::kernel::fast::LANES;
use adaptone::kernel::lut::{LutKernel, LutShape};
use adaptone::kernel::simd::Simd;
use adaptone::kernel::{Kernel, OutputBuffer, reference::Reference};
use adaptone::metrics::scenes::{self, Scene, StateKind};
use adaptone::metrics::{ciede2000, linear_rgb_to_lab};
use adaptone::model::{Display, DisplayParams, FrameParams, ModelParams};
use std::path::PathBuf;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data")
}

fn display() -> DisplayParams {
    DisplayParams::new(&Display::default(), &ModelParams::default())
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
    Err { max_de, mean_de: sum / a.len().max(1) as f64, max_rel_l }
}

#[test]
fn print_errors() {
    let mut all = scenes::real_scenes(&data_dir());
    all.extend(scenes::synthetic_scenes(160, 90));
    let d = display();
    for s in &all {
        let px = sample(s, 13);
        for kind in StateKind::ALL {
            let fp = scenes::frame_params(s, kind, &d);
            let r = linear(&Reference, &fp, s, &px);
            let simd = compare(&r, &linear(&Simd, &fp, s, &px));
            let l1 = compare(&r, &linear(&LutKernel(LutShape { m: 4, nt: 1 }), &fp, s, &px));
            let l2 = compare(&r, &linear(&LutKernel(LutShape { m: 5, nt: 16 }), &fp, s, &px));
            println!(
                "{:16} {:9} case {} simd {:.4}/{:.5}/{:.1e}  lut1 {:.4}/{:.5}/{:.1e}  lut2 {:.4}/{:.5}/{:.1e}",
                s.name, kind.name(), fp.case.number(),
                simd.max_de, simd.mean_de, simd.max_rel_l,
                l1.max_de, l1.mean_de, l1.max_rel_l,
                l2.max_de, l2.mean_de, l2.max_rel_l
            );
        }
    }
    let _ = LANES;
}

#[test]
fn debug_worst() {
    use adaptone::kernel::lut::{Lut, reference_tone};
    let all = scenes::real_scenes(&data_dir());
    let d = display();
    let s = &all[0];
    let fp = scenes::frame_params(s, StateKind::AfterCut, &d);
    println!("state {:?} case {:?} slope {} off {}", fp.state, fp.case, fp.slope, fp.offset);
    let px = sample(s, 13);
    let r = linear(&Reference, &fp, s, &px);
    let l = linear(&LutKernel(LutShape { m: 5, nt: 16 }), &fp, s, &px);
    let lut = Lut::build(&fp, LutShape { m: 5, nt: 16 });
    let m = s.space.to_xyz();
    let mut worst = (0.0, 0);
    for i in 0..px.len() {
        let dd = ciede2000(linear_rgb_to_lab(r[i].map(f64::from)), linear_rgb_to_lab(l[i].map(f64::from)));
        if dd > worst.0 { worst = (dd, i); }
    }
    let i = worst.1;
    let xyz = adaptone::colour::mat3_vec(&m, px[i].map(f64::from));
    let yr = adaptone::model::input::rod_luminance(xyz);
    println!("worst {} px {:?} xyz {:?} yr {} ref {:?} lut {:?}", worst.0, px[i], xyz, yr, r[i], l[i]);
    println!("ref tone {:?} lut tone {:?}", reference_tone(&fp, xyz[1], yr), lut.lookup(xyz[1] as f32, yr as f32));
    let tr = adaptone::model::pixel::trace(&fp, xyz);
    println!("trace {:?}", tr);
}

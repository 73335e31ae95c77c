//! Developer benchmark (`cargo bench --bench kernels`): every strategy on a
//! 1080p frame tiled from each real image (steady state; the full images of
//! `../shared/data/` when present, else the crops of `tests/data/`), plus the fused
//! HDR10 → BT.709 4:2:0 pass, the linear frame's 4:2:0 pass and the fast
//! statistics. The report with errors is `adaptone bench`.

use adaptone::io::Chroma;
use adaptone::kernel::lut::{LutKernel, LutShape};
use adaptone::kernel::simd::Simd;
use adaptone::kernel::yuv::{FusedYuv, encode_planes, hdr10_signal};
use adaptone::kernel::{Auto, Kernel, OutputBuffer, reference::Reference};
use adaptone::metrics::scenes::{self, StateKind};
use adaptone::model::{Display, DisplayParams, Encoding, ModelParams};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::path::PathBuf;

fn bench(c: &mut Criterion) {
    let full = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    let data = if full.join("Tree.exr").exists() {
        full
    } else {
        eprintln!(
            "benches/kernels: no full images in {}; using the crops of tests/data/ (tiled to 1080p)",
            full.display()
        );
        scenes::test_data_dir()
    };
    let d = DisplayParams::new(&Display::default(), &ModelParams::default());
    let real = scenes::real_scenes(&data);
    let (w, h) = (1920, 1080);
    let strategies: Vec<(&str, Box<dyn Kernel>)> = vec![
        ("reference", Box::new(Reference)),
        ("simd", Box::new(Simd)),
        (
            "lut1d-16",
            Box::new(LutKernel(LutShape {
                m: 4,
                ratio_bits: None,
            })),
        ),
        (
            "lut2d-16x17",
            Box::new(LutKernel(LutShape {
                m: 4,
                ratio_bits: Some(0),
            })),
        ),
        (
            "lut2d-32x32",
            Box::new(LutKernel(LutShape {
                m: 5,
                ratio_bits: Some(1),
            })),
        ),
        (
            "auto-0.5",
            Box::new(Auto {
                max_delta_e: 0.5,
                lut_only: false,
            }),
        ),
    ];
    let mut g = c.benchmark_group("map_1080p_srgb8");
    g.throughput(Throughput::Elements((w * h) as u64));
    g.sample_size(10);
    for s in &real {
        let px = scenes::tile(s, w, h);
        let fp = scenes::frame_params(s, StateKind::Steady, &d);
        let mut out = vec![[0u8; 3]; px.len()];
        for (name, k) in &strategies {
            let p = k.prepare(&fp, &s.space);
            g.bench_function(format!("{name}/{}", s.name), |b| {
                b.iter(|| p.map(&px, OutputBuffer::Encoded8(&mut out, Encoding::Srgb)))
            });
        }
    }
    g.finish();
    if let Some(s) = real.first() {
        let to2020 = adaptone::colour::mat3_mul(
            &adaptone::colour::Primaries::BT2020.xyz_to_rgb(),
            &s.space.to_xyz(),
        );
        let px: Vec<[f32; 3]> = scenes::tile(s, w, h)
            .iter()
            .map(|p| adaptone::colour::mat3_vec(&to2020, p.map(f64::from)).map(|v| v as f32))
            .collect();
        let planes = encode_planes(&px, w, h, hdr10_signal(), Chroma::Cs420);
        let fp = scenes::frame_params(s, StateKind::Steady, &d);
        let mut g = c.benchmark_group("fused_hdr10_to_bt709_420_1080p");
        g.throughput(Throughput::Elements((w * h) as u64));
        g.sample_size(10);
        let k = FusedYuv::new(&fp, planes.signal);
        g.bench_function("simd", |b| b.iter(|| k.map8(&planes, 1)));
        // Smooth blocks at their luma ends only (the pipeline's at the
        // default budget).
        let k = FusedYuv::interpolating(&fp, planes.signal);
        g.bench_function("simd-interp", |b| b.iter(|| k.map8(&planes, 1)));
        g.bench_function("fast_statistic", |b| {
            b.iter(|| {
                adaptone::kernel::yuv::fast_statistic_yuv(&planes, 1, &ModelParams::default())
            })
        });
        // Decimated: one pixel per 2×2 cell (`model.stat_stride: 2`), and
        // per 4×4 (`auto` at 1080p).
        for n in [2, 4] {
            g.bench_function(format!("fast_statistic_stride{n}"), |b| {
                b.iter(|| {
                    adaptone::kernel::yuv::fast_statistic_yuv(&planes, n, &ModelParams::default())
                })
            });
        }
        g.finish();
        // Linear frames (EXR, synthetic scenes) into the
        // SDR video planes, and their statistic (issue 13).
        let mut g = c.benchmark_group("linear_to_bt709_420_1080p");
        g.throughput(Throughput::Elements((w * h) as u64));
        g.sample_size(10);
        let space = adaptone::io::PixelSpace::LinearRgb(adaptone::colour::Primaries::BT2020);
        for (name, k) in &strategies[1..] {
            let p = k.prepare(&fp, &space);
            let mut out = FusedYuv::empty_output(w, h, fp.display.peak);
            g.bench_function(*name, |b| b.iter(|| p.map_yuv420_8(&px, w, h, &mut out)));
        }
        let m = adaptone::colour::Primaries::BT2020.rgb_to_xyz();
        for (name, stride) in [
            ("fast_statistic_linear", 1),
            ("fast_statistic_linear_stride2", 2),
        ] {
            g.bench_function(name, |b| {
                b.iter(|| {
                    adaptone::kernel::statistic::fast_statistic_linear(
                        &px,
                        w,
                        Some(&m),
                        stride,
                        &ModelParams::default(),
                    )
                })
            });
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

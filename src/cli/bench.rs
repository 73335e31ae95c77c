//! `adaptone bench`: speed against error of every tone-mapping strategy
//! (issue 5, item 4). Writes a markdown table (`PERFORMANCE.md`-ready) and a
//! PNG plot of speed against error.
//!
//! Error: every strategy's 8-bit sRGB output against the `f64` reference's,
//! on the real images of the data folder at their native size (ΔE₀₀ pooled
//! over all their pixels and the three adaptation states; the displayed
//! luminance error in cd/m² from the decoded codes), and on the synthetic hard
//! cases (max ΔE₀₀). Speed: the same strategies on frames made by tiling each
//! real image to 1920×1080 and 3840×2160 (simple repetition, no resampling),
//! steady state, median of the repetitions, in one thread and in all threads
//! (the frame cut into one contiguous slice per thread). Wall-clock Mpx/s,
//! and on-CPU Mpx/s from the threads' own scheduler time
//! (`/proc/thread-self/schedstat`; the machine is shared, so the two differ).

use super::CliResult;
use adaptone::io::Chroma;
use adaptone::kernel::lut::{LutKernel, LutShape};
use adaptone::kernel::simd::Simd;
use adaptone::kernel::yuv::{FusedYuv, delta_e_yuv, encode_planes, hdr10_signal, reference_yuv420};
use adaptone::kernel::{Auto, Kernel, OutputBuffer, PreparedKernel, fast, reference::Reference};
use adaptone::metrics::scenes::{self, Scene, StateKind};
use adaptone::metrics::{DeltaEStats, DisplayLight, compare8, delta_e_values8};
use adaptone::model::{Display, DisplayParams, Encoding, FrameParams, ModelParams};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// What `adaptone bench` measures.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq)]
pub enum What {
    /// Speed against error of every tone-mapping strategy (the default).
    #[default]
    Kernels,
    /// How well each scene-white estimator finds the illuminant (issue 10).
    White,
    /// Read every frame of the sequence `--input` and discard it (the
    /// pipeline's source alone: decode, scale, checks).
    Read,
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// What to measure.
    #[arg(value_enum, default_value = "kernels")]
    pub what: What,
    /// CI-size run: subsampled error images, 1080p speed only, 3 repetitions.
    #[arg(long)]
    pub quick: bool,
    /// Folder for `PERFORMANCE.md`-ready `bench.md` and `speed_vs_error.png`.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Folder of the real test images (Tree.exr, Desk.exr, StillLife.exr,
    /// badvalues/AllHalfValues.exr). Default: ../shared/data, or the crops
    /// of the source tree's tests/data/ when that folder has none of them.
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// Timed repetitions per measurement (median reported); default 5 (quick: 3).
    #[arg(long)]
    pub reps: Option<usize>,
    /// Worker threads for the all-threads figures; default: all cores.
    #[arg(long)]
    pub threads: Option<usize>,
    /// `read`: the frames, as a pattern (`exr/frame_%04d.exr`).
    #[arg(long, value_name = "PATTERN")]
    pub input: Option<String>,
}

struct Strategy {
    label: &'static str,
    kernel: Box<dyn Kernel>,
}

fn strategies() -> Vec<Strategy> {
    let lut = |m, r| Box::new(LutKernel(LutShape { m, ratio_bits: r })) as Box<dyn Kernel>;
    vec![
        Strategy {
            label: "reference (f64)",
            kernel: Box::new(Reference),
        },
        Strategy {
            label: "simd (f32)",
            kernel: Box::new(Simd),
        },
        Strategy {
            label: "lut 1-D 16/oct",
            kernel: lut(4, None),
        },
        Strategy {
            label: "lut 1-D 32/oct",
            kernel: lut(5, None),
        },
        Strategy {
            label: "lut 2-D 16×17",
            kernel: lut(4, Some(0)),
        },
        Strategy {
            label: "lut 2-D 32×32",
            kernel: lut(5, Some(1)),
        },
        Strategy {
            label: "auto (max ΔE 0.5)",
            kernel: Box::new(Auto {
                max_delta_e: 0.5,
                lut_only: false,
            }),
        },
    ]
}

/// Nanoseconds this thread has been on a CPU (0 where unavailable).
fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(0)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

/// (wall s, cpu s) of mapping `px` with `threads` workers.
fn time_map(
    p: &dyn PreparedKernel,
    px: &[[f32; 3]],
    out: &mut [[u8; 3]],
    threads: usize,
) -> (f64, f64) {
    let t0 = Instant::now();
    if threads <= 1 {
        let c0 = thread_cpu_ns();
        p.map(px, OutputBuffer::Encoded8(out, Encoding::Srgb));
        let cpu = (thread_cpu_ns() - c0) as f64 * 1e-9;
        return (t0.elapsed().as_secs_f64(), cpu);
    }
    let chunk = px.len().div_ceil(threads);
    let cpu: u64 = std::thread::scope(|s| {
        let hs: Vec<_> = px
            .chunks(chunk)
            .zip(out.chunks_mut(chunk))
            .map(|(a, b)| {
                s.spawn(move || {
                    let c0 = thread_cpu_ns();
                    p.map(a, OutputBuffer::Encoded8(b, Encoding::Srgb));
                    thread_cpu_ns() - c0
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap_or(0)).sum()
    });
    (t0.elapsed().as_secs_f64(), cpu as f64 * 1e-9)
}

struct Speed {
    wall_mpx: f64,
    cpu_mpx: f64,
}

fn speed(p: &dyn PreparedKernel, px: &[[f32; 3]], threads: usize, reps: usize) -> Speed {
    let mut out = vec![[0u8; 3]; px.len()];
    time_map(p, &px[..px.len().min(1 << 16)], &mut out, threads); // warm-up
    let (mut w, mut c) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        let (wall, cpu) = time_map(p, px, &mut out, threads);
        w.push(wall);
        c.push(cpu);
    }
    let mpx = px.len() as f64 / 1e6;
    let cpu = median(&mut c);
    Speed {
        wall_mpx: mpx / median(&mut w),
        // Per CPU-second, scaled to the thread count (= wall on an idle machine).
        cpu_mpx: if cpu > 0.0 {
            mpx / cpu * threads as f64
        } else {
            f64::NAN
        },
    }
}

struct Row {
    label: &'static str,
    s1080: Speed,
    s4k_1: Option<Speed>,
    s4k_n: Option<Speed>,
    real: DeltaEStats,
    lum_max: f64,
    lum_mean: f64,
    hard_max: f64,
    prepare_ms: f64,
    decisions: String,
}

fn encoded(p: &dyn PreparedKernel, px: &[[f32; 3]]) -> Vec<[u8; 3]> {
    let mut out = vec![[0u8; 3]; px.len()];
    for (a, b) in px.chunks(1 << 16).zip(out.chunks_mut(1 << 16)) {
        p.map(a, OutputBuffer::Encoded8(b, Encoding::Srgb));
    }
    out
}

/// A scene in one state: parameters, pixels, the reference's output, real?
type Case<'a> = (&'a Scene, FrameParams, Vec<[f32; 3]>, Vec<[u8; 3]>, bool);

fn subsample(s: &Scene, step: usize) -> Vec<[f32; 3]> {
    s.pixels.iter().step_by(step).copied().collect()
}

pub fn run(args: Args) -> CliResult {
    if args.what == What::Read {
        let pattern = args
            .input
            .as_deref()
            .ok_or_else(|| anyhow::anyhow!("bench read needs --input PATTERN"))?;
        return super::bench_read::run(pattern);
    }
    if args.what == What::White {
        let rows = adaptone::metrics::white::measure();
        let table = adaptone::metrics::white::markdown(&rows);
        print!("{table}");
        if let Some(dir) = &args.out {
            std::fs::create_dir_all(dir)?;
            std::fs::write(dir.join("white.md"), &table)?;
        }
        return Ok(());
    }
    let reps = args.reps.unwrap_or(if args.quick { 3 } else { 5 }).max(1);
    let threads = args
        .threads
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
        .max(1);
    let d = DisplayParams::new(&Display::default(), &ModelParams::default());
    let dl = DisplayLight {
        peak: d.peak,
        black: d.black,
    };
    let data = match args.data.clone() {
        Some(dir) => dir,
        None => {
            let full = PathBuf::from("../shared/data");
            if full.join("Tree.exr").exists() {
                full
            } else {
                let crops = scenes::test_data_dir();
                eprintln!(
                    "adaptone bench: no full images in {} (Tree.exr, Desk.exr, StillLife.exr); \
                     using the small crops of {} (figures not comparable with PERFORMANCE.md)",
                    full.display(),
                    crops.display()
                );
                crops
            }
        }
    };
    let real = scenes::real_scenes(&data);
    if real.is_empty() {
        return Err(super::Failure::usage(anyhow::anyhow!(
            "no test images in {} (Tree.exr, Desk.exr, StillLife.exr); pass --data DIR",
            data.display()
        )));
    }
    let step = if args.quick { 16 } else { 1 };
    let (sw, sh) = if args.quick { (240, 135) } else { (480, 270) };
    let mut hard = scenes::synthetic_scenes(sw, sh);
    hard.extend(scenes::all_half_values(&data));
    // Reference outputs, once.
    tracing::info!(
        "reference outputs for {} real and {} synthetic scenes",
        real.len(),
        hard.len()
    );
    let mut cases: Vec<Case> = Vec::new();
    for (s, is_real) in real
        .iter()
        .map(|s| (s, true))
        .chain(hard.iter().map(|s| (s, false)))
    {
        let px = if is_real {
            subsample(s, step)
        } else {
            s.pixels.clone()
        };
        for kind in StateKind::ALL {
            let fp = scenes::frame_params(s, kind, &d);
            let r = encoded(&*Reference.prepare(&fp, &s.space), &px);
            cases.push((s, fp, px.clone(), r, is_real));
        }
    }
    // Speed frames: every real image tiled, steady state.
    let frames: Vec<(&Scene, FrameParams)> = real
        .iter()
        .map(|s| (s, scenes::frame_params(s, StateKind::Steady, &d)))
        .collect();
    let tiles =
        |w, h| -> Vec<Vec<[f32; 3]>> { real.iter().map(|s| scenes::tile(s, w, h)).collect() };
    let t1080 = tiles(1920, 1080);
    let t4k = if args.quick {
        Vec::new()
    } else {
        tiles(3840, 2160)
    };

    let mut rows = Vec::new();
    for st in strategies() {
        tracing::info!("measuring {}", st.label);
        // Error.
        let (mut real_de, mut lum_max, mut lum_sum, mut lum_n, mut hard_max) =
            (Vec::new(), 0f64, 0f64, 0usize, 0f64);
        let mut decisions = std::collections::BTreeMap::<String, usize>::new();
        for (s, fp, px, r, is_real) in &cases {
            let p = st.kernel.prepare(fp, &s.space);
            let o = encoded(&*p, px);
            let dec = p.decisions();
            *decisions
                .entry(match dec.lut_dims {
                    0 => dec.strategy.to_string(),
                    n => format!("lut{n}d"),
                })
                .or_default() += 1;
            if *is_real {
                let c = compare8(r, &o, Encoding::Srgb, dl);
                real_de.extend(delta_e_values8(r, &o, Encoding::Srgb));
                lum_max = lum_max.max(c.luminance.max_abs);
                lum_sum += c.luminance.mean_abs * px.len() as f64;
                lum_n += px.len();
            } else {
                let v = delta_e_values8(r, &o, Encoding::Srgb);
                hard_max = v.iter().copied().fold(hard_max, f64::max);
            }
        }
        // Speed.
        let is_ref = st.label.starts_with("reference");
        let reps_here = if is_ref { 1 } else { reps };
        let (mut w1, mut c1, mut prep) = (Vec::new(), Vec::new(), Vec::new());
        let (mut w4, mut c4, mut w4n, mut c4n) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (i, (s, fp)) in frames.iter().enumerate() {
            let t0 = Instant::now();
            let p = st.kernel.prepare(fp, &s.space);
            prep.push(t0.elapsed().as_secs_f64() * 1e3);
            let sp = speed(&*p, &t1080[i], 1, reps_here);
            w1.push(sp.wall_mpx);
            c1.push(sp.cpu_mpx);
            // The reference is timed at 4K on the first image only (it is slow).
            if !(t4k.is_empty() || is_ref && i > 0) {
                let sp = speed(&*p, &t4k[i], 1, reps_here);
                w4.push(sp.wall_mpx);
                c4.push(sp.cpu_mpx);
                let sp = speed(&*p, &t4k[i], threads, reps_here);
                w4n.push(sp.wall_mpx);
                c4n.push(sp.cpu_mpx);
            }
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let sp = |w: &[f64], c: &[f64]| {
            (!w.is_empty()).then(|| Speed {
                wall_mpx: mean(w),
                cpu_mpx: mean(c),
            })
        };
        rows.push(Row {
            label: st.label,
            s1080: Speed {
                wall_mpx: mean(&w1),
                cpu_mpx: mean(&c1),
            },
            s4k_1: sp(&w4, &c4),
            s4k_n: sp(&w4n, &c4n),
            real: DeltaEStats::from_values(&mut real_de),
            lum_max,
            lum_mean: lum_sum / lum_n.max(1) as f64,
            hard_max,
            prepare_ms: mean(&prep),
            decisions: decisions
                .iter()
                .map(|(k, v)| format!("{k}×{v}"))
                .collect::<Vec<_>>()
                .join(" "),
        });
    }
    let fused = fused_rows(&real, &d, threads, reps, args.quick);

    let md = table(&rows, &fused, threads, &args, reps);
    println!("{md}");
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir)?;
        std::fs::write(dir.join("bench.md"), &md)?;
        plot(&rows, threads, &dir.join("speed_vs_error.png"))?;
        tracing::info!("wrote {}/bench.md and speed_vs_error.png", dir.display());
    }
    Ok(())
}

/// Process CPU time (user + system, all threads including finished ones),
/// seconds, from `/proc/self/stat` (clock ticks of 10 ms; 0 where unavailable).
pub(super) fn process_cpu_s() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            let rest = s.rsplit_once(')')?.1;
            let f: Vec<&str> = rest.split_whitespace().collect();
            let u: f64 = f.get(11)?.parse().ok()?;
            let k: f64 = f.get(12)?.parse().ok()?;
            Some((u + k) / 100.0)
        })
        .unwrap_or(0.0)
}

/// One row of the fused-path table.
struct FusedRow {
    name: String,
    /// (wall Mpx/s, on-CPU Mpx/s) at 1080p 1 thread, 1080p N, 4K 1, 4K N.
    speeds: Vec<(f64, f64)>,
    err: DeltaEStats,
    max_code: u16,
}

/// HDR10 planes of a scene: its pixels converted to BT.2020, 10-bit PQ 4:2:0.
fn hdr10_planes(s: &Scene, px: &[[f32; 3]], w: usize, h: usize) -> adaptone::io::YuvPlanes {
    let to2020 = adaptone::colour::mat3_mul(
        &adaptone::colour::Primaries::BT2020.xyz_to_rgb(),
        &s.space.to_xyz(),
    );
    let px: Vec<[f32; 3]> = px
        .iter()
        .map(|p| adaptone::colour::mat3_vec(&to2020, p.map(f64::from)).map(|v| v as f32))
        .collect();
    encode_planes(&px, w, h, hdr10_signal(), Chroma::Cs420)
}

/// The fused HDR10 → BT.709 4:2:0 passes: speed on Tree.exr tiled to 1080p
/// and 4K (steady state; wall and on-CPU, median of `reps`), error of the
/// decoded 8-bit output against `reference_yuv420` on every real image at
/// native size (quick: a 160×90 crop) in the three adaptation states.
fn fused_rows(
    real: &[Scene],
    d: &DisplayParams,
    threads: usize,
    reps: usize,
    quick: bool,
) -> (Vec<FusedRow>, Vec<(String, f64, f64)>) {
    // Error cases.
    let mut cases = Vec::new();
    for s in real {
        let (w, h) = if quick {
            (160.min(s.width), 90.min(s.height))
        } else {
            (s.width, s.height)
        };
        let px: Vec<[f32; 3]> = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| s.pixels[y * s.width + x])
            .collect();
        let planes = hdr10_planes(s, &px, w, h);
        for kind in StateKind::ALL {
            let fp = scenes::frame_params(s, kind, d);
            let r = reference_yuv420(&fp, &planes);
            cases.push((fp, planes.clone(), r));
        }
    }
    let s = &real[0];
    let sizes: Vec<(usize, usize)> = if quick {
        vec![(1920, 1080)]
    } else {
        vec![(1920, 1080), (3840, 2160)]
    };
    let frames: Vec<_> = sizes
        .iter()
        .map(|&(w, h)| hdr10_planes(s, &scenes::tile(s, w, h), w, h))
        .collect();
    let fp = scenes::frame_params(s, StateKind::Steady, d);
    tracing::info!("measuring the fused pass");
    let (mut all, mut max_code) = (Vec::new(), 0u16);
    for (cfp, planes, r) in &cases {
        let k = FusedYuv::new(cfp, planes.signal);
        let (mut de, code) = delta_e_yuv(r, &k.map(planes, threads));
        max_code = max_code.max(code);
        all.append(&mut de);
    }
    let mut speeds = Vec::new();
    for planes in &frames {
        let k = FusedYuv::new(&fp, planes.signal);
        let mut out = k.map8(planes, threads);
        for th in [1, threads] {
            let (mut wv, mut cv) = (Vec::new(), Vec::new());
            for _ in 0..reps {
                let (t, c0) = (Instant::now(), process_cpu_s());
                k.map_into(planes, &mut out, th);
                wv.push(t.elapsed().as_secs_f64());
                cv.push(process_cpu_s() - c0);
            }
            let mpx = (planes.width * planes.height) as f64 / 1e6;
            let c = median(&mut cv);
            speeds.push((
                mpx / median(&mut wv),
                if c > 0.0 {
                    mpx / c * th as f64
                } else {
                    f64::NAN
                },
            ));
        }
    }
    let rows = vec![FusedRow {
        name: "fused YUV simd".into(),
        speeds,
        err: DeltaEStats::from_values(&mut all),
        max_code,
    }];
    let mut extra = Vec::new();
    for planes in &frames {
        let (w, h) = (planes.width, planes.height);
        let mut t = Vec::new();
        for _ in 0..reps {
            let t0 = Instant::now();
            let st = adaptone::kernel::yuv::fast_statistic_yuv(planes, 1, &ModelParams::default());
            t.push(t0.elapsed().as_secs_f64());
            std::hint::black_box(st);
        }
        extra.push((
            format!("fast statistic ({w}×{h}, 1 thread)"),
            (w * h) as f64 / 1e6 / median(&mut t),
            f64::NAN,
        ));
    }
    (rows, extra)
}

fn f(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "–".into()
    }
}

fn table(
    rows: &[Row],
    (fused, extra): &(Vec<FusedRow>, Vec<(String, f64, f64)>),
    threads: usize,
    args: &Args,
    reps: usize,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Measured with `adaptone bench{}` ({} repetitions, median; {} threads; fast paths: {}).\n",
        if args.quick { " --quick" } else { "" },
        reps,
        threads,
        fast::arch_name()
    );
    let _ = writeln!(
        s,
        "| strategy | 1080p Mpx/s, 1 thread (wall / on-CPU) | 4K Mpx/s, 1 thread | 4K Mpx/s, {threads} threads (wall / on-CPU) | ΔE₀₀ mean | p99 | max | max ΔE₀₀, hard cases | lum. error max / mean (cd/m²) | prepare (ms) | per-frame choice |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let sp = |o: &Option<Speed>| {
            o.as_ref().map_or("–".into(), |v| {
                format!("{} / {}", f(v.wall_mpx, 1), f(v.cpu_mpx, 1))
            })
        };
        let _ = writeln!(
            s,
            "| {} | {} / {} | {} | {} | {} | {} | {} | {} | {} / {} | {} | {} |",
            r.label,
            f(r.s1080.wall_mpx, 1),
            f(r.s1080.cpu_mpx, 1),
            r.s4k_1.as_ref().map_or("–".into(), |v| f(v.wall_mpx, 1)),
            sp(&r.s4k_n),
            f(r.real.mean, 4),
            f(r.real.p99, 3),
            f(r.real.max, 3),
            f(r.hard_max, 3),
            f(r.lum_max, 3),
            f(r.lum_mean, 4),
            f(r.prepare_ms, 2),
            r.decisions
        );
    }
    let _ = writeln!(
        s,
        "\n| fused HDR10 → BT.709 4:2:0 | 1080p Mpx/s, 1 thread (wall / on-CPU) | 1080p, {threads} threads | 4K, 1 thread | 4K, {threads} threads | ΔE₀₀ mean | p99 | max | max code error |\n|---|---|---|---|---|---|---|---|---|"
    );
    for r in fused {
        let sp = |i: usize| {
            r.speeds.get(i).map_or("–".into(), |v: &(f64, f64)| {
                format!("{} / {}", f(v.0, 1), f(v.1, 1))
            })
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.name,
            sp(0),
            sp(1),
            sp(2),
            sp(3),
            f(r.err.mean, 4),
            f(r.err.p99, 3),
            f(r.err.max, 3),
            r.max_code,
        );
    }
    let _ = writeln!(s, "\n| frame statistic | Mpx/s |\n|---|---|");
    for (n, a, _) in extra {
        let _ = writeln!(s, "| {n} | {} |", f(*a, 1));
    }
    let _ = writeln!(
        s,
        "\nEnd to end through video I/O against ffmpeg and pfstmo: `scripts/bench-e2e.sh`."
    );
    s
}

fn plot(rows: &[Row], threads: usize, path: &std::path::Path) -> anyhow::Result<()> {
    use plotters::prelude::*;
    adaptone::trace::plot::register_font();
    let (w, h) = (900u32, 560u32);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let pts: Vec<(f64, f64, &str)> = rows
            .iter()
            .map(|r| {
                let sp = r.s4k_n.as_ref().map_or(r.s1080.wall_mpx, |s| s.wall_mpx);
                (sp.max(0.1), r.real.mean.max(1e-4), r.label)
            })
            .collect();
        // Up to the target (500 Mpx/s) at least, so that it shows.
        let xmax = pts.iter().map(|p| p.0).fold(1000.0, f64::max) * 1.5;
        let xlabel = if rows.iter().any(|r| r.s4k_n.is_some()) {
            format!("Mpx/s, 4K, {threads} threads (wall clock, log)")
        } else {
            "Mpx/s, 1080p, 1 thread (wall clock, log)".to_string()
        };
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "adaptone: speed against error (real images, 8-bit sRGB vs f64 reference)",
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d((0.5f64..xmax).log_scale(), (1e-4f64..10.0).log_scale())?;
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc("mean ΔE₀₀ vs f64 reference (log; 10⁻⁴ = none)")
            .label_style(("sans-serif", 14))
            .draw()?;
        chart.draw_series(LineSeries::new(vec![(0.5, 0.3), (xmax, 0.3)], RED.mix(0.5)))?;
        chart.draw_series(LineSeries::new(
            vec![(500.0, 1e-4), (500.0, 10.0)],
            RED.mix(0.5),
        ))?;
        chart.draw_series(pts.iter().enumerate().map(|(i, &(x, y, l))| {
            // Alternate label offsets so that points close together stay legible.
            let dy = if i % 2 == 0 { -14 } else { 4 };
            EmptyElement::at((x, y))
                + Circle::new((0, 0), 5, BLUE.filled())
                + Text::new(l.to_string(), (8, dy), ("sans-serif", 13))
        }))?;
        root.draw(&Text::new(
            "issue 5 target: mean ΔE₀₀ ≤ 0.3 at ≥ 500 Mpx/s (red lines)",
            (w as i32 - 420, 50),
            ("sans-serif", 13).into_font().color(&RED),
        ))?;
        root.present()?;
    }
    let img =
        image::RgbImage::from_raw(w, h, buf).ok_or_else(|| anyhow::anyhow!("plot buffer size"))?;
    img.save(path)?;
    Ok(())
}

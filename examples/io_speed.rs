//! Speed of the built-in synthetic source and of OpenEXR write/read at
//! 1080p (figures for docs/PERFORMANCE.md; no assertions).
//!
//!     cargo run --release --example io_speed
use adaptone::io::exr_write::{ExrCompression, ExrWriteOptions, SampleType, write_exr};
use adaptone::io::sequence::{SequenceSource, SequenceSourceOptions};
use adaptone::io::timestamps::FrameRate;
use adaptone::io::{Frame, FramePixels, FrameSource};
use adaptone::synth::{TunnelParams, TunnelScene};
use std::time::Instant;

fn data(f: &Frame) -> &[[f32; 3]] {
    match &f.pixels {
        FramePixels::Linear { data, .. } => data,
        _ => panic!("the synthetic source renders linear frames"),
    }
}

fn main() {
    fn cpu_seconds() -> f64 {
        // utime + stime of this process, from /proc (Linux), in clock ticks of 10 ms.
        let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
        let f: Vec<&str> = s
            .rsplit(')')
            .next()
            .unwrap_or("")
            .split_whitespace()
            .collect();
        let tick = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
        (tick(11) + tick(12)) / 100.0
    }
    for threads in [1, 2] {
        let src = TunnelScene::source(&TunnelParams::default())
            .unwrap()
            .with_threads(threads);
        let n = src.timing().len();
        let (t, c) = (Instant::now(), cpu_seconds());
        for k in 0..n {
            std::hint::black_box(src.render(k).unwrap());
        }
        let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
        println!(
            "tunnel 1280×720, {n} frames, {threads} thread(s): {:.1} ms/frame wall ({:.1} frames/s), {:.1} ms CPU/frame",
            wall * 1e3 / n as f64,
            n as f64 / wall,
            cpu * 1e3 / n as f64
        );
    }
    let src = TunnelScene::source(&TunnelParams {
        width: 1920,
        height: 1080,
        ..TunnelParams::default()
    })
    .unwrap();
    let frame = src.render(60).unwrap();
    let px = data(&frame).to_vec();
    let dir = tempfile::tempdir().unwrap();
    for (sample_type, compression) in [
        (SampleType::Half, ExrCompression::Zip),
        (SampleType::Half, ExrCompression::Piz),
        (SampleType::Half, ExrCompression::Rle),
        (SampleType::Half, ExrCompression::None),
        (SampleType::Float, ExrCompression::Zip),
    ] {
        let o = ExrWriteOptions {
            sample_type,
            compression,
            ..Default::default()
        };
        let n = 8;
        let t = Instant::now();
        for k in 0..n {
            write_exr(
                &dir.path().join(format!("f_{k:04}.exr")),
                1920,
                1080,
                &px,
                &o,
            )
            .unwrap();
        }
        let write = t.elapsed().as_secs_f64() / n as f64;
        let size = std::fs::metadata(dir.path().join("f_0000.exr"))
            .unwrap()
            .len();
        let mut s = SequenceSource::open(&SequenceSourceOptions {
            fps: FrameRate::new(30, 1),
            ..SequenceSourceOptions::new(dir.path().join("f_%04d.exr").to_string_lossy())
        })
        .unwrap();
        let t = Instant::now();
        while let Some(f) = s.next_frame().unwrap() {
            std::hint::black_box(f);
        }
        let read = t.elapsed().as_secs_f64() / n as f64;
        println!(
            "EXR 1920×1080 {sample_type:?} {compression:?}: write {:.0} ms, read (SequenceSource) {:.0} ms, {:.2} MiB",
            write * 1e3,
            read * 1e3,
            size as f64 / 1048576.0
        );
    }
}

//! The fused Y'CbCr passes timed on decoded video frames (issue 13): the
//! criterion bench's frame is an uncompressed still, whose texture leaves
//! fewer smooth blocks than decoded video has.
//!
//! ```text
//! cargo run --release --example fused_frames -- IN [FRAMES] [ROUNDS]
//! ```
//!
//! Decodes the first FRAMES (default 10) frames of IN, takes each frame's
//! steady state from its own statistic, then times `fused-simd` and
//! `fused-simd-interp` on one thread, alternated for ROUNDS (default 5)
//! rounds over all frames, and prints each pass's median milliseconds per
//! frame and how many output codes the two passes differ in.

use adaptone::io::video::{VideoSource, VideoSourceOptions};
use adaptone::io::{FramePixels, FrameSource, YuvPlanes};
use adaptone::kernel::yuv::{FusedYuv, fast_statistic_yuv};
use adaptone::model::{AdaptationState, Display, DisplayParams, FrameParams, ModelParams};
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(input) = args.first() else {
        eprintln!("usage: fused_frames IN [FRAMES] [ROUNDS]");
        std::process::exit(2);
    };
    let frames: usize = args.get(1).map_or(Ok(10), |s| s.parse())?;
    let rounds: usize = args.get(2).map_or(Ok(5), |s| s.parse::<usize>())?.max(1);
    let mut src = VideoSource::open(std::path::Path::new(input), &VideoSourceOptions::default())?;
    let mut planes: Vec<YuvPlanes> = Vec::new();
    while planes.len() < frames {
        let Some(f) = src.next_frame()? else { break };
        if let FramePixels::Yuv(p) = f.pixels {
            planes.push(p);
        }
    }
    anyhow::ensure!(!planes.is_empty(), "{input}: no Y'CbCr frames");
    let p = ModelParams::default();
    let d = DisplayParams::new(&Display::default(), &p);
    let passes: Vec<(FusedYuv, FusedYuv)> = planes
        .iter()
        .map(|pl| {
            let st = fast_statistic_yuv(pl, 1, &p);
            let fp =
                FrameParams::from_state(AdaptationState::steady(st.g_cone, st.g_rod, &p), &d, &p);
            (
                FusedYuv::new(&fp, pl.signal),
                FusedYuv::interpolating(&fp, pl.signal),
            )
        })
        .collect();
    let (mut differ, mut n) = (0usize, 0usize);
    for (pl, (a, b)) in planes.iter().zip(&passes) {
        let (x, y) = (a.map(pl, 1), b.map(pl, 1));
        for (u, v) in [(&x.y, &y.y), (&x.u, &y.u), (&x.v, &y.v)] {
            differ += u.iter().zip(v.iter()).filter(|(s, t)| s != t).count();
            n += u.len();
        }
    }
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        for (times, interp) in [(&mut ta, false), (&mut tb, true)] {
            let t = Instant::now();
            for (pl, (a, b)) in planes.iter().zip(&passes) {
                std::hint::black_box(if interp { b } else { a }.map(pl, 1));
            }
            times.push(t.elapsed().as_secs_f64() * 1e3 / planes.len() as f64);
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!(
        "{} frames {}×{}, {rounds} rounds: fused-simd {:.2} ms/frame, fused-simd-interp {:.2} ms/frame; {differ} of {n} codes differ ({:.4} %)",
        planes.len(),
        planes[0].width,
        planes[0].height,
        median(&mut ta),
        median(&mut tb),
        100.0 * differ as f64 / n as f64
    );
    Ok(())
}

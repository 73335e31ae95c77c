//! Makes an HDR10 test clip (10-bit HEVC, PQ, BT.2020) from a real HDR
//! photograph: a slow pan across the image while the light level ramps over
//! two decades and back, so that the eye has something to adapt to.
//! Used by the end-to-end benchmarks (`scripts/bench-e2e.sh`); nothing it
//! writes is committed.
//!
//! ```text
//! cargo run --release --example hdr10_clip -- ../shared/data/Tree.exr out/pq1080.mkv 150 1920 1080
//! ```
//!
//! Without the full image, `tests/data/Tree_crop.exr` (320×320, committed)
//! works too, upscaled.

use adaptone::colour::{Primaries, mat3_inverse, mat3_mul, mat3_vec};
use adaptone::io::video::{OutputSignal, VideoCodec, VideoSink, VideoSinkOptions};
use adaptone::io::{FrameSink, OutputFrame, OutputPixels, PixelSpace, TimeBase, Timestamp};
use anyhow::{Context, bail};
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() < 2 {
        bail!("usage: hdr10_clip INPUT.exr OUTPUT.mkv [FRAMES=150] [WIDTH=1920] [HEIGHT=1080]");
    }
    let (input, output) = (PathBuf::from(&a[0]), PathBuf::from(&a[1]));
    let frames: usize = a.get(2).map(|s| s.parse()).transpose()?.unwrap_or(150);
    let w: usize = a.get(3).map(|s| s.parse()).transpose()?.unwrap_or(1920);
    let h: usize = a.get(4).map(|s| s.parse()).transpose()?.unwrap_or(1080);
    let img = adaptone::io::exr::read_exr(&input).with_context(|| input.display().to_string())?;
    let scale = img.white_luminance.unwrap_or(100.0);
    let to_xyz = img.space.to_xyz();
    let to_2020 = mat3_mul(
        &mat3_inverse(&Primaries::BT2020.rgb_to_xyz()).unwrap(),
        &to_xyz,
    );
    let m = match img.space {
        PixelSpace::Xyz => mat3_inverse(&Primaries::BT2020.rgb_to_xyz()).unwrap(),
        PixelSpace::LinearRgb(_) => to_2020,
    };
    let opts = VideoSinkOptions {
        codec: VideoCodec::Libx265,
        bits: 10,
        crf: 16.0,
        preset: "fast".into(),
        signal: OutputSignal::pq_bt2020(),
        ..Default::default()
    };
    if let Some(dir) = output.parent() {
        std::fs::create_dir_all(dir).ok();
    }
    let mut sink = VideoSink::create(&output, w, h, &opts)?;
    sink.set_frame_rate_hint(30, 1);
    let tb = TimeBase::from_fps(30, 1).unwrap();
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    for k in 0..frames {
        let t = k as f64 / frames.max(2) as f64;
        // Pan a window of 60% of the image from left to right; light level
        // from 2% to 100% and back (two decades), as a camera moving out of shade.
        let gain =
            0.02f64.powf((1.0 - (2.0 * std::f64::consts::PI * t).sin().max(0.0)).powi(2)) * scale;
        let win_w = img.width as f64 * 0.6;
        let win_h = win_w * h as f64 / w as f64;
        let x0 = (img.width as f64 - win_w) * t;
        let y0 = ((img.height as f64 - win_h) * 0.5).max(0.0);
        let mut rgb = vec![[0u16; 3]; w * h];
        std::thread::scope(|s| {
            for (ci, chunk) in rgb.chunks_mut(w * h.div_ceil(threads)).enumerate() {
                let img = &img;
                s.spawn(move || {
                    let row0 = ci * h.div_ceil(threads);
                    for (i, px) in chunk.iter_mut().enumerate() {
                        let (x, y) = (i % w, row0 + i / w);
                        let sx = ((x0 + x as f64 * win_w / w as f64) as usize).min(img.width - 1);
                        let sy = ((y0 + y as f64 * win_h / h as f64) as usize).min(img.height - 1);
                        let v = img.pixels[sy * img.width + sx].map(|c| {
                            if c.is_finite() {
                                c.max(0.0) as f64
                            } else {
                                0.0
                            }
                        });
                        let lin = mat3_vec(&m, v).map(|c| (c * gain).max(0.0));
                        *px = lin.map(|c| {
                            (adaptone::colour::transfer::pq_encode(c) * 65535.0 + 0.5) as u16
                        });
                    }
                });
            }
        });
        sink.write(OutputFrame {
            index: k as u64,
            pts: Timestamp::new(k as i64, tb),
            width: w,
            height: h,
            pixels: OutputPixels::Rgb16(rgb),
        })?;
    }
    let s = Box::new(sink).finish()?;
    println!(
        "{}: {} frames {w}×{h}, HDR10 (PQ BT.2020, 10-bit HEVC)",
        s.path.display(),
        s.frames
    );
    Ok(())
}

//! Decode and encode throughput of `adaptone::io::video`.
//!
//! ```text
//! cargo run --release --example video_throughput -- decode IN
//! cargo run --release --example video_throughput -- transcode IN OUT.mp4
//! ```
//!
//! `decode` reads every frame of IN into `YuvPlanes` and reports frames per
//! second. `transcode` also writes each frame as 8-bit 4:2:0 (samples above
//! 8 bits rounded down to 8, like `-vf format=yuv420p`) through the sink with
//! libx264 `veryfast`, CRF 18, the same work as
//! `ffmpeg -i IN -vf format=yuv420p -c:v libx264 -preset veryfast OUT.mp4`.
//! It reports the end-to-end rate and the time spent in the sink's calls.
//! `encode` first decodes up to 150 frames into memory (as 8-bit samples),
//! then times the sink alone on them.
//!
//! `vfr IN.mp4 OUT.mp4` writes a small variable-frame-rate clip (steps of
//! 1/24 s and 1/60 s, one 0.5 s gap) to IN.mp4 through the sink, then
//! decodes it and encodes it again to OUT.mp4, printing the timestamps, for
//! a look with `ffprobe -show_frames`.

use adaptone::colour::ycbcr::Signal;
use adaptone::io::video::{VideoSink, VideoSinkOptions, VideoSource, VideoSourceOptions};
use adaptone::io::{FramePixels, FrameSink, FrameSource, OutputFrame, OutputPixels, YuvPlanes};
use std::path::Path;
use std::time::{Duration, Instant};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        ["decode", input] => decode(Path::new(input)),
        ["transcode", input, output] => transcode(Path::new(input), Path::new(output)),
        ["encode", input, output] => encode(Path::new(input), Path::new(output)),
        ["vfr", input, output] => vfr(Path::new(input), Path::new(output)),
        _ => {
            eprintln!(
                "usage: video_throughput decode IN | transcode IN OUT.mp4 | encode IN OUT.mp4"
            );
            std::process::exit(2);
        }
    }
}

fn decode(input: &Path) -> anyhow::Result<()> {
    let start = Instant::now();
    let mut src = VideoSource::open(input, &VideoSourceOptions::default())?;
    println!("{}", src.info().description);
    let mut n = 0u64;
    let mut checksum = 0u64;
    while let Some(f) = src.next_frame()? {
        if let FramePixels::Yuv(p) = &f.pixels {
            checksum = checksum.wrapping_add(p.y[p.y.len() / 2] as u64);
        }
        n += 1;
    }
    let t = start.elapsed().as_secs_f64();
    println!(
        "decode: {n} frames in {t:.2} s = {:.1} fps (checksum {checksum})",
        n as f64 / t
    );
    Ok(())
}

/// Planes of more than 8 bits → 8-bit (drop the low bits), same signal otherwise.
fn to_8bit(p: &YuvPlanes, sink: Signal) -> YuvPlanes {
    let shift = p.signal.bits.saturating_sub(8);
    let down = |v: &[u16]| v.iter().map(|&s| s >> shift).collect::<Vec<u16>>();
    YuvPlanes {
        signal: sink,
        chroma: p.chroma,
        width: p.width,
        height: p.height,
        y: down(&p.y).into(),
        u: down(&p.u).into(),
        v: down(&p.v).into(),
    }
}

fn transcode(input: &Path, output: &Path) -> anyhow::Result<()> {
    let start = Instant::now();
    let mut src = VideoSource::open(input, &VideoSourceOptions::default())?;
    println!("{}", src.info().description);
    let opts = VideoSinkOptions {
        preset: "veryfast".into(),
        ..Default::default()
    };
    let mut sink = VideoSink::create(output, src.info().width, src.info().height, &opts)?;
    if let Some((n, d)) = src.frame_rate() {
        sink.set_frame_rate_hint(n, d);
    }
    // Write 8-bit planes tagged as the sink's (BT.709); the point is the cost.
    let signal = sink.signal();
    let mut in_sink = Duration::ZERO;
    let mut n = 0u64;
    while let Some(f) = src.next_frame()? {
        let FramePixels::Yuv(p) = &f.pixels else {
            anyhow::bail!("not Y'CbCr")
        };
        let planes = to_8bit(p, signal);
        let t = Instant::now();
        sink.write(OutputFrame {
            index: f.index,
            pts: f.pts,
            width: f.width,
            height: f.height,
            pixels: OutputPixels::Yuv(planes),
        })?;
        in_sink += t.elapsed();
        n += 1;
    }
    let t = Instant::now();
    let summary = Box::new(sink).finish()?;
    in_sink += t.elapsed();
    let total = start.elapsed().as_secs_f64();
    println!(
        "transcode: {n} frames in {total:.2} s = {:.1} fps end to end; {:.2} s inside the sink ({:.1} fps); wrote {}",
        n as f64 / total,
        in_sink.as_secs_f64(),
        n as f64 / in_sink.as_secs_f64(),
        summary.path.display()
    );
    Ok(())
}

fn encode(input: &Path, output: &Path) -> anyhow::Result<()> {
    let mut src = VideoSource::open(input, &VideoSourceOptions::default())?;
    println!("{}", src.info().description);
    let opts = VideoSinkOptions {
        preset: "veryfast".into(),
        ..Default::default()
    };
    let (w, h) = (src.info().width, src.info().height);
    let mut frames = Vec::new();
    while frames.len() < 150 {
        let Some(f) = src.next_frame()? else { break };
        let FramePixels::Yuv(p) = &f.pixels else {
            anyhow::bail!("not Y'CbCr")
        };
        let shift = p.signal.bits.saturating_sub(8);
        let down = |v: &[u16]| v.iter().map(|&s| (s >> shift) as u8).collect::<Vec<u8>>();
        frames.push((f.index, f.pts, down(&p.y), down(&p.u), down(&p.v)));
    }
    let start = Instant::now();
    let mut sink = VideoSink::create(output, w, h, &opts)?;
    if let Some((n, d)) = src.frame_rate() {
        sink.set_frame_rate_hint(n, d);
    }
    let signal = sink.signal();
    let up = |v: &[u8]| v.iter().map(|&s| s as u16).collect::<Vec<u16>>();
    for (index, pts, y, u, v) in &frames {
        let planes = YuvPlanes {
            signal,
            chroma: adaptone::io::Chroma::Cs420,
            width: w,
            height: h,
            y: up(y).into(),
            u: up(u).into(),
            v: up(v).into(),
        };
        sink.write(OutputFrame {
            index: *index,
            pts: *pts,
            width: w,
            height: h,
            pixels: OutputPixels::Yuv(planes),
        })?;
    }
    Box::new(sink).finish()?;
    let t = start.elapsed().as_secs_f64();
    println!(
        "encode: {} frames in {t:.2} s = {:.1} fps (8-bit yuv420p → x264 veryfast, CRF 18)",
        frames.len(),
        frames.len() as f64 / t
    );
    Ok(())
}

fn vfr(input: &Path, output: &Path) -> anyhow::Result<()> {
    use adaptone::io::{Chroma, TimeBase, Timestamp};
    let base = TimeBase::new(1, 600).expect("time base");
    let steps = [25, 25, 25, 10, 10, 10, 10, 300, 25, 10, 25, 10];
    let mut ticks = vec![0i64];
    for s in steps {
        ticks.push(ticks[ticks.len() - 1] + s);
    }
    let (w, h) = (320, 180);
    let opts = VideoSinkOptions {
        preset: "veryfast".into(),
        ..Default::default()
    };
    let mut sink = VideoSink::create(input, w, h, &opts)?;
    let signal = sink.signal();
    for (i, &t) in ticks.iter().enumerate() {
        let y: Vec<u16> = (0..w * h)
            .map(|k| 16 + ((k % w + 8 * i) % 200) as u16)
            .collect();
        let (cw, ch) = Chroma::Cs420.plane_size(w, h);
        let planes = YuvPlanes {
            signal,
            chroma: Chroma::Cs420,
            width: w,
            height: h,
            y: y.into(),
            u: vec![128; cw * ch].into(),
            v: vec![128; cw * ch].into(),
        };
        sink.write(OutputFrame {
            index: i as u64,
            pts: Timestamp::new(t, base),
            width: w,
            height: h,
            pixels: OutputPixels::Yuv(planes),
        })?;
    }
    Box::new(sink).finish()?;
    let mut src = VideoSource::open(input, &VideoSourceOptions::default())?;
    println!("{}", src.info().description);
    let mut sink = VideoSink::create(output, w, h, &opts)?;
    while let Some(f) = src.next_frame()? {
        let FramePixels::Yuv(p) = f.pixels else {
            anyhow::bail!("not Y'CbCr")
        };
        println!(
            "frame {:2}: pts {} × {}/{} s = {:.6} s",
            f.index,
            f.pts.ticks,
            f.pts.base.num,
            f.pts.base.den,
            f.pts.seconds()
        );
        sink.write(OutputFrame {
            index: f.index,
            pts: f.pts,
            width: w,
            height: h,
            pixels: OutputPixels::Yuv(p),
        })?;
    }
    let s = Box::new(sink).finish()?;
    let r = adaptone::io::video::probe(output)?;
    println!(
        "{}: {} frames, time base {}/{}, tags {:?}",
        s.path.display(),
        r.frames,
        r.time_base.num,
        r.time_base.den,
        r.stream_tags
    );
    Ok(())
}

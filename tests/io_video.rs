//! Video in and out through ffmpeg-next. Every fixture is made at test time
//! through ffmpeg-next (the sink, or the raw helper below), small and fast.

use adaptone::colour::Primaries;
use adaptone::colour::ycbcr::{Signal, Transfer, YuvMatrix, YuvRange};
use adaptone::io::video::{
    self, ErrorPolicy, MasteringDisplayOptions, OutputSignal, PrimariesName, TransferName,
    VideoCodec, VideoSink, VideoSinkOptions, VideoSource, VideoSourceOptions,
};
use adaptone::io::{
    Chroma, Frame, FramePixels, FrameSink, FrameSource, IoError, OutputFrame, OutputPixels,
    TimeBase, Timestamp, YuvPlanes,
};
use ffmpeg_next as ffmpeg;
use std::cmp::Ordering;
use std::path::{Path, PathBuf};

mod common;
use common::Rng;

// ---------------------------------------------------------------- helpers

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

/// A picture of the sink's signal: a gradient that moves with `k`, plus
/// noise when `noisy` (so that every frame costs many bits).
fn picture(signal: Signal, w: usize, h: usize, k: u64, noisy: bool) -> YuvPlanes {
    let (cw, ch) = Chroma::Cs420.plane_size(w, h);
    let max = (1u32 << signal.bits) - 1;
    let lo = 16 << (signal.bits - 8);
    let span = 219 << (signal.bits - 8);
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ (k + 1));
    let mut y = Vec::with_capacity(w * h);
    for yy in 0..h {
        for xx in 0..w {
            let base = lo + ((xx + yy + 3 * k as usize) % 64) as u32 * span / 64;
            let n = if noisy {
                (rng.next() % (span as u64 / 4)) as u32
            } else {
                0
            };
            y.push((base + n).min(max) as u16);
        }
    }
    let mid = 1u16 << (signal.bits - 1);
    let u = (0..cw * ch)
        .map(|i| mid + ((i as u64 + k) % 16) as u16)
        .collect();
    let v = (0..cw * ch)
        .map(|i| mid - ((i as u64 + 2 * k) % 16) as u16)
        .collect();
    YuvPlanes {
        signal,
        chroma: Chroma::Cs420,
        width: w,
        height: h,
        y: y.into(),
        u,
        v,
    }
}

fn out_frame(index: u64, pts: Timestamp, planes: YuvPlanes) -> OutputFrame {
    OutputFrame {
        index,
        pts,
        width: planes.width,
        height: planes.height,
        pixels: OutputPixels::Yuv(planes),
    }
}

fn tb(num: i64, den: i64) -> TimeBase {
    TimeBase::new(num, den).unwrap()
}

/// Writes `ticks.len()` frames at those ticks of `base` and finishes.
fn write_clip(
    path: &Path,
    opts: &VideoSinkOptions,
    w: usize,
    h: usize,
    base: TimeBase,
    ticks: &[i64],
    noisy: bool,
) {
    let mut sink = VideoSink::create(path, w, h, opts).expect("create sink");
    let signal = sink.signal();
    for (i, &t) in ticks.iter().enumerate() {
        sink.write(out_frame(
            i as u64,
            Timestamp::new(t, base),
            picture(signal, w, h, i as u64, noisy),
        ))
        .expect("write");
    }
    let summary = Box::new(sink).finish().expect("finish");
    assert_eq!(summary.path, path);
    assert_eq!(summary.frames, ticks.len() as u64);
}

fn fast_x264() -> VideoSinkOptions {
    VideoSinkOptions {
        preset: "veryfast".into(),
        ..Default::default()
    }
}

fn read_all(path: &Path, opts: &VideoSourceOptions) -> (VideoSource, Vec<Frame>, Option<IoError>) {
    let mut src = VideoSource::open(path, opts).expect("open source");
    let mut frames = Vec::new();
    let err = loop {
        match src.next_frame() {
            Ok(Some(f)) => frames.push(f),
            Ok(None) => break None,
            Err(e) => break Some(e),
        }
    };
    (src, frames, err)
}

fn same_instants(a: &[Timestamp], b: &[Timestamp]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.cmp_exact(y) == Ordering::Equal)
}

fn yuv(f: &Frame) -> &YuvPlanes {
    match &f.pixels {
        FramePixels::Yuv(p) => p,
        FramePixels::Linear { .. } => panic!("expected Y'CbCr planes, got linear RGB"),
    }
}

fn no_stray_files(dir: &Path, keep: &[&Path]) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        assert!(
            keep.iter().any(|k| *k == p),
            "unexpected file {}",
            p.display()
        );
    }
}

// ------------------------------------------------------- VFR timestamps

/// 1/24 s, 1/60 s steps and one 0.5 s gap, in a 1/600 s time base.
fn vfr_ticks(start: i64) -> Vec<i64> {
    let steps = [25, 25, 25, 10, 10, 10, 10, 300, 25, 10, 25, 10, 10, 25, 25];
    let mut t = vec![start];
    for s in steps {
        t.push(t.last().unwrap() + s);
    }
    t
}

#[test]
fn vfr_timestamps_survive_decode_and_encode() {
    let dir = tmp();
    let base = tb(1, 600);
    let ticks = vfr_ticks(0);
    let input: Vec<Timestamp> = ticks.iter().map(|&t| Timestamp::new(t, base)).collect();
    let src_path = dir.path().join("vfr_in.mp4");
    write_clip(&src_path, &fast_x264(), 64, 48, base, &ticks, false);

    // Decode: every frame, exact instants, in order.
    let (src, frames, err) = read_all(&src_path, &VideoSourceOptions::default());
    assert!(err.is_none(), "{err:?}");
    assert!(src.stats().complete(), "{:?}", src.stats());
    let decoded: Vec<Timestamp> = frames.iter().map(|f| f.pts).collect();
    assert!(
        same_instants(&decoded, &input),
        "decoded {decoded:?}\n expected {input:?}"
    );

    // Re-encode (x264 with B-frames, and x265) into MP4 and MOV: every output
    // PTS equals its input PTS as an exact rational, and nothing is added.
    for (name, codec) in [
        ("vfr_out.mp4", VideoCodec::Libx264),
        ("vfr_out.mov", VideoCodec::Libx264),
        ("vfr_out_hevc.mp4", VideoCodec::Libx265),
    ] {
        let out = dir.path().join(name);
        let opts = VideoSinkOptions {
            codec,
            preset: "fast".into(),
            ..Default::default()
        };
        let mut sink = VideoSink::create(&out, 64, 48, &opts).unwrap();
        for f in &frames {
            let p = yuv(f).clone();
            sink.write(out_frame(f.index, f.pts, p)).unwrap();
        }
        assert_eq!(sink.rounded_timestamps().0, 0);
        Box::new(sink).finish().unwrap();
        let report = video::probe(&out).unwrap();
        assert!(report.errors.is_empty(), "{:?}", report.errors);
        assert_eq!(report.frames, ticks.len() as u64, "{name}");
        assert!(
            same_instants(&report.pts, &input),
            "{name}: {:?}\n expected {input:?}",
            report.seconds()
        );
        // The packets carry durations: the stream lasts from the first frame to
        // the end of the last one, whose duration is the previous interval.
        let last_step = ticks[ticks.len() - 1] - ticks[ticks.len() - 2];
        let end = Timestamp::new(ticks[ticks.len() - 1] + last_step, base);
        let duration = Timestamp::new(report.duration.expect("stream duration"), report.time_base);
        assert_eq!(
            duration.cmp_exact(&end),
            Ordering::Equal,
            "{name}: duration {}",
            duration.seconds()
        );
        assert_eq!(report.nb_frames, Some(ticks.len() as u64));
    }
}

#[test]
fn vfr_with_a_late_start_keeps_its_offset() {
    let dir = tmp();
    let base = tb(1, 600);
    let ticks = vfr_ticks(901); // starts at 1.50166… s: not a whole millisecond
    let input: Vec<Timestamp> = ticks.iter().map(|&t| Timestamp::new(t, base)).collect();
    for name in ["late.mp4", "late.mkv"] {
        let path = dir.path().join(name);
        write_clip(&path, &fast_x264(), 64, 48, base, &ticks, false);
        let report = video::probe(&path).unwrap();
        let got = report.seconds();
        let want: Vec<f64> = input.iter().map(|t| t.seconds()).collect();
        assert_eq!(report.frames, ticks.len() as u64);
        // MKV stores milliseconds: within 0.5 ms; MP4 exact.
        if name.ends_with("mkv") {
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    (g - w).abs() <= 0.0005 + 1e-12,
                    "{name}: {got:?} vs {want:?}"
                );
            }
        } else {
            assert!(
                same_instants(&report.pts, &input),
                "{name}: {got:?} vs {want:?}"
            );
        }
    }
}

// ------------------------------------------------------ round trips

/// Luminance of linear RGB in `p` (the Y row of its RGB→XYZ matrix).
fn luminance(p: &Primaries, rgb: [f64; 3]) -> f64 {
    let m = p.rgb_to_xyz();
    m[1][0] * rgb[0] + m[1][1] * rgb[1] + m[1][2] * rgb[2]
}

/// Unquantised code values of linear RGB under `s`.
fn exact_codes(s: &Signal, lin: [f64; 3]) -> [f64; 3] {
    let ycc = s.matrix.from_rgb(s.transfer.encode(lin));
    let k = (1u32 << (s.bits - 8)) as f64;
    match s.range {
        YuvRange::Limited => [
            16.0 * k + 219.0 * k * ycc[0],
            128.0 * k + 224.0 * k * ycc[1],
            128.0 * k + 224.0 * k * ycc[2],
        ],
        YuvRange::Full => {
            let max = ((1u32 << s.bits) - 1) as f64;
            let mid = (1u32 << (s.bits - 1)) as f64;
            [max * ycc[0], mid + max * ycc[1], mid + max * ycc[2]]
        }
    }
}

fn decode_codes(s: &Signal, code: [f64; 3]) -> [f64; 3] {
    s.transfer
        .decode(s.matrix.to_rgb(s.range.normalise(code, s.bits)))
}

/// The quantisation bound of one patch: the largest relative luminance
/// change from moving Y', Cb and Cr anywhere within ±½ code of their exact
/// values (a 5×5×5 grid over the box, corners included, plus 2 %).
fn quantisation_bound(s: &Signal, lin: [f64; 3]) -> f64 {
    let c = exact_codes(s, lin);
    let y = luminance(&s.primaries, lin);
    let steps = [-0.5, -0.25, 0.0, 0.25, 0.5];
    let mut worst: f64 = 0.0;
    for a in steps {
        for b in steps {
            for d in steps {
                let l = luminance(
                    &s.primaries,
                    decode_codes(s, [c[0] + a, c[1] + b, c[2] + d]),
                );
                worst = worst.max((l - y).abs() / y);
            }
        }
    }
    worst * 1.02
}

/// Patches of several luminances and colours that the signal can carry
/// without clipping (at most 8 × 9 of them).
fn patch_set(s: &Signal, luminances: &[f64]) -> Vec<[f64; 3]> {
    let colours = [
        [1.0, 1.0, 1.0],
        [1.0, 0.5, 0.2],
        [0.2, 0.5, 1.0],
        [0.3, 1.0, 0.3],
        [1.0, 0.1, 0.1],
        [1.0, 0.2, 1.0],
    ];
    let mut out = Vec::new();
    for &l in luminances {
        for c in colours {
            let lin = c.map(|v| v * l / luminance(&s.primaries, c));
            let enc = s.transfer.encode(lin);
            if enc.iter().all(|&v| (0.0..=1.0).contains(&v))
                && s.decode(s.encode(lin)).iter().all(|v| v.is_finite())
            {
                out.push(lin);
            }
        }
    }
    out.truncate(72);
    out
}

/// Planes with each patch as a flat 16×8 block (aligned to the 2×2 chroma
/// grid, so 4:2:0 loses nothing).
fn patch_planes(s: &Signal, patches: &[[f64; 3]]) -> YuvPlanes {
    let (w, h) = (128, 72);
    let (cw, ch) = Chroma::Cs420.plane_size(w, h);
    let filler = s.encode([10.0; 3]);
    let code = |x: usize, y: usize| {
        let k = (y / 8) * 8 + x / 16;
        patches.get(k).map(|&lin| s.encode(lin)).unwrap_or(filler)
    };
    let mut p = YuvPlanes {
        signal: *s,
        chroma: Chroma::Cs420,
        width: w,
        height: h,
        y: vec![0; w * h].into(),
        u: vec![0; cw * ch].into(),
        v: vec![0; cw * ch].into(),
    };
    for y in 0..h {
        for x in 0..w {
            p.y[y * w + x] = code(x, y)[0];
        }
    }
    for y in 0..ch {
        for x in 0..cw {
            let c = code(2 * x, 2 * y);
            p.u[y * cw + x] = c[1];
            p.v[y * cw + x] = c[2];
        }
    }
    p
}

struct RoundTrip {
    max: f64,
    mean: f64,
    max_bound: f64,
    /// (luminance, error, bound) of the grey patches.
    greys: Vec<(f64, f64, f64)>,
}

impl RoundTrip {
    fn report(&self, what: &str) {
        eprintln!(
            "{what}: {} patches, max rel. luminance error {:.3} %, mean {:.3} % (largest per-patch bound {:.3} %)",
            self.greys.len() * 6,
            100.0 * self.max,
            100.0 * self.mean,
            100.0 * self.max_bound
        );
        let g: Vec<String> = self
            .greys
            .iter()
            .map(|(l, e, b)| format!("{l:.1}: {:.3}% (≤{:.3}%)", 100.0 * e, 100.0 * b))
            .collect();
        eprintln!("  greys (cd/m²: error (bound)): {}", g.join(", "));
    }
}

/// Patches → encoder (lossless) → file → VideoSource → reference decode.
fn round_trip(
    path: &Path,
    opts: &VideoSinkOptions,
    luminances: &[f64],
    expect: Signal,
) -> RoundTrip {
    let mut sink = VideoSink::create(path, 128, 72, opts).unwrap();
    let s = sink.signal();
    assert_eq!(s, expect);
    let patches = patch_set(&s, luminances);
    assert!(
        patches.len() >= 3 * luminances.len(),
        "too few patches in gamut: {}",
        patches.len()
    );
    let planes = patch_planes(&s, &patches);
    for i in 0..3 {
        sink.write(out_frame(
            i,
            Timestamp::new(i as i64, tb(1, 25)),
            planes.clone(),
        ))
        .unwrap();
    }
    Box::new(sink).finish().unwrap();

    let (src, frames, err) = read_all(path, &VideoSourceOptions::default());
    assert!(err.is_none(), "{err:?}");
    assert_eq!(frames.len(), 3);
    assert_eq!(src.signal(), expect, "signal from the stream's tags");
    let got = yuv(&frames[1]);
    assert_eq!(got.signal, expect);
    // Lossless coding: the code values come back unchanged.
    assert_eq!(got.y, planes.y);
    assert_eq!(got.u, planes.u);
    assert_eq!(got.v, planes.v);
    let linear = got.to_linear();
    let (mut max, mut sum, mut max_bound) = (0.0f64, 0.0, 0.0f64);
    let mut greys = Vec::new();
    for (k, &lin) in patches.iter().enumerate() {
        let (x, y) = ((k % 8) * 16 + 8, (k / 8) * 8 + 4);
        let px = linear[y * 128 + x].map(f64::from);
        let want = luminance(&expect.primaries, lin);
        let err = (luminance(&expect.primaries, px) - want).abs() / want;
        let bound = quantisation_bound(&expect, lin);
        assert!(
            err <= bound + 1e-6,
            "patch {k} {lin:?}: luminance error {err:.5} > bound {bound:.5}"
        );
        max = max.max(err);
        max_bound = max_bound.max(bound);
        sum += err;
        if lin[0] == lin[1] && lin[1] == lin[2] {
            greys.push((want, err, bound));
        }
    }
    RoundTrip {
        max,
        mean: sum / patches.len() as f64,
        max_bound,
        greys,
    }
}

#[test]
fn pq_round_trip_hevc_10bit() {
    let dir = tmp();
    let opts = VideoSinkOptions {
        codec: VideoCodec::Libx265,
        bits: 10,
        lossless: true,
        preset: "ultrafast".into(),
        signal: OutputSignal::pq_bt2020(),
        ..Default::default()
    };
    let expect = Signal {
        matrix: YuvMatrix::Bt2020Ncl,
        range: YuvRange::Limited,
        transfer: Transfer::Pq,
        primaries: Primaries::BT2020,
        bits: 10,
    };
    let lums = [
        0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 203.0, 500.0, 1000.0, 2000.0, 4000.0,
    ];
    for name in ["pq.mkv", "pq.mp4"] {
        let r = round_trip(&dir.path().join(name), &opts, &lums, expect);
        r.report(&format!("PQ 10-bit HEVC ({name})"));
        // From 1 cd/m² up, a 10-bit PQ grey is within 1.2 % (half a Y' code).
        assert!(
            r.greys
                .iter()
                .filter(|g| g.0 >= 1.0)
                .all(|&(_, e, _)| e < 0.012),
            "{:?}",
            r.greys
        );
    }
}

#[test]
fn hlg_round_trip_hevc_10bit() {
    let dir = tmp();
    let opts = VideoSinkOptions {
        codec: VideoCodec::Libx265,
        bits: 10,
        lossless: true,
        preset: "ultrafast".into(),
        signal: OutputSignal::hlg_bt2020(),
        ..Default::default()
    };
    let expect = Signal {
        matrix: YuvMatrix::Bt2020Ncl,
        range: YuvRange::Limited,
        transfer: Transfer::Hlg { peak: 1000.0 },
        primaries: Primaries::BT2020,
        bits: 10,
    };
    let lums = [0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 203.0, 500.0, 1000.0];
    let r = round_trip(&dir.path().join("hlg.mkv"), &opts, &lums, expect);
    r.report("HLG 10-bit HEVC");
    // The nominal peak is an option of the source.
    let o = VideoSourceOptions {
        hlg_peak: 2000.0,
        ..Default::default()
    };
    let src = VideoSource::open(&dir.path().join("hlg.mkv"), &o).unwrap();
    assert_eq!(src.signal().transfer, Transfer::Hlg { peak: 2000.0 });
}

#[test]
fn sdr_round_trip_h264_8bit() {
    let dir = tmp();
    let opts = VideoSinkOptions {
        lossless: true,
        preset: "ultrafast".into(),
        ..Default::default()
    };
    let expect = Signal {
        matrix: YuvMatrix::Bt709,
        range: YuvRange::Limited,
        transfer: Transfer::Bt1886 { white: 100.0 },
        primaries: Primaries::BT709,
        bits: 8,
    };
    let lums = [0.1, 0.3, 1.0, 3.0, 10.0, 20.0, 50.0, 100.0];
    let r = round_trip(&dir.path().join("sdr.mp4"), &opts, &lums, expect);
    r.report("SDR 8-bit H.264");
    // The white is an option of the source: twice the white, twice the light.
    let o = VideoSourceOptions {
        sdr_white: 200.0,
        ..Default::default()
    };
    let (_, frames, _) = read_all(&dir.path().join("sdr.mp4"), &o);
    let p = yuv(&frames[0]);
    assert_eq!(p.signal.transfer, Transfer::Bt1886 { white: 200.0 });
}

/// 8-bit planes (what the fused passes write) go into the picture row by
/// row: lossless H.264 decodes to exactly the codes written, at a width
/// whose rows the picture pads (38 samples in rows of 64), over frames
/// written into the same reused picture.
#[test]
fn eight_bit_planes_decode_to_the_codes_written() {
    let dir = tmp();
    let path = dir.path().join("y8.mkv");
    let opts = VideoSinkOptions {
        lossless: true,
        preset: "ultrafast".into(),
        ..Default::default()
    };
    let (w, h) = (38, 12);
    let mut sink = VideoSink::create(&path, w, h, &opts).expect("create sink");
    let signal = sink.signal();
    let narrow = |p: &adaptone::io::Plane| p.iter().map(|&c| c as u8).collect::<Vec<u8>>();
    let mut written = Vec::new();
    for i in 0..4u64 {
        let p = picture(signal, w, h, i, true);
        let p8 = adaptone::io::YuvPlanes8 {
            signal: p.signal,
            chroma: p.chroma,
            width: w,
            height: h,
            y: narrow(&p.y),
            u: narrow(&p.u),
            v: narrow(&p.v),
        };
        sink.write(OutputFrame {
            index: i,
            pts: Timestamp::new(i as i64, tb(1, 25)),
            width: w,
            height: h,
            pixels: OutputPixels::Yuv8(p8),
        })
        .expect("write");
        written.push(p);
    }
    Box::new(sink).finish().expect("finish");
    let (_, frames, err) = read_all(&path, &VideoSourceOptions::default());
    assert!(err.is_none(), "{err:?}");
    assert_eq!(frames.len(), written.len());
    for (i, (f, p)) in frames.iter().zip(&written).enumerate() {
        let d = yuv(f);
        assert_eq!((d.width, d.height), (w, h));
        assert!(d.y[..] == p.y[..], "frame {i}: luma differs");
        assert!(
            d.u[..] == p.u[..] && d.v[..] == p.v[..],
            "frame {i}: chroma differs"
        );
    }
    // Planes of another size are refused, naming the frame; nothing is left.
    let bad = dir.path().join("bad.mkv");
    let mut sink = VideoSink::create(&bad, w, h, &opts).expect("create sink");
    let mut p8 = adaptone::kernel::yuv::FusedYuv::empty_output(w, h, 100.0);
    p8.y.truncate(w * h - 1);
    let e = sink
        .write(OutputFrame {
            index: 3,
            pts: Timestamp::new(0, tb(1, 25)),
            width: w,
            height: h,
            pixels: OutputPixels::Yuv8(p8),
        })
        .expect_err("short luma plane accepted");
    assert!(e.to_string().contains("plane sizes"), "{e}");
}

#[test]
fn rgb_frames_are_converted_with_the_reference_matrix() {
    let dir = tmp();
    let path = dir.path().join("rgb.mp4");
    let opts = VideoSinkOptions {
        lossless: true,
        preset: "ultrafast".into(),
        ..Default::default()
    };
    let mut sink = VideoSink::create(&path, 64, 48, &opts).unwrap();
    // Left half white, right half pure red (8-bit), then the same in 16-bit.
    let rgb8: Vec<[u8; 3]> = (0..64 * 48)
        .map(|i| {
            if i % 64 < 32 {
                [255, 255, 255]
            } else {
                [255, 0, 0]
            }
        })
        .collect();
    let rgb16: Vec<[u16; 3]> = rgb8.iter().map(|c| c.map(|v| v as u16 * 257)).collect();
    let t = |k| Timestamp::new(k, tb(1, 30));
    sink.write(OutputFrame {
        index: 0,
        pts: t(0),
        width: 64,
        height: 48,
        pixels: OutputPixels::Rgb8(rgb8),
    })
    .unwrap();
    sink.write(OutputFrame {
        index: 1,
        pts: t(1),
        width: 64,
        height: 48,
        pixels: OutputPixels::Rgb16(rgb16),
    })
    .unwrap();
    let e = sink.write(OutputFrame {
        index: 2,
        pts: t(2),
        width: 64,
        height: 48,
        pixels: OutputPixels::Linear(vec![[0.5; 3]; 64 * 48]),
    });
    assert!(
        matches!(e, Err(IoError::Encode { frame: Some(2), .. })),
        "{e:?}"
    );
    Box::new(sink).finish().unwrap();
    let (_, frames, err) = read_all(&path, &VideoSourceOptions::default());
    assert!(err.is_none());
    assert_eq!(frames.len(), 2);
    for f in &frames {
        let p = yuv(f);
        // White: Y' 235, Cb = Cr = 128. BT.709 red: Y' 16 + 219·0.2126 → 63, Cr 240.
        assert_eq!((p.y[0], p.u[0], p.v[0]), (235, 128, 128));
        assert_eq!((p.y[40], p.v[20]), (63, 240));
    }
}

// ------------------------------------------------ raw fixtures, formats

type Tags = (
    ffmpeg::color::Space,
    ffmpeg::color::Range,
    ffmpeg::color::TransferCharacteristic,
    ffmpeg::color::Primaries,
);

fn untagged() -> Tags {
    (
        ffmpeg::color::Space::Unspecified,
        ffmpeg::color::Range::Unspecified,
        ffmpeg::color::TransferCharacteristic::Unspecified,
        ffmpeg::color::Primaries::Unspecified,
    )
}

/// A clip written straight through ffmpeg-next, for what the sink will not
/// make: other pixel formats (`rawvideo` in NUT), odd colour tags, broken
/// timestamps (`ffv1` in Matroska, packets re-stamped with `pts`/`dts`).
struct Raw<'a> {
    codec: &'static str,
    muxer: &'static str,
    pix: ffmpeg::format::Pixel,
    w: u32,
    h: u32,
    pts: &'a [i64],
    dts: Option<&'a [i64]>,
    tags: Tags,
}

fn raw_clip(path: &Path, r: &Raw, fill: impl Fn(&mut ffmpeg::frame::Video, usize)) {
    video::init();
    let tb = ffmpeg::Rational::new(1, 1000);
    let mut octx = ffmpeg::format::output_as(path.to_str().unwrap(), r.muxer).unwrap();
    let codec = ffmpeg::encoder::find_by_name(r.codec).unwrap();
    let mut enc = ffmpeg::codec::context::Context::new_with_codec(codec)
        .encoder()
        .video()
        .unwrap();
    enc.set_width(r.w);
    enc.set_height(r.h);
    enc.set_format(r.pix);
    enc.set_time_base(tb);
    enc.set_colorspace(r.tags.0);
    enc.set_color_range(r.tags.1);
    enc.set_color_transfer_characteristic(r.tags.2);
    enc.set_color_primaries(r.tags.3);
    if octx
        .format()
        .flags()
        .contains(ffmpeg::format::Flags::GLOBAL_HEADER)
    {
        enc.set_flags(ffmpeg::codec::Flags::GLOBAL_HEADER);
    }
    let mut enc = enc.open_with(ffmpeg::Dictionary::new()).unwrap();
    octx.add_stream_with(&enc).unwrap().set_time_base(tb);
    octx.write_header().unwrap();
    let stb = octx.stream(0).unwrap().time_base();
    let mut k = 0;
    let mut flush = |enc: &mut ffmpeg::encoder::video::Encoder,
                     octx: &mut ffmpeg::format::context::Output| {
        let mut p = ffmpeg::Packet::empty();
        while enc.receive_packet(&mut p).is_ok() {
            p.set_pts(Some(r.pts[k]));
            p.set_dts(Some(r.dts.map_or(r.pts[k], |d| d[k])));
            p.set_duration(0);
            p.set_stream(0);
            p.rescale_ts(tb, stb);
            p.write_interleaved(octx).unwrap();
            k += 1;
        }
    };
    for i in 0..r.pts.len() {
        let mut f = ffmpeg::frame::Video::new(r.pix, r.w, r.h);
        fill(&mut f, i);
        f.set_pts(Some(i as i64));
        enc.send_frame(&f).unwrap();
        flush(&mut enc, &mut octx);
    }
    enc.send_eof().unwrap();
    flush(&mut enc, &mut octx);
    octx.write_trailer().unwrap();
}

/// Fills plane `i` row by row with `value(x, y)` as 1- or 2-byte samples.
fn fill_plane(
    f: &mut ffmpeg::frame::Video,
    i: usize,
    w: usize,
    h: usize,
    two: bool,
    value: impl Fn(usize, usize) -> u16,
) {
    let stride = f.stride(i);
    let data = f.data_mut(i);
    for y in 0..h {
        for x in 0..w {
            let v = value(x, y);
            if two {
                data[y * stride + 2 * x..y * stride + 2 * x + 2].copy_from_slice(&v.to_le_bytes());
            } else {
                data[y * stride + x] = v as u8;
            }
        }
    }
}

const ONE_FRAME: &[i64] = &[0, 40];

#[test]
fn semi_planar_and_packed_formats_are_repacked_exactly() {
    use ffmpeg::format::Pixel;
    let dir = tmp();
    let (w, h) = (64usize, 48usize);
    let luma = |x: usize, y: usize| (16 + (x * 3 + y * 5) % 200) as u16;
    let cb = |x: usize, y: usize| (100 + (x + 2 * y) % 50) as u16;
    let cr = |x: usize, y: usize| (120 + (3 * x + y) % 40) as u16;
    // NV12: interleaved CbCr.
    let nv12 = dir.path().join("nv12.nut");
    let raw = Raw {
        codec: "rawvideo",
        muxer: "nut",
        pix: Pixel::NV12,
        w: w as u32,
        h: h as u32,
        pts: ONE_FRAME,
        dts: None,
        tags: untagged(),
    };
    raw_clip(&nv12, &raw, |f, _| {
        fill_plane(f, 0, w, h, false, luma);
        fill_plane(f, 1, w, h / 2, false, |x, y| {
            if x % 2 == 0 {
                cb(x / 2, y)
            } else {
                cr(x / 2, y)
            }
        });
    });
    // YUYV 4:2:2 packed: Y0 Cb Y1 Cr. Checked as 4:2:2 below.
    let yuyv = dir.path().join("yuyv.nut");
    raw_clip(
        &yuyv,
        &Raw {
            pix: Pixel::YUYV422,
            ..raw
        },
        |f, _| {
            fill_plane(f, 0, 2 * w, h, false, |x, y| match x % 4 {
                0 | 2 => luma(x / 2, y),
                1 => cb(x / 4, y / 2),
                _ => cr(x / 4, y / 2),
            });
        },
    );
    // 10-bit big-endian planar.
    let be = dir.path().join("be.nut");
    raw_clip(
        &be,
        &Raw {
            pix: Pixel::YUV420P10BE,
            ..raw
        },
        |f, _| {
            let sw = |v: u16| v.swap_bytes();
            fill_plane(f, 0, w, h, true, |x, y| sw(luma(x, y) * 4));
            fill_plane(f, 1, w / 2, h / 2, true, |x, y| sw(cb(x, y) * 4));
            fill_plane(f, 2, w / 2, h / 2, true, |x, y| sw(cr(x, y) * 4));
        },
    );
    for (path, bits, scale, chroma) in [
        (&nv12, 8, 1u16, Chroma::Cs420),
        (&be, 10, 4, Chroma::Cs420),
        (&yuyv, 8, 1, Chroma::Cs422),
    ] {
        let (src, frames, err) = read_all(path, &VideoSourceOptions::default());
        assert!(err.is_none(), "{err:?}");
        assert_eq!(frames.len(), 2);
        let p = yuv(&frames[0]);
        assert_eq!((p.chroma, p.signal.bits), (chroma, bits));
        let yshift = if chroma == Chroma::Cs422 { 0 } else { 1 };
        for y in 0..h {
            for x in 0..w {
                assert_eq!(
                    p.y[y * w + x],
                    luma(x, y) * scale,
                    "{} Y({x},{y})",
                    path.display()
                );
            }
        }
        for y in 0..h >> yshift {
            for x in 0..w / 2 {
                let (cy, n) = if yshift == 0 {
                    (y / 2, y * 32 + x)
                } else {
                    (y, y * 32 + x)
                };
                assert_eq!(
                    (p.u[n], p.v[n]),
                    (cb(x, cy) * scale, cr(x, cy) * scale),
                    "{} C({x},{y})",
                    path.display()
                );
            }
        }
        // Untagged: documented defaults, reported.
        assert_eq!(p.signal.matrix, YuvMatrix::Bt601, "SD default");
        assert!(
            src.info().notes.iter().any(|n| n.contains("not tagged")),
            "{:?}",
            src.info().notes
        );
        assert!(src.info().notes.iter().any(|n| n.contains("swscale")));
    }
}

#[test]
fn native_planar_grey_and_rgb_formats() {
    use ffmpeg::format::Pixel;
    let dir = tmp();
    let (w, h) = (64usize, 48usize);
    let base = Raw {
        codec: "rawvideo",
        muxer: "nut",
        pix: Pixel::YUV422P10LE,
        w: w as u32,
        h: h as u32,
        pts: ONE_FRAME,
        dts: None,
        tags: untagged(),
    };
    // 4:2:2 10-bit and 4:4:4 12-bit: planes as they are.
    for (pix, chroma, bits) in [
        (Pixel::YUV422P10LE, Chroma::Cs422, 10u32),
        (Pixel::YUV444P12LE, Chroma::Cs444, 12),
    ] {
        let path = dir.path().join(format!("{pix:?}.nut"));
        let (cw, ch) = chroma.plane_size(w, h);
        raw_clip(&path, &Raw { pix, ..base }, |f, k| {
            fill_plane(f, 0, w, h, true, |x, y| {
                (x * 7 + y * 11 + k) as u16 % (1 << bits)
            });
            fill_plane(f, 1, cw, ch, true, |x, y| (x + y) as u16 + 300);
            fill_plane(f, 2, cw, ch, true, |x, y| (2 * x + y) as u16 + 200);
        });
        let (_, frames, err) = read_all(&path, &VideoSourceOptions::default());
        assert!(err.is_none());
        let p = yuv(&frames[1]);
        assert_eq!(
            (p.chroma, p.signal.bits, p.u.len()),
            (chroma, bits, cw * ch)
        );
        assert_eq!(p.y[w + 3], ((3 * 7 + 11 + 1) % (1 << bits)) as u16);
        assert_eq!(p.u[cw + 2], 303);
        assert_eq!(p.v[cw + 2], 205);
    }
    // Grey: luma copied, neutral chroma.
    let gray = dir.path().join("gray.nut");
    raw_clip(
        &gray,
        &Raw {
            pix: Pixel::GRAY8,
            ..base
        },
        |f, _| fill_plane(f, 0, w, h, false, |x, _| 16 + x as u16),
    );
    let (_, frames, _) = read_all(&gray, &VideoSourceOptions::default());
    let p = yuv(&frames[0]);
    assert_eq!((p.y[5], p.u[0], p.v[7]), (21, 128, 128));
    // RGB: decoded to linear light with the transfer (here sRGB, white 80).
    let rgb = dir.path().join("rgb.nut");
    raw_clip(
        &rgb,
        &Raw {
            pix: Pixel::RGB24,
            ..base
        },
        |f, _| {
            fill_plane(f, 0, 3 * w, h, false, |x, _| [255, 128, 0][x % 3]);
        },
    );
    let o = VideoSourceOptions {
        transfer: Some(TransferName::Srgb),
        sdr_white: 80.0,
        ..Default::default()
    };
    let (_, frames, _) = read_all(&rgb, &o);
    match &frames[0].pixels {
        FramePixels::Linear { space, data } => {
            assert_eq!(
                *space,
                adaptone::io::PixelSpace::LinearRgb(Primaries::BT709)
            );
            let mid = 80.0 * ((128.0 / 255.0 + 0.055) / 1.055f64).powf(2.4);
            assert!(
                (data[0][0] - 80.0).abs() < 1e-3
                    && (data[0][1] as f64 - mid).abs() < 1e-3
                    && data[0][2] == 0.0,
                "{:?}",
                data[0]
            );
        }
        other => panic!("expected linear RGB, got {other:?}"),
    }
}

// ------------------------------------------------------- colour tags

#[test]
fn colour_tags_are_set_on_the_output() {
    let dir = tmp();
    let hdr = VideoSinkOptions {
        codec: VideoCodec::Libx265,
        bits: 10,
        preset: "ultrafast".into(),
        signal: OutputSignal::pq_bt2020(),
        mastering_display: Some(MasteringDisplayOptions {
            primaries: PrimariesName::P3D65,
            min_luminance: 0.005,
            max_luminance: 1000.0,
        }),
        max_cll: Some(1000),
        max_fall: Some(400),
        ..Default::default()
    };
    let hlg = VideoSinkOptions {
        signal: OutputSignal::hlg_bt2020(),
        mastering_display: None,
        max_cll: None,
        max_fall: None,
        ..hdr.clone()
    };
    let cases = [
        ("sdr.mp4", fast_x264(), ["bt709", "bt709", "bt709", "tv"]),
        ("sdr.mkv", fast_x264(), ["bt709", "bt709", "bt709", "tv"]),
        (
            "pq.mp4",
            hdr.clone(),
            ["bt2020", "smpte2084", "bt2020nc", "tv"],
        ),
        (
            "pq.mkv",
            hdr.clone(),
            ["bt2020", "smpte2084", "bt2020nc", "tv"],
        ),
        ("hlg.mov", hlg, ["bt2020", "arib-std-b67", "bt2020nc", "tv"]),
    ];
    for (name, opts, want) in cases {
        let path = dir.path().join(name);
        write_clip(&path, &opts, 64, 48, tb(1, 25), &[0, 1, 2, 3], false);
        let r = video::probe(&path).unwrap();
        for tags in [Some(&r.stream_tags), r.frame_tags.as_ref()] {
            let t = tags.expect("tags");
            assert_eq!(
                [t.primaries.as_str(), &t.transfer, &t.matrix, &t.range],
                want,
                "{name}"
            );
        }
        assert_eq!(
            r.pixel_format,
            if opts.bits == 10 {
                "yuv420p10le"
            } else {
                "yuv420p"
            }
        );
        let src = VideoSource::open(&path, &VideoSourceOptions::default()).unwrap();
        assert!(
            src.info().description.contains(name),
            "{}",
            src.info().description
        );
        if name.starts_with("pq") {
            // HDR10 metadata: written as SEI, read from the first frame.
            let m = r.hdr10.mastering.expect("mastering display");
            assert!(m.primaries.unwrap().approx_eq(&Primaries::P3_D65));
            assert_eq!(m.luminance, Some((0.005, 1000.0)));
            assert_eq!((r.hdr10.max_cll, r.hdr10.max_fall), (Some(1000), Some(400)));
            assert_eq!(src.hdr10(), &r.hdr10);
            let notes = src.info().notes.join("\n");
            assert!(
                notes.contains("P3-D65") && notes.contains("MaxCLL 1000 cd/m²"),
                "{notes}"
            );
            assert!(src.info().description.contains("MaxCLL 1000"));
        } else {
            assert!(src.hdr10().is_empty());
        }
    }
}

// --------------------------------------------------------- bad input

#[test]
fn missing_garbage_and_unsupported_inputs_give_errors_naming_the_file() {
    let dir = tmp();
    let missing = dir.path().join("nope.mkv");
    let e = VideoSource::open(&missing, &VideoSourceOptions::default())
        .err()
        .unwrap();
    assert!(
        matches!(&e, IoError::Open { path, .. } if *path == missing),
        "{e}"
    );
    assert!(e.to_string().contains("nope.mkv"));

    let garbage = dir.path().join("garbage.mp4");
    let mut rng = Rng(42);
    std::fs::write(
        &garbage,
        (0..8192).map(|_| rng.next() as u8).collect::<Vec<_>>(),
    )
    .unwrap();
    let text = dir.path().join("notes.mkv");
    std::fs::write(&text, "this is not a video\n").unwrap();
    let empty = dir.path().join("empty.mov");
    std::fs::write(&empty, "").unwrap();
    for p in [&garbage, &text, &empty, &dir.path().to_path_buf()] {
        let e = VideoSource::open(p, &VideoSourceOptions::default())
            .err()
            .expect("an error");
        assert!(
            matches!(e, IoError::Decode { .. } | IoError::Open { .. }),
            "{e}"
        );
        assert!(e.to_string().contains(&*p.to_string_lossy()), "{e}");
        assert!(video::probe(p).is_err());
    }

    // Tags this crate does not decode: an error listing what it does.
    use ffmpeg::color::{Primaries as P, Space as S, TransferCharacteristic as T};
    let (w, h) = (64u32, 48u32);
    let base = Raw {
        codec: "rawvideo",
        muxer: "matroska",
        pix: ffmpeg::format::Pixel::YUV420P,
        w,
        h,
        pts: ONE_FRAME,
        dts: None,
        tags: untagged(),
    };
    let fill = |f: &mut ffmpeg::frame::Video, _: usize| {
        for i in 0..3 {
            let (pw, ph) = if i == 0 { (64, 48) } else { (32, 24) };
            fill_plane(f, i, pw, ph, false, |_, _| 128);
        }
    };
    let cases: [(&str, Tags, &str); 3] = [
        (
            "gamma28.mkv",
            (S::BT709, ffmpeg::color::Range::MPEG, T::GAMMA28, P::BT709),
            "transfer characteristic",
        ),
        (
            "dci.mkv",
            (S::BT709, ffmpeg::color::Range::MPEG, T::BT709, P::SMPTE431),
            "colour primaries",
        ),
        (
            "ycgco.mkv",
            (S::YCGCO, ffmpeg::color::Range::MPEG, T::BT709, P::BT709),
            "Y'CbCr matrix",
        ),
    ];
    for (name, tags, what) in cases {
        let path = dir.path().join(name);
        raw_clip(&path, &Raw { tags, ..base }, fill);
        let e = VideoSource::open(&path, &VideoSourceOptions::default())
            .err()
            .expect("unsupported");
        let msg = e.to_string();
        assert!(
            matches!(e, IoError::Unsupported { what: w, .. } if w == what),
            "{msg}"
        );
        assert!(msg.contains(name) && msg.contains("supported: "), "{msg}");
    }
    // An override makes the file readable.
    let o = VideoSourceOptions {
        transfer: Some(TransferName::Bt1886),
        ..Default::default()
    };
    let src = VideoSource::open(&dir.path().join("gamma28.mkv"), &o).unwrap();
    assert_eq!(src.signal().transfer, Transfer::Bt1886 { white: 100.0 });
    // Bad option values are refused.
    let o = VideoSourceOptions {
        hlg_peak: -1.0,
        ..Default::default()
    };
    assert!(matches!(
        VideoSource::open(&dir.path().join("gamma28.mkv"), &o),
        Err(IoError::Attribute {
            field: "hlg_peak",
            ..
        })
    ));
}

#[test]
fn broken_timestamps_are_errors_with_both_values() {
    let dir = tmp();
    let base = Raw {
        codec: "rawvideo",
        muxer: "matroska",
        pix: ffmpeg::format::Pixel::YUV420P,
        w: 64,
        h: 48,
        pts: &[],
        dts: None,
        tags: untagged(),
    };
    let fill = |f: &mut ffmpeg::frame::Video, k: usize| {
        fill_plane(f, 0, 64, 48, false, |x, _| (16 + x + k) as u16);
        fill_plane(f, 1, 32, 24, false, |_, _| 128);
        fill_plane(f, 2, 32, 24, false, |_, _| 128);
    };
    // Going back: 0, 40, 80, 60, 120 ms (decode timestamps still monotonic).
    let back = dir.path().join("back.mkv");
    raw_clip(
        &back,
        &Raw {
            pts: &[0, 40, 80, 60, 120],
            dts: Some(&[0, 40, 60, 60, 120]),
            ..base
        },
        fill,
    );
    let (_, frames, err) = read_all(&back, &VideoSourceOptions::default());
    assert_eq!(
        frames.len(),
        3,
        "the frames before the bad timestamp are delivered"
    );
    match err {
        Some(IoError::Timestamp {
            path,
            frame,
            previous,
            found,
        }) => {
            assert_eq!((path, frame), (back.clone(), 3));
            assert_eq!((previous.seconds(), found.seconds()), (0.08, 0.06));
            let msg = IoError::Timestamp {
                path: back.clone(),
                frame,
                previous,
                found,
            }
            .to_string();
            assert!(
                msg.contains("back.mkv")
                    && msg.contains("0.06 s")
                    && msg.contains("0.08 s")
                    && msg.contains("earlier"),
                "{msg}"
            );
        }
        other => panic!("expected a timestamp error, got {other:?}"),
    }
    // Duplicates: an error by default, allowed by an option.
    let dup = dir.path().join("dup.mkv");
    raw_clip(
        &dup,
        &Raw {
            pts: &[0, 40, 40, 80],
            ..base
        },
        fill,
    );
    let (_, frames, err) = read_all(&dup, &VideoSourceOptions::default());
    assert_eq!(frames.len(), 2);
    assert!(
        matches!(&err, Some(IoError::Timestamp { frame: 2, .. })),
        "{err:?}"
    );
    assert!(err.unwrap().to_string().contains("the same as"));
    let o = VideoSourceOptions {
        allow_duplicate_pts: true,
        ..Default::default()
    };
    let (_, frames, err) = read_all(&dup, &o);
    assert!(err.is_none(), "{err:?}");
    let ms: Vec<f64> = frames.iter().map(|f| f.pts.seconds()).collect();
    assert_eq!(ms, [0.0, 0.04, 0.04, 0.08]);

    // The sink refuses timestamps that do not increase.
    let out = dir.path().join("out.mp4");
    let mut sink = VideoSink::create(&out, 64, 48, &fast_x264()).unwrap();
    let s = sink.signal();
    let t = |k| Timestamp::new(k, tb(1, 1000));
    sink.write(out_frame(0, t(0), picture(s, 64, 48, 0, false)))
        .unwrap();
    sink.write(out_frame(1, t(40), picture(s, 64, 48, 1, false)))
        .unwrap();
    let e = sink.write(out_frame(2, t(40), picture(s, 64, 48, 2, false)));
    assert!(
        matches!(e, Err(IoError::Timestamp { frame: 2, .. })),
        "{e:?}"
    );
    // … and planes whose signal does not match its tags.
    let mut wrong = picture(s, 64, 48, 3, false);
    wrong.signal.matrix = YuvMatrix::Bt2020Ncl;
    let e = sink.write(out_frame(3, t(80), wrong)).err().unwrap();
    assert!(e.to_string().contains("tags would be wrong"), "{e}");
    let summary = Box::new(sink).finish().unwrap();
    assert_eq!(summary.frames, 2);
    assert_eq!(video::probe(&out).unwrap().frames, 2);
}

// ------------------------------------------- truncation, partial outputs

/// A 48-frame noisy clip (so that frames, not headers, fill the file),
/// then a copy cut in half.
fn truncated(dir: &Path, name: &str, opts: &VideoSinkOptions) -> (PathBuf, PathBuf) {
    let full = dir.join(name);
    let ticks: Vec<i64> = (0..48).collect();
    write_clip(&full, opts, 128, 72, tb(1, 24), &ticks, true);
    let bytes = std::fs::read(&full).unwrap();
    let cut = dir.join(format!("cut_{name}"));
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    (full, cut)
}

#[test]
fn truncated_video_reports_the_failing_frame_after_the_good_ones() {
    let dir = tmp();
    for (name, opts) in [
        ("t.mkv", fast_x264()),
        (
            "t.mp4",
            VideoSinkOptions {
                faststart: true,
                ..fast_x264()
            },
        ),
        (
            "t_hevc.mkv",
            VideoSinkOptions {
                codec: VideoCodec::Libx265,
                bits: 10,
                preset: "ultrafast".into(),
                ..Default::default()
            },
        ),
    ] {
        let (full, cut) = truncated(dir.path(), name, &opts);
        let (src, all, err) = read_all(&full, &VideoSourceOptions::default());
        assert!(
            err.is_none() && all.len() == 48 && src.stats().complete(),
            "{name}: {err:?} {:?}",
            src.stats()
        );

        // Policy fail: every good frame, then an error naming the file and
        // the index of the first frame not delivered.
        let (src, good, err) = read_all(&cut, &VideoSourceOptions::default());
        let n = good.len() as u64;
        assert!(n > 5 && n < 48, "{name}: {n} frames");
        match &err {
            Some(IoError::VideoFrame {
                path,
                frame,
                reason,
            }) => {
                assert_eq!((path, *frame), (&cut, n), "{name}: {reason}");
            }
            other => panic!("{name}: expected a frame error, got {other:?}"),
        }
        let msg = err.unwrap().to_string();
        assert!(
            msg.contains(&format!("cut_{name}")) && msg.contains(&format!("frame {n}")),
            "{msg}"
        );
        eprintln!("{name} cut in half: {n} frames, then: {msg}");
        // The frames delivered are original ones, in order, exact. (With
        // B-frames, a frame whose packet survived the cut can follow one whose
        // packet did not: at most the decoder's reorder depth of them.)
        let original: Vec<Timestamp> = all.iter().map(|f| f.pts).collect();
        assert!(good.iter().all(|f| original.contains(&f.pts)));
        assert!(
            good.windows(2)
                .all(|w| w[0].pts.cmp_exact(&w[1].pts) == Ordering::Less)
        );
        let leading = good
            .iter()
            .zip(&all)
            .take_while(|(a, b)| a.pts == b.pts)
            .count();
        assert!(
            leading + 4 >= good.len(),
            "{name}: {leading} of {} in sequence",
            good.len()
        );
        assert!(!src.stats().complete());
        assert!(src.stats().finished);

        // Policy skip: a clean end, but the stats say the file is incomplete.
        let skip = VideoSourceOptions {
            on_error: ErrorPolicy::Skip,
            ..Default::default()
        };
        let (src, frames, err) = read_all(&cut, &skip);
        assert!(err.is_none(), "{name}: {err:?}");
        assert!(frames.len() as u64 >= n && frames.len() < 48);
        let st = src.stats();
        assert!(
            st.incomplete || st.skipped_packets > 0 || st.skipped_frames > 0,
            "{name}: {st:?}"
        );
        assert!(!st.complete(), "{name}: {st:?}");
        if name.ends_with("mp4") {
            assert_eq!(st.expected_frames, Some(48));
        } else {
            assert!((st.expected_end.unwrap() - 2.0).abs() < 0.01, "{st:?}");
        }
    }
}

#[test]
fn aborted_or_dropped_sink_leaves_a_playable_partial_file_and_nothing_at_the_final_path() {
    let dir = tmp();
    let base = tb(1, 600);
    let ticks = vfr_ticks(0);
    for (name, how) in [
        ("abort.mp4", "abort"),
        ("abort.mkv", "abort"),
        ("drop.mp4", "drop"),
    ] {
        let path = dir.path().join(name);
        let mut sink = VideoSink::create(&path, 64, 48, &fast_x264()).unwrap();
        let s = sink.signal();
        for (i, &t) in ticks[..10].iter().enumerate() {
            sink.write(out_frame(
                i as u64,
                Timestamp::new(t, base),
                picture(s, 64, 48, i as u64, false),
            ))
            .unwrap();
        }
        let partial = adaptone::io::atomic::partial_path(&path);
        if how == "abort" {
            let summary = Box::new(sink).abort().unwrap();
            assert_eq!(
                (summary.path.clone(), summary.frames),
                (partial.clone(), 10)
            );
        } else {
            drop(sink);
        }
        assert!(!path.exists(), "{name}: nothing at the final path");
        let (_, frames, err) = read_all(&partial, &VideoSourceOptions::default());
        assert!(err.is_none(), "{name}: {err:?}");
        let want: Vec<Timestamp> = ticks[..10]
            .iter()
            .map(|&t| Timestamp::new(t, base))
            .collect();
        let got: Vec<Timestamp> = frames.iter().map(|f| f.pts).collect();
        let tol = if name.ends_with("mkv") { 0.0005 } else { 0.0 };
        assert_eq!(got.len(), 10, "{name}");
        for (g, w) in got.iter().zip(&want) {
            assert!((g.seconds() - w.seconds()).abs() <= tol, "{name}: {got:?}");
        }
    }
    let kept: Vec<PathBuf> = [
        "abort.partial.mp4",
        "abort.partial.mkv",
        "drop.partial.mp4",
        "one.mov",
        "one.mp4",
    ]
    .iter()
    .map(|n| dir.path().join(n))
    .collect();
    no_stray_files(
        dir.path(),
        &kept.iter().map(PathBuf::as_path).collect::<Vec<_>>(),
    );

    // Nothing written: finish is an error, abort keeps nothing; no file either way.
    let empty = dir.path().join("empty.mp4");
    let sink = VideoSink::create(&empty, 64, 48, &fast_x264()).unwrap();
    assert!(Box::new(sink).finish().is_err());
    let sink = VideoSink::create(&empty, 64, 48, &fast_x264()).unwrap();
    assert_eq!(Box::new(sink).abort().unwrap().frames, 0);
    no_stray_files(
        dir.path(),
        &kept.iter().map(PathBuf::as_path).collect::<Vec<_>>(),
    );

    // One frame is a valid video, and its start time is kept exactly.
    for name in ["one.mov", "one.mp4"] {
        let one = dir.path().join(name);
        write_clip(&one, &fast_x264(), 64, 48, tb(1, 30), &[7], false);
        let r = video::probe(&one).unwrap();
        assert_eq!(r.frames, 1);
        assert_eq!(
            r.pts[0].cmp_exact(&Timestamp::new(7, tb(1, 30))),
            Ordering::Equal,
            "{:?}",
            r.pts
        );
    }
}

#[test]
fn sink_rejects_what_it_cannot_write() {
    let dir = tmp();
    let p = dir.path().join("x.avi");
    assert!(matches!(
        VideoSink::create(&p, 64, 48, &fast_x264()),
        Err(IoError::Unsupported { .. })
    ));
    let p = dir.path().join("x.mp4");
    assert!(VideoSink::create(&p, 63, 48, &fast_x264()).is_err());
    let o = VideoSinkOptions {
        bits: 12,
        ..fast_x264()
    };
    assert!(VideoSink::create(&p, 64, 48, &o).is_err());
    let o = VideoSinkOptions {
        max_cll: Some(1000),
        max_fall: Some(400),
        ..fast_x264()
    };
    assert!(
        VideoSink::create(&p, 64, 48, &o).is_err(),
        "HDR10 SEI needs libx265"
    );
    let missing_dir = dir.path().join("no/such/dir/x.mp4");
    let e = VideoSink::create(&missing_dir, 64, 48, &fast_x264())
        .err()
        .unwrap();
    assert!(e.to_string().contains("x.mp4"), "{e}");
    no_stray_files(dir.path(), &[]);
}

/// Damage inside the file (not at its end). Which frames a decoder can
/// still make depends on the codec; what must hold: under `fail` an error
/// naming the first frame not delivered, under `skip` more frames and
/// stats that say the file was not read whole.
#[test]
fn corrupt_data_in_the_middle_is_an_error_or_skipped() {
    let dir = tmp();
    for name in ["c.mkv", "c.mp4"] {
        let full = dir.path().join(name);
        let ticks: Vec<i64> = (0..48).collect();
        write_clip(&full, &fast_x264(), 128, 72, tb(1, 24), &ticks, true);
        let mut bytes = std::fs::read(&full).unwrap();
        // Overwrite 2 KB in the middle with noise.
        let mut rng = Rng(7);
        let mid = bytes.len() / 2;
        for b in &mut bytes[mid..mid + 2048] {
            *b = rng.next() as u8;
        }
        let bad = dir.path().join(format!("bad_{name}"));
        std::fs::write(&bad, &bytes).unwrap();
        let (src, good, err) = read_all(&bad, &VideoSourceOptions::default());
        let n = good.len() as u64;
        assert!(n > 5 && n < 48, "{name}: {n}");
        assert!(
            matches!(&err, Some(IoError::VideoFrame { frame, .. }) if *frame == n),
            "{name}: {err:?}"
        );
        assert!(!src.stats().complete());
        let failure = err_text(&err);
        let skip = VideoSourceOptions {
            on_error: ErrorPolicy::Skip,
            ..Default::default()
        };
        let (src, frames, err) = read_all(&bad, &skip);
        assert!(err.is_none(), "{name}: {err:?}");
        assert!(
            frames.len() as u64 >= n && frames.len() < 48,
            "{name}: {}",
            frames.len()
        );
        assert!(!src.stats().complete(), "{name}: {:?}", src.stats());
        eprintln!(
            "{name}: fail → {n} frames then {failure}; skip → {} frames, {:?}",
            frames.len(),
            src.stats()
        );
    }
}

fn err_text(e: &Option<IoError>) -> String {
    e.as_ref()
        .map(|e| e.to_string())
        .unwrap_or_else(|| "no error".into())
}

/// Cut a clip at many lengths and flip bytes at many places: never a panic,
/// and never a silent success with frames missing — either every frame
/// comes out, or there is an error, or the stats say the file was not whole.
#[test]
fn cut_or_damaged_files_never_panic_nor_lose_frames_silently() {
    let dir = tmp();
    for (name, opts) in [
        ("p.mkv", fast_x264()),
        (
            "p.mp4",
            VideoSinkOptions {
                faststart: true,
                ..fast_x264()
            },
        ),
        ("p.mov", fast_x264()),
        (
            "p_hevc.mkv",
            VideoSinkOptions {
                codec: VideoCodec::Libx265,
                bits: 10,
                preset: "ultrafast".into(),
                ..Default::default()
            },
        ),
    ] {
        let full = dir.path().join(name);
        let ticks: Vec<i64> = (0..24).collect();
        write_clip(&full, &opts, 64, 48, tb(1, 24), &ticks, true);
        let bytes = std::fs::read(&full).unwrap();
        let mut variants: Vec<(String, Vec<u8>)> = Vec::new();
        for k in 1..40 {
            let len = bytes.len() * k / 40;
            variants.push((
                format!("cut at {len}/{}", bytes.len()),
                bytes[..len].to_vec(),
            ));
        }
        let mut rng = Rng(99);
        for k in 0..20 {
            let mut b = bytes.clone();
            let at = (rng.next() as usize) % b.len();
            for x in &mut b[at..(at + 1 + k % 7).min(bytes.len())] {
                *x ^= (rng.next() as u8) | 1;
            }
            variants.push((format!("flipped at {at}"), b));
        }
        for (what, data) in variants {
            let path = dir.path().join(format!("v_{name}"));
            std::fs::write(&path, &data).unwrap();
            for policy in [ErrorPolicy::Fail, ErrorPolicy::Skip] {
                let opts = VideoSourceOptions {
                    on_error: policy,
                    ..Default::default()
                };
                let mut src = match VideoSource::open(&path, &opts) {
                    Ok(s) => s,
                    Err(e) => {
                        assert!(e.to_string().contains("v_"), "{name} {what}: {e}");
                        continue;
                    }
                };
                let mut n = 0;
                let err = loop {
                    match src.next_frame() {
                        Ok(Some(_)) => n += 1,
                        Ok(None) => break None,
                        Err(e) => break Some(e),
                    }
                };
                assert!(
                    src.next_frame().unwrap().is_none(),
                    "finished sources stay finished"
                );
                let st = src.stats();
                if let Some(e) = &err {
                    assert!(
                        matches!(e, IoError::VideoFrame { .. } | IoError::Timestamp { .. }),
                        "{name} {what}: {e}"
                    );
                    assert!(e.to_string().contains("v_"), "{e}");
                    assert!(!st.complete());
                } else if n < 24 {
                    assert!(
                        !st.complete(),
                        "{name} {what} {policy:?}: {n} of 24 frames and no sign of it: {st:?}"
                    );
                    assert_eq!(
                        policy,
                        ErrorPolicy::Skip,
                        "{name} {what}: {n} of 24 frames without an error under fail: {st:?}"
                    );
                }
            }
        }
    }
}

/// Timestamps from a CSV of seconds come in a nanosecond time base. MP4
/// cannot carry B-frame composition offsets of 2²⁸ ticks (FFmpeg's reader
/// drops the table), which a 0.5 s gap at 10⁹ ticks/s exceeds: the sink
/// writes a 10⁷ track time scale (100 ns) instead, rounds what does not fit
/// (counted) and every frame decodes in order at its time within 50 ns.
#[test]
fn vfr_in_a_nanosecond_time_base_survives_encode() {
    let dir = tmp();
    let base = tb(1, 1_000_000_000);
    // The 1/600 s ticks of `vfr_ticks` in ns, rounded as a CSV of decimals is.
    let ticks: Vec<i64> = vfr_ticks(0)
        .iter()
        .map(|&t| ((t as i128 * 1_000_000_000 + 300) / 600) as i64)
        .collect();
    for (name, codec) in [
        ("ns.mp4", VideoCodec::Libx264),
        ("ns_hevc.mp4", VideoCodec::Libx265),
        ("ns.mov", VideoCodec::Libx264),
    ] {
        let out = dir.path().join(name);
        let opts = VideoSinkOptions {
            codec,
            ..fast_x264()
        };
        let mut sink = VideoSink::create(&out, 64, 48, &opts).unwrap();
        let signal = sink.signal();
        for (i, &t) in ticks.iter().enumerate() {
            let p = picture(signal, 64, 48, i as u64, false);
            sink.write(out_frame(i as u64, Timestamp::new(t, base), p))
                .unwrap();
        }
        let (rounded, max) = sink.rounded_timestamps();
        assert!(
            rounded > 0 && max <= 5e-8,
            "{name}: {rounded} rounded, max {max}"
        );
        Box::new(sink).finish().unwrap();
        let (_, frames, err) = read_all(&out, &VideoSourceOptions::default());
        assert!(err.is_none(), "{name}: {err:?}");
        assert_eq!(frames.len(), ticks.len(), "{name}");
        for (f, &t) in frames.iter().zip(&ticks) {
            let want = Timestamp::new(t, base).seconds();
            assert!(
                (f.pts.seconds() - want).abs() <= 5e-8,
                "{name}: frame {} at {} s, expected {want} s",
                f.index,
                f.pts.seconds()
            );
        }
    }
}

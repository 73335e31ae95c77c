//! HDR video out (issue 11): the tunnel on the HDR10 and HLG displays,
//! written through the binary and read back with `ffprobe -show_streams
//! -show_frames` and with the crate's own probe and reference decode. Needs
//! the ffprobe CLI (`scripts/setup.sh --cli`).

use adaptone::io::FrameSource;
use adaptone::io::video::{VideoSource, VideoSourceOptions, probe};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tunnel_hdr(out: &Path, extra: &[&str]) -> String {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/tunnel-hdr.yaml");
    let mut args: Vec<String> = vec!["run".into(), file.display().to_string()];
    // 128×72 at 10 frames/s, walking at 4 m/s: out of the tunnel at 3.75 s,
    // inside it long enough for the eye to be dim-adapted at the exit.
    let sets = [
        "input.width=128",
        "input.height=72",
        "input.fps=10",
        "input.duration_s=5",
        "input.tunnel.walking_speed_m_s=4",
        "output.preset=ultrafast",
        "trace=null",
        "plot=null",
    ];
    for s in sets.iter().chain(extra) {
        args.push("--set".into());
        args.push(s.to_string());
    }
    args.push("--set".into());
    args.push(format!("output.path={}", out.display()));
    let o = Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .args(&args)
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    err
}

fn ffprobe(path: &Path) -> Value {
    let out = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-of",
            "json",
            "-show_streams",
            "-show_frames",
        ])
        .arg(path)
        .output()
        .expect("ffprobe on PATH (scripts/setup.sh --cli)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn side_data<'a>(v: &'a Value, kind: &str) -> Option<&'a Value> {
    v["side_data_list"]
        .as_array()?
        .iter()
        .find(|s| s["side_data_type"].as_str() == Some(kind))
}

fn ratio(v: &Value) -> f64 {
    let s = v.as_str().unwrap();
    let (n, d) = s.split_once('/').unwrap_or((s, "1"));
    n.parse::<f64>().unwrap() / d.parse::<f64>().unwrap()
}

/// Checks the tags and HDR10 side data ffprobe shows on the stream and, if
/// `sei`, on every frame (the HEVC SEI).
fn check_tags(path: &Path, transfer: &str, pix_fmt: &str, sei: bool) {
    let v = ffprobe(path);
    let s = &v["streams"][0];
    assert_eq!(s["color_transfer"], transfer, "{s}");
    assert_eq!(s["color_primaries"], "bt2020");
    assert_eq!(s["color_space"], "bt2020nc");
    assert_eq!(s["pix_fmt"], pix_fmt);
    let mut carriers = vec![s];
    let frames = v["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 50);
    if sei {
        assert_eq!(s["profile"], "Main 10");
        carriers.extend(frames.iter());
    }
    for c in carriers {
        assert_eq!(c["color_transfer"], transfer);
        let m = side_data(c, "Mastering display metadata").unwrap_or_else(|| panic!("{c}"));
        assert!((ratio(&m["max_luminance"]) - 1000.0).abs() < 1e-9, "{m}");
        assert!((ratio(&m["min_luminance"]) - 0.005).abs() < 1e-9, "{m}");
        assert!((ratio(&m["red_x"]) - 0.708).abs() < 1e-4, "{m}");
        assert!((ratio(&m["white_point_y"]) - 0.329).abs() < 1e-4, "{m}");
        let l = side_data(c, "Content light level metadata").unwrap_or_else(|| panic!("{c}"));
        assert_eq!(l["max_content"], 1000, "{l}");
        assert_eq!(l["max_average"], 1000, "{l}");
    }
}

/// The reference decode of every frame: per frame, the largest luminance
/// (BT.2020 Y), the largest channel and the mean luminance, cd/m².
fn decoded_light(path: &Path) -> Vec<(f64, f64, f64)> {
    let mut src = VideoSource::open(path, &VideoSourceOptions::default()).unwrap();
    let mut out = Vec::new();
    while let Some(f) = src.next_frame().unwrap() {
        let (_, px) = f.linear();
        let (mut y, mut ch, mut sum) = (0.0f64, 0.0f64, 0.0f64);
        for p in px.iter() {
            let p = p.map(f64::from);
            let l = 0.2627 * p[0] + 0.6780 * p[1] + 0.0593 * p[2];
            y = y.max(l);
            sum += l;
            ch = ch.max(p[0].max(p[1]).max(p[2]));
        }
        out.push((y, ch, sum / px.len() as f64));
    }
    out
}

/// The measured MaxCLL the run logs.
fn logged_max_cll(log: &str) -> f64 {
    let at = log
        .find("measured over")
        .expect("the light level is logged");
    let rest = &log[at..];
    let v = rest.split("MaxCLL ").nth(1).unwrap();
    v.split(',').next().unwrap().trim().parse().unwrap()
}

/// HDR10 in MP4 and Matroska, lossless (so that the decoded pixels are the
/// planes written): tags and both kinds of side data; never above the peak
/// by more than one 10-bit PQ code; MaxCLL flagged as an upper bound, and the
/// measured MaxCLL in the log is the brightest decoded channel; the exit's
/// glare reaches the peak.
#[test]
fn hdr10_output_is_tagged_bounded_and_reaches_the_peak() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["mp4", "mkv"] {
        let path = dir.path().join(format!("tunnel.{ext}"));
        let log = tunnel_hdr(&path, &["output.lossless=true"]);
        assert!(log.contains("an upper") && log.contains("bound"), "{log}");
        check_tags(&path, "smpte2084", "yuv420p10le", true);
        // The crate's own reading of the stream's side data.
        let r = probe(&path).unwrap();
        assert_eq!(r.hdr10.max_cll, Some(1000));
        let m = r.hdr10.mastering.unwrap();
        assert_eq!(m.luminance, Some((0.005, 1000.0)));
        let light = decoded_light(&path);
        // One 10-bit PQ code above 1000 cd/m² (narrow range: 1/876 of signal).
        let one_code = adaptone::colour::transfer::pq_decode(
            adaptone::colour::transfer::pq_encode(1000.0) + 1.0 / 876.0,
        );
        let (max_y, max_ch) = light
            .iter()
            .fold((0.0f64, 0.0f64), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        let mean: Vec<f64> = light.iter().map(|l| l.2).collect();
        assert!(
            max_ch <= one_code,
            "{ext}: brightest channel {max_ch} > {one_code}"
        );
        let cll = logged_max_cll(&log);
        assert!(
            (cll - max_ch).abs() <= 0.01 * max_ch,
            "{ext}: logged {cll}, decoded {max_ch}"
        );
        // The lamps reach the peak inside the tunnel already; the exit's
        // glare brightens the whole picture (the mean rises several times)
        // and settles once outside (the last frames within 2%).
        assert!(max_y > 0.97 * 1000.0, "{ext}: {max_y}");
        let top = mean.iter().cloned().fold(0.0, f64::max);
        assert!(top > 3.0 * mean[0], "{ext}: {mean:?}");
        let n = mean.len();
        assert!(
            (mean[n - 1] - mean[n - 4]).abs() < 0.02 * mean[n - 1],
            "{ext}: {mean:?}"
        );
    }
}

/// HLG (arib-std-b67) in Matroska, and HDR10 ProRes 4:2:2 in MOV (side data
/// in the container only: ProRes has no SEI).
#[test]
fn hlg_and_prores_outputs_are_tagged() {
    let dir = tempfile::tempdir().unwrap();
    let hlg = dir.path().join("tunnel-hlg.mkv");
    tunnel_hdr(&hlg, &["display.preset=hlg-1000"]);
    check_tags(&hlg, "arib-std-b67", "yuv420p10le", true);
    let light = decoded_light(&hlg);
    assert!(light.iter().all(|(_, c, _)| *c <= 1000.0 * (1.0 + 1e-9)));
    let prores = dir.path().join("tunnel.mov");
    tunnel_hdr(&prores, &["output.codec=prores"]);
    check_tags(&prores, "smpte2084", "yuv422p10le", false);
}

/// Frames of an HDR display: 16-bit PNG with PQ and its `cICP` chunk
/// (BT.2020, PQ, RGB, full range), and display-linear EXR whose
/// `whiteLuminance` is the peak and whose `chromaticities` are BT.2020.
#[test]
fn hdr_sequences_carry_their_colour_metadata() {
    use adaptone::colour::Primaries;
    use adaptone::io::PixelSpace;
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("png/f_%04d.png");
    tunnel_hdr(
        &png,
        &[
            "output={kind: png-sequence, path: x}",
            "input.duration_s=0.3",
        ],
    );
    let first = dir.path().join("png/f_0000.png");
    let bytes = std::fs::read(&first).unwrap();
    let c = adaptone::io::png::find_cicp(&bytes).expect("a cICP chunk");
    assert_eq!(
        (c.primaries, c.transfer, c.matrix, c.full_range),
        (9, 16, 0, 1)
    );
    let img = image::open(&first).unwrap().into_rgb16();
    let top = img.pixels().flat_map(|p| p.0).max().unwrap();
    let peak = adaptone::colour::transfer::pq_encode(1000.0);
    // At most the peak's code (rounded to 16 bits).
    assert!(top as f64 <= (peak * 65535.0 + 0.5).floor(), "{top}");
    let exr = dir.path().join("exr/f_%04d.exr");
    tunnel_hdr(
        &exr,
        &[
            "output={kind: exr-sequence, path: x}",
            "input.duration_s=0.3",
        ],
    );
    let e = adaptone::io::exr::read_exr(&dir.path().join("exr/f_0000.exr")).unwrap();
    assert_eq!(e.white_luminance, Some(1000.0));
    let PixelSpace::LinearRgb(p) = e.space else {
        panic!("{:?}", e.space)
    };
    assert!(p.approx_eq(&Primaries::BT2020), "{p:?}");
    assert!(e.pixels.iter().flatten().all(|v| (0.0..=1.0).contains(v)));
}

/// A grey PQ ramp of 10–4000 cd/m² (left to right), 10 frames at 25/s.
fn write_master_4000(path: &Path, w: usize, h: usize) {
    use adaptone::io::video::{OutputSignal, VideoCodec, VideoSink, VideoSinkOptions};
    use adaptone::io::{
        Chroma, FrameSink, OutputFrame, OutputPixels, TimeBase, Timestamp, YuvPlanes,
    };
    let opts = VideoSinkOptions {
        codec: VideoCodec::Libx265,
        bits: 10,
        preset: "ultrafast".into(),
        lossless: true,
        signal: OutputSignal::pq_bt2020(),
        ..Default::default()
    };
    let mut sink = VideoSink::create(path, w, h, &opts).unwrap();
    let signal = sink.signal();
    let tb = TimeBase::new(1, 25).unwrap();
    let (cw, ch) = Chroma::Cs420.plane_size(w, h);
    for k in 0..10 {
        let mut y = vec![0u16; w * h];
        for yy in 0..h {
            for xx in 0..w {
                let lum = 10.0 * (4000.0f64 / 10.0).powf(xx as f64 / (w - 1) as f64);
                y[yy * w + xx] = signal.encode([lum; 3])[0];
            }
        }
        let mid = signal.encode([1.0; 3])[1];
        let planes = YuvPlanes {
            signal,
            chroma: Chroma::Cs420,
            width: w,
            height: h,
            y: y.into(),
            u: vec![mid; cw * ch].into(),
            v: vec![mid; cw * ch].into(),
        };
        sink.write(OutputFrame {
            index: k,
            pts: Timestamp::new(k as i64, tb),
            width: w,
            height: h,
            pixels: OutputPixels::Yuv(planes),
        })
        .unwrap();
    }
    Box::new(sink).finish().unwrap();
}

/// `pipelines/hdr10-to-hdr10-1000.yaml` on a 4000 cd/m² master: tagged
/// HDR10, never above the 1000 cd/m² peak by more than a PQ code, and the
/// ramp's order kept (output luminance non-decreasing left to right, and
/// still rising among the master's highlights above 1000 cd/m²).
#[test]
fn a_4000_master_on_the_1000_display_keeps_its_ramp_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let master = dir.path().join("master.mkv");
    let (w, h) = (96, 32);
    write_master_4000(&master, w, h);
    let out = dir.path().join("out.mkv");
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/hdr10-to-hdr10-1000.yaml");
    let o = Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .arg("run")
        .arg(&file)
        .args(["--set", &format!("input.path={}", master.display())])
        .args(["--set", &format!("output.path={}", out.display())])
        .args([
            "--set",
            "output.lossless=true",
            "--set",
            "output.preset=ultrafast",
        ])
        .args(["--set", "trace=null"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = ffprobe(&out);
    assert_eq!(v["streams"][0]["color_transfer"], "smpte2084");
    assert!(side_data(&v["streams"][0], "Mastering display metadata").is_some());
    let mut src = VideoSource::open(&out, &VideoSourceOptions::default()).unwrap();
    let one_code = adaptone::colour::transfer::pq_decode(
        adaptone::colour::transfer::pq_encode(1000.0) + 1.0 / 876.0,
    );
    let mut frames = 0;
    while let Some(f) = src.next_frame().unwrap() {
        let (_, px) = f.linear();
        let col: Vec<f64> = (0..w)
            .map(|x| (0..h).map(|y| px[y * w + x][1] as f64).sum::<f64>() / h as f64)
            .collect();
        for x in 1..w {
            assert!(
                col[x] >= col[x - 1] * (1.0 - 1e-3),
                "frame {frames}, x {x}: {col:?}"
            );
        }
        assert!(col.iter().all(|c| *c <= one_code), "{col:?}");
        // Columns of the master above 1000 cd/m² (the last quarter): the eye
        // adapted to the ramp (log-average 200 cd/m²) still sees them rise.
        // (Adapted to a dim scene, it would see them all at the peak: glare.)
        let x1000 =
            ((1000.0f64 / 10.0).ln() / (4000.0f64 / 10.0).ln() * (w - 1) as f64).ceil() as usize;
        assert!(
            col[w - 1] > col[x1000] * 1.01,
            "frame {frames}: {:?}",
            &col[x1000..]
        );
        frames += 1;
    }
    assert_eq!(frames, 10);
}

/// The HDR10 video (x265 with one thread) and its trace are the same bytes
/// for 1 and 4 workers, with the auto kernel (`simd` on this display).
#[test]
fn hdr_output_is_identical_for_any_worker_count() {
    let dir = tempfile::tempdir().unwrap();
    let mut out = Vec::new();
    for workers in [1, 4] {
        // MP4 (Matroska writes a random segment UID), the same names.
        let d = dir.path().join(format!("w{workers}"));
        std::fs::create_dir_all(&d).unwrap();
        let (path, trace) = (d.join("t.mp4"), d.join("t.csv"));
        tunnel_hdr(
            &path,
            &[
                &format!("workers={workers}"),
                "output.threads=1",
                "input.duration_s=1",
                &format!("trace={}", trace.display()),
            ],
        );
        out.push((
            std::fs::read(&path).unwrap(),
            std::fs::read_to_string(&trace).unwrap(),
        ));
    }
    assert!(
        out[0].1.contains(",simd,"),
        "the auto kernel maps HDR with simd"
    );
    assert_eq!(out[0].1, out[1].1, "traces differ");
    assert!(out[0].0 == out[1].0, "videos differ");
}

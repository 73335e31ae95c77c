//! End to end through the binary: every shipped pipeline at small sizes,
//! timestamps and frame counts kept, identical output for any worker count,
//! bounded memory, interruption and truncated input.

use adaptone::colour::ycbcr::Signal;
use adaptone::io::video::{OutputSignal, VideoSink, VideoSinkOptions, probe};
use adaptone::io::{Chroma, FrameSink, OutputFrame, OutputPixels, TimeBase, Timestamp, YuvPlanes};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn pipeline(name: &str) -> PathBuf {
    repo().join("pipelines").join(name)
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .args(args)
        .output()
        .unwrap()
}

/// `adaptone run pipelines/tunnel.yaml` to `kind: null`, without trace or
/// plot, with these `--set`s as well.
fn tunnel_to_null(sets: &[&str]) -> Output {
    let file = pipeline("tunnel.yaml");
    let mut args = vec!["run", file.to_str().unwrap()];
    for s in ["output={kind: null}", "trace=null", "plot=null"]
        .iter()
        .chain(sets)
    {
        args.extend(["--set", s]);
    }
    run(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn set(key: &str, v: impl AsRef<Path>) -> String {
    format!("{key}={}", v.as_ref().display())
}

/// Runs a pipeline file with `--set` overrides; panics on failure.
fn run_ok(file: &Path, sets: &[String]) -> Output {
    let mut args: Vec<String> = vec!["run".into(), "--quiet".into(), file.display().to_string()];
    for s in sets {
        args.push("--set".into());
        args.push(s.clone());
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = run(&refs);
    assert!(
        o.status.success(),
        "{} failed: {}",
        file.display(),
        stderr(&o)
    );
    o
}

fn trace_rows(path: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

fn pngs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    v.sort();
    v
}

fn mean_luma(png: &Path) -> f64 {
    let img = image::open(png).unwrap().into_rgb8();
    let n = img.pixels().len() as f64;
    img.pixels()
        .map(|p| 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64)
        .sum::<f64>()
        / n
}

/// The run's last lines say how much CPU each stage's threads used and how
/// busy the cores were (issue 13: a stage that waits is free speed).
#[test]
fn the_run_reports_cpu_by_stage() {
    let o = tunnel_to_null(&[
        "input.width=320",
        "input.height=180",
        "kernel.mode=reference",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let line = err
        .lines()
        .find(|l| l.contains("CPU by stage:"))
        .unwrap_or_else(|| panic!("no CPU line in: {err}"));
    let secs = |name: &str| -> f64 {
        let rest = &line[line
            .find(&format!(" {name} "))
            .unwrap_or_else(|| panic!("{name}: {line}"))
            + name.len()
            + 2..];
        rest.split(' ').next().unwrap().parse().unwrap()
    };
    // The f64 reference maps 360 frames of 320×180: the tone-mapping pool
    // does most of the work, the sink (null) almost none.
    let (tone, sink) = (secs("tone mapping"), secs("sink"));
    assert!(tone > 0.2 && tone > 10.0 * sink, "{line}");
    assert!(line.contains("% busy"), "{line}");
}

#[test]
fn tunnel_pipeline_writes_video_trace_and_plot_with_the_input_timestamps() {
    let dir = tempfile::tempdir().unwrap();
    let (mp4, csv, plot) = (
        dir.path().join("t.mp4"),
        dir.path().join("t.csv"),
        dir.path().join("t.png"),
    );
    run_ok(
        &pipeline("tunnel.yaml"),
        &[
            "input.width=96".into(),
            "input.height=54".into(),
            "input.duration_s=2".into(),
            set("output.path", &mp4),
            set("trace", &csv),
            set("plot", &plot),
            "output.preset=ultrafast".into(),
        ],
    );
    let p = probe(&mp4).unwrap();
    assert_eq!(p.pts.len(), 60);
    let tb = TimeBase::from_fps(30, 1).unwrap();
    for (k, t) in p.pts.iter().enumerate() {
        assert_eq!(
            t.cmp_exact(&Timestamp::new(k as i64, tb)),
            std::cmp::Ordering::Equal,
            "frame {k}: {t:?}"
        );
    }
    let rows = trace_rows(&csv);
    assert_eq!(rows.len(), 60);
    assert_eq!(rows[59][1].parse::<f64>().unwrap(), 59.0 / 30.0);
    assert!(image::open(&plot).is_ok());
    // A contact sheet of four frames, two columns of 100-pixel tiles.
    let sheet = dir.path().join("sheet.png");
    let o = run(&[
        "sheet",
        mp4.to_str().unwrap(),
        "-o",
        sheet.to_str().unwrap(),
        "--count",
        "4",
        "--columns",
        "2",
        "--tile-width",
        "100",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&sheet).unwrap().into_rgb8();
    // Tiles 100×56 (96×54 scaled) with a 22-pixel label strip each.
    assert_eq!(img.dimensions(), (200, 2 * (56 + 22)));
    // The first tile (inside the tunnel) and the last (outside) differ.
    let diff: u64 = (0..56)
        .flat_map(|y| (0..100).map(move |x| (x, y)))
        .map(|(x, y)| {
            let (a, b) = (img.get_pixel(x, y).0, img.get_pixel(100 + x, 78 + y).0);
            (0..3).map(|k| a[k].abs_diff(b[k]) as u64).sum::<u64>()
        })
        .sum();
    assert!(
        diff / (56 * 100 * 3) > 10,
        "first and last tiles look alike: mean |Δ| {}",
        diff / (56 * 100 * 3)
    );
    std::fs::remove_file(&sheet).unwrap();
    // No temporary or partial files are left behind.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names
            .iter()
            .all(|n| !n.contains("partial") && !n.starts_with('.')),
        "{names:?}"
    );
}

#[test]
fn dark_room_pipeline_starts_black_and_adapts() {
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("f");
    run_ok(
        &pipeline("dark-room.yaml"),
        &[
            "input.width=64".into(),
            "input.height=36".into(),
            set("output.path", frames.join("frame_%04d.png")),
            set("trace", dir.path().join("d.csv")),
            set("plot", dir.path().join("d.png")),
        ],
    );
    let f = pngs(&frames);
    assert_eq!(f.len(), 9, "one frame per timestamp");
    assert_eq!(mean_luma(&f[0]), 0.0, "T = 0 is black (no light seen yet)");
    assert!(mean_luma(&f[2]) > 20.0, "300 ms: almost adapted");
    let rows = trace_rows(&dir.path().join("d.csv"));
    assert_eq!(rows[0][14], "1", "black flag of frame 0");
    assert_eq!(rows[2][1].parse::<f64>().unwrap(), 0.3);
}

#[test]
fn dark_room_reverse_recovers_over_minutes() {
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("f");
    run_ok(
        &pipeline("dark-room-reverse.yaml"),
        &[
            "input.width=64".into(),
            "input.height=36".into(),
            set("output.path", frames.join("frame_%04d.png")),
            set("trace", dir.path().join("r.csv")),
            set("plot", dir.path().join("r.png")),
        ],
    );
    let f = pngs(&frames);
    assert_eq!(f.len(), 11);
    let l: Vec<f64> = f.iter().map(|p| mean_luma(p)).collect();
    assert!(
        l[1] < 1.0,
        "0.1 s after entering the dim room it is black: {l:?}"
    );
    assert!(l[5] < l[8] && l[8] < l[10], "recovery over minutes: {l:?}");
}

/// A small PQ BT.2020 HEVC clip: a moving gradient of 0.5–2000 cd/m² at the
/// given timestamps (ms).
fn write_pq_clip(path: &Path, w: usize, h: usize, ms: &[i64]) {
    let opts = VideoSinkOptions {
        codec: adaptone::io::video::VideoCodec::Libx265,
        bits: 10,
        preset: "ultrafast".into(),
        signal: OutputSignal::pq_bt2020(),
        ..Default::default()
    };
    let mut sink = VideoSink::create(path, w, h, &opts).unwrap();
    let signal: Signal = sink.signal();
    let tb = TimeBase::new(1, 1000).unwrap();
    for (k, &t) in ms.iter().enumerate() {
        let (cw, ch) = Chroma::Cs420.plane_size(w, h);
        let mut y = vec![0u16; w * h];
        let (mut u, mut v) = (vec![0u16; cw * ch], vec![0u16; cw * ch]);
        for yy in 0..h {
            for xx in 0..w {
                let f = ((xx + k * 3) % w) as f64 / w as f64;
                // A little deterministic noise, so that frames cost bytes.
                let hash = ((xx * 7919 + yy * 104729 + k * 1299709) % 1000) as f64 / 1000.0;
                let lum = 0.5 * 4000f64.powf(f) * (0.2 + 1.6 * hash);
                let c = signal.encode([lum * (1.0 + 0.3 * (yy as f64 / h as f64)), lum, lum * 0.8]);
                y[yy * w + xx] = c[0];
                u[(yy / 2) * cw + xx / 2] = c[1];
                v[(yy / 2) * cw + xx / 2] = c[2];
            }
        }
        let planes = YuvPlanes {
            signal,
            chroma: Chroma::Cs420,
            width: w,
            height: h,
            y: y.into(),
            u: u.into(),
            v: v.into(),
        };
        sink.write(OutputFrame {
            index: k as u64,
            pts: Timestamp::new(t, tb),
            width: w,
            height: h,
            pixels: OutputPixels::Yuv(planes),
        })
        .unwrap();
    }
    Box::new(sink).finish().unwrap();
}

/// 1/24 s and 1/60 s steps with a 0.5 s gap, in ms.
const VFR_MS: [i64; 12] = [0, 42, 83, 125, 142, 158, 175, 675, 717, 758, 775, 792];

#[test]
fn hdr10_pipeline_keeps_vfr_timestamps_and_frame_count() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("pq.mkv");
    write_pq_clip(&clip, 64, 48, &VFR_MS);
    let out = dir.path().join("sdr.mp4");
    let csv = dir.path().join("sdr.csv");
    run_ok(
        &pipeline("hdr10-to-sdr.yaml"),
        &[
            set("input.path", &clip),
            set("output.path", &out),
            set("trace", &csv),
            "output.preset=ultrafast".into(),
        ],
    );
    let p = probe(&out).unwrap();
    let tb = TimeBase::new(1, 1000).unwrap();
    assert_eq!(p.pts.len(), VFR_MS.len());
    for (t, ms) in p.pts.iter().zip(VFR_MS) {
        assert_eq!(
            t.cmp_exact(&Timestamp::new(ms, tb)),
            std::cmp::Ordering::Equal,
            "{t:?} vs {ms} ms"
        );
    }
    let rows = trace_rows(&csv);
    assert_eq!(rows.len(), VFR_MS.len());
    // dt of the frame after the gap is the gap itself.
    assert_eq!(rows[7][2].parse::<f64>().unwrap(), 0.5);
    let tags = &p.stream_tags;
    assert_eq!(
        (
            tags.primaries.as_str(),
            tags.transfer.as_str(),
            tags.matrix.as_str()
        ),
        ("bt709", "bt709", "bt709"),
        "{tags:?}"
    );
    assert_eq!(tags.range, "tv", "{tags:?}");
}

/// The fused HDR10 pass and the fast statistic give the same bits under every
/// instruction set (`ADAPTONE_ISA` caps the runtime dispatch; the AVX-512 build
/// vectorises the table loads as gathers): the same video bytes and trace.
#[test]
fn hdr10_pipeline_output_does_not_depend_on_the_instruction_set() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("pq.mkv");
    write_pq_clip(&clip, 96, 54, &VFR_MS);
    let mut outputs = Vec::new();
    for isa in ["default", "avx2", "baseline"] {
        let out = dir.path().join(format!("{isa}.mp4"));
        let csv = dir.path().join(format!("{isa}.csv"));
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_adaptone"));
        if isa != "default" {
            cmd.env("ADAPTONE_ISA", isa);
        }
        let o = cmd
            .args(["run", "--quiet"])
            .arg(pipeline("hdr10-to-sdr.yaml"))
            .args(["--set", &set("input.path", &clip)])
            .args(["--set", &set("output.path", &out)])
            .args(["--set", &set("trace", &csv)])
            .args(["--set", "output.preset=ultrafast"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{isa}: {}", stderr(&o));
        let trace = std::fs::read(&csv).unwrap();
        outputs.push((isa, std::fs::read(&out).unwrap(), trace));
    }
    for (isa, video, trace) in &outputs[1..] {
        assert!(
            *video == outputs[0].1,
            "{isa}: video bytes differ from the default ISA's"
        );
        assert!(
            *trace == outputs[0].2,
            "{isa}: trace differs from the default ISA's"
        );
    }
}

/// The trace names the fused strategy of the budget: every pixel evaluated
/// below 0.5, smooth blocks interpolated from the default budget (0.5) up
/// (the 2-D tables it took from a budget of 3.5 were slower end to end and
/// removed, `kernel::yuv::FusedYuv`).
#[test]
fn hdr10_trace_names_the_fused_strategy_of_the_budget() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("pq.mkv");
    write_pq_clip(&clip, 64, 48, &VFR_MS[..3]);
    for (budget, want) in [
        ("0.25", "fused-simd"),
        ("0.5", "fused-simd-interp"),
        ("4", "fused-simd-interp"),
        ("10", "fused-simd-interp"),
    ] {
        let csv = dir.path().join(format!("{budget}.csv"));
        run_ok(
            &pipeline("hdr10-to-sdr.yaml"),
            &[
                set("input.path", &clip),
                "output={kind: null}".into(),
                set("trace", &csv),
                format!("kernel.max_delta_e={budget}"),
            ],
        );
        let header = std::fs::read_to_string(&csv).unwrap();
        let col = header
            .lines()
            .next()
            .unwrap()
            .split(',')
            .position(|c| c == "kernel")
            .expect("kernel column");
        let rows = trace_rows(&csv);
        assert_eq!(rows.len(), 3);
        for r in &rows {
            assert_eq!(r[col], want, "budget {budget}");
        }
    }
}

#[test]
fn exr_sequence_pipeline_reads_a_sample_sequence() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("seq");
    let o = run(&[
        "sample",
        "tunnel",
        "--out",
        seq.to_str().unwrap(),
        "--width",
        "48",
        "--height",
        "27",
        "--duration",
        "0.5",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("png");
    run_ok(
        &pipeline("exr-sequence.yaml"),
        &[
            set("input.path", seq.join("frame_%04d.exr")),
            set("input.timestamps", seq.join("timestamps.csv")),
            set("output.path", out.join("f_%04d.png")),
            set("trace", dir.path().join("e.csv")),
        ],
    );
    assert_eq!(pngs(&out).len(), 15);
    assert_eq!(trace_rows(&dir.path().join("e.csv")).len(), 15);
}

#[test]
fn one_and_four_workers_give_identical_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let mut results = Vec::new();
    for workers in [1, 4] {
        let d = dir.path().join(format!("w{workers}"));
        run_ok(
            &pipeline("tunnel.yaml"),
            &[
                "input.width=96".into(),
                "input.height=54".into(),
                "input.duration_s=1".into(),
                format!("workers={workers}"),
                "queue=2".into(),
                set("output.path", d.join("t.mp4")),
                set("trace", d.join("t.csv")),
                set("plot", d.join("t.png")),
                "output.preset=ultrafast".into(),
                "output.threads=1".into(),
            ],
        );
        results.push((
            std::fs::read(d.join("t.mp4")).unwrap(),
            std::fs::read(d.join("t.csv")).unwrap(),
        ));
    }
    assert_eq!(results[0].1, results[1].1, "traces differ");
    assert_eq!(results[0].0, results[1].0, "videos differ");
}

/// Peak RSS reported by a run (`peak RSS N MiB` in its summary).
fn peak_rss_mib(o: &Output) -> f64 {
    let s = stderr(o);
    let i = s
        .find("peak RSS ")
        .unwrap_or_else(|| panic!("no RSS in: {s}"));
    s[i + 9..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn memory_is_bounded_by_the_queues_not_the_length() {
    // 160×90 frames are 173 KB of f32 RGB each: 2000 of them kept alive
    // would be 345 MB. The bound for workers 2, queue 4 is
    // frames_in_flight_bound(2, 4) = 34 frames ≈ 7 MB of pixels.
    let bound = adaptone::pipeline::frames_in_flight_bound(2, 4);
    assert_eq!(bound, 34);
    let mut rss = Vec::new();
    for frames in [100u32, 2000] {
        let args = [
            "run".to_string(),
            pipeline("tunnel.yaml").display().to_string(),
            "--set".into(),
            "input.width=160".into(),
            "--set".into(),
            "input.height=90".into(),
            "--set".into(),
            format!("input.duration_s={}", (frames as f64 - 0.5) / 30.0),
            "--set".into(),
            "output={kind: null}".into(),
            "--set".into(),
            "trace=null".into(),
            "--set".into(),
            "plot=null".into(),
            "--set".into(),
            "workers=2".into(),
            "--set".into(),
            "queue=4".into(),
        ];
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run(&refs);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("{frames} frames")),
            "{}",
            stderr(&o)
        );
        rss.push(peak_rss_mib(&o));
    }
    let frame_mib = 160.0 * 90.0 * 12.0 / 1048576.0;
    assert!(
        rss[1] - rss[0] < 2.0 * bound as f64 * frame_mib + 8.0,
        "RSS grew with length: {rss:?} MiB"
    );
    assert!(rss[1] < 200.0, "peak RSS {} MiB", rss[1]);
}

#[cfg(unix)]
#[test]
fn ctrl_c_finishes_frames_in_flight_and_keeps_a_playable_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    let (mp4, csv) = (dir.path().join("t.mp4"), dir.path().join("t.csv"));
    let child = Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .args(["run", "--quiet"])
        .arg(pipeline("tunnel.yaml"))
        .args([
            "--set",
            "input.width=96",
            "--set",
            "input.height=54",
            "--set",
            "input.duration_s=600",
        ])
        .args([
            "--set",
            &set("output.path", &mp4),
            "--set",
            &set("trace", &csv),
            "--set",
            "plot=null",
        ])
        .args(["--set", "output.preset=ultrafast"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until frames are being written (the trace's temporary file grows).
    // The writer's temporary name carries its own process id.
    let tmp_trace = dir.path().join(format!(".t.csv.tmp-{}", child.id()));
    let start = std::time::Instant::now();
    while std::fs::metadata(&tmp_trace).map(|m| m.len()).unwrap_or(0) < 20_000 {
        assert!(start.elapsed().as_secs() < 120, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    assert!(!mp4.exists(), "nothing at the final path");
    let partial = adaptone::io::atomic::partial_path(&mp4);
    let p = probe(&partial).unwrap();
    let rows = trace_rows(&adaptone::io::atomic::partial_path(&csv));
    assert!(p.pts.len() > 10, "{} frames", p.pts.len());
    assert_eq!(
        p.pts.len(),
        rows.len(),
        "trace complete up to the last frame written"
    );
}

#[test]
fn a_truncated_video_fails_naming_the_frame_and_keeps_every_frame_before_it() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("pq.mkv");
    let ms: Vec<i64> = (0..60).map(|k| k * 40).collect();
    write_pq_clip(&clip, 128, 72, &ms);
    let bytes = std::fs::read(&clip).unwrap();
    std::fs::write(&clip, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let out = dir.path().join("sdr.mp4");
    let o = run(&[
        "run",
        "--quiet",
        pipeline("hdr10-to-sdr.yaml").to_str().unwrap(),
        "--set",
        &set("input.path", &clip),
        "--set",
        &set("output.path", &out),
        "--set",
        &set("trace", dir.path().join("t.csv")),
        "--set",
        "output.preset=ultrafast",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    let frame: u64 = err
        .split("frame ")
        .nth(1)
        .and_then(|s| s.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no frame index in: {err}"));
    assert!(!out.exists());
    let p = probe(&adaptone::io::atomic::partial_path(&out))
        .unwrap_or_else(|e| panic!("{e}; the run said: {err}"));
    assert_eq!(
        p.pts.len() as u64,
        frame,
        "every frame before the failure: {err}"
    );
}

/// CIELAB C*ab of the mean display colour of the grey card's middle (its
/// sRGB PNG decoded with the sRGB EOTF).
fn card_chroma(png: &Path) -> f64 {
    let img = image::open(png).unwrap().into_rgb8();
    let (w, h) = img.dimensions();
    let (mut sum, mut n) = ([0.0f64; 3], 0.0);
    for y in (h * 3 / 10)..(h * 7 / 10) {
        for x in (w / 2)..(w * 3 / 4) {
            let p = img.get_pixel(x, y);
            for k in 0..3 {
                sum[k] += adaptone::colour::transfer::srgb_decode(p[k] as f64 / 255.0);
            }
            n += 1.0;
        }
    }
    let lab = adaptone::metrics::linear_rgb_to_lab(sum.map(|v| v / n));
    lab[1].hypot(lab[2])
}

/// Issue 10: the grey card is neutral under daylight, tinted right after
/// the switch to tungsten, re-balances with the stated half-life, and ends
/// where the degree of adaptation leaves it; in the paper's mode it stays
/// tinted. The trace carries the adapted white.
#[test]
fn illuminant_switch_rebalances_with_the_stated_half_life() {
    let dir = tempfile::tempdir().unwrap();
    let render = |name: &str, white: &str| -> (Vec<f64>, PathBuf) {
        let trace = dir.path().join(format!("{name}.csv"));
        run_ok(
            &pipeline("illuminant-switch.yaml"),
            &[
                "input.width=96".into(),
                "input.height=54".into(),
                format!("model.scene_white={white}"),
                set("output.path", dir.path().join(name).join("f_%04d.png")),
                set("trace", &trace),
                set("plot", dir.path().join(format!("{name}.png"))),
            ],
        );
        let c = pngs(&dir.path().join(name))
            .iter()
            .map(|p| card_chroma(p))
            .collect();
        (c, trace)
    };
    let (c, trace) = render("auto", "auto");
    // 5 frames/s: frame k at k/5 s; tungsten from 10 s (frame 50) to 190 s.
    assert_eq!(c.len(), 1250);
    let (daylight, after, adapted) = (c[49], c[50], c[949]);
    assert!(daylight <= 3.0, "daylight C*ab {daylight}");
    assert!(after >= 10.0, "right after the switch C*ab {after}");
    assert!(adapted <= 12.0, "adapted to A C*ab {adapted}");
    // Half-life of the excess chroma, interpolated between frames.
    let half = 0.5 * (after - adapted);
    let k = (50..949).find(|&k| c[k] - adapted <= half).unwrap();
    let (a, b) = (c[k - 1] - adapted, c[k] - adapted);
    let t = (k - 1) as f64 / 5.0 + (a - half) / (a - b) / 5.0 - 10.0;
    let stated = adaptone::model::chromatic::ChromaticParams::default().slow_half_life;
    assert!(
        (t - stated).abs() <= 0.1 * stated,
        "measured half-life {t} s, stated {stated} s"
    );
    // Back in daylight: tinted again (blue), then neutral.
    assert!(c[950] >= 10.0 && c[1249] < c[950], "{} {}", c[950], c[1249]);
    // The trace's adapted white lags the goal and reaches illuminant A.
    let text = std::fs::read_to_string(&trace).unwrap();
    let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let rows = trace_rows(&trace);
    let wx = |r: usize| rows[r][col("white_x")].parse::<f64>().unwrap();
    assert!((wx(49) - 0.3127).abs() < 0.01, "{}", wx(49));
    assert!(wx(50) < wx(150) && wx(150) < wx(949), "the white lags");
    assert!((wx(949) - 0.4476).abs() < 0.01, "{}", wx(949));
    // The paper's mode (the file's white, else D65): no re-balancing.
    let (p, _) = render("file", "file");
    assert!(
        p[949] > 20.0 && (p[949] - p[51]).abs() < 0.5,
        "{} {}",
        p[51],
        p[949]
    );
}

/// `model.stat_stride` takes a number or `auto` (default 1, the model's
/// definition); the shipped HDR10 pipelines take `auto` (docs/MODEL.md,
/// "The frame statistic, decimated"), and a
/// run with `auto` says the N it chose for the input's size.
#[test]
fn stat_stride_auto_parses_and_the_run_names_its_cells() {
    use adaptone::model::statistic::StatStride;
    use adaptone::pipeline::config;
    let io = "input: {kind: synthetic, scene: tunnel}\noutput: {kind: \"null\"}\n";
    let parse = |model: &str| {
        config::parse(&format!("{io}{model}"), "t.yaml", Path::new("."), &[])
            .unwrap()
            .model
            .stat_stride
    };
    assert_eq!(parse(""), StatStride::Every(1));
    assert_eq!(parse("model:\n  stat_stride: 3\n"), StatStride::Every(3));
    assert_eq!(parse("model:\n  stat_stride: auto\n"), StatStride::Auto);
    // Any existing file stands in for a video input (not opened here).
    let video = vec![format!(
        "input.path={}",
        repo().join("Cargo.toml").display()
    )];
    for (name, sets, want) in [
        ("hdr10-to-sdr.yaml", video.clone(), StatStride::Auto),
        ("hdr10-to-hdr10-1000.yaml", video, StatStride::Auto),
    ] {
        let spec = config::load(&pipeline(name), &sets).unwrap();
        assert_eq!(spec.model.stat_stride, want, "{name}");
    }
    // 1920 × 1080, three frames.
    let o = tunnel_to_null(&[
        "model.stat_stride=auto",
        "input.width=1920",
        "input.height=1080",
        "input.duration_s=0.1",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains(
            "statistic: one pixel per 2×2 cell (518400 samples a frame; model.stat_stride: auto)"
        ),
        "{err}"
    );
}

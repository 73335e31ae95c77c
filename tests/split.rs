//! Split runs (`adaptone plan` / `render` / `join`, docs/SCALE.md) against
//! single runs of the same pipeline: traces and sequence files byte-identical,
//! lossless video identical frame by frame; the chunk contract's checks.
//! Inputs are generated here (synthetic scenes; videos by the ffmpeg CLI).

use adaptone::io::video::{VideoSource, VideoSourceOptions};
use adaptone::io::{FramePixels, FrameSource};
use std::path::{Path, PathBuf};
use std::process::Command;

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

fn adaptone(dir: &Path, args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("running adaptone");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

fn ok(dir: &Path, args: &[&str]) -> Run {
    let r = adaptone(dir, args);
    assert_eq!(r.code, 0, "adaptone {args:?}:\n{}\n{}", r.stdout, r.stderr);
    r
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A single run, then a split run in `chunks` chunks, of `pipeline` in
/// `dir`; the outputs go to `single…` and `split-N…` (`output` is the
/// output path with `{}` for that name).
fn single_and_split(dir: &Path, pipeline: &str, output: &str, chunks: &[u32]) -> Vec<PathBuf> {
    let single_out = output.replace("{}", "single");
    ok(
        dir,
        &[
            "-q",
            "run",
            pipeline,
            "--set",
            &format!("output.path={single_out}"),
            "--set",
            "trace=single.trace.csv",
        ],
    );
    let mut plans = Vec::new();
    for &n in chunks {
        let name = format!("split-{n}");
        let plan = dir.join(format!("plan-{n}"));
        let r = ok(
            dir,
            &[
                "plan",
                pipeline,
                "--set",
                &format!("output.path={}", output.replace("{}", &name)),
                "--set",
                &format!("trace={name}.trace.csv"),
                "--chunks",
                &n.to_string(),
                "-o",
                plan.to_str().unwrap(),
            ],
        );
        assert!(r.stdout.contains(&format!("in {n} chunks")), "{}", r.stdout);
        ok(
            dir,
            &[
                "-q",
                "render",
                plan.to_str().unwrap(),
                "--all",
                "--jobs",
                "2",
            ],
        );
        ok(dir, &["-q", "join", plan.to_str().unwrap()]);
        let single = read(&dir.join("single.trace.csv"));
        assert!(single.len() > 200);
        assert!(
            read(&dir.join(format!("{name}.trace.csv"))) == single,
            "{n} chunks: the joined trace differs from the single run's"
        );
        assert!(
            read(&plan.join("trace.csv")) == single,
            "{n} chunks: the plan pass's trace differs from the single run's"
        );
        plans.push(plan);
    }
    plans
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Every file of folder `a` is in `b` with the same bytes, and `b` has no other.
fn same_folders(a: &Path, b: &Path) {
    let (fa, fb) = (files_in(a), files_in(b));
    assert_eq!(fa, fb, "{} vs {}", a.display(), b.display());
    assert!(fa.len() > 2);
    for f in fa {
        assert!(read(&a.join(&f)) == read(&b.join(&f)), "{f} differs");
    }
}

const TUNNEL: &str = "input:
  kind: synthetic
  scene: tunnel
  width: 48
  height: 32
  fps: 30
  duration_s: 1
model:
  init: dark
output:
  kind: png-sequence
  path: x/f_%04d.png
";

#[test]
fn png_sequence_split_in_1_2_7_chunks_is_byte_identical() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("p.yaml"), TUNNEL).unwrap();
    single_and_split(d.path(), "p.yaml", "{}/f_%04d.png", &[1, 2, 7]);
    for n in [1, 2, 7] {
        same_folders(
            &d.path().join("single"),
            &d.path().join(format!("split-{n}")),
        );
    }
}

/// The adapted white (issue 10) is actor state too: a scene whose white is
/// estimated and changes (daylight → tungsten in the middle) splits into the
/// same trace and the same frames.
const SWITCH: &str = "input:
  kind: synthetic
  scene: illuminant-switch
  width: 48
  height: 27
  fps: 4
  duration_s: 12
  illuminant_switch:
    switch_s: 4
    back_s: 9
model:
  scene_white: auto
output:
  kind: png-sequence
  path: x/f_%04d.png
";

#[test]
fn estimated_white_split_in_2_7_chunks_is_byte_identical() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("p.yaml"), SWITCH).unwrap();
    single_and_split(d.path(), "p.yaml", "{}/f_%04d.png", &[2, 7]);
    let trace = String::from_utf8(read(&d.path().join("single.trace.csv"))).unwrap();
    let head: Vec<&str> = trace.lines().next().unwrap().split(',').collect();
    let wx = head.iter().position(|h| *h == "white_x").unwrap();
    let xs: Vec<f64> = trace
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(wx).unwrap().parse().unwrap())
        .collect();
    assert!(
        xs[16] > xs[15] + 0.03 && xs[35] > xs[17],
        "the white moves: {xs:?}"
    );
    for n in [2, 7] {
        same_folders(
            &d.path().join("single"),
            &d.path().join(format!("split-{n}")),
        );
    }
}

#[test]
fn exr_sequence_of_vfr_input_split_is_byte_identical() {
    // Variable frame times (a synthetic scene with explicit times): every
    // chunk's first dt comes from the previous chunk's last frame.
    let times: Vec<String> = (0..23)
        .map(|k| {
            format!(
                "{}",
                k as f64 / 24.0 + if k > 11 { 0.4 } else { 0.0 } + (k % 3) as f64 * 0.003
            )
        })
        .collect();
    let yaml = format!(
        "input:\n  kind: synthetic\n  scene: dark-room\n  width: 32\n  height: 24\n  timestamps_s: [{}]\n\
         model:\n  init: steady\n  onset_s: 0.5\noutput:\n  kind: exr-sequence\n  path: x/f_%04d.exr\n",
        times.join(", ")
    );
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("p.yaml"), yaml).unwrap();
    single_and_split(d.path(), "p.yaml", "{}/f_%04d.exr", &[2, 7]);
    same_folders(&d.path().join("single"), &d.path().join("split-2"));
    same_folders(&d.path().join("single"), &d.path().join("split-7"));
}

fn need_ffmpeg() {
    assert!(
        Command::new("ffmpeg").arg("-version").output().is_ok(),
        "'ffmpeg' is not installed: run scripts/setup.sh --cli (scripts/test.sh does)"
    );
}

/// A VFR H.264 clip with AAC sound, a keyframe every 6 frames (0.2 to 0.5 s
/// frame steps mixed with 1/24 s ones).
fn vfr_clip(path: &Path) {
    need_ffmpeg();
    let out = Command::new("ffmpeg")
        .args([
            "-loglevel",
            "error",
            "-y",
            "-f",
            "lavfi",
            "-i",
            "testsrc2=size=64x48:rate=24",
            "-f",
            "lavfi",
            "-t",
            "3",
            "-i",
            "sine=frequency=330:sample_rate=48000",
            "-frames:v",
            "48",
            "-vf",
            "setpts='(N+if(gt(N,20),8,0)+0.5*floor(N/4))/24/TB'",
            "-fps_mode",
            "passthrough",
            "-c:v",
            "libx264",
            "-preset",
            "ultrafast",
            "-g",
            "6",
            "-bf",
            "2",
            "-pix_fmt",
            "yuv420p",
            "-c:a",
            "aac",
        ])
        .arg(path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A decoded frame: (pts, Y, Cb, Cr).
type Decoded = (adaptone::io::Timestamp, Vec<u16>, Vec<u16>, Vec<u16>);

/// Every frame of a video.
fn frames(path: &Path) -> Vec<Decoded> {
    let mut s = VideoSource::open(path, &VideoSourceOptions::default()).unwrap();
    let mut v = Vec::new();
    while let Some(f) = s.next_frame().unwrap() {
        let FramePixels::Yuv(p) = f.pixels else {
            panic!("not Y'CbCr")
        };
        v.push((f.pts, p.y.into_vec(), p.u.into_vec(), p.v.into_vec()));
    }
    v
}

#[test]
fn lossless_video_of_vfr_input_split_is_identical_frame_by_frame() {
    let d = tempfile::tempdir().unwrap();
    vfr_clip(&d.path().join("in.mkv"));
    let yaml = "input:\n  kind: video\n  path: in.mkv\n  primaries: bt709\n  matrix: bt709\n  range: limited\n  transfer: bt1886\n\
                model:\n  init: dark\noutput:\n  kind: video\n  path: o.mkv\n  codec: libx264\n  lossless: true\n  preset: fast\n";
    std::fs::write(d.path().join("v.yaml"), yaml).unwrap();
    let plans = single_and_split(d.path(), "v.yaml", "{}.mkv", &[2, 7]);
    // Chunks start on keyframes: 48 frames, one every 6.
    let plan: serde_json::Value =
        serde_json::from_slice(&read(&plans[1].join("plan.json"))).unwrap();
    let starts: Vec<u64> = plan["chunks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["first_frame"].as_u64().unwrap())
        .collect();
    assert_eq!(starts.len(), 7, "{starts:?}");
    assert!(starts.iter().all(|s| s % 6 == 0), "{starts:?}");
    let single = frames(&d.path().join("single.mkv"));
    assert_eq!(single.len(), 48);
    for n in [2, 7] {
        let split = frames(&d.path().join(format!("split-{n}.mkv")));
        assert_eq!(split.len(), single.len(), "{n} chunks");
        for (k, (a, b)) in single.iter().zip(&split).enumerate() {
            assert!(
                a.0.cmp_exact(&b.0).is_eq(),
                "{n} chunks, frame {k}: {:?} vs {:?}",
                a.0,
                b.0
            );
            assert!(
                a.1 == b.1 && a.2 == b.2 && a.3 == b.3,
                "{n} chunks, frame {k} differs"
            );
        }
        // The sound went through once, as in the single run.
        let probe = |p: &str| {
            let o = Command::new("ffprobe")
                .args([
                    "-v",
                    "error",
                    "-select_streams",
                    "a",
                    "-show_entries",
                    "packet=pts",
                    "-of",
                    "csv",
                ])
                .arg(d.path().join(p))
                .output()
                .unwrap();
            String::from_utf8_lossy(&o.stdout).into_owned()
        };
        let audio = probe("single.mkv");
        assert!(audio.lines().count() > 50);
        assert_eq!(probe(&format!("split-{n}.mkv")), audio, "{n} chunks: audio");
    }
}

#[test]
fn join_names_missing_and_stale_chunks_and_render_skips_done_ones() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    std::fs::write(dir.join("p.yaml"), TUNNEL).unwrap();
    ok(dir, &["plan", "p.yaml", "--chunks", "3", "-o", "plan"]);
    ok(dir, &["-q", "render", "plan", "--chunk", "0"]);
    ok(dir, &["-q", "render", "plan", "--chunk", "2"]);
    let r = adaptone(dir, &["join", "plan"]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("chunk 1: not rendered")
            && r.stderr.contains("adaptone render plan --chunk 1")
            && !r.stderr.contains("chunk 0:"),
        "{}",
        r.stderr
    );
    assert!(!dir.join("x/timestamps.csv").exists());
    // A damaged frame file makes its chunk stale; rendering it again redoes it.
    std::fs::write(dir.join("x/f_0001.png"), b"not a png").unwrap();
    let r = adaptone(dir, &["render", "plan", "--chunk", "2"]);
    assert!(r.stdout.contains("skipped"), "{}", r.stdout);
    ok(dir, &["-q", "render", "plan", "--chunk", "1"]);
    let r = adaptone(dir, &["join", "plan"]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("chunk 0: ") && r.stderr.contains("f_0001.png"),
        "{}",
        r.stderr
    );
    let r = ok(dir, &["render", "plan", "--all"]);
    assert!(
        r.stdout.contains("chunk 0: 10 frames") && r.stdout.contains("chunk 1: already"),
        "{}",
        r.stdout
    );
    ok(dir, &["join", "plan"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("x/timestamps.csv"))
            .unwrap()
            .lines()
            .count(),
        31
    );
    // A chunk from another plan is stale.
    ok(
        dir,
        &[
            "plan",
            "p.yaml",
            "--set",
            "display.peak=200",
            "--chunks",
            "3",
            "-o",
            "plan",
        ],
    );
    let r = adaptone(dir, &["join", "plan"]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("3 of 3 chunks") && r.stderr.contains("another plan"),
        "{}",
        r.stderr
    );
}

#[test]
fn bad_arguments_and_changed_inputs_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    std::fs::write(dir.join("p.yaml"), TUNNEL).unwrap();
    let r = adaptone(dir, &["plan", "p.yaml", "--chunks", "0", "-o", "plan"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    let r = adaptone(
        dir,
        &[
            "plan",
            "p.yaml",
            "--set",
            "output.kind=null",
            "--chunks",
            "2",
            "-o",
            "plan",
        ],
    );
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("null"), "{}", r.stderr);
    let r = adaptone(dir, &["render", "nothing-here", "--chunk", "0"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("nothing-here/plan.json"), "{}", r.stderr);
    ok(dir, &["plan", "p.yaml", "--chunks", "2", "-o", "plan"]);
    let r = adaptone(dir, &["render", "plan", "--chunk", "5"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("chunks 0 to 1"), "{}", r.stderr);
    // An edited plan is refused.
    let p = dir.join("plan/plan.json");
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, text.replacen("\"frames\": 15", "\"frames\": 14", 1)).unwrap();
    let r = adaptone(dir, &["render", "plan", "--chunk", "0"]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("edited") || r.stderr.contains("chunks cover"),
        "{}",
        r.stderr
    );

    // A video input replaced after planning.
    vfr_clip(&dir.join("in.mkv"));
    std::fs::write(
        dir.join("v.yaml"),
        "input:\n  kind: video\n  path: in.mkv\noutput:\n  kind: video\n  path: o.mkv\n  preset: ultrafast\n",
    )
    .unwrap();
    ok(dir, &["plan", "v.yaml", "--chunks", "2", "-o", "vplan"]);
    let mut bytes = read(&dir.join("in.mkv"));
    let n = bytes.len();
    bytes[n - 10] ^= 0xff;
    std::fs::write(dir.join("in.mkv"), bytes).unwrap();
    let r = adaptone(dir, &["render", "vplan", "--chunk", "1"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("make a new plan"), "{}", r.stderr);
    assert!(!dir.join("vplan/chunks/chunk-00001.json").exists());
}

#[test]
fn a_killed_render_leaves_no_finished_chunk_and_its_retry_matches() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let yaml = TUNNEL
        .replace("duration_s: 1", "duration_s: 4")
        .replace("width: 48", "width: 320")
        .replace("height: 32", "height: 180");
    std::fs::write(dir.join("p.yaml"), yaml).unwrap();
    ok(
        dir,
        &[
            "-q",
            "run",
            "p.yaml",
            "--set",
            "output.path=single/f_%04d.png",
            "--set",
            "trace=single.csv",
        ],
    );
    ok(
        dir,
        &[
            "plan",
            "p.yaml",
            "--set",
            "output.path=split/f_%04d.png",
            "--set",
            "trace=split.csv",
            "--chunks",
            "2",
            "-o",
            "plan",
        ],
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .current_dir(dir)
        .args(["-q", "render", "plan", "--chunk", "1"])
        .spawn()
        .unwrap();
    // Kill it once it has written some of its frames (or it has finished).
    let t0 = std::time::Instant::now();
    while !dir.join("split/f_0070.png").exists() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    let manifest = dir.join("plan/chunks/chunk-00001.json");
    if !manifest.exists() {
        let r = adaptone(dir, &["join", "plan"]);
        assert_eq!(r.code, 1);
        assert!(r.stderr.contains("chunk 1: not rendered"), "{}", r.stderr);
    }
    ok(dir, &["-q", "render", "plan", "--all"]);
    ok(dir, &["-q", "join", "plan"]);
    assert!(read(&dir.join("split.csv")) == read(&dir.join("single.csv")));
    same_folders(&dir.join("single"), &dir.join("split"));
}

#[test]
fn chunk_seconds_cuts_at_the_first_frame_after_each_multiple() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    std::fs::write(dir.join("p.yaml"), TUNNEL).unwrap();
    ok(
        dir,
        &["plan", "p.yaml", "--chunk-seconds", "0.25", "-o", "plan"],
    );
    let plan: serde_json::Value =
        serde_json::from_slice(&read(&dir.join("plan/plan.json"))).unwrap();
    let chunks = plan["chunks"].as_array().unwrap();
    let starts: Vec<u64> = chunks
        .iter()
        .map(|c| c["first_frame"].as_u64().unwrap())
        .collect();
    // Frame k is at k/30 s: the first frames at or after 0.25, 0.5, 0.75 s.
    let expected: Vec<u64> = [0.0, 0.25, 0.5, 0.75]
        .iter()
        .map(|t: &f64| (0..30u64).find(|&k| k as f64 / 30.0 >= *t).unwrap())
        .collect();
    assert_eq!(starts, expected);
    let frames: u64 = chunks.iter().map(|c| c["frames"].as_u64().unwrap()).sum();
    assert_eq!(frames, 30);
    // Chunk 0 starts before the first frame (no state, no previous time);
    // the others from the state the previous chunk's last frame left.
    assert!(chunks[0]["checkpoint"]["adaptation"].is_null());
    assert!(chunks[0]["checkpoint"]["prev_pts"].is_null());
    for c in &chunks[1..] {
        assert!(c["checkpoint"]["adaptation"]["a_cone"].is_string());
        assert_eq!(c["checkpoint"]["next_frame"], c["first_frame"]);
        assert_eq!(
            c["checkpoint"]["prev_pts"]["ticks"].as_i64().unwrap() + 1,
            c["first_pts"]["ticks"].as_i64().unwrap()
        );
    }
    let r = adaptone(
        dir,
        &["plan", "p.yaml", "--chunk-seconds", "-1", "-o", "plan2"],
    );
    assert_eq!(r.code, 2, "{}", r.stderr);
}

/// A movie made by other tools (x265's CLI for the video, mkvmerge for the
/// file: AC-3 5.1 and AAC audio, SRT subtitles, chapters, a font), split in
/// 2 chunks and joined: the same streams, chapters and video frame times as
/// the single run's output.
#[test]
fn mkvmerge_movie_with_sound_subtitles_and_chapters_splits_like_a_single_run() {
    need_ffmpeg();
    let d = tempfile::tempdir().unwrap();
    let out = Command::new("bash")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/real-shapes.sh"
        ))
        .arg(d.path())
        .arg("movie-hdr10-mkvmerge")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "real-shapes.sh: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let yaml = "input:\n  kind: video\n  path: movie-hdr10-mkvmerge.mkv\n\
                output:\n  kind: video\n  path: o.mkv\n  codec: libx264\n  preset: ultrafast\n";
    std::fs::write(d.path().join("m.yaml"), yaml).unwrap();
    single_and_split(d.path(), "m.yaml", "{}.mkv", &[2]);
    let probe = |name: &str, what: &[&str]| -> serde_json::Value {
        let o = Command::new("ffprobe")
            .args(["-v", "error", "-of", "json"])
            .args(what)
            .arg(d.path().join(name))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let streams = |name: &str| -> Vec<(String, String, String)> {
        let v = probe(name, &["-show_streams"]);
        v["streams"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| {
                let f = |k: &str| s[k].as_str().unwrap_or("").to_string();
                (
                    f("codec_type"),
                    f("codec_name"),
                    s["tags"]["language"].as_str().unwrap_or("").to_string(),
                )
            })
            .collect()
    };
    let (single, split) = (streams("single.mkv"), streams("split-2.mkv"));
    assert_eq!(single, split);
    for kind in ["audio", "subtitle", "attachment"] {
        assert!(single.iter().any(|s| s.0 == kind), "no {kind}: {single:?}");
    }
    let chapters = |name: &str| {
        probe(name, &["-show_chapters"])["chapters"]
            .as_array()
            .unwrap()
            .len()
    };
    assert_eq!(chapters("single.mkv"), 2);
    assert_eq!(chapters("split-2.mkv"), 2);
    let times = |name: &str| -> Vec<String> {
        let v = probe(
            name,
            &["-select_streams", "v", "-show_entries", "packet=pts_time"],
        );
        let mut t: Vec<String> = v["packets"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["pts_time"].as_str().unwrap_or("").to_string())
            .collect();
        t.sort();
        t
    };
    let t = times("single.mkv");
    assert!(t.len() > 60, "{t:?}");
    assert_eq!(t, times("split-2.mkv"));
}

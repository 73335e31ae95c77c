//! Real-shaped video files made by other tools (the ffmpeg CLI, x265's own
//! CLI, mkvmerge) through `scripts/real-shapes.sh`, run through the shipped
//! `pipelines/hdr10-to-sdr.yaml` by the `adaptone` binary, and the outputs
//! read back with `ffprobe`: every video frame once at its input time, every
//! audio and subtitle stream copied with its codec and language, the A/V
//! offset kept, chapters kept, the input unchanged. Plus the guarantees that
//! protect the user's files (output = input is refused, a killed run's
//! temporary files are cleaned up).
//!
//! Needs ffmpeg, ffprobe, x265 and mkvmerge on PATH: `scripts/test.sh`
//! installs them (`scripts/setup.sh --cli`).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn need(tool: &str) {
    let ok = Command::new(tool)
        .arg(if tool == "x265" {
            "--version"
        } else {
            "-version"
        })
        .output()
        .is_ok();
    assert!(
        ok,
        "'{tool}' is not installed: run scripts/setup.sh --cli (scripts/test.sh does)"
    );
}

/// Every shape, made once per test process.
fn shapes() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        for t in ["ffmpeg", "ffprobe", "x265", "mkvmerge"] {
            need(t);
        }
        let d = tempfile::tempdir().unwrap();
        let out = Command::new("bash")
            .arg(root().join("scripts/real-shapes.sh"))
            .arg(d.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "real-shapes.sh failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        d
    })
    .path()
}

fn shape(name: &str) -> PathBuf {
    let dir = shapes();
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.file_stem().is_some_and(|s| s == name))
        .unwrap_or_else(|| panic!("shape {name} was not made"))
}

struct Run {
    code: i32,
    stderr: String,
}

fn adaptone(args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    Run {
        code: out.status.code().unwrap_or(-1),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// `adaptone run pipelines/hdr10-to-sdr.yaml` on `input` into `output`,
/// fast encoder settings, plus `extra` `--set`s.
fn tone_map(input: &Path, output: &Path, extra: &[&str]) -> Run {
    let pipeline = root().join("pipelines/hdr10-to-sdr.yaml");
    let trace = output.with_extension("trace.csv");
    let mut args: Vec<String> = vec![
        "run".into(),
        pipeline.display().to_string(),
        "--set".into(),
        format!("input.path={}", input.display()),
        "--set".into(),
        format!("output.path={}", output.display()),
        "--set".into(),
        "output.preset=ultrafast".into(),
        "--set".into(),
        format!("trace={}", trace.display()),
    ];
    for e in extra {
        args.push("--set".into());
        args.push(e.to_string());
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    adaptone(&refs)
}

fn ffprobe(path: &Path, args: &[&str]) -> Value {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-of", "json"])
        .args(args)
        .arg(path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "ffprobe {}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn num(v: &Value) -> Option<f64> {
    v.as_str()
        .and_then(|s| s.parse().ok())
        .or_else(|| v.as_f64())
}

/// The file's streams, chapters and format.
fn streams(path: &Path) -> Value {
    ffprobe(path, &["-show_streams", "-show_chapters", "-show_format"])
}

/// The presentation times (s) of every decoded video frame, in order.
fn video_times(path: &Path) -> Vec<f64> {
    let v = ffprobe(
        path,
        &[
            "-select_streams",
            "v:0",
            "-show_entries",
            "frame=best_effort_timestamp_time",
        ],
    );
    v["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| num(&f["best_effort_timestamp_time"]).expect("a frame without a time"))
        .collect()
}

/// Start time (s) of the first stream of `kind` (`video`, `audio`).
fn start_of(info: &Value, kind: &str) -> Option<f64> {
    info["streams"]
        .as_array()?
        .iter()
        .filter(|s| s["codec_type"] == kind && s["disposition"]["attached_pic"] != 1)
        .find_map(|s| num(&s["start_time"]))
}

fn others(info: &Value) -> Vec<(String, String, String)> {
    info["streams"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["codec_type"] == "audio" || s["codec_type"] == "subtitle")
        .map(|s| {
            (
                s["codec_type"].as_str().unwrap_or("").to_string(),
                s["codec_name"].as_str().unwrap_or("").to_string(),
                s["tags"]["language"].as_str().unwrap_or("und").to_string(),
            )
        })
        .collect()
}

fn chapters(info: &Value) -> usize {
    info["chapters"].as_array().map(|c| c.len()).unwrap_or(0)
}

/// The checks every shape must pass; returns the output's stream info.
fn check_shape(name: &str, out_ext: &str) -> Value {
    let input = shape(name);
    let before = std::fs::read(&input).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let output = dir.path().join(format!("out.{out_ext}"));
    let r = tone_map(&input, &output, &[]);
    assert_eq!(r.code, 0, "{name}: {}", r.stderr);
    assert_eq!(
        std::fs::read(&input).unwrap(),
        before,
        "{name}: the input changed"
    );
    let (a, b) = (streams(&input), streams(&output));

    // Every video frame once, at its input time (relative to the start).
    let (ti, to) = (video_times(&input), video_times(&output));
    assert_eq!(ti.len(), to.len(), "{name}: frame count {ti:?} vs {to:?}");
    let ms_clock =
        |p: &Path| matches!(p.extension().and_then(|e| e.to_str()), Some("mkv" | "webm"));
    let tol = if ms_clock(&input) || ms_clock(&output) {
        0.002
    } else {
        0.001
    };
    let (si, so) = (
        start_of(&a, "video").unwrap(),
        start_of(&b, "video").unwrap(),
    );
    // Shifted by the input's start. (One exception, as in FFmpeg's own
    // `-c copy`: Opus in Matroska has a negative first timestamp, its
    // pre-skip, and FFmpeg 5.1's Matroska muxer moves every stream by it:
    // 7 ms; the A/V offset below still holds.)
    let moved = (to[0] - (ti[0] - start_min(&a))).clamp(-0.0075, 0.0075);
    let shift = start_min(&a) - moved;
    for (k, (x, y)) in ti.iter().zip(&to).enumerate() {
        assert!(
            ((x - shift) - y).abs() <= tol,
            "{name}: frame {k} at {x} s in (start {shift}), {y} s out"
        );
    }
    if !matches!(name, "vp9-pq-webm" | "av1-10bit") {
        assert!(
            (to[0] - (ti[0] - start_min(&a))).abs() <= tol,
            "{name}: the first frame moved: {} s in (start {}), {} s out",
            ti[0],
            start_min(&a),
            to[0]
        );
    }
    // The output starts at 0 (all streams shifted by the same amount).
    assert!(
        start_min(&b).abs() <= tol,
        "{name}: output starts at {}",
        start_min(&b)
    );

    // Every audio and subtitle stream, same codec and language, same order.
    assert_eq!(others(&a), others(&b), "{name}: streams");
    // The A/V offset is kept.
    if let (Some(ai), Some(ao)) = (start_of(&a, "audio"), start_of(&b, "audio")) {
        let (di, d_o) = (ai - si, ao - so);
        assert!(
            (di - d_o).abs() <= 0.030,
            "{name}: audio − video offset {di} s in, {d_o} s out"
        );
    }
    if out_ext == "mkv" {
        assert_eq!(chapters(&a), chapters(&b), "{name}: chapters");
    }
    b
}

/// The earliest start time of the video, audio and subtitle streams.
fn start_min(info: &Value) -> f64 {
    info["streams"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| {
            matches!(
                s["codec_type"].as_str(),
                Some("video" | "audio" | "subtitle")
            ) && s["disposition"]["attached_pic"] != 1
        })
        .filter_map(|s| {
            // Audio priming (Opus pre-skip in Matroska shows as a negative
            // start of a few ms) is not played: the first sample played counts
            // (remux::MAX_PRIMING_S).
            let t = num(&s["start_time"])?;
            let audio = s["codec_type"] == "audio";
            Some(if audio && (-0.1..0.0).contains(&t) {
                0.0
            } else {
                t
            })
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn hdr10_movie_with_surround_stereo_subtitles_and_chapters() {
    let b = check_shape("movie-hdr10-mkvmerge", "mkv");
    assert_eq!(chapters(&b), 2);
    assert_eq!(b["format"]["tags"]["title"], "Test movie");
    let s = b["streams"].as_array().unwrap();
    let ac3 = s.iter().find(|s| s["codec_name"] == "ac3").unwrap();
    assert_eq!(ac3["channels"], 6);
    assert_eq!(ac3["tags"]["title"], "Surround 5.1");
    let aac = s.iter().find(|s| s["codec_name"] == "aac").unwrap();
    assert_eq!(aac["disposition"]["default"], 0, "flags are copied");
    let srt = s.iter().find(|s| s["codec_name"] == "subrip").unwrap();
    assert_eq!(srt["disposition"]["forced"], 1, "flags are copied");
    let font = s
        .iter()
        .find(|s| s["codec_type"] == "attachment")
        .expect("the font attachment is copied");
    assert_eq!(font["tags"]["filename"], "Subs Font.ttf");
    assert_eq!(font["tags"]["mimetype"], "font/ttf");
    let v = &s[0];
    assert_eq!(v["codec_name"], "h264");
    assert_eq!(v["color_transfer"], "bt709");
    let comment = b["format"]["tags"]
        .as_object()
        .unwrap()
        .iter()
        .find(|(k, _)| k.eq_ignore_ascii_case("comment"))
        .map(|(_, v)| v.as_str().unwrap_or("").to_string())
        .unwrap_or_default();
    assert!(
        comment.contains("adaptone") && comment.contains("hdr10-to-sdr.yaml"),
        "{comment}"
    );
}

#[test]
fn ffmpeg_remuxed_mkv_with_aac_is_not_truncated() {
    // The false alarm of issue 14: Matroska DURATION is the track's end.
    check_shape("hdr10-aac-ffmpeg-mkv", "mkv");
}

#[test]
fn mp4_from_ffmpeg_with_and_without_faststart() {
    check_shape("mp4-aac", "mp4");
    check_shape("mp4-aac-faststart", "mp4");
}

#[test]
fn mp4_cut_with_stream_copy_starts_at_zero() {
    check_shape("mp4-cut", "mp4");
}

#[test]
fn mov_with_timecode_and_pcm() {
    let b = check_shape("mov-timecode-pcm", "mov");
    let s = b["streams"].as_array().unwrap();
    assert_eq!(s[0]["tags"]["timecode"], "01:00:00:00", "{s:?}");
    assert!(s.iter().any(|s| s["codec_name"] == "pcm_s16le"));
    assert_eq!(b["format"]["tags"]["title"], "ProRes master");
}

#[test]
fn mpeg_ts_across_the_33_bit_wrap() {
    check_shape("ts-far-start", "mkv");
}

#[test]
fn open_gop_hevc_with_b_pyramid() {
    check_shape("hevc-open-gop", "mp4");
}

#[test]
fn variable_frame_rate_with_audio() {
    let b = check_shape("vfr-audio", "mkv");
    let t = video_times(&shape("vfr-audio"));
    let d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let (lo, hi) = d
        .iter()
        .fold((f64::MAX, 0f64), |(l, h), &x| (l.min(x), h.max(x)));
    assert!(hi > 1.5 * lo, "the shape must be VFR: {lo}..{hi}");
    assert_eq!(b["streams"][1]["codec_type"], "audio");
}

#[test]
fn hlg_vp9_av1_prores_dnxhr_and_sdr_inputs() {
    check_shape("hlg", "mp4");
    check_shape("vp9-pq-webm", "mkv");
    check_shape("av1-10bit", "mkv");
    check_shape("dnxhr-hqx", "mov");
    check_shape("sdr-h264", "mp4");
}

#[test]
fn several_audio_tracks_and_selection_by_language() {
    check_shape("multi-audio", "mkv");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fre.mkv");
    let r = tone_map(&shape("multi-audio"), &out, &["streams.audio=[fre, 3]"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let o = others(&streams(&out));
    let langs: Vec<&str> = o.iter().map(|s| s.2.as_str()).collect();
    assert_eq!(langs, ["fre", "ger"], "{o:?}");
    assert!(
        r.stderr.contains("not carried over") && r.stderr.contains("stream 1 (audio aac, eng)"),
        "one warning line names what is dropped: {}",
        r.stderr
    );
    let none = dir.path().join("none.mkv");
    let r = tone_map(&shape("multi-audio"), &none, &["streams.audio=none"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(others(&streams(&none)).is_empty());
}

#[test]
fn a_stream_the_container_cannot_hold_is_refused_before_any_frame() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.mp4");
    let movie = shape("movie-hdr10-mkvmerge");
    let r = tone_map(&movie, &out, &[]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("stream 3 (subtitle subrip")
            && r.stderr.contains("MP4")
            && r.stderr.contains("streams.subtitles: none")
            && r.stderr.contains(".mkv"),
        "{}",
        r.stderr
    );
    assert!(
        std::fs::read_dir(dir.path()).unwrap().next().is_none(),
        "nothing written"
    );
    // `check` says the same, with the same exit status.
    let c = adaptone(&[
        "check",
        root().join("pipelines/hdr10-to-sdr.yaml").to_str().unwrap(),
        "--set",
        &format!("input.path={}", movie.display()),
        "--set",
        &format!("output.path={}", out.display()),
    ]);
    assert_eq!(c.code, 2, "{}", c.stderr);
    assert!(
        c.stderr.contains("stream 3 (subtitle subrip"),
        "{}",
        c.stderr
    );
    // Without the subtitles, the font is next: MP4 holds no attachment.
    let r = tone_map(&movie, &out, &["streams.subtitles=none"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("attachment") && r.stderr.contains("streams.attachments"),
        "{}",
        r.stderr
    );
    // Dropping both is one of the two ways out.
    let r = tone_map(
        &movie,
        &out,
        &["streams.subtitles=none", "streams.attachments=none"],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let o = others(&streams(&out));
    assert_eq!(o.len(), 2, "{o:?}");
}

#[test]
fn keep_start_time_keeps_the_inputs_clock() {
    let input = shape("mp4-cut");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("abs.mp4");
    let r = tone_map(&input, &out, &["output.keep_start_time=true"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let (ti, to) = (video_times(&input), video_times(&out));
    assert_eq!(ti.len(), to.len());
    for (x, y) in ti.iter().zip(&to) {
        assert!((x - y).abs() <= 0.001, "{x} vs {y}");
    }
}

#[test]
fn prores_and_10_bit_hevc_outputs() {
    let input = shape("sdr-h264");
    let dir = tempfile::tempdir().unwrap();
    let mov = dir.path().join("master.mov");
    let r = tone_map(&input, &mov, &["output.codec=prores"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let s = &streams(&mov)["streams"][0];
    assert_eq!(s["codec_name"], "prores");
    assert_eq!(s["profile"], "HQ");
    assert_eq!(s["pix_fmt"], "yuv422p10le");
    assert_eq!(video_times(&mov).len(), video_times(&input).len());
    let r = tone_map(&input, &dir.path().join("p.mp4"), &["output.codec=prores"]);
    assert_eq!(r.code, 2, "ProRes is refused in MP4: {}", r.stderr);

    let hevc = dir.path().join("sdr10.mkv");
    let r = tone_map(&input, &hevc, &["output.codec=libx265", "output.bits=10"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let s = &streams(&hevc)["streams"][0];
    assert_eq!(s["codec_name"], "hevc");
    assert_eq!(s["pix_fmt"], "yuv420p10le");
    assert_eq!(s["color_transfer"], "bt709");
}

#[test]
fn a_truncated_mkvmerge_file_fails_and_keeps_a_playable_partial_with_audio() {
    let movie = shape("movie-hdr10-mkvmerge");
    let bytes = std::fs::read(&movie).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let cut = dir.path().join("cut.mkv");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let out = dir.path().join("out.mkv");
    let r = tone_map(&cut, &out, &[]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("cut.mkv") && r.stderr.contains("frame"),
        "{}",
        r.stderr
    );
    assert!(!out.exists(), "nothing at the final name");
    let partial = dir.path().join("out.partial.mkv");
    let info = streams(&partial);
    let frames = video_times(&partial);
    assert!(
        !frames.is_empty() && frames.len() < 72,
        "{} frames",
        frames.len()
    );
    assert!(
        others(&info).iter().any(|s| s.0 == "audio"),
        "the partial output has audio: {:?}",
        others(&info)
    );
}

#[test]
fn an_output_that_is_the_input_is_refused_and_the_input_kept() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.mp4");
    std::fs::copy(shape("sdr-h264"), &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    let hard = dir.path().join("hard.mp4");
    std::fs::hard_link(&input, &hard).unwrap();
    let soft = dir.path().join("soft.mp4");
    std::os::unix::fs::symlink(&input, &soft).unwrap();
    for out in [
        input.clone(),
        dir.path().join("sub/../in.mp4"),
        hard.clone(),
        soft.clone(),
    ] {
        let r = tone_map(&input, &out, &[]);
        assert_eq!(r.code, 2, "{}: {}", out.display(), r.stderr);
        assert!(r.stderr.contains("same file as the input"), "{}", r.stderr);
        assert_eq!(std::fs::read(&input).unwrap(), before);
    }
    // The trace may not be the input either.
    let r = tone_map(
        &input,
        &dir.path().join("ok.mp4"),
        &[&format!("trace={}", input.display())],
    );
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert_eq!(std::fs::read(&input).unwrap(), before);
}

#[test]
fn a_killed_runs_temporary_file_is_removed_by_the_next_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.mkv");
    // What SIGKILL leaves: the hidden temporary of a process that is gone.
    let stale = dir.path().join(".out.mkv.tmp-999999999");
    std::fs::write(&stale, b"half-written").unwrap();
    let unrelated = dir.path().join(".other.mkv.tmp-999999999");
    std::fs::write(&unrelated, b"x").unwrap();
    let r = tone_map(&shape("sdr-h264"), &out, &[]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(!stale.exists(), "the stale temporary file is removed");
    assert!(unrelated.exists(), "other outputs' files are not touched");
    assert!(
        r.stderr.contains("removed") && r.stderr.contains(".out.mkv.tmp-999999999"),
        "{}",
        r.stderr
    );
    assert!(out.exists());
}

#[test]
fn a_real_sigkill_leaves_no_file_at_the_final_name_and_the_next_run_cleans_up() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.mkv");
    let pipeline = root().join("pipelines/hdr10-to-sdr.yaml");
    let mut child = Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .args([
            "run",
            pipeline.to_str().unwrap(),
            "--set",
            &format!("input.path={}", shape("movie-hdr10-mkvmerge").display()),
            "--set",
            &format!("output.path={}", out.display()),
            "--set",
            "output.preset=veryslow",
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once its temporary file exists (or after 20 s).
    let t0 = std::time::Instant::now();
    let has_temp = || {
        std::fs::read_dir(dir.path())
            .unwrap()
            .flatten()
            .any(|e| e.file_name().to_string_lossy().contains(".tmp-"))
    };
    while !has_temp() && t0.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!out.exists(), "no file at the final name after SIGKILL");
    let r = tone_map(&shape("sdr-h264"), &out, &[]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_sequence_output_that_would_overwrite_input_frames_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    let s = adaptone(&[
        "sample",
        "tunnel",
        "--quiet",
        "--out",
        frames.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "18",
        "--duration",
        "0.25",
        "--fps",
        "8",
    ]);
    assert_eq!(s.code, 0, "{}", s.stderr);
    let snapshot = |d: &Path| {
        let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(d)
            .unwrap()
            .flatten()
            .map(|e| {
                (
                    e.file_name().to_string_lossy().into_owned(),
                    std::fs::read(e.path()).unwrap(),
                )
            })
            .collect();
        v.sort();
        v
    };
    let before = snapshot(&frames);
    let pipeline = root().join("pipelines/exr-sequence.yaml");
    let input = frames.join("frame_%04d.exr");
    let ts = frames.join("timestamps.csv");
    let go = |out: &str, extra: &[String]| {
        let mut args = vec![
            "run".to_string(),
            pipeline.display().to_string(),
            "--set".into(),
            format!("input.path={}", input.display()),
            "--set".into(),
            format!("input.timestamps={}", ts.display()),
            "--set".into(),
            format!("output={{kind: exr-sequence, path: \"{out}\"}}"),
            "--set".into(),
            format!("trace={}", dir.path().join("t.csv").display()),
        ];
        args.extend(extra.iter().cloned());
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        adaptone(&refs)
    };
    // The same pattern: every input frame would be overwritten.
    let r = go(input.to_str().unwrap(), &[]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("would overwrite the input frame"),
        "{}",
        r.stderr
    );
    // Another pattern in the same folder, but the default timestamps CSV
    // next to the frames is the input's own.
    let r = go(frames.join("out_%04d.exr").to_str().unwrap(), &[]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("output.timestamps"), "{}", r.stderr);
    assert_eq!(
        snapshot(&frames),
        before,
        "nothing of the input was touched"
    );
    // Elsewhere it runs.
    let elsewhere = dir.path().join("out/f_%04d.exr");
    let r = go(elsewhere.to_str().unwrap(), &[]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(snapshot(&frames), before);
}

#[test]
fn rotation_and_the_video_streams_language_are_kept() {
    let b = check_shape("rotated", "mp4");
    let v = &b["streams"][0];
    assert_eq!(v["tags"]["language"], "eng");
    let rotation = v["side_data_list"]
        .as_array()
        .and_then(|l| l.iter().find_map(|d| d["rotation"].as_f64()))
        .unwrap_or_else(|| panic!("no display matrix: {v}"));
    assert_eq!(rotation.abs(), 90.0, "{v}");
}

/// The video source reads a decoder's 10-bit planes in place when their
/// rows are tight (`adaptone::io::Plane`, issue 13) and copies them when
/// the rows are padded (an odd width), and in both cases every sample of
/// every frame equals the ffmpeg CLI's own decode, with all frames held at
/// once and read after the source is closed: the decoder does not reuse a
/// buffer a delivered frame still reads, nor free it.
#[test]
fn ten_bit_planes_are_read_in_place_and_equal_ffmpegs_decode() {
    use adaptone::io::video::{VideoSource, VideoSourceOptions};
    use adaptone::io::{FramePixels, FrameSource};
    need("ffmpeg");
    let d = tempfile::tempdir().unwrap();
    for (w, h, in_place) in [(128usize, 64usize, true), (130, 66, false)] {
        let clip = d.path().join(format!("c{w}.mkv"));
        let raw = d.path().join(format!("c{w}.yuv"));
        let ok = Command::new("ffmpeg")
            .args([
                "-hide_banner",
                "-loglevel",
                "error",
                "-nostdin",
                "-y",
                "-f",
                "lavfi",
                "-i",
            ])
            .arg(format!("testsrc2=size={w}x{h}:rate=25:duration=0.4"))
            .args([
                "-c:v",
                "libx265",
                "-preset",
                "ultrafast",
                "-pix_fmt",
                "yuv420p10le",
            ])
            .args([
                "-x265-params",
                "log-level=error:colorprim=bt2020:transfer=smpte2084:colormatrix=bt2020nc",
            ])
            .arg(&clip)
            .status()
            .unwrap()
            .success()
            && Command::new("ffmpeg")
                .args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y", "-i"])
                .arg(&clip)
                .args(["-f", "rawvideo", "-pix_fmt", "yuv420p10le"])
                .arg(&raw)
                .status()
                .unwrap()
                .success();
        assert!(ok, "ffmpeg could not make or decode the {w}×{h} clip");
        let mut src = VideoSource::open(&clip, &VideoSourceOptions::default()).unwrap();
        let mut frames = Vec::new();
        while let Some(f) = src.next_frame().unwrap() {
            frames.push(f);
        }
        // The planes outlive the source and its decoder.
        drop(src);
        let bytes = std::fs::read(&raw).unwrap();
        let want: Vec<u16> = bytes
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .collect();
        let (cw, ch) = (w.div_ceil(2), h.div_ceil(2));
        let per = w * h + 2 * cw * ch;
        assert_eq!(want.len(), frames.len() * per, "{w}×{h}: frame count");
        assert_eq!(frames.len(), 10);
        for (k, f) in frames.iter().enumerate() {
            let FramePixels::Yuv(p) = &f.pixels else {
                panic!("{w}×{h}: frame {k} is not Y'CbCr")
            };
            for plane in [&p.y, &p.u, &p.v] {
                assert_eq!(plane.is_shared(), in_place, "{w}×{h}: frame {k}");
            }
            let got: Vec<u16> =
                p.y.iter()
                    .chain(p.u.iter())
                    .chain(p.v.iter())
                    .copied()
                    .collect();
            assert!(
                got == want[k * per..(k + 1) * per],
                "{w}×{h}: frame {k} differs from ffmpeg's decode"
            );
        }
    }
}

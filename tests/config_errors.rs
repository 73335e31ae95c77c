//! Every kind of bad pipeline file exits with status 2 and one message that
//! names the file, the line and column, and what was expected.

use std::process::Command;

const GOOD_INPUT: &str = "input:\n  kind: synthetic\n  scene: tunnel\n";
const GOOD_OUTPUT: &str = "output:\n  kind: null\n";

/// (name, file text, expected line, expected column (0 = any), words the message must contain)
fn cases() -> Vec<(&'static str, String, u64, u64, &'static [&'static str])> {
    let io = format!("{GOOD_INPUT}{GOOD_OUTPUT}");
    vec![
        ("syntax", "input:\n  kind: synthetic\n scene: tunnel\noutput: {kind: null}\n".into(), 3, 0, &[]),
        ("unknown top key", format!("{io}wrokers: 2\n"), 6, 1, &["unknown field `wrokers`", "workers"]),
        ("unknown input key", "input:\n  kind: synthetic\n  scene: tunnel\n  sceen: x\noutput: {kind: null}\n".into(), 4, 3, &["unknown field `sceen`"]),
        ("unknown display key", format!("{io}display:\n  peek: 100\n"), 7, 3, &["unknown field `peek`", "peak"]),
        ("wrong type", format!("{io}workers: four\n"), 6, 10, &["workers"]),
        ("negative peak", format!("{io}display:\n  peak: -100\n"), 7, 9, &["display.peak"]),
        ("flare out of range", format!("{io}display:\n  flare: 1.5\n"), 7, 10, &["display.flare"]),
        ("fps zero", "input:\n  kind: synthetic\n  scene: tunnel\n  fps: 0\noutput: {kind: null}\n".into(), 4, 8, &["frame rate", "> 0"]),
        ("missing input file", "input:\n  kind: video\n  path: no-such-clip.mkv\noutput: {kind: null}\n".into(), 3, 9, &["no such file", "no-such-clip.mkv"]),
        ("unknown input kind", "input:\n  kind: vidoe\n  path: a.mkv\noutput: {kind: null}\n".into(), 2, 9, &["vidoe", "video"]),
        ("unknown output kind", format!("{GOOD_INPUT}output:\n  kind: gif\n"), 5, 9, &["gif", "png-sequence"]),
        ("missing input", GOOD_OUTPUT.to_string(), 1, 1, &["missing field `input`"]),
        ("missing output", GOOD_INPUT.to_string(), 1, 1, &["missing field `output`"]),
        ("queue zero", format!("{io}queue: 0\n"), 6, 8, &["queue"]),
        ("duplicate key", format!("{io}workers: 1\nworkers: 2\n"), 7, 1, &["duplicate"]),
        ("crf too large", "input: {kind: synthetic, scene: tunnel}\noutput:\n  kind: video\n  path: out.mp4\n  crf: 99\n".into(), 5, 8, &["crf", "0–51"]),
        ("given state incomplete", format!("{io}model:\n  init: given\n  a_cone: 10\n  a_rod: 8\n  b_cone: 1\n"), 7, 9, &["b_rod"]),
        ("given value only with given", format!("{io}model:\n  init: steady\n  a_cone: 10\n"), 8, 11, &["a_cone", "given"]),
        ("fps and timestamps", "input:\n  kind: synthetic\n  scene: tunnel\n  fps: 30\n  timestamps_s: [0, 1]\noutput: {kind: null}\n".into(), 5, 17, &["not both"]),
        ("png bits", format!("{GOOD_INPUT}output:\n  kind: png-sequence\n  path: f_%04d.png\n  bits: 12\n"), 7, 9, &["bits", "8 or 16"]),
        ("exr option on png", format!("{GOOD_INPUT}output:\n  kind: png-sequence\n  path: f_%04d.png\n  values: encoded\n"), 7, 11, &["values", "png-sequence"]),
        ("empty file", String::new(), 1, 1, &[]),
        ("not a mapping", "- input\n- output\n".into(), 1, 1, &["mapping"]),
        ("constants unknown key", format!("{io}model:\n  constants:\n    t0_cones: 0.1\n"), 8, 5, &["t0_cones"]),
        ("constants impossible", format!("{io}model:\n  constants:\n    t0_cone: -1\n"), 8, 5, &["t0_cone"]),
        ("width zero", "input:\n  kind: synthetic\n  scene: tunnel\n  width: 0\noutput: {kind: null}\n".into(), 4, 10, &["width"]),
        ("workers zero", format!("{io}workers: 0\n"), 6, 10, &["workers"]),
        ("unknown init", format!("{io}model:\n  init: sleepy\n"), 7, 9, &["sleepy", "steady"]),
        ("bad rate text", "input:\n  kind: synthetic\n  scene: tunnel\n  fps: 24000/0\noutput: {kind: null}\n".into(), 4, 8, &["frame rate", "> 0"]),
        ("chromatic out of range", format!("{io}model:\n  chromatic:\n    fast_share: 2\n"), 8, 5, &["model.chromatic", "fast_share"]),
        ("unknown scene white", format!("{io}model:\n  scene_white: blue\n"), 7, 16, &["blue", "estimate"]),
        ("illuminant back before switch", "input:\n  kind: synthetic\n  scene: illuminant-switch\n  illuminant_switch:\n    back_s: 5\noutput: {kind: null}\n".into(), 5, 5, &["back_s", "switch_s"]),
        ("10-bit x264", "input: {kind: synthetic, scene: tunnel}\noutput:\n  kind: video\n  path: out.mp4\n  bits: 10\n".into(), 5, 9, &["libx265"]),
        ("stat_stride zero", format!("{io}model:\n  stat_stride: 0\n"), 7, 16, &["model.stat_stride", "1–64"]),
        ("stat_stride too large", format!("{io}model:\n  stat_stride: 65\n"), 7, 16, &["model.stat_stride", "65"]),
        ("stat_stride word", format!("{io}model:\n  stat_stride: fast\n"), 7, 16, &["fast", "auto"]),
        ("stat_stride negative", format!("{io}model:\n  stat_stride: -2\n"), 7, 16, &["-2", "1–64"]),
        ("stat_stride fraction", format!("{io}model:\n  stat_stride: 2.5\n"), 7, 16, &["1–64", "auto"]),
    ]
}

#[test]
fn bad_pipeline_files_exit_2_with_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let exe = env!("CARGO_BIN_EXE_adaptone");
    let cases = cases();
    assert!(cases.len() >= 15);
    for (name, text, line, col, words) in cases {
        let file = dir.path().join(format!("{}.yaml", name.replace(' ', "_")));
        std::fs::write(&file, &text).unwrap();
        let out = Command::new(exe).arg("check").arg(&file).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{name}: status {:?}\n{stderr}",
            out.status
        );
        let first = stderr.lines().next().unwrap_or_default();
        let prefix = format!("error: {}:{line}:", file.display());
        assert!(
            first.starts_with(&prefix),
            "{name}: expected '{prefix}…', got:\n{stderr}"
        );
        if col > 0 {
            let with_col = format!("{prefix}{col}:");
            assert!(
                first.starts_with(&with_col),
                "{name}: expected column {col}:\n{stderr}"
            );
        }
        for w in words {
            assert!(stderr.contains(w), "{name}: message lacks '{w}':\n{stderr}");
        }
        assert!(
            !stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"),
            "{name}: {stderr}"
        );
    }
}

#[test]
fn a_good_file_checks_and_set_overrides_are_validated() {
    let dir = tempfile::tempdir().unwrap();
    let exe = env!("CARGO_BIN_EXE_adaptone");
    let file = dir.path().join("ok.yaml");
    std::fs::write(
        &file,
        format!("{GOOD_INPUT}{GOOD_OUTPUT}display:\n  peak: 120\n"),
    )
    .unwrap();
    let ok = Command::new(exe).arg("check").arg(&file).output().unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert!(String::from_utf8_lossy(&ok.stdout).contains("peak 120"));
    let set = Command::new(exe)
        .args(["check"])
        .arg(&file)
        .args(["--set", "display.peak=250"])
        .output()
        .unwrap();
    assert!(
        set.status.success(),
        "{}",
        String::from_utf8_lossy(&set.stderr)
    );
    assert!(String::from_utf8_lossy(&set.stdout).contains("peak 250"));
    let bad = Command::new(exe)
        .args(["check"])
        .arg(&file)
        .args(["--set", "display.peak=-3"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("after --set") && err.contains("display.peak"),
        "{err}"
    );
    let nokey = Command::new(exe)
        .args(["check"])
        .arg(&file)
        .args(["--set", "display.pek=3"])
        .output()
        .unwrap();
    assert_eq!(nokey.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&nokey.stderr).contains("pek"));
    let missing = Command::new(exe)
        .args(["check", "no-such-pipeline.yaml"])
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("no-such-pipeline.yaml"));
}

/// `input.part` / `input.view` reach the sequence source (a number or a
/// name), `streams:` and `output.keep_start_time` reach the video output,
/// and `streams:` is refused where it means nothing.
#[test]
fn part_view_streams_and_keep_start_time_are_parsed() {
    use adaptone::io::video::{Pick, StreamKey};
    use adaptone::pipeline::config::{InputSpec, OutputSpec, parse};
    let base = std::path::Path::new(".");
    let seq = "input: {kind: exr-sequence, path: f_%04d.exr, fps: 24, part: 3, view: left}\n\
               output: {kind: null}\n";
    let spec = parse(seq, "p.yaml", base, &[]).unwrap();
    let InputSpec::Sequence(o) = &spec.input else {
        panic!("{:?}", spec.input)
    };
    assert_eq!(
        (o.part.as_deref(), o.view.as_deref()),
        (Some("3"), Some("left"))
    );
    let named = parse(seq, "p.yaml", base, &["input.part=rgba_right".into()]).unwrap();
    let InputSpec::Sequence(o) = &named.input else {
        panic!()
    };
    assert_eq!(o.part.as_deref(), Some("rgba_right"));

    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("in.mkv");
    std::fs::write(&clip, b"x").unwrap();
    let video = format!(
        "input: {{kind: video, path: {}}}\noutput: {{kind: video, path: out.mkv, keep_start_time: true}}\n\
         streams: {{audio: [1, eng], subtitles: none, chapters: false}}\n",
        clip.display()
    );
    let spec = parse(&video, "v.yaml", base, &[]).unwrap();
    assert_eq!(
        spec.streams.audio,
        Pick::Only(vec![StreamKey::Index(1), StreamKey::Language("eng".into())])
    );
    assert_eq!(spec.streams.subtitles, Pick::None);
    assert!(!spec.streams.chapters && spec.streams.metadata);
    let OutputSpec::Video { options, .. } = &spec.output else {
        panic!()
    };
    assert!(options.keep_start_time);
    let set = parse(&video, "v.yaml", base, &["streams.audio=none".into()]).unwrap();
    assert_eq!(set.streams.audio, Pick::None);
    let e = parse(&video, "v.yaml", base, &["streams.audio=some".into()]).unwrap_err();
    assert!(e.to_string().contains("all"), "{e}");
    let e = parse(&video, "v.yaml", base, &["streams.video=all".into()]).unwrap_err();
    assert!(e.to_string().contains("video"), "{e}");
    let bad = seq.to_string() + "streams: {audio: none}\n";
    let e = parse(&bad, "p.yaml", base, &[]).unwrap_err().to_string();
    assert!(e.contains("streams") && e.contains("video input"), "{e}");
}

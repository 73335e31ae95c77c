//! Timing invariance, shown on real runs: the adaptation state at a given
//! time does not depend on how the time is cut into frames, and a wrong
//! timing assumption is caught by `trace diff`.

use adaptone::trace::Trace;
use adaptone::trace::diff::{Cadence, DiffOptions, Tolerance, diff};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn pipeline(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("pipelines")
        .join(name)
}

fn adaptone(args: &[String]) -> Output {
    let o = Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// Runs a pipeline with overrides into `trace`, output discarded.
fn trace_of(file: &str, trace: &Path, sets: &[&str]) -> Trace {
    let mut args = vec![
        "run".to_string(),
        "--quiet".into(),
        pipeline(file).display().to_string(),
    ];
    for s in sets
        .iter()
        .copied()
        .chain(["output={kind: null}", "plot=null"])
    {
        args.extend(["--set".to_string(), s.to_string()]);
    }
    args.extend(["--set".into(), format!("trace={}", trace.display())]);
    adaptone(&args);
    Trace::read(trace).unwrap()
}

fn state_tolerance(rel: f64) -> DiffOptions {
    let mut o = DiffOptions::default();
    for c in [
        "a_cone",
        "a_rod",
        "b_cone",
        "b_rod",
        "sigma_cone",
        "sigma_rod",
        "g_cone",
        "g_rod",
    ] {
        o.tolerances.insert(c.into(), Tolerance { abs: 0.0, rel });
    }
    o
}

/// Held luminance (the dark-room daylight is constant): 24, 30, 60 and 120
/// fps and an irregular list (with a 0.5 s gap) give the same state at the
/// same times to 1e-9, matched or interpolated.
#[test]
fn held_luminance_gives_the_same_state_at_any_frame_rate() {
    let dir = tempfile::tempdir().unwrap();
    let common = [
        "input.width=48",
        "input.height=27",
        "input.timestamps_s=null",
        "input.duration_s=3",
    ];
    let reference = {
        let mut s = common.to_vec();
        s.push("input.fps=120");
        trace_of("dark-room.yaml", &dir.path().join("r.csv"), &s)
    };
    for fps in ["24", "30", "60", "24000/1001"] {
        let f = format!("input.fps={fps}");
        let mut s = common.to_vec();
        s.push(&f);
        let t = trace_of(
            "dark-room.yaml",
            &dir.path().join(format!("t{}.csv", fps.replace('/', "_"))),
            &s,
        );
        let r = diff(&t, &reference, &state_tolerance(1e-9));
        assert!(r.passed(), "{fps} fps:\n{}", r.render(fps, "120"));
    }
    let vfr = trace_of(
        "dark-room.yaml",
        &dir.path().join("vfr.csv"),
        &[
            "input.width=48",
            "input.height=27",
            "input.timestamps_s=[0, 0.0417, 0.0583, 0.1, 0.6, 0.6167, 0.65, 1.3, 2.95]",
        ],
    );
    let r = diff(&vfr, &reference, &state_tolerance(1e-9));
    assert!(
        r.interpolated > 0,
        "the irregular times fall between 120 fps frames"
    );
    assert!(r.passed(), "VFR:\n{}", r.render("vfr", "120"));
}

/// Duplicate timestamps (allowed by option) leave the state unchanged: an
/// EXR sequence of the constant scene timed by a CSV with repeats and a gap.
#[test]
fn duplicate_timestamps_leave_the_state_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("seq");
    let times = "0,0.1,0.1,0.2,0.7,0.7,0.7,0.75,1.0";
    adaptone(&[
        "sample".into(),
        "dark-room".into(),
        "--out".into(),
        seq.display().to_string(),
        "--width".into(),
        "32".into(),
        "--height".into(),
        "18".into(),
        "--timestamps".into(),
        "0,0.1,0.15,0.2,0.7,0.71,0.72,0.75,1.0".into(),
    ]);
    let csv = seq.join("dup.csv");
    std::fs::write(&csv, format!("pts_s\n{}\n", times.replace(',', "\n"))).unwrap();
    let run = |name: &str, extra: &[String]| {
        let mut s = vec![
            format!("input.path={}", seq.join("frame_%04d.exr").display()),
            format!("input.timestamps={}", csv.display()),
            "input.allow_duplicate_timestamps=true".to_string(),
            "model={init: dark}".to_string(),
        ];
        s.extend_from_slice(extra);
        let refs: Vec<&str> = s.iter().map(String::as_str).collect();
        trace_of("exr-sequence.yaml", &dir.path().join(name), &refs)
    };
    let t = run("dup.trace.csv", &[]);
    assert_eq!(t.len(), 9);
    for (a, b) in [(1, 2), (4, 5), (5, 6)] {
        assert_eq!(t.get(b, "dt_s"), Some(0.0));
        for c in ["a_cone", "a_rod", "b_cone", "b_rod"] {
            assert_eq!(
                t.get(a, c),
                t.get(b, c),
                "{c} changed over a zero interval (rows {a}, {b})"
            );
        }
    }
    // Without the option, the duplicate is an error naming both frames.
    let o = Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .args(["run", "--quiet"])
        .arg(pipeline("exr-sequence.yaml"))
        .args([
            "--set",
            &format!("input.path={}", seq.join("frame_%04d.exr").display()),
        ])
        .args([
            "--set",
            &format!("input.timestamps={}", csv.display()),
            "--set",
            "output={kind: null}",
        ])
        .args(["--set", "trace=null"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("frame 2") && err.contains("frame 1"), "{err}");
}

/// A changing scene (the tunnel) sampled at 24, 30 and 60 fps differs from
/// 120 fps only by sample-and-hold of the goal: the largest relative
/// difference of the adaptation luminance stays within 1.2·Δt (Δt the frame
/// interval in seconds; measured: 3.9% at 24 fps, 3.0% at 30, 1.3% at 60).
#[test]
fn a_changing_scene_converges_with_the_frame_rate() {
    let dir = tempfile::tempdir().unwrap();
    let sets = |fps: &'static str| {
        vec![
            "input.width=64",
            "input.height=36",
            "input.duration_s=9",
            fps,
        ]
    };
    let reference = trace_of(
        "tunnel.yaml",
        &dir.path().join("120.csv"),
        &sets("input.fps=120"),
    );
    let mut errors = Vec::new();
    for (fps, dt) in [
        ("input.fps=24", 1.0 / 24.0),
        ("input.fps=30", 1.0 / 30.0),
        ("input.fps=60", 1.0 / 60.0),
    ] {
        let t = trace_of(
            "tunnel.yaml",
            &dir.path().join(format!("{dt}.csv")),
            &sets(fps),
        );
        let r = diff(&t, &reference, &DiffOptions::default());
        assert_eq!(r.cadence, Cadence::Resampled);
        let a = r.columns.iter().find(|c| c.name == "a_cone").unwrap();
        assert!(
            a.max_rel <= 1.2 * dt,
            "{fps}: a_cone differs by {:.2}% > {:.2}%",
            a.max_rel * 100.0,
            120.0 * dt
        );
        errors.push(a.max_rel);
    }
    assert!(
        errors[0] > errors[1] && errors[1] > errors[2],
        "error falls with the frame interval: {errors:?}"
    );
}

/// A variable-frame-rate sequence processed as if it were constant-rate (the
/// peers' assumption) is caught by trace diff against the correct run.
#[test]
fn vfr_processed_as_constant_rate_is_caught() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("seq");
    let mut times = Vec::new();
    let mut t = 0.0f64;
    for k in 0..90 {
        times.push(format!("{t:.4}"));
        t += match k % 3 {
            0 => 1.0 / 24.0,
            1 => 1.0 / 60.0,
            _ => 1.0 / 30.0,
        };
        if k == 45 {
            t += 0.5;
        }
    }
    adaptone(&[
        "sample".into(),
        "tunnel".into(),
        "--out".into(),
        seq.display().to_string(),
        "--width".into(),
        "48".into(),
        "--height".into(),
        "27".into(),
        "--timestamps".into(),
        times.join(","),
        "--speed".into(),
        "6".into(),
    ]);
    let frames = format!("input.path={}", seq.join("frame_%04d.exr").display());
    let right = trace_of(
        "exr-sequence.yaml",
        &dir.path().join("right.csv"),
        &[
            &frames,
            &format!("input.timestamps={}", seq.join("timestamps.csv").display()),
        ],
    );
    let wrong = trace_of(
        "exr-sequence.yaml",
        &dir.path().join("wrong.csv"),
        &[&frames, "input.timestamps=null", "input.fps=30"],
    );
    let r = diff(&right, &wrong, &DiffOptions::default());
    assert!(!r.passed(), "the constant-rate run must differ");
    let a = r.columns.iter().find(|c| c.name == "a_cone").unwrap();
    assert!(
        a.max_rel > 0.05,
        "a_cone differs by only {:.3}%",
        a.max_rel * 100.0
    );
    // And the same VFR run against itself is identical.
    let again = trace_of(
        "exr-sequence.yaml",
        &dir.path().join("again.csv"),
        &[
            &frames,
            &format!("input.timestamps={}", seq.join("timestamps.csv").display()),
        ],
    );
    let same = diff(&right, &again, &DiffOptions::default());
    assert!(same.passed() && same.columns.iter().all(|c| c.max_abs == 0.0));
}

/// The regression file of the shipped pipelines passes against the
/// committed goldens, and a deliberately changed time constant fails it.
#[test]
fn regress_passes_on_the_goldens_and_catches_a_changed_time_constant() {
    let o = Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .arg("regress")
        .arg(pipeline("regress.yaml"))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let dir = tempfile::tempdir().unwrap();
    let golden = Trace::read(&pipeline("../tests/golden/tunnel.trace.csv")).unwrap();
    let changed = trace_of(
        "tunnel.yaml",
        &dir.path().join("slow.csv"),
        &[
            "input.width=96",
            "input.height=54",
            "model.constants={t0_cone: 0.085}",
        ],
    );
    let r = diff(&golden, &changed, &DiffOptions::default());
    assert!(!r.passed());
    let a = r.columns.iter().find(|c| c.name == "a_cone").unwrap();
    // The goal changes from the first interval on, so frame 1 is the first to differ.
    assert_eq!(
        a.first_exceeded.as_ref().map(|x| x.frame),
        Some(1),
        "{}",
        r.render("golden", "t0 85 ms")
    );
}

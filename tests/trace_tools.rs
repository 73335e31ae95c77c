//! `adaptone trace diff` and `adaptone plot` on traces made with the model.

use adaptone::colour::D65;
use adaptone::model::{
    Adaptation, Display, DisplayParams, FrameParams, FrameStatistic, Init, ModelParams,
};
use adaptone::trace::{TraceRow, TraceWriter};
use adaptone::units::Seconds;
use std::path::Path;
use std::process::Command;

/// Writes the trace of a dark-adapted eye meeting a step to `lum` cd/m² at
/// t = 1 s, sampled at `fps`, for `secs` seconds, with model constants `p`.
fn write_trace(path: &Path, fps: f64, secs: f64, p: ModelParams) {
    let d = DisplayParams::new(&Display::default(), &p);
    let mut a = Adaptation::new(p, Init::Steady);
    let mut w = TraceWriter::new(std::fs::File::create(path).unwrap()).unwrap();
    let n = (secs * fps).round() as u64;
    for k in 0..=n {
        let t = k as f64 / fps;
        let g = if t < 1.0 { 0.05 } else { 2000.0 };
        let stat = FrameStatistic::from_goals(g, 0.8433 * g);
        let dt = if k == 0 { 0.0 } else { 1.0 / fps };
        let adapted = a.advance(&stat, Seconds(dt)).unwrap();
        let params = FrameParams::new(&adapted, &d, D65, &p);
        w.row(&TraceRow {
            frame: k,
            pts_s: t,
            dt_s: dt,
            stat,
            adapted,
            params,
            white: adaptone::model::chromatic::FrameWhite::fixed(D65),
            decisions: None,
        })
        .unwrap();
    }
    w.finish().unwrap();
}

fn adaptone(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn diff_exit_codes_and_first_frame_of_a_changed_time_constant() {
    let dir = tempfile::tempdir().unwrap();
    let (g, same, slow) = (
        dir.path().join("g.csv"),
        dir.path().join("s.csv"),
        dir.path().join("x.csv"),
    );
    write_trace(&g, 30.0, 3.0, ModelParams::default());
    write_trace(&same, 30.0, 3.0, ModelParams::default());
    write_trace(
        &slow,
        30.0,
        3.0,
        ModelParams {
            t0_cone: 0.1,
            ..ModelParams::default()
        },
    );
    let ok = adaptone(&[
        "trace".as_ref(),
        "diff".as_ref(),
        g.as_os_str(),
        same.as_os_str(),
    ]);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stdout)
    );
    let bad = adaptone(&[
        "trace".as_ref(),
        "diff".as_ref(),
        g.as_os_str(),
        slow.as_os_str(),
    ]);
    let out = String::from_utf8_lossy(&bad.stdout);
    assert_eq!(bad.status.code(), Some(1), "{out}");
    // The cone time constant only matters once the goal moves: frame 30
    // (t = 1 s) is the first whose goal (held over (29/30 s, 1 s]) is the step.
    let a_cone = out.lines().find(|l| l.starts_with("| a_cone ")).unwrap();
    assert!(
        a_cone.contains("frame 30 t=1 s") && a_cone.ends_with("FAIL |"),
        "{out}"
    );
    let rods = out.lines().find(|l| l.starts_with("| a_rod ")).unwrap();
    assert!(rods.ends_with("ok |"), "rods did not change: {out}");
    let unreadable = adaptone(&[
        "trace".as_ref(),
        "diff".as_ref(),
        g.as_os_str(),
        "nope.csv".as_ref(),
    ]);
    assert_eq!(unreadable.status.code(), Some(2));
    std::fs::write(dir.path().join("broken.csv"), "frame,pts_s\n0,0\n1\n").unwrap();
    let broken = adaptone(&[
        "trace".as_ref(),
        "diff".as_ref(),
        g.as_os_str(),
        dir.path().join("broken.csv").as_os_str(),
    ]);
    assert_eq!(broken.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&broken.stderr).contains("broken.csv:3"));
}

#[test]
fn plot_writes_a_png_of_the_requested_size_with_content() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    write_trace(&a, 30.0, 3.0, ModelParams::default());
    write_trace(
        &b,
        24.0,
        3.0,
        ModelParams {
            t0_cone: 0.2,
            ..ModelParams::default()
        },
    );
    for (traces, name) in [(vec![&a], "one.png"), (vec![&a, &b], "two.png")] {
        let png = dir.path().join(name);
        let mut args: Vec<&std::ffi::OsStr> = vec!["plot".as_ref()];
        args.extend(traces.iter().map(|p| p.as_os_str()));
        args.extend([
            "-o".as_ref(),
            png.as_os_str(),
            "--width".as_ref(),
            "900".as_ref(),
            "--height".as_ref(),
            "600".as_ref(),
        ]);
        let out = adaptone(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let img = image::open(&png).unwrap().into_rgb8();
        assert_eq!(img.dimensions(), (900, 600));
        let coloured = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        // Axes, text and curves: far more than nothing, far less than everything.
        let most = if name == "two.png" {
            900 * 600 * 9 / 10
        } else {
            900 * 600 / 2
        };
        assert!(
            coloured > 900 * 600 / 50 && coloured < most,
            "{name}: {coloured} non-white pixels"
        );
        // The cone curve's colour is present (a curve was drawn, not only axes).
        assert!(
            img.pixels().any(|p| p.0 == [200, 60, 20]),
            "{name}: no cone curve"
        );
        if name == "two.png" {
            // Differences beyond tolerance are shaded.
            assert!(img.pixels().any(|p| p.0 == [255, 200, 200]), "no shading");
        }
    }
}

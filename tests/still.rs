//! `adaptone still` on the real test images (the crops and patterns of
//! `tests/data/`, see its SOURCES.md): valid PNGs, absolute scale from the
//! file, no NaN anywhere, clear errors and exit codes for bad input.

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::test_file as data;

fn still(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .arg("still")
        .args(args)
        .output()
        .unwrap()
}

fn ok(input: &Path, out: &Path, extra: &[&str]) -> (image::RgbImage, String) {
    let mut args: Vec<&std::ffi::OsStr> = vec![input.as_os_str(), out.as_os_str()];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    let o = still(&args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{}: {err}", input.display());
    let img = image::open(out).unwrap_or_else(|e| panic!("{}: {e}", out.display()));
    (img.into_rgb8(), err)
}

#[test]
fn tree_is_read_at_its_absolute_scale() {
    let dir = tempfile::tempdir().unwrap();
    let (img, log) = ok(&data("Tree_crop.exr"), &dir.path().join("tree.png"), &[]);
    assert_eq!(img.dimensions(), (320, 320));
    assert!(
        log.contains("621 cd/m² per unit: whiteLuminance attribute"),
        "{log}"
    );
    // A sunlit scene at its own scale is not black and not white.
    let mean: f64 = img
        .pixels()
        .map(|p| p.0.iter().map(|&c| c as f64).sum::<f64>() / 3.0)
        .sum::<f64>()
        / img.pixels().len() as f64;
    assert!((40.0..220.0).contains(&mean), "mean code {mean}");
    // The luminance scale changes the picture (the flag wins over the attribute).
    let (dim, log) = ok(
        &data("Tree_crop.exr"),
        &dir.path().join("dim.png"),
        &["--luminance-scale", "0.621"],
    );
    assert!(log.contains("overrides"), "{log}");
    assert_ne!(img.as_raw(), dim.as_raw());
}

#[test]
fn negative_pixels_and_every_half_value_give_valid_images() {
    let dir = tempfile::tempdir().unwrap();
    for (name, w, h) in [
        ("Desk_crop.exr", 320, 320),
        ("AllHalfValues.exr", 256, 256),
        ("BrightRingsNanInf.exr", 800, 800),
    ] {
        for kernel in ["reference", "auto"] {
            let out = dir.path().join(format!("{name}-{kernel}.png"));
            let (img, _) = ok(&data(name), &out, &["--kernel", kernel]);
            assert_eq!(img.dimensions(), (w, h), "{name}");
        }
        // The fast kernel stays close to the reference on these inputs too.
        let a = image::open(dir.path().join(format!("{name}-reference.png")))
            .unwrap()
            .into_rgb8();
        let b = image::open(dir.path().join(format!("{name}-auto.png")))
            .unwrap()
            .into_rgb8();
        let mut de: Vec<f64> = adaptone::metrics::delta_e_values8(
            &a.pixels().map(|p| p.0).collect::<Vec<_>>(),
            &b.pixels().map(|p| p.0).collect::<Vec<_>>(),
            adaptone::model::Encoding::Srgb,
        );
        let s = adaptone::metrics::DeltaEStats::from_values(&mut de);
        assert!(
            s.mean <= 0.3 && s.max <= 2.5,
            "{name}: auto vs reference ΔE mean {} max {}",
            s.mean,
            s.max
        );
    }
}

#[test]
fn missing_truncated_and_wrong_inputs_fail_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let missing = still(&[dir.path().join("nope.exr").as_os_str(), out.as_os_str()]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("nope.exr"));
    let bytes = std::fs::read(data("Tree_crop.exr")).unwrap();
    let cut = dir.path().join("cut.exr");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let truncated = still(&[cut.as_os_str(), out.as_os_str()]);
    assert_eq!(truncated.status.code(), Some(1));
    let err = String::from_utf8_lossy(&truncated.stderr);
    assert!(
        err.contains("cut.exr") && !err.contains("panicked"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written for a failed input");
    let txt = dir.path().join("notes.txt");
    std::fs::write(&txt, "hello").unwrap();
    let wrong = still(&[txt.as_os_str(), out.as_os_str()]);
    assert_eq!(wrong.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&wrong.stderr).contains(".txt"));
    let bad_scale = still(&[
        data("Tree_crop.exr").as_os_str(),
        out.as_os_str(),
        "--luminance-scale".as_ref(),
        "-1".as_ref(),
    ]);
    assert_eq!(bad_scale.status.code(), Some(2));
    let not_png = still(&[
        data("Tree_crop.exr").as_os_str(),
        dir.path().join("x.jpg").as_os_str(),
    ]);
    assert_eq!(not_png.status.code(), Some(2));
}

/// Issue 10: `--scene-white`. On a file that states no white (the
/// StillLife crop, lit by oil lamps), `file` and `d65` are the paper's mode
/// (identical bytes), and `auto` estimates a warm white and renders the
/// bright near-neutral pixels less coloured; on a file that states its white
/// (Tree), `auto` uses it: the same bytes as `file`.
#[test]
fn scene_white_auto_estimates_only_when_the_file_states_none() {
    let dir = tempfile::tempdir().unwrap();
    let out = |n: &str| dir.path().join(format!("{n}.png"));
    let sl = data("StillLife_crop.exr");
    let (file, _) = ok(&sl, &out("file"), &["--scene-white", "file"]);
    let (d65, _) = ok(&sl, &out("d65"), &["--scene-white", "d65"]);
    let (auto, log) = ok(&sl, &out("auto"), &["--scene-white", "auto"]);
    assert_eq!(file.as_raw(), d65.as_raw());
    assert_ne!(file.as_raw(), auto.as_raw());
    let x: f64 = log
        .split("white estimated (")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no estimate in: {log}"));
    assert!(x > 0.38, "a warm white, x = {x}");
    // Mean C*ab of bright pixels (L* 50–97) drops.
    let chroma = |img: &image::RgbImage| {
        let (mut s, mut n) = (0.0, 0.0);
        for p in img.pixels() {
            let lin =
                p.0.map(|v| adaptone::colour::transfer::srgb_decode(v as f64 / 255.0));
            let lab = adaptone::metrics::linear_rgb_to_lab(lin);
            if (50.0..97.0).contains(&lab[0]) {
                s += lab[1].hypot(lab[2]);
                n += 1.0;
            }
        }
        s / n
    };
    let (cf, ca) = (chroma(&file), chroma(&auto));
    assert!(ca < 0.8 * cf, "C*ab {cf} → {ca}");
    let tree = data("Tree_crop.exr");
    let (a, _) = ok(&tree, &out("ta"), &["--scene-white", "auto"]);
    let (f, _) = ok(&tree, &out("tf"), &["--scene-white", "file"]);
    assert_eq!(a.as_raw(), f.as_raw());
    let o = still(&[
        tree.as_os_str(),
        out("bad").as_os_str(),
        "--scene-white".as_ref(),
        "0.9,0.5".as_ref(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

//! Replays the fuzz corpus (`fuzz/corpus/<target>/`, the seeds the AFL++
//! targets started from and the inputs they found) and the fuzz regression
//! inputs (`tests/data/fuzz/<target>/`, inputs that once crashed or hung a
//! target) through the very entry points the fuzzer runs
//! (`fuzz/targets.rs`). CI cannot fuzz; this proves every committed input
//! is still handled without a panic, and every regression input named
//! `*refused*` is still refused with an error.

#[path = "../fuzz/targets.rs"]
mod targets;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file())
            .collect(),
        Err(_) => Vec::new(),
    };
    v.sort();
    v
}

/// Runs `target` on `file`, turning a panic into a message naming both.
fn replay(target: &str, file: &Path) -> Result<(), String> {
    let data = std::fs::read(file).unwrap();
    let t0 = Instant::now();
    let r = std::panic::catch_unwind(|| targets::run(target, &data));
    let took = t0.elapsed();
    assert!(
        took < Duration::from_secs(5),
        "{target}: {} took {took:?} (a hang?)",
        file.display()
    );
    match r {
        Ok(r) => r,
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            panic!("{target}: {} panicked: {msg}", file.display())
        }
    }
}

#[test]
fn every_corpus_file_is_handled_without_a_panic() {
    let mut count = 0;
    for t in targets::TARGETS {
        let seeds = files(&root().join("fuzz/corpus").join(t));
        assert!(!seeds.is_empty(), "fuzz/corpus/{t} has no seed");
        for f in seeds {
            let _ = replay(t, &f);
            count += 1;
        }
    }
    eprintln!("{count} corpus files replayed");
}

#[test]
fn the_project_seeds_are_accepted() {
    // The seeds made from the project's own inputs must parse: a corpus of
    // rejected files would fuzz only the error paths.
    for (t, name) in [
        ("pipeline", "tunnel.yaml"),
        ("pipeline", "with-set.bin"),
        ("timestamps", "quoted.csv"),
        ("trace", "dark-room.trace.csv"),
        ("exr", "rgb-half-zip1.exr"),
        ("exr", "y-zip16.exr"),
        ("hdr", "flat-4x4.hdr"),
        ("hdr", "rle-16x8.hdr"),
        ("png", "rgb48.png"),
        ("video", "testsrc2-h264.ts"),
        ("video", "testsrc2-ffv1-10bit.mkv"),
    ] {
        let f = root().join("fuzz/corpus").join(t).join(name);
        if let Err(e) = replay(t, &f) {
            panic!("{t}: seed {} refused: {e}", f.display());
        }
    }
}

/// Regression inputs are replayed without a panic; those whose name holds
/// `refused` must also give an error (others, such as a playable video
/// with a corrupt tag, may be accepted).
#[test]
fn every_regression_input_is_handled_and_the_bad_ones_refused() {
    for t in targets::TARGETS {
        for f in files(&root().join("tests/data/fuzz").join(t)) {
            let r = replay(t, &f);
            let must_fail = f.to_string_lossy().contains("refused");
            assert!(
                !must_fail || r.is_err(),
                "{t}: {} was accepted, expected an error",
                f.display()
            );
        }
    }
}

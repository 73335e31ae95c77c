//! The fuzz targets' entry points, one per parser, each taking raw bytes.
//!
//! Shared by the AFL++ binaries in `fuzz/src/bin/` and by the main crate's
//! corpus replay test (`tests/fuzz_corpus.rs`, through `#[path]`), so that
//! CI runs exactly what the fuzzer ran. Each returns `Err(message)` when the
//! library refused the input (the expected outcome for hostile bytes) and
//! `Ok(())` when it accepted it; a panic, an abort or a hang is a bug.

#![allow(dead_code)]

use adaptone::io::FrameSource;
use std::path::{Path, PathBuf};

/// Every target, by the name of its binary and corpus folder.
pub const TARGETS: &[&str] = &[
    "pipeline",
    "timestamps",
    "trace",
    "exr",
    "hdr",
    "png",
    "pattern",
    "video",
];

/// Most frames read from one fuzzed video.
pub const MAX_VIDEO_FRAMES: usize = 16;

/// Runs target `name` on `data`.
pub fn run(name: &str, data: &[u8]) -> Result<(), String> {
    match name {
        "pipeline" => pipeline(data),
        "timestamps" => timestamps(data),
        "trace" => trace(data),
        "exr" => exr(data),
        "hdr" => hdr(data),
        "png" => png(data),
        "pattern" => pattern(data),
        "video" => video(data),
        _ => panic!("unknown fuzz target {name}"),
    }
}

/// A scratch file of this process for readers that need a path.
fn scratch(ext: &str, data: &[u8]) -> PathBuf {
    let p = std::env::temp_dir().join(format!(
        "adaptone-fuzz-{}-{:?}.{ext}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::write(&p, data).expect("cannot write the scratch file");
    p
}

/// The pipeline loader with `--set`: the bytes up to the first NUL are the
/// YAML file, each line after it one `--set` assignment.
pub fn pipeline(data: &[u8]) -> Result<(), String> {
    let (yaml, sets) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let text = String::from_utf8_lossy(yaml);
    let sets: Vec<String> = String::from_utf8_lossy(sets)
        .lines()
        .filter(|l| !l.is_empty())
        .map(str::to_string)
        .collect();
    let base = Path::new("/nonexistent-adaptone-fuzz");
    adaptone::pipeline::config::parse(&text, "fuzz.yaml", base, &sets)
        .map(drop)
        .map_err(|e| e.to_string())
}

/// The timestamps CSV reader, through a file as the CLI reads it.
pub fn timestamps(data: &[u8]) -> Result<(), String> {
    let p = scratch("csv", data);
    let r = adaptone::io::timestamps::read_timestamps_csv(&p);
    let _ = std::fs::remove_file(&p);
    r.map(drop).map_err(|e| e.to_string())
}

/// The trace reader, then `trace diff` of the trace against itself and
/// against a one-row trace (interpolation, cadence, tolerances).
pub fn trace(data: &[u8]) -> Result<(), String> {
    use adaptone::trace::Trace;
    use adaptone::trace::diff::{DiffOptions, diff};
    let text = std::str::from_utf8(data).map_err(|e| e.to_string())?;
    let t = Trace::parse(text, Path::new("fuzz.trace.csv")).map_err(|e| e.to_string())?;
    let opts = DiffOptions::default();
    let r = diff(&t, &t, &opts);
    let _ = r.render("a", "b");
    let one = Trace::parse("pts_s,la_cd_m2\n0,1\n", Path::new("one.csv")).unwrap();
    let _ = diff(&one, &t, &opts).render("one", "fuzz");
    let _ = diff(&t, &one, &opts).render("fuzz", "one");
    Ok(())
}

/// The OpenEXR reader.
pub fn exr(data: &[u8]) -> Result<(), String> {
    let p = scratch("exr", data);
    let r = adaptone::io::exr::read_exr(&p);
    let _ = std::fs::remove_file(&p);
    r.map(drop).map_err(|e| e.to_string())
}

/// The Radiance `.hdr` reader.
pub fn hdr(data: &[u8]) -> Result<(), String> {
    let p = scratch("hdr", data);
    let r = adaptone::io::hdr::read_hdr(&p);
    let _ = std::fs::remove_file(&p);
    r.map(drop).map_err(|e| e.to_string())
}

/// The PNG reader of the trace tools (`trace frames`, contact sheets).
pub fn png(data: &[u8]) -> Result<(), String> {
    let p = scratch("png", data);
    let r = adaptone::io::png::read_png_rgb8(&p);
    let _ = std::fs::remove_file(&p);
    r.map(drop).map_err(|e| e.to_string())
}

/// The sequence-pattern parser and what is derived from a pattern.
pub fn pattern(data: &[u8]) -> Result<(), String> {
    use adaptone::io::pattern::FramePattern;
    let text = std::str::from_utf8(data).map_err(|e| e.to_string())?;
    let p = FramePattern::parse(text).map_err(|e| e.to_string())?;
    let _ = (p.as_str(), p.dir(), p.width(), p.extension());
    for n in [0, 1, 9, 10, 12345, u64::MAX] {
        let name = p.file_name(n);
        let _ = p.path(n);
        let _ = p.number_of(&name);
    }
    let _ = p.number_of(text);
    Ok(())
}

/// The video source: open, then frames until the end, an error or
/// [`MAX_VIDEO_FRAMES`].
pub fn video(data: &[u8]) -> Result<(), String> {
    use adaptone::io::video::{VideoSource, VideoSourceOptions};
    let p = scratch("bin", data);
    let opts = VideoSourceOptions {
        threads: 1,
        ..Default::default()
    };
    let r = (|| {
        let mut src = VideoSource::open(&p, &opts).map_err(|e| e.to_string())?;
        for _ in 0..MAX_VIDEO_FRAMES {
            match src.next_frame() {
                Ok(Some(_)) => {}
                Ok(None) => break,
                Err(e) => return Err(e.to_string()),
            }
        }
        Ok(())
    })();
    let _ = std::fs::remove_file(&p);
    r
}

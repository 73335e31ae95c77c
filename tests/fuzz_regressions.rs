//! Inputs that crashed a fuzz target (`fuzz/`), each kept under
//! `tests/data/fuzz/<target>/` and replayed here through the library API
//! (the corpus replay, `tests/fuzz_corpus.rs`, replays them through the
//! fuzz entry points too).

use adaptone::io::FrameSource;
use adaptone::io::video::{VideoSource, VideoSourceOptions};
use std::path::PathBuf;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz")
        .join(name)
}

/// AFL++ `video`, 30 s run: a mutated Matroska file whose stream tags
/// (`DURATION`) are not UTF-8. ffmpeg-next's `metadata().get()` gave a
/// `&str` of those bytes unchecked, and parsing it hit undefined behaviour
/// (`invalid value for char`, `unreachable_unchecked`; an abort). Tags are
/// now read with a UTF-8 check, a non-UTF-8 tag counts as absent.
#[test]
fn video_tags_that_are_not_utf8_do_not_break_the_reader() {
    for name in ["video/tag-not-utf8-0.mkv", "video/tag-not-utf8-1.mkv"] {
        let opts = VideoSourceOptions {
            threads: 1,
            ..Default::default()
        };
        match VideoSource::open(&data(name), &opts) {
            Ok(mut src) => {
                for _ in 0..16 {
                    match src.next_frame() {
                        Ok(Some(_)) => {}
                        Ok(None) | Err(_) => break,
                    }
                }
            }
            Err(e) => assert!(e.to_string().contains("tag-not-utf8"), "{e}"),
        }
    }
}

/// AFL++ `video`, 150 s run (21 crashes, one cause): mutated Matroska
/// files whose colour elements (MatrixCoefficients and the others) hold
/// values outside FFmpeg's enums. ffmpeg-next's `color_space()` and the
/// others read them as Rust enums (undefined behaviour), and the match in
/// `tags::matrix_tag` jumped anywhere: a segmentation fault. The tags are
/// now read as integers (`tags::context_colour_tags`/`frame_colour_tags`),
/// and out-of-range values are unspecified (then defaulted, with a warning).
/// Also through the pipeline's stream plan and `probe`.
#[test]
fn colour_tags_outside_ffmpegs_enums_do_not_crash_the_reader() {
    for name in [
        "video/colour-tag-out-of-enum-0.mkv",
        "video/colour-tag-out-of-enum-1.mkv",
    ] {
        let path = data(name);
        let opts = VideoSourceOptions {
            threads: 1,
            ..Default::default()
        };
        match VideoSource::open(&path, &opts) {
            Ok(mut src) => {
                for _ in 0..16 {
                    match src.next_frame() {
                        Ok(Some(_)) => {}
                        Ok(None) | Err(_) => break,
                    }
                }
            }
            Err(e) => assert!(e.to_string().contains("colour-tag-out-of-enum"), "{e}"),
        }
        let _ = adaptone::io::video::probe(&path);
        let _ = adaptone::io::video::remux::plan(
            &path,
            &path.with_extension("out.mkv"),
            adaptone::io::video::Container::Matroska,
            &Default::default(),
            false,
        );
    }
}

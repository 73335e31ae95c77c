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

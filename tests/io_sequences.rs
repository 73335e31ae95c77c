//! Image sequences in and out: patterns, timing, OpenEXR/Radiance reading in
//! absolute cd/m², the EXR and PNG writers and sinks, and bad input.
//!
//! Real images are the committed crops and test patterns of `tests/data/`
//! (see its SOURCES.md); a test that needs one fails when it is missing.

use adaptone::colour::{Primaries, Xy};
use adaptone::io::exr::read_exr;
use adaptone::io::exr_write::{ExrCompression, ExrWriteOptions, SampleType, write_exr};
use adaptone::io::sequence::{SequenceSource, SequenceSourceOptions};
use adaptone::io::sequence_sink::{
    ExrSequenceSink, ExrSequenceSinkOptions, ExrValues, PngSequenceSink, PngSequenceSinkOptions,
};
use adaptone::io::timestamps::{FrameRate, parse_seconds};
use adaptone::io::{
    FramePixels, FrameSink, FrameSource, IoError, OutputFrame, OutputPixels, PixelSpace, TimeBase,
    Timestamp,
};
use std::path::{Path, PathBuf};

mod common;
use common::test_file;

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn pattern(dir: &Path, p: &str) -> String {
    dir.join(p).to_string_lossy().into_owned()
}

fn opts(dir: &Path, p: &str) -> SequenceSourceOptions {
    SequenceSourceOptions {
        fps: FrameRate::new(24, 1),
        ..SequenceSourceOptions::new(pattern(dir, p))
    }
}

/// A small frame whose pixels encode `tag` (exact in half: small integers
/// and halves).
fn tiny_pixels(tag: u32, w: usize, h: usize) -> Vec<[f32; 3]> {
    (0..w * h)
        .map(|i| [tag as f32, (i % 64) as f32 * 0.5, 1.0 + (i / 64) as f32])
        .collect()
}

fn write_tiny(path: &Path, tag: u32) {
    write_exr(
        path,
        8,
        4,
        &tiny_pixels(tag, 8, 4),
        &ExrWriteOptions::default(),
    )
    .unwrap();
}

fn linear(f: &adaptone::io::Frame) -> (&PixelSpace, &[[f32; 3]]) {
    match &f.pixels {
        FramePixels::Linear { space, data } => (space, data),
        _ => panic!("not linear"),
    }
}

fn all_frames(src: &mut SequenceSource) -> Vec<adaptone::io::Frame> {
    let mut v = Vec::new();
    while let Some(f) = src.next_frame().unwrap() {
        v.push(f);
    }
    v
}

/// The R, G, B values of an EXR file as stored, read with the exr crate
/// directly (not through the code under test).
fn raw_rgb(path: &Path) -> (usize, Vec<[f32; 3]>) {
    let img = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |res, _| (res.width(), vec![[0f32; 3]; res.width() * res.height()]),
        |(w, px): &mut (usize, Vec<[f32; 3]>), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            px[pos.y() * *w + pos.x()] = [r, g, b]
        },
    )
    .unwrap();
    img.layer_data.channel_data.pixels
}

// ---------------------------------------------------------------- real files

#[test]
fn tree_reads_as_absolute_luminance_with_its_own_chromaticities() {
    let tree = test_file("Tree_crop.exr");
    let d = tmp();
    std::fs::copy(&tree, d.path().join("tree.0001.exr")).unwrap();
    let mut src = SequenceSource::open(&opts(d.path(), "tree.%04d.exr")).unwrap();
    assert_eq!(src.len(), 1);
    assert!(
        src.info().notes[0].contains("621"),
        "{:?}",
        src.info().notes
    );
    let f = src.next_frame().unwrap().unwrap();
    let (space, data) = linear(&f);

    // The chromaticities of SOURCES.md, not BT.709.
    let tree_primaries = Primaries {
        red: Xy::new(0.6296, 0.341),
        green: Xy::new(0.2867, 0.6108),
        blue: Xy::new(0.1489, 0.07125),
        white: Xy::new(0.3155, 0.33165),
    };
    let PixelSpace::LinearRgb(p) = space else {
        panic!("{space:?}")
    };
    assert!(p.approx_eq(&tree_primaries), "{p:?}");
    assert!(!p.approx_eq(&Primaries::BT709));
    assert!((f.white.unwrap().x - 0.3155).abs() < 1e-4);

    // Luminance of a region: the stored values × 621 cd/m² through the Y row
    // of the file's own RGB → XYZ matrix.
    let (w, raw) = raw_rgb(&tree);
    assert_eq!((w, raw.len()), (f.width, data.len()));
    let y_row = tree_primaries.rgb_to_xyz()[1];
    let lum = |px: [f32; 3]| y_row.iter().zip(px).map(|(a, b)| a * b as f64).sum::<f64>();
    let region = |rows: std::ops::Range<usize>, cols: std::ops::Range<usize>| {
        rows.flat_map(move |y| cols.clone().map(move |x| y * w + x))
    };
    // Regions of the 320×320 crop (tests/data/SOURCES.md): sky at the top
    // left, the deep shade of the hollow, the bottom rows across the width.
    // Their mean luminance, in cd/m², lies in the given range.
    for (rows, cols, range) in [
        (20..60, 10..60, 100.0..2000.0),
        (230..280, 150..250, 0.01..5.0),
        (300..320, 0..320, 0.01..2000.0),
    ] {
        let (mut ours, mut expected, mut n) = (0.0, 0.0, 0.0);
        for i in region(rows.clone(), cols.clone()) {
            ours += lum(data[i]);
            expected += 621.0 * lum(raw[i]);
            n += 1.0;
        }
        assert!(
            range.contains(&(expected / n)),
            "{rows:?}×{cols:?}: mean {} cd/m², not in {range:?}",
            expected / n
        );
        assert!(
            (ours / expected - 1.0).abs() < 1e-6,
            "{rows:?}×{cols:?}: {ours} vs {expected}"
        );
    }
    // And per pixel, every channel is the stored value × 621.
    for i in (0..raw.len()).step_by(997) {
        for c in 0..3 {
            assert_eq!(data[i][c], raw[i][c] * 621.0, "pixel {i}");
        }
    }
    assert!(src.next_frame().unwrap().is_none());
}

#[test]
fn nan_inf_and_negative_pixels_pass_through_and_are_counted() {
    let rings = test_file("BrightRingsNanInf.exr");
    let d = tmp();
    std::fs::copy(&rings, d.path().join("r_0.exr")).unwrap();
    std::fs::copy(&rings, d.path().join("r_1.exr")).unwrap();
    let mut src = SequenceSource::open(&opts(d.path(), "r_%d.exr")).unwrap();
    let frames = all_frames(&mut src);
    assert_eq!(frames.len(), 2);
    let (_, raw) = raw_rgb(&rings);
    let (_, data) = linear(&frames[0]);
    let mut nonfinite = 0;
    for (a, b) in data.iter().zip(&raw) {
        for c in 0..3 {
            // Relative data: 100 cd/m² per unit; NaN stays NaN, ±Inf stays ±Inf.
            let e = b[c] * 100.0;
            assert!(
                a[c] == e || (a[c].is_nan() && e.is_nan()),
                "{} vs {}",
                a[c],
                e
            );
        }
        nonfinite += b.iter().any(|v| !v.is_finite()) as u64;
    }
    let bad = src.bad_pixels();
    assert_eq!(bad.nonfinite, 2 * nonfinite);
    assert_eq!(
        bad.nonfinite,
        2 * 12,
        "tests/data/SOURCES.md says 12 non-finite pixels"
    );
    // Its 4 "negative" pixels are −Inf ones, counted as non-finite.
    assert_eq!(
        data.iter()
            .filter(|p| p.contains(&f32::NEG_INFINITY))
            .count(),
        4
    );
    assert_eq!(bad.negative, 0);
    assert_eq!(bad.frames, 2);

    // Desk.exr has finite negative (out-of-gamut) pixels; 1,466 of its
    // 9,354 are in the crop.
    let desk = test_file("Desk_crop.exr");
    std::fs::copy(&desk, d.path().join("desk_0.exr")).unwrap();
    let mut src = SequenceSource::open(&opts(d.path(), "desk_%d.exr")).unwrap();
    let f = src.next_frame().unwrap().unwrap();
    let (_, raw) = raw_rgb(&desk);
    let negative = raw
        .iter()
        .filter(|p| p.iter().all(|v| v.is_finite()) && p.iter().any(|v| *v < 0.0))
        .count();
    assert_eq!(
        negative, 1466,
        "tests/data/SOURCES.md says 1,466 pixels with negative RGB"
    );
    assert_eq!(src.bad_pixels().negative, 1466);
    assert_eq!(
        linear(&f)
            .1
            .iter()
            .filter(|p| p.iter().any(|v| *v < 0.0))
            .count(),
        1466,
        "passed through"
    );
}

#[test]
fn every_half_value_reads_without_panic() {
    let all = test_file("AllHalfValues.exr");
    let d = tmp();
    std::fs::copy(&all, d.path().join("h0.exr")).unwrap();
    let mut o = opts(d.path(), "h#.exr");
    o.luminance_scale = Some(1.0);
    let mut src = SequenceSource::open(&o).unwrap();
    let f = src.next_frame().unwrap().unwrap();
    assert_eq!((f.width, f.height), (256, 256));
    let b = src.bad_pixels();
    assert!(b.nonfinite > 1000 && b.negative > 1000, "{b:?}");
}

// ------------------------------------------------------------- bad input

#[test]
fn truncated_exr_names_the_file_and_the_sequence_goes_on() {
    let tree = test_file("Tree_crop.exr");
    let d = tmp();
    let bytes = std::fs::read(&tree).unwrap();
    for k in 0..3 {
        std::fs::write(d.path().join(format!("f{k:03}.exr")), &bytes).unwrap();
    }
    // Frame 1 cut in the pixel data, frame 3 in the header.
    std::fs::write(d.path().join("f001.exr"), &bytes[..bytes.len() / 2]).unwrap();
    std::fs::write(d.path().join("f003.exr"), &bytes[..200]).unwrap();
    let mut src = SequenceSource::open(&SequenceSourceOptions {
        count: Some(3),
        ..opts(d.path(), "f%03d.exr")
    })
    .unwrap();
    assert!(src.next_frame().unwrap().is_some());
    let e = src.next_frame().unwrap_err();
    assert!(matches!(e, IoError::Decode { .. }), "{e:?}");
    assert!(e.to_string().contains("f001.exr"), "{e}");
    // A caller with a skip policy goes on to the next file.
    let f = src.next_frame().unwrap().unwrap();
    assert_eq!(f.index, 2);
    assert!(src.next_frame().unwrap().is_none());

    // A sequence whose first frame is cut fails to open, naming it.
    let e = SequenceSource::open(&SequenceSourceOptions {
        start: Some(3),
        ..opts(d.path(), "f%03d.exr")
    })
    .err()
    .unwrap();
    assert!(e.to_string().contains("f003.exr"), "{e}");
}

#[test]
fn garbage_and_empty_files_name_the_file() {
    let d = tmp();
    std::fs::write(
        d.path().join("g0.exr"),
        b"this is not an OpenEXR file at all",
    )
    .unwrap();
    std::fs::write(d.path().join("e0.exr"), b"").unwrap();
    std::fs::write(d.path().join("x0.hdr"), b"#?RADIANCE\ngarbage").unwrap();
    for (p, name) in [
        ("g%d.exr", "g0.exr"),
        ("e%d.exr", "e0.exr"),
        ("x%d.hdr", "x0.hdr"),
    ] {
        let e = SequenceSource::open(&opts(d.path(), p)).err().unwrap();
        assert!(matches!(e, IoError::Decode { .. }), "{e:?}");
        assert!(e.to_string().contains(name), "{e}");
    }
}

#[test]
fn a_missing_frame_is_named() {
    let d = tmp();
    for k in [0, 1, 3, 4] {
        write_tiny(&d.path().join(format!("frame_{k:04}.exr")), k);
    }
    let e = SequenceSource::open(&opts(d.path(), "frame_%04d.exr"))
        .err()
        .unwrap();
    let IoError::MissingFrame { index, path, .. } = &e else {
        panic!("{e:?}")
    };
    assert_eq!(*index, 2);
    assert_eq!(path, &d.path().join("frame_0002.exr"));
    assert!(e.to_string().contains("frame_0002.exr"), "{e}");

    // The run before the gap, asked for explicitly, is fine.
    let mut src = SequenceSource::open(&SequenceSourceOptions {
        count: Some(2),
        ..opts(d.path(), "frame_%04d.exr")
    })
    .unwrap();
    assert_eq!(all_frames(&mut src).len(), 2);
    // The run after it too: start 3 to the last file.
    let mut src = SequenceSource::open(&SequenceSourceOptions {
        start: Some(3),
        ..opts(d.path(), "frame_%04d.exr")
    })
    .unwrap();
    let frames = all_frames(&mut src);
    assert_eq!(frames.len(), 2);
    assert_eq!(linear(&frames[0]).1[0][0], 3.0 * 100.0);
    assert_eq!(frames[0].index, 0);
    // A count past the last file names the first missing one.
    let e = SequenceSource::open(&SequenceSourceOptions {
        start: Some(3),
        count: Some(3),
        ..opts(d.path(), "frame_%04d.exr")
    })
    .err()
    .unwrap();
    assert!(e.to_string().contains("frame_0005.exr"), "{e}");
    // end, inclusive.
    let src = SequenceSource::open(&SequenceSourceOptions {
        end: Some(1),
        ..opts(d.path(), "frame_%04d.exr")
    })
    .unwrap();
    assert_eq!(src.len(), 2);
    // A start with no file.
    let e = SequenceSource::open(&SequenceSourceOptions {
        start: Some(7),
        ..opts(d.path(), "frame_%04d.exr")
    })
    .err()
    .unwrap();
    assert!(e.to_string().contains("frame_0007.exr"), "{e}");
    // No file at all.
    let e = SequenceSource::open(&opts(d.path(), "other_%04d.exr"))
        .err()
        .unwrap();
    assert!(matches!(e, IoError::NoFrames { .. }), "{e:?}");
    // A folder that does not exist.
    let e = SequenceSource::open(&opts(&d.path().join("nope"), "f_%04d.exr"))
        .err()
        .unwrap();
    assert!(e.to_string().contains("nope"), "{e}");
}

#[test]
fn a_frame_of_another_size_is_an_error() {
    let d = tmp();
    write_tiny(&d.path().join("s0.exr"), 0);
    write_exr(
        &d.path().join("s1.exr"),
        4,
        4,
        &tiny_pixels(1, 4, 4),
        &ExrWriteOptions::default(),
    )
    .unwrap();
    let mut src = SequenceSource::open(&opts(d.path(), "s%d.exr")).unwrap();
    src.next_frame().unwrap();
    let e = src.next_frame().unwrap_err();
    assert!(matches!(e, IoError::SizeChanged { frame: 1, .. }), "{e:?}");
    assert!(e.to_string().contains("s1.exr"), "{e}");
}

mod fuzz {
    use super::*;
    use proptest::prelude::*;

    fn small_exr(compression: ExrCompression) -> Vec<u8> {
        let d = tmp();
        let p = d.path().join("x.exr");
        let o = ExrWriteOptions {
            compression,
            ..Default::default()
        };
        write_exr(&p, 16, 8, &tiny_pixels(3, 16, 8), &o).unwrap();
        std::fs::read(p).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

        #[test]
        fn truncated_or_corrupted_exr_never_panics(
            cut in 0usize..2000,
            flips in proptest::collection::vec((0usize..2000, any::<u8>()), 0..4),
            zip in any::<bool>(),
        ) {
            let mut bytes = small_exr(if zip { ExrCompression::Zip } else { ExrCompression::Piz });
            let n = bytes.len();
            // Flip bytes anywhere after the magic number and version, then cut.
            for (i, v) in flips {
                let i = 8 + i % (n - 8);
                bytes[i] ^= v;
            }
            bytes.truncate(cut.min(n));
            let d = tmp();
            let p = d.path().join("c.exr");
            std::fs::write(&p, &bytes).unwrap();
            if let Err(e) = read_exr(&p) {
                prop_assert!(e.to_string().contains("c.exr"), "{}", e);
            }
        }

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300), magic in any::<bool>()) {
            let mut b = bytes;
            if magic && b.len() >= 8 {
                b[..8].copy_from_slice(&[0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0]);
            }
            let d = tmp();
            let p = d.path().join("r.exr");
            std::fs::write(&p, &b).unwrap();
            prop_assert!(read_exr(&p).is_err());
        }
    }
}

// ---------------------------------------------------------------- patterns

#[test]
fn patterns_and_start_numbers() {
    let d = tmp();
    for k in 1001..1004 {
        write_tiny(&d.path().join(format!("shot.{k}.exr")), k);
    }
    // Decoys: other padding, other names, a temporary file.
    write_tiny(&d.path().join("shot.01000.exr"), 0);
    write_tiny(&d.path().join("shot.1004.exr.tmp"), 0);
    write_tiny(&d.path().join("shot.10x5.exr"), 0);
    for p in [
        "shot.%04d.exr",
        "shot.####.exr",
        "shot.%d.exr",
        "shot.#.exr",
    ] {
        let mut src = SequenceSource::open(&opts(d.path(), p)).unwrap();
        assert_eq!(src.first_number(), 1001, "{p}");
        let frames = all_frames(&mut src);
        let tags: Vec<f32> = frames.iter().map(|f| linear(f).1[0][0] / 100.0).collect();
        assert_eq!(tags, [1001.0, 1002.0, 1003.0], "{p}");
        assert_eq!(
            frames.iter().map(|f| f.index).collect::<Vec<_>>(),
            [0, 1, 2]
        );
        assert_eq!(src.frame_path(2), d.path().join("shot.1003.exr"));
    }
    // A literal percent sign.
    write_tiny(&d.path().join("100%_07.exr"), 7);
    let src = SequenceSource::open(&opts(d.path(), "100%%_%02d.exr")).unwrap();
    assert_eq!((src.first_number(), src.len()), (7, 1));
    // Unpadded numbers across a digit boundary.
    for k in [8, 9, 10, 11] {
        write_tiny(&d.path().join(format!("u{k}.exr")), k);
    }
    let src = SequenceSource::open(&opts(d.path(), "u%d.exr")).unwrap();
    assert_eq!((src.first_number(), src.len()), (8, 4));
    // Bad patterns and file types.
    for (p, what) in [
        ("shot.exr", "placeholder"),
        ("shot.%4d.exr", "%04d"),
        ("shot.%04d.tif", "tif"),
    ] {
        let e = SequenceSource::open(&opts(d.path(), p)).err().unwrap();
        assert!(e.to_string().contains(what), "{p}: {e}");
    }
}

// ------------------------------------------------------------------ timing

fn three_frames(d: &Path) {
    for k in 0..3 {
        write_tiny(&d.join(format!("t{k}.exr")), k);
    }
}

fn with_csv(d: &Path, text: &str) -> Result<SequenceSource, IoError> {
    let csv = d.join("times.csv");
    std::fs::write(&csv, text).unwrap();
    SequenceSource::open(&SequenceSourceOptions {
        fps: None,
        timestamps: Some(csv),
        ..opts(d, "t%d.exr")
    })
}

fn ns(s: &str) -> Timestamp {
    parse_seconds(s).unwrap()
}

#[test]
fn csv_timestamps_exact_with_comments_and_extra_columns() {
    let d = tmp();
    three_frames(d.path());
    let text = "\u{feff}# made by hand\n\nframe,pts_s,note\n0, 0 ,\"first, really\"\n\
                1,0.041708333,x\n# a comment in the middle\n2,1.5e-1\n3,99,not used\n";
    let mut src = with_csv(d.path(), text).unwrap();
    assert_eq!(src.frame_rate(), None);
    let pts: Vec<Timestamp> = all_frames(&mut src).iter().map(|f| f.pts).collect();
    assert_eq!(pts, [ns("0"), ns("0.041708333"), ns("0.15")]);
    assert_eq!(pts[1], Timestamp::new(41_708_333, TimeBase::NANOS));
    // Times may start anywhere, even before 0, with CRLF line ends.
    let mut src = with_csv(d.path(), "pts_s\r\n-1.25\r\n-1\r\n7\r\n").unwrap();
    assert_eq!(all_frames(&mut src)[0].pts.ticks, -1_250_000_000);
}

#[test]
fn csv_errors_have_line_column_and_value() {
    let d = tmp();
    three_frames(d.path());
    let e = with_csv(d.path(), "pts_s,x\n0,a\n0.5,b\nhalf,c\n")
        .err()
        .unwrap();
    let msg = e.to_string();
    assert!(matches!(e, IoError::Timestamps { line: 4, .. }), "{e:?}");
    for part in ["times.csv", "line 4", "column 1", "pts_s", "'half'"] {
        assert!(msg.contains(part), "{part}: {msg}");
    }
    let e = with_csv(d.path(), "time\n0\n1\n2\n").err().unwrap();
    assert!(
        e.to_string().contains("line 1") && e.to_string().contains("pts_s"),
        "{e}"
    );
    let e = with_csv(d.path(), "x,pts_s\n0,0\n1\n2,2\n").err().unwrap();
    assert!(
        e.to_string().contains("line 3") && e.to_string().contains("column 2"),
        "{e}"
    );
    let e = with_csv(d.path(), "pts_s\n0\n\"1\n2\n").err().unwrap();
    assert!(e.to_string().contains("line 3"), "{e}");
    let e = with_csv(d.path(), "# only a comment\n").err().unwrap();
    assert!(e.to_string().contains("header"), "{e}");
    let e = with_csv(d.path(), "pts_s\n0\n,\n").err().unwrap();
    assert!(e.to_string().contains("line 3"), "{e}");
}

#[test]
fn csv_with_fewer_rows_than_frames() {
    let d = tmp();
    three_frames(d.path());
    let e = with_csv(d.path(), "pts_s\n0\n0.04\n").err().unwrap();
    assert!(
        matches!(
            e,
            IoError::TooFewTimestamps {
                rows: 2,
                frames: 3,
                ..
            }
        ),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(msg.contains("times.csv") && msg.contains("t2.exr"), "{msg}");
}

#[test]
fn non_monotonic_timestamps_give_both_frames_and_values() {
    let d = tmp();
    three_frames(d.path());
    let e = with_csv(d.path(), "pts_s\n0\n0.5\n0.25\n").err().unwrap();
    let IoError::NonMonotonic {
        frame,
        prev_frame,
        s,
        prev_s,
        line,
        ..
    } = &e
    else {
        panic!("{e:?}")
    };
    assert_eq!(
        (*frame, *prev_frame, s.as_str(), prev_s.as_str(), *line),
        (2, 1, "0.25", "0.5", Some(4))
    );
    let msg = e.to_string();
    for part in ["frame 2", "0.25", "frame 1", "0.5", "line 4"] {
        assert!(msg.contains(part), "{part}: {msg}");
    }
}

#[test]
fn duplicate_timestamps_rejected_by_default_allowed_by_option() {
    let d = tmp();
    three_frames(d.path());
    let text = "pts_s\n0\n0.5\n0.500000000\n";
    let e = with_csv(d.path(), text).err().unwrap();
    assert!(
        matches!(
            e,
            IoError::DuplicateTimestamp {
                frame: 2,
                prev_frame: 1,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("allow_duplicate_timestamps"), "{e}");
    let csv = d.path().join("times.csv");
    let mut src = SequenceSource::open(&SequenceSourceOptions {
        fps: None,
        timestamps: Some(csv),
        allow_duplicate_timestamps: true,
        ..opts(d.path(), "t%d.exr")
    })
    .unwrap();
    let f = all_frames(&mut src);
    assert_eq!(f[1].pts, f[2].pts);
    // Going backwards stays an error with the option.
    let csv = d.path().join("back.csv");
    std::fs::write(&csv, "pts_s\n0\n0.5\n0.4\n").unwrap();
    let e = SequenceSource::open(&SequenceSourceOptions {
        fps: None,
        timestamps: Some(csv),
        allow_duplicate_timestamps: true,
        ..opts(d.path(), "t%d.exr")
    })
    .err()
    .unwrap();
    assert!(matches!(e, IoError::NonMonotonic { .. }), "{e:?}");
}

#[test]
fn fps_rationals_and_the_exr_attribute() {
    let d = tmp();
    three_frames(d.path());
    let mut src = SequenceSource::open(&SequenceSourceOptions {
        fps: FrameRate::new(24000, 1001),
        ..opts(d.path(), "t%d.exr")
    })
    .unwrap();
    let f = all_frames(&mut src);
    let tb = TimeBase::new(1001, 24000).unwrap();
    assert_eq!(
        f.iter().map(|f| f.pts).collect::<Vec<_>>(),
        (0..3).map(|k| Timestamp::new(k, tb)).collect::<Vec<_>>()
    );
    assert_eq!(f[2].pts.since(&f[0].pts).get(), 2.0 * 1001.0 / 24000.0);

    // No fps option: the framesPerSecond attribute.
    let e = SequenceSource::open(&SequenceSourceOptions {
        fps: None,
        ..opts(d.path(), "t%d.exr")
    })
    .err()
    .unwrap();
    assert!(matches!(e, IoError::Options { field: "fps", .. }), "{e:?}");
    assert!(e.to_string().contains("timestamps"), "{e}");
    let o = ExrWriteOptions {
        frames_per_second: FrameRate::new(25, 1),
        ..Default::default()
    };
    for k in 0..2 {
        write_exr(
            &d.path().join(format!("a{k}.exr")),
            8,
            4,
            &tiny_pixels(k, 8, 4),
            &o,
        )
        .unwrap();
    }
    let mut src = SequenceSource::open(&SequenceSourceOptions {
        fps: None,
        ..opts(d.path(), "a%d.exr")
    })
    .unwrap();
    assert_eq!(src.frame_rate(), FrameRate::new(25, 1));
    let f = all_frames(&mut src);
    assert_eq!(f[1].pts.seconds(), 0.04);
    // An explicit fps wins over the attribute.
    let src = SequenceSource::open(&opts(d.path(), "a%d.exr")).unwrap();
    assert_eq!(src.frame_rate(), FrameRate::new(24, 1));
    // fps and timestamps together are ambiguous.
    let e = SequenceSource::open(&SequenceSourceOptions {
        timestamps: Some(d.path().join("x.csv")),
        ..opts(d.path(), "a%d.exr")
    })
    .err()
    .unwrap();
    assert!(matches!(e, IoError::Options { .. }), "{e:?}");
}

#[test]
fn options_from_yaml() {
    let o: SequenceSourceOptions = serde_saphyr::from_str(
        "pattern: exr/frame_%04d.exr\nstart: 1001\nfps: 24000/1001\nluminance_scale: 250\n",
    )
    .unwrap();
    assert_eq!(o.start, Some(1001));
    assert_eq!(o.fps, FrameRate::new(24000, 1001));
    assert_eq!(o.luminance_scale, Some(250.0));
    assert!(!o.allow_duplicate_timestamps);
    let o: SequenceSourceOptions =
        serde_saphyr::from_str("pattern: f_%d.exr\nfps: 29.97\n").unwrap();
    assert_eq!(o.fps, FrameRate::new(2997, 100), "a decimal is exact");
    let o: SequenceSourceOptions = serde_saphyr::from_str("pattern: f_%d.exr\nfps: 25\n").unwrap();
    assert_eq!(o.fps, FrameRate::new(25, 1));
    let o: SequenceSourceOptions = serde_saphyr::from_str(
        "pattern: f_%d.exr\ntimestamps: t.csv\nallow_duplicate_timestamps: true\n",
    )
    .unwrap();
    assert_eq!(o.timestamps, Some(PathBuf::from("t.csv")));
    let o = o.relative_to(Path::new("/base"));
    assert_eq!(
        (o.pattern.as_str(), o.timestamps.as_deref()),
        ("/base/f_%d.exr", Some(Path::new("/base/t.csv")))
    );
    for bad in [
        "pattern: f_%d.exr\nfsp: 24\n",
        "pattern: f_%d.exr\nfps: -24\n",
        "pattern: f_%d.exr\nfps: 24/0\n",
    ] {
        assert!(
            serde_saphyr::from_str::<SequenceSourceOptions>(bad).is_err(),
            "{bad}"
        );
    }
    let s: ExrSequenceSinkOptions = serde_saphyr::from_str(
        "pattern: out/f_%04d.exr\nvalues: encoded\nencoding: bt1886\nsample_type: float\ncompression: piz\n",
    )
    .unwrap();
    assert_eq!(
        (s.values, s.sample_type, s.compression),
        (ExrValues::Encoded, SampleType::Float, ExrCompression::Piz)
    );
    let s: PngSequenceSinkOptions =
        serde_saphyr::from_str("pattern: out/f_%04d.png\nbits: 16\n").unwrap();
    assert_eq!(s.bits, 16);
    assert!(
        serde_saphyr::from_str::<PngSequenceSinkOptions>("pattern: a_%d.png\nbit: 16\n").is_err()
    );
}

#[test]
fn luminance_scale_radiance_and_options() {
    let d = tmp();
    // Radiance: 179 cd/m² per unit by default.
    let img = image::Rgb32FImage::from_fn(4, 2, |x, _| image::Rgb([1.0 + x as f32, 0.5, 0.25]));
    for k in 0..2 {
        image::DynamicImage::ImageRgb32F(img.clone())
            .save(d.path().join(format!("r{k}.hdr")))
            .unwrap();
    }
    let mut src = SequenceSource::open(&opts(d.path(), "r%d.hdr")).unwrap();
    let f = src.next_frame().unwrap().unwrap();
    let (space, data) = linear(&f);
    assert_eq!(*space, PixelSpace::LinearRgb(Primaries::BT709));
    assert_eq!(data[1], [2.0 * 179.0, 0.5 * 179.0, 0.25 * 179.0]);
    // An explicit scale overrides; whiteLuminance is used when present.
    let o = ExrWriteOptions {
        white_luminance: Some(621.0),
        ..Default::default()
    };
    write_exr(&d.path().join("w0.exr"), 8, 4, &tiny_pixels(1, 8, 4), &o).unwrap();
    let mut src = SequenceSource::open(&opts(d.path(), "w%d.exr")).unwrap();
    assert_eq!(linear(&src.next_frame().unwrap().unwrap()).1[0][0], 621.0);
    let mut src = SequenceSource::open(&SequenceSourceOptions {
        luminance_scale: Some(3.0),
        ..opts(d.path(), "w%d.exr")
    })
    .unwrap();
    assert_eq!(linear(&src.next_frame().unwrap().unwrap()).1[0][0], 3.0);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = SequenceSource::open(&SequenceSourceOptions {
            luminance_scale: Some(bad),
            ..opts(d.path(), "w%d.exr")
        })
        .err()
        .unwrap();
        assert!(
            matches!(
                e,
                IoError::Options {
                    field: "luminance_scale",
                    ..
                }
            ),
            "{e:?}"
        );
    }
}

// -------------------------------------------------------------- writing

#[test]
fn exr_write_read_round_trip_half_and_float() {
    let d = tmp();
    let (w, h) = (37, 11);
    let px: Vec<[f32; 3]> = (0..w * h)
        .map(|i| {
            let t = i as f32 / (w * h) as f32;
            [
                t * 1000.0 + 0.1,
                (t * 7.3).sin() * 0.5 + 0.5,
                1e-4 + t * t * 60000.0,
            ]
        })
        .collect();
    for (sample_type, compression) in [
        (SampleType::Half, ExrCompression::Zip),
        (SampleType::Half, ExrCompression::Piz),
        (SampleType::Half, ExrCompression::None),
        (SampleType::Float, ExrCompression::Zips),
        (SampleType::Float, ExrCompression::Rle),
        (SampleType::Float, ExrCompression::Piz),
    ] {
        let p = d.path().join("rt.exr");
        let o = ExrWriteOptions {
            sample_type,
            compression,
            white_luminance: Some(123.0),
            frames_per_second: FrameRate::new(24000, 1001),
            adopted_neutral: Some(Xy::new(0.3457, 0.3585)),
            ..Default::default()
        };
        write_exr(&p, w, h, &px, &o).unwrap();
        let img = read_exr(&p).unwrap();
        assert_eq!((img.width, img.height), (w, h));
        assert_eq!(
            img.space,
            PixelSpace::LinearRgb(Primaries::BT709),
            "snapped to the standard"
        );
        assert_eq!(img.white_luminance, Some(123.0));
        assert_eq!(img.frames_per_second, Some((24000, 1001)));
        assert!((img.white.unwrap().x - 0.3457).abs() < 1e-6);
        for (a, b) in img.pixels.iter().zip(&px) {
            let expect = match sample_type {
                SampleType::Float => *b,
                SampleType::Half => b.map(|c| half::f16::from_f32(c).to_f32()),
            };
            assert_eq!(*a, expect, "{sample_type:?} {compression:?}");
        }
    }
    // XYZ and another set of primaries.
    let p = d.path().join("xyz.exr");
    write_exr(
        &p,
        w,
        h,
        &px,
        &ExrWriteOptions {
            space: PixelSpace::Xyz,
            sample_type: SampleType::Float,
            ..Default::default()
        },
    )
    .unwrap();
    let img = read_exr(&p).unwrap();
    assert_eq!(img.space, PixelSpace::Xyz);
    assert_eq!(img.pixels, px);
    write_exr(
        &p,
        w,
        h,
        &px,
        &ExrWriteOptions {
            space: PixelSpace::LinearRgb(Primaries::BT2020),
            ..Default::default()
        },
    )
    .unwrap();
    let PixelSpace::LinearRgb(pr) = read_exr(&p).unwrap().space else {
        panic!()
    };
    assert!(pr.approx_eq(&Primaries::BT2020));
    // Beyond the half range is an error, not silent infinity; nothing written.
    let big = vec![[70000.0f32, 1.0, 1.0]; 4];
    let p = d.path().join("big.exr");
    let e = write_exr(&p, 2, 2, &big, &ExrWriteOptions::default()).unwrap_err();
    assert!(
        e.to_string().contains("big.exr") && e.to_string().contains("half"),
        "{e}"
    );
    assert!(!p.exists());
    let e = write_exr(&p, 3, 2, &big, &ExrWriteOptions::default()).unwrap_err();
    assert!(e.to_string().contains("3×2"), "{e}");
    assert_eq!(
        std::fs::read_dir(d.path()).unwrap().count(),
        2,
        "only rt.exr and xyz.exr"
    );
}

fn out_frame(index: u64, pts: Timestamp, w: usize, h: usize, pixels: OutputPixels) -> OutputFrame {
    OutputFrame {
        index,
        pts,
        width: w,
        height: h,
        pixels,
    }
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn exr_sink_display_linear_round_trip_and_timestamps() {
    let d = tmp();
    let (w, h) = (16, 9);
    let lin: Vec<[f32; 3]> = (0..w * h)
        .map(|i| [i as f32 / 144.0, 0.25, 1.0 - i as f32 / 288.0])
        .collect();
    let times = ["0", "0.041708333", "0.5", "10.000000001"];
    let mut opts_ = ExrSequenceSinkOptions::new(pattern(d.path(), "out/f_%04d.exr"));
    opts_.sample_type = SampleType::Float;
    opts_.start = 100;
    opts_.white_luminance = Some(200.0);
    let mut sink: Box<dyn FrameSink> = Box::new(ExrSequenceSink::create(&opts_).unwrap());
    assert_eq!(sink.format(), adaptone::io::OutputFormat::DisplayLinear);
    for (k, t) in times.iter().enumerate() {
        sink.write(out_frame(
            k as u64,
            ns(t),
            w,
            h,
            OutputPixels::Linear(lin.clone()),
        ))
        .unwrap();
    }
    let summary = sink.finish().unwrap();
    let out = d.path().join("out");
    assert_eq!(summary.frames, 4);
    assert_eq!(summary.path, out.join("timestamps.csv"));
    assert_eq!(
        names(&out),
        [
            "f_0100.exr",
            "f_0101.exr",
            "f_0102.exr",
            "f_0103.exr",
            "timestamps.csv"
        ]
    );
    let img = read_exr(&out.join("f_0102.exr")).unwrap();
    assert_eq!(img.pixels, lin);
    assert_eq!(img.white_luminance, Some(200.0));
    assert_eq!(img.space, PixelSpace::LinearRgb(Primaries::BT709));
    assert_eq!(img.frames_per_second, None);
    // The sequence source reads the output back with the same timestamps.
    let mut src = SequenceSource::open(&SequenceSourceOptions {
        timestamps: Some(summary.path.clone()),
        ..SequenceSourceOptions::new(pattern(&out, "f_%04d.exr"))
    })
    .unwrap();
    let back: Vec<Timestamp> = all_frames(&mut src).iter().map(|f| f.pts).collect();
    assert_eq!(back, times.map(ns));
    let csv = std::fs::read_to_string(&summary.path).unwrap();
    assert!(
        csv.starts_with("pts_s,file,pts_ticks,time_base\n0,f_0100.exr,0,1/1000000000\n"),
        "{csv}"
    );
}

#[test]
fn exr_sink_frames_per_second_and_encoded_values() {
    let d = tmp();
    let fps = FrameRate::new(24000, 1001).unwrap();
    let mut o = ExrSequenceSinkOptions::new(pattern(d.path(), "e_%d.exr"));
    o.values = ExrValues::Encoded;
    o.frames_per_second = Some(fps);
    o.sample_type = SampleType::Float;
    let mut sink = Box::new(ExrSequenceSink::create(&o).unwrap());
    assert_eq!(
        sink.format(),
        adaptone::io::OutputFormat::Rgb16(adaptone::model::Encoding::Srgb.into())
    );
    let codes: Vec<[u16; 3]> = vec![[0, 32768, 65535], [1, 2, 3]];
    for k in 0..3 {
        sink.write(out_frame(
            k,
            fps.timestamp(k as i64),
            2,
            1,
            OutputPixels::Rgb16(codes.clone()),
        ))
        .unwrap();
    }
    // Off the grid: the attribute stops, the CSV keeps the truth.
    sink.write(out_frame(
        3,
        fps.timestamp(5),
        2,
        1,
        OutputPixels::Rgb16(codes.clone()),
    ))
    .unwrap();
    // The wrong kind of pixels is an error naming the file.
    let e = sink
        .write(out_frame(
            4,
            fps.timestamp(6),
            2,
            1,
            OutputPixels::Linear(vec![[0.0; 3]; 2]),
        ))
        .unwrap_err();
    assert!(e.to_string().contains("e_4.exr"), "{e}");
    sink.finish().unwrap();
    let img = read_exr(&d.path().join("e_1.exr")).unwrap();
    assert_eq!(img.frames_per_second, Some((24000, 1001)));
    assert_eq!(img.pixels[0], [0.0, 32768.0 / 65535.0, 1.0]);
    assert_eq!(
        read_exr(&d.path().join("e_3.exr"))
            .unwrap()
            .frames_per_second,
        None
    );
    assert!(!d.path().join("e_4.exr").exists());
}

#[test]
fn png_sink_8_and_16_bit_round_trip_bit_exact() {
    let d = tmp();
    let (w, h) = (256usize, 3usize);
    let p8: Vec<[u8; 3]> = (0..w * h)
        .map(|i| [(i % 256) as u8, (255 - i % 256) as u8, (i * 7 % 256) as u8])
        .collect();
    let p16: Vec<[u16; 3]> = (0..w * h)
        .map(|i| {
            [
                (i * 257 % 65536) as u16,
                (i * 65535 / (w * h)) as u16,
                (65535 - i * 131 % 65536) as u16,
            ]
        })
        .collect();
    for bits in [8u32, 16] {
        let mut o = PngSequenceSinkOptions::new(pattern(d.path(), &format!("p{bits}_%03d.png")));
        o.bits = bits;
        let mut sink = Box::new(PngSequenceSink::create(&o).unwrap());
        let pixels = if bits == 8 {
            OutputPixels::Rgb8(p8.clone())
        } else {
            OutputPixels::Rgb16(p16.clone())
        };
        for k in 0..2 {
            sink.write(out_frame(k, ns(&format!("{k}")), w, h, pixels.clone()))
                .unwrap();
        }
        sink.finish().unwrap();
        let img = image::open(d.path().join(format!("p{bits}_001.png"))).unwrap();
        if bits == 8 {
            let back: Vec<[u8; 3]> = img.into_rgb8().pixels().map(|p| p.0).collect();
            assert_eq!(back, p8);
        } else {
            assert_eq!(img.color(), image::ColorType::Rgb16);
            let back: Vec<[u16; 3]> = img.into_rgb16().pixels().map(|p| p.0).collect();
            assert_eq!(back, p16);
        }
    }
    let e = PngSequenceSink::create(&PngSequenceSinkOptions {
        bits: 12,
        ..PngSequenceSinkOptions::new(pattern(d.path(), "x_%d.png"))
    })
    .err()
    .unwrap();
    assert!(matches!(e, IoError::Options { field: "bits", .. }), "{e:?}");
    let e = PngSequenceSink::create(&PngSequenceSinkOptions::new(pattern(d.path(), "x_%d.exr")))
        .err()
        .unwrap();
    assert!(e.to_string().contains(".png"), "{e}");
}

#[test]
fn sinks_never_leave_partial_files_at_final_names() {
    let d = tmp();
    let mut sink = Box::new(
        PngSequenceSink::create(&PngSequenceSinkOptions::new(pattern(
            d.path(),
            "s_%02d.png",
        )))
        .unwrap(),
    );
    let px = || OutputPixels::Rgb8(vec![[1, 2, 3]; 6]);
    sink.write(out_frame(0, ns("0"), 3, 2, px())).unwrap();
    // A failing write (the final name is taken by a folder) leaves no file
    // at that name and no temporary file.
    std::fs::create_dir(d.path().join("s_01.png")).unwrap();
    assert!(sink.write(out_frame(1, ns("0.1"), 3, 2, px())).is_err());
    assert!(d.path().join("s_01.png").is_dir());
    // A size mismatch is refused before anything is written.
    assert!(sink.write(out_frame(2, ns("0.2"), 4, 2, px())).is_err());
    assert!(!d.path().join("s_02.png").exists());
    sink.write(out_frame(3, ns("0.3"), 3, 2, px())).unwrap();
    // A repeated or earlier index would overwrite a frame.
    assert!(sink.write(out_frame(3, ns("0.4"), 3, 2, px())).is_err());
    assert_eq!(names(d.path()), ["s_00.png", "s_01.png", "s_03.png"]);

    // Abort: complete frames stay, the timing goes to a partial CSV, and a
    // finished CSV of an earlier run is removed.
    std::fs::write(d.path().join("timestamps.csv"), "pts_s\n0\n").unwrap();
    let summary = sink.abort().unwrap();
    assert_eq!(summary.frames, 2);
    assert_eq!(summary.path, d.path().join("timestamps.partial.csv"));
    assert_eq!(
        names(d.path()),
        ["s_00.png", "s_01.png", "s_03.png", "timestamps.partial.csv"]
    );
    let csv = std::fs::read_to_string(&summary.path).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(csv.contains("s_03.png"));
    for n in names(d.path()) {
        assert!(!n.starts_with('.'), "temporary file left: {n}");
    }
}

#[test]
fn tiled_luminance_only_and_xyz_files() {
    use exr::prelude::*;
    let d = tmp();
    let (w, h) = (70usize, 45usize);
    let y: Vec<f32> = (0..w * h).map(|i| 0.5 + (i % 13) as f32).collect();
    // Tiled, 32×32 tiles, PIZ, half: a luminance-only (Y) file.
    let layer = Layer::new(
        (w, h),
        LayerAttributes {
            white_luminance: Some(10.0),
            ..LayerAttributes::default()
        },
        Encoding {
            compression: Compression::PIZ,
            blocks: Blocks::Tiles(Vec2(32, 32)),
            line_order: LineOrder::Increasing,
        },
        AnyChannels::sort(SmallVec::from_vec(vec![AnyChannel::new(
            "Y",
            FlatSamples::F16(y.iter().map(|v| f16::from_f32(*v)).collect()),
        )])),
    );
    Image::from_layer(layer)
        .write()
        .to_file(d.path().join("y_0.exr"))
        .unwrap();
    let mut src = SequenceSource::open(&opts(d.path(), "y_%d.exr")).unwrap();
    let f = src.next_frame().unwrap().unwrap();
    let (space, data) = linear(&f);
    assert_eq!(*space, PixelSpace::Xyz);
    let white = adaptone::colour::D65.to_xyz_unit_y();
    for (px, v) in data.iter().zip(&y) {
        assert_eq!(px[1], v * 10.0, "Y × whiteLuminance");
        assert!(
            (px[0] as f64 - white[0] * (*v * 10.0) as f64).abs() < 1e-3,
            "a D65 grey"
        );
    }
}

#[test]
fn a_header_claiming_a_huge_image_is_refused_before_allocating() {
    let d = tmp();
    let p = d.path().join("huge.exr");
    write_tiny(&p, 1);
    let mut bytes = std::fs::read(&p).unwrap();
    // dataWindow box2i: name, type, size 16, then xmin ymin xmax ymax.
    let key = b"dataWindow\0box2i\0";
    let at = bytes.windows(key.len()).position(|w| w == key).unwrap() + key.len() + 4;
    bytes[at + 8..at + 12].copy_from_slice(&400_000i32.to_le_bytes());
    bytes[at + 12..at + 16].copy_from_slice(&300_000i32.to_le_bytes());
    std::fs::write(&p, &bytes).unwrap();
    let e = read_exr(&p).unwrap_err();
    assert!(
        e.to_string().contains("huge.exr") && e.to_string().contains("claims"),
        "{e}"
    );
}

/// `adaptone bench read` reads every frame of a sequence through the
/// pipeline's source and says how many; without `--input`, or with a
/// pattern that matches nothing, it fails with a message naming what is
/// missing.
#[test]
fn bench_read_counts_the_frames_and_names_what_is_missing() {
    let d = tmp();
    for k in 0..3 {
        write_tiny(&d.path().join(format!("f_{k}.exr")), k);
    }
    let bin = env!("CARGO_BIN_EXE_adaptone");
    let run = |args: &[&str]| std::process::Command::new(bin).args(args).output().unwrap();
    let o = run(&["bench", "read", "--input", &pattern(d.path(), "f_%d.exr")]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.starts_with("3 frames, 0.0 Mpx"), "{out}");
    let o = run(&["bench", "read"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--input PATTERN"));
    let o = run(&[
        "bench",
        "read",
        "--input",
        &pattern(d.path(), "none_%d.exr"),
    ]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("none_%d.exr"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The source reads `READ_AHEAD` files ahead on their own threads: frames
/// still come in order with their own files' pixels, through seeks back and
/// forward (which drop the reads in flight), and a bad file among them is
/// reported at its own frame, the frames before it whole and the one after
/// it read.
#[test]
fn read_ahead_keeps_order_through_seeks() {
    use adaptone::io::sequence::READ_AHEAD;
    let d = tmp();
    let n = 4 * READ_AHEAD as u32 + 3;
    for k in 0..n {
        write_tiny(&d.path().join(format!("f_{k:04}.exr")), 10 + k);
    }
    // The file's value, in its units (the source scales relative files to
    // cd/m², 100 per unit).
    let tag = |f: &adaptone::io::Frame| linear(f).1[0][0] / 100.0;
    let mut src = SequenceSource::open(&opts(d.path(), "f_%04d.exr")).unwrap();
    let mut seen = Vec::new();
    for _ in 0..3 {
        let f = src.next_frame().unwrap().unwrap();
        seen.push((f.index, tag(&f)));
    }
    // Back, then forward past the reads in flight.
    src.seek_frame(1, ns("0")).unwrap();
    for _ in 0..2 {
        let f = src.next_frame().unwrap().unwrap();
        seen.push((f.index, tag(&f)));
    }
    let far = 3 + 2 * READ_AHEAD as u64;
    src.seek_frame(far, ns("0")).unwrap();
    while let Some(f) = src.next_frame().unwrap() {
        seen.push((f.index, tag(&f)));
    }
    let mut want: Vec<u64> = vec![0, 1, 2, 1, 2];
    want.extend(far..n as u64);
    assert_eq!(seen.iter().map(|s| s.0).collect::<Vec<_>>(), want);
    for (index, t) in &seen {
        assert_eq!(
            *t,
            10.0 + *index as f32,
            "frame {index} has another file's pixels"
        );
    }
    // A bad file within the read-ahead window of the first frames.
    let mut src = SequenceSource::open(&opts(d.path(), "f_%04d.exr")).unwrap();
    let bad = READ_AHEAD as u64 + 1;
    std::fs::write(
        d.path().join(format!("f_{bad:04}.exr")),
        b"v/1\x01 not an exr",
    )
    .unwrap();
    for k in 0..bad {
        let f = src.next_frame().unwrap().unwrap();
        assert_eq!((f.index, tag(&f)), (k, 10.0 + k as f32));
    }
    let e = src.next_frame().unwrap_err().to_string();
    assert!(e.contains(&format!("f_{bad:04}.exr")), "{e}");
    let f = src.next_frame().unwrap().unwrap();
    assert_eq!((f.index, tag(&f)), (bad + 1, 11.0 + bad as f32));
}

//! Resource limits on hostile input (issue 9 item 3): each limit is a
//! documented constant, refused with an error that names the file and the
//! field, before anything large is allocated. The video shapes are made by
//! the ffmpeg CLI (`scripts/setup.sh --cli` installs it).
//!
//! The row limits of the CSV readers (10⁸ rows) are tested with a small
//! limit in the unit tests of `io::timestamps` and `trace`.

use adaptone::io::FrameSource;
use adaptone::io::exr::{MAX_EXR_PIXELS, read_exr};
use adaptone::io::hdr::{MAX_HDR_PIXELS, read_hdr};
use adaptone::io::png::{MAX_PNG_PIXELS, read_png_rgb8};
use adaptone::io::timestamps::{MAX_CSV_LINE_BYTES, read_timestamps_csv};
use adaptone::io::video::{MAX_VIDEO_DIMENSION, MAX_VIDEO_PIXELS, VideoSource, VideoSourceOptions};
use adaptone::pipeline::config::{self, MAX_PIPELINE_BYTES, MAX_PIPELINE_DEPTH};
use adaptone::trace::Trace;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

const PIPELINE: &str = "input:\n  kind: synthetic\n  scene: tunnel\noutput:\n  kind: \"null\"\n";

// --- pipeline files --------------------------------------------------------

#[test]
fn pipeline_file_over_max_bytes_is_refused() {
    assert_eq!(MAX_PIPELINE_BYTES, 1 << 20);
    // At the limit: parsed as usual.
    let mut text = PIPELINE.to_string();
    text.push('#');
    text.push_str(&"x".repeat(MAX_PIPELINE_BYTES - text.len() - 1));
    text.push('\n');
    assert_eq!(text.len(), MAX_PIPELINE_BYTES);
    config::parse(&text, "big.yaml", Path::new("."), &[]).unwrap();
    // One byte more: refused, by parse and by load (before reading it).
    text.insert(0, '\n');
    let e = config::parse(&text, "big.yaml", Path::new("."), &[]).unwrap_err();
    assert_eq!(e.file, "big.yaml");
    assert!(e.message.contains("MAX_PIPELINE_BYTES"), "{e}");
    let d = tmp();
    let p = d.path().join("big.yaml");
    std::fs::write(&p, &text).unwrap();
    let e = config::load(&p, &[]).unwrap_err();
    assert!(e.message.contains("MAX_PIPELINE_BYTES"), "{e}");
    assert!(e.to_string().contains("big.yaml"), "{e}");
}

#[test]
fn pipeline_nesting_deeper_than_max_is_refused() {
    assert_eq!(MAX_PIPELINE_DEPTH, 64);
    let deep = |n: usize| format!("{PIPELINE}extra: {}{}\n", "[".repeat(n), "]".repeat(n));
    // Within the limit the file gets the schema's error (unknown key).
    let e =
        config::parse(&deep(MAX_PIPELINE_DEPTH - 2), "n.yaml", Path::new("."), &[]).unwrap_err();
    assert!(e.message.contains("extra"), "{e}");
    for n in [MAX_PIPELINE_DEPTH + 1, 10_000, 200_000] {
        let e = config::parse(&deep(n), "deep.yaml", Path::new("."), &[]).unwrap_err();
        assert_eq!(e.file, "deep.yaml");
        assert!(e.line >= 1, "{e}");
        assert!(
            e.message
                .starts_with("the YAML nests deeper than 64 levels"),
            "{e}"
        );
    }
    // Block nesting too.
    let mut block = PIPELINE.to_string();
    for i in 0..(MAX_PIPELINE_DEPTH + 2) {
        block.push_str(&format!("{}k{i}:\n", " ".repeat(i)));
    }
    let e = config::parse(&block, "block.yaml", Path::new("."), &[]).unwrap_err();
    assert!(e.message.contains("MAX_PIPELINE_DEPTH"), "{e}");
    // And in a --set value.
    let set = format!("display.peak={}{}", "[".repeat(10_000), "]".repeat(10_000));
    let e = config::parse(PIPELINE, "set.yaml", Path::new("."), &[set]).unwrap_err();
    assert!(e.message.starts_with("--set display.peak="), "{e}");
    assert!(
        e.message.to_lowercase().contains("depth") || e.message.contains("recursion"),
        "{e}"
    );
}

// --- CSV files ------------------------------------------------------------

#[test]
fn timestamps_line_over_max_is_refused() {
    assert_eq!(MAX_CSV_LINE_BYTES, 64 * 1024);
    let d = tmp();
    let p = d.path().join("ts.csv");
    let ok = format!("pts_s,note\n0,{}\n", "x".repeat(MAX_CSV_LINE_BYTES - 2));
    std::fs::write(&p, &ok).unwrap();
    assert_eq!(read_timestamps_csv(&p).unwrap().len(), 1);
    let long = format!("pts_s,note\n0,a\n1,{}\n", "x".repeat(MAX_CSV_LINE_BYTES));
    std::fs::write(&p, &long).unwrap();
    let e = read_timestamps_csv(&p).unwrap_err().to_string();
    assert!(e.contains("ts.csv: line 3:"), "{e}");
    assert!(e.contains("MAX_CSV_LINE_BYTES"), "{e}");
}

#[test]
fn trace_line_over_max_is_refused() {
    let long = format!("pts_s,kernel\n0,{}\n", "x".repeat(MAX_CSV_LINE_BYTES));
    let e = Trace::parse(&long, Path::new("t.csv"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("t.csv:2:"), "{e}");
    assert!(e.contains("MAX_CSV_LINE_BYTES"), "{e}");
    let header = format!("pts_s,{}\n", "c".repeat(MAX_CSV_LINE_BYTES));
    let e = Trace::parse(&header, Path::new("t.csv"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("t.csv:1:") && e.contains("MAX_CSV_LINE_BYTES"),
        "{e}"
    );
}

// --- images ---------------------------------------------------------------

/// Runs `f`, which must fail fast (no decoding of a huge image).
fn fast<T>(f: impl FnOnce() -> T) -> T {
    let t0 = Instant::now();
    let r = f();
    assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
    r
}

#[test]
fn radiance_header_over_max_pixels_is_refused_before_decoding() {
    assert_eq!(MAX_HDR_PIXELS, MAX_EXR_PIXELS);
    let d = tmp();
    let p = d.path().join("huge.hdr");
    // 2^13 × 2^13 + 1 row: one row over the limit, and no pixel data at all.
    std::fs::write(
        &p,
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 8193 +X 8192\n\x02\x02\x20\x00",
    )
    .unwrap();
    let e = fast(|| read_hdr(&p)).unwrap_err().to_string();
    assert!(e.contains("huge.hdr"), "{e}");
    assert!(
        e.contains("8192×8193") && e.contains("MAX_HDR_PIXELS"),
        "{e}"
    );
}

fn crc32(data: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in data {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

fn png_chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    let mut body = kind.to_vec();
    body.extend_from_slice(data);
    out.extend_from_slice(&body);
    out.extend_from_slice(&crc32(&body).to_be_bytes());
}

#[test]
fn png_header_over_max_pixels_is_refused_before_decoding() {
    assert_eq!(MAX_PNG_PIXELS, MAX_EXR_PIXELS);
    let d = tmp();
    let p = d.path().join("huge.png");
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&9000u32.to_be_bytes());
    ihdr.extend_from_slice(&9000u32.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]); // 8-bit RGB
    png_chunk(&mut png, b"IHDR", &ihdr);
    png_chunk(&mut png, b"IDAT", &[]);
    png_chunk(&mut png, b"IEND", &[]);
    std::fs::write(&p, &png).unwrap();
    let e = fast(|| read_png_rgb8(&p)).unwrap_err().to_string();
    assert!(e.contains("huge.png"), "{e}");
    assert!(
        e.contains("9000×9000") && e.contains("MAX_PNG_PIXELS"),
        "{e}"
    );
}

fn write_exr_channels(
    path: &Path,
    channels: Vec<exr::prelude::AnyChannel<exr::prelude::FlatSamples>>,
) {
    use exr::prelude::*;
    let img = Image::from_channels((4, 4), AnyChannels::sort(channels.into()));
    img.write().to_file(path).unwrap();
}

#[test]
fn exr_without_colour_channels_is_refused() {
    use exr::prelude::*;
    let d = tmp();
    let p = d.path().join("depth.exr");
    write_exr_channels(
        &p,
        vec![AnyChannel::new("Z", FlatSamples::F32(vec![1.0; 16]))],
    );
    let e = read_exr(&p).unwrap_err().to_string();
    assert!(
        e.contains("depth.exr") && e.contains("channel set 'Z'"),
        "{e}"
    );
    // Only non-colour channels with a layer prefix.
    write_exr_channels(
        &p,
        vec![
            AnyChannel::new("depth.A", FlatSamples::F16(vec![f16::ONE; 16])),
            AnyChannel::new("id", FlatSamples::F32(vec![0.0; 16])),
        ],
    );
    let e = read_exr(&p).unwrap_err().to_string();
    assert!(e.contains("depth.exr") && e.contains("channel set"), "{e}");
}

#[test]
fn exr_with_uint_colour_channels_is_refused() {
    use exr::prelude::*;
    let d = tmp();
    let p = d.path().join("ids.exr");
    write_exr_channels(
        &p,
        ["R", "G", "B"]
            .iter()
            .map(|n| AnyChannel::new(*n, FlatSamples::U32(vec![7; 16])))
            .collect(),
    );
    let e = read_exr(&p).unwrap_err().to_string();
    assert!(e.contains("ids.exr"), "{e}");
    assert!(
        e.contains("sample type of channel") && e.contains("(uint)"),
        "{e}"
    );
    // A uint channel beside float RGB (an ID pass) does not matter.
    write_exr_channels(
        &p,
        vec![
            AnyChannel::new("R", FlatSamples::F32(vec![1.0; 16])),
            AnyChannel::new("G", FlatSamples::F32(vec![1.0; 16])),
            AnyChannel::new("B", FlatSamples::F32(vec![1.0; 16])),
            AnyChannel::new("id", FlatSamples::U32(vec![3; 16])),
        ],
    );
    assert_eq!(read_exr(&p).unwrap().pixels.len(), 16);
}

// --- video ----------------------------------------------------------------

fn ffmpeg(args: &[&str]) {
    let out = Command::new("ffmpeg")
        .args(["-v", "error", "-y"])
        .args(args)
        .output()
        .expect("ffmpeg is not installed: run scripts/setup.sh --cli");
    assert!(
        out.status.success(),
        "ffmpeg {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn opts() -> VideoSourceOptions {
    VideoSourceOptions {
        threads: 1,
        ..Default::default()
    }
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn video_wider_than_max_dimension_is_refused_before_decoding() {
    assert_eq!(MAX_VIDEO_DIMENSION, 16384);
    assert_eq!(MAX_VIDEO_PIXELS, 1 << 26);
    let d = tmp();
    let p = d.path().join("wide.mkv");
    let src = format!("color=s={}x16:d=0.1:r=10", MAX_VIDEO_DIMENSION + 16);
    ffmpeg(&[
        "-f",
        "lavfi",
        "-i",
        &src,
        "-pix_fmt",
        "gray",
        "-c:v",
        "ffv1",
        path_str(&p),
    ]);
    let e = VideoSource::open(&p, &opts()).err().unwrap().to_string();
    assert!(e.contains("wide.mkv") && e.contains("width/height"), "{e}");
    assert!(
        e.contains("16400×16") && e.contains("MAX_VIDEO_DIMENSION"),
        "{e}"
    );
}

/// Reads `path` to its end and returns the number of frames and the error.
fn read_to_error(path: &Path, opts: &VideoSourceOptions) -> (u64, String) {
    let mut src = VideoSource::open(path, opts).unwrap();
    let mut frames = 0u64;
    loop {
        match src.next_frame() {
            Ok(Some(f)) => {
                assert_eq!((f.width, f.height), (64, 36));
                frames += 1;
            }
            Ok(None) => panic!(
                "the 32×18 half of {} was read as if nothing changed",
                path.display()
            ),
            Err(e) => return (frames, e.to_string()),
        }
    }
}

#[test]
fn video_whose_size_changes_mid_stream_is_an_error() {
    let d = tmp();
    let (a, b) = (d.path().join("a.ts"), d.path().join("b.ts"));
    ffmpeg(&[
        "-f",
        "lavfi",
        "-i",
        "testsrc2=s=64x36:d=0.5",
        "-f",
        "mpegts",
        path_str(&a),
    ]);
    ffmpeg(&[
        "-f",
        "lavfi",
        "-i",
        "testsrc2=s=32x18:d=0.5",
        "-f",
        "mpegts",
        path_str(&b),
    ]);
    let changed = |frames: u64, e: &str, name: &str| {
        assert!(frames > 0);
        assert!(e.contains(name), "{e}");
        assert!(e.contains(&format!("frame {frames}:")), "{e}");
        assert!(
            e.contains("64×36") && e.contains("32×18") && e.contains("mid-stream"),
            "{e}"
        );
    };
    // Remuxed into one stream by the concat demuxer: the size change is
    // the first thing wrong.
    let list = d.path().join("list.txt");
    std::fs::write(
        &list,
        format!("file '{}'\nfile '{}'\n", path_str(&a), path_str(&b)),
    )
    .unwrap();
    let joined = d.path().join("joined.ts");
    ffmpeg(&[
        "-f",
        "concat",
        "-safe",
        "0",
        "-i",
        path_str(&list),
        "-c",
        "copy",
        "-f",
        "mpegts",
        path_str(&joined),
    ]);
    let (frames, e) = read_to_error(&joined, &opts());
    changed(frames, &e, "joined.ts");
    // The two files one after the other (`cat a.ts b.ts`): the container
    // marks the seam damaged, which policy `fail` reports; with `skip` the
    // reader goes on and the size change stops it.
    let ab = d.path().join("ab.ts");
    let mut bytes = std::fs::read(&a).unwrap();
    bytes.extend(std::fs::read(&b).unwrap());
    std::fs::write(&ab, bytes).unwrap();
    let (_, e) = read_to_error(&ab, &opts());
    assert!(e.contains("ab.ts") && e.contains("damaged"), "{e}");
    let skip = VideoSourceOptions {
        on_error: adaptone::io::video::ErrorPolicy::Skip,
        ..opts()
    };
    let (frames, e) = read_to_error(&ab, &skip);
    changed(frames, &e, "ab.ts");
}

#[test]
fn video_with_zero_frames_is_refused() {
    let d = tmp();
    // Only an audio stream.
    let audio = d.path().join("audio.mkv");
    ffmpeg(&[
        "-f",
        "lavfi",
        "-i",
        "sine=d=0.5",
        "-c:a",
        "flac",
        path_str(&audio),
    ]);
    let e = VideoSource::open(&audio, &opts())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("audio.mkv") && e.contains("no video stream"),
        "{e}"
    );
    // A video track without a single packet (the bitstream filter drops them all).
    let empty = d.path().join("empty-video.mkv");
    ffmpeg(&[
        "-f",
        "lavfi",
        "-i",
        "testsrc2=s=64x36:d=0.5",
        "-f",
        "lavfi",
        "-i",
        "sine=d=0.5",
        "-map",
        "0:v",
        "-map",
        "1:a",
        "-c:v",
        "ffv1",
        "-c:a",
        "flac",
        "-bsf:v",
        "noise=drop=1",
        path_str(&empty),
    ]);
    let e = VideoSource::open(&empty, &opts())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("empty-video.mkv") && e.contains("frame 0"),
        "{e}"
    );
}

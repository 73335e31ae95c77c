//! OpenEXR files as real-world writers make them, generated here (nothing is
//! read from outside the repository): ACES AP0 and XYZ-convention
//! chromaticities, a lone channel, multi-part and multi-view files, and
//! luminance/chroma files with 2×2-subsampled chroma, which the `exr` crate
//! cannot write: those are assembled byte by byte below, in the layout of
//! the OpenEXR file format (compressed with the crate's own codecs).

use adaptone::colour::{Primaries, Xy, mat3_vec};
use adaptone::io::exr::{ExrSelect, read_exr, read_exr_with};
use adaptone::io::exr_write::{ExrWriteOptions, write_exr};
use adaptone::io::sequence::{SequenceSource, SequenceSourceOptions};
use adaptone::io::{FrameSource, IoError, PixelSpace};
use exr::meta::BlockDescription;
use exr::meta::attribute::ChannelList;
use exr::meta::header::Header;
use exr::prelude::*;
use std::path::Path;

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn half(v: f32) -> f32 {
    f16::from_f32(v).to_f32()
}

/// A pattern with a different value in every pixel and channel, exact in half.
fn pattern(w: usize, h: usize, tag: f32) -> Vec<[f32; 3]> {
    (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            [tag + 0.25 * x, 1.0 + 0.5 * y, tag * 0.125 + x * y / 64.0].map(half)
        })
        .collect()
}

fn select(part: Option<&str>, view: Option<&str>) -> ExrSelect {
    ExrSelect {
        part: part.map(str::to_string),
        view: view.map(str::to_string),
    }
}

// ------------------------------------------------------- chromaticities

/// ACES2065-1 files (AP0: blue y < 0, green y = 1) were refused as "not a
/// valid chromaticity"; they read as AP0, with the published matrix.
#[test]
fn aces_ap0_file_reads_with_the_st_2065_1_matrix() {
    let d = tmp();
    let p = d.path().join("aces.exr");
    let px = pattern(12, 6, 0.5);
    let o = ExrWriteOptions {
        space: PixelSpace::LinearRgb(Primaries::ACES_AP0),
        ..Default::default()
    };
    write_exr(&p, 12, 6, &px, &o).unwrap();
    let img = read_exr(&p).unwrap();
    assert_eq!(img.space, PixelSpace::LinearRgb(Primaries::ACES_AP0));
    assert_eq!(img.pixels, px);
    // The scene white is ACES white (≈ D60), not D65.
    assert_eq!(img.white, Some(Xy::new(0.32168, 0.33767)));
    let st_2065_1 = [
        [0.9525523959, 0.0000000000, 0.0000936786],
        [0.3439664498, 0.7281660966, -0.0721325464],
        [0.0000000000, 0.0000000000, 1.0088251844],
    ];
    let m = img.space.to_xyz();
    for i in 0..3 {
        for j in 0..3 {
            assert!((m[i][j] - st_2065_1[i][j]).abs() < 1e-9, "{m:?}");
        }
    }
    // And it tone-maps: the still command accepts it.
    let out = d.path().join("aces.png");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .args(["still".as_ref(), p.as_os_str(), out.as_os_str()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(image::open(&out).is_ok());
}

/// The EXR convention for XYZ pixels (red (1,0), green (0,1), blue (0,0))
/// reads as XYZ, and its white (⅓, ⅓) is not taken as the scene's.
#[test]
fn xyz_convention_file_reads_as_xyz() {
    let d = tmp();
    let p = d.path().join("xyz.exr");
    let px = pattern(8, 4, 2.0);
    let o = ExrWriteOptions {
        space: PixelSpace::LinearRgb(Primaries::XYZ),
        ..Default::default()
    };
    write_exr(&p, 8, 4, &px, &o).unwrap();
    let img = read_exr(&p).unwrap();
    assert_eq!(img.space, PixelSpace::Xyz);
    assert_eq!(img.pixels, px);
    assert_eq!(img.white, None);
}

// ------------------------------------------------------ channels, parts

fn channel(name: &str, v: Vec<f32>) -> AnyChannel<FlatSamples> {
    AnyChannel::new(name, FlatSamples::F32(v))
}

fn write_layers(path: &Path, layers: Vec<Layer<AnyChannels<FlatSamples>>>) {
    Image::from_layers(
        ImageAttributes::new(IntegerBounds::from_dimensions(layers[0].size)),
        layers,
    )
    .write()
    .to_file(path)
    .unwrap();
}

fn layer(
    name: Option<&str>,
    view: Option<&str>,
    (w, h): (usize, usize),
    channels: Vec<AnyChannel<FlatSamples>>,
) -> Layer<AnyChannels<FlatSamples>> {
    let mut attrs = match name {
        Some(n) => LayerAttributes::named(n),
        None => LayerAttributes::default(),
    };
    attrs.view_name = view.map(Text::from);
    Layer::new(
        (w, h),
        attrs,
        Encoding::FAST_LOSSLESS,
        AnyChannels::sort(channels.into()),
    )
}

fn rgb_channels(prefix: &str, px: &[[f32; 3]]) -> Vec<AnyChannel<FlatSamples>> {
    ["R", "G", "B"]
        .iter()
        .enumerate()
        .map(|(k, n)| channel(&format!("{prefix}{n}"), px.iter().map(|p| p[k]).collect()))
        .collect()
}

/// WideFloatRange.exr has one channel, G: it exited 2; now it is luminance,
/// with a note saying so.
#[test]
fn a_lone_channel_is_luminance() {
    let d = tmp();
    let p = d.path().join("g.exr");
    let v: Vec<f32> = (0..20).map(|i| (i as f32 - 5.0) * 1e30).collect();
    write_layers(
        &p,
        vec![layer(None, None, (5, 4), vec![channel("G", v.clone())])],
    );
    let img = read_exr(&p).unwrap();
    assert_eq!(img.space, PixelSpace::Xyz);
    let w = adaptone::colour::D65.to_xyz_unit_y();
    for (px, v) in img.pixels.iter().zip(&v) {
        assert_eq!(px[1], *v);
        assert_eq!(px[0], w[0] as f32 * v);
    }
    assert_eq!(img.selection, None);
    assert!(
        img.notes
            .iter()
            .any(|n| n.contains("'G' is the only channel")),
        "{:?}",
        img.notes
    );
    // A sequence of such frames says it once, in its notes.
    std::fs::rename(&p, d.path().join("g_1.exr")).unwrap();
    let src = SequenceSource::open(&SequenceSourceOptions {
        fps: adaptone::io::timestamps::FrameRate::new(24, 1),
        ..SequenceSourceOptions::new(d.path().join("g_%d.exr").to_string_lossy())
    })
    .unwrap();
    assert!(
        src.info().notes.iter().any(|n| n.contains("only channel")),
        "{:?}",
        src.info().notes
    );
}

fn two_part_file(path: &Path) -> (Vec<[f32; 3]>, Vec<[f32; 3]>) {
    let (w, h) = (6, 5);
    let left = pattern(w, h, 1.0);
    let right = pattern(w, h, 3.0);
    let depth: Vec<f32> = (0..w * h).map(|i| i as f32).collect();
    write_layers(
        path,
        vec![
            layer(
                Some("depth"),
                Some("left"),
                (w, h),
                vec![channel("Z", depth)],
            ),
            layer(
                Some("rgb.right"),
                Some("right"),
                (w, h),
                rgb_channels("", &right),
            ),
            layer(
                Some("rgb.left"),
                Some("left"),
                (w, h),
                rgb_channels("", &left),
            ),
        ],
    );
    (left, right)
}

#[test]
fn multi_part_files_read_the_part_asked_for() {
    let d = tmp();
    let p = d.path().join("parts.exr");
    let (left, right) = two_part_file(&p);
    // Automatic: the first part with colours (not the depth part), reported.
    let img = read_exr(&p).unwrap();
    assert_eq!(img.pixels, right);
    assert_eq!(
        img.selection.as_deref(),
        Some("part 1 'rgb.right' (view 'right') of 3")
    );
    for (s, want) in [
        (select(Some("rgb.left"), None), &left),
        (select(Some("2"), None), &left),
        (select(Some("1"), None), &right),
        (select(None, Some("left")), &left),
        (select(Some("rgb.left"), Some("left")), &left),
    ] {
        let img = read_exr_with(&p, &s).unwrap();
        assert_eq!(&img.pixels, want, "{s:?}");
        if s.part.is_some() {
            assert_eq!(img.selection, None, "{s:?}");
        }
    }
    // The depth part, asked for, is a lone channel: luminance.
    let img = read_exr_with(&p, &select(Some("depth"), None)).unwrap();
    assert_eq!(img.pixels[7][1], 7.0);
    // Wrong names say what there is, and name the file.
    let e = read_exr_with(&p, &select(Some("beauty"), None)).unwrap_err();
    assert!(matches!(e, IoError::Select { field: "part", .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("parts.exr") && msg.contains("0 'depth', 1 'rgb.right', 2 'rgb.left'"),
        "{msg}"
    );
    let e = read_exr_with(&p, &select(None, Some("middle"))).unwrap_err();
    assert!(e.to_string().contains("views: left, right"), "{e}");
    let e = read_exr_with(&p, &select(Some("rgb.left"), Some("right"))).unwrap_err();
    assert!(e.to_string().contains("is view 'left', not 'right'"), "{e}");
}

/// A sequence reads the part given in its options, from every frame.
#[test]
fn sequences_take_part_and_view() {
    let d = tmp();
    let mut expect = Vec::new();
    for k in 1..=2 {
        expect.push(two_part_file(&d.path().join(format!("s_{k}.exr"))));
    }
    let opts = SequenceSourceOptions {
        fps: adaptone::io::timestamps::FrameRate::new(24, 1),
        ..SequenceSourceOptions::new(d.path().join("s_%d.exr").to_string_lossy())
    };
    let frames = |o: &SequenceSourceOptions| {
        let mut src = SequenceSource::open(o).unwrap();
        let notes = src.info().notes.clone();
        let mut v = Vec::new();
        while let Some(f) = src.next_frame().unwrap() {
            let adaptone::io::FramePixels::Linear { data, .. } = f.pixels else {
                panic!()
            };
            v.push(data);
        }
        (v, notes)
    };
    let scale =
        |px: &[[f32; 3]]| -> Vec<[f32; 3]> { px.iter().map(|p| p.map(|c| c * 100.0)).collect() };
    let (v, notes) = frames(&opts);
    assert_eq!(v[1], scale(&expect[1].1));
    assert!(
        notes
            .iter()
            .any(|n| n.contains("part 1 'rgb.right' (view 'right') of 3")
                && n.contains("choose with input.part / input.view")),
        "{notes:?}"
    );
    let (v, notes) = frames(&SequenceSourceOptions {
        view: Some("left".into()),
        ..opts.clone()
    });
    assert_eq!(v[0], scale(&expect[0].0));
    // The view narrows the parts to two; the first with colours is read.
    assert!(
        notes
            .iter()
            .any(|n| n.contains("part 2 'rgb.left' (view 'left') of 3")),
        "{notes:?}"
    );
    let (v, notes) = frames(&SequenceSourceOptions {
        part: Some("rgb.left".into()),
        ..opts.clone()
    });
    assert_eq!(v[1], scale(&expect[1].0));
    assert!(
        !notes.iter().any(|n| n.contains("choose with")),
        "{notes:?}"
    );
    let e = SequenceSource::open(&SequenceSourceOptions {
        part: Some("nope".into()),
        ..opts
    })
    .err()
    .unwrap();
    assert!(e.to_string().contains("no part 'nope'"), "{e}");
}

/// One part holding several views as channel prefixes, with the default
/// view (the first of `multiView`) unprefixed.
#[test]
fn multi_view_channels_are_chosen_by_view() {
    let d = tmp();
    let p = d.path().join("stereo.exr");
    let (w, h) = (4, 3);
    let (left, right) = (pattern(w, h, 5.0), pattern(w, h, 7.0));
    let mut channels = rgb_channels("", &left);
    channels.extend(rgb_channels("right.", &right));
    let mut l = layer(None, None, (w, h), channels);
    l.attributes.multi_view_names = Some(vec![Text::from("left"), Text::from("right")]);
    write_layers(&p, vec![l]);
    let img = read_exr(&p).unwrap();
    assert_eq!(img.pixels, left);
    assert_eq!(
        img.selection.as_deref(),
        Some("view 'left' of 2 (left, right)")
    );
    let img = read_exr_with(&p, &select(None, Some("right"))).unwrap();
    assert_eq!((img.pixels, img.selection), (right, None));
    assert_eq!(
        read_exr_with(&p, &select(None, Some("left")))
            .unwrap()
            .pixels,
        left
    );
    let e = read_exr_with(&p, &select(None, Some("centre"))).unwrap_err();
    assert!(
        e.to_string()
            .contains("no view 'centre' (views: left, right)"),
        "{e}"
    );
}

// ------------------------------------------------ luminance/chroma files

/// A Y, RY, BY file as OpenEXR's RgbaOutputFile writes it (RY, BY with x
/// and y sampling 2), assembled by hand: the header attributes, the offset
/// table, then one chunk per block. Blocks are compressed with the `exr`
/// crate's codecs (told the true size of a subsampled block; B44 one channel
/// at a time, as its codec sizes subsampled channels wrongly).
struct Yc {
    x0: i32,
    y0: i32,
    w: usize,
    h: usize,
    /// Full resolution.
    y: Vec<f32>,
    /// Half resolution both ways.
    ry: Vec<f32>,
    by: Vec<f32>,
}

fn attr(out: &mut Vec<u8>, name: &str, ty: &str, value: &[u8]) {
    out.extend(name.as_bytes());
    out.push(0);
    out.extend(ty.as_bytes());
    out.push(0);
    out.extend((value.len() as i32).to_le_bytes());
    out.extend(value);
}

fn i32s(v: &[i32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

impl Yc {
    /// The channels in file order (sorted by name): BY, RY, Y.
    fn planes(&self) -> [(&str, &[f32], usize); 3] {
        [("BY", &self.by, 2), ("RY", &self.ry, 2), ("Y", &self.y, 1)]
    }

    fn write(&self, path: &Path, compression: Compression, chromaticities: Option<[f32; 8]>) {
        let lpb = compression.scan_lines_per_block();
        let code: u8 = match compression {
            Compression::Uncompressed => 0,
            Compression::RLE => 1,
            Compression::ZIP1 => 2,
            Compression::ZIP16 => 3,
            Compression::PIZ => 4,
            Compression::B44 => 6,
            Compression::B44A => 7,
            _ => unimplemented!(),
        };
        let mut f = vec![0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0];
        let mut chlist = Vec::new();
        for (name, _, s) in self.planes() {
            chlist.extend(name.as_bytes());
            chlist.push(0);
            chlist.extend(1i32.to_le_bytes()); // HALF
            chlist.extend([0, 0, 0, 0]); // pLinear, reserved
            chlist.extend(i32s(&[s as i32, s as i32]));
        }
        chlist.push(0);
        attr(&mut f, "channels", "chlist", &chlist);
        attr(&mut f, "compression", "compression", &[code]);
        let window = i32s(&[
            self.x0,
            self.y0,
            self.x0 + self.w as i32 - 1,
            self.y0 + self.h as i32 - 1,
        ]);
        attr(&mut f, "dataWindow", "box2i", &window);
        attr(&mut f, "displayWindow", "box2i", &window);
        attr(&mut f, "lineOrder", "lineOrder", &[0]);
        attr(&mut f, "pixelAspectRatio", "float", &f32s(&[1.0]));
        attr(&mut f, "screenWindowCenter", "v2f", &f32s(&[0.0, 0.0]));
        attr(&mut f, "screenWindowWidth", "float", &f32s(&[1.0]));
        if let Some(c) = chromaticities {
            attr(&mut f, "chromaticities", "chromaticities", &f32s(&c));
        }
        f.push(0);
        let blocks = self.h.div_ceil(lpb);
        let table = f.len();
        f.resize(table + 8 * blocks, 0);
        // The codecs' view of the part: the crate's header with the real
        // channel sampling (only its layout fields are used).
        let channels: SmallVec<[ChannelDescription; 5]> = self
            .planes()
            .iter()
            .map(|(n, _, s)| ChannelDescription {
                sampling: Vec2(*s, *s),
                // pLinear 0, as in the channel list written above.
                ..ChannelDescription::new(*n, SampleType::F16, false)
            })
            .collect();
        let mut header = Header::new(Text::from("yc"), (self.w, self.h), channels.clone());
        header.blocks = BlockDescription::ScanLines;
        header.compression = compression;
        for b in 0..blocks {
            let y = self.y0 + (b * lpb) as i32;
            let lines = lpb.min(self.h - b * lpb);
            let data = self.block(&header, &channels, y, lines);
            let at = f.len() as u64;
            f[table + 8 * b..table + 8 * b + 8].copy_from_slice(&at.to_le_bytes());
            f.extend(y.to_le_bytes());
            f.extend((data.len() as i32).to_le_bytes());
            f.extend(data);
        }
        std::fs::write(path, f).unwrap();
    }

    /// The rows of channel `k` sampled within `y .. y + lines`, as halves.
    fn rows(&self, k: usize, y: i32, lines: usize) -> Vec<Vec<u16>> {
        let (_, data, s) = self.planes()[k];
        let width = self.w / s;
        (y..y + lines as i32)
            .filter(|r| r.rem_euclid(s as i32) == 0)
            .map(|r| {
                let row = (r - self.y0) as usize / s;
                data[row * width..(row + 1) * width]
                    .iter()
                    .map(|v| f16::from_f32(*v).to_bits())
                    .collect()
            })
            .collect()
    }

    fn block(
        &self,
        header: &Header,
        channels: &SmallVec<[ChannelDescription; 5]>,
        y: i32,
        lines: usize,
    ) -> Vec<u8> {
        let c = header.compression;
        let rows: Vec<Vec<Vec<u16>>> = (0..3).map(|k| self.rows(k, y, lines)).collect();
        // Uncompressed layout: row by row, each channel sampled on it.
        let mut raw = Vec::new();
        let mut next = [0usize; 3];
        for r in y..y + lines as i32 {
            for k in 0..3 {
                let s = self.planes()[k].2 as i32;
                if r.rem_euclid(s) == 0 {
                    raw.extend(rows[k][next[k]].iter().flat_map(|v| v.to_ne_bytes()));
                    next[k] += 1;
                }
            }
        }
        if c == Compression::Uncompressed {
            return raw;
        }
        if matches!(c, Compression::B44 | Compression::B44A) {
            let mut out = Vec::new();
            for k in 0..3 {
                let ny = rows[k].len();
                let nx = self.w / self.planes()[k].2;
                let one = ChannelDescription {
                    sampling: Vec2(1, 1),
                    ..channels[k].clone()
                };
                let mut single = header.clone();
                single.channels = ChannelList::new(std::iter::once(one).collect());
                let bytes: Vec<u8> = rows[k]
                    .iter()
                    .flatten()
                    .flat_map(|v| v.to_ne_bytes())
                    .collect();
                let z = c
                    .compress_image_section_to_le(
                        &single,
                        bytes,
                        IntegerBounds::from_dimensions((nx, ny)),
                    )
                    .unwrap();
                assert!(z.len() < nx * ny * 2, "B44 did not compress channel {k}");
                out.extend(z);
            }
            return out;
        }
        let mut fake = header.clone();
        fake.channels.bytes_per_pixel = raw.len() / (self.w * lines);
        assert_eq!(fake.channels.bytes_per_pixel * self.w * lines, raw.len());
        c.compress_image_section_to_le(
            &fake,
            raw,
            IntegerBounds::new((self.x0, y), (self.w, lines)),
        )
        .unwrap()
    }
}

/// Values constant over 4×4 blocks of each channel's own samples (so that
/// B44 stores them exactly), different from block to block, exact in half.
fn yc_pattern(x0: i32, y0: i32, w: usize, h: usize) -> Yc {
    let y = (0..w * h)
        .map(|i| half(0.5 + ((i % w) / 4) as f32 * 0.25 + ((i / w) / 4) as f32 * 0.125))
        .collect();
    let (cw, ch) = (w / 2, h / 2);
    let c = |sign: f32| -> Vec<f32> {
        (0..cw * ch)
            .map(|i| {
                half(sign * (0.05 + ((i % cw) / 4) as f32 * 0.02 - ((i / cw) / 4) as f32 * 0.01))
            })
            .collect()
    };
    Yc {
        x0,
        y0,
        w,
        h,
        y,
        ry: c(1.0),
        by: c(-1.0),
    }
}

/// BT.709 luminance weights (no chromaticities attribute).
const YW: [f32; 3] = [0.212639, 0.7151687, 0.0721923];

#[test]
fn luminance_chroma_files_are_reconstructed() {
    let d = tmp();
    // 70 rows: blocks of 32 with a short last one; an even, negative origin.
    let yc = yc_pattern(2, -4, 40, 70);
    let mut first: Option<Vec<[f32; 3]>> = None;
    for c in [
        Compression::Uncompressed,
        Compression::RLE,
        Compression::ZIP1,
        Compression::ZIP16,
        Compression::PIZ,
        Compression::B44,
        Compression::B44A,
    ] {
        let p = d.path().join(format!("yc_{c:?}.exr"));
        yc.write(&p, c, None);
        let img = read_exr(&p).unwrap_or_else(|e| panic!("{c:?}: {e}"));
        assert_eq!((img.width, img.height), (40, 70), "{c:?}");
        assert_eq!(img.space, PixelSpace::LinearRgb(Primaries::BT709));
        for (i, px) in img.pixels.iter().enumerate() {
            let (x, y) = (i % 40, i / 40);
            // Luminance is kept exactly (G is solved from it).
            let lum = YW[0] * px[0] + YW[1] * px[1] + YW[2] * px[2];
            assert!(
                (lum - yc.y[i]).abs() < 2e-6 * yc.y[i],
                "{c:?} ({x},{y}): {lum} vs {}",
                yc.y[i]
            );
            // Where chroma is sampled, R and B are (RY + 1)·Y and (BY + 1)·Y.
            if x % 2 == 0 && y % 2 == 0 {
                let j = (y / 2) * 20 + x / 2;
                let r = (yc.ry[j] + 1.0) * yc.y[i];
                let b = (yc.by[j] + 1.0) * yc.y[i];
                assert!(
                    (px[0] - r).abs() < 1e-6 && (px[2] - b).abs() < 1e-6,
                    "{c:?} ({x},{y}): {px:?} vs {r} {b}"
                );
            }
        }
        // Every codec gives the same pixels (B44 is exact on flat blocks).
        match &first {
            None => first = Some(img.pixels),
            Some(f) => assert_eq!(&img.pixels, f, "{c:?}"),
        }
    }
    // The chroma is interpolated, not repeated: an odd column lies between
    // its even neighbours where the chroma changes (x = 7, between 6 and 8,
    // the chroma samples 3 and 4 of different 4×4 blocks).
    let px = &first.unwrap();
    let (a, m, b) = (px[6][0] / yc.y[6], px[7][0] / yc.y[7], px[8][0] / yc.y[8]);
    assert!(a.min(b) < m && m < a.max(b), "{a} {m} {b}");
}

/// XYZ_YC.exr: luminance/chroma of XYZ-convention "RGB": Y is CIE Y, and the
/// result is XYZ.
#[test]
fn luminance_chroma_of_xyz_primaries() {
    let d = tmp();
    let yc = Yc {
        x0: 0,
        y0: 0,
        w: 4,
        h: 2,
        y: vec![2.0; 8],
        ry: vec![0.5, 0.5],
        by: vec![-0.25, -0.25],
    };
    let p = d.path().join("xyz_yc.exr");
    let xyz = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0 / 3.0, 1.0 / 3.0];
    yc.write(&p, Compression::ZIP1, Some(xyz));
    let img = read_exr(&p).unwrap();
    assert_eq!(img.space, PixelSpace::Xyz);
    assert_eq!(img.white, None);
    for px in &img.pixels {
        // (The filter's taps, to OpenEXR's six digits, sum to 1.000002.)
        assert!(
            (px[0] - 3.0).abs() < 1e-5 && px[1] == 2.0 && (px[2] - 1.5).abs() < 1e-5,
            "{px:?}"
        );
    }
}

/// Luminance/chroma needs G back from Y: primaries whose green adds no
/// luminance (here X, Z, Y as "R, G, B") cannot give it, and say so.
#[test]
fn luminance_chroma_without_green_luminance_is_an_error() {
    let d = tmp();
    let p = d.path().join("xzy_yc.exr");
    let xzy = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0 / 3.0, 1.0 / 3.0];
    yc_pattern(0, 0, 4, 4).write(&p, Compression::Uncompressed, Some(xzy));
    let e = read_exr(&p).unwrap_err().to_string();
    assert!(
        e.contains("xzy_yc.exr") && e.contains("chromaticities") && e.contains("green"),
        "{e}"
    );
    // The same primaries are fine for RGB pixels.
    let rgb = Primaries {
        red: Xy::new(1.0, 0.0),
        green: Xy::new(0.0, 0.0),
        blue: Xy::new(0.0, 1.0),
        white: Xy::new(1.0 / 3.0, 1.0 / 3.0),
    };
    let q = d.path().join("xzy.exr");
    let o = ExrWriteOptions {
        space: PixelSpace::LinearRgb(rgb),
        ..Default::default()
    };
    write_exr(&q, 4, 2, &pattern(4, 2, 1.0), &o).unwrap();
    let img = read_exr(&q).unwrap();
    let xyz = mat3_vec(&img.space.to_xyz(), [1.0, 2.0, 3.0]);
    assert!(
        (xyz[0] - 1.0).abs() < 1e-6 && (xyz[1] - 3.0).abs() < 1e-6 && (xyz[2] - 2.0).abs() < 1e-6,
        "{xyz:?}"
    );
}

/// Grey (both chroma 0) is exactly R = G = B = Y, whatever the primaries.
#[test]
fn zero_chroma_is_exact_grey() {
    let d = tmp();
    let mut yc = yc_pattern(0, 0, 8, 8);
    yc.ry.fill(0.0);
    yc.by.fill(0.0);
    let p = d.path().join("grey.exr");
    yc.write(&p, Compression::PIZ, None);
    let img = read_exr(&p).unwrap();
    for (px, y) in img.pixels.iter().zip(&yc.y) {
        assert_eq!(*px, [*y; 3]);
    }
    let m = img.space.to_xyz();
    let xyz = mat3_vec(&m, img.pixels[0].map(f64::from));
    assert!((xyz[1] - yc.y[0] as f64).abs() < 1e-6);
}

/// Truncated and corrupted luminance/chroma files are errors naming the
/// file, never a panic (our own chunk reader handles these files).
#[test]
fn broken_luminance_chroma_files_are_errors() {
    let d = tmp();
    let p = d.path().join("yc.exr");
    yc_pattern(0, 0, 16, 40).write(&p, Compression::PIZ, None);
    let good = std::fs::read(&p).unwrap();
    let header_end = good.windows(2).position(|w| w == [0, 0]).unwrap_or(0);
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n as u64) as usize
    };
    for round in 0..200 {
        let mut b = good.clone();
        if round % 2 == 0 {
            b.truncate(rnd(good.len()));
        } else {
            for _ in 0..1 + rnd(4) {
                let i = header_end + rnd(good.len() - header_end);
                b[i] ^= 1 + rnd(255) as u8;
            }
        }
        let q = d.path().join("broken.exr");
        std::fs::write(&q, &b).unwrap();
        if let Err(e) = read_exr(&q) {
            assert!(e.to_string().contains("broken.exr"), "{e}");
        }
    }
}

/// Deep files stay unsupported, with a message naming the file and saying
/// it is a deep image (the deep flag set in a real file's version field).
#[test]
fn deep_files_say_they_are_deep() {
    let d = tmp();
    let p = d.path().join("deep.exr");
    write_exr(&p, 4, 4, &pattern(4, 4, 1.0), &ExrWriteOptions::default()).unwrap();
    let mut b = std::fs::read(&p).unwrap();
    b[5] |= 0x08; // version flags: "non-image (deep) parts"
    // And the part's type attribute: deepscanline instead of scanlineimage.
    let mut key = b"type\0string\0".to_vec();
    key.extend(13i32.to_le_bytes());
    key.extend(b"scanlineimage");
    let at = b.windows(key.len()).position(|w| w == key).unwrap();
    let mut deep = b[..at].to_vec();
    attr(&mut deep, "type", "string", b"deepscanline");
    deep.extend_from_slice(&b[at + key.len()..]);
    std::fs::write(&p, &deep).unwrap();
    let e = read_exr(&p).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("deep.exr") && msg.contains("deep scanline"),
        "{msg}"
    );
}

//! Regenerates the small test images of `tests/data/` from the full OpenEXR
//! sample images (AcademySoftwareFoundation/openexr-images, BSD-3-Clause; see
//! `tests/data/SOURCES.md` and `tests/data/LICENSE-openexr-images.txt`).
//!
//! ```text
//! cargo run --release --example make_test_crops -- [SRC=../shared/data] [OUT=tests/data]
//! cargo run --release --example make_test_crops -- probe FILE.exr X Y W H
//! ```
//!
//! Each photograph is cropped with the `exr` crate: every channel (alpha
//! included) and every header attribute but the preview thumbnail is kept
//! (`whiteLuminance`, `chromaticities`, …), the compression is the source's,
//! and the crop is
//! written with its data and display windows at the origin. The two small
//! `badvalues` patterns are copied whole, byte for byte. For each output the
//! program prints what `SOURCES.md` states about it (size, non-finite and
//! negative pixels, luminance range), measured with `adaptone::io::exr`.
//!
//! `probe` prints the same figures for one rectangle of a file, to choose a
//! crop.

use anyhow::{Context, bail, ensure};
use exr::prelude::*;
use std::path::{Path, PathBuf};

/// A crop rectangle in source pixels: x, y (top left), width, height.
type Rect = (usize, usize, usize, usize);

/// Output file, source file (relative to SRC), crop (`None`: copied whole).
const CROPS: [(&str, &str, Option<Rect>); 5] = [
    ("Tree_crop.exr", "Tree.exr", Some((250, 350, 320, 320))),
    ("Desk_crop.exr", "Desk.exr", Some((324, 420, 320, 320))),
    (
        "StillLife_crop.exr",
        "StillLife.exr",
        Some((92, 168, 320, 320)),
    ),
    (
        "BrightRingsNanInf.exr",
        "badvalues/BrightRingsNanInf.exr",
        None,
    ),
    ("AllHalfValues.exr", "badvalues/AllHalfValues.exr", None),
];

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.first().map(String::as_str) == Some("probe") {
        ensure!(
            a.len() == 6,
            "usage: make_test_crops probe FILE.exr X Y W H"
        );
        let n: Vec<usize> = a[2..]
            .iter()
            .map(|s| s.parse())
            .collect::<std::result::Result<_, _>>()?;
        let img = adaptone::io::exr::read_exr(Path::new(&a[1]))?;
        println!("{}", stats(&img, (n[0], n[1], n[2], n[3])));
        return Ok(());
    }
    let src = PathBuf::from(a.first().map_or("../shared/data", String::as_str));
    let out = PathBuf::from(a.get(1).map_or("tests/data", String::as_str));
    std::fs::create_dir_all(&out)?;
    for (name, file, rect) in CROPS {
        let from = src.join(file);
        let to = out.join(name);
        match rect {
            None => {
                // The bytes, not `fs::copy`: the source's read-only mode is not copied.
                let bytes = std::fs::read(&from).with_context(|| from.display().to_string())?;
                std::fs::write(&to, bytes).with_context(|| to.display().to_string())?;
            }
            Some(r) => crop(&from, &to, r)?,
        }
        let img = adaptone::io::exr::read_exr(&to)?;
        let whole = (0, 0, img.width, img.height);
        println!(
            "{name}: {} bytes, from {file} {}; {}",
            std::fs::metadata(&to)?.len(),
            rect.map_or("whole".into(), |(x, y, w, h)| format!(
                "x {x}..{} y {y}..{}",
                x + w,
                y + h
            )),
            stats(&img, whole)
        );
    }
    Ok(())
}

/// Writes the `rect` of the one-layer, flat EXR `from` to `to`.
fn crop(from: &Path, to: &Path, (x0, y0, w, h): Rect) -> anyhow::Result<()> {
    let mut img =
        read_all_flat_layers_from_file(from).with_context(|| from.display().to_string())?;
    ensure!(
        img.layer_data.len() == 1,
        "{}: one layer expected",
        from.display()
    );
    let layer = &mut img.layer_data[0];
    let size = layer.size;
    if x0 + w > size.width() || y0 + h > size.height() {
        bail!(
            "{}: crop {x0},{y0} {w}×{h} outside {size:?}",
            from.display()
        );
    }
    fn cut<T: Copy>(v: &[T], stride: usize, (x0, y0, w, h): Rect) -> Vec<T> {
        (y0..y0 + h)
            .flat_map(|y| v[y * stride + x0..][..w].iter().copied())
            .collect()
    }
    for ch in layer.channel_data.list.iter_mut() {
        ensure!(ch.sampling == Vec2(1, 1), "subsampled channel {}", ch.name);
        let r = (x0, y0, w, h);
        ch.sample_data = match &ch.sample_data {
            FlatSamples::F16(v) => FlatSamples::F16(cut(v, size.width(), r)),
            FlatSamples::F32(v) => FlatSamples::F32(cut(v, size.width(), r)),
            FlatSamples::U32(v) => FlatSamples::U32(cut(v, size.width(), r)),
        };
    }
    layer.size = Vec2(w, h);
    layer.attributes.layer_position = Vec2(0, 0);
    // The thumbnail is of the whole picture: not kept.
    layer.attributes.preview = None;
    img.attributes.display_window = IntegerBounds::from_dimensions(Vec2(w, h));
    img.write()
        .to_file(to)
        .with_context(|| to.display().to_string())?;
    Ok(())
}

/// Size, bad pixels and luminance range of `rect` of `img` (luminance from
/// the file's own primaries, in file units).
fn stats(img: &adaptone::io::exr::HdrImage, (x0, y0, w, h): Rect) -> String {
    let m = img.space.to_xyz();
    let (mut nonfinite, mut negative) = (0, 0);
    let mut y = Vec::new();
    for row in y0..y0 + h {
        for p in &img.pixels[row * img.width + x0..][..w] {
            if p.iter().any(|v| !v.is_finite()) {
                nonfinite += 1;
                continue;
            }
            negative += p.iter().any(|v| *v < 0.0) as usize;
            let l: f64 = (0..3).map(|c| m[1][c] * p[c] as f64).sum();
            if l > 0.0 {
                y.push(l);
            }
        }
    }
    y.sort_by(f64::total_cmp);
    let q = |f: f64| {
        y.get(((y.len() as f64 - 1.0) * f) as usize)
            .copied()
            .unwrap_or(0.0)
    };
    format!(
        "{w}×{h}, {nonfinite} non-finite, {negative} finite with a negative channel; \
         Y p0.1 {:.3e} p50 {:.3e} p99.9 {:.3e} (p99.9/p0.1 {:.1e}), max/min {:.1e}",
        q(0.001),
        q(0.5),
        q(0.999),
        q(0.999) / q(0.001),
        q(1.0) / q(0.0)
    )
}

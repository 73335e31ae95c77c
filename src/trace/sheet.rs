//! Contact sheets (`adaptone sheet`): chosen frames of an output video or
//! PNG sequence side by side, each labelled with its index and time, so a
//! person can look at a run at a glance.

use crate::io::video::{VideoSource, VideoSourceOptions};
use crate::io::{FramePixels, FrameSource, IoError};
use plotters::prelude::*;
use std::path::Path;

/// One picked frame, already in display code values (8-bit RGB).
pub struct Tile {
    pub label: String,
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<[u8; 3]>,
}

/// Which frames to pick from `n`: explicit indices, or `count` evenly spaced
/// (first and last included).
pub fn pick(n: usize, explicit: &[usize], count: usize) -> Vec<usize> {
    if !explicit.is_empty() {
        return explicit.iter().copied().filter(|&i| i < n).collect();
    }
    let count = count.clamp(1, n.max(1));
    if n == 0 {
        return Vec::new();
    }
    if count == 1 {
        return vec![0];
    }
    let mut v: Vec<usize> = (0..count)
        .map(|k| (k * (n - 1) + (count - 1) / 2) / (count - 1))
        .collect();
    v.dedup();
    v
}

/// Reads the picked frames of a video. Pixels are shown as they are coded
/// (Y'CbCr → R'G'B' with the stream's matrix and range, no transfer: the
/// codes are already display-encoded).
pub fn video_tiles(path: &Path, explicit: &[usize], count: usize) -> Result<Vec<Tile>, IoError> {
    // First pass: how many frames (cheap for the small videos a sheet is for).
    let total = crate::io::video::probe(path)?.pts.len();
    let want = pick(total, explicit, count);
    let mut src = VideoSource::open(path, &VideoSourceOptions::default())?;
    let mut tiles = Vec::new();
    let mut k = 0usize;
    while let Some(f) = src.next_frame()? {
        if want.contains(&k) {
            let rgb = match &f.pixels {
                FramePixels::Yuv(p) => p.to_display_rgb8(),
                FramePixels::Linear { data, .. } => data
                    .iter()
                    .map(|px| {
                        px.map(|v| {
                            (crate::colour::transfer::srgb_encode(v as f64 / 100.0) * 255.0 + 0.5)
                                as u8
                        })
                    })
                    .collect(),
            };
            tiles.push(Tile {
                label: format!("frame {k}  t = {:.3} s", f.pts.seconds()),
                width: f.width,
                height: f.height,
                rgb,
            });
        }
        k += 1;
    }
    Ok(tiles)
}

/// Reads the picked frames of a folder of PNG files (sorted by name).
pub fn png_tiles(dir: &Path, explicit: &[usize], count: usize) -> Result<Vec<Tile>, IoError> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| IoError::open(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")))
        .collect();
    files.sort();
    let want = pick(files.len(), explicit, count);
    want.iter()
        .map(|&i| {
            let p = &files[i];
            let img = crate::io::png::read_png_rgb8(p)?;
            Ok(Tile {
                label: format!(
                    "frame {i}  {}",
                    p.file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default()
                ),
                width: img.width() as usize,
                height: img.height() as usize,
                rgb: img.pixels().map(|p| p.0).collect(),
            })
        })
        .collect()
}

/// Lays tiles out in `columns`, each scaled to `tile_width` pixels wide, with
/// a label strip under each. Returns (width, height, RGB bytes).
pub fn compose(
    tiles: &[Tile],
    columns: usize,
    tile_width: usize,
) -> Result<(u32, u32, Vec<u8>), String> {
    if tiles.is_empty() {
        return Err("no frames to show".into());
    }
    super::plot::register_font();
    let columns = columns.clamp(1, tiles.len());
    let rows = tiles.len().div_ceil(columns);
    let aspect = tiles[0].height as f64 / tiles[0].width.max(1) as f64;
    let tw = tile_width.max(16);
    let th = ((tw as f64 * aspect).round() as usize).max(1);
    let label_h = 22;
    let (w, h) = (columns * tw, rows * (th + label_h));
    let mut buf = vec![255u8; w * h * 3];
    for (i, t) in tiles.iter().enumerate() {
        let (ox, oy) = ((i % columns) * tw, (i / columns) * (th + label_h));
        // Nearest-neighbour resampling: a sheet shows pixels as they are.
        for y in 0..th {
            let sy = (y * t.height / th).min(t.height - 1);
            for x in 0..tw {
                let sx = (x * t.width / tw).min(t.width - 1);
                let px = t.rgb[sy * t.width + sx];
                let o = ((oy + y) * w + ox + x) * 3;
                buf[o..o + 3].copy_from_slice(&px);
            }
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w as u32, h as u32)).into_drawing_area();
        for (i, t) in tiles.iter().enumerate() {
            let (ox, oy) = ((i % columns) * tw, (i / columns) * (th + label_h));
            root.draw_text(
                &t.label,
                &("sans-serif", 14).into_font().color(&BLACK),
                (ox as i32 + 4, (oy + th + 4) as i32),
            )
            .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok((w as u32, h as u32, buf))
}

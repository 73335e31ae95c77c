//! Three half channels of a scanline part, read by the `exr` crate's
//! codecs straight into pixel triples (issue 13).
//!
//! The crate's own reader stores every channel in a zeroed `f16` vector of
//! the whole image, copied line by line; the frame was then converted to
//! `f32` and interleaved in a second pass over memory. Here each
//! decompressed line goes to the triples while it is in cache: converted a
//! vector at a time (F16C), written to its component, and a row's
//! non-finite and negative pixels are counted once its three channels are
//! in. Every (row, channel) must arrive exactly once: a line seen twice, or
//! one that never arrives, is an error naming the row and channel, never a
//! frame with stale or zero rows.

use super::decode::{BadPixels, CountedPixels, bad_flags, count_runs};
use exr::block::UncompressedBlock;
use exr::block::chunk::TileCoordinates;
use exr::error::{Error, UnitResult};
use exr::image::read::layers::{ChannelsReader, ReadChannels};
use exr::math::Vec2;
use exr::meta::header::Header;
use half::f16;
use half::slice::HalfFloatSliceExt;

fn invalid(message: impl Into<std::borrow::Cow<'static, str>>) -> Error {
    Error::Invalid(message.into())
}

/// Reads channels `rgb` (indices into the part's channel list, all half) of
/// a scanline part into pixel triples, with their [`BadPixels`].
pub(super) struct ReadRgbHalf {
    pub rgb: [usize; 3],
    /// Every value is multiplied by it (cd/m² per file unit; 1: as stored).
    pub scale: f32,
}

/// The state of [`ReadRgbHalf`] while blocks arrive.
pub(super) struct RgbHalfReader {
    /// Component (0 R, 1 G, 2 B) of each channel of the part, if wanted.
    component: Vec<Option<usize>>,
    names: [String; 3],
    width: usize,
    height: usize,
    /// `width × height` triples of capacity; row `y` is initialised once
    /// `rows[y]` is set, and the length is set only when every row is.
    out: Vec<[f32; 3]>,
    rows: Vec<bool>,
    bad: BadPixels,
    scale: f32,
    line16: Vec<f16>,
    /// The current row's R, G and B lines.
    row: [Vec<f32>; 3],
}

impl<'s> ReadChannels<'s> for ReadRgbHalf {
    type Reader = RgbHalfReader;

    fn create_channels_reader(&'s self, header: &Header) -> exr::error::Result<Self::Reader> {
        let list = &header.channels.list;
        let mut component = vec![None; list.len()];
        let mut names: [String; 3] = Default::default();
        for (k, &i) in self.rgb.iter().enumerate() {
            let c = list.get(i).ok_or_else(|| invalid("channel index"))?;
            component[i] = Some(k);
            names[k] = c.name.to_string();
        }
        let (width, height) = (header.layer_size.width(), header.layer_size.height());
        let n = width
            .checked_mul(height)
            .ok_or_else(|| invalid("image size"))?;
        Ok(RgbHalfReader {
            component,
            names,
            width,
            height,
            // Not zeroed: every row is written once before the length is set.
            out: Vec::with_capacity(n),
            rows: vec![false; height],
            bad: (0, 0),
            scale: self.scale,
            line16: vec![f16::ZERO; width],
            row: std::array::from_fn(|_| vec![0.0; width]),
        })
    }
}

impl RgbHalfReader {
    /// Interleaves the lines of row `y` (`have`: a bit per component seen)
    /// into the row's triples and counts its bad pixels.
    fn finish_row(&mut self, y: usize, have: u8) -> UnitResult {
        if have != 0b111 {
            let k = (0..3).find(|k| have & (1 << k) == 0).unwrap_or(0);
            return Err(invalid(format!(
                "row {y} of channel {} is missing from its block",
                self.names[k]
            )));
        }
        if std::mem::replace(&mut self.rows[y], true) {
            return Err(invalid(format!("row {y} appears twice")));
        }
        let w = self.width;
        let [r, g, b] = &self.row;
        let (r, g, b) = (&r[..w], &g[..w], &b[..w]);
        let dst = &mut self.out.spare_capacity_mut()[y * w..(y + 1) * w];
        let s = self.scale;
        if s == 1.0 {
            for (i, d) in dst.iter_mut().enumerate() {
                d.write([r[i], g[i], b[i]]);
            }
        } else {
            // The file's units to cd/m² here, while the row is in cache
            // (`read_exr_scaled`), not in a pass over the frame.
            for (i, d) in dst.iter_mut().enumerate() {
                d.write([r[i] * s, g[i] * s, b[i] * s]);
            }
        }
        // Counted on the file's values.
        let mut bad = (0, 0);
        count_runs(&mut bad, w, |i| bad_flags(r[i], g[i], b[i]));
        self.bad.0 += bad.0;
        self.bad.1 += bad.1;
        Ok(())
    }
}

/// The little-endian half samples `bytes` (`2 · out.len()` of them) as
/// `f32`. Aligned bytes (as in the crate's block buffers) are read as halves
/// in place; others are copied into `scratch` (`out.len()` long) first. A
/// line of another length is an error (as the crate's own read was).
fn half_line_to_f32(bytes: &[u8], scratch: &mut [f16], out: &mut [f32]) -> UnitResult {
    if bytes.len() != 2 * out.len() || scratch.len() != out.len() {
        return Err(invalid(format!(
            "a line of {} bytes for {} half samples",
            bytes.len(),
            out.len()
        )));
    }
    #[cfg(target_endian = "little")]
    let in_place = <[f16] as zerocopy::FromBytes>::ref_from_bytes(bytes)
        .ok()
        .filter(|h| h.len() == out.len());
    #[cfg(not(target_endian = "little"))]
    let in_place: Option<&[f16]> = None;
    match in_place {
        Some(h) => h.convert_to_f32_slice(out),
        None => {
            for (h, b) in scratch.iter_mut().zip(bytes.chunks_exact(2)) {
                *h = f16::from_bits(u16::from_le_bytes([b[0], b[1]]));
            }
            scratch.convert_to_f32_slice(out);
        }
    }
    Ok(())
}

impl ChannelsReader for RgbHalfReader {
    type Channels = Result<CountedPixels, String>;

    fn filter_block(&self, tile: TileCoordinates) -> bool {
        tile.level_index == Vec2(0, 0)
    }

    /// A scanline block holds, for each of its rows, a line of every
    /// channel: the row's three are gathered, then written as triples.
    fn read_block(&mut self, header: &Header, block: UncompressedBlock) -> UnitResult {
        let w = self.width;
        let mut current: Option<(usize, u8)> = None;
        for line in block.lines(&header.channels) {
            let at = line.location;
            let y = at.position.y();
            if at.position.x() != 0 || at.sample_count != w || y >= self.height {
                return Err(invalid(format!(
                    "a line at ({}, {y}) of {} samples is not a row of the {w}×{} image",
                    at.position.x(),
                    at.sample_count,
                    self.height
                )));
            }
            match current {
                Some((cy, have)) if cy != y => {
                    self.finish_row(cy, have)?;
                    current = Some((y, 0));
                }
                None => current = Some((y, 0)),
                Some(_) => {}
            }
            let Some(k) = self.component.get(at.channel).copied().flatten() else {
                continue;
            };
            half_line_to_f32(line.value, &mut self.line16, &mut self.row[k])?;
            if let Some((_, have)) = current.as_mut() {
                *have |= 1 << k;
            }
        }
        match current {
            Some((y, have)) => self.finish_row(y, have),
            None => Ok(()),
        }
    }

    fn into_channels(mut self) -> Self::Channels {
        if let Some(y) = self.rows.iter().position(|&done| !done) {
            return Err(format!("row {y} is missing"));
        }
        let n = self.width * self.height;
        // SAFETY: the capacity is n, and each of the `height` rows of
        // `width` triples was written by `finish_row` (`rows` all set).
        unsafe { self.out.set_len(n) };
        Ok((self.out, self.bad))
    }
}

#[cfg(test)]
mod tests {
    use super::super::decode::{count_bad, read_rgb_half_with_crate, read_with_crate};
    use exr::meta::MetaData;
    use exr::meta::attribute::SampleType;
    use std::path::Path;

    /// The part's R, G, B channel indices, when all three are half.
    fn half_rgb(header: &exr::meta::header::Header) -> Option<[usize; 3]> {
        let list = &header.channels.list;
        let find = |name: &str| {
            list.iter()
                .position(|c| c.name.to_string() == name && c.sample_type == SampleType::F16)
        };
        Some([find("R")?, find("G")?, find("B")?])
    }

    /// The direct reader gives the same triples (bit for bit, NaN and
    /// infinities included) and the same counts as the crate's planes
    /// interleaved, on every half RGB scanline file in `tests/data`.
    #[test]
    fn direct_triples_match_the_crate_planes() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
        let mut compared = Vec::new();
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "exr") {
                continue;
            }
            let meta = MetaData::read_from_file(&path, false).unwrap();
            let header = &meta.headers[0];
            let Some(rgb) = half_rgb(header) else {
                continue;
            };
            if header.blocks != exr::meta::BlockDescription::ScanLines {
                continue;
            }
            let (direct, bad) = read_rgb_half_with_crate(&path, header, 0, rgb, 1.0)
                .unwrap()
                .expect("half channels");
            let planes = read_with_crate(&path, header, 0, &rgb).unwrap();
            let want: Vec<[f32; 3]> = (0..planes[0].data.len())
                .map(|i| [planes[0].data[i], planes[1].data[i], planes[2].data[i]])
                .collect();
            let bits = |v: &[[f32; 3]]| -> Vec<[u32; 3]> {
                v.iter().map(|p| p.map(f32::to_bits)).collect()
            };
            assert_eq!(bits(&direct), bits(&want), "{}", path.display());
            assert_eq!(bad, count_bad(&want), "{}", path.display());
            compared.push(path.file_name().unwrap().to_string_lossy().to_string());
        }
        compared.sort();
        for name in [
            "AllHalfValues.exr",
            "BrightRingsNanInf.exr",
            "dwaa_tree.exr",
        ] {
            assert!(
                compared.iter().any(|c| c == name),
                "{name} not compared: {compared:?}"
            );
        }
    }

    /// The length is never set over rows no block delivered: a reader that
    /// got no block refuses, naming the first row.
    #[test]
    fn rows_no_block_delivered_are_an_error() {
        use exr::image::read::layers::{ChannelsReader, ReadChannels};
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/Tree_crop.exr");
        let meta = MetaData::read_from_file(&path, false).unwrap();
        let header = &meta.headers[0];
        let rgb = half_rgb(header).expect("half RGB");
        let read = super::ReadRgbHalf { rgb, scale: 1.0 };
        let reader = read.create_channels_reader(header).unwrap();
        assert_eq!(reader.into_channels().unwrap_err(), "row 0 is missing");
    }

    /// A line's halves are the same whether its bytes are aligned (read in
    /// place) or not (copied first), and are its little-endian samples.
    #[test]
    fn half_lines_read_the_same_aligned_or_not() {
        use half::f16;
        let halves: Vec<u16> = (0..=u16::MAX).step_by(7).collect();
        let n = halves.len();
        let want: Vec<f32> = halves.iter().map(|&h| f16::from_bits(h).to_f32()).collect();
        let mut store = vec![0u16; n + 1];
        let raw: &mut [u8] = zerocopy::IntoBytes::as_mut_bytes(&mut store[..]);
        let mut scratch = vec![f16::ZERO; n];
        for offset in [0, 1] {
            for (i, h) in halves.iter().enumerate() {
                raw[offset + 2 * i..][..2].copy_from_slice(&h.to_le_bytes());
            }
            let line = &raw[offset..offset + 2 * n];
            // Offset 0 takes the in-place route, offset 1 the copy.
            let aligned = <[f16] as zerocopy::FromBytes>::ref_from_bytes(line).is_ok();
            assert_eq!(aligned, offset == 0);
            scratch.fill(f16::ZERO);
            let mut out = vec![0f32; n];
            super::half_line_to_f32(line, &mut scratch, &mut out).unwrap();
            for (i, (g, w)) in out.iter().zip(&want).enumerate() {
                assert_eq!(g.to_bits(), w.to_bits(), "offset {offset}, sample {i}");
            }
            // A line a byte short is an error on either route, never a row
            // with stale samples.
            let short = &raw[offset..offset + 2 * n - 1];
            let err = super::half_line_to_f32(short, &mut scratch, &mut out).unwrap_err();
            assert!(err.to_string().contains("half samples"), "{err}");
        }
    }

    /// An uncompressed 4×3 half RGB file, one row per chunk, with chunk 1
    /// relabelled as row 0: row 0 arrives twice and row 1 never.
    #[test]
    fn a_row_given_twice_is_an_error_naming_it() {
        use exr::prelude::*;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("twice.exr");
        let pixels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
            let v = f16::from_f32((x + 4 * y) as f32);
            (v, v, v)
        });
        let image = Image::from_encoded_channels((4, 3), Encoding::UNCOMPRESSED, pixels);
        image.write().to_file(&path).unwrap();
        let meta = MetaData::read_from_file(&path, false).unwrap();
        let header = meta.headers[0].clone();
        let rgb = half_rgb(&header).unwrap();
        assert!(read_rgb_half_with_crate(&path, &header, 0, rgb, 1.0).is_ok());
        // The offset table follows the header: 3 u64 offsets; each chunk
        // starts with its row (i32).
        let mut bytes = std::fs::read(&path).unwrap();
        let n = bytes.len();
        let table = (0..n - 24)
            .find(|&at| {
                let off = |k: usize| {
                    u64::from_le_bytes(bytes[at + 8 * k..at + 8 * k + 8].try_into().unwrap())
                        as usize
                };
                off(0) == at + 24 && off(1) > off(0) && off(2) > off(1) && off(2) < n
            })
            .expect("the offset table");
        let chunk1 = u64::from_le_bytes(bytes[table + 8..table + 16].try_into().unwrap()) as usize;
        assert_eq!(&bytes[chunk1..chunk1 + 4], &1i32.to_le_bytes());
        bytes[chunk1..chunk1 + 4].copy_from_slice(&0i32.to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let err = read_rgb_half_with_crate(&path, &header, 0, rgb, 1.0).unwrap_err();
        assert!(
            err.contains("row 0 appears twice") || err.contains("row 1 is missing"),
            "{err}"
        );
    }
}

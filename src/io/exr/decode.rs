//! Decoding the channels of one part.
//!
//! Two routes:
//! * **The `exr` crate's reader**, for every file it accepts (any flat
//!   scanline or tiled part, largest resolution level), restricted to the
//!   chosen part by a small [`ReadLayers`] implementation, so that the other
//!   parts of a multi-part file are not decompressed. Half R, G, B of a
//!   scanline part (the usual frame) go from its decompressed lines straight
//!   into pixel triples (`super::rgb_half`); other channels and tiled parts
//!   into the crate's planes first.
//! * **Our own scanline reader**, for what the crate refuses as a whole file:
//!   channels with x/y sampling ≠ 1 (luminance/chroma files: `RY`, `BY` at
//!   half resolution both ways, as OpenEXR's `RgbaOutputFile` writes them),
//!   and flat parts of files that also hold a deep part. It parses the
//!   offset table and the chunks itself and still decompresses with the
//!   crate's codecs: those handle subsampled channels (per-channel
//!   resolution, per-line sampling) except that the crate computes a block's
//!   decompressed size as if no channel were subsampled; the reader hands
//!   them the true size through the header's `bytes_per_pixel` (a block's
//!   true bytes over its pixel count, exact for the usual layouts). B44's
//!   channels are decompressed one at a time, each as a one-channel block of
//!   its own resolution, since its decoder sizes subsampled channels wrongly.
//!   DWAA/DWAB with subsampled channels are refused.

use exr::block::chunk::TileCoordinates;
use exr::block::{BlockIndex, UncompressedBlock};
use exr::compression::Compression;
use exr::error::UnitResult;
use exr::image::read::image::{LayersReader, ReadLayers};
use exr::image::read::layers::{ChannelsReader, ReadChannels};
use exr::math::Vec2;
use exr::meta::MetaData;
use exr::meta::attribute::{ChannelDescription, ChannelList, IntegerBounds, SampleType};
use exr::meta::header::Header;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// One channel's samples at its own resolution (data-window size divided by
/// its sampling), row-major.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Plane {
    pub width: usize,
    pub height: usize,
    pub data: Vec<f32>,
}

/// True when the `exr` crate's reader refuses the file as a whole: a deep
/// part, or a subsampled channel in any part.
pub(super) fn crate_refuses(meta: &MetaData) -> bool {
    meta.headers
        .iter()
        .any(|h| h.deep || h.channels.list.iter().any(|c| c.sampling != Vec2(1, 1)))
}

// ------------------------------------------------------------ crate route

/// Reads only part `index` (the crate's `first_valid_layer` reads the
/// first part, `all_layers` decompresses all of them).
struct ReadPart<C> {
    index: usize,
    channels: C,
}

struct PartReader<R> {
    index: usize,
    reader: R,
}

impl<'s, C: ReadChannels<'s>> ReadLayers<'s> for ReadPart<C> {
    type Layers = <C::Reader as ChannelsReader>::Channels;
    type Reader = PartReader<C::Reader>;

    fn create_layers_reader(&'s self, headers: &[Header]) -> exr::error::Result<Self::Reader> {
        let header = headers
            .get(self.index)
            .ok_or_else(|| exr::error::Error::Invalid("part index".into()))?;
        Ok(PartReader {
            index: self.index,
            reader: self.channels.create_channels_reader(header)?,
        })
    }
}

impl<R: ChannelsReader> LayersReader for PartReader<R> {
    type Layers = R::Channels;

    fn filter_block(&self, _: &MetaData, tile: TileCoordinates, block: BlockIndex) -> bool {
        block.layer == self.index && self.reader.filter_block(tile)
    }

    fn read_block(&mut self, headers: &[Header], block: UncompressedBlock) -> UnitResult {
        let header = headers
            .get(self.index)
            .ok_or_else(|| exr::error::Error::Invalid("part index".into()))?;
        self.reader.read_block(header, block)
    }

    fn into_layers(self) -> R::Channels {
        self.reader.into_channels()
    }
}

/// (non-finite, negative) pixel counts.
pub(super) type BadPixels = (u64, u64);

/// Whether a pixel is (non-finite, finite with a negative component): a NaN
/// or infinite component makes it non-finite. Branch-free, for counting
/// loops that vectorise.
#[inline(always)]
pub(super) fn bad_flags(r: f32, g: f32, b: f32) -> (u32, u32) {
    let finite = r.is_finite() & g.is_finite() & b.is_finite();
    let neg = (r < 0.0) | (g < 0.0) | (b < 0.0);
    (u32::from(!finite), u32::from(finite & neg))
}

/// Counts in `u32` per run of 2¹⁶ pixels (so that the loop vectorises) and
/// adds the run's counts to `counts`.
#[inline(always)]
pub(super) fn count_runs(counts: &mut BadPixels, n: usize, flags: impl Fn(usize) -> (u32, u32)) {
    for start in (0..n).step_by(1 << 16) {
        let (mut non_finite, mut negative) = (0u32, 0u32);
        for i in start..n.min(start + (1 << 16)) {
            let (f, g) = flags(i);
            non_finite += f;
            negative += g;
        }
        counts.0 += u64::from(non_finite);
        counts.1 += u64::from(negative);
    }
}

/// The [`BadPixels`] of `px` (see [`bad_flags`]).
pub(crate) fn count_bad(px: &[[f32; 3]]) -> BadPixels {
    let mut counts = (0, 0);
    count_runs(&mut counts, px.len(), |i| {
        bad_flags(px[i][0], px[i][1], px[i][2])
    });
    counts
}

/// Appends the pixels of the planes `r`, `g`, `b` (of equal length) to
/// `out` and their counts to `bad`, in two loops that vectorise: the
/// triples from an exact-size iterator (no capacity check per pixel, no
/// zeroing), the counts from the planes (a per-pixel `u64` tally in the
/// pushing loop cost 18 % of reading a PIZ frame).
pub(crate) fn push_counted(
    out: &mut Vec<[f32; 3]>,
    bad: &mut BadPixels,
    r: &[f32],
    g: &[f32],
    b: &[f32],
) {
    let n = r.len().min(g.len()).min(b.len());
    let (r, g, b) = (&r[..n], &g[..n], &b[..n]);
    out.extend(r.iter().zip(g).zip(b).map(|((&r, &g), &b)| [r, g, b]));
    count_runs(bad, n, |i| bad_flags(r[i], g[i], b[i]));
}

/// Multiplies every component by `s` (nothing to do for 1: the values,
/// NaN payloads included, stay as stored).
pub(super) fn scale_pixels(px: &mut [[f32; 3]], s: f32) {
    if s != 1.0 {
        for p in px {
            *p = p.map(|c| c * s);
        }
    }
}

/// Pixel triples with their [`BadPixels`].
pub(super) type CountedPixels = (Vec<[f32; 3]>, BadPixels);

/// Every channel of part `part`, decoded by the `exr` crate.
fn crate_channels(
    path: &Path,
    part: usize,
) -> Result<exr::image::AnyChannels<exr::image::FlatSamples>, String> {
    use exr::prelude::*;
    let reading = ReadPart {
        index: part,
        channels: read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels(),
    };
    let image = reading
        .all_attributes()
        .from_file(path)
        .map_err(|e| e.to_string())?;
    Ok(image.layer_data)
}

/// The decoded samples of the channel `i` of `header`.
fn channel<'c>(
    channels: &'c exr::image::AnyChannels<exr::image::FlatSamples>,
    header: &Header,
    i: usize,
) -> Result<&'c exr::image::FlatSamples, String> {
    let name = &header
        .channels
        .list
        .get(i)
        .ok_or("channel index out of range")?
        .name;
    channels
        .list
        .iter()
        .find(|c| &c.name == name)
        .map(|c| &c.sample_data)
        .ok_or_else(|| format!("channel {name} was not decoded"))
}

/// The channels `wanted` (indices into the part's channel list) of part
/// `part`, read by the `exr` crate.
pub(super) fn read_with_crate(
    path: &Path,
    header: &Header,
    part: usize,
    wanted: &[usize],
) -> Result<Vec<Plane>, String> {
    let channels = crate_channels(path, part)?;
    let (width, height) = (header.layer_size.width(), header.layer_size.height());
    wanted
        .iter()
        .map(|&i| {
            let data: Vec<f32> = match channel(&channels, header, i)? {
                // The bulk of real files: converted a vector at a time (F16C).
                exr::image::FlatSamples::F16(v) => {
                    use half::slice::HalfFloatSliceExt;
                    let mut out = vec![0f32; v.len()];
                    v.convert_to_f32_slice(&mut out);
                    out
                }
                other => other.values_as_f32().collect(),
            };
            if data.len() != width * height {
                return Err(format!("channel {i} has {} samples", data.len()));
            }
            Ok(Plane {
                width,
                height,
                data,
            })
        })
        .collect()
}

/// Three half channels `rgb` of part `part`, read by the `exr` crate and
/// written straight into pixel triples (no `f32` planes in between) times
/// `scale`, with the (non-finite, negative) pixel counts of the file's
/// values; `Ok(None)` when a channel is not half (the caller takes
/// [`read_with_crate`]).
pub(super) fn read_rgb_half_with_crate(
    path: &Path,
    header: &Header,
    part: usize,
    rgb: [usize; 3],
    scale: f32,
) -> Result<Option<CountedPixels>, String> {
    let half = |i: usize| {
        header
            .channels
            .list
            .get(i)
            .is_some_and(|c| c.sample_type == SampleType::F16)
    };
    if !rgb.iter().all(|&i| half(i)) {
        return Ok(None);
    }
    if header.blocks == exr::meta::BlockDescription::ScanLines {
        // Each line straight into the triples (`rgb_half`).
        use exr::prelude::*;
        let reading = ReadPart {
            index: part,
            channels: super::rgb_half::ReadRgbHalf { rgb, scale },
        };
        let image = reading
            .all_attributes()
            .from_file(path)
            .map_err(|e| e.to_string())?;
        return image.layer_data.map(Some);
    }
    // Tiles: the crate's planes, then interleaved.
    let channels = crate_channels(path, part)?;
    let n = header.layer_size.width() * header.layer_size.height();
    let mut planes = [&[][..]; 3];
    for (k, &i) in rgb.iter().enumerate() {
        match channel(&channels, header, i)? {
            exr::image::FlatSamples::F16(v) if v.len() == n => planes[k] = v,
            other => return Err(format!("channel {i} has {} samples", other.len())),
        }
    }
    use half::slice::HalfFloatSliceExt;
    const CHUNK: usize = 512;
    let mut out = Vec::with_capacity(n);
    let mut bad = (0, 0);
    let mut buf = [[0f32; CHUNK]; 3];
    for start in (0..n).step_by(CHUNK) {
        let len = CHUNK.min(n - start);
        for k in 0..3 {
            planes[k][start..start + len].convert_to_f32_slice(&mut buf[k][..len]);
        }
        let [r, g, b] = &buf;
        push_counted(&mut out, &mut bad, &r[..len], &g[..len], &b[..len]);
    }
    scale_pixels(&mut out, scale);
    Ok(Some((out, bad)))
}

// ---------------------------------------------------------- our own route

fn le_u64(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(
        b.get(at..at.checked_add(8)?)?.try_into().ok()?,
    ))
}

fn le_i32(b: &[u8], at: usize) -> Option<i32> {
    Some(i32::from_le_bytes(
        b.get(at..at.checked_add(4)?)?.try_into().ok()?,
    ))
}

fn bytes_per_sample(t: SampleType) -> usize {
    match t {
        SampleType::F16 => 2,
        SampleType::F32 | SampleType::U32 => 4,
    }
}

/// The sampled rows of a channel with y sampling `ys` among rows
/// `y .. y + lines`: (the first such row, how many).
fn sampled_rows(y: i32, lines: usize, ys: usize) -> (i64, usize) {
    let (y, ys, end) = (y as i64, ys as i64, y as i64 + lines as i64);
    let first = y + (ys - y.rem_euclid(ys)) % ys;
    let n = if first < end {
        ((end - 1 - first) / ys + 1) as usize
    } else {
        0
    };
    (first, n)
}

/// Native-endian (`ne`) or little-endian samples to `f32`.
fn samples_to_f32(bytes: &[u8], t: SampleType, ne: bool, out: &mut Vec<f32>) {
    match t {
        SampleType::F16 => out.extend(bytes.chunks_exact(2).map(|b| {
            let b = [b[0], b[1]];
            let bits = if ne {
                u16::from_ne_bytes(b)
            } else {
                u16::from_le_bytes(b)
            };
            half::f16::from_bits(bits).to_f32()
        })),
        SampleType::F32 | SampleType::U32 => out.extend(bytes.chunks_exact(4).map(|b| {
            let b = [b[0], b[1], b[2], b[3]];
            let bits = if ne {
                u32::from_ne_bytes(b)
            } else {
                u32::from_le_bytes(b)
            };
            if t == SampleType::F32 {
                f32::from_bits(bits)
            } else {
                bits as f32
            }
        })),
    }
}

/// The byte length of one B44/B44A-compressed half channel of `nx × ny`
/// samples at the start of `data`: 4×4 blocks of 14 bytes, or 3 for a flat
/// block (marked by a shift value ≥ 13 in the third byte).
fn b44_channel_len(data: &[u8], nx: usize, ny: usize) -> Option<usize> {
    let blocks = nx.div_ceil(4) * ny.div_ceil(4);
    let mut at = 0usize;
    for _ in 0..blocks {
        let third = *data.get(at + 2)?;
        at += if third >= 13 << 2 { 3 } else { 14 };
    }
    (at <= data.len()).then_some(at)
}

/// Decompresses one scanline block into each channel's samples (row-major at
/// the channel's resolution; empty for channels not `wanted`).
fn decode_block(
    h: &Header,
    data: &[u8],
    y: i32,
    lines: usize,
    wanted: &[bool],
) -> Result<Vec<Vec<f32>>, String> {
    let dw = h.data_window();
    let (x0, w) = (dw.position.x(), dw.size.width());
    let list = &h.channels.list;
    let layout: Vec<(usize, usize, usize)> = list
        .iter()
        .map(|c| {
            let nx = w / c.sampling.x();
            let (_, ny) = sampled_rows(y, lines, c.sampling.y());
            (nx, ny, bytes_per_sample(c.sample_type))
        })
        .collect();
    let raw_size: usize = layout.iter().map(|(nx, ny, b)| nx * ny * b).sum();
    let area = w * lines;
    let compression = h.compression;
    let subsampled = list.iter().any(|c| c.sampling != Vec2(1, 1));
    let mut out: Vec<Vec<f32>> = vec![Vec::new(); list.len()];

    if matches!(compression, Compression::B44 | Compression::B44A) && data.len() != raw_size {
        let mut at = 0usize;
        for (k, c) in list.iter().enumerate() {
            let (nx, ny, b) = layout[k];
            if nx == 0 || ny == 0 {
                continue;
            }
            let rest = &data[at.min(data.len())..];
            let len = if c.sample_type == SampleType::F16 {
                b44_channel_len(rest, nx, ny)
            } else {
                // B44 stores 32-bit channels as they are.
                Some(nx * ny * b).filter(|&n| n <= rest.len())
            }
            .ok_or("B44 data ends early")?;
            let chunk = &rest[..len];
            at += len;
            if !wanted[k] {
                continue;
            }
            if c.sample_type != SampleType::F16 {
                samples_to_f32(chunk, c.sample_type, false, &mut out[k]);
                continue;
            }
            let one = ChannelDescription {
                sampling: Vec2(1, 1),
                ..c.clone()
            };
            let mut single = h.clone();
            single.channels = ChannelList::new(std::iter::once(one).collect());
            let mut bytes = chunk.to_vec();
            // The codec takes data of exactly the raw size as stored raw:
            // a trailing byte (ignored by the B44 decoder) avoids that.
            if bytes.len() == nx * ny * b {
                bytes.push(0);
            }
            let rect = IntegerBounds::new(Vec2(0, 0), Vec2(nx, ny));
            let ne = compression
                .decompress_image_section_from_le(&single, bytes, rect, false)
                .map_err(|e| e.to_string())?;
            samples_to_f32(&ne, c.sample_type, true, &mut out[k]);
        }
        return Ok(out);
    }

    if subsampled && matches!(compression, Compression::DWAA(_) | Compression::DWAB(_)) {
        return Err(format!(
            "{compression} compression with subsampled channels is not supported"
        ));
    }
    if area == 0 || !raw_size.is_multiple_of(area) {
        return Err("this combination of channel samplings is not supported".into());
    }
    let mut fake = h.clone();
    fake.channels.bytes_per_pixel = raw_size / area;
    let rect = IntegerBounds::new(Vec2(x0, y), Vec2(w, lines));
    let ne = compression
        .decompress_image_section_from_le(&fake, data.to_vec(), rect, false)
        .map_err(|e| e.to_string())?;
    if ne.len() != raw_size {
        return Err("decompressed block has the wrong size".into());
    }
    // Line-interleaved: for each row, each channel sampled on that row.
    let mut at = 0usize;
    for row in y as i64..y as i64 + lines as i64 {
        for (k, c) in list.iter().enumerate() {
            if row.rem_euclid(c.sampling.y() as i64) != 0 {
                continue;
            }
            let n = layout[k].0 * layout[k].2;
            if wanted[k] {
                samples_to_f32(&ne[at..at + n], c.sample_type, true, &mut out[k]);
            }
            at += n;
        }
    }
    Ok(out)
}

/// Counts the bytes read through it.
struct Counted<R> {
    inner: R,
    read: u64,
}

impl<R: Read> Read for Counted<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.read += n as u64;
        Ok(n)
    }
}

/// `n` bytes at `at`, checked against the file's length first (a corrupt
/// offset or size must not make us allocate for it).
fn read_at(f: &mut (impl Read + Seek), len: u64, at: u64, n: usize) -> Result<Vec<u8>, String> {
    if at.checked_add(n as u64).is_none_or(|end| end > len) {
        return Err("the file is cut short".into());
    }
    f.seek(SeekFrom::Start(at)).map_err(|e| e.to_string())?;
    let mut buf = vec![0u8; n];
    f.read_exact(&mut buf).map_err(|e| e.to_string())?;
    Ok(buf)
}

/// The channels `wanted` of flat scanline part `part`, read chunk by chunk
/// (see the module docs).
pub(super) fn read_scanline_part(
    path: &Path,
    part: usize,
    wanted: &[usize],
) -> Result<Vec<Plane>, String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let file_len = file.metadata().map_err(|e| e.to_string())?.len();
    let mut counted = Counted {
        inner: std::io::BufReader::new(file),
        read: 0,
    };
    let meta = MetaData::read_from_buffered(&mut counted, false).map_err(|e| e.to_string())?;
    // The offset tables follow the headers, one per part.
    let table_start = counted.read;
    let mut f = counted.inner;
    let h = meta.headers.get(part).ok_or("no such part")?;
    if h.deep || h.blocks.has_tiles() {
        return Err(
            "the file has deep or subsampled parts, which the exr crate does not read, and \
             this part is tiled: only scanline parts of such files are read"
                .into(),
        );
    }
    let dw = h.data_window();
    let (x0, y0) = (dw.position.x(), dw.position.y());
    let (w, hh) = (dw.size.width(), dw.size.height());
    for c in &h.channels.list {
        let (xs, ys) = (c.sampling.x(), c.sampling.y());
        // OpenEXR's own rule for subsampled channels.
        let fits = xs > 0
            && ys > 0
            && x0.rem_euclid(xs as i32) == 0
            && y0.rem_euclid(ys as i32) == 0
            && w % xs == 0
            && hh % ys == 0;
        if !fits {
            return Err(format!(
                "channel {}: its sampling {xs}×{ys} does not divide the data window",
                c.name
            ));
        }
    }
    let lpb = h.compression.scan_lines_per_block();
    let chunks = hh.div_ceil(lpb);
    if h.chunk_count != chunks {
        return Err(format!(
            "the header has {} chunks, expected {chunks}",
            h.chunk_count
        ));
    }
    let before: u64 = meta.headers[..part]
        .iter()
        .map(|h| h.chunk_count as u64)
        .sum();
    let table = read_at(&mut f, file_len, table_start + 8 * before, 8 * chunks)?;
    let multi = meta.requirements.is_multilayer();
    let row_bytes: usize = h
        .channels
        .list
        .iter()
        .map(|c| w / c.sampling.x() * bytes_per_sample(c.sample_type))
        .sum();

    let mut is_wanted = vec![false; h.channels.list.len()];
    for &i in wanted {
        *is_wanted.get_mut(i).ok_or("channel index out of range")? = true;
    }
    let mut planes: Vec<Plane> = wanted
        .iter()
        .map(|&i| {
            let c = &h.channels.list[i];
            let (pw, ph) = (w / c.sampling.x(), hh / c.sampling.y());
            Plane {
                width: pw,
                height: ph,
                data: vec![0.0; pw * ph],
            }
        })
        .collect();
    let mut seen = vec![false; chunks];
    for k in 0..chunks {
        let bad = |what: &str| format!("chunk {k}: {what}");
        let at = le_u64(&table, 8 * k).ok_or_else(|| bad("bad offset"))?;
        let head =
            read_at(&mut f, file_len, at, if multi { 12 } else { 8 }).map_err(|e| bad(&e))?;
        let head = if multi {
            if usize::try_from(le_i32(&head, 0).unwrap_or(-1)).ok() != Some(part) {
                return Err(bad("belongs to another part"));
            }
            &head[4..]
        } else {
            &head[..]
        };
        let y = le_i32(head, 0).ok_or_else(|| bad("cut short"))?;
        let rel = y as i64 - y0 as i64;
        if rel < 0 || rel % lpb as i64 != 0 || rel as usize / lpb >= chunks {
            return Err(bad(&format!("scan line {y} is not a block start")));
        }
        let block = rel as usize / lpb;
        if std::mem::replace(&mut seen[block], true) {
            return Err(bad(&format!("scan line {y} appears twice")));
        }
        let lines = lpb.min(hh - rel as usize);
        // Compressed data is at most a little larger than raw (writers
        // store a block raw when compressing does not pay).
        let len = le_i32(head, 4)
            .and_then(|l| usize::try_from(l).ok())
            .filter(|&l| l <= 2 * row_bytes * lines + 4096)
            .ok_or_else(|| bad("bad size"))?;
        let data_at = at + if multi { 12 } else { 8 };
        let data = read_at(&mut f, file_len, data_at, len).map_err(|e| bad(&e))?;
        let samples = decode_block(h, &data, y, lines, &is_wanted).map_err(|e| bad(&e))?;
        for (plane, &i) in planes.iter_mut().zip(wanted) {
            let c = &h.channels.list[i];
            let (first, n) = sampled_rows(y, lines, c.sampling.y());
            let s = &samples[i];
            if s.len() != n * plane.width {
                return Err(bad("decoded block has the wrong size"));
            }
            if n == 0 {
                continue;
            }
            let row0 = ((first - y0 as i64) / c.sampling.y() as i64) as usize;
            let start = row0 * plane.width;
            plane
                .data
                .get_mut(start..start + s.len())
                .ok_or_else(|| bad("rows out of range"))?
                .copy_from_slice(s);
        }
    }
    if let Some(k) = seen.iter().position(|s| !s) {
        return Err(format!(
            "the block at scan line {} is missing (file truncated?)",
            y0 as i64 + (k * lpb) as i64
        ));
    }
    Ok(planes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampled_rows_follow_absolute_parity() {
        assert_eq!(sampled_rows(0, 32, 2), (0, 16));
        assert_eq!(sampled_rows(1, 1, 2), (2, 0));
        assert_eq!(sampled_rows(2, 1, 2), (2, 1));
        assert_eq!(sampled_rows(-3, 4, 2), (-2, 2));
        assert_eq!(sampled_rows(5, 10, 1), (5, 10));
    }

    #[test]
    fn b44_block_lengths() {
        // Two 4×4 blocks: a 14-byte one, then a flat 3-byte one.
        let mut d = vec![0u8; 14];
        d.extend([0, 0, 13 << 2]);
        assert_eq!(b44_channel_len(&d, 8, 4), Some(17));
        assert_eq!(b44_channel_len(&d[..16], 8, 4), None);
        assert_eq!(b44_channel_len(&d, 4, 1), Some(14));
    }
}

//! The patched decoders of the vendored `exr` crate (vendor/README.md): the
//! PIZ/DWA Huffman decoder (our patch replaces its decoding tables and loop)
//! and the DWA DCT path. The oracles: a file
//! written by OpenEXR itself, and exact round trips through the crate's own
//! (unpatched) encoder on streams made to need every kind of code: short
//! ones, codes longer than the 12-bit fast table and the 14 bits of
//! OpenEXR's, the run-length symbol, and one-symbol tables.

use adaptone::io::exr::read_exr;
use exr::prelude::*;
use std::path::Path;

mod common;
use common::{Rng, test_file};

/// The half bit patterns of each channel (R, G, B, …) of the first layer.
fn half_bits(path: &Path) -> Vec<(String, Vec<u16>)> {
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .unwrap();
    image
        .layer_data
        .channel_data
        .list
        .iter()
        .map(|c| {
            let bits = match &c.sample_data {
                FlatSamples::F16(v) => v.iter().map(|h| h.to_bits()).collect(),
                other => panic!("{}: not half: {other:?}", c.name),
            };
            (c.name.to_string(), bits)
        })
        .collect()
}

/// `AllHalfValues.exr` was written by OpenEXR (PIZ): pixel `i` holds the half
/// bit pattern `i` in R, G and B. Every one of the 65 536 values spreads the
/// wavelet coefficients over the whole table, so its streams carry long
/// codes; a decoder that drops, repeats or mis-sizes one code fails here.
#[test]
fn an_openexr_written_piz_file_decodes_to_its_exact_bits() {
    let channels = half_bits(&test_file("AllHalfValues.exr"));
    assert_eq!(channels.len(), 3);
    for (name, bits) in channels {
        assert_eq!(bits.len(), 65_536, "{name}");
        let wrong = bits
            .iter()
            .enumerate()
            .filter(|&(i, &b)| b as usize != i)
            .count();
        assert_eq!(wrong, 0, "{name}: {wrong} samples differ from their index");
    }
}

/// FNV-1a (64-bit) of a channel's half bits, little-endian.
fn fnv1a(bits: &[u16]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bits.iter().flat_map(|v| v.to_le_bytes()) {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// DWAA and DWAB files written by OpenEXR (through `oiiotool`, see
/// tests/data/SOURCES.md). The DCT path of the vendored crate is patched
/// (vendor/exr-dwa.patch: a block buffer reused across chunks, whole-block
/// half ↔ f32 conversions); the files have several chunks of different
/// heights (a stale block would show), partial blocks at the right and
/// bottom edges, and flat blocks (DC only) beside textured ones.
///
/// Two oracles: OpenEXR's own decode of the files (the `_openexr.exr`
/// twins, uncompressed), which the crate matches except 6 of the 26 250
/// samples of the DWAA file, by at most 4 half ulps (the unpatched crate
/// too: a rounding difference of its DCT path, to report upstream);
/// and the unpatched crate's decode, bit for bit, as FNV-1a hashes of each
/// channel (computed with exr 1.74.3 from crates.io, the `[patch]` entry
/// removed, by this test's `fnv1a`).
#[test]
fn openexr_written_dwa_files_decode_as_openexr_and_the_unpatched_crate_do() {
    // File, OpenEXR's decode, the unpatched crate's hashes, and how many
    // samples the crate decodes differently from OpenEXR.
    let cases: [(&str, &str, [u64; 3], usize); 2] = [
        ("dwaa_tree.exr", "dwaa_tree_openexr.exr", UNPATCHED_DWAA, 6),
        (
            "dwab_checker.exr",
            "dwab_checker_openexr.exr",
            UNPATCHED_DWAB,
            0,
        ),
    ];
    for (file, twin, hashes, most) in cases {
        let got = half_bits(&test_file(file));
        let want = half_bits(&test_file(twin));
        assert_eq!(got.len(), 3, "{file}");
        let mut differ = 0;
        for (((name, g), (wname, w)), hash) in got.iter().zip(&want).zip(hashes) {
            assert_eq!(name, wname);
            assert_eq!(g.len(), w.len(), "{file} {name}");
            for (i, (&a, &b)) in g.iter().zip(w).enumerate() {
                // Same sign, within 4 ulps of the half grid.
                let close = (a ^ b) & 0x8000 == 0 && (a as i32 - b as i32).abs() <= 4;
                assert!(
                    close,
                    "{file} {name} sample {i}: {a:#06x} vs OpenEXR {b:#06x}"
                );
                differ += (a != b) as usize;
            }
            assert_eq!(
                fnv1a(g),
                hash,
                "{file} {name}: not the unpatched crate's samples"
            );
        }
        assert!(
            differ <= most,
            "{file}: {differ} samples differ from OpenEXR's"
        );
    }
}

/// [`fnv1a`] of the channels (in the file's order: B, G, R) of
/// `dwaa_tree.exr` as exr 1.74.3 decodes them.
const UNPATCHED_DWAA: [u64; 3] = [
    0xa166_db29_a88f_bb2e,
    0x668e_2c47_b536_65a9,
    0xf969_8c30_7a34_bbe8,
];
/// The same for `dwab_checker.exr`.
const UNPATCHED_DWAB: [u64; 3] = [
    0x1aa1_d3cd_c9fe_d746,
    0x3969_ab3e_da2d_73c6,
    0x47cd_9b4d_fe7b_685e,
];

/// Half samples with the statistics named by `kind`.
fn samples(kind: &str, n: usize, rng: &mut Rng) -> Vec<f16> {
    (0..n)
        .map(|i| {
            let r = rng.next();
            let bits: u16 = match kind {
                // Every bit pattern equally likely: ~65 000 symbols, each
                // rare, so codes of 16–17 bits.
                "uniform" => r as u16,
                // A geometric spread: one value in two is 0, one in four 1, …
                // down to patterns that occur once, so the code lengths run
                // from 1 past 14.
                "geometric" => {
                    (r.trailing_zeros() as u16).wrapping_mul(2_477) ^ ((r >> 48) as u16 & 1)
                }
                // Long runs of one value (the run-length symbol), broken by
                // rare noise.
                "runs" => {
                    if r.is_multiple_of(97) {
                        (r >> 32) as u16
                    } else {
                        15_360 + (i / 700) as u16
                    }
                }
                // A smooth image: a ramp with a little noise.
                "smooth" => 14_000 + (i % 4_096) as u16 / 2 + (r % 3) as u16,
                // One value only.
                "constant" => 15_360,
                other => panic!("{other}"),
            };
            f16::from_bits(bits)
        })
        .collect()
}

/// Every stream kind survives a PIZ round trip bit for bit (the crate's own
/// encoder, our decoder), at widths that leave a short last block and
/// blocks of 32 scan lines.
#[test]
fn piz_round_trips_are_exact_for_every_kind_of_code() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for kind in ["uniform", "geometric", "runs", "smooth", "constant"] {
        for (w, h) in [(1_031, 70), (64, 33), (7, 3)] {
            let n = w * h;
            let planes: Vec<Vec<f16>> = (0..3).map(|_| samples(kind, n, &mut rng)).collect();
            let channels = AnyChannels::sort(
                ["B", "G", "R"]
                    .iter()
                    .zip(&planes)
                    .map(|(name, v)| AnyChannel::new(*name, FlatSamples::F16(v.clone())))
                    .collect(),
            );
            let layer = Layer::new(
                (w, h),
                LayerAttributes::default(),
                Encoding {
                    compression: Compression::PIZ,
                    ..Encoding::FAST_LOSSLESS
                },
                channels,
            );
            let path = dir.path().join(format!("{kind}-{w}x{h}.exr"));
            Image::from_layer(layer).write().to_file(&path).unwrap();

            let back = half_bits(&path);
            for (name, bits) in back {
                let k = ["B", "G", "R"].iter().position(|c| *c == name).unwrap();
                let want: Vec<u16> = planes[k].iter().map(|h| h.to_bits()).collect();
                let wrong = bits.iter().zip(&want).filter(|(a, b)| a != b).count();
                assert_eq!(bits.len(), n, "{kind} {w}×{h} {name}");
                assert_eq!(wrong, 0, "{kind} {w}×{h} {name}: {wrong} samples differ");
            }
        }
    }
}

/// Damaged PIZ data is an error or some decoded picture, never a panic: a
/// byte flipped at every 97th offset of an OpenEXR-written file, one file
/// per flip, through the pipeline's own reader.
#[test]
fn damaged_piz_streams_never_panic() {
    damaged_streams_never_panic("AllHalfValues.exr", 400, 97);
}

/// The same for DWAA (the patched DCT path keeps a block buffer per thread
/// across chunks: a chunk that fails midway must neither panic nor poison
/// the next read, which the undamaged read at the end checks).
#[test]
fn damaged_dwa_streams_never_panic() {
    damaged_streams_never_panic("dwaa_tree.exr", 400, 31);
    let got = half_bits(&test_file("dwaa_tree.exr"));
    for (ch, hash) in got.iter().zip(UNPATCHED_DWAA) {
        assert_eq!(fnv1a(&ch.1), hash, "{} after the damaged reads", ch.0);
    }
}

/// Reads `file` with one byte flipped every `step` bytes from `from` (past
/// the header, into the data): errors or images, never a panic, and at
/// least one flip detected.
fn damaged_streams_never_panic(file: &str, from: usize, step: usize) {
    let bytes = std::fs::read(test_file(file)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("damaged.exr");
    let (mut errors, mut read) = (0, 0);
    for at in (from..bytes.len()).step_by(step) {
        let mut b = bytes.clone();
        b[at] ^= 0x5a;
        std::fs::write(&path, &b).unwrap();
        match std::panic::catch_unwind(|| read_exr(&path)) {
            Ok(Ok(_)) => read += 1,
            Ok(Err(_)) => errors += 1,
            Err(_) => panic!("{file}: reading with byte {at} flipped panicked"),
        }
    }
    assert!(errors > 0, "{file}: no flip was detected ({read} read)");
}

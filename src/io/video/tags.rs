//! Colour tags: FFmpeg's colour enums ↔ the crate's [`Signal`](crate::colour::ycbcr::Signal) parts, the
//! documented defaults for unspecified tags, and HDR10 side data.

use crate::colour::ycbcr::{Transfer, YuvMatrix, YuvRange};
use crate::colour::{D65, Primaries, Xy};
use ffmpeg_next::color;

/// The transfer functions a video may carry, by name (the numbers that
/// make them absolute — HLG peak, SDR white — are separate options).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TransferName {
    /// SMPTE ST 2084 (HDR10), absolute.
    #[serde(alias = "smpte2084")]
    Pq,
    /// ARIB STD-B67 / BT.2100 HLG, through the BT.2100 OOTF.
    #[serde(alias = "arib-std-b67")]
    Hlg,
    /// SDR video (BT.709 / BT.601 / BT.2020 SDR tags), displayed with the
    /// BT.1886 EOTF (γ 2.4, zero black).
    #[serde(alias = "bt709")]
    Bt1886,
    /// The sRGB EOTF (IEC 61966-2-1).
    #[serde(alias = "iec61966-2-1")]
    Srgb,
    /// Linear light.
    Linear,
}

impl TransferName {
    /// The transfer with its absolute scale: `hlg_peak` for HLG, `sdr_white`
    /// for SDR, sRGB and linear.
    pub fn with_scale(self, hlg_peak: f64, sdr_white: f64) -> Transfer {
        match self {
            TransferName::Pq => Transfer::Pq,
            TransferName::Hlg => Transfer::Hlg { peak: hlg_peak },
            TransferName::Bt1886 => Transfer::Bt1886 { white: sdr_white },
            TransferName::Srgb => Transfer::Srgb { white: sdr_white },
            TransferName::Linear => Transfer::Linear { white: sdr_white },
        }
    }

    /// The name of a transfer.
    pub fn of(t: Transfer) -> Self {
        match t {
            Transfer::Pq => TransferName::Pq,
            Transfer::Hlg { .. } => TransferName::Hlg,
            Transfer::Bt1886 { .. } => TransferName::Bt1886,
            Transfer::Srgb { .. } => TransferName::Srgb,
            Transfer::Linear { .. } => TransferName::Linear,
        }
    }

    /// True for the HDR transfers (PQ, HLG).
    pub fn is_hdr(self) -> bool {
        matches!(self, TransferName::Pq | TransferName::Hlg)
    }

    /// FFmpeg's tag for this transfer.
    pub fn to_ffmpeg(self) -> color::TransferCharacteristic {
        match self {
            TransferName::Pq => color::TransferCharacteristic::SMPTE2084,
            TransferName::Hlg => color::TransferCharacteristic::ARIB_STD_B67,
            TransferName::Bt1886 => color::TransferCharacteristic::BT709,
            TransferName::Srgb => color::TransferCharacteristic::IEC61966_2_1,
            TransferName::Linear => color::TransferCharacteristic::Linear,
        }
    }
}

/// Colour primaries a video may carry, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PrimariesName {
    /// ITU-R BT.709 / sRGB.
    Bt709,
    /// ITU-R BT.2020 / BT.2100.
    Bt2020,
    /// Display P3 with D65 white (SMPTE EG 432-1; FFmpeg `smpte432`).
    #[serde(alias = "smpte432")]
    P3D65,
    /// BT.601 625-line (EBU, FFmpeg `bt470bg`).
    #[serde(alias = "bt470bg")]
    Bt601_625,
    /// BT.601 525-line (SMPTE C, FFmpeg `smpte170m`).
    #[serde(alias = "smpte170m")]
    Bt601_525,
}

/// BT.601 625-line primaries (EBU Tech 3213), D65 white.
pub const BT601_625: Primaries = Primaries {
    red: Xy::new(0.640, 0.330),
    green: Xy::new(0.290, 0.600),
    blue: Xy::new(0.150, 0.060),
    white: D65,
};

/// BT.601 525-line primaries (SMPTE 170M / SMPTE C), D65 white.
pub const BT601_525: Primaries = Primaries {
    red: Xy::new(0.630, 0.340),
    green: Xy::new(0.310, 0.595),
    blue: Xy::new(0.155, 0.070),
    white: D65,
};

impl PrimariesName {
    /// The chromaticities.
    pub fn primaries(self) -> Primaries {
        match self {
            PrimariesName::Bt709 => Primaries::BT709,
            PrimariesName::Bt2020 => Primaries::BT2020,
            PrimariesName::P3D65 => Primaries::P3_D65,
            PrimariesName::Bt601_625 => BT601_625,
            PrimariesName::Bt601_525 => BT601_525,
        }
    }

    /// The name of a set of primaries, if it is one of the known ones.
    pub fn of(p: &Primaries) -> Option<Self> {
        [
            PrimariesName::Bt709,
            PrimariesName::Bt2020,
            PrimariesName::P3D65,
            PrimariesName::Bt601_625,
            PrimariesName::Bt601_525,
        ]
        .into_iter()
        .find(|n| n.primaries().approx_eq(p))
    }

    /// FFmpeg's tag for these primaries.
    pub fn to_ffmpeg(self) -> color::Primaries {
        match self {
            PrimariesName::Bt709 => color::Primaries::BT709,
            PrimariesName::Bt2020 => color::Primaries::BT2020,
            PrimariesName::P3D65 => color::Primaries::SMPTE432,
            PrimariesName::Bt601_625 => color::Primaries::BT470BG,
            PrimariesName::Bt601_525 => color::Primaries::SMPTE170M,
        }
    }

    /// Short display name.
    pub fn label(self) -> &'static str {
        match self {
            PrimariesName::Bt709 => "BT.709",
            PrimariesName::Bt2020 => "BT.2020",
            PrimariesName::P3D65 => "P3-D65",
            PrimariesName::Bt601_625 => "BT.601-625",
            PrimariesName::Bt601_525 => "BT.601-525",
        }
    }
}

/// What the video sources accept, for error messages.
pub const SUPPORTED_MATRICES: &str = "bt2020nc, bt709, bt470bg/smpte170m (BT.601)";
/// What the video sources accept, for error messages.
pub const SUPPORTED_TRANSFERS: &str = "smpte2084 (PQ), arib-std-b67 (HLG), bt709/smpte170m/bt2020-10/bt2020-12 (SDR, BT.1886), iec61966-2-1 (sRGB), linear";
/// What the video sources accept, for error messages.
pub const SUPPORTED_PRIMARIES: &str =
    "bt2020, bt709, smpte432 (P3-D65), bt470bg (BT.601-625), smpte170m/smpte240m (BT.601-525)";

/// A tag read from a stream: absent (unspecified), known, or not supported
/// (with FFmpeg's name for it).
#[derive(Clone, Debug, PartialEq)]
pub enum Tag<T> {
    Unspecified,
    Known(T),
    Unsupported(String),
}

fn ffname(name: Option<&'static str>, fallback: &str) -> String {
    name.map(str::to_owned)
        .unwrap_or_else(|| fallback.to_owned())
}

/// FFmpeg's colour space tag as a Y'CbCr matrix.
pub fn matrix_tag(space: color::Space) -> Tag<YuvMatrix> {
    use color::Space as S;
    match space {
        S::BT709 => Tag::Known(YuvMatrix::Bt709),
        S::BT470BG | S::SMPTE170M => Tag::Known(YuvMatrix::Bt601),
        S::BT2020NCL => Tag::Known(YuvMatrix::Bt2020Ncl),
        S::Unspecified | S::Reserved => Tag::Unspecified,
        other => Tag::Unsupported(format!("{} ({other:?})", ffname(other.name(), "?"))),
    }
}

/// FFmpeg's range tag.
pub fn range_tag(range: color::Range) -> Tag<YuvRange> {
    match range {
        color::Range::MPEG => Tag::Known(YuvRange::Limited),
        color::Range::JPEG => Tag::Known(YuvRange::Full),
        _ => Tag::Unspecified,
    }
}

/// FFmpeg's transfer tag.
pub fn transfer_tag(trc: color::TransferCharacteristic) -> Tag<TransferName> {
    use color::TransferCharacteristic as T;
    match trc {
        T::SMPTE2084 => Tag::Known(TransferName::Pq),
        T::ARIB_STD_B67 => Tag::Known(TransferName::Hlg),
        T::BT709 | T::SMPTE170M | T::BT2020_10 | T::BT2020_12 => Tag::Known(TransferName::Bt1886),
        T::IEC61966_2_1 => Tag::Known(TransferName::Srgb),
        T::Linear => Tag::Known(TransferName::Linear),
        T::Unspecified | T::Reserved | T::Reserved0 => Tag::Unspecified,
        other => Tag::Unsupported(format!("{} ({other:?})", ffname(other.name(), "?"))),
    }
}

/// FFmpeg's primaries tag.
pub fn primaries_tag(p: color::Primaries) -> Tag<PrimariesName> {
    use color::Primaries as P;
    match p {
        P::BT709 => Tag::Known(PrimariesName::Bt709),
        P::BT2020 => Tag::Known(PrimariesName::Bt2020),
        P::SMPTE432 => Tag::Known(PrimariesName::P3D65),
        P::BT470BG => Tag::Known(PrimariesName::Bt601_625),
        P::SMPTE170M | P::SMPTE240M => Tag::Known(PrimariesName::Bt601_525),
        P::Unspecified | P::Reserved | P::Reserved0 => Tag::Unspecified,
        other => Tag::Unsupported(format!("{} ({other:?})", ffname(other.name(), "?"))),
    }
}

/// FFmpeg's tag for a matrix.
pub fn matrix_to_ffmpeg(m: YuvMatrix) -> color::Space {
    match m {
        YuvMatrix::Bt709 => color::Space::BT709,
        YuvMatrix::Bt601 => color::Space::SMPTE170M,
        YuvMatrix::Bt2020Ncl => color::Space::BT2020NCL,
    }
}

/// FFmpeg's tag for a range.
pub fn range_to_ffmpeg(r: YuvRange) -> color::Range {
    match r {
        YuvRange::Limited => color::Range::MPEG,
        YuvRange::Full => color::Range::JPEG,
    }
}

/// FFmpeg's name for a tag, "unspecified" when it has none.
pub fn name_or_unspecified(name: Option<&'static str>) -> String {
    ffname(name, "unspecified")
}

/// Short display name of a matrix.
pub fn matrix_label(m: YuvMatrix) -> &'static str {
    match m {
        YuvMatrix::Bt601 => "BT.601",
        YuvMatrix::Bt709 => "BT.709",
        YuvMatrix::Bt2020Ncl => "BT.2020nc",
    }
}

/// Short display name of a transfer.
pub fn transfer_label(t: Transfer) -> String {
    match t {
        Transfer::Pq => "PQ".into(),
        Transfer::Hlg { peak } => format!("HLG (peak {peak} cd/m²)"),
        Transfer::Bt1886 { white } => format!("SDR BT.1886 (white {white} cd/m²)"),
        Transfer::Srgb { white } => format!("sRGB (white {white} cd/m²)"),
        Transfer::Linear { white } => format!("linear ({white} cd/m² per unit)"),
    }
}

/// SMPTE ST 2086 mastering display colour volume.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MasteringDisplay {
    /// Red, green, blue primaries and white point, when present.
    pub primaries: Option<Primaries>,
    /// (min, max) luminance in cd/m², when present.
    pub luminance: Option<(f64, f64)>,
}

/// HDR10 static metadata found in a stream or its frames.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Hdr10Metadata {
    pub mastering: Option<MasteringDisplay>,
    /// CTA-861.3 maximum content light level, cd/m².
    pub max_cll: Option<u32>,
    /// CTA-861.3 maximum frame-average light level, cd/m².
    pub max_fall: Option<u32>,
}

impl Hdr10Metadata {
    /// The HDR10 side data of a stream (container level: MKV/MP4 boxes).
    pub fn of_stream(stream: &ffmpeg_next::Stream) -> Self {
        use ffmpeg_next::codec::packet::side_data::Type as T;
        let mut hdr10 = Hdr10Metadata::default();
        for sd in stream.side_data() {
            match sd.kind() {
                T::MasteringDisplayMetadata => hdr10.mastering = parse_mastering_display(sd.data()),
                T::ContentLightLevel => {
                    if let Some((cll, fall)) = parse_content_light(sd.data()) {
                        hdr10.max_cll = Some(cll);
                        hdr10.max_fall = Some(fall);
                    }
                }
                _ => {}
            }
        }
        hdr10
    }

    /// True when nothing was found.
    pub fn is_empty(&self) -> bool {
        self.mastering.is_none() && self.max_cll.is_none() && self.max_fall.is_none()
    }

    /// Fills what is missing here from `other`.
    pub fn merge(&mut self, other: Hdr10Metadata) {
        self.mastering = self.mastering.or(other.mastering);
        self.max_cll = self.max_cll.or(other.max_cll);
        self.max_fall = self.max_fall.or(other.max_fall);
    }

    /// Human-readable lines for `SourceInfo::notes`.
    pub fn notes(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(m) = &self.mastering {
            let mut s = String::from("HDR10 mastering display:");
            if let Some(p) = &m.primaries {
                let name = PrimariesName::of(p)
                    .map(|n| format!(" ({})", n.label()))
                    .unwrap_or_default();
                s += &format!(
                    " R({:.4},{:.4}) G({:.4},{:.4}) B({:.4},{:.4}) WP({:.4},{:.4}){name}",
                    p.red.x,
                    p.red.y,
                    p.green.x,
                    p.green.y,
                    p.blue.x,
                    p.blue.y,
                    p.white.x,
                    p.white.y
                );
            }
            if let Some((lo, hi)) = m.luminance {
                s += &format!(" luminance {lo}–{hi} cd/m²");
            }
            out.push(s);
        }
        if self.max_cll.is_some() || self.max_fall.is_some() {
            let f = |v: Option<u32>| {
                v.map(|v| format!("{v} cd/m²"))
                    .unwrap_or_else(|| "?".into())
            };
            out.push(format!(
                "HDR10 MaxCLL {}, MaxFALL {}",
                f(self.max_cll),
                f(self.max_fall)
            ));
        }
        out
    }
}

fn ints(bytes: &[u8], n: usize) -> Option<Vec<i32>> {
    (bytes.len() >= 4 * n).then(|| {
        bytes
            .chunks_exact(4)
            .take(n)
            .map(|c| i32::from_ne_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    })
}

fn ratio(num: i32, den: i32) -> Option<f64> {
    (den != 0).then(|| num as f64 / den as f64)
}

/// Parses FFmpeg's `AVMasteringDisplayMetadata` (22 native-endian `int`s:
/// r, g, b and white xy as rationals, min and max luminance as rationals,
/// `has_primaries`, `has_luminance`) without reinterpreting memory.
pub fn parse_mastering_display(bytes: &[u8]) -> Option<MasteringDisplay> {
    let v = ints(bytes, 22)?;
    let r = |i: usize| ratio(v[2 * i], v[2 * i + 1]);
    let xy = |i: usize| Some(Xy::new(r(i)?, r(i + 1)?));
    let primaries = if v[20] != 0 {
        Some(Primaries {
            red: xy(0)?,
            green: xy(2)?,
            blue: xy(4)?,
            white: xy(6)?,
        })
    } else {
        None
    };
    let luminance = if v[21] != 0 {
        Some((r(8)?, r(9)?))
    } else {
        None
    };
    (primaries.is_some() || luminance.is_some()).then_some(MasteringDisplay {
        primaries,
        luminance,
    })
}

/// FFmpeg's `AVMasteringDisplayMetadata` (SMPTE ST 2086) as bytes, the
/// inverse of [`parse_mastering_display`]: primaries R, G, B and white in
/// units of 1/50000 (as the HEVC SEI), luminance in 1/10000 cd/m².
pub fn mastering_display_bytes(p: &Primaries, min: f64, max: f64) -> Vec<u8> {
    let c = |v: f64| (v * 50_000.0).round() as i32;
    let l = |v: f64| (v * 10_000.0).round().min(i32::MAX as f64) as i32;
    let mut v: Vec<i32> = Vec::with_capacity(22);
    for xy in [p.red, p.green, p.blue, p.white] {
        v.extend([c(xy.x), 50_000, c(xy.y), 50_000]);
    }
    v.extend([l(min), 10_000, l(max), 10_000, 1, 1]);
    v.iter().flat_map(|x| x.to_ne_bytes()).collect()
}

/// FFmpeg's `AVContentLightMetadata` (CTA-861.3 MaxCLL, MaxFALL) as bytes.
pub fn content_light_bytes(max_cll: u32, max_fall: u32) -> Vec<u8> {
    [max_cll, max_fall]
        .iter()
        .flat_map(|x| x.to_ne_bytes())
        .collect()
}

/// Parses FFmpeg's `AVContentLightMetadata` (MaxCLL, MaxFALL as `unsigned`).
pub fn parse_content_light(bytes: &[u8]) -> Option<(u32, u32)> {
    let v = ints(bytes, 2)?;
    Some((v[0] as u32, v[1] as u32))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_data_parsing() {
        // R(0.708,0.292) G(0.170,0.797) B(0.131,0.046) WP(0.3127,0.329), 0.0001–1000 cd/m².
        let vals: [i32; 22] = [
            35400, 50000, 14600, 50000, 8500, 50000, 39850, 50000, 6550, 50000, 2300, 50000, 15635,
            50000, 16450, 50000, 1, 10000, 10_000_000, 10000, 1, 1,
        ];
        let bytes: Vec<u8> = vals.iter().flat_map(|v| v.to_ne_bytes()).collect();
        let m = parse_mastering_display(&bytes).unwrap();
        let p = m.primaries.unwrap();
        assert!(p.approx_eq(&Primaries::BT2020));
        assert_eq!(m.luminance, Some((0.0001, 1000.0)));
        assert!(parse_mastering_display(&bytes[..40]).is_none());
        let cll: Vec<u8> = [1000u32, 400]
            .iter()
            .flat_map(|v| v.to_ne_bytes())
            .collect();
        assert_eq!(parse_content_light(&cll), Some((1000, 400)));
        // The writers are the parsers' inverses.
        assert_eq!(
            mastering_display_bytes(&Primaries::BT2020, 0.0001, 1000.0),
            bytes
        );
        assert_eq!(content_light_bytes(1000, 400), cll);
        let md = Hdr10Metadata {
            mastering: Some(m),
            max_cll: Some(1000),
            max_fall: Some(400),
        };
        let notes = md.notes().join("\n");
        assert!(
            notes.contains("BT.2020")
                && notes.contains("1000 cd/m²")
                && notes.contains("MaxFALL 400")
        );
    }

    #[test]
    fn tags_map_both_ways() {
        for t in [
            TransferName::Pq,
            TransferName::Hlg,
            TransferName::Bt1886,
            TransferName::Srgb,
            TransferName::Linear,
        ] {
            assert_eq!(transfer_tag(t.to_ffmpeg()), Tag::Known(t));
        }
        for p in [
            PrimariesName::Bt709,
            PrimariesName::Bt2020,
            PrimariesName::P3D65,
            PrimariesName::Bt601_625,
            PrimariesName::Bt601_525,
        ] {
            assert_eq!(primaries_tag(p.to_ffmpeg()), Tag::Known(p));
            assert_eq!(PrimariesName::of(&p.primaries()), Some(p));
        }
        for m in [YuvMatrix::Bt709, YuvMatrix::Bt601, YuvMatrix::Bt2020Ncl] {
            assert_eq!(matrix_tag(matrix_to_ffmpeg(m)), Tag::Known(m));
        }
        assert!(
            matches!(transfer_tag(color::TransferCharacteristic::GAMMA28), Tag::Unsupported(n) if n == "bt470bg (GAMMA28)")
        );
        assert!(matches!(
            primaries_tag(color::Primaries::SMPTE431),
            Tag::Unsupported(_)
        ));
        assert_eq!(
            transfer_tag(color::TransferCharacteristic::Unspecified),
            Tag::Unspecified
        );
    }
}

/// The four colour tags as FFmpeg's enums: matrix, range, transfer, primaries.
pub type ColourTagSet = (
    color::Space,
    color::Range,
    color::TransferCharacteristic,
    color::Primaries,
);

/// Colour tags from their integer values, a value outside FFmpeg's enums
/// taken as unspecified. Reading such a value as ffmpeg-next's enum (its
/// `color_space()` and the others) is undefined behaviour: fuzzing found
/// Matroska files whose colour elements hold such values, and the match on
/// the enum then jumped anywhere (a crash in `matrix_tag`).
pub fn sane_colour_tags(space: u32, range: u32, trc: u32, prim: u32) -> ColourTagSet {
    use ffmpeg_next::ffi;
    // SAFETY: each value is checked to be a discriminant of its
    // `#[repr(u32)]` enum (contiguous from 0 to NB−1, primaries with the gap
    // 13–21) before it is transmuted.
    unsafe {
        (
            if space < ffi::AVColorSpace::AVCOL_SPC_NB as u32 {
                std::mem::transmute::<u32, ffi::AVColorSpace>(space).into()
            } else {
                color::Space::Unspecified
            },
            if range < ffi::AVColorRange::AVCOL_RANGE_NB as u32 {
                std::mem::transmute::<u32, ffi::AVColorRange>(range).into()
            } else {
                color::Range::Unspecified
            },
            if trc < ffi::AVColorTransferCharacteristic::AVCOL_TRC_NB as u32 {
                std::mem::transmute::<u32, ffi::AVColorTransferCharacteristic>(trc).into()
            } else {
                color::TransferCharacteristic::Unspecified
            },
            if prim <= ffi::AVColorPrimaries::AVCOL_PRI_SMPTE432 as u32
                || prim == ffi::AVColorPrimaries::AVCOL_PRI_EBU3213 as u32
            {
                std::mem::transmute::<u32, ffi::AVColorPrimaries>(prim).into()
            } else {
                color::Primaries::Unspecified
            },
        )
    }
}

/// Reads an enum field as the integer it holds.
///
/// # Safety
/// `field` points to a live 4-byte field.
unsafe fn raw_u32<T>(field: *const T) -> u32 {
    // SAFETY: forwarded; the field is 4 bytes of any value.
    unsafe { std::ptr::read_unaligned(field as *const u32) }
}

/// The colour tags a decoder read from the container.
pub fn context_colour_tags(ctx: &ffmpeg_next::codec::Context) -> ColourTagSet {
    // SAFETY: the context is open and alive; its four enum fields are read
    // as integers, never as enums.
    unsafe {
        let p = ctx.as_ptr();
        sane_colour_tags(
            raw_u32(&raw const (*p).colorspace),
            raw_u32(&raw const (*p).color_range),
            raw_u32(&raw const (*p).color_trc),
            raw_u32(&raw const (*p).color_primaries),
        )
    }
}

/// The colour tags of a decoded picture.
pub fn frame_colour_tags(f: &ffmpeg_next::frame::Video) -> ColourTagSet {
    // SAFETY: as for `context_colour_tags`, on the frame.
    unsafe {
        let p = f.as_ptr();
        sane_colour_tags(
            raw_u32(&raw const (*p).colorspace),
            raw_u32(&raw const (*p).color_range),
            raw_u32(&raw const (*p).color_trc),
            raw_u32(&raw const (*p).color_primaries),
        )
    }
}

#[cfg(test)]
mod sane_tests {
    use super::*;

    #[test]
    fn colour_tags_outside_ffmpegs_enums_are_unspecified() {
        let t = sane_colour_tags(9, 1, 16, 9);
        assert_eq!(
            t,
            (
                color::Space::BT2020NCL,
                color::Range::MPEG,
                color::TransferCharacteristic::SMPTE2084,
                color::Primaries::BT2020
            )
        );
        let bad = sane_colour_tags(200, 7, 99, 17);
        assert_eq!(
            bad,
            (
                color::Space::Unspecified,
                color::Range::Unspecified,
                color::TransferCharacteristic::Unspecified,
                color::Primaries::Unspecified
            )
        );
        assert_eq!(sane_colour_tags(2, 0, 2, 22).3, color::Primaries::EBU3213);
        assert_eq!(
            sane_colour_tags(u32::MAX, u32::MAX, u32::MAX, u32::MAX).0,
            color::Space::Unspecified
        );
    }
}

//! What the video sink writes: codec, container, signal, HDR10 metadata,
//! as the pipeline's YAML gives them.

use super::super::tags::{PrimariesName, TransferName};
use crate::colour::ycbcr::{YuvMatrix, YuvRange};
use crate::io::frame::Chroma;
use std::path::Path;

/// The encoder.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VideoCodec {
    /// H.264 through libx264 (8-bit; 10-bit where the library has it).
    #[default]
    #[serde(alias = "h264", alias = "x264")]
    Libx264,
    /// H.265/HEVC through libx265 (8 or 10 bit).
    #[serde(alias = "hevc", alias = "h265", alias = "x265")]
    Libx265,
    /// Apple ProRes 422 HQ through `prores_ks`: 10-bit 4:2:2, intra only, in
    /// MOV or Matroska (the post-production intermediate).
    #[serde(alias = "prores_ks", alias = "prores-ks")]
    Prores,
}

impl VideoCodec {
    pub(crate) fn encoder_name(self) -> &'static str {
        match self {
            VideoCodec::Libx264 => "libx264",
            VideoCodec::Libx265 => "libx265",
            VideoCodec::Prores => "prores_ks",
        }
    }

    /// The chroma subsampling the codec is written with.
    pub fn chroma(self) -> Chroma {
        match self {
            VideoCodec::Prores => Chroma::Cs422,
            _ => Chroma::Cs420,
        }
    }
}

/// The container, chosen from the output file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Container {
    /// `.mp4`, `.m4v`: keeps the input time base (exact timestamps) up to
    /// [`MP4_MAX_TIMESCALE`] ticks per second; finer bases are rounded to it.
    Mp4,
    /// `.mkv`: Matroska stores milliseconds; timestamps that are not whole
    /// milliseconds are rounded (counted, see [`VideoSink::rounded_timestamps`]).
    Matroska,
    /// `.mov`: as `.mp4`.
    Mov,
    /// `.nut`: keeps any time base exactly; the video-only segments of a
    /// split run (`docs/SCALE.md`), joined into one of the others.
    Nut,
}

/// What the sink writes, for error messages.
pub(crate) const SUPPORTED_CONTAINERS: &str =
    ".mp4 / .m4v (MP4), .mkv (Matroska), .mov (QuickTime), .nut (NUT)";

impl Container {
    /// The container for a file name's extension.
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_string_lossy().to_ascii_lowercase();
        match ext.as_str() {
            "mp4" | "m4v" => Some(Container::Mp4),
            "mkv" => Some(Container::Matroska),
            "mov" => Some(Container::Mov),
            "nut" => Some(Container::Nut),
            _ => None,
        }
    }

    /// FFmpeg's name of the muxer.
    pub fn muxer(self) -> &'static str {
        match self {
            Container::Mp4 => "mp4",
            Container::Matroska => "matroska",
            Container::Mov => "mov",
            Container::Nut => "nut",
        }
    }
}

/// The signal written into the stream and its tags.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSignal {
    /// Transfer tag: `bt1886` (SDR BT.709, default), `srgb`, `pq`, `hlg` or `linear`.
    pub transfer: TransferName,
    /// Primaries tag: `bt709` (default), `bt2020`, `p3-d65`, `bt601-625`, `bt601-525`.
    pub primaries: PrimariesName,
    /// Y'CbCr matrix: `bt709` (default), `bt601` or `bt2020-ncl`.
    pub matrix: YuvMatrix,
    /// Code range: `limited` (default) or `full`.
    pub range: YuvRange,
    /// Nominal peak (cd/m²) for HLG, used by [`VideoSink::signal`]. Default 1000.
    pub hlg_peak: f64,
    /// Code white (cd/m²) for SDR, used by [`VideoSink::signal`]. Default 100.
    pub sdr_white: f64,
}

impl Default for OutputSignal {
    fn default() -> Self {
        OutputSignal {
            transfer: TransferName::Bt1886,
            primaries: PrimariesName::Bt709,
            matrix: YuvMatrix::Bt709,
            range: YuvRange::Limited,
            hlg_peak: crate::colour::ycbcr::Transfer::HLG_DEFAULT_PEAK,
            sdr_white: crate::colour::ycbcr::Transfer::SDR_DEFAULT_WHITE,
        }
    }
}

impl OutputSignal {
    /// HDR10: PQ, BT.2020 primaries and matrix, limited range.
    pub fn pq_bt2020() -> Self {
        OutputSignal {
            transfer: TransferName::Pq,
            primaries: PrimariesName::Bt2020,
            matrix: YuvMatrix::Bt2020Ncl,
            ..Default::default()
        }
    }

    /// HLG, BT.2020 primaries and matrix, limited range.
    pub fn hlg_bt2020() -> Self {
        OutputSignal {
            transfer: TransferName::Hlg,
            ..Self::pq_bt2020()
        }
    }
}

/// SMPTE ST 2086 mastering display metadata to write (libx265 only).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MasteringDisplayOptions {
    /// The mastering display's primaries (its white is D65).
    pub primaries: PrimariesName,
    /// Minimum luminance, cd/m².
    pub min_luminance: f64,
    /// Maximum luminance, cd/m².
    pub max_luminance: f64,
}

/// Options of [`VideoSink`], as the pipeline's YAML gives them.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VideoSinkOptions {
    /// `libx264` (default; alias `h264`) or `libx265` (alias `hevc`).
    pub codec: VideoCodec,
    /// Constant rate factor (lower is better; x264/x265 scale). Default 18.
    pub crf: f32,
    /// Encoder preset: `ultrafast` … `medium` (default) … `veryslow`.
    pub preset: String,
    /// Bits per sample: 8 (yuv420p, default) or 10 (yuv420p10le; libx265,
    /// and libx264 builds that have it).
    pub bits: u32,
    /// Mathematically lossless coding (x264 `qp 0`, x265 `lossless=1`);
    /// `crf` is then ignored. Default false.
    pub lossless: bool,
    /// Output signal and colour tags. Default BT.709 SDR, limited range.
    pub signal: OutputSignal,
    /// HDR10 mastering display metadata (SEI, libx265 only). Default none.
    pub mastering_display: Option<MasteringDisplayOptions>,
    /// HDR10 MaxCLL in cd/m² (SEI, libx265 only; needs `max_fall`). Default none.
    pub max_cll: Option<u32>,
    /// HDR10 MaxFALL in cd/m² (SEI, libx265 only; needs `max_cll`). Default none.
    pub max_fall: Option<u32>,
    /// MP4/MOV: move the index to the front when finishing (web playback;
    /// a second pass over the file). Default false.
    pub faststart: bool,
    /// Encoder threads; 0 lets the encoder choose. Default 0.
    pub threads: u32,
    /// Keep the input's absolute timestamps (a video input's first frame at
    /// its own time) instead of starting the output at 0. Default false.
    pub keep_start_time: bool,
    /// `max_cll`/`max_fall` are an upper bound (the display's peak: the
    /// stream is written in one pass): measure the light level of the
    /// frames written and log both at the end. Set by the pipeline for
    /// PQ/HLG displays.
    #[serde(skip)]
    pub measure_light_level: bool,
}

impl VideoSinkOptions {
    /// What the sink made from these options takes.
    pub fn format(&self) -> crate::io::OutputFormat {
        use crate::model::{Encoding, OutputEncoding};
        let encoding = match self.signal.transfer {
            TransferName::Srgb => OutputEncoding::Sdr(Encoding::Srgb),
            TransferName::Pq => OutputEncoding::Pq,
            TransferName::Hlg => OutputEncoding::Hlg,
            _ => OutputEncoding::Sdr(Encoding::Bt1886),
        };
        crate::io::OutputFormat::Yuv {
            bits: self.bits,
            chroma: self.codec.chroma(),
            encoding,
        }
    }
}

impl Default for VideoSinkOptions {
    fn default() -> Self {
        VideoSinkOptions {
            codec: VideoCodec::Libx264,
            crf: 18.0,
            preset: "medium".into(),
            bits: 8,
            lossless: false,
            signal: OutputSignal::default(),
            mastering_display: None,
            max_cll: None,
            max_fall: None,
            faststart: false,
            threads: 0,
            keep_start_time: false,
            measure_light_level: false,
        }
    }
}

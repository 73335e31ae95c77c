//! The pipeline file's schema: the YAML value types (`workers`,
//! `scene_white`) and the `*File` structs serde reads, before validation
//! (`super` resolves them into a [`super::PipelineSpec`]).

use super::*;

// ---------------------------------------------------------------------------
// Scalar helpers

/// `workers: auto | N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Workers {
    #[default]
    Auto,
    Count(u64),
}

impl<'de> Deserialize<'de> for Workers {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Workers;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("`auto` or a number of worker threads")
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Workers, E> {
                Ok(Workers::Count(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Workers, E> {
                u64::try_from(v).map(Workers::Count).map_err(|_| {
                    E::custom(format!(
                        "{v} workers is not possible; expected `auto` or N ≥ 1"
                    ))
                })
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Workers, E> {
                match v {
                    "auto" => Ok(Workers::Auto),
                    _ => Err(E::custom(format!(
                        "'{v}': expected `auto` or a number of worker threads"
                    ))),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// `model.scene_white`: `auto`, `estimate`, `file`, `d65` or a chromaticity `[x, y]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WhitePoint(pub SceneWhite);

impl<'de> Deserialize<'de> for WhitePoint {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = WhitePoint;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("`auto`, `estimate`, `file`, `d65` or a chromaticity [x, y]")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<WhitePoint, E> {
                match v.to_ascii_lowercase().as_str() {
                    "auto" => Ok(WhitePoint(SceneWhite::Auto)),
                    "estimate" => Ok(WhitePoint(SceneWhite::Estimate)),
                    "file" => Ok(WhitePoint(SceneWhite::File)),
                    "d65" => Ok(WhitePoint(SceneWhite::Fixed(crate::colour::D65))),
                    _ => Err(E::custom(format!(
                        "'{v}': expected auto, estimate, file, d65 or [x, y]"
                    ))),
                }
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, mut a: A) -> Result<WhitePoint, A::Error> {
                let x: f64 = a
                    .next_element()?
                    .ok_or_else(|| de::Error::custom("expected [x, y]"))?;
                let y: f64 = a
                    .next_element()?
                    .ok_or_else(|| de::Error::custom("expected [x, y]"))?;
                if a.next_element::<f64>()?.is_some() {
                    return Err(de::Error::custom("expected exactly two numbers [x, y]"));
                }
                if !(x > 0.0 && y > 0.0 && x + y < 1.0) {
                    return Err(de::Error::custom(format!(
                        "[{x}, {y}] is not a chromaticity"
                    )));
                }
                Ok(WhitePoint(SceneWhite::Fixed(Xy::new(x, y))))
            }
        }
        d.deserialize_any(V)
    }
}

/// `model.stat_stride`: a number or `auto` (checked in `model_spec`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StrideField {
    Number(u64),
    Auto,
}

impl<'de> Deserialize<'de> for StrideField {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = StrideField;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a whole number 1–64 or `auto`")
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<StrideField, E> {
                Ok(StrideField::Number(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<StrideField, E> {
                Err(E::custom(format!("{v}: expected 1–64 or auto")))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<StrideField, E> {
                Err(E::custom(format!(
                    "{v}: expected a whole number 1–64 or auto"
                )))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<StrideField, E> {
                if v.eq_ignore_ascii_case("auto") {
                    Ok(StrideField::Auto)
                } else {
                    Err(E::custom(format!("'{v}': expected 1–64 or auto")))
                }
            }
        }
        d.deserialize_any(V)
    }
}

// ---------------------------------------------------------------------------
// The file's schema

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum InputKind {
    Video,
    ExrSequence,
    HdrSequence,
    Synthetic,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum OutputKind {
    Video,
    ExrSequence,
    PngSequence,
    Null,
}

#[derive(Deserialize)]
pub(super) struct KindOnly<K> {
    pub(super) kind: Spanned<K>,
}

#[derive(Deserialize)]
pub(super) struct Probe {
    pub(super) input: KindOnly<InputKind>,
    pub(super) output: KindOnly<OutputKind>,
}

/// `input: { kind: video, … }` (fields of [`VideoSourceOptions`]).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct VideoInputFile {
    pub kind: Spanned<InputKind>,
    pub path: Spanned<PathBuf>,
    pub matrix: Option<YuvMatrix>,
    pub range: Option<YuvRange>,
    pub transfer: Option<TransferName>,
    pub primaries: Option<PrimariesName>,
    pub hlg_peak: Option<Spanned<f64>>,
    pub sdr_white: Option<Spanned<f64>>,
    pub on_error: Option<ErrorPolicy>,
    pub allow_duplicate_timestamps: Option<bool>,
    pub threads: Option<u32>,
}

/// `input: { kind: exr-sequence | hdr-sequence, … }` (fields of [`SequenceSourceOptions`]).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct SequenceInputFile {
    pub kind: Spanned<InputKind>,
    /// Frame pattern: `f_%04d.exr` or `f_####.exr`.
    pub path: Spanned<String>,
    pub start: Option<u64>,
    pub count: Option<Spanned<u64>>,
    pub end: Option<u64>,
    pub fps: Option<Spanned<FrameRate>>,
    /// CSV with a `pts_s` column, one row per frame.
    pub timestamps: Option<Spanned<PathBuf>>,
    /// cd/m² per unit for relative data.
    pub luminance_scale: Option<Spanned<f64>>,
    pub allow_duplicate_timestamps: Option<bool>,
    /// OpenEXR multi-part frames: the part, by name or index (`part: 4`,
    /// `part: rgba_left`).
    #[serde(default, deserialize_with = "crate::io::exr::part_name")]
    pub part: Option<String>,
    /// OpenEXR multi-view frames: the view, e.g. `left`.
    pub view: Option<Spanned<String>>,
}

/// `input: { kind: synthetic, scene: tunnel | dark-room, … }`
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct SyntheticInputFile {
    pub kind: Spanned<InputKind>,
    pub scene: Spanned<Scene>,
    pub width: Option<Spanned<usize>>,
    pub height: Option<Spanned<usize>>,
    pub duration_s: Option<Spanned<ExactSeconds>>,
    pub fps: Option<Spanned<FrameRate>>,
    /// Explicit frame times in seconds (instead of `fps` and `duration_s`).
    pub timestamps_s: Option<Spanned<Vec<ExactSeconds>>>,
    /// The tunnel's own parameters (walking speed, luminances, …).
    pub tunnel: Option<Spanned<TunnelParams>>,
    /// The dark room's own parameters (direction, luminances, …).
    pub dark_room: Option<Spanned<DarkRoomParams>>,
    /// The illuminant-switch scene's own parameters (luminance, switch times).
    pub illuminant_switch: Option<Spanned<IlluminantParams>>,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Scene {
    Tunnel,
    DarkRoom,
    IlluminantSwitch,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum InitKind {
    Steady,
    Dark,
    Given,
}

/// `model:`
#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    pub init: Option<Spanned<InitKind>>,
    pub a_cone: Option<Spanned<f64>>,
    pub a_rod: Option<Spanned<f64>>,
    pub b_cone: Option<Spanned<f64>>,
    pub b_rod: Option<Spanned<f64>>,
    /// For `init: dark|given`: time from stimulus onset to the first frame, s.
    pub onset_s: Option<Spanned<f64>>,
    /// Scene white for von Kries (default `auto`: the source's, else estimated).
    pub scene_white: Option<Spanned<WhitePoint>>,
    /// Chromatic adaptation over time and its degree (estimated whites only).
    pub chromatic: Option<Spanned<ChromaticParams>>,
    /// The statistic from one pixel per N × N cell: N or `auto` (default 1).
    pub stat_stride: Option<Spanned<StrideField>>,
    /// The model's constants (time constants, half-bleach levels, …).
    pub constants: Option<Spanned<ModelParams>>,
}

/// `display:`
#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct DisplayFile {
    /// `sdr`, `hdr10-1000`, `hlg-1000`: every key below, which override it.
    pub preset: Option<Spanned<DisplayPreset>>,
    pub primaries: Option<Spanned<DisplayPrimaries>>,
    pub transfer: Option<Spanned<DisplayTransfer>>,
    pub peak: Option<Spanned<f64>>,
    pub black: Option<Spanned<f64>>,
    pub flare: Option<Spanned<f64>>,
    pub adaptation: Option<Spanned<f64>>,
}

/// `output: { kind: video, … }` (fields of [`VideoSinkOptions`]).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct VideoOutputFile {
    pub kind: Spanned<OutputKind>,
    pub path: Spanned<PathBuf>,
    pub codec: Option<Spanned<VideoCodec>>,
    pub crf: Option<Spanned<f32>>,
    pub preset: Option<Spanned<String>>,
    /// 8 (default) or 10 (libx265 only).
    pub bits: Option<Spanned<u32>>,
    pub lossless: Option<bool>,
    pub faststart: Option<bool>,
    pub threads: Option<u32>,
    /// Keep the input's absolute timestamps instead of starting at 0.
    pub keep_start_time: Option<bool>,
}

/// `output: { kind: exr-sequence | png-sequence, … }`
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct SequenceOutputFile {
    pub kind: Spanned<OutputKind>,
    pub path: Spanned<String>,
    pub start: Option<u64>,
    /// EXR only.
    pub values: Option<Spanned<ExrValues>>,
    /// EXR only.
    pub sample_type: Option<Spanned<SampleType>>,
    /// EXR only.
    pub compression: Option<Spanned<ExrCompression>>,
    /// PNG only: 8 (default) or 16.
    pub bits: Option<Spanned<u32>>,
    pub encoding: Option<Spanned<Encoding>>,
    /// Where to write the frames' timestamps CSV (default: next to the frames).
    pub timestamps: Option<PathBuf>,
}

/// `output: { kind: null }`
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct NullOutputFile {
    pub kind: Spanned<OutputKind>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct PipelineFile<I, O> {
    pub(super) input: I,
    #[serde(default)]
    pub(super) model: ModelFile,
    #[serde(default)]
    pub(super) display: DisplayFile,
    pub(super) output: O,
    pub(super) trace: Option<Spanned<PathBuf>>,
    /// A PNG plot of the trace, drawn after the run (needs `trace`).
    pub(super) plot: Option<Spanned<PathBuf>>,
    pub(super) workers: Option<Spanned<Workers>>,
    pub(super) queue: Option<Spanned<u64>>,
    /// Tone-mapping strategy: `{ mode: auto | reference | simd | lut, max_delta_e: 0.5 }`.
    pub(super) kernel: Option<Spanned<KernelConfig>>,
    /// The input's other streams, chapters and metadata (video to video).
    pub(super) streams: Option<Spanned<StreamsOptions>>,
}

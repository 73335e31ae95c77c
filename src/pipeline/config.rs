//! YAML pipeline files: schema, parsing with exact error locations, `--set`
//! overrides, validation and path resolution.
//!
//! Parsing is two-pass so that every error carries a line and column: the
//! first pass reads only `input.kind` and `output.kind`; the second
//! deserialises the whole file into the structs of those kinds (plain
//! structs with `deny_unknown_fields`, never serde's buffered tagged enums,
//! which lose locations). Values that are valid YAML but impossible (a
//! negative peak, fps 0, a missing input file) are checked afterwards
//! against their recorded spans.
//!
//! Every key is documented in `docs/PIPELINES.md`.

use crate::colour::Xy;
use crate::model::{AdaptationState, Display, Encoding, Init, ModelParams};
use crate::units::Seconds;
use serde::Deserialize;
use serde::de::{self, Deserializer, Visitor};
use serde_saphyr::Spanned;
use std::fmt;
use std::path::{Path, PathBuf};

/// A configuration error: file, line, column and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}:{column}: {message}{}", snippet.as_deref().map(|s| format!("\n{s}")).unwrap_or_default())]
pub struct ConfigError {
    pub file: String,
    pub line: u64,
    pub column: u64,
    pub message: String,
    /// The offending lines, rendered, when available.
    pub snippet: Option<String>,
}

impl ConfigError {
    fn at<T>(file: &str, s: &Spanned<T>, message: impl Into<String>) -> Self {
        Self::at_pos(file, pos(s), message)
    }

    fn at_pos(file: &str, (line, column): (u64, u64), message: impl Into<String>) -> Self {
        ConfigError {
            file: file.to_string(),
            line,
            column,
            message: message.into(),
            snippet: None,
        }
    }

    fn from_yaml(file: &str, e: &serde_saphyr::Error) -> Self {
        let (line, column) = e
            .location()
            .map(|l| (l.line(), l.column()))
            .unwrap_or((1, 1));
        // The rendered error starts with "error: line L column C: message"
        // and continues with a snippet; keep the message and the snippet.
        let opts = serde_saphyr::render_options! { source_name: Some(file) };
        let rendered = e.render_with_options(opts);
        let mut lines = rendered.lines();
        let first = lines.next().unwrap_or_default();
        let message = first
            .split_once(": ")
            .map(|(_, rest)| rest)
            .unwrap_or(first)
            .trim_start_matches(&format!("line {line} column {column}: "))
            .to_string();
        let rest: Vec<&str> = lines.collect();
        ConfigError {
            file: file.to_string(),
            line,
            column,
            message,
            snippet: (!rest.is_empty()).then(|| rest.join("\n")),
        }
    }
}

/// (line, column) of a spanned value.
fn pos<T>(s: &Spanned<T>) -> (u64, u64) {
    (s.referenced.line(), s.referenced.column())
}

// ---------------------------------------------------------------------------
// Scalar helpers

/// A rate or a frame rate as an exact fraction: `30`, `"24000/1001"`, `29.97`
/// (a decimal is read exactly as written: 29.97 = 2997/100).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rate {
    pub num: i64,
    pub den: i64,
}

impl Rate {
    pub fn as_f64(self) -> f64 {
        self.num as f64 / self.den as f64
    }

    /// Parses `N`, `N/D` or a decimal, exactly.
    pub fn parse(s: &str) -> Result<Rate, String> {
        let s = s.trim();
        let bad = || format!("'{s}' is not a rate: expected N, N/D (e.g. 24000/1001) or a decimal");
        if let Some((n, d)) = s.split_once('/') {
            let n: i64 = n.trim().parse().map_err(|_| bad())?;
            let d: i64 = d.trim().parse().map_err(|_| bad())?;
            if d == 0 {
                return Err(format!("'{s}': the denominator is 0"));
            }
            return Ok(Rate { num: n, den: d });
        }
        let (int, frac) = s.split_once('.').unwrap_or((s, ""));
        if frac.len() > 9 || int.is_empty() && frac.is_empty() {
            return Err(bad());
        }
        let digits = format!("{int}{frac}");
        let num: i64 = digits.parse().map_err(|_| bad())?;
        Ok(Rate {
            num,
            den: 10i64.pow(frac.len() as u32),
        })
    }
}

impl<'de> Deserialize<'de> for Rate {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Rate;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a rate: N, \"N/D\" (e.g. \"24000/1001\") or a decimal")
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Rate, E> {
                i64::try_from(v)
                    .map(|num| Rate { num, den: 1 })
                    .map_err(|_| E::custom("rate too large"))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Rate, E> {
                Ok(Rate { num: v, den: 1 })
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Rate, E> {
                // The shortest decimal that round-trips is what the user wrote.
                Rate::parse(&format!("{v}")).map_err(E::custom)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Rate, E> {
                Rate::parse(v).map_err(E::custom)
            }
        }
        d.deserialize_any(V)
    }
}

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

/// A chromaticity written `[x, y]` or `d65`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WhitePoint(pub Xy);

impl<'de> Deserialize<'de> for WhitePoint {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = WhitePoint;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("`d65` or a chromaticity [x, y]")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<WhitePoint, E> {
                match v.to_ascii_lowercase().as_str() {
                    "d65" => Ok(WhitePoint(crate::colour::D65)),
                    _ => Err(E::custom(format!("'{v}': expected `d65` or [x, y]"))),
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
                Ok(WhitePoint(Xy::new(x, y)))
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
struct KindOnly<K> {
    kind: Spanned<K>,
}

#[derive(Deserialize)]
struct Probe {
    input: KindOnly<InputKind>,
    output: KindOnly<OutputKind>,
}

/// `on_error:` policy of a source.
#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ErrorPolicy {
    /// Stop at the first undecodable frame (exit non-zero, output kept as partial).
    #[default]
    Fail,
    /// Skip undecodable frames with a warning.
    Skip,
}

/// `input: { kind: video, … }`
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct VideoInputFile {
    pub kind: Spanned<InputKind>,
    pub path: Spanned<PathBuf>,
    /// Nominal peak of the HLG display, cd/m² (default 1000).
    pub hlg_peak: Option<Spanned<f64>>,
    /// Luminance of SDR code white, cd/m² (default 100).
    pub sdr_white: Option<Spanned<f64>>,
    /// Override the stream's transfer tag: pq | hlg | bt1886 | srgb.
    pub transfer: Option<Spanned<String>>,
    /// Override the stream's primaries: bt709 | bt2020 | p3-d65.
    pub primaries: Option<Spanned<String>>,
    /// Override the stream's matrix: bt601 | bt709 | bt2020nc.
    pub matrix: Option<Spanned<String>>,
    /// Override the stream's range: limited | full.
    pub range: Option<Spanned<String>>,
    #[serde(default)]
    pub on_error: ErrorPolicy,
    #[serde(default)]
    pub allow_duplicate_timestamps: bool,
}

/// `input: { kind: exr-sequence | hdr-sequence, … }`
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct SequenceInputFile {
    pub kind: Spanned<InputKind>,
    /// Frame pattern: `f_%04d.exr` or `f_####.exr`.
    pub path: Spanned<String>,
    pub start: Option<Spanned<i64>>,
    pub count: Option<Spanned<u64>>,
    pub fps: Option<Spanned<Rate>>,
    /// CSV with header `pts_s`, one row per frame.
    pub timestamps: Option<Spanned<PathBuf>>,
    /// cd/m² per unit for relative data.
    pub luminance_scale: Option<Spanned<f64>>,
    #[serde(default)]
    pub allow_duplicate_timestamps: bool,
}

/// `input: { kind: synthetic, … }`
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct SyntheticInputFile {
    pub kind: Spanned<InputKind>,
    pub scene: Spanned<Scene>,
    pub width: Option<Spanned<u32>>,
    pub height: Option<Spanned<u32>>,
    pub duration_s: Option<Spanned<f64>>,
    pub fps: Option<Spanned<Rate>>,
    /// Explicit frame times in seconds (instead of `fps` and `duration_s`).
    pub timestamps: Option<Spanned<Vec<f64>>>,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Scene {
    Tunnel,
    DarkRoom,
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
    /// Scene white for von Kries (default: the source's, else D65).
    pub scene_white: Option<Spanned<WhitePoint>>,
    /// Sample every N-th pixel of every N-th row for the statistic (default 1).
    pub stat_stride: Option<Spanned<u64>>,
    /// The model's constants (time constants, half-bleach levels, …).
    pub constants: Option<Spanned<ModelParams>>,
}

/// `display:`
#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct DisplayFile {
    pub peak: Option<Spanned<f64>>,
    pub black: Option<Spanned<f64>>,
    pub flare: Option<Spanned<f64>>,
    pub adaptation: Option<Spanned<f64>>,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Codec {
    #[serde(rename = "libx264")]
    X264,
    #[serde(rename = "libx265")]
    X265,
}

/// `output: { kind: video, … }`
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct VideoOutputFile {
    pub kind: Spanned<OutputKind>,
    pub path: Spanned<PathBuf>,
    pub codec: Option<Spanned<Codec>>,
    pub crf: Option<Spanned<u32>>,
    pub preset: Option<Spanned<String>>,
    /// 8 (default) or 10 (libx265 only).
    pub bits: Option<Spanned<u32>>,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ExrValues {
    /// Linear BT.709 RGB relative to the display peak, after gamut mapping.
    #[default]
    DisplayLinear,
    /// The encoded signal values (sRGB or BT.1886), 0–1.
    Encoded,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SampleType {
    #[default]
    Half,
    Float,
}

/// `output: { kind: exr-sequence | png-sequence, … }`
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct SequenceOutputFile {
    pub kind: Spanned<OutputKind>,
    pub path: Spanned<String>,
    /// EXR only.
    pub values: Option<Spanned<ExrValues>>,
    /// EXR only.
    pub sample: Option<Spanned<SampleType>>,
    /// PNG only: 8 (default) or 16.
    pub bits: Option<Spanned<u32>>,
    pub encoding: Option<Spanned<Encoding>>,
}

/// `output: { kind: null }`
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct NullOutputFile {
    pub kind: Spanned<OutputKind>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct PipelineFile<I, O> {
    input: I,
    #[serde(default)]
    model: ModelFile,
    #[serde(default)]
    display: DisplayFile,
    output: O,
    trace: Option<Spanned<PathBuf>>,
    workers: Option<Spanned<Workers>>,
    queue: Option<Spanned<u64>>,
}

// ---------------------------------------------------------------------------
// The validated, resolved pipeline

/// What to read.
#[derive(Clone, Debug, PartialEq)]
pub enum InputSpec {
    Video {
        path: PathBuf,
        hlg_peak: f64,
        sdr_white: f64,
        transfer: Option<String>,
        primaries: Option<String>,
        matrix: Option<String>,
        range: Option<String>,
        on_error: ErrorPolicy,
        allow_duplicate_timestamps: bool,
    },
    Sequence {
        /// Radiance `.hdr` frames instead of OpenEXR.
        hdr: bool,
        pattern: PathBuf,
        start: Option<i64>,
        count: Option<u64>,
        timing: SequenceTiming,
        luminance_scale: Option<f64>,
        allow_duplicate_timestamps: bool,
    },
    Synthetic {
        scene: Scene,
        width: Option<u32>,
        height: Option<u32>,
        duration_s: Option<f64>,
        fps: Option<Rate>,
        timestamps: Option<Vec<f64>>,
    },
}

/// Where a sequence's timestamps come from.
#[derive(Clone, Debug, PartialEq)]
pub enum SequenceTiming {
    Fps(Rate),
    Csv(PathBuf),
    /// The EXR `framesPerSecond` attribute of the first frame.
    FromFile,
}

/// Where to write.
#[derive(Clone, Debug, PartialEq)]
pub enum OutputSpec {
    Video {
        path: PathBuf,
        codec: Codec,
        crf: u32,
        preset: String,
        bits: u32,
    },
    ExrSequence {
        pattern: PathBuf,
        values: ExrValues,
        sample: SampleType,
        encoding: Encoding,
    },
    PngSequence {
        pattern: PathBuf,
        bits: u32,
        encoding: Encoding,
    },
    Null,
}

/// The model section, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelSpec {
    pub params: ModelParams,
    pub init: Init,
    pub onset: Seconds,
    pub scene_white: Option<Xy>,
    pub stat_stride: usize,
}

/// A validated pipeline with every path absolute or relative to the current
/// directory (file paths were resolved against the YAML file's folder).
#[derive(Clone, Debug, PartialEq)]
pub struct PipelineSpec {
    /// The YAML file this came from (for messages).
    pub source: String,
    pub input: InputSpec,
    pub model: ModelSpec,
    pub display: Display,
    pub output: OutputSpec,
    pub trace: Option<PathBuf>,
    /// Tone-mapping worker threads.
    pub workers: usize,
    /// Capacity of every channel between stages, in frames.
    pub queue: usize,
}

/// Default channel capacity between stages, in frames.
pub const DEFAULT_QUEUE: usize = 4;
/// Largest accepted `queue:`.
pub const MAX_QUEUE: u64 = 1024;
/// Largest accepted `workers:`.
pub const MAX_WORKERS: u64 = 256;

// ---------------------------------------------------------------------------
// Loading

/// Reads, overrides (`--set key.path=value`), parses and validates a pipeline file.
pub fn load(path: &Path, sets: &[String]) -> Result<PipelineSpec, ConfigError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
        file: name.clone(),
        line: 0,
        column: 0,
        message: format!("cannot read the pipeline file: {e}"),
        snippet: None,
    })?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse(&text, &name, &base, sets)
}

/// Parses pipeline text. `base` is the folder relative paths resolve against.
pub fn parse(
    text: &str,
    name: &str,
    base: &Path,
    sets: &[String],
) -> Result<PipelineSpec, ConfigError> {
    if sets.is_empty() {
        return parse_text(text, name, base);
    }
    // Overrides: the file as a tree, keys set, the tree back to YAML, then the
    // typed parse of the result. Syntax errors of the file itself keep their
    // own locations.
    let mut tree: serde_json::Value =
        serde_saphyr::from_str(text).map_err(|e| ConfigError::from_yaml(name, &e))?;
    for s in sets {
        apply_set(&mut tree, s).map_err(|message| ConfigError {
            file: name.to_string(),
            line: 0,
            column: 0,
            message: format!("--set {s}: {message}"),
            snippet: None,
        })?;
    }
    let new_text = serde_saphyr::to_string(&tree).map_err(|e| ConfigError {
        file: name.to_string(),
        line: 0,
        column: 0,
        message: format!("cannot apply --set overrides: {e}"),
        snippet: None,
    })?;
    parse_text(&new_text, &format!("{name} (after --set)"), base)
}

/// Keys whose values are paths: relative values given with `--set` are
/// relative to the current directory (they were typed in the shell).
const PATH_KEYS: &[&str] = &["input.path", "input.timestamps", "output.path", "trace"];

/// Applies `a.b.c=value` (value parsed as a YAML scalar or flow collection).
pub fn apply_set(tree: &mut serde_json::Value, assignment: &str) -> Result<(), String> {
    let (key, raw) = assignment
        .split_once('=')
        .ok_or("expected key.path=value")?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(format!("'{key}' is not a key path like display.peak"));
    }
    let mut value: serde_json::Value = if raw.trim().is_empty() {
        serde_json::Value::String(String::new())
    } else {
        serde_saphyr::from_str(raw).map_err(|e| format!("bad value '{raw}': {e}"))?
    };
    if PATH_KEYS.contains(&key)
        && let serde_json::Value::String(s) = &value
        && Path::new(s).is_relative()
        && let Ok(cwd) = std::env::current_dir()
    {
        value = serde_json::Value::String(cwd.join(s).display().to_string());
    }
    let parts: Vec<&str> = key.split('.').collect();
    let mut node = tree;
    for (i, part) in parts.iter().enumerate() {
        if !node.is_object() {
            if node.is_null() {
                *node = serde_json::Value::Object(Default::default());
            } else {
                return Err(format!("'{}' is not a mapping", parts[..i].join(".")));
            }
        }
        let map = node.as_object_mut().ok_or("not a mapping")?;
        if i + 1 == parts.len() {
            map.insert(part.to_string(), value);
            return Ok(());
        }
        node = map
            .entry(part.to_string())
            .or_insert(serde_json::Value::Null);
    }
    Ok(())
}

fn parse_text(text: &str, name: &str, base: &Path) -> Result<PipelineSpec, ConfigError> {
    parse_typed(text, name, base).map_err(|mut e| {
        if e.snippet.is_none() {
            e.snippet = snippet(text, name, e.line, e.column);
        }
        e
    })
}

/// A one-line snippet pointing at (line, column), like the YAML parser's.
fn snippet(text: &str, name: &str, line: u64, column: u64) -> Option<String> {
    let src = text
        .lines()
        .nth(usize::try_from(line).ok()?.checked_sub(1)?)?;
    let w = line.to_string().len();
    let pad = " ".repeat(w);
    let caret = " ".repeat(column.saturating_sub(1) as usize);
    Some(format!(
        "{pad}--> {name}:{line}:{column}\n{pad} |\n{line} | {src}\n{pad} | {caret}^"
    ))
}

fn parse_typed(text: &str, name: &str, base: &Path) -> Result<PipelineSpec, ConfigError> {
    let yaml = |e: serde_saphyr::Error| ConfigError::from_yaml(name, &e);
    let probe: Probe = serde_saphyr::from_str(text).map_err(yaml)?;
    let ik = probe.input.kind.value;
    let ok = probe.output.kind.value;
    macro_rules! with_output {
        ($I:ty, $conv_in:expr) => {
            match ok {
                OutputKind::Video => {
                    let f: PipelineFile<$I, VideoOutputFile> =
                        serde_saphyr::from_str(text).map_err(yaml)?;
                    build(f, name, base, $conv_in, video_output)
                }
                OutputKind::ExrSequence | OutputKind::PngSequence => {
                    let f: PipelineFile<$I, SequenceOutputFile> =
                        serde_saphyr::from_str(text).map_err(yaml)?;
                    build(f, name, base, $conv_in, sequence_output)
                }
                OutputKind::Null => {
                    let f: PipelineFile<$I, NullOutputFile> =
                        serde_saphyr::from_str(text).map_err(yaml)?;
                    build(f, name, base, $conv_in, |_o, _n, _b| Ok(OutputSpec::Null))
                }
            }
        };
    }
    match ik {
        InputKind::Video => with_output!(VideoInputFile, video_input),
        InputKind::ExrSequence | InputKind::HdrSequence => {
            with_output!(SequenceInputFile, sequence_input)
        }
        InputKind::Synthetic => with_output!(SyntheticInputFile, synthetic_input),
    }
}

type Conv<T, S> = fn(T, &str, &Path) -> Result<S, ConfigError>;

fn build<I, O>(
    f: PipelineFile<I, O>,
    name: &str,
    base: &Path,
    conv_in: Conv<I, InputSpec>,
    conv_out: Conv<O, OutputSpec>,
) -> Result<PipelineSpec, ConfigError> {
    let input = conv_in(f.input, name, base)?;
    let output = conv_out(f.output, name, base)?;
    let model = model_spec(f.model, name)?;
    let display = display_spec(f.display, name)?;
    let workers = match f.workers {
        None
        | Some(Spanned {
            value: Workers::Auto,
            ..
        }) => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        Some(
            ref s @ Spanned {
                value: Workers::Count(n),
                ..
            },
        ) => {
            if n == 0 || n > MAX_WORKERS {
                return Err(ConfigError::at(
                    name,
                    s,
                    format!("workers: expected `auto` or 1–{MAX_WORKERS}, got {n}"),
                ));
            }
            n as usize
        }
    };
    let queue = match &f.queue {
        None => DEFAULT_QUEUE,
        Some(q) if q.value == 0 || q.value > MAX_QUEUE => {
            return Err(ConfigError::at(
                name,
                q,
                format!(
                    "queue: expected a channel capacity of 1–{MAX_QUEUE} frames, got {}",
                    q.value
                ),
            ));
        }
        Some(q) => q.value as usize,
    };
    let trace = f.trace.map(|t| resolve(base, &t.value));
    Ok(PipelineSpec {
        source: name.to_string(),
        input,
        model,
        display,
        output,
        trace,
        workers,
        queue,
    })
}

fn resolve(base: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

fn positive(
    name: &str,
    key: &str,
    v: &Option<Spanned<f64>>,
    default: f64,
) -> Result<f64, ConfigError> {
    match v {
        None => Ok(default),
        Some(s) if s.value.is_finite() && s.value > 0.0 => Ok(s.value),
        Some(s) => Err(ConfigError::at(
            name,
            s,
            format!("{key}: expected a number > 0, got {}", s.value),
        )),
    }
}

fn one_of(
    name: &str,
    key: &str,
    v: &Option<Spanned<String>>,
    allowed: &[&str],
) -> Result<Option<String>, ConfigError> {
    match v {
        None => Ok(None),
        Some(s) if allowed.contains(&s.value.as_str()) => Ok(Some(s.value.clone())),
        Some(s) => Err(ConfigError::at(
            name,
            s,
            format!(
                "{key}: '{}' is not supported; expected one of {}",
                s.value,
                allowed.join(", ")
            ),
        )),
    }
}

fn existing_file(
    name: &str,
    key: &str,
    s: &Spanned<PathBuf>,
    base: &Path,
) -> Result<PathBuf, ConfigError> {
    let p = resolve(base, &s.value);
    if p.is_file() {
        Ok(p)
    } else {
        Err(ConfigError::at(
            name,
            s,
            format!("{key}: no such file: {}", p.display()),
        ))
    }
}

fn video_input(f: VideoInputFile, name: &str, base: &Path) -> Result<InputSpec, ConfigError> {
    Ok(InputSpec::Video {
        path: existing_file(name, "input.path", &f.path, base)?,
        hlg_peak: positive(name, "input.hlg_peak", &f.hlg_peak, 1000.0)?,
        sdr_white: positive(name, "input.sdr_white", &f.sdr_white, 100.0)?,
        transfer: one_of(
            name,
            "input.transfer",
            &f.transfer,
            &["pq", "hlg", "bt1886", "srgb"],
        )?,
        primaries: one_of(
            name,
            "input.primaries",
            &f.primaries,
            &["bt709", "bt2020", "p3-d65"],
        )?,
        matrix: one_of(
            name,
            "input.matrix",
            &f.matrix,
            &["bt601", "bt709", "bt2020nc"],
        )?,
        range: one_of(name, "input.range", &f.range, &["limited", "full"])?,
        on_error: f.on_error,
        allow_duplicate_timestamps: f.allow_duplicate_timestamps,
    })
}

fn check_rate(name: &str, key: &str, r: &Spanned<Rate>) -> Result<Rate, ConfigError> {
    if r.value.num > 0 && r.value.den > 0 {
        Ok(r.value)
    } else {
        Err(ConfigError::at(
            name,
            r,
            format!(
                "{key}: expected a frame rate > 0, got {}/{}",
                r.value.num, r.value.den
            ),
        ))
    }
}

fn sequence_input(f: SequenceInputFile, name: &str, base: &Path) -> Result<InputSpec, ConfigError> {
    let hdr = f.kind.value == InputKind::HdrSequence;
    let timing = match (&f.fps, &f.timestamps) {
        (Some(r), None) => SequenceTiming::Fps(check_rate(name, "input.fps", r)?),
        (None, Some(t)) => SequenceTiming::Csv(existing_file(name, "input.timestamps", t, base)?),
        (None, None) if !hdr => SequenceTiming::FromFile,
        (None, None) => {
            return Err(ConfigError::at(
                name,
                &f.kind,
                "input: an hdr-sequence needs `fps:` or `timestamps:` (Radiance files carry no frame rate)",
            ));
        }
        (Some(r), Some(_)) => {
            return Err(ConfigError::at(
                name,
                r,
                "input: give either `fps:` or `timestamps:`, not both",
            ));
        }
    };
    if f.path.value.trim().is_empty() {
        return Err(ConfigError::at(
            name,
            &f.path,
            "input.path: expected a frame pattern like f_%04d.exr",
        ));
    }
    if let Some(c) = &f.count
        && c.value == 0
    {
        return Err(ConfigError::at(
            name,
            c,
            "input.count: expected at least 1 frame",
        ));
    }
    let luminance_scale = match &f.luminance_scale {
        None => None,
        s => Some(positive(name, "input.luminance_scale", s, 1.0)?),
    };
    Ok(InputSpec::Sequence {
        hdr,
        pattern: resolve(base, Path::new(&f.path.value)),
        start: f.start.map(|s| s.value),
        count: f.count.map(|c| c.value),
        timing,
        luminance_scale,
        allow_duplicate_timestamps: f.allow_duplicate_timestamps,
    })
}

fn synthetic_input(
    f: SyntheticInputFile,
    name: &str,
    _base: &Path,
) -> Result<InputSpec, ConfigError> {
    let dim = |key: &str, v: &Option<Spanned<u32>>| -> Result<Option<u32>, ConfigError> {
        match v {
            Some(s) if s.value == 0 || s.value > 16384 => Err(ConfigError::at(
                name,
                s,
                format!("{key}: expected 1–16384 pixels, got {}", s.value),
            )),
            s => Ok(s.as_ref().map(|s| s.value)),
        }
    };
    let duration_s = match &f.duration_s {
        None => None,
        d => Some(positive(name, "input.duration_s", d, 1.0)?),
    };
    let fps = match &f.fps {
        None => None,
        Some(r) => Some(check_rate(name, "input.fps", r)?),
    };
    if let Some(t) = &f.timestamps {
        if t.value.is_empty() {
            return Err(ConfigError::at(
                name,
                t,
                "input.timestamps: expected at least one time",
            ));
        }
        if let Some(bad) = t.value.iter().find(|v| !v.is_finite()) {
            return Err(ConfigError::at(
                name,
                t,
                format!("input.timestamps: {bad} is not a time in seconds"),
            ));
        }
        if fps.is_some() || duration_s.is_some() {
            return Err(ConfigError::at(
                name,
                t,
                "input: give either `timestamps:` or `fps:`/`duration_s:`, not both",
            ));
        }
    }
    Ok(InputSpec::Synthetic {
        scene: f.scene.value,
        width: dim("input.width", &f.width)?,
        height: dim("input.height", &f.height)?,
        duration_s,
        fps,
        timestamps: f.timestamps.map(|t| t.value),
    })
}

fn video_output(f: VideoOutputFile, name: &str, base: &Path) -> Result<OutputSpec, ConfigError> {
    let codec = f.codec.as_ref().map(|c| c.value).unwrap_or(Codec::X264);
    let crf = match &f.crf {
        Some(c) if c.value > 51 => {
            return Err(ConfigError::at(
                name,
                c,
                format!("output.crf: expected 0–51, got {}", c.value),
            ));
        }
        c => c.as_ref().map(|c| c.value).unwrap_or(18),
    };
    const PRESETS: &[&str] = &[
        "ultrafast",
        "superfast",
        "veryfast",
        "faster",
        "fast",
        "medium",
        "slow",
        "slower",
        "veryslow",
        "placebo",
    ];
    let preset =
        one_of(name, "output.preset", &f.preset, PRESETS)?.unwrap_or_else(|| "medium".into());
    let bits = match &f.bits {
        None => 8,
        Some(b) if b.value == 8 => 8,
        Some(b) if b.value == 10 && codec == Codec::X265 => 10,
        Some(b) if b.value == 10 => {
            return Err(ConfigError::at(
                name,
                b,
                "output.bits: 10-bit output needs codec: libx265",
            ));
        }
        Some(b) => {
            return Err(ConfigError::at(
                name,
                b,
                format!("output.bits: expected 8 or 10, got {}", b.value),
            ));
        }
    };
    let path = resolve(base, &f.path.value);
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    if !matches!(ext.as_deref(), Some("mp4" | "mkv" | "mov")) {
        return Err(ConfigError::at(
            name,
            &f.path,
            "output.path: expected a .mp4, .mkv or .mov file",
        ));
    }
    Ok(OutputSpec::Video {
        path,
        codec,
        crf,
        preset,
        bits,
    })
}

fn sequence_output(
    f: SequenceOutputFile,
    name: &str,
    base: &Path,
) -> Result<OutputSpec, ConfigError> {
    let pattern = resolve(base, Path::new(&f.path.value));
    if f.path.value.trim().is_empty() {
        return Err(ConfigError::at(
            name,
            &f.path,
            "output.path: expected a frame pattern like out/f_%04d.png",
        ));
    }
    let exr = f.kind.value == OutputKind::ExrSequence;
    let kind = if exr { "exr-sequence" } else { "png-sequence" };
    let not_for = |key: &str, at: Option<(u64, u64)>| -> Result<(), ConfigError> {
        match at {
            Some(at) => Err(ConfigError::at_pos(
                name,
                at,
                format!("output.{key}: not an option of output kind {kind}"),
            )),
            None => Ok(()),
        }
    };
    if exr {
        not_for("bits", f.bits.as_ref().map(pos))?;
        Ok(OutputSpec::ExrSequence {
            pattern,
            values: f.values.map(|v| v.value).unwrap_or_default(),
            sample: f.sample.map(|v| v.value).unwrap_or_default(),
            encoding: f.encoding.map(|v| v.value).unwrap_or(Encoding::Srgb),
        })
    } else {
        not_for("values", f.values.as_ref().map(pos))?;
        not_for("sample", f.sample.as_ref().map(pos))?;
        let bits = match &f.bits {
            None => 8,
            Some(b) if b.value == 8 || b.value == 16 => b.value,
            Some(b) => {
                return Err(ConfigError::at(
                    name,
                    b,
                    format!("output.bits: expected 8 or 16, got {}", b.value),
                ));
            }
        };
        Ok(OutputSpec::PngSequence {
            pattern,
            bits,
            encoding: f.encoding.map(|v| v.value).unwrap_or(Encoding::Srgb),
        })
    }
}

fn model_spec(f: ModelFile, name: &str) -> Result<ModelSpec, ConfigError> {
    let params = match &f.constants {
        None => ModelParams::default(),
        Some(c) => {
            c.value
                .validate()
                .map_err(|m| ConfigError::at(name, c, format!("model.constants: {m}")))?;
            c.value
        }
    };
    let kind = f.init.as_ref().map(|i| i.value).unwrap_or(InitKind::Steady);
    let given = [
        ("a_cone", &f.a_cone),
        ("a_rod", &f.a_rod),
        ("b_cone", &f.b_cone),
        ("b_rod", &f.b_rod),
    ];
    let init_pos = f.init.as_ref().map(pos).unwrap_or((1, 1));
    let init = match kind {
        InitKind::Given => {
            let mut v = [0.0; 4];
            for (i, (key, val)) in given.iter().enumerate() {
                let Some(s) = val else {
                    return Err(ConfigError::at_pos(
                        name,
                        init_pos,
                        format!(
                            "model: init: given needs a_cone, a_rod, b_cone and b_rod (missing {key})"
                        ),
                    ));
                };
                v[i] = s.value;
            }
            let s = AdaptationState {
                a_cone: v[0],
                a_rod: v[1],
                b_cone: v[2],
                b_rod: v[3],
            };
            if let Err(m) = s.validate() {
                // The message starts with the key it is about.
                let at = given
                    .iter()
                    .find(|(k, _)| m.starts_with(k))
                    .and_then(|(_, s)| s.as_ref().map(pos))
                    .unwrap_or(init_pos);
                return Err(ConfigError::at_pos(name, at, format!("model.{m}")));
            }
            Init::Given(s)
        }
        k => {
            if let Some((key, Some(s))) = given.iter().find(|(_, v)| v.is_some()) {
                let k = if k == InitKind::Dark {
                    "dark"
                } else {
                    "steady"
                };
                return Err(ConfigError::at(
                    name,
                    s,
                    format!("model.{key}: only used with init: given (init is {k})"),
                ));
            }
            if k == InitKind::Dark {
                Init::Dark
            } else {
                Init::Steady
            }
        }
    };
    let onset = match &f.onset_s {
        None => 0.0,
        Some(s) if s.value.is_finite() && s.value >= 0.0 => s.value,
        Some(s) => {
            return Err(ConfigError::at(
                name,
                s,
                format!("model.onset_s: expected a time ≥ 0 s, got {}", s.value),
            ));
        }
    };
    let stat_stride = match &f.stat_stride {
        None => 1,
        Some(s) if s.value >= 1 && s.value <= 64 => s.value as usize,
        Some(s) => {
            return Err(ConfigError::at(
                name,
                s,
                format!("model.stat_stride: expected 1–64, got {}", s.value),
            ));
        }
    };
    Ok(ModelSpec {
        params,
        init,
        onset: Seconds(onset),
        scene_white: f.scene_white.map(|w| w.value.0),
        stat_stride,
    })
}

fn display_spec(f: DisplayFile, name: &str) -> Result<Display, ConfigError> {
    let d0 = Display::default();
    let d = Display {
        peak: f.peak.as_ref().map(|s| s.value).unwrap_or(d0.peak),
        black: f.black.as_ref().map(|s| s.value).unwrap_or(d0.black),
        flare: f.flare.as_ref().map(|s| s.value).unwrap_or(d0.flare),
        adaptation: f
            .adaptation
            .as_ref()
            .map(|s| s.value)
            .unwrap_or(d0.adaptation),
    };
    if let Err(m) = d.validate() {
        // Point at the key the message is about.
        let spans = [
            ("peak", &f.peak),
            ("black", &f.black),
            ("flare", &f.flare),
            ("adaptation", &f.adaptation),
        ];
        let at = spans
            .iter()
            .find(|(k, s)| s.is_some() && m.starts_with(&format!("display.{k}")))
            .and_then(|(_, s)| s.as_ref())
            .map(pos)
            .unwrap_or((1, 1));
        return Err(ConfigError::at_pos(name, at, m));
    }
    Ok(d)
}

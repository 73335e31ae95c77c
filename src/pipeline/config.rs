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
use crate::colour::ycbcr::{YuvMatrix, YuvRange};
use crate::io::exr_write::{ExrCompression, SampleType};
use crate::io::sequence::SequenceSourceOptions;
use crate::io::sequence_sink::{ExrSequenceSinkOptions, ExrValues, PngSequenceSinkOptions};
use crate::io::timestamps::{ExactSeconds, FrameRate};
use crate::io::video::{
    ErrorPolicy, PrimariesName, TransferName, VideoCodec, VideoSinkOptions, VideoSourceOptions,
};
use crate::kernel::auto::KernelConfig;
use crate::model::{AdaptationState, Display, Encoding, Init, ModelParams};
use crate::synth::{DarkRoomParams, SyntheticScene, TunnelParams};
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
    pub encoding: Option<Encoding>,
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
struct PipelineFile<I, O> {
    input: I,
    #[serde(default)]
    model: ModelFile,
    #[serde(default)]
    display: DisplayFile,
    output: O,
    trace: Option<Spanned<PathBuf>>,
    /// A PNG plot of the trace, drawn after the run (needs `trace`).
    plot: Option<Spanned<PathBuf>>,
    workers: Option<Spanned<Workers>>,
    queue: Option<Spanned<u64>>,
    /// Tone-mapping strategy: `{ mode: auto | reference | simd | lut, max_delta_e: 0.5 }`.
    kernel: Option<Spanned<KernelConfig>>,
}

// ---------------------------------------------------------------------------
// The validated, resolved pipeline

/// What to read.
#[derive(Clone, Debug, PartialEq)]
pub enum InputSpec {
    Video {
        path: PathBuf,
        options: VideoSourceOptions,
    },
    /// An OpenEXR or Radiance sequence (the pattern resolved).
    Sequence(SequenceSourceOptions),
    Synthetic(SyntheticScene),
}

impl InputSpec {
    /// One line for people.
    pub fn describe(&self) -> String {
        match self {
            InputSpec::Video { path, .. } => format!("video {}", path.display()),
            InputSpec::Sequence(o) => format!("image sequence {}", o.pattern),
            InputSpec::Synthetic(SyntheticScene::Tunnel(p)) => {
                format!("synthetic tunnel {}×{}", p.width, p.height)
            }
            InputSpec::Synthetic(SyntheticScene::DarkRoom(p)) => {
                format!(
                    "synthetic dark room ({:?}) {}×{}",
                    p.direction, p.width, p.height
                )
            }
        }
    }
}

/// Where to write.
#[derive(Clone, Debug, PartialEq)]
pub enum OutputSpec {
    Video {
        path: PathBuf,
        options: VideoSinkOptions,
    },
    ExrSequence(ExrSequenceSinkOptions),
    PngSequence(PngSequenceSinkOptions),
    Null,
}

impl OutputSpec {
    /// One line for people.
    pub fn describe(&self) -> String {
        match self {
            OutputSpec::Video { path, options } => format!(
                "video {} ({:?}, crf {}, preset {}, {}-bit)",
                path.display(),
                options.codec,
                options.crf,
                options.preset,
                options.bits
            ),
            OutputSpec::ExrSequence(o) => {
                format!("OpenEXR sequence {} ({:?})", o.pattern, o.values)
            }
            OutputSpec::PngSequence(o) => format!("PNG sequence {} ({}-bit)", o.pattern, o.bits),
            OutputSpec::Null => "nothing (null)".into(),
        }
    }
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
    /// Where to draw the trace's plot after the run.
    pub plot: Option<PathBuf>,
    /// Tone-mapping worker threads.
    pub workers: usize,
    /// Capacity of every channel between stages, in frames.
    pub queue: usize,
    /// Tone-mapping strategy.
    pub kernel: KernelConfig,
}

/// Default channel capacity between stages, in frames.
pub const DEFAULT_QUEUE: usize = 2;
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
    if let (Some(p), None) = (&f.plot, &f.trace) {
        return Err(ConfigError::at(
            name,
            p,
            "plot: needs a `trace:` file to plot",
        ));
    }
    if let Some(p) = &f.plot
        && p.value.extension().map(|e| e.to_ascii_lowercase()) != Some("png".into())
    {
        return Err(ConfigError::at(name, p, "plot: expected a .png file"));
    }
    let kernel = match &f.kernel {
        None => KernelConfig::default(),
        Some(k) => {
            k.value
                .validate()
                .map_err(|m| ConfigError::at(name, k, m))?;
            k.value
        }
    };
    let trace = f.trace.map(|t| resolve(base, &t.value));
    let plot = f.plot.map(|p| resolve(base, &p.value));
    Ok(PipelineSpec {
        source: name.to_string(),
        input,
        model,
        display,
        output,
        trace,
        plot,
        workers,
        queue,
        kernel,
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
    let d = VideoSourceOptions::default();
    let options = VideoSourceOptions {
        matrix: f.matrix,
        range: f.range,
        transfer: f.transfer,
        primaries: f.primaries,
        hlg_peak: positive(name, "input.hlg_peak", &f.hlg_peak, d.hlg_peak)?,
        sdr_white: positive(name, "input.sdr_white", &f.sdr_white, d.sdr_white)?,
        on_error: f.on_error.unwrap_or(d.on_error),
        allow_duplicate_pts: f
            .allow_duplicate_timestamps
            .unwrap_or(d.allow_duplicate_pts),
        threads: f.threads.unwrap_or(d.threads),
    };
    Ok(InputSpec::Video {
        path: existing_file(name, "input.path", &f.path, base)?,
        options,
    })
}

fn sequence_input(f: SequenceInputFile, name: &str, base: &Path) -> Result<InputSpec, ConfigError> {
    let hdr = f.kind.value == InputKind::HdrSequence;
    let pattern = f.path.value.trim();
    if pattern.is_empty() {
        return Err(ConfigError::at(
            name,
            &f.path,
            "input.path: expected a frame pattern like f_%04d.exr",
        ));
    }
    let ext = Path::new(pattern)
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let ok_ext = if hdr {
        matches!(ext.as_deref(), Some("hdr" | "pic"))
    } else {
        ext.as_deref() == Some("exr")
    };
    if !ok_ext {
        let want = if hdr {
            ".hdr frames for kind hdr-sequence"
        } else {
            ".exr frames for kind exr-sequence"
        };
        return Err(ConfigError::at(
            name,
            &f.path,
            format!("input.path: expected {want}"),
        ));
    }
    if let Err(e) = crate::io::pattern::FramePattern::parse(pattern) {
        return Err(ConfigError::at(name, &f.path, format!("input.path: {e}")));
    }
    if let (Some(r), Some(_)) = (&f.fps, &f.timestamps) {
        return Err(ConfigError::at(
            name,
            r,
            "input: give either `fps:` or `timestamps:`, not both",
        ));
    }
    if hdr && f.fps.is_none() && f.timestamps.is_none() {
        return Err(ConfigError::at(
            name,
            &f.kind,
            "input: an hdr-sequence needs `fps:` or `timestamps:` (Radiance files carry no frame rate)",
        ));
    }
    if let Some(c) = &f.count {
        if c.value == 0 {
            return Err(ConfigError::at(
                name,
                c,
                "input.count: expected at least 1 frame",
            ));
        }
        if f.end.is_some() {
            return Err(ConfigError::at(
                name,
                c,
                "input: give either `count:` or `end:`, not both",
            ));
        }
    }
    let luminance_scale = match &f.luminance_scale {
        None => None,
        s => Some(positive(name, "input.luminance_scale", s, 1.0)?),
    };
    let timestamps = match &f.timestamps {
        None => None,
        Some(t) => Some(existing_file(name, "input.timestamps", t, base)?),
    };
    Ok(InputSpec::Sequence(SequenceSourceOptions {
        pattern: resolve(base, Path::new(pattern)).display().to_string(),
        start: f.start,
        count: f.count.map(|c| c.value),
        end: f.end,
        fps: f.fps.map(|r| r.value),
        timestamps,
        luminance_scale,
        allow_duplicate_timestamps: f.allow_duplicate_timestamps.unwrap_or(false),
        // Not in the YAML yet (input.part / input.view): the lead wires them.
        part: None,
        view: None,
    }))
}

fn synthetic_input(
    f: SyntheticInputFile,
    name: &str,
    _base: &Path,
) -> Result<InputSpec, ConfigError> {
    for (key, v) in [("input.width", &f.width), ("input.height", &f.height)] {
        if let Some(s) = v
            && (s.value == 0 || s.value > crate::synth::MAX_SIDE)
        {
            return Err(ConfigError::at(
                name,
                s,
                format!(
                    "{key}: expected 1–{} pixels, got {}",
                    crate::synth::MAX_SIDE,
                    s.value
                ),
            ));
        }
    }
    if let (Some(t), true) = (&f.timestamps_s, f.fps.is_some() || f.duration_s.is_some()) {
        return Err(ConfigError::at(
            name,
            t,
            "input: give either `timestamps_s:` or `fps:`/`duration_s:`, not both",
        ));
    }
    let scene_pos = pos(&f.scene);
    macro_rules! overrides {
        ($p:expr) => {{
            let p = &mut $p;
            if let Some(v) = &f.width {
                p.width = v.value;
            }
            if let Some(v) = &f.height {
                p.height = v.value;
            }
            if let Some(v) = &f.fps {
                p.fps = Some(v.value);
                p.timestamps_s = None;
            }
            if let Some(v) = &f.duration_s {
                p.duration_s = Some(v.value);
                p.timestamps_s = None;
            }
            if let Some(v) = &f.timestamps_s {
                p.timestamps_s = Some(v.value.clone());
                p.fps = None;
                p.duration_s = None;
            }
        }};
    }
    let (scene, block) = match f.scene.value {
        Scene::Tunnel => {
            if let Some(d) = &f.dark_room {
                return Err(ConfigError::at(
                    name,
                    d,
                    "input.dark_room: the scene is tunnel",
                ));
            }
            let at = f.tunnel.as_ref().map(pos).unwrap_or(scene_pos);
            let mut p = f.tunnel.map(|t| t.value).unwrap_or_default();
            overrides!(p);
            (SyntheticScene::Tunnel(p), at)
        }
        Scene::DarkRoom => {
            if let Some(t) = &f.tunnel {
                return Err(ConfigError::at(
                    name,
                    t,
                    "input.tunnel: the scene is dark-room",
                ));
            }
            let at = f.dark_room.as_ref().map(pos).unwrap_or(scene_pos);
            let mut p = f.dark_room.map(|t| t.value).unwrap_or_default();
            overrides!(p);
            (SyntheticScene::DarkRoom(p), at)
        }
    };
    // The scene checks its own parameters when it is opened (cheap: nothing
    // is rendered before the first frame).
    if let Err(e) = scene.open() {
        // Point at the top-level key when the failing field is one of them.
        let field = match &e {
            crate::io::IoError::Options { field, .. } => Some(*field),
            _ => None,
        };
        let at = match field {
            Some("width") => f.width.as_ref().map(pos),
            Some("height") => f.height.as_ref().map(pos),
            Some("fps") => f.fps.as_ref().map(pos),
            Some("duration_s") => f.duration_s.as_ref().map(pos),
            Some("timestamps_s") => f.timestamps_s.as_ref().map(pos),
            _ => None,
        }
        .unwrap_or(block);
        return Err(ConfigError::at_pos(name, at, format!("input: {e}")));
    }
    Ok(InputSpec::Synthetic(scene))
}

fn video_output(f: VideoOutputFile, name: &str, base: &Path) -> Result<OutputSpec, ConfigError> {
    let d = VideoSinkOptions::default();
    let codec = f.codec.as_ref().map(|c| c.value).unwrap_or(d.codec);
    let crf = match &f.crf {
        Some(c) if !(0.0..=51.0).contains(&c.value) => {
            return Err(ConfigError::at(
                name,
                c,
                format!("output.crf: expected 0–51, got {}", c.value),
            ));
        }
        c => c.as_ref().map(|c| c.value).unwrap_or(d.crf),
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
    let preset = one_of(name, "output.preset", &f.preset, PRESETS)?.unwrap_or(d.preset);
    let bits = match &f.bits {
        None => 8,
        Some(b) if b.value == 8 => 8,
        Some(b) if b.value == 10 && codec == VideoCodec::Libx265 => 10,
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
    if !matches!(ext.as_deref(), Some("mp4" | "m4v" | "mkv" | "mov")) {
        return Err(ConfigError::at(
            name,
            &f.path,
            "output.path: expected a .mp4, .mkv or .mov file",
        ));
    }
    let options = VideoSinkOptions {
        codec,
        crf,
        preset,
        bits,
        lossless: f.lossless.unwrap_or(d.lossless),
        faststart: f.faststart.unwrap_or(d.faststart),
        threads: f.threads.unwrap_or(d.threads),
        ..d
    };
    Ok(OutputSpec::Video { path, options })
}

fn sequence_output(
    f: SequenceOutputFile,
    name: &str,
    base: &Path,
) -> Result<OutputSpec, ConfigError> {
    if f.path.value.trim().is_empty() {
        return Err(ConfigError::at(
            name,
            &f.path,
            "output.path: expected a frame pattern like out/f_%04d.png",
        ));
    }
    if let Err(e) = crate::io::pattern::FramePattern::parse(&f.path.value) {
        return Err(ConfigError::at(name, &f.path, format!("output.path: {e}")));
    }
    let pattern = resolve(base, Path::new(&f.path.value))
        .display()
        .to_string();
    let timestamps = f.timestamps.as_ref().map(|t| resolve(base, t));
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
        let mut o = ExrSequenceSinkOptions::new(pattern);
        o.start = f.start.unwrap_or(0);
        o.values = f.values.map(|v| v.value).unwrap_or_default();
        o.sample_type = f.sample_type.map(|v| v.value).unwrap_or_default();
        if let Some(c) = f.compression {
            o.compression = c.value;
        }
        if let Some(e) = f.encoding {
            o.encoding = e;
        }
        o.timestamps = timestamps;
        Ok(OutputSpec::ExrSequence(o))
    } else {
        not_for("values", f.values.as_ref().map(pos))?;
        not_for("sample_type", f.sample_type.as_ref().map(pos))?;
        not_for("compression", f.compression.as_ref().map(pos))?;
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
        let mut o = PngSequenceSinkOptions::new(pattern);
        o.start = f.start.unwrap_or(0);
        o.bits = bits;
        if let Some(e) = f.encoding {
            o.encoding = e;
        }
        o.timestamps = timestamps;
        Ok(OutputSpec::PngSequence(o))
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

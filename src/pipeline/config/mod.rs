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
use crate::io::video::StreamsOptions;
use crate::io::video::{
    ErrorPolicy, MasteringDisplayOptions, PrimariesName, TransferName, VideoCodec,
    VideoSinkOptions, VideoSourceOptions,
};
use crate::kernel::auto::KernelConfig;
use crate::model::chromatic::ChromaticParams;
use crate::model::{
    AdaptationState, Display, DisplayPreset, DisplayPrimaries, DisplayTransfer, Encoding, Init,
    ModelParams, OutputEncoding,
};
use crate::pipeline::white::SceneWhite;
use crate::synth::{DarkRoomParams, IlluminantParams, SyntheticScene, TunnelParams};
use crate::units::Seconds;
use serde::Deserialize;
use serde::de::{self, Deserializer, Visitor};
use serde_saphyr::Spanned;
use std::fmt;
use std::path::{Path, PathBuf};

mod input;
mod model;
mod output;
mod schema;

pub use schema::*;

use input::{sequence_input, synthetic_input, video_input};
use model::{display_spec, model_spec};
use output::{sequence_output, video_output};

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
        // The parser's words for nesting over the limit (its depth budget,
        // or its own recursion guard for flow collections): say which limit.
        let message = if message.starts_with("budget breached: Depth")
            || message.starts_with("recursion limit exceeded")
        {
            format!(
                "the YAML nests deeper than {MAX_PIPELINE_DEPTH} levels (MAX_PIPELINE_DEPTH): \
                 {message}"
            )
        } else {
            message
        };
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
pub(super) fn pos<T>(s: &Spanned<T>) -> (u64, u64) {
    (s.referenced.line(), s.referenced.column())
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
            InputSpec::Synthetic(SyntheticScene::IlluminantSwitch(p)) => {
                format!("synthetic illuminant switch {}×{}", p.width, p.height)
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
    pub scene_white: SceneWhite,
    pub chromatic: ChromaticParams,
    pub stat_stride: crate::model::statistic::StatStride,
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
    /// What of a video input goes into a video output besides the video.
    pub streams: StreamsOptions,
}

/// Default channel capacity between stages, in frames.
pub const DEFAULT_QUEUE: usize = 2;
/// Largest accepted `queue:`.
pub const MAX_QUEUE: u64 = 1024;
/// Largest accepted `workers:`.
pub const MAX_WORKERS: u64 = 256;

/// The largest pipeline file (and `--set` value) accepted, in bytes: 1 MiB.
/// Real pipelines are a few hundred bytes; a larger file is refused before
/// it is parsed.
pub const MAX_PIPELINE_BYTES: usize = 1 << 20;

/// The deepest nesting of mappings and sequences accepted in a pipeline file
/// (and in a `--set` value). The schema needs 4 levels; the limit keeps the
/// parser's recursion, and so the stack, bounded on hostile input.
pub const MAX_PIPELINE_DEPTH: usize = 64;

/// Parser options with the limits above.
fn yaml_options() -> serde_saphyr::Options {
    let mut budget = serde_saphyr::Budget::default();
    budget.max_depth = MAX_PIPELINE_DEPTH;
    budget.max_reader_input_bytes = Some(MAX_PIPELINE_BYTES);
    let mut o = serde_saphyr::Options::default();
    o.budget = Some(budget);
    o
}

/// `serde_saphyr::from_str` with [`yaml_options`].
fn yaml_from_str<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, serde_saphyr::Error> {
    serde_saphyr::from_str_with_options(text, yaml_options())
}

/// The error for a file over [`MAX_PIPELINE_BYTES`].
fn too_large(name: &str, len: usize) -> ConfigError {
    ConfigError {
        file: name.to_string(),
        line: 0,
        column: 0,
        message: format!(
            "the pipeline file is {len} bytes, more than the {MAX_PIPELINE_BYTES} bytes \
             accepted (MAX_PIPELINE_BYTES)"
        ),
        snippet: None,
    }
}

// ---------------------------------------------------------------------------
// Loading

/// Reads, overrides (`--set key.path=value`), parses and validates a pipeline file.
pub fn load(path: &Path, sets: &[String]) -> Result<PipelineSpec, ConfigError> {
    let name = path.display().to_string();
    if let Ok(m) = std::fs::metadata(path)
        && m.len() > MAX_PIPELINE_BYTES as u64
    {
        return Err(too_large(
            &name,
            usize::try_from(m.len()).unwrap_or(usize::MAX),
        ));
    }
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
    if text.len() > MAX_PIPELINE_BYTES {
        return Err(too_large(name, text.len()));
    }
    if sets.is_empty() {
        return parse_text(text, name, base);
    }
    let new_text = resolved_text(text, name, sets)?;
    parse_text(&new_text, &format!("{name} (after --set)"), base)
}

/// The pipeline text with the `--set` overrides applied (relative paths
/// given with `--set` made absolute), which [`parse`] reads with no
/// overrides as it reads `text` with them.
pub fn resolved_text(text: &str, name: &str, sets: &[String]) -> Result<String, ConfigError> {
    if sets.is_empty() {
        return Ok(text.to_string());
    }
    // Overrides: the file as a tree, keys set, the tree back to YAML, then the
    // typed parse of the result. Syntax errors of the file itself keep their
    // own locations.
    let mut tree: serde_json::Value =
        yaml_from_str(text).map_err(|e| ConfigError::from_yaml(name, &e))?;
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
    if new_text.len() > MAX_PIPELINE_BYTES {
        return Err(too_large(&format!("{name} (after --set)"), new_text.len()));
    }
    Ok(new_text)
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
        if raw.len() > MAX_PIPELINE_BYTES {
            return Err(format!(
                "the value is {} bytes, more than the {MAX_PIPELINE_BYTES} accepted",
                raw.len()
            ));
        }
        yaml_from_str(raw).map_err(|e| format!("bad value '{raw}': {e}"))?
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
    let probe: Probe = yaml_from_str(text).map_err(yaml)?;
    let ik = probe.input.kind.value;
    let ok = probe.output.kind.value;
    macro_rules! with_output {
        ($I:ty, $conv_in:expr) => {
            match ok {
                OutputKind::Video => {
                    let f: PipelineFile<$I, VideoOutputFile> = yaml_from_str(text).map_err(yaml)?;
                    build(f, name, base, $conv_in, video_output)
                }
                OutputKind::ExrSequence | OutputKind::PngSequence => {
                    let f: PipelineFile<$I, SequenceOutputFile> =
                        yaml_from_str(text).map_err(yaml)?;
                    build(f, name, base, $conv_in, sequence_output)
                }
                OutputKind::Null => {
                    let f: PipelineFile<$I, NullOutputFile> = yaml_from_str(text).map_err(yaml)?;
                    build(f, name, base, $conv_in, |_o, _n, _b, _d| {
                        Ok(OutputSpec::Null)
                    })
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
/// An output section's conversion: it also sees the display, whose
/// transfer and primaries fix the output's signal.
type ConvOut<T> = fn(T, &str, &Path, &Display) -> Result<OutputSpec, ConfigError>;

fn build<I, O>(
    f: PipelineFile<I, O>,
    name: &str,
    base: &Path,
    conv_in: Conv<I, InputSpec>,
    conv_out: ConvOut<O>,
) -> Result<PipelineSpec, ConfigError> {
    let input = conv_in(f.input, name, base)?;
    let model = model_spec(f.model, name)?;
    let display = display_spec(f.display, name)?;
    let output = conv_out(f.output, name, base, &display)?;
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
    let streams = match f.streams {
        None => StreamsOptions::default(),
        Some(s) => {
            let video_to_video = matches!(input, InputSpec::Video { .. })
                && matches!(output, OutputSpec::Video { .. });
            if !video_to_video {
                return Err(ConfigError::at(
                    name,
                    &s,
                    "streams: applies to a video input written to a video output only",
                ));
            }
            s.value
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
        streams,
    })
}

pub(super) fn resolve(base: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

pub(super) fn positive(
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

pub(super) fn one_of(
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

pub(super) fn existing_file(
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

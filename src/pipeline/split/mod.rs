//! One long input on many machines (`docs/SCALE.md`): a cheap sequential
//! **plan** pass (decode, statistic, adaptation; no tone mapping, no
//! encoding) records the actor's state at the first frame of every chunk;
//! each chunk is then **rendered** alone, anywhere, from its checkpoint; a
//! **join** checks the chunks and assembles the output and the trace.
//!
//! The contract between the three is engine-neutral: `DIR/plan.json`
//! ([`Plan`]), `adaptone render DIR --chunk K` writing `DIR/chunks/` (with a
//! manifest, [`ChunkDone`], written last), and `adaptone join DIR`. Slurm
//! array jobs ([`slurm`]) are one way to drive it.

pub mod join;
pub mod plan;
pub mod render;
pub mod slurm;

use super::checkpoint::{ActorCheckpoint, Pts};
use super::config::{self, InputSpec, PipelineSpec};
use crate::io::IoError;
use serde::{Deserialize, Serialize};
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// The plan's file name in the plan folder.
pub const PLAN_FILE: &str = "plan.json";
/// The plan pass's trace (the whole run's), in the plan folder.
pub const PLAN_TRACE: &str = "trace.csv";
/// The chunks' folder in the plan folder.
pub const CHUNKS_DIR: &str = "chunks";
/// The version of `plan.json` this build reads and writes.
pub const PLAN_VERSION: u32 = 1;

/// Why a split run's step failed.
#[derive(Debug, thiserror::Error)]
pub enum SplitError {
    /// Bad arguments or pipeline for a split run (exit 2).
    #[error("{0}")]
    Usage(String),
    /// The pipeline stored in the plan does not parse (exit 2).
    #[error("{0}")]
    Config(#[from] config::ConfigError),
    #[error("{0}")]
    Io(#[from] IoError),
    /// A stage of the plan pass failed.
    #[error("{0}")]
    Stage(#[from] super::StageError),
    /// A chunk's run failed (its partial outputs are kept under partial names).
    #[error("{0}")]
    Run(#[from] super::RunError),
    /// `plan.json` is missing, unreadable or not this version's.
    #[error("{}: {reason}", path.display())]
    Plan { path: PathBuf, reason: String },
    /// The input is not the file that was planned.
    #[error("{}: {reason}; make a new plan (adaptone plan …)", path.display())]
    InputChanged { path: PathBuf, reason: String },
    /// Chunks missing, incomplete or from another plan (join).
    #[error("{0}")]
    Chunks(String),
}

impl SplitError {
    /// True for errors of the arguments or configuration (exit 2).
    pub fn is_usage(&self) -> bool {
        matches!(self, SplitError::Usage(_) | SplitError::Config(_))
    }
}

/// The pipeline as planned: its text with every `--set` applied, and the
/// folder its relative paths resolve against.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PipelineSource {
    /// The file it came from (for messages).
    pub name: String,
    /// The folder relative paths in `text` resolve against (absolute).
    pub base: PathBuf,
    pub text: String,
}

impl PipelineSource {
    /// Reads a pipeline file with its overrides.
    pub fn load(path: &Path, sets: &[String]) -> Result<Self, SplitError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            SplitError::Usage(format!(
                "{}: cannot read the pipeline file: {e}",
                path.display()
            ))
        })?;
        let name = path.display().to_string();
        let text = config::resolved_text(&text, &name, sets)?;
        let parent = path.parent().unwrap_or(Path::new(""));
        let parent = if parent.as_os_str().is_empty() {
            Path::new(".")
        } else {
            parent
        };
        let base = std::fs::canonicalize(parent).map_err(|e| {
            SplitError::Usage(format!(
                "{}: cannot resolve the folder: {e}",
                parent.display()
            ))
        })?;
        Ok(PipelineSource { name, base, text })
    }

    /// The validated pipeline.
    pub fn spec(&self) -> Result<PipelineSpec, SplitError> {
        Ok(config::parse(&self.text, &self.name, &self.base, &[])?)
    }
}

/// What a file was when it was planned: size, modification time and a
/// checksum of its first and last MiB (cheap, and catches a replaced or
/// re-encoded file of the same name).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileIdentity {
    pub path: PathBuf,
    pub size: u64,
    /// Modification time, nanoseconds since the Unix epoch.
    pub mtime_ns: i128,
    /// CRC-32 of the first and the last MiB (hex).
    pub head_tail_crc32: String,
}

impl FileIdentity {
    pub fn of(path: &Path) -> Result<Self, IoError> {
        let mut f = std::fs::File::open(path).map_err(|e| IoError::open(path, e))?;
        let meta = f.metadata().map_err(|e| IoError::open(path, e))?;
        let mtime_ns = meta
            .modified()
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map(|d| d.as_nanos() as i128)
            .unwrap_or(0);
        const MIB: u64 = 1 << 20;
        let mut h = crc32fast::Hasher::new();
        let mut buf = vec![0u8; MIB.min(meta.len()) as usize];
        let read = |f: &mut std::fs::File, buf: &mut [u8]| {
            f.read_exact(buf).map_err(|e| IoError::open(path, e))
        };
        read(&mut f, &mut buf)?;
        h.update(&buf);
        if meta.len() > MIB {
            let tail = MIB.min(meta.len() - MIB);
            f.seek(SeekFrom::Start(meta.len() - tail))
                .map_err(|e| IoError::open(path, e))?;
            buf.resize(tail as usize, 0);
            read(&mut f, &mut buf)?;
            h.update(&buf);
        }
        Ok(FileIdentity {
            path: path.to_path_buf(),
            size: meta.len(),
            mtime_ns,
            head_tail_crc32: format!("{:08x}", h.finalize()),
        })
    }

    /// Why the file is no longer the one recorded, if it is not.
    pub fn changed(&self) -> Option<String> {
        match FileIdentity::of(&self.path) {
            Err(e) => Some(e.to_string()),
            Ok(now) if now.size != self.size => Some(format!(
                "its size is {} bytes, the plan's was {}",
                now.size, self.size
            )),
            Ok(now) if now.mtime_ns != self.mtime_ns => {
                Some("it was modified after the plan was made".into())
            }
            Ok(now) if now.head_tail_crc32 != self.head_tail_crc32 => {
                Some("its contents differ from the plan's".into())
            }
            Ok(_) => None,
        }
    }
}

/// The input's identity: the video file, or a sequence's first and last
/// files (and its timestamps CSV); nothing for a synthetic scene.
pub fn input_identity(spec: &PipelineSpec, frames: u64) -> Result<Vec<FileIdentity>, IoError> {
    match &spec.input {
        InputSpec::Video { path, .. } => Ok(vec![FileIdentity::of(path)?]),
        InputSpec::Sequence(o) => {
            let pattern = crate::io::pattern::FramePattern::parse(&o.pattern)?;
            let start = match o.start {
                Some(s) => s,
                None => pattern.scan()?.first().copied().unwrap_or(0),
            };
            let mut ids = vec![FileIdentity::of(&pattern.path(start))?];
            if frames > 1 {
                ids.push(FileIdentity::of(&pattern.path(start + frames - 1))?);
            }
            if let Some(t) = &o.timestamps {
                ids.push(FileIdentity::of(t)?);
            }
            Ok(ids)
        }
        InputSpec::Synthetic(_) => Ok(Vec::new()),
    }
}

/// One chunk of the plan: a range of frames and the actor's state before
/// its first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chunk {
    pub index: u32,
    pub first_frame: u64,
    pub frames: u64,
    pub first_pts: Pts,
    pub last_pts: Pts,
    /// The same two times in seconds, for people.
    pub first_pts_s: f64,
    pub last_pts_s: f64,
    /// The actor's state before `first_frame` (its `next_frame` is it).
    pub checkpoint: ActorCheckpoint,
}

/// `DIR/plan.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    pub version: u32,
    /// A checksum of the pipeline, the input's identity and the chunks:
    /// chunks rendered for another plan carry another id.
    pub id: String,
    pub pipeline: PipelineSource,
    /// The pipeline as resolved, for people (the text above is what counts).
    pub resolved: Vec<String>,
    pub input: Vec<FileIdentity>,
    pub frames: u64,
    /// Frame size, pixels (for resource estimates).
    pub width: usize,
    pub height: usize,
    pub chunks: Vec<Chunk>,
    /// Wall time of the plan pass, seconds.
    pub plan_seconds: f64,
}

impl Plan {
    pub fn path(dir: &Path) -> PathBuf {
        dir.join(PLAN_FILE)
    }

    /// Reads and checks `DIR/plan.json`.
    pub fn read(dir: &Path) -> Result<Plan, SplitError> {
        let path = Plan::path(dir);
        let bad = |reason: String| SplitError::Plan {
            path: path.clone(),
            reason,
        };
        let text = std::fs::read_to_string(&path).map_err(|e| {
            bad(format!(
                "cannot read the plan: {e} (made by adaptone plan … -o DIR)"
            ))
        })?;
        let plan: Plan =
            serde_json::from_str(&text).map_err(|e| bad(format!("not a valid plan: {e}")))?;
        if plan.version != PLAN_VERSION {
            return Err(bad(format!(
                "plan version {} (this adaptone reads version {PLAN_VERSION})",
                plan.version
            )));
        }
        if plan.id != plan.compute_id() {
            return Err(bad(
                "the plan was edited (its id does not match its contents)".into(),
            ));
        }
        let mut next = 0u64;
        for (k, c) in plan.chunks.iter().enumerate() {
            if c.index as usize != k
                || c.first_frame != next
                || c.frames == 0
                || c.checkpoint.next_frame != c.first_frame
            {
                return Err(bad(format!("chunk {k} does not follow the one before it")));
            }
            next += c.frames;
        }
        if next != plan.frames || plan.chunks.is_empty() {
            return Err(bad(format!(
                "the chunks cover {next} frames, the plan says {}",
                plan.frames
            )));
        }
        Ok(plan)
    }

    /// The id of this plan's contents.
    pub fn compute_id(&self) -> String {
        let mut h = crc32fast::Hasher::new();
        // Everything but the decimal copies of times (floats for people).
        let chunks: Vec<_> = self
            .chunks
            .iter()
            .map(|c| {
                (
                    c.index,
                    c.first_frame,
                    c.frames,
                    c.first_pts,
                    c.last_pts,
                    &c.checkpoint,
                )
            })
            .collect();
        let parts = (
            &self.pipeline,
            &self.input,
            chunks,
            self.frames,
            self.version,
        );
        h.update(serde_json::to_string(&parts).unwrap_or_default().as_bytes());
        format!("{:08x}-{:x}", h.finalize(), self.frames)
    }

    /// Fails when the input is not the file that was planned.
    pub fn check_input(&self) -> Result<(), SplitError> {
        for f in &self.input {
            if let Some(reason) = f.changed() {
                return Err(SplitError::InputChanged {
                    path: f.path.clone(),
                    reason,
                });
            }
        }
        Ok(())
    }

    pub fn chunk(&self, k: u32) -> Result<&Chunk, SplitError> {
        self.chunks.get(k as usize).ok_or_else(|| {
            SplitError::Usage(format!(
                "chunk {k} does not exist: the plan has chunks 0 to {}",
                self.chunks.len().saturating_sub(1)
            ))
        })
    }
}

/// A file a chunk wrote, with its checksum.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileSum {
    pub path: PathBuf,
    pub size: u64,
    pub crc32: String,
}

impl FileSum {
    pub fn of(path: &Path) -> Result<Self, IoError> {
        let mut f = std::fs::File::open(path).map_err(|e| IoError::open(path, e))?;
        let mut h = crc32fast::Hasher::new();
        let mut buf = vec![0u8; 1 << 20];
        let mut size = 0u64;
        loop {
            let n = f.read(&mut buf).map_err(|e| IoError::open(path, e))?;
            if n == 0 {
                break;
            }
            size += n as u64;
            h.update(&buf[..n]);
        }
        Ok(FileSum {
            path: path.to_path_buf(),
            size,
            crc32: format!("{:08x}", h.finalize()),
        })
    }

    /// Why the file on disk is not this one, if it is not.
    pub fn mismatch(&self) -> Option<String> {
        match FileSum::of(&self.path) {
            Err(_) => Some(format!("{} is missing", self.path.display())),
            Ok(now) if now != *self => Some(format!(
                "{} changed since it was rendered (checksum)",
                self.path.display()
            )),
            Ok(_) => None,
        }
    }
}

/// `DIR/chunks/chunk-K.json`: written last, when every file of the chunk
/// is complete.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChunkDone {
    pub plan_id: String,
    pub chunk: u32,
    pub frames: u64,
    /// The video segment or the frame files, then the trace (and a
    /// sequence's timestamps).
    pub files: Vec<FileSum>,
    /// Wall time of the render, seconds.
    pub seconds: f64,
    pub host: String,
}

/// The files of chunk `k` in the plan folder.
pub struct ChunkPaths {
    pub manifest: PathBuf,
    pub trace: PathBuf,
    pub segment: PathBuf,
    pub timestamps: PathBuf,
}

impl ChunkPaths {
    pub fn new(dir: &Path, k: u32) -> Self {
        let d = dir.join(CHUNKS_DIR);
        let stem = format!("chunk-{k:05}");
        ChunkPaths {
            manifest: d.join(format!("{stem}.json")),
            trace: d.join(format!("{stem}.trace.csv")),
            segment: d.join(format!("{stem}.nut")),
            timestamps: d.join(format!("{stem}.timestamps.csv")),
        }
    }
}

/// Why chunk `k` is not done for `plan`, `None` when it is: its manifest is
/// there, from this plan, and every file it lists has its checksum.
pub fn chunk_status(dir: &Path, plan: &Plan, k: u32) -> Option<String> {
    let p = ChunkPaths::new(dir, k);
    let Ok(text) = std::fs::read_to_string(&p.manifest) else {
        return Some("not rendered".into());
    };
    let done: ChunkDone = match serde_json::from_str(&text) {
        Ok(d) => d,
        Err(e) => return Some(format!("{}: unreadable: {e}", p.manifest.display())),
    };
    if done.plan_id != plan.id {
        return Some(format!(
            "rendered for another plan ({}, this plan is {})",
            done.plan_id, plan.id
        ));
    }
    let expected = plan.chunks.get(k as usize).map(|c| c.frames);
    if done.chunk != k || Some(done.frames) != expected {
        return Some("its manifest is for another chunk".into());
    }
    done.files.iter().find_map(FileSum::mismatch)
}

/// The machine's name (for manifests and messages).
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "unknown".into())
}

/// Writes `value` as pretty JSON at `path`, atomically.
fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), IoError> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| IoError::write(path, format!("cannot serialise: {e}")))?;
    crate::io::atomic::write_atomically(
        path,
        |tmp| std::fs::write(tmp, format!("{text}\n")).map_err(|e| IoError::write(path, e)),
        |reason| IoError::write(path, reason),
    )
}

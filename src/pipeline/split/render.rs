//! Rendering one chunk from its checkpoint: the source seeks to the chunk's
//! first frame, the pipeline runs with the actor resumed from the plan's
//! state, the chunk's outputs go to `DIR/chunks/` (a video segment) or to
//! the final frame names (a sequence), each written atomically, and the
//! manifest ([`ChunkDone`]) goes last. A chunk whose manifest is there with
//! every checksum right is skipped; a killed render leaves no manifest, so
//! running it again redoes the chunk.

use super::{Chunk, ChunkDone, ChunkPaths, FileSum, Plan, SplitError, chunk_status, write_json};
use crate::io::guard;
use crate::io::lock::OutputLock;
use crate::io::video::{Container, VideoSink, remux};
use crate::io::{Frame, FrameSink, FrameSource, IoError, SourceInfo};
use crate::pipeline::config::{InputSpec, OutputSpec, PipelineSpec};
use crate::pipeline::{Control, Progress, RunSettings, build, run};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// How chunks are rendered.
#[derive(Clone, Copy, Debug)]
pub struct RenderOptions {
    pub progress: Progress,
    /// Worker threads of each pool (default: the pipeline's `workers`).
    pub workers: Option<usize>,
    /// Install Ctrl-C / SIGTERM handlers.
    pub handle_signals: bool,
}

/// What rendering a chunk did.
#[derive(Clone, Debug, PartialEq)]
pub enum RenderOutcome {
    /// Already rendered for this plan (every checksum right).
    Skipped,
    Rendered {
        frames: u64,
        seconds: f64,
    },
}

/// Renders chunk `k` of the plan in `dir`.
pub fn render(dir: &Path, k: u32, opts: &RenderOptions) -> Result<RenderOutcome, SplitError> {
    let plan = Plan::read(dir)?;
    render_chunk(dir, &plan, k, opts)
}

/// Renders chunk `k` of `plan` (read from `dir`).
pub fn render_chunk(
    dir: &Path,
    plan: &Plan,
    k: u32,
    opts: &RenderOptions,
) -> Result<RenderOutcome, SplitError> {
    let started = Instant::now();
    let chunk = plan.chunk(k)?.clone();
    let paths = ChunkPaths::new(dir, k);
    // Held until the chunk is done: the same chunk rendered twice at once
    // fails here, naming the other process.
    let _claim = OutputLock::claim(&paths.manifest)?;
    if chunk_status(dir, plan, k).is_none() {
        return Ok(RenderOutcome::Skipped);
    }
    plan.check_input()?;
    let spec = plan.pipeline.spec()?;
    if paths.manifest.exists() {
        std::fs::remove_file(&paths.manifest).map_err(|e| IoError::write(&paths.manifest, e))?;
    }
    for p in [&paths.trace, &paths.segment, &paths.timestamps] {
        guard::remove_stale_temps_of(p);
    }
    let opened = build::open_source(&spec)?;
    let (sink, frame_files) = chunk_sink(&spec, &opened, &paths, &chunk)?;
    let mut source = opened.source;
    let first = chunk
        .first_pts
        .timestamp()
        .ok_or_else(|| SplitError::Usage(format!("chunk {k}: invalid first_pts")))?;
    source.seek_frame(chunk.first_frame, first)?;
    let source = Box::new(ChunkSource {
        inner: source,
        chunk: chunk.clone(),
        delivered: 0,
    });
    let settings = RunSettings {
        model: spec.model.clone(),
        display: spec.display,
        trace: Some(paths.trace.clone()),
        workers: opts.workers.unwrap_or(spec.workers),
        queue: spec.queue,
        progress: opts.progress,
        handle_signals: opts.handle_signals,
        kernel: spec.kernel,
        resume: Some(chunk.checkpoint.clone()),
    };
    let report = run(
        source,
        sink,
        build::kernel(&spec),
        settings,
        Arc::new(Control::default()),
    )?;
    if report.frames_written != chunk.frames {
        return Err(SplitError::Chunks(format!(
            "chunk {k}: {} frames written, the plan has {}",
            report.frames_written, chunk.frames
        )));
    }
    let mut files = Vec::new();
    match &frame_files {
        None => files.push(FileSum::of(&paths.segment)?),
        Some(names) => {
            for n in names {
                files.push(FileSum::of(n)?);
            }
            files.push(FileSum::of(&paths.timestamps)?);
        }
    }
    files.push(FileSum::of(&paths.trace)?);
    let done = ChunkDone {
        plan_id: plan.id.clone(),
        chunk: k,
        frames: chunk.frames,
        files,
        seconds: started.elapsed().as_secs_f64(),
        host: super::host_name(),
    };
    write_json(&paths.manifest, &done)?;
    Ok(RenderOutcome::Rendered {
        frames: chunk.frames,
        seconds: done.seconds,
    })
}

/// A chunk's sink and (for sequences) the frame files it writes.
type ChunkSink = (Box<dyn FrameSink>, Option<Vec<PathBuf>>);

/// The sink of a chunk, and (for sequences) the frame files it writes.
fn chunk_sink(
    spec: &PipelineSpec,
    opened: &build::OpenedSource,
    paths: &ChunkPaths,
    chunk: &Chunk,
) -> Result<ChunkSink, SplitError> {
    let names = |pattern: &str, start: u64| -> Result<Vec<PathBuf>, IoError> {
        let p = crate::io::pattern::FramePattern::parse(pattern)?;
        Ok((chunk.first_frame..chunk.first_frame + chunk.frames)
            .map(|i| p.path(start + i))
            .collect())
    };
    let mut chunk_spec = spec.clone();
    match &mut chunk_spec.output {
        OutputSpec::Video { path, options } => {
            // Every timestamp shifted as the whole run's would be.
            let shift = match &spec.input {
                InputSpec::Video { path: input, .. } => match Container::from_path(path) {
                    Some(c) => Some(
                        remux::plan(input, path, c, &spec.streams, options.keep_start_time)?.shift,
                    ),
                    None => None,
                },
                _ => None,
            };
            if let Some(dir) = paths.segment.parent() {
                std::fs::create_dir_all(dir).map_err(|e| IoError::write(dir, e))?;
            }
            let (w, h) = (opened.info.width, opened.info.height);
            let mut sink = VideoSink::create(&paths.segment, w, h, options)?;
            sink.set_tags(build::output_tags(spec));
            if let Some(r) = opened.frame_rate {
                sink.set_frame_rate_hint(r.num(), r.den());
            }
            if let Some(s) = shift {
                sink.set_shift(s);
            }
            Ok((Box::new(sink), None))
        }
        OutputSpec::ExrSequence(o) => {
            o.timestamps = Some(paths.timestamps.clone());
            let files = names(&o.pattern, o.start)?;
            Ok((build::create_sink(&chunk_spec, opened, None)?, Some(files)))
        }
        OutputSpec::PngSequence(o) => {
            o.timestamps = Some(paths.timestamps.clone());
            let files = names(&o.pattern, o.start)?;
            Ok((build::create_sink(&chunk_spec, opened, None)?, Some(files)))
        }
        OutputSpec::Null => Err(SplitError::Usage(
            "output.kind null has nothing to render".into(),
        )),
    }
}

/// The frames of one chunk: a positioned source, stopped after the chunk's
/// last frame, which must have the planned timestamp.
struct ChunkSource {
    inner: Box<dyn FrameSource>,
    chunk: Chunk,
    delivered: u64,
}

impl FrameSource for ChunkSource {
    fn info(&self) -> &SourceInfo {
        self.inner.info()
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        if self.delivered == self.chunk.frames {
            return Ok(None);
        }
        let index = self.chunk.first_frame + self.delivered;
        let what = self.inner.info().description.clone();
        let seek_err = |reason: String| IoError::Seek {
            what: what.clone(),
            frame: index,
            reason,
        };
        let Some(f) = self.inner.next_frame()? else {
            return Err(seek_err(format!(
                "the input ends before frame {index}, which the plan has (the input changed?)"
            )));
        };
        if f.index != index {
            return Err(seek_err(format!("the source delivered frame {}", f.index)));
        }
        self.delivered += 1;
        let expected = if self.delivered == 1 {
            Some(self.chunk.first_pts)
        } else if self.delivered == self.chunk.frames {
            Some(self.chunk.last_pts)
        } else {
            None
        };
        if let Some(e) = expected
            && crate::pipeline::checkpoint::Pts::from(f.pts) != e
        {
            return Err(seek_err(format!(
                "the frame is at {} s, the plan has it at {} s (the input changed?)",
                f.pts.seconds(),
                e.timestamp().map(|t| t.seconds()).unwrap_or(f64::NAN)
            )));
        }
        Ok(Some(f))
    }
}

/// Renders every chunk not yet done, `jobs` at a time, on this machine.
/// Returns each chunk's outcome (in chunk order), or the first error.
pub fn render_all(
    dir: &Path,
    jobs: usize,
    opts: &RenderOptions,
) -> Result<Vec<RenderOutcome>, SplitError> {
    let plan = Plan::read(dir)?;
    let n = plan.chunks.len();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: std::sync::Mutex<Vec<Option<Result<RenderOutcome, SplitError>>>> =
        std::sync::Mutex::new((0..n).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, n.max(1)) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    if k >= n {
                        break;
                    }
                    let r = render_chunk(dir, &plan, k as u32, opts);
                    let failed = r.is_err();
                    if let Ok(mut all) = results.lock() {
                        all[k] = Some(r);
                    }
                    if failed {
                        // Stop taking new chunks; the others finish theirs.
                        next.store(n, std::sync::atomic::Ordering::SeqCst);
                        break;
                    }
                }
            });
        }
    });
    let all = results.into_inner().unwrap_or_default();
    let mut out = Vec::new();
    for (k, r) in all.into_iter().enumerate() {
        match r {
            Some(Ok(o)) => out.push(o),
            Some(Err(e)) => {
                return Err(SplitError::Chunks(format!("chunk {k}: {e}")));
            }
            None => {}
        }
    }
    Ok(out)
}

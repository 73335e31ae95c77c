//! The join: every chunk present, complete and from this plan (else the
//! missing or stale ones are named with the command that redoes them);
//! then the video segments are joined by stream copy with the input's other
//! streams, or a sequence's timestamps CSV is written; and the trace, from
//! the chunks' traces, which must equal the plan pass's.

use super::{ChunkPaths, PLAN_TRACE, Plan, SplitError, chunk_status};
use crate::io::IoError;
use crate::io::atomic::write_atomically;
use crate::io::video::{Container, concat_segments, remux};
use crate::pipeline::build;
use crate::pipeline::config::{InputSpec, OutputSpec};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What a join wrote.
#[derive(Clone, Debug)]
pub struct JoinReport {
    pub frames: u64,
    pub chunks: usize,
    /// The video file, or a sequence's timestamps CSV.
    pub output: PathBuf,
    pub trace: Option<PathBuf>,
    /// Packets of the input's other streams copied (video).
    pub other_packets: u64,
    pub seconds: f64,
}

/// The chunks of the plan in `dir` that are not done, with why.
pub fn missing_chunks(dir: &Path, plan: &Plan) -> Vec<(u32, String)> {
    (0..plan.chunks.len() as u32)
        .filter_map(|k| chunk_status(dir, plan, k).map(|why| (k, why)))
        .collect()
}

/// Joins the chunks of the plan in `dir`. A video goes to `out` (default:
/// the pipeline's `output.path`); a sequence's frames are already at their
/// final names (`out`, if given, must be the pipeline's pattern).
pub fn join(dir: &Path, out: Option<&Path>) -> Result<JoinReport, SplitError> {
    let started = Instant::now();
    let plan = Plan::read(dir)?;
    let spec = plan.pipeline.spec()?;
    let missing = missing_chunks(dir, &plan);
    if !missing.is_empty() {
        let mut msg = format!(
            "{} of {} chunks are not done:",
            missing.len(),
            plan.chunks.len()
        );
        for (k, why) in &missing {
            msg += &format!("\n  chunk {k}: {why}");
        }
        let ks: Vec<String> = missing.iter().map(|(k, _)| k.to_string()).collect();
        msg += &format!(
            "\nredo them with: {}\n  (or on Slurm: sbatch --array={} {})",
            missing
                .iter()
                .map(|(k, _)| format!("adaptone render {} --chunk {k}", dir.display()))
                .collect::<Vec<_>>()
                .join("; "),
            ks.join(","),
            dir.join(super::slurm::RENDER_SBATCH).display()
        );
        return Err(SplitError::Chunks(msg));
    }
    plan.check_input()?;
    let chunk_paths: Vec<ChunkPaths> = (0..plan.chunks.len() as u32)
        .map(|k| ChunkPaths::new(dir, k))
        .collect();
    let (output, other_packets) = match &spec.output {
        OutputSpec::Video { path, options } => {
            let out = out.map(Path::to_path_buf).unwrap_or_else(|| path.clone());
            let container = Container::from_path(&out).ok_or_else(|| {
                SplitError::Usage(format!(
                    "{}: not a video container (.mp4, .mkv, .mov)",
                    out.display()
                ))
            })?;
            let streams = match &spec.input {
                InputSpec::Video { path: input, .. } => Some(remux::plan(
                    input,
                    &out,
                    container,
                    &spec.streams,
                    options.keep_start_time,
                )?),
                _ => None,
            };
            if let Some(w) = streams.as_ref().and_then(|p| p.dropped_warning()) {
                tracing::warn!("{w}");
            }
            // Each segment's first frame at its input time, shifted as the
            // single run's sink shifts every frame.
            let shift = streams.as_ref().map(|p| p.shift);
            let mut segments = Vec::new();
            for (c, p) in plan.chunks.iter().zip(&chunk_paths) {
                let t = c.first_pts.timestamp().ok_or_else(|| {
                    SplitError::Usage(format!("chunk {}: invalid first_pts", c.index))
                })?;
                let ticks = t.ticks - shift.map(|s| remux::rescale_floor(s, t.base)).unwrap_or(0);
                segments.push((p.segment.clone(), crate::io::Timestamp::new(ticks, t.base)));
            }
            let _claim = crate::io::lock::OutputLock::claim(&out)?;
            let s = concat_segments(
                &segments,
                &out,
                streams.as_ref(),
                &build::output_tags(&spec),
            )?;
            (s.path, s.other_packets)
        }
        OutputSpec::ExrSequence(_) | OutputSpec::PngSequence(_) => {
            let (pattern, explicit) = match &spec.output {
                OutputSpec::ExrSequence(o) => (&o.pattern, &o.timestamps),
                OutputSpec::PngSequence(o) => (&o.pattern, &o.timestamps),
                _ => unreachable!("matched above"),
            };
            if let Some(o) = out
                && o != Path::new(pattern)
            {
                return Err(SplitError::Usage(format!(
                    "-o {}: a sequence's chunks are rendered under their final names ({pattern}); \
                     leave -o out or give that pattern",
                    o.display()
                )));
            }
            let ts = build::sequence_timestamps(pattern, explicit);
            let parts: Vec<PathBuf> = chunk_paths.iter().map(|p| p.timestamps.clone()).collect();
            concat_csv(&parts, &ts)?;
            (ts, 0)
        }
        OutputSpec::Null => {
            return Err(SplitError::Usage(
                "output.kind null: nothing to join".into(),
            ));
        }
    };
    // The trace: the rows that rendered the chunks, checked against the plan's.
    let traces: Vec<PathBuf> = chunk_paths.iter().map(|p| p.trace.clone()).collect();
    let joined = concat_text(&traces)?;
    let planned = dir.join(PLAN_TRACE);
    let planned_text = std::fs::read_to_string(&planned).map_err(|e| IoError::open(&planned, e))?;
    if joined != planned_text {
        return Err(SplitError::Chunks(format!(
            "the chunks' traces differ from the plan pass's {} (a chunk was rendered with \
             another build or settings?)",
            planned.display()
        )));
    }
    let trace = match &spec.trace {
        Some(t) => {
            write_text(t, &joined)?;
            Some(t.clone())
        }
        None => None,
    };
    Ok(JoinReport {
        frames: plan.frames,
        chunks: plan.chunks.len(),
        output,
        trace,
        other_packets,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The CSV files' texts joined: the first one's header, then every file's
/// rows. Every file must have the same header.
fn concat_text(parts: &[PathBuf]) -> Result<String, IoError> {
    let mut out = String::new();
    let mut header: Option<String> = None;
    for p in parts {
        let text = std::fs::read_to_string(p).map_err(|e| IoError::open(p, e))?;
        let (h, rows) = text.split_once('\n').unwrap_or((&text, ""));
        match &header {
            None => {
                header = Some(h.to_string());
                out.push_str(h);
                out.push('\n');
            }
            Some(first) if first != h => {
                return Err(IoError::write(
                    p,
                    "its header differs from the first chunk's",
                ));
            }
            Some(_) => {}
        }
        out.push_str(rows);
    }
    Ok(out)
}

fn write_text(path: &Path, text: &str) -> Result<(), IoError> {
    if let Some(d) = path.parent()
        && !d.as_os_str().is_empty()
    {
        std::fs::create_dir_all(d).map_err(|e| IoError::write(d, e))?;
    }
    write_atomically(
        path,
        |tmp| std::fs::write(tmp, text.as_bytes()).map_err(|e| IoError::write(path, e)),
        |reason| IoError::write(path, reason),
    )
}

fn concat_csv(parts: &[PathBuf], to: &Path) -> Result<(), IoError> {
    let text = concat_text(parts)?;
    write_text(to, &text)
}

//! Slurm job scripts for a plan (`docs/SCALE.md`): `render.sbatch`, an
//! array job with one chunk per task (`SLURM_ARRAY_TASK_ID`), resources
//! from the pipeline's `workers`; `join.sbatch`, submitted after it with
//! `--dependency=afterok:`; and `submit.sh`, which submits the pair.
//! The scripts only call `adaptone render DIR --chunk K` and `adaptone
//! join DIR`: the chunk contract stays engine-neutral.

use super::{Plan, SplitError};
use crate::io::IoError;
use crate::pipeline::config::PipelineSpec;
use std::path::{Path, PathBuf};

pub const RENDER_SBATCH: &str = "render.sbatch";
pub const JOIN_SBATCH: &str = "join.sbatch";
pub const SUBMIT: &str = "submit.sh";
/// The folder of the jobs' logs, in the plan folder.
pub const LOGS: &str = "logs";

/// Memory a chunk's render needs, MiB: every frame the pipeline can hold
/// at once (`frames_in_flight_bound`) at 16 bytes a pixel (linear f32 RGB
/// and its output), plus 512 MiB for the codec and the program.
pub fn render_mem_mib(plan: &Plan, spec: &PipelineSpec) -> u64 {
    let frames = crate::pipeline::frames_in_flight_bound(spec.workers, spec.queue) as u64;
    let frame = (plan.width * plan.height) as u64 * 16;
    512 + (frames * frame).div_ceil(1 << 20)
}

/// Single-quotes `s` for a shell.
fn sh(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// Writes `render.sbatch`, `join.sbatch` and `submit.sh` into the plan
/// folder `dir`; returns their paths.
pub fn emit(dir: &Path, plan: &Plan, spec: &PipelineSpec) -> Result<Vec<PathBuf>, SplitError> {
    let dir_abs = std::fs::canonicalize(dir).map_err(|e| IoError::write(dir, e))?;
    let logs = dir_abs.join(LOGS);
    std::fs::create_dir_all(&logs).map_err(|e| IoError::write(&logs, e))?;
    let exe = std::env::current_exe()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|_| "adaptone".into());
    let d = sh(&dir_abs.display().to_string());
    let n = plan.chunks.len();
    let workers = spec.workers.max(1);
    let header = |what: &str| {
        format!(
            "#!/bin/bash\n\
             # Written by `adaptone plan … --emit slurm` for the plan {id} ({frames} frames, {n} chunks).\n\
             # {what}\n\
             # Needs the plan folder, the input and the outputs on a filesystem every node sees\n\
             # at the same path, and adaptone at $ADAPTONE (default: the binary that made the plan).\n",
            id = plan.id,
            frames = plan.frames,
        )
    };
    let render = format!(
        "{}#SBATCH --job-name=adaptone-render\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={workers}\n\
         #SBATCH --mem={mem}M\n\
         #SBATCH --output={logs}/render-%A_%a.out\n\
         set -euo pipefail\n\
         ADAPTONE=${{ADAPTONE:-{exe}}}\n\
         # A finished chunk is skipped (its checksums are checked), so re-running a task is safe.\n\
         exec \"$ADAPTONE\" render {d} --chunk \"$SLURM_ARRAY_TASK_ID\" --workers \"${{SLURM_CPUS_PER_TASK:-{workers}}}\"\n",
        header("One chunk per array task: sbatch --array=K render.sbatch re-runs chunk K only."),
        last = n - 1,
        mem = render_mem_mib(plan, spec),
        logs = logs.display(),
        exe = sh(&exe),
    );
    let join = format!(
        "{}#SBATCH --job-name=adaptone-join\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --mem=1024M\n\
         #SBATCH --output={logs}/join-%j.out\n\
         set -euo pipefail\n\
         ADAPTONE=${{ADAPTONE:-{exe}}}\n\
         exec \"$ADAPTONE\" join {d}\n",
        header(
            "Submit after the render array: sbatch --dependency=afterok:ARRAY_JOB_ID join.sbatch"
        ),
        logs = logs.display(),
        exe = sh(&exe),
    );
    let submit = format!(
        "#!/bin/bash\n\
         # Submits the render array and the join after it (written by adaptone plan … --emit slurm).\n\
         set -euo pipefail\n\
         render=$(sbatch --parsable \"$@\" {r})\n\
         join=$(sbatch --parsable --dependency=afterok:${{render%%;*}} \"$@\" {j})\n\
         echo \"render array job ${{render%%;*}} ({n} tasks), join job ${{join%%;*}}\"\n",
        r = sh(&dir_abs.join(RENDER_SBATCH).display().to_string()),
        j = sh(&dir_abs.join(JOIN_SBATCH).display().to_string()),
    );
    let mut written = Vec::new();
    for (name, text) in [
        (RENDER_SBATCH, render),
        (JOIN_SBATCH, join),
        (SUBMIT, submit),
    ] {
        let path = dir_abs.join(name);
        crate::io::atomic::write_atomically(
            &path,
            |tmp| std::fs::write(tmp, &text).map_err(|e| IoError::write(&path, e)),
            |reason| IoError::write(&path, reason),
        )?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755));
        }
        written.push(path);
    }
    Ok(written)
}

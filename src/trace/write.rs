//! The trace: one CSV row per frame with the adaptation state that rendered
//! it. Same input and settings give a byte-identical trace; numbers are
//! printed in the shortest form that round-trips an `f64` (`{:e}`).

use crate::model::{AdaptedFrame, FrameParams, FrameStatistic};
use std::io::Write;

/// The columns, in order. The first thirteen are fixed by the pipeline
/// issue; later ones are additions.
pub const COLUMNS: &[&str] = &[
    "frame",
    "pts_s",
    "dt_s",
    "g_cone",
    "g_rod",
    "a_cone",
    "a_rod",
    "b_cone",
    "b_rod",
    "sigma_cone",
    "sigma_rod",
    "case",
    "nonfinite",
    "exposure_s",
    "black",
    "w_s",
    "k_s",
    "kernel",
    "rods",
    "von_kries",
    "lut_dims",
    "white_goal_x",
    "white_goal_y",
    "white_x",
    "white_y",
    "white_d",
];

/// One row of the trace.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceRow {
    pub frame: u64,
    pub pts_s: f64,
    pub dt_s: f64,
    pub stat: FrameStatistic,
    pub adapted: AdaptedFrame,
    pub params: FrameParams,
    /// The frame's white: goal, adapted, degree, rendered (issue 10).
    pub white: crate::model::chromatic::FrameWhite,
    /// What the kernel decided for this frame (strategy, shortcuts); `None`
    /// prints as the reference.
    pub decisions: Option<crate::kernel::KernelDecisions>,
}

impl TraceRow {
    /// The CSV line (no newline).
    pub fn to_csv(&self) -> String {
        let s = &self.adapted.state;
        let p = &self.params;
        let d = self
            .decisions
            .unwrap_or_else(crate::kernel::KernelDecisions::reference);
        format!(
            "{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{},{:e},{},{:e},{:e},{},{},{},{},{:e},{:e},{:e},{:e},{:e}",
            self.frame,
            self.pts_s,
            self.dt_s,
            self.stat.g_cone,
            self.stat.g_rod,
            s.a_cone,
            s.a_rod,
            s.b_cone,
            s.b_rod,
            p.sigma_cone,
            p.sigma_rod,
            p.case.number(),
            self.stat.nonfinite,
            self.adapted.exposure.get(),
            u8::from(self.adapted.black),
            p.w_s,
            p.k_s,
            d.strategy,
            u8::from(d.rods),
            u8::from(d.von_kries),
            d.lut_dims,
            self.white.goal.map_or(f64::NAN, |w| w.x),
            self.white.goal.map_or(f64::NAN, |w| w.y),
            self.white.adapted.x,
            self.white.adapted.y,
            self.white.degree,
        )
    }
}

/// Writes trace rows to a file as they come.
pub struct TraceWriter<W: Write> {
    out: W,
}

impl<W: Write> TraceWriter<W> {
    pub fn new(mut out: W) -> std::io::Result<Self> {
        writeln!(out, "{}", COLUMNS.join(","))?;
        Ok(TraceWriter { out })
    }

    pub fn row(&mut self, r: &TraceRow) -> std::io::Result<()> {
        writeln!(self.out, "{}", r.to_csv())
    }

    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// A trace being written: a temporary file beside the final one, moved to
/// the final name when the run completes, or to `NAME.partial.csv` when it
/// does not (so a trace at the final path is always a complete run's).
pub struct TraceFile {
    path: std::path::PathBuf,
    writer: TraceWriter<std::io::BufWriter<std::fs::File>>,
    rows: u64,
}

impl TraceFile {
    /// Creates the folder if needed and the temporary file, with the header.
    pub fn create(path: &std::path::Path) -> std::io::Result<Self> {
        if let Some(dir) = path.parent()
            && !dir.as_os_str().is_empty()
        {
            std::fs::create_dir_all(dir)?;
        }
        let f = std::fs::File::create(crate::io::atomic::temp_path(path))?;
        Ok(TraceFile {
            path: path.to_path_buf(),
            writer: TraceWriter::new(std::io::BufWriter::new(f))?,
            rows: 0,
        })
    }

    pub fn path(&self) -> &std::path::Path {
        &self.path
    }

    pub fn row(&mut self, r: &TraceRow) -> std::io::Result<()> {
        self.rows += 1;
        self.writer.row(r)
    }

    /// Flushes and moves the file to its final name (`complete`) or its
    /// partial name; returns where it is.
    pub fn finish(self, complete: bool) -> std::io::Result<std::path::PathBuf> {
        let tmp = crate::io::atomic::temp_path(&self.path);
        let target = if complete {
            self.path.clone()
        } else {
            crate::io::atomic::partial_path(&self.path)
        };
        let flushed = self
            .writer
            .finish()
            .and_then(|b| b.into_inner().map_err(|e| e.into_error()))
            .and_then(|f| f.sync_all());
        match flushed.and_then(|_| std::fs::rename(&tmp, &target)) {
            Ok(()) => Ok(target),
            Err(e) => {
                // Never at the final name; what reached the disk (whole rows
                // and perhaps the start of one) is kept as the partial trace.
                let partial = crate::io::atomic::partial_path(&self.path);
                if std::fs::rename(&tmp, &partial).is_err() {
                    let _ = std::fs::remove_file(&tmp);
                }
                Err(e)
            }
        }
    }
}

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
    /// The kernel strategy and decisions for this frame.
    pub kernel: String,
}

impl TraceRow {
    /// The CSV line (no newline).
    pub fn to_csv(&self) -> String {
        let s = &self.adapted.state;
        let p = &self.params;
        format!(
            "{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{},{:e},{},{:e},{:e},{}",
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
            self.kernel,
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

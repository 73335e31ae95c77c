//! Comparing the output frames of two runs (`trace diff --golden-frames …
//! --new-frames …`): CIEDE2000 per frame (`crate::metrics`), frames aligned
//! by presentation time like the traces.

use super::Trace;
use crate::io::video::{VideoSource, VideoSourceOptions};
use crate::io::{FramePixels, FrameSource};
use crate::metrics::DeltaEStats;
use crate::model::Encoding;
use std::path::{Path, PathBuf};

/// Per-frame ΔE₀₀ limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameTolerance {
    pub mean: f64,
    pub p99: f64,
    pub max: f64,
}

impl Default for FrameTolerance {
    /// The accuracy targets of the fast kernels: mean 0.3, p99 1.0, max 2.0.
    fn default() -> Self {
        FrameTolerance {
            mean: 0.3,
            p99: 1.0,
            max: 2.0,
        }
    }
}

impl FrameTolerance {
    pub fn passes(&self, s: &DeltaEStats) -> bool {
        s.mean <= self.mean && s.p99 <= self.p99 && s.max <= self.max
    }
}

/// One compared frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameDelta {
    pub frame: u64,
    pub t: f64,
    pub delta_e: DeltaEStats,
}

/// The comparison of two runs' frames.
#[derive(Clone, Debug, PartialEq)]
pub struct FramesReport {
    pub tolerance: FrameTolerance,
    pub compared: usize,
    /// Golden frames with no frame of NEW at the same time.
    pub unmatched: usize,
    pub worst: Option<FrameDelta>,
    pub first_exceeded: Option<FrameDelta>,
    /// Mean over compared frames of the per-frame mean ΔE.
    pub mean_of_means: f64,
    /// The largest per-frame p99 ΔE.
    pub max_p99: f64,
    /// Compared frames outside the tolerance.
    pub exceeded: usize,
    /// Frames whose sizes differ (not compared).
    pub size_mismatch: usize,
    /// Aligned by index rather than by time.
    pub by_index: bool,
}

impl FramesReport {
    pub fn passed(&self) -> bool {
        self.first_exceeded.is_none() && self.compared > 0 && self.size_mismatch == 0
    }

    pub fn render(&self) -> String {
        let t = &self.tolerance;
        let mut s = format!(
            "frames: {} compared{} ({} golden frames without a NEW frame at their time); \
             ΔE₀₀ per frame, limits mean {} / p99 {} / max {}\n",
            self.compared,
            if self.by_index {
                " by index"
            } else {
                " by presentation time"
            },
            self.unmatched,
            t.mean,
            t.p99,
            t.max
        );
        s += &format!(
            "  mean of per-frame means: {:.4}; largest per-frame p99: {:.3}; frames outside the limits: {}\n",
            self.mean_of_means, self.max_p99, self.exceeded
        );
        if let Some(w) = &self.worst {
            s += &format!(
                "  worst frame {} (t = {} s): mean {:.4}, p99 {:.3}, max {:.3}\n",
                w.frame, w.t, w.delta_e.mean, w.delta_e.p99, w.delta_e.max
            );
        }
        if let Some(f) = &self.first_exceeded {
            s += &format!(
                "  FIRST EXCEEDED at frame {} (t = {} s): mean {:.4}, p99 {:.3}, max {:.3}\n",
                f.frame, f.t, f.delta_e.mean, f.delta_e.p99, f.delta_e.max
            );
        }
        if self.size_mismatch > 0 {
            s += &format!("  {} frames differ in size\n", self.size_mismatch);
        }
        s
    }
}

/// Frames of a run: a video (its own timestamps) or a folder of PNG files in
/// name order (timestamps from the run's trace).
enum Frames {
    Video(Box<VideoSource>),
    Pngs {
        files: Vec<PathBuf>,
        times: Vec<f64>,
        next: usize,
    },
}

/// An 8-bit display frame.
struct Picture {
    t: f64,
    width: usize,
    height: usize,
    rgb: Vec<[u8; 3]>,
}

impl Frames {
    fn open(path: &Path, trace: &Trace) -> Result<Frames, String> {
        if path.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(path)
                .map_err(|e| format!("{}: {e}", path.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")))
                .collect();
            files.sort();
            Ok(Frames::Pngs {
                files,
                times: trace.times(),
                next: 0,
            })
        } else {
            let src = VideoSource::open(path, &VideoSourceOptions::default())
                .map_err(|e| e.to_string())?;
            Ok(Frames::Video(Box::new(src)))
        }
    }

    fn next(&mut self) -> Result<Option<Picture>, String> {
        match self {
            Frames::Pngs { files, times, next } => {
                let Some(p) = files.get(*next) else {
                    return Ok(None);
                };
                let t = times.get(*next).copied().unwrap_or(f64::NAN);
                *next += 1;
                let img = crate::io::png::read_png_rgb8(p).map_err(|e| e.to_string())?;
                Ok(Some(Picture {
                    t,
                    width: img.width() as usize,
                    height: img.height() as usize,
                    rgb: img.pixels().map(|p| p.0).collect(),
                }))
            }
            Frames::Video(src) => {
                let Some(f) = src.next_frame().map_err(|e| e.to_string())? else {
                    return Ok(None);
                };
                let rgb = match &f.pixels {
                    FramePixels::Yuv(p) => (0..p.height)
                        .flat_map(|y| (0..p.width).map(move |x| (x, y)))
                        .map(|(x, y)| {
                            let ycc = p
                                .signal
                                .range
                                .normalise(p.sample(x, y).map(f64::from), p.signal.bits);
                            p.signal
                                .matrix
                                .to_rgb(ycc)
                                .map(|v| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
                        })
                        .collect(),
                    FramePixels::Linear { .. } => {
                        return Err("expected an 8-bit Y'CbCr video".into());
                    }
                };
                Ok(Some(Picture {
                    t: f.pts.seconds(),
                    width: f.width,
                    height: f.height,
                    rgb,
                }))
            }
        }
    }
}

/// Compares NEW's frames with GOLDEN's, aligning them by presentation time
/// (frames of NEW at times GOLDEN does not have are skipped), or by index
/// with `by_index` (the same source frame rendered by two runs, e.g. with
/// different timing assumptions).
pub fn compare_frames(
    golden: &Path,
    golden_trace: &Trace,
    new: &Path,
    new_trace: &Trace,
    encoding: Encoding,
    tolerance: FrameTolerance,
    by_index: bool,
) -> Result<FramesReport, String> {
    let mut g = Frames::open(golden, golden_trace)?;
    let mut n = Frames::open(new, new_trace)?;
    let mut report = FramesReport {
        tolerance,
        compared: 0,
        unmatched: 0,
        worst: None,
        first_exceeded: None,
        mean_of_means: 0.0,
        max_p99: 0.0,
        exceeded: 0,
        size_mismatch: 0,
        by_index,
    };
    let mut sum_means = 0.0;
    let mut pending = n.next()?;
    let mut k = 0u64;
    while let Some(gp) = g.next()? {
        // Advance NEW to the first frame at or after the golden time.
        if !by_index {
            while pending.as_ref().is_some_and(|p| p.t < gp.t - 1e-9) {
                pending = n.next()?;
            }
        }
        match &pending {
            Some(np) if by_index || (np.t - gp.t).abs() <= 1e-9 => {
                if (np.width, np.height) != (gp.width, gp.height) {
                    report.size_mismatch += 1;
                } else {
                    let mut values = crate::metrics::delta_e_values8(&gp.rgb, &np.rgb, encoding);
                    let s = DeltaEStats::from_values(&mut values);
                    report.compared += 1;
                    sum_means += s.mean;
                    report.max_p99 = report.max_p99.max(s.p99);
                    report.exceeded += !tolerance.passes(&s) as usize;
                    let d = FrameDelta {
                        frame: k,
                        t: gp.t,
                        delta_e: s,
                    };
                    if report.worst.as_ref().is_none_or(|w| s.max > w.delta_e.max) {
                        report.worst = Some(d.clone());
                    }
                    if report.first_exceeded.is_none() && !tolerance.passes(&s) {
                        report.first_exceeded = Some(d);
                    }
                }
            }
            _ => report.unmatched += 1,
        }
        if by_index {
            pending = n.next()?;
        }
        k += 1;
    }
    report.mean_of_means = if report.compared > 0 {
        sum_means / report.compared as f64
    } else {
        0.0
    };
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three PNG frames of 8×4 grey, the second one brightened by `shift`
    /// codes in its left half (a real difference in 16 of its 32 pixels).
    fn frames(dir: &Path, shift: u8) {
        std::fs::create_dir_all(dir).unwrap();
        for k in 0..3 {
            let rgb: Vec<[u8; 3]> = (0..32)
                .map(|i| {
                    let v = 60 + 20 * k as u8;
                    if k == 1 && i % 8 < 4 {
                        [v + shift; 3]
                    } else {
                        [v; 3]
                    }
                })
                .collect();
            crate::io::png::write_png8(&dir.join(format!("f{k}.png")), 8, 4, &rgb).unwrap();
        }
    }

    #[test]
    fn report_counts_the_frames_outside_the_limits_and_the_largest_p99() {
        let d = tempfile::tempdir().unwrap();
        let trace = Trace::parse("frame,pts_s\n0,0\n1,0.5\n2,1\n", Path::new("t.csv")).unwrap();
        let (a, b, c) = (d.path().join("a"), d.path().join("b"), d.path().join("c"));
        frames(&a, 0);
        frames(&b, 0);
        frames(&c, 30);
        let tol = FrameTolerance::default();
        let same = compare_frames(&a, &trace, &b, &trace, Encoding::Srgb, tol, false).unwrap();
        assert_eq!((same.compared, same.exceeded), (3, 0));
        assert_eq!((same.mean_of_means, same.max_p99), (0.0, 0.0));
        let r = compare_frames(&a, &trace, &c, &trace, Encoding::Srgb, tol, false).unwrap();
        assert_eq!((r.compared, r.exceeded), (3, 1), "{}", r.render());
        let w = r.worst.as_ref().unwrap();
        assert_eq!(w.frame, 1);
        // Half the pixels moved: p99 is their ΔE, the mean half of it.
        assert!(r.max_p99 > 5.0 && (r.max_p99 - w.delta_e.max).abs() < 1e-9);
        assert!((w.delta_e.mean - w.delta_e.max / 2.0).abs() < 1e-9);
        assert!((r.mean_of_means - w.delta_e.mean / 3.0).abs() < 1e-9);
        assert!(r.render().contains("frames outside the limits: 1"));
    }
}

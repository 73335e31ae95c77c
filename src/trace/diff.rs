//! Comparing two traces by presentation time (`adaptone trace diff`).
//!
//! Frames are aligned by time, not by index, so runs of the same scene at
//! different frame rates can be compared:
//!
//! - a golden time present in NEW (to 1 ns) is compared directly;
//! - a golden time that falls between two NEW frames is compared against
//!   NEW's state *at that time*, computed with the model's exact update from
//!   the earlier NEW frame with the later frame's goal held (the model's own
//!   convention D3: a frame's goal holds over the interval that ends at it).
//!   This is exact for the state columns (`a_*`, `b_*`) and their `sigma_*`,
//!   and assumes NEW ran with the default model constants; columns that need
//!   the display or the frame's pixels (`case`, `w_s`, `k_s`, `nonfinite`,
//!   `black`, `dt_s`) are compared only at matched times.
//!
//! When ≥ 90% of each trace's times are present in the other (same cadence),
//! a golden time missing from NEW is a **dropped frame** and fails the diff;
//! otherwise the traces have different cadences and missing times are
//! interpolated.

use super::Trace;
use crate::model::{AdaptationState, ModelParams, hunt};
use std::collections::BTreeMap;

/// A per-column tolerance: a difference passes if it is within `abs` **or**
/// within `rel` of the larger magnitude.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    #[serde(default)]
    pub abs: f64,
    #[serde(default)]
    pub rel: f64,
}

impl Tolerance {
    pub const EXACT: Tolerance = Tolerance { abs: 0.0, rel: 0.0 };

    pub fn passes(&self, a: f64, b: f64) -> bool {
        if a == b || (a.is_nan() && b.is_nan()) {
            return true;
        }
        let d = (a - b).abs();
        d <= self.abs || d <= self.rel * a.abs().max(b.abs())
    }

    /// Parses `rel:1e-3`, `abs:1e-9`, `abs:1e-9,rel:1e-6` or a bare number (relative).
    pub fn parse(s: &str) -> Result<Tolerance, String> {
        let mut t = Tolerance::EXACT;
        for part in s.split(',') {
            let part = part.trim();
            let (kind, v) = part.split_once(':').unwrap_or(("rel", part));
            let v: f64 = v
                .trim()
                .parse()
                .map_err(|_| format!("'{part}': expected rel:X, abs:X or a number"))?;
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("'{part}': a tolerance must be a number ≥ 0"));
            }
            match kind.trim() {
                "rel" => t.rel = v,
                "abs" => t.abs = v,
                k => return Err(format!("'{k}': expected rel or abs")),
            }
        }
        Ok(t)
    }
}

/// Columns compared only where both traces have a frame at the same time.
const MATCHED_ONLY: &[&str] = &[
    "dt_s",
    "case",
    "w_s",
    "k_s",
    "nonfinite",
    "black",
    "white_goal_x",
    "white_goal_y",
    "white_x",
    "white_y",
    "white_d",
];
/// Columns never compared as values: the alignment keys, and the kernel's
/// per-frame decisions (they may differ between machines with different
/// instruction sets without the trajectory changing).
const NOT_COMPARED: &[&str] = &["frame", "pts_s", "rods", "von_kries", "lut_dims"];
/// Columns compared exactly by default.
const DISCRETE: &[&str] = &["case", "nonfinite", "black"];

/// The default tolerance of a column: exact for discrete columns, 1e-6
/// relative (and 1e-12 absolute) for continuous ones.
pub fn default_tolerance(column: &str) -> Tolerance {
    if DISCRETE.contains(&column) {
        Tolerance::EXACT
    } else {
        Tolerance {
            abs: 1e-12,
            rel: 1e-6,
        }
    }
}

/// Options of a diff.
#[derive(Clone, Debug, Default)]
pub struct DiffOptions {
    /// Per-column tolerances; `*` applies to every continuous column not named.
    pub tolerances: BTreeMap<String, Tolerance>,
    /// Model constants NEW ran with (for interpolation); default if `None`.
    pub params: Option<ModelParams>,
}

impl DiffOptions {
    pub fn tolerance(&self, column: &str) -> Tolerance {
        if let Some(t) = self.tolerances.get(column) {
            return *t;
        }
        if !DISCRETE.contains(&column)
            && let Some(t) = self.tolerances.get("*")
        {
            return *t;
        }
        default_tolerance(column)
    }
}

/// Where a difference was seen.
#[derive(Clone, Debug, PartialEq)]
pub struct At {
    /// Golden frame index (row number if the trace has no `frame` column).
    pub frame: u64,
    pub t: f64,
    pub golden: f64,
    pub new: f64,
}

/// The comparison of one column.
#[derive(Clone, Debug, PartialEq)]
pub struct ColumnDiff {
    pub name: String,
    pub tolerance: Tolerance,
    pub compared: usize,
    pub max_abs: f64,
    pub max_rel: f64,
    /// Where the largest absolute difference is.
    pub worst: Option<At>,
    /// The first frame beyond tolerance.
    pub first_exceeded: Option<At>,
}

impl ColumnDiff {
    pub fn passed(&self) -> bool {
        self.first_exceeded.is_none()
    }
}

/// How the traces were aligned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cadence {
    /// Most golden times are in NEW: missing ones are dropped frames.
    Same,
    /// Different frame times: NEW's state is interpolated at golden times.
    Resampled,
}

/// The result of a diff.
#[derive(Clone, Debug, PartialEq)]
pub struct DiffReport {
    pub golden_frames: usize,
    pub new_frames: usize,
    pub cadence: Cadence,
    pub matched: usize,
    pub interpolated: usize,
    /// Golden frames with no counterpart in NEW: (frame, t). With the same
    /// cadence these are dropped frames; otherwise times outside NEW's span.
    pub missing: Vec<(u64, f64)>,
    pub columns: Vec<ColumnDiff>,
    /// Golden times where some column was beyond tolerance.
    pub exceeded_times: Vec<f64>,
    /// Columns present in only one trace.
    pub only_in_golden: Vec<String>,
    pub only_in_new: Vec<String>,
}

impl DiffReport {
    pub fn passed(&self) -> bool {
        self.missing.is_empty()
            && self.columns.iter().all(ColumnDiff::passed)
            && self.new_frames > 0
    }

    /// A human-readable report (markdown-ish table).
    pub fn render(&self, golden: &str, new: &str) -> String {
        let mut s = String::new();
        let cad = match self.cadence {
            Cadence::Same => "same frame times",
            Cadence::Resampled => "different frame times",
        };
        s += &format!(
            "golden {golden}: {} frames; new {new}: {} frames ({cad})\n",
            self.golden_frames, self.new_frames
        );
        s += &format!(
            "aligned by presentation time: {} golden frames matched exactly, {} interpolated \
             (NEW's state at the golden time by the model's exact update, next frame's goal held)\n",
            self.matched, self.interpolated
        );
        if let Some((f, t)) = self.missing.first() {
            let what = match self.cadence {
                Cadence::Same => "dropped from NEW",
                Cadence::Resampled => "outside NEW's time span",
            };
            s += &format!(
                "MISSING: {} golden frames {what}; first: frame {f} at t = {t} s\n",
                self.missing.len()
            );
        }
        s += "\n| column | compared | max abs | max rel | tolerance | first exceeded | |\n";
        s += "|---|---|---|---|---|---|---|\n";
        for c in &self.columns {
            let first = c
                .first_exceeded
                .as_ref()
                .map(|a| format!("frame {} t={} s: {} vs {}", a.frame, a.t, a.golden, a.new))
                .unwrap_or_else(|| "—".into());
            s += &format!(
                "| {} | {} | {:.3e} | {:.3e} | abs {:e}, rel {:e} | {} | {} |\n",
                c.name,
                c.compared,
                c.max_abs,
                c.max_rel,
                c.tolerance.abs,
                c.tolerance.rel,
                first,
                if c.passed() { "ok" } else { "FAIL" }
            );
        }
        for (which, cols) in [("golden", &self.only_in_golden), ("new", &self.only_in_new)] {
            if !cols.is_empty() {
                s += &format!("(only in {which}, not compared: {})\n", cols.join(", "));
            }
        }
        s += if self.passed() {
            "\nresult: within tolerance\n"
        } else {
            "\nresult: DIFFERENT\n"
        };
        s
    }
}

const TIME_EPS: f64 = 1e-9;

/// Compares NEW against GOLDEN.
pub fn diff(golden: &Trace, new: &Trace, opts: &DiffOptions) -> DiffReport {
    let p = opts.params.unwrap_or_default();
    let gt = golden.times();
    let nt = new.times();
    // NEW's rows sorted by time (they are, unless the trace was edited).
    let mut order: Vec<usize> = (0..nt.len()).collect();
    order.sort_by(|a, b| nt[*a].total_cmp(&nt[*b]));
    let find_exact = |t: f64| -> Option<usize> {
        let i = order.partition_point(|&r| nt[r] < t - TIME_EPS);
        order
            .get(i)
            .copied()
            .filter(|&r| (nt[r] - t).abs() <= TIME_EPS)
    };
    let exact: Vec<Option<usize>> = gt.iter().map(|&t| find_exact(t)).collect();
    let n_exact = exact.iter().filter(|e| e.is_some()).count();
    // Same cadence when ≥ 90% of the times of each trace are in the other:
    // a 24 fps golden against 60 fps shares every other time (50%); against
    // 120 fps all golden times are in NEW but only 20% of NEW's are in the
    // golden. A dropped frame leaves both near 100%.
    let g_sorted = {
        let mut v = gt.clone();
        v.sort_by(f64::total_cmp);
        v
    };
    let new_in_golden = nt
        .iter()
        .filter(|&&t| {
            let i = g_sorted.partition_point(|&g| g < t - TIME_EPS);
            g_sorted.get(i).is_some_and(|&g| (g - t).abs() <= TIME_EPS)
        })
        .count();
    let cadence = if 10 * n_exact >= 9 * gt.len() && 10 * new_in_golden >= 9 * nt.len() {
        Cadence::Same
    } else {
        Cadence::Resampled
    };

    let frame_of = |r: usize| golden.get(r, "frame").map(|f| f as u64).unwrap_or(r as u64);
    let compared_cols: Vec<&String> = golden
        .columns
        .iter()
        .filter(|c| !NOT_COMPARED.contains(&c.as_str()) && new.column(c).is_some())
        .filter(|c| {
            golden
                .values
                .first()
                .is_none_or(|row| row[golden.column(c).unwrap_or(0)].is_some())
        })
        .collect();
    let mut cols: Vec<ColumnDiff> = compared_cols
        .iter()
        .map(|c| ColumnDiff {
            name: c.to_string(),
            tolerance: opts.tolerance(c),
            compared: 0,
            max_abs: 0.0,
            max_rel: 0.0,
            worst: None,
            first_exceeded: None,
        })
        .collect();

    let mut matched = 0;
    let mut interpolated = 0;
    let mut missing = Vec::new();
    let mut exceeded_times = Vec::new();
    for (gr, &t) in gt.iter().enumerate() {
        // NEW's values at t, by column name.
        let value = match exact[gr] {
            Some(nr) => NewAt::Row(nr),
            None if cadence == Cadence::Same => NewAt::Missing,
            None => {
                interpolate(new, &order, &nt, t, &p).map_or(NewAt::Missing, NewAt::Interpolated)
            }
        };
        if let NewAt::Missing = value {
            missing.push((frame_of(gr), t));
            continue;
        }
        let is_exact = matches!(value, NewAt::Row(_));
        let mut exceeded_here = false;
        if is_exact {
            matched += 1;
        } else {
            interpolated += 1;
        }
        for c in cols.iter_mut() {
            if !is_exact && MATCHED_ONLY.contains(&c.name.as_str()) {
                continue;
            }
            // Frame intervals differ by design between cadences.
            if cadence == Cadence::Resampled && c.name == "dt_s" {
                continue;
            }
            let (Some(g), Some(v)) = (golden.get(gr, &c.name), value.get(new, &c.name)) else {
                continue;
            };
            c.compared += 1;
            let d = (g - v).abs();
            let rel = if d == 0.0 {
                0.0
            } else {
                d / g.abs().max(v.abs())
            };
            let at = At {
                frame: frame_of(gr),
                t,
                golden: g,
                new: v,
            };
            if d > c.max_abs || (d.is_nan() && !c.max_abs.is_nan()) {
                c.max_abs = d;
                c.worst = Some(at.clone());
            }
            c.max_rel = c.max_rel.max(rel);
            if !c.tolerance.passes(g, v) {
                exceeded_here = true;
                if c.first_exceeded.is_none() {
                    c.first_exceeded = Some(at);
                }
            }
        }
        if exceeded_here {
            exceeded_times.push(t);
        }
    }
    let only = |a: &Trace, b: &Trace| -> Vec<String> {
        a.columns
            .iter()
            .filter(|c| b.column(c).is_none())
            .cloned()
            .collect()
    };
    DiffReport {
        golden_frames: golden.len(),
        new_frames: new.len(),
        cadence,
        matched,
        interpolated,
        missing,
        columns: cols,
        exceeded_times,
        only_in_golden: only(golden, new),
        only_in_new: only(new, golden),
    }
}

/// NEW's values at one golden time.
enum NewAt {
    Row(usize),
    Interpolated(BTreeMap<&'static str, f64>),
    Missing,
}

impl NewAt {
    fn get(&self, new: &Trace, column: &str) -> Option<f64> {
        match self {
            NewAt::Row(r) => new.get(*r, column),
            NewAt::Interpolated(m) => m.get(column).copied(),
            NewAt::Missing => None,
        }
    }
}

/// NEW's state at time `t` strictly between two of its frames (`None` outside
/// its span): the earlier frame's state advanced by `t − t_prev` with the
/// later frame's goal (exact, MODEL_NOTES S4/S5).
fn interpolate(
    new: &Trace,
    order: &[usize],
    nt: &[f64],
    t: f64,
    p: &ModelParams,
) -> Option<BTreeMap<&'static str, f64>> {
    let i = order.partition_point(|&r| nt[r] < t);
    if i == 0 || i >= order.len() {
        return None;
    }
    let (prev, next) = (order[i - 1], order[i]);
    let s = AdaptationState {
        a_cone: new.get(prev, "a_cone")?,
        a_rod: new.get(prev, "a_rod")?,
        b_cone: new.get(prev, "b_cone")?,
        b_rod: new.get(prev, "b_rod")?,
    };
    let (gc, gr) = (new.get(next, "g_cone")?, new.get(next, "g_rod")?);
    let at = s.advanced(gc, gr, t - nt[prev], p);
    let mut m = BTreeMap::new();
    m.insert("a_cone", at.a_cone);
    m.insert("a_rod", at.a_rod);
    m.insert("b_cone", at.b_cone);
    m.insert("b_rod", at.b_rod);
    m.insert("sigma_cone", hunt::sigma_cone(at.a_cone));
    m.insert("sigma_rod", hunt::sigma_rod(at.a_rod));
    m.insert("g_cone", gc);
    m.insert("g_rod", gr);
    if let (Some(e0), Some(e1)) = (new.get(prev, "exposure_s"), new.get(next, "exposure_s")) {
        let w = (t - nt[prev]) / (nt[next] - nt[prev]);
        m.insert("exposure_s", e0 + w * (e1 - e0));
    }
    Some(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// A trace of a held goal (G = 1000) from a dark start, sampled at `times`.
    fn held_trace(times: &[f64]) -> Trace {
        let p = ModelParams::default();
        let mut s = AdaptationState::steady(0.01, 0.008, &p);
        let mut csv = String::from(
            "frame,pts_s,dt_s,g_cone,g_rod,a_cone,a_rod,b_cone,b_rod,sigma_cone,sigma_rod\n",
        );
        let mut prev = 0.0;
        for (k, &t) in times.iter().enumerate() {
            s = s.advanced(1000.0, 843.0, t - prev, &p);
            csv += &format!(
                "{k},{t:e},{:e},1e3,8.43e2,{:e},{:e},{:e},{:e},{:e},{:e}\n",
                t - prev,
                s.a_cone,
                s.a_rod,
                s.b_cone,
                s.b_rod,
                hunt::sigma_cone(s.a_cone),
                hunt::sigma_rod(s.a_rod)
            );
            prev = t;
        }
        Trace::parse(&csv, Path::new("mem")).unwrap()
    }

    #[test]
    fn identical_traces_pass_with_zero_difference() {
        let t = held_trace(&[0.0, 0.1, 0.2, 0.3]);
        let r = diff(&t, &t, &DiffOptions::default());
        assert!(r.passed());
        assert_eq!(r.matched, 4);
        assert!(r.columns.iter().all(|c| c.max_abs == 0.0));
    }

    /// Held goal: 24 and 60 fps sample the same trajectory; the model-exact
    /// interpolation reproduces it to rounding.
    #[test]
    fn different_rates_of_a_held_goal_agree() {
        let t24: Vec<f64> = (1..=48).map(|k| k as f64 / 24.0).collect();
        let t60: Vec<f64> = (1..=120).map(|k| k as f64 / 60.0).collect();
        let g = held_trace(&t24);
        let n = held_trace(&t60);
        let mut opts = DiffOptions::default();
        opts.tolerances.insert(
            "*".into(),
            Tolerance {
                abs: 0.0,
                rel: 1e-9,
            },
        );
        let r = diff(&g, &n, &opts);
        assert_eq!(r.cadence, Cadence::Resampled);
        assert!(r.interpolated > 0 && r.matched > 0);
        assert!(r.passed(), "{}", r.render("24", "60"));
    }

    #[test]
    fn a_dropped_frame_is_found_at_the_right_frame() {
        let times: Vec<f64> = (0..30).map(|k| k as f64 / 30.0).collect();
        let g = held_trace(&times);
        let mut dropped = times.clone();
        dropped.remove(17);
        let n = held_trace(&dropped);
        let r = diff(&g, &n, &DiffOptions::default());
        assert_eq!(r.cadence, Cadence::Same);
        assert!(!r.passed());
        assert_eq!(r.missing.first().map(|m| m.0), Some(17));
    }

    #[test]
    fn tolerance_parsing() {
        assert_eq!(
            Tolerance::parse("1e-3").unwrap(),
            Tolerance {
                abs: 0.0,
                rel: 1e-3
            }
        );
        assert_eq!(
            Tolerance::parse("abs:1e-9,rel:2e-6").unwrap(),
            Tolerance {
                abs: 1e-9,
                rel: 2e-6
            }
        );
        assert!(Tolerance::parse("x:1").is_err() && Tolerance::parse("rel:-1").is_err());
        assert!(
            Tolerance {
                abs: 0.0,
                rel: 1e-3
            }
            .passes(1000.0, 1000.5)
        );
        assert!(
            !Tolerance {
                abs: 0.0,
                rel: 1e-3
            }
            .passes(1000.0, 1002.0)
        );
    }
}

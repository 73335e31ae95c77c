//! Plots of adaptation over time (`adaptone plot`): goal and adaptation
//! luminance of cones and rods (log scale), unbleached pigment B (log
//! scale) and the mapping case, from one trace or two overlaid (the second
//! dashed, with the times where they differ beyond tolerance shaded).

use super::Trace;
use plotters::prelude::*;
use std::path::Path;

/// The font every plot uses (vendored: DejaVu Sans, see assets/fonts/).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the vendored font with plotters once.
pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType file (checked by the plot tests).
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A plot that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot draw the plot: {reason}")]
pub struct PlotError {
    pub path: String,
    pub reason: String,
}

/// What to draw.
pub struct PlotSpec<'a> {
    pub traces: Vec<&'a Trace>,
    /// Time intervals `[t0, t1]` to shade (differences beyond tolerance).
    pub shaded: Vec<(f64, f64)>,
    pub title: String,
    pub width: u32,
    pub height: u32,
}

const COLOURS: [RGBColor; 4] = [
    RGBColor(200, 60, 20),   // cone
    RGBColor(30, 90, 200),   // rod
    RGBColor(240, 160, 120), // cone goal
    RGBColor(130, 170, 240), // rod goal
];

fn series(t: &Trace, col: &str, floor: f64) -> Vec<(f64, f64)> {
    (0..t.len())
        .filter_map(|r| {
            let v = t.get(r, col).filter(|v| !v.is_nan())?;
            Some((t.get(r, "pts_s")?, v.max(floor)))
        })
        .collect()
}

fn range(traces: &[&Trace], cols: &[&str], floor: f64) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for t in traces {
        for c in cols {
            for (_, v) in series(t, c, floor) {
                if v.is_finite() {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (floor, 1.0);
    }
    // Whole decades around the data.
    (
        10f64.powf(lo.log10().floor()),
        10f64.powf(hi.log10().ceil().max(lo.log10().floor() + 1.0)),
    )
}

/// Draws the plot into an RGB buffer.
pub fn render(spec: &PlotSpec) -> Result<Vec<u8>, String> {
    register_font();
    let (w, h) = (spec.width, spec.height);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(&spec.title, ("sans-serif", 22))
            .map_err(|e| e.to_string())?;
        // A fourth panel for the adapted white when it changes (issue 10).
        let white_changes = spec.traces.iter().any(|t| {
            let v: Vec<f64> = series(t, "white_x", 0.0).iter().map(|p| p.1).collect();
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            hi - lo > 1e-6
        });
        let (top, rest) =
            root.split_vertically((h as f64 * if white_changes { 0.36 } else { 0.45 }) as u32);
        let (mid, rest) =
            rest.split_vertically((h as f64 * if white_changes { 0.22 } else { 0.30 }) as u32);
        let (bottom, white_area) = if white_changes {
            let (b, w) = rest.split_vertically((h as f64 * 0.16) as u32);
            (b, Some(w))
        } else {
            (rest, None)
        };
        let t_max = spec
            .traces
            .iter()
            .flat_map(|t| t.times())
            .fold(0.0f64, f64::max)
            .max(1e-3);

        let shade = |chart: &mut ChartContext<'_, BitMapBackend<'_>, _>,
                     y: (f64, f64)|
         -> Result<(), String> {
            chart
                .draw_series(spec.shaded.iter().map(|&(a, b)| {
                    Rectangle::new(
                        [(a, y.0), (b.max(a + t_max * 2e-3), y.1)],
                        RGBColor(255, 200, 200).filled(),
                    )
                }))
                .map(|_| ())
                .map_err(|e| e.to_string())
        };

        // 1. Goal and adaptation luminance.
        let (lo, hi) = range(&spec.traces, &["g_cone", "g_rod", "a_cone", "a_rod"], 1e-6);
        let mut c = ChartBuilder::on(&top)
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_max, (lo..hi).log_scale())
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .y_desc("luminance, cd/m²")
            .x_desc("time, s")
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(|e| e.to_string())?;
        shade(&mut c, (lo, hi))?;
        for (i, t) in spec.traces.iter().enumerate() {
            for (col, colour, label) in [
                ("g_cone", COLOURS[2], "goal G (cone)"),
                ("g_rod", COLOURS[3], "goal G (rod)"),
                ("a_cone", COLOURS[0], "adaptation A (cone)"),
                ("a_rod", COLOURS[1], "adaptation A (rod)"),
            ] {
                let pts = series(t, col, 1e-6);
                let style = colour.stroke_width(if col.starts_with('a') { 2 } else { 1 });
                let label = if spec.traces.len() > 1 {
                    format!("{label} [{}]", i + 1)
                } else {
                    label.to_string()
                };
                let drawn = if i == 0 {
                    c.draw_series(LineSeries::new(pts, style))
                        .map_err(|e| e.to_string())?
                } else {
                    c.draw_series(DashedLineSeries::new(pts, 6, 4, style))
                        .map_err(|e| e.to_string())?
                };
                drawn
                    .label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
            }
        }
        c.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(|e| e.to_string())?;

        // 2. Unbleached pigment.
        let (lo, hi) = range(&spec.traces, &["b_cone", "b_rod"], 1e-12);
        let mut c = ChartBuilder::on(&mid)
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_max, (lo..hi.min(1.0).max(lo * 10.0)).log_scale())
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .y_desc("unbleached pigment B")
            .x_desc("time, s")
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(|e| e.to_string())?;
        shade(&mut c, (lo, hi))?;
        for (i, t) in spec.traces.iter().enumerate() {
            for (col, colour, label) in [
                ("b_cone", COLOURS[0], "B cone"),
                ("b_rod", COLOURS[1], "B rod"),
            ] {
                let pts = series(t, col, 1e-12);
                let style = colour.stroke_width(2);
                let drawn = if i == 0 {
                    c.draw_series(LineSeries::new(pts, style))
                        .map_err(|e| e.to_string())?
                } else {
                    c.draw_series(DashedLineSeries::new(pts, 6, 4, style))
                        .map_err(|e| e.to_string())?
                };
                if i == 0 {
                    drawn
                        .label(label)
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
                }
            }
        }
        c.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(|e| e.to_string())?;

        // 3. Mapping case (and display black).
        let mut c = ChartBuilder::on(&bottom)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_max, 0.5f64..4.5)
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .y_desc("mapping case")
            .x_desc("time, s")
            .y_labels(4)
            .y_label_formatter(&|v| match v.round() as i64 {
                1 => "1 contained".into(),
                2 => "2 compress".into(),
                3 => "3 shift W".into(),
                4 => "4 shift K".into(),
                _ => String::new(),
            })
            .draw()
            .map_err(|e| e.to_string())?;
        c.draw_series(spec.shaded.iter().map(|&(a, b)| {
            Rectangle::new(
                [(a, 0.5), (b.max(a + t_max * 2e-3), 4.5)],
                RGBColor(255, 200, 200).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
        for (i, t) in spec.traces.iter().enumerate() {
            // A step plot: the case holds until the next frame.
            let pts = series(t, "case", 0.0);
            let mut steps = Vec::with_capacity(pts.len() * 2);
            for (k, &(x, y)) in pts.iter().enumerate() {
                if k > 0 {
                    steps.push((x, pts[k - 1].1));
                }
                steps.push((x, y));
            }
            let style = BLACK.stroke_width(2);
            if i == 0 {
                c.draw_series(LineSeries::new(steps, style))
                    .map_err(|e| e.to_string())?;
            } else {
                c.draw_series(DashedLineSeries::new(
                    steps,
                    6,
                    4,
                    RGBColor(120, 120, 120).stroke_width(2),
                ))
                .map_err(|e| e.to_string())?;
            }
        }
        // 4. The adapted white's chromaticity, and the frames' goals.
        if let Some(area) = white_area {
            let cols = ["white_x", "white_y", "white_goal_x", "white_goal_y"];
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for t in &spec.traces {
                for c in cols {
                    for (_, v) in series(t, c, 0.0) {
                        lo = lo.min(v);
                        hi = hi.max(v);
                    }
                }
            }
            let pad = ((hi - lo) * 0.1).max(0.005);
            let (lo, hi) = (lo - pad, hi + pad);
            let mut c = ChartBuilder::on(&area)
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..t_max, lo..hi)
                .map_err(|e| e.to_string())?;
            c.configure_mesh()
                .y_desc("white x, y")
                .x_desc("time, s")
                .draw()
                .map_err(|e| e.to_string())?;
            for (i, t) in spec.traces.iter().enumerate() {
                for (col, colour, label, width) in [
                    ("white_goal_x", COLOURS[2], "goal x", 1),
                    ("white_goal_y", COLOURS[3], "goal y", 1),
                    ("white_x", COLOURS[0], "adapted white x", 2),
                    ("white_y", COLOURS[1], "adapted white y", 2),
                ] {
                    let pts = series(t, col, 0.0);
                    let style = colour.stroke_width(width);
                    let drawn = if i == 0 {
                        c.draw_series(LineSeries::new(pts, style))
                            .map_err(|e| e.to_string())?
                    } else {
                        c.draw_series(DashedLineSeries::new(pts, 6, 4, style))
                            .map_err(|e| e.to_string())?
                    };
                    if i == 0 {
                        drawn.label(label).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], style)
                        });
                    }
                }
            }
            c.configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(buf)
}

/// Draws the plot and writes it as a PNG (atomically).
pub fn write_png(spec: &PlotSpec, path: &Path) -> Result<(), PlotError> {
    let err = |reason: String| PlotError {
        path: path.display().to_string(),
        reason,
    };
    let buf = render(spec).map_err(err)?;
    let img = image::RgbImage::from_raw(spec.width, spec.height, buf)
        .ok_or_else(|| err("buffer size".into()))?;
    crate::io::atomic::write_atomically(
        path,
        |tmp| {
            img.save_with_format(tmp, image::ImageFormat::Png)
                .map_err(|e| err(e.to_string()))
        },
        err,
    )
}

/// The intervals of golden time where a diff exceeded tolerance.
pub fn shaded_from(golden: &Trace, exceeded_times: &[f64]) -> Vec<(f64, f64)> {
    let times = golden.times();
    exceeded_times
        .iter()
        .map(|&t| {
            let i = times.iter().position(|&x| x >= t).unwrap_or(0);
            let next = times.get(i + 1).copied().unwrap_or(t);
            (t, next)
        })
        .collect()
}

//! Output luminance over time of tone-mapped videos, decoded with the
//! crate's reference decode (the stream's own tags: BT.1886 at 100 cd/m² for
//! SDR, PQ absolute, HLG on its nominal peak): per frame the log-average
//! (geometric mean, as the model's frame statistic) and the 99.9th
//! percentile of luminance, in cd/m², drawn on a log scale (the
//! figure of docs/SIMULATIONS.md, "The tunnel on an HDR display") and
//! written as CSV.
//!
//! ```text
//! cargo run --release --example output_luminance -- OUT.png LABEL=VIDEO [LABEL=VIDEO …]
//! ```

use adaptone::io::FrameSource;
use adaptone::io::video::{VideoSource, VideoSourceOptions};
use plotters::prelude::*;
use std::path::Path;

/// (t, log-average, p99.9) per frame.
fn series(path: &Path) -> Result<Vec<(f64, f64, f64)>, String> {
    let mut src =
        VideoSource::open(path, &VideoSourceOptions::default()).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    while let Some(f) = src.next_frame().map_err(|e| e.to_string())? {
        let (space, px) = f.linear();
        let m = space.to_xyz();
        let mut y: Vec<f64> = px
            .iter()
            .map(|p| {
                let p = p.map(f64::from);
                (m[1][0] * p[0] + m[1][1] * p[1] + m[1][2] * p[2]).max(1e-4)
            })
            .collect();
        let mean = (y.iter().map(|v| v.ln()).sum::<f64>() / y.len() as f64).exp();
        y.sort_by(f64::total_cmp);
        let p999 = y[((y.len() - 1) as f64 * 0.999) as usize];
        out.push((f.pts.seconds(), mean, p999));
    }
    Ok(out)
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((png, inputs)) = args.split_first() else {
        return Err("usage: output_luminance OUT.png LABEL=VIDEO …".into());
    };
    let mut all = Vec::new();
    for a in inputs {
        let (label, path) = a.split_once('=').ok_or("LABEL=VIDEO")?;
        let s = series(Path::new(path))?;
        let csv = Path::new(png).with_extension(format!("{label}.csv"));
        let mut text = String::from("pts_s,log_average_cd_m2,p999_cd_m2\n");
        for (t, m, p) in &s {
            text.push_str(&format!("{t},{m},{p}\n"));
        }
        std::fs::write(&csv, text).map_err(|e| e.to_string())?;
        all.push((label.to_string(), s));
    }
    adaptone::trace::plot::register_font();
    let t_max = all
        .iter()
        .flat_map(|(_, s)| s.iter().map(|v| v.0))
        .fold(0.0, f64::max);
    let (w, h) = (1000u32, 500u32);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut c = ChartBuilder::on(&root)
            .margin(12)
            .caption("output luminance over time", ("sans-serif", 18))
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_max, (0.1f64..2000.0).log_scale())
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .x_desc("time, s")
            .y_desc("displayed luminance, cd/m²")
            .y_label_formatter(&|v| format!("{v}"))
            .draw()
            .map_err(|e| e.to_string())?;
        let colours = [
            RGBColor(31, 119, 180),
            RGBColor(214, 39, 40),
            RGBColor(44, 160, 44),
        ];
        for (i, (label, s)) in all.iter().enumerate() {
            let colour = colours[i % colours.len()];
            let mean = colour.stroke_width(2);
            c.draw_series(LineSeries::new(s.iter().map(|v| (v.0, v.1)), mean))
                .map_err(|e| e.to_string())?
                .label(format!("{label}: log-average"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], mean));
            let top = colour.stroke_width(1);
            c.draw_series(DashedLineSeries::new(
                s.iter().map(|v| (v.0, v.2)),
                6,
                4,
                top,
            ))
            .map_err(|e| e.to_string())?
            .label(format!("{label}: 99.9th percentile"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], top));
        }
        c.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    image::RgbImage::from_raw(w, h, buf)
        .ok_or("buffer size")?
        .save(png)
        .map_err(|e| e.to_string())
}

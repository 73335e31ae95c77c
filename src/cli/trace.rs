//! `adaptone trace diff GOLDEN.csv NEW.csv`

use super::{CliResult, Failure};
use adaptone::trace::Trace;
use adaptone::trace::diff::{DiffOptions, Tolerance, diff};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(clap::Subcommand, Debug)]
pub enum TraceCommand {
    /// Compare a trace against a golden one, aligned by presentation time.
    /// Exit 0 within tolerance, 1 when not, 2 on unreadable input.
    Diff(DiffArgs),
}

#[derive(clap::Args, Debug)]
pub struct DiffArgs {
    pub golden: PathBuf,
    pub new: PathBuf,
    /// Tolerance of a column: `COL=rel:1e-3`, `COL=abs:1e-9,rel:1e-6`, or
    /// `*=…` for every continuous column (repeatable).
    #[arg(long = "tol", value_name = "COL=SPEC")]
    pub tol: Vec<String>,
    /// A YAML file mapping column names to `{abs: …, rel: …}`.
    #[arg(long, value_name = "FILE")]
    pub tolerances: Option<PathBuf>,
}

pub fn run(cmd: TraceCommand) -> CliResult {
    match cmd {
        TraceCommand::Diff(a) => run_diff(a),
    }
}

/// Tolerances from `--tolerances FILE` then `--tol` flags (flags win).
pub fn tolerances(
    file: Option<&PathBuf>,
    flags: &[String],
) -> Result<BTreeMap<String, Tolerance>, Failure> {
    let mut t = BTreeMap::new();
    if let Some(f) = file {
        let text = std::fs::read_to_string(f)
            .map_err(|e| Failure::usage(anyhow::anyhow!("{}: cannot read: {e}", f.display())))?;
        let m: BTreeMap<String, Tolerance> = serde_saphyr::from_str(&text)
            .map_err(|e| Failure::usage(anyhow::anyhow!("{}: {e}", f.display())))?;
        t.extend(m);
    }
    for flag in flags {
        let (col, spec) = flag
            .split_once('=')
            .ok_or_else(|| Failure::usage(anyhow::anyhow!("--tol {flag}: expected COL=SPEC")))?;
        let tol = Tolerance::parse(spec)
            .map_err(|e| Failure::usage(anyhow::anyhow!("--tol {flag}: {e}")))?;
        t.insert(col.trim().to_string(), tol);
    }
    Ok(t)
}

fn run_diff(a: DiffArgs) -> CliResult {
    let opts = DiffOptions {
        tolerances: tolerances(a.tolerances.as_ref(), &a.tol)?,
        params: None,
    };
    let golden = Trace::read(&a.golden).map_err(Failure::usage)?;
    let new = Trace::read(&a.new).map_err(Failure::usage)?;
    let report = diff(&golden, &new, &opts);
    print!(
        "{}",
        report.render(
            &a.golden.display().to_string(),
            &a.new.display().to_string()
        )
    );
    if report.passed() {
        Ok(())
    } else {
        Err(Failure {
            code: 1,
            error: anyhow::anyhow!("traces differ beyond tolerance"),
        })
    }
}

#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// One trace, or two to overlay (the second dashed).
    #[arg(required = true, num_args = 1..=2)]
    pub traces: Vec<PathBuf>,
    /// Output PNG.
    #[arg(short, long)]
    pub output: PathBuf,
    /// With two traces: shade where they differ beyond these tolerances
    /// (same syntax as `trace diff --tol`).
    #[arg(long = "tol", value_name = "COL=SPEC")]
    pub tol: Vec<String>,
    #[arg(long)]
    pub title: Option<String>,
    #[arg(long, default_value_t = 1200)]
    pub width: u32,
    #[arg(long, default_value_t = 900)]
    pub height: u32,
}

/// `adaptone plot TRACE.csv [TRACE2.csv] -o adapt.png`
pub fn plot(a: PlotArgs) -> CliResult {
    use adaptone::trace::plot::{PlotSpec, shaded_from, write_png};
    if !(200..=8000).contains(&a.width) || !(200..=8000).contains(&a.height) {
        return Err(Failure::usage(anyhow::anyhow!(
            "--width/--height: expected 200–8000 pixels"
        )));
    }
    let traces: Vec<Trace> = a
        .traces
        .iter()
        .map(|p| Trace::read(p).map_err(Failure::usage))
        .collect::<Result<_, _>>()?;
    let shaded = if traces.len() == 2 {
        let opts = DiffOptions {
            tolerances: tolerances(None, &a.tol)?,
            params: None,
        };
        let r = diff(&traces[0], &traces[1], &opts);
        shaded_from(&traces[0], &r.exceeded_times)
    } else {
        Vec::new()
    };
    let title = a.title.unwrap_or_else(|| {
        a.traces
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(" vs ")
    });
    let spec = PlotSpec {
        traces: traces.iter().collect(),
        shaded,
        title,
        width: a.width,
        height: a.height,
    };
    write_png(&spec, &a.output)?;
    tracing::info!("wrote {}", a.output.display());
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct SheetArgs {
    /// An output video, or a folder of PNG frames.
    pub input: PathBuf,
    /// Output PNG.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Frame indices to show (comma-separated); default: evenly spaced.
    #[arg(long, value_delimiter = ',')]
    pub frames: Vec<usize>,
    /// Number of evenly spaced frames (without --frames).
    #[arg(long, default_value_t = 8)]
    pub count: usize,
    #[arg(long, default_value_t = 4)]
    pub columns: usize,
    /// Width of each tile, pixels.
    #[arg(long, default_value_t = 320)]
    pub tile_width: usize,
}

/// `adaptone sheet INPUT -o sheet.png`
pub fn sheet(a: SheetArgs) -> CliResult {
    use adaptone::trace::sheet;
    if a.count == 0 || a.count > 256 || a.columns == 0 || !(16..=4096).contains(&a.tile_width) {
        return Err(Failure::usage(anyhow::anyhow!(
            "--count 1–256, --columns ≥ 1, --tile-width 16–4096"
        )));
    }
    let tiles = if a.input.is_dir() {
        sheet::png_tiles(&a.input, &a.frames, a.count)
    } else {
        sheet::video_tiles(&a.input, &a.frames, a.count)
    }
    .map_err(Failure::processing)?;
    let (w, h, buf) = sheet::compose(&tiles, a.columns, a.tile_width)
        .map_err(|e| Failure::processing(anyhow::anyhow!("{}: {e}", a.input.display())))?;
    let img = image::RgbImage::from_raw(w, h, buf)
        .ok_or_else(|| Failure::processing(anyhow::anyhow!("buffer")))?;
    adaptone::io::atomic::write_atomically(
        &a.output,
        |tmp| {
            img.save_with_format(tmp, image::ImageFormat::Png)
                .map_err(|e| anyhow::anyhow!("{}: {e}", a.output.display()))
        },
        |r| anyhow::anyhow!("{}: {r}", a.output.display()),
    )?;
    tracing::info!("wrote {} ({} frames)", a.output.display(), tiles.len());
    Ok(())
}

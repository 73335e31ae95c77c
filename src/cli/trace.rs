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
    /// The golden run's output frames (a video, or a folder of PNG files);
    /// with --new-frames, frames are compared by ΔE₀₀ too.
    #[arg(long, value_name = "PATH", requires = "new_frames")]
    pub golden_frames: Option<PathBuf>,
    /// The new run's output frames.
    #[arg(long, value_name = "PATH", requires = "golden_frames")]
    pub new_frames: Option<PathBuf>,
    /// Per-frame ΔE₀₀ limits for the frame comparison.
    #[arg(long, default_value_t = 0.3)]
    pub frames_mean: f64,
    #[arg(long, default_value_t = 1.0)]
    pub frames_p99: f64,
    #[arg(long, default_value_t = 2.0)]
    pub frames_max: f64,
    /// Align the frames by index instead of presentation time (the same
    /// source frames rendered by two runs with different timing).
    #[arg(long)]
    pub frames_by_index: bool,
    /// Encoding of the frames' code values (PNG frames are sRGB, video BT.1886).
    #[arg(long, value_enum)]
    pub encoding: Option<EncodingArg>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum EncodingArg {
    Srgb,
    Bt1886,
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
    let mut passed = report.passed();
    if let (Some(gf), Some(nf)) = (&a.golden_frames, &a.new_frames) {
        use adaptone::model::Encoding;
        use adaptone::trace::frames::{FrameTolerance, compare_frames};
        let enc = match a.encoding {
            Some(EncodingArg::Srgb) => Encoding::Srgb,
            Some(EncodingArg::Bt1886) => Encoding::Bt1886,
            None if gf.is_dir() => Encoding::Srgb,
            None => Encoding::Bt1886,
        };
        let tol = FrameTolerance {
            mean: a.frames_mean,
            p99: a.frames_p99,
            max: a.frames_max,
        };
        let fr = compare_frames(gf, &golden, nf, &new, enc, tol, a.frames_by_index)
            .map_err(|e| Failure::usage(anyhow::anyhow!(e)))?;
        print!("\n{}", fr.render());
        passed &= fr.passed();
    }
    if passed {
        Ok(())
    } else {
        Err(Failure {
            code: 1,
            error: anyhow::anyhow!("runs differ beyond tolerance"),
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

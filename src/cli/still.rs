//! `adaptone still INPUT OUTPUT.png`

use super::{CliResult, Failure};
use adaptone::colour::D65;
use adaptone::io::{self, PixelSpace};
use adaptone::kernel::{KernelConfig, KernelMode, OutputBuffer, kernel_for};
use adaptone::model::chromatic::{ChromaticParams, WhiteGoal, WhiteState};
use adaptone::model::statistic::frame_statistic;
use adaptone::model::{
    Adaptation, Display, DisplayParams, Encoding, FrameParams, Init, ModelParams,
};
use adaptone::pipeline::white::{SceneWhite, estimate_linear};
use adaptone::units::Seconds;
use anyhow::Context;
use std::path::PathBuf;

/// cd/m² per unit assumed for relative OpenEXR data (1.0 = 100 cd/m², the
/// SDR reference white), when neither the file nor the user says.
pub const DEFAULT_EXR_SCALE: f64 = 100.0;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// HDR input: OpenEXR (.exr) or Radiance (.hdr).
    pub input: PathBuf,
    /// Output PNG (8-bit sRGB).
    pub output: PathBuf,
    /// cd/m² per unit of the input (for relative data). Overrides the EXR
    /// whiteLuminance attribute. Default: whiteLuminance if present, else 100
    /// for EXR and 179 (Radiance's efficacy) for .hdr.
    #[arg(long, value_name = "F")]
    pub luminance_scale: Option<f64>,
    /// Display peak luminance, cd/m².
    #[arg(long, default_value_t = Display::default().peak)]
    pub peak: f64,
    /// Display viewing flare, fraction of the peak.
    #[arg(long, default_value_t = Display::default().flare)]
    pub flare: f64,
    /// Display adaptation (work) luminance, fraction of the peak.
    #[arg(long, default_value_t = Display::default().adaptation)]
    pub adaptation: f64,
    /// Tone-mapping strategy: auto (cheapest meeting --max-delta-e),
    /// reference (f64), simd or lut.
    #[arg(long, value_enum, default_value = "auto")]
    pub kernel: KernelArg,
    /// Error budget of `--kernel auto|lut`: ΔE₀₀ against the f64 reference.
    #[arg(long, default_value_t = KernelConfig::default().max_delta_e)]
    pub max_delta_e: f32,
    /// OpenEXR: the part of a multi-part file to read, by name or index
    /// from 0. Default: the first part with colour channels.
    #[arg(long, value_name = "NAME|INDEX")]
    pub part: Option<String>,
    /// OpenEXR: the view of a multi-view (stereo) file to read, e.g. left.
    /// Default: the file's default view.
    #[arg(long, value_name = "VIEW")]
    pub view: Option<String>,
    /// The white the eye adapts to: auto (the file's, else estimated from
    /// the image), estimate (always estimated), file (the file's, else D65:
    /// the paper's mode), d65, or a chromaticity X,Y.
    #[arg(long, value_name = "auto|estimate|file|d65|X,Y", default_value = "auto", value_parser = parse_scene_white)]
    pub scene_white: SceneWhite,
}

/// `--scene-white` values.
fn parse_scene_white(s: &str) -> Result<SceneWhite, String> {
    match s.to_ascii_lowercase().as_str() {
        "auto" => return Ok(SceneWhite::Auto),
        "estimate" => return Ok(SceneWhite::Estimate),
        "file" => return Ok(SceneWhite::File),
        "d65" => return Ok(SceneWhite::Fixed(D65)),
        _ => {}
    }
    let (x, y) = s
        .split_once(',')
        .ok_or_else(|| format!("'{s}': expected auto, estimate, file, d65 or X,Y"))?;
    let (x, y): (f64, f64) = (
        x.trim()
            .parse()
            .map_err(|_| format!("'{x}' is not a number"))?,
        y.trim()
            .parse()
            .map_err(|_| format!("'{y}' is not a number"))?,
    );
    if !(x > 0.0 && y > 0.0 && x + y < 1.0) {
        return Err(format!("({x}, {y}) is not a chromaticity"));
    }
    Ok(SceneWhite::Fixed(adaptone::colour::Xy::new(x, y)))
}

/// `--kernel` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum KernelArg {
    Auto,
    Reference,
    Simd,
    Lut,
}

pub fn run(args: Args) -> CliResult {
    if let Some(s) = args.luminance_scale
        && !(s.is_finite() && s > 0.0)
    {
        return Err(Failure::usage(anyhow::anyhow!(
            "--luminance-scale must be a number > 0 (cd/m² per unit), got {s}"
        )));
    }
    let display = Display {
        peak: args.peak,
        flare: args.flare,
        adaptation: args.adaptation,
        ..Display::default()
    };
    display
        .validate()
        .map_err(|e| Failure::usage(anyhow::anyhow!(e)))?;
    if args.output.extension().map(|e| e.to_ascii_lowercase()) != Some("png".into()) {
        return Err(Failure::usage(anyhow::anyhow!(
            "{}: the output must be a .png file",
            args.output.display()
        )));
    }

    let select = io::exr::ExrSelect {
        part: args.part.clone(),
        view: args.view.clone(),
    };
    let img = io::read_still_with(&args.input, &select).map_err(|e| match e {
        io::IoError::Unsupported { .. } | io::IoError::Select { .. } => Failure::usage(e),
        e => Failure::processing(e),
    })?;
    if let Some(s) = &img.selection {
        tracing::warn!(
            "{}: reading {s}; choose with --part / --view",
            args.input.display()
        );
    }
    for note in &img.notes {
        tracing::warn!("{}: {note}", args.input.display());
    }
    let is_hdr = matches!(
        args.input
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .as_deref(),
        Some("hdr" | "pic" | "rgbe")
    );
    let (scale, why) = match (args.luminance_scale, img.white_luminance) {
        (Some(s), Some(w)) => {
            tracing::info!("--luminance-scale {s} overrides the file's whiteLuminance {w}");
            (s, "--luminance-scale")
        }
        (Some(s), None) => (s, "--luminance-scale"),
        (None, Some(w)) => (w, "whiteLuminance attribute"),
        (None, None) if is_hdr => (io::hdr::RADIANCE_EFFICACY, "Radiance efficacy (default)"),
        (None, None) => (DEFAULT_EXR_SCALE, "relative data, default"),
    };
    let (w, h) = (img.width, img.height);
    let stated = img.white;
    let space = img.space;
    let img = img.scaled(scale);

    let p = ModelParams::default();
    let dp = DisplayParams::new(&display, &p);
    let to_xyz = space.to_xyz();
    let to_xyz = matches!(space, PixelSpace::LinearRgb(_)).then_some(&to_xyz);
    let stat = frame_statistic(&img.pixels, w, to_xyz, 1, &p);
    let mut adaptation = Adaptation::new(p, Init::Steady);
    let frame = adaptation
        .advance(&stat, Seconds::ZERO)
        .context("adapting to the image")?;
    let goal = if args.scene_white.estimates(stated) {
        WhiteGoal::Estimated(estimate_linear(&img.pixels, w, h, space, &p))
    } else {
        WhiteGoal::Fixed(args.scene_white.fixed(stated))
    };
    let white =
        WhiteState::default().advance(goal, 0.0, frame.state.a_cone, &ChromaticParams::default());
    let fp = FrameParams::new(&frame, &dp, white.rendered, &p);

    let config = KernelConfig {
        mode: match args.kernel {
            KernelArg::Auto => KernelMode::Auto,
            KernelArg::Reference => KernelMode::Reference,
            KernelArg::Simd => KernelMode::Simd,
            KernelArg::Lut => KernelMode::Lut,
        },
        max_delta_e: args.max_delta_e,
    };
    config
        .validate()
        .map_err(|e| Failure::usage(anyhow::anyhow!(e)))?;
    let kernel = kernel_for(config);
    let prepared = kernel.prepare(&fp, &space);
    let decisions = prepared.decisions();
    let mut out = vec![[0u8; 3]; w * h];
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let chunk = (w * h).div_ceil(threads).max(1);
    std::thread::scope(|s| {
        for (src, dst) in img.pixels.chunks(chunk).zip(out.chunks_mut(chunk)) {
            let prepared = &prepared;
            s.spawn(move || prepared.map(src, OutputBuffer::Encoded8(dst, Encoding::Srgb)));
        }
    });
    io::png::write_png8(&args.output, w, h, &out)?;
    let white_text = match goal {
        WhiteGoal::Fixed(c) => format!("white ({:.4}, {:.4}) as given", c.x, c.y),
        WhiteGoal::Estimated(Some(c)) => format!(
            "white estimated ({:.4}, {:.4}), degree of adaptation {:.3}",
            c.x, c.y, white.degree
        ),
        WhiteGoal::Estimated(None) => "no near-neutral pixels: white D65".into(),
    };
    tracing::info!(
        "{} ({w}×{h}, {scale} cd/m² per unit: {why}): G_cone {:.4} cd/m², G_rod {:.4} cd/m², \
         {white_text}, mapping case {}, {} non-finite pixels, kernel {:?} → {}",
        args.input.display(),
        stat.g_cone,
        stat.g_rod,
        fp.case.number(),
        stat.nonfinite,
        decisions,
        args.output.display()
    );
    Ok(())
}

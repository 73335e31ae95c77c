//! `adaptone sample tunnel|dark-room --out DIR`: writes a built-in synthetic
//! scene as an OpenEXR sequence (`DIR/frame_0000.exr` …, absolute cd/m²,
//! `whiteLuminance` 1) with `DIR/timestamps.csv`.

use super::{CliResult, Failure};
use adaptone::colour::{Primaries, mat3_mul, mat3_vec};
use adaptone::io::exr_write::{ExrCompression, ExrWriteOptions, SampleType, write_exr};
use adaptone::io::pattern::FramePattern;
use adaptone::io::sequence_sink::SequenceWriter;
use adaptone::io::timestamps::{ExactSeconds, FrameRate};
use adaptone::io::{FramePixels, FrameSource, IoError, PixelSpace};
use adaptone::synth::{
    DarkRoomDirection, DarkRoomParams, IlluminantParams, SCENE_PRIMARIES, SyntheticScene,
    TunnelParams,
};
use anyhow::Context;
use std::path::PathBuf;

/// The frame file names inside the output folder.
const FRAME_PATTERN: &str = "frame_%04d.exr";

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneName {
    /// Walking out of a dim tunnel into sunlight.
    Tunnel,
    /// The paper's §6 protocol: daylight entered from a dark room (or the reverse).
    DarkRoom,
    /// A grey-card room: daylight, then tungsten at the same luminance, then daylight.
    IlluminantSwitch,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Space {
    /// Linear BT.2020 RGB (the scenes' own space; no negative values).
    Bt2020,
    /// Linear BT.709 RGB (colours outside BT.709 get negative components).
    Bt709,
    /// CIE XYZ (channels X, Y, Z).
    Xyz,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// From a dark room into daylight at t = 0.
    DarkToLight,
    /// From daylight into a dim room at t = 0.
    LightToDark,
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scene.
    #[arg(value_enum)]
    pub scene: SceneName,
    /// Output folder (created if needed); frames are frame_0000.exr, … plus
    /// timestamps.csv.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// A YAML file with the scene's parameters (the options below override it).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Frame width, pixels.
    #[arg(long)]
    pub width: Option<usize>,
    /// Frame height, pixels.
    #[arg(long)]
    pub height: Option<usize>,
    /// Length in seconds (with --fps).
    #[arg(long, value_name = "S")]
    pub duration: Option<String>,
    /// Frame rate: 30, 24000/1001, 12.5 (a decimal is exact).
    #[arg(long, value_name = "RATE")]
    pub fps: Option<String>,
    /// Explicit frame times in seconds, comma-separated (e.g. 0,0.3,1,10),
    /// instead of --fps/--duration.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub timestamps: Option<Vec<String>>,
    /// tunnel: walking speed, m/s.
    #[arg(long, value_name = "M_S")]
    pub speed: Option<f64>,
    /// tunnel: distance to the exit at t = 0, m.
    #[arg(long, value_name = "M")]
    pub distance: Option<f64>,
    /// dark-room: which way the viewer goes.
    #[arg(long, value_enum)]
    pub direction: Option<Direction>,
    /// Pixel values written.
    #[arg(long, value_enum, default_value = "bt2020")]
    pub space: Space,
    /// Write 32-bit float samples instead of half.
    #[arg(long)]
    pub float: bool,
    /// Replace frame files (frame_NNNN.exr) already in the folder.
    #[arg(long)]
    pub overwrite: bool,
    /// Rendering threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

fn usage(e: impl std::fmt::Display) -> Failure {
    Failure::usage(anyhow::anyhow!("{e}"))
}

fn parse_times(list: &[String]) -> Result<Vec<ExactSeconds>, Failure> {
    list.iter()
        .map(|t| ExactSeconds::parse(t).map_err(|e| usage(format!("--timestamps: {e}"))))
        .collect()
}

/// The scene parameters from --params and the flags.
fn scene(args: &Args) -> Result<SyntheticScene, Failure> {
    let yaml = match &args.params {
        None => None,
        Some(p) => Some(
            std::fs::read_to_string(p)
                .with_context(|| format!("{}: cannot read", p.display()))
                .map_err(Failure::usage)?,
        ),
    };
    let yaml_err = |e: serde_saphyr::Error| {
        usage(format!(
            "{}: {e}",
            args.params
                .as_deref()
                .unwrap_or_else(|| "".as_ref())
                .display()
        ))
    };
    let fps = match &args.fps {
        None => None,
        Some(f) => Some(FrameRate::parse(f).map_err(|e| usage(format!("--fps: {e}")))?),
    };
    let duration = match &args.duration {
        None => None,
        Some(d) => Some(ExactSeconds::parse(d).map_err(|e| usage(format!("--duration: {e}")))?),
    };
    let timestamps = match &args.timestamps {
        None => None,
        Some(l) => Some(parse_times(l)?),
    };
    Ok(match args.scene {
        SceneName::Tunnel => {
            if args.direction.is_some() {
                return Err(usage("--direction is for the dark-room scene"));
            }
            let mut p: TunnelParams = match &yaml {
                Some(y) => serde_saphyr::from_str(y).map_err(yaml_err)?,
                None => TunnelParams::default(),
            };
            p.width = args.width.unwrap_or(p.width);
            p.height = args.height.unwrap_or(p.height);
            p.fps = fps.or(p.fps);
            p.duration_s = duration.or(p.duration_s);
            p.timestamps_s = timestamps.or(p.timestamps_s);
            p.walking_speed_m_s = args.speed.unwrap_or(p.walking_speed_m_s);
            p.exit_distance_m = args.distance.unwrap_or(p.exit_distance_m);
            SyntheticScene::Tunnel(p)
        }
        SceneName::DarkRoom => {
            if args.speed.is_some() || args.distance.is_some() {
                return Err(usage("--speed and --distance are for the tunnel scene"));
            }
            let mut p: DarkRoomParams = match &yaml {
                Some(y) => serde_saphyr::from_str(y).map_err(yaml_err)?,
                None => DarkRoomParams::default(),
            };
            p.width = args.width.unwrap_or(p.width);
            p.height = args.height.unwrap_or(p.height);
            p.fps = fps.or(p.fps);
            p.duration_s = duration.or(p.duration_s);
            p.timestamps_s = timestamps.or(p.timestamps_s);
            if let Some(d) = args.direction {
                p.direction = match d {
                    Direction::DarkToLight => DarkRoomDirection::DarkToLight,
                    Direction::LightToDark => DarkRoomDirection::LightToDark,
                };
            }
            SyntheticScene::DarkRoom(p)
        }
        SceneName::IlluminantSwitch => {
            if args.speed.is_some() || args.distance.is_some() || args.direction.is_some() {
                return Err(usage(
                    "--speed, --distance and --direction are not for the illuminant-switch scene",
                ));
            }
            let mut p: IlluminantParams = match &yaml {
                Some(y) => serde_saphyr::from_str(y).map_err(yaml_err)?,
                None => IlluminantParams::default(),
            };
            p.width = args.width.unwrap_or(p.width);
            p.height = args.height.unwrap_or(p.height);
            p.fps = fps.or(p.fps);
            p.duration_s = duration.or(p.duration_s);
            p.timestamps_s = timestamps.or(p.timestamps_s);
            SyntheticScene::IlluminantSwitch(p)
        }
    })
}

pub fn run(args: Args) -> CliResult {
    let scene = scene(&args)?;
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let mut source = scene
        .open()
        .map_err(|e| match e {
            IoError::Options { .. } => Failure::usage(e),
            e => Failure::processing(e),
        })?
        .with_threads(threads);
    let fps = source.frame_rate();

    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create the folder", args.out.display()))?;
    let pattern_text = args.out.join(FRAME_PATTERN).to_string_lossy().into_owned();
    let pattern = FramePattern::parse(&pattern_text).map_err(usage)?;
    let existing = pattern.scan()?;
    if !existing.is_empty() {
        if !args.overwrite {
            return Err(usage(format!(
                "{}: {} frame file(s) already there; choose an empty folder or pass --overwrite",
                args.out.display(),
                existing.len()
            )));
        }
        for n in &existing {
            let p = pattern.path(*n);
            std::fs::remove_file(&p).with_context(|| format!("{}: cannot remove", p.display()))?;
        }
        tracing::info!(
            "removed {} earlier frame files from {}",
            existing.len(),
            args.out.display()
        );
    }

    // The scenes are linear BT.2020; convert for the chosen output space.
    let to_xyz = SCENE_PRIMARIES.rgb_to_xyz();
    let (space, matrix) = match args.space {
        Space::Bt2020 => (PixelSpace::LinearRgb(SCENE_PRIMARIES), None),
        Space::Bt709 => (
            PixelSpace::LinearRgb(Primaries::BT709),
            Some(mat3_mul(&Primaries::BT709.xyz_to_rgb(), &to_xyz)),
        ),
        Space::Xyz => (PixelSpace::Xyz, Some(to_xyz)),
    };
    let options = ExrWriteOptions {
        sample_type: if args.float {
            SampleType::Float
        } else {
            SampleType::Half
        },
        compression: ExrCompression::Zip,
        space,
        white_luminance: Some(1.0),
        adopted_neutral: source.white(),
        frames_per_second: fps,
        comments: Some(format!(
            "adaptone synthetic scene '{}': absolute luminance, cd/m² (whiteLuminance 1)",
            scene.name()
        )),
    };

    let mut writer = SequenceWriter::create(&pattern_text, 0, None, &["exr"])?;
    tracing::info!("{}", source.info().description);
    let started = std::time::Instant::now();
    let result = (|| -> Result<(), IoError> {
        while let Some(frame) = source.next_frame()? {
            let mut data = match frame.pixels {
                FramePixels::Linear { data, .. } => data,
                FramePixels::Yuv(p) => p.to_linear(),
            };
            if let Some(m) = &matrix {
                for px in &mut data {
                    let v = mat3_vec(m, px.map(|c| c as f64));
                    *px = v.map(|c| c as f32);
                }
            }
            let (w, h) = (frame.width, frame.height);
            writer.write(frame.index, frame.pts, |p| {
                write_exr(p, w, h, &data, &options)
            })?;
        }
        Ok(())
    })();
    if let Err(e) = result {
        let _ = writer.abort();
        return Err(Failure::processing(e));
    }
    let frames = writer.frames();
    let summary = writer.finish()?;
    let secs = started.elapsed().as_secs_f64();
    tracing::info!(
        "wrote {frames} frames to {} and {} in {secs:.2} s ({:.1} frames/s)",
        args.out.display(),
        summary.path.display(),
        frames as f64 / secs.max(1e-9)
    );
    Ok(())
}

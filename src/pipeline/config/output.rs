//! The `output:` section, by kind.

use super::*;

pub(super) fn video_output(
    f: VideoOutputFile,
    name: &str,
    base: &Path,
) -> Result<OutputSpec, ConfigError> {
    let d = VideoSinkOptions::default();
    let codec = f.codec.as_ref().map(|c| c.value).unwrap_or(d.codec);
    let crf = match &f.crf {
        Some(c) if !(0.0..=51.0).contains(&c.value) => {
            return Err(ConfigError::at(
                name,
                c,
                format!("output.crf: expected 0–51, got {}", c.value),
            ));
        }
        c => c.as_ref().map(|c| c.value).unwrap_or(d.crf),
    };
    const PRESETS: &[&str] = &[
        "ultrafast",
        "superfast",
        "veryfast",
        "faster",
        "fast",
        "medium",
        "slow",
        "slower",
        "veryslow",
        "placebo",
    ];
    let preset = one_of(name, "output.preset", &f.preset, PRESETS)?.unwrap_or(d.preset);
    let bits = match &f.bits {
        None if codec == VideoCodec::Prores => 10,
        None => 8,
        Some(b) if b.value == 8 && codec == VideoCodec::Prores => {
            return Err(ConfigError::at(
                name,
                b,
                "output.bits: ProRes 422 HQ is 10-bit",
            ));
        }
        Some(b) if b.value == 8 => 8,
        Some(b) if b.value == 10 && codec == VideoCodec::Prores => 10,
        Some(b) if b.value == 10 && codec == VideoCodec::Libx265 => 10,
        Some(b) if b.value == 10 => {
            return Err(ConfigError::at(
                name,
                b,
                "output.bits: 10-bit output needs codec: libx265 or prores",
            ));
        }
        Some(b) => {
            return Err(ConfigError::at(
                name,
                b,
                format!("output.bits: expected 8 or 10, got {}", b.value),
            ));
        }
    };
    let path = resolve(base, &f.path.value);
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    if !matches!(ext.as_deref(), Some("mp4" | "m4v" | "mkv" | "mov")) {
        return Err(ConfigError::at(
            name,
            &f.path,
            "output.path: expected a .mp4, .mkv or .mov file",
        ));
    }
    if codec == VideoCodec::Prores && matches!(ext.as_deref(), Some("mp4" | "m4v")) {
        return Err(ConfigError::at(
            name,
            &f.path,
            "output.path: ProRes goes into a .mov or .mkv file, not MP4",
        ));
    }
    let options = VideoSinkOptions {
        codec,
        crf,
        preset,
        bits,
        lossless: f.lossless.unwrap_or(d.lossless),
        faststart: f.faststart.unwrap_or(d.faststart),
        threads: f.threads.unwrap_or(d.threads),
        keep_start_time: f.keep_start_time.unwrap_or(d.keep_start_time),
        ..d
    };
    Ok(OutputSpec::Video { path, options })
}

pub(super) fn sequence_output(
    f: SequenceOutputFile,
    name: &str,
    base: &Path,
) -> Result<OutputSpec, ConfigError> {
    if f.path.value.trim().is_empty() {
        return Err(ConfigError::at(
            name,
            &f.path,
            "output.path: expected a frame pattern like out/f_%04d.png",
        ));
    }
    if let Err(e) = crate::io::pattern::FramePattern::parse(&f.path.value) {
        return Err(ConfigError::at(name, &f.path, format!("output.path: {e}")));
    }
    let pattern = resolve(base, Path::new(&f.path.value))
        .display()
        .to_string();
    let timestamps = f.timestamps.as_ref().map(|t| resolve(base, t));
    let exr = f.kind.value == OutputKind::ExrSequence;
    let kind = if exr { "exr-sequence" } else { "png-sequence" };
    let not_for = |key: &str, at: Option<(u64, u64)>| -> Result<(), ConfigError> {
        match at {
            Some(at) => Err(ConfigError::at_pos(
                name,
                at,
                format!("output.{key}: not an option of output kind {kind}"),
            )),
            None => Ok(()),
        }
    };
    if exr {
        not_for("bits", f.bits.as_ref().map(pos))?;
        let mut o = ExrSequenceSinkOptions::new(pattern);
        o.start = f.start.unwrap_or(0);
        o.values = f.values.map(|v| v.value).unwrap_or_default();
        o.sample_type = f.sample_type.map(|v| v.value).unwrap_or_default();
        if let Some(c) = f.compression {
            o.compression = c.value;
        }
        if let Some(e) = f.encoding {
            o.encoding = e;
        }
        o.timestamps = timestamps;
        Ok(OutputSpec::ExrSequence(o))
    } else {
        not_for("values", f.values.as_ref().map(pos))?;
        not_for("sample_type", f.sample_type.as_ref().map(pos))?;
        not_for("compression", f.compression.as_ref().map(pos))?;
        let bits = match &f.bits {
            None => 8,
            Some(b) if b.value == 8 || b.value == 16 => b.value,
            Some(b) => {
                return Err(ConfigError::at(
                    name,
                    b,
                    format!("output.bits: expected 8 or 16, got {}", b.value),
                ));
            }
        };
        let mut o = PngSequenceSinkOptions::new(pattern);
        o.start = f.start.unwrap_or(0);
        o.bits = bits;
        if let Some(e) = f.encoding {
            o.encoding = e;
        }
        o.timestamps = timestamps;
        Ok(OutputSpec::PngSequence(o))
    }
}

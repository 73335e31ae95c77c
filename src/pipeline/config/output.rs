//! The `output:` section, by kind.

use super::*;

/// The tags' name of the display's primaries.
fn primaries_name(p: DisplayPrimaries) -> PrimariesName {
    match p {
        DisplayPrimaries::Bt709 => PrimariesName::Bt709,
        DisplayPrimaries::P3 => PrimariesName::P3D65,
        DisplayPrimaries::Bt2020 => PrimariesName::Bt2020,
    }
}

/// The video signal of a display: its transfer (BT.1886 unless it says
/// otherwise), its signal primaries and their matrix, limited range; for
/// PQ/HLG the HDR10 static metadata: the mastering display is the target
/// display (its gamut, black and peak), and MaxCLL = MaxFALL = the peak, an
/// upper bound (the stream is written in one pass; the sink measures the
/// true values and logs them, see [`VideoSinkOptions::measure_light_level`]).
pub(super) fn video_signal(display: &Display, options: &mut VideoSinkOptions) {
    let container = display.container();
    let transfer = match display.transfer {
        None | Some(DisplayTransfer::Bt1886) => TransferName::Bt1886,
        Some(DisplayTransfer::Srgb) => TransferName::Srgb,
        Some(DisplayTransfer::Pq) => TransferName::Pq,
        Some(DisplayTransfer::Hlg) => TransferName::Hlg,
    };
    options.signal.transfer = transfer;
    options.signal.primaries = primaries_name(container);
    options.signal.matrix = container.yuv_matrix();
    options.signal.hlg_peak = display.peak;
    options.signal.sdr_white = display.peak;
    if display.is_hdr() {
        options.mastering_display = Some(MasteringDisplayOptions {
            primaries: primaries_name(display.primaries),
            min_luminance: display.black,
            max_luminance: display.peak,
        });
        let bound = display.peak.ceil().min(65_535.0) as u32;
        options.max_cll = Some(bound);
        options.max_fall = Some(bound);
        options.measure_light_level = true;
    }
}

pub(super) fn video_output(
    f: VideoOutputFile,
    name: &str,
    base: &Path,
    display: &Display,
) -> Result<OutputSpec, ConfigError> {
    let d = VideoSinkOptions::default();
    let hdr = display.is_hdr();
    let codec = match &f.codec {
        Some(c) if hdr && c.value == VideoCodec::Libx264 => {
            return Err(ConfigError::at(
                name,
                c,
                "output.codec: a PQ/HLG display is written as 10-bit video: codec libx265 (HEVC Main 10) or prores",
            ));
        }
        Some(c) => c.value,
        None if hdr => VideoCodec::Libx265,
        None => d.codec,
    };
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
        None if codec == VideoCodec::Prores || hdr => 10,
        None => 8,
        Some(b) if b.value == 8 && hdr => {
            return Err(ConfigError::at(
                name,
                b,
                "output.bits: PQ/HLG video is 10-bit (8 bits band visibly)",
            ));
        }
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
    let mut options = VideoSinkOptions {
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
    video_signal(display, &mut options);
    Ok(OutputSpec::Video { path, options })
}

/// The encoding of a sequence: the display's transfer when it gives one
/// (`output.encoding` must then agree or be left out), else
/// `output.encoding`, else sRGB.
fn sequence_encoding(
    f: &SequenceOutputFile,
    name: &str,
    display: &Display,
) -> Result<OutputEncoding, ConfigError> {
    let given = f.encoding.as_ref().map(|e| OutputEncoding::Sdr(e.value));
    match (display.transfer.map(|t| t.encoding()), given) {
        (Some(t), Some(g)) if t != g => Err(ConfigError::at(
            name,
            f.encoding.as_ref().expect("given"),
            format!(
                "output.encoding: {} contradicts display.transfer: {}; give one of them",
                g.name(),
                t.name()
            ),
        )),
        (Some(t), _) => Ok(t),
        (None, g) => Ok(g.unwrap_or_default()),
    }
}

pub(super) fn sequence_output(
    f: SequenceOutputFile,
    name: &str,
    base: &Path,
    display: &Display,
) -> Result<OutputSpec, ConfigError> {
    let encoding = sequence_encoding(&f, name, display)?;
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
        o.encoding = encoding;
        o.primaries = display.container();
        o.timestamps = timestamps;
        Ok(OutputSpec::ExrSequence(o))
    } else {
        not_for("values", f.values.as_ref().map(pos))?;
        not_for("sample_type", f.sample_type.as_ref().map(pos))?;
        not_for("compression", f.compression.as_ref().map(pos))?;
        let bits = match &f.bits {
            None if encoding.is_hdr() => 16,
            None => 8,
            Some(b) if b.value == 8 && encoding.is_hdr() => {
                return Err(ConfigError::at(
                    name,
                    b,
                    format!(
                        "output.bits: {} PNG frames are 16-bit, got 8",
                        encoding.name()
                    ),
                ));
            }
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
        o.encoding = encoding;
        o.primaries = display.container();
        o.timestamps = timestamps;
        Ok(OutputSpec::PngSequence(o))
    }
}

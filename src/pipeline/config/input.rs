//! The `input:` section, by kind.

use super::*;

pub(super) fn video_input(
    f: VideoInputFile,
    name: &str,
    base: &Path,
) -> Result<InputSpec, ConfigError> {
    let d = VideoSourceOptions::default();
    let options = VideoSourceOptions {
        matrix: f.matrix,
        range: f.range,
        transfer: f.transfer,
        primaries: f.primaries,
        hlg_peak: positive(name, "input.hlg_peak", &f.hlg_peak, d.hlg_peak)?,
        sdr_white: positive(name, "input.sdr_white", &f.sdr_white, d.sdr_white)?,
        on_error: f.on_error.unwrap_or(d.on_error),
        allow_duplicate_pts: f
            .allow_duplicate_timestamps
            .unwrap_or(d.allow_duplicate_pts),
        threads: f.threads.unwrap_or(d.threads),
    };
    Ok(InputSpec::Video {
        path: existing_file(name, "input.path", &f.path, base)?,
        options,
    })
}

pub(super) fn sequence_input(
    f: SequenceInputFile,
    name: &str,
    base: &Path,
) -> Result<InputSpec, ConfigError> {
    let hdr = f.kind.value == InputKind::HdrSequence;
    let pattern = f.path.value.trim();
    if pattern.is_empty() {
        return Err(ConfigError::at(
            name,
            &f.path,
            "input.path: expected a frame pattern like f_%04d.exr",
        ));
    }
    let ext = Path::new(pattern)
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let ok_ext = if hdr {
        matches!(ext.as_deref(), Some("hdr" | "pic"))
    } else {
        ext.as_deref() == Some("exr")
    };
    if !ok_ext {
        let want = if hdr {
            ".hdr frames for kind hdr-sequence"
        } else {
            ".exr frames for kind exr-sequence"
        };
        return Err(ConfigError::at(
            name,
            &f.path,
            format!("input.path: expected {want}"),
        ));
    }
    if let Err(e) = crate::io::pattern::FramePattern::parse(pattern) {
        return Err(ConfigError::at(name, &f.path, format!("input.path: {e}")));
    }
    if let (Some(r), Some(_)) = (&f.fps, &f.timestamps) {
        return Err(ConfigError::at(
            name,
            r,
            "input: give either `fps:` or `timestamps:`, not both",
        ));
    }
    if hdr && f.fps.is_none() && f.timestamps.is_none() {
        return Err(ConfigError::at(
            name,
            &f.kind,
            "input: an hdr-sequence needs `fps:` or `timestamps:` (Radiance files carry no frame rate)",
        ));
    }
    if let Some(c) = &f.count {
        if c.value == 0 {
            return Err(ConfigError::at(
                name,
                c,
                "input.count: expected at least 1 frame",
            ));
        }
        if f.end.is_some() {
            return Err(ConfigError::at(
                name,
                c,
                "input: give either `count:` or `end:`, not both",
            ));
        }
    }
    let luminance_scale = match &f.luminance_scale {
        None => None,
        s => Some(positive(name, "input.luminance_scale", s, 1.0)?),
    };
    let timestamps = match &f.timestamps {
        None => None,
        Some(t) => Some(existing_file(name, "input.timestamps", t, base)?),
    };
    Ok(InputSpec::Sequence(SequenceSourceOptions {
        pattern: resolve(base, Path::new(pattern)).display().to_string(),
        start: f.start,
        count: f.count.map(|c| c.value),
        end: f.end,
        fps: f.fps.map(|r| r.value),
        timestamps,
        luminance_scale,
        allow_duplicate_timestamps: f.allow_duplicate_timestamps.unwrap_or(false),
        part: f.part.filter(|p| !p.is_empty()),
        view: match f.view {
            Some(v) if v.value.trim().is_empty() => {
                return Err(ConfigError::at(name, &v, "input.view: empty view name"));
            }
            v => v.map(|v| v.value),
        },
    }))
}

pub(super) fn synthetic_input(
    f: SyntheticInputFile,
    name: &str,
    _base: &Path,
) -> Result<InputSpec, ConfigError> {
    for (key, v) in [("input.width", &f.width), ("input.height", &f.height)] {
        if let Some(s) = v
            && (s.value == 0 || s.value > crate::synth::MAX_SIDE)
        {
            return Err(ConfigError::at(
                name,
                s,
                format!(
                    "{key}: expected 1–{} pixels, got {}",
                    crate::synth::MAX_SIDE,
                    s.value
                ),
            ));
        }
    }
    if let (Some(t), true) = (&f.timestamps_s, f.fps.is_some() || f.duration_s.is_some()) {
        return Err(ConfigError::at(
            name,
            t,
            "input: give either `timestamps_s:` or `fps:`/`duration_s:`, not both",
        ));
    }
    let scene_pos = pos(&f.scene);
    macro_rules! overrides {
        ($p:expr) => {{
            let p = &mut $p;
            if let Some(v) = &f.width {
                p.width = v.value;
            }
            if let Some(v) = &f.height {
                p.height = v.value;
            }
            if let Some(v) = &f.fps {
                p.fps = Some(v.value);
                p.timestamps_s = None;
            }
            if let Some(v) = &f.duration_s {
                p.duration_s = Some(v.value);
                p.timestamps_s = None;
            }
            if let Some(v) = &f.timestamps_s {
                p.timestamps_s = Some(v.value.clone());
                p.fps = None;
                p.duration_s = None;
            }
        }};
    }
    // A block of parameters for another scene than the one chosen.
    let blocks = [
        (f.tunnel.as_ref().map(pos), "tunnel", Scene::Tunnel),
        (f.dark_room.as_ref().map(pos), "dark_room", Scene::DarkRoom),
        (
            f.illuminant_switch.as_ref().map(pos),
            "illuminant_switch",
            Scene::IlluminantSwitch,
        ),
    ];
    let chosen = match f.scene.value {
        Scene::Tunnel => "tunnel",
        Scene::DarkRoom => "dark-room",
        Scene::IlluminantSwitch => "illuminant-switch",
    };
    for (at, key, scene) in blocks {
        if let Some(at) = at
            && scene != f.scene.value
        {
            return Err(ConfigError::at_pos(
                name,
                at,
                format!("input.{key}: the scene is {chosen}"),
            ));
        }
    }
    let (scene, block) = match f.scene.value {
        Scene::Tunnel => {
            let at = f.tunnel.as_ref().map(pos).unwrap_or(scene_pos);
            let mut p = f.tunnel.map(|t| t.value).unwrap_or_default();
            overrides!(p);
            (SyntheticScene::Tunnel(p), at)
        }
        Scene::DarkRoom => {
            let at = f.dark_room.as_ref().map(pos).unwrap_or(scene_pos);
            let mut p = f.dark_room.map(|t| t.value).unwrap_or_default();
            overrides!(p);
            (SyntheticScene::DarkRoom(p), at)
        }
        Scene::IlluminantSwitch => {
            let at = f.illuminant_switch.as_ref().map(pos).unwrap_or(scene_pos);
            let mut p = f.illuminant_switch.map(|t| t.value).unwrap_or_default();
            overrides!(p);
            (SyntheticScene::IlluminantSwitch(p), at)
        }
    };
    // The scene checks its own parameters when it is opened (cheap: nothing
    // is rendered before the first frame).
    if let Err(e) = scene.open() {
        // Point at the top-level key when the failing field is one of them.
        let field = match &e {
            crate::io::IoError::Options { field, .. } => Some(*field),
            _ => None,
        };
        let at = match field {
            Some("width") => f.width.as_ref().map(pos),
            Some("height") => f.height.as_ref().map(pos),
            Some("fps") => f.fps.as_ref().map(pos),
            Some("duration_s") => f.duration_s.as_ref().map(pos),
            Some("timestamps_s") => f.timestamps_s.as_ref().map(pos),
            _ => None,
        }
        .unwrap_or(block);
        return Err(ConfigError::at_pos(name, at, format!("input: {e}")));
    }
    Ok(InputSpec::Synthetic(scene))
}

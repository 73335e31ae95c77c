//! The `model:` and `display:` sections.

use super::*;
use crate::model::statistic::StatStride;

pub(super) fn model_spec(f: ModelFile, name: &str) -> Result<ModelSpec, ConfigError> {
    let params = match &f.constants {
        None => ModelParams::default(),
        Some(c) => {
            c.value
                .validate()
                .map_err(|m| ConfigError::at(name, c, format!("model.constants: {m}")))?;
            c.value
        }
    };
    let kind = f.init.as_ref().map(|i| i.value).unwrap_or(InitKind::Steady);
    let given = [
        ("a_cone", &f.a_cone),
        ("a_rod", &f.a_rod),
        ("b_cone", &f.b_cone),
        ("b_rod", &f.b_rod),
    ];
    let init_pos = f.init.as_ref().map(pos).unwrap_or((1, 1));
    let init = match kind {
        InitKind::Given => {
            let mut v = [0.0; 4];
            for (i, (key, val)) in given.iter().enumerate() {
                let Some(s) = val else {
                    return Err(ConfigError::at_pos(
                        name,
                        init_pos,
                        format!(
                            "model: init: given needs a_cone, a_rod, b_cone and b_rod (missing {key})"
                        ),
                    ));
                };
                v[i] = s.value;
            }
            let s = AdaptationState {
                a_cone: v[0],
                a_rod: v[1],
                b_cone: v[2],
                b_rod: v[3],
            };
            if let Err(m) = s.validate() {
                // The message starts with the key it is about.
                let at = given
                    .iter()
                    .find(|(k, _)| m.starts_with(k))
                    .and_then(|(_, s)| s.as_ref().map(pos))
                    .unwrap_or(init_pos);
                return Err(ConfigError::at_pos(name, at, format!("model.{m}")));
            }
            Init::Given(s)
        }
        k => {
            if let Some((key, Some(s))) = given.iter().find(|(_, v)| v.is_some()) {
                let k = if k == InitKind::Dark {
                    "dark"
                } else {
                    "steady"
                };
                return Err(ConfigError::at(
                    name,
                    s,
                    format!("model.{key}: only used with init: given (init is {k})"),
                ));
            }
            if k == InitKind::Dark {
                Init::Dark
            } else {
                Init::Steady
            }
        }
    };
    let onset = match &f.onset_s {
        None => 0.0,
        Some(s) if s.value.is_finite() && s.value >= 0.0 => s.value,
        Some(s) => {
            return Err(ConfigError::at(
                name,
                s,
                format!("model.onset_s: expected a time ≥ 0 s, got {}", s.value),
            ));
        }
    };
    let stat_stride = match &f.stat_stride {
        None => StatStride::Every(1),
        Some(s) => match s.value {
            StrideField::Auto => StatStride::Auto,
            StrideField::Number(n) if (1..=64).contains(&n) => StatStride::Every(n as usize),
            StrideField::Number(n) => {
                return Err(ConfigError::at(
                    name,
                    s,
                    format!("model.stat_stride: expected 1–64 or auto, got {n}"),
                ));
            }
        },
    };
    let chromatic = match &f.chromatic {
        None => ChromaticParams::default(),
        Some(c) => {
            c.value
                .validate()
                .map_err(|m| ConfigError::at(name, c, format!("model.chromatic: {m}")))?;
            c.value
        }
    };
    Ok(ModelSpec {
        params,
        init,
        onset: Seconds(onset),
        scene_white: f.scene_white.map(|w| w.value.0).unwrap_or_default(),
        chromatic,
        stat_stride,
    })
}

pub(super) fn display_spec(f: DisplayFile, name: &str) -> Result<Display, ConfigError> {
    // A preset gives every key; the keys given beside it override it.
    let d0 = f
        .preset
        .as_ref()
        .map(|p| p.value.display())
        .unwrap_or_default();
    let d = Display {
        peak: f.peak.as_ref().map(|s| s.value).unwrap_or(d0.peak),
        black: f.black.as_ref().map(|s| s.value).unwrap_or(d0.black),
        flare: f.flare.as_ref().map(|s| s.value).unwrap_or(d0.flare),
        adaptation: f
            .adaptation
            .as_ref()
            .map(|s| s.value)
            .unwrap_or(d0.adaptation),
        primaries: f
            .primaries
            .as_ref()
            .map(|s| s.value)
            .unwrap_or(d0.primaries),
        transfer: f.transfer.as_ref().map(|s| s.value).or(d0.transfer),
    };
    if let Err(m) = d.validate() {
        // Point at the key the message is about.
        let spans = [
            ("peak", &f.peak),
            ("black", &f.black),
            ("flare", &f.flare),
            ("adaptation", &f.adaptation),
        ];
        let at = spans
            .iter()
            .find(|(k, s)| s.is_some() && m.starts_with(&format!("display.{k}")))
            .and_then(|(_, s)| s.as_ref())
            .map(pos)
            .or(f.preset.as_ref().map(pos))
            .or(f.transfer.as_ref().map(pos))
            .unwrap_or((1, 1));
        return Err(ConfigError::at_pos(name, at, m));
    }
    Ok(d)
}

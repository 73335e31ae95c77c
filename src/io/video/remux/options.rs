//! The `streams:` section: which of the input's other streams go through.

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::ser::{SerializeSeq, Serializer};
use std::fmt;

/// Which streams of one kind go through.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Pick {
    /// Every stream of the kind (the default).
    #[default]
    All,
    /// None of them.
    None,
    /// Those matching one of the keys (input stream index, or language).
    Only(Vec<StreamKey>),
}

/// A stream named in a [`Pick::Only`] list.
#[derive(Clone, Debug, PartialEq)]
pub enum StreamKey {
    /// The input's stream index, as `ffprobe` numbers them (`0:2` → 2).
    Index(usize),
    /// A language tag (ISO 639-2 as containers store it: `eng`, `fre`),
    /// compared without regard to case.
    Language(String),
}

impl Pick {
    pub(super) fn keeps(&self, index: usize, language: Option<&str>) -> bool {
        match self {
            Pick::All => true,
            Pick::None => false,
            Pick::Only(keys) => keys.iter().any(|k| match k {
                StreamKey::Index(i) => *i == index,
                StreamKey::Language(l) => language.is_some_and(|x| x.eq_ignore_ascii_case(l)),
            }),
        }
    }
}

impl<'de> serde::Deserialize<'de> for Pick {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Pick;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("`all`, `none`, or a list of stream indices and languages ([1, eng])")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Pick, E> {
                match v {
                    "all" => Ok(Pick::All),
                    "none" => Ok(Pick::None),
                    other => Err(E::custom(format!(
                        "expected `all`, `none` or a list such as [1, eng], got '{other}'"
                    ))),
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Pick, A::Error> {
                let mut keys = Vec::new();
                while let Some(k) = a.next_element::<StreamKey>()? {
                    keys.push(k);
                }
                Ok(Pick::Only(keys))
            }
        }
        d.deserialize_any(V)
    }
}

impl serde::Serialize for Pick {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Pick::All => s.serialize_str("all"),
            Pick::None => s.serialize_str("none"),
            Pick::Only(keys) => {
                let mut seq = s.serialize_seq(Some(keys.len()))?;
                for k in keys {
                    seq.serialize_element(k)?;
                }
                seq.end()
            }
        }
    }
}

impl<'de> serde::Deserialize<'de> for StreamKey {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = StreamKey;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a stream index (0, 1, …) or a language tag (eng)")
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<StreamKey, E> {
                usize::try_from(v)
                    .map(StreamKey::Index)
                    .map_err(|_| E::custom("stream index too large"))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<StreamKey, E> {
                usize::try_from(v)
                    .map(StreamKey::Index)
                    .map_err(|_| E::custom(format!("a stream index is 0 or more, got {v}")))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<StreamKey, E> {
                if let Ok(i) = v.parse::<usize>() {
                    return Ok(StreamKey::Index(i));
                }
                if v.is_empty()
                    || v.len() > 16
                    || !v.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')
                {
                    return Err(E::custom(format!(
                        "'{v}' is neither a stream index nor a language tag such as eng"
                    )));
                }
                Ok(StreamKey::Language(v.to_string()))
            }
        }
        d.deserialize_any(V)
    }
}

impl serde::Serialize for StreamKey {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            StreamKey::Index(i) => s.serialize_u64(*i as u64),
            StreamKey::Language(l) => s.serialize_str(l),
        }
    }
}

/// The pipeline's `streams:` section: what goes into a video output besides
/// the tone-mapped video.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StreamsOptions {
    /// Audio streams: `all` (default), `none`, or a list (`[1, eng]`).
    pub audio: Pick,
    /// Subtitle streams: `all` (default), `none`, or a list.
    pub subtitles: Pick,
    /// Attachments (Matroska fonts, cover images): `all` (default) or `none`.
    pub attachments: Pick,
    /// Copy the chapters. Default true.
    pub chapters: bool,
    /// Copy container and stream metadata (titles, languages, flags,
    /// rotation, timecode). Default true.
    pub metadata: bool,
}

impl Default for StreamsOptions {
    fn default() -> Self {
        StreamsOptions {
            audio: Pick::All,
            subtitles: Pick::All,
            attachments: Pick::All,
            chapters: true,
            metadata: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::plan::rescale_floor;
    use super::*;
    use crate::io::frame::{TimeBase, Timestamp};

    #[test]
    fn picks_from_yaml() {
        let o: StreamsOptions =
            serde_saphyr::from_str("audio: [1, eng]\nsubtitles: none\nchapters: false\n").unwrap();
        assert_eq!(
            o.audio,
            Pick::Only(vec![StreamKey::Index(1), StreamKey::Language("eng".into())])
        );
        assert_eq!(o.subtitles, Pick::None);
        assert_eq!(o.attachments, Pick::All);
        assert!(!o.chapters && o.metadata);
        assert!(o.audio.keeps(1, None));
        assert!(o.audio.keeps(4, Some("ENG")));
        assert!(!o.audio.keeps(2, Some("fre")));
        assert!(serde_saphyr::from_str::<StreamsOptions>("audio: some\n").is_err());
        assert!(serde_saphyr::from_str::<StreamsOptions>("audio: [-1]\n").is_err());
        assert!(serde_saphyr::from_str::<StreamsOptions>("video: all\n").is_err());
        let d: StreamsOptions = serde_saphyr::from_str("{}").unwrap();
        assert_eq!(d, StreamsOptions::default());
    }

    #[test]
    fn floor_rescale() {
        let s = Timestamp::new(1001, TimeBase { num: 1, den: 24000 });
        assert_eq!(rescale_floor(s, TimeBase { num: 1, den: 1000 }), 41);
        assert_eq!(rescale_floor(s, TimeBase { num: 1, den: 24000 }), 1001);
        let neg = Timestamp::new(-1, TimeBase { num: 1, den: 3 });
        assert_eq!(rescale_floor(neg, TimeBase { num: 1, den: 1 }), -1);
    }
}

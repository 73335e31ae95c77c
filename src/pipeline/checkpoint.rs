//! The adaptation actor's whole state between two frames, as one
//! serialisable value: what a chunk of a split run starts from
//! (`docs/SCALE.md`).
//!
//! Every `f64` is stored as the 16 hex digits of its bits ([`Bits`]), so a
//! checkpoint read back is bit-identical to the one written, whatever JSON
//! reader is used. The actor makes a checkpoint with
//! [`ActorState::checkpoint`](super::actor::ActorState::checkpoint) and
//! resumes from one with
//! [`ActorState::resume`](super::actor::ActorState::resume): a new piece of
//! actor state is added here and in those two functions, nowhere else.

use crate::io::{TimeBase, Timestamp};
use crate::model::AdaptationState;
use crate::model::chromatic::WhiteFilter;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// An `f64` stored as the hex digits of its bits (`"3ff0000000000000"` is 1),
/// so it survives any JSON reader exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bits(pub f64);

impl Serialize for Bits {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{:016x}", self.0.to_bits()))
    }
}

impl<'de> Deserialize<'de> for Bits {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        if s.len() != 16 {
            return Err(serde::de::Error::custom(format!(
                "expected the 16 hex digits of an f64's bits, got {s:?}"
            )));
        }
        u64::from_str_radix(&s, 16)
            .map(|b| Bits(f64::from_bits(b)))
            .map_err(|_| {
                serde::de::Error::custom(format!(
                    "expected the 16 hex digits of an f64's bits, got {s:?}"
                ))
            })
    }
}

/// The four adaptation scalars, bit-exact.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateBits {
    pub a_cone: Bits,
    pub a_rod: Bits,
    pub b_cone: Bits,
    pub b_rod: Bits,
    /// The same values in decimal, for people (ignored when read).
    #[serde(default)]
    pub decimal: String,
}

impl From<AdaptationState> for StateBits {
    fn from(s: AdaptationState) -> Self {
        StateBits {
            a_cone: Bits(s.a_cone),
            a_rod: Bits(s.a_rod),
            b_cone: Bits(s.b_cone),
            b_rod: Bits(s.b_rod),
            decimal: format!("{:e} {:e} {:e} {:e}", s.a_cone, s.a_rod, s.b_cone, s.b_rod),
        }
    }
}

impl From<&StateBits> for AdaptationState {
    fn from(s: &StateBits) -> Self {
        AdaptationState {
            a_cone: s.a_cone.0,
            a_rod: s.a_rod.0,
            b_cone: s.b_cone.0,
            b_rod: s.b_rod.0,
        }
    }
}

/// The adapted white's filter (log von Kries gains), bit-exact.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WhiteBits {
    pub fast: [Bits; 3],
    pub slow: [Bits; 3],
}

impl From<WhiteFilter> for WhiteBits {
    fn from(f: WhiteFilter) -> Self {
        WhiteBits {
            fast: f.fast.map(Bits),
            slow: f.slow.map(Bits),
        }
    }
}

impl From<&WhiteBits> for WhiteFilter {
    fn from(b: &WhiteBits) -> Self {
        WhiteFilter {
            fast: b.fast.map(|v| v.0),
            slow: b.slow.map(|v| v.0),
        }
    }
}

/// An exact timestamp: `ticks · num/den` seconds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pts {
    pub ticks: i64,
    pub num: i64,
    pub den: i64,
}

impl From<Timestamp> for Pts {
    fn from(t: Timestamp) -> Self {
        Pts {
            ticks: t.ticks,
            num: t.base.num,
            den: t.base.den,
        }
    }
}

impl Pts {
    /// The timestamp, `None` for a non-positive time base.
    pub fn timestamp(&self) -> Option<Timestamp> {
        TimeBase::new(self.num, self.den).map(|b| Timestamp::new(self.ticks, b))
    }
}

/// The actor's state before frame `next_frame`: everything that frame's
/// update reads. Resuming from it gives the same state, `dt` and trace row
/// for every later frame as an unbroken run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActorCheckpoint {
    /// The index of the next frame the actor takes.
    pub next_frame: u64,
    /// The adaptation state after the previous frame; `None` before the
    /// first frame (the init mode then decides, as in a fresh run).
    pub adaptation: Option<StateBits>,
    /// The exposure clock (`Init::Dark`), seconds.
    pub exposure: Bits,
    /// The adapted white's filter (issue 10); `None` before the first frame
    /// with an estimated white.
    #[serde(default)]
    pub white: Option<WhiteBits>,
    /// The previous frame's timestamp (its `dt` is measured from it); `None`
    /// before the first frame (`model.onset` is then used).
    pub prev_pts: Option<Pts>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_round_trip_exactly_and_refuse_garbage() {
        for v in [
            0.0,
            -0.0,
            1.0 / 3.0,
            f64::MIN_POSITIVE / 7.0,
            1e300,
            f64::INFINITY,
        ] {
            let j = serde_json::to_string(&Bits(v)).unwrap();
            let back: Bits = serde_json::from_str(&j).unwrap();
            assert_eq!(back.0.to_bits(), v.to_bits(), "{j}");
        }
        assert!(serde_json::from_str::<Bits>("\"3ff\"").is_err());
        assert!(serde_json::from_str::<Bits>("\"zzzzzzzzzzzzzzzz\"").is_err());
        assert!(serde_json::from_str::<Bits>("1.0").is_err());
    }

    #[test]
    fn checkpoint_refuses_unknown_keys() {
        let c = ActorCheckpoint {
            next_frame: 3,
            adaptation: Some(
                AdaptationState {
                    a_cone: 0.1,
                    a_rod: 0.2,
                    b_cone: 0.3,
                    b_rod: 0.4,
                }
                .into(),
            ),
            exposure: Bits(0.1),
            white: Some(
                crate::model::chromatic::WhiteFilter {
                    fast: [1.0, 2.0, 1.0 / 3.0],
                    slow: [-0.5, 0.25, 7.0],
                }
                .into(),
            ),
            prev_pts: Some(Pts {
                ticks: 5,
                num: 1,
                den: 24,
            }),
        };
        let mut j: serde_json::Value = serde_json::to_value(&c).unwrap();
        let back: ActorCheckpoint = serde_json::from_value(j.clone()).unwrap();
        assert_eq!(
            back.adaptation.as_ref().map(AdaptationState::from),
            c.adaptation.as_ref().map(AdaptationState::from)
        );
        assert_eq!(back.prev_pts, c.prev_pts);
        assert_eq!(back.white, c.white);
        j["extra"] = 1.into();
        assert!(serde_json::from_value::<ActorCheckpoint>(j).is_err());
    }
}

//! The time-dependent tone mapping model of Artusi, Faisstnauer and Wilkie,
//! as pure `f64` math with no I/O, stage by stage (MODEL_NOTES §3; the
//! project's reading of every equation is in `docs/MODEL.md`).
//!
//! | stage | what | module |
//! |---|---|---|
//! | S0–S2 | sanitising, cone and rod luminance (eqs. 3, 4) | [`input`] |
//! | S3 | frame statistic (log-average of valid pixels) | [`statistic`] |
//! | S4–S7 | adaptation state and its exact update (eqs. 8–17) | [`adaptation`] |
//! | S8, S10 | Hunt's σ, unit response (eqs. 1, 2, 18–23) | [`hunt`] |
//! | S9, S13 | display observer (eqs. 26, 27, §4.4) | [`display`] |
//! | S12, S14, S16 | per-frame parameters and mapping case (eqs. 24, 25) | [`frame`] |
//! | S15 | stable quadratic inverse (eqs. 28–33) | [`inverse`] |
//! | S11, S17, S18 | per-pixel evaluation (eqs. 5–7, 34) | [`pixel`] |
//! | S19 | von Kries (eqs. 35, 36) | [`chromatic`] |
//! | S20–S22 | display RGB, gamut mapping, encoding | [`output`] |
//!
//! A frame goes: [`statistic::FrameStatistic`] → [`adaptation::Adaptation::advance`]
//! → [`frame::FrameParams::new`] → per pixel [`pixel::evaluate`] →
//! [`output::display_linear`] → [`output::encode_rgb`].

pub mod adaptation;
pub mod chromatic;
pub mod display;
pub mod frame;
pub mod hunt;
pub mod input;
pub mod inverse;
pub mod output;
pub mod params;
pub mod pixel;
pub mod statistic;
pub mod white;

pub use adaptation::{Adaptation, AdaptationState, AdaptedFrame, Init, TimeError};
pub use display::{Display, DisplayParams, DisplayPreset, DisplayPrimaries, DisplayTransfer};
pub use frame::{FrameParams, MappingCase};
pub use output::{Encoding, OutputEncoding};
pub use params::ModelParams;
pub use statistic::FrameStatistic;

/// The whole reference chain for one pixel: scene XYZ (cd/m²) → linear
/// display RGB in [0, 1]³ (after von Kries and gamut mapping).
#[inline]
pub fn reference_display_linear(fp: &FrameParams, xyz: [f64; 3]) -> [f64; 3] {
    output::display_linear(fp, pixel::evaluate(fp, xyz))
}

/// The whole reference chain for one pixel, encoded and quantised to 8 bits.
#[inline]
pub fn reference_encoded_u8(fp: &FrameParams, xyz: [f64; 3], enc: Encoding) -> [u8; 3] {
    output::encode_rgb(reference_display_linear(fp, xyz), enc).map(|v| output::quantize(v, 8) as u8)
}

//! adaptone: tone-maps HDR video and frame sequences the way a human eye
//! would see them over time (Artusi, Faisstnauer, Wilkie, "A New
//! Time-Dependent Tone Mapping Model").
//!
//! The crate is layered:
//! - [`model`]: the eye model as pure `f64` math, no I/O;
//! - [`colour`]: primaries, transfer functions, gamut mapping;
//! - [`units`]: small types for physical quantities.

pub mod colour;
pub mod model;
pub mod units;

//! adaptone: tone-maps HDR video and frame sequences the way a human eye
//! would see them over time (Artusi, Faisstnauer, Wilkie, "A New
//! Time-Dependent Tone Mapping Model").
//!
//! The crate is layered:
//! - [`model`]: the eye model as pure `f64` math, no I/O;
//! - [`colour`]: primaries, transfer functions, gamut mapping;
//! - [`units`]: small types for physical quantities.

// `!(x > 0.0)` is this crate's idiom for "not positive, or NaN": the
// negated comparison is the point, so the lint against it is off.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod colour;
pub mod io;
pub mod kernel;
pub mod metrics;
pub mod model;
pub mod pipeline;
pub mod synth;
pub mod trace;
pub mod units;

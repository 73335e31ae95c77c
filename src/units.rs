//! Small types for the physical quantities that cross module boundaries.
//!
//! Inside the per-pixel kernels the model works on plain `f64`/`f32`; these
//! types exist where a mix-up is easy and costly: an adaptation luminance in
//! cd/m² passed where a relative value is expected, or milliseconds (the
//! paper's unit) where seconds are expected.

use std::fmt;

/// Luminance in candela per square metre (cd/m²), absolute.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Default)]
pub struct Luminance(pub f64);

impl Luminance {
    /// The value in cd/m².
    #[inline]
    pub const fn cd_m2(self) -> f64 {
        self.0
    }
}

impl fmt::Display for Luminance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} cd/m²", self.0)
    }
}

/// A duration or time in seconds.
///
/// The paper writes times in milliseconds (`T·10⁻³` in eqs. 9–10, 14–17);
/// the code keeps seconds everywhere and converts only at the boundary
/// ([`Seconds::from_millis`]).
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Default)]
pub struct Seconds(pub f64);

impl Seconds {
    pub const ZERO: Seconds = Seconds(0.0);

    /// The value in seconds.
    #[inline]
    pub const fn get(self) -> f64 {
        self.0
    }

    /// Converts the paper's milliseconds to seconds.
    #[inline]
    pub fn from_millis(ms: f64) -> Self {
        Seconds(ms * 1e-3)
    }
}

impl fmt::Display for Seconds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} s", self.0)
    }
}

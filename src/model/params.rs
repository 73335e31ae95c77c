//! The model's constants (MODEL_NOTES §1), kept in one struct so that a
//! pipeline can change one of them on purpose (for example a time constant in
//! a regression test) without touching the equations.

use serde::{Deserialize, Serialize};

/// Constants of the eye model. [`ModelParams::default`] is the paper's set.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelParams {
    /// Response exponent n (seed §4.1, "value suggested by Hunt").
    pub n: f64,
    /// Neural time constant of the cones, seconds (seed eq. 10: 80 ms).
    pub t0_cone: f64,
    /// Neural time constant of the rods, seconds (seed eq. 9: 150 ms).
    pub t0_rod: f64,
    /// Pigment regeneration time constant of the cones, seconds (seed eq. 16).
    pub tau_cone: f64,
    /// Pigment regeneration time constant of the rods, seconds (seed eq. 14).
    pub tau_rod: f64,
    /// Half-bleach luminance of the cones, cd/m² (seed eqs. 17, 26).
    pub i0_cone: f64,
    /// Half-bleach luminance of the rods, cd/m² (seed eqs. 15, 27).
    pub i0_rod: f64,
    /// Scene reference white as a multiple of A (S12; pfstmo `white_factor`).
    pub k_white: f64,
    /// Scene reference black as a multiple of A (S12; 5/32).
    pub k_black: f64,
    /// Darkest luminance the model handles, cd/m² (seed §4.1: 10⁻⁶). Floor of
    /// A and of the goal; pixels below it are left out of the statistic.
    pub l_floor: f64,
    /// Brightest input luminance, cd/m² (seed §4.1: 10⁸). Inputs are clamped to it.
    pub l_ceil: f64,
    /// Cap of the colour exponent e (MODEL_NOTES D12, ADDED).
    pub e_max: f64,
}

impl Default for ModelParams {
    fn default() -> Self {
        ModelParams {
            n: 0.73,
            t0_cone: 0.080,
            t0_rod: 0.150,
            tau_cone: 110.0,
            tau_rod: 400.0,
            i0_cone: 2e6,
            i0_rod: 0.04,
            k_white: 5.0,
            k_black: 5.0 / 32.0,
            l_floor: 1e-6,
            l_ceil: 1e8,
            e_max: 1.0,
        }
    }
}

impl ModelParams {
    /// Checks that every constant is finite and in its physical range.
    pub fn validate(&self) -> Result<(), String> {
        let pos = [
            ("n", self.n),
            ("t0_cone", self.t0_cone),
            ("t0_rod", self.t0_rod),
            ("tau_cone", self.tau_cone),
            ("tau_rod", self.tau_rod),
            ("i0_cone", self.i0_cone),
            ("i0_rod", self.i0_rod),
            ("k_white", self.k_white),
            ("k_black", self.k_black),
            ("l_floor", self.l_floor),
            ("l_ceil", self.l_ceil),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("model.{name} must be a finite number > 0, got {v}"));
            }
        }
        if !(self.e_max.is_finite() && self.e_max >= 0.0) {
            return Err(format!(
                "model.e_max must be finite and ≥ 0, got {}",
                self.e_max
            ));
        }
        if self.k_black >= self.k_white {
            return Err(format!(
                "model.k_black ({}) must be below model.k_white ({})",
                self.k_black, self.k_white
            ));
        }
        if self.l_floor >= self.l_ceil {
            return Err("model.l_floor must be below model.l_ceil".into());
        }
        Ok(())
    }
}

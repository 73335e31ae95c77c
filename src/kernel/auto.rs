//! Choosing a strategy per frame (issue 5, item 3): `kernel: { mode: auto,
//! max_delta_e: 0.5 }` picks the cheapest strategy whose error on this frame
//! meets the budget; `mode: reference | simd | lut` forces one.
//!
//! **How auto decides.** The error of a table depends on the frame's
//! parameters (how curved the tone curve is where the scene's luminances
//! are, how much the rods matter), so it is measured, not assumed: at
//! `prepare` the candidates, cheapest first, are run on a fixed set of probe
//! colours — 41 luminances from A_cone/2¹⁴ to 64·A_cone (half-octave steps,
//! covering everything between crushed black and clipped white) × 20
//! chromaticities (BT.709 and BT.2020 primaries and secondaries, their
//! half-saturated mixes with white, D65 and illuminant A greys), plus 512
//! pseudo-random (Y, Y′/Y) pairs — and compared with the `f64` reference as
//! ΔE₀₀ of the display-linear output (before quantisation, so that the
//! measure is the kernel's own error). The first candidate whose largest
//! probe ΔE is at most **half** the budget is used (the margin covers pixels
//! between probes; the tests check the budget on real images). Cost: about
//! 1 400 reference pixels plus the tables tried, ≈ 0.3–2 ms per frame.
//!
//! Candidates, cheapest first (measured in `docs/PERFORMANCE.md`): 1-D table
//! with 16 then 32 nodes per octave of Y (only when the scene rods are
//! dropped); `simd`; `reference` (always meets any budget). The forced
//! `lut` mode also tries the 2-D tables, 16 × 17 then 32 × 32 nodes
//! (Y × ratio), before `simd`; `auto` left them out in issue 13's fourth
//! session, when they stopped mapping faster than `simd`.

use super::fast::{self, LANES};
use super::lut::{LutShape, PreparedLut};
use super::reference::Reference;
use super::simd::{PreparedSimd, Simd};
use super::{Kernel, KernelDecisions, OutputBuffer, PreparedKernel};
use crate::colour::{Primaries, mat3_vec};
use crate::io::PixelSpace;
use crate::metrics::{ciede2000, linear_rgb_to_lab};
use crate::model::{FrameParams, reference_display_linear};
use serde::{Deserialize, Serialize};

/// Which strategy maps the frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KernelMode {
    /// The cheapest strategy meeting `max_delta_e` on this frame.
    #[default]
    Auto,
    /// The `f64` reference.
    Reference,
    /// `f32` SIMD evaluation of every pixel.
    Simd,
    /// Per-frame tables (the smallest meeting `max_delta_e`, else the largest).
    Lut,
}

/// The `kernel:` section of a configuration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KernelConfig {
    pub mode: KernelMode,
    /// Error budget: ΔE₀₀ against the reference (display-linear output).
    pub max_delta_e: f32,
}

impl Default for KernelConfig {
    fn default() -> Self {
        KernelConfig {
            mode: KernelMode::Auto,
            max_delta_e: 0.5,
        }
    }
}

impl KernelConfig {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.max_delta_e.is_finite() && self.max_delta_e > 0.0) {
            return Err(format!(
                "kernel.max_delta_e must be a number > 0, got {}",
                self.max_delta_e
            ));
        }
        Ok(())
    }
}

/// The kernel a configuration asks for.
pub fn kernel_for(config: KernelConfig) -> Box<dyn Kernel> {
    match config.mode {
        KernelMode::Reference => Box::new(Reference),
        KernelMode::Simd => Box::new(Simd),
        KernelMode::Lut => Box::new(Auto {
            max_delta_e: config.max_delta_e,
            lut_only: true,
        }),
        KernelMode::Auto => Box::new(Auto {
            max_delta_e: config.max_delta_e,
            lut_only: false,
        }),
    }
}

/// Table shapes tried, cheapest first.
pub const LUT_SHAPES: [LutShape; 4] = [
    LutShape {
        m: 4,
        ratio_bits: None,
    },
    LutShape {
        m: 5,
        ratio_bits: None,
    },
    LutShape {
        m: 4,
        ratio_bits: Some(0),
    },
    LutShape {
        m: 5,
        ratio_bits: Some(1),
    },
];

/// The auto (and forced-`lut`) kernel.
#[derive(Clone, Copy, Debug)]
pub struct Auto {
    pub max_delta_e: f32,
    /// Only tables (mode `lut`): the smallest meeting the budget, else the largest.
    pub lut_only: bool,
}

struct Chosen {
    inner: Box<dyn PreparedKernel>,
    decisions: KernelDecisions,
}

impl PreparedKernel for Chosen {
    fn map(&self, input: &[[f32; 3]], out: OutputBuffer<'_>) {
        self.inner.map(input, out)
    }
    fn map_yuv420_8(
        &self,
        input: &[[f32; 3]],
        width: usize,
        height: usize,
        out: &mut crate::io::YuvPlanes8,
    ) -> bool {
        self.inner.map_yuv420_8(input, width, height, out)
    }
    fn decisions(&self) -> KernelDecisions {
        self.decisions
    }
}

/// The probe colours of a frame, as pixels in `space` (see the module docs).
pub fn probes(fp: &FrameParams, space: &PixelSpace) -> Vec<[f32; 3]> {
    let to_space =
        crate::colour::mat3_inverse(&space.to_xyz()).unwrap_or(crate::colour::matrix::IDENTITY);
    let m709 = Primaries::BT709.rgb_to_xyz();
    let m2020 = Primaries::BT2020.rgb_to_xyz();
    let mut dirs: Vec<[f64; 3]> = Vec::new();
    let rgbs = [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 1.0],
        [1.0, 0.0, 1.0],
    ];
    for rgb in rgbs {
        dirs.push(mat3_vec(&m709, rgb));
        dirs.push(mat3_vec(&m709, rgb.map(|c| 0.5 + 0.5 * c)));
    }
    for rgb in &rgbs[..3] {
        dirs.push(mat3_vec(&m2020, *rgb));
    }
    dirs.push(crate::colour::D65.to_xyz_unit_y());
    dirs.push(crate::colour::Xy::new(0.44757, 0.40745).to_xyz_unit_y());
    dirs.push(mat3_vec(&m2020, [1.0, 0.5, 0.0]));
    dirs.push(mat3_vec(&m2020, [0.0, 0.5, 1.0]));
    dirs.push(mat3_vec(&m709, [0.2, 0.3, 1.0]));
    let a = fp.state.a_cone;
    let mut out = Vec::new();
    for k in 0..41 {
        let y = a * 2f64.powf(-14.0 + 0.5 * k as f64);
        for d in &dirs {
            let xyz = d.map(|c| c / d[1] * y);
            out.push(mat3_vec(&to_space, xyz).map(|c| c as f32));
        }
    }
    // Pseudo-random (Y, chroma) pairs: a fixed LCG, so probes are reproducible.
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut rnd = || {
        s = s
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..512 {
        let y = a * 2f64.powf(-14.0 + 20.0 * rnd());
        let rgb = [rnd(), rnd(), rnd()];
        let xyz = mat3_vec(&m2020, rgb);
        if xyz[1] > 0.0 {
            out.push(mat3_vec(&to_space, xyz.map(|c| c / xyz[1] * y)).map(|c| c as f32));
        }
    }
    out
}

/// PQ or HLG: the tables decline these displays (see [`Auto::prepare`]).
pub fn hdr_display(fp: &FrameParams) -> bool {
    fp.display.transfer.is_some_and(|t| t.is_hdr())
}

/// CIELAB of display-linear RGB in the display's signal primaries, relative
/// to the display's white (peak = L* 100): "ΔE₀₀ in display space" for any
/// display (BT.709: the SDR measure exactly).
pub fn lab_of(fp: &FrameParams) -> impl Fn([f64; 3]) -> crate::metrics::Lab {
    let container = fp.display.container;
    let m = (container != crate::model::DisplayPrimaries::Bt709)
        .then(|| container.primaries().rgb_to_xyz());
    move |rgb| match &m {
        None => linear_rgb_to_lab(rgb),
        Some(m) => crate::metrics::xyz_to_lab(mat3_vec(m, rgb), crate::colour::D65.to_xyz_unit_y()),
    }
}

/// Largest ΔE₀₀ (display-linear) of `kernel` against the reference on `pixels`
/// (given in `space`), with the reference's Lab precomputed in `reference`.
pub fn max_delta_e(
    kernel: &dyn PreparedKernel,
    pixels: &[[f32; 3]],
    reference: &[[f64; 3]],
) -> f64 {
    max_delta_e_in(kernel, pixels, reference, linear_rgb_to_lab)
}

/// [`max_delta_e`] with the Lab of the display's primaries ([`lab_of`]).
pub fn max_delta_e_in(
    kernel: &dyn PreparedKernel,
    pixels: &[[f32; 3]],
    reference: &[[f64; 3]],
    lab: impl Fn([f64; 3]) -> crate::metrics::Lab,
) -> f64 {
    let mut out = vec![[0.0f32; 3]; pixels.len()];
    for (src, dst) in pixels.chunks(LANES * 64).zip(out.chunks_mut(LANES * 64)) {
        kernel.map(src, OutputBuffer::DisplayLinear(dst));
    }
    out.iter()
        .zip(reference)
        .map(|(o, r)| ciede2000(lab(o.map(f64::from)), *r))
        .fold(0.0, f64::max)
}

impl Kernel for Auto {
    fn name(&self) -> &'static str {
        if self.lut_only { "lut" } else { "auto" }
    }

    fn prepare(&self, fp: &FrameParams, space: &PixelSpace) -> Box<dyn PreparedKernel> {
        let px = probes(fp, space);
        let m = space.to_xyz();
        let lab = lab_of(fp);
        let reference: Vec<[f64; 3]> = px
            .iter()
            .map(|p| lab(reference_display_linear(fp, mat3_vec(&m, p.map(f64::from)))))
            .collect();
        let limit = 0.5 * self.max_delta_e as f64;
        let mut last: Option<(Box<dyn PreparedKernel>, f64)> = None;
        // 1-D tables ignore the pixel's rod/cone ratio: only worth trying
        // when the scene rods are dropped (see `fast::ROD_EPS`).
        let rods = fast::Consts::new(fp, space).rods;
        // The tables' error in the dark is small relative to an SDR white
        // but not to PQ's absolute scale (ΔE_ITP up to 36 measured on HDR
        // displays, docs/PERFORMANCE.md): PQ and HLG displays get `simd`.
        let shapes: &[LutShape] = if hdr_display(fp) { &[] } else { &LUT_SHAPES };
        for &shape in shapes {
            if rods && shape.ratio_bits.is_none() {
                continue;
            }
            // The 2-D tables map no faster than `simd` since the block
            // rewrite of issue 13's fourth session (`cargo bench --bench
            // kernels`, linear → 4:2:0 at 1080p: 23.2 against 22.7 ms, 1-D
            // table 18.8 ms) and cost a build and probe per frame on top:
            // `auto` tries only the 1-D ones, the forced `lut` mode all.
            if !self.lut_only && shape.ratio_bits.is_some() {
                continue;
            }
            let k = PreparedLut::new(fp, space, shape);
            let err = max_delta_e_in(&k, &px, &reference, &lab);
            let pass = err <= limit;
            last = Some((Box::new(k), err));
            if pass {
                break;
            }
        }
        let (inner, err) = match last {
            Some((k, err)) if err <= limit || self.lut_only => (k, err),
            _ => {
                let k = PreparedSimd::new(fp, space);
                let err = max_delta_e_in(&k, &px, &reference, &lab);
                if err <= limit {
                    (Box::new(k) as Box<dyn PreparedKernel>, err)
                } else {
                    (Reference.prepare(fp, space), 0.0)
                }
            }
        };
        let mut decisions = inner.decisions();
        decisions.probe_max_delta_e = Some(err as f32);
        Box::new(Chosen { inner, decisions })
    }
}

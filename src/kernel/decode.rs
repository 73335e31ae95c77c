//! The `f32` decode of Y'CbCr codes to linear RGB shared by the fused
//! passes ([`super::yuv`], [`super::yuv420`]) and statistics: the transfer's EOTF as a table
//! ([`DecodeTable`]) and the whole decode of a signal's codes ([`Decoder`]).

// Lane loops index several arrays in lock step on purpose (they vectorise).
#![allow(clippy::needless_range_loop)]

use super::fast::LANES;
use crate::colour::ycbcr::{Signal, Transfer, YuvRange};

/// The transfer decode table covers signals from 2^-DECODE_OCTAVES to 1.
pub const DECODE_OCTAVES: i32 = 24;
/// Mantissa bits of the decode table index (256 nodes per octave of signal).
const DBITS: u32 = 8;

/// A transfer's per-channel decode (signal in [0, 1] → cd/m²) as a table
/// indexed by the bits of the `f32` signal (256 nodes per octave, 2⁻²⁴ … 1)
/// with linear interpolation, so that the relative accuracy holds down to
/// the darkest codes (tested through the statistic and the fused pass).
/// For HLG the table is the inverse OETF alone (scene light, [0, 1]); its
/// OOTF mixes the channels and is applied per pixel by [`Decoder`].
#[derive(Clone, Debug)]
pub struct DecodeTable {
    base: f32,
    /// 1/base, exact (a power of two): multiplying by it is the division by
    /// `base`, bit for bit, without a division per lane.
    inv_base: f32,
    base_bits: u32,
    v: super::pairs::NodePairs,
}

impl DecodeTable {
    pub fn new(t: Transfer) -> Self {
        let channel = |s: f64| match t {
            Transfer::Hlg { .. } => crate::colour::transfer::hlg_inverse_oetf(s.clamp(0.0, 1.0)),
            _ => t.decode([s, s, s])[0],
        };
        let base = 2f32.powi(-DECODE_OCTAVES);
        let base_bits = base.to_bits();
        let n = (1.0f32.to_bits() - base_bits) >> (23 - DBITS);
        let v: Vec<f32> = (0..=n)
            .map(|i| {
                let s = f32::from_bits(base_bits + (i << (23 - DBITS))) as f64;
                channel(s) as f32
            })
            .collect();
        DecodeTable {
            base,
            inv_base: 1.0 / base,
            base_bits,
            v: super::pairs::NodePairs::new(&v),
        }
    }

    /// The table of `t`, built once per process: the statistic and the
    /// fused pass prepare a decoder for every frame, and a table is 6 145
    /// evaluations of the reference decode.
    pub fn shared(t: Transfer) -> std::sync::Arc<Self> {
        type Cache = std::sync::Mutex<Vec<(Transfer, std::sync::Arc<DecodeTable>)>>;
        static CACHE: std::sync::OnceLock<Cache> = std::sync::OnceLock::new();
        let cache = CACHE.get_or_init(Default::default);
        let mut c = cache.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, tab)) = c.iter().find(|(k, _)| *k == t) {
            return tab.clone();
        }
        let tab = std::sync::Arc::new(DecodeTable::new(t));
        // A run sees one or two transfers; bound the cache anyway.
        if c.len() >= 16 {
            c.remove(0);
        }
        c.push((t, tab.clone()));
        tab
    }

    #[inline(always)]
    pub fn decode(&self, s: f32) -> f32 {
        // Every field read up front, unconditionally: read only in the
        // below-the-table select, `first` and `inv_base` became a masked
        // gather per vector in the criterion bench's build of the fused
        // pass (not in the binary's; docs/PERFORMANCE.md, sixth session).
        let (first, inv_base) = (self.v.first(), self.inv_base);
        let x = s.min(1.0);
        let above = x >= self.base;
        let d = if above {
            x.to_bits().wrapping_sub(self.base_bits)
        } else {
            0
        };
        let last = self.v.last() as u32;
        let j = (d >> (23 - DBITS)).min(last);
        // The weight from the node chosen: 1 at x = 1 exactly, whose index is
        // one past `last` (the table's last node is the value at 1).
        let w = (d - (j << (23 - DBITS))) as f32 * (1.0 / (1u32 << (23 - DBITS)) as f32);
        // Both nodes in one load (a gather per lane where the ISA has them).
        let (a, b) = self.v.pair(j as usize);
        let r = (b - a).mul_add(w, a);
        // Below the table: linear towards 0 (NaN and negative → 0). `base` is
        // a power of two, so the scaling is exact.
        if above {
            r
        } else {
            first * (x.max(0.0) * inv_base)
        }
    }

    /// [`Self::decode`] of a block.
    #[inline(always)]
    pub fn decode_block(&self, s: &[f32; LANES]) -> [f32; LANES] {
        let mut out = [0f32; LANES];
        for i in 0..LANES {
            out[i] = self.decode(s[i]);
        }
        out
    }
}

/// Codes → normalised non-linear R'G'B' of one signal (its range, depth and
/// matrix): the first step of [`Decoder`].
#[derive(Clone, Copy, Debug)]
struct CodeNorm {
    /// normalised = code·scale + bias, per component.
    scale: [f32; 3],
    bias: [f32; 3],
    /// R = Y + cr_r·Cr; G = Y + cb_g·Cb + cr_g·Cr; B = Y + cb_b·Cb.
    cr_r: f32,
    cb_g: f32,
    cr_g: f32,
    cb_b: f32,
}

impl CodeNorm {
    fn new(signal: Signal) -> Self {
        let bits = signal.bits.clamp(8, 16);
        let s = (1u32 << (bits - 8)) as f64;
        let (scale, bias) = match signal.range {
            YuvRange::Limited => (
                [1.0 / (219.0 * s), 1.0 / (224.0 * s), 1.0 / (224.0 * s)],
                [-16.0 / 219.0, -128.0 / 224.0, -128.0 / 224.0],
            ),
            YuvRange::Full => {
                let max = ((1u32 << bits) - 1) as f64;
                let mid = (1u32 << (bits - 1)) as f64;
                ([1.0 / max; 3], [0.0, -mid / max, -mid / max])
            }
        };
        let (kr, kb) = signal.matrix.coefficients();
        let kg = 1.0 - kr - kb;
        CodeNorm {
            scale: scale.map(|v| v as f32),
            bias: bias.map(|v| v as f32),
            cr_r: (2.0 * (1.0 - kr)) as f32,
            cb_g: (-kb * 2.0 * (1.0 - kb) / kg) as f32,
            cr_g: (-kr * 2.0 * (1.0 - kr) / kg) as f32,
            cb_b: (2.0 * (1.0 - kb)) as f32,
        }
    }
}

/// BT.2100's HLG OOTF in `f32`: `F_D = L_W · Y_s^(γ−1) · E` of scene-linear
/// BT.2020 `E` (as [`crate::colour::transfer::hlg_ootf`], zero black).
#[derive(Clone, Copy, Debug)]
struct HlgOotf {
    peak: f32,
    gamma_m1: f32,
    /// [`crate::colour::transfer::HLG_Y`] in `f32`.
    w: [f32; 3],
}

impl HlgOotf {
    #[inline(always)]
    fn apply(&self, r: f32, g: f32, b: f32) -> [f32; 3] {
        let w = self.w;
        let ys = w[0].mul_add(r, w[1].mul_add(g, w[2] * b));
        let k = self.peak * super::approx::pow(ys.max(0.0), self.gamma_m1);
        if ys > 0.0 {
            [k * r, k * g, k * b]
        } else {
            [0.0; 3]
        }
    }
}

/// The `f32` decode of one signal: codes → linear RGB (cd/m²) in its
/// primaries: the code normalisation and matrix, the transfer's table per
/// channel and, for HLG, the OOTF per pixel (`f32` pow, relative error
/// ≤ 5·10⁻⁶). Tested against the `f64` reference decode through the
/// statistic and the fused pass (`tests/kernels.rs`).
#[derive(Clone, Debug)]
pub struct Decoder {
    table: std::sync::Arc<DecodeTable>,
    hlg: Option<HlgOotf>,
    norm: CodeNorm,
}

impl Decoder {
    pub fn new(signal: Signal) -> Self {
        Decoder {
            table: DecodeTable::shared(signal.transfer),
            hlg: match signal.transfer {
                Transfer::Hlg { peak } => Some(HlgOotf {
                    peak: peak as f32,
                    gamma_m1: (crate::colour::transfer::hlg_system_gamma(peak) - 1.0) as f32,
                    w: crate::colour::transfer::HLG_Y.map(|v| v as f32),
                }),
                _ => None,
            },
            norm: CodeNorm::new(signal),
        }
    }

    /// Linear RGB of one pixel's codes.
    #[inline(always)]
    pub fn decode(&self, code: [u16; 3]) -> [f32; 3] {
        let m = &self.norm;
        let t = &self.table;
        let n: [f32; 3] = std::array::from_fn(|i| (code[i] as f32).mul_add(m.scale[i], m.bias[i]));
        let r = t.decode(m.cr_r.mul_add(n[2], n[0]));
        let g = t.decode(m.cb_g.mul_add(n[1], m.cr_g.mul_add(n[2], n[0])));
        let b = t.decode(m.cb_b.mul_add(n[1], n[0]));
        match &self.hlg {
            Some(o) => o.apply(r, g, b),
            None => [r, g, b],
        }
    }

    /// [`Self::decode`] of a block of code triples, planar: `[R, G, B]` each
    /// over the lanes (normalisation, matrix and OOTF vectorise; the table
    /// loads are gathers where the ISA has them).
    #[inline(always)]
    pub fn decode_block_planar(
        &self,
        y: &[u16; LANES],
        u: &[u16; LANES],
        v: &[u16; LANES],
    ) -> [[f32; LANES]; 3] {
        let m = &self.norm;
        let t = &self.table;
        let mut sig = [[0.0f32; LANES]; 3];
        for i in 0..LANES {
            let ny = (y[i] as f32).mul_add(m.scale[0], m.bias[0]);
            let nu = (u[i] as f32).mul_add(m.scale[1], m.bias[1]);
            let nv = (v[i] as f32).mul_add(m.scale[2], m.bias[2]);
            sig[0][i] = m.cr_r.mul_add(nv, ny);
            sig[1][i] = m.cb_g.mul_add(nu, m.cr_g.mul_add(nv, ny));
            sig[2][i] = m.cb_b.mul_add(nu, ny);
        }
        let mut out = [
            t.decode_block(&sig[0]),
            t.decode_block(&sig[1]),
            t.decode_block(&sig[2]),
        ];
        if let Some(o) = &self.hlg {
            for i in 0..LANES {
                [out[0][i], out[1][i], out[2][i]] = o.apply(out[0][i], out[1][i], out[2][i]);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::transfer;

    /// The table meets the reference decode at its nodes' ends and in
    /// between: at 1 exactly (peak white, where HLG's clipped highlights
    /// and PQ's 10 000 cd/m² sit), above 1 (clamped), in each octave's
    /// middle, and at the darkest codes.
    #[test]
    fn table_decode_matches_the_reference_to_the_top() {
        let hlg = |v: f64| transfer::hlg_inverse_oetf(v.clamp(0.0, 1.0));
        let pq = |v: f64| Transfer::Pq.decode([v; 3])[0];
        // PQ from its darkest non-zero 10-bit code's signal (≈ 2⁻¹⁰; PQ is 0
        // below ≈ 7·10⁻⁷), HLG from 2⁻²⁰.
        for (t, f, tol, low) in [
            (Transfer::Pq, &pq as &dyn Fn(f64) -> f64, 5e-5, -10),
            (Transfer::Hlg { peak: 1000.0 }, &hlg, 2e-5, -20),
        ] {
            let tab = DecodeTable::new(t);
            let mut s = 2f32.powi(low);
            while s < 1.0 {
                for v in [s, s * 1.37] {
                    let (got, want) = (tab.decode(v) as f64, f(v as f64));
                    assert!(
                        (got / want - 1.0).abs() <= tol,
                        "{t:?} at {v}: {got} vs {want}"
                    );
                }
                s *= 2.0;
            }
            for v in [1.0f32, 1.0 - 1e-7, 1.25] {
                let (got, want) = (tab.decode(v) as f64, f((v as f64).min(1.0)));
                assert!(
                    (got / want - 1.0).abs() <= tol,
                    "{t:?} at {v}: {got} vs {want}"
                );
                assert_eq!(tab.decode_block(&[v; LANES]), [tab.decode(v); LANES]);
            }
        }
    }
}

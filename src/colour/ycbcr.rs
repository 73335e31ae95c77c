//! Y'CbCr ↔ R'G'B' (BT.601, BT.709, BT.2020 non-constant luminance) and
//! integer code ranges, and the description of a video signal (matrix,
//! range, transfer, primaries) with its exact decode to linear light.
//!
//! Swscale's default matrix is BT.601 whatever the input; this module never
//! guesses: every conversion is given its matrix and range.

use super::Primaries;
use super::transfer;

/// The Y'CbCr matrix (luma coefficients K_R, K_B).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum YuvMatrix {
    /// BT.601 (SMPTE 170M / BT.470BG): K_R 0.299, K_B 0.114.
    Bt601,
    /// BT.709: K_R 0.2126, K_B 0.0722.
    Bt709,
    /// BT.2020 non-constant luminance: K_R 0.2627, K_B 0.0593.
    Bt2020Ncl,
}

impl YuvMatrix {
    /// (K_R, K_B).
    pub fn coefficients(self) -> (f64, f64) {
        match self {
            YuvMatrix::Bt601 => (0.299, 0.114),
            YuvMatrix::Bt709 => (0.2126, 0.0722),
            YuvMatrix::Bt2020Ncl => (0.2627, 0.0593),
        }
    }

    /// R'G'B' → (Y', Cb, Cr) with Y' ∈ [0, 1], Cb, Cr ∈ [−0.5, 0.5].
    #[inline]
    pub fn from_rgb(self, rgb: [f64; 3]) -> [f64; 3] {
        let (kr, kb) = self.coefficients();
        let kg = 1.0 - kr - kb;
        let y = kr * rgb[0] + kg * rgb[1] + kb * rgb[2];
        [
            y,
            (rgb[2] - y) / (2.0 * (1.0 - kb)),
            (rgb[0] - y) / (2.0 * (1.0 - kr)),
        ]
    }

    /// (Y', Cb, Cr) → R'G'B'.
    #[inline]
    pub fn to_rgb(self, ycc: [f64; 3]) -> [f64; 3] {
        let (kr, kb) = self.coefficients();
        let kg = 1.0 - kr - kb;
        let r = ycc[0] + 2.0 * (1.0 - kr) * ycc[2];
        let b = ycc[0] + 2.0 * (1.0 - kb) * ycc[1];
        let g = (ycc[0] - kr * r - kb * b) / kg;
        [r, g, b]
    }
}

/// Integer code range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum YuvRange {
    /// "TV"/"MPEG" range: Y' 16–235, C 16–240 (scaled by 2^(bits−8)).
    Limited,
    /// "PC"/"JPEG" range: 0 … 2^bits − 1.
    Full,
}

impl YuvRange {
    /// Code values → normalised (Y' ∈ [0, 1], C ∈ [−0.5, 0.5]); not clipped.
    #[inline]
    pub fn normalise(self, code: [f64; 3], bits: u32) -> [f64; 3] {
        let s = (1u32 << (bits - 8)) as f64;
        match self {
            YuvRange::Limited => [
                (code[0] - 16.0 * s) / (219.0 * s),
                (code[1] - 128.0 * s) / (224.0 * s),
                (code[2] - 128.0 * s) / (224.0 * s),
            ],
            YuvRange::Full => {
                let max = ((1u32 << bits) - 1) as f64;
                let mid = (1u32 << (bits - 1)) as f64;
                [code[0] / max, (code[1] - mid) / max, (code[2] - mid) / max]
            }
        }
    }

    /// Normalised → code values (rounded, clipped to the code range).
    #[inline]
    pub fn quantise(self, ycc: [f64; 3], bits: u32) -> [u16; 3] {
        let s = (1u32 << (bits - 8)) as f64;
        let max = ((1u32 << bits) - 1) as f64;
        let q = |v: f64| {
            let v = if v.is_finite() { v } else { 0.0 };
            (v + 0.5).floor().clamp(0.0, max) as u16
        };
        match self {
            YuvRange::Limited => [
                q(16.0 * s + 219.0 * s * ycc[0]),
                q(128.0 * s + 224.0 * s * ycc[1]),
                q(128.0 * s + 224.0 * s * ycc[2]),
            ],
            YuvRange::Full => {
                let mid = (1u32 << (bits - 1)) as f64;
                [
                    q(max * ycc[0]),
                    q(mid + max * ycc[1]),
                    q(mid + max * ycc[2]),
                ]
            }
        }
    }
}

/// The transfer function of a signal, with what it needs to give absolute light.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind", deny_unknown_fields)]
pub enum Transfer {
    /// SMPTE ST 2084: absolute, 10 000 cd/m² full scale.
    Pq,
    /// ARIB STD-B67 / BT.2100 HLG, displayed on a display of nominal peak
    /// `peak` cd/m² through the BT.2100 OOTF.
    Hlg { peak: f64 },
    /// SDR (BT.709/BT.1886 γ 2.4 display), `white` cd/m² for code white.
    Bt1886 { white: f64 },
    /// sRGB EOTF, `white` cd/m² for code white.
    Srgb { white: f64 },
    /// Linear light, `white` cd/m² per unit.
    Linear { white: f64 },
}

impl Transfer {
    /// Default nominal peak of an HLG display, cd/m² (BT.2100 reference).
    pub const HLG_DEFAULT_PEAK: f64 = 1000.0;
    /// Default white of SDR video, cd/m² (BT.2408 reference for SDR in HDR is 203;
    /// a BT.709 reference display is 100).
    pub const SDR_DEFAULT_WHITE: f64 = 100.0;

    /// Non-linear R'G'B' → linear light in cd/m² (per channel except HLG,
    /// whose OOTF depends on the pixel's luminance in BT.2020).
    #[inline]
    pub fn decode(self, rgb: [f64; 3]) -> [f64; 3] {
        match self {
            Transfer::Pq => rgb.map(transfer::pq_decode),
            Transfer::Hlg { peak } => transfer::hlg_ootf(
                rgb.map(|v| transfer::hlg_inverse_oetf(v.clamp(0.0, 1.0))),
                peak,
            ),
            Transfer::Bt1886 { white } => {
                rgb.map(|v| white * transfer::bt1886_decode(v.clamp(0.0, 1.0)))
            }
            Transfer::Srgb { white } => {
                rgb.map(|v| white * transfer::srgb_decode(v.clamp(0.0, 1.0)))
            }
            Transfer::Linear { white } => rgb.map(|v| white * v.max(0.0)),
        }
    }

    /// Linear light in cd/m² → non-linear R'G'B' (the inverse of [`decode`](Self::decode)).
    #[inline]
    pub fn encode(self, lin: [f64; 3]) -> [f64; 3] {
        match self {
            Transfer::Pq => lin.map(transfer::pq_encode),
            Transfer::Hlg { peak } => {
                transfer::hlg_inverse_ootf(lin.map(|v| v.max(0.0)), peak).map(transfer::hlg_oetf)
            }
            Transfer::Bt1886 { white } => {
                lin.map(|v| transfer::bt1886_encode((v / white).clamp(0.0, 1.0)))
            }
            Transfer::Srgb { white } => {
                lin.map(|v| transfer::srgb_encode((v / white).clamp(0.0, 1.0)))
            }
            Transfer::Linear { white } => lin.map(|v| v / white),
        }
    }
}

/// Everything needed to turn integer Y'CbCr into absolute linear RGB.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signal {
    pub matrix: YuvMatrix,
    pub range: YuvRange,
    pub transfer: Transfer,
    pub primaries: Primaries,
    /// Bits per sample (8–16).
    pub bits: u32,
}

impl Signal {
    /// Integer Y'CbCr → linear RGB in `primaries`, absolute cd/m² (the reference decode).
    #[inline]
    pub fn decode(&self, code: [u16; 3]) -> [f64; 3] {
        let ycc = self.range.normalise(code.map(f64::from), self.bits);
        self.transfer.decode(self.matrix.to_rgb(ycc))
    }

    /// Linear RGB (cd/m²) → integer Y'CbCr (the reference encode).
    #[inline]
    pub fn encode(&self, lin: [f64; 3]) -> [u16; 3] {
        let rgb = self.transfer.encode(lin).map(|v| v.clamp(0.0, 1.0));
        self.range.quantise(self.matrix.from_rgb(rgb), self.bits)
    }
}

/// Encoded R'G'B' (full-range 16-bit codes, already through the transfer
/// function) → planar Y'CbCr; see [`rgb_to_planes`].
pub fn rgb16_to_planes(
    rgb: &[[u16; 3]],
    width: usize,
    height: usize,
    matrix: YuvMatrix,
    range: YuvRange,
    bits: u32,
    shifts: (u32, u32),
) -> (Vec<u16>, Vec<u16>, Vec<u16>) {
    rgb_to_planes(width, height, matrix, range, bits, shifts, |i| {
        rgb[i].map(|v| v as f64 / 65535.0)
    })
}

/// Lowers luma where the picture's own chroma (each chroma sample over its
/// whole subsampling block, as [`rgb_to_planes`] averaged it) would decode a
/// channel above the signal `e_max`: with `R′ = Y′ + dR(Cb, Cr)` (and G′, B′
/// alike, linear in Y′), luma is capped at `e_max − max(dR, dG, dB)`.
///
/// Averaged chroma under a pixel at the peak whose neighbours are saturated
/// (a highlight's edge) would otherwise reconstruct channels above the
/// display's peak: by 30% of light for PQ near 1000 cd/m², where a signal
/// step of 0.035 is that much. This is the simplest form of luma adjustment
/// (Ström et al., "Luma adjustment for high dynamic range video", 2016):
/// only downwards and only where a channel overshoots; other pixels keep
/// their code. Returns how many luma samples were lowered.
#[allow(clippy::too_many_arguments)]
pub fn limit_luma(
    y: &mut [u16],
    u: &[u16],
    v: &[u16],
    width: usize,
    height: usize,
    matrix: YuvMatrix,
    range: YuvRange,
    bits: u32,
    (sx, sy): (u32, u32),
    e_max: f64,
) -> u64 {
    let cw = width.div_ceil(1 << sx);
    let s = (1u32 << (bits - 8)) as f64;
    let max_code = ((1u32 << bits) - 1) as f64;
    let mut lowered = 0;
    for yy in 0..height {
        for xx in 0..width {
            let c = (yy >> sy) * cw + (xx >> sx);
            let i = yy * width + xx;
            let ycc = range.normalise([y[i] as f64, u[c] as f64, v[c] as f64], bits);
            let d = matrix.to_rgb([0.0, ycc[1], ycc[2]]);
            let y_max = e_max - d[0].max(d[1]).max(d[2]);
            if ycc[0] <= y_max {
                continue;
            }
            let code = match range {
                YuvRange::Limited => (16.0 * s + 219.0 * s * y_max).floor().max(16.0 * s),
                YuvRange::Full => (max_code * y_max).floor().max(0.0),
            };
            let code = code.min(max_code) as u16;
            if code < y[i] {
                y[i] = code;
                lowered += 1;
            }
        }
    }
    lowered
}

/// Encoded R'G'B' in [0, 1] (pixel `i` of a `width × height` picture, row
/// major; non-finite → 0, clamped) → planar Y'CbCr of `bits` bits with
/// `matrix`, `range` and chroma subsampling `(sx, sy)` shifts.
///
/// Luma comes from each pixel's own R'G'B'. Chroma is the mean Cb, Cr of the
/// pixels of its subsampling block inside the picture (Cb, Cr are linear in
/// R'G'B', so this is also the chroma of the mean R'G'B'), so the result
/// never depends on how a frame is split. Returns the (Y, Cb, Cr) planes,
/// tightly packed.
pub fn rgb_to_planes(
    width: usize,
    height: usize,
    matrix: YuvMatrix,
    range: YuvRange,
    bits: u32,
    (sx, sy): (u32, u32),
    rgb: impl Fn(usize) -> [f64; 3],
) -> (Vec<u16>, Vec<u16>, Vec<u16>) {
    let clean = |c: [f64; 3]| {
        c.map(|v| {
            if v.is_finite() {
                v.clamp(0.0, 1.0)
            } else {
                0.0
            }
        })
    };
    let mut y = vec![0u16; width * height];
    let (bw, bh) = (1usize << sx, 1usize << sy);
    let (cw, ch) = (width.div_ceil(bw), height.div_ceil(bh));
    let mut u = Vec::with_capacity(cw * ch);
    let mut v = Vec::with_capacity(cw * ch);
    for cy in 0..ch {
        for cx in 0..cw {
            let (mut cb, mut cr, mut n) = (0.0, 0.0, 0.0);
            for yy in cy * bh..((cy + 1) * bh).min(height) {
                for xx in cx * bw..((cx + 1) * bw).min(width) {
                    let i = yy * width + xx;
                    let ycc = matrix.from_rgb(clean(rgb(i)));
                    y[i] = range.quantise(ycc, bits)[0];
                    cb += ycc[1];
                    cr += ycc[2];
                    n += 1.0;
                }
            }
            let q = range.quantise([0.0, cb / n, cr / n], bits);
            u.push(q[1]);
            v.push(q[2]);
        }
    }
    (y, u, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrices_round_trip_and_white_is_achromatic() {
        for m in [YuvMatrix::Bt601, YuvMatrix::Bt709, YuvMatrix::Bt2020Ncl] {
            let w = m.from_rgb([1.0, 1.0, 1.0]);
            assert!((w[0] - 1.0).abs() < 1e-15 && w[1].abs() < 1e-15 && w[2].abs() < 1e-15);
            for rgb in [[0.2, 0.5, 0.9], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]] {
                let back = m.to_rgb(m.from_rgb(rgb));
                for k in 0..3 {
                    assert!((back[k] - rgb[k]).abs() < 1e-14);
                }
            }
            // Primaries reach the chroma extremes ±0.5.
            assert!((m.from_rgb([0.0, 0.0, 1.0])[1] - 0.5).abs() < 1e-15);
            assert!((m.from_rgb([1.0, 0.0, 0.0])[2] - 0.5).abs() < 1e-15);
        }
    }

    #[test]
    fn ranges() {
        // 10-bit limited: black 64, white 940, chroma mid 512, extremes 64/960.
        let q = YuvRange::Limited.quantise([1.0, 0.5, -0.5], 10);
        assert_eq!(q, [940, 960, 64]);
        assert_eq!(
            YuvRange::Limited.quantise([0.0, 0.0, 0.0], 10),
            [64, 512, 512]
        );
        assert_eq!(YuvRange::Full.quantise([1.0, 0.0, 0.0], 8), [255, 128, 128]);
        let n = YuvRange::Limited.normalise([940.0, 512.0, 512.0], 10);
        assert_eq!(n, [1.0, 0.0, 0.0]);
    }

    #[test]
    fn signal_round_trip_pq() {
        let s = Signal {
            matrix: YuvMatrix::Bt2020Ncl,
            range: YuvRange::Limited,
            transfer: Transfer::Pq,
            primaries: Primaries::BT2020,
            bits: 10,
        };
        for lin in [
            [100.0, 100.0, 100.0],
            [1000.0, 200.0, 50.0],
            [0.5, 0.4, 0.3],
        ] {
            let back = s.decode(s.encode(lin));
            for k in 0..3 {
                // One 10-bit PQ step is ≈ 1% of luminance near 100 cd/m²; chroma
                // quantisation spreads it across channels.
                assert!(
                    (back[k] - lin[k]).abs() / lin[k] < 0.03,
                    "{lin:?} → {back:?}"
                );
            }
        }
    }

    /// A white pixel at the top of the signal next to a saturated red one:
    /// their shared chroma lifts the white pixel's R′ above e_max; the luma
    /// limit brings every channel back under it and leaves the rest alone.
    #[test]
    fn limit_luma_caps_every_channel() {
        let (w, h) = (2, 2);
        let e_max = 0.75;
        let px = [
            [0.75, 0.75, 0.75],
            [0.75, 0.0, 0.0],
            [0.3, 0.3, 0.3],
            [0.3, 0.3, 0.3],
        ];
        for range in [YuvRange::Limited, YuvRange::Full] {
            let m = YuvMatrix::Bt2020Ncl;
            let (mut y, u, v) = rgb_to_planes(w, h, m, range, 10, (1, 1), |i| px[i]);
            let before = y.clone();
            let decode = |y: &[u16], i: usize| {
                m.to_rgb(range.normalise([y[i] as f64, u[0] as f64, v[0] as f64], 10))
            };
            assert!(decode(&y, 0)[0] > e_max + 0.01, "{:?}", decode(&y, 0));
            let n = limit_luma(&mut y, &u, &v, w, h, m, range, 10, (1, 1), e_max);
            assert!(n >= 1);
            for i in 0..4 {
                let c = decode(&y, i);
                assert!(c.iter().all(|ch| *ch <= e_max + 1e-12), "{i}: {c:?}");
            }
            // The dark pixels were not touched.
            assert_eq!(&y[2..], &before[2..]);
        }
    }
}

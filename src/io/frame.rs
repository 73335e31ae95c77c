//! The decoded frame and its exact presentation time.

use crate::colour::ycbcr::Signal;
use crate::colour::{Mat3, Primaries, matrix::IDENTITY};
use crate::units::Seconds;

/// Seconds per tick as an exact fraction `num/den` (both > 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TimeBase {
    pub num: i64,
    pub den: i64,
}

impl TimeBase {
    /// Nanoseconds, for timestamps read as decimal text.
    pub const NANOS: TimeBase = TimeBase {
        num: 1,
        den: 1_000_000_000,
    };

    /// A time base; `None` unless both parts are > 0.
    pub fn new(num: i64, den: i64) -> Option<Self> {
        (num > 0 && den > 0).then_some(TimeBase { num, den })
    }

    /// The time base of a constant frame rate `fps_num/fps_den` frames per second.
    pub fn from_fps(fps_num: i64, fps_den: i64) -> Option<Self> {
        Self::new(fps_den, fps_num)
    }
}

/// A presentation timestamp: `ticks · num/den` seconds, exact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Timestamp {
    pub ticks: i64,
    pub base: TimeBase,
}

impl Timestamp {
    pub fn new(ticks: i64, base: TimeBase) -> Self {
        Timestamp { ticks, base }
    }

    /// The time in seconds (rounded once, from the exact fraction).
    pub fn seconds(&self) -> f64 {
        ratio_to_f64(
            self.ticks as i128 * self.base.num as i128,
            self.base.den as i128,
        )
    }

    /// `self − earlier` in seconds, computed exactly as a fraction and rounded
    /// once (so equal timestamps give exactly 0, whatever their bases).
    pub fn since(&self, earlier: &Timestamp) -> Seconds {
        let (a, b) = (self, earlier);
        // a.ticks·a.num/a.den − b.ticks·b.num/b.den over a common denominator.
        let num = a.ticks as i128 * a.base.num as i128 * b.base.den as i128
            - b.ticks as i128 * b.base.num as i128 * a.base.den as i128;
        let den = a.base.den as i128 * b.base.den as i128;
        Seconds(ratio_to_f64(num, den))
    }

    /// The same instant in another time base, if it is exactly representable.
    pub fn rescale_exact(&self, to: TimeBase) -> Option<Timestamp> {
        let num = self.ticks as i128 * self.base.num as i128 * to.den as i128;
        let den = self.base.den as i128 * to.num as i128;
        (num % den == 0)
            .then(|| i64::try_from(num / den).ok())
            .flatten()
            .map(|t| Timestamp::new(t, to))
    }

    /// Exact ordering across time bases.
    pub fn cmp_exact(&self, other: &Timestamp) -> std::cmp::Ordering {
        let l = self.ticks as i128 * self.base.num as i128 * other.base.den as i128;
        let r = other.ticks as i128 * other.base.num as i128 * self.base.den as i128;
        l.cmp(&r)
    }
}

/// `num/den` as the nearest f64 where both fit in 2⁵³, else by division.
fn ratio_to_f64(num: i128, den: i128) -> f64 {
    let g = gcd(num.unsigned_abs(), den.unsigned_abs()).max(1) as i128;
    let (n, d) = (num / g, den / g);
    n as f64 / d as f64
}

fn gcd(mut a: u128, mut b: u128) -> u128 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// What the pixel values of a decoded frame are. Values are linear and in
/// absolute cd/m² (luminance of the Y component) in every case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PixelSpace {
    /// CIE 1931 XYZ, Y in cd/m².
    Xyz,
    /// Linear RGB in the given primaries; RGB (1, 1, 1) has Y = 1 cd/m².
    LinearRgb(Primaries),
}

impl PixelSpace {
    /// The matrix from these pixel values to XYZ.
    pub fn to_xyz(&self) -> Mat3 {
        match self {
            PixelSpace::Xyz => IDENTITY,
            PixelSpace::LinearRgb(p) => p.rgb_to_xyz(),
        }
    }
}

/// Chroma subsampling of planar Y'CbCr.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Chroma {
    /// 4:2:0: chroma halved in both directions.
    Cs420,
    /// 4:2:2: chroma halved horizontally.
    Cs422,
    /// 4:4:4: no subsampling.
    Cs444,
}

impl Chroma {
    /// (horizontal, vertical) subsampling shifts.
    pub fn shifts(self) -> (u32, u32) {
        match self {
            Chroma::Cs420 => (1, 1),
            Chroma::Cs422 => (1, 0),
            Chroma::Cs444 => (0, 0),
        }
    }

    /// Size of a chroma plane for a `width × height` picture (rounded up).
    pub fn plane_size(self, width: usize, height: usize) -> (usize, usize) {
        let (sx, sy) = self.shifts();
        (width.div_ceil(1 << sx), height.div_ceil(1 << sy))
    }
}

/// Planar Y'CbCr samples as a video decoder delivers them, tightly packed
/// (no stride padding), one `u16` per sample whatever the bit depth.
#[derive(Clone, Debug, PartialEq)]
pub struct YuvPlanes {
    pub signal: Signal,
    pub chroma: Chroma,
    pub width: usize,
    pub height: usize,
    /// `width · height` luma samples.
    pub y: Vec<u16>,
    /// Cb and Cr planes, `Chroma::plane_size` each.
    pub u: Vec<u16>,
    pub v: Vec<u16>,
}

impl YuvPlanes {
    /// The code values of pixel (x, y), chroma by nearest neighbour (each
    /// chroma sample covers its whole subsampling block).
    #[inline]
    pub fn sample(&self, x: usize, y: usize) -> [u16; 3] {
        let (sx, sy) = self.chroma.shifts();
        let (cw, _) = self.chroma.plane_size(self.width, self.height);
        let ci = (y >> sy) * cw + (x >> sx);
        [self.y[y * self.width + x], self.u[ci], self.v[ci]]
    }

    /// The picture as 8-bit display code values for looking at: Y'CbCr →
    /// R'G'B' with the signal's matrix and range, no transfer (the codes are
    /// already display-encoded), row-major.
    pub fn to_display_rgb8(&self) -> Vec<[u8; 3]> {
        let mut out = Vec::with_capacity(self.width * self.height);
        for y in 0..self.height {
            for x in 0..self.width {
                let ycc = self
                    .signal
                    .range
                    .normalise(self.sample(x, y).map(f64::from), self.signal.bits);
                out.push(
                    self.signal
                        .matrix
                        .to_rgb(ycc)
                        .map(|v| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8),
                );
            }
        }
        out
    }

    /// The reference decode of the whole picture to linear RGB (absolute
    /// cd/m², in the signal's primaries), row-major.
    pub fn to_linear(&self) -> Vec<[f32; 3]> {
        let mut out = Vec::with_capacity(self.width * self.height);
        for y in 0..self.height {
            for x in 0..self.width {
                out.push(self.signal.decode(self.sample(x, y)).map(|v| v as f32));
            }
        }
        out
    }
}

/// The pixels of a decoded frame.
#[derive(Clone, Debug, PartialEq)]
pub enum FramePixels {
    /// Linear light in absolute cd/m², row-major.
    Linear {
        space: PixelSpace,
        data: Vec<[f32; 3]>,
    },
    /// Video samples as decoded, with the signal that turns them into light.
    Yuv(YuvPlanes),
}

/// One decoded frame: its pixels and its exact presentation time.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Index in decode order, from 0.
    pub index: u64,
    /// Presentation time, exact, from the source (never invented from an
    /// assumed frame rate when the source has timestamps).
    pub pts: Timestamp,
    pub width: usize,
    pub height: usize,
    pub pixels: FramePixels,
    /// The scene white for chromatic adaptation (S19), if the source says.
    pub white: Option<crate::colour::Xy>,
}

impl Frame {
    /// The frame as linear light: its own buffer, or the reference decode of
    /// its Y'CbCr samples. Returns the space and the pixels.
    pub fn linear(&self) -> (PixelSpace, std::borrow::Cow<'_, [[f32; 3]]>) {
        match &self.pixels {
            FramePixels::Linear { space, data } => (*space, std::borrow::Cow::Borrowed(data)),
            FramePixels::Yuv(p) => (
                PixelSpace::LinearRgb(p.signal.primaries),
                std::borrow::Cow::Owned(p.to_linear()),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_differences_across_bases() {
        let ntsc = TimeBase::from_fps(24000, 1001).unwrap();
        let t1 = Timestamp::new(1, ntsc);
        let t0 = Timestamp::new(0, ntsc);
        assert_eq!(t1.since(&t0).get(), 1001.0 / 24000.0);
        let ms = TimeBase::new(1, 1000).unwrap();
        let a = Timestamp::new(500, ms);
        let b = Timestamp::new(15360 / 2, TimeBase::new(1, 15360).unwrap());
        assert_eq!(a.since(&b).get(), 0.0);
        assert_eq!(a.cmp_exact(&b), std::cmp::Ordering::Equal);
        assert_eq!(
            a.rescale_exact(TimeBase::new(1, 90000).unwrap())
                .unwrap()
                .ticks,
            45000
        );
        assert!(t1.rescale_exact(ms).is_none());
        assert!(TimeBase::new(0, 1).is_none() && TimeBase::new(1, -5).is_none());
    }
}

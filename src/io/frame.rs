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
        // a.ticks·a.num/a.den − b.ticks·b.num/b.den over a common denominator
        // (the triple products fit in i128 unless both bases are huge; then
        // each side is rounded on its own).
        let exact = (|| {
            let l = (a.ticks as i128 * a.base.num as i128).checked_mul(b.base.den as i128)?;
            let r = (b.ticks as i128 * b.base.num as i128).checked_mul(a.base.den as i128)?;
            Some((l.checked_sub(r)?, a.base.den as i128 * b.base.den as i128))
        })();
        match exact {
            Some((num, den)) => Seconds(ratio_to_f64(num, den)),
            None => Seconds(a.seconds() - b.seconds()),
        }
    }

    /// The same instant in another time base, if it is exactly representable.
    pub fn rescale_exact(&self, to: TimeBase) -> Option<Timestamp> {
        let num = (self.ticks as i128 * self.base.num as i128).checked_mul(to.den as i128)?;
        let den = self.base.den as i128 * to.num as i128;
        (num % den == 0)
            .then(|| i64::try_from(num / den).ok())
            .flatten()
            .map(|t| Timestamp::new(t, to))
    }

    /// Exact ordering across time bases.
    pub fn cmp_exact(&self, other: &Timestamp) -> std::cmp::Ordering {
        cmp_fractions(
            self.ticks as i128 * self.base.num as i128,
            self.base.den as i128,
            other.ticks as i128 * other.base.num as i128,
            other.base.den as i128,
        )
    }
}

/// `a/b` against `c/d` (`b`, `d` > 0), exactly, without overflow: by cross
/// products when they fit, else by the continued-fraction expansion.
fn cmp_fractions(a: i128, b: i128, c: i128, d: i128) -> std::cmp::Ordering {
    use std::cmp::Ordering;
    if let (Some(l), Some(r)) = (a.checked_mul(d), c.checked_mul(b)) {
        return l.cmp(&r);
    }
    // Integer parts first (floor division), then the reciprocals of the
    // fractional parts, in reverse order.
    let (qa, ra) = (a.div_euclid(b), a.rem_euclid(b));
    let (qc, rc) = (c.div_euclid(d), c.rem_euclid(d));
    if qa != qc {
        return qa.cmp(&qc);
    }
    match (ra == 0, rc == 0) {
        (true, true) => Ordering::Equal,
        (true, false) => Ordering::Less,
        (false, true) => Ordering::Greater,
        // ra/b vs rc/d ⇔ d/rc vs b/ra.
        (false, false) => cmp_fractions(d, rc, b, ra),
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
/// (no stride padding), one `u16` per sample whatever the bit depth; read
/// in place from the decoder's picture where its layout allows
/// ([`super::Plane`]).
#[derive(Clone, Debug, PartialEq)]
pub struct YuvPlanes {
    pub signal: Signal,
    pub chroma: Chroma,
    pub width: usize,
    pub height: usize,
    /// `width · height` luma samples.
    pub y: super::Plane,
    /// Cb and Cr planes, `Chroma::plane_size` each.
    pub u: super::Plane,
    pub v: super::Plane,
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

/// 8-bit planar Y'CbCr, one byte a sample, tightly packed: what the fused
/// passes write for an 8-bit video sink (`kernel::yuv`, `kernel::yuv420`).
/// Half the bytes of [`YuvPlanes`]' `u16` samples, and the sink copies its
/// rows as they are, where `u16` samples are narrowed one by one.
#[derive(Clone, Debug, PartialEq)]
pub struct YuvPlanes8 {
    /// The signal the codes are in (`bits` = 8).
    pub signal: Signal,
    pub chroma: Chroma,
    pub width: usize,
    pub height: usize,
    /// `width · height` luma samples.
    pub y: Vec<u8>,
    /// Cb and Cr planes, `Chroma::plane_size` each.
    pub u: Vec<u8>,
    pub v: Vec<u8>,
}

impl YuvPlanes8 {
    /// The same codes as [`YuvPlanes`] (a `u16` a sample), for comparisons
    /// and for consumers of the general type.
    pub fn widen(&self) -> YuvPlanes {
        let wide =
            |p: &[u8]| -> super::Plane { p.iter().map(|&c| c as u16).collect::<Vec<_>>().into() };
        YuvPlanes {
            signal: self.signal,
            chroma: self.chroma,
            width: self.width,
            height: self.height,
            y: wide(&self.y),
            u: wide(&self.u),
            v: wide(&self.v),
        }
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

    const MPEG: TimeBase = TimeBase {
        num: 1,
        den: 90_000,
    };

    #[test]
    fn a_day_at_1_over_90000_stays_frame_exact() {
        // 30000/1001 fps: 3003 ticks a frame; 24 h is 2 589 408 frames.
        let frames = 24 * 3600 * 30_000 / 1001;
        let rate = TimeBase::from_fps(30_000, 1001).unwrap();
        let interval = 1001.0 / 30_000.0;
        for k in (0..frames).step_by(9973).chain(frames - 3..frames) {
            let t = Timestamp::new(k * 3003, MPEG);
            let next = Timestamp::new((k + 1) * 3003, MPEG);
            assert_eq!(next.since(&t).0, interval, "frame {k}");
            assert_eq!(t.rescale_exact(rate), Some(Timestamp::new(k, rate)));
            assert!(t.cmp_exact(&next).is_lt());
            assert!(t.cmp_exact(&Timestamp::new(k, rate)).is_eq());
            // One rounding of the exact value.
            assert_eq!(t.seconds(), (k * 3003) as f64 / 90_000.0);
        }
        let end = Timestamp::new(frames * 3003, MPEG);
        assert!((end.seconds() - 86_400.0).abs() < interval);
    }

    #[test]
    fn ticks_near_the_limits_of_i64_neither_overflow_nor_panic() {
        let half = i64::MAX / 2;
        let t = Timestamp::new(half, MPEG);
        let u = Timestamp::new(half + 1, MPEG);
        assert_eq!(u.since(&t).0, 1.0 / 90_000.0);
        assert!(t.cmp_exact(&u).is_lt() && u.cmp_exact(&t).is_gt());
        assert!((t.seconds() - half as f64 / 90_000.0).abs() <= t.seconds() * f64::EPSILON);
        // ×2 fits (i64::MAX − 1), ×3 does not: None, not a wrapped value.
        let fine = TimeBase {
            num: 1,
            den: 180_000,
        };
        assert_eq!(t.rescale_exact(fine), Some(Timestamp::new(2 * half, fine)));
        assert_eq!(
            t.rescale_exact(TimeBase {
                num: 1,
                den: 270_000
            }),
            None
        );
        assert_eq!(
            Timestamp::new(i64::MIN, MPEG).rescale_exact(fine),
            None,
            "below i64::MIN"
        );
        // Huge time bases: the cross products exceed i128.
        let big = TimeBase {
            num: i64::MAX,
            den: i64::MAX - 1,
        };
        let other = TimeBase {
            num: i64::MAX - 2,
            den: i64::MAX - 3,
        };
        let (a, b) = (
            Timestamp::new(i64::MAX, big),
            Timestamp::new(i64::MAX, other),
        );
        // (M/(M−1)) vs ((M−2)/(M−3)): the second is larger.
        assert!(a.cmp_exact(&b).is_lt() && b.cmp_exact(&a).is_gt());
        assert!(a.cmp_exact(&a).is_eq());
        assert!(Timestamp::new(-i64::MAX, big).cmp_exact(&b).is_lt());
        assert!(b.since(&a).0.is_finite());
        assert_eq!(a.rescale_exact(other), None);
        // Equal instants in different huge bases compare equal.
        let c = Timestamp::new(
            2,
            TimeBase {
                num: i64::MAX,
                den: 3,
            },
        );
        let e = Timestamp::new(
            4,
            TimeBase {
                num: i64::MAX,
                den: 6,
            },
        );
        assert!(c.cmp_exact(&e).is_eq());
        assert_eq!(c.since(&e).0, 0.0);
    }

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

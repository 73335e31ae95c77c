//! The picture sent to the encoder: a frame's planes (16-bit, 8-bit, or
//! encoded RGB converted here) checked against the sink's signal and
//! written into an `AVFrame`, reused from the last frame when the encoder
//! let go of it; and the light level measured on the way.

use super::*;

impl VideoSink {
    /// The frame's pixels as an `AVFrame` of the encoder's format, and its
    /// light level (largest, average of the pixels' largest channel) when measured.
    pub(super) fn picture(
        &mut self,
        f: &OutputFrame,
    ) -> Result<(frame::Video, Option<(f64, f64)>), IoError> {
        let (w, h) = (self.width, self.height);
        let spare = self.spare.take();
        let err = |reason: String| self.encode_err(Some(f.index), reason);
        if f.width != w || f.height != h {
            return Err(err(format!(
                "frame is {}×{}, the video {w}×{h}",
                f.width, f.height
            )));
        }
        let planes = match &f.pixels {
            OutputPixels::Yuv(p) => {
                self.check_planes(p).map_err(&err)?;
                std::borrow::Cow::Borrowed(p)
            }
            OutputPixels::Yuv8(p) => return self.picture8(p, spare).map_err(err),
            OutputPixels::Rgb8(rgb) => {
                if rgb.len() != w * h {
                    return Err(err(format!("{} pixels, {} expected", rgb.len(), w * h)));
                }
                std::borrow::Cow::Owned(rgb_to_planes(self.signal, self.chroma(), w, h, |i| {
                    rgb[i].map(|v| v as f64 / 255.0)
                }))
            }
            OutputPixels::Rgb16(rgb) => {
                if rgb.len() != w * h {
                    return Err(err(format!("{} pixels, {} expected", rgb.len(), w * h)));
                }
                std::borrow::Cow::Owned(rgb_to_planes(self.signal, self.chroma(), w, h, |i| {
                    rgb[i].map(|v| v as f64 / 65535.0)
                }))
            }
            OutputPixels::Linear(_) => {
                return Err(err("the video sink takes Y'CbCr planes or encoded RGB (Rgb8/Rgb16), not linear light".into()));
            }
        };
        let chroma = self.chroma();
        let mut pic = self.new_picture(spare).map_err(&err)?;
        let two = self.opts.bits > 8;
        let (cw, ch) = chroma.plane_size(w, h);
        let max = ((1u32 << self.opts.bits) - 1) as u16;
        pixels::write_plane(&mut pic, 0, &planes.y, w, h, two, max).map_err(&err)?;
        pixels::write_plane(&mut pic, 1, &planes.u, cw, ch, two, max).map_err(&err)?;
        pixels::write_plane(&mut pic, 2, &planes.v, cw, ch, two, max).map_err(&err)?;
        self.tag(&mut pic);
        let light = self.opts.measure_light_level.then(|| light_level(&planes));
        Ok((pic, light))
    }

    /// [`Self::picture`] of 8-bit planes: their rows copied as they are.
    fn picture8(
        &self,
        p: &YuvPlanes8,
        spare: Option<frame::Video>,
    ) -> Result<(frame::Video, Option<(f64, f64)>), String> {
        let sizes = [p.y.len(), p.u.len(), p.v.len()];
        self.check_layout(&p.signal, p.chroma, p.width, p.height, sizes)?;
        let (w, h) = (self.width, self.height);
        let mut pic = self.new_picture(spare)?;
        let (cw, ch) = self.chroma().plane_size(w, h);
        pixels::copy_plane8(&mut pic, 0, &p.y, w, h)?;
        pixels::copy_plane8(&mut pic, 1, &p.u, cw, ch)?;
        pixels::copy_plane8(&mut pic, 2, &p.v, cw, ch)?;
        self.tag(&mut pic);
        // Measured on 16-bit planes (a sink that measures writes HDR, never
        // 8-bit planes; this keeps it right if one did).
        let light = self
            .opts
            .measure_light_level
            .then(|| light_level(&p.widen()));
        Ok((pic, light))
    }

    /// The picture the next frame is written into: `spare` when it can be
    /// reused ([`reusable`]), else a new one.
    fn new_picture(&self, spare: Option<frame::Video>) -> Result<frame::Video, String> {
        let fmt = planar_format(self.chroma(), self.opts.bits);
        let (w, h) = (self.width, self.height);
        let pic = spare
            .filter(|p| reusable(p, fmt, w, h))
            .unwrap_or_else(|| frame::Video::new(fmt, w as u32, h as u32));
        if pic.planes() < 3 {
            return Err("cannot allocate the picture".into());
        }
        Ok(pic)
    }

    /// The colour tags of the sink's signal on `pic`.
    fn tag(&self, pic: &mut frame::Video) {
        pic.set_color_primaries(self.opts.signal.primaries.to_ffmpeg());
        pic.set_color_transfer_characteristic(self.opts.signal.transfer.to_ffmpeg());
        pic.set_color_space(tags::matrix_to_ffmpeg(self.signal.matrix));
        pic.set_color_range(tags::range_to_ffmpeg(self.signal.range));
    }

    fn check_planes(&self, p: &YuvPlanes) -> Result<(), String> {
        let sizes = [p.y.len(), p.u.len(), p.v.len()];
        self.check_layout(&p.signal, p.chroma, p.width, p.height, sizes)
    }

    /// Planes of `s`, `chroma`, `width × height` and `sizes` samples (Y,
    /// Cb, Cr) are what this sink writes, with the signal it tags.
    fn check_layout(
        &self,
        s: &Signal,
        chroma: Chroma,
        width: usize,
        height: usize,
        sizes: [usize; 3],
    ) -> Result<(), String> {
        let want = &self.signal;
        if chroma != self.chroma() {
            return Err(format!(
                "planes are {:?}; the sink writes {:?}",
                chroma,
                self.chroma()
            ));
        }
        if width != self.width || height != self.height {
            return Err(format!(
                "planes are {}×{}, the video {}×{}",
                width, height, self.width, self.height
            ));
        }
        if s.bits != want.bits
            || s.matrix != want.matrix
            || s.range != want.range
            || TransferName::of(s.transfer) != TransferName::of(want.transfer)
            || !s.primaries.approx_eq(&want.primaries)
        {
            return Err(format!(
                "planes are {}-bit {} {:?} {} {}, the sink writes {}-bit {} {:?} {} {} (its tags would be wrong)",
                s.bits,
                tags::matrix_label(s.matrix),
                s.range,
                tags::transfer_label(s.transfer),
                PrimariesName::of(&s.primaries)
                    .map(|n| n.label())
                    .unwrap_or("custom primaries"),
                want.bits,
                tags::matrix_label(want.matrix),
                want.range,
                tags::transfer_label(want.transfer),
                self.opts.signal.primaries.label(),
            ));
        }
        let (cw, ch) = self.chroma().plane_size(width, height);
        if sizes != [width * height, cw * ch, cw * ch] {
            return Err("plane sizes do not match the picture size".into());
        }
        Ok(())
    }
}

/// Whether `p` can take the next frame's samples in place: a picture of
/// `fmt` and `w × h` whose buffers nobody else references any more (an
/// encoder that copies its input, as libx264 does, lets go of them in
/// `send_frame`; one that keeps a reference does not, and then the next
/// frame gets buffers of its own). Reusing them spares an allocation of
/// 3 MB a 1080p frame and the page faults of its first write.
fn reusable(p: &frame::Video, fmt: ffmpeg::format::Pixel, w: usize, h: usize) -> bool {
    // SAFETY: `p` wraps a valid AVFrame; `av_frame_is_writable` only reads
    // its buffers' reference counts.
    p.format() == fmt
        && p.width() as usize == w
        && p.height() as usize == h
        && unsafe { ffmpeg::ffi::av_frame_is_writable(p.as_ptr() as *mut _) } > 0
}

/// The light level of one frame of planes: (largest, average) over pixels of
/// the largest of R, G, B in cd/m² (CTA-861.3's definitions of MaxCLL and
/// FALL), with the signal's exact decode.
fn light_level(p: &YuvPlanes) -> (f64, f64) {
    let (sx, sy) = p.chroma.shifts();
    let (cw, _) = p.chroma.plane_size(p.width, p.height);
    let (mut max, mut sum) = (0.0f64, 0.0f64);
    for y in 0..p.height {
        for x in 0..p.width {
            let c = (y >> sy) * cw + (x >> sx);
            let rgb = p.signal.decode([p.y[y * p.width + x], p.u[c], p.v[c]]);
            let m = rgb[0].max(rgb[1]).max(rgb[2]).max(0.0);
            let m = if m.is_finite() { m } else { 0.0 };
            max = max.max(m);
            sum += m;
        }
    }
    (max, sum / (p.width * p.height).max(1) as f64)
}

/// Encoded R'G'B' in [0, 1] → 4:2:0 planes: the exact reference matrix per
/// pixel, chroma averaged over each 2×2 block, then quantised.
fn rgb_to_planes(
    signal: Signal,
    chroma: Chroma,
    w: usize,
    h: usize,
    rgb: impl Fn(usize) -> [f64; 3],
) -> YuvPlanes {
    let (y, u, v) = crate::colour::ycbcr::rgb_to_planes(
        w,
        h,
        signal.matrix,
        signal.range,
        signal.bits,
        chroma.shifts(),
        rgb,
    );
    YuvPlanes {
        signal,
        chroma,
        width: w,
        height: h,
        y: y.into(),
        u: u.into(),
        v: v.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::ycbcr::{YuvMatrix, YuvRange};

    #[test]
    fn rgb_conversion_uses_the_reference_matrix() {
        let signal = Signal {
            matrix: YuvMatrix::Bt709,
            range: YuvRange::Limited,
            transfer: crate::colour::ycbcr::Transfer::Bt1886 { white: 100.0 },
            primaries: crate::colour::Primaries::BT709,
            bits: 8,
        };
        // Left half white, right half pure red, 4×2.
        let px = |i: usize| {
            if i % 4 < 2 {
                [1.0, 1.0, 1.0]
            } else {
                [1.0, 0.0, 0.0]
            }
        };
        let p = rgb_to_planes(signal, Chroma::Cs420, 4, 2, px);
        assert_eq!(&p.y[..2], &[235, 235]);
        assert_eq!(p.u[0], 128);
        assert_eq!(p.v[0], 128);
        // BT.709 red: Y' 0.2126 → 16 + 219·0.2126 = 62.56 → 63; Cr +0.5 → 240.
        assert_eq!(p.y[2], 63);
        assert_eq!(p.v[1], 240);
        // Averaging a white and a red column gives the mean chroma.
        let mixed = rgb_to_planes(signal, Chroma::Cs420, 2, 2, |i| {
            if i % 2 == 0 {
                [1.0, 1.0, 1.0]
            } else {
                [1.0, 0.0, 0.0]
            }
        });
        assert_eq!(mixed.v[0], 184); // 128 + 224·0.25
    }

    /// A picture is written in place only while nobody else holds its
    /// buffers, and only for the size and format it was made for.
    #[test]
    fn a_picture_is_reused_only_when_nobody_else_holds_it() {
        init();
        let fmt = planar_format(Chroma::Cs420, 8);
        let p = frame::Video::new(fmt, 16, 8);
        assert!(reusable(&p, fmt, 16, 8));
        assert!(!reusable(&p, fmt, 16, 10), "another size");
        assert!(
            !reusable(&p, planar_format(Chroma::Cs420, 10), 16, 8),
            "another format"
        );
        // A second reference to the buffers (as an encoder that keeps its
        // input holds one) makes it read-only until it goes.
        // SAFETY: `p` is a valid frame; `av_frame_clone` returns a new one
        // referencing its buffers (checked non-null), owned by the wrapper.
        let held = unsafe { ffmpeg::ffi::av_frame_clone(p.as_ptr()) };
        assert!(!held.is_null());
        let held = unsafe { frame::Video::wrap(held) };
        assert!(!reusable(&p, fmt, 16, 8), "reused while referenced");
        drop(held);
        assert!(reusable(&p, fmt, 16, 8));
    }
}

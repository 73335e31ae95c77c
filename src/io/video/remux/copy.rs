//! The running copy of the kept streams, chapters and metadata.

use super::super::{dict, ffmpeg_path};
use super::plan::{StreamPlan, rescale_floor};
use crate::io::frame::TimeBase;
use ffmpeg_next as ffmpeg;
use ffmpeg_next::{Rational, ffi, format};
use std::path::PathBuf;

/// Stream tags that describe the input's encoding of the video (its bitrate,
/// length, encoder), not the re-encoded output.
fn stale_video_tag(key: &[u8]) -> bool {
    let k = String::from_utf8_lossy(key).to_ascii_uppercase();
    matches!(
        k.as_str(),
        "BPS" | "DURATION" | "NUMBER_OF_FRAMES" | "NUMBER_OF_BYTES" | "ENCODER" | "VENDOR_ID"
    ) || k.starts_with("_STATISTICS_")
}

/// Container tags the muxer writes itself.
fn muxer_tag(key: &[u8]) -> bool {
    let k = String::from_utf8_lossy(key).to_ascii_lowercase();
    matches!(
        k.as_str(),
        "encoder" | "major_brand" | "minor_version" | "compatible_brands"
    )
}

/// Where a copied input stream goes.
struct Route {
    out: usize,
    in_base: Rational,
    /// The plan's shift in this stream's time base (ticks, rounded down).
    shift: i64,
    /// Packets the muxer refused (counted, warned once).
    refused: u64,
}

/// The running copy of the kept streams (see the module docs).
pub struct Passthrough {
    input: format::context::Input,
    routes: Vec<Option<Route>>,
    /// The next kept packet, read but not yet due.
    pending: Option<ffmpeg::Packet>,
    /// The input is exhausted (or unreadable from here on).
    done: bool,
    path: PathBuf,
    /// Packets written.
    pub written: u64,
}

impl Passthrough {
    /// Opens the input again, adds the kept streams to `octx` after the
    /// video stream `video_out`, copies the chapters and metadata (container
    /// tags merged with `extra_tags`), and the video stream's own tags,
    /// flags and display matrix. Call before the header is written.
    pub fn open(
        plan: &StreamPlan,
        octx: &mut format::context::Output,
        video_out: usize,
        extra_tags: &[(String, String)],
    ) -> Result<Passthrough, String> {
        let input = format::input(ffmpeg_path(&plan.input).map_err(|e| e.to_string())?)
            .map_err(|e| format!("cannot reopen {}: {e}", plan.input.display()))?;
        let mut routes: Vec<Option<Route>> = (0..input.nb_streams()).map(|_| None).collect();
        let shift_in = |b: Rational| {
            TimeBase::new(b.numerator() as i64, b.denominator() as i64)
                .map(|tb| rescale_floor(plan.shift, tb))
                .unwrap_or(0)
        };
        // Container tags, then ours.
        // SAFETY: both contexts are open; their dictionaries are theirs.
        unsafe {
            let o = octx.as_mut_ptr();
            if plan.metadata {
                dict::copy((*input.as_ptr()).metadata, &mut (*o).metadata, |k| {
                    !muxer_tag(k)
                });
            }
            for (k, v) in extra_tags {
                dict::set(&mut (*o).metadata, k, v);
            }
        }

        for s in plan.kept.iter() {
            let Some(ist) = input.stream(s.index) else {
                return Err(format!("input stream {} disappeared", s.index));
            };
            // SAFETY: avformat_new_stream on the output context, then the
            // codec parameters, disposition and side data copied from the
            // input stream (both alive for the whole block); the header is
            // not written yet, as these calls require.
            let out = unsafe {
                let o = octx.as_mut_ptr();
                let ost = ffi::avformat_new_stream(o, std::ptr::null());
                if ost.is_null() {
                    return Err("cannot add an output stream".into());
                }
                let ip = ist.as_ptr();
                if ffi::avcodec_parameters_copy((*ost).codecpar, (*ip).codecpar) < 0 {
                    return Err(format!("cannot copy the parameters of {s}"));
                }
                // Let the muxer pick its own tag for the codec.
                (*(*ost).codecpar).codec_tag = 0;
                (*ost).time_base = (*ip).time_base;
                (*ost).disposition = (*ip).disposition;
                (*ost).avg_frame_rate = (*ip).avg_frame_rate;
                (*ost).r_frame_rate = (*ip).r_frame_rate;
                copy_side_data(ip, ost, |_| true);
                if plan.metadata {
                    dict::copy((*ip).metadata, &mut (*ost).metadata, |_| true);
                }
                (*ost).index as usize
            };
            routes[s.index] = Some(Route {
                out,
                in_base: ist.time_base(),
                shift: shift_in(ist.time_base()),
                refused: 0,
            });
        }

        // The video stream: its language, title, flags, timecode, rotation.
        if let Some(ist) = input.stream(plan.video) {
            // SAFETY: both streams exist; the header is not written yet.
            unsafe {
                let o = octx.as_mut_ptr();
                if (video_out as u32) < (*o).nb_streams {
                    let ost = *(*o).streams.add(video_out);
                    let ip = ist.as_ptr();
                    if plan.metadata {
                        dict::copy((*ip).metadata, &mut (*ost).metadata, |k| {
                            !stale_video_tag(k)
                        });
                    }
                    (*ost).disposition = (*ip).disposition;
                    copy_side_data(ip, ost, |t| {
                        t == ffi::AVPacketSideDataType::AV_PKT_DATA_DISPLAYMATRIX
                            || t == ffi::AVPacketSideDataType::AV_PKT_DATA_STEREO3D
                            || t == ffi::AVPacketSideDataType::AV_PKT_DATA_SPHERICAL
                    });
                }
            }
        }

        if plan.chapters > 0 {
            let chapters: Vec<_> = input
                .chapters()
                .map(|c| {
                    // SAFETY: the chapter's dictionary, alive with the input.
                    let md = unsafe { dict::entries((*c.as_ptr()).metadata) };
                    (c.id(), c.time_base(), c.start(), c.end(), md)
                })
                .collect();
            for (id, tb, start, end, md) in chapters {
                let shift = shift_in(tb);
                let (start, end) = ((start - shift).max(0), (end - shift).max(0));
                let title = md
                    .iter()
                    .find(|(k, _)| k.eq_ignore_ascii_case("title"))
                    .map(|(_, v)| v.clone())
                    .unwrap_or_default();
                let mut ch = octx
                    .add_chapter(id, tb, start, end.max(start), &title)
                    .map_err(|e| format!("cannot add chapter {id}: {e}"))?;
                for (k, v) in &md {
                    if !k.eq_ignore_ascii_case("title") {
                        ch.set_metadata(k, v);
                    }
                }
            }
        }
        let done = plan.kept.is_empty();
        Ok(Passthrough {
            input,
            routes,
            pending: None,
            done,
            path: plan.input.clone(),
            written: 0,
        })
    }

    /// Writes every kept packet due at or before `until` seconds of output
    /// time (all that are left with `None`). Packets the muxer refuses are
    /// counted and warned about once per stream; they do not stop the video.
    pub fn pump(
        &mut self,
        octx: &mut format::context::Output,
        until: Option<f64>,
    ) -> Result<(), ffmpeg::Error> {
        loop {
            if self.pending.is_none() {
                if self.done {
                    return Ok(());
                }
                let mut p = ffmpeg::Packet::empty();
                match p.read(&mut self.input) {
                    Ok(()) => {
                        if self.routes.get(p.stream()).is_some_and(|r| r.is_some()) {
                            self.pending = Some(p);
                        }
                        continue;
                    }
                    Err(ffmpeg::Error::Eof) => {
                        self.done = true;
                        return Ok(());
                    }
                    Err(ffmpeg::Error::InvalidData) => continue,
                    Err(e) => {
                        tracing::warn!(
                            "{}: reading the other streams stopped: {e}",
                            self.path.display()
                        );
                        self.done = true;
                        return Ok(());
                    }
                }
            }
            let Some(packet) = self.pending.as_ref() else {
                continue;
            };
            let Some(route) = self.routes.get(packet.stream()).and_then(|r| r.as_ref()) else {
                self.pending = None;
                continue;
            };
            let t = packet
                .dts()
                .or(packet.pts())
                .map(|ticks| (ticks - route.shift) as f64 * f64::from(route.in_base));
            if let (Some(until), Some(t)) = (until, t)
                && t > until
            {
                return Ok(());
            }
            let Some(mut packet) = self.pending.take() else {
                continue;
            };
            let index = packet.stream();
            let Some(route) = self.routes.get_mut(index).and_then(|r| r.as_mut()) else {
                continue;
            };
            packet.set_pts(packet.pts().map(|v| v - route.shift));
            packet.set_dts(packet.dts().map(|v| v - route.shift));
            let out_base = octx
                .stream(route.out)
                .map(|s| s.time_base())
                .unwrap_or(route.in_base);
            packet.rescale_ts(route.in_base, out_base);
            packet.set_stream(route.out);
            packet.set_position(-1);
            match packet.write_interleaved(octx) {
                Ok(()) => self.written += 1,
                Err(e) => {
                    route.refused += 1;
                    if route.refused == 1 {
                        tracing::warn!(
                            "{}: stream {index}: the muxer refused a packet ({e}); such packets are left out",
                            self.path.display()
                        );
                    }
                }
            }
        }
    }
}

/// Copies the stream side data of `from` to `to` whose type `keep` accepts.
///
/// # Safety
/// Both pointers are live streams; `to`'s muxer header is not written yet.
unsafe fn copy_side_data(
    from: *const ffi::AVStream,
    to: *mut ffi::AVStream,
    keep: impl Fn(ffi::AVPacketSideDataType) -> bool,
) {
    unsafe {
        for i in 0..(*from).nb_side_data.max(0) as usize {
            let sd = &*(*from).side_data.add(i);
            if !keep(sd.type_) || sd.data.is_null() {
                continue;
            }
            let dst = ffi::av_stream_new_side_data(to, sd.type_, sd.size as _);
            if !dst.is_null() {
                #[allow(clippy::unnecessary_cast)] // int or size_t, by FFmpeg version
                std::ptr::copy_nonoverlapping(sd.data, dst, sd.size as usize);
            }
        }
    }
}

//! Joining the video-only segments of a split run (`docs/SCALE.md`) into
//! one file by stream copy (no re-encode), with the input's other streams
//! carried as the single-machine sink carries them
//! ([`Passthrough`](super::super::remux::Passthrough)).

use super::timebase::{movie_timescale, mp4_track_base};
use super::*;

/// What [`concat_segments`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct ConcatSummary {
    pub path: PathBuf,
    pub packets: u64,
    /// Packets of the other streams copied.
    pub other_packets: u64,
}

/// Writes `out` (its container from the extension) from `segments` in
/// order: their video packets copied, each segment placed so that its
/// first frame (a keyframe, first in presentation order) is at its
/// `Timestamp` (the segment's muxer may have moved its timestamps to make
/// them non-negative); the streams of `plan` copied from the input, `tags`
/// as container tags. Written to a temporary name and moved into place
/// when complete.
pub fn concat_segments(
    segments: &[(PathBuf, Timestamp)],
    out: &Path,
    plan: Option<&StreamPlan>,
    tags: &[(String, String)],
) -> Result<ConcatSummary, IoError> {
    init();
    let container = Container::from_path(out).ok_or_else(|| IoError::Unsupported {
        path: out.to_path_buf(),
        what: "video container",
        found: out
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_else(|| "(no extension)".into()),
        supported: SUPPORTED_CONTAINERS,
    })?;
    let first = &segments
        .first()
        .ok_or_else(|| IoError::write(out, "no segment to join"))?
        .0;
    let werr = |reason: String| IoError::write(out, reason);
    let open_in = |p: &Path| -> Result<(format::context::Input, usize, Rational), IoError> {
        let ictx = format::input(ffmpeg_path(p)?).map_err(|e| IoError::Decode {
            path: p.to_path_buf(),
            format: "video segment",
            reason: e.to_string(),
        })?;
        let st = ictx
            .streams()
            .best(ffmpeg::media::Type::Video)
            .ok_or_else(|| IoError::Decode {
                path: p.to_path_buf(),
                format: "video segment",
                reason: "no video stream".into(),
            })?;
        let (i, tb) = (st.index(), st.time_base());
        Ok((ictx, i, tb))
    };
    crate::io::guard::remove_stale_temps_of(out);
    if let Some(dir) = out.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).map_err(|e| IoError::write(dir, e))?;
    }
    let temp = atomic::temp_path(out);
    let result = (|| {
        let mut octx = format::output_as(ffmpeg_path(&temp)?, container.muxer())
            .map_err(|e| werr(format!("cannot create {}: {e}", temp.display())))?;
        let (ictx, vi, in_tb) = open_in(first)?;
        let ist = ictx
            .stream(vi)
            .ok_or_else(|| werr("the segment lost its stream".into()))?;
        let in_base = time_base_of(in_tb).ok_or_else(|| werr(format!("bad time base {in_tb}")))?;
        let track_base = match container {
            Container::Matroska | Container::Nut => in_base,
            Container::Mp4 | Container::Mov => mp4_track_base(in_base),
        };
        let codec_id = ist.parameters().id();
        let rate = ist.avg_frame_rate();
        {
            let mut ost = octx
                .add_stream(ffmpeg::encoder::find(codec::Id::None))
                .map_err(|e| werr(format!("cannot add the stream: {e}")))?;
            ost.set_parameters(ist.parameters());
            ost.set_time_base(rational_of(track_base).unwrap_or(in_tb));
            if rate.numerator() > 0 {
                ost.set_avg_frame_rate(rate);
            }
            let mut md = ist.metadata().to_owned();
            if md.get("encoder").is_none() {
                md.set(
                    "encoder",
                    &format!("adaptone {}", env!("CARGO_PKG_VERSION")),
                );
            }
            ost.set_metadata(md);
            // SAFETY: the stream was just created; its codecpar is allocated
            // and the header is not written yet.
            unsafe {
                let par = (*ost.as_mut_ptr()).codecpar;
                if !par.is_null() {
                    (*par).codec_tag = if codec_id == codec::Id::HEVC
                        && matches!(container, Container::Mp4 | Container::Mov)
                    {
                        u32::from_le_bytes(*b"hvc1")
                    } else {
                        0
                    };
                }
            }
        }
        drop(ictx);
        let mut pass = match plan {
            Some(p) => Some(Passthrough::open(p, &mut octx, 0, tags).map_err(werr)?),
            None => {
                let mut d = Dictionary::new();
                for (k, v) in tags {
                    d.set(k, v);
                }
                octx.set_metadata(d);
                None
            }
        };
        let mut hopts = Dictionary::new();
        if matches!(container, Container::Mp4 | Container::Mov) {
            hopts.set("movie_timescale", &movie_timescale(track_base).to_string());
        }
        octx.write_header_with(hopts)
            .map_err(|e| werr(format!("cannot write the header: {e}")))?;
        let out_tb = octx.stream(0).map(|s| s.time_base()).unwrap_or(in_tb);
        let mut packets = 0u64;
        // Decode timestamps: the segments' containers need not store them
        // (NUT derives them, and leaves the first ones unset), so they are
        // made again from the presentation times, as libavformat does for
        // a stream with `delay` reordered frames, but across the segments:
        // each packet's dts is the smallest of the last `delay + 1` pts
        // (increasing, never after its pts).
        let delay = {
            let (ictx, vi, _) = open_in(first)?;
            // SAFETY: the stream's codecpar is owned by the open context.
            let d = ictx
                .stream(vi)
                .map(|s| unsafe { (*s.parameters().as_ptr()).video_delay })
                .unwrap_or(0);
            d.max(4) as usize
        };
        let mut window: Vec<i64> = Vec::with_capacity(delay + 2);
        for (seg, start) in segments {
            let (mut ictx, vi, tb) = open_in(seg)?;
            let start_out = rational_of(start.base)
                .map(|b| {
                    start
                        .ticks
                        .rescale_with(b, out_tb, ffmpeg::Rounding::NearInfinity)
                })
                .ok_or_else(|| {
                    werr(format!(
                        "bad time base {}/{}",
                        start.base.num, start.base.den
                    ))
                })?;
            let mut offset: Option<i64> = None;
            let mut p = ffmpeg::Packet::empty();
            loop {
                match p.read(&mut ictx) {
                    Ok(()) => {}
                    Err(ffmpeg::Error::Eof) => break,
                    Err(e) => {
                        return Err(IoError::Decode {
                            path: seg.clone(),
                            format: "video segment",
                            reason: format!("reading a packet: {e}"),
                        });
                    }
                }
                if p.stream() != vi {
                    continue;
                }
                p.set_stream(0);
                p.set_position(-1);
                p.rescale_ts(tb, out_tb);
                let Some(pts) = p.pts() else {
                    return Err(IoError::Decode {
                        path: seg.clone(),
                        format: "video segment",
                        reason: "a packet has no timestamp".into(),
                    });
                };
                let pts = pts + *offset.get_or_insert(start_out - pts);
                p.set_pts(Some(pts));
                if window.is_empty() {
                    window.extend((0..delay).map(|j| pts - (delay - j) as i64));
                }
                let at = window.partition_point(|&v| v < pts);
                window.insert(at, pts);
                let dts = window.remove(0);
                p.set_dts(Some(dts));
                if let Some(pass) = pass.as_mut() {
                    let t = p.dts().or(p.pts()).map(|d| d as f64 * f64::from(out_tb));
                    pass.pump(&mut octx, Some(t.unwrap_or(f64::NEG_INFINITY)))
                        .map_err(|e| werr(format!("copying the other streams: {e}")))?;
                }
                p.write_interleaved(&mut octx)
                    .map_err(|e| werr(format!("{}: writing a packet: {e}", seg.display())))?;
                packets += 1;
            }
        }
        let mut other = 0;
        if let Some(pass) = pass.as_mut() {
            pass.pump(&mut octx, None)
                .map_err(|e| werr(format!("copying the other streams: {e}")))?;
            other = pass.written;
        }
        octx.write_trailer()
            .map_err(|e| werr(format!("cannot write the trailer: {e}")))?;
        Ok((packets, other))
    })();
    match result {
        Ok((packets, other_packets)) => {
            std::fs::rename(&temp, out)
                .map_err(|e| werr(format!("cannot move {} into place: {e}", temp.display())))?;
            Ok(ConcatSummary {
                path: out.to_path_buf(),
                packets,
                other_packets,
            })
        }
        Err(e) => {
            let _ = std::fs::remove_file(&temp);
            Err(e)
        }
    }
}

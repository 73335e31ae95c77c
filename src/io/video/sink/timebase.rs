//! MP4/MOV time scales for the input's time base.

use crate::io::frame::TimeBase;

/// The finest MP4/MOV track time scale the sink writes (ticks per second).
/// A composition offset (pts − dts, B-frame reordering across a gap) of
/// 2²⁸ ticks or more makes FFmpeg's MP4 reader drop the whole `ctts` table
/// ("CTTS invalid": frames decode with wrong timestamps); at 10⁹ (the
/// nanoseconds of a timestamps CSV) that is a 0.27 s offset, which a 0.5 s
/// gap produces. At 10⁷ (100 ns) offsets up to 26 s are safe.
pub const MP4_MAX_TIMESCALE: i64 = 10_000_000;

/// The track time base for an input time base: the same, unless it is finer
/// than [`MP4_MAX_TIMESCALE`]; then the input's denominator divided by its
/// smallest factor that brings it under the limit where one exists (10⁹ →
/// 10⁷), else 1/10⁷. Timestamps that the coarser base cannot hold are
/// rounded, counted and reported ([`VideoSink::rounded_timestamps`]).
pub(super) fn mp4_track_base(tb: TimeBase) -> TimeBase {
    if tb.den <= MP4_MAX_TIMESCALE * tb.num {
        return tb;
    }
    let coarse = if tb.den % tb.num == 0 {
        let den = tb.den / tb.num;
        ((den + MP4_MAX_TIMESCALE - 1) / MP4_MAX_TIMESCALE..)
            .take(10_000)
            .find(|f| den % f == 0)
            .map(|f| den / f)
    } else {
        None
    };
    TimeBase::new(1, coarse.unwrap_or(MP4_MAX_TIMESCALE)).unwrap_or(tb)
}

/// The time scale the MOV/MP4 muxer gives a video track of time base `tb`
/// (its denominator, doubled up to at least 10 000), so that the movie time
/// scale can equal it.
pub(super) fn movie_timescale(tb: TimeBase) -> i64 {
    let mut t = tb.den;
    while t < 10_000 {
        t *= 2;
    }
    t.min(i32::MAX as i64)
}

/// `a/b` in lowest terms.
pub(super) fn reduce(a: i64, b: i64) -> (i64, i64) {
    let (mut x, mut y) = (a.unsigned_abs(), b.unsigned_abs());
    while y != 0 {
        (x, y) = (y, x % y);
    }
    let g = x.max(1) as i64;
    (a / g, b / g)
}

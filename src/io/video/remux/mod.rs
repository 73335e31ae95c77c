//! The input's other streams carried into the output by stream copy: audio,
//! subtitles, attachments (Matroska fonts), chapters and metadata, with the
//! same offsets to the video as in the input.
//!
//! [`plan`] decides, before any frame is processed, which streams go
//! through and whether the output container can hold each of them
//! ([`IoError::Streams`] names the stream and the two ways out when it
//! cannot). [`Passthrough`] then runs inside the video sink: it opens the
//! input a second time, adds the kept streams after the video stream,
//! copies chapters and metadata before the header is written, and feeds
//! the muxer the kept packets in step with the video packets (so the
//! muxer's interleaving queue stays small, whatever the file's length).
//!
//! # Timestamps
//! Every stream is shifted by the same amount, [`StreamPlan::shift`]: the
//! earliest start time among the video and the kept streams, so that the
//! output starts at 0 as FFmpeg's CLI does (or 0 with `keep_start_time`).
//! The shift is exact in the time base of the stream it comes from and
//! rounded down to a tick in the others (at most one tick of change in an
//! offset between two streams). Packets keep everything else: durations,
//! audio priming ("skip samples"), key flags.

mod copy;
mod options;
mod plan;

pub use copy::Passthrough;
pub use options::{Pick, StreamKey, StreamsOptions};
pub use plan::{MAX_PRIMING_S, PlannedStream, StreamPlan, plan, rescale_floor};

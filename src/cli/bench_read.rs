//! `adaptone bench read PATTERN`: reads every frame of an image sequence
//! through the pipeline's own source (decode, scale, checks) and discards
//! it: the "reading alone" figure that `scripts/bench-e2e.sh` sets beside
//! OpenImageIO's read of the same files (issue 13).

use super::CliResult;
use adaptone::io::FrameSource;
use adaptone::io::sequence::{SequenceSource, SequenceSourceOptions};
use anyhow::Context;
use std::time::Instant;

pub fn run(pattern: &str) -> CliResult {
    // Timing is irrelevant to reading; a constant rate needs no CSV.
    let yaml = format!("pattern: {}\nfps: 30\n", serde_json::to_string(pattern)?);
    let opts: SequenceSourceOptions = serde_saphyr::from_str(&yaml)?;
    let start = Instant::now();
    let cpu0 = super::bench::process_cpu_s();
    let mut source = SequenceSource::open(&opts).with_context(|| pattern.to_string())?;
    let (mut frames, mut pixels) = (0u64, 0u64);
    while let Some(frame) = source.next_frame()? {
        frames += 1;
        pixels += (frame.width * frame.height) as u64;
    }
    let wall = start.elapsed().as_secs_f64();
    let cpu = super::bench::process_cpu_s() - cpu0;
    println!(
        "{frames} frames, {:.1} Mpx: {wall:.3} s wall, {cpu:.2} s CPU, {:.2} fps",
        pixels as f64 / 1e6,
        frames as f64 / wall
    );
    Ok(())
}

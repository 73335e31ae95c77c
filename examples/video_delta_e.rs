//! ΔE₀₀ between two decodes of the same frames (a split run's output
//! against a single run's, docs/SCALE.md).
//!
//! ```text
//! cargo run --release --example video_delta_e -- REFERENCE TEST
//! ```
//!
//! Both files are decoded frame by frame (they must have the same frames at
//! the same timestamps); each pixel is decoded to display-linear BT.709
//! (the stream's signal, white = 1) and compared in CIELAB (D65). Prints the
//! mean, 99th percentile and maximum over all pixels and the frames that
//! differ at all.

use adaptone::io::video::{VideoSource, VideoSourceOptions};
use adaptone::io::{FrameSource, PixelSpace};
use adaptone::metrics::{DeltaEStats, ciede2000, linear_rgb_to_lab};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [a, b] = args.as_slice() else {
        anyhow::bail!("usage: video_delta_e REFERENCE TEST");
    };
    let opts = VideoSourceOptions::default();
    let mut ra = VideoSource::open(a.as_ref(), &opts)?;
    let mut rb = VideoSource::open(b.as_ref(), &opts)?;
    let white = opts.sdr_white;
    let mut all = DeltaEStats::default();
    let (mut frames, mut differing) = (0u64, 0u64);
    loop {
        match (ra.next_frame()?, rb.next_frame()?) {
            (None, None) => break,
            (Some(fa), Some(fb)) => {
                anyhow::ensure!(
                    fa.pts.cmp_exact(&fb.pts).is_eq(),
                    "frame {frames}: {} s vs {} s",
                    fa.pts.seconds(),
                    fb.pts.seconds()
                );
                let (sa, la) = fa.linear();
                let (sb, lb) = fb.linear();
                anyhow::ensure!(
                    sa == sb && sa == PixelSpace::LinearRgb(adaptone::colour::Primaries::BT709),
                    "frame {frames}: not BT.709 video"
                );
                let mut de: Vec<f64> = la
                    .iter()
                    .zip(lb.iter())
                    .map(|(p, q)| {
                        let lab = |c: &[f32; 3]| linear_rgb_to_lab(c.map(|v| v as f64 / white));
                        ciede2000(lab(p), lab(q))
                    })
                    .collect();
                let s = DeltaEStats::from_values(&mut de);
                if s.max > 0.0 {
                    differing += 1;
                }
                all = all.merge(s);
                frames += 1;
            }
            _ => anyhow::bail!("the files have different frame counts (after {frames})"),
        }
    }
    println!(
        "{frames} frames, {differing} differ; ΔE00 mean {:.4}, p99 {:.3}, max {:.3}",
        all.mean, all.p99, all.max
    );
    Ok(())
}

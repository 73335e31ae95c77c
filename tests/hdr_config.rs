//! `display:` presets, primaries and transfer in pipeline files (issue 11):
//! how they resolve, what they set on the outputs, and the mistakes refused.

use adaptone::io::video::{PrimariesName, TransferName, VideoCodec};
use adaptone::model::{DisplayPrimaries, DisplayTransfer, Encoding, OutputEncoding};
use adaptone::pipeline::config::{OutputSpec, PipelineSpec, parse};
use std::path::Path;

const IN: &str = "input: {kind: synthetic, scene: tunnel}\n";

fn spec(text: &str) -> PipelineSpec {
    parse(text, "t.yaml", Path::new("."), &[]).unwrap_or_else(|e| panic!("{e}"))
}

fn error(text: &str) -> String {
    match parse(text, "t.yaml", Path::new("."), &[]) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_hdr10_preset_makes_hevc_main10_pq_with_its_metadata() {
    let s = spec(&format!(
        "{IN}display: {{preset: hdr10-1000}}\noutput: {{kind: video, path: o.mp4}}\n"
    ));
    assert_eq!(s.display.transfer, Some(DisplayTransfer::Pq));
    assert_eq!((s.display.peak, s.display.black), (1000.0, 0.005));
    let OutputSpec::Video { options: o, .. } = s.output else {
        panic!()
    };
    assert_eq!((o.codec, o.bits), (VideoCodec::Libx265, 10));
    assert_eq!(o.signal.transfer, TransferName::Pq);
    assert_eq!(o.signal.primaries, PrimariesName::Bt2020);
    let m = o.mastering_display.unwrap();
    assert_eq!((m.min_luminance, m.max_luminance), (0.005, 1000.0));
    assert_eq!((o.max_cll, o.max_fall), (Some(1000), Some(1000)));
    assert!(o.measure_light_level);
}

#[test]
fn keys_beside_a_preset_override_it() {
    let s = spec(&format!(
        "{IN}display:\n  preset: hdr10-1000\n  peak: 600\n  primaries: p3\noutput: {{kind: video, path: o.mkv}}\n"
    ));
    assert_eq!(s.display.peak, 600.0);
    assert_eq!(s.display.primaries, DisplayPrimaries::P3);
    let OutputSpec::Video { options: o, .. } = s.output else {
        panic!()
    };
    // A P3 panel: BT.2020 container, P3 mastering display.
    assert_eq!(o.signal.primaries, PrimariesName::Bt2020);
    assert_eq!(o.mastering_display.unwrap().primaries, PrimariesName::P3D65);
    assert_eq!(o.max_cll, Some(600));
    // The SDR preset and no display at all are the same: today's default.
    let a = spec(&format!(
        "{IN}display: {{preset: sdr}}\noutput: {{kind: null}}\n"
    ));
    let b = spec(&format!("{IN}output: {{kind: null}}\n"));
    assert_eq!(a.display, b.display);
    assert_eq!(a.display.transfer, None);
}

#[test]
fn png_and_exr_take_the_displays_encoding_and_primaries() {
    let s = spec(&format!(
        "{IN}display: {{preset: hlg-1000}}\noutput: {{kind: png-sequence, path: 'f_%04d.png'}}\n"
    ));
    let OutputSpec::PngSequence(o) = s.output else {
        panic!()
    };
    assert_eq!((o.bits, o.encoding), (16, OutputEncoding::Hlg));
    let c = o.cicp().unwrap();
    assert_eq!(
        (c.primaries, c.transfer, c.matrix, c.full_range),
        (9, 18, 0, 1)
    );
    let s = spec(&format!(
        "{IN}output: {{kind: png-sequence, path: 'f_%04d.png', encoding: bt1886}}\n"
    ));
    let OutputSpec::PngSequence(o) = s.output else {
        panic!()
    };
    assert_eq!(o.encoding, OutputEncoding::Sdr(Encoding::Bt1886));
    assert_eq!(o.cicp(), None, "SDR BT.709 PNGs stay as they were");
    let s = spec(&format!(
        "{IN}display: {{preset: hdr10-1000}}\noutput: {{kind: exr-sequence, path: 'f_%04d.exr'}}\n"
    ));
    let OutputSpec::ExrSequence(o) = s.output else {
        panic!()
    };
    assert_eq!(o.primaries, DisplayPrimaries::Bt2020);
}

#[test]
fn impossible_hdr_outputs_are_refused_naming_the_key() {
    let cases = [
        (
            format!(
                "{IN}display: {{preset: hdr10-1000}}\noutput: {{kind: video, path: o.mp4, codec: libx264}}\n"
            ),
            "output.codec",
        ),
        (
            format!(
                "{IN}display: {{preset: hdr10-1000}}\noutput: {{kind: video, path: o.mp4, bits: 8}}\n"
            ),
            "output.bits",
        ),
        (
            format!(
                "{IN}display: {{transfer: pq}}\noutput: {{kind: png-sequence, path: 'f_%04d.png', bits: 8}}\n"
            ),
            "output.bits",
        ),
        (
            format!(
                "{IN}display: {{transfer: pq}}\noutput: {{kind: png-sequence, path: 'f_%04d.png', encoding: srgb}}\n"
            ),
            "contradicts display.transfer",
        ),
        (
            format!("{IN}display: {{transfer: pq, peak: 12000}}\noutput: {{kind: null}}\n"),
            "10000",
        ),
        (
            format!("{IN}display: {{preset: hdr10-4000}}\noutput: {{kind: null}}\n"),
            "hdr10-1000",
        ),
        (
            format!("{IN}display: {{primaries: rec2020}}\noutput: {{kind: null}}\n"),
            "bt2020",
        ),
        (
            format!("{IN}display: {{transfer: pq2}}\noutput: {{kind: null}}\n"),
            "hlg",
        ),
    ];
    for (text, words) in cases {
        let e = error(&text);
        assert!(e.contains(words) && e.contains("t.yaml"), "{text}\n→ {e}");
    }
}

//! AFL++ target: `video` (see `fuzz/targets.rs`).

#[path = "../../targets.rs"]
mod targets;

fn main() {
    afl::fuzz!(|data: &[u8]| {
        let _ = targets::video(data);
    });
}

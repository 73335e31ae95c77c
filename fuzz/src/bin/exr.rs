//! AFL++ target: `exr` (see `fuzz/targets.rs`).

#[path = "../../targets.rs"]
mod targets;

fn main() {
    afl::fuzz!(|data: &[u8]| {
        let _ = targets::exr(data);
    });
}

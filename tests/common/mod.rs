//! Helpers shared by the integration tests.

use std::path::PathBuf;

/// A file of `tests/data/` (never skipped: a missing file fails the test).
#[allow(dead_code)] // not every test binary that includes this module uses it
pub fn test_file(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    assert!(
        p.is_file(),
        "{} missing (tests/data/SOURCES.md)",
        p.display()
    );
    p
}

/// Deterministic pseudo-random numbers (xorshift), the same on every run.
#[allow(dead_code)] // not every test binary that includes this module uses it
pub struct Rng(pub u64);

#[allow(dead_code)]
impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

//! Helpers shared by the integration tests.

use std::path::PathBuf;

/// A file of `tests/data/` (never skipped: a missing file fails the test).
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

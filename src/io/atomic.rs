//! Writing files so that nothing half-written ever sits at the final path.

use std::path::{Path, PathBuf};

/// A temporary name in the same folder as `target` (so the final rename is
/// atomic): `.NAME.tmp-PID`.
pub fn temp_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    target.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// The name under which an unfinished output is kept: `NAME.partial.EXT`.
pub fn partial_path(target: &Path) -> PathBuf {
    let stem = target
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    match target.extension() {
        Some(ext) => target.with_file_name(format!("{stem}.partial.{}", ext.to_string_lossy())),
        None => target.with_file_name(format!("{stem}.partial")),
    }
}

/// Writes `target` through `write` into a temporary file, then renames it
/// into place. On error the temporary file is removed.
pub fn write_atomically<E>(
    target: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
    io_err: impl Fn(String) -> E,
) -> Result<(), E> {
    let tmp = temp_path(target);
    match write(&tmp) {
        Ok(()) => std::fs::rename(&tmp, target).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            io_err(format!("cannot move the finished file into place: {e}"))
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(
            partial_path(Path::new("out/a.mp4")),
            PathBuf::from("out/a.partial.mp4")
        );
        assert_eq!(partial_path(Path::new("a")), PathBuf::from("a.partial"));
        let t = temp_path(Path::new("/x/y.png"));
        assert_eq!(t.parent(), Some(Path::new("/x")));
        assert!(
            t.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with(".y.png.tmp-")
        );
    }
}

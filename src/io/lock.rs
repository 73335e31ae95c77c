//! An exclusive claim on an output name for the duration of a run, so that
//! two runs writing the same output at once never mix: the second one fails
//! before it touches anything, naming the first one's process id.
//!
//! The claim is a lock file `.NAME.lock` beside the output (for a frame
//! sequence: `.PATTERN.lock` beside the frames, e.g. `.f_%04d.png.lock`)
//! holding the owner's process id, with an exclusive advisory lock
//! (`flock`) on it. The kernel releases the `flock` when its process dies,
//! however it dies, so a lock file left by a killed run is stale by
//! construction: the next run takes it over (with a warning naming the
//! dead process) instead of refusing forever; no process id is trusted
//! alone (process ids are reused). The file is removed when the claim is
//! dropped.

use super::IoError;
use super::guard::process_alive;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The lock file of `target`: `.NAME.lock` in the same folder.
pub fn lock_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    target.with_file_name(format!(".{name}.lock"))
}

/// A held claim on an output name; released (and its file removed) on drop.
#[derive(Debug)]
pub struct OutputLock {
    target: PathBuf,
    lock: PathBuf,
    file: Option<File>,
}

fn read_pid(f: &mut File) -> Option<u32> {
    let mut s = String::new();
    f.rewind().ok()?;
    f.read_to_string(&mut s).ok()?;
    s.trim().parse().ok()
}

#[cfg(unix)]
fn same_file(f: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (f.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_f: &File, path: &Path) -> bool {
    path.exists()
}

impl OutputLock {
    /// Claims `target` (an output file, or a sequence's pattern). The
    /// folder is created if needed. Fails with [`IoError::InUse`] when a
    /// running process holds the claim, and with [`IoError::Write`] when
    /// the lock file cannot be created (a read-only or full folder).
    pub fn claim(target: &Path) -> Result<OutputLock, IoError> {
        let lock = lock_path(target);
        if let Some(dir) = lock.parent()
            && !dir.as_os_str().is_empty()
        {
            std::fs::create_dir_all(dir).map_err(|e| {
                // Name the regular file the folder's path goes through.
                let file = dir.ancestors().find(|a| a.is_file());
                match file {
                    Some(f) => IoError::write(
                        dir,
                        format!(
                            "cannot create the folder: {} is a file, not a folder",
                            f.display()
                        ),
                    ),
                    None => IoError::write(dir, format!("cannot create the folder: {e}")),
                }
            })?;
        }
        let cannot = |e: std::io::Error| {
            IoError::write(
                target,
                format!("cannot create the lock file {}: {e}", lock.display()),
            )
        };
        // A few rounds: the file may be removed by its owner between our
        // open and our lock (then we hold an unlinked file and start over).
        for _ in 0..16 {
            let mut f = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&lock)
                .map_err(cannot)?;
            match f.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    // The owner writes its pid right after locking; give it a moment.
                    let mut pid = read_pid(&mut f);
                    for _ in 0..20 {
                        if pid.is_some() {
                            break;
                        }
                        std::thread::sleep(std::time::Duration::from_millis(5));
                        pid = read_pid(&mut f);
                    }
                    return Err(IoError::InUse {
                        path: target.to_path_buf(),
                        lock,
                        pid,
                    });
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(cannot(e)),
            }
            if !same_file(&f, &lock) {
                continue; // removed by its owner meanwhile: not ours
            }
            if let Some(old) = read_pid(&mut f)
                && old != std::process::id()
            {
                tracing::warn!(
                    "{}: taking over the lock {} of process {old}, {}",
                    target.display(),
                    lock.display(),
                    if process_alive(old) {
                        "which no longer holds it"
                    } else {
                        "which is gone (killed before it finished)"
                    }
                );
            }
            f.set_len(0)
                .and_then(|_| f.rewind())
                .and_then(|_| writeln!(f, "{}", std::process::id()))
                .and_then(|_| f.flush())
                .map_err(cannot)?;
            return Ok(OutputLock {
                target: target.to_path_buf(),
                lock,
                file: Some(f),
            });
        }
        Err(cannot(std::io::Error::other(
            "the lock file keeps being replaced",
        )))
    }

    /// The output this claim is on.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.lock
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        if let Some(f) = self.file.take() {
            // Remove while still locked, so nobody locks a file that is
            // about to disappear without noticing (see `same_file`).
            if same_file(&f, &self.lock) {
                let _ = std::fs::remove_file(&self.lock);
            }
            drop(f);
        }
    }
}

/// Claims every name in `targets` (in order; on failure the claims taken so
/// far are released).
pub fn claim_all<'a>(
    targets: impl IntoIterator<Item = &'a Path>,
) -> Result<Vec<OutputLock>, IoError> {
    let mut held: Vec<OutputLock> = Vec::new();
    for t in targets {
        if held.iter().any(|l| l.target == t) {
            continue;
        }
        held.push(OutputLock::claim(t)?);
    }
    Ok(held)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_claim_fails_naming_the_owner_and_release_removes_the_file() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("sub/out.mkv");
        let a = OutputLock::claim(&out).unwrap();
        let lock = d.path().join("sub/.out.mkv.lock");
        assert_eq!(a.path(), lock);
        assert_eq!(
            std::fs::read_to_string(&lock).unwrap().trim(),
            std::process::id().to_string()
        );
        // flock is per open file: a second open in this process conflicts too.
        let e = OutputLock::claim(&out).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, IoError::InUse { pid: Some(p), .. } if p == std::process::id()));
        assert!(msg.contains("out.mkv") && msg.contains(&std::process::id().to_string()));
        drop(a);
        assert!(!lock.exists());
        let b = OutputLock::claim(&out).unwrap();
        drop(b);
        assert!(!out.exists() && !lock.exists());
    }

    #[test]
    fn a_stale_lock_file_is_taken_over() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("t.csv");
        // Left by a killed run: its pid, and no flock (the kernel released it).
        std::fs::write(lock_path(&out), "999999999\n").unwrap();
        let l = OutputLock::claim(&out).unwrap();
        assert_eq!(
            std::fs::read_to_string(l.path()).unwrap().trim(),
            std::process::id().to_string()
        );
    }

    #[test]
    fn claim_all_skips_duplicates_and_releases_on_failure() {
        let d = tempfile::tempdir().unwrap();
        let (a, b) = (d.path().join("a"), d.path().join("b"));
        let held_b = OutputLock::claim(&b).unwrap();
        assert!(claim_all([a.as_path(), b.as_path()]).is_err());
        assert!(!lock_path(&a).exists(), "a's claim released");
        drop(held_b);
        let all = claim_all([a.as_path(), a.as_path(), b.as_path()]).unwrap();
        assert_eq!(all.len(), 2);
    }
}

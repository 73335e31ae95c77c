//! Never lose the user's data: an output that is the input (or one of its
//! frames) is refused before anything is written, and the temporary files
//! a killed run left behind are cleaned up by the next run of that output.

use super::IoError;
use super::pattern::FramePattern;
use std::path::{Path, PathBuf};

/// The identity of an existing file: its device and inode, so that
/// symbolic links, `..` and hard links to the same file compare equal.
#[cfg(unix)]
pub fn identity(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    let m = std::fs::metadata(path).ok()?;
    Some((m.dev(), m.ino()))
}

/// The identity of an existing file (its canonical path where inodes are
/// not available).
#[cfg(not(unix))]
pub fn identity(path: &Path) -> Option<PathBuf> {
    std::fs::canonicalize(path).ok()
}

/// The files a run reads, by identity.
#[derive(Default)]
pub struct Inputs {
    files: Vec<(PathBuf, IdentityOf)>,
}

#[cfg(unix)]
type IdentityOf = (u64, u64);
#[cfg(not(unix))]
type IdentityOf = PathBuf;

impl Inputs {
    /// Adds a file the run reads (ignored when it does not exist: the
    /// source reports that).
    pub fn add(&mut self, path: &Path) {
        if let Some(id) = identity(path) {
            self.files.push((path.to_path_buf(), id));
        }
    }

    /// Adds every existing file of a frame sequence.
    pub fn add_sequence(&mut self, pattern: &str) {
        if let Ok(p) = FramePattern::parse(pattern)
            && let Ok(numbers) = p.scan()
        {
            for n in numbers {
                self.add(&p.path(n));
            }
        }
    }

    /// The input that `path` would overwrite, if any.
    pub fn overwritten_by(&self, path: &Path) -> Option<&Path> {
        let id = identity(path)?;
        self.files
            .iter()
            .find(|(_, i)| *i == id)
            .map(|(p, _)| p.as_path())
    }

    /// Refuses an output file (`what`: "output.path", "trace", …) that is
    /// one of the inputs.
    pub fn refuse(&self, what: &str, path: &Path) -> Result<(), IoError> {
        match self.overwritten_by(path) {
            Some(input) => Err(IoError::WouldOverwriteInput {
                path: path.to_path_buf(),
                reason: format!(
                    "{what} is the same file as the input {} (writing it would destroy the input); choose another name",
                    input.display()
                ),
            }),
            None => Ok(()),
        }
    }

    /// Refuses an output frame pattern under which an existing file is one
    /// of the inputs (the run would overwrite input frames).
    pub fn refuse_pattern(&self, what: &str, pattern: &str) -> Result<(), IoError> {
        let Ok(p) = FramePattern::parse(pattern) else {
            return Ok(()); // the sink reports a bad pattern
        };
        let Ok(numbers) = p.scan() else {
            return Ok(());
        };
        for n in numbers {
            let out = p.path(n);
            if let Some(input) = self.overwritten_by(&out) {
                return Err(IoError::WouldOverwriteInput {
                    path: out.clone(),
                    reason: format!(
                        "{what} '{pattern}' would overwrite the input frame {} ({} is the same file); write the frames to another folder or name",
                        input.display(),
                        out.display()
                    ),
                });
            }
        }
        Ok(())
    }
}

/// The process id in a temporary name `.NAME.tmp-PID` (see
/// [`super::atomic::temp_path`]) and the `NAME` it stands for.
pub fn parse_temp_name(file_name: &str) -> Option<(&str, u32)> {
    let rest = file_name.strip_prefix('.')?;
    let (name, pid) = rest.rsplit_once(".tmp-")?;
    if name.is_empty() || pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((name, pid.parse().ok()?))
}

/// True when a process with this id is running (Linux: `/proc/PID`;
/// elsewhere every process is assumed alive, so nothing is removed).
pub fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return true;
    }
    proc.join(pid.to_string()).exists()
}

/// Removes the temporary files `.NAME.tmp-PID` in `dir` whose `NAME`
/// `belongs` accepts and whose process is gone (a run killed before it
/// could clean up). Returns the files removed.
pub fn remove_stale_temps(dir: &Path, belongs: impl Fn(&str) -> bool) -> Vec<PathBuf> {
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut removed = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some((target, pid)) = parse_temp_name(name) else {
            continue;
        };
        if !belongs(target) || process_alive(pid) {
            continue;
        }
        let path = e.path();
        if e.file_type().is_ok_and(|t| t.is_file()) && std::fs::remove_file(&path).is_ok() {
            tracing::warn!(
                "removed {}, left by an earlier run (process {pid}) that was killed before it finished",
                path.display()
            );
            removed.push(path);
        }
    }
    removed.sort();
    removed
}

/// [`remove_stale_temps`] for one output file.
pub fn remove_stale_temps_of(target: &Path) -> Vec<PathBuf> {
    let Some(name) = target.file_name().and_then(|n| n.to_str()) else {
        return Vec::new();
    };
    let dir = target.parent().unwrap_or(Path::new("."));
    remove_stale_temps(dir, |n| n == name)
}

/// [`remove_stale_temps`] for the frames of an output pattern.
pub fn remove_stale_temps_of_pattern(pattern: &str) -> Vec<PathBuf> {
    let Ok(p) = FramePattern::parse(pattern) else {
        return Vec::new();
    };
    let dir = p.dir().to_path_buf();
    remove_stale_temps(&dir, |n| p.number_of(n).is_some())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temp_names() {
        assert_eq!(parse_temp_name(".a.mp4.tmp-123"), Some(("a.mp4", 123)));
        assert_eq!(parse_temp_name(".x.tmp-4.tmp-5"), Some(("x.tmp-4", 5)));
        assert_eq!(parse_temp_name("a.mp4.tmp-123"), None);
        assert_eq!(parse_temp_name(".a.mp4.tmp-"), None);
        assert_eq!(parse_temp_name(".a.mp4.tmp-12x"), None);
        assert_eq!(parse_temp_name("..tmp-1"), None);
        let t = super::super::atomic::temp_path(Path::new("dir/out.mkv"));
        let n = t.file_name().unwrap().to_str().unwrap();
        assert_eq!(parse_temp_name(n), Some(("out.mkv", std::process::id())));
    }

    #[test]
    fn only_dead_processes_lose_their_temp_files() {
        let d = tempfile::tempdir().unwrap();
        // A pid far above pid_max (4194304 at most on Linux) never runs.
        let dead = d.path().join(".out.mkv.tmp-999999999");
        let alive = d
            .path()
            .join(format!(".out.mkv.tmp-{}", std::process::id()));
        let other = d.path().join(".other.mkv.tmp-999999999");
        for f in [&dead, &alive, &other] {
            std::fs::write(f, b"x").unwrap();
        }
        let removed = remove_stale_temps_of(&d.path().join("out.mkv"));
        assert_eq!(removed, vec![dead.clone()]);
        assert!(!dead.exists() && alive.exists() && other.exists());
    }

    #[cfg(unix)]
    #[test]
    fn identity_sees_through_links() {
        let d = tempfile::tempdir().unwrap();
        let f = d.path().join("in.mkv");
        std::fs::write(&f, b"x").unwrap();
        let hard = d.path().join("hard.mkv");
        std::fs::hard_link(&f, &hard).unwrap();
        let soft = d.path().join("soft.mkv");
        std::os::unix::fs::symlink(&f, &soft).unwrap();
        std::fs::create_dir(d.path().join("sub")).unwrap();
        let dotdot = d.path().join("sub/../in.mkv");
        let mut inputs = Inputs::default();
        inputs.add(&f);
        for p in [&f, &hard, &soft, &dotdot] {
            assert!(inputs.refuse("output.path", p).is_err(), "{}", p.display());
        }
        assert!(
            inputs
                .refuse("output.path", &d.path().join("new.mkv"))
                .is_ok()
        );
        let e = inputs.refuse("trace", &hard).unwrap_err().to_string();
        assert!(e.contains("trace") && e.contains("in.mkv"), "{e}");
    }
}

//! Frame file name patterns, in the conventions users know.
//!
//! | pattern | frame 7 | frame 12345 |
//! |---|---|---|
//! | `frame_%04d.exr` | `frame_0007.exr` | `frame_12345.exr` |
//! | `frame_%d.exr` | `frame_7.exr` | `frame_12345.exr` |
//! | `frame_####.exr` | `frame_0007.exr` | `frame_12345.exr` |
//! | `frame_#.exr` | `frame_7.exr` | `frame_12345.exr` |
//! | `100%%_%03d.png` | `100%_007.png` | `100%_12345.png` |
//!
//! * printf style: `%d` (no padding) or `%0Nd` (zero-padded to N digits,
//!   N = 1…18); `%%` is a literal `%`. Space padding (`%4d`) and other
//!   directives are rejected.
//! * `#` style: a run of N `#` is the number zero-padded to N digits.
//! * Exactly one placeholder, in the **file name**: the folder part of the
//!   pattern is taken literally (so folders may contain `%` or `#`).
//! * Numbers are ≥ 0; a number wider than the padding is written in full,
//!   as printf does.
//! * A file matches only if it is spelled exactly as the pattern would spell
//!   its number: with `%04d`, `frame_0007.exr` is frame 7 but
//!   `frame_00007.exr` and `frame_7.exr` are not frames of the sequence.

use super::IoError;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// A parsed frame file name pattern (see the [module docs](self)).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FramePattern {
    original: String,
    dir: PathBuf,
    prefix: String,
    suffix: String,
    /// Zero-padding width; 0 or 1 = no padding.
    width: usize,
}

/// The widest zero padding accepted (u64 has at most 20 digits).
const MAX_WIDTH: usize = 18;

impl FramePattern {
    /// Parses a pattern such as `out/frame_%04d.exr` or `out/frame_####.exr`.
    pub fn parse(pattern: &str) -> Result<Self, IoError> {
        let err = |reason: String| IoError::Pattern {
            pattern: pattern.to_string(),
            reason,
        };
        let path = Path::new(pattern);
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .filter(|_| !pattern.ends_with(std::path::MAIN_SEPARATOR) && !pattern.ends_with('/'))
            .ok_or_else(|| err("it has no file name part".into()))?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();

        let mut prefix = String::new();
        let mut suffix = String::new();
        let mut width: Option<usize> = None;
        let chars: Vec<char> = name.chars().collect();
        let mut i = 0;
        let placeholder_twice =
            || err("it has more than one frame number placeholder (%d, %0Nd or #…#)".into());
        while i < chars.len() {
            let out = if width.is_none() {
                &mut prefix
            } else {
                &mut suffix
            };
            match chars[i] {
                '%' => {
                    let rest: String = chars[i + 1..].iter().collect();
                    if rest.starts_with('%') {
                        out.push('%');
                        i += 2;
                        continue;
                    }
                    let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
                    if rest[digits.len()..].starts_with('d') {
                        if width.is_some() {
                            return Err(placeholder_twice());
                        }
                        let w = if digits.is_empty() {
                            0
                        } else if digits.starts_with('0') {
                            digits.parse::<usize>().unwrap_or(usize::MAX)
                        } else {
                            return Err(err(format!(
                                "'%{digits}d' pads with spaces, which file names should not \
                                 have; use '%0{digits}d' for zero padding"
                            )));
                        };
                        if w > MAX_WIDTH {
                            return Err(err(format!(
                                "padding {w} is wider than {MAX_WIDTH} digits"
                            )));
                        }
                        if w == 0 && !digits.is_empty() {
                            return Err(err("'%0d' has no width; use '%d' or '%04d'".into()));
                        }
                        width = Some(w);
                        i += 1 + digits.len() + 1;
                    } else {
                        return Err(err(format!(
                            "'%{}' is not supported; use %d, %0Nd (e.g. %04d) or %% for a literal %",
                            rest.chars().take(digits.len() + 1).collect::<String>()
                        )));
                    }
                }
                '#' => {
                    if width.is_some() {
                        return Err(placeholder_twice());
                    }
                    let n = chars[i..].iter().take_while(|&&c| c == '#').count();
                    if n > MAX_WIDTH {
                        return Err(err(format!("padding {n} is wider than {MAX_WIDTH} digits")));
                    }
                    width = Some(n);
                    i += n;
                }
                c => {
                    out.push(c);
                    i += 1;
                }
            }
        }
        let width = width.ok_or_else(|| {
            err("the file name has no frame number placeholder: use %04d, %d or ####".into())
        })?;
        Ok(FramePattern {
            original: pattern.to_string(),
            dir,
            prefix,
            suffix,
            width,
        })
    }

    /// The pattern as given.
    pub fn as_str(&self) -> &str {
        &self.original
    }

    /// The folder of the frames (empty for the current folder).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The folder to list: the pattern's folder, or `.`.
    fn list_dir(&self) -> &Path {
        if self.dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            &self.dir
        }
    }

    /// The zero-padding width (0 = none).
    pub fn width(&self) -> usize {
        self.width
    }

    /// The file name extension, lower case, without the dot (`"exr"`).
    pub fn extension(&self) -> Option<String> {
        Path::new(&self.suffix)
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .or_else(|| {
                // "frame_%04d.exr": the suffix is ".exr", which Path sees as a stem.
                self.suffix
                    .strip_prefix('.')
                    .filter(|s| !s.contains('.'))
                    .map(str::to_ascii_lowercase)
            })
    }

    /// The file name of frame `number`.
    pub fn file_name(&self, number: u64) -> String {
        format!(
            "{}{:0w$}{}",
            self.prefix,
            number,
            self.suffix,
            w = self.width
        )
    }

    /// The path of frame `number`.
    pub fn path(&self, number: u64) -> PathBuf {
        self.dir.join(self.file_name(number))
    }

    /// The frame number of a file name, if the pattern spells that number so.
    pub fn number_of(&self, file_name: &str) -> Option<u64> {
        let digits = file_name
            .strip_prefix(&self.prefix)?
            .strip_suffix(&self.suffix)?;
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        let n: u64 = digits.parse().ok()?;
        (self.file_name(n) == file_name).then_some(n)
    }

    /// The numbers of the files in the folder that match the pattern.
    pub fn scan(&self) -> Result<BTreeSet<u64>, IoError> {
        let dir = self.list_dir();
        let entries = std::fs::read_dir(dir).map_err(|e| IoError::open(dir, e))?;
        let mut found = BTreeSet::new();
        for entry in entries {
            let entry = entry.map_err(|e| IoError::open(dir, e))?;
            if let Some(n) = entry.file_name().to_str().and_then(|n| self.number_of(n)) {
                found.insert(n);
            }
        }
        Ok(found)
    }
}

impl std::fmt::Display for FramePattern {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.original)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> FramePattern {
        FramePattern::parse(s).unwrap()
    }

    #[test]
    fn spelling() {
        assert_eq!(p("frame_%04d.exr").file_name(7), "frame_0007.exr");
        assert_eq!(p("frame_%04d.exr").file_name(12345), "frame_12345.exr");
        assert_eq!(p("frame_%d.exr").file_name(7), "frame_7.exr");
        assert_eq!(p("frame_####.exr").file_name(7), "frame_0007.exr");
        assert_eq!(p("f#.exr").file_name(0), "f0.exr");
        assert_eq!(p("100%%_%03d.png").file_name(7), "100%_007.png");
        assert_eq!(p("%d").file_name(3), "3");
        assert_eq!(
            p("a/b%/c#/x.%02d.exr").path(5),
            PathBuf::from("a/b%/c#/x.05.exr")
        );
        assert_eq!(p("x.%02d.exr").dir(), Path::new(""));
        assert_eq!(p("frame_%04d.exr").extension().as_deref(), Some("exr"));
        assert_eq!(p("frame_%04d.EXR").extension().as_deref(), Some("exr"));
        assert_eq!(p("a.b/f_####.hdr").extension().as_deref(), Some("hdr"));
        assert_eq!(p("f_%d").extension(), None);
    }

    #[test]
    fn matching() {
        let f = p("frame_%04d.exr");
        assert_eq!(f.number_of("frame_0007.exr"), Some(7));
        assert_eq!(f.number_of("frame_12345.exr"), Some(12345));
        assert_eq!(f.number_of("frame_00007.exr"), None);
        assert_eq!(f.number_of("frame_7.exr"), None);
        assert_eq!(f.number_of("frame_000a.exr"), None);
        assert_eq!(f.number_of("frame_.exr"), None);
        assert_eq!(f.number_of("frame_0007.exr.tmp"), None);
        let d = p("f%d.exr");
        assert_eq!(d.number_of("f0.exr"), Some(0));
        assert_eq!(d.number_of("f01.exr"), None);
        assert_eq!(d.number_of("f99999999999999999999999.exr"), None);
    }

    #[test]
    fn rejected() {
        for bad in [
            "frame.exr",
            "frame_%4d.exr",
            "frame_%s.exr",
            "frame_%0d.exr",
            "frame_%04d_%04d.exr",
            "frame_##_%d.exr",
            "f_%019d.exr",
            "f_###################.exr",
            "out/",
            "frame_%",
            "frame_%04",
        ] {
            let e = FramePattern::parse(bad).unwrap_err();
            assert!(e.to_string().contains(bad), "{e}");
        }
    }
}

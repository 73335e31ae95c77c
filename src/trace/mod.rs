//! Traces: the per-frame adaptation state a run writes (one CSV row per
//! frame), read back for regression runs (`diff`) and plots.

pub mod diff;
pub mod frames;
pub mod plot;
pub mod regress;
pub mod sheet;
mod write;

pub use write::{COLUMNS, TraceFile, TraceRow, TraceWriter};

pub use crate::io::timestamps::{MAX_CSV_LINE_BYTES, MAX_CSV_ROWS};
use crate::io::timestamps::{line_too_long, too_many_rows};
use std::path::{Path, PathBuf};

/// A trace that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    #[error("{}: cannot read: {source}", path.display())]
    Open {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}:{line}: {reason}", path.display())]
    Format {
        path: PathBuf,
        line: usize,
        reason: String,
    },
}

/// A trace read from CSV: named columns, one row per frame, in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    pub path: PathBuf,
    pub columns: Vec<String>,
    /// Numeric value of every cell (`None` for text cells such as `kernel`).
    pub values: Vec<Vec<Option<f64>>>,
    /// The raw text of every cell.
    pub text: Vec<Vec<String>>,
}

impl Trace {
    /// Reads a trace; needs at least the `pts_s` column.
    pub fn read(path: &Path) -> Result<Trace, TraceError> {
        let s = std::fs::read_to_string(path).map_err(|source| TraceError::Open {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&s, path)
    }

    /// Parses trace text (`path` is used in messages). Lines are limited to
    /// [`MAX_CSV_LINE_BYTES`] and data rows to [`MAX_CSV_ROWS`], like
    /// timestamps files.
    pub fn parse(s: &str, path: &Path) -> Result<Trace, TraceError> {
        Self::parse_limited(s, path, MAX_CSV_ROWS)
    }

    /// [`Trace::parse`] with at most `max_rows` data rows.
    pub(crate) fn parse_limited(
        s: &str,
        path: &Path,
        max_rows: usize,
    ) -> Result<Trace, TraceError> {
        let err = |line: usize, reason: String| TraceError::Format {
            path: path.to_path_buf(),
            line,
            reason,
        };
        let mut lines = s.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let (h, header) = lines
            .next()
            .ok_or_else(|| err(1, "empty file: expected a header line".into()))?;
        if header.len() > MAX_CSV_LINE_BYTES {
            return Err(err(h + 1, line_too_long(header.len())));
        }
        let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
        if !columns.iter().any(|c| c == "pts_s") {
            return Err(err(
                1,
                format!("no `pts_s` column in the header '{header}'"),
            ));
        }
        let mut values = Vec::new();
        let mut text = Vec::new();
        for (i, line) in lines {
            if line.len() > MAX_CSV_LINE_BYTES {
                return Err(err(i + 1, line_too_long(line.len())));
            }
            if values.len() == max_rows {
                return Err(err(i + 1, too_many_rows(max_rows)));
            }
            let cells: Vec<String> = line.split(',').map(|c| c.trim().to_string()).collect();
            if cells.len() != columns.len() {
                return Err(err(
                    i + 1,
                    format!("{} fields, the header has {}", cells.len(), columns.len()),
                ));
            }
            values.push(cells.iter().map(|c| c.parse::<f64>().ok()).collect());
            text.push(cells);
        }
        let t = Trace {
            path: path.to_path_buf(),
            columns,
            values,
            text,
        };
        let pts = t.column("pts_s").unwrap_or(0);
        for (r, row) in t.values.iter().enumerate() {
            match row[pts] {
                Some(v) if v.is_finite() => {}
                _ => {
                    return Err(err(
                        r + 2,
                        format!("pts_s '{}' is not a time in seconds", t.text[r][pts]),
                    ));
                }
            }
        }
        Ok(t)
    }

    /// The index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    pub fn len(&self) -> usize {
        self.values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The numeric value at (row, column name).
    pub fn get(&self, row: usize, name: &str) -> Option<f64> {
        self.values
            .get(row)?
            .get(self.column(name)?)
            .copied()
            .flatten()
    }

    /// Presentation times of every row, seconds.
    pub fn times(&self) -> Vec<f64> {
        (0..self.len())
            .map(|r| self.get(r, "pts_s").unwrap_or(f64::NAN))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_over_the_limit_are_refused() {
        let text = "pts_s,x\n0,1\n\n1,2\n2,3\n";
        let p = Path::new("t.csv");
        assert_eq!(Trace::parse_limited(text, p, 3).unwrap().len(), 3);
        let e = Trace::parse_limited(text, p, 2).unwrap_err().to_string();
        assert_eq!(e, "t.csv:5: more than 2 data rows (MAX_CSV_ROWS)");
    }
}

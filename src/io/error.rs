//! Errors of frame I/O. Every message names the file, and the frame and
//! field where that is known.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error("{}: cannot open", path.display())]
    Open {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: not a readable {format} file: {reason}", path.display())]
    Decode {
        path: PathBuf,
        format: &'static str,
        reason: String,
    },
    #[error("{}: {what} '{found}' is not supported (supported: {supported})", path.display())]
    Unsupported {
        path: PathBuf,
        what: &'static str,
        found: String,
        supported: &'static str,
    },
    #[error("{}: attribute '{field}': {reason}", path.display())]
    Attribute {
        path: PathBuf,
        field: &'static str,
        reason: String,
    },
    #[error("{}: cannot write: {reason}", path.display())]
    Write { path: PathBuf, reason: String },
}

impl IoError {
    pub fn open(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        IoError::Open {
            path: path.into(),
            source,
        }
    }

    pub fn write(path: impl Into<PathBuf>, reason: impl ToString) -> Self {
        IoError::Write {
            path: path.into(),
            reason: reason.to_string(),
        }
    }
}

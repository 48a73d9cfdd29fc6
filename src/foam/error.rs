//! Errors of the file language: every one names a file, a 1-based line and column, and what went wrong.

use std::fmt;
use std::path::{Path, PathBuf};

use super::value::Pos;

/// An error tied to a place in a file.
#[derive(Debug, Clone)]
pub struct FoamError {
    /// The file, if known.
    pub file: Option<PathBuf>,
    /// 1-based line (0 when unknown).
    pub line: u32,
    /// 1-based column (0 when unknown).
    pub col: u32,
    /// What went wrong and what is accepted.
    pub message: String,
    /// The offending source line, for a caret display.
    pub source_line: Option<String>,
}

impl FoamError {
    /// An error at a position.
    pub fn at(pos: &Pos, message: impl Into<String>) -> Self {
        FoamError {
            file: pos.path().map(Path::to_path_buf),
            line: pos.line,
            col: pos.col,
            message: message.into(),
            source_line: None,
        }
    }

    /// An error about a whole file (e.g. it cannot be opened).
    pub fn file(path: &Path, message: impl Into<String>) -> Self {
        FoamError {
            file: Some(path.to_path_buf()),
            line: 0,
            col: 0,
            message: message.into(),
            source_line: None,
        }
    }

    /// An error with no file.
    pub fn msg(message: impl Into<String>) -> Self {
        FoamError {
            file: None,
            line: 0,
            col: 0,
            message: message.into(),
            source_line: None,
        }
    }

    /// Attaches the offending source line.
    pub fn with_source_line(mut self, line: impl Into<String>) -> Self {
        self.source_line = Some(line.into());
        self
    }
}

impl fmt::Display for FoamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let file = self
            .file
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "<input>".into());
        if self.line > 0 {
            write!(f, "{}:{}:{}: {}", file, self.line, self.col, self.message)?;
        } else if self.file.is_some() {
            write!(f, "{}: {}", file, self.message)?;
        } else {
            write!(f, "{}", self.message)?;
        }
        if let Some(src) = &self.source_line {
            let caret = " ".repeat(self.col.saturating_sub(1) as usize);
            write!(f, "\n    {}\n    {}^", src.trim_end(), caret)?;
        }
        Ok(())
    }
}

impl std::error::Error for FoamError {}

/// Result with a [`FoamError`].
pub type FoamResult<T> = Result<T, FoamError>;

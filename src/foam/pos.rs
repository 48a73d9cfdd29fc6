//! Where something was read: the position every value and error of the file language carries.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where something was read: file, 1-based line and column.
#[derive(Clone, Debug, Default)]
pub struct Pos {
    /// The file; `None` for text that came from memory.
    pub file: Option<Arc<PathBuf>>,
    /// 1-based line.
    pub line: u32,
    /// 1-based column (in characters of the line).
    pub col: u32,
    /// The file lies outside the case directory and OpenFOAM's etc folder (reached by `#include`):
    /// errors at this position give the place and the reason, never the file's content.
    pub foreign: bool,
}

impl Pos {
    /// A position in `file`.
    pub fn new(file: Option<Arc<PathBuf>>, line: u32, col: u32) -> Self {
        Pos {
            file,
            line,
            col,
            foreign: false,
        }
    }

    /// The file path, or `<input>` when the text did not come from a file.
    pub fn file_display(&self) -> String {
        match &self.file {
            Some(f) => f.display().to_string(),
            None => "<input>".to_string(),
        }
    }

    /// The file this position is in.
    pub fn path(&self) -> Option<&Path> {
        self.file.as_deref().map(|p| p.as_path())
    }
}

impl fmt::Display for Pos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file_display(), self.line, self.col)
    }
}

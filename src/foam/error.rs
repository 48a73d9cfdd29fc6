//! Errors of the file language: every one names a file, a 1-based line and column, and what went wrong.

use std::fmt;
use std::path::{Path, PathBuf};

use super::pos::Pos;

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
    /// The offending source line (or the part of it around the place), for a caret display.
    pub source_line: Option<String>,
    /// 1-based column of the place in `source_line`.
    pub source_col: u32,
    /// The place is in a file outside the case and OpenFOAM's etc (see [`Pos::foreign`]): the message
    /// has had its quoted fragments removed and no source line is shown.
    pub foreign: bool,
}

/// Replaces every quoted fragment (`'...'` or `"..."`) of a message by `'...'`, so that an error about
/// a foreign file keeps its reason but none of the file's text.
pub fn redact(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut quote: Option<char> = None;
    let mut frag = String::new();
    for c in message.chars() {
        match quote {
            Some(q) if c == q => {
                // A quoted punctuation mark is the message's own text (`missing ';'`).
                if !(frag.chars().count() == 1 && frag.chars().all(|c| ";{}()[]".contains(c))) {
                    frag = "...".into();
                }
                out.push_str(&frag);
                out.push(c);
                frag.clear();
                quote = None;
            }
            Some(_) => frag.push(c),
            None if c == '\'' || c == '"' => {
                out.push(c);
                quote = Some(c);
            }
            None => out.push(c),
        }
    }
    if quote.is_some() {
        out.push_str("...");
    }
    out
}

impl FoamError {
    /// An error at a position.
    pub fn at(pos: &Pos, message: impl Into<String>) -> Self {
        let message = message.into();
        FoamError {
            file: pos.path().map(Path::to_path_buf),
            line: pos.line,
            col: pos.col,
            message: if pos.foreign {
                redact(&message)
            } else {
                message
            },
            source_line: None,
            source_col: 0,
            foreign: pos.foreign,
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
            source_col: 0,
            foreign: false,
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
            source_col: 0,
            foreign: false,
        }
    }

    /// Attaches the offending source line (or the part of it around the place) and the place's
    /// 1-based column in it; nothing for a foreign file.
    pub fn with_source_line(mut self, line: impl Into<String>, col: usize) -> Self {
        if !self.foreign {
            self.source_line = Some(line.into());
            self.source_col = col as u32;
        }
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
            let caret = " ".repeat(self.source_col.saturating_sub(1) as usize);
            write!(f, "\n    {}\n    {}^", src.trim_end(), caret)?;
        }
        Ok(())
    }
}

impl std::error::Error for FoamError {}

/// Result with a [`FoamError`].
pub type FoamResult<T> = Result<T, FoamError>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn redaction_keeps_the_reason_not_the_text() {
        assert_eq!(
            redact("expected a keyword, found 'root:x:0:0'"),
            "expected a keyword, found '...'"
        );
        assert_eq!(redact("a \"b\" c 'd"), "a \"...\" c '...");
        assert_eq!(redact("missing ';' after 'x'"), "missing ';' after '...'");
        let mut pos = Pos::new(None, 3, 1);
        pos.foreign = true;
        let e = FoamError::at(&pos, "bad 'secret'").with_source_line("secret line", 1);
        assert_eq!(e.to_string(), "<input>:3:1: bad '...'");
    }
}

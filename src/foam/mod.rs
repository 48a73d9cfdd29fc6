//! The OpenFOAM file language and nothing else: lexing, parsing, directives and macros, binary lists,
//! gzip, writing. Knows no physics.
//!
//! ```no_run
//! let f = coarsefoam::foam::read_file(std::path::Path::new("system/controlDict")).unwrap();
//! let end = f.body.scalar("endTime").unwrap();
//! ```

pub mod error;
pub mod file;
pub mod lex;
pub mod parse;
pub mod pos;
pub mod value;
pub mod write;

pub use error::{FoamError, FoamResult};
pub use file::FoamFile;
pub use pos::Pos;
pub use value::{Dict, Dims, Entry, Item, Key, List, Value};

use std::path::Path;

/// Reads and parses a file; if `path` is absent and `path.gz` exists, reads that transparently.
/// `#include` paths are resolved relative to the file's directory.
pub fn read_file(path: &Path) -> FoamResult<FoamFile> {
    let bytes = parse::read_bytes(path)?;
    parse::parse_bytes(&bytes, Some(path))
}

/// Parses text (ASCII format); `file` names it in errors and resolves `#include`.
pub fn parse_str(text: &str, file: Option<&Path>) -> FoamResult<FoamFile> {
    parse::parse_bytes(text.as_bytes(), file)
}

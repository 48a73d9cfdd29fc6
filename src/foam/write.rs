//! Writing files in OpenFOAM's own style: banner, FoamFile header, indentation, `N{value}` uniform lists,
//! writePrecision, ASCII or binary, optional gzip, atomically.

use std::path::Path;

use super::{FoamFile, FoamResult};

/// ASCII or binary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Format {
    /// Text.
    #[default]
    Ascii,
    /// Raw little-endian numeric lists (`arch "LSB;label=32;scalar=64"`).
    Binary,
}

/// How to write.
#[derive(Clone, Copy, Debug)]
pub struct WriteOptions {
    /// ASCII or binary.
    pub format: Format,
    /// Significant digits for scalars (controlDict `writePrecision`, default 6).
    pub precision: usize,
    /// gzip the file (`writeCompression on`); the name gets `.gz`.
    pub compress: bool,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions {
            format: Format::Ascii,
            precision: 6,
            compress: false,
        }
    }
}

/// The file as text (ASCII format only; binary lists need [`to_bytes`]).
pub fn to_string(file: &FoamFile, opts: &WriteOptions) -> String {
    let _ = (file, opts);
    unimplemented!("being written: foam writer")
}

/// The file as bytes in the chosen format.
pub fn to_bytes(file: &FoamFile, opts: &WriteOptions) -> Vec<u8> {
    let _ = (file, opts);
    unimplemented!("being written: foam writer")
}

/// Writes `file` to `path` (plus `.gz` when compressing) through a temporary file and a rename, so a
/// reader never sees a half-written file.
pub fn write_file(path: &Path, file: &FoamFile, opts: &WriteOptions) -> FoamResult<()> {
    let _ = (path, file, opts);
    unimplemented!("being written: foam writer")
}

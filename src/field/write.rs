//! Field files in OpenFOAM v1912's exact ASCII layout: two blank lines before `internalField`, long
//! lists as `List<T> ` newline count newline `(` one value per line `)` newline `;`, short ones
//! (up to 10 values) on one line, an empty one as `nonuniform 0()`. Binary files go through the
//! generic writer.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use super::value::FieldValue;
use crate::foam::write::{Format, WriteOptions, fmt_scalar, to_string, write_atomic, write_file};
use crate::foam::{Dims, FoamError, FoamFile, FoamResult};

/// OpenFOAM's `shortListLen`.
const SHORT_LIST: usize = 10;

fn push_value<T: FieldValue>(x: &T, p: usize, out: &mut String) {
    if T::N == 1 {
        fmt_scalar(x.cmpt(0), p, out);
    } else {
        out.push('(');
        for d in 0..T::N {
            if d > 0 {
                out.push(' ');
            }
            fmt_scalar(x.cmpt(d), p, out);
        }
        out.push(')');
    }
}

/// Appends `uniform v` / `nonuniform List<T> ...` (without the `;`) as OpenFOAM writes it.
pub fn push_field<T: FieldValue>(v: &[T], p: usize, out: &mut String) {
    if let Some(first) = v.first()
        && v.iter().all(|x| x == first)
    {
        out.push_str("uniform ");
        push_value(first, p, out);
        return;
    }
    if v.is_empty() {
        out.push_str("nonuniform 0()");
        return;
    }
    out.push_str("nonuniform List<");
    out.push_str(T::TYPE);
    out.push_str("> ");
    if v.len() <= SHORT_LIST {
        out.push_str(&v.len().to_string());
        out.push('(');
        for (i, x) in v.iter().enumerate() {
            if i > 0 {
                out.push(' ');
            }
            push_value(x, p, out);
        }
        out.push(')');
    } else {
        out.push('\n');
        out.push_str(&v.len().to_string());
        out.push_str("\n(\n");
        for x in v {
            push_value(x, p, out);
            out.push('\n');
        }
        out.push_str(")\n");
    }
}

/// `key` padded to OpenFOAM's 16-column keyword field at `indent` spaces.
pub fn push_key(key: &str, indent: usize, out: &mut String) {
    for _ in 0..indent {
        out.push(' ');
    }
    out.push_str(key);
    let pad = if key.len() < 15 { 16 - key.len() } else { 1 };
    for _ in 0..pad {
        out.push(' ');
    }
}

fn dims_text(d: &Dims) -> String {
    match d {
        Dims::Numeric(v) => {
            let mut s = String::from("[");
            for (i, x) in v.iter().enumerate() {
                if i > 0 {
                    s.push(' ');
                }
                fmt_scalar(*x, 0, &mut s);
            }
            s.push(']');
            s
        }
        Dims::Symbolic(t) => format!("[{t}]"),
    }
}

/// One patch's entries after `type`, in the order they are written.
pub enum PatchEntry<'a, T> {
    /// `value` or `gradient` and its values.
    Field(&'static str, &'a [T]),
    /// A keyword and a word (`phi phi.air;`).
    Word(&'static str, &'a str),
    /// A keyword and a word written before `type` (v1912's `lowReCorrection` of
    /// epsilonWallFunction).
    Before(&'static str, &'a str),
}

/// Everything the layout needs of one field file.
pub struct FieldText<'a, T> {
    /// `volScalarField`, `surfaceScalarField`, ...
    pub class: &'a str,
    /// Object name.
    pub object: &'a str,
    /// Time directory name.
    pub location: &'a str,
    /// Dimensions.
    pub dims: &'a Dims,
    /// Write `oriented oriented;` (fluxes).
    pub oriented: bool,
    /// Cell or internal-face values.
    pub internal: &'a [T],
    /// Per patch: name, type, entries.
    pub patches: Vec<(&'a str, &'a str, Vec<PatchEntry<'a, T>>)>,
}

/// Writes the field file atomically (with `.gz` when compressing); returns the path written.
pub fn write_field<T: FieldValue>(
    path: &Path,
    f: &FieldText<T>,
    generic: &dyn Fn() -> FoamFile,
    opts: &WriteOptions,
) -> FoamResult<PathBuf> {
    if opts.format == Format::Binary {
        return write_file(path, &generic(), opts);
    }
    let p = opts.precision;
    let head = FoamFile::new(f.class, f.object, Some(f.location));
    let head_text = to_string(&head, opts);
    // The generic writer's header part ends with the separator line and one blank line.
    let cut = head_text
        .find("// * * *")
        .and_then(|i| head_text[i..].find('\n').map(|j| i + j + 1))
        .unwrap_or(head_text.len());
    let mut s = String::with_capacity(64 * f.internal.len() + 2048);
    s.push_str(&head_text[..cut]);
    s.push('\n');
    push_key("dimensions", 0, &mut s);
    s.push_str(&dims_text(f.dims));
    s.push_str(";\n");
    if f.oriented {
        push_key("oriented", 0, &mut s);
        s.push_str("oriented;\n");
    }
    s.push_str("\n\n");
    push_key("internalField", 0, &mut s);
    push_field(f.internal, p, &mut s);
    s.push_str(";\n\nboundaryField\n{\n");
    for (name, ty, entries) in &f.patches {
        s.push_str("    ");
        s.push_str(name);
        s.push_str("\n    {\n");
        for e in entries {
            if let PatchEntry::Before(k, w) = e {
                push_key(k, 8, &mut s);
                s.push_str(w);
                s.push_str(";\n");
            }
        }
        push_key("type", 8, &mut s);
        s.push_str(ty);
        s.push_str(";\n");
        for e in entries {
            match e {
                PatchEntry::Field(k, v) => {
                    push_key(k, 8, &mut s);
                    push_field(v, p, &mut s);
                }
                PatchEntry::Word(k, w) => {
                    push_key(k, 8, &mut s);
                    s.push_str(w);
                }
                PatchEntry::Before(..) => continue,
            }
            s.push_str(";\n");
        }
        s.push_str("    }\n");
    }
    s.push_str("}\n\n\n");
    s.push_str("// ************************************************************************* //\n");
    let bytes = s.into_bytes();
    if opts.compress {
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        gz.write_all(&bytes)
            .map_err(|e| FoamError::file(path, format!("gzip failed: {e}")))?;
        let data = gz
            .finish()
            .map_err(|e| FoamError::file(path, format!("gzip failed: {e}")))?;
        let mut gzp = path.as_os_str().to_os_string();
        gzp.push(".gz");
        let gzp = PathBuf::from(gzp);
        write_atomic(&gzp, &data)?;
        Ok(gzp)
    } else {
        write_atomic(path, &bytes)?;
        Ok(path.to_path_buf())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn list_layouts() {
        let mut s = String::new();
        push_field(&[1.0, 1.0], 6, &mut s);
        assert_eq!(s, "uniform 1");
        s.clear();
        push_field(&[0.5, 0.25], 6, &mut s);
        assert_eq!(s, "nonuniform List<scalar> 2(0.5 0.25)");
        s.clear();
        push_field::<f64>(&[], 6, &mut s);
        assert_eq!(s, "nonuniform 0()");
        s.clear();
        let v: Vec<Vector3<f64>> = (0..11).map(|i| Vector3::new(i as f64, 0.0, 1.0)).collect();
        push_field(&v, 6, &mut s);
        assert!(
            s.starts_with("nonuniform List<vector> \n11\n(\n(0 0 1)\n(1 0 1)\n"),
            "{s}"
        );
        assert!(s.ends_with("(10 0 1)\n)\n"), "{s}");
    }
}

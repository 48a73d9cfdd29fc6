//! Exact restarts from rounded time directories. A time directory written in ASCII keeps
//! `writePrecision` significant digits (8 in the tutorials), so a run restarted from it does not
//! continue the run that wrote it. In the default mode, a run writing ASCII below round-trip
//! precision also writes every file of the time directory again, at round-trip precision, under
//! `<time>/uniform/coarsefoam/` (same names, same layout), with a manifest of the rounded files'
//! hashes. A restart reads that copy when every rounded file is still the one the run wrote, and the
//! rounded files otherwise (a field edited or mapped since: the edit wins, and the log says so).
//! MPPICFoam, ParaView and foamToVTK read only the rounded files; `uniform/` sub-directories are
//! ignored by them.

use std::path::{Path, PathBuf};

use super::{Case, TimeDir};
use crate::compat::Quirks;
use crate::foam::write::{Format, WriteOptions, write_file};
use crate::foam::{self, FoamError, FoamFile, FoamResult, Item, List};

/// Where the exact copy lives inside a time directory.
pub const EXACT_DIR: &str = "uniform/coarsefoam";

/// The manifest's name inside [`EXACT_DIR`].
const MANIFEST: &str = "manifest";

/// Whether files written with `opts` lose digits: ASCII below 17 significant digits (precision 0
/// is the shortest round-trip form).
pub fn needs_copy(opts: &WriteOptions) -> bool {
    opts.format == Format::Ascii && opts.precision != 0 && opts.precision < 17
}

/// Whether a run in a mode with `quirks` writes the exact copy beside files written with `opts`:
/// when they lose digits, except with [`Quirks::restart_from_rounded`] (v1912 writes the rounded
/// files only).
pub fn writes_copy(opts: &WriteOptions, quirks: &Quirks) -> bool {
    !quirks.restart_from_rounded && needs_copy(opts)
}

/// The directory a run in a mode with `quirks` starts from: [`restart_dir`] of the case's start
/// directory (with its log line), or the start directory itself with
/// [`Quirks::restart_from_rounded`].
pub fn start_dir(case: &Case, quirks: &Quirks) -> FoamResult<(PathBuf, Option<String>)> {
    if quirks.restart_from_rounded {
        Ok((case.start_dir(), None))
    } else {
        restart_dir(&case.start_dir())
    }
}

/// The options of the exact copy: `opts` at round-trip precision.
pub fn copy_options(opts: &WriteOptions) -> WriteOptions {
    WriteOptions {
        precision: 0,
        ..*opts
    }
}

/// The view of `td` that the exact copy is written into.
pub fn copy_dir(td: &TimeDir) -> TimeDir {
    td.nested(EXACT_DIR)
}

/// FNV-1a, 64 bits: a file's identity in the manifest (not a security measure; it tells an edited
/// file from the written one).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Every file under `root` outside [`EXACT_DIR`], as paths relative to `root` with `/`, sorted.
fn rounded_files(root: &Path) -> FoamResult<Vec<String>> {
    let skip = root.join(EXACT_DIR);
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        if d == skip {
            continue;
        }
        let rd = std::fs::read_dir(&d)
            .map_err(|e| FoamError::file(&d, format!("cannot list directory: {e}")))?;
        for e in rd.flatten() {
            let p = e.path();
            match e.file_type() {
                Ok(t) if t.is_dir() => stack.push(p),
                Ok(t) if t.is_file() => {
                    if let Ok(rel) = p.strip_prefix(root) {
                        let parts: Vec<String> = rel
                            .components()
                            .map(|c| c.as_os_str().to_string_lossy().into_owned())
                            .collect();
                        out.push(parts.join("/"));
                    }
                }
                _ => {}
            }
        }
    }
    out.sort();
    Ok(out)
}

fn hash_of(path: &Path) -> FoamResult<String> {
    let bytes =
        std::fs::read(path).map_err(|e| FoamError::file(path, format!("cannot read: {e}")))?;
    Ok(format!("{:016x}", fnv1a(&bytes)))
}

/// Writes the manifest of `td` (after its rounded files and its exact copy are written): each
/// rounded file's path and hash.
pub fn write_manifest(td: &TimeDir, time_name: &str) -> FoamResult<()> {
    let root = td.path("")?;
    let mut items = Vec::new();
    for rel in rounded_files(&root)? {
        let h = hash_of(&root.join(&rel))?;
        items.push(Item::Str(rel));
        items.push(Item::Str(h));
    }
    let mut f = FoamFile::new(
        "dictionary",
        MANIFEST,
        Some(&format!("{time_name}/{EXACT_DIR}")),
    );
    f.body = foam::parse_str("files ();\n", None)?.body;
    if let Some(e) = f.body.get_exact_mut("files") {
        e.value = foam::Value::Stream(vec![Item::List(List::Items(items))]);
    }
    let opts = WriteOptions {
        format: Format::Ascii,
        precision: 0,
        compress: false,
    };
    write_file(&td.path(&format!("{EXACT_DIR}/{MANIFEST}"))?, &f, &opts)?;
    Ok(())
}

/// Where a restart from `start_dir` reads its state: the exact copy if it is there and every
/// rounded file the manifest lists is unchanged, else `start_dir`. The second value is a line for
/// the log when a copy was there but not used (naming the first changed file).
pub fn restart_dir(start_dir: &Path) -> FoamResult<(PathBuf, Option<String>)> {
    let copy = start_dir.join(EXACT_DIR);
    let manifest = copy.join(MANIFEST);
    if !manifest.is_file() {
        return Ok((start_dir.to_path_buf(), None));
    }
    let f = foam::read_file(&manifest)?;
    let e = f
        .body
        .get("files")
        .ok_or_else(|| FoamError::file(&manifest, "keyword 'files' is missing"))?;
    let bad = || {
        FoamError::at(
            &e.pos,
            "'files': expected a list of (path hash) string pairs",
        )
    };
    let list = e.stream()?.iter().find_map(Item::as_list).ok_or_else(bad)?;
    let items = list.items();
    if items.len() % 2 != 0 {
        return Err(bad());
    }
    for pair in items.chunks(2) {
        let (Item::Str(rel), Item::Str(h)) = (&pair[0], &pair[1]) else {
            return Err(bad());
        };
        let p = start_dir.join(rel);
        if !p.is_file() || hash_of(&p)? != *h {
            let why = if p.is_file() { "changed" } else { "missing" };
            return Ok((
                start_dir.to_path_buf(),
                Some(format!(
                    "Restart: {} is {why} since it was written: reading the time directory's values \
                     (rounded to writePrecision), not the exact copy in {}",
                    p.display(),
                    copy.display()
                )),
            ));
        }
    }
    Ok((copy, None))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn copy_used_only_while_the_rounded_files_are_unchanged() {
        let case = std::env::temp_dir().join(format!("cf-exact-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&case);
        std::fs::create_dir_all(&case).unwrap();
        let td = TimeDir::begin(&case, "0.5").unwrap();
        std::fs::write(td.path("U").unwrap(), "rounded").unwrap();
        std::fs::write(td.path("uniform/time").unwrap(), "t").unwrap();
        let copy = copy_dir(&td);
        std::fs::write(copy.path("U").unwrap(), "exact").unwrap();
        write_manifest(&td, "0.5").unwrap();
        td.commit().unwrap();
        let start = case.join("0.5");
        let (dir, note) = restart_dir(&start).unwrap();
        assert_eq!(dir, start.join(EXACT_DIR));
        assert!(note.is_none());
        std::fs::write(start.join("U"), "edited").unwrap();
        let (dir, note) = restart_dir(&start).unwrap();
        assert_eq!(dir, start);
        assert!(note.unwrap().contains("changed"), "the log names the edit");
        std::fs::remove_file(start.join("U")).unwrap();
        assert!(restart_dir(&start).unwrap().1.unwrap().contains("missing"));
        let _ = std::fs::remove_dir_all(&case);
    }

    #[test]
    fn copies_only_below_round_trip_precision() {
        let o = |format, precision| WriteOptions {
            format,
            precision,
            compress: false,
        };
        assert!(needs_copy(&o(Format::Ascii, 8)));
        assert!(!needs_copy(&o(Format::Ascii, 17)));
        assert!(!needs_copy(&o(Format::Ascii, 0)));
        assert!(!needs_copy(&o(Format::Binary, 8)));
    }
}

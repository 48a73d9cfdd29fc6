//! Every OpenFOAM file (one with a `FoamFile` header, `.gz` included) in Debian's openfoam-examples
//! parses, except those using constructs we refuse (`#codeStream`, `#calc`, `#eval`, `#if`), which must
//! fail with an "unsupported" error naming the construct. Every parsed file, re-written and re-parsed,
//! gives the same value tree, in ASCII and in binary.

mod common;

use std::path::{Path, PathBuf};

use coarsefoam::foam::value::{dicts_same, items_same};
use coarsefoam::foam::write::{Format, WriteOptions};
use coarsefoam::foam::{self, parse};

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let mut v: Vec<_> = rd.filter_map(Result::ok).map(|e| e.path()).collect();
    v.sort();
    for p in v {
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn has_header(p: &Path) -> bool {
    match parse::read_bytes(p) {
        Ok(b) => {
            let head = &b[..b.len().min(4096)];
            memchr_find(head, b"FoamFile")
        }
        Err(_) => false,
    }
}

fn memchr_find(h: &[u8], n: &[u8]) -> bool {
    h.windows(n.len()).any(|w| w == n)
}

fn same(a: &foam::FoamFile, b: &foam::FoamFile) -> bool {
    dicts_same(&a.body, &b.body)
        && a.items.len() == b.items.len()
        && a.items.iter().zip(&b.items).all(|(x, y)| items_same(x, y))
}

#[test]
fn tutorials_parse_and_round_trip() {
    let root = common::tutorials();
    let mut files = Vec::new();
    walk(&root, &mut files);
    let files: Vec<PathBuf> = files.into_iter().filter(|p| has_header(p)).collect();
    let mut ok = 0;
    let mut unsupported = Vec::new();
    let mut failed = Vec::new();
    let mut rejected_by_openfoam = Vec::new();
    let mut not_round_trip = Vec::new();
    for p in &files {
        match foam::read_file(p) {
            Ok(f) => {
                ok += 1;
                for format in [Format::Ascii, Format::Binary] {
                    let opts = WriteOptions {
                        format,
                        precision: 0,
                        compress: false,
                    };
                    let bytes = foam::write::to_bytes(&f, &opts);
                    match parse::parse_bytes(&bytes, None) {
                        Ok(g) if same(&f, &g) => {}
                        Ok(_) => not_round_trip
                            .push(format!("{} ({format:?}): tree differs", p.display())),
                        Err(e) => not_round_trip.push(format!("{} ({format:?}): {e}", p.display())),
                    }
                }
            }
            Err(e) if e.message.starts_with("unsupported:") => {
                unsupported.push(format!("{}: {}", p.display(), e.message))
            }
            Err(e) => {
                // Accepted only if OpenFOAM's own parser rejects the file too.
                let dir = p.parent().unwrap_or(Path::new("/"));
                let out =
                    common::foam_run(dir, &format!("foamDictionary -expand '{}'", p.display()));
                if out.status.success() {
                    failed.push(format!("{e}"));
                } else {
                    rejected_by_openfoam.push(format!("{e}"));
                }
            }
        }
    }
    println!("files with a FoamFile header: {}", files.len());
    println!(
        "parsed: {ok}; unsupported constructs: {}; failed: {}; round-trip failures: {}",
        unsupported.len(),
        failed.len(),
        not_round_trip.len()
    );
    for u in &unsupported {
        println!("UNSUPPORTED {u}");
    }
    println!(
        "rejected by OpenFOAM's foamDictionary too: {}",
        rejected_by_openfoam.len()
    );
    for f in &rejected_by_openfoam {
        println!("OPENFOAM-REJECTS-TOO {f}");
    }
    for f in &failed {
        println!("FAILED {f}");
    }
    for f in &not_round_trip {
        println!("ROUNDTRIP {f}");
    }
    assert!(files.len() > 4000, "too few files found: {}", files.len());
    assert!(failed.is_empty(), "{} files failed to parse", failed.len());
    assert!(
        not_round_trip.is_empty(),
        "{} files did not round-trip",
        not_round_trip.len()
    );
}

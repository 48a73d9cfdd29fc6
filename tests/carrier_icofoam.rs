//! icoFoam's cavity tutorial run by Debian's blockMesh + icoFoam and by coarsefoam (mesh + run):
//! U, p and phi at every written time compared relative to each field's maximum. With every solver
//! at tolerance 1e-12 and relTol 0 the two must agree to 1e-8; with the tutorial's own tolerances
//! within the size of those tolerances.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use coarsefoam::foam::{self, Item, List};
use common::{copy_tree, foam_run_ok, scratch, tutorials};

/// Un-gzips every `.gz` file under `dir` so that both codes and the edits below see plain text.
fn gunzip_tree(dir: &Path) {
    for e in std::fs::read_dir(dir).expect("read_dir") {
        let p = e.expect("entry").path();
        if p.is_dir() {
            gunzip_tree(&p);
        } else if p.extension().is_some_and(|x| x == "gz") {
            let mut text = String::new();
            let f = std::fs::File::open(&p).expect("open");
            std::io::Read::read_to_string(&mut flate2::read::GzDecoder::new(f), &mut text)
                .expect("gunzip");
            std::fs::write(p.with_extension(""), text).expect("write");
            std::fs::remove_file(&p).expect("rm");
        }
    }
}

fn edit(path: &Path, pairs: &[(&str, &str)]) {
    let mut s = std::fs::read_to_string(path).expect("read");
    for (re, to) in pairs {
        s = regex::Regex::new(re)
            .expect("regex")
            .replace_all(&s, *to)
            .into_owned();
    }
    std::fs::write(path, s).expect("write");
}

/// Two copies of the cavity: `(openfoam, coarsefoam)`.
fn cases(name: &str, tight: bool) -> (PathBuf, PathBuf) {
    let src = tutorials().join("incompressible/icoFoam/cavity/cavity");
    assert!(src.is_dir(), "{} missing", src.display());
    let base = scratch(name);
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        copy_tree(&src, c);
        gunzip_tree(c);
        // 16 digits in the files so the comparison sees the solution, not the write precision.
        edit(
            &c.join("system/controlDict"),
            &[(r"writePrecision\s+[^;]+;", "writePrecision 16;")],
        );
        if tight {
            edit(
                &c.join("system/fvSolution"),
                &[
                    (r"tolerance\s+[^;]+;", "tolerance 1e-12;"),
                    (r"relTol\s+[^;]+;", "relTol 0;"),
                ],
            );
        }
    }
    (a, b)
}

fn run_both(a: &Path, b: &Path) {
    foam_run_ok(a, "blockMesh");
    foam_run_ok(a, "icoFoam");
    let exe = env!("CARGO_BIN_EXE_coarsefoam");
    for sub in ["mesh", "run"] {
        let out = Command::new(exe)
            .arg(sub)
            .arg(b)
            .output()
            .expect("coarsefoam runs");
        assert!(
            out.status.success(),
            "coarsefoam {sub} failed:\n{}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// The numbers of a field's internalField (cell or internal-face values), flattened.
fn numbers(path: &Path) -> Vec<f64> {
    let f = foam::read_file(path).unwrap_or_else(|e| panic!("{e}"));
    match f.body.stream("internalField").expect("internalField") {
        [Item::Word(_), .., Item::List(l)] => match l {
            List::Scalars(_) | List::Labels(_) => l.to_scalars().expect("scalars"),
            _ => l.to_tuples(3).expect("vectors"),
        },
        other => panic!(
            "{}: expected a nonuniform field, found {other:?}",
            path.display()
        ),
    }
}

/// The worst difference of field `name` at time `t`, relative to the field's maximum in OpenFOAM.
fn worst(a: &Path, b: &Path, t: &str, name: &str) -> f64 {
    let x = numbers(&a.join(t).join(name));
    let y = numbers(&b.join(t).join(name));
    assert_eq!(x.len(), y.len(), "{t}/{name}: sizes differ");
    let max = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let d = x
        .iter()
        .zip(&y)
        .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
    d / max.max(f64::MIN_POSITIVE)
}

fn written_times(case: &Path) -> Vec<String> {
    let mut v: Vec<(f64, String)> = std::fs::read_dir(case)
        .expect("read_dir")
        .filter_map(|e| {
            let n = e.ok()?.file_name().to_string_lossy().into_owned();
            let t: f64 = n.parse().ok()?;
            (t > 0.0).then_some((t, n))
        })
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v.into_iter().map(|(_, n)| n).collect()
}

fn compare(a: &Path, b: &Path, label: &str) -> f64 {
    let times = written_times(a);
    assert_eq!(times.len(), 5, "icoFoam writes 0.1 ... 0.5");
    assert_eq!(times, written_times(b), "the same time directories");
    let mut all = 0.0f64;
    for t in &times {
        let row: Vec<String> = ["U", "p", "phi"]
            .iter()
            .map(|f| {
                let w = worst(a, b, t, f);
                all = all.max(w);
                format!("{f} {w:.3e}")
            })
            .collect();
        println!("{label} t={t}: {}", row.join(", "));
    }
    all
}

#[test]
fn cavity_equals_icofoam_at_tight_tolerances() {
    let (a, b) = cases("carrier_icofoam_tight", true);
    run_both(&a, &b);
    let w = compare(&a, &b, "tolerance 1e-12");
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

#[test]
fn cavity_near_icofoam_at_tutorial_tolerances() {
    let (a, b) = cases("carrier_icofoam_tutorial", false);
    run_both(&a, &b);
    let w = compare(&a, &b, "tutorial tolerances");
    // The tutorial stops p at 1e-6 (relTol 0.05 in the first corrector) and U at 1e-5, so a solver
    // that took a different path would differ by about that much; the bound allows it. linalg runs
    // OpenFOAM's own DIC-PCG and symGaussSeidel sequences, and the measured difference is round-off
    // (2e-15 at the time of writing).
    assert!(w < 1e-4, "worst relative difference {w:.3e}");
}

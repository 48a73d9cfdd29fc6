//! The carrier solver's output does not depend on the number of threads: the 3-D cavity
//! (`foam-cases/cavity-3d`) on 26^3 = 17576 cells, enough for the linear solvers to spread their
//! products and sums over threads (from 4 blocks of 4096 rows), run with RAYON_NUM_THREADS=1 and 2,
//! writes byte-identical files at every step, with PCG/DIC for p and with GAMG for p.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::files;

/// Cells per direction: 26^3 is above the 4 * 4096 rows where linalg goes parallel.
const N: usize = 26;

fn coarsefoam(args: &[&str], case: &Path, threads: &str) {
    let out = Command::new(env!("CARGO_BIN_EXE_coarsefoam"))
        .args(args)
        .arg(case)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .expect("run coarsefoam");
    assert!(
        out.status.success(),
        "coarsefoam {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The cavity with N^3 cells, `steps` steps of 0.04/N s, every step written at 17 digits.
fn cavity(name: &str, steps: usize, gamg: bool) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/cavity-3d");
    let case = common::scratch(name);
    common::copy_tree(&src, &case);
    let edit = |rel: &str, f: &dyn Fn(String) -> String| {
        let p = case.join(rel);
        let s = std::fs::read_to_string(&p).expect("read");
        std::fs::write(&p, f(s)).expect("write");
    };
    edit("system/blockMeshDict", &|s| {
        s.replace("n       20;", &format!("n       {N};"))
    });
    let dt = 0.04 / N as f64;
    edit("system/controlDict", &|s| {
        s.lines()
            .map(|l| {
                let key = l.split_whitespace().next().unwrap_or("");
                match key {
                    "deltaT" => format!("deltaT {dt:e};"),
                    "endTime" => format!("endTime {:e};", dt * steps as f64),
                    "writeInterval" => "writeInterval 1;".into(),
                    "writePrecision" => "writePrecision 17;".into(),
                    _ => l.to_string(),
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    });
    if gamg {
        edit("system/fvSolution", &|s| {
            s.replace(
                "solver          PCG;\n        preconditioner  DIC;",
                "solver          GAMG;\n        smoother        GaussSeidel;",
            )
        });
        let s = std::fs::read_to_string(case.join("system/fvSolution")).expect("read");
        assert!(s.contains("GAMG"), "the p solver was not switched to GAMG");
    }
    case
}

/// Runs the case in two copies with 1 and 2 threads; returns the number of files compared.
fn same_for_1_and_2_threads(name: &str, steps: usize, gamg: bool) -> usize {
    let case = cavity(name, steps, gamg);
    coarsefoam(&["mesh"], &case, "1");
    let one = common::scratch(&format!("{name}-1"));
    let two = common::scratch(&format!("{name}-2"));
    common::copy_tree(&case, &one);
    common::copy_tree(&case, &two);
    coarsefoam(&["run", "--quiet"], &one, "1");
    coarsefoam(&["run", "--quiet"], &two, "2");
    let (fa, fb) = (files(&one), files(&two));
    assert_eq!(fa, fb, "{name}: the same files");
    let mut n = 0;
    for f in &fa {
        let (a, b) = (
            std::fs::read(one.join(f)).expect("read"),
            std::fs::read(two.join(f)).expect("read"),
        );
        assert!(
            a == b,
            "{name}: {} differs between 1 and 2 threads",
            f.display()
        );
        n += 1;
    }
    let written = fa.iter().filter(|f| f.ends_with("U")).count();
    assert_eq!(
        written,
        steps + 1,
        "{name}: U at the start and at every step"
    );
    n
}

#[test]
fn cavity_pcg_same_files_for_one_and_two_threads() {
    const { assert!(N * N * N > 4 * 4096) };
    let n = same_for_1_and_2_threads("carrier-threads-pcg", 4, false);
    println!("cavity {N}^3, PCG: {n} files identical");
}

#[test]
fn cavity_gamg_same_files_for_one_and_two_threads() {
    let n = same_for_1_and_2_threads("carrier-threads-gamg", 4, true);
    println!("cavity {N}^3, GAMG: {n} files identical");
}

//! RAS turbulence against Debian's OpenFOAM v1912 on its own tutorials (read from the installed
//! openfoam-examples package at test time): kEpsilon with nutkWallFunction, kqRWallFunction and
//! epsilonWallFunction, in pimpleFoam's `RAS/pitzDaily` (50 steps) and pisoFoam's `RAS/cavity`
//! (the PISO loop, 50 steps). Every solver at tolerance 1e-12, relTol 0; U, p, phi, k, epsilon and
//! nut at every written time within 1e-8 of OpenFOAM's, relative to each field's maximum. Bad
//! turbulence input is refused with a clear message, a non-zero exit and nothing written.

mod carrier_common;

use std::path::Path;

use carrier_common::{
    compare_fields, copy_tree, edit, foam_run_ok, prepare, run_coarsefoam, scratch, tutorials,
    written_times,
};

const FIELDS: &[&str] = &["U", "p", "phi", "k", "epsilon", "nut"];

/// Copies tutorial `rel` into `base/openfoam` and `base/coarsefoam` with tight tolerances,
/// 16 digits, `end` and a write every `every` steps of `dt`.
fn two_copies(rel: &str, base: &Path, dt: &str, end: &str, every: u32) -> [std::path::PathBuf; 2] {
    let src = tutorials().join(rel);
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        prepare(&src, c, true);
        edit(
            &c.join("system/controlDict"),
            &[
                (r"\nendTime\s+[^;]+;", &format!("\nendTime {end};")),
                (r"\ndeltaT\s+[^;]+;", &format!("\ndeltaT {dt};")),
                (r"\nwriteControl\s+[^;]+;", "\nwriteControl timeStep;"),
                (
                    r"\nwriteInterval\s+[^;]+;",
                    &format!("\nwriteInterval {every};"),
                ),
                (r"\nadjustTimeStep\s+[^;]+;", "\nadjustTimeStep no;"),
            ],
        );
    }
    let text = std::fs::read_to_string(b.join("system/fvSolution")).expect("fvSolution");
    assert!(text.contains("tolerance 1e-12;") && !text.contains("relTol 0.1"));
    [a, b]
}

fn run(a: &Path, b: &Path, solver: &str) {
    foam_run_ok(a, "blockMesh");
    foam_run_ok(a, solver);
    run_coarsefoam(b, "mesh");
    run_coarsefoam(b, "run");
}

#[test]
fn pitzdaily_kepsilon_equals_pimplefoam() {
    let base = scratch("carrier_turbulence_pitzdaily");
    let [a, b] = two_copies(
        "incompressible/pimpleFoam/RAS/pitzDaily",
        &base,
        "1e-05",
        "0.0005",
        10,
    );
    run(&a, &b, "pimpleFoam");
    assert_eq!(written_times(&a).len(), 5);
    assert_eq!(written_times(&a), written_times(&b));
    let w = compare_fields(&a, &b, "pitzDaily kEpsilon", FIELDS);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
    // The wall functions are written back as v1912 writes them: the boundaryField entries
    // (types, keywords, uniform values) the same as OpenFOAM's, line for line.
    for f in ["k", "epsilon", "nut"] {
        let (x, y) = (
            entries(&a.join("0.0005").join(f)),
            entries(&b.join("0.0005").join(f)),
        );
        assert_eq!(x, y, "0.0005/{f}: boundaryField entries");
        assert!(x.iter().any(|l| l.contains("WallFunction")), "{x:?}");
    }
}

/// The lines of a field file's boundaryField that are not list values.
fn entries(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).expect("field file");
    let start = text.find("boundaryField").expect("boundaryField");
    text[start..]
        .lines()
        .filter(|l| {
            let t = l.trim();
            !(t.is_empty() || t == "(" || t == ")" || t == ";" || t.parse::<f64>().is_ok())
        })
        .map(str::to_string)
        .collect()
}

/// pitzDaily with kOmegaSST: the test writes 0/omega from 0/epsilon (inlet omega =
/// epsilon/(Cmu k), omegaWallFunction on the walls), `div(phi,omega)` and `wallDist` (meshWave)
/// in fvSchemes and omega in fvSolution's solver patterns.
#[test]
fn pitzdaily_komegasst_equals_pimplefoam() {
    let base = scratch("carrier_turbulence_pitzdaily_sst");
    let [a, b] = two_copies(
        "incompressible/pimpleFoam/RAS/pitzDaily",
        &base,
        "1e-05",
        "0.0005",
        10,
    );
    let object = regex::Regex::new(r"object\s+epsilon;").expect("re");
    for c in [&a, &b] {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(r"RASModel\s+kEpsilon;", "RASModel        kOmegaSST;")],
        );
        edit(
            &c.join("system/fvSchemes"),
            &[
                (
                    r"div\(phi,epsilon\)\s+Gauss upwind;",
                    "div(phi,epsilon) Gauss upwind;\n    div(phi,omega) Gauss upwind;",
                ),
                (
                    r"\nsnGradSchemes",
                    "\nwallDist\n{\n    method meshWave;\n}\n\nsnGradSchemes",
                ),
            ],
        );
        edit(
            &c.join("system/fvSolution"),
            &[(r"\(U\|k\|epsilon\)", "(U|k|epsilon|omega)")],
        );
        let eps = std::fs::read_to_string(c.join("0/epsilon")).expect("epsilon");
        let omega = object
            .replace(&eps, "object      omega;")
            .replace("[0 2 -3 0 0 0 0]", "[0 0 -1 0 0 0 0]")
            .replace("epsilonWallFunction", "omegaWallFunction")
            .replace("14.855", "440.15");
        std::fs::write(c.join("0/omega"), omega).expect("omega");
    }
    let text = std::fs::read_to_string(b.join("system/fvSolution")).expect("fvSolution");
    assert!(text.contains("(U|k|epsilon|omega)Final"));
    run(&a, &b, "pimpleFoam");
    assert_eq!(written_times(&a).len(), 5);
    assert_eq!(written_times(&a), written_times(&b));
    let w = compare_fields(
        &a,
        &b,
        "pitzDaily kOmegaSST",
        &["U", "p", "phi", "k", "omega", "nut"],
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
    for f in ["k", "omega", "nut"] {
        let (x, y) = (
            entries(&a.join("0.0005").join(f)),
            entries(&b.join("0.0005").join(f)),
        );
        assert_eq!(x, y, "0.0005/{f}: boundaryField entries");
    }
}

#[test]
fn piso_cavity_kepsilon_equals_pisofoam() {
    let base = scratch("carrier_turbulence_cavity");
    let [a, b] = two_copies(
        "incompressible/pisoFoam/RAS/cavity",
        &base,
        "0.005",
        "0.25",
        10,
    );
    run(&a, &b, "pisoFoam");
    assert_eq!(written_times(&a).len(), 5);
    assert_eq!(written_times(&a), written_times(&b));
    let w = compare_fields(&a, &b, "pisoFoam cavity kEpsilon", FIELDS);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// Runs coarsefoam on a meshed copy of the cavity with `change` applied; returns its stderr,
/// asserting that it failed and wrote no time directory.
fn refused(name: &str, change: &dyn Fn(&Path)) -> String {
    let base = scratch(&format!("carrier_turbulence_bad_{name}"));
    let c = base.join("case");
    copy_tree(&tutorials().join("incompressible/pisoFoam/RAS/cavity"), &c);
    carrier_common::gunzip_tree(&c);
    run_coarsefoam(&c, "mesh");
    change(&c);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coarsefoam"))
        .arg("run")
        .arg(&c)
        .output()
        .expect("coarsefoam runs");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "{name}: accepted\n{err}");
    assert!(
        written_times(&c).is_empty(),
        "{name}: wrote time directories"
    );
    err
}

#[test]
fn bad_turbulence_input_is_refused() {
    let e = refused("model", &|c| {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(r"RASModel\s+kEpsilon;", "RASModel kEpsilonX;")],
        )
    });
    assert!(
        e.contains("kEpsilonX") && e.contains("accepts: kEpsilon"),
        "{e}"
    );
    let e = refused("missing", &|c| {
        std::fs::remove_file(c.join("0/epsilon")).expect("rm epsilon")
    });
    assert!(e.contains("epsilon") && e.contains("field file"), "{e}");
    let e = refused("cmu", &|c| {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(
                r"printCoeffs\s+on;",
                "printCoeffs on; kEpsilonCoeffs { Cmu -0.09; }",
            )],
        )
    });
    assert!(e.contains("Cmu") && e.contains("positive"), "{e}");
    let e = refused("notwall", &|c| {
        edit(
            &c.join("constant/polyMesh/boundary"),
            &[(r"(movingWall\s*\{\s*type\s+)wall;", "${1}patch;")],
        )
    });
    assert!(
        e.contains("needs a wall patch") && e.contains("movingWall"),
        "{e}"
    );
    let e = refused("les", &|c| {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(r"simulationType\s+RAS;", "simulationType LES;")],
        )
    });
    assert!(e.contains("LES") && e.contains("not supported"), "{e}");
}

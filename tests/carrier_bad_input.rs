//! Bad input to the carrier solver: each case is icoFoam's cavity with one thing broken, and
//! `coarsefoam run` must stop with a message that names it (and what is accepted), never panic.
//! A diverging run must stop and leave only complete time directories.

mod carrier_common;

use std::path::{Path, PathBuf};
use std::process::Command;

use carrier_common::{edit, prepare, run_coarsefoam, scratch, tutorials};

fn cavity(name: &str) -> PathBuf {
    let dir = scratch(name).join("cavity");
    prepare(
        &tutorials().join("incompressible/icoFoam/cavity/cavity"),
        &dir,
        false,
    );
    run_coarsefoam(&dir, "mesh");
    dir
}

/// Runs `coarsefoam run`, expects failure, returns stderr.
fn run_fails(case: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_coarsefoam"))
        .arg("run")
        .arg(case)
        .output()
        .expect("coarsefoam runs");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "run should fail; stderr: {err}");
    assert!(
        !err.contains("panicked"),
        "a panic is not a diagnostic: {err}"
    );
    err
}

#[test]
fn missing_scheme_names_the_key_openfoam_looks_up() {
    let c = cavity("carrier_bad_missing_scheme");
    edit(
        &c.join("system/fvSchemes"),
        &[(r"div\(phi,U\)\s+Gauss linear;", "")],
    );
    let e = run_fails(&c);
    assert!(
        e.contains("'div(phi,U)'") && e.contains("divSchemes"),
        "{e}"
    );
}

#[test]
fn unsupported_scheme_lists_the_supported_ones() {
    let c = cavity("carrier_bad_scheme");
    edit(
        &c.join("system/fvSchemes"),
        &[(r"div\(phi,U\)\s+Gauss linear;", "div(phi,U) Gauss QUICK;")],
    );
    let e = run_fails(&c);
    assert!(
        e.contains("QUICK") && e.contains("Gauss upwind") && e.contains("fvSchemes:"),
        "{e}"
    );
}

#[test]
fn unknown_patch_condition_lists_the_supported_ones() {
    let c = cavity("carrier_bad_bc");
    edit(&c.join("0/U"), &[(r"type\s+noSlip;", "type fancyWall;")]);
    let e = run_fails(&c);
    assert!(
        e.contains("fancyWall") && e.contains("zeroGradient") && e.contains("0/U:"),
        "{e}"
    );
}

#[test]
fn an_entry_naming_no_patch_is_ignored_and_a_patch_without_one_is_refused() {
    // As OpenFOAM v1912 reads boundaryField: an entry that matches no patch is not used (icoFoam runs
    // the cavity with an extra `inlet` entry in 0/p); a mesh patch with no entry is the error.
    let c = cavity("carrier_bad_patch");
    edit(&c.join("0/p"), &[(r"movingWall", "inlet")]);
    let e = run_fails(&c);
    assert!(
        e.contains("no entry for mesh patch 'movingWall'") && !e.contains("'inlet'"),
        "{e}"
    );
}

#[test]
fn divergence_stops_and_leaves_complete_time_directories() {
    let c = cavity("carrier_bad_divergence");
    // A negative viscosity is anti-diffusion: the solution blows up within a few dozen steps.
    edit(
        &c.join("constant/transportProperties"),
        &[(r"nu\s+[^;]+;", "nu -0.05;")],
    );
    edit(
        &c.join("system/controlDict"),
        &[(r"writeInterval\s+[^;]+;", "writeInterval 1;")],
    );
    let e = run_fails(&c);
    assert!(
        e.contains("Courant number") || e.contains("not finite"),
        "{e}"
    );
    assert!(e.contains("Time = "), "the message says when: {e}");
    let mut written = Vec::new();
    for d in std::fs::read_dir(&c).expect("case") {
        let n = d.expect("entry").file_name().to_string_lossy().into_owned();
        assert!(
            !n.ends_with(".partial"),
            "partial directory {n} left behind"
        );
        if n.parse::<f64>().is_ok_and(|t| t > 0.0) {
            written.push(n);
        }
    }
    assert!(
        !written.is_empty(),
        "some steps were written before the divergence"
    );
    for n in &written {
        for f in ["U", "p", "phi", "uniform/time"] {
            let p = c.join(n).join(f);
            coarsefoam::foam::read_file(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        }
    }
}

#[test]
fn a_moving_mesh_is_refused_by_name_and_a_static_one_runs() {
    let dir = cavity("bad_dynamic_mesh");
    let dict = |kind: &str| {
        format!(
            "FoamFile\n{{\n    version 2.0;\n    format ascii;\n    class dictionary;\n    \
             object dynamicMeshDict;\n}}\n\ndynamicFvMesh   {kind};\n\nmotionSolver    \
             velocityComponentLaplacian;\n"
        )
    };
    let path = dir.join("constant/dynamicMeshDict");
    std::fs::write(&path, dict("dynamicMotionSolverFvMesh")).unwrap();
    let err = run_fails(&dir);
    assert!(
        err.contains("dynamicMeshDict:9:1")
            && err.contains("dynamicMotionSolverFvMesh")
            && err.contains("static meshes only"),
        "{err}"
    );
    assert!(!dir.join("0.005").exists(), "nothing is written");
    std::fs::write(&path, dict("staticFvMesh")).unwrap();
    edit(
        &dir.join("system/controlDict"),
        &[(r"(?m)^endTime\s+0\.5;", "endTime 0.01;")],
    );
    run_coarsefoam(&dir, "run");
    assert!(dir.join("0.01").is_dir());
}

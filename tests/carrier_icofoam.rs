//! icoFoam's cavity tutorial run by Debian's blockMesh + icoFoam and by coarsefoam (mesh + run):
//! U, p and phi at every written time compared relative to each field's maximum. With every solver
//! at tolerance 1e-12 and relTol 0 the two must agree to 1e-8; with the tutorial's own tolerances
//! within the size of those tolerances.

mod carrier_common;

use std::path::PathBuf;

use carrier_common::{
    compare, copy_tree, foam_run_ok, prepare, run_both, run_coarsefoam, scratch, tutorials,
};

/// Two copies of the cavity: `(openfoam, coarsefoam)`.
fn cases(name: &str, tight: bool) -> (PathBuf, PathBuf) {
    let src = tutorials().join("incompressible/icoFoam/cavity/cavity");
    assert!(src.is_dir(), "{} missing", src.display());
    let base = scratch(name);
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    prepare(&src, &a, tight);
    prepare(&src, &b, tight);
    (a, b)
}

#[test]
fn cavity_equals_icofoam_at_tight_tolerances() {
    let (a, b) = cases("carrier_icofoam_tight", true);
    run_both(&a, &b, "icoFoam");
    let w = compare(&a, &b, "tolerance 1e-12", 5);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

#[test]
fn cavity_near_icofoam_at_tutorial_tolerances() {
    let (a, b) = cases("carrier_icofoam_tutorial", false);
    run_both(&a, &b, "icoFoam");
    let w = compare(&a, &b, "tutorial tolerances", 5);
    // The tutorial stops p at 1e-6 (relTol 0.05 in the first corrector) and U at 1e-5, so a solver
    // that took a different path would differ by about that much; the bound allows it. linalg runs
    // OpenFOAM's own DIC-PCG and symGaussSeidel sequences, and the measured difference is round-off
    // (2e-15 at the time of writing).
    assert!(w < 1e-4, "worst relative difference {w:.3e}");
}

/// The cavity on OpenFOAM's `polyDualMesh 80` of the blockMesh mesh (882 cells, 296 polyhedra):
/// coarsefoam runs on the mesh and start fields OpenFOAM wrote.
#[test]
fn polyhedral_cavity_equals_icofoam_at_tight_tolerances() {
    let (a, b) = cases("carrier_icofoam_dual", true);
    foam_run_ok(&a, "blockMesh");
    foam_run_ok(&a, "polyDualMesh 80 -overwrite");
    for d in ["constant/polyMesh", "0"] {
        let _ = std::fs::remove_dir_all(b.join(d));
        copy_tree(&a.join(d), &b.join(d));
    }
    foam_run_ok(&a, "icoFoam");
    run_coarsefoam(&b, "run");
    let w = compare(&a, &b, "polyDualMesh, tolerance 1e-12", 5);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

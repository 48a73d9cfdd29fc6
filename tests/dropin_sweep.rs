//! The drop-in sweep's cases that run today (issue 15): `scripts/dropin-sweep` prepares each tutorial
//! from Debian's openfoam-examples as its Allrun does, runs 10 steps with OpenFOAM's solver and with
//! coarsefoam at solver tolerances 1e-12, and every one must come out "equal" (every field both
//! wrote within 1e-8 of its largest value, the parcels too). Needs Debian's openfoam and
//! openfoam-examples (fails without them); the whole sweep (39 tutorials) is the script itself, its
//! last table in bench/dropin-sweep.md.

mod common;

use std::process::Command;

/// Tutorials that run equal to OpenFOAM today, one per solver family and preparation kind (blockMesh,
/// the family Allrun's mapFields, fluentMeshToFoam, a RAS case with adjustTimeStep, MPPICFoam).
const EQUAL: &[&str] = &[
    "incompressible/icoFoam/cavity/cavity",
    "incompressible/icoFoam/cavity/cavityClipped",
    "incompressible/icoFoam/elbow",
    "incompressible/pimpleFoam/RAS/pitzDaily",
    "incompressible/pisoFoam/RAS/cavity",
    "lagrangian/MPPICFoam/column",
];

#[test]
fn the_tutorials_that_run_today_run_equal_to_openfoam() {
    let dir = common::scratch("dropin-sweep");
    let only = format!("^({})$", EQUAL.join("|"));
    let out = Command::new("python3")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/dropin-sweep"))
        .args(["--bin", env!("CARGO_BIN_EXE_coarsefoam"), "--only", &only])
        .arg("--out")
        .arg(dir.join("sweep.md"))
        .arg("--work")
        .arg(dir.join("work"))
        .output()
        .expect("python3 runs the sweep");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for case in EQUAL {
        let row = stdout
            .lines()
            .find(|l| l.split_whitespace().nth(1) == Some(&format!("{case}:")))
            .unwrap_or_else(|| panic!("no row for {case}:\n{stdout}"));
        assert!(row.starts_with("equal "), "{row}");
    }
}

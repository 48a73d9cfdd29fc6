//! `coarsefoam demo`: one command writes the thrown bead into a fresh directory, meshes, runs and
//! exports it, says where the output is and how to open it in ParaView, and leaves the repository's
//! `foam-cases/` as it was.

mod common;

use std::path::Path;
use std::process::Command;

/// Every file under `dir` with its size, sorted (to see that a directory was left as it was).
fn listing(dir: &Path) -> Vec<(String, u64)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().map(Result::unwrap) {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.push((rel, e.metadata().unwrap().len()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn demo_runs_the_thrown_bead_in_a_fresh_directory_and_says_how_to_open_it() {
    let bin = env!("CARGO_BIN_EXE_coarsefoam");
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/thrown-bead");
    let before = listing(&shipped);
    let dir = common::scratch("demo").join("bead");
    let out = Command::new(bin)
        .args(["demo", "--quiet", "--dir"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{out:?}");

    // The case, its mesh, every written time with the bead, the VTK files and case.foam.
    assert!(dir.join("constant/polyMesh/owner").is_file());
    for t in ["0.01", "0.25", "0.5"] {
        let cloud = dir.join(t).join("lagrangian/kinematicCloud");
        assert!(cloud.join("U").is_file(), "{t}: no bead");
    }
    let pvd = dir.join("VTK/bead.pvd");
    assert!(pvd.is_file(), "{stdout}");
    let pvd_text = std::fs::read_to_string(&pvd).unwrap();
    assert!(
        pvd_text.contains("lagrangian/kinematicCloud.vtp"),
        "the bead is a part of the .pvd"
    );
    assert!(dir.join("case.foam").is_file());

    // What the user is told: where, and how to open it (the cloud switched on).
    assert!(
        stdout.contains(&format!("paraview {}", dir.join("case.foam").display())),
        "{stdout}"
    );
    assert!(stdout.contains("lagrangian/kinematicCloud"), "{stdout}");
    assert!(
        stdout.contains(&format!("paraview {}", pvd.display())),
        "{stdout}"
    );

    // A second demo into the same directory is refused and changes nothing.
    let files = listing(&dir);
    let again = Command::new(bin)
        .args(["demo", "--quiet", "--dir"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(!again.status.success());
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(err.contains("not empty"), "{err}");
    assert_eq!(listing(&dir), files);

    // The repository's case was not touched.
    assert_eq!(listing(&shipped), before);
}

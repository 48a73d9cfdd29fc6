//! Bad cloud input: each gives a clear error (file, line, what is accepted), a non-zero exit, and no
//! time directory.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn case_with(name: &str, file: &str, from: &str, to: &str) -> PathBuf {
    let case = common::scratch(name);
    common::copy_tree(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/thrown-bead"),
        &case,
    );
    let p = case.join(file);
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains(from), "{file} lacks {from:?}");
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    let m = coarsefoam::mesh::blockmesh::block_mesh_case(&case).unwrap();
    coarsefoam::mesh::write_polymesh(&case.join("constant/polyMesh"), &m, &Default::default())
        .unwrap();
    case
}

fn run_fails(case: &Path, words: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_coarsefoam"))
        .arg("run")
        .arg(case)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{}: run must fail", case.display());
    for w in words {
        assert!(
            err.contains(w),
            "{}: stderr lacks {w:?}:\n{err}",
            case.display()
        );
    }
    let times = coarsefoam::case::list_times(case).unwrap();
    assert_eq!(
        times.len(),
        1,
        "{}: only 0 may exist, found {times:?}",
        case.display()
    );
}

#[test]
fn bad_cloud_input_is_refused_clearly() {
    let c = case_with(
        "bad-outside",
        "constant/kinematicCloudPositions",
        "(0.05 0.15 0.5)",
        "(0.05 0.15 0.7)",
    );
    run_fails(
        &c,
        &[
            "kinematicCloudPositions:14",
            "point 0 (0.05 0.15 0.7)",
            "outside the mesh",
            "ignoreOutOfBounds",
        ],
    );

    let c = case_with(
        "bad-injection",
        "constant/kinematicCloudProperties",
        "type            manualInjection;",
        "type            magicInjection;",
    );
    run_fails(
        &c,
        &[
            "kinematicCloudProperties:63:13:",
            "unknown type 'magicInjection'",
            "accepted: manualInjection patchInjection",
        ],
    );

    let c = case_with(
        "bad-distribution",
        "constant/kinematicCloudProperties",
        "type        fixedValue;",
        "type        lognormal;",
    );
    run_fails(
        &c,
        &[
            "kinematicCloudProperties:",
            "unknown sizeDistribution type 'lognormal'",
            "accepted: fixedValue uniform normal",
        ],
    );

    let c = case_with(
        "bad-interaction",
        "constant/kinematicCloudProperties",
        "type rebound;",
        "type bounce;",
    );
    run_fails(
        &c,
        &[
            "kinematicCloudProperties:",
            "unknown interaction type 'bounce'",
            "accepted: rebound stick escape none",
        ],
    );

    let c = case_with(
        "bad-diameter",
        "constant/kinematicCloudProperties",
        "value   0.014;",
        "value   -0.014;",
    );
    run_fails(
        &c,
        &[
            "kinematicCloudProperties:",
            "'value' must be a positive number",
        ],
    );

    let c = case_with(
        "bad-nosize",
        "constant/kinematicCloudProperties",
        "sizeDistribution\n",
        "sizeDistributionX\n",
    );
    run_fails(
        &c,
        &["kinematicCloudProperties:", "needs a sizeDistribution"],
    );

    let c = case_with(
        "bad-force",
        "constant/kinematicCloudProperties",
        "gravity;",
        "gravity;\n        SaffmanMeiLiftForce;",
    );
    run_fails(
        &c,
        &[
            "kinematicCloudProperties:57:9: particle force 'SaffmanMeiLiftForce' is a v1912 model that coarsefoam does not implement",
        ],
    );
}

/// A restart whose `coordinates` name a cell the mesh does not have is refused (not a panic), and
/// the time directories already written stay as they are.
#[test]
fn restart_with_a_foreign_tet_is_refused() {
    let case = case_with("bad-restart", "system/controlDict", "endTime", "endTime");
    let ctl = case.join("system/controlDict");
    let text = std::fs::read_to_string(&ctl).unwrap();
    let short: String = regex::Regex::new(r"(?m)^endTime\s+[^;]+;")
        .unwrap()
        .replace(&text, "endTime 0.02;")
        .replace("startFrom       startTime;", "startFrom latestTime;");
    std::fs::write(&ctl, &short).unwrap();
    let run = || {
        Command::new(env!("CARGO_BIN_EXE_coarsefoam"))
            .args(["run", "--quiet"])
            .arg(&case)
            .output()
            .unwrap()
    };
    assert!(run().status.success());
    let times = coarsefoam::case::list_times(&case).unwrap();
    let last = times.last().unwrap().1.clone();
    let coords = case
        .join(&last)
        .join("lagrangian/kinematicCloud/coordinates");
    let text = std::fs::read_to_string(&coords).unwrap();
    // Records are `(a b c d) celli tetFacei tetPti`: make the cell label huge.
    let bad: String = regex::Regex::new(r"\) (\d+) (\d+) (\d+)")
        .unwrap()
        .replace(&text, ") 99999999 $2 $3")
        .into_owned();
    assert_ne!(bad, text, "no record found in {}", coords.display());
    std::fs::write(&coords, &bad).unwrap();
    let out = run();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "restart must fail");
    assert!(
        err.contains("coordinates") && err.contains("99999999") && err.contains("not a tet"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(coarsefoam::case::list_times(&case).unwrap(), times);
}

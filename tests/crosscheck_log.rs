//! The cloud block of the log, as MPPICFoam v1912 prints it after every step (parcels, mass,
//! momentum, kinetic energy, injectors, parcel fates, cell volume fractions), compared line by line
//! with MPPICFoam's own log on gravity-box (manual injection, rebound walls) and on a patch
//! injection case whose walls let parcels escape. Run in `--compat v1912`, which keeps v1912's
//! parcel order, so sums are taken in the same order.

mod cloud_cases;
mod common;

use std::path::Path;

use coarsefoam::compare;
use std::process::Command;

fn our_log(case: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_coarsefoam"))
        .args(["run", "--compat", "v1912"])
        .arg(case)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn check(of: &Path, cf: &Path, what: &str) {
    common::foam_run_ok(of, "blockMesh");
    common::copy_tree(&of.join("constant/polyMesh"), &cf.join("constant/polyMesh"));
    let a = String::from_utf8_lossy(&common::foam_run_ok(of, "MPPICFoam").stdout).into_owned();
    let b = our_log(cf);
    let blocks = compare::cloud_blocks(&a, "kinematicCloud");
    assert!(!blocks.is_empty());
    assert!(
        blocks[0]
            .iter()
            .any(|l| l.contains("Min dense number of parcels")),
        "{:#?}",
        blocks[0]
    );
    let d = compare::compare_logs(&a, &b, "kinematicCloud");
    assert_eq!(d.steps_a, d.steps_b, "one summary per step in both logs");
    assert!(
        d.unmatched.is_empty(),
        "{:?}",
        &d.unmatched[..d.unmatched.len().min(5)]
    );
    let n: usize = d.lines.iter().map(|l| l.lines).sum();
    let same: usize = d.lines.iter().map(|l| l.equal).sum();
    for l in d.lines.iter().filter(|l| l.equal < l.lines) {
        println!(
            "{what}: '{}' differs at {} of {} steps (first {:?}), max relative {:.3e}",
            l.label,
            l.lines - l.equal,
            l.lines,
            l.first_diff,
            l.max_rel
        );
    }
    println!(
        "{what}: {} steps, {n} lines, {same} equal to every printed digit, largest relative difference {:.3e}",
        d.steps_a,
        d.worst()
    );
    // A parcel count or fate count that differs gives at least 1/N: far above this bound.
    assert!(d.worst() < 1e-12, "{what}: {}", d.worst());
}

#[test]
fn gravity_box_log_equals_mppicfoam() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/gravity-box");
    let of = common::scratch("log-gravity-mppicfoam");
    let cf = common::scratch("log-gravity-coarsefoam");
    common::copy_tree(&src, &of);
    common::copy_tree(&src, &cf);
    check(&of, &cf, "gravity-box");
}

#[test]
fn patch_injection_log_equals_mppicfoam() {
    let of = cloud_cases::patch_case("log-patch-mppicfoam", "0.03");
    cloud_cases::control(&of, "0.03", "startTime", "ascii");
    let cf = common::scratch("log-patch-coarsefoam");
    common::copy_tree(&of, &cf);
    check(&of, &cf, "patchInjection");
}

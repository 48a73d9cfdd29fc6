//! The arithmetic of `scripts/statistical-parity` (profile L1, bed height, pressure drop against the
//! buoyant weight, the spread over seeds and the L1 noise floor between samples) on hand-computed
//! cases: runs the metrics helper's self-test.

use std::process::Command;

#[test]
fn metrics_helper_self_test() {
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/statistical-parity-metrics.py"
    );
    let out = Command::new("python3")
        .arg(script)
        .arg("--self-test")
        .output()
        .expect("python3 must run");
    assert!(
        out.status.success(),
        "self-test failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("self-test passed"));
}

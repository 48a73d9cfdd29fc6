//! The arithmetic of `scripts/bench-accuracy` (profile L1, bed height, parcel mean height and rms
//! speed, the mean of several seeds' runs, the choice of the cheapest run at equal accuracy) on
//! hand-computed cases: runs the script's self-test.

use std::process::Command;

#[test]
fn bench_accuracy_self_test() {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/bench-accuracy");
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

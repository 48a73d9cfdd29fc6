//! Restart = no restart (issue 16), reduced: `scripts/restart-matrix --reduced` runs one sub-model
//! combination per family (the column tutorial's implicit packing with stochastic isotropy and dual
//! averaging; explicit packing with relaxation damping and basic averaging; moment averaging;
//! a Crank-Nicolson carrier; injectionChannel's patch injection with explicit packing, damping and
//! isotropy; the settling bead's coarse graining with a backward carrier on a reduced mesh), each
//! stopped cleanly at T1, restarted with `startFrom latestTime` to T2 = 2 T1, and compares every
//! file of time T2 with the uninterrupted run's, byte for byte. Needs Debian's openfoam-examples
//! (the tutorials) and python3. The whole matrix: `scripts/restart-matrix`.

use std::process::Command;

#[test]
fn reduced_restart_matrix_is_byte_identical() {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/restart-matrix");
    let out = Command::new("python3")
        .args([
            script,
            "--reduced",
            "--steps",
            "3",
            "--bin",
            env!("CARGO_BIN_EXE_coarsefoam"),
        ])
        .output()
        .expect("python3 must run");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "restart matrix:\n{stdout}\n{stderr}");
    // Six rows, each with files compared and none differing.
    let rows: Vec<&str> = stdout
        .lines()
        .filter(|l| {
            let t: Vec<&str> = l.split_whitespace().rev().take(2).collect();
            t.len() == 2 && t[0] == "0" && t[1].parse::<usize>().is_ok_and(|n| n > 20)
        })
        .collect();
    assert_eq!(rows.len(), 6, "{stdout}");
    assert!(stdout.contains("0 row(s) differ or failed"), "{stdout}");
}

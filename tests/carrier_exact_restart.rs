//! A carrier-only case (pimpleFoam's 3-D cavity, written at 6 digits) restarted from a rounded
//! time directory continues the run exactly in the default mode: the one time loop writes the
//! exact copy of `case::exact` for the carrier alone too (as for a cloud), and the restart reads
//! it. The same restart from the rounded files only (the copy removed, or `--compat v1912`,
//! which writes none, as pimpleFoam) gives other bytes.

mod common;

use std::path::{Path, PathBuf};

/// cavity-3d on 6^3 cells, 10 steps of 0.002 s to `end`, written every 5 steps at 6 digits.
fn cavity(name: &str, end: &str) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/cavity-3d");
    let case = common::scratch(name);
    common::copy_tree(&src, &case);
    edit(
        &case.join("system/blockMeshDict"),
        &[("n       20;", "n       6;")],
    );
    set_control(&case, &[("endTime", end), ("writePrecision", "6")]);
    common::coarsefoam_ok(&["mesh"], &case);
    case
}

/// Replaces `from` by `to` in a file, asserting that it was there.
fn edit(path: &Path, subs: &[(&str, &str)]) {
    let mut s = std::fs::read_to_string(path).expect("read");
    for (from, to) in subs {
        assert!(s.contains(from), "{}: no '{from}'", path.display());
        s = s.replace(from, to);
    }
    std::fs::write(path, s).expect("write");
}

/// Sets controlDict keywords (each must be there).
fn set_control(case: &Path, keys: &[(&str, &str)]) {
    let path = case.join("system/controlDict");
    let s = std::fs::read_to_string(&path).expect("read");
    let mut seen = vec![false; keys.len()];
    let out: Vec<String> = s
        .lines()
        .map(|l| {
            let key = l.split_whitespace().next().unwrap_or("");
            match keys.iter().position(|(k, _)| *k == key) {
                Some(i) => {
                    seen[i] = true;
                    format!("{key} {};", keys[i].1)
                }
                None => l.to_string(),
            }
        })
        .collect();
    assert!(seen.iter().all(|&b| b), "controlDict lacks one of {keys:?}");
    std::fs::write(&path, out.join("\n")).expect("write");
}

fn read(case: &Path, rel: &str) -> Vec<u8> {
    std::fs::read(case.join(rel)).unwrap_or_else(|e| panic!("{}/{rel}: {e}", case.display()))
}

/// Restarts `case` (run to 0.01) to 0.02 with `args`.
fn restart(case: &Path, args: &[&str]) {
    set_control(case, &[("endTime", "0.02"), ("startFrom", "latestTime")]);
    common::coarsefoam_ok(args, case);
}

#[test]
fn carrier_only_restart_from_a_rounded_directory_continues_exactly() {
    let full = cavity("carrier_exact_full", "0.02");
    common::coarsefoam_ok(&["run", "--quiet"], &full);
    let half = cavity("carrier_exact_half", "0.01");
    common::coarsefoam_ok(&["run", "--quiet"], &half);
    assert!(
        half.join("0.01/uniform/coarsefoam/U").is_file(),
        "the default mode writes the exact copy for the carrier alone"
    );
    let rounded = common::scratch("carrier_exact_rounded");
    common::copy_tree(&half, &rounded);
    std::fs::remove_dir_all(rounded.join("0.01/uniform/coarsefoam")).expect("remove the copy");
    restart(&half, &["run", "--quiet"]);
    restart(&rounded, &["run", "--quiet"]);
    for f in ["U", "p", "phi", "uniform/time"] {
        let rel = format!("0.02/{f}");
        assert!(
            read(&full, &rel) == read(&half, &rel),
            "{rel}: the restart from the exact copy differs from the run through"
        );
    }
    assert!(
        read(&full, "0.02/U") != read(&rounded, "0.02/U"),
        "a restart from the rounded files alone should differ (else this test shows nothing)"
    );
}

#[test]
fn carrier_only_v1912_writes_no_exact_copy() {
    let case = cavity("carrier_exact_v1912", "0.01");
    common::coarsefoam_ok(&["run", "--quiet", "--compat", "v1912"], &case);
    assert!(case.join("0.01/U").is_file());
    assert!(
        !case.join("0.01/uniform/coarsefoam").exists(),
        "--compat v1912 writes the rounded files only"
    );
}

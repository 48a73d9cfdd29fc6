//! `coarsefoam run --log-level brief` leaves the per-step cloud summary out of the log and keeps the
//! time lines; `full` (the default) is MPPICFoam's log; the results are the same bytes either way.

mod common;

use std::path::{Path, PathBuf};

/// Every file of the time directory `t` of `case`, with its bytes, sorted by path.
fn time_dir(case: &Path, t: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![case.join(t)];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().map(Result::unwrap) {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((
                    p.strip_prefix(case).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn brief_drops_the_cloud_summary_and_changes_no_result() {
    let full = common::gravity_box("log-full", "0.01");
    let brief = common::gravity_box("log-brief", "0.01");
    let log_full = common::coarsefoam_ok(&["run"], &full);
    let log_brief = common::coarsefoam_ok(&["run", "--log-level", "brief"], &brief);
    let count = |log: &str, s: &str| log.lines().filter(|l| l.contains(s)).count();

    assert_eq!(
        count(&log_full, "Current number of parcels"),
        10,
        "{log_full}"
    );
    assert_eq!(
        count(&log_brief, "Current number of parcels"),
        0,
        "{log_brief}"
    );
    assert_eq!(count(&log_brief, "Cloud: kinematicCloud"), 0, "{log_brief}");
    assert_eq!(count(&log_full, "Time = "), count(&log_brief, "Time = "));
    assert!(count(&log_brief, "Time = ") >= 10, "{log_brief}");
    assert!(log_brief.len() < log_full.len() / 2);

    let (a, b) = (time_dir(&full, "0.01"), time_dir(&brief, "0.01"));
    assert!(!a.is_empty());
    assert_eq!(a, b, "the log level changed a result");

    let quiet = common::coarsefoam_ok(
        &["run", "--log-level", "quiet"],
        &common::gravity_box("log-quiet", "0.01"),
    );
    assert!(quiet.trim().is_empty(), "{quiet}");
}

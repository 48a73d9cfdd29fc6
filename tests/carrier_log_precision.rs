//! Log lines at OpenFOAM's precision: v1912 prints every number of its log (`Info`) with
//! `IOstream::defaultPrecision`, which controlDict's `writePrecision` sets. On
//! `foam-cases/skewed-channel` at tight tolerances, with writePrecision 17 and 6, coarsefoam's log
//! has pimpleFoam's lines in pimpleFoam's order (Courant line before "Time = ", "PIMPLE: iteration
//! 1"), and its Courant numbers, initial residuals and continuity errors are printed with as many
//! digits as pimpleFoam's; at 17 digits they agree to 1e-9 relative (the initial residuals and
//! Courant numbers; the continuity errors are round-off, 1e-13 and below, and only their digit
//! counts are compared).

mod carrier_common;

use std::path::Path;

use carrier_common::{edit, foam_run_ok, prepare, scratch};

/// The log lines from "Starting time loop" on, without ExecutionTime (CPU seconds) and blank
/// lines.
fn loop_lines(log: &str) -> Vec<String> {
    log.lines()
        .skip_while(|l| !l.starts_with("Starting time loop"))
        .filter(|l| !l.trim().is_empty() && !l.starts_with("ExecutionTime") && *l != "End")
        .map(str::to_string)
        .collect()
}

/// The numbers of a line (after `=` or `:` signs), as written.
fn numbers(line: &str) -> Vec<String> {
    let re = regex::Regex::new(r"[-+]?\d[\d.]*(?:e[-+]\d+)?").expect("regex");
    re.find_iter(line).map(|m| m.as_str().to_string()).collect()
}

/// Significant digits of a number as written (`0.0023014591890552884`: 17).
fn digits(s: &str) -> usize {
    let m = s.split('e').next().unwrap_or(s);
    m.chars()
        .filter(char::is_ascii_digit)
        .skip_while(|c| *c == '0')
        .count()
}

fn check(precision: usize) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let base = scratch(&format!("carrier_log_precision_{precision}"));
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        prepare(&src, c, true);
        edit(
            &c.join("system/controlDict"),
            &[
                (
                    r"writePrecision\s+[^;]+;",
                    &format!("writePrecision {precision};"),
                ),
                (r"endTime\s+[^;]+;", "endTime 0.05;"),
            ],
        );
    }
    foam_run_ok(&a, "blockMesh");
    let la = String::from_utf8_lossy(&foam_run_ok(&a, "pimpleFoam").stdout).into_owned();
    carrier_common::coarsefoam_ok(&["mesh"], &b);
    let lb = carrier_common::coarsefoam_ok(&["run"], &b);
    let (la, lb) = (loop_lines(&la), loop_lines(&lb));
    assert_eq!(la.len(), lb.len(), "line counts:\n{la:#?}\n{lb:#?}");
    let (mut compared, mut worst) = (0, 0.0f64);
    let num_re = regex::Regex::new(r"[-+]?\d[\d.]*(?:e[-+]\d+)?").expect("regex");
    for (x, y) in la.iter().zip(&lb) {
        let strip = |l: &str| num_re.replace_all(l, "#").into_owned();
        assert_eq!(strip(x), strip(y), "the same line:\n{x}\n{y}");
        let key = x.contains("Courant Number")
            || x.contains("Initial residual")
            || x.contains("continuity errors");
        if !key {
            continue;
        }
        let (nx, ny) = (numbers(x), numbers(y));
        for (i, (u, v)) in nx.iter().zip(&ny).enumerate() {
            // The iteration count is an integer; the final residuals are below the tolerance
            // where the two codes' solvers stop on different round-off.
            if x.contains("Solving for") && i != 0 {
                continue;
            }
            let (du, dv) = (digits(u), digits(v));
            // At most `precision` digits; where pimpleFoam printed all of them, so do we (%g drops
            // trailing zeros, so allow two fewer).
            assert!(
                dv <= precision && (du < precision || dv + 2 >= precision),
                "digits {du} vs {dv} at precision {precision}:\n{x}\n{y}"
            );
            if precision >= 15 && !x.contains("continuity") {
                let (fu, fv): (f64, f64) = (u.parse().expect("number"), v.parse().expect("number"));
                let r = (fu - fv).abs() / fu.abs().max(1e-300);
                worst = worst.max(r);
            }
            compared += 1;
        }
    }
    println!(
        "writePrecision {precision}: {} lines in the same order, {compared} numbers with \
         pimpleFoam's digit counts, worst relative difference {worst:.3e}",
        la.len()
    );
    assert!(compared > 50, "{compared} numbers compared");
    assert!(worst < 1e-9, "worst relative difference {worst:.3e}");
}

#[test]
fn log_numbers_at_write_precision_17() {
    check(17);
}

#[test]
fn log_numbers_at_write_precision_6() {
    check(6);
}

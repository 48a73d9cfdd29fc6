//! The cloud block of the log, as MPPICFoam v1912 prints it after every step (parcels, mass,
//! momentum, kinetic energy, injectors, parcel fates, cell volume fractions), compared line by line
//! with MPPICFoam's own log on gravity-box (manual injection, rebound walls) and on a patch
//! injection case whose walls let parcels escape. Run in `--compat v1912`, which keeps v1912's
//! parcel order, so sums are taken in the same order.

mod cloud_cases;
mod common;

use std::path::Path;
use std::process::Command;

/// The cloud info blocks of a log, one per step: lines from "Cloud: <cloud>" (not the injector
/// line) to the first blank line.
fn blocks(log: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut cur: Option<Vec<String>> = None;
    for line in log.lines() {
        if let Some(b) = cur.as_mut() {
            if line.trim().is_empty() || line.starts_with("PIMPLE") || line.starts_with("Time =") {
                out.push(cur.take().unwrap_or_default());
            } else {
                b.push(line.to_string());
            }
        } else if line == "Cloud: kinematicCloud" {
            cur = Some(Vec::new());
        }
    }
    if let Some(b) = cur {
        out.push(b);
    }
    out
}

/// The numbers on a line after its `=`.
fn numbers(line: &str) -> Vec<f64> {
    line.split_once('=')
        .map(|(_, v)| {
            v.split(|c: char| c == '(' || c == ')' || c == ',' || c.is_whitespace())
                .filter(|t| !t.is_empty())
                .map(|t| t.parse::<f64>().unwrap())
                .collect()
        })
        .unwrap_or_default()
}

/// Compares the blocks; returns (lines compared, lines equal as text, largest relative difference
/// of a number, relative to the largest magnitude on its line).
fn compare(of: &[Vec<String>], cf: &[Vec<String>]) -> (usize, usize, f64) {
    assert_eq!(of.len(), cf.len(), "one block per step in both logs");
    let (mut n, mut same, mut worst) = (0, 0, 0.0f64);
    for (step, (a, b)) in of.iter().zip(cf).enumerate() {
        assert_eq!(a.len(), b.len(), "step {}: {a:#?}\nvs\n{b:#?}", step + 1);
        for (la, lb) in a.iter().zip(b) {
            n += 1;
            if la == lb {
                same += 1;
                continue;
            }
            println!("step {}:\n  MPPICFoam  {la}\n  coarsefoam {lb}", step + 1);
            let (ka, kb) = (la.split('=').next(), lb.split('=').next());
            assert_eq!(ka, kb, "step {}: labels differ", step + 1);
            let (va, vb) = (numbers(la), numbers(lb));
            assert_eq!(va.len(), vb.len(), "step {}: {la} vs {lb}", step + 1);
            let scale = va.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (x, y) in va.iter().zip(&vb) {
                let counts = la.contains("number of parcels")
                    || la.contains("parcels added")
                    || la.contains("escape")
                    || la.contains("stick");
                if counts && x.fract() == 0.0 && y.fract() == 0.0 {
                    assert_eq!(x, y, "step {}: {la} vs {lb}", step + 1);
                }
                if scale > 0.0 {
                    worst = worst.max((x - y).abs() / scale);
                }
            }
        }
    }
    (n, same, worst)
}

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
    let a = blocks(&String::from_utf8_lossy(
        &common::foam_run_ok(of, "MPPICFoam").stdout,
    ));
    let b = blocks(&our_log(cf));
    assert!(!a.is_empty());
    assert!(
        a[0].iter()
            .any(|l| l.contains("Min dense number of parcels")),
        "{:#?}",
        a[0]
    );
    let (n, same, worst) = compare(&a, &b);
    println!(
        "{what}: {} steps, {n} lines, {same} equal to every printed digit, largest relative difference {worst:.3e}",
        a.len()
    );
    assert!(worst < 1e-12, "{what}: {worst}");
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

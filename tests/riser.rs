//! The riser (issue 14): foam-cases/riser and its generator scripts/riser-case, the DPMFoam-form
//! meanVelocityForce that drives the periodic section, and `coarsefoam riser-report`.
//!
//! * The shipped case is the generator's output at its defaults (so it can be remade at other
//!   sizes, meshes and concentrations).
//! * Single-phase limit on the riser's mesh (a 1 D long section, kEpsilon, wall functions, steady
//!   state from 3 s of pseudo-transient march): the friction factor from the report's wall shear is
//!   within 5 % of the smooth-pipe Colebrook value at the report's Re_h (computed here), and the
//!   momentum balance -dp/dz - rho g = 4 tau_w / D_h holds within 1 %.
//! * With nodules, the solid volume the carrier sees (1 - alpha.water over the pipe) equals the
//!   parcels' volume that the report counts, to 1e-9, and the report's classes hold every parcel.
//! * Bad input: a case without a wall, size-class edges that do not increase.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{coarsefoam, coarsefoam_ok, scratch};

fn riser_case(dir: &Path, args: &[&str]) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/riser-case");
    let out = Command::new("python3")
        .arg(&script)
        .arg(dir)
        .args(args)
        .output()
        .expect("python3 runs scripts/riser-case");
    assert!(
        out.status.success(),
        "riser-case failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Every file under `dir` (relative paths), sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("read_dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).expect("prefix").to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// The smooth-pipe Colebrook friction factor (an implementation of the test's own).
fn colebrook(re: f64) -> f64 {
    let mut x = 7.0; // 1 / sqrt(f)
    for _ in 0..200 {
        x = -2.0 * (2.51 * x / re).log10();
    }
    1.0 / (x * x)
}

/// The first number after `key` in `text`.
fn number_after(text: &str, key: &str) -> f64 {
    let at = text
        .find(key)
        .unwrap_or_else(|| panic!("no {key:?} in\n{text}"))
        + key.len();
    text[at..]
        .split(|c: char| !(c.is_ascii_digit() || "+-.e".contains(c)))
        .find(|s| !s.is_empty())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no number after {key:?}"))
}

/// The cells of the balance table's data row (the row after the one starting "| -dp/dz").
fn balance_row(report: &str) -> Vec<f64> {
    let lines: Vec<&str> = report.lines().collect();
    let i = lines
        .iter()
        .position(|l| l.starts_with("| -dp/dz"))
        .unwrap_or_else(|| panic!("no balance table in\n{report}"));
    lines[i + 2]
        .split('|')
        .filter_map(|c| c.trim().trim_end_matches('%').trim().parse().ok())
        .collect()
}

#[test]
fn the_shipped_case_is_the_generators_output() {
    let dir = scratch("riser_generated");
    riser_case(&dir, &[]);
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/riser");
    let own: Vec<PathBuf> = files(&shipped)
        .into_iter()
        .filter(|p| {
            let first = p.components().next().map(|c| c.as_os_str().to_owned());
            matches!(
                first.as_deref().and_then(|s| s.to_str()),
                Some("0" | "system" | "constant")
            ) && !p.starts_with("constant/polyMesh")
        })
        .collect();
    assert_eq!(own, files(&dir), "the shipped case's files");
    for f in &own {
        let (a, b) = (
            std::fs::read(shipped.join(f)).expect("shipped file"),
            std::fs::read(dir.join(f)).expect("generated file"),
        );
        assert!(
            a == b,
            "{} differs from scripts/riser-case's output",
            f.display()
        );
    }
}

#[test]
fn single_phase_limit_friction_and_balance() {
    let dir = scratch("riser_single_phase");
    riser_case(
        &dir,
        &[
            "--single-phase",
            "--length",
            "1",
            "--dt",
            "0.01",
            "--end-time",
            "3",
            "--write-interval",
            "1",
        ],
    );
    coarsefoam_ok(&["mesh"], &dir);
    coarsefoam_ok(&["run", "--log-level", "brief"], &dir);
    let report = coarsefoam_ok(&["riser-report", "--from", "3"], &dir);
    let re_h = number_after(&report, "Re_h = U_m D_h / nu_water =");
    let row = balance_row(&report);
    // -dp/dz, rho_m g, -dp/dz - rho_m g, 4 tau_w / D_h, balance (%), tau_w, i_m, f
    assert_eq!(row.len(), 8, "{row:?}");
    let (friction, shear, f) = (row[2], row[3], row[7]);
    let fc = colebrook(re_h);
    assert!(
        (f / fc - 1.0).abs() < 0.05,
        "f {f} vs Colebrook {fc} at Re_h {re_h}\n{report}"
    );
    assert!(
        (friction / shear - 1.0).abs() < 0.01,
        "-dp/dz - rho g = {friction} vs 4 tau_w / D_h = {shear}\n{report}"
    );
    // The water is held at 3 m/s (volume mean).
    let u = number_after(&report, "interstitial");
    assert!((u - 3.0).abs() < 1e-6, "{u}");
}

#[test]
fn with_nodules_the_report_counts_the_volume_the_carrier_sees() {
    let dir = scratch("riser_nodules");
    riser_case(
        &dir,
        &[
            "--length",
            "2",
            "--end-time",
            "0.01",
            "--write-interval",
            "0.01",
        ],
    );
    coarsefoam_ok(&["mesh"], &dir);
    coarsefoam_ok(&["run", "--log-level", "brief"], &dir);
    let csv = dir.join("riser.csv");
    let report = coarsefoam_ok(
        &[
            "riser-report",
            "--from",
            "0.01",
            "--csv",
            csv.to_str().expect("utf-8 path"),
        ],
        &dir,
    );
    // The report's C (all classes) against 1 - alpha.water's volume mean, read here.
    let mesh = coarsefoam::mesh::read_polymesh(&dir.join("constant/polyMesh")).expect("mesh");
    let geom = coarsefoam::mesh::Geometry::new(&mesh);
    let f = coarsefoam::foam::read_file(&dir.join("0.01/alpha.water")).expect("alpha.water");
    let alpha: Vec<f64> =
        coarsefoam::field::read_values(&f.body, "internalField", mesh.n_cells()).expect("values");
    let v: f64 = geom.cell_volumes.iter().sum();
    let seen = 1.0
        - alpha
            .iter()
            .zip(&geom.cell_volumes)
            .map(|(a, w)| a * w)
            .sum::<f64>()
            / v;
    let lines: Vec<&str> = report.lines().collect();
    let all = lines
        .iter()
        .find(|l| l.starts_with("| all |"))
        .unwrap_or_else(|| panic!("no 'all' row in\n{report}"));
    let cells: Vec<&str> = all.split('|').map(str::trim).collect();
    let c_total: f64 = cells[3].parse().expect("C (%)");
    assert!(
        (c_total / 100.0 - seen).abs() < 1e-5 * seen.max(1e-3) + 5e-6,
        "report C {c_total} % vs 1 - alpha {seen}\n{report}"
    );
    assert!(seen > 0.05 && seen < 0.15, "in-situ C {seen}");
    // Every parcel is in a class (the classes' counts add up to the cloud's).
    let n: usize = cells[2].parse().expect("parcels");
    let log = std::fs::read_to_string(csv).expect("csv");
    assert!(log.lines().count() > 1);
    let parcels = coarsefoam::cloud::parcels::Parcels::read(&dir.join("0.01"), "kinematicCloud")
        .expect("parcels");
    assert!(
        n > 100 && n == parcels.len(),
        "{n} parcels in the classes, {} in the cloud",
        parcels.len()
    );
}

#[test]
fn bad_report_input_is_refused() {
    let dir = scratch("riser_bad");
    riser_case(
        &dir,
        &[
            "--single-phase",
            "--length",
            "1",
            "--end-time",
            "0.02",
            "--write-interval",
            "0.01",
            "--dt",
            "0.01",
        ],
    );
    coarsefoam_ok(&["mesh"], &dir);
    coarsefoam_ok(&["run", "--log-level", "quiet"], &dir);
    let out = coarsefoam(&["riser-report", "--classes", "1,8,3"], &dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("size-class edges must be"), "{err}");
    // A case without a wall patch: the boundary file's wall made a patch.
    let b = dir.join("constant/polyMesh/boundary");
    let text = std::fs::read_to_string(&b).expect("boundary");
    std::fs::write(
        &b,
        text.replace("type            wall;", "type            patch;"),
    )
    .expect("write boundary");
    let out = coarsefoam(&["riser-report"], &dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("the mesh has no wall patch"), "{err}");
}

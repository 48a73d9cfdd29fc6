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
//!   parcels' volume that the report counts, to 1e-8 (the CSV's digits), and the report's classes
//!   hold every parcel.
//! * One nodule in the developed flow slips at its still-water terminal velocity.
//! * Bad input: a case without a wall, size-class edges that do not increase, a feed on a patch the
//!   mesh lacks, negative sizes.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{coarsefoam, coarsefoam_ok, files, scratch};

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
    // The same to the CSV's 10 digits: the classes' C summed.
    let table = std::fs::read_to_string(csv).expect("csv");
    let c_csv: f64 = table
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .nth(4)
                .and_then(|c| c.parse::<f64>().ok())
                .expect("C column")
        })
        .sum();
    assert!(
        (c_csv / seen - 1.0).abs() < 1e-8,
        "CSV C {c_csv} vs 1 - alpha {seen}"
    );
    let parcels = coarsefoam::cloud::parcels::Parcels::read(&dir.join("0.01"), "kinematicCloud")
        .expect("parcels");
    assert!(
        n > 100 && n == parcels.len(),
        "{n} parcels in the classes, {} in the cloud",
        parcels.len()
    );
}

/// A developed single-phase riser section of `length` diameters in `dir` (3 s of pseudo-transient
/// march at dt 0.01 s), then restarted at time 0 from those fields with one 14 mm nodule on the axis
/// moving up at 2.8 m/s, run for `end` seconds at dt 2 ms.
fn one_nodule_case(dir: &Path, length: &str, end: &str) -> f64 {
    let flow = dir.join("flow");
    riser_case(
        &flow,
        &[
            "--single-phase",
            "--length",
            length,
            "--dt",
            "0.01",
            "--end-time",
            "3",
            "--write-interval",
            "3",
        ],
    );
    coarsefoam_ok(&["mesh"], &flow);
    coarsefoam_ok(&["run", "--log-level", "quiet"], &flow);
    let case = dir.join("nodule");
    riser_case(
        &case,
        &[
            "--single-phase",
            "--length",
            length,
            "--end-time",
            end,
            "--write-interval",
            end,
        ],
    );
    for f in ["U.water", "p", "k.water", "epsilon.water", "nut.water"] {
        std::fs::copy(flow.join("3").join(f), case.join("0").join(f)).expect("copy field");
    }
    std::fs::create_dir_all(case.join("0/uniform")).expect("uniform");
    std::fs::copy(
        flow.join("3/uniform/drivingForceProperties"),
        case.join("0/uniform/drivingForceProperties"),
    )
    .expect("copy the driving gradient");
    let props = case.join("constant/kinematicCloudProperties");
    let text = std::fs::read_to_string(&props).expect("cloud properties");
    let injector = "    injectionModels\n    {\n        nodule\n        {\n            type manualInjection;\n            \
                    massTotal 0;\n            parcelBasisType fixed;\n            nParticle 1;\n            \
                    SOI 0;\n            positionsFile \"kinematicCloudPositions.nodule\";\n            \
                    U0 (0 0 2.8);\n            sizeDistribution\n            {\n                type fixedValue;\n                \
                    fixedValueDistribution { value 0.014; }\n            }\n        }\n    }";
    let edited = text.replace("    injectionModels\n    {\n    }", injector);
    assert_ne!(edited, text, "no empty injectionModels to fill");
    std::fs::write(&props, edited).expect("write cloud properties");
    std::fs::write(
        case.join("constant/kinematicCloudPositions.nodule"),
        "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class vectorField;\n    object \
         kinematicCloudPositions.nodule;\n}\n(\n    (0.0005 0.0003 0.05)\n)\n",
    )
    .expect("positions");
    coarsefoam_ok(&["mesh"], &case);
    coarsefoam_ok(&["run", "--log-level", "quiet"], &case);
    // The undisturbed axial velocity on the axis: the largest of the developed field's cells (the
    // central block has a cell centred on the axis).
    let mesh = coarsefoam::mesh::read_polymesh(&flow.join("constant/polyMesh")).expect("mesh");
    let f = coarsefoam::foam::read_file(&flow.join("3/U.water")).expect("U.water");
    let u: Vec<nalgebra::Vector3<f64>> =
        coarsefoam::field::read_values(&f.body, "internalField", mesh.n_cells()).expect("U");
    u.iter().map(|v| v.z).fold(f64::NEG_INFINITY, f64::max)
}

/// The terminal velocity (m/s) in still water of a sphere of diameter `d` under WenYu's drag at
/// alpha_c = 1 (Schiller-Naumann below Re 1000, Cd 0.44 above), by bisection of the force balance.
fn terminal_velocity(d: f64, rho_p: f64, rho: f64, nu: f64, g: f64) -> f64 {
    let weight = (rho_p - rho) * g * std::f64::consts::PI / 6.0 * d.powi(3);
    let drag = |u: f64| {
        let re = u * d / nu;
        let cd = if re < 1000.0 {
            24.0 / re * (1.0 + 0.15 * re.powf(0.687))
        } else {
            0.44
        };
        0.5 * rho * u * u * cd * std::f64::consts::PI / 4.0 * d * d
    };
    let (mut lo, mut hi) = (1e-9, 20.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if drag(mid) > weight {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn one_nodule_rises_at_the_fluid_velocity_minus_its_terminal_velocity() {
    // Issue 14's must-show on a 1 D section: the nodule stays on the axis, crosses the cyclic ends
    // and rises at U_axis - u_t. Measured on the 5 D section (1.5 s): 2.8137 m/s against 3.4464 -
    // 0.6292 = 2.8172 (slip +0.55 %).
    let dir = scratch("riser_one_nodule");
    let u_axis = one_nodule_case(&dir, "1", "0.4");
    let p = coarsefoam::cloud::parcels::Parcels::read(&dir.join("nodule/0.4"), "kinematicCloud")
        .expect("parcels");
    assert_eq!(p.len(), 1, "the nodule is kept across the cyclic ends");
    let ut = terminal_velocity(0.014, 2000.0, 1025.0, 1.05e-6, 9.81);
    assert!((ut - 0.6292).abs() < 1e-3, "u_t {ut}");
    let w = p.u[0].z;
    let slip = u_axis - w;
    assert!(
        (slip / ut - 1.0).abs() < 0.03,
        "nodule {w} m/s, axis {u_axis} m/s: slip {slip} vs terminal {ut}"
    );
    assert!(
        p.u[0].x.abs() < 1e-3 && p.u[0].y.abs() < 1e-3,
        "{:?}",
        p.u[0]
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

#[test]
fn bad_riser_feeds_are_refused() {
    // A feed by patchInjection on a patch the mesh does not have, and a size distribution with
    // negative sizes: each a located error before the first step, nothing written.
    let dir = scratch("riser_bad_feed");
    riser_case(
        &dir,
        &[
            "--length",
            "1",
            "--end-time",
            "0.004",
            "--write-interval",
            "0.002",
        ],
    );
    coarsefoam_ok(&["mesh"], &dir);
    let props = dir.join("constant/kinematicCloudProperties");
    let text = std::fs::read_to_string(&props).expect("cloud properties");
    let feed = "    injectionModels\n    {\n        feed\n        {\n            type patchInjection;\n            \
                massTotal 1;\n            parcelBasisType fixed;\n            nParticle 1;\n            \
                SOI 0;\n            patchName inlet;\n            duration 1;\n            \
                parcelsPerSecond 100;\n            U0 (0 0 3);\n            flowRateProfile constant 1;\n            \
                sizeDistribution\n            {\n                type fixedValue;\n                \
                fixedValueDistribution { value 0.014; }\n            }\n        }\n";
    let i = text
        .find("    injectionModels\n    {\n")
        .expect("injectionModels");
    let with_feed = format!(
        "{}{feed}{}",
        &text[..i],
        &text[i + "    injectionModels\n    {\n".len()..]
    );
    std::fs::write(&props, &with_feed).expect("write");
    let out = coarsefoam(&["run"], &dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "ran with a feed on no patch");
    assert!(
        err.contains("kinematicCloudProperties") && err.contains("the mesh has no patch 'inlet'"),
        "{err}"
    );
    let negative = text.replacen("minValue    0.018;", "minValue    -0.018;", 1);
    assert_ne!(negative, text);
    std::fs::write(&props, negative).expect("write");
    let out = coarsefoam(&["run"], &dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "ran with negative sizes");
    assert!(
        err.contains("kinematicCloudProperties") && err.contains("need 0 <= minValue < maxValue"),
        "{err}"
    );
    let times: Vec<_> = coarsefoam::case::list_times(&dir).expect("times");
    assert!(times.iter().all(|(t, _)| *t == 0.0), "{times:?}");
}

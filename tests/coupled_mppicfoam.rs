//! The two-way coupled MPPICFoam loop against Debian's MPPICFoam v1912 on its own column tutorial
//! (copied at test time from the openfoam-examples package), with the MPPIC correction models off
//! (packing, damping and isotropy `none`; those passes belong to the packing work), gravity on,
//! every linear solver at tolerance 1e-12 relTol 0, `writePrecision 17` and one time directory per
//! step; the tutorial's schemes as they are. coarsefoam runs in `--compat v1912`.
//!
//! Needs OpenFOAM (fails if it is missing). The whole file took 15 s on a lightly loaded machine and
//! 91 s at a load of ~15 on 2 cores (the tests run MPPICFoam and coarsefoam side by side).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use coarsefoam::compare::{compare_cloud, compare_field};

/// Prepares the column tutorial in `dir` with `seds` (file, sed -E expression) applied, a mesh,
/// and `steps` steps of 2e-4 s written every step.
fn column(dir: &Path, steps: usize, seds: &[(&str, &str)]) {
    let end = format!("{}", 2e-4 * steps as f64);
    let mut edits: Vec<(&str, String)> = vec![
        (
            "constant/kinematicCloudProperties",
            r"s|//gravity;|gravity;|; s/^( *)(packing|damping|isotropy)Model .*/\1\2Model none;/"
                .into(),
        ),
        (
            "system/fvSolution",
            r"s/^([[:space:]]*)tolerance[[:space:]]+[^;]+;/\1tolerance 1e-12;/; s/^([[:space:]]*)relTol[[:space:]]+[^;]+;/\1relTol 0;/".into(),
        ),
        (
            "system/controlDict",
            format!(
                "s/^endTime .*/endTime {end};/; s/^writeControl .*/writeControl timeStep;/; \
                 s/^writeInterval .*/writeInterval 1;/; s/^writePrecision .*/writePrecision 17;/"
            ),
        ),
    ];
    for (f, e) in seds {
        edits.push((f, e.to_string()));
    }
    let edits: Vec<(&str, &str)> = edits.iter().map(|(f, e)| (*f, e.as_str())).collect();
    common::tutorial_case("lagrangian/MPPICFoam/column", dir, &edits);
}

/// MPPICFoam and coarsefoam on two copies of the prepared column; returns (openfoam, coarsefoam)
/// case directories and the two logs.
fn run_both(name: &str, steps: usize, seds: &[(&str, &str)]) -> (PathBuf, PathBuf, String, String) {
    let base = common::scratch(name);
    let of = base.join("openfoam");
    let cf = base.join("coarsefoam");
    column(&of, steps, seds);
    common::copy_tree(&of, &cf);
    common::foam_run_ok(&of, "MPPICFoam > log.MPPICFoam 2>&1");
    let log_cf = common::coarsefoam_ok(&["run", "--compat", "v1912"], &cf);
    let log_of = std::fs::read_to_string(of.join("log.MPPICFoam")).expect("MPPICFoam log");
    (of, cf, log_of, log_cf)
}

/// The number after `key` on every line that has it (for vectors: the component `comp`).
fn logged(log: &str, key: &str, comp: usize) -> Vec<f64> {
    log.lines()
        .filter(|l| l.trim_start().starts_with(key))
        .filter_map(|l| {
            let v = l
                .split('=')
                .nth(1)?
                .trim()
                .trim_matches(|c| c == '(' || c == ')');
            v.split_whitespace().nth(comp)?.parse().ok()
        })
        .collect()
}

/// Fields within `tol` of MPPICFoam's relative to their largest value, with an absolute floor
/// `floor` (a field that is round-off in both codes, as U.air after the first step: 1e-13 to 1e-12
/// m/s in MPPICFoam, 0 or 1e-13 in coarsefoam).
fn check_fields(of: &Path, cf: &Path, time: &str, tol: f64, floor: f64) {
    for name in ["U.air", "p", "alpha.air"] {
        let d = compare_field(of, cf, time, name).expect("fields compare");
        let abs = d.max_internal_rel.max(d.max_boundary_rel) * d.scale;
        assert!(
            abs <= tol * d.scale || abs <= floor,
            "{time} {name}: relative difference {} / {} (scale {})",
            d.max_internal_rel,
            d.max_boundary_rel,
            d.scale
        );
    }
    let c = compare_cloud(of, cf, "kinematicCloud", time).expect("clouds compare");
    assert_eq!((c.n_a, c.n_b, c.matched), (c.n_a, c.n_a, c.n_a), "{time}");
    assert!(c.max_dx_rel <= tol, "{time}: positions {}", c.max_dx_rel);
    assert!(c.max_du_rel <= tol, "{time}: velocities {}", c.max_du_rel);
}

/// Mass equal to all printed digits, z momentum within 1e-14 (its last digit differs by an ulp in
/// about half of the steps: the carrier's sums differ in their last bits).
fn check_log(log_of: &str, log_cf: &str, steps: usize) {
    let (m_of, m_cf) = (
        logged(log_of, "Current mass in system", 0),
        logged(log_cf, "Current mass in system", 0),
    );
    assert_eq!(m_of.len(), steps);
    assert_eq!(m_of, m_cf);
    let (p_of, p_cf) = (
        logged(log_of, "Linear momentum ", 2),
        logged(log_cf, "Linear momentum ", 2),
    );
    assert_eq!(p_of.len(), steps);
    for (k, (a, b)) in p_of.iter().zip(&p_cf).enumerate() {
        assert!(
            (a - b).abs() <= 1e-14 * a.abs(),
            "step {}: {a} vs {b}",
            k + 1
        );
    }
    for key in ["Min cell volume fraction", "Max cell volume fraction"] {
        assert_eq!(logged(log_of, key, 0), logged(log_cf, key, 0), "{key}");
    }
}

#[test]
fn column_one_step_equals_mppicfoam() {
    let (of, cf, log_of, log_cf) = run_both("coupled_column_1", 1, &[]);
    check_fields(&of, &cf, "0.0002", 1e-9, 1e-11);
    check_log(&log_of, &log_cf, 1);
    // What MPPICFoam writes for the coupled carrier.
    for f in [
        "alpha.air",
        "rho.air",
        "mu.air",
        "kinematicCloud:UTrans",
        "kinematicCloud:UCoeff",
        "phi.air",
        "uniform/cumulativeContErr",
    ] {
        assert!(cf.join("0.0002").join(f).is_file(), "{f} not written");
    }
}

#[test]
fn column_hundred_steps_equals_mppicfoam() {
    let (of, cf, log_of, log_cf) = run_both("coupled_column_100", 100, &[]);
    for t in ["0.0002", "0.002", "0.01", "0.02"] {
        check_fields(&of, &cf, t, 1e-6, 1e-11);
    }
    check_log(&log_of, &log_cf, 100);
}

/// `coupled false`: the carrier is still solved with alpha_c (it moves only through alpha_c).
#[test]
fn column_one_way_equals_mppicfoam() {
    let (of, cf, log_of, log_cf) = run_both(
        "coupled_column_oneway",
        5,
        &[(
            "constant/kinematicCloudProperties",
            "s/^( *)coupled .*/\\1coupled false;/",
        )],
    );
    for t in ["0.0002", "0.001"] {
        check_fields(&of, &cf, t, 1e-9, 1e-11);
    }
    check_log(&log_of, &log_cf, 5);
}

/// The other drag correlations on a short run.
#[test]
fn column_drag_variants_equal_mppicfoam() {
    for (k, drag) in [
        "sphereDrag;",
        "WenYuDrag { alphac alpha.air; }",
        "PlessisMasliyahDrag { alphac alpha.air; }",
    ]
    .iter()
    .enumerate()
    {
        let expr = format!("/ErgunWenYuDrag/,/}}/c\\        {drag}");
        let (of, cf, log_of, log_cf) = run_both(
            &format!("coupled_column_drag{k}"),
            5,
            &[("constant/kinematicCloudProperties", &expr)],
        );
        check_fields(&of, &cf, "0.001", 1e-9, 1e-11);
        check_log(&log_of, &log_cf, 5);
    }
}

/// A drag model naming a volume-fraction field the case does not have: an error at its line.
#[test]
fn drag_alphac_field_missing_is_an_error_at_its_line() {
    let dir = common::scratch("coupled_column_bad_alphac").join("case");
    column(
        &dir,
        1,
        &[(
            "constant/kinematicCloudProperties",
            "s/alphac alpha.air;/alphac alpha.water;/",
        )],
    );
    let out = common::coarsefoam(&["run", "--compat", "v1912"], &dir);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("kinematicCloudProperties:")
            && e.contains("alphac alpha.water")
            && e.contains("alpha.air"),
        "{e}"
    );
    assert!(!dir.join("0.0002").exists());
}

/// A cloud step that produces a NaN velocity stops the run naming the parcel and keeps the last
/// complete time directory. The parcels are injected in step 2 with a density of 1e-320 kg/m^3:
/// their mass underflows to zero and v1912's force sums divide 0 by 0.
#[test]
fn a_nan_parcel_velocity_stops_the_run_keeping_the_last_time() {
    let dir = common::scratch("coupled_column_nan").join("case");
    column(
        &dir,
        3,
        &[(
            "constant/kinematicCloudProperties",
            "s/^( *)rho0 .*/\\1rho0 1e-320;/; s/^( *)SOI .*/\\1SOI 0.0003;/",
        )],
    );
    let out = common::coarsefoam(&["run", "--compat", "v1912"], &dir);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("Time = 0.0004") && e.contains("origId 0") && e.contains("NaN"),
        "{e}"
    );
    assert!(dir.join("0.0002/uniform/time").is_file());
    assert!(dir.join("0.0002/p").is_file());
    assert!(!dir.join("0.0004").exists());
}

/// The default mode's coupled run gives the same files on 1 and 2 threads (the exchange is gathered
/// per cell in a fixed order), and stays close to v1912's run.
#[test]
fn default_mode_is_thread_independent_and_near_v1912() {
    let base = common::scratch("coupled_column_threads");
    let one = base.join("one");
    column(&one, 20, &[]);
    let two = base.join("two");
    let compat = base.join("compat");
    common::copy_tree(&one, &two);
    common::copy_tree(&one, &compat);
    for (dir, threads, mode) in [
        (&one, "1", None),
        (&two, "2", None),
        (&compat, "2", Some("v1912")),
    ] {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_coarsefoam"));
        cmd.arg("run").env("RAYON_NUM_THREADS", threads);
        if let Some(m) = mode {
            cmd.args(["--compat", m]);
        }
        let out = cmd.arg(dir).output().expect("coarsefoam runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    for f in [
        "U.air",
        "p",
        "alpha.air",
        "kinematicCloud:UTrans",
        "kinematicCloud:UCoeff",
        "lagrangian/kinematicCloud/U",
        "lagrangian/kinematicCloud/positions",
    ] {
        let a = std::fs::read(one.join("0.004").join(f)).expect("file");
        let b = std::fs::read(two.join("0.004").join(f)).expect("file");
        assert!(a == b, "{f} differs between 1 and 2 threads");
    }
    // The default mode integrates the drag exactly over each sub-step (v1912: implicit Euler) and
    // moves the parcels injected in a step once (v1912 moves them in the injection and again for
    // the whole step, so its parcels are one step ahead: half the velocity after step 1). After 20
    // steps the parcels agree to that step's difference. (U.air is not compared: in this closed
    // column it comes from ddt(alpha_c), i.e. from the steps where parcels cross faces.)
    let c = compare_cloud(&compat, &one, "kinematicCloud", "0.004").expect("compare");
    assert!(c.max_du_rel < 0.06, "velocities {}", c.max_du_rel);
    assert!(c.max_dx_rel < 1e-4, "positions {}", c.max_dx_rel);
}

/// The other forces, integration and source schemes on a short run: cellValueSourceCorrection
/// (the serial path), pressureGradient and virtualMass (DUcDt by cellPoint), nonSphereDrag, the
/// analytical integration, and the explicit source scheme with relaxation 0.5.
#[test]
fn column_force_and_scheme_variants_equal_mppicfoam() {
    let dudt = r"s/^( *)mu.air( +)cell;/\1mu.air\2cell;\n\1DUcDt cellPoint;/";
    let variants = [
        (
            "cvsc",
            r"s/^( *)cellValueSourceCorrection .*/\1cellValueSourceCorrection on;/".to_string(),
        ),
        (
            "pgrad",
            format!(r"s/^( *)gravity;/\1gravity;\n\1pressureGradient {{ U U.air; }}/; {dudt}"),
        ),
        (
            "vmass",
            format!(r"s/^( *)gravity;/\1gravity;\n\1virtualMass {{ U U.air; Cvm 0.5; }}/; {dudt}"),
        ),
        (
            "nonsphere",
            "s/ErgunWenYuDrag/nonSphereDrag/; s/alphac alpha.air;/phi 0.8;/".to_string(),
        ),
        (
            "analytical",
            r"s/^( *)U( +)Euler;/\1U\2analytical;/".to_string(),
        ),
        (
            "explicit",
            r"s/^( *)U( +)semiImplicit 1;/\1U\2explicit 0.5;/".to_string(),
        ),
    ];
    for (name, expr) in &variants {
        let (of, cf, log_of, log_cf) = run_both(
            &format!("coupled_column_{name}"),
            5,
            &[("constant/kinematicCloudProperties", expr)],
        );
        let props = std::fs::read_to_string(cf.join("constant/kinematicCloudProperties"))
            .expect("properties");
        let marker = match *name {
            "cvsc" => "cellValueSourceCorrection on;",
            "pgrad" => "pressureGradient { U U.air; }",
            "vmass" => "Cvm 0.5;",
            "nonsphere" => "phi 0.8;",
            "analytical" => "analytical;",
            _ => "explicit 0.5;",
        };
        assert!(props.contains(marker), "{name}: the sed did not apply");
        check_fields(&of, &cf, "0.001", 1e-9, 1e-11);
        for f in ["kinematicCloud:UTrans", "kinematicCloud:UCoeff"] {
            let d = compare_field(&of, &cf, "0.001", f).expect("compare");
            assert!(
                d.max_internal_rel <= 1e-9,
                "{name} {f}: {}",
                d.max_internal_rel
            );
        }
        check_log(&log_of, &log_cf, 5);
    }
}

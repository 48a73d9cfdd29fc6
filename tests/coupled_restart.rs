//! A coupled MPPICFoam run continued from a written time, against Debian's MPPICFoam v1912
//! continuing from the same time: the running continuity-error sum comes back from
//! `uniform/cumulativeContErr`, and the Courant line comes before each "Time = " line.
//! Needs OpenFOAM (fails without it); about 4 MPPICFoam steps and 2 coarsefoam steps.

mod common;

use std::path::Path;

use coarsefoam::compare::compare_field;
use coarsefoam::foam;

/// The column tutorial in `dir` as tests/coupled_mppicfoam.rs prepares it (no packing models,
/// unless `models`: then the tutorial's implicit packing and stochastic isotropy; tight solver
/// tolerances, written every step at 17 digits), run by MPPICFoam to 2 steps, then set to continue
/// to 4 steps from the latest time.
fn column_two_steps(dir: &Path, models: bool) {
    let src = common::tutorials().join("lagrangian/MPPICFoam/column");
    common::copy_tree(&src, dir);
    let cloud_edit = if models {
        r"s|//gravity;|gravity;|"
    } else {
        r"s|//gravity;|gravity;|; s/^( *)(packing|damping|isotropy)Model .*/\1\2Model none;/"
    };
    let edits = [
        ("constant/kinematicCloudProperties", cloud_edit),
        (
            "system/fvSolution",
            r"s/^([[:space:]]*)tolerance[[:space:]]+[^;]+;/\1tolerance 1e-12;/; s/^([[:space:]]*)relTol[[:space:]]+[^;]+;/\1relTol 0;/",
        ),
        (
            "system/controlDict",
            "s/^endTime .*/endTime 0.0004;/; s/^writeControl .*/writeControl timeStep;/; \
             s/^writeInterval .*/writeInterval 1;/; s/^writePrecision .*/writePrecision 17;/; \
             s/^startFrom .*/startFrom latestTime;/",
        ),
    ];
    let mut script = String::from("find . -name '*.gz' -exec gunzip {} \\; && ");
    for (f, e) in &edits {
        script.push_str(&format!("sed -E -i '{e}' {f} && "));
    }
    script.push_str(
        "blockMesh > log.blockMesh 2>&1 && MPPICFoam > log.first 2>&1 && \
         sed -E -i 's/^endTime .*/endTime 0.0008;/' system/controlDict",
    );
    common::foam_run_ok(dir, &script);
}

/// The value of `<time>/uniform/cumulativeContErr`.
fn cumulative(case: &Path, time: &str) -> f64 {
    let p = case.join(time).join("uniform/cumulativeContErr");
    let f = foam::read_file(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    f.body.scalar("value").expect("value")
}

/// The (mean, max) of every Courant line, checking that each one directly precedes a "Time = "
/// line and that every "Time = " line has one.
fn courants(log: &str) -> Vec<(f64, f64)> {
    let lines: Vec<&str> = log.lines().collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        if l.starts_with("Time = ") {
            let prev = if i > 0 { lines[i - 1] } else { "" };
            let rest = prev
                .strip_prefix("Courant Number mean: ")
                .unwrap_or_else(|| panic!("line {i} {l:?} follows {prev:?}, not a Courant line"));
            let (mean, max) = rest.split_once(" max: ").expect("mean and max");
            out.push((
                mean.trim().parse().expect("mean"),
                max.trim().parse().expect("max"),
            ));
        }
    }
    assert_eq!(
        out.len(),
        log.matches("Courant Number mean").count(),
        "a Courant line away from a time line"
    );
    out
}

#[test]
fn coupled_restart_continues_as_mppicfoam_does() {
    let base = common::scratch("coupled_restart");
    let of = base.join("openfoam");
    let cf = base.join("coarsefoam");
    column_two_steps(&of, false);
    common::copy_tree(&of, &cf);
    common::foam_run_ok(&of, "MPPICFoam > log.MPPICFoam 2>&1");
    let log_cf = common::coarsefoam_ok(&["run", "--compat", "v1912"], &cf);
    let log_of = std::fs::read_to_string(of.join("log.MPPICFoam")).expect("MPPICFoam log");

    // The continuity-error sum continues from the start time's value in both codes. Each step's
    // global error is round-off (1e-23 to 1e-19 here) and differs between the codes, so only
    // the first corrector's sum is compared: start value plus one round-off error, the start
    // value (6.6e-20 here) far above that error, so leaving it out fails this.
    let start = cumulative(&of, "0.0004");
    assert!(start != 0.0);
    let first = |log: &str| -> f64 {
        let l = log
            .lines()
            .find(|l| l.starts_with("time step continuity errors"))
            .expect("a continuity-error line");
        let v = l.rsplit("cumulative = ").next().expect("cumulative");
        v.trim().parse().expect("cumulative value")
    };
    let (c_of, c_cf) = (first(&log_of), first(&log_cf));
    assert!(
        (c_of - start).abs() <= 0.01 * start.abs() && (c_cf - c_of).abs() <= 0.01 * start.abs(),
        "first cumulative continuity error after the restart: MPPICFoam {c_of:e}, coarsefoam \
         {c_cf:e} (start {start:e})"
    );

    // The Courant line before each time line, the same numbers to coarsefoam's 6 digits.
    let (co_of, co_cf) = (courants(&log_of), courants(&log_cf));
    assert_eq!(co_of.len(), 2);
    assert_eq!(co_cf.len(), 2);
    for ((a, b), (c, d)) in co_of.iter().zip(&co_cf) {
        // After the first restarted step the column's carrier is at rest up to round-off
        // (Courant 1e-15 in both codes, different digits): a floor of 1e-12 covers that.
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-5 * x.abs() || x.max(y) <= 1e-12;
        assert!(
            close(*a, *c) && close(*b, *d),
            "Courant {a} {b} (MPPICFoam) vs {c} {d}"
        );
    }

    for t in ["0.0006", "0.0008"] {
        for name in ["U.air", "p"] {
            let d = compare_field(&of, &cf, t, name).expect("fields compare");
            let rel = d.max_internal_rel.max(d.max_boundary_rel);
            assert!(rel <= 1e-9 || rel * d.scale <= 1e-11, "{t} {name}: {rel}");
        }
    }
}

/// With the tutorial's sub-models (implicit packing, stochastic isotropy): v1912 restarts its
/// random stream at the seed, its Gauss sampler empty and the implicit model's old volume fraction
/// from the parcels read, and `--compat v1912` does the same, so the two restarts agree to the
/// parity suites' tolerances (tests/coupled_mppicfoam.rs) for the carrier and the parcels.
#[test]
fn tutorial_models_restart_equals_mppicfoam_restart() {
    let base = common::scratch("coupled_restart_models");
    let of = base.join("openfoam");
    let cf = base.join("coarsefoam");
    column_two_steps(&of, true);
    common::copy_tree(&of, &cf);
    common::foam_run_ok(&of, "MPPICFoam > log.MPPICFoam 2>&1");
    common::coarsefoam_ok(&["run", "--compat", "v1912"], &cf);
    for t in ["0.0006", "0.0008"] {
        for name in ["U.air", "p"] {
            let d = compare_field(&of, &cf, t, name).expect("fields compare");
            let rel = d.max_internal_rel.max(d.max_boundary_rel);
            eprintln!("{t} {name}: {rel:e}");
            assert!(rel <= 1e-6 || rel * d.scale <= 1e-11, "{t} {name}: {rel}");
        }
        let c = coarsefoam::compare::compare_cloud(&of, &cf, "kinematicCloud", t)
            .expect("clouds compare");
        eprintln!("{t} parcels: dx {:e} du {:e}", c.max_dx_rel, c.max_du_rel);
        assert_eq!((c.n_a, c.matched), (c.n_b, c.n_b), "{t}: parcels");
        assert!(
            c.max_dx_rel <= 1e-9 && c.max_du_rel <= 1e-6,
            "{t}: parcels dx {} du {}",
            c.max_dx_rel,
            c.max_du_rel
        );
    }
}

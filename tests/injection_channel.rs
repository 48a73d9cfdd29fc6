//! The injectionChannel tutorial (MPPICFoam), where Debian's MPPICFoam v1912 fails:
//! * coarsefoam runs the tutorial's own settings (patch injection, WenYuDrag, relaxation damping,
//!   stochastic isotropy, linearUpwindV) for 20 steps with injected - escaped mass equal to the
//!   mass in the system to round-off at every step;
//! * MPPICFoam's failure is still the one the notes explain: its continuity error explodes at
//!   step 2, and with the cloud inactive and one pressure corrector its velocity after step 1
//!   differs from DPMFoam's (same carrier equations, same p and phi to every digit) in the y
//!   component of odd-numbered cells only (its tensor-vector product kernel run in place, see
//!   the report of wt/inject), while x is identical.

mod common;

use std::path::{Path, PathBuf};

/// The tutorial copied into `dir`, gunzipped, with `seds` (file, sed -E expression) applied and
/// OpenFOAM's blockMesh run.
fn channel(dir: &Path, seds: &[(&str, &str)]) {
    common::tutorial_case("lagrangian/MPPICFoam/injectionChannel", dir, seds);
}

/// Every value logged after `key =` (the first number after the '=').
fn logged(log: &str, key: &str) -> Vec<f64> {
    log.lines()
        .filter(|l| l.trim_start().starts_with(key))
        .filter_map(|l| {
            let v = l.split('=').nth(1)?.split_whitespace().next()?;
            v.trim_end_matches(',').parse().ok()
        })
        .collect()
}

/// The internal field of a vector volField file (ASCII, non-uniform).
fn internal_vectors(path: &Path) -> Vec<[f64; 3]> {
    let text = std::fs::read_to_string(path).unwrap();
    let at = text.find("internalField").unwrap();
    let rest = &text[at..];
    let open = rest.find("\n(").unwrap() + 2;
    let close = rest[open..].find("\n)").unwrap() + open;
    rest[open..close]
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l
                .trim()
                .trim_matches(|c| c == '(' || c == ')')
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// Per cloud summary of `log`: (mass injected by all injectors, mass escaped through the patches,
/// mass in the system), all cumulative (kg). The "system" escape block counts patch hits, not
/// removals (v1912's meaning), so it is left out.
fn balance(log: &str) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::new();
    let (mut inj, mut esc, mut block_is_system) = (0.0, 0.0, false);
    let mut in_system = None;
    let value = |l: &str, k: usize| -> f64 {
        let v = l.split('=').nth(1).unwrap();
        v.split(',').nth(k).unwrap().trim().parse().unwrap()
    };
    for l in log.lines() {
        let t = l.trim_start();
        if t.starts_with("Current mass in system") {
            if let Some(m) = in_system.take() {
                out.push((inj, esc, m));
            }
            in_system = Some(value(t, 0));
            (inj, esc) = (0.0, 0.0);
        } else if t.starts_with("- mass introduced") {
            inj += value(t, 0);
        } else if t.starts_with("Parcel fate:") {
            block_is_system = t.starts_with("Parcel fate: system");
        } else if t.starts_with("- escape") && !block_is_system {
            esc += value(t, 1);
        }
    }
    if let Some(m) = in_system {
        out.push((inj, esc, m));
    }
    out
}

#[test]
fn coarsefoam_runs_twenty_steps_with_the_mass_balanced() {
    let case = common::scratch("injection_channel_cf").join("case");
    channel(
        &case,
        &[(
            "system/controlDict",
            "s/^endTime .*/endTime 0.002;/; s/^writeInterval .*/writeInterval 0.001;/",
        )],
    );
    let log = common::coarsefoam_ok(&["run"], &case);
    let steps = balance(&log);
    assert_eq!(steps.len(), 20, "one cloud summary per step");
    for (s, &(inj, esc, m)) in steps.iter().enumerate() {
        // About 278 parcels of 0.65 mm (0.144 mg each) per step.
        let expected = 278.0 * 1000.0 * std::f64::consts::PI / 6.0 * 650e-6f64.powi(3);
        assert!(
            (inj / (s + 1) as f64 / expected - 1.0).abs() < 0.05,
            "step {}: injected {inj} kg",
            s + 1
        );
        // The summary prints 6 significant digits: each printed value is off by up to 5e-6 of
        // itself (half a unit in the 6th digit of a leading 1), three of them here.
        assert!(
            (inj - esc - m).abs() <= 1.5e-5 * inj,
            "step {}: injected {inj} - escaped {esc} != in system {m}",
            s + 1
        );
    }
    let times = coarsefoam::case::list_times(&case).unwrap();
    assert_eq!(times.len(), 3, "0, 0.001 and 0.002: {times:?}");
}

/// MPPICFoam v1912 and DPMFoam on copies of `dir`'s prepared case; returns their case dirs.
fn both(name: &str, seds: &[(&str, &str)]) -> (PathBuf, PathBuf, String) {
    let base = common::scratch(name);
    let m = base.join("mppic");
    channel(&m, seds);
    let d = base.join("dpm");
    common::copy_tree(&m, &d);
    let out = common::foam_run(&m, "MPPICFoam");
    let log = String::from_utf8_lossy(&out.stdout).into_owned();
    common::foam_run_ok(&d, "DPMFoam");
    (m, d, log)
}

#[test]
fn mppicfoam_continuity_error_explodes_at_step_two() {
    let m = common::scratch("injection_channel_of").join("case");
    channel(
        &m,
        &[("system/controlDict", "s/^endTime .*/endTime 0.0002;/")],
    );
    // It may end in a floating-point exception: the status is not checked, the log is.
    let out = common::foam_run(&m, "MPPICFoam");
    let log = String::from_utf8_lossy(&out.stdout).into_owned();
    let cont = logged(&log, "time step continuity errors : sum local");
    // Two correctors per step: step 1 small, step 2 beyond any physical value.
    assert!(cont.len() >= 3, "MPPICFoam log:\n{log}");
    assert!(cont[0] < 1e-5 && cont[1] < 1e-5, "step 1: {cont:?}");
    assert!(
        cont[2..].iter().any(|&c| c > 1e6 || c.is_nan()),
        "step 2: {cont:?}"
    );
}

#[test]
fn mppicfoam_velocity_is_wrong_in_odd_cells_only() {
    let seds = [
        (
            "system/controlDict",
            "s/^endTime .*/endTime 0.0001;/; s/^writeInterval .*/writeInterval 0.0001;/; \
             s/^writePrecision .*/writePrecision 17;/",
        ),
        ("system/fvSolution", "s/nCorrectors +2;/nCorrectors 1;/"),
        (
            "constant/kinematicCloudProperties",
            "s/^( *)active +true;/\\1active false;/; s/^( *)packingModel none;/\\1packingModel none;\\n\\1collisionModel none;/",
        ),
    ];
    let (m, d, _) = both("injection_channel_of_inactive", &seds);
    for f in ["p", "phi.air"] {
        assert_eq!(
            std::fs::read(m.join("0.0001").join(f)).unwrap(),
            std::fs::read(d.join("0.0001").join(f)).unwrap(),
            "{f} must be identical"
        );
    }
    let um = internal_vectors(&m.join("0.0001/U.air"));
    let ud = internal_vectors(&d.join("0.0001/U.air"));
    assert_eq!(um.len(), 9776);
    let (mut wrong_odd, mut max_dy) = (0, 0.0f64);
    for (c, (a, b)) in um.iter().zip(&ud).enumerate() {
        assert_eq!(a[0], b[0], "cell {c}: x must be identical");
        let dy = (a[1] - b[1]).abs();
        if c % 2 == 0 {
            assert_eq!(a[1], b[1], "cell {c} (even): y must be identical");
        } else if dy > 1.0 {
            wrong_odd += 1;
        }
        max_dy = max_dy.max(dy);
    }
    // The 7-cell-wide blocks at and near the angled inlets (cells whose faces are not aligned with x
    // and y): 672 odd cells, off by up to 2.8e5 m/s; DPMFoam's largest speed is 28 m/s.
    assert_eq!(wrong_odd, 672);
    assert!(max_dy > 1e5, "{max_dy}");
}

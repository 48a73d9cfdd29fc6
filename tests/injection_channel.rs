//! The injectionChannel tutorial (MPPICFoam), where Debian's MPPICFoam v1912 fails:
//! * coarsefoam runs the tutorial's own settings (patch injection, WenYuDrag, relaxation damping,
//!   stochastic isotropy, linearUpwindV) for 20 steps with injected - escaped mass equal to the
//!   mass in the system to round-off at every step;
//! * no flow crosses the tutorial's symmetry planes (frontAndBack): OpenFOAM's flux there is zero
//!   by construction; coarsefoam's HbyA once took the cell value on symmetry patches, so air left
//!   through them, more than through the outlet by t = 0.02, and the run diverged at t = 0.0256;
//! * with the cloud inactive and a velocity through the symmetry planes (w != 0 in every cell),
//!   coarsefoam's carrier equals DPMFoam's to round-off (this also covers the gradient's face
//!   value on symmetry patches, which was 4e-6 off before);
//! * MPPICFoam's failure is still the one the notes explain: its continuity error explodes at
//!   step 2, and with the cloud inactive and one pressure corrector its velocity after step 1
//!   differs from DPMFoam's (same carrier equations, same p and phi to every digit) in the y
//!   component of odd-numbered cells only (its tensor-vector product kernel run in place, see
//!   the report of wt/inject), while x is identical.

mod common;

use std::path::{Path, PathBuf};

use coarsefoam::foam::{self, Item};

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

/// The values of face field `path` (a `surfaceScalarField`) on patch `patch`: every face value
/// (a uniform value repeated `n` times).
fn patch_values(path: &Path, patch: &str, n: usize) -> Vec<f64> {
    let f = foam::read_file(path).unwrap_or_else(|e| panic!("{e}"));
    let d = f
        .body
        .dict("boundaryField")
        .and_then(|b| b.dict(patch))
        .unwrap_or_else(|e| panic!("{e}"));
    match d.stream("value").unwrap_or_else(|e| panic!("{e}")) {
        [Item::Word(w), v] if w == "uniform" => {
            let x = match v {
                Item::Scalar(x) => *x,
                Item::Label(i) => *i as f64,
                other => panic!("{}: {patch}: uniform {other:?}", path.display()),
            };
            vec![x; n]
        }
        [Item::Word(_), .., Item::List(l)] => l.to_scalars().expect("scalars"),
        other => panic!("{}: {patch}: value {other:?}", path.display()),
    }
}

/// The largest |flux| through `frontAndBack` (the symmetry planes) of `phi.air` in time directory
/// `t` of `case`, relative to the largest |flux| through a face of `lowerInlet` (a fixed inflow).
fn symmetry_flux(case: &Path, t: &str) -> f64 {
    let phi = case.join(t).join("phi.air");
    let sym = patch_values(&phi, "frontAndBack", 9776);
    let inlet = patch_values(&phi, "lowerInlet", 14);
    let max = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(max(&inlet) > 1e-5, "{t}: inlet flux {inlet:?}");
    max(&sym) / max(&inlet)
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
    // No air through the symmetry planes (before the HbyA fix: 4e-3 of an inlet face's flux at
    // 0.001, growing until the run diverged at 0.0256).
    for t in ["0.001", "0.002"] {
        let r = symmetry_flux(&case, t);
        assert!(
            r < 1e-12,
            "t = {t}: flux through frontAndBack {r:e} of an inlet face's"
        );
    }
}

/// The worst difference of a field's internal values (`U.air`, `p`, `phi.air`) between the cases
/// `a` and `b` at time `t`, relative to the largest value in `a`.
fn worst(a: &Path, b: &Path, t: &str, name: &str) -> f64 {
    let numbers = |case: &Path| -> Vec<f64> {
        let path = case.join(t).join(name);
        let f = foam::read_file(&path).unwrap_or_else(|e| panic!("{e}"));
        match f
            .body
            .stream("internalField")
            .unwrap_or_else(|e| panic!("{e}"))
        {
            [Item::Word(_), .., Item::List(l)] => {
                l.to_scalars().or_else(|| l.to_tuples(3)).expect("numbers")
            }
            other => panic!("{}: {other:?}", path.display()),
        }
    };
    let (x, y) = (numbers(a), numbers(b));
    assert_eq!(x.len(), y.len(), "{t}/{name}");
    let max = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let d = x
        .iter()
        .zip(&y)
        .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
    d / max
}

#[test]
fn carrier_with_flow_across_the_symmetry_planes_equals_dpmfoam() {
    // The cloud inactive; U.air = (0, 0, sin(0.37 c)) in cell c, so every cell (all touch
    // frontAndBack: the channel is two cells thick) pushes against a symmetry plane; every
    // solver to 1e-13, relTol 0; three steps.
    let tight = "s/tolerance +1e-0[56];/tolerance 1e-13;/; s/relTol +0\\.[0-9]+;/relTol 0;/";
    let seds = [
        (
            "system/controlDict",
            "s/^endTime .*/endTime 0.0003;/; s/^writeInterval .*/writeInterval 0.0001;/; \
             s/^writePrecision .*/writePrecision 17;/; s/^application .*/application DPMFoam;/",
        ),
        ("system/fvSolution", tight),
        (
            "constant/kinematicCloudProperties",
            "s/^( *)active +true;/\\1active false;/; \
             s/^( *)packingModel none;/\\1packingModel none;\\n\\1collisionModel none;/; \
             s/^( *)alphaMax +0.9;/\\1alphaMax 0.9;\\n\\1youngsModulus 1e8;\\n\\1poissonsRatio 0.35;/",
        ),
    ];
    let base = common::scratch("injection_channel_symmetry");
    let d = base.join("dpm");
    channel(&d, &seds);
    let u0 = d.join("0/U.air");
    let text = std::fs::read_to_string(&u0).unwrap();
    let cells: String = (0..9776)
        .map(|c| format!("(0 0 {:.17e})\n", (0.37 * c as f64).sin()))
        .collect();
    let text = text
        .replace("format      binary;", "format      ascii;")
        .replace(
            "internalField   uniform (0 0 0);",
            &format!("internalField   nonuniform List<vector> 9776\n(\n{cells});"),
        );
    assert!(
        text.contains("nonuniform"),
        "0/U.air: no internalField to replace"
    );
    std::fs::write(&u0, text).unwrap();
    let c = base.join("coarsefoam");
    common::copy_tree(&d, &c);
    common::foam_run_ok(&d, "DPMFoam");
    common::coarsefoam_ok(&["run"], &c);
    for t in ["0.0001", "0.0002", "0.0003"] {
        // Round-off in both codes (DPMFoam's: 4e-18 of an inlet face's flux).
        let r = symmetry_flux(&d, t);
        assert!(r < 1e-12, "DPMFoam at {t}: {r:e}");
        let r = symmetry_flux(&c, t);
        println!("t = {t}: frontAndBack flux / inlet face flux: coarsefoam {r:.3e}");
        assert!(
            r < 1e-12,
            "t = {t}: flux through frontAndBack {r:e} of an inlet face's"
        );
        for f in ["U.air", "p", "phi.air"] {
            // Measured 4.2e-12 at most (p at 0.0002; U and phi 3e-13). Before the fixes: 4e-6
            // with HbyA's patch values fixed alone, the gradient's symmetry face value still the
            // cell's.
            let w = worst(&d, &c, t, f);
            println!("t = {t}: {f} {w:.3e}");
            assert!(w < 1e-10, "t = {t}: {f} differs from DPMFoam's by {w:e}");
        }
    }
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

/// The numbers of a lagrangian field file (one scalar per parcel; a uniform `N{x}` list too).
fn parcel_scalars(path: &Path) -> Vec<f64> {
    let f = foam::read_file(path).unwrap_or_else(|e| panic!("{e}"));
    f.items
        .iter()
        .find_map(|i| match i {
            Item::List(l) => l.to_scalars(),
            _ => None,
        })
        .unwrap_or_else(|| panic!("{}: no list", path.display()))
}

/// (injected, escaped) mass (kg) from a time's `kinematicCloudOutputProperties` (17 digits).
fn injected_escaped(case: &Path, t: &str) -> (f64, f64) {
    let path = case
        .join(t)
        .join("uniform/lagrangian/kinematicCloud/kinematicCloudOutputProperties");
    let f = foam::read_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let models = f
        .body
        .dict("injectionModel")
        .unwrap_or_else(|e| panic!("{e}"));
    let injected = models
        .entries
        .iter()
        .map(|e| match &e.value {
            foam::Value::Dict(d) => d.scalar("massInjected").unwrap_or_else(|e| panic!("{e}")),
            _ => panic!("{}: injectionModel entry {:?}", path.display(), e.key),
        })
        .sum();
    let escaped = f
        .body
        .dict("patchInteractionModel")
        .and_then(|d| d.scalar("escapedMass"))
        .unwrap_or_else(|e| panic!("{e}"));
    (injected, escaped)
}

/// The tutorial unchanged but for its write precision (17 digits, so that the masses can be summed
/// from the files) to its end time, 0.1 s (1000 steps; before the symmetry fix it diverged at
/// 0.0256): injected - escaped mass equal to the mass of the parcels in the system within 1e-13
/// relative at every written time (measured 1.8e-15 at most over the 100
/// written times). About 2 min of CPU in release:
/// `cargo test --release --test injection_channel -- --ignored`.
#[test]
#[ignore]
fn tutorial_runs_to_its_end_with_the_mass_balanced_to_round_off() {
    let case = common::scratch("injection_channel_full").join("case");
    channel(
        &case,
        &[(
            "system/controlDict",
            "s/^writePrecision .*/writePrecision 17;/",
        )],
    );
    let log = common::coarsefoam_ok(&["run"], &case);
    let co = log
        .lines()
        .filter(|l| l.starts_with("Courant Number mean"))
        .count();
    assert_eq!(co, 1000, "one Courant line per step");
    let times = coarsefoam::case::list_times(&case).unwrap();
    assert_eq!(times.last().unwrap().1, "0.1");
    assert_eq!(times.len(), 101);
    for (_, t) in times.iter().skip(1) {
        let dir = case.join(t).join("lagrangian/kinematicCloud");
        let d = parcel_scalars(&dir.join("d"));
        let n = parcel_scalars(&dir.join("nParticle"));
        let rho = parcel_scalars(&dir.join("rho"));
        assert!(d.len() == n.len() && d.len() == rho.len(), "{t}");
        // Compensated (Neumaier) sum: a plain one over 8e4 parcels loses 2e-14 by itself.
        let (mut in_system, mut carry) = (0.0f64, 0.0f64);
        for i in 0..d.len() {
            let m = n[i] * rho[i] * std::f64::consts::PI / 6.0 * d[i].powi(3);
            let t = in_system + m;
            carry += if in_system.abs() >= m.abs() {
                (in_system - t) + m
            } else {
                (m - t) + in_system
            };
            in_system = t;
        }
        in_system += carry;
        let (injected, escaped) = injected_escaped(&case, t);
        let rel = (injected - escaped - in_system) / in_system;
        println!(
            "{t}: injected {injected:e} escaped {escaped:e} in system {in_system:e} ({rel:.2e})"
        );
        assert!(
            rel.abs() < 1e-13,
            "{t}: {injected} - {escaped} != {in_system}"
        );
    }
}

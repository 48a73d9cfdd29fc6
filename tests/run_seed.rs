//! `coarsefoam run --seed N`: the seed of the cloud's one random stream. Injection (a patch injector
//! with random positions and a uniform size distribution) and the stochastic isotropy model (the
//! column tutorial) draw from it: another seed gives other parcels, the same seed the same bytes, and
//! no option the same bytes as `--seed 0` (v1912's serial stream, which the parity tests check).

#[path = "cloud_cases/mod.rs"]
mod cloud_cases;
mod common;

use std::path::Path;

/// The bytes of the lagrangian field `field` of the cloud at `time`.
fn lagrangian(case: &Path, time: &str, field: &str) -> Vec<u8> {
    let p = case
        .join(time)
        .join("lagrangian/kinematicCloud")
        .join(field);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Runs `case` with `args` after `run --quiet`.
fn run(case: &Path, args: &[&str]) {
    let mut a = vec!["run", "--quiet"];
    a.extend_from_slice(args);
    common::coarsefoam_ok(&a, case);
}

#[test]
fn seed_changes_injection_and_repeats_bytes() {
    // 0.005 s at 10^4 parcels/s: ~50 parcels placed at random points of the floor, random sizes.
    let names = ["none", "seed0", "seed1a", "seed1b"];
    let dirs: Vec<_> = names
        .iter()
        .map(|n| {
            let d = cloud_cases::patch_case(&format!("run-seed-inject-{n}"), "1");
            cloud_cases::control(&d, "0.005", "startTime", "ascii");
            cloud_cases::our_mesh(&d);
            d
        })
        .collect();
    run(&dirs[0], &[]);
    run(&dirs[1], &["--seed", "0"]);
    run(&dirs[2], &["--seed", "1"]);
    run(&dirs[3], &["--seed", "1"]);
    let t = "0.005";
    for f in ["positions", "d", "U", "origId"] {
        let none = lagrangian(&dirs[0], t, f);
        assert_eq!(
            none,
            lagrangian(&dirs[1], t, f),
            "{f}: no option vs --seed 0"
        );
        assert_eq!(
            lagrangian(&dirs[2], t, f),
            lagrangian(&dirs[3], t, f),
            "{f}: --seed 1 twice"
        );
    }
    // Other seed: other positions and diameters (each drawn, so every parcel differs).
    for f in ["positions", "d"] {
        assert_ne!(
            lagrangian(&dirs[0], t, f),
            lagrangian(&dirs[2], t, f),
            "{f}: --seed 1 must draw other values than --seed 0"
        );
    }
    let d0 = String::from_utf8_lossy(&lagrangian(&dirs[0], t, "d")).into_owned();
    let d1 = String::from_utf8_lossy(&lagrangian(&dirs[2], t, "d")).into_owned();
    let first = |s: &str| -> Vec<String> {
        let open = s.find("\n(\n").expect("a list of diameters") + 3;
        s[open..].lines().take(5).map(str::to_string).collect()
    };
    let (a, b) = (first(&d0), first(&d1));
    assert!(
        a.iter().zip(&b).all(|(x, y)| x != y),
        "the first diameters must all differ: {a:?} vs {b:?}"
    );
}

#[test]
fn seed_changes_stochastic_isotropy() {
    // The column tutorial (manual injection of fixed-size parcels: no draw), 3 steps: only the
    // stochastic isotropy model draws, so the positions written at t = 0 are the same and the
    // velocities after 3 steps are not.
    let names = ["none", "seed0", "seed5a", "seed5b"];
    let dirs: Vec<_> = names
        .iter()
        .map(|n| {
            let d = common::scratch(&format!("run-seed-column-{n}"));
            common::tutorial_case(
                "lagrangian/MPPICFoam/column",
                &d,
                &[(
                    "system/controlDict",
                    "s/^endTime .*/endTime 0.0006;/; s/^writeInterval .*/writeInterval 0.0006;/",
                )],
            );
            d
        })
        .collect();
    run(&dirs[0], &[]);
    run(&dirs[1], &["--seed", "0"]);
    run(&dirs[2], &["--seed", "5"]);
    run(&dirs[3], &["--seed", "5"]);
    let t = "0.0006";
    for f in ["positions", "U", "UCorrect"] {
        assert_eq!(
            lagrangian(&dirs[0], t, f),
            lagrangian(&dirs[1], t, f),
            "{f}: no option vs --seed 0"
        );
        assert_eq!(
            lagrangian(&dirs[2], t, f),
            lagrangian(&dirs[3], t, f),
            "{f}: --seed 5 twice"
        );
    }
    assert_ne!(
        lagrangian(&dirs[0], t, "U"),
        lagrangian(&dirs[2], t, "U"),
        "U: the isotropy model must draw other values with --seed 5"
    );
    let u = |d: &Path| std::fs::read(d.join(t).join("U.air")).expect("U.air");
    assert_eq!(u(&dirs[0]), u(&dirs[1]), "U.air: no option vs --seed 0");
    assert_eq!(u(&dirs[2]), u(&dirs[3]), "U.air: --seed 5 twice");
}

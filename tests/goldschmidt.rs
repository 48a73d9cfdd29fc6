//! MPPICFoam's Goldschmidt tutorial (copied at test time from the openfoam-examples package): a bed
//! of 24 750 parcels fluidised by air entering through an `interstitialInletVelocity` bottom patch
//! (PlessisMasliyahDrag, gravity, explicit packing, dual averaging). First that coarsefoam runs the
//! tutorial with no file edited; then, with isotropy off, every linear solver at 1e-12 relTol 0 and
//! `writePrecision 17`, that three steps in `--compat v1912` equal Debian's MPPICFoam, including the
//! inlet's interstitial velocity (inletVelocity / alpha on each face).
//!
//! Needs OpenFOAM (fails if it is missing).

mod common;

use std::path::Path;

use coarsefoam::compare::{compare_cloud, compare_field};

fn prepare(dir: &Path, seds: &[(&str, &str)]) {
    common::tutorial_case("lagrangian/MPPICFoam/Goldschmidt", dir, seds);
}

#[test]
fn goldschmidt_runs_unchanged() {
    let dir = common::scratch("goldschmidt_unchanged");
    // Only the end time is shortened (2 steps); every other file is the tutorial's.
    prepare(
        &dir,
        &[("system/controlDict", "s/^endTime .*/endTime 0.0004;/")],
    );
    let log = common::coarsefoam_ok(&["run"], &dir);
    assert!(
        log.contains("Time = 0.0004"),
        "{}",
        &log[..log.len().min(3000)]
    );
}

#[test]
fn goldschmidt_three_steps_equal_mppicfoam() {
    let base = common::scratch("goldschmidt_mppicfoam");
    let (of, cf) = (base.join("openfoam"), base.join("coarsefoam"));
    let seds = [
        (
            "system/controlDict",
            "s/^endTime .*/endTime 0.0006;/; s/^writeInterval .*/writeInterval 0.0002;/; \
             s/^writePrecision .*/writePrecision 17;/",
        ),
        (
            "system/fvSolution",
            "s/^([[:space:]]*)tolerance[[:space:]]+[^;]+;/\\1tolerance 1e-12;/; \
             s/^([[:space:]]*)relTol[[:space:]]+[^;]+;/\\1relTol 0;/",
        ),
        (
            "constant/kinematicCloudProperties",
            "s/^( *)isotropyModel .*/\\1isotropyModel none;/",
        ),
    ];
    prepare(&of, &seds);
    common::copy_tree(&of, &cf);
    common::foam_run_ok(&of, "MPPICFoam > log.MPPICFoam 2>&1");
    common::coarsefoam_ok(&["run", "--compat", "v1912"], &cf);
    let mut worst: f64 = 0.0;
    for t in ["0.0002", "0.0006"] {
        for f in ["U.air", "p", "alpha.air", "phi.air"] {
            let d = compare_field(&of, &cf, t, f).expect("fields compare");
            println!(
                "{t} {f}: internal {:.3e}, patches {:.3e}",
                d.max_internal_rel, d.max_boundary_rel
            );
            worst = worst.max(d.max_internal_rel).max(d.max_boundary_rel);
        }
        let c = compare_cloud(&of, &cf, "kinematicCloud", t).expect("clouds compare");
        println!(
            "{t} parcels {} / {}: dx {:.3e}, dU {:.3e}",
            c.n_a, c.n_b, c.max_dx_rel, c.max_du_rel
        );
        assert_eq!((c.matched, c.n_b), (c.n_a, c.n_a), "{t}: the same parcels");
        worst = worst.max(c.max_dx_rel).max(c.max_du_rel);
    }
    assert!(worst < 1e-9, "worst relative difference {worst:.3e}");
    // The inlet velocity is the interstitial one: the bed's volume fraction there is below 1, so
    // the face values exceed the superficial 1.875 m/s (the test bites on a plain fixedValue).
    let text = std::fs::read_to_string(cf.join("0.0002/U.air")).expect("U.air");
    let bottom = &text[text.find("bottom").expect("bottom patch")..];
    let bottom = &bottom[..bottom.find('}').expect("end of patch")];
    assert!(bottom.contains("interstitialInletVelocity"), "{bottom}");
    assert!(
        bottom.contains("inletVelocity   uniform (0 0 1.875)"),
        "{bottom}"
    );
    assert!(bottom.contains("nonuniform"), "{bottom}");
}

//! MPPIC correction passes against Debian's MPPICFoam (v1912) on the column tutorial with its
//! particle forces removed: the parcels then move only by the correction passes (implicit packing
//! with `applyGravity`, explicit packing, relaxation damping, stochastic isotropy), so their motion
//! does not depend on the fluid and coarsefoam runs them with the carrier frozen (`coupled false`
//! in both copies; without forces the cloud puts nothing into the fluid either way). Linear solver
//! tolerances are tight (1e-12, relTol 0) and both codes write 17 digits.
//!
//! Each variant runs 1 step and 100 steps (isotropy: 20; the packed bed: 500) in both codes and
//! compares parcel positions, velocities and `UCorrect` (matched by origId), and the cloud lines of
//! the logs (mass, momentum, min/max cell volume fraction) at every step. Two coupled variants keep
//! the tutorial's drag and two-way coupling (the carrier solved; U.air, p and alpha.air compared
//! too): isotropy off, and the tutorial's stochastic isotropy. Bad input: implicit packing without
//! its `kinematicCloud:alpha` solver entry. The file takes 35-70 s in debug on a loaded machine.

mod common;

use std::collections::HashMap;
use std::io::Read as _;
use std::path::{Path, PathBuf};

use coarsefoam::cloud::parcels::Parcels;
use coarsefoam::compare::{compare_cloud, compare_field};

/// The column tutorial copied into `dir`, its positions file unpacked.
fn copy_column(dir: &Path) {
    let src = common::tutorials().join("lagrangian/MPPICFoam/column");
    common::copy_tree(&src, dir);
    let gz = dir.join("constant/kinematicCloudPositions.gz");
    if gz.exists() {
        let mut text = String::new();
        flate2::read::GzDecoder::new(std::fs::File::open(&gz).expect("open positions"))
            .read_to_string(&mut text)
            .expect("gunzip positions");
        std::fs::write(dir.join("constant/kinematicCloudPositions"), text).expect("write");
        std::fs::remove_file(&gz).expect("remove gz");
    }
}

fn edit(path: &Path, f: impl FnOnce(String) -> String) {
    let t = std::fs::read_to_string(path).expect("read");
    std::fs::write(path, f(t)).expect("write");
}

/// One variant of the column: `cloud` edits `kinematicCloudProperties` (after the common ones:
/// no drag, coupled false, isotropy none).
struct Variant {
    name: &'static str,
    cloud: fn(String) -> String,
    /// Keep the tutorial's drag and two-way coupling (the carrier is solved, with the tutorial's
    /// schemes).
    coupled: bool,
}

/// Sets up the variant in `dir` for `steps` steps, written at the last one.
fn prepare(dir: &Path, v: &Variant, steps: u32) {
    copy_column(dir);
    edit(&dir.join("constant/kinematicCloudProperties"), |t| {
        let t = if v.coupled {
            t
        } else {
            let a = t.find("ErgunWenYuDrag").expect("drag entry");
            let b = a + t[a..].find('}').expect("end of drag entry") + 1;
            let t = format!("{}{}", &t[..a], &t[b..]);
            common::set_key(&t, "coupled", "false")
        };
        let t = common::set_key(&t, "isotropyModel", "none");
        (v.cloud)(t)
    });
    edit(&dir.join("system/fvSolution"), |t| {
        let t = common::set_key(&t, "tolerance", "1e-12");
        common::set_key(&t, "relTol", "0")
    });
    edit(&dir.join("system/controlDict"), |t| {
        let t = common::set_key(&t, "endTime", &format!("{}", f64::from(steps) / 5000.0));
        let t = common::set_key(&t, "writeControl", "timeStep");
        let t = common::set_key(&t, "writeInterval", &steps.to_string());
        common::set_key(&t, "writePrecision", "17")
    });
}

/// The cloud lines of a log, per step: key -> values in step order.
fn cloud_lines(log: &str) -> HashMap<&'static str, Vec<Vec<f64>>> {
    let keys = [
        "Current mass in system",
        "Linear momentum",
        "Min cell volume fraction",
        "Max cell volume fraction",
    ];
    let mut out: HashMap<&'static str, Vec<Vec<f64>>> = HashMap::new();
    for l in log.lines() {
        let t = l.trim_start();
        for k in keys {
            if t.starts_with(k) {
                let v = t.split('=').nth(1).unwrap_or("");
                let nums = v
                    .trim()
                    .trim_matches(|c| c == '(' || c == ')')
                    .split_whitespace()
                    .map(|x| x.parse::<f64>().expect("a number"))
                    .collect();
                out.entry(k).or_default().push(nums);
            }
        }
    }
    out
}

/// Largest |UCorrect_a - UCorrect_b| over the largest |UCorrect_a|, parcels matched by origId.
fn u_correct_diff(a: &Path, b: &Path, time: &str) -> (f64, f64) {
    let pa = Parcels::read(&a.join(time), "kinematicCloud").expect("read a");
    let pb = Parcels::read(&b.join(time), "kinematicCloud").expect("read b");
    let by_id: HashMap<i64, usize> = (0..pb.len()).map(|i| (pb.orig_id[i], i)).collect();
    let scale = pa.u_correct.iter().map(|u| u.norm()).fold(0.0, f64::max);
    let mut d: f64 = 0.0;
    for i in 0..pa.len() {
        let j = by_id[&pa.orig_id[i]];
        d = d.max((pa.u_correct[i] - pb.u_correct[j]).norm());
    }
    (d / scale.max(f64::MIN_POSITIVE), scale)
}

/// Runs the variant for `steps` steps in both codes and checks parcels and logs to `tol`.
/// Returns both case directories and MPPICFoam's log.
fn crosscheck(v: &Variant, steps: u32, tol: f64) -> (PathBuf, PathBuf, String) {
    let of = common::scratch(&format!("packing-{}-{steps}-of", v.name));
    let cf = common::scratch(&format!("packing-{}-{steps}-cf", v.name));
    prepare(&of, v, steps);
    prepare(&cf, v, steps);
    common::foam_run_ok(&of, "blockMesh");
    let of_log =
        String::from_utf8_lossy(&common::foam_run_ok(&of, "MPPICFoam").stdout).into_owned();
    // The same mesh for both: our blockMesh's points differ from v1912's in the last bit for 16
    // of the 164 points of this mesh, and explicit packing's test of the sign of
    // (U - u_mean) . grad(alpha) turns on round-off where all parcels of a cell move alike.
    common::copy_tree(&of.join("constant/polyMesh"), &cf.join("constant/polyMesh"));
    let cf_log = common::coarsefoam_ok(&["run", "--compat", "v1912"], &cf);
    let time = coarsefoam::case::time_name(
        f64::from(steps) / 5000.0,
        coarsefoam::case::TimeFormat::General,
        6,
    );
    let d = compare_cloud(&of, &cf, "kinematicCloud", &time).expect("compare");
    let (duc, uc_scale) = u_correct_diff(&of, &cf, &time);
    println!(
        "{} after {steps} steps (t = {time}): {} parcels, max |dx|/L {:.3e}, max |dU|/Umax {:.3e}, \
         max |dUCorrect|/max|UCorrect| {duc:.3e} (max |UCorrect| {uc_scale:.3e})",
        v.name, d.matched, d.max_dx_rel, d.max_du_rel
    );
    assert_eq!((d.n_a, d.n_b, d.matched), (2873, 2873, 2873), "{d:?}");
    assert!(d.max_dx_rel < tol && d.max_du_rel < tol, "{d:?}");
    assert!(duc < tol, "UCorrect differs by {duc:e}");
    if v.coupled {
        for name in ["U.air", "p", "alpha.air"] {
            let f = compare_field(&of, &cf, &time, name).expect("fields compare");
            let rel = f.max_internal_rel.max(f.max_boundary_rel);
            println!("    {name}: max difference {rel:.3e} of {:.3e}", f.scale);
            // U.air is round-off after the first step (3e-13 m/s in MPPICFoam): an absolute floor.
            assert!(rel < tol || rel * f.scale < 1e-15, "{name}: {f:?}");
        }
    }
    // The logs' cloud lines, step by step.
    let (la, lb) = (cloud_lines(&of_log), cloud_lines(&cf_log));
    for (k, va) in &la {
        let vb = &lb[k];
        assert_eq!(
            va.len(),
            steps as usize,
            "{k}: one line per step in MPPICFoam's log"
        );
        assert_eq!(va.len(), vb.len(), "{k}: lines per log");
        let scale = va
            .iter()
            .flatten()
            .map(|x| x.abs())
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let worst = va
            .iter()
            .zip(vb)
            .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
            .fold(0.0, f64::max);
        println!("    log `{k}`: max difference {:.3e} of {scale:.3e}", worst);
        assert!(worst <= tol * scale, "{k}: {va:?} vs {vb:?}");
    }
    (of, cf, of_log)
}

const IMPLICIT: Variant = Variant {
    name: "implicit",
    cloud: |t| t,
    coupled: false,
};

#[test]
fn implicit_packing_equals_mppicfoam_after_1_and_100_steps() {
    crosscheck(&IMPLICIT, 1, 1e-9);
    let (of, _, _) = crosscheck(&IMPLICIT, 100, 1e-6);
    // The check is not empty: the packing correction moved the parcels (about -2 mm/s at t = 0.02
    // in v1912's own output).
    let (_, scale) = u_correct_diff(&of, &of, "0.02");
    assert!(scale > 1e-3, "max |UCorrect| = {scale}");
}

#[test]
fn column_tutorial_with_drag_and_implicit_packing_equals_mppicfoam() {
    // The tutorial itself (two-way coupled, ErgunWenYuDrag, dual averaging, implicit packing with
    // gravity), isotropy off. Parcels, U.air, p and alpha.air after 1 and 100 steps.
    let v = Variant {
        name: "column",
        cloud: |t| t,
        coupled: true,
    };
    crosscheck(&v, 1, 1e-9);
    crosscheck(&v, 100, 1e-6);
}

#[test]
fn column_tutorial_with_stochastic_isotropy_equals_mppicfoam_draw_for_draw() {
    // The tutorial's own sub-models, stochastic isotropy included (only the solver tolerances and
    // the write settings differ from the packaged case): the same random draws in the same order.
    let v = Variant {
        name: "column-isotropy",
        cloud: |t| common::set_key(&t, "isotropyModel", "stochastic"),
        coupled: true,
    };
    let (of, _, _) = crosscheck(&v, 100, 1e-6);
    let p = Parcels::read(&of.join("0.02"), "kinematicCloud").expect("read");
    let side =
        p.u.iter()
            .map(|u| u.x.abs().max(u.y.abs()))
            .fold(0.0, f64::max);
    assert!(
        side > 1e-6,
        "no parcel was resampled: max sideways speed {side}"
    );
}

#[test]
fn implicit_packing_with_gravity_into_a_packed_bed_equals_mppicfoam() {
    // With the gravity force the parcels fall onto the bottom wall and pack: by t = 0.1 s (500
    // steps) the largest cell volume fraction is 0.614, above alphaPacked (0.6), where the stress
    // is stiff. Round-off differences grow there (measured: 3e-14 in positions at 0.1 s, 1e-12 at
    // 0.14 s, 1e-5 at 0.15 s as the bed settles), so the check stops at 0.1 s.
    let v = Variant {
        name: "bed",
        cloud: |t| t.replace("//gravity;", "gravity;"),
        coupled: false,
    };
    let (_, _, log) = crosscheck(&v, 500, 1e-9);
    let max = cloud_lines(&log)["Max cell volume fraction"]
        .iter()
        .map(|v| v[0])
        .fold(0.0, f64::max);
    assert!(
        max > 0.6,
        "the bed did not pack: max cell volume fraction {max}"
    );
}

#[test]
fn explicit_packing_with_basic_averaging_and_gravity_equals_mppicfoam() {
    // Explicit packing acts on parcels moving up the volume-fraction gradient: gravity (and the
    // bounce off the bottom wall) gives them the velocity differences it needs.
    let v = Variant {
        name: "explicit",
        cloud: |t| {
            let t = common::set_key(&t, "averagingMethod", "basic");
            let t = common::set_key(&t, "packingModel", "explicit");
            t.replace("//gravity;", "gravity;")
        },
        coupled: false,
    };
    crosscheck(&v, 1, 1e-9);
    let (of, _, _) = crosscheck(&v, 100, 1e-6);
    let (_, scale) = u_correct_diff(&of, &of, "0.02");
    assert!(scale > 1e-5, "max |UCorrect| = {scale}");
}

#[test]
fn relaxation_damping_with_implicit_packing_equals_mppicfoam() {
    let v = Variant {
        name: "damping",
        cloud: |t| {
            let t = common::set_key(&t, "dampingModel", "relaxation");
            t.replace("//gravity;", "gravity;")
        },
        coupled: false,
    };
    crosscheck(&v, 100, 1e-6);
}

#[test]
fn stochastic_isotropy_equals_mppicfoam_draw_for_draw() {
    // Parity here needs v1912's random stream, its sampleGauss quirk and its draw order: the
    // three Gaussian components of a resampled velocity are drawn z first.
    let v = Variant {
        name: "isotropy",
        cloud: |t| {
            let t = t.replacen("isotropyModel none;", "isotropyModel stochastic;", 1);
            t.replace("//gravity;", "gravity;")
        },
        coupled: false,
    };
    let (of, _, _) = crosscheck(&v, 20, 1e-6);
    // The resampling gave the parcels sideways velocities (none without isotropy).
    let p = Parcels::read(&of.join("0.004"), "kinematicCloud").expect("read");
    let side =
        p.u.iter()
            .map(|u| u.x.abs().max(u.y.abs()))
            .fold(0.0, f64::max);
    assert!(side > 0.0, "no parcel was resampled");
}

#[test]
fn implicit_packing_without_its_solver_entry_is_refused() {
    let dir = common::scratch("packing-no-solver");
    prepare(&dir, &IMPLICIT, 1);
    edit(&dir.join("system/fvSolution"), |t| {
        t.replace("kinematicCloud:alpha", "kinematicCloud:beta")
    });
    let case = coarsefoam::case::Case::read(&dir).expect("the case");
    let e = coarsefoam::cloud::settings::CloudSettings::read(&case, "kinematicCloud")
        .expect_err("no kinematicCloud:alpha solver");
    let msg = e.to_string();
    println!("{msg}");
    assert!(
        msg.contains("kinematicCloud:alpha") && msg.contains("fvSolution"),
        "{msg}"
    );
    assert!(
        msg.contains("kinematicCloudProperties"),
        "names the file: {msg}"
    );
}

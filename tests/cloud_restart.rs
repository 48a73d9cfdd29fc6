//! Restarts continue a run: the injectors' counters and the patch fates come back from
//! `uniform/lagrangian/<cloud>/<cloud>OutputProperties` (as in v1912), the next `origId` from
//! `cloudProperties`, and in the default mode the random stream from coarsefoam's state file, so a
//! run of 2T equals a run of T plus a restart for T bit for bit. In `--compat v1912` a restart
//! restarts the random stream at its seed as MPPICFoam's does, and equals MPPICFoam's restart.

mod cloud_cases;
mod common;

use cloud_cases::{control, our_mesh, patch_case};
use std::path::Path;

use coarsefoam::cloud::motion::Mode;
use coarsefoam::compare::compare_cloud;
use coarsefoam::foam;
use coarsefoam::run::{RunOptions, run};

fn body(path: &Path) -> foam::FoamFile {
    foam::read_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every lagrangian file and the uniform cloud files of time `t` are equal in `a` and `b`.
fn same_cloud_files(a: &Path, b: &Path, t: &str) {
    let la = a.join(t).join("lagrangian/kinematicCloud");
    let mut names: Vec<String> = std::fs::read_dir(&la)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(names.len() >= 10, "{names:?}");
    for n in &names {
        let fa = body(&la.join(n));
        let fb = body(&b.join(t).join("lagrangian/kinematicCloud").join(n));
        assert_eq!(fa.items.len(), fb.items.len(), "{n}");
        for (x, y) in fa.items.iter().zip(&fb.items) {
            assert!(
                foam::value::items_same(x, y),
                "{t}/{n} differs after the restart"
            );
        }
    }
    for n in [
        "kinematicCloudOutputProperties",
        "cloudProperties",
        coarsefoam::cloud::output::properties::STATE_FILE,
    ] {
        let p = format!("{t}/uniform/lagrangian/kinematicCloud/{n}");
        let (fa, fb) = (body(&a.join(&p)), body(&b.join(&p)));
        assert!(foam::value::dicts_same(&fa.body, &fb.body), "{p} differs");
    }
}

fn quiet(mode: Mode) -> RunOptions {
    RunOptions {
        quiet: true,
        mode,
        ..Default::default()
    }
}

/// `localInteraction` escapes (summed over entries), `parcelsAddedTotal`, `nInjections` and
/// `massInjected` of a time.
fn counters(case: &Path, t: &str) -> (i64, i64, i64, f64) {
    let f = body(&case.join(format!(
        "{t}/uniform/lagrangian/kinematicCloud/kinematicCloudOutputProperties"
    )));
    let inj = f
        .body
        .dict("injectionModel")
        .unwrap()
        .dict("model1")
        .unwrap();
    let li = f
        .body
        .dict("patchInteractionModel")
        .unwrap()
        .dict("localInteraction")
        .unwrap();
    let n_escape: i64 = li.get("nEscape").unwrap().stream().unwrap()[0]
        .as_list()
        .unwrap()
        .items()
        .iter()
        .map(|e| e.as_list().unwrap().items()[0].as_i64().unwrap())
        .sum();
    (
        n_escape,
        inj.scalar("parcelsAddedTotal").unwrap() as i64,
        inj.label("nInjections").unwrap(),
        inj.scalar("massInjected").unwrap(),
    )
}

#[test]
fn patch_injection_restart_equals_one_run_bit_for_bit() {
    let full = patch_case("restart-patch-full", "0.03");
    our_mesh(&full);
    control(&full, "0.02", "startTime", "binary");
    run(&full, &quiet(Mode::Accurate)).unwrap();
    let split = patch_case("restart-patch-split", "0.03");
    our_mesh(&split);
    control(&split, "0.01", "startTime", "binary");
    run(&split, &quiet(Mode::Accurate)).unwrap();
    let (esc, added, _, _) = counters(&split, "0.01");
    assert!(
        esc > 0 && added > esc,
        "escapes before the restart: {esc} of {added}"
    );
    control(&split, "0.02", "latestTime", "binary");
    let second = run(&split, &quiet(Mode::Accurate)).unwrap();
    assert_eq!(second.steps, 10, "the second run must start from 0.01 s");
    same_cloud_files(&full, &split, "0.02");
    let (e1, a1, n1, _) = counters(&full, "0.02");
    assert!(e1 > esc && a1 > added && n1 == 20, "({e1}, {a1}, {n1})");
}

#[test]
fn manual_injection_restart_equals_one_run_bit_for_bit() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/gravity-box");
    let full = common::scratch("restart-manual-full");
    let split = common::scratch("restart-manual-split");
    common::copy_tree(&src, &full);
    common::copy_tree(&src, &split);
    our_mesh(&full);
    our_mesh(&split);
    control(&full, "0.04", "startTime", "binary");
    run(&full, &quiet(Mode::Accurate)).unwrap();
    control(&split, "0.02", "startTime", "binary");
    run(&split, &quiet(Mode::Accurate)).unwrap();
    control(&split, "0.04", "latestTime", "binary");
    run(&split, &quiet(Mode::Accurate)).unwrap();
    same_cloud_files(&full, &split, "0.04");
}

#[test]
fn v1912_restart_equals_mppicfoam_restart() {
    // MPPICFoam to 0.01 s, then restarted to 0.02 s; the same with --compat v1912. Both restart the
    // cloud's random stream at seed 0, so the parcels injected after the restart are the same.
    let of = patch_case("restart-patch-mppicfoam", "0.03");
    let cf = common::scratch("restart-patch-coarsefoam");
    common::copy_tree(&of, &cf);
    common::foam_run_ok(&of, "blockMesh");
    common::copy_tree(&of.join("constant/polyMesh"), &cf.join("constant/polyMesh"));
    for (end, from) in [("0.01", "startTime"), ("0.02", "latestTime")] {
        control(&of, end, from, "ascii");
        control(&cf, end, from, "ascii");
        common::foam_run_ok(&of, "MPPICFoam");
        run(&cf, &quiet(Mode::V1912)).unwrap();
    }
    for t in ["0.01", "0.011", "0.02"] {
        let d = compare_cloud(&of, &cf, "kinematicCloud", t).unwrap();
        println!(
            "{t}: {} / {} parcels matched, max |dx|/L {:.3e}, max |dU|/Umax {:.3e}, max |dd|/dmax {:?}",
            d.matched, d.n_a, d.max_dx_rel, d.max_du_rel, d.max_dd_rel
        );
        assert!(
            d.n_a > 0 && d.n_a == d.n_b && d.matched == d.n_a,
            "t = {t}: {d:?}"
        );
        assert!(d.max_dx_rel < 1e-9 && d.max_du_rel < 1e-9, "t = {t}: {d:?}");
        assert!(d.max_dd_rel.is_some_and(|x| x < 1e-12), "t = {t}: {d:?}");
        let (a, b) = (counters(&of, t), counters(&cf, t));
        println!("{t}: MPPICFoam (escaped, added, nInjections, mass) {a:?}, coarsefoam {b:?}");
        assert_eq!((a.0, a.1, a.2), (b.0, b.1, b.2), "t = {t}");
        assert!(a.0 > 0, "t = {t}: some parcels must have escaped");
        assert!(
            (a.3 - b.3).abs() <= 1e-14 * a.3,
            "t = {t}: mass {a:?} vs {b:?}"
        );
    }
}

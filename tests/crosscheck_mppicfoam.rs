//! Cross-check with Debian's MPPICFoam (v1912): `foam-cases/gravity-box`, 1000 parcels under gravity
//! (no drag, one-way) bouncing in a walled box. In the v1912 compatibility mode, positions and
//! velocities after 1, 10 and 100 steps equal MPPICFoam's to 1e-9 relative.

mod common;

use std::path::Path;

use coarsefoam::cloud::motion::Mode;
use coarsefoam::compare::compare_cloud;
use coarsefoam::run::{RunOptions, run};

#[test]
fn gravity_box_equals_mppicfoam_step_for_step() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/gravity-box");
    let of = common::scratch("xcheck-gravity-mppicfoam");
    let cf = common::scratch("xcheck-gravity-coarsefoam");
    common::copy_tree(&src, &of);
    common::copy_tree(&src, &cf);
    common::foam_run_ok(&of, "blockMesh");
    let log = String::from_utf8_lossy(&common::foam_run_ok(&of, "MPPICFoam").stdout).into_owned();
    // Our own mesh (byte-identical to blockMesh's after the banner, see tests/blockmesh_vs_openfoam).
    let m = coarsefoam::mesh::blockmesh::block_mesh_case(&cf).unwrap();
    coarsefoam::mesh::write_polymesh(&cf.join("constant/polyMesh"), &m, &Default::default())
        .unwrap();
    let opts = RunOptions {
        quiet: true,
        mode: Mode::V1912,
        ..Default::default()
    };
    run(&cf, &opts).unwrap();
    let mut bounced = false;
    for t in ["0.001", "0.01", "0.1"] {
        let d = compare_cloud(&of, &cf, "kinematicCloud", t).unwrap();
        println!(
            "{t}: {} parcels, max |dx|/L {:.3e}, max |dU|/Umax {:.3e}, max |dd|/dmax {:?}",
            d.matched, d.max_dx_rel, d.max_du_rel, d.max_dd_rel
        );
        assert_eq!((d.n_a, d.n_b, d.matched), (1000, 1000, 1000), "t = {t}");
        assert!(d.max_dx_rel < 1e-9 && d.max_du_rel < 1e-9, "t = {t}: {d:?}");
        assert!(d.max_dd_rel.is_some_and(|dd| dd < 1e-12), "t = {t}: {d:?}");
    }
    // The check covers wall bounces: some parcels' velocities are no longer U0 + g' t.
    let u = coarsefoam::foam::read_file(&of.join("0.1/lagrangian/kinematicCloud/U")).unwrap();
    let v = u.items[0].as_list().unwrap().to_tuples(3).unwrap();
    for c in v.chunks(3) {
        if (c[0] - 0.3).abs() > 1e-9 || (c[1] + 0.2).abs() > 1e-9 {
            bounced = true;
        }
    }
    assert!(
        bounced,
        "no parcel hit a side wall: the case does not test wall interaction"
    );
    // The cloud totals MPPICFoam logs at the last step equal ours (mass, momentum, kinetic energy).
    let last = |key: &str| -> String {
        let line = log
            .lines()
            .rev()
            .find(|l| l.trim_start().starts_with(key))
            .unwrap();
        line.split('=').nth(1).unwrap().trim().to_string()
    };
    let p = coarsefoam::cloud::parcels::Parcels::read(&cf.join("0.1"), "kinematicCloud").unwrap();
    let t = p.totals();
    let mass: f64 = last("Current mass in system").parse().unwrap();
    let ke: f64 = last("Linear kinetic energy").parse().unwrap();
    let mom: Vec<f64> = last("Linear momentum")
        .trim_matches(|c| c == '(' || c == ')')
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    println!("MPPICFoam: mass {mass:e}, momentum {mom:?}, KE {ke:e}\nours:\n{t}");
    assert!(
        (t.mass - mass).abs() <= 1e-14 * mass,
        "mass {} vs {mass}",
        t.mass
    );
    assert!(
        (t.kinetic_energy - ke).abs() <= 1e-12 * ke,
        "KE {} vs {ke}",
        t.kinetic_energy
    );
    let mn = t.momentum.norm();
    for (k, m) in mom.iter().enumerate() {
        assert!(
            (t.momentum[k] - m).abs() <= 1e-12 * mn,
            "momentum {k}: {} vs {m}",
            t.momentum[k]
        );
    }
}

#[test]
fn patch_injection_matches_mppicfoam_counts_and_velocities() {
    // patchInjection from the floor of gravity-box at 10^4 parcels/s for 0.01 s (uniform diameters
    // 0.5-2 mm): in the v1912 compatibility mode the parcels added per step, their positions,
    // velocities and diameters equal MPPICFoam's (same random draws: count, area, point in the
    // triangle, offset, diameter; the floor's quads split as v1912 splits them).
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/gravity-box");
    let of = common::scratch("xcheck-patchinj-mppicfoam");
    let cf = common::scratch("xcheck-patchinj-coarsefoam");
    common::copy_tree(&src, &of);
    let props = of.join("constant/kinematicCloudProperties");
    let s = std::fs::read_to_string(&props).unwrap();
    let a = s.find("        model1\n        {").unwrap();
    let b = s.find("    dispersionModel").unwrap();
    let injector = "        model1\n        {\n            type patchInjection; patch floor; parcelBasisType fixed;\n            nParticle 1; SOI 0; duration 0.01; parcelsPerSecond 10000;\n            flowRateProfile constant 1; massTotal 1e-3; U0 (0 0 1);\n            sizeDistribution { type uniform; uniformDistribution { minValue 0.0005; maxValue 0.002; } }\n        }\n    }\n\n";
    std::fs::write(&props, format!("{}{}{}", &s[..a], injector, &s[b..])).unwrap();
    let cd = of.join("system/controlDict");
    let c = std::fs::read_to_string(&cd)
        .unwrap()
        .replace("endTime         0.1;", "endTime         0.02;");
    std::fs::write(&cd, c).unwrap();
    common::copy_tree(&of, &cf);
    common::foam_run_ok(&of, "blockMesh");
    common::foam_run_ok(&of, "MPPICFoam");
    common::copy_tree(&of.join("constant/polyMesh"), &cf.join("constant/polyMesh"));
    let opts = RunOptions {
        quiet: true,
        mode: Mode::V1912,
        ..Default::default()
    };
    run(&cf, &opts).unwrap();
    for (t, n) in [("0.001", 10), ("0.005", 50), ("0.02", 100)] {
        let d = compare_cloud(&of, &cf, "kinematicCloud", t).unwrap();
        println!(
            "{t}: {} parcels, max |dx|/L {:.3e}, max |dU|/Umax {:.3e}, max |dd|/dmax {:?}",
            d.matched, d.max_dx_rel, d.max_du_rel, d.max_dd_rel
        );
        assert_eq!((d.n_a, d.n_b, d.matched), (n, n, n), "t = {t}");
        assert!(d.max_dx_rel < 1e-9 && d.max_du_rel < 1e-9, "t = {t}: {d:?}");
        let dd = d.max_dd_rel.expect("both cases write d");
        assert!(dd < 1e-12, "t = {t}: {d:?}");
    }
    // The diameters are sampled (not all equal), so the diameter check means something.
    let dfile = coarsefoam::foam::read_file(&of.join("0.02/lagrangian/kinematicCloud/d")).unwrap();
    let ds = dfile.items[0].as_list().unwrap().to_scalars().unwrap();
    let (lo, hi) = ds
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
    assert!(
        lo >= 5e-4 && hi <= 2e-3 && hi - lo > 1e-4,
        "d in [{lo}, {hi}]"
    );
}

/// Velocities and positions of a written cloud, in file order.
fn cloud_u_x(dir: &Path) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let p = coarsefoam::cloud::parcels::Parcels::read(dir, "kinematicCloud").unwrap();
    let pos =
        coarsefoam::foam::read_file(&dir.join("lagrangian/kinematicCloud/positions")).unwrap();
    let recs = pos.items[0].as_list().unwrap().items();
    let x = recs
        .chunks(2)
        .map(|r| {
            let v = r[0].as_list().unwrap().to_scalars().unwrap();
            [v[0], v[1], v[2]]
        })
        .collect();
    (p.u.iter().map(|u| [u.x, u.y, u.z]).collect(), x)
}

#[test]
fn box_2d_equals_mppicfoam_step_for_step() {
    // foam-cases/box-2d: one cell thick in y with empty front and back, 200 parcels placed anywhere
    // in the thickness and thrown with U_y = 0.4 m/s. v1912 puts them on the centre plane, zeroes
    // U_y and keeps them off the empty faces; so must we, to 1e-9 (measured: 0 difference).
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/box-2d");
    let of = common::scratch("xcheck-2d-mppicfoam");
    let cf = common::scratch("xcheck-2d-coarsefoam");
    common::copy_tree(&src, &of);
    common::copy_tree(&src, &cf);
    common::foam_run_ok(&of, "blockMesh");
    let log = String::from_utf8_lossy(&common::foam_run_ok(&of, "MPPICFoam").stdout).into_owned();
    assert!(
        log.contains("Solving 2-D cloud kinematicCloud"),
        "MPPICFoam sees a 2-D mesh"
    );
    common::copy_tree(&of.join("constant/polyMesh"), &cf.join("constant/polyMesh"));
    let opts = RunOptions {
        quiet: true,
        mode: Mode::V1912,
        ..Default::default()
    };
    run(&cf, &opts).unwrap();
    for t in ["0.001", "0.01", "0.1"] {
        let d = compare_cloud(&of, &cf, "kinematicCloud", t).unwrap();
        println!(
            "{t}: {} parcels, max |dx|/L {:.3e}, max |dU|/Umax {:.3e}",
            d.matched, d.max_dx_rel, d.max_du_rel
        );
        assert_eq!((d.n_a, d.n_b, d.matched), (200, 200, 200), "t = {t}");
        assert!(d.max_dx_rel < 1e-9 && d.max_du_rel < 1e-9, "t = {t}: {d:?}");
        let (u, x) = cloud_u_x(&cf.join(t));
        assert!(u.iter().all(|u| u[1] == 0.0), "t = {t}: U_y must be zero");
        assert!(
            x.iter().all(|x| (x[1] - 0.005).abs() < 1e-12),
            "t = {t}: parcels off the centre plane"
        );
    }
    // Some parcels bounced on the side walls (the walls are part of the check).
    let (u, _) = cloud_u_x(&of.join("0.1"));
    assert!(u.iter().any(|u| u[0] < 0.0), "no parcel hit a side wall");
}

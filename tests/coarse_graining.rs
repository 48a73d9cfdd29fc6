//! CoarseMP-PIC's smoothing in the coupled loop, on a small version of `foam-cases/settling-bead`
//! (a 14 mm glass bead dropped at 0.4 m/s in water, 10 mm cells: PCM volume fraction 1.44).
//! With smoothing (the default, the scene finds d > dx) the bead's volume is spread, alpha_c stays
//! near 1 and the bead accelerates towards its terminal velocity (~0.8 m/s); with `method none` or in
//! `--compat v1912` (MPPICFoam's clip alpha_c >= 1 - alphaMax = 0.1) the drag is multiplied by
//! 0.1^-2.65 and the bead is braked.

mod common;

use std::path::Path;

use coarsefoam::cloud::parcels::Parcels;

/// The settling-bead case shrunk to a 0.1 x 0.1 x 0.2 m tank (10 x 10 x 20 cells), 10 steps.
fn case(dir: &Path, method: Option<&str>) {
    common::copy_tree(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/settling-bead"),
        dir,
    );
    let edit = |rel: &str, f: &dyn Fn(String) -> String| {
        let p = dir.join(rel);
        let s = std::fs::read_to_string(&p).unwrap();
        std::fs::write(&p, f(s)).unwrap();
    };
    edit("system/blockMeshDict", &|s| {
        s.replace("0.3", "0.1")
            .replace("0.5)", "0.2)")
            .replace("(30 30 50)", "(10 10 20)")
    });
    edit("constant/kinematicCloudPositions", &|s| {
        s.replace("(0.155 0.155 0.455)", "(0.055 0.055 0.155)")
    });
    edit("system/controlDict", &|s| {
        s.replace("endTime         0.6;", "endTime         0.01;")
            .replace("writeInterval   0.05;", "writeInterval   0.01;")
    });
    if let Some(m) = method {
        edit("constant/kinematicCloudProperties", &|s| {
            s.replace(
                "diffusionBandWidth 0.042;",
                &format!("diffusionBandWidth 0.042;\n    method {m};"),
            )
        });
    }
    common::coarsefoam_ok(&["mesh"], dir);
}

/// alpha.water at t = 0.01.
fn alpha(dir: &Path) -> Vec<f64> {
    let f = coarsefoam::foam::read_file(&dir.join("0.01/alpha.water")).unwrap();
    coarsefoam::field::read_values::<f64>(&f.body, "internalField", 2000).unwrap()
}

fn bead_uz(dir: &Path) -> f64 {
    let p = Parcels::read(&dir.join("0.01"), "kinematicCloud").unwrap();
    assert_eq!(p.len(), 1);
    p.u[0].z
}

#[test]
fn smoothing_spreads_the_bead_and_lets_it_accelerate() {
    let dir = common::scratch("coarse_graining_default");
    case(&dir, None);
    let log = common::coarsefoam_ok(&["run"], &dir);
    assert!(
        log.contains("coarse graining: needed (particles up to 1.400 cells across)"),
        "{log}"
    );
    assert!(
        log.contains("Coarse graining: diffusion of theta and the momentum source, bandwidth 0.042 m (3.000 d_max), 53 explicit pseudo-time sub-steps"),
        "{log}"
    );
    let a = alpha(&dir);
    // The bead's volume, spread over the 0.1 m tank, every cell 1e-6 m^3.
    let v_bead = std::f64::consts::PI / 6.0 * 0.014f64.powi(3);
    let spread: f64 = a.iter().map(|x| (1.0 - x) * 1e-6).sum();
    assert!(
        (spread / v_bead - 1.0).abs() < 1e-9,
        "bead volume {v_bead}, smoothed total {spread}"
    );
    let min = a.iter().cloned().fold(1.0, f64::min);
    assert!(min > 0.97, "min alpha.water {min}");
    let uz = bead_uz(&dir);
    assert!(uz < -0.42, "U_z {uz}: the bead must speed up from 0.4 m/s");
}

#[test]
fn without_smoothing_the_clip_brakes_the_bead() {
    for (name, method, args) in [
        ("coarse_graining_none", Some("none"), vec!["run"]),
        (
            "coarse_graining_v1912",
            None,
            vec!["run", "--compat", "v1912"],
        ),
    ] {
        let dir = common::scratch(name);
        case(&dir, method);
        let log = common::coarsefoam_ok(&args, &dir);
        if method.is_some() {
            assert!(
                log.contains("coarse graining: not needed (coarseGraining.method none"),
                "{log}"
            );
        } else {
            assert!(
                log.contains("Coarse graining: off in --compat v1912"),
                "{log}"
            );
        }
        let min = alpha(&dir).iter().cloned().fold(1.0, f64::min);
        assert!((min - 0.1).abs() < 1e-12, "{name}: min alpha.water {min}");
        let uz = bead_uz(&dir);
        assert!(uz > -0.4, "{name}: U_z {uz}: the bead must be braked");
    }
}

#[test]
fn smoothed_momentum_source_keeps_its_total() {
    // One step: the bead sees still water in both runs, so it gives the fluid the same momentum; with
    // smoothSources on, that momentum is spread over the kernel instead of one cell.
    let mut utrans = Vec::new();
    for (name, switch) in [
        ("coarse_graining_src_on", "on"),
        ("coarse_graining_src_off", "off"),
    ] {
        let dir = common::scratch(name);
        case(&dir, None);
        let p = dir.join("constant/kinematicCloudProperties");
        let s = std::fs::read_to_string(&p).unwrap().replace(
            "diffusionBandWidth 0.042;",
            &format!("diffusionBandWidth 0.042;\n    smoothSources {switch};"),
        );
        std::fs::write(&p, s).unwrap();
        let c = dir.join("system/controlDict");
        let s = std::fs::read_to_string(&c)
            .unwrap()
            .replace("endTime         0.01;", "endTime         0.001;")
            .replace("writeInterval   0.01;", "writeInterval   0.001;");
        std::fs::write(&c, s).unwrap();
        common::coarsefoam_ok(&["run"], &dir);
        let f = coarsefoam::foam::read_file(&dir.join("0.001/kinematicCloud:UTrans")).unwrap();
        let v = coarsefoam::field::read_values::<nalgebra::Vector3<f64>>(&f.body, "value", 2000)
            .unwrap();
        utrans.push(v);
    }
    let total =
        |v: &[nalgebra::Vector3<f64>]| v.iter().fold(nalgebra::Vector3::zeros(), |a, b| a + b);
    let peak = |v: &[nalgebra::Vector3<f64>]| v.iter().map(|u| u.z.abs()).fold(0.0, f64::max);
    let (on, off) = (total(&utrans[0]), total(&utrans[1]));
    assert!(off.z.abs() > 0.0);
    assert!((on - off).norm() < 1e-9 * off.norm(), "total {on} vs {off}");
    assert!(
        peak(&utrans[1]) > 20.0 * peak(&utrans[0]),
        "peak {} vs {}",
        peak(&utrans[0]),
        peak(&utrans[1])
    );
}

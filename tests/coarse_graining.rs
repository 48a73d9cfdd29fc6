//! CoarseMP-PIC's smoothing in the coupled loop, on a small version of `foam-cases/settling-bead`
//! (a 14 mm glass bead dropped at 0.4 m/s in water, 10 mm cells: PCM volume fraction 1.44).
//! With smoothing (the default, the scene finds d > dx) the bead's volume is spread, alpha_c stays
//! near 1 and the bead accelerates towards its terminal velocity (~0.8 m/s); with `method none` or in
//! `--compat v1912` (MPPICFoam's clip alpha_c >= 1 - alphaMax = 0.1) the drag is multiplied by
//! 0.1^-2.65 and the bead is braked.

mod common;

use std::path::Path;

use coarsefoam::cloud::parcels::Parcels;

/// A tank for the settling-bead case: width and height (m), 10 mm cells, the bead dropped 45 mm below
/// the lid on the axis, run to `end` (s) and written then.
struct Tank {
    width: f64,
    height: f64,
    end: &'static str,
}

/// The settling-bead case in `tank` (`method`: the coarseGraining method, if not automatic), meshed.
fn tank_case(dir: &Path, tank: &Tank, method: Option<&str>) {
    common::copy_tree(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/settling-bead"),
        dir,
    );
    let edit = |rel: &str, f: &dyn Fn(String) -> String| {
        let p = dir.join(rel);
        let s = std::fs::read_to_string(&p).unwrap();
        std::fs::write(&p, f(s)).unwrap();
    };
    let (w, h) = (tank.width, tank.height);
    let cells = |l: f64| (l / 0.01).round() as usize;
    edit("system/blockMeshDict", &|s| {
        s.replace("0.3", &w.to_string())
            .replace("0.5)", &format!("{h})"))
            .replace(
                "(30 30 50)",
                &format!("({} {} {})", cells(w), cells(w), cells(h)),
            )
    });
    edit("constant/kinematicCloudPositions", &|s| {
        let c = w / 2.0 + 0.005;
        s.replace("(0.155 0.155 0.455)", &format!("({c} {c} {})", h - 0.045))
    });
    edit("system/controlDict", &|s| {
        s.replace(
            "endTime         0.6;",
            &format!("endTime         {};", tank.end),
        )
        .replace(
            "writeInterval   0.05;",
            &format!("writeInterval   {};", tank.end),
        )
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

/// The small tank: 0.1 x 0.1 x 0.2 m (10 x 10 x 20 cells), 10 steps.
const SMALL: Tank = Tank {
    width: 0.1,
    height: 0.2,
    end: "0.01",
};

fn case(dir: &Path, method: Option<&str>) {
    tank_case(dir, &SMALL, method);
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
    // The log's last smoothed maximum is the written field's 1 - min alpha (not the PCM 1.44 of
    // the cloud summary).
    let logged: f64 = log
        .lines()
        .filter_map(|l| {
            l.strip_prefix("Coarse graining: max cell volume fraction after smoothing = ")
        })
        .next_back()
        .expect("the smoothed maximum is logged")
        .parse()
        .unwrap();
    assert!(
        (logged - (1.0 - min)).abs() < 1e-10,
        "logged {logged}, 1 - min alpha {}",
        1.0 - min
    );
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

/// The single sphere in unbounded still water with the drag law the case uses (Wen & Yu at
/// alpha_c = 1: Schiller-Naumann C_D, 0.44 above Re = 1000), gravity with buoyancy: U_z(t) from
/// U_z(0) = -0.4 m/s by RK4.
fn single_sphere_uz(t_end: f64) -> f64 {
    let (g, rc, rp, d, nu) = (9.81, 1000.0, 2600.0, 0.014, 1e-6);
    let acc = |u: f64| {
        let re = u.abs() * d / nu;
        let cd = if re < 1000.0 {
            24.0 / re * (1.0 + 0.15 * re.powf(0.687))
        } else {
            0.44
        };
        -g * (1.0 - rc / rp) - 0.75 * rc / rp * cd * u.abs() * u / d
    };
    let h = 1e-5;
    let mut u = -0.4;
    for _ in 0..(t_end / h).round() as usize {
        let k1 = acc(u);
        let k2 = acc(u + h / 2.0 * k1);
        let k3 = acc(u + h / 2.0 * k2);
        let k4 = acc(u + h * k3);
        u += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    u
}

#[test]
fn smoothed_bead_follows_the_single_sphere() {
    // A 0.2 x 0.2 x 0.4 m tank of 10 mm cells, the bead dropped from 0.355 m: after 0.3 s (0.2 m
    // fallen, 0.1 m from the floor) its velocity is the single sphere's to a few per cent (the
    // walls and the fluid it sets moving slow it a little); MPPICFoam's clip (method none) leaves it
    // at a fraction of it.
    let want = single_sphere_uz(0.3);
    let mut got = Vec::new();
    for (name, method) in [
        ("coarse_graining_tank", None),
        ("coarse_graining_tank_none", Some("none")),
    ] {
        let dir = common::scratch(name);
        let tank = Tank {
            width: 0.2,
            height: 0.4,
            end: "0.3",
        };
        tank_case(&dir, &tank, method);
        common::coarsefoam_ok(&["run"], &dir);
        let p = Parcels::read(&dir.join("0.3"), "kinematicCloud").unwrap();
        got.push(p.u[0].z);
    }
    assert!(
        (got[0] / want - 1.0).abs() < 0.03,
        "smoothed bead U_z {} vs single sphere {want}",
        got[0]
    );
    assert!(
        got[1].abs() < 0.5 * want.abs(),
        "clipped bead U_z {} vs single sphere {want}",
        got[1]
    );
}

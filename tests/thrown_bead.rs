//! The paper's case 3.2, a 14 mm glass bead thrown horizontally at 0.5 m/s in still air: with the
//! default integration, positions and velocities at every written time equal the analytic
//! trajectory x = x0 + v0 t, z = z0 - g' t^2 / 2, g' = g (1 - rho_air / rho_p), to 1e-10 until the
//! floor contact; the bounce returns -0.9 times the normal velocity.

mod common;

use std::path::Path;

use coarsefoam::cloud::motion::Mode;
use coarsefoam::foam;
use coarsefoam::run::{RunOptions, run};

const G: f64 = 9.81;
const RHO_AIR: f64 = 1.2;
const RHO_P: f64 = 2600.0;
const X0: [f64; 3] = [0.05, 0.15, 0.5];
const V0: f64 = 0.5;
const E: f64 = 0.9;

fn parcel(dir: &Path) -> ([f64; 3], [f64; 3], f64) {
    let t = foam::read_file(&dir.join("uniform/time"))
        .unwrap()
        .body
        .scalar("value")
        .unwrap();
    let pos = foam::read_file(&dir.join("lagrangian/kinematicCloud/positions")).unwrap();
    let items = pos.items[0].as_list().unwrap().items();
    let x = items[0].as_list().unwrap().to_scalars().unwrap();
    let uf = foam::read_file(&dir.join("lagrangian/kinematicCloud/U")).unwrap();
    let u = uf.items[0].as_list().unwrap();
    let u = u
        .to_tuples(3)
        .or_else(|| {
            u.item(0)
                .and_then(|i| i.as_list().and_then(|l| l.to_scalars()))
        })
        .unwrap();
    ([x[0], x[1], x[2]], [u[0], u[1], u[2]], t)
}

fn setup(name: &str, dt: Option<&str>) -> std::path::PathBuf {
    let case = common::scratch(name);
    common::copy_tree(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/thrown-bead"),
        &case,
    );
    if let Some(dt) = dt {
        let cd = case.join("system/controlDict");
        let text = std::fs::read_to_string(&cd)
            .unwrap()
            .replace("deltaT          1e-3;", &format!("deltaT          {dt};"));
        std::fs::write(&cd, text).unwrap();
    }
    let m = coarsefoam::mesh::blockmesh::block_mesh_case(&case).unwrap();
    coarsefoam::mesh::write_polymesh(&case.join("constant/polyMesh"), &m, &Default::default())
        .unwrap();
    case
}

#[test]
fn thrown_bead_follows_the_parabola_and_bounces() {
    let case = setup("thrown-bead", None);
    let summary = run(
        &case,
        &RunOptions {
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(summary.parcels, 1);
    let gp = G * (1.0 - RHO_AIR / RHO_P);
    let t_c = (2.0 * X0[2] / gp).sqrt();
    let mut checked_before = 0;
    let mut checked_after = 0;
    for dir in &summary.written {
        let (x, u, t) = parcel(dir);
        if t < t_c {
            let xa = [X0[0] + V0 * t, X0[1], X0[2] - 0.5 * gp * t * t];
            let ua = [V0, 0.0, -gp * t];
            let xn = (xa[0].powi(2) + xa[1].powi(2) + xa[2].powi(2)).sqrt();
            let un = (ua[0].powi(2) + ua[2].powi(2)).sqrt();
            for k in 0..3 {
                assert!(
                    (x[k] - xa[k]).abs() <= 1e-10 * xn,
                    "t = {t}: x[{k}] = {} vs {}",
                    x[k],
                    xa[k]
                );
                assert!(
                    (u[k] - ua[k]).abs() <= 1e-10 * un,
                    "t = {t}: U[{k}] = {} vs {}",
                    u[k],
                    ua[k]
                );
            }
            checked_before += 1;
        } else if t < 2.0 * t_c {
            // After the bounce: vz = e g' t_c - g' (t - t_c), vx unchanged (mu = 0).
            let vz = E * gp * t_c - gp * (t - t_c);
            assert!((u[0] - V0).abs() < 1e-12, "t = {t}: vx {}", u[0]);
            assert!(
                (u[2] - vz).abs() < 2e-3 * gp * t_c,
                "t = {t}: vz {} vs {vz}",
                u[2]
            );
            checked_after += 1;
        }
    }
    assert!(
        checked_before >= 30 && checked_after >= 10,
        "{checked_before} {checked_after}"
    );
}

#[test]
fn v1912_mode_runs_one_step_ahead_with_first_order_drift() {
    // v1912 moves a parcel injected at the start of a step twice in that step, so x = x0 + v0 (t + dt)
    // exactly (vx is constant), and integrates positions with the old velocity (first order in z).
    let case = setup("thrown-bead-v1912", None);
    let opts = RunOptions {
        quiet: true,
        mode: Mode::V1912,
        ..Default::default()
    };
    let summary = run(&case, &opts).unwrap();
    let gp = G * (1.0 - RHO_AIR / RHO_P);
    let dt = 1e-3;
    let (x, _, t) = parcel(&summary.written[9]);
    assert!((t - 0.1).abs() < 1e-12);
    assert!(
        (x[0] - (X0[0] + V0 * (t + dt))).abs() < 1e-12,
        "x = {}",
        x[0]
    );
    let dz = x[2] - (X0[2] - 0.5 * gp * t * t);
    // Between -g t dt (one step ahead) and -g t dt / 2 (plus Euler's lag of at most dt / 2).
    assert!(
        dz < -0.5 * gp * t * dt && dz > -1.01 * gp * t * dt,
        "dz = {dz}"
    );
}

#[test]
fn restart_continues_to_the_last_bit() {
    // Binary output stores every double exactly; a run to 0.4 s (through the bounce at 0.32 s) equals
    // a run to 0.2 s plus a restart from its latest time to 0.4 s.
    let edit = |case: &Path, end: &str, start_from: &str| {
        let cd = case.join("system/controlDict");
        let text = std::fs::read_to_string(&cd)
            .unwrap()
            .replace("writeFormat     ascii;", "writeFormat     binary;")
            .replace("endTime         0.5;", &format!("endTime         {end};"))
            .replace("endTime         0.2;", &format!("endTime         {end};"))
            .replace(
                "startFrom       startTime;",
                &format!("startFrom       {start_from};"),
            );
        std::fs::write(&cd, text).unwrap();
    };
    let quiet = RunOptions {
        quiet: true,
        ..Default::default()
    };
    let full = setup("thrown-bead-full", None);
    edit(&full, "0.4", "startTime");
    run(&full, &quiet).unwrap();
    let split = setup("thrown-bead-split", None);
    edit(&split, "0.2", "startTime");
    run(&split, &quiet).unwrap();
    edit(&split, "0.4", "latestTime");
    let second = run(&split, &quiet).unwrap();
    assert_eq!(second.steps, 200, "the second run must start from 0.2 s");
    for name in ["coordinates", "U", "age", "d", "origId", "active"] {
        let a = foam::read_file(&full.join("0.4/lagrangian/kinematicCloud").join(name)).unwrap();
        let b = foam::read_file(&split.join("0.4/lagrangian/kinematicCloud").join(name)).unwrap();
        let (la, lb) = (
            a.items[0].as_list().unwrap().items(),
            b.items[0].as_list().unwrap().items(),
        );
        assert_eq!(
            format!("{la:?}"),
            format!("{lb:?}"),
            "{name} differs after the restart"
        );
    }
    let (_, u, _) = parcel(&full.join("0.4"));
    assert!(u[2] > 0.0, "the bead has bounced before 0.4 s");
}

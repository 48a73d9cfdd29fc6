//! Fully developed turbulent pipe flow (issue 12's physics must-show): foam-cases/pipe-periodic, a
//! periodic O-grid pipe section (cyclic ends) driven at a bulk velocity of 1 m/s by the
//! `meanVelocityForce` fvOption, D = 1 m, Re = 1/nu, kEpsilon or kOmegaSST with the standard wall
//! functions (nutkWallFunction, kqRWallFunction, epsilonWallFunction / omegaWallFunction), marched
//! to the steady state by coarsefoam's pimpleFoam (dt = 1 D/Ub).
//!
//! From the steady state: the Darcy friction factor from the force balance, f = 8 tau_w / (rho Ub^2)
//! with tau_w / rho = G A / P (G the meanVelocityForce's pressure gradient, A and P the mesh's
//! cross-section and wetted perimeter, D_h = 4 A / P), against the Colebrook smooth-pipe value at
//! Re_h = Ub D_h / nu; the centre-line to bulk velocity ratio against the log law integrated over the
//! pipe, Uc / Ub = 1 + 3 / (2 kappa Ub+), Ub+ = sqrt(8 / f_Colebrook), kappa = 0.41 (the wall
//! functions' kappa); the first cell's y+ = u_tau y / nu at every wall face, u_tau = sqrt(tau_w /
//! rho).
//!
//! In CI: Re = 1e5 with each model (f within 5 %, Uc/Ub within 3 %, y+ within 30-300, steady), and
//! the pipe against pimpleFoam for 20 steps, then restarted from step 10 with the gradient read back
//! from `uniform/` (every field within 1e-8). The full table (Re = 1e4, 1e5, 1e6, both models, two
//! first-cell heights) is the ignored test `pipe_friction_table`, run by scripts/pipe-friction.

mod carrier_common;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use carrier_common::{
    compare_fields, copy_tree, edit, foam_run_ok, numbers, run_coarsefoam, scratch, written_times,
};
use coarsefoam::mesh::{Geometry, read_polymesh};

/// The wall functions' von Karman constant and log-law E (v1912's defaults), used for the log-law
/// figures.
const KAPPA: f64 = 0.41;
const E_LOG: f64 = 9.8;

/// The mesh of one Re: `n` cells along a side of the central block (and a quarter of the wall),
/// `nr` radial cells in the ring, each `q` times the one outside it (wall cell first).
#[derive(Clone, Copy, Debug)]
struct PipeMesh {
    n: usize,
    nr: usize,
    q: f64,
}

/// The first-cell height of a mesh set: `Log` puts the first cell centre near y+ = 100 (the middle
/// of the log band 30-300 on a log scale), `Low` near y+ = 50; at Re = 1e4 (R+ = 310) both are the
/// lowest y+ clear of 30 (a centre at y+ = 100 would lie at a third of the radius).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Set {
    Log,
    Low,
}

fn mesh_for(re: f64, set: Set) -> PipeMesh {
    // y+ of the first cell centre where the ring is thinnest (0.2 m, the diagonals; 0.25 m on the
    // axes), from the Colebrook u_tau: Re 1e4 34-43; 1e5 Log 102-128, Low 48-60; 1e6 Log 90-112,
    // Low 51-64 (the runs print the figures from their own u_tau).
    match (re.log10().round() as i32, set) {
        (4, _) => PipeMesh {
            n: 5,
            nr: 2,
            q: 0.8,
        },
        (5, Set::Log) => PipeMesh {
            n: 7,
            nr: 4,
            q: 1.1,
        },
        (5, Set::Low) => PipeMesh {
            n: 7,
            nr: 6,
            q: 1.2,
        },
        (6, Set::Log) => PipeMesh {
            n: 9,
            nr: 10,
            q: 1.3,
        },
        (6, Set::Low) => PipeMesh {
            n: 9,
            nr: 12,
            q: 1.3,
        },
        other => panic!("no pipe mesh for {other:?}"),
    }
}

fn pipe_source() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/pipe-periodic")
}

/// Writes the pipe case at `re` with `model` and mesh `m` into `dir`, run for `steps` steps of
/// 1 s with a write every `every`.
fn pipe_case(dir: &Path, re: f64, model: &str, m: PipeMesh, steps: u32, every: u32) {
    copy_tree(&pipe_source(), dir);
    let e = m.q.powi(m.nr as i32 - 1);
    edit(
        &dir.join("system/blockMeshDict"),
        &[
            (r"\nN\s+\d+;", &format!("\nN    {};", m.n)),
            (r"\nnr\s+\d+;", &format!("\nnr   {};", m.nr)),
            (r"\nE\s+[^;]+;", &format!("\nE    {e:.15};")),
            (r"\nrE\s+[^;]+;", &format!("\nrE   {:.15};", 1.0 / e)),
        ],
    );
    edit(
        &dir.join("constant/transportProperties"),
        &[(
            r"\nnu\s+[^;]+;",
            &format!("\nnu              {:e};", 1.0 / re),
        )],
    );
    edit(
        &dir.join("constant/turbulenceProperties"),
        &[(r"RASModel\s+\w+;", &format!("RASModel        {model};"))],
    );
    edit(
        &dir.join("system/controlDict"),
        &[
            (
                r"\nendTime\s+[^;]+;",
                &format!("\nendTime         {steps};"),
            ),
            (
                r"\nwriteInterval\s+[^;]+;",
                &format!("\nwriteInterval   {every};"),
            ),
        ],
    );
}

/// The Colebrook friction factor of a smooth pipe at Reynolds number `re`.
fn colebrook(re: f64) -> f64 {
    let mut f = 0.02f64;
    for _ in 0..100 {
        f = (-2.0 * (2.51 / (re * f.sqrt())).log10()).powi(-2);
    }
    f
}

/// The log law's centre-line to bulk velocity ratio at friction factor `f`.
fn log_law_ratio(f: f64) -> f64 {
    1.0 + 1.5 / KAPPA * (f / 8.0).sqrt()
}

/// What a steady run shows.
#[derive(Debug)]
struct Figures {
    cells: usize,
    re_h: f64,
    f: f64,
    f_colebrook: f64,
    ratio: f64,
    ratio_log_law: f64,
    y_plus: (f64, f64),
    /// (Uc - Ub) / u_tau (the log law's 1.5 / kappa = 3.66).
    deficit: f64,
    /// The wall cells' u+ = U_P / u_tau less the log law's ln(E y+) / kappa at their y+, mean over
    /// the wall faces.
    wall_u_plus: f64,
    /// The largest relative change of the gradient and of Uc over the last write interval.
    change: f64,
    /// The time of the last write (steps of 1 s).
    steps: String,
}

impl Figures {
    fn f_err(&self) -> f64 {
        self.f / self.f_colebrook - 1.0
    }
    fn ratio_err(&self) -> f64 {
        self.ratio / self.ratio_log_law - 1.0
    }
}

/// Centre-line velocity and bulk velocity at time `t` of `case`, with the geometry `g`.
fn velocities(case: &Path, t: &str, g: &Geometry) -> (f64, f64) {
    let u = numbers(&case.join(t).join("U"));
    let uz: Vec<f64> = u.chunks(3).map(|c| c[2]).collect();
    let vol: f64 = g.cell_volumes.iter().sum();
    let ub = uz
        .iter()
        .zip(&g.cell_volumes)
        .map(|(u, v)| u * v)
        .sum::<f64>()
        / vol;
    let r: Vec<f64> = g.cell_centres.iter().map(|c| c.x.hypot(c.y)).collect();
    let r_min = r.iter().cloned().fold(f64::INFINITY, f64::min);
    let axis: Vec<f64> = uz
        .iter()
        .zip(&r)
        .filter(|(_, r)| **r <= r_min + 1e-9)
        .map(|(u, _)| *u)
        .collect();
    (axis.iter().sum::<f64>() / axis.len() as f64, ub)
}

fn gradient(case: &Path, t: &str) -> f64 {
    coarsefoam::foam::read_file(&case.join(t).join("uniform/drivingForceProperties"))
        .and_then(|f| f.body.scalar("gradient"))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The figures of the steady run in `case` (kinematic viscosity `nu`), from its last two writes.
fn analyse(case: &Path, nu: f64) -> Figures {
    let mesh = read_polymesh(&case.join("constant/polyMesh")).unwrap_or_else(|e| panic!("{e}"));
    let g = Geometry::new(&mesh);
    let zs = mesh.points.iter().map(|p| p.z);
    let length = zs.clone().fold(f64::NEG_INFINITY, f64::max) - zs.fold(f64::INFINITY, f64::min);
    let area = g.cell_volumes.iter().sum::<f64>() / length;
    let wall = mesh
        .patches
        .iter()
        .find(|p| p.name == "wall")
        .expect("a patch named wall");
    let faces = wall.start..wall.start + wall.size;
    let perimeter = faces.clone().map(|f| g.face_mag_areas[f]).sum::<f64>() / length;
    let d_h = 4.0 * area / perimeter;

    let times = written_times(case);
    assert!(
        times.len() >= 2,
        "{}: fewer than two writes",
        case.display()
    );
    let (prev, last) = (&times[times.len() - 2], &times[times.len() - 1]);
    let (grad, grad0) = (gradient(case, last), gradient(case, prev));
    let ((uc, ub), (uc0, _)) = (velocities(case, last, &g), velocities(case, prev, &g));
    let change = ((grad / grad0 - 1.0).abs()).max((uc / uc0 - 1.0).abs());

    let u_tau = (grad * area / perimeter).sqrt();
    let f = 8.0 * u_tau * u_tau / (ub * ub);
    let re_h = ub * d_h / nu;
    let u = numbers(&case.join(last).join("U"));
    let wall: Vec<(f64, f64)> = faces
        .map(|fi| {
            let n = g.face_areas[fi] / g.face_mag_areas[fi];
            let c = mesh.owner[fi];
            let y = (g.cell_centres[c] - g.face_centres[fi]).dot(&n).abs();
            let y_plus = u_tau * y / nu;
            (y_plus, u[3 * c + 2] / u_tau - (E_LOG * y_plus).ln() / KAPPA)
        })
        .collect();
    let y_plus = wall.iter().fold((f64::INFINITY, 0.0f64), |(a, b), (y, _)| {
        (a.min(*y), b.max(*y))
    });
    let wall_u_plus = wall.iter().map(|(_, d)| d).sum::<f64>() / wall.len() as f64;
    let f_colebrook = colebrook(re_h);
    Figures {
        cells: mesh.n_cells(),
        re_h,
        f,
        f_colebrook,
        ratio: uc / ub,
        ratio_log_law: log_law_ratio(f_colebrook),
        y_plus,
        deficit: (uc - ub) / u_tau,
        wall_u_plus,
        change,
        steps: last.clone(),
    }
}

/// Steps to the steady state at each Re (converged to 1e-4 by about 250, 350 and 400 steps; the
/// last write interval shows what is left).
fn steps_for(re: f64) -> u32 {
    match re.log10().round() as i32 {
        4 => 600,
        5 => 800,
        _ => 1000,
    }
}

/// Runs the pipe at `re` with `model` on mesh set `set` in `dir` (mesh and run by coarsefoam).
fn run_pipe(dir: &Path, re: f64, model: &str, set: Set) -> Figures {
    pipe_case(dir, re, model, mesh_for(re, set), steps_for(re), 100);
    run_coarsefoam(dir, "mesh");
    run_coarsefoam(dir, "run");
    analyse(dir, 1.0 / re)
}

fn row(re: f64, x: &Figures) -> String {
    format!(
        "| {re:.0e} | {:.0} | {} | {:.0}-{:.0} | {:.5} | {:.5} | {:+.1} % | {:.4} | {:.4} | {:+.1} % | \
         {:.2} | {:+.2} | {} ({:.0e}) |",
        x.re_h,
        x.cells,
        x.y_plus.0,
        x.y_plus.1,
        x.f,
        x.f_colebrook,
        100.0 * x.f_err(),
        x.ratio,
        x.ratio_log_law,
        100.0 * x.ratio_err(),
        x.deficit,
        x.wall_u_plus,
        x.steps,
        x.change
    )
}

const HEADER: &str = "| Re | Re_h | cells | y+ first cell | f | f Colebrook | f diff | Uc/Ub | \
                      log law | Uc/Ub diff | (Uc-Ub)/u_tau | wall cell u+ - log law | \
                      steps (last change) |\n\
                      |---|---|---|---|---|---|---|---|---|---|---|---|---|";

/// The issue's bounds on a steady run at the log-band mesh.
fn assert_bounds(label: &str, x: &Figures) {
    println!("{label}\n{HEADER}\n{}", row(1e5, x));
    assert!(x.change < 1e-5, "{label}: not steady ({:.1e})", x.change);
    assert!(
        x.y_plus.0 >= 30.0 && x.y_plus.1 <= 300.0,
        "{label}: first-cell y+ {:.0}-{:.0} outside 30-300",
        x.y_plus.0,
        x.y_plus.1
    );
    assert!(
        x.f_err().abs() < 0.05,
        "{label}: f {:.5} is {:+.1} % from Colebrook's {:.5}",
        x.f,
        100.0 * x.f_err(),
        x.f_colebrook
    );
    assert!(
        x.ratio_err().abs() < 0.03,
        "{label}: Uc/Ub {:.4} is {:+.1} % from the log law's {:.4}",
        x.ratio,
        100.0 * x.ratio_err(),
        x.ratio_log_law
    );
}

#[test]
fn pipe_re1e5_kepsilon_friction_and_centre_line() {
    let dir = scratch("pipe_friction_ke_1e5");
    let x = run_pipe(&dir, 1e5, "kEpsilon", Set::Log);
    assert_bounds("kEpsilon, Re = 1e5", &x);
}

#[test]
fn pipe_re1e5_komegasst_friction_and_centre_line() {
    let dir = scratch("pipe_friction_sst_1e5");
    let x = run_pipe(&dir, 1e5, "kOmegaSST", Set::Log);
    assert_bounds("kOmegaSST, Re = 1e5", &x);
}

/// The worst difference of pimpleFoam's run `a` and coarsefoam's `b` over their writes: U, phi, k,
/// `turb`, nut relative to each field's maximum, the meanVelocityForce gradient relative to itself,
/// p in units of Ub^2.
fn pipe_difference(a: &Path, b: &Path, label: &str, turb: &str) -> f64 {
    let mut all = compare_fields(a, b, label, &["U", "phi", "k", turb, "nut"]);
    for t in written_times(a) {
        let (ga, gb) = (gradient(a, &t), gradient(b, &t));
        let d = (ga - gb).abs() / ga.abs();
        // p is zero but for round-off (the fvOption carries the mean gradient; max |p| about
        // 1e-14 m^2/s^2): compared in units of Ub^2 = 1 m^2/s^2, not of its own maximum.
        let (pa, pb) = (
            numbers(&a.join(&t).join("p")),
            numbers(&b.join(&t).join("p")),
        );
        let dp = pa
            .iter()
            .zip(&pb)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        println!("{label} t={t}: gradient {ga} vs {gb} ({d:.3e}), p {dp:.3e} of Ub^2");
        all = all.max(d).max(dp);
    }
    all
}

#[test]
fn pipe_equals_pimplefoam() {
    // 20 steps of the Re = 1e5 pipe from its start (the steepest part of the march), every solver
    // at 1e-12 relTol 0, 16 digits: fields and the meanVelocityForce's gradient as pimpleFoam's;
    // then both restarted from their t = 10 (the gradient read back from
    // 10/uniform/drivingForceProperties) to 20.
    let base = scratch("pipe_friction_vs_pimplefoam");
    for model in ["kEpsilon", "kOmegaSST"] {
        let (a, b) = (
            base.join(model).join("openfoam"),
            base.join(model).join("coarsefoam"),
        );
        for c in [&a, &b] {
            pipe_case(c, 1e5, model, mesh_for(1e5, Set::Log), 20, 10);
            edit(
                &c.join("system/controlDict"),
                &[(r"writePrecision\s+[^;]+;", "writePrecision 16;")],
            );
            edit(
                &c.join("system/fvSolution"),
                &[
                    (r"tolerance\s+[^;]+;", "tolerance 1e-12;"),
                    (r"relTol\s+[^;]+;", "relTol 0;"),
                ],
            );
        }
        foam_run_ok(&a, "blockMesh");
        foam_run_ok(&a, "pimpleFoam");
        run_coarsefoam(&b, "mesh");
        run_coarsefoam(&b, "run");
        let turb = if model == "kEpsilon" {
            "epsilon"
        } else {
            "omega"
        };
        let label = format!("pipe {model}");
        let all = pipe_difference(&a, &b, &label, turb);
        assert!(
            all < 1e-8,
            "{label}: worst difference from pimpleFoam {all:.3e}"
        );

        let (ar, br) = (
            base.join(model).join("openfoam-restart"),
            base.join(model).join("coarsefoam-restart"),
        );
        for (from, to) in [(&a, &ar), (&b, &br)] {
            copy_tree(from, to);
            std::fs::remove_dir_all(to.join("20")).expect("rm 20");
            edit(
                &to.join("system/controlDict"),
                &[(r"\nstartTime\s+[^;]+;", "\nstartTime 10;")],
            );
        }
        let log = String::from_utf8_lossy(&foam_run_ok(&ar, "pimpleFoam").stdout).into_owned();
        assert!(log.contains("Reading pressure gradient from file"));
        run_coarsefoam(&br, "run");
        let label = format!("pipe {model} restarted at 10");
        let all =
            pipe_difference(&ar, &br, &label, turb).max(pipe_difference(&b, &br, &label, turb));
        assert!(
            all < 1e-8,
            "{label}: worst difference from pimpleFoam's restart or coarsefoam's own run {all:.3e}"
        );
    }
}

/// The full table: Re = 1e4, 1e5, 1e6 with kEpsilon and kOmegaSST on the log-band meshes, then the
/// lower first cell (y+ near 50) at 1e5 and 1e6; written as Markdown to `$PIPE_FRICTION_TABLE` if
/// set, and printed. Run by scripts/pipe-friction.
#[test]
#[ignore = "the full table, a few minutes: scripts/pipe-friction"]
fn pipe_friction_table() {
    let base = scratch("pipe_friction_table");
    let mut md = String::new();
    for (set, title) in [
        (Set::Log, "first cell near y+ = 100 (Re = 1e4: near 35)"),
        (Set::Low, "first cell near y+ = 50"),
    ] {
        for model in ["kEpsilon", "kOmegaSST"] {
            let _ = writeln!(md, "\n### {model}, {title}\n\n{HEADER}");
            for re in [1e4, 1e5, 1e6] {
                if set == Set::Low && re < 1e5 {
                    continue;
                }
                let dir = base.join(format!("{model}-{re:.0e}-{set:?}"));
                let x = run_pipe(&dir, re, model, set);
                let line = row(re, &x);
                println!("{model} {set:?} {line}");
                let _ = writeln!(md, "{line}");
            }
        }
    }
    println!("{md}");
    if let Ok(p) = std::env::var("PIPE_FRICTION_TABLE") {
        std::fs::write(&p, &md).unwrap_or_else(|e| panic!("{p}: {e}"));
    }
}

//! The carrier solver against exact solutions and against Debian's pimpleFoam on coarsefoam's own
//! cases (`foam-cases/`):
//!
//! * `periodic-channel`: a plane channel with a cyclic pair, driven by a `vectorSemiImplicitSource`
//!   body force f; U and phi equal pimpleFoam's, the steady profile is f y (H - y)/(2 nu), and the net
//!   flux through the boundary (walls plus both cyclic sides) is round-off every time step.
//! * `poiseuille-pipe`: an O-grid pipe with arc edges; centre-line velocity G R^2/(4 nu) and wall
//!   shear G R/2 within 0.5 %, fields equal to pimpleFoam's.
//! * `skewed-channel`: close to pimpleFoam at the case's own tolerances (the tight-tolerance check is
//!   in `carrier_pimplefoam.rs`).
//!
//! Each test runs OpenFOAM (it must be installed: the tests fail, not skip, without it).

mod carrier_common;

use std::path::Path;
use std::process::Command;

use carrier_common::{
    compare_fields, copy_tree, foam_run_ok, numbers, prepare, scratch, worst, written_times,
};
use coarsefoam::field::{FvMesh, VolField};
use coarsefoam::mesh::{Geometry, read_polymesh};
use nalgebra::Vector3;

fn case(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("foam-cases")
        .join(name)
}

/// Runs `coarsefoam <sub> <case>`, asserts success, returns its standard output.
fn coarsefoam(case: &Path, sub: &str) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_coarsefoam"))
        .arg(sub)
        .arg(case)
        .output()
        .expect("coarsefoam runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "coarsefoam {sub} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// Meshes and runs `src` in `base/openfoam` (blockMesh, pimpleFoam) and `base/coarsefoam` (ours);
/// returns both directories and coarsefoam's log.
fn run_both(
    src: &Path,
    base: &Path,
    tight: bool,
) -> (std::path::PathBuf, std::path::PathBuf, String) {
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    prepare(src, &a, tight);
    prepare(src, &b, tight);
    foam_run_ok(&a, "blockMesh");
    foam_run_ok(&a, "pimpleFoam");
    coarsefoam(&b, "mesh");
    let log = coarsefoam(&b, "run");
    assert_eq!(
        written_times(&a),
        written_times(&b),
        "the same time directories"
    );
    (a, b, log)
}

/// (Linf, L2) of u_x - f y (H - y)/(2 nu) over the cells at t = 2 s; asserts no cross-flow.
fn profile_error(case: &Path, f: f64, nu: f64, h: f64) -> (f64, f64) {
    let mesh = fv_mesh(case);
    let u =
        VolField::<Vector3<f64>>::read(&case.join("2/U"), &mesh).unwrap_or_else(|e| panic!("{e}"));
    let exact = |y: f64| f * y * (h - y) / (2.0 * nu);
    let (mut linf, mut l2, mut vol) = (0.0f64, 0.0, 0.0);
    for (c, (x, v)) in u.internal.iter().zip(mesh.c.iter().zip(&mesh.v)) {
        let e = (c.x - exact(x.y)).abs();
        linf = linf.max(e);
        l2 += e * e * v;
        vol += v;
        assert!(c.y.abs() < 1e-12, "no cross-flow: {c}");
    }
    (linf, (l2 / vol).sqrt())
}

fn fv_mesh(case: &Path) -> FvMesh {
    let m = read_polymesh(&case.join("constant/polyMesh")).unwrap_or_else(|e| panic!("{e}"));
    FvMesh::try_new(&m, &Geometry::new(&m)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn periodic_channel_equals_pimplefoam_gives_the_parabola_and_conserves_mass() {
    let base = scratch("carrier_exact_periodic");
    let (a, b, log) = run_both(&case("periodic-channel"), &base, true);
    let times = written_times(&a);
    assert_eq!(times, ["0.5", "1", "1.5", "2"]);
    // The exact pressure is uniform: p is round-off in both codes, so it is compared with the
    // problem's pressure scale f L = 8 m^2/s^2 instead of its own (round-off) maximum.
    let (f, nu, h) = (8.0, 1.0, 1.0);
    let mut all = 0.0f64;
    for t in &times {
        let wu = worst(&a, &b, t, "U");
        let wphi = worst(&a, &b, t, "phi");
        let pa = numbers(&a.join(t).join("p"));
        let pb = numbers(&b.join(t).join("p"));
        let wp = pa
            .iter()
            .zip(&pb)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / (f * 1.0);
        println!("periodic channel t={t}: U {wu:.3e}, phi {wphi:.3e}, p/(f L) {wp:.3e}");
        all = all.max(wu).max(wphi).max(wp);
    }
    assert!(all < 1e-8, "worst difference from pimpleFoam {all:.3e}");

    // The steady profile at t = 2 s (the slowest transient decays as exp(-pi^2 nu t/H^2) ~ 3e-9),
    // here and on the same channel with half the cells across (same grading): the error must
    // grow by about 4 (second order). (The finer channel, 40 cells across, is unstable in both
    // codes: pimpleFoam v1912 diverges there too, at dt = 0.01 and at 0.0025.)
    let (linf, l2) = profile_error(&b, f, nu, h);
    let coarse = base.join("coarse");
    prepare(&case("periodic-channel"), &coarse, true);
    carrier_common::edit(
        &coarse.join("system/blockMeshDict"),
        &[(r"\(10 20 1\)", "(10 10 1)")],
    );
    coarsefoam(&coarse, "mesh");
    coarsefoam(&coarse, "run");
    let (linf_coarse, l2_coarse) = profile_error(&coarse, f, nu, h);
    let order = (linf_coarse / linf).log2();
    println!(
        "periodic channel: profile error (centre-line 1 m/s) Linf {linf:.3e}, L2 {l2:.3e} with 20 \
         cells across; Linf {linf_coarse:.3e}, L2 {l2_coarse:.3e} with 10: order {order:.3}"
    );
    assert!((1.8..2.2).contains(&order), "observed order {order:.3}");
    // Bound on the 20-cell mesh: on a uniform mesh of spacing dy the discrete solution is the exact
    // parabola shifted by f dy^2/(8 nu) (the interior differences are exact for a quadratic, the
    // half-cell wall gradient is not); the grading (2^(1/9) per cell) adds truncation error of the
    // same order, so the bound is 8 times that shift at the coarsest spacing of the mesh, the centre
    // cells' dy = 0.069 m: f dy^2/nu = 0.038.
    assert!(linf < 0.038, "profile error {linf:.3e}");

    let mesh_b = fv_mesh(&b);
    // Mass: the net flux over the whole boundary is round-off at every step (our log's global
    // continuity error is that sum times dt / V) and in every written phi.
    let globals: Vec<f64> = log
        .lines()
        .filter_map(|l| l.split("global = ").nth(1))
        .filter_map(|s| s.split(',').next()?.trim().parse().ok())
        .collect();
    assert_eq!(globals.len(), 200 * 2, "two correctors for 200 steps");
    let gmax = globals.iter().fold(0.0f64, |m, g| m.max(g.abs()));
    println!("periodic channel: worst global continuity error over all steps {gmax:.3e}");
    assert!(gmax < 1e-15, "global continuity error {gmax:.3e}");
    for t in &times {
        let phi = coarsefoam::field::SurfaceField::read(&b.join(t).join("phi"), &mesh_b)
            .unwrap_or_else(|e| panic!("{e}"));
        let net: f64 = phi.patches.iter().flatten().sum();
        let scale: f64 = phi.patches.iter().flatten().map(|x| x.abs()).sum();
        println!("periodic channel t={t}: net boundary flux {net:.3e} of {scale:.3e}");
        assert!(net.abs() < 1e-14 * scale, "net boundary flux {net:.3e}");
    }
}

#[test]
fn periodic_channel_with_mean_velocity_force_equals_pimplefoam() {
    // The same channel driven by a meanVelocityForce holding the mean velocity at 2/3 m/s (the
    // exact profile's mean f H^2/(12 nu) for f = 8): fields and the written pressure gradient
    // (uniform/drivingForceProperties) as pimpleFoam's.
    let base = scratch("carrier_exact_periodic_mvf");
    let src = base.join("case");
    copy_tree(&case("periodic-channel"), &src);
    let fvo = src.join("constant/fvOptions");
    let text = std::fs::read_to_string(&fvo).expect("fvOptions");
    let start = text.find("drivingForce").expect("drivingForce");
    let end = text[start..].find("\n}\n").expect("end of drivingForce") + start + 3;
    let mvf = "drivingForce\n{\n    type meanVelocityForce;\n    selectionMode all;\n    \
               fields (U);\n    Ubar (0.666666666667 0 0);\n    relaxation 1;\n}\n";
    std::fs::write(&fvo, format!("{}{mvf}{}", &text[..start], &text[end..])).expect("write");
    let (a, b, log) = run_both(&src, &base.join("runs"), true);
    assert!(log.contains("Pressure gradient source: uncorrected Ubar = "));
    let mut all = 0.0f64;
    for t in &written_times(&a) {
        let (wu, wphi) = (worst(&a, &b, t, "U"), worst(&a, &b, t, "phi"));
        let grad = |d: &Path| {
            coarsefoam::foam::read_file(&d.join(t).join("uniform/drivingForceProperties"))
                .and_then(|f| f.body.scalar("gradient"))
                .unwrap_or_else(|e| panic!("{e}"))
        };
        let (ga, gb) = (grad(&a), grad(&b));
        let wg = (ga - gb).abs() / ga.abs();
        println!(
            "mean velocity force t={t}: U {wu:.3e}, phi {wphi:.3e}, gradient {ga} vs {gb} \
             ({wg:.3e})"
        );
        all = all.max(wu).max(wphi).max(wg);
    }
    assert!(all < 1e-8, "worst difference from pimpleFoam {all:.3e}");
}

#[test]
fn poiseuille_pipe_exact_and_equal_to_pimplefoam() {
    let base = scratch("carrier_exact_poiseuille");
    let (a, b, _) = run_both(&case("poiseuille-pipe"), &base, true);
    let times = written_times(&a);
    let all = compare_fields(&a, &b, "poiseuille pipe", &["U", "p", "phi"]);
    assert!(all < 1e-8, "worst difference from pimpleFoam {all:.3e}");
    // G = 16 m/s^2, R = 0.5 m, nu = 1 m^2/s (the case's comments).
    let (g, r, nu) = (16.0, 0.5, 1.0);
    let last = times.last().expect("a written time");
    let mesh = fv_mesh(&b);
    for (who, dir) in [("pimpleFoam", &a), ("coarsefoam", &b)] {
        let u = VolField::<Vector3<f64>>::read(&dir.join(last).join("U"), &mesh)
            .unwrap_or_else(|e| panic!("{e}"));
        // Centre line: a least-squares fit u_z = a + b r^2 (the leading terms of any smooth
        // axisymmetric profile) over the cells within 0.15 m of the axis; a is the axis value.
        let (mut s0, mut s1, mut s2, mut t0, mut t1) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (c, v) in mesh.c.iter().zip(&u.internal) {
            let r2 = c.x * c.x + c.y * c.y;
            if r2 < 0.15 * 0.15 {
                s0 += 1.0;
                s1 += r2;
                s2 += r2 * r2;
                t0 += v.z;
                t1 += v.z * r2;
            }
        }
        let uc = (t0 * s2 - t1 * s1) / (s0 * s2 - s1 * s1);
        let uc_exact = g * r * r / (4.0 * nu);
        // Wall shear: nu |U_z| deltaCoeff at each wall face (noSlip: the face normal gradient).
        let wp = mesh.patch_index("wall").expect("wall patch");
        let p = &mesh.patches[wp];
        let tau: Vec<f64> = p
            .face_cells
            .iter()
            .zip(&p.delta_coeffs)
            .map(|(c, dc)| nu * u.internal[*c as usize].z.abs() * dc)
            .collect();
        let mean = tau.iter().sum::<f64>() / tau.len() as f64;
        let tau_exact = g * r / 2.0;
        let worst_face = tau.iter().fold(0.0f64, |m, x| m.max((x - tau_exact).abs())) / tau_exact;
        let ec = (uc - uc_exact) / uc_exact;
        let em = (mean - tau_exact) / tau_exact;
        println!(
            "poiseuille pipe ({who}): centre line {ec:+.3e}, mean wall shear {em:+.3e}, worst \
             face {worst_face:.3e} (relative)"
        );
        assert!(ec.abs() < 5e-3 && em.abs() < 5e-3 && worst_face < 5e-3);
    }
}

#[test]
fn skewed_channel_close_to_pimplefoam_at_its_own_tolerances() {
    let base = scratch("carrier_exact_skewed_own");
    let (a, b, _) = run_both(&case("skewed-channel"), &base, false);
    let all = compare_fields(
        &a,
        &b,
        "skewed channel (tolerance 1e-6)",
        &["U", "p", "phi"],
    );
    // The solvers stop at 1e-6 (p: relTol 0.05 before the final corrector): differences of that
    // order, relative to the field maxima.
    assert!(all < 1e-5, "worst difference from pimpleFoam {all:.3e}");
}

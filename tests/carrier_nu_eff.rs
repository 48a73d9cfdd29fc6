//! The stress term takes its effective viscosity from `flow::turbulence::Turbulence`: an eddy
//! viscosity nu_t supplied through `Turbulence::EddyViscosity` (the hook a RAS model fills) acts
//! as the molecular viscosity it adds to, in the laplacian and in the dev2(T(grad U)) part, in
//! the pimpleFoam form and in DPMFoam's alpha-weighted form. On `foam-cases/skewed-channel`
//! (skewed, non-orthogonal, so the dev2 part is not zero): nu plus nu_t = nu equals a laminar run
//! with 2 nu to round-off, and differs from the laminar run with nu by far more.

mod carrier_common;

use std::path::Path;

use carrier_common::{edit, prepare, run_coarsefoam, scratch};
use coarsefoam::case::Case;
use coarsefoam::field::FvMesh;
use coarsefoam::flow::Flow;
use coarsefoam::flow::turbulence::Turbulence;
use coarsefoam::mesh::{Geometry, read_polymesh};

/// U and p after `steps` steps of 0.01 s with viscosity `nu` and eddy viscosity `nu_t`
/// (uniform, `None`: laminar).
fn run(case: &Path, nu: f64, nu_t: Option<f64>, steps: usize) -> (Vec<f64>, Vec<f64>) {
    let m = read_polymesh(&case.join("constant/polyMesh")).unwrap_or_else(|e| panic!("{e}"));
    let mesh = FvMesh::try_new(&m, &Geometry::new(&m)).unwrap_or_else(|e| panic!("{e}"));
    let the_case = Case::without_control(case).unwrap_or_else(|e| panic!("{e}"));
    let mut flow = Flow::read(&the_case, &case.join("0"), &mesh).unwrap_or_else(|e| panic!("{e}"));
    flow.nu = nu;
    if let Some(v) = nu_t {
        let mut f = flow.p.clone();
        f.internal.iter_mut().for_each(|x| *x = v);
        for p in &mut f.patches {
            p.value.iter_mut().for_each(|x| *x = v);
        }
        flow.turbulence = Turbulence::EddyViscosity(f);
    }
    for _ in 0..steps {
        flow.step(&mesh, 0.01, &mut |_| {})
            .unwrap_or_else(|e| panic!("{e}"));
    }
    let u = flow
        .u
        .internal
        .iter()
        .flat_map(|v| [v.x, v.y, v.z])
        .collect();
    (u, flow.p.internal.clone())
}

/// The worst difference of `b` from `a`, relative to `a`'s maximum.
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let m = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |w, (x, y)| w.max((x - y).abs()))
        / m
}

fn check(case: &Path, label: &str) {
    let nu = 0.01;
    let (u2, p2) = run(case, 2.0 * nu, None, 10);
    let (ut, pt) = run(case, nu, Some(nu), 10);
    let (u1, p1) = run(case, nu, None, 10);
    let (wu, wp) = (rel(&u2, &ut), rel(&p2, &pt));
    let (bu, bp) = (rel(&u2, &u1), rel(&p2, &p1));
    println!(
        "{label}: nu + nu_t vs 2 nu: U {wu:.3e}, p {wp:.3e}; vs nu alone: U {bu:.3e}, p {bp:.3e}"
    );
    assert!(wu < 1e-10 && wp < 1e-10, "{label}: U {wu:.3e}, p {wp:.3e}");
    assert!(
        bu > 1e-3 && bp > 1e-3,
        "{label}: nu_t changes U by {bu:.3e}, p by {bp:.3e}"
    );
}

#[test]
fn eddy_viscosity_enters_the_pimplefoam_stress() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let case = scratch("carrier_nu_eff_pimple");
    prepare(&src, &case, true);
    run_coarsefoam(&case, "mesh");
    check(&case, "pimpleFoam form");
}

#[test]
fn eddy_viscosity_enters_the_dpmfoam_stress() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let case = scratch("carrier_nu_eff_dpm");
    prepare(&src, &case, true);
    std::fs::rename(case.join("0/U"), case.join("0/U.air")).expect("rename U");
    edit(
        &case.join("constant/transportProperties"),
        &[(
            r"transportModel\s+Newtonian;",
            "continuousPhase air;\nrho.air         1.2;\ntransportModel  Newtonian;",
        )],
    );
    edit(
        &case.join("system/fvSchemes"),
        &[
            (r"div\(phi,U\)", "div(alphaPhi.air,U.air)"),
            (
                r"div\(\(nuEff\*dev2\(T\(grad\(U\)\)\)\)\)",
                "div(((alpha.air*nuEff.air)*dev2(T(grad(U.air)))))",
            ),
        ],
    );
    edit(
        &case.join("system/fvSolution"),
        &[(r#""\(U\|UFinal\)""#, r#""(U.air|U.airFinal)""#)],
    );
    run_coarsefoam(&case, "mesh");
    check(&case, "DPMFoam form");
}

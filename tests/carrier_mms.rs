//! Method of manufactured solutions for the carrier solver, in pimpleFoam's laminar form and in
//! DPMFoam's form with a non-uniform, steady alpha_c.
//!
//! On the unit square, periodic in x and y (two cyclic pairs) and one cell thick in z (empty), the
//! steady solution is a Taylor-Green cell carried by a uniform stream (a, b):
//! `u = a + sin(kx) cos(ky)`, `v = b - cos(kx) sin(ky)`, `p = cos(kx) cos(ky)/2`, k = 2 pi. The
//! momentum source that makes it exact (derived by hand, checked by `scripts/mms-source.py`) enters
//! through the solver's explicit per-cell source (`Flow::momentum_source`), sampled at cell centres.
//! The mean velocity (a, b) is set by the initial field: on a periodic domain the source has zero
//! mean, so the discrete mean momentum stays (a, b). Each mesh is run to t = 0.3 s, where the
//! slowest transient (rate 2 nu k^2) has decayed by e^-24, and the cell errors of U and of p (both
//! with their mean removed for p, whose level is the reference cell's) are measured in L2 and Linf.
//!
//! The DPMFoam form (`continuousPhase air`) solves `ddt(alpha U) + div(alphaPhi U) - U (ddt(alpha)
//! + div(alphaPhi)) - div(alpha nu (grad U + grad U^T - 2/3 tr I)) = -grad p + S` with
//! `div(alpha U) = 0`. Its solution is built so that alpha U is the stream above:
//! `alpha = 0.8 + 0.1 sin(kx) + 0.05 cos(ky)`, `U = (a + sin(kx) cos(ky), b - cos(kx) sin(ky))/alpha`,
//! the same p; alpha_c is prescribed in every cell (`Flow::alpha`), the run starts from the exact U
//! (the mean of alpha U, which the equations conserve, is the start field's) and S comes from
//! `scripts/mms-source-dpm.py` (sympy), which writes `carrier_mms_dpm/source.rs`.

use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

use coarsefoam::case::Case;
use coarsefoam::field::FvMesh;
use coarsefoam::flow::Flow;
use coarsefoam::mesh::{Geometry, read_polymesh};
use nalgebra::Vector3;

const A: f64 = 1.0;
const B: f64 = 0.5;
const NU: f64 = 1.0;
const K: f64 = 2.0 * PI;

fn exact_u(x: &Vector3<f64>) -> Vector3<f64> {
    let (sx, cx, sy, cy) = (
        (K * x.x).sin(),
        (K * x.x).cos(),
        (K * x.y).sin(),
        (K * x.y).cos(),
    );
    Vector3::new(A + sx * cy, B - cx * sy, 0.0)
}

include!("carrier_mms_dpm/source.rs");

fn alpha_c(x: &Vector3<f64>) -> f64 {
    0.8 + 0.1 * (K * x.x).sin() + 0.05 * (K * x.y).cos()
}

/// The exact velocity of the form: pimpleFoam's, or DPMFoam's (the stream over alpha_c).
fn exact(dpm: bool, x: &Vector3<f64>) -> Vector3<f64> {
    if dpm {
        exact_u(x) / alpha_c(x)
    } else {
        exact_u(x)
    }
}

fn exact_p(x: &Vector3<f64>) -> f64 {
    (K * x.x).cos() * (K * x.y).cos() / 2.0
}

fn source(x: &Vector3<f64>) -> Vector3<f64> {
    let (sx, cx, sy, cy) = (
        (K * x.x).sin(),
        (K * x.x).cos(),
        (K * x.y).sin(),
        (K * x.y).cos(),
    );
    Vector3::new(
        A * K * cx * cy - B * K * sx * sy
            + 2.0 * NU * K * K * sx * cy
            + 0.5 * K * (2.0 * K * x.x).sin()
            - 0.5 * K * sx * cy,
        A * K * sx * sy - B * K * cx * cy - 2.0 * NU * K * K * cx * sy
            + 0.5 * K * (2.0 * K * x.y).sin()
            - 0.5 * K * cx * sy,
        0.0,
    )
}

/// Writes `body` under an OpenFOAM header into `case/rel` (the object named after the file).
fn write(case: &Path, rel: &str, body: &str) {
    let p = case.join(rel);
    std::fs::create_dir_all(p.parent().expect("parent")).expect("mkdir");
    let object = rel.rsplit('/').next().expect("file name");
    let class = match object {
        "U" | "U.air" => "volVectorField",
        "p" => "volScalarField",
        _ => "dictionary",
    };
    let header =
        format!("FoamFile {{ version 2.0; format ascii; class {class}; object {object}; }}\n");
    std::fs::write(p, format!("{header}{body}")).expect("write");
}

/// Writes the case for an `n x n` mesh, in DPMFoam's form (`U.air`, `continuousPhase air`) if
/// `dpm`.
fn make_case(case: &Path, n: usize, dt: f64, end: f64, dpm: bool) {
    let (u_name, app) = if dpm {
        ("U.air", "DPMFoam")
    } else {
        ("U", "pimpleFoam")
    };
    let _ = std::fs::remove_dir_all(case);
    write(
        case,
        "system/blockMeshDict",
        &format!(
            "scale 1;\nvertices ((0 0 0) (1 0 0) (1 1 0) (0 1 0) (0 0 0.1) (1 0 0.1) (1 1 0.1) \
             (0 1 0.1));\nblocks (hex (0 1 2 3 4 5 6 7) ({n} {n} 1) simpleGrading (1 1 1));\n\
             edges ();\nboundary (\n\
             left {{ type cyclic; neighbourPatch right; faces ((0 4 7 3)); }}\n\
             right {{ type cyclic; neighbourPatch left; faces ((1 2 6 5)); }}\n\
             bottom {{ type cyclic; neighbourPatch top; faces ((0 1 5 4)); }}\n\
             top {{ type cyclic; neighbourPatch bottom; faces ((3 7 6 2)); }}\n\
             frontAndBack {{ type empty; faces ((0 3 2 1) (4 5 6 7)); }}\n);\n"
        ),
    );
    write(
        case,
        "system/controlDict",
        &format!(
            "application {app};\nstartFrom startTime;\nstartTime 0;\nstopAt endTime;\n\
             endTime {end};\ndeltaT {dt};\nwriteControl timeStep;\nwriteInterval 100000;\n\
             writeFormat ascii;\nwritePrecision 16;\ntimeFormat general;\ntimePrecision 6;\n"
        ),
    );
    let div = if dpm {
        "div(alphaPhi.air,U.air) Gauss linear; \
         div(((alpha.air*nuEff.air)*dev2(T(grad(U.air))))) Gauss linear;"
    } else {
        "div(phi,U) Gauss linear; div((nuEff*dev2(T(grad(U))))) Gauss linear;"
    };
    write(
        case,
        "system/fvSchemes",
        &format!(
            "ddtSchemes {{ default Euler; }}\ngradSchemes {{ default Gauss linear; }}\n\
             divSchemes {{ default none; {div} }}\n\
             laplacianSchemes {{ default Gauss linear corrected; }}\n\
             interpolationSchemes {{ default linear; }}\nsnGradSchemes {{ default corrected; }}\n"
        ),
    );
    write(
        case,
        "system/fvSolution",
        &format!(
            "solvers {{\n p {{ solver PCG; preconditioner DIC; tolerance 1e-12; relTol 0; }}\n\
             pFinal {{ $p; }}\n \"({u_name}|{u_name}Final)\" {{ solver smoothSolver; \
             smoother symGaussSeidel; tolerance 1e-12; relTol 0; }}\n}}\n\
             PIMPLE {{ momentumPredictor yes; nOuterCorrectors 1; nCorrectors 2; \
             nNonOrthogonalCorrectors 0; pRefCell 0; pRefValue 0; }}\n"
        ),
    );
    let phase = if dpm {
        "continuousPhase air;\nrho.air 1;\n"
    } else {
        ""
    };
    write(
        case,
        "constant/transportProperties",
        &format!("{phase}transportModel Newtonian;\nnu {NU};\n"),
    );
    write(
        case,
        "constant/turbulenceProperties",
        "simulationType laminar;\n",
    );
    let bf = "boundaryField { \"(left|right|bottom|top)\" { type cyclic; } frontAndBack { type empty; } }\n";
    write(
        case,
        &format!("0/{u_name}"),
        &format!("dimensions [0 1 -1 0 0 0 0];\ninternalField uniform ({A} {B} 0);\n{bf}"),
    );
    write(
        case,
        "0/p",
        &format!("dimensions [0 2 -2 0 0 0 0];\ninternalField uniform 0;\n{bf}"),
    );
}

/// (L2 of |U - U_exact|, Linf of it, L2 of p error, Linf of p error) on an `n x n` mesh.
fn errors(base: &Path, n: usize, dpm: bool) -> [f64; 4] {
    let case = base.join(format!("n{n}"));
    // The same dt on every mesh: the steady state of the discrete equations is what is measured.
    let (dt, end) = (0.005, 0.3);
    make_case(&case, n, dt, end, dpm);
    let out = Command::new(env!("CARGO_BIN_EXE_coarsefoam"))
        .arg("mesh")
        .arg(&case)
        .output()
        .expect("coarsefoam runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let m = read_polymesh(&case.join("constant/polyMesh")).unwrap_or_else(|e| panic!("{e}"));
    let mesh = FvMesh::try_new(&m, &Geometry::new(&m)).unwrap_or_else(|e| panic!("{e}"));
    assert!(mesh.patches[..4].iter().all(|p| p.coupled()));
    let the_case = Case::without_control(&case).unwrap_or_else(|e| panic!("{e}"));
    let mut flow = Flow::read(&the_case, &case.join("0"), &mesh).unwrap_or_else(|e| panic!("{e}"));
    if dpm {
        assert_eq!(flow.form, coarsefoam::flow::Form::Dpm);
        flow.momentum_source = Some(
            mesh.c
                .iter()
                .map(|c| {
                    let [sx, sy] = dpm_source(c.x, c.y);
                    Vector3::new(sx, sy, 0.0)
                })
                .collect(),
        );
        // The prescribed alpha_c, steady: cells, and the faces of the patches (cyclic faces
        // interpolate the cells; the empty ones have none).
        for (a, c) in flow.alpha.internal.iter_mut().zip(&mesh.c) {
            *a = alpha_c(c);
        }
        for (pf, p) in flow.alpha.patches.iter_mut().zip(&mesh.patches) {
            for (i, a) in pf.value.iter_mut().enumerate() {
                *a = alpha_c(&mesh.cf[p.start + i]);
            }
        }
        // The mean of alpha U (the conserved momentum) is set by the start field: start from the
        // exact velocity, whose alpha U has mean (a, b).
        for (u, c) in flow.u.internal.iter_mut().zip(&mesh.c) {
            *u = exact(true, c);
        }
        flow.u.correct_boundary_conditions(&mesh);
        flow.phi = coarsefoam::fv::fvc::flux(&mesh, &flow.u, "phi.air");
    } else {
        flow.momentum_source = Some(mesh.c.iter().map(source).collect());
    }
    let steps = (end / dt).round() as usize;
    for _ in 0..steps {
        flow.step(&mesh, dt, &mut |_| {})
            .unwrap_or_else(|e| panic!("{e}"));
    }
    let vol: f64 = mesh.v.iter().sum();
    let mean =
        |f: &dyn Fn(usize) -> f64| (0..mesh.n_cells).map(|c| f(c) * mesh.v[c]).sum::<f64>() / vol;
    let p_mean = mean(&|c| flow.p.internal[c]);
    let pe_mean = mean(&|c| exact_p(&mesh.c[c]));
    let (mut l2u, mut liu, mut l2p, mut lip) = (0.0, 0.0f64, 0.0, 0.0f64);
    for c in 0..mesh.n_cells {
        let eu = (flow.u.internal[c] - exact(dpm, &mesh.c[c])).norm();
        let ep = ((flow.p.internal[c] - p_mean) - (exact_p(&mesh.c[c]) - pe_mean)).abs();
        l2u += eu * eu * mesh.v[c];
        l2p += ep * ep * mesh.v[c];
        liu = liu.max(eu);
        lip = lip.max(ep);
    }
    [(l2u / vol).sqrt(), liu, (l2p / vol).sqrt(), lip]
}

#[test]
fn manufactured_solution_converges_at_second_order() {
    orders("carrier_mms", false);
}

/// DPMFoam's form with the non-uniform alpha_c.
#[test]
fn manufactured_solution_with_non_uniform_alpha_converges_at_second_order() {
    orders("carrier_mms_dpm", true);
}

fn orders(name: &str, dpm: bool) {
    let base = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let ns = [8, 16, 32, 64];
    let errs: Vec<[f64; 4]> = ns.iter().map(|&n| errors(&base, n, dpm)).collect();
    let names = ["U L2", "U Linf", "p L2", "p Linf"];
    for (n, e) in ns.iter().zip(&errs) {
        println!(
            "{name} n={n:3}: {}",
            (0..4)
                .map(|i| format!("{} {:.4e}", names[i], e[i]))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    for w in 1..ns.len() {
        let orders: Vec<f64> = (0..4)
            .map(|i| (errs[w - 1][i] / errs[w][i]).log2())
            .collect();
        println!(
            "{name} order {}->{}: {}",
            ns[w - 1],
            ns[w],
            (0..4)
                .map(|i| format!("{} {:.3}", names[i], orders[i]))
                .collect::<Vec<_>>()
                .join(", ")
        );
        if w == ns.len() - 1 {
            for (i, o) in orders.iter().enumerate() {
                assert!(
                    (1.9..2.1).contains(o),
                    "observed order of {} between the two finest meshes: {o:.3}",
                    names[i]
                );
            }
        }
    }
}

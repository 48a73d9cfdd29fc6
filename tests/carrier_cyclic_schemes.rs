//! Schemes across cyclic patches against Debian's pimpleFoam on `foam-cases/periodic-channel`
//! (cyclic left/right, graded walls, driven by a body force), started from a velocity that varies
//! along the channel, `U = (4y(1-y)(1 + 0.5 sin 2pi x), 0.3 sin 2pi x sin pi y, 0)`, so that the
//! faces of the cyclic pair carry gradients, limiters and upwind corrections. Every solver at
//! tolerance 1e-12, relTol 0; 20 steps, written every 5. U and phi within 1e-8 of OpenFOAM's,
//! relative to their maxima; p relative to the forcing's pressure scale f L = 8 m^2/s^2 (p decays
//! towards round-off as the flow evens out along the channel, so its own maximum is no scale).
//! Each scheme must change pimpleFoam's answer by more than 1e-4 (against Gauss linear).

mod carrier_common;

use std::path::{Path, PathBuf};

use carrier_common::{
    compare_fields, edit, foam_run_ok, numbers, prepare, run_coarsefoam, scratch, written_times,
};
use coarsefoam::mesh::{Geometry, read_polymesh};

/// The periodic channel in `dst`, meshed by blockMesh, with the varying start velocity and 20
/// steps written every 5.
fn channel(dst: &Path) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/periodic-channel");
    prepare(&src, dst, true);
    edit(
        &dst.join("system/controlDict"),
        &[
            (r"endTime\s+[^;]+;", "endTime         0.2;"),
            (r"writeInterval\s+[^;]+;", "writeInterval   5;"),
        ],
    );
    foam_run_ok(dst, "blockMesh");
    let m = read_polymesh(&dst.join("constant/polyMesh")).unwrap_or_else(|e| panic!("{e}"));
    let g = Geometry::new(&m);
    let two_pi = 2.0 * std::f64::consts::PI;
    let values: Vec<String> = g
        .cell_centres
        .iter()
        .map(|c| {
            let u = 4.0 * c.y * (1.0 - c.y) * (1.0 + 0.5 * (two_pi * c.x).sin());
            let v = 0.3 * (two_pi * c.x).sin() * (std::f64::consts::PI * c.y).sin();
            format!("({u:.17e} {v:.17e} 0)")
        })
        .collect();
    let list = format!(
        "internalField   nonuniform List<vector>\n{}\n(\n{}\n);",
        values.len(),
        values.join("\n")
    );
    edit(
        &dst.join("0/U"),
        &[(r"internalField\s+uniform \(0 0 0\);", list.as_str())],
    );
    let text = std::fs::read_to_string(dst.join("0/U")).expect("0/U");
    assert!(text.contains("nonuniform List<vector>"), "the start field");
}

/// The worst difference of U and phi relative to their maxima, and of p relative to 8 m^2/s^2.
fn differences(a: &Path, b: &Path, label: &str) -> f64 {
    let mut all = compare_fields(a, b, label, &["U", "phi"]);
    for t in written_times(a) {
        let (pa, pb) = (
            numbers(&a.join(&t).join("p")),
            numbers(&b.join(&t).join("p")),
        );
        let d = pa
            .iter()
            .zip(&pb)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / 8.0;
        println!("{label} t={t}: p/(f L) {d:.3e}");
        all = all.max(d);
    }
    all
}

/// Runs pimpleFoam and coarsefoam on the channel with `pairs` applied to fvSchemes (the text
/// `expect` must then be there) and pimpleFoam with Gauss linear; returns (worst difference,
/// change from Gauss linear).
fn cyclic_with_schemes(name: &str, pairs: &[(&str, &str)], expect: &str) -> (f64, f64) {
    let base = scratch(name);
    let (a, b, plain): (PathBuf, PathBuf, PathBuf) = (
        base.join("openfoam"),
        base.join("coarsefoam"),
        base.join("linear"),
    );
    for c in [&a, &b, &plain] {
        channel(c);
    }
    for c in [&a, &b] {
        edit(&c.join("system/fvSchemes"), pairs);
        let text = std::fs::read_to_string(c.join("system/fvSchemes")).expect("fvSchemes");
        assert!(text.contains(expect), "the edit did not apply: {text}");
    }
    foam_run_ok(&a, "pimpleFoam");
    foam_run_ok(&plain, "pimpleFoam");
    run_coarsefoam(&b, "run");
    assert_eq!(written_times(&a), ["0.05", "0.1", "0.15", "0.2"]);
    assert_eq!(written_times(&a), written_times(&b));
    let w = differences(&a, &b, name);
    let bite = differences(&a, &plain, &format!("{name} vs Gauss linear"));
    println!("{name}: worst {w:.3e}, change from Gauss linear {bite:.3e}");
    (w, bite)
}

fn check(name: &str, pairs: &[(&str, &str)], expect: &str) {
    let (w, bite) = cyclic_with_schemes(name, pairs, expect);
    assert!(
        bite > 1e-4,
        "{name}: the scheme changes pimpleFoam's answer by only {bite:.3e}"
    );
    assert!(w < 1e-8, "{name}: worst relative difference {w:.3e}");
}

const GRAD: &str = r"gradSchemes\s*\{\s*default\s+Gauss linear;";
const DIV: &str = r"div\(phi,U\)\s+Gauss linear;";

#[test]
fn least_squares_across_cyclic_equals_pimplefoam() {
    check(
        "cyclic_least_squares",
        &[(GRAD, "gradSchemes\n{\n    default         leastSquares;")],
        "default         leastSquares;",
    );
}

#[test]
fn cell_limited_least_squares_across_cyclic_equals_pimplefoam() {
    check(
        "cyclic_cell_limited_ls",
        &[(
            GRAD,
            "gradSchemes\n{\n    default         cellLimited leastSquares 1;",
        )],
        "cellLimited leastSquares 1;",
    );
}

#[test]
fn linear_upwind_with_limited_gradient_across_cyclic_equals_pimplefoam() {
    check(
        "cyclic_linear_upwind",
        &[
            (DIV, "div(phi,U)      Gauss linearUpwind grad(U);"),
            (
                GRAD,
                "gradSchemes\n{\n    default         Gauss linear;\n    grad(U)         cellLimited leastSquares 0.5;",
            ),
        ],
        "grad(U)         cellLimited leastSquares 0.5;",
    );
}

#[test]
fn linear_upwind_v_across_cyclic_equals_pimplefoam() {
    check(
        "cyclic_linear_upwind_v",
        &[(DIV, "div(phi,U)      Gauss linearUpwindV grad(U);")],
        "Gauss linearUpwindV grad(U);",
    );
}

#[test]
fn lust_across_cyclic_equals_pimplefoam() {
    check(
        "cyclic_lust",
        &[(DIV, "div(phi,U)      Gauss LUST grad(U);")],
        "Gauss LUST grad(U);",
    );
}

#[test]
fn limited_linear_across_cyclic_equals_pimplefoam() {
    check(
        "cyclic_limited_linear",
        &[(DIV, "div(phi,U)      Gauss limitedLinear 1;")],
        "Gauss limitedLinear 1;",
    );
}

#[test]
fn limited_linear_v_across_cyclic_equals_pimplefoam() {
    check(
        "cyclic_limited_linear_v",
        &[(DIV, "div(phi,U)      Gauss limitedLinearV 1;")],
        "Gauss limitedLinearV 1;",
    );
}

#[test]
fn van_leer_across_cyclic_equals_pimplefoam() {
    check(
        "cyclic_van_leer",
        &[(DIV, "div(phi,U)      Gauss vanLeer;")],
        "Gauss vanLeer;",
    );
}

/// `limited corrected 0.33` is accepted on cyclic faces now; this mesh is orthogonal, so the
/// correction it limits is zero and the result must equal pimpleFoam's (no change to bite on).
#[test]
fn limited_laplacian_across_cyclic_equals_pimplefoam() {
    let (w, _) = cyclic_with_schemes(
        "cyclic_limited_laplacian",
        &[(
            r"default\s+Gauss linear corrected;",
            "default         Gauss linear limited corrected 0.33;",
        )],
        "Gauss linear limited corrected 0.33;",
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

//! Further carrier schemes against Debian's pimpleFoam on `foam-cases/skewed-channel` (graded,
//! skewed, non-orthogonal), each switched in by an fvSchemes edit made in both copies. Every solver at
//! tolerance 1e-12, relTol 0; U, p and phi at every written time within 1e-8 of OpenFOAM's, relative
//! to each field's maximum.

mod carrier_common;

use std::path::Path;

use carrier_common::{compare, edit, prepare, run_both, scratch};

/// Runs both solvers on the channel with `pairs` applied to system/fvSchemes; returns the worst
/// relative difference over U, p, phi and the written times.
fn channel_with_schemes(name: &str, pairs: &[(&str, &str)], expect: &str) -> f64 {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let base = scratch(name);
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        prepare(&src, c, true);
        edit(&c.join("system/fvSchemes"), pairs);
        let text = std::fs::read_to_string(c.join("system/fvSchemes")).expect("fvSchemes");
        assert!(text.contains(expect), "the edit did not apply: {text}");
    }
    run_both(&a, &b, "pimpleFoam");
    compare(&a, &b, name, 5)
}

/// ddt backward: three time levels, Euler-like first step (v1912's GREAT old-old step), and the
/// backward ddtCorr in the pressure flux.
#[test]
fn backward_ddt_equals_pimplefoam() {
    let w = channel_with_schemes(
        "carrier_schemes_backward",
        &[(r"default\s+Euler;", "default         backward;")],
        "default         backward;",
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// div(phi,U) Gauss limitedLinear 1: TVD weights from magSqr(U) and its Gauss linear gradient.
#[test]
fn limited_linear_convection_equals_pimplefoam() {
    let w = channel_with_schemes(
        "carrier_schemes_limited_linear",
        &[(
            r"div\(phi,U\)\s+Gauss linear;",
            "div(phi,U)      Gauss limitedLinear 1;",
        )],
        "Gauss limitedLinear 1;",
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// div(phi,U) Gauss vanLeer.
#[test]
fn van_leer_convection_equals_pimplefoam() {
    let w = channel_with_schemes(
        "carrier_schemes_van_leer",
        &[(
            r"div\(phi,U\)\s+Gauss linear;",
            "div(phi,U)      Gauss vanLeer;",
        )],
        "Gauss vanLeer;",
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// div(phi,U) Gauss linearUpwind grad(U): upwind weights and the explicit gradient correction.
#[test]
fn linear_upwind_convection_equals_pimplefoam() {
    let w = channel_with_schemes(
        "carrier_schemes_linear_upwind",
        &[(
            r"div\(phi,U\)\s+Gauss linear;",
            "div(phi,U)      Gauss linearUpwind grad(U);",
        )],
        "Gauss linearUpwind grad(U);",
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// div(phi,U) Gauss LUST grad(U): 3/4 linear + 1/4 linearUpwind.
#[test]
fn lust_convection_equals_pimplefoam() {
    let w = channel_with_schemes(
        "carrier_schemes_lust",
        &[(
            r"div\(phi,U\)\s+Gauss linear;",
            "div(phi,U)      Gauss LUST grad(U);",
        )],
        "Gauss LUST grad(U);",
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// laplacianSchemes default Gauss linear limited corrected 0.33 (for U and p): the non-orthogonal
/// correction scaled down where it exceeds 0.33/0.67 of the orthogonal part (up to 43 degrees here).
#[test]
fn limited_corrected_laplacian_equals_pimplefoam() {
    let w = channel_with_schemes(
        "carrier_schemes_limited_033",
        &[(
            r"default\s+Gauss linear corrected;",
            "default         Gauss linear limited corrected 0.33;",
        )],
        "Gauss linear limited corrected 0.33;",
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// The older spelling `Gauss linear limited 0.5`.
#[test]
fn limited_laplacian_old_spelling_equals_pimplefoam() {
    let w = channel_with_schemes(
        "carrier_schemes_limited_05",
        &[(
            r"default\s+Gauss linear corrected;",
            "default         Gauss linear limited 0.5;",
        )],
        "Gauss linear limited 0.5;",
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

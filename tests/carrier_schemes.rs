//! Further carrier schemes against Debian's pimpleFoam on `foam-cases/skewed-channel` (graded,
//! skewed, non-orthogonal), each switched in by an fvSchemes edit made in both copies. Every solver at
//! tolerance 1e-12, relTol 0; U, p and phi at every written time within 1e-8 of OpenFOAM's, relative
//! to each field's maximum.

mod carrier_common;

use std::path::Path;

use carrier_common::{compare, compare_fields, edit, foam_run_ok, prepare, run_both, scratch};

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

/// As [`channel_with_schemes`], and checks that the edit changes pimpleFoam's result by more than
/// 1e-4 of the field maxima (against pimpleFoam on the unedited channel), so the test bites.
fn biting_channel_with_schemes(name: &str, pairs: &[(&str, &str)], expect: &str) -> f64 {
    let w = channel_with_schemes(name, pairs, expect);
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let plain = scratch(&format!("{name}_unedited"));
    prepare(&src, &plain, true);
    foam_run_ok(&plain, "blockMesh");
    foam_run_ok(&plain, "pimpleFoam");
    let a = scratch_path(name).join("openfoam");
    let bite = compare_fields(
        &a,
        &plain,
        &format!("{name} vs unedited"),
        &["U", "p", "phi"],
    );
    println!("{name}: worst {w:.3e}, change from the unedited channel {bite:.3e}");
    assert!(
        bite > 1e-4,
        "{name}: the edit changes pimpleFoam's result by only {bite:.3e}"
    );
    w
}

/// The scratch directory `scratch(name)` made, without emptying it.
fn scratch_path(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name)
}

/// gradSchemes default leastSquares: grad(p) (predictor, U update, p's non-orthogonal
/// correction) and grad(U) (stress term, U's correction) by least squares.
#[test]
fn least_squares_gradient_equals_pimplefoam() {
    let w = biting_channel_with_schemes(
        "carrier_schemes_least_squares",
        &[(
            r"gradSchemes\s*\{\s*default\s+Gauss linear;",
            "gradSchemes\n{\n    default         leastSquares;",
        )],
        "default         leastSquares;",
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// gradSchemes default cellLimited Gauss linear 1.
#[test]
fn cell_limited_gradient_equals_pimplefoam() {
    let w = biting_channel_with_schemes(
        "carrier_schemes_cell_limited",
        &[(
            r"gradSchemes\s*\{\s*default\s+Gauss linear;",
            "gradSchemes\n{\n    default         cellLimited Gauss linear 1;",
        )],
        "default         cellLimited Gauss linear 1;",
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// linearUpwind grad(U) with grad(U) cellLimited leastSquares 0.5 (and the rest Gauss linear):
/// the convection correction takes the limited least-squares gradient.
#[test]
fn linear_upwind_with_limited_least_squares_equals_pimplefoam() {
    let w = biting_channel_with_schemes(
        "carrier_schemes_lu_cell_limited_ls",
        &[
            (
                r"div\(phi,U\)\s+Gauss linear;",
                "div(phi,U)      Gauss linearUpwind grad(U);",
            ),
            (
                r"gradSchemes\s*\{\s*default\s+Gauss linear;",
                "gradSchemes\n{\n    default         Gauss linear;\n    grad(U)         cellLimited leastSquares 0.5;",
            ),
        ],
        "grad(U)         cellLimited leastSquares 0.5;",
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// div(phi,U) Gauss limitedLinearV 1: the ratio along the direction of steepest change of U.
#[test]
fn limited_linear_v_convection_equals_pimplefoam() {
    let w = biting_channel_with_schemes(
        "carrier_schemes_limited_linear_v",
        &[(
            r"div\(phi,U\)\s+Gauss linear;",
            "div(phi,U)      Gauss limitedLinearV 1;",
        )],
        "Gauss limitedLinearV 1;",
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// div(phi,U) Gauss linearUpwindV grad(U): the correction clipped to the linear one.
#[test]
fn linear_upwind_v_convection_equals_pimplefoam() {
    let w = biting_channel_with_schemes(
        "carrier_schemes_linear_upwind_v",
        &[(
            r"div\(phi,U\)\s+Gauss linear;",
            "div(phi,U)      Gauss linearUpwindV grad(U);",
        )],
        "Gauss linearUpwindV grad(U);",
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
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

/// `key value;` of a written time's uniform/time file, as a number.
fn time_entry(case: &Path, t: &str, key: &str) -> f64 {
    let text = std::fs::read_to_string(case.join(t).join("uniform/time")).expect("uniform/time");
    let re = regex::Regex::new(&format!(r"\n\s*{key}\s+([^;\s]+);")).expect("regex");
    let cap = re
        .captures(&text)
        .unwrap_or_else(|| panic!("no {key} in {t}/uniform/time"));
    cap[1].parse().expect("a number")
}

/// adjustTimeStep yes, maxCo 0.5, maxDeltaT 0.02 with writeControl adjustableRunTime: the step
/// grows from 0.01 by at most 1.2 a step and is fitted to the write times. The step count and
/// step length at every written time equal pimpleFoam's, and the fields too.
#[test]
fn adjustable_time_step_equals_pimplefoam() {
    adjustable_time_step("carrier_schemes_adjust_dt", "0.5");
}

/// The same with maxCo 0.2, well below the channel's Courant number at deltaT 0.01 (about 0.4
/// once the flow is set up), so the Courant limit, not maxDeltaT, sets the steps.
#[test]
fn courant_limited_time_step_equals_pimplefoam() {
    adjustable_time_step("carrier_schemes_adjust_dt_co", "0.2");
}

fn adjustable_time_step(name: &str, max_co: &str) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let base = scratch(name);
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    let interval = format!(
        "writeInterval   0.1;\nadjustTimeStep  yes;\nmaxCo           {max_co};\n\
         maxDeltaT       0.02;"
    );
    for c in [&a, &b] {
        prepare(&src, c, true);
        edit(
            &c.join("system/controlDict"),
            &[
                (
                    r"writeControl\s+timeStep;",
                    "writeControl    adjustableRunTime;",
                ),
                (r"writeInterval\s+10;", interval.as_str()),
            ],
        );
        let text = std::fs::read_to_string(c.join("system/controlDict")).expect("controlDict");
        assert!(text.contains("adjustTimeStep  yes;") && text.contains("adjustableRunTime;"));
    }
    run_both(&a, &b, "pimpleFoam");
    let w = compare(&a, &b, name, 5);
    for t in carrier_common::written_times(&a) {
        let (ia, ib) = (time_entry(&a, &t, "index"), time_entry(&b, &t, "index"));
        let (da, db) = (time_entry(&a, &t, "deltaT"), time_entry(&b, &t, "deltaT"));
        println!("t={t}: index {ia} {ib}, deltaT {da:e} {db:e}");
        assert_eq!(ia, ib, "step count at {t}");
        assert!((da - db).abs() <= 1e-12 * da, "deltaT at {t}: {da} vs {db}");
    }
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// backward with a changing step (maxCo 0.2): the three-level weights with dt != dt0.
#[test]
fn backward_with_adjustable_time_step_equals_pimplefoam() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let base = scratch("carrier_schemes_backward_adjust");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        prepare(&src, c, true);
        edit(
            &c.join("system/controlDict"),
            &[
                (
                    r"writeControl\s+timeStep;",
                    "writeControl    adjustableRunTime;",
                ),
                (
                    r"writeInterval\s+10;",
                    "writeInterval   0.1;\nadjustTimeStep  yes;\nmaxCo           0.2;",
                ),
            ],
        );
        edit(
            &c.join("system/fvSchemes"),
            &[(r"default\s+Euler;", "default         backward;")],
        );
        let text = std::fs::read_to_string(c.join("system/fvSchemes")).expect("fvSchemes");
        assert!(text.contains("backward;"));
    }
    run_both(&a, &b, "pimpleFoam");
    let w = compare(&a, &b, "backward, adjustable step", 5);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

//! Further carrier boundary conditions against Debian's pimpleFoam on `foam-cases/skewed-channel`
//! (graded, skewed, non-orthogonal), each switched in by an edit of 0/U or 0/p made in both
//! copies. Every solver at tolerance 1e-12, relTol 0; U, p and phi at every written time within
//! 1e-8 of OpenFOAM's, relative to each field's maximum. Each test also runs pimpleFoam on the
//! unedited channel and checks that the condition changes OpenFOAM's answer by more than 1e-3 of
//! the field maxima, so a condition read as the old one would fail.

mod carrier_common;

use std::path::Path;

use carrier_common::{compare, compare_fields, edit, foam_run_ok, prepare, run_both, scratch};

/// A field file's `name { ... }` patch block replaced by `block`.
fn patch_edit(name: &str) -> String {
    format!(r"(?s)\n    {name}\s*\{{[^}}]*\}}")
}

/// Runs both solvers on the channel with the patch blocks of 0/U and 0/p replaced as given
/// (patch name, new block body); returns the worst relative difference over U, p, phi and the
/// written times, after checking that the edits change pimpleFoam's result.
fn channel_with_bcs(name: &str, u: &[(&str, &str)], p: &[(&str, &str)]) -> f64 {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let base = scratch(name);
    let (a, b, plain) = (
        base.join("openfoam"),
        base.join("coarsefoam"),
        base.join("unedited"),
    );
    for c in [&a, &b] {
        prepare(&src, c, true);
        for (file, edits) in [("0/U", u), ("0/p", p)] {
            let path = c.join(file);
            for (patch, body) in edits {
                let block = format!("\n    {patch}\n    {{\n{body}\n    }}");
                let before = std::fs::read_to_string(&path).expect("field file");
                edit(&path, &[(patch_edit(patch).as_str(), block.as_str())]);
                let after = std::fs::read_to_string(&path).expect("field file");
                assert!(
                    after != before && after.contains(body),
                    "the edit of {file} did not apply: {after}"
                );
            }
        }
    }
    run_both(&a, &b, "pimpleFoam");
    prepare(&src, &plain, true);
    foam_run_ok(&plain, "blockMesh");
    foam_run_ok(&plain, "pimpleFoam");
    let bite = compare_fields(
        &a,
        &plain,
        &format!("{name} vs unedited"),
        &["U", "p", "phi"],
    );
    assert!(
        bite > 1e-3,
        "{name}: the condition changes pimpleFoam's result by only {bite:.3e}"
    );
    let w = compare(&a, &b, name, 5);
    println!("{name}: worst {w:.3e}, change from the unedited channel {bite:.3e}");
    w
}

/// uniformFixedValue with a table: the inlet ramps from rest to 1 m/s by t = 0.2, to 1.5 m/s by
/// t = 0.35 and is clamped there to the end (t = 0.5), OpenFOAM's default `outOfBounds clamp`.
#[test]
fn uniform_fixed_value_table_equals_pimplefoam() {
    let w = channel_with_bcs(
        "carrier_bcs_ufv_table",
        &[(
            "inlet",
            "        type            uniformFixedValue;\n        uniformValue    table ((0 (0 0 0)) (0.2 (1 0 0)) (0.35 (1.5 0.2 0)));",
        )],
        &[],
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// uniformFixedValue with `constant`.
#[test]
fn uniform_fixed_value_constant_equals_pimplefoam() {
    let w = channel_with_bcs(
        "carrier_bcs_ufv_constant",
        &[(
            "inlet",
            "        type            uniformFixedValue;\n        uniformValue    constant (0.8 0.1 -0.05);",
        )],
        &[],
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// flowRateInletVelocity with a constant volumetric flow rate: a uniform velocity along the
/// inlet's inward normal (which is not x on this skewed duct).
#[test]
fn flow_rate_inlet_constant_equals_pimplefoam() {
    let w = channel_with_bcs(
        "carrier_bcs_flow_rate_constant",
        &[(
            "inlet",
            "        type            flowRateInletVelocity;\n        volumetricFlowRate constant 0.15;\n        value           uniform (0 0 0);",
        )],
        &[],
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// flowRateInletVelocity with a table of the flow rate in time (ramp, then clamped).
#[test]
fn flow_rate_inlet_table_equals_pimplefoam() {
    let w = channel_with_bcs(
        "carrier_bcs_flow_rate_table",
        &[(
            "inlet",
            "        type            flowRateInletVelocity;\n        volumetricFlowRate table ((0 0.02) (0.25 0.2) (0.3 0.1));",
        )],
        &[],
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// totalPressure (kinematic, p0 = 1) at the inlet with pressureInletOutletVelocity, p = 0 at the
/// outlet: the fluid starts at rest and is driven by the pressure difference; the inlet pressure
/// falls by |U|^2/2 as the inflow speeds up.
#[test]
fn total_pressure_equals_pimplefoam() {
    let w = channel_with_bcs(
        "carrier_bcs_total_pressure",
        &[
            (
                "inlet",
                "        type            pressureInletOutletVelocity;\n        value           uniform (0 0 0);",
            ),
            (
                "outlet",
                "        type            inletOutlet;\n        inletValue      uniform (0 0 0);\n        value           uniform (0 0 0);",
            ),
        ],
        &[(
            "inlet",
            "        type            totalPressure;\n        p0              uniform 1;\n        value           uniform 1;",
        )],
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// outletInlet on the outlet velocity: the outflow faces take `outletValue` (0.9 m/s along x),
/// inflow faces would be zero-gradient. The condition is not assignable, so HbyA keeps its
/// values there.
#[test]
fn outlet_inlet_equals_pimplefoam() {
    let w = channel_with_bcs(
        "carrier_bcs_outlet_inlet",
        &[(
            "outlet",
            "        type            outletInlet;\n        outletValue     uniform (0.9 0 0);\n        value           uniform (0.9 0 0);",
        )],
        &[],
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

//! pimpleFoam (laminar) against Debian's pimpleFoam on `foam-cases/skewed-channel`: a graded,
//! skewed duct (non-orthogonality up to 43 degrees, so the corrected laplacians and the
//! non-orthogonal correctors matter) with a fixed-value inlet, a zero-gradient outlet at fixed
//! pressure and no-slip walls. Every solver at tolerance 1e-12, relTol 0; U, p and phi at every
//! written time within 1e-8 of OpenFOAM's, relative to each field's maximum.

mod carrier_common;

use std::path::Path;

use carrier_common::{compare, edit, prepare, run_both, scratch};

#[test]
fn skewed_channel_equals_pimplefoam_at_tight_tolerances() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let base = scratch("carrier_pimplefoam_skewed");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    prepare(&src, &a, true);
    prepare(&src, &b, true);
    run_both(&a, &b, "pimpleFoam");
    let w = compare(&a, &b, "skewed channel, tolerance 1e-12", 5);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// The same channel with three outer correctors and relaxation (U equation 0.7, p field 0.3, final
/// iteration 1), so fvMatrix::relax, the Final lookups and p's field relaxation are exercised.
#[test]
fn relaxed_outer_iterations_equal_pimplefoam() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let base = scratch("carrier_pimplefoam_relaxed");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        prepare(&src, c, true);
        edit(
            &c.join("system/fvSolution"),
            &[
                (r"nOuterCorrectors\s+1;", "nOuterCorrectors 3;"),
                (
                    r"\nPIMPLE\s*\n\{",
                    "\nrelaxationFactors\n{\n    equations { U 0.7; \".*\" 1; }\n    \
                     fields { p 0.3; pFinal 1; }\n}\nPIMPLE\n{",
                ),
            ],
        );
    }
    let text = std::fs::read_to_string(a.join("system/fvSolution")).expect("fvSolution");
    assert!(text.contains("nOuterCorrectors 3;") && text.contains("relaxationFactors"));
    run_both(&a, &b, "pimpleFoam");
    let w = compare(&a, &b, "skewed channel, 3 outer, relaxed", 5);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// The channel driven by pressure: inlet p = 2 with pressureInletOutletVelocity (inflow: zero
/// tangential velocity), outlet p = 0 with inletOutlet (outflow: zero gradient). Exercises the
/// direction-mixed and mixed conditions, their fixesValue (no ddtCorr on them) and assignable.
#[test]
fn pressure_driven_channel_with_inlet_outlet_conditions_equals_pimplefoam() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let base = scratch("carrier_pimplefoam_inlet_outlet");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        prepare(&src, c, true);
        edit(
            &c.join("0/U"),
            &[
                (
                    r"inlet\s*\{[^}]*\}",
                    "inlet\n    {\n        type            pressureInletOutletVelocity;\n        \
                     value           uniform (0 0 0);\n    }",
                ),
                (
                    r"outlet\s*\{[^}]*\}",
                    "outlet\n    {\n        type            inletOutlet;\n        \
                     inletValue      uniform (0 0 0);\n        value           uniform (0 0 0);\n    }",
                ),
            ],
        );
        edit(
            &c.join("0/p"),
            &[(
                r"inlet\s*\{[^}]*\}",
                "inlet\n    {\n        type            fixedValue;\n        value           uniform 2;\n    }",
            )],
        );
    }
    run_both(&a, &b, "pimpleFoam");
    let w = compare(&a, &b, "pressure-driven channel, tolerance 1e-12", 5);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
    // Our written outlet condition keeps OpenFOAM's entries.
    let text = std::fs::read_to_string(b.join("0.5/U")).expect("0.5/U");
    assert!(
        text.contains("type            inletOutlet;\n        inletValue      uniform (0 0 0);")
    );
}

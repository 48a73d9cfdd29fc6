//! DPMFoam's continuous phase against Debian's DPMFoam with an inactive cloud (alpha_c = 1): the
//! skewed channel of `foam-cases/skewed-channel` rewritten in DPMFoam's form (`U.air`, `phi.air`,
//! `continuousPhase air`, gravity across the duct, fixedFluxPressure walls). Gravity enters only
//! through the face-force flux, so p turns hydrostatic across the duct while the flow develops.
//! Every solver at tolerance 1e-12, relTol 0; U.air, p and phi.air at every written time within 1e-8
//! of OpenFOAM's, relative to each field's maximum.

mod carrier_common;

use std::path::Path;

use carrier_common::{compare_fields, edit, numbers, prepare, run_both, scratch, written_times};

const HEADER: &str = "FoamFile\n{\n    version     2.0;\n    format      ascii;\n";

fn foam_file(class: &str, object: &str, body: &str) -> String {
    format!("{HEADER}    class       {class};\n    object      {object};\n}}\n\n{body}\n")
}

/// The skewed channel as a DPMFoam case in `dst`.
fn dpm_case(dst: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases");
    prepare(&root.join("skewed-channel"), dst, true);
    std::fs::rename(dst.join("0/U"), dst.join("0/U.air")).expect("rename U");
    edit(
        &dst.join("0/U.air"),
        &[(r"object\s+U;", "object      U.air;")],
    );
    edit(
        &dst.join("0/p"),
        &[(
            r"walls\s*\{\s*type\s+zeroGradient;\s*\}",
            "walls\n    {\n        type            fixedFluxPressure;\n        value           uniform 0;\n    }",
        )],
    );
    edit(
        &dst.join("constant/transportProperties"),
        &[(
            r"transportModel\s+Newtonian;",
            "continuousPhase air;\nrho.air         1.2;\ntransportModel  Newtonian;",
        )],
    );
    let c = dst.join("constant");
    std::fs::write(
        c.join("g"),
        foam_file(
            "uniformDimensionedVectorField",
            "g",
            "dimensions      [0 1 -2 0 0 0 0];\nvalue           (0 -9.81 0);",
        ),
    )
    .expect("g");
    std::fs::write(
        c.join("turbulenceProperties.air"),
        foam_file(
            "dictionary",
            "turbulenceProperties.air",
            "simulationType laminar;",
        ),
    )
    .expect("turbulenceProperties.air");
    // An inactive cloud: DPMFoam needs the file; coarsefoam then solves the carrier alone.
    std::fs::write(
        c.join("kinematicCloudProperties"),
        foam_file(
            "dictionary",
            "kinematicCloudProperties",
            "solution\n{\n    active false;\n    coupled false;\n    transient yes;\n    \
             cellValueSourceCorrection off;\n    maxCo 0.3;\n    interpolationSchemes\n    {\n        \
             rho.air cell;\n        U.air cellPoint;\n        mu.air cell;\n        alpha.air cell;\n    }\n    \
             averagingMethod basic;\n    integrationSchemes { U Euler; }\n    \
             sourceTerms { schemes { U semiImplicit 1; } }\n}\n\
             constantProperties { rho0 2600; alphaMax 0.99; }\n\
             subModels\n{\n    particleForces { gravity; }\n    injectionModels { }\n    \
             dispersionModel none;\n    patchInteractionModel standardWallInteraction;\n    \
             standardWallInteractionCoeffs { type rebound; }\n    heatTransferModel none;\n    \
             surfaceFilmModel none;\n    packingModel none;\n    dampingModel none;\n    \
             isotropyModel none;\n    stochasticCollisionModel none;\n    collisionModel none;\n}\n\
             cloudFunctions { }",
        ),
    )
    .expect("kinematicCloudProperties");
    edit(
        &dst.join("system/fvSchemes"),
        &[
            (r"div\(phi,U\)", "div(alphaPhi.air,U.air)"),
            (
                r"div\(\(nuEff\*dev2\(T\(grad\(U\)\)\)\)\)",
                "div(((alpha.air*nuEff.air)*dev2(T(grad(U.air)))))",
            ),
        ],
    );
    edit(
        &dst.join("system/fvSolution"),
        &[(r#""\(U\|UFinal\)""#, r#""(U.air|U.airFinal)""#)],
    );
    edit(
        &dst.join("system/controlDict"),
        &[(r"application\s+pimpleFoam;", "application     DPMFoam;")],
    );
}

#[test]
fn skewed_channel_with_gravity_equals_dpmfoam_at_tight_tolerances() {
    let base = scratch("carrier_dpmfoam_skewed");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    dpm_case(&a);
    dpm_case(&b);
    run_both(&a, &b, "DPMFoam");
    let times = written_times(&a);
    assert_eq!(times.len(), 5, "DPMFoam writes 0.1 ... 0.5");
    assert_eq!(times, written_times(&b));
    let all = compare_fields(&a, &b, "DPMFoam form", &["U.air", "p", "phi.air"]);
    // Gravity made p hydrostatic across the duct: it is far from uniform.
    let p = numbers(&a.join(&times[4]).join("p"));
    let spread =
        p.iter().cloned().fold(f64::MIN, f64::max) - p.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 1.0, "p spread {spread}");
    assert!(all < 1e-8, "worst relative difference {all:.3e}");
}

/// ddt backward on the DPMFoam form (`ddt(alpha.air,U.air)`, `ddt(alpha.air)`): three time
/// levels of U with alpha_c = 1 (an inactive cloud), the backward ddtCorr in the flux; the first
/// step is Euler-like (v1912's old-old step GREAT).
#[test]
fn skewed_channel_backward_equals_dpmfoam() {
    let base = scratch("carrier_dpmfoam_backward");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        dpm_case(c);
        edit(
            &c.join("system/fvSchemes"),
            &[(r"default\s+Euler;", "default         backward;")],
        );
        let text = std::fs::read_to_string(c.join("system/fvSchemes")).expect("fvSchemes");
        assert!(text.contains("backward;"), "the edit did not apply");
    }
    run_both(&a, &b, "DPMFoam");
    assert_eq!(written_times(&a), written_times(&b));
    let all = compare_fields(&a, &b, "DPMFoam form, backward", &["U.air", "p", "phi.air"]);
    assert!(all < 1e-8, "worst relative difference {all:.3e}");
}

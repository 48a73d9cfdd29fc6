//! `ddtSchemes { default CrankNicolson 0.9; }` against Debian's pimpleFoam on
//! `foam-cases/skewed-channel` (graded, skewed, non-orthogonal), every solver at tolerance 1e-12,
//! relTol 0: U, p, phi and the stored derivatives (`ddt0(U)`, `ddtCorrDdt0(U)`,
//! `ddtCorrDdt0(phi)`) at every written time within 1e-8 of OpenFOAM's, relative to each field's
//! maximum; then a restart from t = 0.2 in both codes (each from its own files: the ddt0 fields,
//! U_0 and phi_0 it wrote), compared the same way. The DPMFoam form too: the channel with an
//! inactive cloud against DPMFoam, and MPPICFoam's column tutorial (two-way coupled) against
//! MPPICFoam.

mod carrier_common;

use std::path::Path;

use carrier_common::{
    compare, compare_fields, copy_tree, edit, foam_run_ok, prepare, run_both, run_coarsefoam,
    scratch,
};

const CN: (&str, &str) = (r"default\s+Euler;", "default         CrankNicolson 0.9;");

/// Copies a finished run `from` to `to` without the times after 0.2, set to start from there.
fn restart_copy(from: &Path, to: &Path) {
    copy_tree(from, to);
    for t in ["0.3", "0.4", "0.5"] {
        std::fs::remove_dir_all(to.join(t)).expect("remove a later time");
    }
    edit(
        &to.join("system/controlDict"),
        &[(r"startFrom\s+startTime;", "startFrom       latestTime;")],
    );
}

#[test]
fn crank_nicolson_equals_pimplefoam_with_restart() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let base = scratch("carrier_crank_nicolson");
    let (a, b, euler) = (
        base.join("openfoam"),
        base.join("coarsefoam"),
        base.join("euler"),
    );
    for c in [&a, &b] {
        prepare(&src, c, true);
        edit(&c.join("system/fvSchemes"), &[CN]);
        let text = std::fs::read_to_string(c.join("system/fvSchemes")).expect("fvSchemes");
        assert!(
            text.contains("CrankNicolson 0.9;"),
            "the edit did not apply"
        );
    }
    run_both(&a, &b, "pimpleFoam");
    let w = compare(&a, &b, "CrankNicolson 0.9", 5);
    let w0 = compare_fields(
        &a,
        &b,
        "CrankNicolson 0.9 ddt0",
        &[
            "ddt0(U)",
            "ddtCorrDdt0(U)",
            "ddtCorrDdt0(phi)",
            "U_0",
            "phi_0",
        ],
    );
    // The scheme must matter: pimpleFoam's own answer with Euler differs by far more than 1e-8.
    prepare(&src, &euler, true);
    foam_run_ok(&euler, "blockMesh");
    foam_run_ok(&euler, "pimpleFoam");
    let bite = compare_fields(&a, &euler, "CrankNicolson vs Euler", &["U", "p", "phi"]);
    println!("CrankNicolson 0.9: worst {w:.3e} (ddt0 fields {w0:.3e}), vs Euler {bite:.3e}");
    assert!(
        bite > 1e-4,
        "CrankNicolson changes pimpleFoam's answer by only {bite:.3e}"
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
    assert!(w0 < 1e-8, "ddt0 fields: worst relative difference {w0:.3e}");

    // Restart at 0.2: both codes continue from their own files.
    let (ra, rb) = (
        base.join("openfoam_restart"),
        base.join("coarsefoam_restart"),
    );
    restart_copy(&a, &ra);
    restart_copy(&b, &rb);
    foam_run_ok(&ra, "pimpleFoam");
    run_coarsefoam(&rb, "run");
    let wr = compare(&ra, &rb, "CrankNicolson 0.9 restart", 5);
    let wr0 = compare_fields(
        &ra,
        &rb,
        "CrankNicolson 0.9 restart ddt0",
        &[
            "ddt0(U)",
            "ddtCorrDdt0(U)",
            "ddtCorrDdt0(phi)",
            "U_0",
            "phi_0",
        ],
    );
    // The restart state must matter: pimpleFoam restarted without the ddt0 fields and the old
    // levels differs from its proper restart by far more than 1e-8.
    let bare = base.join("openfoam_restart_bare");
    restart_copy(&a, &bare);
    for f in [
        "ddt0(U)",
        "ddtCorrDdt0(U)",
        "ddtCorrDdt0(phi)",
        "U_0",
        "phi_0",
    ] {
        std::fs::remove_file(bare.join("0.2").join(f)).expect("a file pimpleFoam wrote");
    }
    foam_run_ok(&bare, "pimpleFoam");
    let bite_r = compare_fields(&ra, &bare, "restart vs bare restart", &["U", "p", "phi"]);
    println!(
        "restart: worst {wr:.3e} (ddt0 fields {wr0:.3e}), vs a restart without them {bite_r:.3e}"
    );
    assert!(bite_r > 1e-4, "the restart state changes only {bite_r:.3e}");
    assert!(wr < 1e-8, "restart: worst relative difference {wr:.3e}");
    assert!(
        wr0 < 1e-8,
        "restart ddt0 fields: worst relative difference {wr0:.3e}"
    );
}

/// The skewed channel rewritten in DPMFoam's form (as `tests/carrier_dpmfoam.rs` builds it: `U.air`,
/// `continuousPhase air`, gravity across the duct, fixedFluxPressure walls, an inactive cloud).
fn dpm_channel(dst: &Path) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    prepare(&src, dst, true);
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
    let head = "FoamFile\n{\n    version     2.0;\n    format      ascii;\n";
    let file = |class: &str, object: &str, body: &str| {
        format!("{head}    class       {class};\n    object      {object};\n}}\n\n{body}\n")
    };
    let c = dst.join("constant");
    let g = file(
        "uniformDimensionedVectorField",
        "g",
        "dimensions      [0 1 -2 0 0 0 0];\nvalue           (0 -9.81 0);",
    );
    std::fs::write(c.join("g"), g).expect("g");
    let t = file(
        "dictionary",
        "turbulenceProperties.air",
        "simulationType laminar;",
    );
    std::fs::write(c.join("turbulenceProperties.air"), t).expect("turbulenceProperties.air");
    let cloud = file(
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
    );
    std::fs::write(c.join("kinematicCloudProperties"), cloud).expect("cloud properties");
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
}

/// DPMFoam's form (ddt(alpha.air,U.air), ddt(alpha.air) and ddtCorr all CrankNicolson 0.9) with
/// the cloud inactive, against DPMFoam: alpha_c is 1, so this checks the alpha-weighted matrix
/// and ddtCorr, not a changing alpha (the coupled column below does that).
#[test]
fn crank_nicolson_dpmfoam_form_equals_dpmfoam() {
    let base = scratch("carrier_crank_nicolson_dpm");
    let (a, b, euler) = (
        base.join("openfoam"),
        base.join("coarsefoam"),
        base.join("euler"),
    );
    for c in [&a, &b, &euler] {
        dpm_channel(c);
    }
    for c in [&a, &b] {
        edit(&c.join("system/fvSchemes"), &[CN]);
        let text = std::fs::read_to_string(c.join("system/fvSchemes")).expect("fvSchemes");
        assert!(
            text.contains("CrankNicolson 0.9;"),
            "the edit did not apply"
        );
    }
    run_both(&a, &b, "DPMFoam");
    foam_run_ok(&euler, "blockMesh");
    foam_run_ok(&euler, "DPMFoam");
    let fields = ["U.air", "p", "phi.air"];
    let w = compare_fields(&a, &b, "DPMFoam form, CrankNicolson 0.9", &fields);
    let w0 = compare_fields(
        &a,
        &b,
        "DPMFoam form, CrankNicolson 0.9 ddt0",
        &[
            "ddt0(alpha.air,U.air)",
            "ddtCorrDdt0(U.air)",
            "ddtCorrDdt0(phi.air)",
        ],
    );
    let bite = compare_fields(&a, &euler, "DPMFoam CrankNicolson vs Euler", &fields);
    println!("DPMFoam form: worst {w:.3e} (ddt0 fields {w0:.3e}), vs Euler {bite:.3e}");
    assert!(
        bite > 1e-4,
        "CrankNicolson changes DPMFoam's answer by only {bite:.3e}"
    );
    assert!(
        w < 1e-8 && w0 < 1e-8,
        "worst relative difference {w:.3e}, ddt0 {w0:.3e}"
    );
}

/// MPPICFoam's column tutorial (two-way coupled, alpha_c changing every step) with
/// `ddtSchemes { default CrankNicolson 0.9; }`, the MPPIC models off, solvers at 1e-12, relTol 0,
/// 10 steps: U.air, p and alpha.air and the parcels against MPPICFoam at every step.
#[test]
fn crank_nicolson_coupled_column_equals_mppicfoam() {
    use coarsefoam::compare::{compare_cloud, compare_field};
    let base = scratch("carrier_crank_nicolson_column");
    let (of, cf) = (base.join("openfoam"), base.join("coarsefoam"));
    let edits: Vec<(&str, &str)> = vec![
        (
            "constant/kinematicCloudProperties",
            r"s|//gravity;|gravity;|; s/^( *)(packing|damping|isotropy)Model .*/\1\2Model none;/",
        ),
        (
            "system/fvSolution",
            r"s/^([[:space:]]*)tolerance[[:space:]]+[^;]+;/\1tolerance 1e-12;/; s/^([[:space:]]*)relTol[[:space:]]+[^;]+;/\1relTol 0;/",
        ),
        (
            "system/controlDict",
            "s/^endTime .*/endTime 0.002;/; s/^writeControl .*/writeControl timeStep;/; \
             s/^writeInterval .*/writeInterval 1;/; s/^writePrecision .*/writePrecision 17;/",
        ),
        (
            "system/fvSchemes",
            "s/^( *)default( +)Euler;/\\1default\\2CrankNicolson 0.9;/",
        ),
    ];
    carrier_common::tutorial_case("lagrangian/MPPICFoam/column", &of, &edits);
    // The same column with Euler, for the size of CrankNicolson's effect.
    let euler = base.join("euler");
    carrier_common::tutorial_case("lagrangian/MPPICFoam/column", &euler, &edits[..3]);
    foam_run_ok(&euler, "MPPICFoam > log.MPPICFoam 2>&1");
    let text = std::fs::read_to_string(of.join("system/fvSchemes")).expect("fvSchemes");
    assert!(text.contains("CrankNicolson 0.9;"), "the sed did not apply");
    copy_tree(&of, &cf);
    foam_run_ok(&of, "MPPICFoam > log.MPPICFoam 2>&1");
    carrier_common::coarsefoam_ok(&["run", "--compat", "v1912"], &cf);
    let mut worst = 0.0f64;
    let times = carrier_common::written_times(&of);
    assert_eq!(times.len(), 10, "{times:?}");
    for t in &times {
        for name in ["U.air", "p", "alpha.air"] {
            let d = compare_field(&of, &cf, t, name).expect("fields compare");
            let rel = d.max_internal_rel.max(d.max_boundary_rel);
            println!("column CN t={t} {name}: {rel:.3e} (scale {:.3e})", d.scale);
            // U.air is round-off in both codes after the first step (its largest value 4e-13
            // m/s): a field of that size is not counted.
            if d.scale > 1e-9 {
                worst = worst.max(rel);
            }
        }
        let c = compare_cloud(&of, &cf, "kinematicCloud", t).expect("clouds compare");
        assert_eq!((c.n_a, c.matched), (c.n_b, c.n_a), "{t}");
        worst = worst.max(c.max_dx_rel).max(c.max_du_rel);
    }
    let last = times.last().expect("a time");
    let bite = ["U.air", "p"]
        .iter()
        .map(|f| {
            let d = compare_field(&of, &euler, last, f).expect("fields compare");
            d.max_internal_rel
        })
        .fold(0.0f64, f64::max);
    println!(
        "column, CrankNicolson 0.9: worst {worst:.3e} (fields and parcels); \
         vs Euler at t={last}: {bite:.3e}"
    );
    assert!(
        bite > 1e-4,
        "CrankNicolson changes MPPICFoam's column by only {bite:.3e}"
    );
    assert!(worst < 1e-9, "worst relative difference {worst:.3e}");
}

/// Three PIMPLE outer iterations: v1912 brings ddt0(U) up at each of the three momentum matrices
/// of a step and the ddtCorr fields at each of the six pressure correctors, not once per step.
#[test]
fn crank_nicolson_with_outer_iterations_equals_pimplefoam() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let base = scratch("carrier_crank_nicolson_outer");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        prepare(&src, c, true);
        edit(&c.join("system/fvSchemes"), &[CN]);
        edit(
            &c.join("system/fvSolution"),
            &[(r"nOuterCorrectors\s+1;", "nOuterCorrectors 3;")],
        );
        let text = std::fs::read_to_string(c.join("system/fvSolution")).expect("fvSolution");
        assert!(
            text.contains("nOuterCorrectors 3;"),
            "the edit did not apply"
        );
    }
    run_both(&a, &b, "pimpleFoam");
    let w = compare(&a, &b, "CrankNicolson 0.9, 3 outer", 5);
    let w0 = compare_fields(
        &a,
        &b,
        "CrankNicolson 0.9, 3 outer, ddt0",
        &["ddt0(U)", "ddtCorrDdt0(U)", "ddtCorrDdt0(phi)"],
    );
    println!("CrankNicolson 0.9 with 3 outer iterations: worst {w:.3e} (ddt0 fields {w0:.3e})");
    assert!(w < 1e-8 && w0 < 1e-8, "worst {w:.3e}, ddt0 fields {w0:.3e}");
}

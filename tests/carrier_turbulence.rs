//! RAS turbulence against Debian's OpenFOAM v1912 on its own tutorials (read from the installed
//! openfoam-examples package at test time): kEpsilon with nutkWallFunction, kqRWallFunction and
//! epsilonWallFunction, in pimpleFoam's `RAS/pitzDaily` (50 steps) and pisoFoam's `RAS/cavity`
//! (the PISO loop, 50 steps), and both with kOmegaSST (omegaWallFunction, meshWave wall
//! distance). Every solver at tolerance 1e-12, relTol 0; U, p, phi, k, epsilon and
//! nut at every written time within 1e-8 of OpenFOAM's, relative to each field's maximum. Bad
//! turbulence input is refused with a clear message, a non-zero exit and nothing written.

mod carrier_common;

use std::path::Path;

use carrier_common::{
    compare_fields, copy_tree, edit, foam_run_ok, prepare, run_coarsefoam, scratch, tutorials,
    worst_patch, written_times,
};

const FIELDS: &[&str] = &["U", "p", "phi", "k", "epsilon", "nut"];

/// Copies tutorial `rel` into `base/openfoam` and `base/coarsefoam` with tight tolerances,
/// 16 digits, `end` and a write every `every` steps of `dt`.
fn two_copies(rel: &str, base: &Path, dt: &str, end: &str, every: u32) -> [std::path::PathBuf; 2] {
    let src = tutorials().join(rel);
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        prepare(&src, c, true);
        edit(
            &c.join("system/controlDict"),
            &[
                (r"\nendTime\s+[^;]+;", &format!("\nendTime {end};")),
                (r"\ndeltaT\s+[^;]+;", &format!("\ndeltaT {dt};")),
                (r"\nwriteControl\s+[^;]+;", "\nwriteControl timeStep;"),
                (
                    r"\nwriteInterval\s+[^;]+;",
                    &format!("\nwriteInterval {every};"),
                ),
                (r"\nadjustTimeStep\s+[^;]+;", "\nadjustTimeStep no;"),
            ],
        );
    }
    let text = std::fs::read_to_string(b.join("system/fvSolution")).expect("fvSolution");
    assert!(text.contains("tolerance 1e-12;") && !text.contains("relTol 0.1"));
    [a, b]
}

fn run(a: &Path, b: &Path, solver: &str) {
    foam_run_ok(a, "blockMesh");
    foam_run_ok(a, solver);
    run_coarsefoam(b, "mesh");
    run_coarsefoam(b, "run");
}

#[test]
fn pitzdaily_kepsilon_equals_pimplefoam() {
    let base = scratch("carrier_turbulence_pitzdaily");
    let [a, b] = two_copies(
        "incompressible/pimpleFoam/RAS/pitzDaily",
        &base,
        "1e-05",
        "0.0005",
        10,
    );
    run(&a, &b, "pimpleFoam");
    assert_eq!(written_times(&a).len(), 5);
    assert_eq!(written_times(&a), written_times(&b));
    let w = compare_fields(&a, &b, "pitzDaily kEpsilon", FIELDS);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
    // The wall functions are written back as v1912 writes them: the boundaryField entries
    // (types, keywords, uniform values) the same as OpenFOAM's, line for line.
    for f in ["k", "epsilon", "nut"] {
        let (x, y) = (
            entries(&a.join("0.0005").join(f)),
            entries(&b.join("0.0005").join(f)),
        );
        assert_eq!(x, y, "0.0005/{f}: boundaryField entries");
        assert!(x.iter().any(|l| l.contains("WallFunction")), "{x:?}");
    }
}

/// The lines of a field file's boundaryField that are not list values.
fn entries(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).expect("field file");
    let start = text.find("boundaryField").expect("boundaryField");
    text[start..]
        .lines()
        .filter(|l| {
            let t = l.trim();
            !(t.is_empty() || t == "(" || t == ")" || t == ";" || t.parse::<f64>().is_ok())
        })
        .map(str::to_string)
        .collect()
}

/// pitzDaily with the derived inlet conditions: k from turbulentIntensityKineticEnergyInlet
/// (intensity 0.05 of the inlet's 10 m/s), epsilon from turbulentMixingLengthDissipationRateInlet
/// (mixingLength 0.0025 m), and inletOutlet outlets for both.
#[test]
fn pitzdaily_kepsilon_turbulent_inlets_equal_pimplefoam() {
    let base = scratch("carrier_turbulence_pitzdaily_inlets");
    let [a, b] = two_copies(
        "incompressible/pimpleFoam/RAS/pitzDaily",
        &base,
        "1e-05",
        "0.0005",
        10,
    );
    for c in [&a, &b] {
        for (f, inlet, outlet) in [
            (
                "k",
                "type            turbulentIntensityKineticEnergyInlet;\n        intensity       0.05;\n        value           uniform 0.375;",
                "type            inletOutlet;\n        inletValue      uniform 0.375;\n        value           uniform 0.375;",
            ),
            (
                "epsilon",
                "type            turbulentMixingLengthDissipationRateInlet;\n        mixingLength    0.0025;\n        value           uniform 14.855;",
                "type            inletOutlet;\n        inletValue      uniform 14.855;\n        value           uniform 14.855;",
            ),
        ] {
            edit(
                &c.join("0").join(f),
                &[
                    (
                        r"inlet\s*\{[^}]*\}",
                        &format!("inlet\n    {{\n        {inlet}\n    }}"),
                    ),
                    (
                        r"outlet\s*\{[^}]*\}",
                        &format!("outlet\n    {{\n        {outlet}\n    }}"),
                    ),
                ],
            );
        }
    }
    let k = std::fs::read_to_string(b.join("0/k")).expect("k");
    assert!(k.contains("turbulentIntensityKineticEnergyInlet") && k.contains("inletOutlet"));
    run(&a, &b, "pimpleFoam");
    let w = compare_fields(&a, &b, "pitzDaily kEpsilon, turbulent inlets", FIELDS);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
    for f in ["k", "epsilon"] {
        let (x, y) = (
            entries(&a.join("0.0005").join(f)),
            entries(&b.join("0.0005").join(f)),
        );
        assert_eq!(x, y, "0.0005/{f}: boundaryField entries");
    }
}

/// pitzDaily with kOmegaSST: the test writes 0/omega from 0/epsilon (inlet omega =
/// epsilon/(Cmu k), omegaWallFunction on the walls), `div(phi,omega)` and `wallDist` (meshWave)
/// in fvSchemes and omega in fvSolution's solver patterns.
#[test]
fn pitzdaily_komegasst_equals_pimplefoam() {
    let base = scratch("carrier_turbulence_pitzdaily_sst");
    let [a, b] = two_copies(
        "incompressible/pimpleFoam/RAS/pitzDaily",
        &base,
        "1e-05",
        "0.0005",
        10,
    );
    let object = regex::Regex::new(r"object\s+epsilon;").expect("re");
    for c in [&a, &b] {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(r"RASModel\s+kEpsilon;", "RASModel        kOmegaSST;")],
        );
        edit(
            &c.join("system/fvSchemes"),
            &[
                (
                    r"div\(phi,epsilon\)\s+Gauss upwind;",
                    "div(phi,epsilon) Gauss upwind;\n    div(phi,omega) Gauss upwind;",
                ),
                (
                    r"\nsnGradSchemes",
                    "\nwallDist\n{\n    method meshWave;\n}\n\nsnGradSchemes",
                ),
            ],
        );
        edit(
            &c.join("system/fvSolution"),
            &[(r"\(U\|k\|epsilon\)", "(U|k|epsilon|omega)")],
        );
        let eps = std::fs::read_to_string(c.join("0/epsilon")).expect("epsilon");
        let omega = object
            .replace(&eps, "object      omega;")
            .replace("[0 2 -3 0 0 0 0]", "[0 0 -1 0 0 0 0]")
            .replace("epsilonWallFunction", "omegaWallFunction")
            .replace("14.855", "440.15");
        std::fs::write(c.join("0/omega"), omega).expect("omega");
    }
    let text = std::fs::read_to_string(b.join("system/fvSolution")).expect("fvSolution");
    assert!(text.contains("(U|k|epsilon|omega)Final"));
    run(&a, &b, "pimpleFoam");
    assert_eq!(written_times(&a).len(), 5);
    assert_eq!(written_times(&a), written_times(&b));
    let w = compare_fields(
        &a,
        &b,
        "pitzDaily kOmegaSST",
        &["U", "p", "phi", "k", "omega", "nut"],
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
    for f in ["k", "omega", "nut"] {
        let (x, y) = (
            entries(&a.join("0.0005").join(f)),
            entries(&b.join("0.0005").join(f)),
        );
        assert_eq!(x, y, "0.0005/{f}: boundaryField entries");
    }
}

/// pimpleFoam's RAS/TJunction (kEpsilon): uniformTotalPressure inlet (p0 a table of time),
/// pressureInletOutletVelocity, the two derived inlet conditions and inletOutlet outlets, calculated
/// nut on the open patches; 50 steps of 1 ms (its adjustable step fixed), with
/// `div(phi,U) Gauss linearUpwind grad(U)` in place of its `limitedLinearV 1`: on this case
/// limitedLinearV's ratio is decided by round-off where |U_N - U_P|^2 is tiny (the 1000x cap and
/// its signs), and OpenFOAM does not agree with itself there: its serial run and its 2-process
/// run (simple decomposition) differ by 2.6e-6 of U's maximum and 1.4e-4 of k's after 10 steps
/// (coarsefoam's serial run: 6e-7 of U's), while with linearUpwind the codes agree to 1e-13.
#[test]
fn tjunction_kepsilon_equals_pimplefoam() {
    let base = scratch("carrier_turbulence_tjunction");
    let [a, b] = two_copies(
        "incompressible/pimpleFoam/RAS/TJunction",
        &base,
        "0.001",
        "0.05",
        10,
    );
    for c in [&a, &b] {
        edit(
            &c.join("system/fvSchemes"),
            &[(
                r"div\(phi,U\)\s+Gauss limitedLinearV 1;",
                "div(phi,U) Gauss linearUpwind grad(U);",
            )],
        );
    }
    let p = std::fs::read_to_string(b.join("0/p")).expect("p");
    assert!(p.contains("uniformTotalPressure"));
    let schemes = std::fs::read_to_string(b.join("system/fvSchemes")).expect("fvSchemes");
    assert!(schemes.contains("div(phi,U) Gauss linearUpwind grad(U);"));
    run(&a, &b, "pimpleFoam");
    assert_eq!(written_times(&a).len(), 5);
    assert_eq!(written_times(&a), written_times(&b));
    let w = compare_fields(&a, &b, "TJunction kEpsilon", FIELDS);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
    // The inlet is written back with v1912's keywords (type, rho, psi, gamma; its p0 table is
    // laid out differently).
    let keywords = |f: &Path| -> Vec<String> {
        entries(f)
            .into_iter()
            .filter(|l| {
                let w = l.split_whitespace().next().unwrap_or("");
                ["type", "rho", "psi", "gamma"].contains(&w)
            })
            .collect()
    };
    let (x, y) = (keywords(&a.join("0.05/p")), keywords(&b.join("0.05/p")));
    assert_eq!(x, y, "0.05/p: boundaryField entries");
    assert!(
        x.iter().any(|l| l.contains("uniformTotalPressure")),
        "{x:?}"
    );
}

/// pitzDaily with realizableKE and the velocity-based nut wall functions: nutUWallFunction on
/// the upper wall, nutUSpaldingWallFunction on the lower one (epsilonWallFunction takes their
/// coefficients); 20 steps.
#[test]
fn pitzdaily_realizable_ke_nut_u_walls_equal_pimplefoam() {
    let base = scratch("carrier_turbulence_pitzdaily_rke");
    let [a, b] = two_copies(
        "incompressible/pimpleFoam/RAS/pitzDaily",
        &base,
        "1e-05",
        "0.0002",
        10,
    );
    for c in [&a, &b] {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(r"RASModel\s+kEpsilon;", "RASModel        realizableKE;")],
        );
        edit(
            &c.join("0/nut"),
            &[
                (
                    r"upperWall\s*\{[^}]*\}",
                    "upperWall\n    {\n        type            nutUWallFunction;\n        value           uniform 0;\n    }",
                ),
                (
                    r"lowerWall\s*\{[^}]*\}",
                    "lowerWall\n    {\n        type            nutUSpaldingWallFunction;\n        value           uniform 0;\n    }",
                ),
            ],
        );
    }
    let nut = std::fs::read_to_string(b.join("0/nut")).expect("nut");
    assert!(nut.contains("nutUWallFunction") && nut.contains("nutUSpaldingWallFunction"));
    run(&a, &b, "pimpleFoam");
    assert_eq!(written_times(&a), ["0.0001", "0.0002"]);
    assert_eq!(written_times(&a), written_times(&b));
    let w = compare_fields(&a, &b, "pitzDaily realizableKE, nutU walls", FIELDS);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
    // The wall functions' values are on the patches: compare them too.
    let wb = worst_patch(&a, &b, "0.0002", "nut", &["upperWall", "lowerWall"]);
    assert!(wb < 1e-8, "nut on the walls: {wb:.3e}");
    for f in ["k", "epsilon", "nut"] {
        let (x, y) = (
            entries(&a.join("0.0002").join(f)),
            entries(&b.join("0.0002").join(f)),
        );
        assert_eq!(x, y, "0.0002/{f}: boundaryField entries");
    }
}

/// pitzDaily with kOmega (Wilcox): omega from the test as for kOmegaSST, with
/// turbulentMixingLengthFrequencyInlet at the inlet (mixingLength 0.0025 m) and inletOutlet at
/// the outlet; 20 steps.
#[test]
fn pitzdaily_komega_frequency_inlet_equals_pimplefoam() {
    let base = scratch("carrier_turbulence_pitzdaily_komega");
    let [a, b] = two_copies(
        "incompressible/pimpleFoam/RAS/pitzDaily",
        &base,
        "1e-05",
        "0.0002",
        10,
    );
    let object = regex::Regex::new(r"object\s+epsilon;").expect("re");
    for c in [&a, &b] {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(r"RASModel\s+kEpsilon;", "RASModel        kOmega;")],
        );
        edit(
            &c.join("system/fvSchemes"),
            &[(
                r"div\(phi,epsilon\)\s+Gauss upwind;",
                "div(phi,epsilon) Gauss upwind;\n    div(phi,omega) Gauss upwind;",
            )],
        );
        edit(
            &c.join("system/fvSolution"),
            &[(r"\(U\|k\|epsilon\)", "(U|k|epsilon|omega)")],
        );
        let eps = std::fs::read_to_string(c.join("0/epsilon")).expect("epsilon");
        let omega = object
            .replace(&eps, "object      omega;")
            .replace("[0 2 -3 0 0 0 0]", "[0 0 -1 0 0 0 0]")
            .replace("epsilonWallFunction", "omegaWallFunction")
            .replace("14.855", "440.15");
        std::fs::write(c.join("0/omega"), omega).expect("omega");
        edit(
            &c.join("0/omega"),
            &[
                (
                    r"inlet\s*\{[^}]*\}",
                    "inlet\n    {\n        type            turbulentMixingLengthFrequencyInlet;\n        mixingLength    0.0025;\n        value           uniform 440.15;\n    }",
                ),
                (
                    r"outlet\s*\{[^}]*\}",
                    "outlet\n    {\n        type            inletOutlet;\n        inletValue      uniform 440.15;\n        value           uniform 440.15;\n    }",
                ),
            ],
        );
    }
    let omega = std::fs::read_to_string(b.join("0/omega")).expect("omega");
    assert!(omega.contains("turbulentMixingLengthFrequencyInlet"));
    run(&a, &b, "pimpleFoam");
    assert_eq!(written_times(&a), ["0.0001", "0.0002"]);
    assert_eq!(written_times(&a), written_times(&b));
    let w = compare_fields(
        &a,
        &b,
        "pitzDaily kOmega, frequency inlet",
        &["U", "p", "phi", "k", "omega", "nut"],
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
    let wi = worst_patch(&a, &b, "0.0002", "omega", &["inlet"]);
    assert!(wi < 1e-8, "omega on the inlet: {wi:.3e}");
    for f in ["k", "omega", "nut"] {
        let (x, y) = (
            entries(&a.join("0.0002").join(f)),
            entries(&b.join("0.0002").join(f)),
        );
        assert_eq!(x, y, "0.0002/{f}: boundaryField entries");
    }
}

#[test]
fn piso_cavity_kepsilon_equals_pisofoam() {
    let base = scratch("carrier_turbulence_cavity");
    let [a, b] = two_copies(
        "incompressible/pisoFoam/RAS/cavity",
        &base,
        "0.005",
        "0.25",
        10,
    );
    run(&a, &b, "pisoFoam");
    assert_eq!(written_times(&a).len(), 5);
    assert_eq!(written_times(&a), written_times(&b));
    let w = compare_fields(&a, &b, "pisoFoam cavity kEpsilon", FIELDS);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// The cavity with kOmegaSST (its tutorial has an omega file; the test adds `wallDist`): corner
/// cells with two wall faces, a moving wall, limitedLinear on k and omega.
#[test]
fn piso_cavity_komegasst_equals_pisofoam() {
    let base = scratch("carrier_turbulence_cavity_sst");
    let [a, b] = two_copies(
        "incompressible/pisoFoam/RAS/cavity",
        &base,
        "0.005",
        "0.25",
        10,
    );
    for c in [&a, &b] {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(r"RASModel\s+kEpsilon;", "RASModel        kOmegaSST;")],
        );
        edit(
            &c.join("system/fvSchemes"),
            &[(
                r"\nsnGradSchemes",
                "\nwallDist\n{\n    method meshWave;\n}\n\nsnGradSchemes",
            )],
        );
    }
    run(&a, &b, "pisoFoam");
    assert_eq!(written_times(&a), written_times(&b));
    let w = compare_fields(
        &a,
        &b,
        "pisoFoam cavity kOmegaSST",
        &["U", "p", "phi", "k", "omega", "nut"],
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// Runs coarsefoam on a meshed copy of the cavity with `change` applied; returns its stderr,
/// asserting that it failed and wrote no time directory.
fn refused(name: &str, change: &dyn Fn(&Path)) -> String {
    let base = scratch(&format!("carrier_turbulence_bad_{name}"));
    let c = base.join("case");
    copy_tree(&tutorials().join("incompressible/pisoFoam/RAS/cavity"), &c);
    carrier_common::gunzip_tree(&c);
    run_coarsefoam(&c, "mesh");
    change(&c);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coarsefoam"))
        .arg("run")
        .arg(&c)
        .output()
        .expect("coarsefoam runs");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "{name}: accepted\n{err}");
    assert!(
        written_times(&c).is_empty(),
        "{name}: wrote time directories"
    );
    err
}

#[test]
fn bad_turbulence_input_is_refused() {
    let e = refused("model", &|c| {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(r"RASModel\s+kEpsilon;", "RASModel kEpsilonX;")],
        )
    });
    assert!(
        e.contains("kEpsilonX") && e.contains("accepts: kEpsilon"),
        "{e}"
    );
    let e = refused("missing", &|c| {
        std::fs::remove_file(c.join("0/epsilon")).expect("rm epsilon")
    });
    assert!(e.contains("epsilon") && e.contains("field file"), "{e}");
    let e = refused("cmu", &|c| {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(
                r"printCoeffs\s+on;",
                "printCoeffs on; kEpsilonCoeffs { Cmu -0.09; }",
            )],
        )
    });
    assert!(e.contains("Cmu") && e.contains("positive"), "{e}");
    let e = refused("notwall", &|c| {
        edit(
            &c.join("constant/polyMesh/boundary"),
            &[(r"(movingWall\s*\{\s*type\s+)wall;", "${1}patch;")],
        )
    });
    assert!(
        e.contains("needs a wall patch") && e.contains("movingWall"),
        "{e}"
    );
    // LES: an unknown model, a v1912 model not solved, an unknown delta, kEqn without its k.
    let les = |model: &str, delta: &str| {
        let model = model.to_string();
        let delta = delta.to_string();
        move |c: &Path| {
            edit(
                &c.join("constant/turbulenceProperties"),
                &[(
                    r"simulationType\s+RAS;",
                    &format!(
                        "simulationType LES;\nLES {{ LESModel {model}; turbulence on; delta {delta}; }}"
                    ),
                )],
            )
        }
    };
    let e = refused("les_model", &les("kEqnX", "cubeRootVol"));
    assert!(
        e.contains("kEqnX") && e.contains("accepts: Smagorinsky, WALE, kEqn"),
        "{e}"
    );
    let e = refused("les_dynamic", &les("dynamicKEqn", "cubeRootVol"));
    assert!(
        e.contains("dynamicKEqn") && e.contains("does not solve yet"),
        "{e}"
    );
    // Deltas: one v1912 has and coarsefoam does not compute, one v1912 does not have (both list
    // the accepted names), vanDriest without its coefficients dictionary (v1912 requires it), a
    // geometric delta other than cubeRootVol, smooth without or with a bad maxDeltaRatio.
    let accepted = "coarsefoam accepts: cubeRootVol, smooth, vanDriest";
    let e = refused("les_delta", &les("Smagorinsky", "Prandtl"));
    assert!(
        e.contains("'Prandtl'") && e.contains("does not compute yet") && e.contains(accepted),
        "{e}"
    );
    let e = refused("les_delta_x", &les("Smagorinsky", "cubeRootVolX"));
    assert!(
        e.contains("'cubeRootVolX'") && e.contains("not a v1912 LES delta") && e.contains(accepted),
        "{e}"
    );
    let e = refused("les_vandriest", &les("Smagorinsky", "vanDriest"));
    assert!(e.contains("'vanDriestCoeffs'"), "{e}");
    let e = refused(
        "les_vandriest_geom",
        &les(
            "Smagorinsky",
            "vanDriest; vanDriestCoeffs { delta Prandtl; }",
        ),
    );
    assert!(
        e.contains("vanDriest's geometric delta 'Prandtl'")
            && e.contains("coarsefoam accepts: cubeRootVol"),
        "{e}"
    );
    let e = refused(
        "les_smooth",
        &les("Smagorinsky", "smooth; smoothCoeffs { delta cubeRootVol; }"),
    );
    assert!(e.contains("'maxDeltaRatio'"), "{e}");
    let e = refused(
        "les_smooth_ratio",
        &les(
            "Smagorinsky",
            "smooth; smoothCoeffs { delta cubeRootVol; maxDeltaRatio 0.5; }",
        ),
    );
    assert!(e.contains("maxDeltaRatio 0.5: must be at least 1"), "{e}");
    let e = refused("les_k", &|c| {
        les("kEqn", "cubeRootVol")(c);
        std::fs::remove_file(c.join("0/k")).expect("rm k");
    });
    assert!(e.contains("'k'") && e.contains("field file"), "{e}");
    // A wall function the model cannot evaluate: the cavity's nutkWallFunction walls with
    // Smagorinsky, which keeps no k.
    let e = refused("les_nutk", &les("Smagorinsky", "cubeRootVol"));
    assert!(
        e.contains("'nutkWallFunction' does not apply to nut")
            && e.contains(
                "accepted wall functions here: nutUWallFunction, nutUSpaldingWallFunction"
            ),
        "{e}"
    );
    // realizableKE's A0, kOmega without omega.
    let e = refused("rke_a0", &|c| {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(
                r"RASModel\s+kEpsilon;",
                "RASModel realizableKE; realizableKECoeffs { A0 -4; }",
            )],
        )
    });
    assert!(e.contains("A0") && e.contains("positive"), "{e}");
    let e = refused("komega_missing", &|c| {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(r"RASModel\s+kEpsilon;", "RASModel kOmega;")],
        );
        std::fs::remove_file(c.join("0/omega")).expect("rm omega");
    });
    assert!(e.contains("omega") && e.contains("field file"), "{e}");
    // The new patch conditions: Spalding's maxIter, the frequency inlet's length.
    let e = refused("spalding", &|c| {
        edit(
            &c.join("0/nut"),
            &[(
                r"(movingWall\s*\{\s*type\s+)nutkWallFunction;",
                "${1}nutUSpaldingWallFunction; maxIter 0;",
            )],
        )
    });
    assert!(e.contains("maxIter") && e.contains("movingWall"), "{e}");
    let e = refused("frequency", &|c| {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(r"RASModel\s+kEpsilon;", "RASModel kOmega;")],
        );
        edit(
            &c.join("0/omega"),
            &[(
                r"(movingWall\s*\{\s*type\s+)omegaWallFunction;",
                "${1}turbulentMixingLengthFrequencyInlet; mixingLength -1;",
            )],
        );
    });
    assert!(e.contains("mixingLength") && e.contains("positive"), "{e}");
    // The wall functions' own coefficients: a negative Cmu on nutkWallFunction, omega's beta1.
    let e = refused("nut_cmu", &|c| {
        edit(
            &c.join("0/nut"),
            &[(
                r"(movingWall\s*\{\s*type\s+nutkWallFunction;)",
                "${1} Cmu -0.09;",
            )],
        )
    });
    assert!(
        e.contains("0/nut:")
            && e.contains("movingWall")
            && e.contains("Cmu -0.09")
            && e.contains("must be positive"),
        "{e}"
    );
    let e = refused("omega_beta1", &|c| {
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(r"RASModel\s+kEpsilon;", "RASModel kOmega;")],
        );
        edit(
            &c.join("0/omega"),
            &[(
                r"(movingWall\s*\{\s*type\s+omegaWallFunction;)",
                "${1} beta1 0;",
            )],
        );
    });
    assert!(
        e.contains("0/omega:") && e.contains("beta1 0") && e.contains("must be positive"),
        "{e}"
    );
    let e = refused("total_pressure", &|c| {
        edit(
            &c.join("0/p"),
            &[(
                r"(movingWall\s*\{\s*type\s+)zeroGradient;",
                "${1}uniformTotalPressure;",
            )],
        )
    });
    assert!(e.contains("p0"), "{e}");
}

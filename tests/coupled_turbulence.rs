//! The phase-weighted turbulence models (v1912's phaseIncompressible form: alpha_c on the time
//! derivative, the sources and inside the diffusivities, alphaPhi_c convecting) against Debian's
//! MPPICFoam v1912 on two of its tutorials (copied at test time from openfoam-examples), both on
//! axis-aligned blockMesh meshes, with `turbulenceProperties.air` switched to RAS kEpsilon, RAS
//! kOmegaSST or LES kEqn (cubeRootVol) and k.air, epsilon.air / omega.air and nut.air written by the
//! test, every solver at tolerance 1e-12 relTol 0. coarsefoam runs in `--compat v1912`.
//!
//! * the column (1 x 1 x 40 cells, closed: wall functions on the top and bottom walls, symmetry on
//!   the sides), with the MPPIC correction models off as in tests/coupled_mppicfoam.rs: the air
//!   moves only through ddt(alpha_c);
//! * Goldschmidt (1 x 15 x 45 cells, a bed of 24 750 parcels fluidised through an
//!   `interstitialInletVelocity` bottom, walls on the two long sides), isotropy off as in
//!   tests/goldschmidt.rs: the air shears along the walls and through the bed, so production,
//!   the wall functions and the inlet/outlet patches of k, epsilon/omega and nut all act.
//!
//! U.air, p, alpha.air, k.air, epsilon.air / omega.air, nut.air and phi.air within 1e-8 of
//! MPPICFoam's relative to each field's largest value, and the parcels (the same parcels, positions
//! relative to the cloud's extent, velocities relative to the largest) within 1e-8, after 10 and
//! 100 steps (phi.air is round-off in both codes in the column's first steps, ~1e-17 m^3/s:
//! compared with an absolute floor).

mod common;

use std::path::Path;

use coarsefoam::compare::{compare_cloud, compare_field};

const HEADER: &str = "FoamFile\n{\n    version     2.0;\n    format      ascii;\n";

/// The two MPPICFoam tutorials the phase-weighted models are compared on.
#[derive(Clone, Copy)]
enum Tutorial {
    Column,
    Goldschmidt,
}

/// A turbulence field of the Goldschmidt or column case: `wall` on the wall patches, the rest as
/// the tutorial's patches need (`inlet`/`outlet` condition bodies for Goldschmidt's bottom/top).
fn scalar_field(
    tutorial: Tutorial,
    obj: &str,
    dims: &str,
    value: &str,
    wall: &str,
    (inlet, outlet): (&str, &str),
) -> String {
    let patch = |name: &str, body: &str| format!("    {name}\n    {{\n{body}    }}\n");
    let wall_body =
        format!("        type            {wall};\n        value           uniform {value};\n");
    let patches = match tutorial {
        Tutorial::Column => [
            patch("sides", "        type            symmetry;\n"),
            patch("top", &wall_body),
            patch("bottom", &wall_body),
        ]
        .concat(),
        Tutorial::Goldschmidt => [
            patch("frontAndBack", "        type            symmetry;\n"),
            patch("walls", &wall_body),
            patch("bottom", inlet),
            patch("top", outlet),
        ]
        .concat(),
    };
    format!(
        "{HEADER}    class       volScalarField;\n    object      {obj};\n}}\n\ndimensions      \
         {dims};\n\ninternalField   uniform {value};\n\nboundaryField\n{{\n{patches}}}\n"
    )
}

/// The second field of `model` (kEqn, LES, has none: its solver pattern names k twice).
fn second_field(model: &str) -> &'static str {
    match model {
        "kOmegaSST" => "omega",
        "kEqn" => "k",
        _ => "epsilon",
    }
}

/// The tutorial with `model` (RAS kEpsilon or kOmegaSST, LES kEqn) for the air, `steps` steps of
/// 2e-4 s, written twice.
fn prepare(tutorial: Tutorial, dir: &Path, steps: usize, model: &str) {
    let second = second_field(model);
    let end = format!("{}", 2e-4 * steps as f64);
    let ctl = format!(
        "s/^endTime .*/endTime {end};/; s/^writeControl .*/writeControl timeStep;/; \
         s/^writeInterval .*/writeInterval {};/; s/^writePrecision .*/writePrecision 17;/",
        steps / 2
    );
    let second_div = if second == "k" {
        String::new()
    } else {
        format!(r"\n\1div(alphaPhi.air,{second}.air) Gauss upwind;")
    };
    let schemes_sed = format!(
        r"s/^( *)div\(alphaPhi.air,U.air\)(.*)$/&\n\1div(alphaPhi.air,k.air) Gauss limitedLinear 1;{second_div}/; s/^snGradSchemes/wallDist\n{{\n    method meshWave;\n}}\n\n&/"
    );
    let solvers_sed = format!(
        r#"s/^( *)kinematicCloud:alpha$/\1"(k|{second}).air.*"\n\1{{\n\1    solver smoothSolver;\n\1    smoother symGaussSeidel;\n\1    tolerance 1e-12;\n\1    relTol 0;\n\1}}\n&/"#
    );
    let (rel, cloud_sed) = match tutorial {
        Tutorial::Column => (
            "lagrangian/MPPICFoam/column",
            r"s|//gravity;|gravity;|; s/^( *)(packing|damping|isotropy)Model .*/\1\2Model none;/",
        ),
        Tutorial::Goldschmidt => (
            "lagrangian/MPPICFoam/Goldschmidt",
            r"s/^( *)isotropyModel .*/\1isotropyModel none;/",
        ),
    };
    common::tutorial_case(
        rel,
        dir,
        &[
            ("constant/kinematicCloudProperties", cloud_sed),
            (
                "system/fvSolution",
                r"s/^([[:space:]]*)tolerance[[:space:]]+[^;]+;/\1tolerance 1e-12;/; s/^([[:space:]]*)relTol[[:space:]]+[^;]+;/\1relTol 0;/",
            ),
            ("system/controlDict", &ctl),
            ("system/fvSchemes", schemes_sed.as_str()),
            ("system/fvSolution", solvers_sed.as_str()),
        ],
    );
    let selection = if model == "kEqn" {
        "simulationType LES;\n\nLES\n{\n    LESModel        kEqn;\n    turbulence      on;\n    \
         printCoeffs     on;\n    delta           cubeRootVol;\n}\n"
            .to_string()
    } else {
        format!(
            "simulationType RAS;\n\nRAS\n{{\n    RASModel        {model};\n    turbulence      on;\n    \
             printCoeffs     on;\n}}\n"
        )
    };
    std::fs::write(
        dir.join("constant/turbulenceProperties.air"),
        format!(
            "{HEADER}    class       dictionary;\n    object      turbulenceProperties.air;\n}}\n\n\
             {selection}"
        ),
    )
    .expect("turbulenceProperties.air");
    write_fields(tutorial, dir, model);
    let s = std::fs::read_to_string(dir.join("system/fvSchemes")).expect("fvSchemes");
    assert!(
        (second == "k" || s.contains(&format!("div(alphaPhi.air,{second}.air) Gauss upwind;")))
            && s.contains("method meshWave;"),
        "{s}"
    );
    let s = std::fs::read_to_string(dir.join("system/fvSolution")).expect("fvSolution");
    assert!(s.contains(&format!("\"(k|{second}).air.*\"")), "{s}");
}

/// k.air, the second field of `model` and nut.air in `0/`. Goldschmidt's inlet gets k and
/// epsilon/omega of 5 % intensity and a 1.5 mm mixing length at the superficial 1.875 m/s
/// (fixedValue), its outlet inletOutlet with the same inflow value; the interior starts there.
fn write_fields(tutorial: Tutorial, dir: &Path, model: &str) {
    let (k, second_value) = match (tutorial, model) {
        (Tutorial::Column, "kOmegaSST") => ("1e-4", "1.1"),
        (Tutorial::Column, _) => ("1e-4", "1e-5"),
        (Tutorial::Goldschmidt, "kOmegaSST") => ("0.0132", "140"),
        (Tutorial::Goldschmidt, _) => ("0.0132", "0.166"),
    };
    let second = second_field(model);
    let (dims, wall) = match second {
        "omega" => ("[0 0 -1 0 0 0 0]", "omegaWallFunction"),
        _ => ("[0 2 -3 0 0 0 0]", "epsilonWallFunction"),
    };
    let fixed = |v: &str| {
        format!("        type            fixedValue;\n        value           uniform {v};\n")
    };
    let inlet_outlet = |v: &str| {
        format!(
            "        type            inletOutlet;\n        phi             phi.air;\n        \
             inletValue      uniform {v};\n        value           uniform {v};\n"
        )
    };
    let calculated = "        type            calculated;\n        value           uniform 0;\n";
    // LES takes nut's wall value as it comes (zeroGradient); RAS a wall function.
    let nut_wall = if model == "kEqn" {
        "zeroGradient"
    } else {
        "nutkWallFunction"
    };
    let second_obj = format!("{second}.air");
    let mut fields = vec![
        (
            "k.air".to_string(),
            "[0 2 -2 0 0 0 0]",
            k,
            "kqRWallFunction",
            (fixed(k), inlet_outlet(k)),
        ),
        (
            "nut.air".to_string(),
            "[0 2 -1 0 0 0 0]",
            "0",
            nut_wall,
            (calculated.to_string(), calculated.to_string()),
        ),
    ];
    if second != "k" {
        fields.push((
            second_obj,
            dims,
            second_value,
            wall,
            (fixed(second_value), inlet_outlet(second_value)),
        ));
    }
    for (obj, dims, value, wall, (inlet, outlet)) in &fields {
        let text = scalar_field(tutorial, obj, dims, value, wall, (inlet, outlet));
        std::fs::write(dir.join("0").join(obj), text).expect("field");
    }
}

#[test]
fn column_kepsilon_ten_steps_equals_mppicfoam() {
    compare(Tutorial::Column, "kEpsilon", 10);
}

#[test]
fn column_kepsilon_hundred_steps_equals_mppicfoam() {
    compare(Tutorial::Column, "kEpsilon", 100);
}

/// The phase-weighted kOmegaSST (meshWave wall distance, omegaWallFunction) on the column.
#[test]
fn column_komegasst_ten_steps_equals_mppicfoam() {
    compare(Tutorial::Column, "kOmegaSST", 10);
}

#[test]
fn column_komegasst_hundred_steps_equals_mppicfoam() {
    compare(Tutorial::Column, "kOmegaSST", 100);
}

/// The phase-weighted LES kEqn (cubeRootVol) on the column.
#[test]
fn column_les_keqn_ten_steps_equals_mppicfoam() {
    compare(Tutorial::Column, "kEqn", 10);
}

#[test]
fn column_les_keqn_hundred_steps_equals_mppicfoam() {
    compare(Tutorial::Column, "kEqn", 100);
}

#[test]
fn goldschmidt_kepsilon_ten_steps_equals_mppicfoam() {
    compare(Tutorial::Goldschmidt, "kEpsilon", 10);
}

#[test]
fn goldschmidt_komegasst_ten_steps_equals_mppicfoam() {
    compare(Tutorial::Goldschmidt, "kOmegaSST", 10);
}

#[test]
fn goldschmidt_les_keqn_ten_steps_equals_mppicfoam() {
    compare(Tutorial::Goldschmidt, "kEqn", 10);
}

/// Runs both codes on `tutorial` with `model` for `steps` steps and compares the fields and the
/// parcels at the two written times.
fn compare(tutorial: Tutorial, model: &str, steps: usize) {
    let second = format!("{}.air", second_field(model));
    let name = match tutorial {
        Tutorial::Column => "column",
        Tutorial::Goldschmidt => "goldschmidt",
    };
    let base = common::scratch(&format!("coupled_turbulence_{name}_{model}_{steps}"));
    let (of, cf) = (base.join("openfoam"), base.join("coarsefoam"));
    prepare(tutorial, &of, steps, model);
    common::copy_tree(&of, &cf);
    common::foam_run_ok(&of, "MPPICFoam > log.MPPICFoam 2>&1");
    let log_cf = common::coarsefoam_ok(&["run", "--compat", "v1912"], &cf);
    let log_of = std::fs::read_to_string(of.join("log.MPPICFoam")).expect("MPPICFoam log");
    // Both solved the turbulence equations every step.
    let solves = |log: &str| log.matches(&format!("Solving for {second}")).count();
    assert_eq!(solves(&log_of), steps);
    assert_eq!(solves(&log_cf), steps);
    let times = [2e-4 * (steps / 2) as f64, 2e-4 * steps as f64].map(|t| format!("{t}"));
    for time in &times {
        let mut fields = vec!["U.air", "p", "alpha.air", "k.air", "nut.air", "phi.air"];
        if second != "k.air" {
            fields.push(&second);
        }
        for field in fields {
            let d = compare_field(&of, &cf, time, field).expect("fields compare");
            let rel = d.max_internal_rel.max(d.max_boundary_rel);
            println!(
                "{name} {model} t={time} {field}: {rel:.3e} (scale {:.3e})",
                d.scale
            );
            let floor = if field == "phi.air" { 1e-18 } else { 0.0 };
            assert!(
                rel <= 1e-8 || rel * d.scale <= floor,
                "{time} {field}: relative difference {rel:.3e} (scale {:.3e})",
                d.scale
            );
        }
        let c = compare_cloud(&of, &cf, "kinematicCloud", time).expect("clouds compare");
        let [x, y, z] = c.max_axis_rel;
        println!(
            "{name} {model} t={time} parcels {} / {}: dx {:.3e}, dU {:.3e}; by axis dx \
             ({:.3e} {:.3e} {:.3e}) dU ({:.3e} {:.3e} {:.3e})",
            c.n_a, c.n_b, c.max_dx_rel, c.max_du_rel, x.0, y.0, z.0, x.1, y.1, z.1
        );
        assert!(c.n_a > 0, "{time}: no parcels");
        assert_eq!(
            (c.matched, c.n_b),
            (c.n_a, c.n_a),
            "{time}: the same parcels"
        );
        // Goldschmidt is one cell deep in x between two symmetry planes: the parcels' x velocity
        // is round-off amplified by the packing model in both codes (1e-24 m/s at the start,
        // 1e-5 m/s after 10 steps, laminar as well, with its sign differing between the codes),
        // so only y and z are compared there.
        let axes: &[usize] = match tutorial {
            Tutorial::Column => &[0, 1, 2],
            Tutorial::Goldschmidt => &[1, 2],
        };
        for &k in axes {
            let (dx, du) = c.max_axis_rel[k];
            assert!(
                dx <= 1e-8 && du <= 1e-8,
                "{time}: parcels, axis {k}: dx {dx:.3e} dU {du:.3e}"
            );
        }
    }
}

/// The column prepared for `model`, changed by `change`, run by coarsefoam: it must fail before a
/// time directory is written and leave `0/` as it was; returns its error output.
fn refused(name: &str, model: &str, change: &dyn Fn(&Path)) -> String {
    let dir = common::scratch(&format!("coupled_turbulence_bad_{name}")).join("case");
    prepare(Tutorial::Column, &dir, 2, model);
    change(&dir);
    let listing = |d: &Path| {
        let mut v: Vec<_> = std::fs::read_dir(d)
            .expect("read_dir")
            .map(|e| e.expect("entry").file_name())
            .collect();
        v.sort();
        v
    };
    let (top, zero) = (listing(&dir), listing(&dir.join("0")));
    let out = common::coarsefoam(&["run", "--compat", "v1912"], &dir);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "{name}: accepted\n{err}");
    assert_eq!(listing(&dir), top, "{name}: wrote into the case");
    assert_eq!(listing(&dir.join("0")), zero, "{name}: wrote into 0/");
    err
}

/// Replaces the first match of `re` in `file` (relative to `dir`) by `to`.
fn replace(dir: &Path, file: &str, re: &str, to: &str) {
    let path = dir.join(file);
    let s = std::fs::read_to_string(&path).expect("read");
    let r = regex::Regex::new(re).expect("regex");
    assert!(r.is_match(&s), "{file}: no match for {re}");
    std::fs::write(&path, r.replace(&s, to).as_ref()).expect("write");
}

/// The phase's (`.air`) turbulence input refused as the single-phase one is
/// (tests/carrier_turbulence.rs): an unknown model or delta with the accepted names, a missing
/// field file named, a wall function on a patch that is not a wall, a negative Cmu (the model's
/// and a wall function's).
#[test]
fn bad_phase_turbulence_input_is_refused() {
    let props = "constant/turbulenceProperties.air";
    let e = refused("model", "kEpsilon", &|c| {
        replace(c, props, r"RASModel\s+kEpsilon;", "RASModel kEpsilonX;")
    });
    assert!(
        e.contains("turbulenceProperties.air:")
            && e.contains("RASModel 'kEpsilonX'")
            && e.contains("accepts: kEpsilon, kOmega, kOmegaSST, realizableKE"),
        "{e}"
    );
    let e = refused("les_model", "kEqn", &|c| {
        replace(c, props, r"LESModel\s+kEqn;", "LESModel kEqnX;")
    });
    assert!(
        e.contains("LESModel 'kEqnX'") && e.contains("accepts: Smagorinsky, WALE, kEqn"),
        "{e}"
    );
    let e = refused("delta", "kEqn", &|c| {
        replace(c, props, r"delta\s+cubeRootVol;", "delta cubeRoot;")
    });
    assert!(
        e.contains("turbulenceProperties.air:")
            && e.contains("cubeRoot")
            && e.contains("accepts: cubeRootVol"),
        "{e}"
    );
    for (model, file) in [
        ("kEpsilon", "epsilon.air"),
        ("kOmegaSST", "omega.air"),
        ("kEqn", "k.air"),
    ] {
        let e = refused(&format!("missing_{model}"), model, &|c| {
            std::fs::remove_file(c.join("0").join(file)).expect("rm")
        });
        assert!(
            e.contains(&format!("0/{file}"))
                && e.contains(&format!("{model} needs the field file '{file}'")),
            "{e}"
        );
    }
    // The column's sides are a symmetry patch.
    let e = refused("not_wall", "kEpsilon", &|c| {
        replace(
            c,
            "0/epsilon.air",
            r"(sides\s*\{\s*type\s+)symmetry;",
            "${1}epsilonWallFunction; value uniform 1e-5;",
        )
    });
    assert!(
        e.contains("0/epsilon.air:")
            && e.contains("patch 'sides'")
            && e.contains("'epsilonWallFunction' needs a wall patch"),
        "{e}"
    );
    let e = refused("cmu", "kEpsilon", &|c| {
        replace(
            c,
            props,
            r"printCoeffs\s+on;",
            "printCoeffs on; kEpsilonCoeffs { Cmu -0.09; }",
        )
    });
    assert!(
        e.contains("turbulenceProperties.air:") && e.contains("Cmu -0.09: must be positive"),
        "{e}"
    );
    let e = refused("nut_cmu", "kEpsilon", &|c| {
        replace(
            c,
            "0/nut.air",
            r"(top\s*\{\s*type\s+nutkWallFunction;)",
            "${1} Cmu -0.09;",
        )
    });
    assert!(
        e.contains("0/nut.air:")
            && e.contains("patch 'top'")
            && e.contains("Cmu -0.09: must be positive"),
        "{e}"
    );
}

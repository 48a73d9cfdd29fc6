//! The phase-weighted kEpsilon (v1912's phaseIncompressible form: alpha_c on the time derivative,
//! the sources and inside the diffusivities, alphaPhi_c convecting) against Debian's MPPICFoam
//! v1912 on its column tutorial (copied at test time from openfoam-examples) with
//! `turbulenceProperties.air` switched to RAS kEpsilon and k.air, epsilon.air, nut.air written by
//! the test (wall functions on the top and bottom walls, symmetry on the sides), the MPPIC
//! correction models off as in tests/coupled_mppicfoam.rs, every solver at tolerance 1e-12
//! relTol 0. coarsefoam runs in `--compat v1912`. U.air, p, alpha.air, k.air, epsilon.air and
//! nut.air within 1e-8 of MPPICFoam's relative to each field's largest value after 10 and 100 steps
//! (phi.air is round-off in both codes here, ~1e-17 m^3/s: compared with an absolute floor).

mod common;

use std::path::Path;

use coarsefoam::compare::compare_field;

const HEADER: &str = "FoamFile\n{\n    version     2.0;\n    format      ascii;\n";

fn scalar_field(obj: &str, dims: &str, value: &str, wall: &str) -> String {
    let wall_patch = |name: &str| {
        format!(
            "    {name}\n    {{\n        type            {wall};\n        value           uniform \
             {value};\n    }}\n"
        )
    };
    format!(
        "{HEADER}    class       volScalarField;\n    object      {obj};\n}}\n\ndimensions      \
         {dims};\n\ninternalField   uniform {value};\n\nboundaryField\n{{\n    sides\n    {{\n        \
         type            symmetry;\n    }}\n{}{}}}\n",
        wall_patch("top"),
        wall_patch("bottom")
    )
}

/// The column tutorial with RAS `model` (kEpsilon or kOmegaSST) for the air, `steps` steps of
/// 2e-4 s, written twice.
fn column_ras(dir: &Path, steps: usize, model: &str) {
    // kEqn (LES) has no second field: its solver pattern names k twice.
    let (second, dims, value, wall) = match model {
        "kOmegaSST" => ("omega", "[0 0 -1 0 0 0 0]", "1.1", "omegaWallFunction"),
        "kEqn" => ("k", "[0 2 -2 0 0 0 0]", "1e-4", "kqRWallFunction"),
        _ => ("epsilon", "[0 2 -3 0 0 0 0]", "1e-5", "epsilonWallFunction"),
    };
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
    common::tutorial_case(
        "lagrangian/MPPICFoam/column",
        dir,
        &[
            (
                "constant/kinematicCloudProperties",
                r"s|//gravity;|gravity;|; s/^( *)(packing|damping|isotropy)Model .*/\1\2Model none;/",
            ),
            (
                "system/fvSolution",
                r"s/^([[:space:]]*)tolerance[[:space:]]+[^;]+;/\1tolerance 1e-12;/; s/^([[:space:]]*)relTol[[:space:]]+[^;]+;/\1relTol 0;/",
            ),
            ("system/controlDict", &ctl),
            ("system/fvSchemes", schemes_sed.as_str()),
            ("system/fvSolution", solvers_sed.as_str()),
        ],
    );
    let c = dir.join("constant");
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
        c.join("turbulenceProperties.air"),
        format!(
            "{HEADER}    class       dictionary;\n    object      turbulenceProperties.air;\n}}\n\n\
             {selection}"
        ),
    )
    .expect("turbulenceProperties.air");
    let z = dir.join("0");
    let second_obj = format!("{second}.air");
    // LES takes nut's wall value as it comes (zeroGradient); RAS a wall function.
    let nut_wall = if model == "kEqn" {
        "zeroGradient"
    } else {
        "nutkWallFunction"
    };
    for (obj, dims, value, wall) in [
        ("k.air", "[0 2 -2 0 0 0 0]", "1e-4", "kqRWallFunction"),
        (second_obj.as_str(), dims, value, wall),
        ("nut.air", "[0 2 -1 0 0 0 0]", "0", nut_wall),
    ] {
        std::fs::write(z.join(obj), scalar_field(obj, dims, value, wall)).expect("field");
    }
    let s = std::fs::read_to_string(dir.join("system/fvSchemes")).expect("fvSchemes");
    assert!(
        (second == "k" || s.contains(&format!("div(alphaPhi.air,{second}.air) Gauss upwind;")))
            && s.contains("method meshWave;"),
        "{s}"
    );
    let s = std::fs::read_to_string(dir.join("system/fvSolution")).expect("fvSolution");
    assert!(s.contains(&format!("\"(k|{second}).air.*\"")), "{s}");
}

#[test]
fn column_kepsilon_ten_steps_equals_mppicfoam() {
    compare_column("coupled_turbulence_column", 10, &["0.001", "0.002"]);
}

#[test]
fn column_kepsilon_hundred_steps_equals_mppicfoam() {
    compare_column("coupled_turbulence_column_100", 100, &["0.01", "0.02"]);
}

/// The phase-weighted kOmegaSST (meshWave wall distance, omegaWallFunction) on the column.
#[test]
fn column_komegasst_ten_steps_equals_mppicfoam() {
    compare_column_model(
        "coupled_turbulence_column_sst",
        "kOmegaSST",
        10,
        &["0.001", "0.002"],
    );
}

/// The phase-weighted LES kEqn (cubeRootVol) on the column.
#[test]
fn column_les_keqn_ten_steps_equals_mppicfoam() {
    compare_column_model(
        "coupled_turbulence_column_keqn",
        "kEqn",
        10,
        &["0.001", "0.002"],
    );
}

/// Runs both codes on the column for `steps` steps and compares the fields at `times`.
fn compare_column(name: &str, steps: usize, times: &[&str]) {
    compare_column_model(name, "kEpsilon", steps, times);
}

/// The same with RAS `model`.
fn compare_column_model(name: &str, model: &str, steps: usize, times: &[&str]) {
    let second = match model {
        "kOmegaSST" => "omega.air",
        "kEqn" => "k.air",
        _ => "epsilon.air",
    };
    let base = common::scratch(name);
    let (of, cf) = (base.join("openfoam"), base.join("coarsefoam"));
    column_ras(&of, steps, model);
    common::copy_tree(&of, &cf);
    common::foam_run_ok(&of, "MPPICFoam > log.MPPICFoam 2>&1");
    let log_cf = common::coarsefoam_ok(&["run", "--compat", "v1912"], &cf);
    let log_of = std::fs::read_to_string(of.join("log.MPPICFoam")).expect("MPPICFoam log");
    // Both solved the turbulence equations every step.
    let solves = |log: &str| log.matches(&format!("Solving for {second}")).count();
    assert_eq!(solves(&log_of), steps);
    assert_eq!(solves(&log_cf), steps);
    for &time in times {
        for name in [
            "U.air",
            "p",
            "alpha.air",
            "k.air",
            second,
            "nut.air",
            "phi.air",
        ] {
            let d = compare_field(&of, &cf, time, name).expect("fields compare");
            let rel = d.max_internal_rel.max(d.max_boundary_rel);
            println!(
                "column {model} t={time} {name}: {rel:.3e} (scale {:.3e})",
                d.scale
            );
            let floor = if name == "phi.air" { 1e-18 } else { 0.0 };
            assert!(
                rel <= 1e-8 || rel * d.scale <= floor,
                "{time} {name}: relative difference {rel:.3e} (scale {:.3e})",
                d.scale
            );
        }
    }
}

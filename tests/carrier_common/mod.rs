//! Helpers of the carrier-phase comparisons with OpenFOAM: copy and edit cases, run both codes,
//! compare the written fields.
#![allow(dead_code)]

use std::path::Path;
use std::process::Command;

use coarsefoam::foam::{self, Item, List};

#[path = "../common/mod.rs"]
mod common;
pub use common::*;

/// Un-gzips every `.gz` file under `dir` so that both codes and the edits below see plain text.
pub fn gunzip_tree(dir: &Path) {
    for e in std::fs::read_dir(dir).expect("read_dir") {
        let p = e.expect("entry").path();
        if p.is_dir() {
            gunzip_tree(&p);
        } else if p.extension().is_some_and(|x| x == "gz") {
            let mut text = String::new();
            let f = std::fs::File::open(&p).expect("open");
            std::io::Read::read_to_string(&mut flate2::read::GzDecoder::new(f), &mut text)
                .expect("gunzip");
            std::fs::write(p.with_extension(""), text).expect("write");
            std::fs::remove_file(&p).expect("rm");
        }
    }
}

pub fn edit(path: &Path, pairs: &[(&str, &str)]) {
    let mut s = std::fs::read_to_string(path).expect("read");
    for (re, to) in pairs {
        s = regex::Regex::new(re)
            .expect("regex")
            .replace_all(&s, *to)
            .into_owned();
    }
    std::fs::write(path, s).expect("write");
}

/// Copies `src` to `dst` as plain text, with 16 digits in the written files (so a comparison sees the
/// solution, not the write precision) and, if `tight`, every solver at tolerance 1e-12, relTol 0.
pub fn prepare(src: &Path, dst: &Path, tight: bool) {
    copy_tree(src, dst);
    gunzip_tree(dst);
    edit(
        &dst.join("system/controlDict"),
        &[(r"writePrecision\s+[^;]+;", "writePrecision 16;")],
    );
    if tight {
        edit(
            &dst.join("system/fvSolution"),
            &[
                (r"tolerance\s+[^;]+;", "tolerance 1e-12;"),
                (r"relTol\s+[^;]+;", "relTol 0;"),
            ],
        );
    }
}

/// Runs OpenFOAM's blockMesh and `solver` in `a`, coarsefoam's mesh and run in `b`.
pub fn run_both(a: &Path, b: &Path, solver: &str) {
    foam_run_ok(a, "blockMesh");
    foam_run_ok(a, solver);
    run_coarsefoam(b, "mesh");
    run_coarsefoam(b, "run");
}

/// Runs `coarsefoam <sub> <case>` and asserts success.
pub fn run_coarsefoam(case: &Path, sub: &str) {
    let out = Command::new(env!("CARGO_BIN_EXE_coarsefoam"))
        .arg(sub)
        .arg(case)
        .output()
        .expect("coarsefoam runs");
    assert!(
        out.status.success(),
        "coarsefoam {sub} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The numbers of a field's internalField (cell or internal-face values), flattened.
pub fn numbers(path: &Path) -> Vec<f64> {
    let f = foam::read_file(path).unwrap_or_else(|e| panic!("{e}"));
    match f.body.stream("internalField").expect("internalField") {
        [Item::Word(_), .., Item::List(l)] => match l {
            List::Scalars(_) | List::Labels(_) => l.to_scalars().expect("scalars"),
            _ => l.to_tuples(3).expect("vectors"),
        },
        other => panic!(
            "{}: expected a nonuniform field, found {other:?}",
            path.display()
        ),
    }
}

/// The worst difference of field `name` at time `t`, relative to the field's maximum in OpenFOAM.
pub fn worst(a: &Path, b: &Path, t: &str, name: &str) -> f64 {
    let x = numbers(&a.join(t).join(name));
    let y = numbers(&b.join(t).join(name));
    assert_eq!(x.len(), y.len(), "{t}/{name}: sizes differ");
    let max = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let d = x
        .iter()
        .zip(&y)
        .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
    d / max.max(f64::MIN_POSITIVE)
}

pub fn written_times(case: &Path) -> Vec<String> {
    let mut v: Vec<(f64, String)> = std::fs::read_dir(case)
        .expect("read_dir")
        .filter_map(|e| {
            let n = e.ok()?.file_name().to_string_lossy().into_owned();
            let t: f64 = n.parse().ok()?;
            (t > 0.0).then_some((t, n))
        })
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v.into_iter().map(|(_, n)| n).collect()
}

/// Compares U, p and phi at every time `a` wrote (there must be `n_times`), printing the worst
/// relative difference of each; returns the worst over all.
pub fn compare(a: &Path, b: &Path, label: &str, n_times: usize) -> f64 {
    let times = written_times(a);
    assert_eq!(times.len(), n_times, "written times of {}", a.display());
    assert_eq!(times, written_times(b), "the same time directories");
    compare_fields(a, b, label, &["U", "p", "phi"])
}

/// The worst relative difference of `fields` over every time `a` wrote, printing a row per time.
pub fn compare_fields(a: &Path, b: &Path, label: &str, fields: &[&str]) -> f64 {
    let mut all = 0.0f64;
    for t in &written_times(a) {
        let row: Vec<String> = fields
            .iter()
            .map(|f| {
                let w = worst(a, b, t, f);
                all = all.max(w);
                format!("{f} {w:.3e}")
            })
            .collect();
        println!("{label} t={t}: {}", row.join(", "));
    }
    all
}

pub const HEADER: &str = "FoamFile\n{\n    version     2.0;\n    format      ascii;\n";

/// An OpenFOAM file of `class` and `object` with `body`.
pub fn foam_file(class: &str, object: &str, body: &str) -> String {
    format!("{HEADER}    class       {class};\n    object      {object};\n}}\n\n{body}\n")
}

/// The skewed channel as a DPMFoam case in `dst`.
pub fn dpm_case(dst: &Path) {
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

/// Copies a finished run `from` to `to` without the times after 0.2, set to start from there.
pub fn restart_copy(from: &Path, to: &Path) {
    copy_tree(from, to);
    for t in ["0.3", "0.4", "0.5"] {
        std::fs::remove_dir_all(to.join(t)).expect("remove a later time");
    }
    edit(
        &to.join("system/controlDict"),
        &[(r"startFrom\s+startTime;", "startFrom       latestTime;")],
    );
}

/// The worst difference of `field`'s values on `patches` at time `t`, relative to OpenFOAM's
/// largest there.
pub fn worst_patch(a: &Path, b: &Path, t: &str, field: &str, patches: &[&str]) -> f64 {
    let values = |c: &Path| -> Vec<f64> {
        let f = coarsefoam::foam::read_file(&c.join(t).join(field)).expect("field");
        let bf = f.body.dict("boundaryField").expect("boundaryField");
        patches
            .iter()
            .flat_map(|p| {
                let d = bf.dict(p).expect("patch");
                match d.stream("value").expect("value") {
                    [
                        coarsefoam::foam::Item::Word(_),
                        ..,
                        coarsefoam::foam::Item::List(l),
                    ] => l.to_scalars().expect("scalars"),
                    [coarsefoam::foam::Item::Word(u), x] if u == "uniform" => {
                        vec![x.as_f64().expect("a number")]
                    }
                    other => panic!("{p}: {other:?}"),
                }
            })
            .collect()
    };
    let (x, y) = (values(a), values(b));
    assert_eq!(x.len(), y.len());
    let max = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(max > 0.0, "{field} is zero on {patches:?}");
    x.iter()
        .zip(&y)
        .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()))
        / max
}

/// MPPICFoam's column tutorial in `dir` for 20 steps (0.004 s) written every 10 at 17 digits, its
/// solvers at tolerance 1e-12, relTol 0, meshed by OpenFOAM's blockMesh.
pub fn column_case(dir: &Path) {
    tutorial_case(
        "lagrangian/MPPICFoam/column",
        dir,
        &[
            (
                "system/fvSolution",
                r"s/^([[:space:]]*)tolerance[[:space:]]+[^;]+;/\1tolerance 1e-12;/; s/^([[:space:]]*)relTol[[:space:]]+[^;]+;/\1relTol 0;/",
            ),
            (
                "system/controlDict",
                "s/^endTime .*/endTime 0.004;/; s/^writeControl .*/writeControl timeStep;/; \
                 s/^writeInterval .*/writeInterval 10;/; s/^writePrecision .*/writePrecision 17;/",
            ),
        ],
    );
}

/// A pimpleFoam tutorial (`src`, the RAS pitzDaily) copied to `dst` as [`prepare`] does (tight),
/// for 10 fixed steps of 1e-5 s written every 5, its own `functions` removed.
pub fn pitz_daily_short(src: &Path, dst: &Path) {
    prepare(src, dst, true);
    edit(
        &dst.join("system/controlDict"),
        &[
            (r"endTime\s+[^;]+;", "endTime 1e-4;"),
            (r"writeControl\s+[^;]+;", "writeControl timeStep;"),
            (r"writeInterval\s+[^;]+;", "writeInterval 5;"),
            (r"adjustTimeStep\s+[^;]+;", "adjustTimeStep no;"),
            (r"deltaT\s+[^;]+;", "deltaT 1e-5;"),
            (r"\nfunctions\s*\{[\s\S]*", "\n"),
        ],
    );
}

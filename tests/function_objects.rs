//! controlDict's function objects: `fieldAverage` run by coarsefoam equal to Debian's OpenFOAM
//! v1912 (the averaged fields at every time either code writes, the time directories themselves,
//! the state a restart reads), its restarts, the types coarsefoam does not run named in the log,
//! and bad dictionaries refused. probes, surfaceFieldValue, fieldMinMax: function_objects_sampling.rs.

mod carrier_common;

use std::path::{Path, PathBuf};

use carrier_common::{
    edit, foam_run_ok, prepare, run_coarsefoam, scratch, tutorials, written_times,
};
use coarsefoam::foam::{self, Item, List};

/// The cavity for 20 steps of 0.005 s, written every 5 steps, with `functions` appended to its
/// controlDict: `(openfoam, coarsefoam)` copies, meshed.
fn cavity(name: &str, functions: &str) -> (PathBuf, PathBuf) {
    let src = tutorials().join("incompressible/icoFoam/cavity/cavity");
    let base = scratch(name);
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for d in [&a, &b] {
        prepare(&src, d, true);
        edit(
            &d.join("system/controlDict"),
            &[
                (r"endTime\s+[^;]+;", "endTime 0.1;"),
                (r"writeInterval\s+[^;]+;", "writeInterval 5;"),
            ],
        );
        let mut c = std::fs::read_to_string(d.join("system/controlDict")).expect("read");
        c.push_str(functions);
        std::fs::write(d.join("system/controlDict"), c).expect("write");
    }
    foam_run_ok(&a, "blockMesh");
    run_coarsefoam(&b, "mesh");
    (a, b)
}

/// Every number of a field file: the internal field and each patch's `value`, in file order.
fn values(path: &Path) -> Vec<f64> {
    let f = foam::read_file(path).unwrap_or_else(|e| panic!("{e}"));
    let mut out = list_numbers(f.body.stream("internalField").expect("internalField"));
    let bf = f.body.dict("boundaryField").expect("boundaryField");
    for e in &bf.entries {
        if let Some(d) = e.as_dict()
            && let Ok(v) = d.stream("value")
        {
            out.extend(list_numbers(v));
        }
    }
    out
}

fn list_numbers(s: &[Item]) -> Vec<f64> {
    match s {
        [Item::Word(_), .., Item::List(l)] => match l {
            List::Scalars(_) | List::Labels(_) => l.to_scalars().expect("scalars"),
            List::Tuples { data, .. } => data.clone(),
            List::Items(_) => [3, 6].iter().find_map(|w| l.to_tuples(*w)).expect("tuples"),
            other => panic!("unexpected list {other:?}"),
        },
        [Item::Word(_), x] => match x {
            Item::List(l) => l.to_scalars().expect("uniform tuple"),
            other => vec![other.as_f64().expect("uniform scalar")],
        },
        other => panic!("unexpected field value {other:?}"),
    }
}

/// The worst difference of `field` at time `t`, relative to the field's largest magnitude. A
/// prime-squared mean is the difference of two squares (`mean(x^2) - mean(x)^2`), so its round-off
/// scales with the squares, not with their small difference: it is measured against the larger of
/// its own magnitude and the square of its mean's (a field whose variance is 1e-6 of its mean
/// square turns the two codes' 1e-15 agreement on `x` into 1e-9 on the variance).
fn worst(a: &Path, b: &Path, t: &str, field: &str) -> f64 {
    let (x, y) = (
        values(&a.join(t).join(field)),
        values(&b.join(t).join(field)),
    );
    assert_eq!(x.len(), y.len(), "{t}/{field}: sizes differ");
    let mut max = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if let Some((name, window)) = field.split_once("Prime2Mean") {
        let mean = values(&a.join(t).join(format!("{name}Mean{window}")));
        max = max.max(mean.iter().fold(0.0f64, |m, v| m.max(v * v)));
    }
    let d = x
        .iter()
        .zip(&y)
        .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
    d / max.max(f64::MIN_POSITIVE)
}

/// The files of time directory `t` (names, sorted).
fn files(case: &Path, t: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(case.join(t))
        .expect("read_dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// `fo.field.{totalIter,totalTime}` of time `t`'s functionObjectProperties.
fn state(case: &Path, t: &str, fo: &str, field: &str) -> (i64, f64) {
    let f = foam::read_file(
        &case
            .join(t)
            .join("uniform/functionObjects/functionObjectProperties"),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let d = f.body.dict(fo).expect("fo").dict(field).expect("field");
    (
        d.label("totalIter").expect("totalIter"),
        d.scalar("totalTime").expect("totalTime"),
    )
}

/// Compares the averaged `fields` at every time OpenFOAM wrote; the same time directories and the
/// same files in each. Returns the worst relative difference.
fn compare_averages(a: &Path, b: &Path, fields: &[&str]) -> f64 {
    let times = written_times(a);
    assert_eq!(times, written_times(b), "the same time directories");
    let mut all = 0.0f64;
    for t in &times {
        let names = files(a, t);
        assert_eq!(names, files(b, t), "the files of {t}");
        for f in fields.iter().filter(|f| names.iter().any(|n| n == *f)) {
            let w = worst(a, b, t, f);
            println!("t = {t}: {f} {w:.3e}");
            all = all.max(w);
        }
    }
    all
}

const CHANNEL395_STYLE: &str = r#"
functions
{
    fieldAverage1
    {
        type            fieldAverage;
        libs            (fieldFunctionObjects);
        writeControl    writeTime;
        fields
        (
            U { mean on; prime2Mean on; base time; }
            p { mean on; prime2Mean on; base time; }
        );
    }
}
"#;

/// channel395's fieldAverage dictionary on the cavity: UMean, UPrime2Mean (a symmTensor field),
/// pMean, pPrime2Mean at the four write times, and the state v1912 writes for a restart.
#[test]
fn field_average_equals_icofoam() {
    let (a, b) = cavity("fo_field_average", CHANNEL395_STYLE);
    foam_run_ok(&a, "icoFoam");
    let log = carrier_common::coarsefoam_ok(&["run"], &b);
    let w = compare_averages(
        &a,
        &b,
        &["U", "p", "UMean", "UPrime2Mean", "pMean", "pPrime2Mean"],
    );
    assert!(w < 1e-10, "worst relative difference {w:.3e}");
    for t in ["0.025", "0.05", "0.075", "0.1"] {
        for field in ["U", "p"] {
            let (x, y) = (
                state(&a, t, "fieldAverage1", field),
                state(&b, t, "fieldAverage1", field),
            );
            assert_eq!(x.0, y.0, "{t}: totalIter of {field}");
            assert!(
                (x.1 - y.1).abs() < 1e-14,
                "{t}: totalTime of {field}: {x:?} {y:?}"
            );
        }
    }
    // v1912's log lines.
    assert!(log.contains("fieldAverage fieldAverage1:\n    Restarting averaging for fields:\n        U: starting averaging at time 0"), "{log}");
    assert_eq!(log.matches("    Calculating averages").count(), 20);
    assert_eq!(log.matches("    Writing average fields").count(), 4);
}

/// Variants a user may write: an approximate iteration window with its own name and
/// restartOnOutput; a time-based average that starts late (timeStart), restarts periodically and
/// writes every third step (directories between the run's write times); a turbulence field's
/// average (pitzDaily's k below).
#[test]
fn field_average_variants_equal_icofoam() {
    let functions = r#"
functions
{
    windowed
    {
        type            fieldAverage;
        libs            (fieldFunctionObjects);
        writeControl    writeTime;
        restartOnOutput yes;
        fields ( U { mean on; prime2Mean on; base iteration; window 4; windowType approximate; windowName w4; } );
    }
    late
    {
        type            fieldAverage;
        libs            (fieldFunctionObjects);
        timeStart       0.02;
        periodicRestart yes;
        restartPeriod   0.035;
        writeControl    timeStep;
        writeInterval   3;
        fields ( p { mean on; prime2Mean on; base time; } );
    }
    drag
    {
        type            forces;
        libs            (forces);
        patches         (movingWall);
        rho             rhoInf;
        rhoInf          1;
        CofR            (0 0 0);
    }
}
"#;
    let (a, b) = cavity("fo_variants", functions);
    foam_run_ok(&a, "icoFoam");
    let log = carrier_common::coarsefoam_ok(&["run"], &b);
    assert!(
        log.contains(
            "not run by coarsefoam (it runs fieldAverage, probes, surfaceFieldValue, \
             volFieldValue, fieldMinMax): drag (forces) - skipped"
        ),
        "{log}"
    );
    // OpenFOAM's forces writes postProcessing/; the time directories are compared.
    let w = compare_averages(
        &a,
        &b,
        &["UMean_w4", "UPrime2Mean_w4", "pMean", "pPrime2Mean"],
    );
    assert!(w < 1e-10, "worst relative difference {w:.3e}");
    // The late average wrote between the write times (every third step from timeStart).
    assert!(
        written_times(&b).iter().any(|t| t == "0.045"),
        "{:?}",
        written_times(&b)
    );
    for t in ["0.05", "0.1"] {
        assert_eq!(
            state(&a, t, "windowed", "U").0,
            state(&b, t, "windowed", "U").0,
            "{t}"
        );
        assert_eq!(
            state(&a, t, "late", "p").0,
            state(&b, t, "late", "p").0,
            "{t}"
        );
    }
}

/// A restart continues the averages: run to 0.05, restart from there to 0.1; the averages at 0.1
/// equal OpenFOAM's uninterrupted run (its state and mean fields are read back as v1912 reads them).
#[test]
fn field_average_restart_continues() {
    let (a, b) = cavity("fo_restart", CHANNEL395_STYLE);
    foam_run_ok(&a, "icoFoam");
    edit(
        &b.join("system/controlDict"),
        &[(r"endTime\s+[^;]+;", "endTime 0.05;")],
    );
    run_coarsefoam(&b, "run");
    edit(
        &b.join("system/controlDict"),
        &[
            (r"endTime\s+[^;]+;", "endTime 0.1;"),
            (r"startFrom\s+[^;]+;", "startFrom latestTime;"),
        ],
    );
    let log = carrier_common::coarsefoam_ok(&["run"], &b);
    assert!(log.contains("        U: iters = 10 time = 0.05"), "{log}");
    let mut worst_all = 0.0f64;
    for f in ["UMean", "UPrime2Mean", "pMean", "pPrime2Mean"] {
        let w = worst(&a, &b, "0.1", f);
        println!("0.1 {f}: {w:.3e}");
        worst_all = worst_all.max(w);
    }
    assert!(
        worst_all < 1e-10,
        "worst relative difference {worst_all:.3e}"
    );
    assert_eq!(state(&b, "0.1", "fieldAverage1", "U").0, 20);
}

/// pimpleFoam's RAS pitzDaily (kEpsilon) for 10 steps with the turbulent kinetic energy and the
/// velocity averaged: the turbulence model's fields are averaged too.
#[test]
fn field_average_of_turbulence_fields_equals_pimplefoam() {
    let src = tutorials().join("incompressible/pimpleFoam/RAS/pitzDaily");
    let base = scratch("fo_pitzdaily");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    let functions = r#"
functions
{
    avg
    {
        type            fieldAverage;
        libs            (fieldFunctionObjects);
        writeControl    writeTime;
        fields ( k { mean on; prime2Mean on; base time; } U { mean on; prime2Mean off; base iteration; } );
    }
}
"#;
    for d in [&a, &b] {
        carrier_common::pitz_daily_short(&src, d);
        let mut c = std::fs::read_to_string(d.join("system/controlDict")).expect("read");
        c.push_str(functions);
        std::fs::write(d.join("system/controlDict"), c).expect("write");
    }
    foam_run_ok(&a, "blockMesh");
    foam_run_ok(&a, "pimpleFoam");
    run_coarsefoam(&b, "mesh");
    run_coarsefoam(&b, "run");
    let w = compare_averages(&a, &b, &["k", "kMean", "kPrime2Mean", "UMean"]);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// A bad fieldAverage dictionary stops the run before the first step, naming the file and line,
/// and writes nothing.
#[test]
fn bad_field_average_is_refused() {
    let cases = [
        ("base clock;", "accepted: iteration time"),
        (
            "base time; window 3; windowType exact; allowRestart yes;",
            "windowType exact is not supported",
        ),
    ];
    for (i, (extra, expect)) in cases.iter().enumerate() {
        let functions = format!(
            "functions {{ fa {{ type fieldAverage; writeControl writeTime; fields ( U {{ mean on; prime2Mean on; {extra} }} ); }} }}\n"
        );
        let (_, b) = cavity(&format!("fo_bad_{i}"), &functions);
        let before = written_times(&b);
        let out = carrier_common::coarsefoam(&["run"], &b);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "accepted: {extra}");
        assert!(
            err.contains("system/controlDict:") && err.contains(expect),
            "{err}"
        );
        assert_eq!(written_times(&b), before, "wrote a time directory");
    }
    let functions = "functions { fa { type fieldAverage; writeControl clockTime; writeInterval 1; fields ( U { mean on; prime2Mean off; base time; } ); } }\n";
    let (_, b) = cavity("fo_bad_clock", functions);
    let out = carrier_common::coarsefoam(&["run"], &b);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("machine's speed"),
        "{err}"
    );
}

/// MPPICFoam's column tutorial (`--compat v1912`, 20 steps) with the air's velocity and volume
/// fraction averaged: the phase fields of a cloud case.
#[test]
fn field_average_of_phase_fields_equals_mppicfoam() {
    let base = scratch("fo_column");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    carrier_common::column_case(&a);
    let mut c = std::fs::read_to_string(a.join("system/controlDict")).expect("read");
    c.push_str(
        r#"
functions
{
    phaseAverages
    {
        type            fieldAverage;
        libs            (fieldFunctionObjects);
        writeControl    writeTime;
        fields
        (
            U.air { mean on; prime2Mean on; base time; }
            alpha.air { mean on; prime2Mean on; base time; }
        );
    }
}
"#,
    );
    std::fs::write(a.join("system/controlDict"), c).expect("write");
    carrier_common::copy_tree(&a, &b);
    foam_run_ok(&a, "MPPICFoam > log.MPPICFoam 2>&1");
    carrier_common::coarsefoam_ok(&["run", "--compat", "v1912"], &b);
    let mut all = 0.0f64;
    for t in ["0.002", "0.004"] {
        for f in [
            "U.airMean",
            "U.airPrime2Mean",
            "alpha.airMean",
            "alpha.airPrime2Mean",
        ] {
            let w = worst(&a, &b, t, f);
            println!("t = {t}: {f} {w:.3e}");
            all = all.max(w);
        }
        assert_eq!(
            state(&a, t, "phaseAverages", "U.air"),
            state(&b, t, "phaseAverages", "U.air")
        );
    }
    assert!(all < 1e-10, "worst relative difference {all:.3e}");
}

//! controlDict's `probes`, `surfaceFieldValue` and `fieldMinMax` run by coarsefoam and by Debian's
//! OpenFOAM v1912 (icoFoam, pimpleFoam, MPPICFoam) on the same cases: the same files under
//! `postProcessing/` (the same names, the same directories on a restart), their header lines
//! identical, their rows the same layout with the numbers equal to round-off; bad dictionaries
//! refused before the first step.

mod carrier_common;

use std::path::{Path, PathBuf};

use carrier_common::{
    coarsefoam, coarsefoam_ok, copy_tree, edit, foam_run_ok, prepare, scratch, tutorials,
    written_times,
};

/// Every file under `dir`, relative, sorted.
fn tree(dir: &Path) -> Vec<String> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<String>) {
        let Ok(rd) = std::fs::read_dir(d) else {
            return;
        };
        for e in rd {
            let p = e.expect("entry").path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                out.push(
                    p.strip_prefix(base)
                        .expect("prefix")
                        .to_string_lossy()
                        .into_owned(),
                );
            }
        }
    }
    let mut v = Vec::new();
    walk(dir, dir, &mut v);
    v.sort();
    v
}

/// A row's layout: numbers replaced by `N`, runs of spaces by one space (tabs kept).
fn layout(line: &str) -> String {
    let re = regex::Regex::new(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?").expect("regex");
    let s = re.replace_all(line, "N");
    regex::Regex::new(" +")
        .expect("regex")
        .replace_all(&s, " ")
        .into_owned()
}

/// The numbers of a row, in order.
fn row_numbers(line: &str) -> Vec<f64> {
    line.split(|c: char| c.is_whitespace() || c == '(' || c == ')')
        .filter(|t| !t.is_empty())
        .filter_map(|t| t.parse::<f64>().ok())
        .collect()
}

/// Compares two files of a function object: the header lines (`#`) identical, the same number of
/// rows of the same layout, the names in the rows identical. Returns the worst difference of a
/// number relative to the largest magnitude of its column, or to 1e-9 of the file's largest
/// number if that is larger (a column that is round-off noise in both codes, such as the flux
/// through a wall or the cross-stream velocity of a 1-D column, is measured against the file's
/// scale; v1912's unset probe value -1e+300 is left out of that scale).
fn compare_dat(a: &Path, b: &Path) -> f64 {
    let (ta, tb) = (
        std::fs::read_to_string(a).unwrap_or_else(|e| panic!("{}: {e}", a.display())),
        std::fs::read_to_string(b).unwrap_or_else(|e| panic!("{}: {e}", b.display())),
    );
    let (la, lb): (Vec<&str>, Vec<&str>) = (ta.lines().collect(), tb.lines().collect());
    assert_eq!(la.len(), lb.len(), "{}: lines", b.display());
    let mut cols: Vec<(f64, f64)> = Vec::new();
    for (x, y) in la.iter().zip(&lb) {
        if x.starts_with('#') {
            assert_eq!(x, y, "{}: header line", b.display());
            continue;
        }
        assert_eq!(layout(x), layout(y), "{}: layout of\n{x}\n{y}", b.display());
        let (nx, ny) = (row_numbers(x), row_numbers(y));
        assert_eq!(nx.len(), ny.len(), "{}: numbers of\n{x}\n{y}", b.display());
        if cols.len() < nx.len() {
            cols.resize(nx.len(), (0.0, 0.0));
        }
        for (i, (u, v)) in nx.iter().zip(&ny).enumerate() {
            cols[i].0 = cols[i].0.max(u.abs());
            cols[i].1 = cols[i].1.max((u - v).abs());
        }
    }
    let file_max = cols
        .iter()
        .map(|c| c.0)
        .filter(|m| *m < 1e299)
        .fold(0.0, f64::max);
    cols.iter()
        .map(|(m, d)| {
            let scale = m.max(1e-9 * file_max);
            if scale > 0.0 { d / scale } else { *d }
        })
        .fold(0.0, f64::max)
}

/// Compares the whole `postProcessing/` trees of two runs: the same files, each by
/// [`compare_dat`]. Returns the worst relative difference.
fn compare_post_processing(a: &Path, b: &Path) -> f64 {
    let (pa, pb) = (a.join("postProcessing"), b.join("postProcessing"));
    let files = tree(&pa);
    assert!(!files.is_empty(), "OpenFOAM wrote no postProcessing/");
    assert_eq!(files, tree(&pb), "the files under postProcessing/");
    let mut all = 0.0f64;
    for f in &files {
        let w = compare_dat(&pa.join(f), &pb.join(f));
        println!("{f}: {w:.3e}");
        all = all.max(w);
    }
    all
}

/// Appends `functions` to a case's controlDict.
fn append(case: &Path, functions: &str) {
    let p = case.join("system/controlDict");
    let mut c = std::fs::read_to_string(&p).expect("read");
    c.push_str(functions);
    std::fs::write(&p, c).expect("write");
}

const TOPO_SET: &str = r#"FoamFile { version 2.0; format ascii; class dictionary; object topoSetDict; }
actions
(
    { name midFaces; type faceSet; action new; source boxToFace; box (0.0499 0.05 -1) (0.0501 1 1); }
    { name mid; type faceZoneSet; action new; source setAndNormalToFaceZone; faceSet midFaces; normal (-1 0 0); }
    { name lidFaces; type faceSet; action new; source patchToFace; patch movingWall; }
    { name lid; type faceZoneSet; action new; source setToFaceZone; faceSet lidFaces; }
    { name boxCells; type cellSet; action new; source boxToCell; box (0.02 0.03 -1) (0.061 0.07 1); }
    { name box; type cellZoneSet; action new; source setToCellZone; set boxCells; }
);
"#;

/// The cavity at 16 digits, tight tolerances, 20 steps of 0.005 s written every 5, meshed by
/// OpenFOAM's blockMesh with the face zones `mid` (the upper half of the plane x = 0.05, oriented to -x) and `lid`
/// (the moving wall's faces) and the cell zone `box` from topoSet; `functions` appended.
/// `(openfoam, coarsefoam)` copies.
fn cavity(name: &str, functions: &str) -> (PathBuf, PathBuf) {
    let src = tutorials().join("incompressible/icoFoam/cavity/cavity");
    let base = scratch(name);
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    prepare(&src, &a, true);
    edit(
        &a.join("system/controlDict"),
        &[
            (r"endTime\s+[^;]+;", "endTime 0.1;"),
            (r"writeInterval\s+[^;]+;", "writeInterval 5;"),
        ],
    );
    append(&a, functions);
    std::fs::write(a.join("system/topoSetDict"), TOPO_SET).expect("topoSetDict");
    foam_run_ok(
        &a,
        "blockMesh > log.blockMesh 2>&1 && topoSet > log.topoSet 2>&1",
    );
    copy_tree(&a, &b);
    (a, b)
}

/// Every surfaceFieldValue operation coarsefoam runs, on the fixed walls (p, U; weighted by p), on
/// the lid (U, phi) and on the face zones (phi: the flow through the mid-plane, flipped); every
/// volFieldValue operation on the cell zone (p, U and the missing T; weighted by p) and the mesh's
/// volume average.
fn surface_functions() -> String {
    let ops = coarsefoam::functions::surface_field_value::OPERATIONS;
    let mut s = String::new();
    for op in ops {
        s.push_str(&format!(
            "    walls_{op} {{ type surfaceFieldValue; libs (fieldFunctionObjects); \
             regionType patch; name fixedWalls; operation {op}; weightField p; \
             fields (p U); writeFields no; }}\n"
        ));
    }
    for op in coarsefoam::functions::vol_field_value::OPERATIONS {
        s.push_str(&format!(
            "    box_{op} {{ type volFieldValue; libs (fieldFunctionObjects); \
             regionType cellZone; name box; operation {op}; weightField p; \
             fields (p U T); writeFields no; scaleFactor 1.5; }}\n"
        ));
    }
    s.push_str(
        r#"
    inSitu { type volFieldValue; libs (fieldFunctionObjects); operation volAverage;
        fields (p U); writeFields no; writeControl writeTime; }
    lidFlux { type surfaceFieldValue; libs (fieldFunctionObjects); regionType patch; name movingWall;
        operation areaIntegrate; fields (p U phi); writeFields no; writeArea yes; scaleFactor 2.5;
        writeControl timeStep; writeInterval 3; }
    lidSqrt { type surfaceFieldValue; libs (fieldFunctionObjects); regionType patch; name movingWall;
        operation weightedAreaAverage; weightField U; postOperation sqrt; fields (p U); writeFields no;
        writePrecision 9; }
    midFlow { type surfaceFieldValue; libs (fieldFunctionObjects); regionType faceZone; name mid;
        operation sum; fields (phi); writeFields no; }
    midMag { type surfaceFieldValue; libs (fieldFunctionObjects); regionType faceZone; name mid;
        operation sumMag; fields (phi); writeFields no; timeStart 0.03; }
    lidZone { type surfaceFieldValue; libs (fieldFunctionObjects); regionType faceZone; name lid;
        operation areaAverage; fields (U p phi); writeFields no; }
"#,
    );
    s
}

const SAMPLING: &str = r#"
    probes1
    {
        type            probes;
        libs            (sampling);
        fields          (p U phi);
        probeLocations  ((0.05 0.05 0.005) (0.2 0.2 0.005) (0.0125 0.0875 0.005) (0.0333 0.0777 0.001));
    }
    inBounds
    {
        type            probes;
        libs            (sampling);
        fields          (p);
        includeOutOfBounds false;
        writeControl    timeStep;
        writeInterval   4;
        probeLocations  ((0.2 0.2 0.005) (0.071 0.012 0.005));
    }
    extremes { type fieldMinMax; libs (fieldFunctionObjects); fields (p U); }
    components { type fieldMinMax; libs (fieldFunctionObjects); fields (U p); mode component;
        location no; writePrecision 8; writeControl writeTime; }
    pattern { type fieldMinMax; libs (fieldFunctionObjects); fields ("(p|U)"); location no; }
    noPoints { type probes; libs (sampling); fields (p U); probeLocations (); }
    noField { type fieldMinMax; libs (fieldFunctionObjects); fields (T); }
    noOperation { type surfaceFieldValue; libs (fieldFunctionObjects); regionType patch;
        name movingWall; operation none; fields (p); writeFields no; }
    someMissing { type surfaceFieldValue; libs (fieldFunctionObjects); regionType patch;
        name movingWall; operation sum; fields (p T U); writeFields no; }
"#;

/// icoFoam's cavity with probes (a point outside the mesh, one with its out-of-bounds column
/// left out), fieldMinMax in both modes and every surfaceFieldValue operation on patches and
/// face zones: v1912's postProcessing/ files, numbers to round-off. The edge cases as v1912 writes
/// them: a regular expression in `fields`, probes without points (headers only), fieldMinMax of a
/// missing field (an empty file), `operation none` (empty), a missing field among others (its
/// header column, no value).
#[test]
fn sampling_equals_icofoam() {
    let functions = format!("functions\n{{\n{SAMPLING}{}}}\n", surface_functions());
    let (a, b) = cavity("fos_cavity", &functions);
    foam_run_ok(&a, "icoFoam > log.icoFoam 2>&1");
    let log = coarsefoam_ok(&["run"], &b);
    let w = compare_post_processing(&a, &b);
    assert!(w < 1e-10, "worst relative difference {w:.3e}");
    // The time directories are the run's own (the function objects write none).
    assert_eq!(written_times(&a), written_times(&b));
    // v1912's log lines.
    assert!(
        log.contains("did not find location (0.2 0.2 0.005) in any cell"),
        "{log}"
    );
    assert!(
        log.contains("surfaceFieldValue midFlow write:\n    total faces   = 10\n"),
        "{log}"
    );
    assert!(
        log.contains("fieldMinMax extremes write:\n    min(mag(U)) = 0 in cell 0 at location"),
        "{log}"
    );
}

/// A restart writes into `postProcessing/<name>/<startTime>/` as v1912 does, and a second run from
/// the same start time writes `<file>_<startTime>.dat` beside the first (the probes' files are
/// written again): both codes run 0 -> 0.05, 0.05 -> 0.1, then 0.05 -> 0.1 again.
#[test]
fn sampling_restart_directories_equal_icofoam() {
    let functions = r#"
functions
{
    probes1 { type probes; libs (sampling); fields (p U); probeLocations ((0.05 0.05 0.005)); }
    lid { type surfaceFieldValue; libs (fieldFunctionObjects); regionType patch; name movingWall;
        operation areaAverage; fields (p); writeFields no; }
    extremes { type fieldMinMax; libs (fieldFunctionObjects); fields (p); }
}
"#;
    let (a, b) = cavity("fos_restart", functions);
    let legs = [
        ("endTime 0.05;", "startFrom startTime;", "startTime 0;"),
        ("endTime 0.1;", "startFrom latestTime;", "startTime 0;"),
        ("endTime 0.1;", "startFrom startTime;", "startTime 0.05;"),
    ];
    for (end, from, start) in legs {
        for d in [&a, &b] {
            edit(
                &d.join("system/controlDict"),
                &[
                    (r"endTime\s+[^;]+;", end),
                    (r"startFrom\s+[^;]+;", from),
                    (r"\nstartTime\s+[^;]+;", &format!("\n{start}")),
                ],
            );
        }
        foam_run_ok(&a, "icoFoam > log.icoFoam 2>&1");
        coarsefoam_ok(&["run"], &b);
    }
    let files = tree(&a.join("postProcessing"));
    assert!(
        files
            .iter()
            .any(|f| f == "lid/0.05/surfaceFieldValue_0.05.dat"),
        "{files:?}"
    );
    assert!(files.iter().any(|f| f == "probes1/0.05/p"), "{files:?}");
    let w = compare_post_processing(&a, &b);
    assert!(w < 1e-10, "worst relative difference {w:.3e}");
}

/// pimpleFoam's RAS pitzDaily (kEpsilon, 10 steps): the flow rates through the inlet and the
/// outlet, the flux-weighted outlet velocity and k, probes of the turbulence fields, and
/// fieldMinMax (v1912's hash order of the fields). epsilon's largest value is in a wall cell whose
/// wall faces carry the same value (the wall function), so which of the two v1912 reports is
/// decided by the last bit: its extremes are compared without their location.
#[test]
fn sampling_equals_pimplefoam() {
    let src = tutorials().join("incompressible/pimpleFoam/RAS/pitzDaily");
    let base = scratch("fos_pitzdaily");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    carrier_common::pitz_daily_short(&src, &a);
    append(
        &a,
        r#"
functions
{
    inletFlow { type surfaceFieldValue; libs (fieldFunctionObjects); regionType patch; name inlet;
        operation sum; fields (phi); writeFields no; }
    outletFlow { type surfaceFieldValue; libs (fieldFunctionObjects); regionType patch; name outlet;
        operation sum; fields (phi); writeFields no; }
    outletMean { type surfaceFieldValue; libs (fieldFunctionObjects); regionType patch; name outlet;
        operation weightedAverage; weightField phi; fields (U k p); writeFields no; }
    inletP { type surfaceFieldValue; libs (fieldFunctionObjects); regionType patch; name inlet;
        operation areaAverage; fields (p k epsilon nut); writeFields no; }
    turb { type probes; libs (sampling); fields (k epsilon nut U p); probeLocations ((0.1003 0.0011 0) (0.2017 0.0103 0.0001) (-0.0101 0.0197 -0.0002)); }
    all { type fieldMinMax; libs (fieldFunctionObjects); fields (U p k nut); }
    allCmpt { type fieldMinMax; libs (fieldFunctionObjects); fields (nut epsilon k p U); mode component; location no; }
}
"#,
    );
    foam_run_ok(&a, "blockMesh > log.blockMesh 2>&1");
    copy_tree(&a, &b);
    foam_run_ok(&a, "pimpleFoam > log.pimpleFoam 2>&1");
    coarsefoam_ok(&["run"], &b);
    let w = compare_post_processing(&a, &b);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// MPPICFoam's column (`--compat v1912`, 20 steps): probes, fieldMinMax, volFieldValue (the
/// in-situ air fraction) and surfaceFieldValue of the air's fields (`U.air`, `alpha.air`,
/// `phi.air`) and the pressure.
#[test]
fn sampling_of_phase_fields_equals_mppicfoam() {
    let base = scratch("fos_column");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    carrier_common::column_case(&a);
    append(
        &a,
        r#"
functions
{
    air { type probes; libs (sampling); fields (alpha.air U.air p phi.air); probeLocations ((0.001 0.002 0.0513) (0.0005 -0.001 0.2111) (0 0 0.5)); }
    airRange { type fieldMinMax; libs (fieldFunctionObjects); fields (alpha.air U.air p); }
    inSitu { type volFieldValue; libs (fieldFunctionObjects); operation volAverage;
        fields (alpha.air U.air p); writeFields no; }
    bottomFlow { type surfaceFieldValue; libs (fieldFunctionObjects); regionType patch; name bottom;
        operation areaAverage; fields (p alpha.air U.air phi.air); writeFields no; }
}
"#,
    );
    copy_tree(&a, &b);
    foam_run_ok(&a, "MPPICFoam > log.MPPICFoam 2>&1");
    coarsefoam_ok(&["run", "--compat", "v1912"], &b);
    let w = compare_post_processing(&a, &b);
    assert!(w < 1e-10, "worst relative difference {w:.3e}");
}

/// A type coarsefoam does not run is named in a warning and skipped (the run goes on); a bad
/// dictionary of a type it runs stops the run before the first step, naming the file and what
/// is accepted, and writes no time directory.
#[test]
fn unknown_skipped_and_bad_dictionaries_refused() {
    let functions = "functions { drag { type forces; libs (forces); patches (movingWall); rho rhoInf; rhoInf 1; CofR (0 0 0); } }\n";
    let (_, b) = cavity("fos_unknown", functions);
    let out = coarsefoam(&["run"], &b);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("warning: function object 'drag' (type forces) is not run by coarsefoam"),
        "{err}"
    );
    let bad = [
        (
            "p { type probes; fields (p); probeLocations ((0.05 0.05 0.005)); interpolationScheme cellPoint; }",
            "interpolationScheme cellPoint is not supported",
        ),
        ("p { type probes; fields (p); }", "probeLocations"),
        (
            "s { type surfaceFieldValue; regionType patch; name lid; operation sum; fields (phi); writeFields no; }",
            "unknown patch name lid; valid patch names are: movingWall fixedWalls frontAndBack",
        ),
        (
            "s { type surfaceFieldValue; regionType patch; name frontAndBack; operation sum; fields (phi); writeFields no; }",
            "region has no faces",
        ),
        (
            "s { type surfaceFieldValue; regionType faceZone; name nowhere; operation sum; fields (phi); writeFields no; }",
            "unknown face zone name nowhere",
        ),
        (
            "s { type surfaceFieldValue; regionType faceZone; name mid; operation sum; fields (U); writeFields no; }",
            "unable to process internal faces for volume field U",
        ),
        (
            "s { type surfaceFieldValue; regionType patch; name movingWall; operation integral; fields (p); writeFields no; }",
            "operation 'integral': unknown; accepted: none min max",
        ),
        (
            "s { type surfaceFieldValue; regionType patch; name movingWall; operation uniformity; fields (p); writeFields no; }",
            "operation uniformity is not supported",
        ),
        (
            "s { type surfaceFieldValue; regionType patch; name movingWall; operation weightedSum; fields (p); writeFields no; }",
            "missing a weightField",
        ),
        (
            "s { type surfaceFieldValue; regionType patch; name movingWall; operation sum; fields (p); writeFields yes; surfaceFormat vtk; }",
            "writeFields yes",
        ),
        (
            "s { type surfaceFieldValue; regionType sampledSurface; name x; operation sum; fields (p); writeFields no; }",
            "regionType sampledSurface is not supported",
        ),
        (
            "v { type volFieldValue; regionType cellZone; name nowhere; operation sum; fields (p); writeFields no; }",
            "unknown cell zone name nowhere",
        ),
        (
            "v { type volFieldValue; operation weightedVolAverage; weightField U; fields (p); writeFields no; }",
            "weightField U not found (a scalar cell field)",
        ),
        (
            "m { type fieldMinMax; fields (p); mode largest; }",
            "mode 'largest': accepted: magnitude component",
        ),
    ];
    for (i, (dict, expect)) in bad.iter().enumerate() {
        let (_, b) = cavity(
            &format!("fos_bad_{i}"),
            &format!("functions {{ {dict} }}\n"),
        );
        let before = written_times(&b);
        let out = coarsefoam(&["run"], &b);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "accepted: {dict}");
        assert!(err.contains(expect), "{dict}\n{err}");
        assert_eq!(written_times(&b), before, "wrote a time directory: {dict}");
    }
}

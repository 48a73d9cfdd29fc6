//! Mesh geometry against Debian's OpenFOAM v1912: cell centres and volumes equal to what
//! `postProcess -func writeCellCentres` / `writeCellVolumes` write (at writePrecision 17), closed cells,
//! checkMesh's figures, tet decomposition and point location on blockMesh meshes, shipped tutorial
//! meshes (gzipped, one with binary fields) and a polyhedral `polyDualMesh` mesh.

mod common;

use std::path::{Path, PathBuf};

use coarsefoam::foam::{Item, read_file};
use coarsefoam::mesh::addressing::cell_faces;
use coarsefoam::mesh::check::check;
use coarsefoam::mesh::tets::{MIN_TET_QUALITY, cell_tets, find_face_base_points};
use coarsefoam::mesh::{CellLocator, Geometry, PolyMesh, read_polymesh, tet_base_points};
use common::{copy_tree, foam_run_ok, scratch, tutorials};
use nalgebra::Vector3;

/// Sets `writePrecision 17` so OpenFOAM's fields carry full double precision.
fn set_precision(case: &Path) {
    let p = case.join("system/controlDict");
    let text = std::fs::read_to_string(&p).expect("controlDict");
    let re = regex::Regex::new(r"(?m)^\s*writePrecision\s+[^;]*;").expect("regex");
    let text = if re.is_match(&text) {
        re.replace(&text, "writePrecision  17;").into_owned()
    } else {
        format!("{text}\nwritePrecision  17;\n")
    };
    std::fs::write(&p, text).expect("write controlDict");
}

/// A tutorial case copied to a scratch directory with full write precision.
fn copy_case(name: &str, rel: &str) -> PathBuf {
    let dir = scratch(name);
    copy_tree(&tutorials().join(rel), &dir);
    set_precision(&dir);
    dir
}

/// A tutorial case meshed by Debian's blockMesh, after `edit` of the copied case.
fn blockmesh_case(name: &str, rel: &str, edit: impl Fn(&Path)) -> PathBuf {
    let dir = copy_case(name, rel);
    edit(&dir);
    foam_run_ok(&dir, "blockMesh");
    dir
}

/// The first list of a field file's `internalField` (`uniform` values are expanded to `n`).
fn internal_field(path: &Path, width: usize, n: usize) -> Vec<f64> {
    let f = read_file(path).unwrap_or_else(|e| panic!("{e}"));
    let s = f
        .body
        .stream("internalField")
        .unwrap_or_else(|e| panic!("{e}"));
    match s {
        [Item::Word(w), v] if w == "uniform" => {
            let one: Vec<f64> = match v {
                Item::List(l) => l.to_scalars().expect("uniform vector"),
                other => vec![other.as_f64().expect("uniform scalar")],
            };
            assert_eq!(one.len(), width);
            one.iter().copied().cycle().take(width * n).collect()
        }
        _ => {
            let l = s.iter().find_map(Item::as_list).expect("nonuniform list");
            if width == 1 {
                l.to_scalars().expect("scalar list")
            } else {
                l.to_tuples(width).expect("vector list")
            }
        }
    }
}

/// OpenFOAM's cell centres and volumes of the case's mesh.
fn foam_geometry(case: &Path, n: usize) -> (Vec<Vector3<f64>>, Vec<f64>) {
    foam_run_ok(case, "postProcess -func writeCellCentres");
    foam_run_ok(case, "postProcess -func writeCellVolumes");
    // postProcess writes into the first time (0) or, in a case without one, into constant.
    let dir = if case.join("0").is_dir() {
        case.join("0")
    } else {
        case.join("constant")
    };
    let c = internal_field(&dir.join("C"), 3, n);
    let v = internal_field(&dir.join("V"), 1, n);
    let c = c
        .chunks_exact(3)
        .map(|x| Vector3::new(x[0], x[1], x[2]))
        .collect();
    (c, v)
}

/// Figures parsed from checkMesh's output.
#[derive(Debug, Default)]
struct FoamCheck {
    shapes: [usize; 7],
    max_aspect: f64,
    min_area: f64,
    max_area: f64,
    min_vol: f64,
    max_vol: f64,
    total_vol: f64,
    max_non_orth: f64,
    avg_non_orth: f64,
    max_skew: f64,
    unordered_faces: usize,
    max_openness: f64,
    ok: bool,
}

fn num_after(text: &str, key: &str) -> f64 {
    let i = text
        .find(key)
        .unwrap_or_else(|| panic!("'{key}' not in checkMesh output:\n{text}"));
    let rest = &text[i + key.len()..];
    let tok: String = rest
        .trim_start()
        .chars()
        .take_while(|c| c.is_ascii_digit() || "+-.e".contains(*c))
        .collect();
    let tok = tok.trim_end_matches('.');
    tok.parse()
        .unwrap_or_else(|_| panic!("bad number '{tok}' after '{key}'"))
}

fn foam_check(case: &Path) -> FoamCheck {
    let out = foam_run_ok(case, "checkMesh");
    let t = String::from_utf8_lossy(&out.stdout).into_owned();
    let mut r = FoamCheck::default();
    for (i, k) in [
        "hexahedra:",
        "prisms:",
        "wedges:",
        "pyramids:",
        "tet wedges:",
        "tetrahedra:",
        "polyhedra:",
    ]
    .iter()
    .enumerate()
    {
        r.shapes[i] = num_after(&t, k) as usize;
    }
    r.max_aspect = num_after(&t, "Max aspect ratio =");
    r.max_openness = num_after(&t, "Max cell openness =");
    r.min_area = num_after(&t, "Minimum face area =");
    r.max_area = num_after(&t, "Maximum face area =");
    r.min_vol = num_after(&t, "Min volume =");
    r.max_vol = num_after(&t, "Max volume =");
    r.total_vol = num_after(&t, "Total volume =");
    r.max_non_orth = num_after(&t, "Mesh non-orthogonality Max:");
    r.avg_non_orth = num_after(&t, "average:");
    r.max_skew = num_after(&t, "Max skewness =");
    r.unordered_faces = if t.contains("unordered faces") {
        num_after(&t, "<<Writing") as usize
    } else {
        0
    };
    r.ok = t.contains("\nMesh OK.");
    r
}

/// Equal to 1e-9 relative (checkMesh prints writePrecision digits, 17 here).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()) + 1e-300
}

/// Compares our geometry and checks with OpenFOAM's on one case; returns (max relative centre error,
/// max relative volume error) and prints a summary line.
fn compare(label: &str, case: &Path, planar_faces: bool) -> (f64, f64) {
    let mesh: PolyMesh =
        read_polymesh(&case.join("constant/polyMesh")).unwrap_or_else(|e| panic!("{e}"));
    let n = mesh.n_cells();
    let t0 = std::time::Instant::now();
    let geom = Geometry::new(&mesh);
    let t_geom = t0.elapsed();
    let (fc, fv) = foam_geometry(case, n);
    assert_eq!(fc.len(), n, "{label}: number of centres");
    assert_eq!(fv.len(), n, "{label}: number of volumes");

    let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
    for p in &mesh.points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let diag = (hi - lo).norm();
    let mut err_c: f64 = 0.0;
    let mut err_v: f64 = 0.0;
    for c in 0..n {
        err_c = err_c.max((geom.cell_centres[c] - fc[c]).norm() / diag);
        err_v = err_v.max((geom.cell_volumes[c] - fv[c]).abs() / fv[c].abs());
    }

    // Closed cells: the face area vectors of every cell sum to zero, relative to its surface area.
    let cf = cell_faces(&mesh);
    let mut open: f64 = 0.0;
    for c in 0..n {
        let mut sum = Vector3::zeros();
        let mut mag = 0.0;
        for &f in cf.get(c) {
            let a = geom.face_areas[f];
            sum += if mesh.owner[f] == c { a } else { -a };
            mag += geom.face_mag_areas[f];
        }
        open = open.max(sum.norm() / mag);
    }

    // Tets: every face has a valid base point; tets fill the cells (exactly only for planar faces).
    let bases = find_face_base_points(&mesh, &geom, MIN_TET_QUALITY);
    let no_base = bases.iter().filter(|b| b.is_none()).count();
    let base = tet_base_points(&mesh, &geom);
    let mut tet_err: f64 = 0.0;
    let mut min_tet = f64::MAX;
    for c in 0..n {
        let mut v = 0.0;
        for t in cell_tets(&mesh, &cf, c) {
            let tv = t.volume(&mesh, &geom, &base);
            min_tet = min_tet.min(tv);
            v += tv;
        }
        tet_err = tet_err.max((v - geom.cell_volumes[c]).abs() / geom.cell_volumes[c]);
    }

    // Point location: every cell centre is found in its own cell.
    let t1 = std::time::Instant::now();
    let loc = CellLocator::new(&mesh, &geom);
    let t_loc = t1.elapsed();
    let misses: Vec<usize> = (0..n)
        .filter(|&c| loc.find_cell(&geom.cell_centres[c]) != Some(c))
        .collect();

    // checkMesh's figures.
    let ours = check(&mesh, &geom);
    let foam = foam_check(case);

    println!(
        "{label}: cells {n}, centres max rel err {err_c:.3e} (of bbox diagonal), volumes max rel err \
         {err_v:.3e}, max cell openness {open:.3e}, faces without tet base {no_base}, tet-sum vs \
         volume max rel {tet_err:.3e}, min tet volume {min_tet:.3e}, find_cell misses {}, \
         Geometry::new {:.1} ms, CellLocator::new {:.1} ms (debug build)",
        misses.len(),
        t_geom.as_secs_f64() * 1e3,
        t_loc.as_secs_f64() * 1e3,
    );
    println!(
        "{label}: checkMesh ours/foam: aspect {}/{} non-orth max {}/{} avg {}/{} skew {}/{} \
         unordered faces {}/{} ok {}/{}",
        ours.max_aspect_ratio,
        foam.max_aspect,
        ours.max_non_orth,
        foam.max_non_orth,
        ours.avg_non_orth,
        foam.avg_non_orth,
        ours.max_skewness,
        foam.max_skew,
        ours.n_upper_errors,
        foam.unordered_faces,
        ours.ok(),
        foam.ok
    );

    assert!(err_c < 1e-10, "{label}: centres differ by {err_c:e}");
    assert!(err_v < 1e-10, "{label}: volumes differ by {err_v:e}");
    assert!(open < 1e-12, "{label}: a cell is open by {open:e}");
    assert_eq!(no_base, 0, "{label}: faces without a tet base point");
    assert!(min_tet > 0.0, "{label}: a tet has volume {min_tet:e}");
    if planar_faces {
        assert!(tet_err < 1e-10, "{label}: tets sum off by {tet_err:e}");
    }
    assert!(
        misses.is_empty(),
        "{label}: cell centres not located: {misses:?}"
    );

    let s = &ours.shapes;
    assert_eq!(
        [
            s.hex,
            s.prism,
            s.wedge,
            s.pyramid,
            s.tet_wedge,
            s.tet,
            s.polyhedra
        ],
        foam.shapes,
        "{label}: cell shapes"
    );
    assert!(
        close(ours.max_aspect_ratio, foam.max_aspect),
        "{label}: aspect"
    );
    assert!(
        close(ours.min_face_area, foam.min_area),
        "{label}: min area"
    );
    assert!(
        close(ours.max_face_area, foam.max_area),
        "{label}: max area"
    );
    assert!(close(ours.min_volume, foam.min_vol), "{label}: min volume");
    assert!(close(ours.max_volume, foam.max_vol), "{label}: max volume");
    assert!(
        close(ours.total_volume, foam.total_vol),
        "{label}: total volume"
    );
    // Angles near zero come from acos of cosines near 1: compare to 1e-6 degrees as well.
    let angle_ok = |a: f64, b: f64| close(a, b) || (a - b).abs() < 1e-6;
    assert!(
        angle_ok(ours.max_non_orth, foam.max_non_orth),
        "{label}: max non-orth"
    );
    assert!(
        angle_ok(ours.avg_non_orth, foam.avg_non_orth),
        "{label}: avg non-orth"
    );
    // Skewness of an orthogonal mesh is round-off on both sides.
    assert!(
        close(ours.max_skewness, foam.max_skew)
            || (ours.max_skewness < 1e-8 && foam.max_skew < 1e-8),
        "{label}: skewness"
    );
    assert_eq!(
        ours.n_upper_errors, foam.unordered_faces,
        "{label}: faces out of upper-triangular order"
    );
    assert_eq!(ours.ok(), foam.ok, "{label}: Mesh OK verdict\n{ours}");
    (err_c, err_v)
}

#[test]
fn cavity_blockmesh() {
    let case = blockmesh_case(
        "geom_cavity",
        "incompressible/icoFoam/cavity/cavity",
        |_| {},
    );
    compare("cavity", &case, true);
}

#[test]
fn cavity_graded_blockmesh() {
    let case = blockmesh_case(
        "geom_cavityGrade",
        "incompressible/icoFoam/cavity/cavityGrade",
        |_| {},
    );
    compare("cavityGrade", &case, true);
}

#[test]
fn plate_hole_arcs_blockmesh() {
    let case = blockmesh_case(
        "geom_plateHole",
        "stressAnalysis/solidDisplacementFoam/plateHole",
        |_| {},
    );
    compare("plateHole", &case, false);
}

/// squareBend's arcs in 3D, with fewer cells than the tutorial so the debug test stays fast.
#[test]
fn square_bend_arcs_blockmesh() {
    let case = blockmesh_case(
        "geom_squareBend",
        "incompressible/simpleFoam/squareBend",
        |dir| {
            let p = dir.join("system/blockMeshDict");
            let t = std::fs::read_to_string(&p).expect("blockMeshDict");
            let t = t
                .replace("( 20 20 20)", "(5 5 5)")
                .replace("(200 20 20)", "(20 5 5)")
                .replace("( 30 20 20)", "(8 5 5)");
            std::fs::write(&p, t).expect("write");
        },
    );
    compare("squareBend (reduced)", &case, false);
}

#[test]
fn sphere_projected_blockmesh() {
    let case = blockmesh_case("geom_sphere", "mesh/blockMesh/sphere", |_| {});
    compare("sphere", &case, false);
}

#[test]
fn airfoil2d_shipped_gz() {
    let case = copy_case("geom_airFoil2D", "incompressible/simpleFoam/airFoil2D");
    compare("airFoil2D", &case, false);
}

/// tank3D's controlDict writes binary: OpenFOAM's C and V come back as binary fields.
#[test]
fn tank3d_shipped_gz_binary_fields() {
    let case = copy_case("geom_tank3D", "multiphase/driftFluxFoam/RAS/tank3D");
    compare("tank3D", &case, false);
}

#[test]
fn cavity_poly_dual() {
    let case = blockmesh_case(
        "geom_cavityDual",
        "incompressible/icoFoam/cavity/cavity",
        |_| {},
    );
    foam_run_ok(&case, "polyDualMesh 60 -overwrite");
    compare("cavity polyDualMesh", &case, false);
}

#[test]
fn sphere_poly_dual() {
    let case = blockmesh_case("geom_sphereDual", "mesh/blockMesh/sphere", |_| {});
    foam_run_ok(&case, "polyDualMesh 60 -overwrite");
    compare("sphere polyDualMesh", &case, false);
}

//! volPointInterpolation against Debian OpenFOAM v1912: `foamToVTK -ascii` writes, as point data of
//! the internal mesh, the point field v1912's `volPointInterpolation::interpolate` computes. On three
//! meshes (the MPPICFoam column tutorial's, a graded skewed hex box with wall, patch and two meeting
//! symmetryPlane patches, and the polyDualMesh of that box) with non-linear cell fields and
//! non-trivial patch values, our point values must equal foamToVTK's to its ASCII precision. Also
//! the tutorials' column and Goldschmidt meshes, a wedge, and a sheared graded box periodic in two
//! directions (cyclic pairs: coupled point sums, 4-point groups along the shared edges).
//!
//! foamToVTK writes `Float32` arrays with 6 significant digits, so a printed value `b` stands for
//! anything within half a unit of its 6th digit, at most `5e-6 |b|`, plus the float32 rounding
//! (`6e-8 |b|`): the bound used is `5.1e-6 |b|` per component, plus `1e-12` of the field's largest
//! component for components the constraints set to zero (round-off there is not relative).
//!
//! foamToVTK's 6 digits cannot show round-off; so OpenFOAM's `probes` function object with
//! `interpolationScheme cellPoint` and 17 digits also samples the fields inside the cells, and our
//! `cellPoint` there (from our point values) must agree to 1e-13 of the field's largest value (seen:
//! 7e-15 at worst).
//!
//! Also `basic`'s Gauss gradient against `postProcess -func grad(...)` of the same zero-gradient fields.
//!
//! Needs OpenFOAM (blockMesh, polyDualMesh, foamToVTK, postProcess): fails if it is missing.

mod common;

use std::fmt::Write as _;
use std::path::Path;

use coarsefoam::cloud::carrier::interpolation::{
    TetTris, VolPointInterpolation, cell_point, face_unit_normal,
};
use coarsefoam::cloud::motion::track::Tracker;
use coarsefoam::mesh::{Geometry, PolyMesh, read_polymesh};
use nalgebra::{Matrix3, Vector3};

use common::{copy_tree, foam_run_ok, scratch, tutorials};

/// A patch condition of the test fields and the face values OpenFOAM derives from it.
#[derive(Clone, Copy)]
enum Bc {
    /// `zeroGradient`: the cell value.
    ZeroGradient,
    /// `noSlip` (vectors) : zero.
    NoSlip,
    /// `fixedValue` with the face values of a function of the face centre.
    Fixed(fn(&Vector3<f64>) -> Vector3<f64>),
    /// `symmetry`: the reflection average with the face normal.
    Symmetry,
    /// `symmetryPlane`: the reflection average with the patch's plane normal.
    SymmetryPlane,
    /// `wedge`: the cell value rotated from the wedge's centre plane to the patch plane.
    Wedge,
    /// `empty`.
    Empty,
    /// `cyclic` (a translational pair; its face values are not read for the points).
    Cyclic,
}

/// v1912's `rotationTensor(n1, n2)` for non-parallel unit vectors: the rotation taking `n1` to `n2`.
fn rotation_tensor(n1: &Vector3<f64>, n2: &Vector3<f64>) -> Matrix3<f64> {
    let s = n1.dot(n2);
    let n3 = n1.cross(n2);
    let m = n3.norm_squared();
    assert!(m > 1e-15, "parallel normals");
    Matrix3::identity() * s
        + (n3 * n3.transpose()) * ((1.0 - s) / m)
        + (n2 * n1.transpose() - n1 * n2.transpose())
}

/// The `faceT` of a wedge patch with average face normal `n`: the rotation from the centre plane
/// (the coordinate plane the wedge leans from) to the wedge plane.
fn wedge_face_t(n: &Vector3<f64>) -> Matrix3<f64> {
    let sign = |x: f64| if x >= 0.0 { 1.0 } else { -1.0 };
    let c = Vector3::new(
        sign(n.x) * (n.x.abs().max(0.5) - 0.5),
        sign(n.y) * (n.y.abs().max(0.5) - 0.5),
        sign(n.z) * (n.z.abs().max(0.5) - 0.5),
    );
    rotation_tensor(&(c / c.norm()), n)
}

fn u_cell(x: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        (7.0 * x.z).sin() + 0.3 * x.x * x.y + 0.05,
        0.4 * (5.0 * x.x - 3.0 * x.z).cos() - x.y,
        x.z * x.z * 20.0 - 0.1 * x.x + 0.2,
    )
}

fn s_cell(x: &Vector3<f64>) -> f64 {
    (3.0 * x.x + 2.0 * x.y).exp() * (1.0 + x.z) - 0.5
}

fn wall_u(x: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(0.2 * x.y, -0.1 + x.z, 0.05 * x.x)
}

fn wall_s(x: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(1.0 + x.x * x.y + x.z, 0.0, 0.0)
}

fn uniform_u(_: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(0.3, -0.2, 0.1)
}

fn face_values(
    mesh: &PolyMesh,
    g: &Geometry,
    cells: &[Vector3<f64>],
    bcs: &[Bc],
) -> Vec<Vec<Vector3<f64>>> {
    mesh.patches
        .iter()
        .zip(bcs)
        .map(|(p, bc)| {
            let plane = {
                let mut n = Vector3::zeros();
                for f in p.start..p.start + p.size {
                    n += face_unit_normal(&mesh.points, mesh.faces.get(f));
                }
                n / p.size.max(1) as f64
            };
            (p.start..p.start + p.size)
                .map(|f| {
                    let v = cells[mesh.owner[f]];
                    let reflect = |n: Vector3<f64>| {
                        let t = Matrix3::identity() - 2.0 * n * n.transpose();
                        (v + t * v) / 2.0
                    };
                    match bc {
                        Bc::ZeroGradient | Bc::Cyclic => v,
                        Bc::NoSlip => Vector3::zeros(),
                        Bc::Fixed(fun) => fun(&g.face_centres[f]),
                        Bc::Symmetry => reflect(g.face_areas[f] / g.face_mag_areas[f]),
                        Bc::SymmetryPlane => reflect(plane),
                        Bc::Wedge => wedge_face_t(&plane) * v,
                        Bc::Empty => panic!("an empty patch has no faces here"),
                    }
                })
                .collect()
        })
        .collect()
}

fn list<T>(out: &mut String, kind: &str, vals: &[T], fmt: impl Fn(&T) -> String) {
    writeln!(out, "nonuniform List<{kind}> {}\n(", vals.len()).expect("write");
    for v in vals {
        writeln!(out, "{}", fmt(v)).expect("write");
    }
    write!(out, ")").expect("write");
}

fn vec_str(v: &Vector3<f64>) -> String {
    format!("({:.17e} {:.17e} {:.17e})", v.x, v.y, v.z)
}

/// Writes `0/<name>` with the cell values and conditions; `scalar` fields take the x component.
fn write_field(
    case: &Path,
    name: &str,
    scalar: bool,
    mesh: &PolyMesh,
    g: &Geometry,
    cells: &[Vector3<f64>],
    bcs: &[Bc],
) {
    let class = if scalar {
        "volScalarField"
    } else {
        "volVectorField"
    };
    let mut s = format!(
        "FoamFile\n{{\n    version 2.0;\n    format ascii;\n    class {class};\n    object {name};\n}}\n\
         dimensions [0 1 -1 0 0 0 0];\ninternalField "
    );
    if scalar {
        list(&mut s, "scalar", cells, |v| format!("{:.17e}", v.x));
    } else {
        list(&mut s, "vector", cells, vec_str);
    }
    s.push_str(";\nboundaryField\n{\n");
    for (p, bc) in mesh.patches.iter().zip(bcs) {
        write!(s, "    {}\n    {{\n", p.name).expect("write");
        match bc {
            Bc::ZeroGradient => s.push_str("        type zeroGradient;\n"),
            Bc::NoSlip if scalar => {
                s.push_str("        type fixedValue;\n        value uniform 0;\n")
            }
            Bc::NoSlip => s.push_str("        type noSlip;\n"),
            Bc::Symmetry => s.push_str("        type symmetry;\n"),
            Bc::SymmetryPlane => s.push_str("        type symmetryPlane;\n"),
            Bc::Wedge => s.push_str("        type wedge;\n"),
            Bc::Empty => s.push_str("        type empty;\n"),
            Bc::Cyclic => s.push_str("        type cyclic;\n"),
            Bc::Fixed(fun) => {
                s.push_str("        type fixedValue;\n        value ");
                let vals: Vec<Vector3<f64>> = (p.start..p.start + p.size)
                    .map(|f| fun(&g.face_centres[f]))
                    .collect();
                if scalar {
                    list(&mut s, "scalar", &vals, |v| format!("{:.17e}", v.x));
                } else {
                    list(&mut s, "vector", &vals, vec_str);
                }
                s.push_str(";\n");
            }
        }
        s.push_str("    }\n");
    }
    s.push_str("}\n");
    std::fs::create_dir_all(case.join("0")).expect("mkdir 0");
    std::fs::write(case.join("0").join(name), s).expect("write field");
}

/// The `Name`d PointData array (or the Points array for `None`) of a foamToVTK ASCII .vtu file.
fn vtu_array(text: &str, section: &str, name: &str) -> Vec<f64> {
    let sec = text
        .find(section)
        .unwrap_or_else(|| panic!("no {section} in vtu"));
    let key = format!("Name='{name}'");
    let at = sec
        + text[sec..]
            .find(&key)
            .unwrap_or_else(|| panic!("no {name} in {section}"));
    let start = at + text[at..].find('>').expect("tag end") + 1;
    let end = start + text[start..].find("</DataArray>").expect("array end");
    text[start..end]
        .split_whitespace()
        .map(|w| w.parse::<f64>().unwrap_or_else(|e| panic!("{w}: {e}")))
        .collect()
}

/// Our point values of U and s against foamToVTK's; returns the largest relative deviations seen.
fn compare(case: &Path, bcs_u: &[Bc], bcs_s: &[Bc]) -> (f64, f64) {
    let mesh = read_polymesh(&case.join("constant/polyMesh")).unwrap_or_else(|e| panic!("{e}"));
    let g = Geometry::new(&mesh);
    let cu: Vec<Vector3<f64>> = g.cell_centres.iter().map(u_cell).collect();
    let cs: Vec<Vector3<f64>> = g
        .cell_centres
        .iter()
        .map(|x| Vector3::new(s_cell(x), 0.0, 0.0))
        .collect();
    write_field(case, "U", false, &mesh, &g, &cu, bcs_u);
    write_field(case, "s", true, &mesh, &g, &cs, bcs_s);
    foam_run_ok(
        case,
        "foamToVTK -ascii -time 0 -fields '(U s)' -no-boundary",
    );
    let name = case
        .file_name()
        .expect("name")
        .to_string_lossy()
        .to_string();
    let vtu = case.join(format!("VTK/{name}_0/internal.vtu"));
    let text = std::fs::read_to_string(&vtu).unwrap_or_else(|e| panic!("{}: {e}", vtu.display()));

    let vpi = VolPointInterpolation::new(&mesh, &g).unwrap_or_else(|e| panic!("{e}"));
    let fu = face_values(&mesh, &g, &cu, bcs_u);
    // A scalar is its own reflection: symmetry faces take the cell value.
    let bcs_s_faces: Vec<Bc> = bcs_s
        .iter()
        .map(|bc| match bc {
            Bc::Symmetry | Bc::SymmetryPlane | Bc::Wedge => Bc::ZeroGradient,
            other => *other,
        })
        .collect();
    let fs: Vec<Vec<f64>> = face_values(&mesh, &g, &cs, &bcs_s_faces)
        .iter()
        .map(|p| p.iter().map(|v| v.x).collect())
        .collect();
    let fu_ref: Vec<&[Vector3<f64>]> = fu.iter().map(|v| v.as_slice()).collect();
    let fs_ref: Vec<&[f64]> = fs.iter().map(|v| v.as_slice()).collect();
    let cs_x: Vec<f64> = cs.iter().map(|v| v.x).collect();
    let np = mesh.n_points();
    let mut pu = vec![Vector3::zeros(); np];
    let mut ps = vec![0.0; np];
    vpi.interpolate(&cu, &fu_ref, &mut pu)
        .unwrap_or_else(|e| panic!("{e}"));
    vpi.interpolate(&cs_x, &fs_ref, &mut ps)
        .unwrap_or_else(|e| panic!("{e}"));

    // The first points of the VTK mesh are the mesh points (decomposed polyhedra add centres after).
    let pts = vtu_array(&text, "<Points>", "Points");
    assert!(
        pts.len() >= 3 * np,
        "{} point coordinates for {np} points",
        pts.len()
    );
    for (p, x) in mesh.points.iter().enumerate() {
        for k in 0..3 {
            let b = pts[3 * p + k];
            assert!(
                (x[k] - b).abs() <= 5.1e-6 * b.abs() + 1e-12,
                "point {p}: {x:?} vs {b}"
            );
        }
    }
    let vu = vtu_array(&text, "<PointData>", "U");
    let vs = vtu_array(&text, "<PointData>", "s");
    let umax = pu.iter().map(|v| v.amax()).fold(0.0, f64::max);
    let smax = ps.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let (mut ru, mut rs) = (0.0f64, 0.0f64);
    for p in 0..np {
        for k in 0..3 {
            let (a, b) = (pu[p][k], vu[3 * p + k]);
            assert!(
                (a - b).abs() <= 5.1e-6 * b.abs() + 1e-12 * umax,
                "{name}: U at point {p} {:?}: ours {a:.9e}, foamToVTK {b:.6e} (component {k}); weights {:?}",
                mesh.points[p],
                vpi.weights(p)
            );
            // Relative figures only where the printed value is not round-off about zero.
            if b.abs() > 1e-9 * umax {
                ru = ru.max((a - b).abs() / b.abs());
            }
        }
        let (a, b) = (ps[p], vs[p]);
        assert!(
            (a - b).abs() <= 5.1e-6 * b.abs() + 1e-12 * smax,
            "{name}: s at point {p}: ours {a:.9e}, foamToVTK {b:.6e}"
        );
        if b.abs() > 1e-9 * smax {
            rs = rs.max((a - b).abs() / b.abs());
        }
    }
    println!("{name}: {np} points, largest relative deviation U {ru:.2e}, s {rs:.2e}");
    let (du, ds) = probes(case, &mesh, &g, &cu, &cs_x, &pu, &ps);
    basic_gradient(case, &mesh, &g, bcs_u);
    println!(
        "{name}: cellPoint at probes, largest deviation over the field's largest value: U {du:.2e}, s {ds:.2e}"
    );
    (ru, rs)
}

/// The first list of numbers of `internalField` in an OpenFOAM field file.
fn internal_field(file: &Path, width: usize) -> Vec<f64> {
    use coarsefoam::foam::Item;
    let f = coarsefoam::foam::read_file(file).unwrap_or_else(|e| panic!("{e}"));
    let e = f.body.get("internalField").expect("internalField");
    let items = e.stream().unwrap_or_else(|e| panic!("{e}"));
    let list = items
        .iter()
        .find_map(|it| match it {
            Item::List(l) => Some(l),
            _ => None,
        })
        .expect("a nonuniform list");
    if width == 1 {
        list.to_scalars()
    } else {
        list.to_tuples(width)
    }
    .expect("numbers")
}

/// `basic`'s Gauss linear gradient of a zero-gradient cell field (constraint patches keep their
/// type) against `postProcess -func grad(...)` (17 digits) on the same fields: scalar and vector.
fn basic_gradient(case: &Path, mesh: &PolyMesh, g: &Geometry, bcs: &[Bc]) {
    use coarsefoam::cloud::mppic::averaging::{Average, AveragingKind, AveragingMesh};
    let zg: Vec<Bc> = bcs
        .iter()
        .map(|bc| match bc {
            Bc::Symmetry | Bc::SymmetryPlane | Bc::Wedge | Bc::Empty | Bc::Cyclic => *bc,
            _ => Bc::ZeroGradient,
        })
        .collect();
    let cu: Vec<Vector3<f64>> = g.cell_centres.iter().map(u_cell).collect();
    let cs: Vec<Vector3<f64>> = g
        .cell_centres
        .iter()
        .map(|x| Vector3::new(s_cell(x), 0.0, 0.0))
        .collect();
    write_field(case, "V", false, mesh, g, &cu, &zg);
    write_field(case, "G", true, mesh, g, &cs, &zg);
    foam_run_ok(case, "postProcess -time 0 -funcs '(grad(G) grad(V))'");
    let og = internal_field(&case.join("0/grad(G)"), 3);
    let ov = internal_field(&case.join("0/grad(V)"), 9);
    let tracker = Tracker::new(mesh, g);
    let am =
        AveragingMesh::new(AveragingKind::Basic, mesh, g, tracker.base_points()).expect("basic");
    let mut a = Average::<f64>::new(&am);
    let mut v = Average::<Vector3<f64>>::new(&am);
    for c in 0..mesh.n_cells() {
        a.fields_mut()[0][c] = cs[c].x;
        v.fields_mut()[0][c] = cu[c];
    }
    a.average(&am);
    v.average(&am);
    let gmax = og.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let vmax = ov.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let (mut eg, mut ev) = (0.0f64, 0.0f64);
    for c in 0..mesh.n_cells() {
        let b = tracker.centre_state(c);
        let gs = a.interpolate_grad(&am, &b);
        let gv = v.interpolate_grad(&am, &b);
        for i in 0..3 {
            eg = eg.max((gs[i] - og[3 * c + i]).abs() / gmax);
            for j in 0..3 {
                ev = ev.max((gv[(i, j)] - ov[9 * c + 3 * i + j]).abs() / vmax);
            }
        }
        assert!(
            eg <= 1e-13 && ev <= 1e-13,
            "cell {c}: grad(G) ours {gs:?} OpenFOAM {:?}; grad(V) ours {gv:?} OpenFOAM {:?}",
            &og[3 * c..3 * c + 3],
            &ov[9 * c..9 * c + 9]
        );
    }
    let name = case
        .file_name()
        .expect("name")
        .to_string_lossy()
        .to_string();
    println!(
        "{name}: basic gradient vs fvc::grad, largest deviation over the largest gradient: scalar {eg:.2e}, vector {ev:.2e}"
    );
}

/// The last line of a probes output file: the values after the time, parentheses removed.
fn probe_values(file: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let last = text
        .lines()
        .rfind(|l| !l.starts_with('#') && !l.trim().is_empty())
        .expect("values");
    last.replace(['(', ')'], " ")
        .split_whitespace()
        .skip(1)
        .map(|w| w.parse::<f64>().unwrap_or_else(|e| panic!("{w}: {e}")))
        .collect()
}

/// `cellPoint` at points inside the cells (halfway from the centre to the first face's centre), by
/// OpenFOAM's `probes` (`interpolationScheme cellPoint`; 17 digits: v1912's probes take the
/// controlDict's `writePrecision`, which is overridden here) and by us (`Tracker::locate`, then
/// [`cell_point`] with our point values). Both use v1912's tets; the two codes find the barycentric
/// coordinates differently, so they agree to round-off, not bit for bit. Returns the largest
/// deviations relative to the fields' largest values.
fn probes(
    case: &Path,
    mesh: &PolyMesh,
    g: &Geometry,
    cu: &[Vector3<f64>],
    cs: &[f64],
    pu: &[Vector3<f64>],
    ps: &[f64],
) -> (f64, f64) {
    let cf = coarsefoam::mesh::addressing::cell_faces(mesh);
    let stride = mesh.n_cells().div_ceil(300);
    let locs: Vec<Vector3<f64>> = (0..mesh.n_cells())
        .step_by(stride)
        .map(|c| 0.5 * g.cell_centres[c] + 0.5 * g.face_centres[cf.get(c)[0]])
        .collect();
    let mut list = String::new();
    for x in &locs {
        write!(list, "({:.17e} {:.17e} {:.17e}) ", x.x, x.y, x.z).expect("write");
    }
    let cd = case.join("system/controlDict");
    let mut text = std::fs::read_to_string(&cd).expect("controlDict");
    write!(
        text,
        "\nwritePrecision 17;\nfunctions\n{{\n    interpProbes\n    {{\n        type probes;\n        libs (\"libsampling.so\");\n        \
         fields (U s);\n        interpolationScheme cellPoint;\n        writePrecision 17;\n        \
         probeLocations ({list});\n    }}\n}}\n"
    )
    .expect("write");
    std::fs::write(&cd, text).expect("controlDict");
    let _ = std::fs::remove_dir_all(case.join("postProcessing"));
    foam_run_ok(case, "postProcess -time 0 -fields '(U s)'");
    let fu = probe_values(&case.join("postProcessing/interpProbes/0/U"));
    let fs = probe_values(&case.join("postProcessing/interpProbes/0/s"));
    assert_eq!(fu.len(), 3 * locs.len());
    assert_eq!(fs.len(), locs.len());
    let tracker = Tracker::new(mesh, g);
    let tris = TetTris::new(mesh, tracker.base_points());
    let umax = pu.iter().chain(cu).map(|v| v.amax()).fold(0.0, f64::max);
    let smax = ps.iter().chain(cs).map(|v| v.abs()).fold(0.0, f64::max);
    let (mut du, mut ds) = (0.0f64, 0.0f64);
    for (i, x) in locs.iter().enumerate() {
        let b = tracker
            .locate(*x, None)
            .unwrap_or_else(|| panic!("probe {i} at {x:?} not found"));
        let u = cell_point(&tris, cu, pu, &b);
        let sv = cell_point(&tris, cs, ps, &b);
        for k in 0..3 {
            du = du.max((u[k] - fu[3 * i + k]).abs() / umax);
        }
        ds = ds.max((sv - fs[i]).abs() / smax);
        assert!(
            du <= 1e-13 && ds <= 1e-13,
            "probe {i} at {x:?} (cell {}): U ours {u:?} OpenFOAM {:?}; s ours {sv} OpenFOAM {}",
            b.cell,
            &fu[3 * i..3 * i + 3],
            fs[i]
        );
    }
    (du, ds)
}

fn minimal_system(case: &Path) {
    let sys = case.join("system");
    std::fs::create_dir_all(&sys).expect("mkdir system");
    let head = |class: &str, obj: &str| {
        format!(
            "FoamFile\n{{\n    version 2.0;\n    format ascii;\n    class {class};\n    object {obj};\n}}\n"
        )
    };
    std::fs::write(
        sys.join("controlDict"),
        head("dictionary", "controlDict")
            + "application icoFoam;\nstartFrom startTime;\nstartTime 0;\nstopAt endTime;\nendTime 1;\n\
               deltaT 1;\nwriteControl timeStep;\nwriteInterval 1;\nwriteFormat ascii;\n\
               writePrecision 17;\ntimeFormat general;\ntimePrecision 6;\n",
    )
    .expect("controlDict");
    std::fs::write(
        sys.join("fvSchemes"),
        head("dictionary", "fvSchemes")
            + "ddtSchemes { default Euler; }\ngradSchemes { default Gauss linear; }\n\
               divSchemes { default none; }\nlaplacianSchemes { default Gauss linear corrected; }\n\
               interpolationSchemes { default linear; }\nsnGradSchemes { default corrected; }\n",
    )
    .expect("fvSchemes");
    std::fs::write(sys.join("fvSolution"), head("dictionary", "fvSolution")).expect("fvSolution");
}

/// A graded skewed hex box whose two symmetry planes, z = 0 and y = 0.3 z, meet along the x axis
/// at an angle other than 90 degrees (so that the corner constraint there is not implied by the two
/// planes' own evaluations). Patch order: xmin wall, xmax patch, ymin symmetryPlane, zmin symmetryPlane, ymax
/// wall, zmax patch.
fn box_case(name: &str) -> std::path::PathBuf {
    let case = scratch(name);
    minimal_system(&case);
    let dict = "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class dictionary;\n    object blockMeshDict;\n}\n\
        scale 1;\n\
        vertices ((0 0 0) (1 0 0) (1.1 0.8 0) (0 0.8 0) (0 0.18 0.6) (1.05 0.195 0.65) (1.2 0.9 0.7) (-0.1 0.85 0.65));\n\
        blocks (hex (0 1 2 3 4 5 6 7) (5 4 6) simpleGrading (3 0.5 2));\n\
        edges ();\n\
        boundary (\n\
          xmin { type wall; faces ((0 4 7 3)); }\n\
          xmax { type patch; faces ((1 2 6 5)); }\n\
          ymin { type symmetryPlane; faces ((0 1 5 4)); }\n\
          zmin { type symmetryPlane; faces ((0 3 2 1)); }\n\
          ymax { type wall; faces ((3 7 6 2)); }\n\
          zmax { type patch; faces ((4 5 6 7)); }\n\
        );\n";
    std::fs::write(case.join("system/blockMeshDict"), dict).expect("blockMeshDict");
    foam_run_ok(&case, "blockMesh");
    case
}

const BOX_U: [Bc; 6] = [
    Bc::Fixed(wall_u),
    Bc::ZeroGradient,
    Bc::SymmetryPlane,
    Bc::SymmetryPlane,
    Bc::NoSlip,
    Bc::Fixed(uniform_u),
];
const BOX_S: [Bc; 6] = [
    Bc::Fixed(wall_s),
    Bc::ZeroGradient,
    Bc::SymmetryPlane,
    Bc::SymmetryPlane,
    Bc::NoSlip,
    Bc::ZeroGradient,
];

#[test]
fn column_tutorial_mesh() {
    let src = tutorials().join("lagrangian/MPPICFoam/column");
    let case = scratch("interp_column");
    copy_tree(&src.join("system"), &case.join("system"));
    foam_run_ok(&case, "blockMesh");
    // The tutorial's patches: sides (symmetry), top and bottom (walls, noSlip in the tutorial; the
    // bottom here has a non-zero fixed value so that wall points are tested with non-zero data).
    let u = [Bc::Symmetry, Bc::NoSlip, Bc::Fixed(wall_u)];
    let s = [Bc::Symmetry, Bc::Fixed(wall_s), Bc::ZeroGradient];
    compare(&case, &u, &s);
}

#[test]
fn goldschmidt_tutorial_mesh() {
    // 1 x 15 x 45 cells: walls, a symmetry pair (frontAndBack) meeting the walls, top and bottom.
    let src = tutorials().join("lagrangian/MPPICFoam/Goldschmidt");
    let case = scratch("interp_goldschmidt");
    copy_tree(&src.join("system"), &case.join("system"));
    foam_run_ok(&case, "blockMesh");
    let mesh = read_polymesh(&case.join("constant/polyMesh")).unwrap_or_else(|e| panic!("{e}"));
    let by_name = |u: bool| -> Vec<Bc> {
        mesh.patches
            .iter()
            .map(|p| match p.name.as_str() {
                "walls" => Bc::NoSlip,
                "frontAndBack" => Bc::Symmetry,
                "bottom" if u => Bc::Fixed(wall_u),
                "bottom" => Bc::Fixed(wall_s),
                "top" => Bc::ZeroGradient,
                other => panic!("unexpected patch {other}"),
            })
            .collect()
    };
    compare(&case, &by_name(true), &by_name(false));
}

#[test]
fn graded_box_with_symmetry_planes() {
    let case = box_case("interp_box");
    compare(&case, &BOX_U, &BOX_S);
}

#[test]
fn wedge_mesh() {
    // An axisymmetric 5-degree wedge (axis x, collapsed to an empty patch of no faces): wedge
    // points are projected on the wedge plane; on the axis the two wedges leave the axis direction.
    let case = scratch("interp_wedge");
    minimal_system(&case);
    let dict = "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class dictionary;\n    object blockMeshDict;\n}\n\
        scale 1;\n\
        vertices ((0 0 0) (1 0 0) (1 0.5 -0.0218) (0 0.5 -0.0218) (1 0.5 0.0218) (0 0.5 0.0218));\n\
        blocks (hex (0 1 2 3 0 1 4 5) (6 5 1) simpleGrading (2 0.5 1));\n\
        edges ();\n\
        boundary (\n\
          front { type wedge; faces ((0 1 4 5)); }\n\
          back { type wedge; faces ((0 3 2 1)); }\n\
          wall { type wall; faces ((3 5 4 2)); }\n\
          inlet { type patch; faces ((0 5 3 0)); }\n\
          outlet { type patch; faces ((1 2 4 1)); }\n\
          axis { type empty; faces ((0 1 1 0)); }\n\
        );\n";
    std::fs::write(case.join("system/blockMeshDict"), dict).expect("blockMeshDict");
    foam_run_ok(&case, "blockMesh");
    let u = [
        Bc::Wedge,
        Bc::Wedge,
        Bc::Fixed(wall_u),
        Bc::Fixed(uniform_u),
        Bc::ZeroGradient,
        Bc::Empty,
    ];
    let s = [
        Bc::Wedge,
        Bc::Wedge,
        Bc::NoSlip,
        Bc::Fixed(wall_s),
        Bc::ZeroGradient,
        Bc::Empty,
    ];
    compare(&case, &u, &s);
}

#[test]
fn poly_dual_mesh() {
    let case = box_case("interp_dual");
    foam_run_ok(&case, "polyDualMesh 60 -overwrite");
    let mesh = read_polymesh(&case.join("constant/polyMesh")).unwrap_or_else(|e| panic!("{e}"));
    // The dual has polyhedral cells (more than six faces).
    let cf = coarsefoam::mesh::addressing::cell_faces(&mesh);
    assert!((0..cf.len()).any(|c| cf.get(c).len() > 6));
    assert_eq!(mesh.patches.len(), 6);
    compare(&case, &BOX_U, &BOX_S);
}

#[test]
fn sheared_box_periodic_in_two_directions() {
    // A graded, sheared box whose x faces and z faces are translates of each other (pairs
    // xmin/xmax and zmin/zmax, separations (1, 0.1, 0.05) and (0.05, 0.15, 0.6)): points on one
    // pair, on both (the 4-point groups along the y edges) and on the walls' edges with a pair.
    let case = scratch("interp_periodic");
    minimal_system(&case);
    let dict = "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class dictionary;\n    object blockMeshDict;\n}\n\
        scale 1;\n\
        vertices ((0 0 0) (1 0.1 0.05) (1.02 0.9 0.1) (0.02 0.8 0.05) (0.05 0.15 0.6) (1.05 0.25 0.65) (1.07 1.05 0.7) (0.07 0.95 0.65));\n\
        blocks (hex (0 1 2 3 4 5 6 7) (5 4 6) simpleGrading (3 0.5 2));\n\
        edges ();\n\
        boundary (\n\
          xmin { type cyclic; neighbourPatch xmax; faces ((0 4 7 3)); }\n\
          xmax { type cyclic; neighbourPatch xmin; faces ((1 2 6 5)); }\n\
          ymin { type wall; faces ((0 1 5 4)); }\n\
          ymax { type wall; faces ((3 7 6 2)); }\n\
          zmin { type cyclic; neighbourPatch zmax; faces ((0 3 2 1)); }\n\
          zmax { type cyclic; neighbourPatch zmin; faces ((4 5 6 7)); }\n\
        );\n";
    std::fs::write(case.join("system/blockMeshDict"), dict).expect("blockMeshDict");
    foam_run_ok(&case, "blockMesh");
    let mesh = read_polymesh(&case.join("constant/polyMesh")).unwrap_or_else(|e| panic!("{e}"));
    let groups = coarsefoam::mesh::coupled::point_groups(&mesh);
    assert!(groups.iter().any(|g| g.len() == 4), "4-point groups");
    let u = [
        Bc::Cyclic,
        Bc::Cyclic,
        Bc::Fixed(wall_u),
        Bc::NoSlip,
        Bc::Cyclic,
        Bc::Cyclic,
    ];
    let s = [
        Bc::Cyclic,
        Bc::Cyclic,
        Bc::Fixed(wall_s),
        Bc::ZeroGradient,
        Bc::Cyclic,
        Bc::Cyclic,
    ];
    compare(&case, &u, &s);
}

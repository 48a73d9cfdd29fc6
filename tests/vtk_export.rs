//! VTK export: hand-built meshes written as `.vtu`, read back with vtkio (cell types, connectivity,
//! counts, volumes) and checked by ParaView (`scripts/paraview-check.py` under xvfb-run), which must
//! agree on the number of cells and the total volume and see no inverted cell.

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use coarsefoam::mesh::{CompactLists, Patch, PolyMesh};
use coarsefoam::vtk::{self, FieldData};
use nalgebra::Vector3;
use vtkio::model::{Attribute, CellType, DataSet, IOBuffer, Piece, VertexNumbers, Vtk};

type V3 = Vector3<f64>;

/// Builds a polyMesh in OpenFOAM's conventions from cells given as faces of point labels (any
/// orientation; every cell convex): faces are turned to point out of their owner by geometry,
/// internal faces (shared by two cells) come first in upper-triangular order, then boundary faces by
/// patch (`patch_of(cell)` gives the patch of a cell's boundary faces).
fn build(
    points: Vec<V3>,
    cells: &[Vec<Vec<usize>>],
    patch_names: &[&str],
    patch_of: impl Fn(usize) -> usize,
) -> PolyMesh {
    let newell = |f: &[usize]| -> V3 {
        let mut n = V3::zeros();
        for i in 0..f.len() {
            n += points[f[i]].cross(&points[f[(i + 1) % f.len()]]);
        }
        n
    };
    let mut by_key: HashMap<Vec<usize>, Vec<(usize, Vec<usize>)>> = HashMap::new();
    for (c, faces) in cells.iter().enumerate() {
        let mut pts: Vec<usize> = faces.iter().flatten().copied().collect();
        pts.sort_unstable();
        pts.dedup();
        let centroid = pts.iter().map(|&p| points[p]).sum::<V3>() / pts.len() as f64;
        for f in faces {
            let fc = f.iter().map(|&p| points[p]).sum::<V3>() / f.len() as f64;
            let mut f = f.clone();
            if newell(&f).dot(&(fc - centroid)) < 0.0 {
                f.reverse();
            }
            let mut key = f.clone();
            key.sort_unstable();
            by_key.entry(key).or_default().push((c, f));
        }
    }
    let mut internal = Vec::new();
    let mut boundary = Vec::new();
    for (_, v) in by_key {
        match v.len() {
            1 => boundary.push((patch_of(v[0].0), v[0].0, v[0].1.clone())),
            2 => {
                let (a, b) = if v[0].0 < v[1].0 {
                    (&v[0], &v[1])
                } else {
                    (&v[1], &v[0])
                };
                internal.push((a.0, b.0, a.1.clone()));
            }
            n => panic!("face shared by {n} cells"),
        }
    }
    internal.sort();
    boundary.sort();
    let mut mesh = PolyMesh {
        points,
        faces: CompactLists::new(),
        ..Default::default()
    };
    for (o, n, f) in &internal {
        mesh.faces.push(f);
        mesh.owner.push(*o);
        mesh.neighbour.push(*n);
    }
    for (i, name) in patch_names.iter().enumerate() {
        let start = mesh.faces.len();
        for (_, o, f) in boundary.iter().filter(|b| b.0 == i) {
            mesh.faces.push(f);
            mesh.owner.push(*o);
        }
        mesh.patches.push(Patch {
            name: name.to_string(),
            kind: "wall".into(),
            start,
            size: mesh.faces.len() - start,
            in_groups: vec![],
            extra: Default::default(),
        });
    }
    mesh
}

/// The six faces of a box cell from its 8 corners (x fastest, then y, then z).
fn box_faces(c: [usize; 8]) -> Vec<Vec<usize>> {
    vec![
        vec![c[0], c[1], c[3], c[2]],
        vec![c[4], c[5], c[7], c[6]],
        vec![c[0], c[1], c[5], c[4]],
        vec![c[2], c[3], c[7], c[6]],
        vec![c[0], c[2], c[6], c[4]],
        vec![c[1], c[3], c[7], c[5]],
    ]
}

/// An nx x ny x nz block of cubes of side h.
fn hex_block(nx: usize, ny: usize, nz: usize, h: f64) -> PolyMesh {
    let id = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
    let mut points = Vec::new();
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                points.push(V3::new(i as f64 * h, j as f64 * h, k as f64 * h));
            }
        }
    }
    let mut cells = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                cells.push(box_faces([
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i, j + 1, k),
                    id(i + 1, j + 1, k),
                    id(i, j, k + 1),
                    id(i + 1, j, k + 1),
                    id(i, j + 1, k + 1),
                    id(i + 1, j + 1, k + 1),
                ]));
            }
        }
    }
    build(points, &cells, &["walls"], |_| 0)
}

/// Exact volumes of the cells of [`mixed_mesh`] (m^3).
fn mixed_volumes() -> Vec<f64> {
    vec![
        1.0,                           // hex: unit cube
        1.0 / 6.0,                     // pyramid: unit base, height 1/2
        0.25,                          // wedge: triangle of base 1 and height 1/2, length 1
        1.0 / 12.0,                    // tet: see points
        1.0,                           // polyhedron: unit cube with two edges split
        1.5 * 3f64.sqrt() * 0.5 * 0.5, // hexagonal prism: (3 sqrt 3 / 2) r^2, r = 1/2, height 1
    ]
}

/// A hex, a pyramid on its +x face, a wedge (roof) on its +z face, a tet under the pyramid, a
/// polyhedron on its -x face (a unit cube with two edges split, so four pentagonal faces) and, apart,
/// a hexagonal prism (two hexagonal faces). Internal faces: hex-pyramid, hex-wedge, hex-polyhedron,
/// pyramid-tet.
fn mixed_mesh() -> PolyMesh {
    let mut p: Vec<V3> = Vec::new();
    let mut add = |x: f64, y: f64, z: f64| {
        p.push(V3::new(x, y, z));
        p.len() - 1
    };
    // Unit cube corners, x fastest.
    let c: Vec<usize> = (0..8)
        .map(|i| add((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
        .collect();
    let apex = add(1.5, 0.5, 0.5);
    let r0 = add(0.0, 0.5, 1.5);
    let r1 = add(1.0, 0.5, 1.5);
    let t = add(1.5, 0.5, -0.5);
    // Polyhedron corners at x = -1 (same y, z as c[0], c[2], c[4], c[6]) and two edge midpoints.
    let m0 = add(-1.0, 0.0, 0.0);
    let m2 = add(-1.0, 1.0, 0.0);
    let m4 = add(-1.0, 0.0, 1.0);
    let m6 = add(-1.0, 1.0, 1.0);
    let e_low = add(-0.5, 0.0, 0.0); // on the edge y = 0, z = 0
    let e_high = add(-0.5, 1.0, 1.0); // on the edge y = 1, z = 1
    // Hexagonal prism around (0.5, 3, z), radius 1/2.
    let ring: Vec<(usize, usize)> = (0..6)
        .map(|k| {
            let a = std::f64::consts::PI / 3.0 * k as f64;
            let (x, y) = (0.5 + 0.5 * a.cos(), 3.0 + 0.5 * a.sin());
            (add(x, y, 0.0), add(x, y, 1.0))
        })
        .collect();

    let hex = box_faces([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
    let pyramid = vec![
        vec![c[1], c[3], c[7], c[5]],
        vec![c[1], c[3], apex],
        vec![c[3], c[7], apex],
        vec![c[7], c[5], apex],
        vec![c[5], c[1], apex],
    ];
    let wedge = vec![
        vec![c[4], c[5], c[7], c[6]],
        vec![c[4], c[6], r0],
        vec![c[5], c[7], r1],
        vec![c[4], c[5], r1, r0],
        vec![c[6], c[7], r1, r0],
    ];
    let tet = vec![
        vec![c[1], c[3], apex],
        vec![c[1], c[3], t],
        vec![c[1], apex, t],
        vec![c[3], apex, t],
    ];
    let poly = vec![
        vec![c[0], c[2], c[6], c[4]],     // x = 0, shared with the hex
        vec![m0, m2, m6, m4],             // x = -1
        vec![m0, e_low, c[0], c[4], m4],  // y = 0
        vec![m2, c[2], c[6], e_high, m6], // y = 1
        vec![m0, e_low, c[0], c[2], m2],  // z = 0
        vec![m4, c[4], c[6], e_high, m6], // z = 1
    ];
    let mut prism = vec![
        ring.iter().map(|r| r.0).collect::<Vec<_>>(),
        ring.iter().map(|r| r.1).collect::<Vec<_>>(),
    ];
    for k in 0..6 {
        let (a, b) = (ring[k], ring[(k + 1) % 6]);
        prism.push(vec![a.0, b.0, b.1, a.1]);
    }
    build(
        p,
        &[hex, pyramid, wedge, tet, poly, prism],
        &["walls", "prism"],
        |c| usize::from(c == 5),
    )
}

// VTK's faces of each cell type, right-hand normals pointing out (from the VTK file-format
// documentation); used to compute the volume of a cell read back from the file.
fn vtk_faces(kind: CellType) -> Vec<Vec<usize>> {
    let v = |s: &[&[usize]]| s.iter().map(|f| f.to_vec()).collect();
    match kind {
        CellType::Tetra => v(&[&[0, 2, 1], &[0, 1, 3], &[1, 2, 3], &[2, 0, 3]]),
        CellType::Pyramid => v(&[
            &[0, 3, 2, 1],
            &[0, 1, 4],
            &[1, 2, 4],
            &[2, 3, 4],
            &[3, 0, 4],
        ]),
        CellType::Wedge => v(&[
            &[0, 1, 2],
            &[3, 5, 4],
            &[0, 3, 4, 1],
            &[1, 4, 5, 2],
            &[2, 5, 3, 0],
        ]),
        CellType::Hexahedron => v(&[
            &[0, 3, 2, 1],
            &[4, 5, 6, 7],
            &[0, 1, 5, 4],
            &[1, 2, 6, 5],
            &[2, 3, 7, 6],
            &[3, 0, 4, 7],
        ]),
        other => panic!("unexpected VTK cell type {other:?}"),
    }
}

/// Volume enclosed by outward faces (divergence theorem over a fan of triangles per face).
fn closed_volume(points: &[V3], faces: &[Vec<usize>]) -> f64 {
    let mut v = 0.0;
    for f in faces {
        let m = f.iter().map(|&p| points[p]).sum::<V3>() / f.len() as f64;
        for i in 0..f.len() {
            let (a, b) = (points[f[i]], points[f[(i + 1) % f.len()]]);
            v += m.dot(&a.cross(&b)) / 6.0;
        }
    }
    v
}

/// What was read back from a `.vtu`.
struct Vtu {
    points: Vec<V3>,
    cells: Vec<(CellType, Vec<usize>)>,
    cell_id: Vec<usize>,
    arrays: HashMap<String, Vec<f64>>,
}

/// Write options whose files vtkio reads back (vtkio reads appended data in base64 only); the
/// default raw files of the same data go to ParaView.
fn base64() -> vtk::WriteOptions {
    vtk::WriteOptions {
        encoding: vtk::Encoding::Base64,
        ..Default::default()
    }
}

fn read_vtu(path: &Path) -> Vtu {
    let vtk =
        Vtk::import(path).unwrap_or_else(|e| panic!("vtkio cannot read {}: {e}", path.display()));
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("not an unstructured grid")
    };
    let Piece::Inline(piece) = pieces.into_iter().next().expect("one piece") else {
        panic!("piece not inline")
    };
    let pts: Vec<f64> = piece.points.cast_into().expect("points");
    let points = pts
        .chunks_exact(3)
        .map(|c| V3::new(c[0], c[1], c[2]))
        .collect();
    let VertexNumbers::XML {
        connectivity,
        offsets,
    } = piece.cells.cell_verts
    else {
        panic!("XML vertex numbers expected")
    };
    let mut start = 0usize;
    let mut cells = Vec::new();
    for (k, &end) in offsets.iter().enumerate() {
        let v = connectivity[start..end as usize]
            .iter()
            .map(|&i| i as usize)
            .collect();
        cells.push((piece.cells.types[k], v));
        start = end as usize;
    }
    let mut arrays = HashMap::new();
    for a in piece.data.cell {
        if let Attribute::DataArray(d) = a {
            let vals: Vec<f64> = match &d.data {
                IOBuffer::I64(v) => v.iter().map(|&x| x as f64).collect(),
                other => other.cast_into().expect("numeric array"),
            };
            arrays.insert(d.name.clone(), vals);
        }
    }
    let cell_id = arrays["cellID"].iter().map(|&x| x as usize).collect();
    Vtu {
        points,
        cells,
        cell_id,
        arrays,
    }
}

/// Checks every VTK cell against the mesh: native cells use exactly the mesh cell's faces (as point
/// sets), every piece has positive volume, and the pieces of each mesh cell add up to `volumes`.
fn check_vtu(vtu: &Vtu, mesh: &PolyMesh, volumes: &[f64]) {
    let n = mesh.n_cells();
    assert_eq!(vtu.cell_id.len(), vtu.cells.len());
    assert_eq!(
        &vtu.cell_id[..n],
        &(0..n).collect::<Vec<_>>()[..],
        "first n cells in mesh order"
    );
    let cf = coarsefoam::mesh::addressing::cell_faces(mesh);
    let mut sum = vec![0.0; n];
    for ((kind, verts), &c) in vtu.cells.iter().zip(&vtu.cell_id) {
        let faces: Vec<Vec<usize>> = vtk_faces(*kind)
            .iter()
            .map(|f| f.iter().map(|&i| verts[i]).collect())
            .collect();
        let v = closed_volume(&vtu.points, &faces);
        assert!(
            v > 0.0,
            "VTK cell {kind:?} {verts:?} of cell {c} has volume {v}"
        );
        sum[c] += v;
        if verts.iter().all(|&p| p < mesh.n_points()) {
            // A native cell: its faces are the mesh cell's faces.
            let key = |f: &[usize]| {
                let mut k = f.to_vec();
                k.sort_unstable();
                k
            };
            let mut ours: Vec<Vec<usize>> = faces.iter().map(|f| key(f)).collect();
            let mut mesh_faces: Vec<Vec<usize>> =
                cf.get(c).iter().map(|&f| key(mesh.faces.get(f))).collect();
            ours.sort();
            mesh_faces.sort();
            assert_eq!(ours, mesh_faces, "faces of cell {c}");
        }
    }
    // Against the given volumes and against the mesh module's (OpenFOAM's definition).
    let geometry = coarsefoam::mesh::Geometry::new(mesh);
    for c in 0..n {
        assert!(
            (sum[c] - volumes[c]).abs() <= 1e-12 * volumes[c],
            "cell {c}: decomposed volume {} vs {}",
            sum[c],
            volumes[c]
        );
        assert!(
            (sum[c] - geometry.cell_volumes[c]).abs() <= 1e-12 * volumes[c],
            "cell {c}: decomposed volume {} vs mesh geometry {}",
            sum[c],
            geometry.cell_volumes[c]
        );
    }
}

/// Runs `xvfb-run -a pvpython scripts/paraview-check.py ARGS`. Runs are serialised (and retried
/// twice when ParaView never reached its verdict) because concurrent `xvfb-run -a` can race for the
/// same display and die before the script starts; a verdict, good or bad, is never retried.
fn run_pvpython(args: &[&std::ffi::OsStr]) -> std::process::Output {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let mut last = None;
    for attempt in 0..3 {
        let out = Command::new("xvfb-run")
            .args(["-a", "pvpython"])
            .arg(script())
            .args(args)
            .output()
            .expect(
                "xvfb-run and pvpython must be installed (Debian paraview, xvfb; .ci/run does)",
            );
        // A display that went away (Xvfb lost: "bad X server connection") is the environment, not a
        // verdict: try again. Anything else with a verdict is the answer.
        let display_lost = String::from_utf8_lossy(&out.stderr).contains("bad X server connection");
        if String::from_utf8_lossy(&out.stdout).contains("PARAVIEW_RESULT") && !display_lost {
            return out;
        }
        eprintln!(
            "ParaView attempt {attempt} gave no verdict:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        last = Some(out);
    }
    last.expect("three attempts")
}

fn script() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scripts/paraview-check.py")
}

/// Runs the ParaView check; fails the test with ParaView's output if it disagrees. Returns stdout.
fn paraview_check(input: &Path, expect: &str, dir: &Path, png: Option<&Path>) -> String {
    let png_args: Vec<std::ffi::OsString> = match png {
        Some(p) => vec!["--png".into(), p.into()],
        None => vec![],
    };
    paraview_check_with(input, expect, dir, &png_args)
}

/// [`paraview_check`] with extra arguments for the script.
fn paraview_check_with(
    input: &Path,
    expect: &str,
    dir: &Path,
    extra: &[std::ffi::OsString],
) -> String {
    let json = dir.join(format!(
        "{}.expect.json",
        input.file_name().unwrap().to_string_lossy()
    ));
    std::fs::write(&json, expect).unwrap();
    let mut args = vec![input.as_os_str(), "--expect".as_ref(), json.as_os_str()];
    args.extend(extra.iter().map(|a| a.as_os_str()));
    let out = run_pvpython(&args);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let figures: Vec<&str> = stdout
        .lines()
        .filter(|l| !l.starts_with("PARAVIEW_RESULT"))
        .collect();
    println!("paraview on {}:\n{}", input.display(), figures.join("\n"));
    assert!(
        out.status.success(),
        "ParaView check failed on {}:\n{}\n{}",
        input.display(),
        stdout,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

#[test]
fn hex_block_roundtrip_and_paraview() {
    let dir = common::scratch("vtk_hex");
    let mesh = hex_block(3, 2, 2, 0.1);
    assert_eq!(mesh.n_cells(), 12);
    let p: Vec<f64> = (0..12).map(|c| c as f64 * 0.5).collect();
    let u: Vec<[f64; 3]> = (0..12).map(|c| [c as f64, -1.0, 2.0]).collect();
    let path = dir.join("hex.vtu");
    let fields = [
        ("p".into(), FieldData::Scalar(p.clone())),
        ("U".into(), FieldData::Vector(u.clone())),
    ];
    vtk::write_internal(&path, &mesh, &fields).unwrap();
    let twin = dir.join("hex-base64.vtu");
    vtk::write_internal_with(&twin, &mesh, &fields, &base64()).unwrap();
    let vtu = read_vtu(&twin);
    assert_eq!(vtu.points.len(), 4 * 3 * 3);
    assert_eq!(vtu.cells.len(), 12);
    assert!(vtu.cells.iter().all(|c| c.0 == CellType::Hexahedron));
    check_vtu(&vtu, &mesh, &[0.001; 12]);
    assert_eq!(vtu.arrays["p"], p);
    let flat: Vec<f64> = u.iter().flatten().copied().collect();
    assert_eq!(vtu.arrays["U"], flat);
    paraview_check(
        &path,
        r#"{"cells": 12, "vtk_cells": 12, "volume": 0.012, "rtol": 1e-12}"#,
        &dir,
        None,
    );
}

#[test]
fn mixed_mesh_roundtrip_and_paraview() {
    let dir = common::scratch("vtk_mixed");
    let mesh = mixed_mesh();
    assert_eq!(mesh.n_cells(), 6);
    assert_eq!(mesh.n_internal_faces(), 4);
    assert_eq!(mesh.n_points(), 30);
    let volumes = mixed_volumes();
    let p: Vec<f64> = (0..6).map(|c| 10.0 + c as f64).collect();
    let path = dir.join("mixed.vtu");
    let fields = [("p".into(), FieldData::Scalar(p.clone()))];
    vtk::write_internal(&path, &mesh, &fields).unwrap();
    let twin = dir.join("mixed-base64.vtu");
    vtk::write_internal_with(&twin, &mesh, &fields, &base64()).unwrap();
    let vtu = read_vtu(&twin);
    // Two added centre points; 4 native cells, 10 pieces for the polyhedron (2 quads, 4 pentagons
    // as quad + triangle) and 10 for the prism (6 quads, 2 hexagons as two quads).
    assert_eq!(vtu.points.len(), 32);
    assert_eq!(vtu.cells.len(), 24);
    let kinds: Vec<CellType> = vtu.cells[..4].iter().map(|c| c.0).collect();
    assert_eq!(
        kinds,
        [
            CellType::Hexahedron,
            CellType::Pyramid,
            CellType::Wedge,
            CellType::Tetra
        ]
    );
    let count = |c: usize| vtu.cell_id.iter().filter(|&&i| i == c).count();
    assert_eq!((0..6).map(count).collect::<Vec<_>>(), [1, 1, 1, 1, 10, 10]);
    let n_tets = vtu.cells.iter().filter(|c| c.0 == CellType::Tetra).count();
    assert_eq!(n_tets, 1 + 4, "the tet and one triangle per pentagon");
    check_vtu(&vtu, &mesh, &volumes);
    // Decomposed pieces carry their cell's value.
    for (k, &c) in vtu.cell_id.iter().enumerate() {
        assert_eq!(vtu.arrays["p"][k], p[c]);
    }
    let total: f64 = volumes.iter().sum();
    let expect =
        format!(r#"{{"cells": 6, "vtk_cells": 24, "volume": {total:.17e}, "rtol": 1e-12}}"#);
    let png = dir.join("mixed.png");
    paraview_check(&path, &expect, &dir, Some(&png));

    // Patches and a collection of two times.
    let patches = vtk::write_patches(&dir.join("mixed_0"), &mesh, &base64()).unwrap();
    assert_eq!(patches.len(), 2);
    let vtk = Vtk::import(&patches[1]).unwrap();
    let DataSet::PolyData { pieces, .. } = vtk.data else {
        panic!("poly data expected")
    };
    let Piece::Inline(pd) = &pieces[0] else {
        panic!("inline piece")
    };
    assert_eq!(pd.num_points(), 12);
    assert_eq!(pd.num_polys(), 8);
    // A patch face field, and the faceID array naming the mesh faces.
    let prism = &mesh.patches[1];
    let q: Vec<f64> = (0..prism.size).map(|i| 0.5 * i as f64).collect();
    let pq = dir.join("prism_q.vtp");
    vtk::write_patch(
        &pq,
        &mesh,
        1,
        &[("q".into(), FieldData::Scalar(q.clone()))],
        &base64(),
    )
    .unwrap();
    let vtk = Vtk::import(&pq).unwrap();
    let DataSet::PolyData { pieces, .. } = vtk.data else {
        panic!("poly data expected")
    };
    let Piece::Inline(pd) = &pieces[0] else {
        panic!("inline piece")
    };
    let arrays: HashMap<String, Vec<f64>> = pd
        .data
        .cell
        .iter()
        .filter_map(|a| match a {
            Attribute::DataArray(d) => Some((d.name.clone(), d.data.cast_into().unwrap())),
            _ => None,
        })
        .collect();
    assert_eq!(arrays["q"], q);
    let ids: Vec<f64> = (prism.start..prism.start + prism.size)
        .map(|f| f as f64)
        .collect();
    assert_eq!(arrays["faceID"], ids);
    assert!(vtk::write_patch(&pq, &mesh, 2, &[], &Default::default()).is_err());
    std::fs::copy(&path, dir.join("mixed_1.5.vtu")).unwrap();
    let pvd = dir.join("mixed.pvd");
    vtk::write_pvd(
        &pvd,
        &[(0.0, "mixed.vtu".into()), (1.5, "mixed_1.5.vtu".into())],
    )
    .unwrap();
    let out = paraview_check(&pvd, &expect, &dir, None);
    assert_eq!(
        out.lines().filter(|l| l.starts_with("pvd t=")).count(),
        2,
        "two time steps read:\n{out}"
    );
}

#[test]
fn wrong_field_length_is_an_error() {
    let dir = common::scratch("vtk_err");
    let mesh = hex_block(1, 1, 1, 1.0);
    let e = vtk::write_internal(
        &dir.join("x.vtu"),
        &mesh,
        &[("p".into(), FieldData::Scalar(vec![1.0, 2.0]))],
    )
    .unwrap_err();
    assert!(e.message.contains("'p' has 2 values"), "{e}");
    assert!(!dir.join("x.vtu").exists());
}

#[test]
fn paraview_check_fails_on_a_wrong_expectation() {
    // The check itself must be able to fail: the right mesh with a wrong volume and cell count.
    let dir = common::scratch("vtk_wrong");
    let mesh = hex_block(2, 1, 1, 1.0);
    let path = dir.join("two.vtu");
    vtk::write_internal(&path, &mesh, &[]).unwrap();
    for (args, what) in [
        (["--volume", "2.0001"], "volume"),
        (["--cells", "3"], "cells"),
    ] {
        let mut a = vec![path.as_os_str(), "--rtol".as_ref(), "1e-9".as_ref()];
        a.extend(args.iter().map(std::ffi::OsStr::new));
        let out = run_pvpython(&a);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(
            out.status.code(),
            Some(1),
            "wrong {what} accepted:\n{stdout}"
        );
        assert!(stdout.contains("MISMATCH"), "{stdout}");
    }
}

/// The files an export wrote, relative to its output directory.
fn relative_names(files: &[PathBuf], dir: &Path) -> Vec<String> {
    files
        .iter()
        .map(|f| f.strip_prefix(dir).unwrap().display().to_string())
        .collect()
}

#[test]
fn export_case_mesh_writes_vtu_patches_and_collections() {
    // A case directory without time directories: the mesh alone, written at time 0.
    let case = common::scratch("vtk_case");
    let mesh = mixed_mesh();
    let files = vtk::export_case_mesh(&case, &mesh, &Default::default()).unwrap();
    let vtk_dir = case.join("VTK");
    let names = relative_names(&files, &vtk_dir);
    assert_eq!(
        names,
        [
            "vtk_case_0.vtu",
            "vtk_case_0/walls.vtp",
            "vtk_case_0/prism.vtp",
            "vtk_case.pvd",
            "vtk_case_boundary.pvd"
        ]
    );
    // No temporary file is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&vtk_dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let total: f64 = mixed_volumes().iter().sum();
    paraview_check(
        &vtk_dir.join("vtk_case.pvd"),
        &format!(r#"{{"cells": 6, "vtk_cells": 24, "volume": {total:.17e}, "rtol": 1e-12}}"#),
        &case,
        None,
    );
    // Boundary: 18 wall faces and 8 prism faces. Areas by hand: walls 3 (hex) + 3 triangles of
    // the pyramid and 3 of the tet (each sqrt(2)/4) + wedge 2 * 1/4 + 2 * sqrt(2)/2 + polyhedron 5
    // = 8.5 + 2.5 sqrt(2); prism 6 * 1/2 + 2 * (3 sqrt(3) / 8).
    let area = 8.5 + 2.5 * 2f64.sqrt() + 3.0 + 0.75 * 3f64.sqrt();
    paraview_check(
        &vtk_dir.join("vtk_case_boundary.pvd"),
        &format!(r#"{{"vtk_cells": 26, "area": {area:.17e}, "rtol": 1e-12}}"#),
        &case,
        None,
    );
}

/// Writes `mesh` as an ASCII OpenFOAM case (polyMesh and a minimal controlDict) so that OpenFOAM's
/// checkMesh and ParaView's OpenFOAM reader can read a hand-built mesh; written here by hand so that
/// this test does not depend on the crate's polyMesh writer.
fn write_foam_case(dir: &Path, mesh: &PolyMesh) {
    use std::fmt::Write as _;
    let header = |class: &str, object: &str| {
        format!(
            "FoamFile\n{{\n    version 2.0;\n    format ascii;\n    class {class};\n    \
             location \"constant/polyMesh\";\n    object {object};\n}}\n\n"
        )
    };
    let poly = dir.join("constant/polyMesh");
    std::fs::create_dir_all(&poly).unwrap();
    std::fs::create_dir_all(dir.join("system")).unwrap();
    std::fs::write(
        dir.join("system/controlDict"),
        "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class dictionary;\n    object controlDict;\n}\n\
         application none;\nstartFrom startTime;\nstartTime 0;\nstopAt endTime;\nendTime 1;\ndeltaT 1;\n\
         writeControl timeStep;\nwriteInterval 1;\n",
    )
    .unwrap();
    // checkMesh reads fvSchemes (with its sub-dictionaries) and fvSolution; empty ones do.
    for (name, body) in [
        (
            "fvSchemes",
            "ddtSchemes {}\ngradSchemes {}\ndivSchemes {}\nlaplacianSchemes {}\n\
             interpolationSchemes {}\nsnGradSchemes {}\n",
        ),
        ("fvSolution", ""),
    ] {
        std::fs::write(
            dir.join("system").join(name),
            format!(
                "FoamFile\n{{\n    version 2.0;\n    format ascii;\n    class dictionary;\n    \
                 object {name};\n}}\n{body}"
            ),
        )
        .unwrap();
    }
    let mut s = header("vectorField", "points");
    writeln!(s, "{}\n(", mesh.points.len()).unwrap();
    for p in &mesh.points {
        writeln!(s, "({:e} {:e} {:e})", p.x, p.y, p.z).unwrap();
    }
    s.push_str(")\n");
    std::fs::write(poly.join("points"), s).unwrap();
    let mut s = header("faceList", "faces");
    writeln!(s, "{}\n(", mesh.faces.len()).unwrap();
    for f in mesh.faces.iter() {
        let l: Vec<String> = f.iter().map(|p| p.to_string()).collect();
        writeln!(s, "{}({})", f.len(), l.join(" ")).unwrap();
    }
    s.push_str(")\n");
    std::fs::write(poly.join("faces"), s).unwrap();
    for (name, list) in [("owner", &mesh.owner), ("neighbour", &mesh.neighbour)] {
        let mut s = header("labelList", name);
        writeln!(s, "{}\n(", list.len()).unwrap();
        for l in list.iter() {
            writeln!(s, "{l}").unwrap();
        }
        s.push_str(")\n");
        std::fs::write(poly.join(name), s).unwrap();
    }
    let mut s = header("polyBoundaryMesh", "boundary");
    writeln!(s, "{}\n(", mesh.patches.len()).unwrap();
    for p in &mesh.patches {
        writeln!(
            s,
            "    {}\n    {{\n        type {};\n        nFaces {};\n        startFace {};\n    }}",
            p.name, p.kind, p.size, p.start
        )
        .unwrap();
    }
    s.push_str(")\n");
    std::fs::write(poly.join("boundary"), s).unwrap();
}

#[test]
fn mixed_mesh_as_openfoam_case_agrees_with_checkmesh_and_paraview_reader() {
    // The hand-built mesh is a valid OpenFOAM mesh (checkMesh), and ParaView's OpenFOAM reader sees
    // the same cells and volume as our .vtu. The reader keeps points in single precision: rtol 1e-6.
    let case = common::scratch("vtk_mixed_foam");
    let mesh = mixed_mesh();
    write_foam_case(&case, &mesh);
    let out = common::foam_run_ok(&case, "checkMesh");
    let log = String::from_utf8_lossy(&out.stdout);
    assert!(log.contains("Mesh OK."), "checkMesh:\n{log}");
    let total: f64 = mixed_volumes().iter().sum();
    let vol_line = log
        .lines()
        .find(|l| l.contains("Total volume"))
        .expect("checkMesh prints the total volume");
    println!("checkMesh: {}", vol_line.trim());
    let expect = format!(r#"{{"cells": 6, "volume": {total:.17e}, "rtol": 1e-6}}"#);
    paraview_check(&case, &expect, &case, None);
    // foamToVTK (v1912, XML) keeps the polyhedra as VTK_POLYHEDRON: 6 cells, same volume.
    common::foam_run_ok(&case, "foamToVTK -constant");
    let theirs = case.join("VTK/vtk_mixed_foam_0/internal.vtu");
    paraview_check(
        &theirs,
        &format!(r#"{{"vtk_cells": 6, "volume": {total:.17e}, "rtol": 1e-6}}"#),
        &case,
        None,
    );
    let opts = vtk::ExportOptions {
        out_dir: Some(case.join("ours")),
        ..Default::default()
    };
    let files = vtk::export_case_mesh(&case, &mesh, &opts).unwrap();
    paraview_check(
        &files[0],
        &format!(r#"{{"cells": 6, "vtk_cells": 24, "volume": {total:.17e}, "rtol": 1e-12}}"#),
        &case,
        None,
    );
}

/// An ASCII field file of `class` with the given internalField text.
fn field_file(class: &str, name: &str, internal: &str) -> String {
    format!(
        "FoamFile\n{{\n    version 2.0;\n    format ascii;\n    class {class};\n    object {name};\n}}\n\
         dimensions [0 1 -1 0 0 0 0];\ninternalField {internal};\n\
         boundaryField\n{{\n    \".*\"\n    {{\n        type zeroGradient;\n    }}\n}}\n"
    )
}

#[test]
fn export_case_mesh_reads_internal_fields_of_each_time() {
    let case = common::scratch("vtk_fields");
    let mesh = mixed_mesh();
    for (time, scale) in [("0", 1.0), ("0.5", 2.0)] {
        let dir = case.join(time);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("p"),
            field_file("volScalarField", "p", &format!("uniform {}", 1.5 * scale)),
        )
        .unwrap();
        let t: Vec<String> = (0..6)
            .map(|c| format!("{}", scale * c as f64 + 0.25))
            .collect();
        std::fs::write(
            dir.join("T"),
            field_file(
                "volScalarField",
                "T",
                &format!("nonuniform List<scalar> 6({})", t.join(" ")),
            ),
        )
        .unwrap();
        let u: Vec<String> = (0..6).map(|c| format!("({} {} -1.5)", c, scale)).collect();
        std::fs::write(
            dir.join("U"),
            field_file(
                "volVectorField",
                "U",
                &format!("nonuniform List<vector>\n6\n(\n{}\n)", u.join("\n")),
            ),
        )
        .unwrap();
        // Not a cell field: skipped.
        std::fs::write(
            dir.join("phi"),
            field_file("surfaceScalarField", "phi", "uniform 0"),
        )
        .unwrap();
    }
    let opts = vtk::ExportOptions {
        write: base64(),
        ..Default::default()
    };
    let files = vtk::export_case_mesh(&case, &mesh, &opts).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "vtk_fields_0.vtu",
            "walls.vtp",
            "prism.vtp",
            "vtk_fields_0.5.vtu",
            "walls.vtp",
            "prism.vtp",
            "vtk_fields.pvd",
            "vtk_fields_boundary.pvd"
        ]
    );
    for (file, scale) in [(&files[0], 1.0), (&files[3], 2.0)] {
        let vtu = read_vtu(file);
        assert!(!vtu.arrays.contains_key("phi"));
        for (k, &c) in vtu.cell_id.iter().enumerate() {
            assert_eq!(vtu.arrays["p"][k], 1.5 * scale);
            assert_eq!(vtu.arrays["T"][k], scale * c as f64 + 0.25);
            assert_eq!(
                vtu.arrays["U"][3 * k..3 * k + 3],
                [c as f64, scale, -1.5],
                "U of VTK cell {k}"
            );
        }
    }
    let pvd = std::fs::read_to_string(case.join("VTK/vtk_fields.pvd")).unwrap();
    assert!(
        pvd.contains(r#"timestep="0.5" group="" part="0" file="vtk_fields_0.5.vtu""#),
        "{pvd}"
    );

    // A list of the wrong length is an error naming the file.
    std::fs::write(
        case.join("0.5/T"),
        field_file("volScalarField", "T", "nonuniform List<scalar> 2(1 2)"),
    )
    .unwrap();
    let e = vtk::export_case_mesh(&case, &mesh, &Default::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("0.5/T") && msg.contains("has 2 values"),
        "{msg}"
    );
}

/// Exports an OpenFOAM case with `vtk::export_case`, checks the `.vtu` read back against the mesh
/// (cell count, per-cell decomposed volume against `mesh::Geometry` to `rtol_cell`), and has ParaView
/// compare our file and its own OpenFOAM reader on the case with `cells` cells of total `volume`.
/// Returns (our VTK cells, ParaView's output on the case).
fn check_case(case: &Path, cells: usize, volume: f64, rtol_cell: f64) -> (usize, String) {
    let files = vtk::export_case(case, &Default::default()).unwrap();
    let twins = vtk::export_case(
        case,
        &vtk::ExportOptions {
            out_dir: Some(case.join("VTK-base64")),
            write: base64(),
            ..Default::default()
        },
    )
    .unwrap();
    let mesh = coarsefoam::mesh::read_polymesh(&case.join("constant/polyMesh")).unwrap();
    assert_eq!(mesh.n_cells(), cells);
    let vtu = read_vtu(&twins[0]);
    let geometry = coarsefoam::mesh::Geometry::new(&mesh);
    let mut sum = vec![0.0; cells];
    for ((kind, verts), &c) in vtu.cells.iter().zip(&vtu.cell_id) {
        let faces: Vec<Vec<usize>> = vtk_faces(*kind)
            .iter()
            .map(|f| f.iter().map(|&i| verts[i]).collect())
            .collect();
        let v = closed_volume(&vtu.points, &faces);
        assert!(v > 0.0, "VTK cell {kind:?} of cell {c} has volume {v}");
        sum[c] += v;
    }
    let worst = (0..cells)
        .map(|c| (sum[c] - geometry.cell_volumes[c]).abs() / geometry.cell_volumes[c])
        .fold(0.0, f64::max);
    println!(
        "{}: {} cells, {} VTK cells, worst relative cell-volume difference {worst:e}",
        case.display(),
        cells,
        vtu.cells.len()
    );
    assert!(
        worst <= rtol_cell,
        "decomposed volumes differ from the mesh's by {worst:e}"
    );
    let ours = paraview_check(
        &files[0],
        &format!(r#"{{"cells": {cells}, "volume": {volume:e}, "rtol": 1e-10}}"#),
        case,
        None,
    );
    let theirs = paraview_check(
        case,
        &format!(r#"{{"cells": {cells}, "volume": {volume:e}, "rtol": 1e-6}}"#),
        case,
        None,
    );
    drop(ours);
    (vtu.cells.len(), theirs)
}

#[test]
fn cavity_and_its_polydual_mesh_agree_with_paraview() {
    let case = common::scratch("vtk_cavity");
    common::copy_tree(
        &common::tutorials().join("incompressible/icoFoam/cavity/cavity"),
        &case,
    );
    common::foam_run_ok(&case, "blockMesh");
    // 20 x 20 x 1 hexes of a 0.1 x 0.1 x 0.01 m box.
    let (n_vtk, _) = check_case(&case, 400, 1e-4, 1e-12);
    assert_eq!(n_vtk, 400, "all hexahedra");
    let vtu = read_vtu(&case.join("VTK-base64/vtk_cavity_0.vtu"));
    assert!(vtu.arrays["p"].iter().all(|&p| p == 0.0));
    assert_eq!(vtu.arrays["U"].len(), 3 * 400);
    assert!(vtu.cells.iter().all(|c| c.0 == CellType::Hexahedron));

    // The dual mesh: hexahedra and polyhedra (checkMesh: 882 cells, 296 polyhedra).
    let dual = common::scratch("vtk_cavity_dual");
    common::copy_tree(&case, &dual);
    let _ = std::fs::remove_dir_all(dual.join("VTK"));
    common::foam_run_ok(&dual, "polyDualMesh 80 -overwrite");
    let (n_vtk, theirs) = check_case(&dual, 882, 1e-4, 1e-9);
    // ParaView's reader decomposes polyhedra too (pyramids and tets on an added centre point):
    // the same number of pieces.
    let paraview_vtk: usize = theirs
        .lines()
        .find_map(|l| l.strip_prefix("openfoam-decomposed: vtk_cells="))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .expect("ParaView's decomposed cell count");
    assert_eq!(
        n_vtk, paraview_vtk,
        "VTK cells: ours vs ParaView's OpenFOAM reader"
    );
}

#[test]
fn elbow_prisms_agree_with_paraview() {
    // fluentMeshToFoam turns the elbow's 2D triangles into 918 prisms: VTK wedges on a real mesh.
    let case = common::scratch("vtk_elbow");
    common::copy_tree(
        &common::tutorials().join("incompressible/icoFoam/elbow"),
        &case,
    );
    if case.join("elbow.msh.gz").exists() {
        common::foam_run_ok(&case, "gunzip elbow.msh.gz");
    }
    common::foam_run_ok(&case, "fluentMeshToFoam elbow.msh");
    let out = common::foam_run_ok(&case, "checkMesh");
    let log = String::from_utf8_lossy(&out.stdout);
    assert!(log.contains("prisms:        918"), "checkMesh:\n{log}");
    // The reference volume is the mesh module's, checked against checkMesh's printed figure.
    let mesh = coarsefoam::mesh::read_polymesh(&case.join("constant/polyMesh")).unwrap();
    let volume: f64 = coarsefoam::mesh::Geometry::new(&mesh)
        .cell_volumes
        .iter()
        .sum();
    let printed: f64 = log
        .lines()
        .find_map(|l| l.split("Total volume = ").nth(1))
        .and_then(|s| {
            s.trim_end_matches(|c: char| c == ' ' || c == '.' || c.is_alphabetic())
                .trim()
                .parse()
                .ok()
        })
        .expect("checkMesh total volume");
    assert!(
        (volume - printed).abs() <= 1e-5 * printed,
        "{volume} vs checkMesh {printed}"
    );
    let (n_vtk, _) = check_case(&case, 918, volume, 1e-12);
    assert_eq!(n_vtk, 918);
    let vtu = read_vtu(&case.join("VTK-base64/vtk_elbow_0.vtu"));
    assert!(vtu.cells.iter().all(|c| c.0 == CellType::Wedge));
}

/// Numbers dumped by `paraview-check.py --dump`.
fn dumped(path: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let start = text.find("\"values\": [").expect("values") + "\"values\": [".len();
    let end = text[start..].find(']').expect("end of values") + start;
    text[start..end]
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse().unwrap())
        .collect()
}

#[test]
fn cavity_run_fields_agree_with_paraview_openfoam_reader() {
    // icoFoam writes nonuniform p and U at 0.1 ... 0.5 s; our export of the latest time must hold the
    // values ParaView's OpenFOAM reader reads from the case (single precision there: rtol 1e-6).
    let case = common::scratch("vtk_cavity_run");
    common::copy_tree(
        &common::tutorials().join("incompressible/icoFoam/cavity/cavity"),
        &case,
    );
    common::foam_run_ok(&case, "blockMesh");
    common::foam_run_ok(&case, "icoFoam");
    let files = vtk::export_case(&case, &Default::default()).unwrap();
    let pvd = case.join("VTK/vtk_cavity_run.pvd");
    assert!(files.contains(&pvd));
    let text = std::fs::read_to_string(&pvd).unwrap();
    assert_eq!(
        text.matches("<DataSet ").count(),
        6,
        "times 0, 0.1, ..., 0.5:\n{text}"
    );
    let dump = |name: &str, tag: &str| -> std::ffi::OsString {
        format!(
            "{name}:{}",
            case.join(format!("{tag}_{name}.json")).display()
        )
        .into()
    };
    let expect = r#"{"cells": 400, "volume": 1e-4, "rtol": 1e-6}"#;
    let ours_out = paraview_check_with(
        &pvd,
        expect,
        &case,
        &[
            "--dump".into(),
            dump("p", "ours"),
            "--dump".into(),
            dump("U", "ours"),
        ],
    );
    assert_eq!(
        ours_out.lines().filter(|l| l.starts_with("pvd t=")).count(),
        6
    );
    paraview_check_with(
        &case,
        expect,
        &case,
        &[
            "--dump".into(),
            dump("p", "theirs"),
            "--dump".into(),
            dump("U", "theirs"),
        ],
    );
    for (name, n) in [("p", 400), ("U", 1200)] {
        let ours = dumped(&case.join(format!("ours_{name}.json")));
        let theirs = dumped(&case.join(format!("theirs_{name}.json")));
        assert_eq!(ours.len(), n);
        assert_eq!(theirs.len(), n);
        let scale = theirs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(scale > 0.0, "{name} is not all zero at 0.5 s");
        let worst = ours
            .iter()
            .zip(&theirs)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        println!("{name}: max |ours - ParaView| = {worst:e} (max |{name}| = {scale:e})");
        assert!(worst <= 1e-6 * scale, "{name} differs by {worst:e}");
    }
}

/// The points (flat x y z) and the point arrays of a `.vtu` or `.vtp` file.
fn points_and_arrays(path: &Path) -> (Vec<f64>, HashMap<String, Vec<f64>>) {
    let vtk =
        Vtk::import(path).unwrap_or_else(|e| panic!("vtkio cannot read {}: {e}", path.display()));
    let first = "one inline piece";
    let (points, point_data) = match vtk.data {
        DataSet::UnstructuredGrid { pieces, .. } => match pieces.into_iter().next() {
            Some(Piece::Inline(p)) => (p.points, p.data.point),
            _ => panic!("{first}"),
        },
        DataSet::PolyData { pieces, .. } => match pieces.into_iter().next() {
            Some(Piece::Inline(p)) => (p.points, p.data.point),
            _ => panic!("{first}"),
        },
        _ => panic!("neither an unstructured grid nor poly data"),
    };
    let mut out = HashMap::new();
    for a in point_data {
        if let Attribute::DataArray(d) = a {
            out.insert(d.name.clone(), d.data.cast_into().expect("numbers"));
        }
    }
    (points.cast_into().expect("points"), out)
}

/// The point arrays of a `.vtu`.
fn point_arrays(path: &Path) -> HashMap<String, Vec<f64>> {
    points_and_arrays(path).1
}

#[test]
fn point_data_is_the_mean_over_point_cells() {
    let dir = common::scratch("vtk_points");
    let opts = vtk::WriteOptions {
        point_data: true,
        ..base64()
    };
    // Two cubes side by side along x, p = 0 and 1: points at x = 0, 1, 2 get 0, 1/2, 1.
    let mesh = hex_block(2, 1, 1, 1.0);
    let path = dir.join("two.vtu");
    let u = FieldData::Vector(vec![[0.0, 2.0, 4.0], [1.0, 2.0, -4.0]]);
    vtk::write_internal_with(
        &path,
        &mesh,
        &[
            ("p".into(), FieldData::Scalar(vec![0.0, 1.0])),
            ("U".into(), u),
        ],
        &opts,
    )
    .unwrap();
    let pa = point_arrays(&path);
    for (i, x) in mesh.points.iter().enumerate() {
        let want = x.x / 2.0;
        assert_eq!(pa["p"][i], want, "point {i} at {x:?}");
        assert_eq!(pa["U"][3 * i..3 * i + 3], [want, 2.0, 4.0 - 8.0 * want]);
    }
    // Mixed mesh: the centre points added for cells 4 and 5 carry their cell's value; the hex's
    // corner (0,0,0) is shared by the hex (cell 0) and the polyhedron (cell 4).
    let mesh = mixed_mesh();
    let p: Vec<f64> = (0..6).map(|c| c as f64).collect();
    let path = dir.join("mixed.vtu");
    vtk::write_internal_with(&path, &mesh, &[("p".into(), FieldData::Scalar(p))], &opts).unwrap();
    let pa = point_arrays(&path);
    assert_eq!(pa["p"].len(), 32);
    assert_eq!(pa["p"][30..], [4.0, 5.0]);
    assert_eq!(pa["p"][0], 2.0);
}

/// A Lagrangian file (`coordinates`, `U`, `d`) of `n` records as OpenFOAM writes them.
fn cloud_file(class: &str, object: &str, records: &[String]) -> String {
    format!(
        "FoamFile\n{{\n    version 2.0;\n    format ascii;\n    class {class};\n    \
         object {object};\n}}\n\n{}\n(\n{}\n)\n",
        records.len(),
        records.join("\n")
    )
}

#[test]
fn export_case_writes_each_cloud_as_vertices_at_the_parcels() {
    // Two time directories: 0 without the cloud, 0.5 with two parcels at the centres of cells 1
    // and 4 (barycentric weight 1 on the cell centre, in a tet of one of the cell's faces).
    let case = common::scratch("vtk_cloud");
    let mesh = mixed_mesh();
    std::fs::create_dir_all(case.join("0")).unwrap();
    let cloud = case.join("0.5/lagrangian/kinematicCloud");
    std::fs::create_dir_all(&cloud).unwrap();
    let face_of = |c: usize| mesh.owner.iter().position(|&o| o == c).unwrap();
    let coords = [
        format!("(1 0 0 0) 1 {} 1", face_of(1)),
        format!("(1 0 0 0) 4 {} 1", face_of(4)),
    ];
    let write = |name: &str, class: &str, recs: &[String]| {
        std::fs::write(cloud.join(name), cloud_file(class, name, recs)).unwrap();
    };
    write(
        "coordinates",
        "Cloud<basicKinematicCollidingParcel>",
        &coords,
    );
    write("U", "vectorField", &["(1 2 3)".into(), "(-4 5 -6)".into()]);
    write("d", "scalarField", &["0.001".into(), "0.002".into()]);
    let opts = vtk::ExportOptions {
        write: base64(),
        patches: false,
        ..Default::default()
    };
    let files = vtk::export_case_mesh(&case, &mesh, &opts).unwrap();
    let vtk_dir = case.join("VTK");
    let names = relative_names(&files, &vtk_dir);
    assert_eq!(
        names,
        [
            "vtk_cloud_0.vtu",
            "vtk_cloud_0/lagrangian/kinematicCloud.vtp",
            "vtk_cloud_0.5.vtu",
            "vtk_cloud_0.5/lagrangian/kinematicCloud.vtp",
            "vtk_cloud.pvd"
        ]
    );
    let pvd = std::fs::read_to_string(vtk_dir.join("vtk_cloud.pvd")).unwrap();
    assert!(
        pvd.contains(
            r#"timestep="0.5" group="" part="1" name="kinematicCloud" file="vtk_cloud_0.5/lagrangian/kinematicCloud.vtp""#
        ),
        "{pvd}"
    );
    // (vtkio cannot read a compressed array of no block; the text says what the file holds.)
    let empty = String::from_utf8_lossy(&std::fs::read(&files[1]).unwrap()).into_owned();
    assert!(
        empty.contains(r#"<Piece NumberOfPoints="0" NumberOfVerts="0""#),
        "{empty}"
    );
    let (points, arrays) = points_and_arrays(&files[3]);
    let g = coarsefoam::mesh::Geometry::new(&mesh);
    for (k, c) in [1usize, 4].into_iter().enumerate() {
        let want = g.cell_centres[c];
        for i in 0..3 {
            assert!(
                (points[3 * k + i] - want[i]).abs() <= 1e-15,
                "parcel {k}: {:?} vs the centre of cell {c} {want:?}",
                &points[3 * k..3 * k + 3]
            );
        }
    }
    assert_eq!(arrays["U"], [1.0, 2.0, 3.0, -4.0, 5.0, -6.0]);
    assert_eq!(arrays["d"], [0.001, 0.002]);

    // A parcel in a cell the mesh does not have: an error naming the parcel and the file.
    write(
        "coordinates",
        "Cloud<basicKinematicCollidingParcel>",
        &[coords[0].clone(), "(1 0 0 0) 99 0 1".into()],
    );
    let e = vtk::export_case_mesh(&case, &mesh, &opts).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("coordinates") && msg.contains("parcel 1") && msg.contains("cell 99"),
        "{msg}"
    );
}

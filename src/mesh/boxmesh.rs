//! A structured box of hexahedra in OpenFOAM's face ordering, for tests and benchmarks (not blockMesh:
//! its point and face numbering differ).

use nalgebra::Vector3;

use crate::foam::Dict;

use super::polymesh::{CompactLists, Patch, PolyMesh};

/// An `n[0] x n[1] x n[2]` hex mesh of the box `[0, l[0]] x [0, l[1]] x [0, l[2]]` (m): internal faces
/// in upper-triangular order, then one patch `walls` (type wall) of all boundary faces. Point
/// `(i, j, k)` is `i + (nx + 1) * (j + (ny + 1) * k)`, cell `(i, j, k)` is `i + nx * (j + ny * k)`. A count of 0 is taken as 1.
pub fn box_mesh(n: [usize; 3], l: [f64; 3]) -> PolyMesh {
    let [nx, ny, nz] = n.map(|x| x.max(1));
    let pid = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
    let cid = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
    let mut points = Vec::new();
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                points.push(Vector3::new(
                    l[0] * i as f64 / nx as f64,
                    l[1] * j as f64 / ny as f64,
                    l[2] * k as f64 / nz as f64,
                ));
            }
        }
    }
    let mut faces = CompactLists::new();
    let mut owner = Vec::new();
    let mut neighbour = Vec::new();
    // Internal faces in cell order, each cell's faces to higher neighbours ordered by neighbour.
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let c = cid(i, j, k);
                if i + 1 < nx {
                    faces.push(&[
                        pid(i + 1, j, k),
                        pid(i + 1, j + 1, k),
                        pid(i + 1, j + 1, k + 1),
                        pid(i + 1, j, k + 1),
                    ]);
                    owner.push(c);
                    neighbour.push(cid(i + 1, j, k));
                }
                if j + 1 < ny {
                    faces.push(&[
                        pid(i, j + 1, k),
                        pid(i, j + 1, k + 1),
                        pid(i + 1, j + 1, k + 1),
                        pid(i + 1, j + 1, k),
                    ]);
                    owner.push(c);
                    neighbour.push(cid(i, j + 1, k));
                }
                if k + 1 < nz {
                    faces.push(&[
                        pid(i, j, k + 1),
                        pid(i + 1, j, k + 1),
                        pid(i + 1, j + 1, k + 1),
                        pid(i, j + 1, k + 1),
                    ]);
                    owner.push(c);
                    neighbour.push(cid(i, j, k + 1));
                }
            }
        }
    }
    let ni = owner.len();
    // Boundary faces, outward normals.
    for k in 0..nz {
        for j in 0..ny {
            faces.push(&[
                pid(0, j, k),
                pid(0, j, k + 1),
                pid(0, j + 1, k + 1),
                pid(0, j + 1, k),
            ]);
            owner.push(cid(0, j, k));
            faces.push(&[
                pid(nx, j, k),
                pid(nx, j + 1, k),
                pid(nx, j + 1, k + 1),
                pid(nx, j, k + 1),
            ]);
            owner.push(cid(nx - 1, j, k));
        }
    }
    for k in 0..nz {
        for i in 0..nx {
            faces.push(&[
                pid(i, 0, k),
                pid(i + 1, 0, k),
                pid(i + 1, 0, k + 1),
                pid(i, 0, k + 1),
            ]);
            owner.push(cid(i, 0, k));
            faces.push(&[
                pid(i, ny, k),
                pid(i, ny, k + 1),
                pid(i + 1, ny, k + 1),
                pid(i + 1, ny, k),
            ]);
            owner.push(cid(i, ny - 1, k));
        }
    }
    for j in 0..ny {
        for i in 0..nx {
            faces.push(&[
                pid(i, j, 0),
                pid(i, j + 1, 0),
                pid(i + 1, j + 1, 0),
                pid(i + 1, j, 0),
            ]);
            owner.push(cid(i, j, 0));
            faces.push(&[
                pid(i, j, nz),
                pid(i + 1, j, nz),
                pid(i + 1, j + 1, nz),
                pid(i, j + 1, nz),
            ]);
            owner.push(cid(i, j, nz - 1));
        }
    }
    let nf = owner.len();
    PolyMesh {
        points,
        faces,
        owner,
        neighbour,
        patches: vec![Patch {
            name: "walls".into(),
            kind: "wall".into(),
            start: ni,
            size: nf - ni,
            in_groups: vec!["wall".into()],
            extra: Dict::default(),
        }],
    }
}

/// [`box_mesh`] periodic in the directions `periodic` (x, y, z): the two sides of each such
/// direction are the cyclic pair `<d>min`/`<d>max` (`neighbourPatch` each other, faces in matching
/// order, as blockMesh orders them), the other boundary faces the patch `walls`.
pub fn periodic_box(n: [usize; 3], l: [f64; 3], periodic: [bool; 3]) -> PolyMesh {
    let m = box_mesh(n, l);
    let ni = m.n_internal_faces();
    let axis = ["x", "y", "z"];
    // Boundary faces by side: the side of a face is the coordinate all its points share.
    let mut sides: Vec<Vec<usize>> = vec![Vec::new(); 7];
    for f in ni..m.n_faces() {
        let pts = m.faces.get(f);
        let mut side = 6;
        for d in 0..3 {
            if !periodic[d] {
                continue;
            }
            for (s, v) in [(0, 0.0), (1, l[d])] {
                if pts
                    .iter()
                    .all(|&p| (m.points[p][d] - v).abs() <= 1e-12 * l[d].abs().max(1.0))
                {
                    side = 2 * d + s;
                }
            }
        }
        sides[side].push(f);
    }
    let mut faces = CompactLists::new();
    let mut owner = m.owner[..ni].to_vec();
    for f in 0..ni {
        faces.push(m.faces.get(f));
    }
    let mut patches = Vec::new();
    let mut start = ni;
    for (k, list) in sides.iter().enumerate() {
        if list.is_empty() && k < 6 {
            continue;
        }
        for &f in list {
            faces.push(m.faces.get(f));
            owner.push(m.owner[f]);
        }
        let (name, kind, extra) = if k < 6 {
            let (d, s) = (k / 2, k % 2);
            let me = format!("{}{}", axis[d], ["min", "max"][s]);
            let other = format!("{}{}", axis[d], ["max", "min"][s]);
            let extra = crate::foam::parse_str(&format!("neighbourPatch {other};"), None)
                .map(|f| f.body)
                .unwrap_or_default();
            (me, "cyclic", extra)
        } else {
            ("walls".to_string(), "wall", Dict::default())
        };
        patches.push(Patch {
            name,
            kind: kind.into(),
            start,
            size: list.len(),
            in_groups: vec![kind.into()],
            extra,
        });
        start += list.len();
    }
    PolyMesh {
        points: m.points,
        faces,
        owner,
        neighbour: m.neighbour,
        patches,
    }
}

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

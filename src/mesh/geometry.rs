//! Face and cell geometry computed exactly as OpenFOAM's `primitiveMesh` does, so that centres and
//! volumes agree with `postProcess -func writeCellCentres` / `writeCellVolumes` to round-off.
//!
//! Faces: a triangle directly; any other face is fanned into triangles about the average of its points,
//! the area vector is the sum of the triangle area vectors and the centre the triangle centroids weighted
//! by the triangles' area magnitudes. Cells: pyramids from every face to an estimated centre (the average
//! of the cell's face centres), volume the sum of pyramid volumes and centre the pyramid centroids
//! weighted by their (signed) volumes.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::polymesh::PolyMesh;

/// OpenFOAM's `ROOTVSMALL` for double precision.
pub const ROOTVSMALL: f64 = 1.0e-150;
/// OpenFOAM's `VSMALL` for double precision.
pub const VSMALL: f64 = 1.0e-300;
/// OpenFOAM's `SMALL` for double precision.
pub const SMALL: f64 = 1.0e-15;
/// OpenFOAM's `GREAT` for double precision.
pub const GREAT: f64 = 1.0e15;
/// OpenFOAM's `VGREAT` for double precision.
pub const VGREAT: f64 = 1.0e300;

/// Geometry of a mesh: face centres and area vectors, cell centres and volumes.
#[derive(Clone, Debug, Default)]
pub struct Geometry {
    /// Face centres (m).
    pub face_centres: Vec<Vector3<f64>>,
    /// Face area vectors, pointing out of the owner cell (m^2).
    pub face_areas: Vec<Vector3<f64>>,
    /// Face area magnitudes `|face_areas|` (m^2).
    pub face_mag_areas: Vec<f64>,
    /// Cell centres (m).
    pub cell_centres: Vec<Vector3<f64>>,
    /// Cell volumes (m^3).
    pub cell_volumes: Vec<f64>,
}

/// Centre and area vector of one face given by its points' coordinates, as OpenFOAM computes them.
pub fn face_centre_and_area(pts: &[Vector3<f64>], face: &[usize]) -> (Vector3<f64>, Vector3<f64>) {
    let n = face.len();
    if n == 3 {
        let (a, b, c) = (pts[face[0]], pts[face[1]], pts[face[2]]);
        // Triangles directly: cheaper, and no round-off from a fan about the centroid.
        return ((1.0 / 3.0) * (a + b + c), 0.5 * (b - a).cross(&(c - a)));
    }
    let mut fc = pts[face[0]];
    for &p in &face[1..] {
        fc += pts[p];
    }
    fc /= n as f64;
    let mut sum_n = Vector3::zeros();
    let mut sum_a = 0.0;
    let mut sum_ac = Vector3::zeros();
    for i in 0..n {
        let p = pts[face[i]];
        let next = pts[face[(i + 1) % n]];
        let c = p + next + fc;
        let nv = (next - p).cross(&(fc - p));
        let a = nv.norm();
        sum_n += nv;
        sum_a += a;
        sum_ac += a * c;
    }
    if sum_a < ROOTVSMALL {
        // A degenerate face: OpenFOAM keeps the point average and a zero area.
        (fc, Vector3::zeros())
    } else {
        ((1.0 / 3.0) * sum_ac / sum_a, 0.5 * sum_n)
    }
}

impl Geometry {
    /// Computes the geometry of `mesh` (faces in parallel; cells in OpenFOAM's face order, so results are
    /// bit-identical whatever the number of threads).
    pub fn new(mesh: &PolyMesh) -> Geometry {
        let pts = &mesh.points;
        let nf = mesh.n_faces();
        let fa: Vec<(Vector3<f64>, Vector3<f64>)> = (0..nf)
            .into_par_iter()
            .with_min_len(4096)
            .map(|f| face_centre_and_area(pts, mesh.faces.get(f)))
            .collect();
        let face_centres: Vec<Vector3<f64>> = fa.iter().map(|x| x.0).collect();
        let face_areas: Vec<Vector3<f64>> = fa.iter().map(|x| x.1).collect();
        let face_mag_areas: Vec<f64> = face_areas.iter().map(|a| a.norm()).collect();
        let (cell_centres, cell_volumes) =
            cell_centres_and_volumes(mesh, &face_centres, &face_areas);
        Geometry {
            face_centres,
            face_areas,
            face_mag_areas,
            cell_centres,
            cell_volumes,
        }
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.cell_volumes.len()
    }
}

/// Cell centres (m) and volumes (m^3) from face centres and area vectors, accumulating over owner faces
/// then neighbour faces in face order, as OpenFOAM does (the summation order fixes the round-off).
pub fn cell_centres_and_volumes(
    mesh: &PolyMesh,
    fctrs: &[Vector3<f64>],
    fareas: &[Vector3<f64>],
) -> (Vec<Vector3<f64>>, Vec<f64>) {
    let nc = mesh.n_cells();
    let own = &mesh.owner;
    let nei = &mesh.neighbour;
    let mut cest = vec![Vector3::<f64>::zeros(); nc];
    let mut nfaces = vec![0usize; nc];
    for (f, &o) in own.iter().enumerate() {
        cest[o] += fctrs[f];
        nfaces[o] += 1;
    }
    for (f, &n) in nei.iter().enumerate() {
        cest[n] += fctrs[f];
        nfaces[n] += 1;
    }
    for (c, k) in cest.iter_mut().zip(&nfaces) {
        if *k > 0 {
            *c /= *k as f64;
        }
    }
    let mut ctrs = vec![Vector3::<f64>::zeros(); nc];
    let mut vols = vec![0.0; nc];
    for (f, &o) in own.iter().enumerate() {
        let pyr3 = fareas[f].dot(&(fctrs[f] - cest[o]));
        let pc = (3.0 / 4.0) * fctrs[f] + (1.0 / 4.0) * cest[o];
        ctrs[o] += pyr3 * pc;
        vols[o] += pyr3;
    }
    for (f, &n) in nei.iter().enumerate() {
        let pyr3 = fareas[f].dot(&(cest[n] - fctrs[f]));
        let pc = (3.0 / 4.0) * fctrs[f] + (1.0 / 4.0) * cest[n];
        ctrs[n] += pyr3 * pc;
        vols[n] += pyr3;
    }
    for c in 0..nc {
        if vols[c].abs() > VSMALL {
            ctrs[c] /= vols[c];
        } else {
            ctrs[c] = cest[c];
        }
        vols[c] *= 1.0 / 3.0;
    }
    (ctrs, vols)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::foam::Dict;
    use crate::mesh::polymesh::{CompactLists, Patch};

    /// A structured nx*ny*nz hex mesh of the box [0,lx]x[0,ly]x[0,lz], faces in OpenFOAM's upper-
    /// triangular order, one patch `walls` holding all boundary faces.
    pub(crate) fn box_mesh(n: [usize; 3], l: [f64; 3]) -> PolyMesh {
        let [nx, ny, nz] = n;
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

    #[test]
    fn unit_cube_cell() {
        let m = box_mesh([1, 1, 1], [1.0, 1.0, 1.0]);
        let g = Geometry::new(&m);
        assert_eq!(g.cell_volumes.len(), 1);
        assert!((g.cell_volumes[0] - 1.0).abs() < 1e-15);
        assert!((g.cell_centres[0] - Vector3::new(0.5, 0.5, 0.5)).norm() < 1e-15);
        for (f, a) in g.face_areas.iter().enumerate() {
            assert!((a.norm() - 1.0).abs() < 1e-15, "face {f}");
            // Outward from the owner: the area vector points away from the cell centre.
            assert!(a.dot(&(g.face_centres[f] - g.cell_centres[0])) > 0.0);
        }
    }

    #[test]
    fn two_cells() {
        let m = box_mesh([2, 1, 1], [2.0, 1.0, 3.0]);
        assert_eq!(m.n_internal_faces(), 1);
        let g = Geometry::new(&m);
        assert_eq!(g.cell_volumes, vec![3.0, 3.0]);
        assert!((g.cell_centres[0] - Vector3::new(0.5, 0.5, 1.5)).norm() < 1e-15);
        assert!((g.cell_centres[1] - Vector3::new(1.5, 0.5, 1.5)).norm() < 1e-15);
        // The internal face x = 1 has area 3 pointing from cell 0 to cell 1.
        assert!((g.face_areas[0] - Vector3::new(3.0, 0.0, 0.0)).norm() < 1e-15);
        assert!((g.face_centres[0] - Vector3::new(1.0, 0.5, 1.5)).norm() < 1e-15);
    }

    #[test]
    fn triangle_and_pentagon_faces() {
        let pts = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(3.0, 0.0, 0.0),
            Vector3::new(0.0, 3.0, 0.0),
        ];
        let (c, a) = face_centre_and_area(&pts, &[0, 1, 2]);
        assert_eq!(c, Vector3::new(1.0, 1.0, 0.0));
        assert_eq!(a, Vector3::new(0.0, 0.0, 4.5));
        // An L-shaped hexagon (non-convex): area 3, centroid known analytically.
        let pts = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(2.0, 1.0, 0.0),
            Vector3::new(1.0, 1.0, 0.0),
            Vector3::new(1.0, 2.0, 0.0),
            Vector3::new(0.0, 2.0, 0.0),
        ];
        let (_, a) = face_centre_and_area(&pts, &[0, 1, 2, 3, 4, 5]);
        assert!((a - Vector3::new(0.0, 0.0, 3.0)).norm() < 1e-14);
    }

    #[test]
    fn sheared_cell_volume() {
        // Shear the unit cube in x by z: volume stays 1, centre moves to (1, 0.5, 0.5).
        let mut m = box_mesh([1, 1, 1], [1.0, 1.0, 1.0]);
        for p in &mut m.points {
            p.x += p.z;
        }
        let g = Geometry::new(&m);
        assert!((g.cell_volumes[0] - 1.0).abs() < 1e-14);
        assert!((g.cell_centres[0] - Vector3::new(1.0, 0.5, 0.5)).norm() < 1e-14);
    }
}

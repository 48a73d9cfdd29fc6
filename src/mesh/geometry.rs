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

use super::addressing::cell_faces;
use super::polymesh::PolyMesh;
use crate::constants::{ROOTVSMALL, VSMALL};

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
    /// Computes the geometry of `mesh` in parallel; every face and cell is computed independently in a
    /// fixed order, so results are bit-identical whatever the number of threads.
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

/// Cell centres (m) and volumes (m^3) from face centres and area vectors. Each cell sums over the faces
/// it owns, then the faces it neighbours, each in increasing face order: the order of OpenFOAM's two
/// face loops, so the round-off is OpenFOAM's; cells are independent, so they run in parallel.
pub fn cell_centres_and_volumes(
    mesh: &PolyMesh,
    fctrs: &[Vector3<f64>],
    fareas: &[Vector3<f64>],
) -> (Vec<Vector3<f64>>, Vec<f64>) {
    let cf = cell_faces(mesh);
    let own = &mesh.owner;
    (0..mesh.n_cells())
        .into_par_iter()
        .with_min_len(4096)
        .map(|c| {
            let faces = cf.get(c);
            let mut cest = Vector3::<f64>::zeros();
            for &f in faces {
                cest += fctrs[f];
            }
            if !faces.is_empty() {
                cest /= faces.len() as f64;
            }
            let mut ctr = Vector3::<f64>::zeros();
            let mut vol = 0.0;
            for &f in faces {
                // The pyramid from the estimated centre to the face, positive for a face pointing out.
                let pyr3 = if own[f] == c {
                    fareas[f].dot(&(fctrs[f] - cest))
                } else {
                    fareas[f].dot(&(cest - fctrs[f]))
                };
                let pc = (3.0 / 4.0) * fctrs[f] + (1.0 / 4.0) * cest;
                ctr += pyr3 * pc;
                vol += pyr3;
            }
            if vol.abs() > VSMALL {
                ctr /= vol;
            } else {
                ctr = cest;
            }
            (ctr, vol * (1.0 / 3.0))
        })
        .unzip()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) use crate::mesh::boxmesh::box_mesh;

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

    #[test]
    fn bit_identical_for_any_thread_count() {
        // Enough faces and cells to be split across threads (the parallel chunks are >= 4096 long).
        let mut m = box_mesh([24, 20, 18], [1.0, 2.0, 3.0]);
        for (i, p) in m.points.iter_mut().enumerate() {
            let s = (i as f64 * 0.37).sin() * 1e-3;
            p.x += s;
            p.z -= s;
        }
        let run = |n: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .expect("thread pool");
            pool.install(|| Geometry::new(&m))
        };
        let (a, b) = (run(1), run(3));
        assert_eq!(a.face_centres, b.face_centres);
        assert_eq!(a.face_areas, b.face_areas);
        assert_eq!(a.cell_centres, b.cell_centres);
        assert_eq!(a.cell_volumes, b.cell_volumes);
    }
}

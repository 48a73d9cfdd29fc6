//! Point location: which cell contains a point.
//!
//! Candidates come from a uniform bin grid over the mesh's bounding box, each bin listing the cells whose
//! bounding boxes overlap it (about one cell per bin); a candidate's own bounding box is checked first.
//! The exact test is the one OpenFOAM's particle location ends in (`polyMesh::findCellFacePt` ->
//! `findTetFacePt`): the point is in a cell when it is in one of the cell's tets ([`crate::mesh::tets`]),
//! each tet taken as closed with a tolerance of 1e-12 of its volume on the four sub-tet volumes. The tets
//! of all cells tile the mesh, so unlike the face-plane test of OpenFOAM's `pointInCell(CELL_TETS)`
//! this also holds for non-convex cells (warped faces). A point on a face shared by two cells is in
//! both; [`CellLocator::find_cell`] returns the one whose centre is nearest (the lower-numbered on a
//! tie), which does not depend on the bin grid (OpenFOAM's octree returns whichever it visits first).

use nalgebra::Vector3;
use rayon::prelude::*;

use super::addressing::cell_faces;
use super::geometry::Geometry;
use super::polymesh::{CompactLists, PolyMesh};
use super::tets::{Tet, tet_base_points};

/// A point locator over one mesh.
#[derive(Clone, Debug)]
pub struct CellLocator<'m> {
    mesh: &'m PolyMesh,
    cell_centres: Vec<Vector3<f64>>,
    base_pts: Vec<usize>,
    /// Bounding box of every cell (m).
    boxes: Vec<(Vector3<f64>, Vector3<f64>)>,
    cell_faces: CompactLists,
    /// Lower corner of the grid (m).
    lo: Vector3<f64>,
    /// Bins per metre in each direction (1/m).
    inv_h: Vector3<f64>,
    dims: [usize; 3],
    /// Cells of each bin, in increasing cell order.
    bins: CompactLists,
}

fn cell_bbox(mesh: &PolyMesh, faces: &[usize]) -> (Vector3<f64>, Vector3<f64>) {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for &f in faces {
        for &p in mesh.faces.get(f) {
            lo = lo.inf(&mesh.points[p]);
            hi = hi.sup(&mesh.points[p]);
        }
    }
    (lo, hi)
}

impl<'m> CellLocator<'m> {
    /// Builds the locator (bin grid and tet base points) for `mesh` with its geometry.
    pub fn new(mesh: &'m PolyMesh, geom: &Geometry) -> CellLocator<'m> {
        let base_pts = tet_base_points(mesh, geom);
        let cf = cell_faces(mesh);
        let nc = mesh.n_cells();
        let boxes: Vec<(Vector3<f64>, Vector3<f64>)> = (0..nc)
            .into_par_iter()
            .with_min_len(4096)
            .map(|c| cell_bbox(mesh, cf.get(c)))
            .collect();
        let (mut lo, mut hi) = (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        );
        for p in &mesh.points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        if nc == 0 {
            lo = Vector3::zeros();
            hi = Vector3::zeros();
        }
        let ext = hi - lo;
        // Bin size: the edge of a cube of the average cell volume of the bounding box, so a bin holds
        // about one cell; flat directions get one bin. The total is capped at 4 bins per cell.
        let span = ext.max().max(f64::MIN_POSITIVE);
        let active: Vec<f64> = ext.iter().copied().filter(|&e| e > 1e-12 * span).collect();
        let measure: f64 = active.iter().product();
        let h = if active.is_empty() || nc == 0 {
            span
        } else {
            (measure / nc as f64).powf(1.0 / active.len() as f64)
        };
        let mut dims = [1usize; 3];
        for d in 0..3 {
            if ext[d] > 1e-12 * span {
                dims[d] = ((ext[d] / h).ceil() as usize).clamp(1, 1 << 20);
            }
        }
        while dims.iter().product::<usize>() > 4 * nc.max(1) {
            for d in &mut dims {
                *d = (*d).div_ceil(2);
            }
        }
        let mut inv_h = Vector3::zeros();
        for d in 0..3 {
            inv_h[d] = if ext[d] > 0.0 {
                dims[d] as f64 / ext[d]
            } else {
                0.0
            };
        }
        let mut loc = CellLocator {
            mesh,
            cell_centres: geom.cell_centres.clone(),
            base_pts,
            boxes: Vec::new(),
            cell_faces: cf,
            lo,
            inv_h,
            dims,
            bins: CompactLists::new(),
        };
        let nb = dims[0] * dims[1] * dims[2];
        let mut counts = vec![0usize; nb + 1];
        let ranges: Vec<([usize; 3], [usize; 3])> = boxes
            .iter()
            .map(|(a, b)| (loc.bin_of(a), loc.bin_of(b)))
            .collect();
        for (a, b) in &ranges {
            loc.for_bins(a, b, |k| counts[k + 1] += 1);
        }
        for i in 0..nb {
            counts[i + 1] += counts[i];
        }
        let mut fill = counts.clone();
        let mut data = vec![0usize; counts[nb]];
        for (c, (a, b)) in ranges.iter().enumerate() {
            loc.for_bins(a, b, |k| {
                data[fill[k]] = c;
                fill[k] += 1;
            });
        }
        loc.bins = CompactLists {
            offsets: counts,
            data,
        };
        loc.boxes = boxes;
        loc
    }

    fn bin_of(&self, p: &Vector3<f64>) -> [usize; 3] {
        let mut ijk = [0usize; 3];
        for d in 0..3 {
            let x = ((p[d] - self.lo[d]) * self.inv_h[d]).floor();
            ijk[d] = if x.is_nan() || x < 0.0 {
                0
            } else {
                (x as usize).min(self.dims[d] - 1)
            };
        }
        ijk
    }

    fn for_bins(&self, a: &[usize; 3], b: &[usize; 3], mut f: impl FnMut(usize)) {
        for k in a[2]..=b[2] {
            for j in a[1]..=b[1] {
                for i in a[0]..=b[0] {
                    f(i + self.dims[0] * (j + self.dims[1] * k));
                }
            }
        }
    }

    /// Per face, the tet base point used by the inside test.
    pub fn base_points(&self) -> &[usize] {
        &self.base_pts
    }

    /// The tet of cell `c` that contains `p` (m), the first in [`crate::mesh::tets::cell_tets`] order.
    pub fn find_tet(&self, p: &Vector3<f64>, c: usize) -> Option<Tet> {
        let pts = &self.mesh.points;
        let cc = &self.cell_centres[c];
        for &face in self.cell_faces.get(c) {
            let n = self.mesh.faces.get(face).len();
            for tet_pt in 1..n - 1 {
                let tet = Tet {
                    cell: c,
                    face,
                    tet_pt,
                };
                let [a, b, d] = tet.face_tri(self.mesh, &self.base_pts);
                if in_tet(p, cc, &pts[a], &pts[b], &pts[d]) {
                    return Some(tet);
                }
            }
        }
        None
    }

    /// True if `p` (m) is in cell `c` (in one of its tets).
    pub fn point_in_cell(&self, p: &Vector3<f64>, c: usize) -> bool {
        self.find_tet(p, c).is_some()
    }

    /// The cell containing `p` (m); when several do (`p` on a shared face, edge or point), the one whose
    /// centre is nearest to `p`, the lower-numbered on a tie; `None` outside the mesh.
    pub fn find_cell(&self, p: &Vector3<f64>) -> Option<usize> {
        for d in 0..3 {
            let x = (p[d] - self.lo[d]) * self.inv_h[d];
            // Outside the grid (beyond round-off) cannot be in any cell.
            if x.is_nan() || x < -1e-9 || x > self.dims[d] as f64 * (1.0 + 1e-9) + 1e-9 {
                return None;
            }
        }
        let [i, j, k] = self.bin_of(p);
        let bin = i + self.dims[0] * (j + self.dims[1] * k);
        // Only cells whose box holds the point can hold it; test the nearest centres first, since the
        // first cell that holds the point is the answer. Candidates sit in a stack buffer (a bin holds a
        // few cells), spilling to the heap only for crowded bins.
        let mut buf = [(0.0f64, 0usize); 32];
        let mut n = 0;
        let mut spill: Vec<(f64, usize)> = Vec::new();
        for &c in self.bins.get(bin) {
            let (lo, hi) = &self.boxes[c];
            if (0..3).all(|d| p[d] >= lo[d] && p[d] <= hi[d]) {
                let e = ((self.cell_centres[c] - p).norm_squared(), c);
                if n < buf.len() {
                    buf[n] = e;
                    n += 1;
                } else {
                    spill.push(e);
                }
            }
        }
        let order = |a: &(f64, usize), b: &(f64, usize)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        if spill.is_empty() {
            let cand = &mut buf[..n];
            cand.sort_unstable_by(order);
            cand.iter().map(|e| e.1).find(|&c| self.point_in_cell(p, c))
        } else {
            spill.extend_from_slice(&buf);
            spill.sort_unstable_by(order);
            spill
                .iter()
                .map(|e| e.1)
                .find(|&c| self.point_in_cell(p, c))
        }
    }
}

/// True if `p` is in the closed tet `(a, b, c, d)`: each sub-tet with `p` in place of one vertex has the
/// tet's orientation, up to 1e-12 of the tet's volume (so points on shared faces are not lost to
/// round-off). A degenerate tet contains nothing.
fn in_tet(
    p: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
    d: &Vector3<f64>,
) -> bool {
    // Relative to `a`, six times the sub-tet volumes are triple products with q = p - a; the fourth
    // (p opposite `a`, i.e. the face `bcd`) is the whole volume minus the other three. Cheap rejections
    // come first, since most tets of a candidate cell do not hold the point.
    let (u, v, w, q) = (b - a, c - a, d - a, p - a);
    let uv = u.cross(&v);
    let vol = uv.dot(&w);
    if vol == 0.0 {
        return false;
    }
    let sign = vol.signum();
    let tol = -1e-12 * vol.abs();
    let s3 = sign * uv.dot(&q);
    if s3 < tol {
        return false;
    }
    let s1 = sign * v.cross(&w).dot(&q);
    if s1 < tol {
        return false;
    }
    let s2 = sign * w.cross(&u).dot(&q);
    if s2 < tol {
        return false;
    }
    vol.abs() - s1 - s2 - s3 >= tol
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::geometry::tests::box_mesh;

    #[test]
    fn grid_lookup() {
        let m = box_mesh([4, 3, 2], [1.0, 0.75, 0.5]);
        let g = Geometry::new(&m);
        let loc = CellLocator::new(&m, &g);
        // Cell centres are in their own cell.
        for c in 0..m.n_cells() {
            assert_eq!(loc.find_cell(&g.cell_centres[c]), Some(c));
        }
        // Cell (i, j, k) = i + 4 (j + 3 k); cells are 0.25 wide in every direction.
        assert_eq!(
            loc.find_cell(&Vector3::new(0.9, 0.3, 0.4)),
            Some(3 + 4 * (1 + 3))
        );
        // On the face x = 0.5 between cells 1 and 2: both contain it, at equal distance from their
        // centres, so the lower is returned.
        let on_face = Vector3::new(0.5, 0.125, 0.125);
        assert!(loc.point_in_cell(&on_face, 1) && loc.point_in_cell(&on_face, 2));
        assert_eq!(loc.find_cell(&on_face), Some(1));
        // On the mesh corner point and on the outer boundary.
        assert_eq!(loc.find_cell(&Vector3::new(1.0, 0.75, 0.5)), Some(23));
        assert_eq!(loc.find_cell(&Vector3::new(0.0, 0.0, 0.0)), Some(0));
        assert_eq!(loc.find_cell(&Vector3::new(0.0, 0.5, 0.25)), Some(4));
        // Outside.
        assert_eq!(loc.find_cell(&Vector3::new(1.01, 0.3, 0.3)), None);
        assert_eq!(loc.find_cell(&Vector3::new(0.5, -1e-6, 0.3)), None);
    }

    #[test]
    fn warped_mesh_is_tiled() {
        // Move interior points so faces are warped and cells non-convex: the tets still tile the box,
        // so every point of the box is found, in a cell that contains it.
        let mut m = box_mesh([4, 4, 4], [1.0, 1.0, 1.0]);
        for (i, p) in m.points.iter_mut().enumerate() {
            let interior = [p.x, p.y, p.z].iter().all(|&x| x > 0.0 && x < 1.0);
            if interior {
                let s = (i as f64 * 1.7).sin() * 0.08;
                p.x += s;
                p.y -= 0.6 * s;
                p.z += 0.3 * s;
            }
        }
        let g = Geometry::new(&m);
        let loc = CellLocator::new(&m, &g);
        let mut state: u64 = 7;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let p = Vector3::new(next(), next(), next());
            let c = loc.find_cell(&p);
            assert!(c.is_some(), "{p:?} not found");
            let c = c.unwrap_or(0);
            assert!(loc.point_in_cell(&p, c));
            // The tet found is one of the cell's and has positive volume.
            let t = loc.find_tet(&p, c).expect("tet");
            assert!(t.volume(&m, &g, loc.base_points()) > 0.0);
        }
        for c in 0..m.n_cells() {
            assert_eq!(loc.find_cell(&g.cell_centres[c]), Some(c));
        }
    }
}

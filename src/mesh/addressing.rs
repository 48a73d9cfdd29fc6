//! Derived connectivity: cell-faces, cell-cells, point-cells and cell-points, computed on demand from the
//! face-based polyMesh (OpenFOAM's `primitiveMesh::cells()`, `cellCells()`, `pointCells()`,
//! `cellPoints()`).

use super::polymesh::{CompactLists, PolyMesh};

/// Builds a compact list from (key, value) pairs given in any order: values grouped by key, keeping the
/// order in which they were produced within each key (a counting sort).
fn group(n: usize, pairs: impl Iterator<Item = (usize, usize)> + Clone) -> CompactLists {
    let mut offsets = vec![0usize; n + 1];
    for (k, _) in pairs.clone() {
        offsets[k + 1] += 1;
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets.clone();
    let mut data = vec![0usize; offsets[n]];
    for (k, v) in pairs {
        data[fill[k]] = v;
        fill[k] += 1;
    }
    CompactLists { offsets, data }
}

/// The faces of every cell: faces the cell owns in increasing order, then faces it neighbours in
/// increasing order (OpenFOAM's `cells()` order).
pub fn cell_faces(mesh: &PolyMesh) -> CompactLists {
    let own = mesh.owner.iter().copied().enumerate().map(|(f, c)| (c, f));
    let nei = mesh
        .neighbour
        .iter()
        .copied()
        .enumerate()
        .map(|(f, c)| (c, f));
    group(mesh.n_cells(), own.chain(nei))
}

/// The neighbouring cells of every cell across internal faces, in the order of [`cell_faces`].
pub fn cell_cells(mesh: &PolyMesh) -> CompactLists {
    let ni = mesh.n_internal_faces();
    let own = (0..ni).map(|f| (mesh.owner[f], mesh.neighbour[f]));
    let nei = (0..ni).map(|f| (mesh.neighbour[f], mesh.owner[f]));
    group(mesh.n_cells(), own.chain(nei))
}

/// The distinct points of every cell, in order of first appearance over the cell's faces.
pub fn cell_points(mesh: &PolyMesh) -> CompactLists {
    let cf = cell_faces(mesh);
    let mut out = CompactLists::new();
    // A stamp per point avoids clearing a marker array for every cell.
    let mut seen = vec![usize::MAX; mesh.n_points()];
    let mut buf = Vec::new();
    for (c, faces) in cf.iter().enumerate() {
        buf.clear();
        for &f in faces {
            for &p in mesh.faces.get(f) {
                if seen[p] != c {
                    seen[p] = c;
                    buf.push(p);
                }
            }
        }
        out.push(&buf);
    }
    out
}

/// The cells around every point, in increasing cell order.
pub fn point_cells(mesh: &PolyMesh) -> CompactLists {
    invert(&cell_points(mesh), mesh.n_points())
}

/// Inverts cell -> points into point -> cells (cells increasing).
fn invert(cp: &CompactLists, n_points: usize) -> CompactLists {
    let pairs = (0..cp.len()).flat_map(move |c| cp.get(c).iter().map(move |&p| (p, c)));
    group(n_points, pairs)
}

/// All four connectivities at once.
#[derive(Clone, Debug, Default)]
pub struct Addressing {
    /// Faces of each cell ([`cell_faces`]).
    pub cell_faces: CompactLists,
    /// Face-neighbour cells of each cell ([`cell_cells`]).
    pub cell_cells: CompactLists,
    /// Points of each cell ([`cell_points`]).
    pub cell_points: CompactLists,
    /// Cells of each point ([`point_cells`]).
    pub point_cells: CompactLists,
}

impl Addressing {
    /// Computes every connectivity of `mesh`.
    pub fn new(mesh: &PolyMesh) -> Addressing {
        let cell_points = cell_points(mesh);
        let point_cells = invert(&cell_points, mesh.n_points());
        Addressing {
            cell_faces: cell_faces(mesh),
            cell_cells: cell_cells(mesh),
            cell_points,
            point_cells,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::geometry::tests::box_mesh;

    #[test]
    fn two_by_one_by_one() {
        let m = box_mesh([2, 1, 1], [2.0, 1.0, 1.0]);
        let a = Addressing::new(&m);
        assert_eq!(a.cell_faces.len(), 2);
        assert_eq!(a.cell_faces.get(0)[0], 0);
        assert_eq!(a.cell_faces.get(0).len(), 6);
        assert_eq!(a.cell_faces.get(1).len(), 6);
        // Cell 1 only neighbours face 0, listed after the faces it owns.
        assert_eq!(*a.cell_faces.get(1).last().unwrap(), 0);
        assert_eq!(a.cell_cells.get(0), &[1]);
        assert_eq!(a.cell_cells.get(1), &[0]);
        assert_eq!(a.cell_points.get(0).len(), 8);
        assert_eq!(a.point_cells.len(), 12);
        let shared: Vec<usize> = (0..12)
            .filter(|&p| a.point_cells.get(p).len() == 2)
            .collect();
        // The 4 points on x = 1 (i = 1) are shared.
        assert_eq!(shared, vec![1, 4, 7, 10]);
    }

    #[test]
    fn grid_cell_cells() {
        let m = box_mesh([3, 3, 3], [1.0, 1.0, 1.0]);
        let cc = cell_cells(&m);
        // The centre cell 13 touches six cells.
        let mut n = cc.get(13).to_vec();
        n.sort();
        assert_eq!(n, vec![4, 10, 12, 14, 16, 22]);
        assert_eq!(cc.get(0).len(), 3);
    }
}

//! Faces, owner and neighbour of a mesh given as hexahedral cells plus patch faces, in the order
//! OpenFOAM's polyMesh-from-cell-shapes constructor produces them: internal faces cell by cell, each
//! cell's faces by increasing neighbour; then patch faces in the order given; then the faces left over
//! (the default patch), cell by cell.

use super::block::HEX_FACES;

const UNSET: usize = usize::MAX;

/// A mesh built from hexahedra.
#[derive(Clone, Debug, Default)]
pub struct ShapeMesh {
    /// Faces (point labels), oriented out of their owner.
    pub faces: Vec<[usize; 4]>,
    /// Owner cell of each face.
    pub owner: Vec<usize>,
    /// Neighbour cell of each internal face.
    pub neighbour: Vec<usize>,
    /// Face label of each of a cell's 6 faces, in hex-model order.
    pub cell_faces: Vec<[usize; 6]>,
    /// (start, size) of each given patch.
    pub patches: Vec<(usize, usize)>,
    /// Number of faces left over for the default patch (they are the last faces).
    pub n_default: usize,
}

/// True if `a` and `b` are the same face in either orientation (same cyclic order, maybe reversed).
pub fn same_face(a: &[usize], b: &[usize]) -> bool {
    let n = a.len();
    if n != b.len() || n == 0 {
        return false;
    }
    let Some(s) = b.iter().position(|&x| x == a[0]) else {
        return false;
    };
    let fwd = (0..n).all(|i| a[i] == b[(s + i) % n]);
    fwd || (0..n).all(|i| a[i] == b[(s + n - i) % n])
}

/// True if the faces have the same vertices (as multisets), whatever the order.
pub fn same_vertices(a: &[usize], b: &[usize]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let mut x = a.to_vec();
    let mut y = b.to_vec();
    x.sort_unstable();
    y.sort_unstable();
    x == y
}

#[inline]
fn cell_face(c: &[usize; 8], f: usize) -> [usize; 4] {
    let m = HEX_FACES[f];
    [c[m[0]], c[m[1]], c[m[2]], c[m[3]]]
}

/// Builds the face addressing of `cells` (8 point labels each, no repeats) with `patches` (lists of
/// faces). Errors say which patch face is not on the boundary or is claimed twice.
pub fn from_hexes(
    n_points: usize,
    cells: &[[usize; 8]],
    patches: &[Vec<Vec<usize>>],
) -> Result<ShapeMesh, String> {
    // Cells of each point, in increasing order (compressed rows).
    let mut start = vec![0usize; n_points + 1];
    for c in cells {
        for &p in c {
            start[p + 1] += 1;
        }
    }
    for i in 0..n_points {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut pc = vec![0usize; start[n_points]];
    for (ci, c) in cells.iter().enumerate() {
        for &p in c {
            pc[fill[p]] = ci;
            fill[p] += 1;
        }
    }
    let point_cells = |p: usize| &pc[start[p]..start[p + 1]];

    let mut m = ShapeMesh {
        cell_faces: vec![[UNSET; 6]; cells.len()],
        ..Default::default()
    };
    let n_faces_max = cells.len() * 6;
    m.faces.reserve(n_faces_max);
    m.owner.reserve(n_faces_max);

    let mut nbrs: Vec<(usize, usize, usize)> = Vec::with_capacity(6);
    for (ci, c) in cells.iter().enumerate() {
        nbrs.clear();
        for f in 0..6 {
            if m.cell_faces[ci][f] != UNSET {
                continue;
            }
            let face = cell_face(c, f);
            // Every cell holding this face holds its first point.
            'search: for &nc in point_cells(face[0]) {
                if nc <= ci {
                    continue;
                }
                for nf in 0..6 {
                    if same_face(&cell_face(&cells[nc], nf), &face) {
                        nbrs.push((nc, f, nf));
                        break 'search;
                    }
                }
            }
        }
        // Increasing neighbour; ties keep face order.
        nbrs.sort_by_key(|&(nc, f, _)| (nc, f));
        for &(nc, f, nf) in &nbrs {
            let label = m.faces.len();
            m.faces.push(cell_face(c, f));
            m.owner.push(ci);
            m.neighbour.push(nc);
            m.cell_faces[ci][f] = label;
            m.cell_faces[nc][nf] = label;
        }
    }

    for (pi, patch) in patches.iter().enumerate() {
        let pstart = m.faces.len();
        for (fi, face) in patch.iter().enumerate() {
            let inside = face.first().and_then(|&p0| {
                if p0 >= n_points {
                    return None;
                }
                point_cells(p0).iter().copied().find_map(|ci| {
                    (0..6)
                        .find(|&f| same_vertices(&cell_face(&cells[ci], f), face))
                        .map(|f| (ci, f))
                })
            });
            let Some((ci, f)) = inside else {
                return Err(format!(
                    "face {fi} {face:?} of patch {pi} is not a face of any block"
                ));
            };
            if m.cell_faces[ci][f] != UNSET {
                return Err(format!(
                    "face {fi} {face:?} of patch {pi} is an internal face or already belongs to another patch"
                ));
            }
            m.cell_faces[ci][f] = m.faces.len();
            m.faces.push(cell_face(&cells[ci], f));
            m.owner.push(ci);
        }
        m.patches.push((pstart, m.faces.len() - pstart));
    }

    let dstart = m.faces.len();
    for (ci, c) in cells.iter().enumerate() {
        for f in 0..6 {
            if m.cell_faces[ci][f] == UNSET {
                m.cell_faces[ci][f] = m.faces.len();
                m.faces.push(cell_face(c, f));
                m.owner.push(ci);
            }
        }
    }
    m.n_default = m.faces.len() - dstart;
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_comparisons() {
        assert!(same_face(&[1, 2, 3, 4], &[3, 4, 1, 2]));
        assert!(same_face(&[1, 2, 3, 4], &[4, 3, 2, 1]));
        assert!(!same_face(&[1, 2, 3, 4], &[1, 3, 2, 4]));
        assert!(same_vertices(&[1, 2, 3, 4], &[1, 3, 2, 4]));
        assert!(!same_vertices(&[1, 2, 3, 4], &[1, 2, 3, 5]));
    }

    #[test]
    fn two_cells_share_one_face() {
        // Two unit cubes side by side along x: points 0..12, i fastest (3 x 2 x 2).
        let l = |i: usize, j: usize, k: usize| i + 3 * j + 6 * k;
        let cell = |i: usize| {
            [
                l(i, 0, 0),
                l(i + 1, 0, 0),
                l(i + 1, 1, 0),
                l(i, 1, 0),
                l(i, 0, 1),
                l(i + 1, 0, 1),
                l(i + 1, 1, 1),
                l(i, 1, 1),
            ]
        };
        let cells = vec![cell(0), cell(1)];
        let inlet = vec![vec![l(0, 0, 0), l(0, 0, 1), l(0, 1, 1), l(0, 1, 0)]];
        let m = from_hexes(12, &cells, &[inlet]).unwrap();
        assert_eq!(m.neighbour, vec![1]);
        assert_eq!(m.faces[0], [1, 4, 10, 7]);
        assert_eq!(m.patches, vec![(1, 1)]);
        assert_eq!(m.n_default, 9);
        assert_eq!(m.faces.len(), 11);
        // The internal face cannot be a patch face.
        let bad = vec![vec![1, 4, 10, 7]];
        assert!(from_hexes(12, &cells, &[bad]).is_err());
    }
}

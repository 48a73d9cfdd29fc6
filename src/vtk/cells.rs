//! Cells of a face-based polyMesh as VTK cells: native shapes recognised in VTK's vertex order
//! (hexahedron, wedge, pyramid, tetrahedron), every other cell decomposed as `foamToVTK` does by
//! default: one pyramid (quadrilateral face) or tetrahedron (triangle) per face with its apex at an
//! added point at the cell centre; faces with more than four points are first split into
//! quadrilaterals and a triangle. The first piece of a decomposed cell keeps the cell's position, the
//! others are appended after the last mesh cell, and [`Decomposition::cell_id`] names the mesh cell of
//! every VTK cell, so the first `n_cells` VTK cells are the mesh cells in order.

use nalgebra::Vector3;
use vtkio::model::CellType;

use crate::foam::{FoamError, FoamResult};
use crate::mesh::PolyMesh;
use crate::mesh::addressing::cell_faces;

/// The shape a cell was recognised as, with its points in VTK's vertex order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CellShape {
    /// `VTK_HEXAHEDRON` (12).
    Hex([usize; 8]),
    /// `VTK_WEDGE` (13): points 0-2 are a triangle whose right-hand normal points away from 3-5.
    Wedge([usize; 6]),
    /// `VTK_PYRAMID` (14): base 0-3 with its right-hand normal towards the apex 4.
    Pyramid([usize; 5]),
    /// `VTK_TETRA` (10): base 0-2 with its right-hand normal towards point 3.
    Tet([usize; 4]),
    /// Anything else: written decomposed.
    Polyhedron,
}

// VTK's faces of each native cell, each listed so that its right-hand normal points out of the cell.
// Used to check a candidate vertex order against the mesh's own faces.
const HEX_FACES: [&[usize]; 6] = [
    &[0, 3, 2, 1],
    &[4, 5, 6, 7],
    &[0, 1, 5, 4],
    &[1, 2, 6, 5],
    &[2, 3, 7, 6],
    &[3, 0, 4, 7],
];
const WEDGE_FACES: [&[usize]; 5] = [
    &[0, 1, 2],
    &[3, 5, 4],
    &[0, 3, 4, 1],
    &[1, 4, 5, 2],
    &[2, 5, 3, 0],
];
const PYRAMID_FACES: [&[usize]; 5] = [
    &[0, 3, 2, 1],
    &[0, 1, 4],
    &[1, 2, 4],
    &[2, 3, 4],
    &[3, 0, 4],
];
const TET_FACES: [&[usize]; 4] = [&[0, 2, 1], &[0, 1, 3], &[1, 2, 3], &[2, 0, 3]];

/// Face `f` with its points ordered so that the right-hand normal points out of `cell`.
fn outward_face(mesh: &PolyMesh, f: usize, cell: usize) -> Vec<usize> {
    let mut v = mesh.faces.get(f).to_vec();
    if mesh.owner[f] != cell {
        v.reverse();
    }
    v
}

/// True if `a` is the cycle `t` mapped through `order` (same direction, any starting point).
fn same_cycle_mapped(a: &[usize], t: &[usize], order: &[usize]) -> bool {
    let n = a.len();
    if n != t.len() || n == 0 {
        return false;
    }
    let Some(s) = a.iter().position(|&p| p == order[t[0]]) else {
        return false;
    };
    (1..n).all(|i| a[(s + i) % n] == order[t[i]])
}

/// True if the cell's outward faces are exactly VTK's faces of `order` (each used once).
fn faces_match(faces: &[Vec<usize>], order: &[usize], template: &[&[usize]]) -> bool {
    if faces.len() != template.len() {
        return false;
    }
    let mut used = [false; 8];
    for f in faces {
        let hit =
            (0..template.len()).find(|&k| !used[k] && same_cycle_mapped(f, template[k], order));
        match hit {
            Some(k) => used[k] = true,
            None => return false,
        }
    }
    true
}

/// The points joined to `p` by an edge of one of `faces`.
fn edge_neighbours(faces: &[Vec<usize>], p: usize) -> Vec<usize> {
    let mut out = Vec::new();
    for f in faces {
        let n = f.len();
        for i in 0..n {
            if f[i] == p {
                for q in [f[(i + 1) % n], f[(i + n - 1) % n]] {
                    if !out.contains(&q) {
                        out.push(q);
                    }
                }
            }
        }
    }
    out
}

/// For each point of `base`, the one point joined to it by an edge and not in `base`.
fn opposite(faces: &[Vec<usize>], base: &[usize]) -> Option<Vec<usize>> {
    base.iter()
        .map(|&p| {
            let off: Vec<usize> = edge_neighbours(faces, p)
                .into_iter()
                .filter(|q| !base.contains(q))
                .collect();
            if off.len() == 1 { Some(off[0]) } else { None }
        })
        .collect()
}

/// The polygon turned over, keeping its first point first.
fn flipped(f: &[usize]) -> Vec<usize> {
    f.iter()
        .take(1)
        .chain(f.iter().skip(1).rev())
        .copied()
        .collect()
}

/// Recognises a cell from its faces, each ordered with the right-hand normal pointing out of the
/// cell. Returns `Polyhedron` for any cell that is not exactly a hex, wedge, pyramid or tet.
pub fn recognise(faces: &[Vec<usize>]) -> CellShape {
    let mut pts: Vec<usize> = faces.iter().flatten().copied().collect();
    pts.sort_unstable();
    pts.dedup();
    let n_tri = faces.iter().filter(|f| f.len() == 3).count();
    let n_quad = faces.iter().filter(|f| f.len() == 4).count();
    let shape = match (faces.len(), n_tri, n_quad, pts.len()) {
        (6, 0, 6, 8) => {
            // The base's reversed outward face has its normal towards the top, as VTK wants.
            let base = flipped(&faces[0]);
            opposite(faces, &base).and_then(|top| {
                let o = [
                    base[0], base[1], base[2], base[3], top[0], top[1], top[2], top[3],
                ];
                faces_match(faces, &o, &HEX_FACES).then_some(CellShape::Hex(o))
            })
        }
        (5, 2, 3, 6) => {
            // VTK's wedge is the odd one: its first triangle's normal points out of the cell.
            faces.iter().find(|f| f.len() == 3).and_then(|t| {
                opposite(faces, t).and_then(|top| {
                    let o = [t[0], t[1], t[2], top[0], top[1], top[2]];
                    faces_match(faces, &o, &WEDGE_FACES).then_some(CellShape::Wedge(o))
                })
            })
        }
        (5, 4, 1, 5) => faces.iter().find(|f| f.len() == 4).and_then(|q| {
            let base = flipped(q);
            pts.iter().find(|p| !base.contains(p)).and_then(|&apex| {
                let o = [base[0], base[1], base[2], base[3], apex];
                faces_match(faces, &o, &PYRAMID_FACES).then_some(CellShape::Pyramid(o))
            })
        }),
        (4, 4, 0, 4) => {
            let base = flipped(&faces[0]);
            pts.iter().find(|p| !base.contains(p)).and_then(|&apex| {
                let o = [base[0], base[1], base[2], apex];
                faces_match(faces, &o, &TET_FACES).then_some(CellShape::Tet(o))
            })
        }
        _ => None,
    };
    shape.unwrap_or(CellShape::Polyhedron)
}

/// Splits a polygon of more than four points into quadrilaterals and at most one triangle, fanned
/// from its first point (the orientation of the polygon is kept).
fn split_polygon(f: &[usize]) -> Vec<Vec<usize>> {
    let n = f.len();
    if n <= 4 {
        return vec![f.to_vec()];
    }
    let mut out = Vec::new();
    let mut i = 1;
    while i + 2 < n {
        out.push(vec![f[0], f[i], f[i + 1], f[i + 2]]);
        i += 2;
    }
    if i + 1 < n {
        out.push(vec![f[0], f[i], f[i + 1]]);
    }
    out
}

/// Splits a face of more than four points like [`split_polygon`], fanned from the point that makes
/// the best pieces: the one whose thinnest piece corner (smallest triangle of three consecutive
/// points of a piece) is largest. Boundary faces of dual meshes have runs of collinear points, and a
/// fan from the wrong point gives pieces of zero area there (zero-volume cells in VTK). Ties go to
/// the lowest start, so the result is deterministic.
fn split_face(points: &[Vector3<f64>], f: &[usize]) -> Vec<Vec<usize>> {
    if f.len() <= 4 {
        return vec![f.to_vec()];
    }
    let corner = |a: usize, b: usize, c: usize| {
        (points[b] - points[a])
            .cross(&(points[c] - points[b]))
            .norm()
    };
    let score = |pieces: &[Vec<usize>]| {
        pieces
            .iter()
            .flat_map(|q| {
                let n = q.len();
                (0..n).map(move |i| corner(q[(i + n - 1) % n], q[i], q[(i + 1) % n]))
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mut best: Option<(f64, Vec<Vec<usize>>)> = None;
    let mut rotated = f.to_vec();
    for _ in 0..f.len() {
        let pieces = split_polygon(&rotated);
        let sc = score(&pieces);
        if best.as_ref().is_none_or(|(b, _)| sc > *b) {
            best = Some((sc, pieces));
        }
        rotated.rotate_left(1);
    }
    best.map(|b| b.1).unwrap_or_else(|| split_polygon(f))
}

/// The mesh as VTK cells: native shapes, decomposed polyhedra and the points added at their centres.
#[derive(Clone, Debug, Default)]
pub struct Decomposition {
    /// Mesh points followed by one added point per decomposed cell (m).
    pub points: Vec<[f64; 3]>,
    /// Concatenated VTK vertex lists.
    pub connectivity: Vec<u64>,
    /// End of each VTK cell in `connectivity`.
    pub offsets: Vec<u64>,
    /// VTK cell types.
    pub types: Vec<CellType>,
    /// The mesh cell of every VTK cell.
    pub cell_id: Vec<usize>,
    /// Number of mesh cells written decomposed.
    pub n_decomposed: usize,
    /// The mesh cell of each added centre point (point `n_points + i` is the centre of cell
    /// `added_point_cell[i]`).
    pub added_point_cell: Vec<usize>,
}

impl Decomposition {
    /// Number of VTK cells.
    pub fn n_cells(&self) -> usize {
        self.types.len()
    }

    fn push(&mut self, kind: CellType, verts: &[usize], cell: usize) {
        self.connectivity.extend(verts.iter().map(|&p| p as u64));
        self.offsets.push(self.connectivity.len() as u64);
        self.types.push(kind);
        self.cell_id.push(cell);
    }
}

/// Decomposes the mesh into VTK cells; `centres` (m) are the cell centres used as apex of the
/// pieces of polyhedra.
pub fn decompose(mesh: &PolyMesh, centres: &[Vector3<f64>]) -> FoamResult<Decomposition> {
    crate::mesh::io::validate(mesh)?;
    let n_cells = mesh.n_cells();
    if centres.len() != n_cells {
        return Err(FoamError::msg(format!(
            "{} cell centres given for {n_cells} cells",
            centres.len()
        )));
    }
    let cf = cell_faces(mesh);
    let mut d = Decomposition {
        points: mesh.points.iter().map(|p| [p.x, p.y, p.z]).collect(),
        ..Default::default()
    };
    // Pieces after the first of each decomposed cell, appended at the end.
    let mut extra: Vec<(CellType, Vec<usize>, usize)> = Vec::new();
    for (c, centre) in centres.iter().enumerate() {
        let faces: Vec<Vec<usize>> = cf
            .get(c)
            .iter()
            .map(|&f| outward_face(mesh, f, c))
            .collect();
        match recognise(&faces) {
            CellShape::Hex(v) => d.push(CellType::Hexahedron, &v, c),
            CellShape::Wedge(v) => d.push(CellType::Wedge, &v, c),
            CellShape::Pyramid(v) => d.push(CellType::Pyramid, &v, c),
            CellShape::Tet(v) => d.push(CellType::Tetra, &v, c),
            CellShape::Polyhedron => {
                let apex = d.points.len();
                d.points.push([centre.x, centre.y, centre.z]);
                d.added_point_cell.push(c);
                d.n_decomposed += 1;
                let mut first = true;
                for f in &faces {
                    for piece in split_face(&mesh.points, f) {
                        // Reversed so that the base's normal points towards the apex inside.
                        let mut v = flipped(&piece);
                        v.push(apex);
                        let kind = if v.len() == 5 {
                            CellType::Pyramid
                        } else {
                            CellType::Tetra
                        };
                        if first {
                            d.push(kind, &v, c);
                            first = false;
                        } else {
                            extra.push((kind, v, c));
                        }
                    }
                }
                if first {
                    return Err(FoamError::msg(format!("cell {c} has no face")));
                }
            }
        }
    }
    for (kind, v, c) in extra {
        d.push(kind, &v, c);
    }
    Ok(d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::CompactLists;

    /// A unit cube as a single hex cell: 8 points, 6 boundary faces pointing out.
    fn cube() -> PolyMesh {
        let p = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        let points = vec![
            p(0., 0., 0.),
            p(1., 0., 0.),
            p(1., 1., 0.),
            p(0., 1., 0.),
            p(0., 0., 1.),
            p(1., 0., 1.),
            p(1., 1., 1.),
            p(0., 1., 1.),
        ];
        let mut faces = CompactLists::new();
        for f in [
            [0, 3, 2, 1],
            [4, 5, 6, 7],
            [0, 1, 5, 4],
            [1, 2, 6, 5],
            [2, 3, 7, 6],
            [3, 0, 4, 7],
        ] {
            faces.push(&f);
        }
        PolyMesh {
            points,
            faces,
            owner: vec![0; 6],
            neighbour: vec![],
            patches: vec![],
        }
    }

    #[test]
    fn cycles() {
        let id = [0, 1, 2, 3];
        assert!(same_cycle_mapped(&[1, 2, 3], &[3, 1, 2], &id));
        assert!(!same_cycle_mapped(&[1, 2, 3], &[3, 2, 1], &id));
        assert!(!same_cycle_mapped(&[1, 2, 3], &[1, 2], &id));
        // Template (0 1 2) through order [7, 8, 9] is the cycle (7 8 9).
        assert!(same_cycle_mapped(&[9, 7, 8], &[0, 1, 2], &[7, 8, 9]));
    }

    #[test]
    fn split() {
        assert_eq!(split_polygon(&[0, 1, 2, 3]), vec![vec![0, 1, 2, 3]]);
        assert_eq!(
            split_polygon(&[0, 1, 2, 3, 4]),
            vec![vec![0, 1, 2, 3], vec![0, 3, 4]]
        );
        assert_eq!(
            split_polygon(&[0, 1, 2, 3, 4, 5]),
            vec![vec![0, 1, 2, 3], vec![0, 3, 4, 5]]
        );
        assert_eq!(
            split_polygon(&[0, 1, 2, 3, 4, 5, 6]),
            vec![vec![0, 1, 2, 3], vec![0, 3, 4, 5], vec![0, 5, 6]]
        );
    }

    #[test]
    fn split_face_avoids_collinear_fans() {
        // A unit square with an extra point in the middle of each of the edges y = 0 and y = 1:
        // 0 (0,0) 1 (0.5,0) 2 (1,0) 3 (1,1) 4 (0.5,1) 5 (0,1). Fanning from 0 gives the quad
        // (0 1 2 3) with the straight corner at 1; fanning from 1 gives (1 2 3 4) and (1 4 5 0),
        // two rectangles with no straight corner.
        let p: Vec<Vector3<f64>> = [(0., 0.), (0.5, 0.), (1., 0.), (1., 1.), (0.5, 1.), (0., 1.)]
            .iter()
            .map(|&(x, y)| Vector3::new(x, y, 0.0))
            .collect();
        assert_eq!(
            split_face(&p, &[0, 1, 2, 3, 4, 5]),
            vec![vec![1, 2, 3, 4], vec![1, 4, 5, 0]]
        );
    }

    #[test]
    fn cube_is_hex_in_vtk_order() {
        let m = cube();
        let faces: Vec<Vec<usize>> = (0..6).map(|f| outward_face(&m, f, 0)).collect();
        // Base is face 0 reversed, (0 1 2 3), whose normal +z points to the top (4 5 6 7).
        assert_eq!(recognise(&faces), CellShape::Hex([0, 1, 2, 3, 4, 5, 6, 7]));
    }

    #[test]
    fn inconsistent_faces_are_not_a_hex() {
        // One face pointing out and five pointing in: no VTK hex order fits, so it is a polyhedron.
        let m = cube();
        let mut faces: Vec<Vec<usize>> = (0..6)
            .map(|f| m.faces.get(f).iter().rev().copied().collect())
            .collect();
        faces[0] = m.faces.get(0).to_vec();
        assert_eq!(recognise(&faces), CellShape::Polyhedron);
    }

    #[test]
    fn tet_and_pyramid_and_wedge() {
        // Tet (0,0,0) (1,0,0) (0,1,0) (0,0,1), faces outward.
        let tet = vec![vec![0, 2, 1], vec![0, 1, 3], vec![1, 2, 3], vec![2, 0, 3]];
        assert_eq!(recognise(&tet), CellShape::Tet([0, 1, 2, 3]));
        let pyr = vec![
            vec![0, 3, 2, 1],
            vec![0, 1, 4],
            vec![1, 2, 4],
            vec![2, 3, 4],
            vec![3, 0, 4],
        ];
        assert_eq!(recognise(&pyr), CellShape::Pyramid([0, 1, 2, 3, 4]));
        let wedge = vec![
            vec![0, 1, 2],
            vec![3, 5, 4],
            vec![0, 3, 4, 1],
            vec![1, 4, 5, 2],
            vec![2, 5, 3, 0],
        ];
        assert_eq!(recognise(&wedge), CellShape::Wedge([0, 1, 2, 3, 4, 5]));
    }

    #[test]
    fn bad_face_label_is_an_error() {
        let mut m = cube();
        m.faces.data[0] = 99;
        let e = decompose(&m, &[Vector3::zeros()]).unwrap_err();
        assert!(e.message.contains("point 99"), "{}", e.message);
    }
}

//! Tetrahedral decomposition of cells as OpenFOAM's particle tracking uses it.
//!
//! Every face is fanned into triangles from a per-face *base point*; each triangle with the cell centre
//! is one tet. A tet is named by `(cell, face, tet_pt)` with `tet_pt` in `1..n-1` for an `n`-point face;
//! its vertices are `(cell centre, f[base], f[(base + tet_pt) % n], f[(base + tet_pt + 1) % n])`, the last
//! two swapped when the cell is the face's neighbour, so every tet has a positive volume in a valid mesh.
//!
//! The base point is chosen like `polyMeshTetDecomposition::findFaceBasePts` (v1912): the first face
//! point for which the worst tet quality over the fan (both cells for an internal face) exceeds
//! [`MIN_TET_QUALITY`]; when none does, OpenFOAM stores -1 and its tracking then uses point 0, which is
//! what [`tet_base_points`] returns. The faces of a cyclic pair get base points that match across the
//! pair, as v1912's (see [`find_face_base_points`]); processor patches are plain boundary faces.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::geometry::Geometry;
use super::polymesh::{CompactLists, PolyMesh};
use crate::constants::{GREAT, ROOTVSMALL, VGREAT};

/// OpenFOAM's `polyMeshTetDecomposition::minTetQuality` (`sqr(SMALL)` in double precision).
pub const MIN_TET_QUALITY: f64 = 1.0e-30;

/// Signed volume of the tet `(a, b, c, d)` (m^3), positive when `(b-a, c-a, d-a)` is right-handed.
pub fn tet_volume(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>, d: &Vector3<f64>) -> f64 {
    (1.0 / 6.0) * (b - a).cross(&(c - a)).dot(&(d - a))
}

/// Circumradius of a tet (m), `GREAT` for a degenerate one (as OpenFOAM's `tetrahedron::circumRadius`).
pub fn tet_circum_radius(
    a0: &Vector3<f64>,
    b0: &Vector3<f64>,
    c0: &Vector3<f64>,
    d0: &Vector3<f64>,
) -> f64 {
    let a = b0 - a0;
    let b = c0 - a0;
    let c = d0 - a0;
    let lambda = c.norm_squared() - a.dot(&c);
    let mu = b.norm_squared() - a.dot(&b);
    let ba = b.cross(&a);
    let ca = c.cross(&a);
    let num = lambda * ba - mu * ca;
    let denom = c.dot(&ba);
    if denom.abs() < ROOTVSMALL {
        return GREAT;
    }
    (0.5 * (a + num / denom)).norm()
}

/// Tet quality (dimensionless): signed volume over the volume of the regular tet with the same
/// circumradius; 1 for a regular tet, <= 0 for an inverted or flat one.
pub fn tet_quality(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>, d: &Vector3<f64>) -> f64 {
    let r = tet_circum_radius(a, b, c, d).min(GREAT);
    tet_volume(a, b, c, d) / (8.0 / (9.0 * 3.0_f64.sqrt()) * r * r * r + ROOTVSMALL)
}

/// Worst quality of the fan of face `f` from base `base`, seen from centre `cc` on the owner side
/// (`owner == true`) or the neighbour side.
fn fan_min_quality(
    pts: &[Vector3<f64>],
    f: &[usize],
    cc: &Vector3<f64>,
    owner: bool,
    base: usize,
) -> f64 {
    let n = f.len();
    let bp = &pts[f[base]];
    let mut q = VGREAT;
    for tet_pt in 1..n - 1 {
        let i = (tet_pt + base) % n;
        let j = (i + 1) % n;
        let (a, b) = if owner { (f[i], f[j]) } else { (f[j], f[i]) };
        q = q.min(tet_quality(cc, bp, &pts[a], &pts[b]));
    }
    q
}

/// Per face, the base point (index within the face) OpenFOAM would choose, `None` where no base point
/// gives tets of quality above `tol` (OpenFOAM's -1). On a cyclic pair the owner side's face (see
/// [`super::coupled::is_owner_side`]) takes the first base point good for its cell and for the
/// neighbour cell moved across the pair (centre minus the pair's separation), and the other side's
/// face the same point of its reversed face (`n - b`, 0 and -1 kept), as v1912's
/// `findFaceBasePts` syncs them: a parcel crossing the pair then lands in the matching tet.
pub fn find_face_base_points(mesh: &PolyMesh, geom: &Geometry, tol: f64) -> Vec<Option<usize>> {
    let ni = mesh.n_internal_faces();
    let cc = &geom.cell_centres;
    // Per boundary face on a cyclic pair: the coupled face and whether this is the owner side.
    let coupled = super::coupled::coupled_faces(mesh);
    let mut owner_side = vec![false; coupled.len()];
    let mut separation = vec![Vector3::zeros(); coupled.len()];
    for (pi, p) in mesh.patches.iter().enumerate() {
        let Some(qi) = super::coupled::cyclic_neighbour(mesh, pi) else {
            continue;
        };
        if p.size == 0 || !super::coupled::is_owner_side(pi, qi) {
            continue;
        }
        let q = &mesh.patches[qi];
        let sep = geom.face_centres[q.start] - geom.face_centres[p.start];
        for i in 0..p.size {
            owner_side[p.start + i - ni] = true;
            separation[p.start + i - ni] = sep;
        }
    }
    let mut out: Vec<Option<usize>> = (0..mesh.n_faces())
        .into_par_iter()
        .with_min_len(4096)
        .map(|fi| {
            let f = mesh.faces.get(fi);
            let oc = &cc[mesh.owner[fi]];
            let other = if fi < ni {
                Some(cc[mesh.neighbour[fi]])
            } else {
                match coupled[fi - ni] {
                    Some(g) if owner_side[fi - ni] => Some(cc[mesh.owner[g]] - separation[fi - ni]),
                    // The other side of a pair follows its owner side, below.
                    Some(_) => return None,
                    None => None,
                }
            };
            (0..f.len()).find(|&b| {
                let mut q = fan_min_quality(&mesh.points, f, oc, true, b);
                if let Some(nc) = &other {
                    q = q.min(fan_min_quality(&mesh.points, f, nc, false, b));
                }
                q > tol
            })
        })
        .collect();
    for (k, c) in coupled.iter().enumerate() {
        if let Some(g) = *c
            && owner_side[k]
        {
            let n = mesh.faces.get(g).len();
            out[g] = match out[k + ni] {
                Some(b) if b >= 1 => Some(n - b),
                b => b,
            };
        }
    }
    out
}

/// Per face, the base point used for tracking: [`find_face_base_points`] with [`MIN_TET_QUALITY`],
/// point 0 where none is good enough (as OpenFOAM's `tetIndices` falls back).
pub fn tet_base_points(mesh: &PolyMesh, geom: &Geometry) -> Vec<usize> {
    find_face_base_points(mesh, geom, MIN_TET_QUALITY)
        .into_iter()
        .map(|b| b.unwrap_or(0))
        .collect()
}

/// One tet of the decomposition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tet {
    /// The cell.
    pub cell: usize,
    /// The face of the cell.
    pub face: usize,
    /// The triangle of the face's fan, `1..n-1`.
    pub tet_pt: usize,
}

impl Tet {
    /// The three point labels of the tet's face triangle `(base, a, b)`, ordered so that the triangle's
    /// normal points out of `cell`.
    pub fn face_tri(&self, mesh: &PolyMesh, base_pts: &[usize]) -> [usize; 3] {
        let f = mesh.faces.get(self.face);
        let n = f.len();
        // The same labels as `% n` everywhere, without an integer division in the usual case
        // (base and tet point already below n): this runs several times per parcel and sub-step.
        let wrap = |k: usize| if k < n { k } else { k % n };
        let base = wrap(base_pts[self.face]);
        let mut i = wrap(self.tet_pt + base);
        let mut j = if i + 1 < n { i + 1 } else { 0 };
        if mesh.owner[self.face] != self.cell {
            std::mem::swap(&mut i, &mut j);
        }
        [f[base], f[i], f[j]]
    }

    /// The four vertices `(cell centre, base, a, b)` (m).
    pub fn vertices(
        &self,
        mesh: &PolyMesh,
        geom: &Geometry,
        base_pts: &[usize],
    ) -> [Vector3<f64>; 4] {
        let [p0, p1, p2] = self.face_tri(mesh, base_pts);
        [
            geom.cell_centres[self.cell],
            mesh.points[p0],
            mesh.points[p1],
            mesh.points[p2],
        ]
    }

    /// Signed volume (m^3).
    pub fn volume(&self, mesh: &PolyMesh, geom: &Geometry, base_pts: &[usize]) -> f64 {
        let [a, b, c, d] = self.vertices(mesh, geom, base_pts);
        tet_volume(&a, &b, &c, &d)
    }
}

/// The tets of `cell`, face by face in the order of `cell_faces` (from
/// [`crate::mesh::addressing::cell_faces`]), then by `tet_pt`.
pub fn cell_tets<'a>(
    mesh: &'a PolyMesh,
    cell_faces: &'a CompactLists,
    cell: usize,
) -> impl Iterator<Item = Tet> + 'a {
    cell_faces.get(cell).iter().flat_map(move |&face| {
        let n = mesh.faces.get(face).len();
        (1..n - 1).map(move |tet_pt| Tet { cell, face, tet_pt })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::addressing::cell_faces;
    use crate::mesh::geometry::tests::box_mesh;

    #[test]
    fn regular_tet_quality_is_one() {
        let a = Vector3::new(1.0, 1.0, 1.0);
        let b = Vector3::new(1.0, -1.0, -1.0);
        let c = Vector3::new(-1.0, 1.0, -1.0);
        let d = Vector3::new(-1.0, -1.0, 1.0);
        let v = tet_volume(&a, &b, &c, &d);
        let q = tet_quality(&a, &b, &c, &d);
        assert!((v.abs() - 8.0 / 3.0).abs() < 1e-14);
        assert!((q.abs() - 1.0).abs() < 1e-12, "{q}");
        assert!((tet_circum_radius(&a, &b, &c, &d) - 3.0_f64.sqrt()).abs() < 1e-14);
    }

    #[test]
    fn tets_sum_to_cell_volume() {
        let mut m = box_mesh([3, 2, 2], [1.0, 2.0, 3.0]);
        // Grade x and shear it by y and z: cells become irregular but every face stays planar (the tet
        // decomposition and OpenFOAM's face-centre pyramids only agree on planar faces).
        for p in &mut m.points {
            p.x = p.x * p.x + 0.3 * p.y + 0.2 * p.z;
        }
        let g = Geometry::new(&m);
        let base = tet_base_points(&m, &g);
        let cf = cell_faces(&m);
        for c in 0..m.n_cells() {
            let tets: Vec<Tet> = cell_tets(&m, &cf, c).collect();
            assert_eq!(tets.len(), 12);
            let mut v = 0.0;
            for t in &tets {
                let tv = t.volume(&m, &g, &base);
                assert!(tv > 0.0);
                v += tv;
            }
            assert!(
                (v - g.cell_volumes[c]).abs() < 1e-12 * g.cell_volumes[c],
                "cell {c}: tets {v} vs {}",
                g.cell_volumes[c]
            );
        }
    }

    #[test]
    fn base_point_skips_bad_fan() {
        // A dart-shaped quad (point 2 is a reflex corner) listed from point 1: fanning from point 1
        // gives the inverted triangle (1, 2, 3), so the base moves to the next point, the reflex one.
        use crate::foam::Dict;
        use crate::mesh::polymesh::{CompactLists, Patch};
        let pts = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.4, 0.4, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.25, 0.2, -1.0),
        ];
        // One cell: the dart-shaped quad plus four triangles to the apex 4 below it.
        let mut faces = CompactLists::new();
        faces.push(&[1, 2, 3, 0]);
        faces.push(&[0, 4, 1]);
        faces.push(&[1, 4, 2]);
        faces.push(&[2, 4, 3]);
        faces.push(&[3, 4, 0]);
        let m = PolyMesh {
            points: pts,
            faces,
            owner: vec![0; 5],
            neighbour: vec![],
            patches: vec![Patch {
                name: "all".into(),
                kind: "wall".into(),
                start: 0,
                size: 5,
                in_groups: vec![],
                extra: Dict::default(),
            }],
        };
        let g = Geometry::new(&m);
        let b = find_face_base_points(&m, &g, MIN_TET_QUALITY);
        assert_eq!(b[0], Some(1));
        // Triangles have a single fan: base 0 is good.
        assert_eq!(&b[1..], &[Some(0); 4]);
    }
}

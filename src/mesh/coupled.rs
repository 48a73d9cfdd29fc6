//! Translational `cyclic` pairs as the mesh's Lagrangian and point-based users see them (tet base
//! points, parcel tracking, point interpolation, MPPIC averages): which patch face is coupled to
//! which, which side is the pair's owner, and which mesh points are the same point seen from the two
//! sides.
//!
//! Face `i` of a cyclic patch is face `i` of its `neighbourPatch`, and point `k` of that face is
//! point `(n - k) % n` of the neighbour face (the neighbour face runs the other way round from the
//! same vertex 0), as v1912's `cyclicPolyPatch` assumes (`coupledPoints`, `hitCyclicPatch`) and
//! blockMesh's ordering of cyclic faces guarantees. The pairing is read leniently here (a patch
//! whose neighbour is missing or of another size is left uncoupled); `field::cyclic::couple`
//! checks it, with the errors a user sees, before anything runs.

use super::geometry::Geometry;
use super::polymesh::{CompactLists, PolyMesh};

/// The index of the `neighbourPatch` of cyclic patch `pi`, if it names a cyclic patch of the same
/// size whose own `neighbourPatch` is `pi`.
pub fn cyclic_neighbour(mesh: &PolyMesh, pi: usize) -> Option<usize> {
    let p = mesh.patches.get(pi)?;
    if p.kind != "cyclic" {
        return None;
    }
    let name = p.extra.word("neighbourPatch").ok()?;
    let qi = mesh.patches.iter().position(|q| q.name == name)?;
    let q = &mesh.patches[qi];
    (qi != pi
        && q.kind == "cyclic"
        && q.size == p.size
        && q.extra.word("neighbourPatch").ok() == Some(p.name.as_str()))
    .then_some(qi)
}

/// The linear interpolation weight of face `f`'s own cell on a cyclic pair whose coupled face is
/// `g` (`cyclicFvPatch::makeWeights`): `d_g / (d_f + d_g)` with `d` each face's normal distance
/// `n . (C_f - C_cell)` to its cell centre.
pub fn weight(mesh: &PolyMesh, geom: &Geometry, f: usize, g: usize) -> f64 {
    let normal_dist = |f: usize| {
        (geom.face_areas[f] / geom.face_mag_areas[f])
            .dot(&(geom.face_centres[f] - geom.cell_centres[mesh.owner[f]]))
    };
    let (di, dni) = (normal_dist(f), normal_dist(g));
    dni / (di + dni)
}

/// v1912's `cyclicPolyPatch::owner()`: the side of a pair with the lower patch index.
pub fn is_owner_side(pi: usize, nbr: usize) -> bool {
    pi < nbr
}

/// Per boundary face (index `face - n_internal`), the coupled face on the other side of its cyclic
/// pair, `None` off cyclic patches.
pub fn coupled_faces(mesh: &PolyMesh) -> Vec<Option<usize>> {
    let ni = mesh.n_internal_faces();
    let mut out = vec![None; mesh.n_faces().saturating_sub(ni)];
    for (pi, p) in mesh.patches.iter().enumerate() {
        let Some(qi) = cyclic_neighbour(mesh, pi) else {
            continue;
        };
        let q = &mesh.patches[qi];
        for i in 0..p.size {
            if let Some(slot) = (p.start + i).checked_sub(ni).and_then(|k| out.get_mut(k)) {
                *slot = Some(q.start + i);
            }
        }
    }
    out
}

/// v1912's `cyclicPolyPatch::coupledPoints` of owner patch `pi` and its neighbour `qi`, as mesh
/// points: for every face, point `k` of this side with point `(n - k) % n` of the other side, each
/// point of this side once (in the order met), points the two sides share (a wedge axis) left out.
pub fn coupled_points(mesh: &PolyMesh, pi: usize, qi: usize) -> Vec<(usize, usize)> {
    let (p, q) = (&mesh.patches[pi], &mesh.patches[qi]);
    let mut seen = std::collections::HashSet::new();
    let mut pairs = Vec::new();
    for i in 0..p.size.min(q.size) {
        let (fa, fb) = (mesh.faces.get(p.start + i), mesh.faces.get(q.start + i));
        let n = fb.len();
        if n == 0 {
            continue;
        }
        for (k, &a) in fa.iter().enumerate() {
            if seen.contains(&a) {
                continue;
            }
            let b = fb[(n - k % n) % n];
            if a != b {
                seen.insert(a);
                pairs.push((a, b));
            }
        }
    }
    pairs
}

/// The coupled point pairs of every owner-side cyclic patch, in patch order: `(patch, pairs)`.
pub fn owner_point_pairs(mesh: &PolyMesh) -> Vec<(usize, Vec<(usize, usize)>)> {
    (0..mesh.patches.len())
        .filter_map(|pi| {
            let qi = cyclic_neighbour(mesh, pi)?;
            is_owner_side(pi, qi).then(|| (pi, coupled_points(mesh, pi, qi)))
        })
        .collect()
}

/// The groups of mesh points that are one point across cyclic pairs (two at a face of one pair,
/// four at an edge of a box periodic in two directions, ...), each group in increasing point order;
/// points coupled to no other are in no group.
pub fn point_groups(mesh: &PolyMesh) -> CompactLists {
    let np = mesh.n_points();
    let mut parent: Vec<usize> = (0..np).collect();
    fn root(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    let mut coupled = vec![false; np];
    for (_, pairs) in owner_point_pairs(mesh) {
        for (a, b) in pairs {
            if a >= np || b >= np {
                continue;
            }
            coupled[a] = true;
            coupled[b] = true;
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            if ra != rb {
                parent[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    let mut members: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for p in (0..np).filter(|&p| coupled[p]) {
        let r = root(&mut parent, p);
        members.entry(r).or_default().push(p);
    }
    let mut out = CompactLists::new();
    for g in members.values() {
        out.push(g);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::boxmesh::periodic_box;

    #[test]
    fn pairs_faces_and_points_of_a_doubly_periodic_box() {
        // 2 x 2 x 1 cells, periodic in x and y.
        let m = periodic_box([2, 2, 1], [2.0, 2.0, 1.0], [true, true, false]);
        let cf = coupled_faces(&m);
        let ni = m.n_internal_faces();
        let n_coupled = cf.iter().filter(|c| c.is_some()).count();
        assert_eq!(n_coupled, 8);
        for (k, c) in cf.iter().enumerate() {
            if let Some(g) = c {
                assert_eq!(cf[g - ni], Some(k + ni));
            }
        }
        let groups = point_groups(&m);
        let sizes: Vec<usize> = groups.iter().map(|g| g.len()).collect();
        // The 2 x 2 corner columns (z = 0 and z = 1) are 4-point groups; the 4 mid-edge points
        // on each of the two z levels pair up.
        assert_eq!(sizes.iter().filter(|&&s| s == 4).count(), 2);
        assert_eq!(sizes.iter().filter(|&&s| s == 2).count(), 4);
        for g in groups.iter() {
            let p0 = m.points[g[0]];
            for &p in g {
                let d = m.points[p] - p0;
                assert!((d.x % 2.0).abs() < 1e-12 && (d.y % 2.0).abs() < 1e-12 && d.z == 0.0);
            }
        }
    }
}

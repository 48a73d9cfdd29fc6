//! Merging of the block grids into one point list: points of two blocks that meet on a shared block
//! face are paired geometrically (within a tenth of the smallest point spacing on that face, squared),
//! and every pairing group becomes one point, numbered in the order of its first block point.

use std::collections::HashMap;

use super::block::BlockGrid;
use super::edges::V3;
use super::shapemesh::ShapeMesh;
use crate::constants::SMALL;

/// Union-find keeping the smallest label of each group as its root.
struct MinUnion(Vec<usize>);

impl MinUnion {
    fn find(&mut self, mut x: usize) -> usize {
        while self.0[x] != x {
            let up = self.0[self.0[x]];
            self.0[x] = up;
            x = up;
        }
        x
    }

    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra < rb {
            self.0[rb] = ra;
        } else if rb < ra {
            self.0[ra] = rb;
        }
    }
}

/// Global label of every block point after merging, and the number of merged points.
pub struct Merge {
    /// First global (unmerged) label of each block's points.
    pub offsets: Vec<usize>,
    /// New point label of each unmerged block point.
    pub map: Vec<usize>,
    /// Number of merged points.
    pub n_points: usize,
}

/// Merges the grids of blocks that share faces of `topo` (the mesh whose cells are the blocks).
/// `vertices` are the block vertices (for the collapse tolerance). Errors name the blocks involved.
pub fn merge_blocks(
    topo: &ShapeMesh,
    block_verts: &[[usize; 8]],
    vertices: &[V3],
    grids: &[BlockGrid],
) -> Result<Merge, String> {
    let mut offsets = Vec::with_capacity(grids.len());
    let mut total = 0;
    for g in grids {
        offsets.push(total);
        total += g.points.len();
    }
    let mut uf = MinUnion((0..total).collect());
    let mut touched = vec![false; total];
    let n_internal = topo.neighbour.len();

    for f in 0..topo.faces.len() {
        let pb = topo.owner[f];
        let Some(pside) = topo.cell_faces[pb].iter().position(|&x| x == f) else {
            return Err(format!("cannot find face {f} in block {pb}"));
        };
        let pg = &grids[pb];
        let pfaces = pg.side_faces(pside);

        // Points closer than this on one block face are collapsed (a degenerate block).
        let (mut lo, mut hi) = (vertices[block_verts[pb][0]], vertices[block_verts[pb][0]]);
        for &v in &block_verts[pb] {
            lo = lo.inf(&vertices[v]);
            hi = hi.sup(&vertices[v]);
        }
        let collapse_sq = (10.0 * SMALL * (hi - lo)).norm_squared();
        let mut tol_sq = 1.0 / SMALL;
        for q in &pfaces {
            for a in 0..4 {
                for b in 0..4 {
                    if a == b {
                        continue;
                    }
                    let d = (pg.points[q[a]] - pg.points[q[b]]).norm_squared();
                    if d < collapse_sq {
                        return Err(format!(
                            "block {pb} has collapsed points on its face {pside} (a degenerate block); \
                             degenerate blocks are not supported"
                        ));
                    }
                    tol_sq = tol_sq.min(d);
                }
            }
        }
        tol_sq /= 10.0;

        if f >= n_internal {
            continue;
        }
        let nb = topo.neighbour[f];
        let Some(nside) = topo.cell_faces[nb].iter().position(|&x| x == f) else {
            return Err(format!("cannot find face {f} in block {nb}"));
        };
        let ng = &grids[nb];
        let nfaces = ng.side_faces(nside);
        if nfaces.len() != pfaces.len() {
            return Err(format!(
                "blocks {pb} and {nb} share a face but have {} and {} cells on it",
                pfaces.len(),
                nfaces.len()
            ));
        }
        // Bucket the neighbour's face points on a grid of the tolerance.
        let h = tol_sq.sqrt();
        let key = |p: &V3| {
            (
                (p.x / h).floor() as i64,
                (p.y / h).floor() as i64,
                (p.z / h).floor() as i64,
            )
        };
        let mut buckets: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
        let mut seen = vec![false; ng.points.len()];
        for q in &nfaces {
            for &l in q {
                if !seen[l] {
                    seen[l] = true;
                    buckets.entry(key(&ng.points[l])).or_default().push(l);
                }
            }
        }
        for q in &pfaces {
            for &lp in q {
                let p = pg.points[lp];
                let (kx, ky, kz) = key(&p);
                let mut found = false;
                for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            let Some(cands) = buckets.get(&(kx + dx, ky + dy, kz + dz)) else {
                                continue;
                            };
                            for &ln in cands {
                                if (p - ng.points[ln]).norm_squared() < tol_sq {
                                    found = true;
                                    let (a, b) = (offsets[pb] + lp, offsets[nb] + ln);
                                    touched[a] = true;
                                    touched[b] = true;
                                    uf.union(a, b);
                                }
                            }
                        }
                    }
                }
                if !found {
                    return Err(format!(
                        "inconsistent point locations between blocks {pb} and {nb} on their shared \
                         face, probably due to inconsistent grading or cell counts"
                    ));
                }
            }
        }
        for q in &nfaces {
            for &ln in q {
                if !touched[offsets[nb] + ln] {
                    return Err(format!(
                        "unable to merge point {ln} of face {nside} of block {nb} with block {pb}"
                    ));
                }
            }
        }
    }

    let mut map = vec![0usize; total];
    let mut n = 0;
    for p in 0..total {
        let r = uf.find(p);
        if r == p {
            map[p] = n;
            n += 1;
        } else {
            map[p] = map[r];
        }
    }
    Ok(Merge {
        offsets,
        map,
        n_points: n,
    })
}

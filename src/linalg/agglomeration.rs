//! GAMG's agglomeration: the hierarchy of coarse addressings built by pairing cells across their
//! heaviest faces (OpenFOAM's pairGAMGAgglomeration, faceAreaPair or algebraicPair weights), cached on
//! the addressing when the weights are the mesh's face areas.

use std::sync::Arc;

use super::addressing::{Agglomeration, CachedAgglomeration, Coarsening, LduAddressing};
use super::controls::{Agglomerator, GamgControls};
use super::matrix::LduMatrix;

/// OpenFOAM's `GAMGAgglomeration` default `maxLevels`.
const MAX_LEVELS: usize = 50;

/// faceAreaPair's face weights from internal-face area vectors (m^2): `|Sf/sqrt|Sf| * (1, 1.01, 1.02)|`,
/// the slight anisotropy breaking ties on uniform meshes the way OpenFOAM does.
pub fn face_area_pair_weights(areas: &[[f64; 3]]) -> Vec<f64> {
    areas
        .iter()
        .map(|s| {
            let m = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt().sqrt();
            let v = [s[0] / m, s[1] / m * 1.01, s[2] / m * 1.02];
            (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
        })
        .collect()
}

/// Pairs each unmatched cell with its unmatched neighbour across the heaviest face; a cell left alone
/// joins the neighbouring cluster across its heaviest face (OpenFOAM's pairGAMGAgglomeration).
fn pair_agglomerate(addr: &LduAddressing, w: &[f64], forward: bool) -> (Vec<u32>, usize) {
    let n = addr.n_cells;
    let (la, ua) = (&addr.lower, &addr.upper);
    // Faces of each cell: first those it is upper of, then those it is lower of (OpenFOAM's order).
    let mut offs = vec![0usize; n + 1];
    for f in 0..ua.len() {
        offs[ua[f] as usize + 1] += 1;
        offs[la[f] as usize + 1] += 1;
    }
    for c in 0..n {
        offs[c + 1] += offs[c];
    }
    let mut fill = offs[..n].to_vec();
    let mut cell_faces = vec![0u32; 2 * ua.len()];
    for f in 0..ua.len() {
        let u = ua[f] as usize;
        cell_faces[fill[u]] = f as u32;
        fill[u] += 1;
    }
    for f in 0..la.len() {
        let l = la[f] as usize;
        cell_faces[fill[l]] = f as u32;
        fill[l] += 1;
    }
    const NONE: i64 = -1;
    let mut map = vec![NONE; n];
    let mut nc: i64 = 0;
    for k in 0..n {
        let c = if forward { k } else { n - 1 - k };
        if map[c] >= 0 {
            continue;
        }
        let mut best = None;
        let mut best_w = f64::NEG_INFINITY;
        for &f in &cell_faces[offs[c]..offs[c + 1]] {
            let f = f as usize;
            if map[ua[f] as usize] < 0 && map[la[f] as usize] < 0 && w[f] > best_w {
                best = Some(f);
                best_w = w[f];
            }
        }
        if let Some(f) = best {
            map[ua[f] as usize] = nc;
            map[la[f] as usize] = nc;
            nc += 1;
        } else {
            let mut best = None;
            let mut best_w = f64::NEG_INFINITY;
            for &f in &cell_faces[offs[c]..offs[c + 1]] {
                let f = f as usize;
                if w[f] > best_w {
                    best = Some(f);
                    best_w = w[f];
                }
            }
            if let Some(f) = best {
                map[c] = map[ua[f] as usize].max(map[la[f] as usize]);
            }
        }
    }
    for k in 0..n {
        let c = if forward { k } else { n - 1 - k };
        if map[c] < 0 {
            map[c] = nc;
            nc += 1;
        }
    }
    if !forward {
        // Renumber so that coarse cells still follow the fine cells' order.
        for m in &mut map {
            *m = nc - 1 - *m;
        }
    }
    (map.into_iter().map(|m| m as u32).collect(), nc as usize)
}

/// The coarse addressing of `restrict`: coarse faces in order of first appearance per coarse owner,
/// renumbered owner by owner (OpenFOAM's agglomerateLduAddressing).
pub(super) fn coarse_addressing(fine: &LduAddressing, restrict: &[u32], nc: usize) -> Coarsening {
    let (la, ua) = (&fine.lower, &fine.upper);
    let nf = ua.len();
    let mut face_restrict = vec![0i64; nf];
    // Per coarse owner, a chain of its coarse faces (provisional numbers) in order of creation.
    const END: u32 = u32::MAX;
    let mut head = vec![END; nc];
    let mut tail = vec![END; nc];
    let mut next: Vec<u32> = Vec::new();
    let mut nbr_of: Vec<u32> = Vec::new();
    for f in 0..nf {
        let (ru, rl) = (restrict[ua[f] as usize], restrict[la[f] as usize]);
        if ru == rl {
            face_restrict[f] = -(ru as i64 + 1);
            continue;
        }
        let (own, nei) = if ru > rl { (rl, ru) } else { (ru, rl) };
        let own = own as usize;
        let mut cf = head[own];
        while cf != END && nbr_of[cf as usize] != nei {
            cf = next[cf as usize];
        }
        if cf == END {
            cf = nbr_of.len() as u32;
            nbr_of.push(nei);
            next.push(END);
            if head[own] == END {
                head[own] = cf;
            } else {
                next[tail[own] as usize] = cf;
            }
            tail[own] = cf;
        }
        face_restrict[f] = cf as i64;
    }
    let ncf = nbr_of.len();
    let mut lower = Vec::with_capacity(ncf);
    let mut upper = Vec::with_capacity(ncf);
    let mut renum = vec![0u32; ncf];
    for (own, &first) in head.iter().enumerate() {
        let mut cf = first;
        while cf != END {
            renum[cf as usize] = lower.len() as u32;
            lower.push(own as u32);
            upper.push(nbr_of[cf as usize]);
            cf = next[cf as usize];
        }
    }
    let mut flip = vec![false; nf];
    for f in 0..nf {
        if face_restrict[f] >= 0 {
            let cf = renum[face_restrict[f] as usize];
            face_restrict[f] = cf as i64;
            // The fine face's upper cell lands on the coarse face's lower cell: flipped.
            flip[f] = lower[cf as usize] == restrict[ua[f] as usize];
        }
    }
    Coarsening {
        restrict: restrict.to_vec(),
        face_restrict,
        flip,
        addr: LduAddressing::new(nc, lower, upper),
    }
}

fn agglomerate(addr: &LduAddressing, weights: Vec<f64>, g: &GamgControls) -> Agglomeration {
    let mut steps: Vec<Coarsening> = Vec::new();
    let mut w = weights;
    let mut forward = true;
    let mut pair_levels = 0usize;
    while steps.len() < MAX_LEVELS - 1 {
        let fine = steps.last().map(|s| &s.addr).unwrap_or(addr);
        let (map, nc) = pair_agglomerate(fine, &w, forward);
        forward = !forward;
        // Stop before a level would fall below nCellsInCoarsestLevel, or if nothing was merged.
        if nc < g.n_cells_in_coarsest_level || nc >= fine.n_cells {
            break;
        }
        let step = coarse_addressing(fine, &map, nc);
        let mut cw = vec![0.0; step.addr.n_faces()];
        for (f, &cf) in step.face_restrict.iter().enumerate() {
            if cf >= 0 {
                cw[cf as usize] += w[f];
            }
        }
        w = cw;
        if !pair_levels.is_multiple_of(g.merge_levels.max(1)) {
            // mergeLevels: fold this step into the previous one.
            if let Some(prev) = steps.pop() {
                let before = steps.last().map(|s| &s.addr).unwrap_or(addr);
                let combined: Vec<u32> = prev
                    .restrict
                    .iter()
                    .map(|&c| step.restrict[c as usize])
                    .collect();
                steps.push(coarse_addressing(before, &combined, nc));
            }
        } else {
            steps.push(step);
        }
        pair_levels += 1;
    }
    Agglomeration { steps }
}

/// The agglomeration of `addr` for `a` as `g` asks: the cached one if it was built from the same face
/// weights (the same `Arc`) and parameters, else a new one (cached when the weights are given).
pub(super) fn agglomeration(
    a: &LduMatrix,
    addr: &LduAddressing,
    g: &GamgControls,
) -> Result<Arc<Agglomeration>, String> {
    Ok(match (g.agglomerator, &g.face_weights) {
        (Agglomerator::FaceAreaPair, Some(w)) => {
            if w.len() != addr.n_faces() {
                return Err(format!(
                    "GAMG faceAreaPair: {} face weights for {} faces",
                    w.len(),
                    addr.n_faces()
                ));
            }
            let params = (g.n_cells_in_coarsest_level, g.merge_levels);
            let mut cache = addr
                .gamg_cache
                .0
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner());
            match &*cache {
                Some(c) if Arc::ptr_eq(&c.weights, w) && c.params == params => c.agg.clone(),
                _ => {
                    let agg = Arc::new(agglomerate(addr, w.to_vec(), g));
                    *cache = Some(CachedAgglomeration {
                        weights: w.clone(),
                        params,
                        agg: agg.clone(),
                    });
                    agg
                }
            }
        }
        // Without face areas (or for algebraicPair) the coefficient magnitudes weigh the faces; they
        // change with the matrix, so nothing is cached.
        _ => Arc::new(agglomerate(
            addr,
            a.upper.iter().map(|u| u.abs()).collect(),
            g,
        )),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_a_chain() {
        // 6 cells in a row, heavier faces 0-1, 2-3, 4-5.
        let addr = LduAddressing::new(6, vec![0, 1, 2, 3, 4], vec![1, 2, 3, 4, 5]);
        let w = [3.0, 1.0, 3.0, 1.0, 3.0];
        let (map, nc) = pair_agglomerate(&addr, &w, true);
        assert_eq!((map, nc), (vec![0, 0, 1, 1, 2, 2], 3));
        let s = coarse_addressing(&addr, &[0, 0, 1, 1, 2, 2], 3);
        assert_eq!(s.addr.lower, vec![0, 1]);
        assert_eq!(s.addr.upper, vec![1, 2]);
        assert_eq!(s.face_restrict, vec![-1, 0, -2, 1, -3]);
        // Backward: the same pairs, numbered so coarse cells follow the fine order.
        let (map, nc) = pair_agglomerate(&addr, &w, false);
        assert_eq!((map, nc), (vec![0, 0, 1, 1, 2, 2], 3));
        // An odd cell joins its heaviest neighbour's cluster.
        let addr = LduAddressing::new(3, vec![0, 1], vec![1, 2]);
        let (map, nc) = pair_agglomerate(&addr, &[2.0, 1.0], true);
        assert_eq!((map, nc), (vec![0, 0, 0], 1));
    }

    #[test]
    fn face_area_weights() {
        let w = face_area_pair_weights(&[[4.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 4.0]]);
        assert_eq!(w, vec![2.0, 2.0 * 1.01, 2.0 * 1.02]);
    }
}

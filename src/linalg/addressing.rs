//! LDU addressing: the sparsity pattern of a finite-volume matrix, one off-diagonal pair per internal face.

use std::sync::{Arc, Mutex};

/// GAMG's agglomeration of this addressing, kept between solves as OpenFOAM caches it on the mesh
/// (`cacheAgglomeration`): built from the faceAreaPair weights it is keyed by.
#[derive(Default)]
pub(crate) struct AgglomerationCache(pub(crate) Mutex<Option<CachedAgglomeration>>);

/// One cached agglomeration and what it was built from.
pub(crate) struct CachedAgglomeration {
    /// The face weights (compared by identity: the caller shares one `Arc` for the mesh).
    pub(crate) weights: Arc<[f64]>,
    /// `nCellsInCoarsestLevel` and `mergeLevels` it was built with.
    pub(crate) params: (usize, usize),
    /// The hierarchy.
    pub(crate) agg: Arc<Agglomeration>,
}

impl Clone for AgglomerationCache {
    fn clone(&self) -> Self {
        // A copy of the addressing may be changed independently: it starts without a cache.
        AgglomerationCache::default()
    }
}

impl std::fmt::Debug for AgglomerationCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("AgglomerationCache")
    }
}

/// The agglomeration hierarchy: `steps[l]` coarsens level `l` (0 = the finest) to level `l + 1`.
pub(crate) struct Agglomeration {
    pub(crate) steps: Vec<Coarsening>,
}

/// One coarsening step: from a fine level to the next coarser one.
pub(crate) struct Coarsening {
    /// Coarse cell of each fine cell.
    pub(crate) restrict: Vec<u32>,
    /// Coarse face of each fine face, or `-(c + 1)` if the face lies inside coarse cell `c`.
    pub(crate) face_restrict: Vec<i64>,
    /// Whether the fine face's lower cell maps to the coarse face's upper cell.
    pub(crate) flip: Vec<bool>,
    /// The coarse level's addressing.
    pub(crate) addr: LduAddressing,
}

/// Lower/upper addressing of an LDU matrix: one off-diagonal pair per internal face, lower[f] < upper[f]
/// (OpenFOAM's owner/neighbour of internal faces, in face order).
#[derive(Clone, Debug, Default)]
pub struct LduAddressing {
    /// Number of cells (rows).
    pub n_cells: usize,
    /// Lower (owner) cell of each face.
    pub lower: Vec<u32>,
    /// Upper (neighbour) cell of each face.
    pub upper: Vec<u32>,
    /// Faces in order of their upper cell (stable in face order), as OpenFOAM's `losortAddr`.
    pub losort: Vec<u32>,
    /// `owner_start[c]..owner_start[c + 1]`: the faces whose lower cell is `c` (size `n_cells + 1`).
    pub owner_start: Vec<u32>,
    /// `losort_start[c]..losort_start[c + 1]`: the positions in `losort` of faces whose upper cell is `c`.
    pub losort_start: Vec<u32>,
    /// The lower cell of each face in `losort` order: the column of each below-diagonal entry when
    /// the matrix is walked row by row.
    pub(crate) losort_lower: Vec<u32>,
    /// Why the addressing cannot be used, if it cannot (checked by every solve).
    problem: Option<String>,
    /// GAMG's agglomeration, built on first use.
    pub(crate) gamg_cache: AgglomerationCache,
}

impl LduAddressing {
    /// Builds the derived addressing. Faces must be in upper-triangular order (lower non-decreasing,
    /// lower < upper < n_cells); otherwise every solve returns an error saying what is wrong.
    pub fn new(n_cells: usize, lower: Vec<u32>, upper: Vec<u32>) -> Self {
        let problem = Self::find_problem(n_cells, &lower, &upper);
        let n_faces = if problem.is_some() { 0 } else { lower.len() };
        let mut owner_start = vec![0u32; n_cells + 1];
        let mut losort_start = vec![0u32; n_cells + 1];
        for f in 0..n_faces {
            owner_start[lower[f] as usize + 1] += 1;
            losort_start[upper[f] as usize + 1] += 1;
        }
        for c in 0..n_cells {
            owner_start[c + 1] += owner_start[c];
            losort_start[c + 1] += losort_start[c];
        }
        // A counting sort by upper cell keeps faces of one upper cell in face order (OpenFOAM's order).
        let mut fill: Vec<u32> = losort_start[..n_cells].to_vec();
        let mut losort = vec![0u32; n_faces];
        for f in 0..n_faces {
            let u = upper[f] as usize;
            losort[fill[u] as usize] = f as u32;
            fill[u] += 1;
        }
        let losort_lower = losort.iter().map(|&f| lower[f as usize]).collect();
        LduAddressing {
            n_cells,
            lower,
            upper,
            losort,
            owner_start,
            losort_start,
            losort_lower,
            problem,
            gamg_cache: AgglomerationCache::default(),
        }
    }

    fn find_problem(n_cells: usize, lower: &[u32], upper: &[u32]) -> Option<String> {
        if lower.len() != upper.len() {
            return Some(format!(
                "LDU addressing: {} lower but {} upper addresses",
                lower.len(),
                upper.len()
            ));
        }
        if n_cells >= u32::MAX as usize || lower.len() >= u32::MAX as usize {
            return Some("LDU addressing: more than 2^32 - 1 cells or faces".into());
        }
        let mut prev = 0u32;
        for (f, (&l, &u)) in lower.iter().zip(upper).enumerate() {
            if l >= u || u as usize >= n_cells {
                return Some(format!(
                    "LDU addressing: face {f} has lower {l}, upper {u} with {n_cells} cells; \
                     required: lower < upper < number of cells"
                ));
            }
            if l < prev {
                return Some(format!(
                    "LDU addressing: face {f} has lower cell {l} after lower cell {prev}; faces must be \
                     in upper-triangular order (sorted by lower cell)"
                ));
            }
            prev = l;
        }
        None
    }

    /// Number of faces (off-diagonal pairs).
    pub fn n_faces(&self) -> usize {
        self.lower.len()
    }

    /// `Err` with the reason if this addressing cannot be solved on.
    pub fn check(&self) -> Result<(), String> {
        match &self.problem {
            Some(p) => Err(p.clone()),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn losort_and_starts() {
        // 4 cells: faces (0,1) (0,2) (1,3) (2,3)
        let a = LduAddressing::new(4, vec![0, 0, 1, 2], vec![1, 2, 3, 3]);
        assert!(a.check().is_ok());
        assert_eq!(a.owner_start, vec![0, 2, 3, 4, 4]);
        assert_eq!(a.losort_start, vec![0, 0, 1, 2, 4]);
        assert_eq!(a.losort, vec![0, 1, 2, 3]);
        let b = LduAddressing::new(3, vec![0, 0, 1], vec![2, 1, 2]);
        assert_eq!(b.losort, vec![1, 0, 2]);
    }

    #[test]
    fn bad_addressing_is_reported() {
        assert!(LduAddressing::new(2, vec![1], vec![0]).check().is_err());
        assert!(LduAddressing::new(2, vec![0], vec![2]).check().is_err());
        assert!(
            LduAddressing::new(3, vec![1, 0], vec![2, 1])
                .check()
                .is_err()
        );
        assert!(LduAddressing::new(3, vec![0], vec![]).check().is_err());
    }
}

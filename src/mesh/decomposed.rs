//! Decomposed cases as OpenFOAM's `decomposePar` lays them out: `processorN/constant/polyMesh` for
//! N = 0, 1, ... with `processor` patches (`myProcNo`, `neighbProcNo`) between the pieces, and four
//! addressing files that map each piece back to the undecomposed mesh:
//!
//! | file | one entry per | value |
//! |---|---|---|
//! | `cellProcAddressing` | local cell | the global cell |
//! | `pointProcAddressing` | local point | the global point |
//! | `faceProcAddressing` | local face | 1 + the global face, negative where the local face is the global one turned round (the neighbour side of a face cut by the decomposition) |
//! | `boundaryProcAddressing` | local patch | the global patch, -1 for a processor patch |
//!
//! [`read_decomposed`] reads every piece and [`DecomposedMesh::check`] checks that the pieces fit
//! together: the processor patches come in pairs of equal size whose faces are the same global faces,
//! one side turned round. [`DecomposedMesh::check_against`] checks the pieces against the undecomposed
//! mesh (every global cell in exactly one piece, points and faces mapped), and
//! [`DecomposedMesh::reconstruct_cells`] gathers a per-piece cell field into the global one, as
//! `reconstructPar` does for internal fields.

use std::path::{Path, PathBuf};

use crate::case::decomposed::numbered_processor_dirs;
use crate::foam::{FoamError, FoamResult, Item};

use super::io::read_polymesh;
use super::polymesh::PolyMesh;

/// A `processor` patch of one piece.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProcessorPatch {
    /// Index of the patch in its piece's mesh.
    pub patch: usize,
    /// `myProcNo`: the piece it belongs to.
    pub my_proc: usize,
    /// `neighbProcNo`: the piece across.
    pub neighb_proc: usize,
}

/// One piece of a decomposed mesh, `processorN/constant/polyMesh`, with its addressing.
#[derive(Clone, Debug)]
pub struct ProcessorMesh {
    /// The piece's directory (`case/processorN`).
    pub dir: PathBuf,
    /// The piece's mesh.
    pub mesh: PolyMesh,
    /// The global cell of every local cell.
    pub cell_addr: Vec<usize>,
    /// The global point of every local point.
    pub point_addr: Vec<usize>,
    /// The global face of every local face, and whether the local face is the global one turned
    /// round.
    pub face_addr: Vec<(usize, bool)>,
    /// The global patch of every local patch; `None` for processor patches.
    pub boundary_addr: Vec<Option<usize>>,
    /// The processor patches.
    pub processor_patches: Vec<ProcessorPatch>,
}

/// Every piece of a decomposed case, in processor order.
#[derive(Clone, Debug)]
pub struct DecomposedMesh {
    /// `processor0`, `processor1`, ...
    pub processors: Vec<ProcessorMesh>,
}

/// Reads the integer list of `dir/name` (plain or gzipped).
fn read_labels(dir: &Path, name: &str) -> FoamResult<Vec<i64>> {
    let path = dir.join(name);
    if !path.is_file() && !dir.join(format!("{name}.gz")).is_file() {
        return Err(FoamError::file(
            &path,
            format!("decomposed case: '{name}' is missing (decomposePar writes it)"),
        ));
    }
    let f = crate::foam::read_file(&path)?;
    f.items
        .iter()
        .find_map(Item::as_list)
        .and_then(|l| l.to_labels())
        .ok_or_else(|| FoamError::file(&path, format!("{name}: expected a labelList")))
}

/// The labels of `name` as indices below `bound`, one per `count` entity.
fn index_list(
    dir: &Path,
    name: &str,
    count: usize,
    bound: Option<usize>,
) -> FoamResult<Vec<usize>> {
    let v = read_labels(dir, name)?;
    let path = dir.join(name);
    if v.len() != count {
        return Err(FoamError::file(
            &path,
            format!(
                "{name} has {} entries, the piece's mesh {count}: one per entity is expected",
                v.len()
            ),
        ));
    }
    v.iter()
        .enumerate()
        .map(|(i, &x)| {
            if x < 0 || bound.is_some_and(|b| x as usize >= b) {
                Err(FoamError::file(
                    &path,
                    format!("{name}: entry {i} is {x}, outside the undecomposed mesh"),
                ))
            } else {
                Ok(x as usize)
            }
        })
        .collect()
}

/// Reads one piece, `dir` being `case/processorN`.
pub fn read_processor(dir: &Path, n: usize) -> FoamResult<ProcessorMesh> {
    let poly = dir.join("constant/polyMesh");
    let mesh = read_polymesh(&poly)?;
    let cell_addr = index_list(&poly, "cellProcAddressing", mesh.n_cells(), None)?;
    let point_addr = index_list(&poly, "pointProcAddressing", mesh.n_points(), None)?;
    let faces = read_labels(&poly, "faceProcAddressing")?;
    let path = poly.join("faceProcAddressing");
    if faces.len() != mesh.n_faces() {
        return Err(FoamError::file(
            &path,
            format!(
                "faceProcAddressing has {} entries, the piece's mesh {} faces",
                faces.len(),
                mesh.n_faces()
            ),
        ));
    }
    let face_addr = faces
        .iter()
        .enumerate()
        .map(|(i, &x)| match x {
            0 => Err(FoamError::file(
                &path,
                format!(
                    "faceProcAddressing: entry {i} is 0 (entries are 1 + the global face, signed)"
                ),
            )),
            x => Ok(((x.unsigned_abs() - 1) as usize, x < 0)),
        })
        .collect::<FoamResult<Vec<_>>>()?;
    let bpath = poly.join("boundaryProcAddressing");
    let patches = read_labels(&poly, "boundaryProcAddressing")?;
    if patches.len() != mesh.patches.len() {
        return Err(FoamError::file(
            &bpath,
            format!(
                "boundaryProcAddressing has {} entries, the piece's mesh {} patches",
                patches.len(),
                mesh.patches.len()
            ),
        ));
    }
    let mut boundary_addr = Vec::with_capacity(patches.len());
    let mut processor_patches = Vec::new();
    for (i, (p, &g)) in mesh.patches.iter().zip(&patches).enumerate() {
        let is_proc = p.kind == "processor" || p.kind == "processorCyclic";
        if is_proc != (g < 0) {
            return Err(FoamError::file(
                &bpath,
                format!(
                    "boundaryProcAddressing: patch '{}' (type {}) maps to {g}; processor patches map \
                     to -1, the others to a patch of the undecomposed mesh",
                    p.name, p.kind
                ),
            ));
        }
        boundary_addr.push(if is_proc { None } else { Some(g as usize) });
        if is_proc {
            let proc_no = |key: &str| -> FoamResult<usize> {
                let v = p.extra.label(key)?;
                usize::try_from(v).map_err(|_| {
                    FoamError::file(
                        &poly.join("boundary"),
                        format!("patch '{}': {key} {v} is negative", p.name),
                    )
                })
            };
            let (my_proc, neighb_proc) = (proc_no("myProcNo")?, proc_no("neighbProcNo")?);
            if my_proc != n {
                return Err(FoamError::file(
                    &poly.join("boundary"),
                    format!(
                        "patch '{}': myProcNo {my_proc} in processor{n}'s mesh",
                        p.name
                    ),
                ));
            }
            processor_patches.push(ProcessorPatch {
                patch: i,
                my_proc,
                neighb_proc,
            });
        }
    }
    Ok(ProcessorMesh {
        dir: dir.to_path_buf(),
        mesh,
        cell_addr,
        point_addr,
        face_addr,
        boundary_addr,
        processor_patches,
    })
}

/// Reads every piece of the decomposed case `case`; an error if there is none.
pub fn read_decomposed(case: &Path) -> FoamResult<DecomposedMesh> {
    let dirs = numbered_processor_dirs(case)?;
    if dirs.is_empty() {
        return Err(FoamError::file(
            case,
            "not a decomposed case: no processor0, processor1, ... directories",
        ));
    }
    let processors = dirs
        .iter()
        .enumerate()
        .map(|(n, d)| read_processor(d, n))
        .collect::<FoamResult<Vec<_>>>()?;
    Ok(DecomposedMesh { processors })
}

impl DecomposedMesh {
    /// Checks that the pieces fit together: every processor patch (p -> q) has its partner (q -> p)
    /// on piece q, of the same size, with the i-th faces of the two the same global face, turned round
    /// on exactly one side. Errors name the piece and the patch.
    pub fn check(&self) -> FoamResult<()> {
        let n = self.processors.len();
        for (p, piece) in self.processors.iter().enumerate() {
            for pp in &piece.processor_patches {
                let patch = &piece.mesh.patches[pp.patch];
                let here = || piece.dir.join("constant/polyMesh/boundary");
                if pp.neighb_proc >= n || pp.neighb_proc == p {
                    return Err(FoamError::file(
                        &here(),
                        format!(
                            "patch '{}': neighbProcNo {} names no other piece (pieces 0..{})",
                            patch.name,
                            pp.neighb_proc,
                            n - 1
                        ),
                    ));
                }
                let other = &self.processors[pp.neighb_proc];
                let partners: Vec<&ProcessorPatch> = other
                    .processor_patches
                    .iter()
                    .filter(|q| q.neighb_proc == p)
                    .collect();
                let this_rank = piece
                    .processor_patches
                    .iter()
                    .filter(|q| q.neighb_proc == pp.neighb_proc)
                    .position(|q| q.patch == pp.patch)
                    .unwrap_or(0);
                let Some(partner) = partners.get(this_rank) else {
                    return Err(FoamError::file(
                        &here(),
                        format!(
                            "patch '{}': processor{} has no processor patch back to processor{p}",
                            patch.name, pp.neighb_proc
                        ),
                    ));
                };
                let opatch = &other.mesh.patches[partner.patch];
                if opatch.size != patch.size {
                    return Err(FoamError::file(
                        &here(),
                        format!(
                            "patch '{}' has {} faces, its partner '{}' on processor{} {}",
                            patch.name, patch.size, opatch.name, pp.neighb_proc, opatch.size
                        ),
                    ));
                }
                for i in 0..patch.size {
                    let (g, flip) = piece.face_addr[patch.start + i];
                    let (og, oflip) = other.face_addr[opatch.start + i];
                    if g != og || flip == oflip {
                        return Err(FoamError::file(
                            &here(),
                            format!(
                                "patch '{}' face {i} is global face {g}, its partner '{}' on \
                                 processor{} has global face {og} there (they must be the same face, \
                                 turned round on one side)",
                                patch.name, opatch.name, pp.neighb_proc
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// Checks the pieces against the undecomposed mesh `serial`: every global cell in exactly one
    /// piece, every local point at its global point's position, every local face the global face's
    /// points (turned round where flagged) and every non-processor patch face in the global patch.
    pub fn check_against(&self, serial: &PolyMesh) -> FoamResult<()> {
        let mut owner_of = vec![usize::MAX; serial.n_cells()];
        for (p, piece) in self.processors.iter().enumerate() {
            let here = |name: &str| piece.dir.join("constant/polyMesh").join(name);
            for (c, &g) in piece.cell_addr.iter().enumerate() {
                if g >= owner_of.len() || owner_of[g] != usize::MAX {
                    return Err(FoamError::file(
                        &here("cellProcAddressing"),
                        format!(
                            "local cell {c} maps to global cell {g}, outside the mesh or already in a piece"
                        ),
                    ));
                }
                owner_of[g] = p;
            }
            for (i, &g) in piece.point_addr.iter().enumerate() {
                if serial.points.get(g) != Some(&piece.mesh.points[i]) {
                    return Err(FoamError::file(
                        &here("pointProcAddressing"),
                        format!("local point {i} is not at global point {g}"),
                    ));
                }
            }
            for (f, &(g, flip)) in piece.face_addr.iter().enumerate() {
                if g >= serial.n_faces() {
                    return Err(FoamError::file(
                        &here("faceProcAddressing"),
                        format!("local face {f} maps to global face {g}, outside the mesh"),
                    ));
                }
                let local: Vec<usize> = piece
                    .mesh
                    .faces
                    .get(f)
                    .iter()
                    .map(|&q| piece.point_addr[q])
                    .collect();
                let global = serial.faces.get(g);
                let same = if flip {
                    // Turned round: the same first point, the rest in reverse order.
                    local.len() == global.len()
                        && local.first() == global.first()
                        && local[1..].iter().eq(global[1..].iter().rev())
                } else {
                    local == global
                };
                if !same {
                    return Err(FoamError::file(
                        &here("faceProcAddressing"),
                        format!(
                            "local face {f} does not have the points of global face {g}{}",
                            if flip { " turned round" } else { "" }
                        ),
                    ));
                }
            }
            for (lp, gp) in piece.mesh.patches.iter().zip(&piece.boundary_addr) {
                let Some(gp) = *gp else { continue };
                let Some(global) = serial.patches.get(gp) else {
                    return Err(FoamError::file(
                        &here("boundaryProcAddressing"),
                        format!(
                            "patch '{}' maps to global patch {gp}, which does not exist",
                            lp.name
                        ),
                    ));
                };
                let inside = (lp.start..lp.start + lp.size).all(|f| {
                    let g = piece.face_addr[f].0;
                    g >= global.start && g < global.start + global.size
                });
                if !inside || lp.name != global.name {
                    return Err(FoamError::file(
                        &here("boundaryProcAddressing"),
                        format!(
                            "patch '{}' does not map onto global patch '{}'",
                            lp.name, global.name
                        ),
                    ));
                }
            }
        }
        if let Some(c) = owner_of.iter().position(|&p| p == usize::MAX) {
            return Err(FoamError::msg(format!(
                "decomposed case: global cell {c} is in no piece"
            )));
        }
        Ok(())
    }

    /// Gathers per-piece cell values (`values[p]` one per local cell of piece p) into one value per
    /// global cell of a mesh of `n_cells` cells.
    pub fn reconstruct_cells<T: Copy + Default>(
        &self,
        values: &[Vec<T>],
        n_cells: usize,
    ) -> FoamResult<Vec<T>> {
        if values.len() != self.processors.len() {
            return Err(FoamError::msg(format!(
                "reconstruct: {} pieces of values for {} pieces",
                values.len(),
                self.processors.len()
            )));
        }
        let mut out = vec![T::default(); n_cells];
        for (piece, v) in self.processors.iter().zip(values) {
            if v.len() != piece.cell_addr.len() {
                return Err(FoamError::msg(format!(
                    "reconstruct: {} values for the {} cells of {}",
                    v.len(),
                    piece.cell_addr.len(),
                    piece.dir.display()
                )));
            }
            for (&g, &x) in piece.cell_addr.iter().zip(v) {
                let slot = out.get_mut(g).ok_or_else(|| {
                    FoamError::msg(format!("reconstruct: global cell {g} beyond {n_cells}"))
                })?;
                *slot = x;
            }
        }
        Ok(out)
    }

    /// Cells per piece, and the largest over the mean (1 = balanced).
    pub fn balance(&self) -> (Vec<usize>, f64) {
        let cells: Vec<usize> = self.processors.iter().map(|p| p.cell_addr.len()).collect();
        let mean = cells.iter().sum::<usize>() as f64 / cells.len().max(1) as f64;
        let max = cells.iter().copied().max().unwrap_or(0) as f64;
        (cells, if mean > 0.0 { max / mean } else { 1.0 })
    }
}

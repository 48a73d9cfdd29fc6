//! v1912's `FaceCellWave`: information carried from a set of seed faces through the mesh, face to
//! cell to face, until nothing changes. The meshWave wall distance, the vanDriest delta's wall
//! distance with its y* and the smooth delta use it; what a cell or face keeps is the info type's
//! ([`WaveInfo`]).
//!
//! The result depends on the order, so the wave follows v1912 step for step: each pass takes the
//! changed faces in the order they changed to their owner then neighbour cell, then the changed
//! cells to their faces (a cell's faces: those it owns, then those it neighbours, each in face
//! order); a cell or face is offered a neighbour's info only when it does not already hold an
//! equal one. At most `n_cells + 1` passes. Coupled (cyclic) patches do not carry the wave: the
//! callers refuse or do not need them.

use nalgebra::Vector3;

use crate::field::FvMesh;
use crate::mesh::PolyMesh;

/// v1912's `FaceCellWave::propagationTol_`.
pub const TOL: f64 = 0.01;

/// What a cell or face holds in the wave.
pub trait WaveInfo: Copy {
    /// Whether it has been set.
    fn valid(&self) -> bool;
    /// v1912's `equal`: the wave skips a neighbour whose info equals this one.
    fn equal(&self, other: &Self) -> bool;
    /// Takes `other` (a neighbouring face's info) in the cell whose centre is `centre`; true if
    /// this changed and must propagate.
    fn update_cell(&mut self, centre: &Vector3<f64>, other: &Self) -> bool;
    /// Takes `other` (a neighbouring cell's info) on the face whose centre is `centre`.
    fn update_face(&mut self, centre: &Vector3<f64>, other: &Self) -> bool;
}

/// The face owners (internal and boundary) and each cell's faces in v1912's order.
pub struct Topology {
    /// Owner cell of every face.
    pub owner: Vec<usize>,
    /// A cell's faces: owned ones, then neighboured ones, each ascending (`primitiveMesh::cells`).
    pub cell_faces: Vec<Vec<usize>>,
}

impl Topology {
    /// The topology of `mesh` (`poly` for the boundary faces' owners).
    pub fn new(mesh: &FvMesh, poly: &PolyMesh) -> Topology {
        let n_int = mesh.n_internal;
        let owner: Vec<usize> = (0..mesh.cf.len())
            .map(|f| {
                if f < n_int {
                    mesh.owner[f] as usize
                } else {
                    poly.owner[f]
                }
            })
            .collect();
        let mut cell_faces: Vec<Vec<usize>> = vec![Vec::new(); mesh.n_cells];
        for (f, o) in owner.iter().enumerate() {
            cell_faces[*o].push(f);
        }
        for f in 0..n_int {
            cell_faces[mesh.neighbour[f] as usize].push(f);
        }
        Topology { owner, cell_faces }
    }
}

/// Runs the wave from `seeds` (face, info; set in this order, as v1912's `setFaceInfo`) over
/// `face_info` and `cell_info`, which hold the start values of every face and cell.
pub fn run<T: WaveInfo>(
    mesh: &FvMesh,
    topo: &Topology,
    seeds: &[(usize, T)],
    face_info: &mut [T],
    cell_info: &mut [T],
) {
    let n_int = mesh.n_internal;
    let n_cells = mesh.n_cells;
    let mut face_changed = vec![false; face_info.len()];
    let mut cell_changed = vec![false; n_cells];
    let mut changed_faces = Vec::new();
    let mut changed_cells = Vec::new();
    for (f, info) in seeds {
        face_info[*f] = *info;
        if !face_changed[*f] {
            face_changed[*f] = true;
            changed_faces.push(*f);
        }
    }
    for _ in 0..n_cells + 1 {
        for &f in &changed_faces {
            let new = face_info[f];
            let mut to_cell = |c: usize| {
                let cur = &mut cell_info[c];
                if !cur.equal(&new) && cur.update_cell(&mesh.c[c], &new) && !cell_changed[c] {
                    cell_changed[c] = true;
                    changed_cells.push(c);
                }
            };
            to_cell(topo.owner[f]);
            if f < n_int {
                to_cell(mesh.neighbour[f] as usize);
            }
            face_changed[f] = false;
        }
        changed_faces.clear();
        if changed_cells.is_empty() {
            break;
        }
        for &c in &changed_cells {
            let new = cell_info[c];
            for &f in &topo.cell_faces[c] {
                let cur = &mut face_info[f];
                if !cur.equal(&new) && cur.update_face(&mesh.cf[f], &new) && !face_changed[f] {
                    face_changed[f] = true;
                    changed_faces.push(f);
                }
            }
            cell_changed[c] = false;
        }
        changed_cells.clear();
        if changed_faces.is_empty() {
            break;
        }
    }
}

//! The distance to the nearest wall in every cell and on every patch face, as OpenFOAM v1912's
//! `wallDist` computes it with `method meshWave` (fvSchemes' `wallDist` dictionary): the nearest
//! wall-face centre found by a wave from the wall faces through faces and cells, then the true
//! distance to the nearby wall faces in the cells that touch a wall (`correctWalls`, default on).
//!
//! The wave follows v1912's `FaceCellWave` step for step, since its result depends on the order:
//! each pass takes the changed faces in the order they changed to their owner then neighbour cell,
//! then the changed cells to their faces (a cell's faces: those it owns, then those it
//! neighbours, each in face order). A cell or face takes a neighbour's wall point when it is nearer,
//! unless the improvement of the squared distance is below 1 % of it (v1912's propagation
//! tolerance); a face takes `sqrt(d^2) + SMALL`.

use nalgebra::Vector3;

use crate::constants::SMALL;
use crate::field::FvMesh;
use crate::mesh::PolyMesh;

type V3 = Vector3<f64>;

/// v1912's `FaceCellWave::propagationTol_`.
const TOL: f64 = 0.01;

/// A wall point and the squared distance to it (`distSqr < 0`: not reached yet).
#[derive(Clone, Copy)]
struct Info {
    origin: V3,
    dist_sqr: f64,
}

impl Info {
    fn valid(&self) -> bool {
        self.dist_sqr > -SMALL
    }

    /// v1912's `wallPoint::update` for the point `pt`.
    fn update(&mut self, pt: &V3, other: &Info) -> bool {
        let d2 = (pt - other.origin).norm_squared();
        if !self.valid() {
            self.dist_sqr = d2;
            self.origin = other.origin;
            return true;
        }
        let diff = self.dist_sqr - d2;
        if diff < 0.0 {
            return false;
        }
        if diff < SMALL || (self.dist_sqr > SMALL && diff / self.dist_sqr < TOL) {
            return false;
        }
        self.dist_sqr = d2;
        self.origin = other.origin;
        true
    }
}

/// Cell and patch-face wall distances (m).
#[derive(Clone, Debug)]
pub struct WallDistance {
    /// Per cell.
    pub cells: Vec<f64>,
    /// Per patch face (empty on `empty` patches).
    pub patches: Vec<Vec<f64>>,
}

/// The wall distance of `mesh` (`poly`: its faces and points) to the patches of type `wall`.
pub fn mesh_wave(mesh: &FvMesh, poly: &PolyMesh) -> WallDistance {
    let n_faces = mesh.cf.len();
    let n_int = mesh.n_internal;
    let n_cells = mesh.n_cells;
    let owner: Vec<usize> = (0..n_faces)
        .map(|f| {
            if f < n_int {
                mesh.owner[f] as usize
            } else {
                poly.owner[f]
            }
        })
        .collect();
    // A cell's faces: owned ones, then neighboured ones, each ascending (primitiveMesh::cells).
    let mut cell_faces: Vec<Vec<usize>> = vec![Vec::new(); n_cells];
    for (f, o) in owner.iter().enumerate() {
        cell_faces[*o].push(f);
    }
    for f in 0..n_int {
        cell_faces[mesh.neighbour[f] as usize].push(f);
    }
    let unset = Info {
        origin: V3::repeat(f64::MAX),
        dist_sqr: -f64::MAX,
    };
    let mut face_info = vec![unset; n_faces];
    let mut cell_info = vec![unset; n_cells];
    let mut face_changed = vec![false; n_faces];
    let mut cell_changed = vec![false; n_cells];
    let mut changed_faces = Vec::new();
    let mut changed_cells = Vec::new();
    let walls: Vec<usize> = (0..mesh.patches.len())
        .filter(|&p| mesh.patches[p].kind == "wall")
        .collect();
    for &pi in &walls {
        let p = &mesh.patches[pi];
        for i in 0..p.size {
            let f = p.start + i;
            face_info[f] = Info {
                origin: mesh.cf[f],
                dist_sqr: 0.0,
            };
            face_changed[f] = true;
            changed_faces.push(f);
        }
    }
    let max_iter = n_cells + 1;
    for _ in 0..max_iter {
        // Faces to cells.
        for &f in &changed_faces {
            let new = face_info[f];
            let mut to_cell = |c: usize| {
                let cur = &mut cell_info[c];
                if cur.origin != new.origin && cur.update(&mesh.c[c], &new) && !cell_changed[c] {
                    cell_changed[c] = true;
                    changed_cells.push(c);
                }
            };
            to_cell(owner[f]);
            if f < n_int {
                to_cell(mesh.neighbour[f] as usize);
            }
            face_changed[f] = false;
        }
        changed_faces.clear();
        if changed_cells.is_empty() {
            break;
        }
        // Cells to faces.
        for &c in &changed_cells {
            let new = cell_info[c];
            for &f in &cell_faces[c] {
                let cur = &mut face_info[f];
                if cur.origin != new.origin && cur.update(&mesh.cf[f], &new) && !face_changed[f] {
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
    let mut cells: Vec<f64> = cell_info
        .iter()
        .map(|i| {
            if i.valid() {
                i.dist_sqr.sqrt()
            } else {
                i.dist_sqr
            }
        })
        .collect();
    let patches = mesh
        .patches
        .iter()
        .map(|p| {
            if p.is_empty_patch() {
                return Vec::new();
            }
            (0..p.size)
                .map(|i| {
                    let fi = &face_info[p.start + i];
                    if fi.valid() {
                        fi.dist_sqr.sqrt() + SMALL
                    } else {
                        fi.dist_sqr
                    }
                })
                .collect()
        })
        .collect();
    correct_walls(mesh, poly, &walls, &owner, &mut cells);
    WallDistance { cells, patches }
}

/// v1912's `correctBoundaryFaceCells` then `correctBoundaryPointCells`: the cells with a wall
/// face take the distance to the nearest of that face's point neighbours on its patch (the last
/// such face of the cell wins); the other cells with a wall point, the distance to the nearest
/// wall face around that point (the first such point wins).
fn correct_walls(
    mesh: &FvMesh,
    poly: &PolyMesh,
    walls: &[usize],
    owner: &[usize],
    cells: &mut [f64],
) {
    let mut done = vec![false; mesh.n_cells];
    for &pi in walls {
        let p = &mesh.patches[pi];
        let nbrs = super::wall_functions::point_neighbour_faces(poly, p.start, p.size);
        for i in 0..p.size {
            let c = owner[p.start + i];
            cells[c] = nbrs[i]
                .iter()
                .map(|&j| {
                    super::wall_functions::face_distance(
                        &mesh.c[c],
                        poly.faces.get(p.start + j),
                        &poly.points,
                        &mesh.cf[p.start + j],
                    )
                })
                .fold(f64::INFINITY, f64::min);
            done[c] = true;
        }
    }
    // Cells around each wall point (ascending), for the points of the wall patches.
    let mut point_cells: std::collections::HashMap<usize, Vec<usize>> =
        std::collections::HashMap::new();
    for &pi in walls {
        let p = &mesh.patches[pi];
        for i in 0..p.size {
            for &pt in poly.faces.get(p.start + i) {
                point_cells.entry(pt).or_default();
            }
        }
    }
    for (f, face) in poly.faces.iter().enumerate() {
        for &pt in face {
            if let Some(v) = point_cells.get_mut(&pt) {
                v.push(owner[f]);
                if f < mesh.n_internal {
                    v.push(mesh.neighbour[f] as usize);
                }
            }
        }
    }
    for v in point_cells.values_mut() {
        v.sort_unstable();
        v.dedup();
    }
    for &pi in walls {
        let p = &mesh.patches[pi];
        // The patch's points in order of first use, and the patch faces around each.
        let mut order: Vec<usize> = Vec::new();
        let mut faces_of: std::collections::HashMap<usize, Vec<usize>> =
            std::collections::HashMap::new();
        for i in 0..p.size {
            for &pt in poly.faces.get(p.start + i) {
                let e = faces_of.entry(pt).or_default();
                if e.is_empty() {
                    order.push(pt);
                }
                e.push(i);
            }
        }
        for pt in order {
            for &c in point_cells.get(&pt).map_or(&[][..], |v| v.as_slice()) {
                if done[c] {
                    continue;
                }
                cells[c] = faces_of[&pt]
                    .iter()
                    .map(|&j| {
                        super::wall_functions::face_distance(
                            &mesh.c[c],
                            poly.faces.get(p.start + j),
                            &poly.points,
                            &mesh.cf[p.start + j],
                        )
                    })
                    .fold(f64::INFINITY, f64::min);
                done[c] = true;
            }
        }
    }
}

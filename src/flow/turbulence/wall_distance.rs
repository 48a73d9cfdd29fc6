//! The distance to the nearest wall in every cell and on every patch face, as OpenFOAM v1912's
//! `wallDist` computes it with `method meshWave` (fvSchemes' `wallDist` dictionary): the nearest
//! wall-face centre found by a wave from the wall faces through faces and cells, then the true
//! distance to the nearby wall faces in the cells that touch a wall (`correctWalls`, default on).
//!
//! The wave is v1912's `FaceCellWave` ([`wave`]). A cell or face takes a neighbour's wall point
//! when it is nearer, unless the improvement of the squared distance is below 1 % of it (v1912's
//! propagation tolerance); a face takes `sqrt(d^2) + SMALL`. [`y_plus_wave`] is the vanDriest
//! delta's variant, which carries the wall's y* and stops at y+ 500.

use nalgebra::Vector3;

use super::wave::{self, WaveInfo};
use crate::constants::{GREAT, SMALL, VGREAT};
use crate::field::FvMesh;
use crate::mesh::PolyMesh;

type V3 = Vector3<f64>;

/// v1912's `wallPointYPlus::yPlusCutOff` as `vanDriestDelta` sets it for its wave.
const Y_PLUS_CUT_OFF: f64 = 500.0;

/// A wall point, the squared distance to it (`distSqr < 0`: not reached yet) and the wall's y*:
/// v1912's `wallPoint` (`cut_off` infinite, y* 1), or its `wallPointYPlus` (`cut_off` 500).
#[derive(Clone, Copy)]
struct Info {
    origin: V3,
    dist_sqr: f64,
    y_star: f64,
    cut_off: f64,
}

impl Info {
    /// v1912's `update` for the point `pt`: the neighbour's wall point is taken when it is nearer
    /// by more than the wave's tolerance (or nothing was set), and (wallPointYPlus) only while
    /// the distance is below `cut_off` times the neighbour's y*.
    fn update(&mut self, pt: &V3, other: &Info) -> bool {
        let d2 = (pt - other.origin).norm_squared();
        if self.valid() {
            let diff = self.dist_sqr - d2;
            if diff < 0.0
                || diff < SMALL
                || (self.dist_sqr > SMALL && diff / self.dist_sqr < wave::TOL)
            {
                return false;
            }
        }
        if d2.sqrt() / other.y_star >= self.cut_off {
            return false;
        }
        self.dist_sqr = d2;
        self.origin = other.origin;
        self.y_star = other.y_star;
        true
    }
}

impl WaveInfo for Info {
    fn valid(&self) -> bool {
        self.dist_sqr > -SMALL
    }
    fn equal(&self, other: &Info) -> bool {
        self.origin == other.origin
    }
    fn update_cell(&mut self, centre: &V3, other: &Info) -> bool {
        self.update(centre, other)
    }
    fn update_face(&mut self, centre: &V3, other: &Info) -> bool {
        self.update(centre, other)
    }
}

/// Cell and patch-face wall distances (m), or another value per cell and patch face.
#[derive(Clone, Debug)]
pub struct WallDistance {
    /// Per cell.
    pub cells: Vec<f64>,
    /// Per patch face (empty on `empty` patches).
    pub patches: Vec<Vec<f64>>,
}

/// The wall distance of `mesh` (`poly`: its faces and points) to the patches of type `wall`.
/// Cells and faces the wave does not reach (no wall) keep v1912's `GREAT`.
pub fn mesh_wave(mesh: &FvMesh, poly: &PolyMesh) -> WallDistance {
    wall_wave(mesh, poly, None, f64::INFINITY).0
}

/// The wall distance and the nearest wall's y*, per cell and per patch face, as v1912's
/// `wallDistData<wallPointYPlus>` computes them for the vanDriest delta: `y_star[pi]` the y* of
/// wall patch `pi`'s faces (other patches' entries are not read). Cells and faces the wave does
/// not reach (beyond y+ 500 of every wall) keep the distance `GREAT` and y* 1; cells at a wall are
/// corrected as [`mesh_wave`]'s, and take the y* of the wall face found nearest.
pub fn y_plus_wave(
    mesh: &FvMesh,
    poly: &PolyMesh,
    y_star: &[Vec<f64>],
) -> (WallDistance, WallDistance) {
    wall_wave(mesh, poly, Some(y_star), Y_PLUS_CUT_OFF)
}

/// The wave from the wall faces (with their y*, else 1) and the wall-cell correction: the
/// distances and the y* per cell and patch face.
fn wall_wave(
    mesh: &FvMesh,
    poly: &PolyMesh,
    y_star: Option<&[Vec<f64>]>,
    cut_off: f64,
) -> (WallDistance, WallDistance) {
    let topo = wave::Topology::new(mesh, poly);
    let unset = Info {
        origin: V3::repeat(VGREAT),
        dist_sqr: -GREAT,
        y_star: 1.0,
        cut_off,
    };
    let mut face_info = vec![unset; mesh.cf.len()];
    let mut cell_info = vec![unset; mesh.n_cells];
    let walls: Vec<usize> = (0..mesh.patches.len())
        .filter(|&p| mesh.patches[p].kind == "wall")
        .collect();
    let seeds: Vec<(usize, Info)> = walls
        .iter()
        .flat_map(|&pi| {
            let p = &mesh.patches[pi];
            (0..p.size).map(move |i| {
                let f = p.start + i;
                let ys = y_star.map_or(1.0, |y| y[pi][i]);
                (
                    f,
                    Info {
                        origin: mesh.cf[f],
                        dist_sqr: 0.0,
                        y_star: ys,
                        cut_off,
                    },
                )
            })
        })
        .collect();
    wave::run(mesh, &topo, &seeds, &mut face_info, &mut cell_info);
    // Per patch (empty on `empty` patches), `value` of each face's info.
    let patch_values = |value: &dyn Fn(&Info) -> f64| -> Vec<Vec<f64>> {
        mesh.patches
            .iter()
            .map(|p| {
                if p.is_empty_patch() {
                    return Vec::new();
                }
                (0..p.size)
                    .map(|i| value(&face_info[p.start + i]))
                    .collect()
            })
            .collect()
    };
    let distance = |i: &Info, plus: f64| {
        if i.valid() {
            i.dist_sqr.sqrt() + plus
        } else {
            i.dist_sqr.abs()
        }
    };
    let mut cells: Vec<f64> = cell_info.iter().map(|i| distance(i, 0.0)).collect();
    let patches = patch_values(&|fi| distance(fi, SMALL));
    let patch_y_star = patch_values(&|fi| fi.y_star);
    let mut cell_y_star: Vec<f64> = cell_info.iter().map(|i| i.y_star).collect();
    let nearest = correct_walls(mesh, poly, &walls, &topo.owner, &mut cells);
    for (c, f) in nearest.iter().enumerate() {
        if let Some(f) = f {
            cell_y_star[c] = face_info[*f].y_star;
        }
    }
    (
        WallDistance { cells, patches },
        WallDistance {
            cells: cell_y_star,
            patches: patch_y_star,
        },
    )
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
) -> Vec<Option<usize>> {
    // v1912's nearestFace map: the first face found for a cell stays (Map::insert).
    let mut nearest: Vec<Option<usize>> = vec![None; mesh.n_cells];
    let closest = |c: usize, start: usize, faces: &[usize]| {
        let mut best = (GREAT, None);
        for &j in faces {
            let d = super::wall_functions::face_distance(
                &mesh.c[c],
                poly.faces.get(start + j),
                &poly.points,
                &mesh.cf[start + j],
            );
            if d < best.0 {
                best = (d, Some(start + j));
            }
        }
        best
    };
    let mut done = vec![false; mesh.n_cells];
    for &pi in walls {
        let p = &mesh.patches[pi];
        let nbrs = super::wall_functions::point_neighbour_faces(poly, p.start, p.size);
        for i in 0..p.size {
            let c = owner[p.start + i];
            let (d, f) = closest(c, p.start, &nbrs[i]);
            cells[c] = d;
            if nearest[c].is_none() {
                nearest[c] = f;
            }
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
                let (d, f) = closest(c, p.start, &faces_of[&pt]);
                cells[c] = d;
                nearest[c] = f;
                done[c] = true;
            }
        }
    }
    nearest
}

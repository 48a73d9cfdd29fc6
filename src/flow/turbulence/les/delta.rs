//! The LES filter width `delta` as v1912's LESdelta computes it: a cell field with `calculated`
//! patches holding `SMALL` (constraint patches, e.g. cyclic, keep their type and are evaluated).
//!
//! `cubeRootVol`: `deltaCoeff V^(1/3)` on a 3-D mesh; on a 2-D one (one empty direction)
//! `deltaCoeff sqrt(V / thickness)`, thickness the mesh's bounding-box span in the empty
//! direction (v1912 warns that LES is not strictly applicable in 2-D).
//!
//! `smooth` and `vanDriest` take one of these (cubeRootVol, the only geometric delta so far) and
//! change it: `smooth` once, when it is made ([`smooth`]: no cell narrower than `maxDeltaRatio`
//! times its neighbour), `vanDriest` at every correction of the model, from the current velocity
//! and nut ([`van_driest`]: damped within y+ 500 of a wall). Both spread their values with
//! v1912's FaceCellWave, which does not cross coupled patches here: the model refuses them on a
//! mesh with cyclic patches.

use nalgebra::Vector3;

use crate::constants::{GREAT, SMALL, VSMALL};
use crate::field::{Bc, FvMesh, VolField};
use crate::flow::turbulence::wall_distance::y_plus_wave;
use crate::flow::turbulence::wave::{self, TOL, Topology, WaveInfo};
use crate::mesh::PolyMesh;

/// `cubeRootVol`'s cell values; `points` are the mesh points (for a 2-D mesh's thickness).
/// Returns the values and, for a 2-D mesh, v1912's warning line.
pub fn cube_root_vol(
    mesh: &FvMesh,
    points: &[Vector3<f64>],
    delta_coeff: f64,
) -> (Vec<f64>, Option<String>) {
    let n_d = mesh.solution_d.iter().filter(|d| **d).count();
    if n_d == 3 {
        return (
            mesh.v.iter().map(|v| delta_coeff * v.cbrt()).collect(),
            None,
        );
    }
    let dir = mesh.solution_d.iter().position(|d| !*d).unwrap_or(2);
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p[dir]), hi.max(p[dir]))
        });
    let thickness = hi - lo;
    (
        mesh.v
            .iter()
            .map(|v| delta_coeff * (v / thickness).sqrt())
            .collect(),
        Some("--> FOAM Warning : Case is 2D, LES is not strictly applicable".into()),
    )
}

/// The delta field on `template`'s patches: `SMALL` on every patch but the constraint ones
/// (cyclic, empty, symmetry), which are evaluated from the cells.
pub fn field(mesh: &FvMesh, template: &VolField<f64>, cells: Vec<f64>) -> VolField<f64> {
    let mut d = template.clone();
    d.name = "delta".into();
    d.internal = cells;
    for p in &mut d.patches {
        if !matches!(
            p.bc,
            Bc::Empty | Bc::Cyclic | Bc::Symmetry | Bc::SymmetryPlane
        ) {
            p.bc = Bc::Calculated;
            p.value.iter_mut().for_each(|x| *x = SMALL);
        }
    }
    d.correct_boundary_conditions(mesh);
    d
}

/// What a cell or face holds in the smooth delta's wave: a width (`-GREAT`: not set) and the
/// largest ratio of neighbouring cells' widths.
#[derive(Clone, Copy)]
struct Smoothed {
    delta: f64,
    ratio: f64,
}

impl Smoothed {
    /// v1912's `smoothDelta::deltaData::update`: a width `scale` times smaller than the
    /// neighbour's when that is larger (beyond the wave's tolerance), or when unset.
    fn update(&mut self, other: &Smoothed, scale: f64) -> bool {
        if !self.valid() || self.delta < VSMALL || other.delta > (1.0 + TOL) * scale * self.delta {
            self.delta = other.delta / scale;
            return true;
        }
        false
    }
}

impl WaveInfo for Smoothed {
    fn valid(&self) -> bool {
        self.delta > -SMALL
    }
    fn equal(&self, other: &Smoothed) -> bool {
        self.delta == other.delta
    }
    fn update_cell(&mut self, _: &Vector3<f64>, other: &Smoothed) -> bool {
        let r = self.ratio;
        self.update(other, r)
    }
    fn update_face(&mut self, _: &Vector3<f64>, other: &Smoothed) -> bool {
        self.update(other, 1.0)
    }
}

/// `smooth`'s cell values from the geometric delta's `geometric` (v1912's `smoothDelta`): from
/// every internal face whose cells' widths differ by more than `max_ratio`, the larger width
/// spreads so that no cell is more than `max_ratio` times narrower than its neighbour.
pub fn smooth(mesh: &FvMesh, poly: &PolyMesh, geometric: &[f64], max_ratio: f64) -> Vec<f64> {
    let topo = Topology::new(mesh, poly);
    let at = |delta| Smoothed {
        delta,
        ratio: max_ratio,
    };
    let seeds: Vec<(usize, Smoothed)> = (0..mesh.n_internal)
        .filter_map(|f| {
            let own = geometric[mesh.owner[f] as usize];
            let nei = geometric[mesh.neighbour[f] as usize];
            if own > max_ratio * nei {
                Some((f, at(own)))
            } else if nei > max_ratio * own {
                Some((f, at(nei)))
            } else {
                None
            }
        })
        .collect();
    let mut faces = vec![at(-GREAT); mesh.cf.len()];
    let mut cells: Vec<Smoothed> = geometric.iter().map(|d| at(*d)).collect();
    wave::run(mesh, &topo, &seeds, &mut faces, &mut cells);
    cells.iter().map(|c| c.delta).collect()
}

/// vanDriest's coefficients: `kappa` (from the LES dictionary), `Aplus`, `Cdelta`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VanDriest {
    /// von Karman's constant (0.41).
    pub kappa: f64,
    /// `Aplus` (26).
    pub a_plus: f64,
    /// `Cdelta` (0.158).
    pub c_delta: f64,
}

/// `vanDriest`'s delta, cells and patches (v1912's `vanDriestDelta::calcDelta`): the geometric
/// delta `geometric` damped near walls, `min(geometric, kappa/Cdelta (1 + SMALL - exp(-y/(y*
/// Aplus))) y)`, with `y* = nu/sqrt((nu + nut) |snGrad U| + VSMALL)` on the wall faces carried to
/// the cells by [`y_plus_wave`] (y the wall distance it finds). `nut` is the model's current eddy
/// viscosity (its wall patches' values).
pub fn van_driest(
    mesh: &FvMesh,
    poly: &PolyMesh,
    geometric: &VolField<f64>,
    c: VanDriest,
    u: &VolField<Vector3<f64>>,
    nu: f64,
    nut: &VolField<f64>,
) -> VolField<f64> {
    let mut sn = Vec::new();
    let y_star_walls: Vec<Vec<f64>> = mesh
        .patches
        .iter()
        .enumerate()
        .map(|(pi, p)| {
            if p.kind != "wall" {
                return Vec::new();
            }
            u.patches[pi].sn_grad(p, &u.internal, &mut sn);
            (0..p.size)
                .map(|i| nu / ((nu + nut.patches[pi].value[i]) * sn[i].norm() + VSMALL).sqrt())
                .collect()
        })
        .collect();
    let (y, y_star) = y_plus_wave(mesh, poly, &y_star_walls);
    let damped = |g: f64, y: f64, ys: f64| {
        g.min((c.kappa / c.c_delta) * ((1.0 + SMALL) - (-(y / ys / c.a_plus)).exp()) * y)
    };
    let mut d = geometric.clone();
    for (i, x) in d.internal.iter_mut().enumerate() {
        *x = damped(*x, y.cells[i], y_star.cells[i]);
    }
    for (pi, p) in d.patches.iter_mut().enumerate() {
        let (yp, ysp) = (&y.patches[pi], &y_star.patches[pi]);
        for (i, x) in p.value.iter_mut().enumerate() {
            if let (Some(a), Some(b)) = (yp.get(i), ysp.get(i)) {
                *x = damped(*x, *a, *b);
            }
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Geometry;
    use crate::mesh::boxmesh::box_mesh;

    /// A row of four unit cells with widths 1, 1, 1, 4: the wide cell's width spreads down the
    /// row divided by maxDeltaRatio at each cell (4/1.1^3, 4/1.1^2, 4/1.1, 4), and a jump within
    /// the ratio (1 to 1.05) is left alone.
    #[test]
    fn smooth_spreads_the_wide_cell_by_the_ratio() {
        let poly = box_mesh([4, 1, 1], [4.0, 1.0, 1.0]);
        let mesh = FvMesh::new(&poly, &Geometry::new(&poly));
        let d = smooth(&mesh, &poly, &[1.0, 1.0, 1.0, 4.0], 1.1);
        let want = [4.0 / 1.331, 4.0 / 1.21, 4.0 / 1.1, 4.0];
        for (a, b) in d.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{d:?}");
        }
        assert_eq!(
            smooth(&mesh, &poly, &[1.0, 1.05, 1.05, 1.0], 1.1),
            [1.0, 1.05, 1.05, 1.0]
        );
    }
}

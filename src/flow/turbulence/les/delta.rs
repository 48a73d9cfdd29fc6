//! The LES filter width `delta` as v1912's LESdelta computes it: a cell field with `calculated`
//! patches holding `SMALL` (constraint patches, e.g. cyclic, keep their type and are evaluated).
//!
//! `cubeRootVol`: `deltaCoeff V^(1/3)` on a 3-D mesh; on a 2-D one (one empty direction)
//! `deltaCoeff sqrt(V / thickness)`, thickness the mesh's bounding-box span in the empty
//! direction (v1912 warns that LES is not strictly applicable in 2-D).

use nalgebra::Vector3;

use crate::constants::SMALL;
use crate::field::{Bc, FvMesh, VolField};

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

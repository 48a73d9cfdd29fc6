//! v1912's `bound(field, lowerBound)`: keeps a turbulence quantity (k, epsilon, omega) at or above
//! its lower bound after each solve, logging when it acts.
//!
//! When the field's minimum (cells and patch faces) is below the bound, v1912 prints
//! `bounding <name>, min: <min> max: <max> average: <cell average>` and replaces each cell value
//! by `max(value, bound)`, except that a cell whose value is zero or negative takes the
//! face-area-weighted average of the linearly interpolated `max(field, bound)` over its faces
//! when that is larger (so a spurious negative value is replaced by its surroundings rather than
//! by the bound); patch values become `max(value, bound)`.

use crate::field::{FvMesh, VolField};
use crate::fv::fvc;

/// Bounds `f` from below by `lower`, returning the log line if it acted.
pub fn bound(mesh: &FvMesh, f: &mut VolField<f64>, lower: f64) -> Option<String> {
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in f
        .internal
        .iter()
        .chain(f.patches.iter().flat_map(|p| p.value.iter()))
    {
        min = min.min(*x);
        max = max.max(*x);
    }
    if min >= lower {
        return None;
    }
    let n = f.internal.len().max(1) as f64;
    let average = f.internal.iter().sum::<f64>() / n;
    let line = format!(
        "bounding {}, min: {} max: {} average: {}",
        f.name,
        super::log::g6(min),
        super::log::g6(max),
        super::log::g6(average)
    );
    // fvc::average(max(f, lower)): area-weighted face values over each cell.
    let mut clipped = f.clone();
    clipped.internal.iter_mut().for_each(|x| *x = x.max(lower));
    for p in &mut clipped.patches {
        p.value.iter_mut().for_each(|x| *x = x.max(lower));
    }
    let (fi, fb) = fvc::interpolate(mesh, &clipped);
    let mut num = vec![0.0; mesh.n_cells];
    let mut den = vec![0.0; mesh.n_cells];
    for fc in 0..mesh.n_internal {
        let (o, nb) = (mesh.owner[fc] as usize, mesh.neighbour[fc] as usize);
        let a = mesh.mag_sf[fc];
        num[o] += a * fi[fc];
        num[nb] += a * fi[fc];
        den[o] += a;
        den[nb] += a;
    }
    for (p, vals) in mesh.patches.iter().zip(&fb) {
        if p.is_empty_patch() {
            continue;
        }
        for (i, (c, v)) in p.face_cells.iter().zip(vals).enumerate() {
            let a = mesh.mag_sf[p.start + i];
            num[*c as usize] += a * v;
            den[*c as usize] += a;
        }
    }
    for (c, x) in f.internal.iter_mut().enumerate() {
        let avg = num[c] / den[c];
        let pos0 = if -*x >= 0.0 { 1.0 } else { 0.0 };
        *x = x.max(avg * pos0).max(lower);
    }
    for p in &mut f.patches {
        p.value.iter_mut().for_each(|x| *x = x.max(lower));
    }
    Some(line)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Bc;
    use crate::mesh::Geometry;
    use crate::mesh::boxmesh::box_mesh;

    #[test]
    fn negative_cells_take_the_neighbour_average_and_the_line_is_v1912s() {
        let pm = box_mesh([3, 1, 1], [3.0, 1.0, 1.0]);
        let mesh = FvMesh::new(&pm, &Geometry::new(&pm));
        let bcs = mesh.patches.iter().map(|_| Bc::ZeroGradient).collect();
        let mut f = VolField::uniform(
            &mesh,
            "k",
            crate::foam::Dims::Numeric(vec![0.0; 7]),
            1.0,
            bcs,
        );
        assert!(bound(&mesh, &mut f, 1e-15).is_none());
        f.internal[1] = -1.0;
        f.correct_boundary_conditions(&mesh);
        let line = bound(&mesh, &mut f, 1e-15).unwrap_or_default();
        assert_eq!(line, "bounding k, min: -1 max: 1 average: 0.333333");
        // Cell 1 has two unit internal faces (value (1 + 1e-15)/2 each) and four unit
        // boundary faces at 1e-15 (the clipped patch values).
        let want = (2.0 * 0.5 * (1.0 + 1e-15) + 4.0 * 1e-15) / 6.0;
        assert!((f.internal[1] - want).abs() < 1e-15, "{}", f.internal[1]);
        assert_eq!(f.internal[0], 1.0);
    }
}

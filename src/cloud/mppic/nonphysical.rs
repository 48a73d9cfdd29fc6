//! Stops a run whose cloud has become non-physical: over-packed regions of the particle volume
//! fraction (NaN velocities are caught by [`crate::cloud::evolve::check_finite`]).
//!
//! The rule: after a step's cloud evolution, the run stops when the cell volume fraction theta
//! (the parcels' volume over the cell volume, as `KinematicCloud::theta`) is above
//! `constantProperties.alphaMax` in **every cell of a face-connected set of at least
//! [`OVERPACKED_REGION_CELLS`] cells** (or in every cell of a mesh with fewer cells than that).
//!
//! Why a region and not a cell: parcels are points, so a single small cell can hold a large parcel's
//! whole volume for a step while its neighbours hold little (a sampling effect, not a packing
//! failure); a connected block of cells all above the maximum packing fraction means the cloud holds
//! more solid than the space can take and the packing model is not holding it back. The carrier then
//! only sees alpha_c = 1 - alphaMax there (clipped), so mass and volume no longer agree.
//!
//! v1912 has no such check: MPPICFoam clips `alphac = max(1 - theta, 1 - alphaMax)` and goes on,
//! printing "Max cell volume fraction" above alphaMax in its cloud summary.

use crate::foam::{FoamError, FoamResult};

/// Smallest face-connected set of over-packed cells that stops a run (cells).
pub const OVERPACKED_REGION_CELLS: usize = 4;

/// Checks the rule above: `theta` per cell, `alpha_max` the maximum packing fraction, `owner` and
/// `neighbour` the internal-face addressing (`neighbour.len()` internal faces), `centres` the cell
/// centres (m) for the message. Errs naming the region's densest cell, its theta and centre, and
/// the region's size.
pub fn check_overpacked(
    theta: &[f64],
    alpha_max: f64,
    owner: &[usize],
    neighbour: &[usize],
    centres: &[nalgebra::Vector3<f64>],
) -> FoamResult<()> {
    let n = theta.len();
    // Only over-packed cells take part; most steps have none, so this is the whole cost then.
    if !theta.iter().any(|&t| t > alpha_max) {
        return Ok(());
    }
    let need = OVERPACKED_REGION_CELLS.min(n).max(1);
    let over: Vec<bool> = theta.iter().map(|&t| t > alpha_max).collect();
    // Adjacency between over-packed cells only (CSR built from the internal faces).
    let mut start = vec![0usize; n + 1];
    for (&o, &nb) in owner.iter().zip(neighbour) {
        if over[o] && over[nb] {
            start[o + 1] += 1;
            start[nb + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut adj = vec![0usize; start[n]];
    for (&o, &nb) in owner.iter().zip(neighbour) {
        if over[o] && over[nb] {
            adj[fill[o]] = nb;
            fill[o] += 1;
            adj[fill[nb]] = o;
            fill[nb] += 1;
        }
    }
    // Components in increasing order of their lowest cell, so the reported region does not depend
    // on anything but the mesh and theta.
    let mut seen = vec![false; n];
    let mut stack = Vec::new();
    for c0 in 0..n {
        if !over[c0] || seen[c0] {
            continue;
        }
        seen[c0] = true;
        stack.push(c0);
        let (mut size, mut densest) = (0usize, c0);
        while let Some(c) = stack.pop() {
            size += 1;
            if theta[c] > theta[densest] || (theta[c] == theta[densest] && c < densest) {
                densest = c;
            }
            for &d in &adj[start[c]..start[c + 1]] {
                if !seen[d] {
                    seen[d] = true;
                    stack.push(d);
                }
            }
        }
        if size >= need {
            let x = centres.get(densest).copied().unwrap_or_default();
            return Err(FoamError::msg(format!(
                "cell {densest} (centre ({} {} {})) has particle volume fraction {} above alphaMax \
                 {alpha_max}, in a face-connected region of {size} cells all above alphaMax \
                 (lowest cell {c0}); the cloud holds more solid than the space can pack (a packing \
                 model, a smaller injection rate or a smaller time step is needed); stopped, the \
                 time directories written so far are complete",
                x.x, x.y, x.z, theta[densest]
            )));
        }
    }
    Ok(())
}

/// The per-cell bounds of the volume fraction the carrier sees: `theta` (after coarse-graining
/// smoothing when `smoothed`) must be a number at least 0 in every cell, and, when smoothed, at
/// most `alpha_max` (smoothing spreads a particle larger than a cell; a cell still above the maximum
/// packing means the bandwidth is too small for what the cell holds). Without smoothing a single
/// cell may exceed alphaMax (parcels are points): [`check_overpacked`] judges that. Errs naming
/// the first failing cell and its centre (m).
pub fn check_bounds(
    theta: &[f64],
    alpha_max: f64,
    smoothed: bool,
    centres: &[nalgebra::Vector3<f64>],
) -> FoamResult<()> {
    let upper = if smoothed { alpha_max } else { f64::INFINITY };
    let Some(c) = theta.iter().position(|&t| !(t >= 0.0 && t <= upper)) else {
        return Ok(());
    };
    let x = centres.get(c).copied().unwrap_or_default();
    let what = if smoothed {
        "after coarse-graining smoothing"
    } else {
        "of the parcels"
    };
    let range = if smoothed {
        format!("[0, alphaMax = {alpha_max}]")
    } else {
        "[0, inf)".to_string()
    };
    Err(FoamError::msg(format!(
        "cell {c} (centre ({} {} {})): particle volume fraction {what} = {} is outside {range}; \
         stopped, the time directories written so far are complete",
        x.x, x.y, x.z, theta[c]
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// A row of `n` cells, face i joining cells i and i+1.
    fn row(n: usize) -> (Vec<usize>, Vec<usize>, Vec<Vector3<f64>>) {
        let owner = (0..n - 1).collect();
        let neighbour = (1..n).collect();
        let centres = (0..n)
            .map(|i| Vector3::new(i as f64 + 0.5, 0.0, 0.0))
            .collect();
        (owner, neighbour, centres)
    }

    #[test]
    fn bounds_name_the_cell() {
        let c = vec![Vector3::zeros(); 3];
        assert!(check_bounds(&[0.1, 0.7, 0.2], 0.6, false, &c).is_ok());
        let e = check_bounds(&[0.1, 0.7, 0.2], 0.6, true, &c).unwrap_err();
        assert!(e.to_string().contains("cell 1 "), "{e}");
        let e = check_bounds(&[0.1, -0.1, 0.2], 0.6, false, &c).unwrap_err();
        assert!(e.to_string().contains("cell 1 "), "{e}");
        assert!(check_bounds(&[f64::NAN], 0.6, false, &c).is_err());
    }

    #[test]
    fn three_connected_cells_pass_four_stop() {
        let (o, nb, c) = row(10);
        let mut theta = vec![0.1; 10];
        for t in &mut theta[2..5] {
            *t = 0.95;
        }
        assert!(check_overpacked(&theta, 0.9, &o, &nb, &c).is_ok());
        theta[5] = 0.97;
        let e = check_overpacked(&theta, 0.9, &o, &nb, &c)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cell 5 (centre (5.5 0 0))"), "{e}");
        assert!(e.contains("fraction 0.97 above alphaMax 0.9"), "{e}");
        assert!(e.contains("region of 4 cells"), "{e}");
    }

    #[test]
    fn separate_cells_do_not_join_and_equal_is_not_above() {
        let (o, nb, c) = row(9);
        // Over-packed cells at 0, 2, 4, 6, 8: no two are face neighbours.
        let theta: Vec<f64> = (0..9)
            .map(|i| if i % 2 == 0 { 0.99 } else { 0.9 })
            .collect();
        assert!(check_overpacked(&theta, 0.9, &o, &nb, &c).is_ok());
    }

    #[test]
    fn a_mesh_smaller_than_the_region_stops_when_all_cells_are_over() {
        let (o, nb, c) = row(2);
        assert!(check_overpacked(&[0.95, 0.5], 0.9, &o, &nb, &c).is_ok());
        assert!(check_overpacked(&[0.95, 0.91], 0.9, &o, &nb, &c).is_err());
    }
}

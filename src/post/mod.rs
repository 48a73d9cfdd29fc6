//! Post-processing: layer-averaged profiles of a cell field along a coordinate axis (a settled bed's
//! volume-fraction profile, the pressure along a column), and the figures the statistical comparisons
//! with MPPICFoam use (L1 difference of two profiles, bed height); riser.rs: the riser report.

pub mod riser;

use std::path::Path;

use crate::field::{FvMesh, VolField};
use crate::foam::{FoamError, FoamResult};
use crate::mesh::{Geometry, read_polymesh};

/// A cell field averaged over slabs normal to one axis.
#[derive(Clone, Debug)]
pub struct Profile {
    /// The axis (0 = x, 1 = y, 2 = z).
    pub axis: usize,
    /// Slab bounds along the axis (m): `bounds.len() == values.len() + 1`.
    pub bounds: Vec<f64>,
    /// Volume-weighted mean of the field over the cells whose centres lie in each slab (NaN for an
    /// empty slab).
    pub values: Vec<f64>,
    /// Cell volume in each slab (m^3).
    pub volumes: Vec<f64>,
}

impl Profile {
    /// Slab centres (m).
    pub fn centres(&self) -> Vec<f64> {
        self.bounds
            .windows(2)
            .map(|w| 0.5 * (w[0] + w[1]))
            .collect()
    }
}

/// The slabs: one per distinct cell-centre coordinate along the axis when the mesh is layered (at most
/// `max_layers` of them, coordinates equal to 1e-9 of the extent), otherwise `bins` equal slabs.
fn slabs(coords: &[f64], bins: Option<usize>, max_layers: usize) -> Vec<f64> {
    let lo = coords.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = coords.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let extent = (hi - lo).max(f64::MIN_POSITIVE);
    if bins.is_none() {
        let mut c: Vec<f64> = coords.to_vec();
        c.sort_by(f64::total_cmp);
        c.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * extent);
        if c.len() <= max_layers {
            // Bounds halfway between layers; the outer ones half a layer beyond the end layers.
            let mut b = Vec::with_capacity(c.len() + 1);
            let first_gap = if c.len() > 1 { c[1] - c[0] } else { extent };
            b.push(c[0] - 0.5 * first_gap);
            for w in c.windows(2) {
                b.push(0.5 * (w[0] + w[1]));
            }
            let last_gap = if c.len() > 1 {
                c[c.len() - 1] - c[c.len() - 2]
            } else {
                extent
            };
            b.push(c[c.len() - 1] + 0.5 * last_gap);
            return b;
        }
    }
    let n = bins.unwrap_or(100).max(1);
    (0..=n).map(|i| lo + extent * i as f64 / n as f64).collect()
}

/// The profile of scalar field `field` of time directory `time` of `case` along `axis`.
pub fn profile(
    case: &Path,
    time: &str,
    field: &str,
    axis: usize,
    bins: Option<usize>,
) -> FoamResult<Profile> {
    if axis > 2 {
        return Err(FoamError::msg(format!(
            "axis {axis}: expected 0 (x), 1 (y) or 2 (z)"
        )));
    }
    let mesh = read_polymesh(&case.join("constant").join("polyMesh"))?;
    let geom = Geometry::new(&mesh);
    let fv = FvMesh::try_new(&mesh, &geom)?;
    let f = VolField::<f64>::read(&case.join(time).join(field), &fv)?;
    let coords: Vec<f64> = geom.cell_centres.iter().map(|c| c[axis]).collect();
    let bounds = slabs(&coords, bins, 10_000);
    let n = bounds.len() - 1;
    let mut sum = vec![0.0; n];
    let mut vol = vec![0.0; n];
    for (c, (&x, &v)) in coords.iter().zip(&geom.cell_volumes).enumerate() {
        // The slab whose upper bound is the first above x (the last slab takes its upper bound).
        let k = bounds[1..].partition_point(|&b| b <= x).min(n - 1);
        sum[k] += f.internal[c] * v;
        vol[k] += v;
    }
    let values = sum
        .iter()
        .zip(&vol)
        .map(|(s, v)| if *v > 0.0 { s / v } else { f64::NAN })
        .collect();
    Ok(Profile {
        axis,
        bounds,
        values,
        volumes: vol,
    })
}

/// The L1 difference of two profiles on the same slabs, relative to the first's L1 norm:
/// sum |a - b| V / sum |a| V (empty slabs skipped).
pub fn l1_relative(a: &Profile, b: &Profile) -> FoamResult<f64> {
    if a.bounds.len() != b.bounds.len() {
        return Err(FoamError::msg(format!(
            "profiles on different slabs ({} and {})",
            a.values.len(),
            b.values.len()
        )));
    }
    let (mut d, mut s) = (0.0, 0.0);
    for ((x, y), v) in a.values.iter().zip(&b.values).zip(&a.volumes) {
        if x.is_finite() && y.is_finite() {
            d += (x - y).abs() * v;
            s += x.abs() * v;
        }
    }
    Ok(if s > 0.0 { d / s } else { d })
}

/// The bed height of a carrier volume-fraction profile (`alpha.<phase>`): the upper bound of the
/// highest slab whose particle fraction 1 - alpha is at least half the largest one (m); `None`
/// without particles.
pub fn bed_height(alpha_c: &Profile) -> Option<f64> {
    let top = alpha_c
        .values
        .iter()
        .filter(|v| v.is_finite())
        .map(|a| 1.0 - a)
        .fold(0.0, f64::max);
    if top <= 0.0 {
        return None;
    }
    alpha_c
        .values
        .iter()
        .rposition(|a| a.is_finite() && 1.0 - a >= 0.5 * top)
        .map(|k| alpha_c.bounds[k + 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prof(values: Vec<f64>) -> Profile {
        let n = values.len();
        Profile {
            axis: 2,
            bounds: (0..=n).map(|i| i as f64).collect(),
            volumes: vec![1.0; n],
            values,
        }
    }

    #[test]
    fn layered_coordinates_give_one_slab_per_layer() {
        let b = slabs(&[0.5, 1.5, 1.5, 2.5, 0.5], None, 100);
        assert_eq!(b, vec![0.0, 1.0, 2.0, 3.0]);
        let b = slabs(&[0.0, 0.3, 1.0], Some(2), 100);
        assert_eq!(b, vec![0.0, 0.5, 1.0]);
        // More layers than allowed: equal slabs instead.
        assert_eq!(slabs(&[0.0, 0.1, 0.2, 1.0], None, 3).len(), 101);
    }

    #[test]
    fn bed_height_and_l1() {
        // A packed bed (alpha_c 0.4) in the two lowest slabs, a thin layer above, then clear fluid.
        let a = prof(vec![0.4, 0.4, 0.8, 1.0]);
        assert_eq!(bed_height(&a), Some(2.0));
        assert_eq!(bed_height(&prof(vec![1.0, 1.0])), None);
        let b = prof(vec![0.4, 0.5, 0.8, 1.0]);
        assert!((l1_relative(&a, &b).unwrap() - 0.1 / 2.6).abs() < 1e-15);
        assert!(l1_relative(&a, &prof(vec![1.0])).is_err());
    }
}

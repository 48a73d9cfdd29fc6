//! The particle volume fraction per cell: the parcels' own (PCM, v1912's `theta`) or, with
//! CoarseMP-PIC's coarse graining, smoothed per size class.

use crate::coarse::SizeSmoother;
use crate::compat::Quirks;
use crate::field::FvMesh;
use crate::foam::{FoamError, FoamResult};

use super::parcels::Parcels;
use super::settings::CloudSettings;

/// CoarseMP-PIC's smoothing of the cloud (per size class) on `fv`, for a solved carrier whose
/// scene found particles as large as cells (`d_max`, m; `min_cell`, the smallest cell's size,
/// m); none with [`Quirks::no_coarse_graining`] (MPPICFoam has no smoothing: it clips alpha_c
/// at 1 - alphaMax). Says what it decided.
pub fn coarse_smoother(
    settings: &CloudSettings,
    fv: &FvMesh,
    d_max: f64,
    min_cell: f64,
    quirks: &Quirks,
    say: &dyn Fn(&str),
) -> FoamResult<Option<SizeSmoother>> {
    if quirks.no_coarse_graining {
        say("Coarse graining: off in --compat v1912 (MPPICFoam clips alpha_c at 1 - alphaMax)");
        return Ok(None);
    }
    let every_size = settings.coarse.method == crate::coarse::Method::Diffusion;
    let fail = |e: crate::coarse::SmoothingError| {
        FoamError::msg(format!("{}Properties: coarseGraining: {e}", settings.name))
    };
    let s = SizeSmoother::new(fv, &settings.coarse, d_max, min_cell, every_size).map_err(fail)?;
    for line in s.report(fv, d_max, min_cell).map_err(fail)? {
        say(&line);
    }
    Ok(Some(s))
}

/// theta per cell of the parcels in `order` (storage order if `None`): smoothed per size class by
/// `coarse` if given, else [`cell_theta`].
pub fn volume_fraction(
    coarse: Option<&mut SizeSmoother>,
    p: &Parcels,
    order: Option<&[usize]>,
    volumes: &[f64],
    out: &mut [f64],
) -> FoamResult<()> {
    let Some(c) = coarse else {
        cell_theta(p, order, volumes, out);
        return Ok(());
    };
    let at = |i: usize| (p.cell[i], p.d[i], p.n_particle[i]);
    match order {
        Some(o) => c.theta(o.iter().map(|&i| at(i)), volumes, out),
        None => c.theta((0..p.len()).map(at), volumes, out),
    }
    .map_err(|e| FoamError::msg(format!("coarse graining: {e}")))
}

/// theta per cell: the parcels' volume n pi d^3 / 6 over the cell volume, summed in `order`
/// (storage order if `None`), as v1912's `KinematicCloud::theta`.
pub fn cell_theta(p: &Parcels, order: Option<&[usize]>, volumes: &[f64], theta: &mut [f64]) {
    theta.fill(0.0);
    let mut add = |i: usize| {
        let d = p.d[i];
        theta[p.cell[i]] += p.n_particle[i] * (std::f64::consts::PI / 6.0 * (d * d * d));
    };
    match order {
        Some(o) => o.iter().for_each(|&i| add(i)),
        None => (0..p.len()).for_each(&mut add),
    }
    for (t, v) in theta.iter_mut().zip(volumes) {
        *t /= v;
    }
}

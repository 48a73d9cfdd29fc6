//! Comparing two cases' results (ours against MPPICFoam's): parcels matched by `origId`, fields cell
//! by cell, with differences relative to the field's scale.

use std::collections::HashMap;
use std::path::Path;

use crate::foam::{self, FoamError, FoamResult, Item};

/// Differences of one cloud at one time.
#[derive(Clone, Debug)]
pub struct CloudDiff {
    /// Time directory name.
    pub time: String,
    /// Parcels in the first case.
    pub n_a: usize,
    /// Parcels in the second case.
    pub n_b: usize,
    /// Parcels present in both (by `origId`).
    pub matched: usize,
    /// Largest position difference over the extent of the first cloud's positions.
    pub max_dx_rel: f64,
    /// Largest velocity difference over the largest speed of the first cloud.
    pub max_du_rel: f64,
    /// Largest diameter difference over the largest diameter of the first cloud (`None` when a
    /// case has no `d` file).
    pub max_dd_rel: Option<f64>,
    /// `origId` of the parcel with the largest position difference.
    pub worst: i64,
}

/// Position (m), velocity (m/s) and diameter (m, NaN when the case has no `d` file) of a parcel.
type State = ([f64; 3], [f64; 3], f64);

/// A cloud's parcels by `origId`.
fn read_cloud(dir: &Path) -> FoamResult<HashMap<i64, State>> {
    let pos = foam::read_file(&dir.join("positions"))?;
    let bad = |what: &str| FoamError::file(&dir.join("positions"), what.to_string());
    let recs = pos
        .items
        .iter()
        .find_map(Item::as_list)
        .ok_or_else(|| bad("expected a list of parcels"))?
        .items();
    let x: Vec<[f64; 3]> = recs
        .chunks(2)
        .map(|r| {
            r[0].as_list()
                .and_then(|l| l.to_scalars())
                .filter(|v| v.len() == 3)
                .map(|v| [v[0], v[1], v[2]])
                .ok_or_else(|| bad("expected (x y z) celli"))
        })
        .collect::<FoamResult<_>>()?;
    let list = |name: &str| -> FoamResult<foam::List> {
        let f = foam::read_file(&dir.join(name))?;
        f.items
            .iter()
            .find_map(Item::as_list)
            .cloned()
            .ok_or_else(|| FoamError::file(&dir.join(name), "expected a list"))
    };
    let u = list("U")?
        .to_tuples(3)
        .ok_or_else(|| FoamError::file(&dir.join("U"), "expected vectors"))?;
    let ids = list("origId")?
        .to_labels()
        .ok_or_else(|| FoamError::file(&dir.join("origId"), "expected labels"))?;
    let d = if dir.join("d").exists() || dir.join("d.gz").exists() {
        list("d")?
            .to_scalars()
            .ok_or_else(|| FoamError::file(&dir.join("d"), "expected scalars"))?
    } else {
        vec![f64::NAN; x.len()]
    };
    if u.len() != 3 * x.len() || ids.len() != x.len() || d.len() != x.len() {
        return Err(FoamError::file(
            dir,
            "positions, U, d and origId have different lengths",
        ));
    }
    Ok(ids
        .iter()
        .enumerate()
        .map(|(i, &id)| (id, (x[i], [u[3 * i], u[3 * i + 1], u[3 * i + 2]], d[i])))
        .collect())
}

/// Compares `a/<time>/lagrangian/<cloud>` with `b/<time>/lagrangian/<cloud>`.
pub fn compare_cloud(a: &Path, b: &Path, cloud: &str, time: &str) -> FoamResult<CloudDiff> {
    let da = read_cloud(&a.join(time).join("lagrangian").join(cloud))?;
    let db = read_cloud(&b.join(time).join("lagrangian").join(cloud))?;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut umax: f64 = 0.0;
    let mut dmax: f64 = 0.0;
    for (x, u, dia) in da.values() {
        dmax = dmax.max(*dia);
        for k in 0..3 {
            lo[k] = lo[k].min(x[k]);
            hi[k] = hi[k].max(x[k]);
        }
        umax = umax.max((u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt());
    }
    let extent = (0..3)
        .map(|k| hi[k] - lo[k])
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let umax = umax.max(f64::MIN_POSITIVE);
    let mut d = CloudDiff {
        time: time.to_string(),
        n_a: da.len(),
        n_b: db.len(),
        matched: 0,
        max_dx_rel: 0.0,
        max_du_rel: 0.0,
        max_dd_rel: Some(0.0),
        worst: -1,
    };
    let mut ids: Vec<&i64> = da.keys().collect();
    ids.sort();
    for id in ids {
        let (Some((xa, ua, dia)), Some((xb, ub, dib))) = (da.get(id), db.get(id)) else {
            continue;
        };
        d.matched += 1;
        let dx = ((0..3).map(|k| (xa[k] - xb[k]).powi(2)).sum::<f64>()).sqrt() / extent;
        let du = ((0..3).map(|k| (ua[k] - ub[k]).powi(2)).sum::<f64>()).sqrt() / umax;
        if dx > d.max_dx_rel {
            d.max_dx_rel = dx;
            d.worst = *id;
        }
        d.max_du_rel = d.max_du_rel.max(du);
        if dia.is_nan() || dib.is_nan() {
            d.max_dd_rel = None;
        } else if let Some(m) = d.max_dd_rel.as_mut() {
            *m = m.max((dia - dib).abs() / dmax.max(f64::MIN_POSITIVE));
        }
    }
    Ok(d)
}

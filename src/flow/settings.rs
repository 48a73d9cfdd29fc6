//! The PISO/PIMPLE controls of `system/fvSolution` as the carrier solver uses them; linear-solver
//! controls and relaxation factors come from [`FvSolution`].

use crate::case::solution::FvSolution;
use crate::foam::{Dict, FoamError, FoamResult};

/// The pressure-velocity algorithm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Algorithm {
    /// icoFoam's PISO (one momentum assembly per step).
    Piso,
    /// pimpleFoam's PIMPLE (outer correctors, relaxation, Final solvers).
    Pimple,
}

/// The algorithm controls.
#[derive(Clone, Debug)]
pub struct Controls {
    /// PISO or PIMPLE.
    pub algorithm: Algorithm,
    /// `nOuterCorrectors` (PIMPLE; 1 for PISO).
    pub n_outer: usize,
    /// `nCorrectors`.
    pub n_corr: usize,
    /// `nNonOrthogonalCorrectors`.
    pub n_non_orth: usize,
    /// `momentumPredictor`.
    pub momentum_predictor: bool,
    /// `pRefCell`, if given.
    pub p_ref_cell: Option<usize>,
    /// `pRefValue`, if given.
    pub p_ref_value: Option<f64>,
    /// The algorithm dictionary (for keywords read elsewhere).
    pub dict: Dict,
}

impl Controls {
    /// Reads the `PISO` dictionary, else `PIMPLE`.
    pub fn read(sol: &FvSolution) -> FoamResult<Controls> {
        let (algorithm, dict) = if let Some(d) = sol.algorithm("PISO") {
            (Algorithm::Piso, d.clone())
        } else if let Some(d) = sol.algorithm("PIMPLE") {
            (Algorithm::Pimple, d.clone())
        } else {
            return Err(FoamError::file(
                &sol.path,
                "no PISO or PIMPLE dictionary: the carrier solver needs one of them",
            ));
        };
        let count = |k: &str, default: i64| -> FoamResult<usize> {
            let v = dict.label_or(k, default)?;
            usize::try_from(v).map_err(|_| {
                FoamError::at(
                    &dict.get(k).map(|e| e.pos.clone()).unwrap_or_default(),
                    format!("keyword '{k}' must be a count >= 0, found {v}"),
                )
            })
        };
        Ok(Controls {
            algorithm,
            n_outer: if algorithm == Algorithm::Pimple {
                count("nOuterCorrectors", 1)?.max(1)
            } else {
                1
            },
            n_corr: count("nCorrectors", 1)?,
            n_non_orth: count("nNonOrthogonalCorrectors", 0)?,
            momentum_predictor: dict.switch_or("momentumPredictor", true)?,
            p_ref_cell: if dict.contains("pRefCell") {
                Some(count("pRefCell", 0)?)
            } else {
                None
            },
            p_ref_value: if dict.contains("pRefValue") {
                Some(dict.scalar("pRefValue")?)
            } else {
                None
            },
            dict,
        })
    }
}

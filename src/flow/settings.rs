//! What the carrier solver reads from `system/fvSolution`: the PISO/PIMPLE controls and the linear
//! solver controls per field (a stand-in reader until `case::solution` lands).

use std::path::{Path, PathBuf};

use crate::foam::{self, Dict, FoamError, FoamResult};
use crate::fv::interim::SolverControls;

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

/// fvSolution as the carrier solver needs it.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The algorithm controls.
    pub controls: Controls,
    solvers: Dict,
    relaxation: Option<Dict>,
    path: PathBuf,
}

impl Solution {
    /// Reads `system/fvSolution`; `PISO` is looked for first, then `PIMPLE`.
    pub fn read(case: &Path) -> FoamResult<Solution> {
        let path = case.join("system/fvSolution");
        let f = foam::read_file(&path)?;
        let body = f.body;
        let (algorithm, dict) = if let Some(d) = body.opt_dict("PISO")? {
            (Algorithm::Piso, d.clone())
        } else if let Some(d) = body.opt_dict("PIMPLE")? {
            (Algorithm::Pimple, d.clone())
        } else {
            return Err(FoamError::file(
                &path,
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
        let controls = Controls {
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
            dict: dict.clone(),
        };
        Ok(Solution {
            controls,
            solvers: body.dict("solvers")?.clone(),
            relaxation: body.opt_dict("relaxationFactors")?.cloned(),
            path,
        })
    }

    /// The solver controls for field `name` (`p`, `pFinal`, `U`, `UFinal`).
    pub fn solver(&self, name: &str) -> FoamResult<SolverControls> {
        let d = self
            .solvers
            .get(name)
            .and_then(|e| e.as_dict())
            .ok_or_else(|| {
                FoamError::at(
                    &self.solvers.pos,
                    format!(
                        "{}: no solver entry for '{name}' in 'solvers'",
                        self.path.display()
                    ),
                )
            })?;
        let count = |k: &str, default: i64| -> FoamResult<usize> {
            Ok(usize::try_from(d.label_or(k, default)?).unwrap_or(0))
        };
        Ok(SolverControls {
            solver: d.word("solver")?.to_string(),
            tolerance: d.scalar_or("tolerance", 1e-6)?,
            rel_tol: d.scalar_or("relTol", 0.0)?,
            max_iter: count("maxIter", 1000)?,
            min_iter: count("minIter", 0)?,
        })
    }

    fn relax(&self, section: &str, name: &str, final_iter: bool) -> FoamResult<Option<f64>> {
        let Some(r) = &self.relaxation else {
            return Ok(None);
        };
        // Old style: factors directly in relaxationFactors count as field factors.
        let sub = match r.opt_dict(section)? {
            Some(s) => s,
            None if section == "fields" => r,
            None => return Ok(None),
        };
        let key = if final_iter {
            format!("{name}Final")
        } else {
            name.to_string()
        };
        if let Some(e) = sub.get(&key) {
            let _ = e;
            return Ok(Some(sub.scalar(&key)?));
        }
        if sub.contains("default") {
            return Ok(Some(sub.scalar("default")?));
        }
        Ok(None)
    }

    /// The equation relaxation factor for `name` (`UFinal` in the final outer iteration).
    pub fn equation_relaxation(&self, name: &str, final_iter: bool) -> FoamResult<Option<f64>> {
        self.relax("equations", name, final_iter)
    }

    /// The field relaxation factor for `name`.
    pub fn field_relaxation(&self, name: &str, final_iter: bool) -> FoamResult<Option<f64>> {
        self.relax("fields", name, final_iter)
    }
}

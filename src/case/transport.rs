//! The carrier's transport properties (`constant/transportProperties`).

use std::path::Path;

use crate::foam::{self, FoamResult};

/// The carrier phase as `constant/transportProperties` describes it.
#[derive(Clone, Debug)]
pub struct Carrier {
    /// `continuousPhase` (e.g. `air`); `None` for icoFoam-style cases.
    pub phase: Option<String>,
    /// Density (kg/m^3).
    pub rho: f64,
    /// Kinematic viscosity (m^2/s).
    pub nu: f64,
}

impl Carrier {
    /// Reads `constant/transportProperties`.
    pub fn read(case: &Path) -> FoamResult<Carrier> {
        let f = foam::read_file(&case.join("constant/transportProperties"))?;
        let d = &f.body;
        let phase = d.word("continuousPhase").ok().map(str::to_string);
        let rho = match &phase {
            Some(p) => d.scalar(&format!("rho.{p}"))?,
            None => d.scalar_or("rho", 1.0)?,
        };
        let nu = d.scalar("nu")?;
        Ok(Carrier { phase, rho, nu })
    }

    /// A field name with the phase suffix (`U` -> `U.air`).
    pub fn field(&self, base: &str) -> String {
        match &self.phase {
            Some(p) => format!("{base}.{p}"),
            None => base.to_string(),
        }
    }
}

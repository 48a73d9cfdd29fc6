//! The carrier's transport properties (`constant/transportProperties`).

use std::path::Path;

use crate::foam::{self, Dict, FoamError, FoamResult};

/// v1912's viscosity models (`transportModel`) besides `Newtonian`, for the refusal message.
const V1912_NON_NEWTONIAN: &[&str] = &[
    "BirdCarreau",
    "CrossPowerLaw",
    "Casson",
    "HerschelBulkley",
    "powerLaw",
    "strainRateFunction",
];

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
        check_newtonian(d)?;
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

/// `transportModel`, where given (singlePhaseTransportModel's keyword), must be `Newtonian`: the
/// carrier's viscosity is the constant `nu`. Another model is refused at its keyword rather than
/// reported as a missing `nu`.
fn check_newtonian(d: &Dict) -> FoamResult<()> {
    if !d.contains("transportModel") {
        return Ok(());
    }
    let (m, pos) = d.single("transportModel")?;
    let m = m.as_word().unwrap_or_default();
    if m == "Newtonian" {
        return Ok(());
    }
    let known = if V1912_NON_NEWTONIAN.contains(&m) {
        "a v1912 viscosity model coarsefoam does not solve"
    } else {
        "not a v1912 viscosity model"
    };
    Err(FoamError::at(
        pos,
        format!(
            "transportModel {m}: {known}; coarsefoam accepts Newtonian (constant nu) only \
             (v1912 also has {})",
            V1912_NON_NEWTONIAN.join(", ")
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_text(name: &str, text: &str) -> FoamResult<Carrier> {
        let dir = std::env::temp_dir().join(format!("cf-transport-{name}-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("constant")).ok();
        std::fs::write(dir.join("constant/transportProperties"), text).ok();
        let r = Carrier::read(&dir);
        let _ = std::fs::remove_dir_all(&dir);
        r
    }

    #[test]
    fn a_non_newtonian_model_is_refused_at_its_keyword() {
        let e = read_text("bc", "transportModel  BirdCarreau;\nnu0 1e-3;\n")
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            e.contains(":1:") && e.contains("transportModel BirdCarreau"),
            "{e}"
        );
        assert!(e.contains("Newtonian"), "{e}");
        let ok = read_text("newt", "transportModel Newtonian;\nnu 1e-5;\n");
        assert!(ok.is_ok_and(|c| c.nu == 1e-5));
        let plain = read_text("plain", "nu 2e-5;\n");
        assert!(plain.is_ok_and(|c| c.nu == 2e-5));
    }
}

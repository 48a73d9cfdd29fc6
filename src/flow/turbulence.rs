//! The carrier's turbulence model from `constant/turbulenceProperties` (or
//! `turbulenceProperties.<phase>` for a DPMFoam/MPPICFoam carrier). Only `simulationType laminar`
//! with the Stokes model (or no `laminar` dictionary) is accepted so far; the momentum matrices
//! are to take their effective viscosity from [`Turbulence::nu_eff`] so RAS models can follow.

use std::path::Path;

use crate::foam::{self, FoamError, FoamResult};

/// The simulation types OpenFOAM v1912 knows, for the refusal message.
const KNOWN: &str = "laminar (accepted), RAS, LES (not supported yet)";

/// The carrier's turbulence model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Turbulence {
    /// Laminar flow, Stokes model: the effective viscosity is the molecular one.
    Laminar,
}

impl Turbulence {
    /// The effective kinematic viscosity (m^2/s) in a cell for molecular viscosity `nu` (m^2/s).
    pub fn nu_eff(&self, nu: f64) -> f64 {
        match self {
            Turbulence::Laminar => nu,
        }
    }
}

/// Reads the turbulence model of the case (`phase`: the continuous phase's name, whose
/// `turbulenceProperties.<phase>` comes first). No file at all means laminar, as before.
pub fn read(case: &Path, phase: Option<&str>) -> FoamResult<Turbulence> {
    let constant = case.join("constant");
    let mut candidates = Vec::new();
    if let Some(p) = phase {
        candidates.push(constant.join(format!("turbulenceProperties.{p}")));
    }
    candidates.push(constant.join("turbulenceProperties"));
    let Some(path) = candidates.into_iter().find(|p| p.is_file()) else {
        return Ok(Turbulence::Laminar);
    };
    let f = foam::read_file(&path)?;
    let kind = f.body.word("simulationType")?;
    if kind != "laminar" {
        return Err(FoamError::file(
            &path,
            format!("simulationType {kind}: coarsefoam accepts {KNOWN}"),
        ));
    }
    if let Some(lam) = f.body.opt_dict("laminar")? {
        let model = lam.word("model")?;
        if model != "Stokes" {
            return Err(FoamError::file(
                &path,
                format!("laminar model {model}: coarsefoam accepts Stokes only so far"),
            ));
        }
    }
    Ok(Turbulence::Laminar)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(name: &str, file: &str, body: &str) -> std::path::PathBuf {
        let dir =
            std::env::temp_dir().join(format!("coarsefoam-turb-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("constant")).ok();
        if !file.is_empty() {
            std::fs::write(dir.join("constant").join(file), body).ok();
        }
        dir
    }

    #[test]
    fn laminar_accepted_others_refused() {
        let d = case("none", "", "");
        assert_eq!(read(&d, None).ok(), Some(Turbulence::Laminar));
        let d = case("lam", "turbulenceProperties", "simulationType laminar;\n");
        assert_eq!(read(&d, None).ok(), Some(Turbulence::Laminar));
        let d = case(
            "stokes",
            "turbulenceProperties.air",
            "simulationType laminar;\nlaminar { model Stokes; }\n",
        );
        assert_eq!(read(&d, Some("air")).ok(), Some(Turbulence::Laminar));
        let d = case("ras", "turbulenceProperties", "simulationType RAS;\n");
        let e = read(&d, None)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            e.contains("simulationType RAS") && e.contains("laminar"),
            "{e}"
        );
        let d = case(
            "maxwell",
            "turbulenceProperties",
            "simulationType laminar;\nlaminar { model Maxwell; }\n",
        );
        assert!(read(&d, None).is_err());
        assert_eq!(Turbulence::Laminar.nu_eff(1.5e-5), 1.5e-5);
    }
}

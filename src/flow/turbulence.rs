//! The carrier's turbulence model from `constant/turbulenceProperties` (or
//! `turbulenceProperties.<phase>` for a DPMFoam/MPPICFoam carrier). Only `simulationType laminar`
//! with the Stokes model (or no `laminar` dictionary) is accepted from the file so far. The
//! momentum matrices (pimpleFoam's and DPMFoam's) take their effective viscosity from
//! [`Turbulence::nu_eff`], in the laplacian and in the explicit `dev2(T(grad U))` part of the
//! stress, so a RAS model only has to supply its eddy viscosity nu_t
//! ([`Turbulence::EddyViscosity`]).

use std::path::Path;

use crate::field::VolField;
use crate::foam::{self, FoamError, FoamResult};

/// The simulation types OpenFOAM v1912 knows, for the refusal message.
const KNOWN: &str = "laminar (accepted), RAS, LES (not supported yet)";

/// The carrier's turbulence model.
#[derive(Clone, Debug)]
pub enum Turbulence {
    /// Laminar flow, Stokes model: the effective viscosity is the molecular one.
    Laminar,
    /// An eddy viscosity nu_t (m^2/s) per cell and patch face, set by the code that owns it: what
    /// a RAS or LES model supplies; the stress takes `nu + nu_t`.
    EddyViscosity(VolField<f64>),
}

/// The effective kinematic viscosity the stress term takes (m^2/s).
#[derive(Clone, Debug)]
pub enum NuEff {
    /// The same everywhere (laminar): the matrices use it as a constant, as OpenFOAM's
    /// uniform-field arithmetic gives the same numbers.
    Uniform(f64),
    /// Per cell and patch face (`nu + nu_t`).
    Field(VolField<f64>),
}

impl NuEff {
    /// The value in cell `c` (m^2/s).
    pub fn cell(&self, c: usize) -> f64 {
        match self {
            NuEff::Uniform(nu) => *nu,
            NuEff::Field(f) => f.internal[c],
        }
    }

    /// The value on face `i` of patch `p` (m^2/s).
    pub fn patch(&self, p: usize, i: usize) -> f64 {
        match self {
            NuEff::Uniform(nu) => *nu,
            NuEff::Field(f) => f.patches[p].value[i],
        }
    }
}

impl Turbulence {
    /// The effective kinematic viscosity for molecular viscosity `nu` (m^2/s): `nu` when laminar,
    /// `nu + nu_t` on cells and patch faces otherwise.
    pub fn nu_eff(&self, nu: f64) -> NuEff {
        match self {
            Turbulence::Laminar => NuEff::Uniform(nu),
            Turbulence::EddyViscosity(nut) => {
                let mut f = nut.clone();
                f.name = "nuEff".into();
                f.internal.iter_mut().for_each(|x| *x += nu);
                for p in &mut f.patches {
                    p.value.iter_mut().for_each(|x| *x += nu);
                }
                NuEff::Field(f)
            }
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
        assert!(matches!(read(&d, None), Ok(Turbulence::Laminar)));
        let d = case("lam", "turbulenceProperties", "simulationType laminar;\n");
        assert!(matches!(read(&d, None), Ok(Turbulence::Laminar)));
        let d = case(
            "stokes",
            "turbulenceProperties.air",
            "simulationType laminar;\nlaminar { model Stokes; }\n",
        );
        assert!(matches!(read(&d, Some("air")), Ok(Turbulence::Laminar)));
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
        assert!(matches!(Turbulence::Laminar.nu_eff(1.5e-5), NuEff::Uniform(x) if x == 1.5e-5));
    }
}

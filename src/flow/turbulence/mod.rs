//! The carrier's turbulence model from `constant/turbulenceProperties` (or
//! `turbulenceProperties.<phase>` for a DPMFoam/MPPICFoam carrier), as OpenFOAM v1912 solves it:
//! laminar (Stokes), a RAS model or an LES one ([`settings`] reads the file; [`k_epsilon`] and
//! [`k_omega_sst`] are the RAS models, [`les`] the LES ones,
//! [`wall_functions`] its wall conditions, [`bound`] v1912's lower bound). The momentum matrices
//! (pimpleFoam's, pisoFoam's and DPMFoam's) take their effective viscosity from
//! [`Turbulence::nu_eff`], in the laplacian and in the explicit `dev2(T(grad U))` part of the
//! stress; the model is corrected after the pressure correctors ([`Turbulence::correct`]), as
//! pimpleFoam (on the final outer iteration) and pisoFoam do.

pub mod bound;
pub mod k_epsilon;
pub mod k_omega_sst;
pub mod les;
mod log;
pub mod mean_flow;
pub mod settings;
pub mod wall_distance;
pub mod wall_functions;
pub mod wave;

use std::path::Path;

use nalgebra::Vector3;

use crate::case::{Case, TimeDir};
use crate::field::{FvMesh, VolField};
use crate::foam::FoamResult;
use crate::foam::write::WriteOptions;
pub use mean_flow::{MeanFlow, Phase};

/// The carrier's turbulence model.
#[derive(Clone, Debug)]
pub enum Turbulence {
    /// Laminar flow, Stokes model: the effective viscosity is the molecular one.
    Laminar,
    /// An eddy viscosity nu_t (m^2/s) per cell and patch face, set by the code that owns it (tests
    /// and coupling code); the stress takes `nu + nu_t`.
    EddyViscosity(VolField<f64>),
    /// v1912's kEpsilon.
    KEpsilon(Box<k_epsilon::KEpsilon>),
    /// v1912's kOmegaSST (or kOmega, its unblended, unlimited relative).
    KOmegaSst(Box<k_omega_sst::KOmegaSst>),
    /// One of v1912's LES eddy-viscosity models (Smagorinsky, kEqn, WALE).
    Les(Box<les::Les>),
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
    /// The model's cell fields (k, epsilon or omega, nut), for function objects.
    pub fn fields(&self) -> Vec<&VolField<f64>> {
        match self {
            Turbulence::Laminar => Vec::new(),
            Turbulence::EddyViscosity(nut) => vec![nut],
            Turbulence::KEpsilon(m) => vec![&m.k, &m.epsilon, &m.nut],
            Turbulence::KOmegaSst(m) => vec![&m.k, &m.omega, &m.nut],
            Turbulence::Les(m) => m.fields(),
        }
    }

    /// The effective kinematic viscosity for molecular viscosity `nu` (m^2/s): `nu` when laminar,
    /// `nu + nu_t` on cells and patch faces otherwise.
    pub fn nu_eff(&self, nu: f64) -> NuEff {
        let nut = match self {
            Turbulence::Laminar => return NuEff::Uniform(nu),
            Turbulence::EddyViscosity(nut) => nut,
            Turbulence::KEpsilon(m) => &m.nut,
            Turbulence::KOmegaSst(m) => &m.nut,
            Turbulence::Les(m) => &m.nut,
        };
        let mut f = nut.clone();
        f.name = "nuEff".into();
        f.internal.iter_mut().for_each(|x| *x += nu);
        for p in &mut f.patches {
            p.value.iter_mut().for_each(|x| *x += nu);
        }
        NuEff::Field(f)
    }

    /// True for a turbulence model (RAS or LES): its stress takes divDevReff, it is corrected.
    pub fn is_modelled(&self) -> bool {
        matches!(
            self,
            Turbulence::KEpsilon(_) | Turbulence::KOmegaSst(_) | Turbulence::Les(_)
        )
    }

    /// The start-up log lines (model selection, coefficients, initial bounding).
    pub fn banner(&self) -> &[String] {
        match self {
            Turbulence::KEpsilon(m) => &m.banner,
            Turbulence::KOmegaSst(m) => &m.banner,
            Turbulence::Les(m) => &m.banner,
            _ => &[],
        }
    }

    /// Solves the model's equations for the current mean flow and updates nu_t, logging as v1912
    /// does.
    pub fn correct(&mut self, flow: &MeanFlow, log: &mut dyn FnMut(&str)) -> FoamResult<()> {
        match self {
            Turbulence::KEpsilon(m) => m.correct(flow, log),
            Turbulence::KOmegaSst(m) => m.correct(flow, log),
            Turbulence::Les(m) => m.correct(flow, log),
            _ => Ok(()),
        }
    }

    /// Writes the model's fields (k, epsilon, nut) into a time directory being written.
    pub fn write(
        &self,
        mesh: &FvMesh,
        td: &TimeDir,
        name: &str,
        opts: &WriteOptions,
    ) -> FoamResult<()> {
        match self {
            Turbulence::KEpsilon(m) => m.write(mesh, td, name, opts),
            Turbulence::KOmegaSst(m) => m.write(mesh, td, name, opts),
            Turbulence::Les(m) => m.write(mesh, td, name, opts),
            _ => Ok(()),
        }
    }
}

/// Reads the turbulence model of the case (`phase`: the continuous phase's name, whose
/// `turbulenceProperties.<phase>` comes first; `start_dir`: the start time's directory, with the
/// model's fields; `u`: the start velocity). No file at all means laminar.
pub fn read(
    case: &Case,
    start_dir: &Path,
    mesh: &FvMesh,
    phase: Option<&str>,
    nu: f64,
    u: &VolField<Vector3<f64>>,
) -> FoamResult<Turbulence> {
    match settings::read(&case.root, phase)? {
        settings::Simulation::Laminar => Ok(Turbulence::Laminar),
        settings::Simulation::Ras(s) => {
            if let (Some(p), settings::RasModel::RealizableKe | settings::RasModel::KOmega) =
                (phase, s.model)
            {
                return Err(crate::foam::FoamError::file(
                    &s.path,
                    format!(
                        "RASModel {} for the continuous phase '{p}': the phase-weighted \
                         (DPMFoam/MPPICFoam) form is solved for kEpsilon and kOmegaSST only so far",
                        s.model.name()
                    ),
                ));
            }
            let fs = case.schemes()?;
            let case = case.root.as_path();
            match s.model {
                settings::RasModel::KEpsilon | settings::RasModel::RealizableKe => {
                    Ok(Turbulence::KEpsilon(Box::new(k_epsilon::KEpsilon::read(
                        case, start_dir, mesh, s, fs, nu, phase, u,
                    )?)))
                }
                settings::RasModel::KOmegaSst | settings::RasModel::KOmega => {
                    Ok(Turbulence::KOmegaSst(Box::new(
                        k_omega_sst::KOmegaSst::read(case, start_dir, mesh, s, fs, nu, u, phase)?,
                    )))
                }
            }
        }
        settings::Simulation::Les(s) => {
            if let (Some(p), true) = (phase, s.model != settings::LesModel::KEqn) {
                return Err(crate::foam::FoamError::file(
                    &s.path,
                    format!(
                        "LESModel {} for the continuous phase '{p}': the phase-weighted \
                         (DPMFoam/MPPICFoam) form is solved for LES kEqn only so far",
                        s.model.name()
                    ),
                ));
            }
            let fs = case.schemes()?;
            Ok(Turbulence::Les(Box::new(les::Les::read(
                &case.root, start_dir, mesh, s, fs, u, nu, phase,
            )?)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laminar_nu_eff_is_uniform() {
        assert!(matches!(Turbulence::Laminar.nu_eff(1.5e-5), NuEff::Uniform(x) if x == 1.5e-5));
    }
}

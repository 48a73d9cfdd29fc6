//! What a turbulence model's correction reads of the mean flow (and, in the phase-weighted form, of
//! the continuous phase).

use nalgebra::Vector3;

use crate::case::solution::FvSolution;
use crate::field::{FvMesh, SurfaceField, VolField};

/// What a model's correction reads of the mean flow.
pub struct MeanFlow<'a> {
    /// The mesh.
    pub mesh: &'a FvMesh,
    /// Velocity (m/s), after the pressure correctors.
    pub u: &'a VolField<Vector3<f64>>,
    /// Volumetric face flux (m^3/s).
    pub phi: &'a SurfaceField,
    /// Molecular kinematic viscosity (m^2/s).
    pub nu: f64,
    /// The step (s).
    pub dt: f64,
    /// fvSolution (solver controls, relaxation).
    pub solution: &'a FvSolution,
    /// True in PIMPLE's final outer iteration (the `<field>Final` solver controls).
    pub final_iter: bool,
    /// The continuous phase's weights in the phase-weighted (DPMFoam/MPPICFoam) form.
    pub phase: Option<Phase<'a>>,
}

/// What weights a phase-weighted model's transport terms (v1912's phaseIncompressible models:
/// `alpha` on the time derivative, the sources and inside the diffusivity; `alphaPhi` convects).
pub struct Phase<'a> {
    /// The continuous-phase volume fraction alpha_c.
    pub alpha: &'a VolField<f64>,
    /// Its old-time cell values (as the momentum equation's ddt(alpha_c, U_c) takes them).
    pub alpha_old: &'a [f64],
    /// alpha_c,f phi_c as DPMFoam computes it before the PIMPLE loop (m^3/s).
    pub alpha_phi: &'a SurfaceField,
}

impl MeanFlow<'_> {
    /// alpha_c in cell `c` (1 in the single-phase form).
    pub fn alpha(&self, c: usize) -> f64 {
        self.phase.as_ref().map_or(1.0, |p| p.alpha.internal[c])
    }
}

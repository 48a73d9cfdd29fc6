//! One step of the carrier: the Courant numbers (logged, and a diverging run stopped), the new
//! time level, the PISO/PIMPLE outer iterations of the form, and the turbulence correction.

use super::dpm::times_faces;
use super::{Algorithm, Flow, Form, MAX_COURANT, g6, turbulence};
use crate::field::FvMesh;
use crate::foam::{FoamError, FoamResult};
use crate::fv::fvc;

impl Flow {
    /// The Courant numbers (mean, max) of the current flux for time step `dt`.
    pub fn courant(&self, mesh: &FvMesh, dt: f64) -> (f64, f64) {
        let s = fvc::surface_sum_mag(mesh, &self.phi);
        let max = s
            .iter()
            .zip(&mesh.v)
            .map(|(s, v)| s / v)
            .fold(0.0, f64::max);
        let vol: f64 = mesh.v.iter().sum();
        let mean = 0.5 * (s.iter().sum::<f64>() / vol) * dt;
        (mean, 0.5 * max * dt)
    }

    /// What the solver logs before its time loop: pimpleFoam the start flux's Courant numbers
    /// for step `dt` (icoFoam and DPMFoam nothing).
    pub fn log_start(&self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) {
        if self.form == Form::Pimple {
            let (mean, max) = self.courant(mesh, dt);
            log(&format!(
                "Courant Number mean: {} max: {}",
                g6(mean),
                g6(max)
            ));
        }
    }

    /// Whether the step's Courant line comes before its "Time = " line (pimpleFoam and DPMFoam:
    /// the previous step's flux, before adjustTimeStep) rather than in the step (icoFoam).
    pub fn courant_before_time(&self) -> bool {
        self.form != Form::Ico
    }

    /// The time loop's step of length `dt`: [`Flow::step`] for icoFoam (its Courant line comes
    /// in the step), [`Flow::advance`] for the others (logged before "Time = ").
    pub fn solve_step(
        &mut self,
        mesh: &FvMesh,
        dt: f64,
        log: &mut dyn FnMut(&str),
    ) -> FoamResult<()> {
        if self.courant_before_time() {
            self.advance(mesh, dt, log)
        } else {
            self.step(mesh, dt, log)
        }
    }

    /// Advances one time step of length `dt`, logging as OpenFOAM does (the Courant numbers
    /// first).
    pub fn step(&mut self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) -> FoamResult<()> {
        self.log_courant(mesh, dt, log)?;
        self.advance(mesh, dt, log)
    }

    /// Logs the Courant numbers of the current flux for step `dt` and stops a diverging run; the
    /// coupled loop calls it before its "Time = " line, as MPPICFoam does.
    pub fn log_courant(&self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) -> FoamResult<()> {
        let (mean, max) = self.courant(mesh, dt);
        log(&format!(
            "Courant Number mean: {} max: {}",
            g6(mean),
            g6(max)
        ));
        if max.is_nan() || max > MAX_COURANT {
            return Err(FoamError::msg(format!(
                "Courant number {} is beyond {MAX_COURANT}: the solution is diverging; stopped \
                 (the time directories written so far are complete)",
                g6(max)
            )));
        }
        Ok(())
    }

    /// Advances one time step of length `dt` without the Courant line (the caller logged it with
    /// `log_courant` while the flux was the one of the start of the step).
    pub fn advance(&mut self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) -> FoamResult<()> {
        self.time += dt;
        // The time-dependent conditions take the new time's values before anything reads them
        // (OpenFOAM's updateCoeffs as the first momentum matrix is built).
        self.u.update_time(mesh, self.time)?;
        self.p.update_time(mesh, self.time)?;
        self.new_time_level();
        self.begin_crank_nicolson(dt);
        let n_outer = self.controls.n_outer;
        for outer in 1..=n_outer {
            let final_outer = outer == n_outer;
            // v1912's pimpleFoam and DPMFoam print it with one outer iteration too.
            if n_outer > 1 || self.form != Form::Ico {
                log(&format!("PIMPLE: iteration {outer}"));
            }
            if self.form == Form::Dpm {
                self.outer_iteration_dpm(mesh, dt, final_outer, log)?;
            } else {
                self.outer_iteration(mesh, dt, final_outer, log)?;
            }
        }
        self.correct_turbulence(mesh, dt, log)?;
        self.dt_prev = Some(dt);
        Ok(())
    }

    /// Corrects the turbulence model after the step's last pressure corrector.
    fn correct_turbulence(
        &mut self,
        mesh: &FvMesh,
        dt: f64,
        log: &mut dyn FnMut(&str),
    ) -> FoamResult<()> {
        // pimpleFoam corrects the model in the final outer iteration (turbOnFinalIterOnly),
        // pisoFoam after the PISO loop: both after the last pressure corrector.
        // DPMFoam's alphaPhic: alpha_c,f times the flux at the start of the step.
        let alpha_phi = (self.form == Form::Dpm && self.turbulence.is_modelled()).then(|| {
            let af = fvc::interpolate_scalar(mesh, &self.alpha, "alphacf");
            times_faces(&self.phi_old, &af)
        });
        let mean = turbulence::MeanFlow {
            mesh,
            u: &self.u,
            phi: &self.phi,
            nu: self.nu,
            dt,
            solution: &self.solution,
            final_iter: self.controls.algorithm == Algorithm::Pimple,
            phase: alpha_phi.as_ref().map(|ap| turbulence::Phase {
                alpha: &self.alpha,
                alpha_old: &self.alpha_old,
                alpha_phi: ap,
            }),
        };
        self.turbulence.correct(&mean, log)
    }
}

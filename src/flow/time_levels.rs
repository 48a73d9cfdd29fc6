//! The carrier's time levels: the old and old-old fields (alpha_c's too), `backward`'s weights,
//! Crank-Nicolson's `ddt0` state and ESI's ddtCorr flux for the step's ddt scheme.

use super::Flow;
use crate::case::schemes::DdtScheme;
use crate::field::{FvMesh, SurfaceField};
use crate::fv::{ddt, fvc};

/// True for the ddt schemes that use two old time levels.
pub(super) fn three_level(s: DdtScheme) -> bool {
    matches!(s, DdtScheme::Backward | DdtScheme::CrankNicolson(_))
}

impl Flow {
    /// The new time level: the current fields become the old ones (and the old the old-old;
    /// on the first step all three are the start fields, as OpenFOAM's lazily made copies).
    pub(super) fn new_time_level(&mut self) {
        self.step_index += 1;
        if three_level(self.schemes.ddt_u) {
            std::mem::swap(&mut self.u_old_old, &mut self.u_old);
            std::mem::swap(&mut self.phi_old_old, &mut self.phi_old);
            if self.step_index == 1 {
                // After a restart v1912 reads the old level written beside the start fields.
                match self.restart_old.take() {
                    Some((u0, phi0)) => {
                        self.u_old_old = u0;
                        self.phi_old_old = phi0;
                    }
                    None => {
                        self.u_old_old.clone_from(&self.u);
                        self.phi_old_old.clone_from(&self.phi);
                    }
                }
            }
        }
        self.u_old.internal.clone_from(&self.u.internal);
        for (o, n) in self.u_old.patches.iter_mut().zip(&self.u.patches) {
            o.value.clone_from(&n.value);
        }
        self.phi_old.internal.clone_from(&self.phi.internal);
        self.phi_old.patches.clone_from(&self.phi.patches);
        if !self.alpha_set {
            self.rotate_alpha_old_old();
            self.alpha_old.clone_from(&self.alpha.internal);
        }
        self.alpha_set = false;
    }

    /// For `backward` on alpha: the old value becomes the old-old one before the old one is
    /// replaced (before the first step both are the start value; its weight is then zero).
    pub(super) fn rotate_alpha_old_old(&mut self) {
        if three_level(self.schemes.ddt_alpha) || three_level(self.schemes.ddt_u) {
            if self.step_index == 0 && !self.alpha_old_restored {
                self.alpha_old_old.clone_from(&self.alpha.internal);
            } else {
                self.alpha_old_old.clone_from(&self.alpha_old);
            }
        }
    }

    /// `fvc::ddt(alpha)` in cell `c` (1/s) with the `ddt(alpha)` scheme and step `dt`.
    pub(super) fn ddt_alpha(&self, c: usize, dt: f64) -> f64 {
        let (a, a0) = (self.alpha.internal[c], self.alpha_old[c]);
        match self.schemes.ddt_alpha {
            DdtScheme::Euler => (1.0 / dt) * (a - a0),
            DdtScheme::Backward => {
                let k = self.backward_coeffs(dt);
                k.r_dt * (k.c * a - k.c0 * a0 + k.c00 * self.alpha_old_old[c])
            }
            DdtScheme::CrankNicolson(_) => match self.cn.as_ref().and_then(|s| s.alpha.as_ref()) {
                Some((_, d)) => d.k.r_dt * (a - a0) - d.k.off_centre(d.field.internal[c]),
                // Refused at start-up (Flow::read): CrankNicolson on alpha needs it on U too.
                None => (1.0 / dt) * (a - a0),
            },
        }
    }

    /// `fvc::ddt(alpha)` in every cell (1/s) for one use of the operator: Crank-Nicolson brings
    /// `ddt0(alpha)` up first, at each use, as v1912 does.
    pub(super) fn ddt_alpha_call(&mut self, mesh: &FvMesh, dt: f64) -> Vec<f64> {
        if let Some((_, d)) = self.cn.as_mut().and_then(|s| s.alpha.as_mut()) {
            let k = d.k;
            k.update_cells(&mut d.field, mesh, &self.alpha_old, &self.alpha_old_old);
        }
        (0..mesh.n_cells).map(|c| self.ddt_alpha(c, dt)).collect()
    }

    /// OpenFOAM's time index of the current step (counting the steps of earlier runs).
    pub(super) fn time_index(&self) -> i64 {
        self.start_index + self.step_index as i64
    }

    /// Crank-Nicolson: this step's weights. v1912 makes a `ddt0` field at its first use (its
    /// time index then stays that of its creation or of the restart), so it is brought up again at
    /// every later use, once per operator call: `ddt0(U)` once per momentum matrix,
    /// `ddtCorrDdt0(U)`/`ddtCorrDdt0(phi)` once per ddtCorr (per pressure corrector).
    pub(super) fn begin_crank_nicolson(&mut self, dt: f64) {
        let index = self.time_index();
        // The previous step; at a restart with a fixed step, the step itself (v1912's deltaT0).
        let dt0 = self.dt_prev.unwrap_or(dt);
        let Some(cn) = self.cn.as_mut() else {
            return;
        };
        let psi = cn.psi;
        cn.ddt0_u.begin_step(psi, dt, dt0, index);
        cn.corr_u.begin_step(psi, dt, dt0, index);
        cn.corr_phi.begin_step(psi, dt, dt0, index);
        if let Some((pa, d)) = cn.alpha.as_mut() {
            d.begin_step(*pa, dt, dt0, index);
        }
        // phi's old-old level is made (a copy of the old one) when ddtCorrDdt0(phi) is first
        // brought up, in the step after its creation; U's is made in the first step by fvm::ddt.
        if cn.corr_phi.start == ddt::Ddt0Start::Fresh(index - 1) {
            self.phi_old_old.clone_from(&self.phi_old);
        }
    }

    /// Brings `ddt0(U)` to the old time for a momentum matrix (if due this step).
    pub(super) fn crank_nicolson_ddt0(&mut self) {
        if let Some(cn) = self.cn.as_mut() {
            let k = cn.ddt0_u.k;
            k.update_vol(&mut cn.ddt0_u.field, &self.u_old, &self.u_old_old);
        }
    }

    /// Brings `ddt0(alpha,U)` to the old time for DPMFoam's momentum matrix (if due this step).
    pub(super) fn crank_nicolson_ddt0_dpm(&mut self, mesh: &FvMesh) {
        if let Some(cn) = self.cn.as_mut() {
            let k = cn.ddt0_u.k;
            k.update_vol_weighted(
                mesh,
                &mut cn.ddt0_u.field,
                (&self.u_old, &self.alpha_old),
                (&self.u_old_old, &self.alpha_old_old),
            );
        }
    }

    /// Brings `ddtCorrDdt0(U)` and `ddtCorrDdt0(phi)` to the old time for a ddtCorr.
    pub(super) fn crank_nicolson_ddt_corr0(&mut self) {
        if let Some(cn) = self.cn.as_mut() {
            let k = cn.corr_u.k;
            k.update_vol(&mut cn.corr_u.field, &self.u_old, &self.u_old_old);
            let k = cn.corr_phi.k;
            k.update_surface(&mut cn.corr_phi.field, &self.phi_old, &self.phi_old_old);
        }
    }

    /// `backward`'s weights for this step: v1912 takes the old-old step as `GREAT` while the time
    /// index is below 2 (the first step of a run).
    pub(super) fn backward_coeffs(&self, dt: f64) -> ddt::BackwardCoeffs {
        // After a restart (time index 2 or more, no step taken in this run yet) the previous
        // step is v1912's deltaT0, the step itself with a fixed step.
        let dt0 = if self.time_index() < 2 {
            None
        } else {
            Some(self.dt_prev.unwrap_or(dt))
        };
        ddt::BackwardCoeffs::new(dt, dt0)
    }

    /// ESI's ddtCorr flux of U for the step's ddt scheme (Euler or backward), shared by the
    /// pimpleFoam and DPMFoam pressure correctors.
    pub(super) fn ddt_corr(&self, mesh: &FvMesh, dt: f64) -> SurfaceField {
        match self.schemes.ddt_u {
            DdtScheme::Euler => fvc::ddt_corr(mesh, &self.u_old, &self.phi_old, dt),
            DdtScheme::Backward => ddt::ddt_corr_backward(
                mesh,
                &self.u_old,
                &self.u_old_old,
                &self.phi_old,
                &self.phi_old_old,
                self.backward_coeffs(dt),
            ),
            DdtScheme::CrankNicolson(_) => match &self.cn {
                Some(cn) => ddt::ddt_corr_crank_nicolson(
                    mesh,
                    &self.u_old,
                    &self.phi_old,
                    &cn.corr_u.field,
                    &cn.corr_phi.field,
                    cn.corr_u.k,
                ),
                None => fvc::ddt_corr(mesh, &self.u_old, &self.phi_old, dt),
            },
        }
    }
}

//! DPMFoam's continuous phase: alpha_c from the cloud (and v1912's first-step quirk), the PIMPLE
//! outer iteration with the cloud's and gravity's face forces, its pressure correctors and
//! continuity errors.

use super::pressure::{adjust_phi, constrain_pressure, face_values, hbya, relax_field};
use super::{Flow, V3, coupling};
use crate::field::{FvMesh, SurfaceField, VolField};
use crate::foam::FoamResult;
use crate::fv::{FvMatrix, fvc, fvm};

impl Flow {
    /// Sets the continuous-phase volume fraction for the coming step (DPMFoam computes it from the
    /// cloud after `evolve`): the current value becomes the old one (the `ddt(alphac)` terms), the
    /// patches take the adjacent cell values (theta's extrapolated patches; constraint patches keep
    /// their own evaluation).
    ///
    /// The first call (createFields, before the run's first step) sets both levels. With
    /// [`Flow::first_ddt_alpha_zero`] (`--compat v1912`) the old value stays the new one until the
    /// first step is taken: v1912 keeps a field's old time only once something has asked for it,
    /// so in the first step after a (re)start `ddt(alphac)` finds no stored old value and takes
    /// the current one (MPPICFoam's first step has zero `ddt(alphac)`, its continuity errors are
    /// ~1e-18). The default mode's first step sees the change from the start cloud.
    pub fn set_alpha_c(&mut self, mesh: &FvMesh, alpha_c: &[f64]) {
        self.rotate_alpha_old_old();
        let lazy_old = self.first_ddt_alpha_zero && self.step_index == 0;
        if !self.alpha_started || lazy_old {
            self.alpha_old.copy_from_slice(alpha_c);
        } else {
            self.alpha_old.clone_from(&self.alpha.internal);
        }
        self.alpha_started = true;
        self.alpha.internal.copy_from_slice(alpha_c);
        for (pi, p) in mesh.patches.iter().enumerate() {
            for (i, c) in p.face_cells.iter().enumerate() {
                if let Some(v) = self.alpha.patches[pi].value.get_mut(i) {
                    *v = alpha_c[*c as usize];
                }
            }
        }
        self.alpha.correct_boundary_conditions(mesh);
        self.u.update_interstitial(&self.alpha);
        self.alpha_set = true;
    }

    /// Takes the v1912 behaviours of the carrier that `quirks` asks for: the first step's zero
    /// `ddt(alphac)`, no restart state of its own, and its momentum coupling whatever the case
    /// asks (`sourceTerms.conservative`, [`super::coupling`]).
    pub fn set_quirks(&mut self, quirks: &crate::compat::Quirks) {
        self.first_ddt_alpha_zero = quirks.first_ddt_alpha_zero;
        self.restart_state = !quirks.restart_from_rounded;
        self.carry.allowed = !quirks.semi_implicit_drag_unbalanced;
    }

    /// Whether the first step's old alpha_c should count the parcels of a manual injection at the
    /// start instant where they are injected (the caller then sets it with [`Flow::set_alpha_c`]):
    /// in the default mode, so that the first `ddt(alphac)` comes from the parcels' motion, not
    /// from a start bed appearing in one step; not with [`Flow::first_ddt_alpha_zero`], whose
    /// lazy old value makes the first `ddt(alphac)` zero anyway.
    pub fn old_alpha_counts_start_bed(&self) -> bool {
        !self.first_ddt_alpha_zero
    }

    /// One PIMPLE outer iteration of DPMFoam's continuous phase (reference section 1.5/1.6): the
    /// alpha_c-weighted momentum matrix, the face forces (cloud and gravity), the predictor with
    /// them reconstructed, then the pressure correctors.
    pub(super) fn outer_iteration_dpm(
        &mut self,
        mesh: &FvMesh,
        dt: f64,
        final_outer: bool,
        log: &mut dyn FnMut(&str),
    ) -> FoamResult<()> {
        let alpha_f = fvc::interpolate_scalar(mesh, &self.alpha, "alphacf");
        let mut alpha_phi = times_faces(&self.phi, &alpha_f);
        alpha_phi.name = "alphaPhic".into();
        self.u.update_fluxes(mesh, &self.phi);
        // UcEqn's operators in v1912's order: fvm::ddt(alphac, Uc), then fvc::ddt(alphac).
        self.crank_nicolson_ddt0_dpm(mesh);
        let dadt = self.ddt_alpha_call(mesh, dt);
        let mut u_eqn = self.momentum_matrix_dpm(mesh, dt, &alpha_f, &alpha_phi, &dadt)?;
        if let Some(alpha) = self.solution.equation_relaxation(&self.u.name, final_outer) {
            u_eqn.relax(mesh, &self.u.internal, alpha);
        }
        let p_relax = self.solution.field_relaxation(&self.p.name, final_outer);
        let p_prev = p_relax.map(|_| self.p.clone());
        self.options.constrain(mesh, &self.u.name, &u_eqn);
        let a = u_eqn.a(mesh);
        let r_au: Vec<f64> = a.iter().map(|a| 1.0 / a).collect();
        let r_au_f = face_values(mesh, &r_au, "Dp", self.p.dims.clone());
        let forces = self.face_forces(mesh, &r_au, &r_au_f);
        let faces = Faces {
            alpha_f,
            r_au,
            r_au_f,
            forces,
        };
        if self.controls.momentum_predictor {
            let rhs = self.predictor_forces(mesh, &faces)?;
            self.solve_predictor(mesh, &mut u_eqn, &rhs, final_outer, log)?;
        }
        let relax = p_relax.zip(p_prev.as_ref());
        let n_corr = self.controls.n_corr;
        for corr in 1..=n_corr {
            let final_corr = corr == n_corr && final_outer;
            self.pressure_corrector_dpm(mesh, dt, &u_eqn, &faces, final_corr, relax, log)?;
        }
        Ok(())
    }

    /// The face forces: (rAUc cloudVolSUSu / rhoc)_f . S_f + rAUcf (g . S_f) (no alpha_cf on
    /// gravity in v1912).
    fn face_forces(&self, mesh: &FvMesh, r_au: &[f64], r_au_f: &SurfaceField) -> SurfaceField {
        let mut phic_forces = SurfaceField::zeros(mesh, "phicForces", self.phi.dims.clone(), true);
        let cloud_f = self
            .cloud_source
            .as_ref()
            .map(|cs| match self.carry.enabled {
                true => coupling::conservative_face_forces(mesh, cs, r_au_f),
                false => coupling::cloud_face_forces(mesh, cs, r_au),
            });
        for f in 0..mesh.n_internal {
            let gf = r_au_f.internal[f] * self.g.dot(&mesh.sf[f]);
            phic_forces.internal[f] = match &cloud_f {
                Some((fi, _)) => fi[f] + gf,
                None => gf,
            };
        }
        for (pi, p) in mesh.patches.iter().enumerate() {
            for i in 0..p.size {
                let gf = r_au_f.patches[pi][i] * self.g.dot(&mesh.sf[p.start + i]);
                phic_forces.patches[pi][i] = match &cloud_f {
                    Some((_, fb)) => fb[pi][i] + gf,
                    None => gf,
                };
            }
        }
        phic_forces
    }

    /// The predictor's right-hand side: the face forces less `snGrad(p) |S_f|`, per unit `1/A`,
    /// reconstructed to the cells.
    fn predictor_forces(&self, mesh: &FvMesh, faces: &Faces) -> FoamResult<Vec<V3>> {
        let (si, sb) = crate::fv::sn_grad::sn_grad_mag_sf(
            mesh,
            &self.p,
            self.schemes.sn_grad_p,
            self.schemes.grad_p,
        )?;
        let (forces, r_au_f) = (&faces.forces, &faces.r_au_f);
        let fi: Vec<f64> = (0..mesh.n_internal)
            .map(|f| forces.internal[f] / r_au_f.internal[f] - si[f])
            .collect();
        let fb: Vec<Vec<f64>> = (0..mesh.patches.len())
            .map(|pi| {
                (0..mesh.patches[pi].size)
                    .map(|i| forces.patches[pi][i] / r_au_f.patches[pi][i] - sb[pi][i])
                    .collect()
            })
            .collect();
        Ok(fvc::reconstruct(mesh, &fi, &fb))
    }

    /// One pressure corrector of DPMFoam: HbyA's flux with alpha_c-weighted ddtCorr and the face
    /// forces, the pressure equation `laplacian(alphacf rAUcf, p) = div(alphacf phiHbyA) +
    /// ddt(alphac)` with its non-orthogonal correctors, then the flux and velocity corrected.
    #[allow(clippy::too_many_arguments)]
    fn pressure_corrector_dpm(
        &mut self,
        mesh: &FvMesh,
        dt: f64,
        u_eqn: &FvMatrix<V3>,
        faces: &Faces,
        final_corr: bool,
        relax: Option<(f64, &VolField<f64>)>,
        log: &mut dyn FnMut(&str),
    ) -> FoamResult<()> {
        let n_non_orth = self.controls.n_non_orth;
        let (alpha_f, r_au_f) = (&faces.alpha_f, &faces.r_au_f);
        let hbya = hbya(mesh, u_eqn, &self.u, &faces.r_au);
        let mut phi_hbya = fvc::flux(mesh, &hbya, "phiHbyA");
        self.crank_nicolson_ddt_corr0();
        let ddt_corr = self.ddt_corr(mesh, dt);
        for f in 0..mesh.n_internal {
            phi_hbya.internal[f] += alpha_f.internal[f] * r_au_f.internal[f] * ddt_corr.internal[f];
        }
        for pi in 0..mesh.patches.len() {
            for i in 0..mesh.patches[pi].size {
                phi_hbya.patches[pi][i] +=
                    alpha_f.patches[pi][i] * r_au_f.patches[pi][i] * ddt_corr.patches[pi][i];
            }
        }
        if self.p_ref.is_some() {
            adjust_phi(&mut phi_hbya, &self.u)?;
        }
        for (x, y) in phi_hbya.internal.iter_mut().zip(&faces.forces.internal) {
            *x += y;
        }
        for (pv, pf) in phi_hbya.patches.iter_mut().zip(&faces.forces.patches) {
            for (x, y) in pv.iter_mut().zip(pf) {
                *x += y;
            }
        }
        constrain_pressure(mesh, &mut self.p, &self.u, &phi_hbya, r_au_f);
        self.p.update_fluxes(mesh, &self.phi);
        self.p.update_total_pressure(&self.phi, &self.u);
        let gamma = times_faces(r_au_f, alpha_f);
        let a_phi = times_faces(&phi_hbya, alpha_f);
        let mut div_a_phi = Vec::new();
        fvc::div(mesh, &a_phi, &mut div_a_phi);
        for non_orth in 0..=n_non_orth {
            // fvc::ddt(alphac) is called for each pressure equation built.
            let dadt = self.ddt_alpha_call(mesh, dt);
            let rhs: Vec<f64> = div_a_phi.iter().zip(&dadt).map(|(d, a)| d + a).collect();
            let mut p_eqn =
                fvm::laplacian(mesh, fvm::Gamma::Faces(&gamma), &self.p, self.schemes.lap_p)?;
            p_eqn.add_explicit_rhs(mesh, &rhs);
            self.solve_pressure(mesh, &mut p_eqn, final_corr && non_orth == n_non_orth, log)?;
            if non_orth == n_non_orth {
                let flux = p_eqn.flux(mesh, &self.p);
                self.correct_dpm(mesh, flux, (&phi_hbya, &hbya), faces, relax, log);
            }
        }
        self.continuity_errors_dpm(mesh, dt, alpha_f, log);
        Ok(())
    }

    /// After the last non-orthogonal corrector: `phic = phiHbyA - pEqn.flux()/alphacf`, p relaxed,
    /// `Uc = HbyA + rAUc reconstruct((phicForces - pEqn.flux()/alphacf)/rAUcf)`.
    fn correct_dpm(
        &mut self,
        mesh: &FvMesh,
        (fi, fb): (Vec<f64>, Vec<Vec<f64>>),
        (phi_hbya, hbya): (&SurfaceField, &VolField<V3>),
        faces: &Faces,
        relax: Option<(f64, &VolField<f64>)>,
        log: &mut dyn FnMut(&str),
    ) {
        let (alpha_f, r_au_f, forces) = (&faces.alpha_f, &faces.r_au_f, &faces.forces);
        let mut ri = vec![0.0; mesh.n_internal];
        for f in 0..mesh.n_internal {
            let fl = fi[f] / alpha_f.internal[f];
            self.phi.internal[f] = phi_hbya.internal[f] - fl;
            ri[f] = (forces.internal[f] - fl) / r_au_f.internal[f];
        }
        let mut rb: Vec<Vec<f64>> = Vec::with_capacity(mesh.patches.len());
        for pi in 0..mesh.patches.len() {
            let mut v = Vec::with_capacity(mesh.patches[pi].size);
            for i in 0..mesh.patches[pi].size {
                let fl = fb[pi][i] / alpha_f.patches[pi][i];
                self.phi.patches[pi][i] = phi_hbya.patches[pi][i] - fl;
                v.push((forces.patches[pi][i] - fl) / r_au_f.patches[pi][i]);
            }
            rb.push(v);
        }
        if let Some((alpha, prev)) = relax {
            relax_field(&mut self.p, prev, alpha);
        }
        let rec = fvc::reconstruct(mesh, &ri, &rb);
        for c in 0..mesh.n_cells {
            self.u.internal[c] = hbya.internal[c] + rec[c] * faces.r_au[c];
        }
        self.u.update_fluxes(mesh, &self.phi);
        self.u.correct_boundary_conditions(mesh);
        self.correct_options(mesh, log);
    }

    /// DPMFoam's continuity errors: `fvc::ddt(alphac) + fvc::div(alphacf phic)`.
    fn continuity_errors_dpm(
        &mut self,
        mesh: &FvMesh,
        dt: f64,
        alpha_f: &SurfaceField,
        log: &mut dyn FnMut(&str),
    ) {
        let ap = times_faces(&self.phi, alpha_f);
        fvc::div(mesh, &ap, &mut self.div_buf);
        let dadt = self.ddt_alpha_call(mesh, dt);
        for c in 0..mesh.n_cells {
            self.div_buf[c] += dadt[c];
        }
        self.log_continuity(mesh, dt, log);
    }
}

/// The face fields one DPMFoam outer iteration's correctors share.
struct Faces {
    /// alpha_c on the faces.
    alpha_f: SurfaceField,
    /// `1/A` of the momentum matrix per cell, and on the faces (`Dp`).
    r_au: Vec<f64>,
    r_au_f: SurfaceField,
    /// The face forces' flux (`phicForces`).
    forces: SurfaceField,
}

/// `phi` times the face values `a` (a copy named as `phi`).
pub(super) fn times_faces(phi: &SurfaceField, a: &SurfaceField) -> SurfaceField {
    let mut ap = phi.clone();
    for (x, a) in ap.internal.iter_mut().zip(&a.internal) {
        *x *= a;
    }
    for (pv, pa) in ap.patches.iter_mut().zip(&a.patches) {
        for (x, a) in pv.iter_mut().zip(pa) {
            *x *= a;
        }
    }
    ap
}

//! The momentum equation: icoFoam's/pimpleFoam's matrix and DPMFoam's alpha_c-weighted one, the
//! predictor solved on the matrix itself, and the fvOptions' velocity corrections.

use super::pressure::cached_solver;
use super::{Flow, Form, V3, log_perfs, turbulence};
use crate::case::schemes::DdtScheme;
use crate::field::{FvMesh, SurfaceField};
use crate::foam::FoamResult;
use crate::fv::{FvMatrix, ddt, fvc, fvm};

impl Flow {
    /// icoFoam's, pisoFoam's and pimpleFoam's momentum matrix: ddt(U) + div(phi, U) - laplacian(nu,
    /// U) (icoFoam) or divDevReff with the turbulence model's nuEff, the fvOptions and the explicit
    /// source.
    pub(super) fn momentum_matrix(&self, mesh: &FvMesh, dt: f64) -> FoamResult<FvMatrix<V3>> {
        let mut m = match self.schemes.ddt_u {
            DdtScheme::Euler => fvm::ddt_euler(mesh, &self.u_old.internal, dt),
            DdtScheme::Backward => ddt::fvm_backward(
                mesh,
                &self.u_old.internal,
                &self.u_old_old.internal,
                self.backward_coeffs(dt),
            ),
            DdtScheme::CrankNicolson(_) => match &self.cn {
                Some(cn) => ddt::fvm_crank_nicolson(
                    mesh,
                    &self.u_old.internal,
                    &cn.ddt0_u.field.internal,
                    cn.ddt0_u.k,
                ),
                None => fvm::ddt_euler(mesh, &self.u_old.internal, dt),
            },
        };
        let c = fvm::div_with(
            mesh,
            &self.phi,
            &self.u,
            self.schemes.div_u,
            self.schemes.div_grad,
        )?;
        m.add_scaled(&c, 1.0);
        // icoFoam: laplacian(nu, U); pimpleFoam and pisoFoam: divDevReff with the turbulence
        // model's nuEff.
        let dev_reff = self.form == Form::Pimple || self.turbulence.is_modelled();
        let nu_eff = if dev_reff {
            self.turbulence.nu_eff(self.nu)
        } else {
            turbulence::NuEff::Uniform(self.nu)
        };
        let l = match &nu_eff {
            turbulence::NuEff::Uniform(nu) => {
                fvm::laplacian(mesh, fvm::Gamma::Uniform(*nu), &self.u, self.schemes.lap_u)?
            }
            turbulence::NuEff::Field(f) => {
                let gf = fvc::interpolate_scalar(mesh, f, "nuEff");
                fvm::laplacian(mesh, fvm::Gamma::Faces(&gf), &self.u, self.schemes.lap_u)?
            }
        };
        m.add_scaled(&l, -1.0);
        if dev_reff {
            // divDevReff: the explicit part -div(nuEff dev2(T(grad U))) moves to the source as
            // +V div(...).
            let (g, gb) = crate::fv::grad::vector(mesh, &self.u, self.schemes.grad_u)?;
            let t: Vec<_> = g
                .iter()
                .enumerate()
                .map(|(c, x)| fvc::dev2(&x.transpose()) * nu_eff.cell(c))
                .collect();
            let tb: Vec<Vec<_>> = gb
                .iter()
                .enumerate()
                .map(|(pi, p)| {
                    p.iter()
                        .enumerate()
                        .map(|(i, x)| fvc::dev2(&x.transpose()) * nu_eff.patch(pi, i))
                        .collect()
                })
                .collect();
            let d = fvc::div_tensor(mesh, &t, &tb);
            m.add_explicit_rhs(mesh, &d);
        }
        self.add_sources(mesh, &mut m);
        Ok(m)
    }

    /// The momentum sources of both forms: the fvOptions (`UEqn == fvOptions(U)`), the
    /// meanVelocityForce (in the DPMFoam form, which v1912's DPMFoam has no fvOptions for, a
    /// uniform force per unit volume of the mixture, as the pressure gradient acts in UcEqn:
    /// coarsefoam's extension, DESIGN.md) and the explicit per-cell source.
    fn add_sources(&self, mesh: &FvMesh, m: &mut FvMatrix<V3>) {
        self.options
            .subtract_from(mesh, &self.u.name, self.time, &self.u.internal, m);
        self.options.add_mean_velocity_force(mesh, &self.u.name, m);
        if let Some(s) = &self.momentum_source {
            m.add_explicit_rhs(mesh, s);
        }
    }

    /// DPMFoam's momentum matrix: ddt(alpha, U) + div(alphaPhi, U) - Sp(ddt(alpha) + div(alphaPhi))
    /// + divDevRhoReff with alpha inside (laminar Stokes).
    pub(super) fn momentum_matrix_dpm(
        &self,
        mesh: &FvMesh,
        dt: f64,
        alpha_f: &SurfaceField,
        alpha_phi: &SurfaceField,
        dadt: &[f64],
    ) -> FoamResult<FvMatrix<V3>> {
        let r = 1.0 / dt;
        let mut m = FvMatrix::new(mesh);
        match self.schemes.ddt_u {
            DdtScheme::Euler => {
                for c in 0..mesh.n_cells {
                    m.diag[c] = r * self.alpha.internal[c] * mesh.v[c];
                    m.source[c] = self.u_old.internal[c] * (r * self.alpha_old[c] * mesh.v[c]);
                }
            }
            DdtScheme::Backward => {
                // ddt(alpha, U) on three levels: c alpha U - c0 alpha0 U0 + c00 alpha00 U00.
                let k = self.backward_coeffs(dt);
                for c in 0..mesh.n_cells {
                    m.diag[c] = (k.c * k.r_dt) * self.alpha.internal[c] * mesh.v[c];
                    m.source[c] = (self.u_old.internal[c] * (k.c0 * self.alpha_old[c])
                        - self.u_old_old.internal[c] * (k.c00 * self.alpha_old_old[c]))
                        * (k.r_dt * mesh.v[c]);
                }
            }
            DdtScheme::CrankNicolson(_) => {
                // ddt(alpha, U): diagonal k/dt alpha V, source (k/dt alpha0 U0 + psi ddt0) V.
                if let Some(cn) = &self.cn {
                    let k = cn.ddt0_u.k;
                    for c in 0..mesh.n_cells {
                        m.diag[c] = (k.r_dt * self.alpha.internal[c]) * mesh.v[c];
                        m.source[c] = (self.u_old.internal[c] * (k.r_dt * self.alpha_old[c])
                            + k.off_centre(cn.ddt0_u.field.internal[c]))
                            * mesh.v[c];
                    }
                }
            }
        }
        m.add_scaled(
            &fvm::div_with(
                mesh,
                alpha_phi,
                &self.u,
                self.schemes.div_u,
                self.schemes.div_grad,
            )?,
            1.0,
        );
        let mut div_ap = Vec::new();
        fvc::div(mesh, alpha_phi, &mut div_ap);
        for c in 0..mesh.n_cells {
            m.diag[c] -= mesh.v[c] * (dadt[c] + div_ap[c]);
        }
        // divDevRhoReff with alpha inside: laplacian(alpha nuEff, U) and
        // div(alpha nuEff dev2(T(grad U))), nuEff from the turbulence model.
        let nu_eff = self.turbulence.nu_eff(self.nu);
        let gamma = match &nu_eff {
            // A uniform nuEff scales alpha's face values (the same numbers as interpolating
            // alpha nuEff up to rounding; kept in this order since the parity tests were made).
            turbulence::NuEff::Uniform(nu) => {
                let mut gamma = alpha_f.clone();
                gamma.internal.iter_mut().for_each(|x| *x *= nu);
                gamma.patches.iter_mut().flatten().for_each(|x| *x *= nu);
                gamma
            }
            turbulence::NuEff::Field(f) => {
                let mut an = f.clone();
                for (x, a) in an.internal.iter_mut().zip(&self.alpha.internal) {
                    *x *= a;
                }
                for (p, ap) in an.patches.iter_mut().zip(&self.alpha.patches) {
                    for (x, a) in p.value.iter_mut().zip(&ap.value) {
                        *x *= a;
                    }
                }
                fvc::interpolate_scalar(mesh, &an, "alphaNuEff")
            }
        };
        let l = fvm::laplacian(mesh, fvm::Gamma::Faces(&gamma), &self.u, self.schemes.lap_u)?;
        m.add_scaled(&l, -1.0);
        let (g, gb) = crate::fv::grad::vector(mesh, &self.u, self.schemes.grad_u)?;
        let t: Vec<_> = g
            .iter()
            .zip(&self.alpha.internal)
            .enumerate()
            .map(|(c, (x, a))| fvc::dev2(&x.transpose()) * (a * nu_eff.cell(c)))
            .collect();
        let tb: Vec<Vec<_>> = gb
            .iter()
            .zip(&self.alpha.patches)
            .enumerate()
            .map(|(pi, (p, ap))| {
                p.iter()
                    .zip(&ap.value)
                    .enumerate()
                    .map(|(i, (x, a))| fvc::dev2(&x.transpose()) * (a * nu_eff.patch(pi, i)))
                    .collect()
            })
            .collect();
        m.add_explicit_rhs(mesh, &fvc::div_tensor(mesh, &t, &tb));
        // `UcEqn == (1/rhoc) cloudSU`: only the implicit drag diagonal is left in cloudSU.
        if let Some(cs) = &self.cloud_source {
            for (d, c) in m.diag.iter_mut().zip(&cs.diag) {
                *d -= c;
            }
            // The default mode keeps the diagonal's explicit partner here (flow/coupling.rs).
            if self.carry.enabled {
                for (s, p) in m.source.iter_mut().zip(&self.carry.pair) {
                    *s += p;
                }
            }
        }
        // Sources beside the cloud's: the case's fvOptions (v1912's DPMFoam has none; coarsefoam
        // applies them as pimpleFoam does) and the explicit per-cell source.
        self.add_sources(mesh, &mut m);
        Ok(m)
    }

    /// The momentum predictor: `solve(UEqn == rhs)` on `u_eqn` itself, its source restored
    /// afterwards (exactly: the saved values come back), so no copy of the whole matrix is made;
    /// `final_controls` takes the `<U>Final` solver controls.
    pub(super) fn solve_predictor(
        &mut self,
        mesh: &FvMesh,
        u_eqn: &mut FvMatrix<V3>,
        rhs: &[V3],
        final_controls: bool,
        log: &mut dyn FnMut(&str),
    ) -> FoamResult<()> {
        self.source_buf.clone_from(&u_eqn.source);
        u_eqn.add_explicit_rhs(mesh, rhs);
        let name = if final_controls {
            format!("{}Final", self.u.name)
        } else {
            self.u.name.clone()
        };
        let ctl = cached_solver(&mut self.solver_cache, &self.solution, &name)?;
        let perfs = u_eqn.solve(mesh, &mut self.u, ctl);
        std::mem::swap(&mut u_eqn.source, &mut self.source_buf);
        log_perfs(&perfs?, log);
        self.correct_options(mesh, log);
        Ok(())
    }

    /// `fvOptions.correct(U)`: the mean-velocity forces adjust U after each velocity update.
    pub(super) fn correct_options(&mut self, mesh: &FvMesh, log: &mut dyn FnMut(&str)) {
        if self.options.mean_velocity.is_empty() {
            return;
        }
        for l in self
            .options
            .correct(mesh, &self.u.name, &mut self.u.internal)
        {
            log(&l);
        }
        self.u.correct_boundary_conditions(mesh);
    }
}

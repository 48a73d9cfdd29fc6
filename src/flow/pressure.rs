//! The pressure equation of icoFoam, pisoFoam and pimpleFoam (PISO/PIMPLE outer iterations and
//! correctors) and what both forms' correctors share: HbyA, `1/A` on the faces, p's relaxation,
//! the cached solver controls, `constrainPressure`, `adjustPhi` and the continuity errors.

use super::{Algorithm, Flow, V3, g6, log_perfs};
use crate::case::solution::FvSolution;
use crate::constants::{SMALL, VSMALL};
use crate::field::{Bc, FvMesh, SurfaceField, VolField};
use crate::foam::{FoamError, FoamResult};
use crate::fv::{FvMatrix, fvc, fvm};

impl Flow {
    /// One PISO/PIMPLE outer iteration of icoFoam, pisoFoam and pimpleFoam: the momentum matrix
    /// (relaxed under PIMPLE), the predictor, then the pressure correctors.
    pub(super) fn outer_iteration(
        &mut self,
        mesh: &FvMesh,
        dt: f64,
        final_outer: bool,
        log: &mut dyn FnMut(&str),
    ) -> FoamResult<()> {
        let pimple = self.controls.algorithm == Algorithm::Pimple;
        self.u.update_fluxes(mesh, &self.phi);
        self.crank_nicolson_ddt0();
        let mut u_eqn = self.momentum_matrix(mesh, dt)?;
        if pimple && let Some(alpha) = self.solution.equation_relaxation(&self.u.name, final_outer)
        {
            u_eqn.relax(mesh, &self.u.internal, alpha);
        }
        // The pressure of the previous outer iteration, for p's field relaxation.
        let p_relax = if pimple {
            self.solution.field_relaxation(&self.p.name, final_outer)
        } else {
            None
        };
        let p_prev = p_relax.map(|_| self.p.clone());
        self.options.constrain(mesh, &self.u.name, &u_eqn);
        if self.controls.momentum_predictor {
            let gp = crate::fv::grad::scalar(mesh, &self.p, self.schemes.grad_p)?;
            let neg: Vec<V3> = gp.iter().map(|g| -g).collect();
            self.solve_predictor(mesh, &mut u_eqn, &neg, pimple && final_outer, log)?;
        }
        let relax = p_relax.zip(p_prev.as_ref());
        let n_corr = self.controls.n_corr;
        for corr in 1..=n_corr {
            self.pressure_corrector(mesh, dt, &u_eqn, corr == n_corr && final_outer, relax, log)?;
        }
        Ok(())
    }

    /// One pressure corrector: HbyA and its flux with ESI's ddtCorr, the pressure equation with its
    /// non-orthogonal correctors (the last of the final corrector with the `pFinal` controls), the
    /// flux and velocity corrected, p relaxed towards `relax`'s previous value.
    fn pressure_corrector(
        &mut self,
        mesh: &FvMesh,
        dt: f64,
        u_eqn: &FvMatrix<V3>,
        final_corr: bool,
        relax: Option<(f64, &VolField<f64>)>,
        log: &mut dyn FnMut(&str),
    ) -> FoamResult<()> {
        let n_non_orth = self.controls.n_non_orth;
        // rAU = 1/A; HbyA = rAU H, with U's values on patches that fix them.
        let a = u_eqn.a(mesh);
        let r_au: Vec<f64> = a.iter().map(|a| 1.0 / a).collect();
        let hbya = hbya(mesh, u_eqn, &self.u, &r_au);
        let r_au_f = face_values(mesh, &r_au, "rAUf", self.p.dims.clone());
        let mut phi_hbya = fvc::flux(mesh, &hbya, "phiHbyA");
        self.crank_nicolson_ddt_corr0();
        let ddt_corr = self.ddt_corr(mesh, dt);
        for f in 0..mesh.n_internal {
            phi_hbya.internal[f] += r_au_f.internal[f] * ddt_corr.internal[f];
        }
        for pi in 0..mesh.patches.len() {
            for i in 0..mesh.patches[pi].size {
                phi_hbya.patches[pi][i] += r_au_f.patches[pi][i] * ddt_corr.patches[pi][i];
            }
        }
        if self.p_ref.is_some() {
            adjust_phi(&mut phi_hbya, &self.u)?;
        }
        constrain_pressure(mesh, &mut self.p, &self.u, &phi_hbya, &r_au_f);
        self.p.update_fluxes(mesh, &self.phi);
        self.p.update_total_pressure(&self.phi, &self.u);
        for non_orth in 0..=n_non_orth {
            let mut p_eqn = fvm::laplacian(
                mesh,
                fvm::Gamma::Faces(&r_au_f),
                &self.p,
                self.schemes.lap_p,
            )?;
            fvc::div(mesh, &phi_hbya, &mut self.div_buf);
            let d = std::mem::take(&mut self.div_buf);
            p_eqn.add_explicit_rhs(mesh, &d);
            self.div_buf = d;
            self.solve_pressure(mesh, &mut p_eqn, final_corr && non_orth == n_non_orth, log)?;
            if non_orth == n_non_orth {
                let (fi, fb) = p_eqn.flux(mesh, &self.p);
                for (f, x) in self.phi.internal.iter_mut().enumerate() {
                    *x = phi_hbya.internal[f] - fi[f];
                }
                for (pi, pv) in self.phi.patches.iter_mut().enumerate() {
                    for (i, x) in pv.iter_mut().enumerate() {
                        *x = phi_hbya.patches[pi][i] - fb[pi][i];
                    }
                }
            }
        }
        self.continuity_errors(mesh, dt, log);
        if let Some((alpha, prev)) = relax {
            relax_field(&mut self.p, prev, alpha);
        }
        let gp = crate::fv::grad::scalar(mesh, &self.p, self.schemes.grad_p)?;
        for c in 0..mesh.n_cells {
            self.u.internal[c] = hbya.internal[c] - gp[c] * r_au[c];
        }
        self.u.update_fluxes(mesh, &self.phi);
        self.u.correct_boundary_conditions(mesh);
        self.correct_options(mesh, log);
        Ok(())
    }

    pub(super) fn continuity_errors(&mut self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) {
        fvc::div(mesh, &self.phi, &mut self.div_buf);
        self.log_continuity(mesh, dt, log);
    }

    /// Solves a pressure equation (with the reference, if p needs one), the `pFinal` controls for
    /// the final one.
    pub(super) fn solve_pressure(
        &mut self,
        mesh: &FvMesh,
        p_eqn: &mut FvMatrix<f64>,
        final_inner: bool,
        log: &mut dyn FnMut(&str),
    ) -> FoamResult<()> {
        if let Some((cell, value)) = self.p_ref {
            p_eqn.set_reference(cell, value);
        }
        let name = if final_inner { "pFinal" } else { "p" };
        let ctl = cached_solver(&mut self.solver_cache, &self.solution, name)?;
        let perfs = p_eqn.solve(mesh, &mut self.p, ctl)?;
        log_perfs(&perfs, log);
        Ok(())
    }

    /// Prints the continuity-error line of the cell field in `div_buf` (1/s).
    pub(super) fn log_continuity(&mut self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) {
        let vol: f64 = mesh.v.iter().sum();
        let local: f64 = self
            .div_buf
            .iter()
            .zip(&mesh.v)
            .map(|(c, v)| c.abs() * v)
            .sum::<f64>()
            / vol
            * dt;
        let global: f64 = self
            .div_buf
            .iter()
            .zip(&mesh.v)
            .map(|(c, v)| c * v)
            .sum::<f64>()
            / vol
            * dt;
        self.cumulative_cont_err += global;
        log(&format!(
            "time step continuity errors : sum local = {}, global = {}, cumulative = {}",
            g6(local),
            g6(global),
            g6(self.cumulative_cont_err)
        ));
    }
}

/// `HbyA = rAU H`, with U's values on the patches that fix them ([`constrain_hbya`]).
pub(super) fn hbya(
    mesh: &FvMesh,
    u_eqn: &FvMatrix<V3>,
    u: &VolField<V3>,
    r_au: &[f64],
) -> VolField<V3> {
    let h = u_eqn.h(mesh, &u.internal);
    let mut hbya = u.clone();
    hbya.name = "HbyA".into();
    for (x, (h, r)) in hbya.internal.iter_mut().zip(h.iter().zip(r_au)) {
        *x = h * *r;
    }
    constrain_hbya(mesh, u, &mut hbya);
    hbya
}

/// HbyA's patch values, as OpenFOAM's `rAU*UEqn.H()` then `constrainHbyA` make them: U's own
/// values where U is not assignable (fixed values, slip), elsewhere the cell value, through the
/// patch's constraint on symmetry patches. `H()` evaluates its constraint patches, so on a
/// symmetry patch HbyA has no normal component and `flux(HbyA)` is zero there; taking the cell
/// value instead lets flow leave through symmetry planes (injectionChannel's frontAndBack: by
/// t = 0.02 more air left through them than through the outlet, and the run diverged).
fn constrain_hbya(mesh: &FvMesh, u: &VolField<V3>, hbya: &mut VolField<V3>) {
    for (pi, p) in mesh.patches.iter().enumerate() {
        let bc = &u.patches[pi].bc;
        if !bc.assignable() {
            continue;
        }
        if matches!(bc, Bc::Symmetry | Bc::SymmetryPlane) {
            hbya.patches[pi].evaluate(p, &hbya.internal);
        } else {
            for (i, c) in p.face_cells.iter().enumerate() {
                hbya.patches[pi].value[i] = hbya.internal[*c as usize];
            }
        }
    }
}

/// `1/A` on the faces (linear inside, across cyclic pairs both cells, elsewhere the cell value).
pub(super) fn face_values(
    mesh: &FvMesh,
    r_au: &[f64],
    name: &str,
    dims: crate::foam::Dims,
) -> SurfaceField {
    let mut r_au_f = SurfaceField::zeros(mesh, name, dims, false);
    for f in 0..mesh.n_internal {
        let w = mesh.weights[f];
        r_au_f.internal[f] =
            w * r_au[mesh.owner[f] as usize] + (1.0 - w) * r_au[mesh.neighbour[f] as usize];
    }
    for (pi, p) in mesh.patches.iter().enumerate() {
        // Cyclic faces interpolate the cells on both sides.
        if let Some(v) = fvc::coupled_face_values(p, r_au) {
            r_au_f.patches[pi] = v;
            continue;
        }
        for (i, c) in p.face_cells.iter().enumerate() {
            r_au_f.patches[pi][i] = r_au[*c as usize];
        }
    }
    r_au_f
}

/// p's field relaxation: `p = prev + alpha (p - prev)`, on the patches too (OpenFOAM's
/// `operator==`).
pub(super) fn relax_field(p: &mut VolField<f64>, prev: &VolField<f64>, alpha: f64) {
    for (x, o) in p.internal.iter_mut().zip(&prev.internal) {
        *x = o + alpha * (*x - o);
    }
    for (pf, po) in p.patches.iter_mut().zip(&prev.patches) {
        for (x, o) in pf.value.iter_mut().zip(&po.value) {
            *x = o + alpha * (*x - o);
        }
    }
}

/// The controls of fvSolution's `solvers` entry for `name`, read on first use and kept in `cache`.
pub(super) fn cached_solver<'a>(
    cache: &'a mut Vec<(String, crate::linalg::SolverControls)>,
    solution: &FvSolution,
    name: &str,
) -> FoamResult<&'a crate::linalg::SolverControls> {
    let i = match cache.iter().position(|(n, _)| n == name) {
        Some(i) => i,
        None => {
            cache.push((name.to_string(), solution.solver(name)?));
            cache.len() - 1
        }
    };
    Ok(&cache[i].1)
}

/// OpenFOAM's `constrainPressure`: on `fixedFluxPressure` patches, the normal gradient of p that
/// makes the flux equal to the one of the velocity condition,
/// `(phiHbyA_b - S_f·U_b) / (|S_f| rAUf_b)`.
pub(super) fn constrain_pressure(
    mesh: &FvMesh,
    p: &mut VolField<f64>,
    u: &VolField<V3>,
    phi_hbya: &SurfaceField,
    r_au_f: &SurfaceField,
) {
    for (pi, pa) in mesh.patches.iter().enumerate() {
        if let Bc::FixedFluxPressure(g) = &mut p.patches[pi].bc {
            for i in 0..pa.size {
                let f = pa.start + i;
                g[i] = (phi_hbya.patches[pi][i] - mesh.sf[f].dot(&u.patches[pi].value[i]))
                    / (mesh.mag_sf[f] * r_au_f.patches[pi][i]);
            }
        }
    }
}

/// OpenFOAM's `adjustPhi`: with no fixed-pressure patch, scales the outflow through the patches
/// where U is not fixed so that it balances the rest; an error if nothing can be scaled and the
/// fluxes do not balance.
pub(super) fn adjust_phi(phi: &mut SurfaceField, u: &VolField<V3>) -> FoamResult<()> {
    let (mut mass_in, mut fixed_out, mut adjustable_out) = (0.0, 0.0, 0.0);
    // Coupled (cyclic) faces carry flux between cells of the domain: never counted nor scaled.
    let open = |up: &crate::field::PatchField<V3>| up.bc != crate::field::Bc::Cyclic;
    for (pv, up) in phi
        .patches
        .iter()
        .zip(&u.patches)
        .filter(|(_, up)| open(up))
    {
        // inletOutlet fixes its value but its outflow may be scaled (OpenFOAM's rule).
        let fixed = up.bc.fixes_value() && !matches!(up.bc, Bc::InletOutlet { .. });
        for &x in pv {
            if x < 0.0 {
                mass_in -= x;
            } else if fixed {
                fixed_out += x;
            } else {
                adjustable_out += x;
            }
        }
    }
    let total = VSMALL + phi.internal.iter().map(|x| x.abs()).sum::<f64>();
    let mut factor = 1.0;
    if adjustable_out > VSMALL && adjustable_out / total > SMALL {
        factor = (mass_in - fixed_out) / adjustable_out;
    } else if (fixed_out - mass_in).abs() / total > 1e-8 {
        return Err(FoamError::msg(format!(
            "continuity error cannot be removed by adjusting the outflow: total flux {}, \
             specified mass inflow {}, specified mass outflow {}, adjustable mass outflow {}",
            g6(total),
            g6(mass_in),
            g6(fixed_out),
            g6(adjustable_out)
        )));
    }
    for (pv, up) in phi.patches.iter_mut().zip(&u.patches) {
        if open(up) && (!up.bc.fixes_value() || matches!(up.bc, Bc::InletOutlet { .. })) {
            for x in pv.iter_mut().filter(|x| **x > 0.0) {
                *x *= factor;
            }
        }
    }
    Ok(())
}

//! The carrier phase: incompressible PISO (icoFoam) and PIMPLE (pimpleFoam; DPMFoam's form with
//! alpha_c = 1 while no cloud acts on it), step for step as OpenFOAM v1912 does them, with its log.

// Face and cell loops index several parallel arrays (owner, neighbour, weights, coefficients) by
// the same face or cell number; explicit indices keep them in step and readable.
#![allow(clippy::needless_range_loop)]

pub mod settings;

use std::path::Path;

use nalgebra::Vector3;

use crate::case::schemes::{FvSchemes, Interp, LaplacianScheme};
use crate::case::solution::FvSolution;
use crate::case::{Control, TimeDir};
use crate::field::{FvMesh, SurfaceField, VolField};
use crate::foam::write::{WriteOptions, fmt_scalar};
use crate::foam::{FoamError, FoamResult};
use crate::fv::{FvMatrix, fvc, fvm};
use crate::linalg::SolverPerformance;
use crate::scene::Carrier;
pub use settings::{Algorithm, Controls};

type V3 = Vector3<f64>;

/// Which OpenFOAM solver's equations the case is written for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// icoFoam: PISO, `nu` only, laplacian(nu,U).
    Ico,
    /// pimpleFoam (laminar) or DPMFoam with alpha_c = 1: PIMPLE, divDevReff.
    Pimple,
}

/// The schemes the solver uses, resolved once at start-up.
#[derive(Clone, Debug)]
struct Schemes {
    div_u: Interp,
    lap_u: LaplacianScheme,
    lap_p: LaplacianScheme,
}

/// The carrier-phase state and its settings.
pub struct Flow {
    /// Which solver's equations.
    pub form: Form,
    /// Velocity (m/s).
    pub u: VolField<V3>,
    /// Kinematic pressure (m^2/s^2).
    pub p: VolField<f64>,
    /// Volumetric face flux (m^3/s).
    pub phi: SurfaceField,
    u_old: VolField<V3>,
    phi_old: SurfaceField,
    /// Kinematic viscosity (m^2/s).
    pub nu: f64,
    solution: FvSolution,
    controls: Controls,
    schemes: Schemes,
    p_ref: Option<(usize, f64)>,
    /// Sum of the global continuity errors so far.
    pub cumulative_cont_err: f64,
    div_buf: Vec<f64>,
    /// The case's fvOptions (sources in the momentum equation, `UEqn == fvOptions(U)`).
    pub options: crate::fv::options::FvOptions,
    /// An explicit momentum source per cell (m/s^2), added to the right-hand side of the momentum
    /// equation beside the fvOptions (for manufactured solutions and coupling code).
    pub momentum_source: Option<crate::fv::options::CellSource>,
    /// The time of the current fields (s); `step` advances it.
    pub time: f64,
}

fn g6(x: f64) -> String {
    let mut s = String::new();
    fmt_scalar(x, 6, &mut s);
    s
}

fn log_perfs(perfs: &[SolverPerformance], log: &mut dyn FnMut(&str)) {
    for p in perfs {
        log(&p.to_string());
    }
}

impl Flow {
    /// Reads the carrier fields of time directory `start_dir` and the case's settings.
    pub fn read(
        case: &Path,
        start_dir: &Path,
        mesh: &FvMesh,
        carrier: &Carrier,
    ) -> FoamResult<Flow> {
        let solution = FvSolution::read(case)?;
        let controls = Controls::read(&solution)?;
        let form = match controls.algorithm {
            Algorithm::Piso => Form::Ico,
            Algorithm::Pimple => Form::Pimple,
        };
        let u_name = carrier.field("U");
        let phi_name = carrier.field("phi");
        let u = VolField::<V3>::read(&start_dir.join(&u_name), mesh)?;
        let p = VolField::<f64>::read(&start_dir.join("p"), mesh)?;
        let phi_path = start_dir.join(&phi_name);
        let phi = if phi_path.exists() || phi_path.with_extension("gz").exists() {
            SurfaceField::read(&phi_path, mesh)?
        } else {
            fvc::flux(mesh, &u, &phi_name)
        };
        let fs = FvSchemes::read(case)?;
        fs.ddt(&format!("ddt({u_name})"))?;
        fs.grad("grad(p)")?;
        if form == Form::Pimple {
            fs.grad(&format!("grad({u_name})"))?;
            fs.div(&format!("div((nuEff*dev2(T(grad({u_name})))))"))?;
        }
        let phi_u = format!("div({phi_name},{u_name})");
        let lap_u = match form {
            Form::Ico => fs.laplacian(&format!("laplacian(nu,{u_name})"))?,
            Form::Pimple => fs.laplacian(&format!("laplacian(nuEff,{u_name})"))?,
        };
        let schemes = Schemes {
            div_u: fs.div(&phi_u)?,
            lap_u,
            lap_p: fs.laplacian(&format!("laplacian((1|A({u_name})),p)"))?,
        };
        fs.interpolation(&format!("interpolate((1|A({u_name})))"))?;
        fs.interpolation("flux(HbyA)")?;
        let p_ref = if p.needs_reference() {
            let c = &controls;
            let (Some(cell), Some(value)) = (c.p_ref_cell, c.p_ref_value) else {
                return Err(FoamError::at(
                    &c.dict.pos,
                    "p has no fixed-value patch, so it needs a reference: give pRefCell and \
                     pRefValue in the PISO/PIMPLE dictionary of fvSolution",
                ));
            };
            if cell >= mesh.n_cells {
                return Err(FoamError::at(
                    &c.dict.pos,
                    format!(
                        "pRefCell {cell} is not a cell (the mesh has {})",
                        mesh.n_cells
                    ),
                ));
            }
            Some((cell, value))
        } else {
            None
        };
        Ok(Flow {
            form,
            u_old: u.clone(),
            phi_old: phi.clone(),
            u,
            p,
            phi,
            nu: carrier.nu,
            solution,
            controls,
            schemes,
            p_ref,
            cumulative_cont_err: 0.0,
            div_buf: Vec::new(),
            options: {
                let mut o = crate::fv::options::FvOptions::read(case)?;
                o.read_state(start_dir)?;
                o
            },
            momentum_source: None,
            time: 0.0,
        })
    }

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

    /// Advances one time step of length `dt`, logging as OpenFOAM does.
    pub fn step(&mut self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) -> FoamResult<()> {
        let (mean, max) = self.courant(mesh, dt);
        log(&format!(
            "Courant Number mean: {} max: {}",
            g6(mean),
            g6(max)
        ));
        if !max.is_finite() {
            return Err(FoamError::msg(
                "the Courant number is not finite: the solution diverged",
            ));
        }
        self.time += dt;
        // The new time level: the current fields become the old ones.
        self.u_old.internal.clone_from(&self.u.internal);
        for (o, n) in self.u_old.patches.iter_mut().zip(&self.u.patches) {
            o.value.clone_from(&n.value);
        }
        self.phi_old.internal.clone_from(&self.phi.internal);
        self.phi_old.patches.clone_from(&self.phi.patches);
        let n_outer = self.controls.n_outer;
        for outer in 1..=n_outer {
            let final_outer = outer == n_outer;
            if n_outer > 1 {
                log(&format!("PIMPLE: iteration {outer}"));
            }
            self.outer_iteration(mesh, dt, final_outer, log)?;
        }
        Ok(())
    }

    fn momentum_matrix(&self, mesh: &FvMesh, dt: f64) -> FoamResult<FvMatrix<V3>> {
        let mut m = fvm::ddt_euler(mesh, &self.u_old.internal, dt);
        let c = fvm::div(mesh, &self.phi, &self.u, self.schemes.div_u)?;
        m.add_scaled(&c, 1.0);
        let l = fvm::laplacian(
            mesh,
            fvm::Gamma::Uniform(self.nu),
            &self.u,
            self.schemes.lap_u,
        )?;
        m.add_scaled(&l, -1.0);
        if self.form == Form::Pimple {
            // Laminar (Stokes) divDevReff: the explicit part -div(nuEff dev2(T(grad U))) moves to
            // the source as +V div(...).
            let (g, gb) = fvc::grad_vector(mesh, &self.u);
            let t: Vec<_> = g
                .iter()
                .map(|x| fvc::dev2(&x.transpose()) * self.nu)
                .collect();
            let tb: Vec<Vec<_>> = gb
                .iter()
                .map(|p| {
                    p.iter()
                        .map(|x| fvc::dev2(&x.transpose()) * self.nu)
                        .collect()
                })
                .collect();
            let d = fvc::div_tensor(mesh, &t, &tb);
            m.add_explicit_rhs(mesh, &d);
        }
        self.options
            .subtract_from(mesh, &self.u.name, self.time, &self.u.internal, &mut m);
        self.options
            .add_mean_velocity_force(mesh, &self.u.name, &mut m);
        if let Some(s) = &self.momentum_source {
            m.add_explicit_rhs(mesh, s);
        }
        Ok(m)
    }

    fn outer_iteration(
        &mut self,
        mesh: &FvMesh,
        dt: f64,
        final_outer: bool,
        log: &mut dyn FnMut(&str),
    ) -> FoamResult<()> {
        let pimple = self.controls.algorithm == Algorithm::Pimple;
        let u_eqn = self.momentum_matrix(mesh, dt)?;
        self.options.constrain(mesh, &self.u.name, &u_eqn);
        if self.controls.momentum_predictor {
            let mut eq = u_eqn.clone();
            let gp = fvc::grad(mesh, &self.p);
            let neg: Vec<V3> = gp.iter().map(|g| -g).collect();
            eq.add_explicit_rhs(mesh, &neg);
            let name = if pimple && final_outer {
                format!("{}Final", self.u.name)
            } else {
                self.u.name.clone()
            };
            let ctl = self.solution.solver(&name)?;
            let perfs = eq.solve(mesh, &mut self.u, &ctl)?;
            log_perfs(&perfs, log);
            self.correct_options(mesh, log);
        }
        let n_corr = self.controls.n_corr;
        let n_non_orth = self.controls.n_non_orth;
        for corr in 1..=n_corr {
            // rAU = 1/A; HbyA = rAU H, with U's values on patches that fix them.
            let a = u_eqn.a(mesh);
            let r_au: Vec<f64> = a.iter().map(|a| 1.0 / a).collect();
            let h = u_eqn.h(mesh, &self.u.internal);
            let mut hbya = self.u.clone();
            hbya.name = "HbyA".into();
            for (x, (h, r)) in hbya.internal.iter_mut().zip(h.iter().zip(&r_au)) {
                *x = h * *r;
            }
            for (pi, p) in mesh.patches.iter().enumerate() {
                if self.u.patches[pi].bc.assignable() {
                    for (i, c) in p.face_cells.iter().enumerate() {
                        hbya.patches[pi].value[i] = hbya.internal[*c as usize];
                    }
                }
            }
            let mut r_au_f = SurfaceField::zeros(mesh, "rAUf", self.p.dims.clone(), false);
            for f in 0..mesh.n_internal {
                let w = mesh.weights[f];
                r_au_f.internal[f] =
                    w * r_au[mesh.owner[f] as usize] + (1.0 - w) * r_au[mesh.neighbour[f] as usize];
            }
            for (pi, p) in mesh.patches.iter().enumerate() {
                if let Some(v) = fvc::coupled_face_values(p, &r_au) {
                    r_au_f.patches[pi] = v;
                    continue;
                }
                for (i, c) in p.face_cells.iter().enumerate() {
                    r_au_f.patches[pi][i] = r_au[*c as usize];
                }
            }
            let mut phi_hbya = fvc::flux(mesh, &hbya, "phiHbyA");
            let ddt_corr = fvc::ddt_corr(mesh, &self.u_old, &self.phi_old, dt);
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
                if let Some((cell, value)) = self.p_ref {
                    p_eqn.set_reference(cell, value);
                }
                let final_inner = corr == n_corr && non_orth == n_non_orth && final_outer;
                let name = if final_inner { "pFinal" } else { "p" };
                let ctl = self.solution.solver(name)?;
                let perfs = p_eqn.solve(mesh, &mut self.p, &ctl)?;
                log_perfs(&perfs, log);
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
            let gp = fvc::grad(mesh, &self.p);
            for c in 0..mesh.n_cells {
                self.u.internal[c] = hbya.internal[c] - gp[c] * r_au[c];
            }
            self.u.correct_boundary_conditions(mesh);
            self.correct_options(mesh, log);
        }
        Ok(())
    }

    /// `fvOptions.correct(U)`: the mean-velocity forces adjust U after each velocity update.
    fn correct_options(&mut self, mesh: &FvMesh, log: &mut dyn FnMut(&str)) {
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

    fn continuity_errors(&mut self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) {
        fvc::div(mesh, &self.phi, &mut self.div_buf);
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

    /// Writes U, p and phi into a time directory being written.
    pub fn write(
        &self,
        mesh: &FvMesh,
        td: &TimeDir,
        name: &str,
        opts: &WriteOptions,
    ) -> FoamResult<()> {
        self.u.write(mesh, &td.path(&self.u.name)?, name, opts)?;
        self.p.write(mesh, &td.path(&self.p.name)?, name, opts)?;
        self.phi
            .write(mesh, &td.path(&self.phi.name)?, name, opts)?;
        self.options.write_state(td, name, opts)?;
        Ok(())
    }
}

/// OpenFOAM's `adjustPhi`: with no fixed-pressure patch, scales the outflow through the patches
/// where U is not fixed so that it balances the rest; an error if nothing can be scaled and the
/// fluxes do not balance.
fn adjust_phi(phi: &mut SurfaceField, u: &VolField<V3>) -> FoamResult<()> {
    let (mut mass_in, mut fixed_out, mut adjustable_out) = (0.0, 0.0, 0.0);
    // Coupled (cyclic) faces carry flux between cells of the domain: never counted nor scaled.
    let open = |up: &crate::field::PatchField<V3>| up.bc != crate::field::Bc::Cyclic;
    for (pv, up) in phi
        .patches
        .iter()
        .zip(&u.patches)
        .filter(|(_, up)| open(up))
    {
        let fixed = up.bc.fixes_value();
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
    let total = 1e-300 + phi.internal.iter().map(|x| x.abs()).sum::<f64>();
    let mut factor = 1.0;
    if adjustable_out > 1e-300 && adjustable_out / total > 1e-15 {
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
        if !up.bc.fixes_value() && open(up) {
            for x in pv.iter_mut().filter(|x| **x > 0.0) {
                *x *= factor;
            }
        }
    }
    Ok(())
}

/// Writes `uniform/time` into a time directory: (dir, name, time, index, deltaT).
pub type WriteTime = dyn Fn(&TimeDir, &str, f64, u64, f64) -> FoamResult<()>;

/// What a carrier run did.
#[derive(Clone, Debug, Default)]
pub struct FlowSummary {
    /// Time steps taken.
    pub steps: u64,
    /// Time directories written.
    pub written: Vec<std::path::PathBuf>,
}

/// Runs the carrier phase alone from the start time to the end time of `control`, writing U, p and
/// phi at the write times.
#[allow(clippy::too_many_arguments)]
pub fn run(
    case: &Path,
    control: &Control,
    mesh: &FvMesh,
    carrier: &Carrier,
    start: f64,
    start_name: &str,
    say: &mut dyn FnMut(&str),
    write_time: &WriteTime,
) -> FoamResult<FlowSummary> {
    use crate::case::{WriteControl, time_name};
    let mut flow = Flow::read(case, &case.join(start_name), mesh, carrier)?;
    flow.time = start;
    let wopts = control.write_options();
    let dt = control.delta_t;
    let mut t = start;
    let mut index: u64 = 0;
    let mut write_index: i64 = 0;
    let mut summary = FlowSummary::default();
    let mut written_names: Vec<String> = Vec::new();
    say("\nStarting time loop\n");
    while t < control.end_time - 0.5 * dt {
        t += dt;
        index += 1;
        let name = time_name(t, control.time_format, control.time_precision);
        say(&format!("Time = {name}\n"));
        flow.step(mesh, dt, say)?;
        let write_now = match control.write_control {
            WriteControl::TimeStep(n) => index.is_multiple_of(n),
            WriteControl::RunTime(w) | WriteControl::AdjustableRunTime(w) => {
                let wi = (((t - start) + 0.5 * dt) / w) as i64;
                if wi > write_index {
                    write_index = wi;
                    true
                } else {
                    false
                }
            }
        };
        let last = t >= control.end_time - 0.5 * dt;
        if write_now || last {
            let td = TimeDir::begin(case, &name)?;
            flow.write(mesh, &td, &name, &wopts)?;
            write_time(&td, &name, t, index, dt)?;
            summary.written.push(td.commit()?);
            written_names.push(name.clone());
            if control.purge_write > 0 && written_names.len() > control.purge_write {
                let old = written_names.remove(0);
                let _ = std::fs::remove_dir_all(case.join(old));
            }
        }
        say("");
    }
    summary.steps = index;
    say("End\n");
    Ok(summary)
}

//! v1912's incompressible `kEpsilon` (Launder and Spalding's standard model), as pimpleFoam and
//! pisoFoam correct it after the pressure correctors.
//!
//! | coefficient | default | in |
//! |---|---|---|
//! | `Cmu` | 0.09 | nut = Cmu k^2/epsilon |
//! | `C1` | 1.44 | epsilon production |
//! | `C2` | 1.92 | epsilon destruction |
//! | `C3` | 0 | epsilon's compression term |
//! | `sigmak` | 1.0 | k diffusivity nut/sigmak + nu |
//! | `sigmaEps` | 1.3 | epsilon diffusivity nut/sigmaEps + nu |
//!
//! Fields: `k` (m^2/s^2), `epsilon` (m^2/s^3), `nut` (m^2/s), all read from the start time.
//! One correction, in v1912's order: G = nut (grad U && dev(twoSymm(grad U))); the
//! epsilonWallFunction patches set the wall cells' epsilon and G; then
//!
//! ```text
//! ddt(eps) + div(phi, eps) - laplacian(nut/sigmaEps + nu, eps)
//!     == C1 (G/nut) Cmu k - SuSp((2/3 C1 - C3) div(phi), eps) - Sp(C2 eps/k, eps)
//! ```
//!
//! (v1912 writes the production as `C1 GbyNu Cmu k`, which is `C1 G eps/k` with nut = Cmu k^2/eps,
//! and takes the unmodified G/nut there), the wall cells fixed by `setValues`, solved and bounded;
//!
//! ```text
//! ddt(k) + div(phi, k) - laplacian(nut/sigmak + nu, k) == G - SuSp(2/3 div(phi), k) - Sp(eps/k, k)
//! ```
//!
//! solved and bounded; then nut = Cmu k^2/epsilon, with the wall functions on the walls.

use std::path::Path;

use nalgebra::Matrix3;

use super::settings::RasSettings;
use super::wall_functions::{self, EpsilonPatch, Role};
use super::{MeanFlow, bound::bound};
use crate::case::TimeDir;
use crate::case::schemes::{DdtScheme, FvSchemes, GradScheme, Interp, LaplacianScheme};
use crate::field::{Bc, FvMesh, VolField};
use crate::foam::write::WriteOptions;
use crate::foam::{FoamError, FoamResult};
use crate::fv::{FvMatrix, fvc, fvm};
use crate::linalg::SolverControls;

/// The schemes the model uses, resolved at start-up.
#[derive(Clone, Debug)]
struct Schemes {
    div_k: (Interp, GradScheme),
    div_eps: (Interp, GradScheme),
    lap_k: LaplacianScheme,
    lap_eps: LaplacianScheme,
    grad_u: GradScheme,
}

/// Which k-epsilon model.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Variant {
    /// v1912's `kEpsilon`.
    Standard,
    /// v1912's `realizableKE` (Shih et al.), with its `A0`.
    Realizable {
        /// `A0` (4.0).
        a0: f64,
    },
}

/// The kEpsilon (or realizableKE) model's state.
#[derive(Clone, Debug)]
pub struct KEpsilon {
    variant: Variant,
    cmu: f64,
    c1: f64,
    c2: f64,
    c3: f64,
    sigmak: f64,
    sigma_eps: f64,
    /// `turbulence on/off`.
    solve: bool,
    k_min: f64,
    epsilon_min: f64,
    /// Turbulent kinetic energy (m^2/s^2).
    pub k: VolField<f64>,
    /// Its dissipation rate (m^2/s^3).
    pub epsilon: VolField<f64>,
    /// Eddy viscosity (m^2/s).
    pub nut: VolField<f64>,
    k_roles: Vec<Option<Role>>,
    eps_roles: Vec<Option<Role>>,
    nut_roles: Vec<Option<Role>>,
    /// Near-wall distance per wall-patch face (m).
    y: Vec<Vec<f64>>,
    schemes: Schemes,
    solvers: Vec<(String, SolverControls)>,
    /// The start-up log lines.
    pub banner: Vec<String>,
}

/// Reads a field of `model` from `dir`, with the wall functions `accepted` for it.
pub(super) fn read_field(
    model: &str,
    dir: &Path,
    name: &str,
    what: &str,
    mesh: &FvMesh,
    accepted: &[&str],
) -> FoamResult<(VolField<f64>, Vec<Option<Role>>)> {
    let path = dir.join(name);
    if !path.exists() && !path.with_extension("gz").exists() {
        return Err(FoamError::file(
            &path,
            format!("{model} needs the field file '{name}' ({what}) in the start time directory"),
        ));
    }
    let (f, aliased) = VolField::read_aliased(&path, mesh, wall_functions::ALIASES)?;
    let roles = wall_functions::roles(mesh, name, &aliased, accepted)?;
    Ok((f, roles))
}

impl KEpsilon {
    /// Reads k, epsilon and nut from `start_dir` and the schemes (`phase`: the continuous
    /// phase's name in the phase-weighted form); bounds k and epsilon and, in the single-phase
    /// form, computes nut from them and the start velocity `u` (v1912's constructor and
    /// `validate`).
    #[allow(clippy::too_many_arguments)]
    pub fn read(
        case: &Path,
        start_dir: &Path,
        mesh: &FvMesh,
        s: RasSettings,
        fs: &FvSchemes,
        nu: f64,
        phase: Option<&str>,
        u: &VolField<nalgebra::Vector3<f64>>,
    ) -> FoamResult<KEpsilon> {
        // v1912 names a phase's fields and terms with its group (`k.air`, `alphaPhi.air`).
        let grp = |b: &str| match phase {
            Some(p) => format!("{b}.{p}"),
            None => b.to_string(),
        };
        let (kn, en, nn, un) = (grp("k"), grp("epsilon"), grp("nut"), grp("U"));
        let model = s.model.name();
        let (k, k_roles) = read_field(
            model,
            start_dir,
            &kn,
            "turbulent kinetic energy",
            mesh,
            &["kqRWallFunction", "turbulentIntensityKineticEnergyInlet"],
        )?;
        let (mut epsilon, eps_roles) = read_field(
            model,
            start_dir,
            &en,
            "its dissipation rate",
            mesh,
            &[
                "epsilonWallFunction",
                "turbulentMixingLengthDissipationRateInlet",
            ],
        )?;
        let (nut, nut_roles) = read_field(
            model,
            start_dir,
            &nn,
            "the eddy viscosity",
            mesh,
            &[
                "nutkWallFunction",
                "nutUWallFunction",
                "nutUSpaldingWallFunction",
            ],
        )?;
        for (pi, r) in eps_roles.iter().enumerate() {
            if matches!(r, Some(Role::Epsilon { .. } | Role::Omega { .. })) {
                // v1912: an epsilonWallFunction starts from its cells' values.
                if !matches!(nut_roles[pi], Some(Role::Nut(..))) {
                    return Err(FoamError::file(
                        &start_dir.join(&nn),
                        format!(
                            "patch '{}': epsilonWallFunction needs a nut wall function \
                             (nutkWallFunction, nutUWallFunction, nutUSpaldingWallFunction) on the same patch",
                            mesh.patches[pi].name
                        ),
                    ));
                }
                let p = &mesh.patches[pi];
                for (i, c) in p.face_cells.iter().enumerate() {
                    epsilon.patches[pi].value[i] = epsilon.internal[*c as usize];
                }
            }
        }
        let ddt_key = |f: &str| match phase {
            Some(p) => format!("ddt(alpha.{p},{f})"),
            None => format!("ddt({f})"),
        };
        for key in [ddt_key(&kn), ddt_key(&en)] {
            let key = key.as_str();
            let d = fs.ddt(key)?;
            if d != DdtScheme::Euler {
                let (_, pos) = fs.lookup("ddtSchemes", key)?;
                return Err(FoamError::at(
                    &pos,
                    format!("'{key}': {model} is solved with Euler only so far (accepted: Euler)"),
                ));
            }
        }
        let lap = |key: &str, field: &str| -> FoamResult<LaplacianScheme> {
            let mut l = fs.laplacian(key)?;
            l.grad = fs.grad(&format!("grad({field})"))?;
            Ok(l)
        };
        let div = |field: &str| -> FoamResult<(Interp, GradScheme)> {
            let key = match phase {
                Some(p) => format!("div(alphaPhi.{p},{field})"),
                None => format!("div(phi,{field})"),
            };
            let interp = fs.div(&key)?;
            // A scalar's limited schemes take the gradient of the field itself.
            let grad = match interp {
                Interp::LimitedLinear(_) | Interp::VanLeer => fs.grad(&format!("grad({field})"))?,
                _ => fs.div_grad(&key, field)?,
            };
            Ok((interp, grad))
        };
        let lap_key = |d: &str, f: &str| match phase {
            Some(p) => format!("laplacian((alpha.{p}*{d}),{f})"),
            None => format!("laplacian({d},{f})"),
        };
        let schemes = Schemes {
            div_k: div(&kn)?,
            div_eps: div(&en)?,
            lap_k: lap(&lap_key("DkEff", &kn), &kn)?,
            lap_eps: lap(&lap_key("DepsilonEff", &en), &en)?,
            grad_u: fs.grad(&format!("grad({un})"))?,
        };
        let poly = crate::mesh::read_polymesh(&case.join("constant/polyMesh"))?;
        let y = wall_functions::near_wall_distance(mesh, &poly);
        let variant = match s.model {
            super::settings::RasModel::RealizableKe => Variant::Realizable { a0: s.coeff("A0") },
            _ => Variant::Standard,
        };
        let mut m = KEpsilon {
            variant,
            // realizableKE has no Cmu of its own: its inlet conditions take v1912's 0.09.
            cmu: if variant == Variant::Standard {
                s.coeff("Cmu")
            } else {
                0.09
            },
            c1: s.coeff("C1"),
            c2: s.coeff("C2"),
            c3: s.coeff("C3"),
            sigmak: s.coeff("sigmak"),
            sigma_eps: s.coeff("sigmaEps"),
            solve: s.turbulence,
            k_min: s.k_min,
            epsilon_min: s.epsilon_min,
            k,
            epsilon,
            nut,
            k_roles,
            eps_roles,
            nut_roles,
            y,
            schemes,
            solvers: Vec::new(),
            banner: s.banner,
        };
        if let Some(l) = bound(mesh, &mut m.k, m.k_min) {
            m.banner.push(l);
        }
        if let Some(l) = bound(mesh, &mut m.epsilon, m.epsilon_min) {
            m.banner.push(l);
        }
        // pimpleFoam and pisoFoam call validate() (nut from k and epsilon) before the loop;
        // DPMFoam and MPPICFoam do not: their nut starts as the file gives it.
        if phase.is_none() {
            let grad = crate::fv::grad::vector(mesh, u, m.schemes.grad_u)?;
            m.correct_nut(mesh, nu, u, &grad);
        }
        Ok(m)
    }

    /// nut = Cmu k^2/epsilon (realizableKE: its rCmu from the velocity gradient `grad`, cells and
    /// patch faces) on cells and patches, the wall functions (velocity `u`) on their walls.
    #[allow(clippy::type_complexity)]
    fn correct_nut(
        &mut self,
        mesh: &FvMesh,
        nu: f64,
        u: &VolField<nalgebra::Vector3<f64>>,
        grad: &(Vec<Matrix3<f64>>, Vec<Vec<Matrix3<f64>>>),
    ) {
        let cmu = self.cmu;
        let variant = self.variant;
        let f = |a: Option<&Matrix3<f64>>, k: f64, e: f64| match (variant, a) {
            (Variant::Realizable { a0 }, Some(a)) => r_cmu(a, k, e, a0) * (k * k) / e,
            _ => cmu * (k * k) / e,
        };
        for (c, (n, (k, e))) in self
            .nut
            .internal
            .iter_mut()
            .zip(self.k.internal.iter().zip(&self.epsilon.internal))
            .enumerate()
        {
            *n = f(grad.0.get(c), *k, *e);
        }
        for pi in 0..mesh.patches.len() {
            // v1912's fixed-value patches (the wall functions too) ignore the assignment.
            if self.nut.patches[pi].bc.is_fixed() {
                continue;
            }
            let (kp, ep) = (&self.k.patches[pi].value, &self.epsilon.patches[pi].value);
            let gp = grad.1.get(pi);
            for (i, (n, (k, e))) in self.nut.patches[pi]
                .value
                .iter_mut()
                .zip(kp.iter().zip(ep))
                .enumerate()
            {
                *n = f(gp.and_then(|g| g.get(i)), *k, *e);
            }
        }
        self.nut.correct_boundary_conditions(mesh);
        wall_functions::apply_nut_walls(
            &mut self.nut,
            &self.nut_roles,
            mesh,
            &self.y,
            &self.k.internal,
            u,
            nu,
        );
    }

    /// One correction of k and epsilon for the current mean flow, then nut.
    pub fn correct(&mut self, flow: &MeanFlow, log: &mut dyn FnMut(&str)) -> FoamResult<()> {
        if !self.solve {
            return Ok(());
        }
        let mesh = flow.mesh;
        let n = mesh.n_cells;
        let mut div_u = Vec::new();
        fvc::div(mesh, flow.phi, &mut div_u);
        let grad = crate::fv::grad::vector(mesh, flow.u, self.schemes.grad_u)?;
        let grad_u = &grad.0;
        let g_by_nu: Vec<f64> = grad_u.iter().map(double_dot_dev_two_symm).collect();
        // realizableKE: |S| = sqrt(2 |dev(symm(grad U))|^2) and C1 = max(eta/(5 + eta), 0.43),
        // eta = |S| k/epsilon, from epsilon before the wall functions touch it.
        let mag_s: Vec<f64> = grad_u
            .iter()
            .map(|a| two_mag_sqr_dev_symm(a).sqrt())
            .collect();
        let c1_real: Vec<f64> = (0..n)
            .map(|c| {
                let eta = mag_s[c] * self.k.internal[c] / self.epsilon.internal[c];
                (eta / (5.0 + eta)).max(0.43)
            })
            .collect();
        let mut g: Vec<f64> = (0..n).map(|c| self.nut.internal[c] * g_by_nu[c]).collect();

        // epsilonWallFunction: the wall cells' epsilon and G, the patches' values.
        let mut patches = Vec::new();
        let mut sn = Vec::new();
        for (pi, r) in self.eps_roles.iter().enumerate() {
            let (Some(Role::Epsilon { low_re }), Some(Role::Nut(nw, _))) = (r, &self.nut_roles[pi])
            else {
                continue;
            };
            let p = &mesh.patches[pi];
            flow.u.patches[pi].sn_grad(p, &flow.u.internal, &mut sn);
            patches.push(EpsilonPatch {
                patch: pi,
                low_re: *low_re,
                nut: *nw,
                nut_w: &self.nut.patches[pi].value,
                mag_grad_u: sn.iter().map(|v| v.norm()).collect(),
            });
        }
        let wall = wall_functions::epsilon_wall(mesh, &patches, &self.y, &self.k.internal, flow.nu);
        let mut slot = vec![usize::MAX; n];
        for (i, &c) in wall.cells.iter().enumerate() {
            slot[c] = i;
            g[c] = wall.g[i];
            self.epsilon.internal[c] = wall.epsilon[i];
        }
        for (pi, r) in self.eps_roles.iter().enumerate() {
            if matches!(r, Some(Role::Epsilon { .. } | Role::Omega { .. })) {
                let p = &mesh.patches[pi];
                for (i, c) in p.face_cells.iter().enumerate() {
                    self.epsilon.patches[pi].value[i] = wall.epsilon[slot[*c as usize]];
                }
            }
        }

        // The epsilon equation.
        wall_functions::update_inlets(
            &mut self.epsilon,
            &self.eps_roles,
            mesh,
            flow.phi,
            flow.u,
            Some(&self.k),
            self.cmu,
        );
        let eps_old = self.epsilon.internal.clone();
        let d_eps = self.diffusivity(flow, self.sigma_eps, "DepsilonEff");
        let gamma = fvc::interpolate_scalar(mesh, &d_eps, "DepsilonEff");
        let mut m = transport(
            flow,
            &self.epsilon,
            &eps_old,
            None,
            self.schemes.div_eps,
            &gamma,
            self.schemes.lap_eps,
        )?;
        let (k, eps) = (&self.k.internal, &self.epsilon.internal);
        // alpha_c is 1 in the single-phase form (exactly: the products are unchanged).
        let a = |c: usize| flow.alpha(c);
        if self.variant == Variant::Standard {
            let su: Vec<f64> = (0..n)
                .map(|c| self.c1 * a(c) * g_by_nu[c] * self.cmu * k[c])
                .collect();
            m.add_explicit_rhs(mesh, &su);
            let coef = (2.0 / 3.0) * self.c1 - self.c3;
            let susp: Vec<f64> = (0..n).map(|c| coef * a(c) * div_u[c]).collect();
            fvm::add_su_sp(&mut m, mesh, &susp, eps);
            let sp: Vec<f64> = (0..n).map(|c| self.c2 * a(c) * eps[c] / k[c]).collect();
            fvm::add_sp(&mut m, mesh, &sp);
        } else {
            // C1 |S| epsilon - Sp(C2 epsilon/(k + sqrt(nu epsilon)), epsilon).
            let su: Vec<f64> = (0..n)
                .map(|c| c1_real[c] * a(c) * mag_s[c] * eps[c])
                .collect();
            m.add_explicit_rhs(mesh, &su);
            let nu_lim = flow.nu.max(0.0);
            let sp: Vec<f64> = (0..n)
                .map(|c| self.c2 * a(c) * eps[c] / (k[c] + (nu_lim * eps[c]).sqrt()))
                .collect();
            fvm::add_sp(&mut m, mesh, &sp);
        }
        relax_equation(&mut m, mesh, flow, &self.epsilon);
        let values: Vec<f64> = wall
            .cells
            .iter()
            .map(|&c| self.epsilon.internal[c])
            .collect();
        m.set_values(mesh, &wall.cells, &values, &mut self.epsilon.internal);
        solve_bounded(
            &mut m,
            mesh,
            &mut self.epsilon,
            self.epsilon_min,
            &mut self.solvers,
            flow,
            log,
        )?;

        // The k equation.
        wall_functions::update_inlets(
            &mut self.k,
            &self.k_roles,
            mesh,
            flow.phi,
            flow.u,
            None,
            self.cmu,
        );
        let k_old = self.k.internal.clone();
        let d_k = self.diffusivity(flow, self.sigmak, "DkEff");
        let gamma = fvc::interpolate_scalar(mesh, &d_k, "DkEff");
        let mut m = transport(
            flow,
            &self.k,
            &k_old,
            None,
            self.schemes.div_k,
            &gamma,
            self.schemes.lap_k,
        )?;
        let ag: Vec<f64> = (0..n).map(|c| a(c) * g[c]).collect();
        m.add_explicit_rhs(mesh, &ag);
        let (k, eps) = (&self.k.internal, &self.epsilon.internal);
        let susp: Vec<f64> = (0..n).map(|c| (2.0 / 3.0) * a(c) * div_u[c]).collect();
        fvm::add_su_sp(&mut m, mesh, &susp, k);
        let sp: Vec<f64> = (0..n).map(|c| a(c) * eps[c] / k[c]).collect();
        fvm::add_sp(&mut m, mesh, &sp);
        relax_equation(&mut m, mesh, flow, &self.k);
        solve_bounded(
            &mut m,
            mesh,
            &mut self.k,
            self.k_min,
            &mut self.solvers,
            flow,
            log,
        )?;
        self.correct_nut(mesh, flow.nu, flow.u, &grad);
        Ok(())
    }

    /// `nut/sigma + nu` on cells and patches, times alpha_c in the phase-weighted form.
    fn diffusivity(&self, flow: &MeanFlow, sigma: f64, name: &str) -> VolField<f64> {
        let nu = flow.nu;
        let mut d = self.nut.clone();
        d.name = name.into();
        d.internal.iter_mut().for_each(|x| *x = *x / sigma + nu);
        for p in &mut d.patches {
            p.value.iter_mut().for_each(|x| *x = *x / sigma + nu);
            // Only the values matter: the diffusivity is interpolated, never solved for.
            if !matches!(p.bc, Bc::Empty | Bc::Cyclic) {
                p.bc = Bc::Calculated;
            }
        }
        if let Some(ph) = &flow.phase {
            weight_by_alpha(&mut d, ph.alpha);
        }
        d
    }

    /// Writes k, epsilon and nut with their wall functions' types.
    pub fn write(
        &self,
        mesh: &FvMesh,
        td: &TimeDir,
        name: &str,
        opts: &WriteOptions,
    ) -> FoamResult<()> {
        wall_functions::write_with_roles(
            mesh,
            td,
            name,
            opts,
            &[
                (&self.k, &self.k_roles),
                (&self.epsilon, &self.eps_roles),
                (&self.nut, &self.nut_roles),
            ],
        )
    }
}

/// `d` times alpha_c on cells and patch faces (a phase-weighted diffusivity).
pub(super) fn weight_by_alpha(d: &mut VolField<f64>, alpha: &VolField<f64>) {
    for (x, a) in d.internal.iter_mut().zip(&alpha.internal) {
        *x *= a;
    }
    for (p, ap) in d.patches.iter_mut().zip(&alpha.patches) {
        for (x, a) in p.value.iter_mut().zip(&ap.value) {
            *x *= a;
        }
    }
}

/// Under-relaxes `m`, the equation of `f`, by fvSolution's factor for it (`<name>Final`'s in the
/// final iteration), if it has one.
pub(super) fn relax_equation(
    m: &mut FvMatrix<f64>,
    mesh: &FvMesh,
    flow: &MeanFlow,
    f: &VolField<f64>,
) {
    if let Some(a) = flow.solution.equation_relaxation(&f.name, flow.final_iter) {
        m.relax(mesh, &f.internal, a);
    }
}

/// Solves `m` for `f` with its solver controls (kept in `cache`), logs the solver lines, then
/// bounds `f` at `min` as v1912's `bound()` does, logging its line.
pub(super) fn solve_bounded(
    m: &mut FvMatrix<f64>,
    mesh: &FvMesh,
    f: &mut VolField<f64>,
    min: f64,
    cache: &mut Vec<(String, SolverControls)>,
    flow: &MeanFlow,
    log: &mut dyn FnMut(&str),
) -> FoamResult<()> {
    let ctl = solver_controls(cache, flow, &f.name)?;
    for p in m.solve(mesh, f, &ctl)? {
        log(&p.to_string());
    }
    if let Some(l) = bound(mesh, f, min) {
        log(&l);
    }
    Ok(())
}

/// The solver controls of `name` (`<name>Final` in the final iteration), kept in `cache`.
pub(super) fn solver_controls(
    cache: &mut Vec<(String, SolverControls)>,
    flow: &MeanFlow,
    name: &str,
) -> FoamResult<SolverControls> {
    let key = if flow.final_iter {
        format!("{name}Final")
    } else {
        name.to_string()
    };
    if let Some((_, c)) = cache.iter().find(|(n, _)| *n == key) {
        return Ok(c.clone());
    }
    let c = flow.solution.solver(&key)?;
    cache.push((key, c.clone()));
    Ok(c)
}

/// `ddt(psi) + div(phi, psi) - laplacian(gamma, psi)` (Euler, `old` the old cell values, or
/// backward with the old-old values and weights in `backward`); in the phase-weighted form
/// (Euler) `ddt(alpha, psi) + div(alphaPhi, psi) - laplacian(gamma, psi)`.
pub(super) fn transport(
    flow: &MeanFlow,
    psi: &VolField<f64>,
    old: &[f64],
    backward: Option<(&[f64], crate::fv::ddt::BackwardCoeffs)>,
    div: (Interp, GradScheme),
    gamma: &crate::field::SurfaceField,
    lap: LaplacianScheme,
) -> FoamResult<FvMatrix<f64>> {
    let mesh = flow.mesh;
    let (mut m, phi) = match &flow.phase {
        None => match backward {
            Some((old_old, k)) => (
                crate::fv::ddt::fvm_backward(mesh, old, old_old, k),
                flow.phi,
            ),
            None => (fvm::ddt_euler(mesh, old, flow.dt), flow.phi),
        },
        Some(ph) => {
            // ddt(alpha, psi), Euler: alpha V/dt on the diagonal, alpha_old psi_old V/dt.
            let r = 1.0 / flow.dt;
            let mut m = FvMatrix::new(mesh);
            for c in 0..mesh.n_cells {
                m.diag[c] = r * ph.alpha.internal[c] * mesh.v[c];
                m.source[c] = old[c] * (r * ph.alpha_old[c] * mesh.v[c]);
            }
            (m, ph.alpha_phi)
        }
    };
    m.add_scaled(&fvm::div_with(mesh, phi, psi, div.0, div.1)?, 1.0);
    m.add_scaled(
        &fvm::laplacian(mesh, fvm::Gamma::Faces(gamma), psi, lap)?,
        -1.0,
    );
    Ok(m)
}

/// `A && dev(twoSymm(A))` for a velocity gradient A (1/s^2): the production per unit eddy
/// viscosity.
pub(super) fn double_dot_dev_two_symm(a: &Matrix3<f64>) -> f64 {
    let s = a + a.transpose();
    let tr = s.trace() / 3.0;
    let mut d = s;
    for i in 0..3 {
        d[(i, i)] -= tr;
    }
    let mut sum = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            sum += a[(i, j)] * d[(i, j)];
        }
    }
    sum
}

/// `dev(symm(A))` as v1912's symmTensor (xx, xy, xz, yy, yz, zz), in its order of operations.
fn dev_symm(a: &Matrix3<f64>) -> [f64; 6] {
    let s = [
        a[(0, 0)],
        0.5 * (a[(0, 1)] + a[(1, 0)]),
        0.5 * (a[(0, 2)] + a[(2, 0)]),
        a[(1, 1)],
        0.5 * (a[(1, 2)] + a[(2, 1)]),
        a[(2, 2)],
    ];
    let t = (1.0 / 3.0) * (s[0] + s[3] + s[5]);
    [s[0] - t, s[1], s[2], s[3] - t, s[4], s[5] - t]
}

/// v1912's `magSqr` of a symmTensor (off-diagonal terms twice).
fn mag_sqr_symm(s: &[f64; 6]) -> f64 {
    s[0] * s[0]
        + 2.0 * (s[1] * s[1])
        + 2.0 * (s[2] * s[2])
        + s[3] * s[3]
        + 2.0 * (s[4] * s[4])
        + s[5] * s[5]
}

/// `2 |dev(symm(A))|^2` (1/s^2).
fn two_mag_sqr_dev_symm(a: &Matrix3<f64>) -> f64 {
    2.0 * mag_sqr_symm(&dev_symm(a))
}

/// `(S & S) && S` of a symmTensor as v1912 sums it (the inner product a full tensor).
fn s_dot_s_ddot_s(s: &[f64; 6]) -> f64 {
    let [xx, xy, xz, yy, yz, zz] = *s;
    let t = [
        xx * xx + xy * xy + xz * xz,
        xx * xy + xy * yy + xz * yz,
        xx * xz + xy * yz + xz * zz,
        xy * xx + yy * xy + yz * xz,
        xy * xy + yy * yy + yz * yz,
        xy * xz + yy * yz + yz * zz,
        xz * xx + yz * xy + zz * xz,
        xz * xy + yz * yy + zz * yz,
        xz * xz + yz * yz + zz * zz,
    ];
    t[0] * xx
        + t[1] * xy
        + t[2] * xz
        + t[3] * xy
        + t[4] * yy
        + t[5] * yz
        + t[6] * xz
        + t[7] * yz
        + t[8] * zz
}

/// realizableKE's variable `Cmu`, `1/(A0 + As Us k/epsilon)` with `S = dev(symm(A))`,
/// `W = 2 sqrt(2) ((S & S) && S)/(|S| S2 + SMALL)`, `As = sqrt(6) cos(acos(clamp(sqrt(6) W))/3)`,
/// `Us = sqrt(S2/2 + |skew(A)|^2)`, in v1912's order of operations (where the strain is
/// one-dimensional, sqrt(6) W is 1 and acos amplifies the last bit: v1912's value there is
/// round-off's).
fn r_cmu(a: &Matrix3<f64>, k: f64, eps: f64, a0: f64) -> f64 {
    let s = dev_symm(a);
    let s2 = 2.0 * mag_sqr_symm(&s);
    let mag_s = s2.sqrt();
    let w = (2.0 * 2f64.sqrt()) * s_dot_s_ddot_s(&s) / (mag_s * s2 + crate::constants::SMALL);
    let phis = (1.0 / 3.0) * (6f64.sqrt() * w).clamp(-1.0, 1.0).acos();
    let a_s = 6f64.sqrt() * phis.cos();
    let mut skew_sqr = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let x = 0.5 * (a[(i, j)] - a[(j, i)]);
            skew_sqr += x * x;
        }
    }
    let u_s = (s2 / 2.0 + skew_sqr).sqrt();
    1.0 / (a0 + a_s * u_s * k / eps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn realizable_cmu_of_simple_shear() {
        // Simple shear S: dev(symm) has xy = S/2, W = 0 (S & S && S vanishes), As = sqrt(6)
        // cos(pi/6) = 3/sqrt(2), S2 = S^2, |skew|^2 = S^2/2, Us = S.
        let mut a = Matrix3::zeros();
        a[(1, 0)] = 2.0;
        let (k, eps) = (0.5, 0.25);
        let want = 1.0 / (4.0 + 3.0 / 2f64.sqrt() * 2.0 * k / eps);
        assert!((r_cmu(&a, k, eps, 4.0) - want).abs() < 1e-14);
    }

    #[test]
    fn production_of_simple_shear() {
        // U = (S y, 0, 0): grad U has (y, x) = S; G/nut = S^2.
        let mut a = Matrix3::zeros();
        a[(1, 0)] = 3.0;
        assert!((double_dot_dev_two_symm(&a) - 9.0).abs() < 1e-15);
    }
}

//! v1912's incompressible LES eddy-viscosity models, corrected after the pressure correctors as
//! pimpleFoam and pisoFoam do it.
//!
//! | model | nut | equations |
//! |---|---|---|
//! | `Smagorinsky` | `Ck delta sqrt(k)`, k from [`algebraic::smagorinsky_k`] | none |
//! | `WALE` | `Ck delta sqrt(k)`, k from [`algebraic::wale_k`] | none |
//! | `kEqn` | `Ck sqrt(k) delta` | one for the sub-grid k (below) |
//!
//! Coefficients (from `<model>Coeffs` or v1912's defaults): `Ce` 1.048, `Ck` 0.094, `Cw` 0.325
//! (WALE). Fields: `nut` (and `k` for kEqn) from the start time; only these are written. The
//! filter width is [`delta`]'s: cubeRootVol, smooth (made once) or vanDriest (damped near the
//! walls at the start of every correction, from the last step's nut and the current velocity). Wall functions, evaluated after nut as v1912's nut conditions are:
//! `nutUWallFunction` and `nutUSpaldingWallFunction` on nut with any model, `nutkWallFunction`
//! (from the cells' k) with kEqn, and `kqRWallFunction` on kEqn's k (MPPICFoam's cyclone tutorial
//! gives its walls these two).
//!
//! kEqn's equation, with `G = nut (grad U && dev(twoSymm(grad U)))` and `DkEff = nut + nu`:
//!
//! ```text
//! ddt(k) + div(phi, k) - laplacian(DkEff, k) == G - SuSp(2/3 div(phi), k) - Sp(Ce sqrt(k)/delta, k)
//! ```
//!
//! relaxed, solved, bounded (`kMin`), then nut. In the phase-weighted (DPMFoam/MPPICFoam) form
//! alpha_c weights the time derivative, the sources and the diffusivity, alphaPhi_c convects
//! (Euler only), and nut starts as the file gives it. `ddt(k)` is `Euler` or `backward`; `backward`
//! takes the old-old step as `GREAT` in the first step of a run, as v1912 does for a field with
//! fewer than two stored old levels (also after a restart).

pub mod algebraic;
pub mod delta;

use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use super::k_epsilon::{
    double_dot_dev_two_symm, read_field, relax_equation, solve_bounded, transport, weight_by_alpha,
};
use super::settings::{Delta, LesModel, LesSettings};
use super::wall_functions::Role;
use super::{MeanFlow, bound::bound};
use crate::case::TimeDir;
use crate::case::schemes::{DdtScheme, FvSchemes, GradScheme, Interp, LaplacianScheme};
use crate::field::{Bc, FvMesh, VolField};
use crate::foam::write::WriteOptions;
use crate::foam::{FoamError, FoamResult};
use crate::fv::ddt::BackwardCoeffs;
use crate::fv::{fvc, fvm};
use crate::linalg::SolverControls;
use crate::mesh::PolyMesh;

/// kEqn's own state: the sub-grid k and what its equation needs.
#[derive(Clone, Debug)]
struct KEquation {
    k: VolField<f64>,
    roles: Vec<Option<Role>>,
    /// The old level of the previous step (backward's old-old level).
    old_old: Vec<f64>,
    ddt: DdtScheme,
    div: (Interp, GradScheme),
    lap: LaplacianScheme,
    k_min: f64,
}

/// An LES model's state.
#[derive(Clone, Debug)]
pub struct Les {
    model: LesModel,
    ck: f64,
    ce: f64,
    cw: f64,
    /// `turbulence on/off`.
    solve: bool,
    /// The filter width (m), cells and patches.
    delta: VolField<f64>,
    /// vanDriest's coefficients, its geometric delta and the mesh its wall wave runs on.
    van_driest: Option<(delta::VanDriest, VolField<f64>, Box<PolyMesh>)>,
    /// Eddy viscosity (m^2/s).
    pub nut: VolField<f64>,
    nut_roles: Vec<Option<Role>>,
    /// Near-wall distance per wall-patch face (m), where nut has a wall function.
    y: Vec<Vec<f64>>,
    /// Molecular kinematic viscosity (m^2/s), for nut's wall functions.
    nu: f64,
    keq: Option<KEquation>,
    grad_u: GradScheme,
    solvers: Vec<(String, SolverControls)>,
    /// The step before this one (s), once a step has been taken in this run.
    dt_prev: Option<f64>,
    /// The start-up log lines.
    pub banner: Vec<String>,
}

impl Les {
    /// The model's cell fields (nut, and k for kEqn), for function objects.
    pub fn fields(&self) -> Vec<&VolField<f64>> {
        let mut v = vec![&self.nut];
        if let Some(q) = &self.keq {
            v.push(&q.k);
        }
        v
    }

    /// Reads nut (and k for kEqn) from `start_dir`, the schemes, computes delta, bounds k and
    /// computes nut from the start fields (v1912's constructor and `validate`).
    #[allow(clippy::too_many_arguments)]
    pub fn read(
        case: &Path,
        start_dir: &Path,
        mesh: &FvMesh,
        s: LesSettings,
        fs: &FvSchemes,
        u: &VolField<Vector3<f64>>,
        nu: f64,
        phase: Option<&str>,
    ) -> FoamResult<Les> {
        let name = s.model.name();
        // v1912 names a phase's fields and terms with its group (`k.air`, `alphaPhi.air`).
        let grp = |b: &str| match phase {
            Some(p) => format!("{b}.{p}"),
            None => b.to_string(),
        };
        let (kn, nn, un) = (grp("k"), grp("nut"), grp("U"));
        let keq = if s.model == LesModel::KEqn {
            let (k, roles) = read_field(
                name,
                start_dir,
                &kn,
                "the sub-grid kinetic energy",
                mesh,
                &["kqRWallFunction"],
            )?;
            let (ddt_key, div_key, lap_key) = match phase {
                Some(p) => (
                    format!("ddt(alpha.{p},{kn})"),
                    format!("div(alphaPhi.{p},{kn})"),
                    format!("laplacian((alpha.{p}*DkEff),{kn})"),
                ),
                None => (
                    format!("ddt({kn})"),
                    format!("div(phi,{kn})"),
                    format!("laplacian(DkEff,{kn})"),
                ),
            };
            let ddt = fs.ddt(&ddt_key)?;
            let accepted = if phase.is_some() {
                "Euler"
            } else {
                "Euler, backward"
            };
            if !(ddt == DdtScheme::Euler || (ddt == DdtScheme::Backward && phase.is_none())) {
                let (_, pos) = fs.lookup("ddtSchemes", &ddt_key)?;
                return Err(FoamError::at(
                    &pos,
                    format!(
                        "'{ddt_key}': kEqn is solved with {accepted} only so far (accepted: \
                         {accepted})"
                    ),
                ));
            }
            let grad_k = format!("grad({kn})");
            let interp = fs.div(&div_key)?;
            let grad = match interp {
                Interp::LimitedLinear(_) | Interp::VanLeer => fs.grad(&grad_k)?,
                _ => fs.div_grad(&div_key, &kn)?,
            };
            let mut lap = fs.laplacian(&lap_key)?;
            lap.grad = fs.grad(&grad_k)?;
            Some(KEquation {
                old_old: k.internal.clone(),
                k,
                roles,
                ddt,
                div: (interp, grad),
                lap,
                k_min: s.k_min,
            })
        } else {
            None
        };
        // nut's wall functions as v1912 evaluates them for any model: from the cells' k (kEqn's
        // solved k; the algebraic models' k is not kept, so nutkWallFunction is kEqn's only here)
        // or from the velocity.
        let accepted: &[&str] = if keq.is_some() {
            &[
                "nutkWallFunction",
                "nutUWallFunction",
                "nutUSpaldingWallFunction",
            ]
        } else {
            &["nutUWallFunction", "nutUSpaldingWallFunction"]
        };
        let (nut, nut_roles) =
            read_field(name, start_dir, &nn, "the eddy viscosity", mesh, accepted)?;
        let poly = crate::mesh::read_polymesh(&case.join("constant/polyMesh"))?;
        let y = if nut_roles.iter().any(|r| matches!(r, Some(Role::Nut(..)))) {
            super::wall_functions::near_wall_distance(mesh, &poly)
        } else {
            Vec::new()
        };
        if !matches!(s.delta, Delta::CubeRootVol { .. })
            && let Some(p) = mesh.patches.iter().find(|p| p.coupled())
        {
            return Err(FoamError::at(
                &s.delta_pos,
                format!(
                    "delta {}: coarsefoam computes smooth and vanDriest on meshes without \
                     coupled patches only so far (patch '{}' is {})",
                    if matches!(s.delta, Delta::Smooth { .. }) {
                        "smooth"
                    } else {
                        "vanDriest"
                    },
                    p.name,
                    p.kind
                ),
            ));
        }
        let (cells, warning) = delta::cube_root_vol(mesh, &poly.points, s.delta.delta_coeff());
        let mut banner = s.banner.clone();
        // v1912 prints the 2-D warning when the geometric delta is made, after the selection
        // lines of the deltas.
        if let Some(w) = warning {
            let at = banner
                .iter()
                .rposition(|l| l.starts_with("Selecting LES delta type"))
                .map_or(banner.len(), |i| i + 1);
            banner.insert(at, w);
        }
        let geometric = delta::field(mesh, &nut, cells);
        // smooth is made once; vanDriest starts as its geometric delta and is damped at every
        // correction of the model.
        let (delta, van_driest) = match s.delta {
            Delta::CubeRootVol { .. } => (geometric, None),
            Delta::Smooth {
                max_delta_ratio, ..
            } => {
                let cells = delta::smooth(mesh, &poly, &geometric.internal, max_delta_ratio);
                (delta::field(mesh, &nut, cells), None)
            }
            Delta::VanDriest { coeffs, .. } => {
                (geometric.clone(), Some((coeffs, geometric, Box::new(poly))))
            }
        };
        let mut m = Les {
            model: s.model,
            ck: s.coeff("Ck"),
            ce: s.coeff("Ce"),
            cw: s.coeff("Cw"),
            solve: s.turbulence,
            delta,
            van_driest,
            nut,
            nut_roles,
            y,
            nu,
            keq,
            grad_u: fs.grad(&format!("grad({un})"))?,
            solvers: Vec::new(),
            dt_prev: None,
            banner,
        };
        if let Some(q) = m.keq.as_mut()
            && let Some(l) = bound(mesh, &mut q.k, q.k_min)
        {
            m.banner.push(l);
        }
        // pimpleFoam and pisoFoam call validate() (nut from the start fields) before the loop;
        // DPMFoam and MPPICFoam do not: their nut starts as the file gives it.
        if phase.is_none() {
            m.correct_nut(mesh, u)?;
        }
        Ok(m)
    }

    /// nut from k (kEqn) or from the velocity gradient (Smagorinsky, WALE), on cells and
    /// patches, then nut's conditions.
    fn correct_nut(&mut self, mesh: &FvMesh, u: &VolField<Vector3<f64>>) -> FoamResult<()> {
        let ck = self.ck;
        let delta = &self.delta;
        match &self.keq {
            Some(q) => {
                for (c, n) in self.nut.internal.iter_mut().enumerate() {
                    *n = ck * q.k.internal[c].sqrt() * delta.internal[c];
                }
                for (pi, p) in self.nut.patches.iter_mut().enumerate() {
                    // v1912's fixed-value patches ignore the assignment.
                    if p.bc.is_fixed() {
                        continue;
                    }
                    let (kp, dp) = (&q.k.patches[pi].value, &delta.patches[pi].value);
                    for (i, n) in p.value.iter_mut().enumerate() {
                        *n = ck * kp[i].sqrt() * dp[i];
                    }
                }
            }
            None => {
                let (g, gp) = crate::fv::grad::vector(mesh, u, self.grad_u)?;
                let k = |a: &Matrix3<f64>, d: f64| match self.model {
                    LesModel::Wale => algebraic::wale_k(a, d, ck, self.cw),
                    _ => algebraic::smagorinsky_k(a, d, ck, self.ce),
                };
                for (c, n) in self.nut.internal.iter_mut().enumerate() {
                    let d = delta.internal[c];
                    *n = ck * d * k(&g[c], d).sqrt();
                }
                for (pi, p) in self.nut.patches.iter_mut().enumerate() {
                    if p.bc.is_fixed() {
                        continue;
                    }
                    let dp = &delta.patches[pi].value;
                    for (i, n) in p.value.iter_mut().enumerate() {
                        if let Some(a) = gp.get(pi).and_then(|v| v.get(i)) {
                            *n = ck * dp[i] * k(a, dp[i]).sqrt();
                        }
                    }
                }
            }
        }
        self.nut.correct_boundary_conditions(mesh);
        if !self.y.is_empty() {
            let k_cells = self.keq.as_ref().map_or(&[][..], |q| &q.k.internal[..]);
            super::wall_functions::apply_nut_walls(
                &mut self.nut,
                &self.nut_roles,
                mesh,
                &self.y,
                k_cells,
                u,
                self.nu,
            );
        }
        Ok(())
    }

    /// One correction for the current mean flow: kEqn's equation, then nut.
    pub fn correct(&mut self, flow: &MeanFlow, log: &mut dyn FnMut(&str)) -> FoamResult<()> {
        if !self.solve {
            return Ok(());
        }
        let dt_prev = self.dt_prev.replace(flow.dt);
        // v1912's LESModel::correct corrects the delta first, from the last step's nut.
        if let Some((c, geometric, poly)) = &self.van_driest {
            self.delta =
                delta::van_driest(flow.mesh, poly, geometric, *c, flow.u, flow.nu, &self.nut);
        }
        if self.keq.is_some() {
            self.solve_k(flow, dt_prev, log)?;
        }
        self.correct_nut(flow.mesh, flow.u)
    }

    /// kEqn's k equation (`dt_prev`: the previous step of this run, if any).
    fn solve_k(
        &mut self,
        flow: &MeanFlow,
        dt_prev: Option<f64>,
        log: &mut dyn FnMut(&str),
    ) -> FoamResult<()> {
        let mesh = flow.mesh;
        let n = mesh.n_cells;
        let mut div_u = Vec::new();
        fvc::div(mesh, flow.phi, &mut div_u);
        let (grad_u, _) = crate::fv::grad::vector(mesh, flow.u, self.grad_u)?;
        let g: Vec<f64> = (0..n)
            .map(|c| self.nut.internal[c] * double_dot_dev_two_symm(&grad_u[c]))
            .collect();
        let mut gamma_field = self.nut.clone();
        gamma_field.name = "DkEff".into();
        gamma_field.internal.iter_mut().for_each(|x| *x += flow.nu);
        for p in &mut gamma_field.patches {
            p.value.iter_mut().for_each(|x| *x += flow.nu);
            if !matches!(p.bc, Bc::Empty | Bc::Cyclic) {
                p.bc = Bc::Calculated;
            }
        }
        if let Some(ph) = &flow.phase {
            weight_by_alpha(&mut gamma_field, ph.alpha);
        }
        // alpha_c is 1 in the single-phase form (exactly: the products are unchanged).
        let a = |c: usize| flow.alpha(c);
        let gamma = fvc::interpolate_scalar(mesh, &gamma_field, "DkEff");
        let Some(q) = self.keq.as_mut() else {
            return Ok(());
        };
        // inletOutlet patches follow the step's flux (v1912's updateCoeffs).
        q.k.update_fluxes(mesh, flow.phi);
        let k_old = q.k.internal.clone();
        let backward = (q.ddt == DdtScheme::Backward)
            .then(|| (q.old_old.as_slice(), BackwardCoeffs::new(flow.dt, dt_prev)));
        let mut m = transport(flow, &q.k, &k_old, backward, q.div, &gamma, q.lap)?;
        let ag: Vec<f64> = (0..n).map(|c| a(c) * g[c]).collect();
        m.add_explicit_rhs(mesh, &ag);
        let k = &q.k.internal;
        let susp: Vec<f64> = (0..n).map(|c| (2.0 / 3.0) * a(c) * div_u[c]).collect();
        fvm::add_su_sp(&mut m, mesh, &susp, k);
        let sp: Vec<f64> = (0..n)
            .map(|c| self.ce * a(c) * k[c].sqrt() / self.delta.internal[c])
            .collect();
        fvm::add_sp(&mut m, mesh, &sp);
        relax_equation(&mut m, mesh, flow, &q.k);
        solve_bounded(
            &mut m,
            mesh,
            &mut q.k,
            q.k_min,
            &mut self.solvers,
            flow,
            log,
        )?;
        q.old_old = k_old;
        Ok(())
    }

    /// Writes nut (and k for kEqn).
    pub fn write(
        &self,
        mesh: &FvMesh,
        td: &TimeDir,
        name: &str,
        opts: &WriteOptions,
    ) -> FoamResult<()> {
        let mut fields = Vec::new();
        if let Some(q) = &self.keq {
            fields.push((&q.k, &q.roles));
        }
        fields.push((&self.nut, &self.nut_roles));
        super::wall_functions::write_with_roles(mesh, td, name, opts, &fields)
    }
}

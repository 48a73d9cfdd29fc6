//! v1912's incompressible `kOmegaSST` (Menter, Kuntz and Langtry 2003, as v1912's
//! `kOmegaSSTBase` writes it), corrected after the pressure correctors.
//!
//! | coefficient | default | coefficient | default |
//! |---|---|---|---|
//! | `alphaK1` | 0.85 | `alphaK2` | 1.0 |
//! | `alphaOmega1` | 0.5 | `alphaOmega2` | 0.856 |
//! | `gamma1` | 5/9 | `gamma2` | 0.44 |
//! | `beta1` | 0.075 | `beta2` | 0.0828 |
//! | `betaStar` | 0.09 | `a1` | 0.31 |
//! | `b1` | 1.0 | `c1` | 10.0 |
//!
//! `F3` and `decayControl` must be off (refused otherwise). Fields: `k` (m^2/s^2), `omega`
//! (1/s), `nut` (m^2/s). Needs `wallDist { method meshWave; }` in fvSchemes, as v1912 does.
//!
//! One correction: S2 = 2 |symm(grad U)|^2, G = nut (grad U && dev(twoSymm(grad U))); the
//! omegaWallFunction patches set the wall cells' omega and G; CDkOmega = 2 alphaOmega2
//! (grad k . grad omega)/omega; the blending F1 and F2 from k, omega, the wall distance y and
//! CDkOmega (on cells and patch faces); then
//!
//! ```text
//! ddt(omega) + div(phi, omega) - laplacian(alphaOmega(F1) nut + nu, omega)
//!   == gamma min(G/nut, c1/a1 betaStar omega max(a1 omega, b1 F2 sqrt(S2)))
//!      - SuSp(2/3 gamma div(phi), omega) - Sp(beta omega, omega)
//!      - SuSp((F1 - 1) CDkOmega/omega, omega)
//! ddt(k) + div(phi, k) - laplacian(alphaK(F1) nut + nu, k)
//!   == min(G, c1 betaStar k omega) - SuSp(2/3 div(phi), k) - Sp(betaStar omega, k)
//! ```
//!
//! (gamma, beta, alphaK, alphaOmega blended by F1), each bounded after its solve; then
//! nut = a1 k / max(a1 omega, b1 F2 sqrt(S2)) with the new k and omega, the wall functions on the
//! walls.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use super::k_epsilon::{
    double_dot_dev_two_symm, read_field, relax_equation, solve_bounded, transport,
};
use super::settings::RasSettings;
use super::wall_distance::{WallDistance, mesh_wave};
use super::wall_functions::{self, OmegaPatch, Role};
use super::{MeanFlow, bound::bound};
use crate::case::TimeDir;
use crate::case::schemes::{DdtScheme, FvSchemes, GradScheme, Interp, LaplacianScheme};
use crate::field::{Bc, FvMesh, VolField};
use crate::foam::write::WriteOptions;
use crate::foam::{FoamError, FoamResult};
use crate::fv::{fvc, fvm};
use crate::linalg::SolverControls;

type V3 = Vector3<f64>;

/// The schemes the model uses, resolved at start-up.
#[derive(Clone, Debug)]
struct Schemes {
    div_k: (Interp, GradScheme),
    div_omega: (Interp, GradScheme),
    lap_k: LaplacianScheme,
    lap_omega: LaplacianScheme,
    grad_u: GradScheme,
    grad_k: GradScheme,
    grad_omega: GradScheme,
}

/// The coefficients.
#[derive(Clone, Copy, Debug)]
struct Coeffs {
    alpha_k1: f64,
    alpha_k2: f64,
    alpha_omega1: f64,
    alpha_omega2: f64,
    gamma1: f64,
    gamma2: f64,
    beta1: f64,
    beta2: f64,
    beta_star: f64,
    a1: f64,
    b1: f64,
    c1: f64,
}

/// The kOmegaSST model's state.
#[derive(Clone, Debug)]
pub struct KOmegaSst {
    c: Coeffs,
    /// v1912's `kOmega` (Wilcox 1998): F1 = 1 everywhere, no production limiters, nut = k/omega,
    /// no wall distance.
    wilcox: bool,
    solve: bool,
    k_min: f64,
    omega_min: f64,
    /// Turbulent kinetic energy (m^2/s^2).
    pub k: VolField<f64>,
    /// Specific dissipation rate (1/s).
    pub omega: VolField<f64>,
    /// Eddy viscosity (m^2/s).
    pub nut: VolField<f64>,
    k_roles: Vec<Option<Role>>,
    omega_roles: Vec<Option<Role>>,
    nut_roles: Vec<Option<Role>>,
    /// Near-wall distance of the wall functions, per wall-patch face (m).
    y_wall: Vec<Vec<f64>>,
    /// meshWave wall distance (m); none for kOmega.
    y: Option<WallDistance>,
    schemes: Schemes,
    solvers: Vec<(String, SolverControls)>,
    /// The start-up log lines.
    pub banner: Vec<String>,
}

/// A scalar on cells and patch faces (empty on `empty` patches).
struct Vol {
    c: Vec<f64>,
    b: Vec<Vec<f64>>,
}

impl KOmegaSst {
    /// Reads k, omega and nut from `start_dir`, the schemes and the wall distance (`phase`: the
    /// continuous phase's name in the phase-weighted form); bounds k and omega and, in the
    /// single-phase form, computes nut (v1912's constructor and `validate`).
    #[allow(clippy::too_many_arguments)]
    pub fn read(
        case: &Path,
        start_dir: &Path,
        mesh: &FvMesh,
        s: RasSettings,
        fs: &FvSchemes,
        nu: f64,
        u: &VolField<V3>,
        phase: Option<&str>,
    ) -> FoamResult<KOmegaSst> {
        let wilcox = s.model == super::settings::RasModel::KOmega;
        let model = s.model.name();
        // v1912 names a phase's fields and terms with its group (`k.air`, `alphaPhi.air`).
        let grp = |b: &str| match phase {
            Some(p) => format!("{b}.{p}"),
            None => b.to_string(),
        };
        let (kn, on, nn, un) = (grp("k"), grp("omega"), grp("nut"), grp("U"));
        let (k, k_roles) = read_field(
            model,
            start_dir,
            &kn,
            "turbulent kinetic energy",
            mesh,
            &["kqRWallFunction", "turbulentIntensityKineticEnergyInlet"],
        )?;
        let (mut omega, omega_roles) = read_field(
            model,
            start_dir,
            &on,
            "specific dissipation rate",
            mesh,
            &["omegaWallFunction", "turbulentMixingLengthFrequencyInlet"],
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
        for (pi, r) in omega_roles.iter().enumerate() {
            if matches!(r, Some(Role::Epsilon { .. } | Role::Omega { .. })) {
                if !matches!(nut_roles[pi], Some(Role::Nut(..))) {
                    return Err(FoamError::file(
                        &start_dir.join(&nn),
                        format!(
                            "patch '{}': omegaWallFunction needs a nut wall function \
                             (nutkWallFunction, nutUWallFunction, nutUSpaldingWallFunction) on the same patch",
                            mesh.patches[pi].name
                        ),
                    ));
                }
                let p = &mesh.patches[pi];
                for (i, c) in p.face_cells.iter().enumerate() {
                    omega.patches[pi].value[i] = omega.internal[*c as usize];
                }
            }
        }
        let ddt_key = |f: &str| match phase {
            Some(p) => format!("ddt(alpha.{p},{f})"),
            None => format!("ddt({f})"),
        };
        for key in [ddt_key(&kn), ddt_key(&on)] {
            let key = key.as_str();
            if fs.ddt(key)? != DdtScheme::Euler {
                let (_, pos) = fs.lookup("ddtSchemes", key)?;
                return Err(FoamError::at(
                    &pos,
                    format!(
                        "'{key}': kOmegaSST is solved with Euler only so far (accepted: Euler)"
                    ),
                ));
            }
        }
        if !wilcox {
            let (method, pos) = fs.lookup("wallDist", "method")?;
            if method.first().map(String::as_str) != Some("meshWave") {
                return Err(FoamError::at(
                    &pos,
                    format!("wallDist method '{}': accepted: meshWave", method.join(" ")),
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
            div_omega: div(&on)?,
            lap_k: lap(&lap_key("DkEff", &kn), &kn)?,
            lap_omega: lap(&lap_key("DomegaEff", &on), &on)?,
            grad_u: fs.grad(&format!("grad({un})"))?,
            grad_k: fs.grad(&format!("grad({kn})"))?,
            grad_omega: fs.grad(&format!("grad({on})"))?,
        };
        let poly = crate::mesh::read_polymesh(&case.join("constant/polyMesh"))?;
        let y_wall = wall_functions::near_wall_distance(mesh, &poly);
        let y = (!wilcox).then(|| mesh_wave(mesh, &poly));
        let c = if wilcox {
            // kOmega's coefficients in the places F1 = 1 selects.
            let (ak, ao, g, b) = (
                s.coeff("alphaK"),
                s.coeff("alphaOmega"),
                s.coeff("gamma"),
                s.coeff("beta"),
            );
            Coeffs {
                alpha_k1: ak,
                alpha_k2: ak,
                alpha_omega1: ao,
                alpha_omega2: ao,
                gamma1: g,
                gamma2: g,
                beta1: b,
                beta2: b,
                beta_star: s.coeff("betaStar"),
                a1: 0.0,
                b1: 0.0,
                c1: 0.0,
            }
        } else {
            Coeffs {
                alpha_k1: s.coeff("alphaK1"),
                alpha_k2: s.coeff("alphaK2"),
                alpha_omega1: s.coeff("alphaOmega1"),
                alpha_omega2: s.coeff("alphaOmega2"),
                gamma1: s.coeff("gamma1"),
                gamma2: s.coeff("gamma2"),
                beta1: s.coeff("beta1"),
                beta2: s.coeff("beta2"),
                beta_star: s.coeff("betaStar"),
                a1: s.coeff("a1"),
                b1: s.coeff("b1"),
                c1: s.coeff("c1"),
            }
        };
        let mut m = KOmegaSst {
            c,
            wilcox,
            solve: s.turbulence,
            k_min: s.k_min,
            omega_min: s.omega_min,
            k,
            omega,
            nut,
            k_roles,
            omega_roles,
            nut_roles,
            y_wall,
            y,
            schemes,
            solvers: Vec::new(),
            banner: s.banner,
        };
        if let Some(l) = bound(mesh, &mut m.k, m.k_min) {
            m.banner.push(l);
        }
        if let Some(l) = bound(mesh, &mut m.omega, m.omega_min) {
            m.banner.push(l);
        }
        // pimpleFoam and pisoFoam call validate() (nut from k and omega) before the loop;
        // DPMFoam and MPPICFoam do not: their nut starts as the file gives it.
        if phase.is_none() {
            let (g, gb) = crate::fv::grad::vector(mesh, u, m.schemes.grad_u)?;
            let s2 = s2_of(mesh, &g, &gb);
            m.correct_nut(mesh, nu, u, &s2);
        }
        Ok(m)
    }

    /// F2 on cells and patches from the current k and omega (1 for kOmega, where it is not used).
    fn f2(&self, mesh: &FvMesh, nu: f64) -> Vol {
        let Some(y) = &self.y else {
            return self.per_face(mesh, &|_| 1.0, &|_, _| 1.0);
        };
        let bs = self.c.beta_star;
        let f = |k: f64, om: f64, y: f64| {
            let arg2 = ((2.0 / bs) * k.sqrt() / (om * y))
                .max(500.0 * nu / ((y * y) * om))
                .min(100.0);
            (arg2 * arg2).tanh()
        };
        self.per_face(
            mesh,
            &|c| f(self.k.internal[c], self.omega.internal[c], y.cells[c]),
            &|pi, i| {
                f(
                    self.k.patches[pi].value[i],
                    self.omega.patches[pi].value[i],
                    y.patches[pi][i],
                )
            },
        )
    }

    /// A quantity evaluated on every cell and every non-empty patch face.
    fn per_face(
        &self,
        mesh: &FvMesh,
        cell: &dyn Fn(usize) -> f64,
        face: &dyn Fn(usize, usize) -> f64,
    ) -> Vol {
        Vol {
            c: (0..mesh.n_cells).map(cell).collect(),
            b: mesh
                .patches
                .iter()
                .enumerate()
                .map(|(pi, p)| {
                    if p.is_empty_patch() {
                        Vec::new()
                    } else {
                        (0..p.size).map(|i| face(pi, i)).collect()
                    }
                })
                .collect(),
        }
    }

    /// nut = a1 k / max(a1 omega, b1 F2 sqrt(S2)) on cells and patches, the wall functions on
    /// their walls.
    fn correct_nut(&mut self, mesh: &FvMesh, nu: f64, u: &VolField<V3>, s2: &Vol) {
        let f23 = self.f2(mesh, nu);
        let (a1, b1, wilcox) = (self.c.a1, self.c.b1, self.wilcox);
        let f = |k: f64, om: f64, f2: f64, s2: f64| {
            if wilcox {
                k / om
            } else {
                a1 * k / (a1 * om).max(b1 * f2 * s2.sqrt())
            }
        };
        for c in 0..mesh.n_cells {
            self.nut.internal[c] = f(
                self.k.internal[c],
                self.omega.internal[c],
                f23.c[c],
                s2.c[c],
            );
        }
        for (pi, p) in mesh.patches.iter().enumerate() {
            // v1912's fixed-value patches (the wall functions too) ignore the assignment.
            if p.is_empty_patch() || self.nut.patches[pi].bc.is_fixed() {
                continue;
            }
            for i in 0..p.size {
                self.nut.patches[pi].value[i] = f(
                    self.k.patches[pi].value[i],
                    self.omega.patches[pi].value[i],
                    f23.b[pi][i],
                    s2.b[pi][i],
                );
            }
        }
        self.nut.correct_boundary_conditions(mesh);
        wall_functions::apply_nut_walls(
            &mut self.nut,
            &self.nut_roles,
            mesh,
            &self.y_wall,
            &self.k.internal,
            u,
            nu,
        );
    }

    /// One correction of omega and k for the current mean flow, then nut.
    pub fn correct(&mut self, flow: &MeanFlow, log: &mut dyn FnMut(&str)) -> FoamResult<()> {
        if !self.solve {
            return Ok(());
        }
        let mesh = flow.mesh;
        let n = mesh.n_cells;
        let nu = flow.nu;
        let c = self.c;
        let mut div_u = Vec::new();
        fvc::div(mesh, flow.phi, &mut div_u);
        let (grad_u, grad_ub) = crate::fv::grad::vector(mesh, flow.u, self.schemes.grad_u)?;
        let s2 = s2_of(mesh, &grad_u, &grad_ub);
        let g_by_nu0: Vec<f64> = grad_u.iter().map(double_dot_dev_two_symm).collect();
        let mut g: Vec<f64> = (0..n).map(|i| self.nut.internal[i] * g_by_nu0[i]).collect();

        // omegaWallFunction: the wall cells' omega and G, the patches' values.
        let mut patches = Vec::new();
        let mut sn = Vec::new();
        for (pi, r) in self.omega_roles.iter().enumerate() {
            let (Some(Role::Omega { blended, beta1 }), Some(Role::Nut(nw, _))) =
                (r, &self.nut_roles[pi])
            else {
                continue;
            };
            let p = &mesh.patches[pi];
            flow.u.patches[pi].sn_grad(p, &flow.u.internal, &mut sn);
            patches.push(OmegaPatch {
                patch: pi,
                blended: *blended,
                beta1: *beta1,
                nut: *nw,
                nut_w: &self.nut.patches[pi].value,
                mag_grad_u: sn.iter().map(|v| v.norm()).collect(),
            });
        }
        let wall = wall_functions::omega_wall(mesh, &patches, &self.y_wall, &self.k.internal, nu);
        let mut slot = vec![usize::MAX; n];
        for (i, &cell) in wall.cells.iter().enumerate() {
            slot[cell] = i;
            g[cell] = wall.g[i];
            self.omega.internal[cell] = wall.epsilon[i];
        }
        for (pi, r) in self.omega_roles.iter().enumerate() {
            if matches!(r, Some(Role::Epsilon { .. } | Role::Omega { .. })) {
                let p = &mesh.patches[pi];
                for (i, cell) in p.face_cells.iter().enumerate() {
                    self.omega.patches[pi].value[i] = wall.epsilon[slot[*cell as usize]];
                }
            }
        }

        // CDkOmega, F1, F2.
        let gk = grad_with_patches(mesh, &self.k, self.schemes.grad_k)?;
        let go = grad_with_patches(mesh, &self.omega, self.schemes.grad_omega)?;
        let cd = |gk: &V3, go: &V3, om: f64| (2.0 * c.alpha_omega2) * gk.dot(go) / om;
        let cdko = self.per_face(
            mesh,
            &|i| cd(&gk.0[i], &go.0[i], self.omega.internal[i]),
            &|pi, i| cd(&gk.1[pi][i], &go.1[pi][i], self.omega.patches[pi].value[i]),
        );
        let f1f = |k: f64, om: f64, y: f64, cd: f64| {
            let cd_plus = cd.max(1.0e-10);
            let arg1 = ((1.0 / c.beta_star) * k.sqrt() / (om * y))
                .max(500.0 * nu / ((y * y) * om))
                .min((4.0 * c.alpha_omega2) * k / (cd_plus * (y * y)))
                .min(10.0);
            let a2 = arg1 * arg1;
            (a2 * a2).tanh()
        };
        let f1 = match &self.y {
            None => self.per_face(mesh, &|_| 1.0, &|_, _| 1.0),
            Some(y) => self.per_face(
                mesh,
                &|i| {
                    f1f(
                        self.k.internal[i],
                        self.omega.internal[i],
                        y.cells[i],
                        cdko.c[i],
                    )
                },
                &|pi, i| {
                    f1f(
                        self.k.patches[pi].value[i],
                        self.omega.patches[pi].value[i],
                        y.patches[pi][i],
                        cdko.b[pi][i],
                    )
                },
            ),
        };
        let f23 = self.f2(mesh, nu);
        let blend = |f: f64, a: f64, b: f64| f * (a - b) + b;

        // The omega equation.
        wall_functions::update_inlets(
            &mut self.omega,
            &self.omega_roles,
            mesh,
            flow.phi,
            flow.u,
            Some(&self.k),
            0.09,
        );
        let omega_old = self.omega.internal.clone();
        let d_omega = self.diffusivity(flow, &f1, (c.alpha_omega1, c.alpha_omega2), "DomegaEff");
        let gamma_f = fvc::interpolate_scalar(mesh, &d_omega, "DomegaEff");
        let mut m = transport(
            flow,
            &self.omega,
            &omega_old,
            None,
            self.schemes.div_omega,
            &gamma_f,
            self.schemes.lap_omega,
        )?;
        let om = &self.omega.internal;
        // alpha_c is 1 in the single-phase form (exactly: the products are unchanged).
        let a = |i: usize| flow.alpha(i);
        let gamma: Vec<f64> = f1.c.iter().map(|f| blend(*f, c.gamma1, c.gamma2)).collect();
        let beta: Vec<f64> = f1.c.iter().map(|f| blend(*f, c.beta1, c.beta2)).collect();
        let su: Vec<f64> = (0..n)
            .map(|i| {
                let lim = (c.c1 / c.a1)
                    * c.beta_star
                    * om[i]
                    * (c.a1 * om[i]).max(c.b1 * f23.c[i] * s2.c[i].sqrt());
                if self.wilcox {
                    a(i) * gamma[i] * g_by_nu0[i]
                } else {
                    a(i) * gamma[i] * g_by_nu0[i].min(lim)
                }
            })
            .collect();
        m.add_explicit_rhs(mesh, &su);
        let susp: Vec<f64> = (0..n)
            .map(|i| (2.0 / 3.0) * a(i) * gamma[i] * div_u[i])
            .collect();
        fvm::add_su_sp(&mut m, mesh, &susp, om);
        let sp: Vec<f64> = (0..n).map(|i| a(i) * beta[i] * om[i]).collect();
        fvm::add_sp(&mut m, mesh, &sp);
        if !self.wilcox {
            let susp: Vec<f64> = (0..n)
                .map(|i| a(i) * (f1.c[i] - 1.0) * cdko.c[i] / om[i])
                .collect();
            fvm::add_su_sp(&mut m, mesh, &susp, om);
        }
        relax_equation(&mut m, mesh, flow, &self.omega);
        let values: Vec<f64> = wall.cells.iter().map(|&i| self.omega.internal[i]).collect();
        m.set_values(mesh, &wall.cells, &values, &mut self.omega.internal);
        solve_bounded(
            &mut m,
            mesh,
            &mut self.omega,
            self.omega_min,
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
            0.09,
        );
        let k_old = self.k.internal.clone();
        let d_k = self.diffusivity(flow, &f1, (c.alpha_k1, c.alpha_k2), "DkEff");
        let gamma_f = fvc::interpolate_scalar(mesh, &d_k, "DkEff");
        let mut m = transport(
            flow,
            &self.k,
            &k_old,
            None,
            self.schemes.div_k,
            &gamma_f,
            self.schemes.lap_k,
        )?;
        let (k, om) = (&self.k.internal, &self.omega.internal);
        let pk: Vec<f64> = (0..n)
            .map(|i| {
                if self.wilcox {
                    a(i) * g[i]
                } else {
                    a(i) * g[i].min((c.c1 * c.beta_star) * k[i] * om[i])
                }
            })
            .collect();
        m.add_explicit_rhs(mesh, &pk);
        let susp: Vec<f64> = (0..n).map(|i| (2.0 / 3.0) * a(i) * div_u[i]).collect();
        fvm::add_su_sp(&mut m, mesh, &susp, k);
        let sp: Vec<f64> = (0..n).map(|i| a(i) * c.beta_star * om[i]).collect();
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
        self.correct_nut(mesh, nu, flow.u, &s2);
        Ok(())
    }

    /// `(F1 (a - b) + b) nut + nu` on cells and patches (`(a, b)` the F1 = 1 and 0 values),
    /// times alpha_c in the phase-weighted form.
    fn diffusivity(
        &self,
        flow: &MeanFlow,
        f1: &Vol,
        (a, b): (f64, f64),
        name: &str,
    ) -> VolField<f64> {
        let nu = flow.nu;
        let mut d = self.nut.clone();
        d.name = name.into();
        for (x, f) in d.internal.iter_mut().zip(&f1.c) {
            *x = (f * (a - b) + b) * *x + nu;
        }
        for (p, fb) in d.patches.iter_mut().zip(&f1.b) {
            for (x, f) in p.value.iter_mut().zip(fb) {
                *x = (f * (a - b) + b) * *x + nu;
            }
            if !matches!(p.bc, Bc::Empty | Bc::Cyclic) {
                p.bc = Bc::Calculated;
            }
        }
        if let Some(ph) = &flow.phase {
            super::k_epsilon::weight_by_alpha(&mut d, ph.alpha);
        }
        d
    }

    /// Writes k, omega and nut with their wall functions' types.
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
                (&self.omega, &self.omega_roles),
                (&self.nut, &self.nut_roles),
            ],
        )
    }
}

/// `2 |symm(A)|^2` of the velocity gradient on cells and patch faces (1/s^2).
fn s2_of(mesh: &FvMesh, g: &[Matrix3<f64>], gb: &[Vec<Matrix3<f64>>]) -> Vol {
    let f = |a: &Matrix3<f64>| {
        let mut sum = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                let s = 0.5 * (a[(i, j)] + a[(j, i)]);
                sum += s * s;
            }
        }
        2.0 * sum
    };
    Vol {
        c: g.iter().map(f).collect(),
        b: mesh
            .patches
            .iter()
            .zip(gb)
            .map(|(p, v)| {
                if p.is_empty_patch() {
                    Vec::new()
                } else {
                    v.iter().map(f).collect()
                }
            })
            .collect(),
    }
}

/// `fvc::grad(psi)` on cells and patch faces: on a patch the face cell's gradient with its normal
/// part replaced by the patch's normal gradient (v1912's gaussGrad boundary correction; coupled
/// patches interpolate the two sides).
#[allow(clippy::type_complexity)]
fn grad_with_patches(
    mesh: &FvMesh,
    psi: &VolField<f64>,
    scheme: GradScheme,
) -> FoamResult<(Vec<V3>, Vec<Vec<V3>>)> {
    let g = crate::fv::grad::scalar(mesh, psi, scheme)?;
    let mut sn = Vec::new();
    let gb = mesh
        .patches
        .iter()
        .enumerate()
        .map(|(pi, p)| {
            if p.is_empty_patch() {
                return Vec::new();
            }
            if let Some(v) = fvc::coupled_face_values(p, &g) {
                return v;
            }
            psi.patches[pi].sn_grad(p, &psi.internal, &mut sn);
            (0..p.size)
                .map(|i| {
                    let gc = g[p.face_cells[i] as usize];
                    let nf = p.nf[i];
                    gc + nf * (sn[i] - nf.dot(&gc))
                })
                .collect()
        })
        .collect();
    Ok((g, gb))
}

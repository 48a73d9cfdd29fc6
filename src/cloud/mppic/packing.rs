//! The MPPIC correction passes of v1912's `MPPICCloud::motion`, after the linear track: damping,
//! packing (`explicit`, or `implicit` with its volume-fraction equation) and isotropy.
//!
//! One step, in v1912's order (forces off in every correction pass):
//!
//! 1. damping (if any): update the averages, compute each parcel's `UCorrect`, move every parcel by
//!    it (`Motion::move_corrected`, v1912's `tpCorrectTrack`);
//! 2. packing (if any): the same with the packing model's correction;
//! 3. isotropy (if any): update the averages, redistribute the velocities (no move).
//!
//! The implicit packing model solves, on the carrier mesh, for the particle volume fraction
//! `alpha` (field `<cloud>:alpha`, zero-gradient patches):
//!
//! ```text
//! ddt(alpha) - ddt(alpha*) - laplacian(Gamma_f, alpha) [+ div(phiG, alpha)] = 0
//! alpha* = max(theta, alphaMin), rho = max(rho average, rhoMin), tau' = d tau / d alpha (alpha*, rho)
//! Gamma_f = (dt tau' / rho)_f,  phiG = dt (g . S_f) (1 - rho_c / rho)_f   (applyGravity)
//! ```
//!
//! with the case's `ddt(<cloud>:alpha)` (Euler), `laplacian(tauPrimeByRhoAf,<cloud>:alpha)` and
//! `div(phiGByA,<cloud>:alpha)` schemes of `system/fvSchemes` and the `<cloud>:alpha` solver of
//! `system/fvSolution`. The face flux of the solved equation over `alpha_f` is the correction flux
//! (limited by the mean particle flux if `applyLimiting`); its reconstruction is the cell correction
//! velocity, and a parcel's correction blends the normal component linearly from the cell value at
//! the cell centre to the face-flux velocity on its tet's face.

use std::f64::consts::PI;

use nalgebra::Vector3;

use crate::case::Case;
use crate::case::schemes::{DdtScheme, Interp, LaplacianScheme};
use crate::field::{Bc, FvMesh, SurfaceField, VolField};
use crate::foam::{Dims, FoamError, FoamResult};
use crate::fv::{fvc, fvm};
use crate::linalg::{SolverControls, SolverPerformance};

use super::averaging::AveragingMesh;
use super::closures::StressModel;
use super::models::{
    Averages, DampingModel, GaussSampler, IsotropyModel, MppicSettings, PackingModel,
    explicit_correction, one_by_tau_average, relaxation_damping_correction, stochastic_isotropy,
    stress_average,
};
use crate::cloud::fraction::volume_fraction;
use crate::cloud::motion::track::TrackStats;
use crate::cloud::motion::{Fates, Motion, MoveScratch};
use crate::cloud::parcels::Parcels;
use crate::cloud::random::Rand48;
use crate::coarse::SizeSmoother;

/// The cell-based particle volume fraction v1912's packing model starts from (`theta`): per cell,
/// the sum of n (pi/6) d^3 over its parcels (in parcel order), divided by the cell volume.
pub fn theta(p: &Parcels, cell_volumes: &[f64]) -> Vec<f64> {
    let mut t = vec![0.0; cell_volumes.len()];
    for i in 0..p.len() {
        let d = p.d[i];
        t[p.cell[i]] += p.n_particle[i] * (PI / 6.0 * (d * d * d));
    }
    for (x, v) in t.iter_mut().zip(cell_volumes) {
        *x /= v;
    }
    t
}

/// Dimensionless dimensions set.
fn dimless() -> Dims {
    Dims::Numeric(vec![0.0; 7])
}

/// A scalar cell field with zero-gradient patches (the implicit model's fields), cyclic on cyclic
/// patches (v1912's zeroGradient field takes the constraint type there).
fn zero_gradient_field(fv: &FvMesh, name: &str, cells: Vec<f64>) -> VolField<f64> {
    let mut f = VolField::uniform(
        fv,
        name,
        dimless(),
        0.0,
        fv.patches
            .iter()
            .map(|p| {
                if p.coupling.is_some() {
                    Bc::Cyclic
                } else {
                    Bc::ZeroGradient
                }
            })
            .collect(),
    );
    f.internal = cells;
    f.correct_boundary_conditions(fv);
    f
}

/// What the implicit packing model computed in one step (kept for tests and diagnostics).
#[derive(Clone, Debug)]
pub struct ImplicitFields {
    /// The solved volume fraction `<cloud>:alpha`, cell values.
    pub alpha: Vec<f64>,
    /// The correction flux `<cloud>:phiCorrect` (m^3/s): internal faces and patches.
    pub phi_correct: SurfaceField,
    /// The gravity flux `phiGByA` (m^3/s), zero without `applyGravity`.
    pub phi_g: SurfaceField,
    /// The reconstructed correction velocity `<cloud>:uCorrect` (m/s), per cell.
    pub u_correct: Vec<Vector3<f64>>,
}

/// The implicit packing model's settings resolved against the case, and its state between steps.
#[derive(Clone, Debug)]
pub struct ImplicitPacking {
    stress: StressModel,
    alpha_min: f64,
    rho_min: f64,
    apply_limiting: bool,
    apply_gravity: bool,
    /// Gravity (m/s^2), used by `applyGravity` whether or not the gravity force is on.
    g: Vector3<f64>,
    /// `<cloud>:alpha`.
    name: String,
    controls: SolverControls,
    div_scheme: Interp,
    laplacian_scheme: LaplacianScheme,
    /// The old-time value of `<cloud>:alpha`: v1912 keeps the previous step's solution (at the
    /// first step, theta at start-up). It cancels in exact arithmetic; it is kept so that the source
    /// is summed as v1912 sums it.
    alpha_old: Vec<f64>,
}

impl ImplicitPacking {
    /// Resolves the model for cloud `cloud` of `case` on `fv`: schemes from `system/fvSchemes`,
    /// solver controls from `system/fvSolution` (entry `<cloud>:alpha`), `theta0` the start-up
    /// volume fraction ([`theta`] of the parcels read at the start).
    pub fn new(
        model: &PackingModel,
        case: &Case,
        cloud: &str,
        fv: &FvMesh,
        theta0: Vec<f64>,
    ) -> FoamResult<ImplicitPacking> {
        let name = format!("{cloud}:alpha");
        let g = case.g;
        let schemes = case.schemes()?;
        let mut solution = case.solution()?.clone();
        let areas: Vec<[f64; 3]> = fv.sf[..fv.n_internal]
            .iter()
            .map(|s| [s.x, s.y, s.z])
            .collect();
        solution.set_face_weights(std::sync::Arc::from(crate::linalg::face_area_pair_weights(
            &areas,
        )));
        let controls = solution.solver(&name)?;
        let ddt_key = format!("ddt({name})");
        if schemes.ddt(&ddt_key)? != DdtScheme::Euler {
            let (_, pos) = schemes.lookup("ddtSchemes", &ddt_key)?;
            return Err(FoamError::at(
                &pos,
                format!(
                    "'{ddt_key}': the implicit packing model is implemented with the Euler ddt \
                     scheme only; accepted: Euler"
                ),
            ));
        }
        // v1912 interpolates two computed fields with the interpolation scheme of their names.
        for key in [
            format!("interpolate(((deltaT*{cloud}:tauPrime)|{cloud}:rho))"),
            format!("interpolate((1-(rho|{cloud}:rho)))"),
        ] {
            if schemes.interpolation(&key)? != Interp::Linear {
                return Err(FoamError::msg(format!(
                    "'{key}': the implicit packing model needs linear interpolation"
                )));
            }
        }
        let div_scheme = schemes.div(&format!("div(phiGByA,{name})"))?;
        let laplacian_scheme = schemes.laplacian(&format!("laplacian(tauPrimeByRhoAf,{name})"))?;
        Self::from_parts(
            model,
            name,
            controls,
            div_scheme,
            laplacian_scheme,
            g,
            theta0,
        )
    }

    /// The model from resolved parts: field name `name`, its solver `controls`, the convection
    /// scheme of the gravity flux and the laplacian scheme, gravity `g` (m/s^2) and the start-up
    /// volume fraction per cell.
    pub fn from_parts(
        model: &PackingModel,
        name: String,
        controls: SolverControls,
        div_scheme: Interp,
        laplacian_scheme: LaplacianScheme,
        g: Vector3<f64>,
        theta0: Vec<f64>,
    ) -> FoamResult<ImplicitPacking> {
        let PackingModel::Implicit {
            stress,
            alpha_min,
            rho_min,
            apply_limiting,
            apply_gravity,
        } = model
        else {
            return Err(FoamError::msg(
                "ImplicitPacking needs packingModel implicit",
            ));
        };
        Ok(ImplicitPacking {
            stress: stress.clone(),
            alpha_min: *alpha_min,
            rho_min: *rho_min,
            apply_limiting: *apply_limiting,
            apply_gravity: *apply_gravity,
            g,
            name,
            controls,
            div_scheme,
            laplacian_scheme,
            alpha_old: theta0,
        })
    }

    /// v1912's `cacheFields(true)`: solves the volume-fraction equation from `theta` (this step's
    /// cell volume fraction) and the averages `avg`, with carrier density `rho_c` (kg/m^3) and
    /// time step `dt` (s). Returns the fields and the solver's performance.
    pub fn solve(
        &mut self,
        fv: &FvMesh,
        theta: &[f64],
        avg: &Averages,
        rho_c: &VolField<f64>,
        dt: f64,
    ) -> FoamResult<(ImplicitFields, SolverPerformance)> {
        let nc = fv.n_cells;
        if theta.len() != nc || self.alpha_old.len() != nc {
            return Err(FoamError::msg(format!(
                "implicit packing: {} volume fractions ({} old) for {nc} cells",
                theta.len(),
                self.alpha_old.len()
            )));
        }
        let alpha_star: Vec<f64> = theta.iter().map(|t| t.max(self.alpha_min)).collect();
        let mut alpha = zero_gradient_field(fv, &self.name, alpha_star.clone());
        let rho_cells: Vec<f64> = avg
            .rho
            .cell_values()
            .iter()
            .map(|r| r.max(self.rho_min))
            .collect();
        let rho = zero_gradient_field(fv, "rho", rho_cells);
        let u_sqr = avg.u_sqr.cell_values();
        let mut tau_prime = Vec::with_capacity(nc);
        for c in 0..nc {
            let d = self
                .stress
                .d_tau_d_alpha(alpha_star[c], rho.internal[c], u_sqr[c])
                .ok_or_else(|| {
                    FoamError::msg(
                        "the implicit packing model needs a stress model with d tau / d alpha",
                    )
                })?;
            tau_prime.push(d);
        }
        let tau_prime = zero_gradient_field(fv, "tauPrime", tau_prime);

        // Gamma = (dt tau' / rho)_f; the patch values of the computed cell field are those of its
        // zero-gradient operands.
        let mut gamma_cells = zero_gradient_field(fv, "gamma", vec![0.0; nc]);
        for c in 0..nc {
            gamma_cells.internal[c] = dt * tau_prime.internal[c] / rho.internal[c];
        }
        for (pi, pf) in gamma_cells.patches.iter_mut().enumerate() {
            for (i, v) in pf.value.iter_mut().enumerate() {
                *v = dt * tau_prime.patches[pi].value[i] / rho.patches[pi].value[i];
            }
        }
        let gamma = fvc::interpolate_scalar(fv, &gamma_cells, "tauPrimeByRhoAf");

        // phiG = dt (g . S_f) (1 - rho_c/rho)_f.
        let mut phi_g = SurfaceField::zeros(fv, "phiGByA", dimless(), true);
        if self.apply_gravity {
            let mut buoy = zero_gradient_field(fv, "buoyancy", vec![0.0; nc]);
            for c in 0..nc {
                buoy.internal[c] = 1.0 - rho_c.internal[c] / rho.internal[c];
            }
            for (pi, pf) in buoy.patches.iter_mut().enumerate() {
                for (i, v) in pf.value.iter_mut().enumerate() {
                    *v = 1.0 - rho_c.patches[pi].value[i] / rho.patches[pi].value[i];
                }
            }
            let bf = fvc::interpolate_scalar(fv, &buoy, "buoyancy");
            let g = self.g;
            let gs = |s: &Vector3<f64>| g.x * s.x + g.y * s.y + g.z * s.z;
            for f in 0..fv.n_internal {
                phi_g.internal[f] = dt * gs(&fv.sf[f]) * bf.internal[f];
            }
            for (pi, p) in fv.patches.iter().enumerate() {
                for i in 0..phi_g.patches[pi].len() {
                    phi_g.patches[pi][i] = dt * gs(&fv.sf[p.start + i]) * bf.patches[pi][i];
                }
            }
        }

        // ddt(alpha) - ddt(alpha*) - laplacian(Gamma, alpha) [+ div(phiG, alpha)].
        let mut m = fvm::ddt_euler(fv, &self.alpha_old, dt);
        let rdt = 1.0 / dt;
        // fvc::ddt(alpha*) moved to the source: V rdt (alpha* - alpha_old).
        for (((s, v), a), o) in m
            .source
            .iter_mut()
            .zip(&fv.v)
            .zip(&alpha_star)
            .zip(&self.alpha_old)
        {
            *s += v * (rdt * (a - o));
        }
        let lap = fvm::laplacian(fv, fvm::Gamma::Faces(&gamma), &alpha, self.laplacian_scheme)?;
        m.add_scaled(&lap, -1.0);
        if self.apply_gravity {
            let div = fvm::div(fv, &phi_g, &alpha, self.div_scheme)?;
            m.add_scaled(&div, 1.0);
        }
        let perf = m
            .solve(fv, &mut alpha, &self.controls)?
            .into_iter()
            .next()
            .ok_or_else(|| FoamError::msg(format!("no solve for {}", self.name)))?;
        self.alpha_old.clone_from(&alpha.internal);

        // phiCorrect = flux / alpha_f.
        let (mut fi, mut fb) = m.flux(fv, &alpha);
        let alpha_f = fvc::interpolate_scalar(fv, &alpha, "alphaf");
        for (x, a) in fi.iter_mut().zip(&alpha_f.internal) {
            *x /= a;
        }
        for (pf, pa) in fb.iter_mut().zip(&alpha_f.patches) {
            for (x, a) in pf.iter_mut().zip(pa) {
                *x /= a;
            }
        }
        if self.apply_limiting {
            // The mean particle flux, with zero velocity on every patch (v1912's fixed-value
            // cloud velocity field).
            let ub = avg.u.cell_values();
            let sub = self.apply_gravity;
            if sub {
                for (x, g) in fi.iter_mut().zip(&phi_g.internal) {
                    *x -= g;
                }
                for (pf, pg) in fb.iter_mut().zip(&phi_g.patches) {
                    for (x, g) in pf.iter_mut().zip(pg) {
                        *x -= g;
                    }
                }
            }
            for (f, corr) in fi.iter_mut().enumerate() {
                let (o, n) = (fv.owner[f] as usize, fv.neighbour[f] as usize);
                let w = fv.weights[f];
                let uf = ub[o] * w + ub[n] * (1.0 - w);
                let phi_u = uf.dot(&fv.sf[f]);
                if phi_u * *corr < 0.0 {
                    // A correction against the mean flux is kept whole.
                } else if *corr > 0.0 {
                    *corr = (*corr - phi_u).max(0.0);
                } else {
                    *corr = (*corr - phi_u).min(0.0);
                }
            }
            if sub {
                for (x, g) in fi.iter_mut().zip(&phi_g.internal) {
                    *x += g;
                }
                for (pf, pg) in fb.iter_mut().zip(&phi_g.patches) {
                    for (x, g) in pf.iter_mut().zip(pg) {
                        *x += g;
                    }
                }
            }
        }
        let u_correct = fvc::reconstruct(fv, &fi, &fb);
        let mut phi_correct = SurfaceField::zeros(fv, "phiCorrect", dimless(), true);
        phi_correct.internal = fi;
        phi_correct.patches = fb;
        Ok((
            ImplicitFields {
                alpha: alpha.internal,
                phi_correct,
                phi_g,
                u_correct,
            },
            perf,
        ))
    }
}

/// The implicit model's correction (m/s) of a parcel in `cell`, in the tet of face `tet_face`,
/// with barycentric cell-centre weight `y0`: the cell's correction velocity, its normal component
/// blended linearly towards the face-flux velocity `phi_f/|S_f|` as the parcel nears the face.
pub fn implicit_correction(
    fv: &FvMesh,
    fields: &ImplicitFields,
    cell: usize,
    tet_face: usize,
    y0: f64,
) -> Vector3<f64> {
    let u = fields.u_correct[cell];
    let s = fv.sf[tet_face];
    let mag = s.norm();
    let n = s / mag;
    // A face of an `empty` patch holds no flux value (v1912 indexes its zero-size patch field
    // there; not checked against it); 0 only removes the out-of-plane part of the correction.
    let phi = if tet_face < fv.n_internal {
        fields.phi_correct.internal[tet_face]
    } else {
        fv.patches
            .iter()
            .enumerate()
            .find(|(_, p)| tet_face >= p.start && tet_face < p.start + p.size)
            .and_then(|(pi, p)| fields.phi_correct.patches[pi].get(tet_face - p.start))
            .copied()
            .unwrap_or(0.0)
    };
    u + n * (1.0 - y0) * (phi / mag - u.dot(&n))
}

/// The correction passes of one MPPIC cloud with their state between steps (the averages, the
/// Gaussian sampler of stochastic isotropy, the implicit model's old volume fraction).
#[derive(Clone, Debug)]
pub struct CorrectionPasses {
    settings: MppicSettings,
    avg: Averages,
    gauss: GaussSampler,
    implicit: Option<ImplicitPacking>,
    u_corr: Vec<Vector3<f64>>,
    order: Vec<usize>,
    /// The smoothed volume fraction of the last averages' update (coarse graining).
    smoothed: Vec<f64>,
    /// The implicit model's fields of the last step (`None` before the first, or without it).
    pub last_implicit: Option<ImplicitFields>,
}

/// What the correction passes carry from one step to the next beyond the parcels and the cloud's
/// stream, for coarsefoam's state file (v1912 writes neither: its restart starts the sampler empty
/// and the implicit model's old volume fraction from the parcels read).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PassesState {
    /// The Gaussian sampler of stochastic isotropy: a held second sample, and its value.
    pub gauss: Option<(bool, f64)>,
    /// The implicit packing model's old volume fraction, per cell.
    pub alpha_old: Option<Vec<f64>>,
}

impl CorrectionPasses {
    /// The state to write for an exact restart.
    pub fn state(&self) -> PassesState {
        PassesState {
            gauss: Some(self.gauss.state()),
            alpha_old: self.implicit.as_ref().map(|m| m.alpha_old.clone()),
        }
    }

    /// Continues from a written [`PassesState`] (what it does not hold stays as at a fresh start).
    /// An old volume fraction of another length than the mesh's cells is refused.
    pub fn restore(&mut self, s: PassesState) -> FoamResult<()> {
        if let Some((cached, x)) = s.gauss {
            self.gauss = GaussSampler::from_state(cached, x);
        }
        if let (Some(m), Some(a)) = (self.implicit.as_mut(), s.alpha_old) {
            if a.len() != m.alpha_old.len() {
                return Err(FoamError::msg(format!(
                    "implicitAlphaOld: {} values for {} cells",
                    a.len(),
                    m.alpha_old.len()
                )));
            }
            m.alpha_old = a;
        }
        Ok(())
    }

    /// Prepares the passes of `settings` for cloud `cloud` of `case`: `parcels` are those read at
    /// the start (v1912 starts the implicit model's old volume fraction from them). Takes the case's
    /// gravity, fvSchemes and fvSolution if the implicit packing model is selected.
    pub fn new(
        settings: &MppicSettings,
        am: &AveragingMesh,
        fv: &FvMesh,
        parcels: &Parcels,
        case: &Case,
        cloud: &str,
    ) -> FoamResult<CorrectionPasses> {
        let implicit = match &settings.packing {
            Some(m @ PackingModel::Implicit { .. }) => Some(ImplicitPacking::new(
                m,
                case,
                cloud,
                fv,
                theta(parcels, &fv.v),
            )?),
            _ => None,
        };
        Ok(CorrectionPasses {
            settings: settings.clone(),
            avg: Averages::new(am),
            gauss: GaussSampler::default(),
            implicit,
            u_corr: Vec::new(),
            order: Vec::new(),
            smoothed: Vec::new(),
            last_implicit: None,
        })
    }

    /// Updates the averages from the parcels `p`; with coarse graining the volume fraction is the
    /// smoothed one (kept in `self.smoothed` for the implicit model), not the parcels' deposits.
    fn update_averages(
        avg: &mut Averages,
        smoothed: &mut Vec<f64>,
        am: &AveragingMesh,
        fv: &FvMesh,
        p: &Parcels,
        coarse: Option<&mut SizeSmoother>,
    ) -> FoamResult<()> {
        let Some(c) = coarse else {
            avg.update(am, p);
            return Ok(());
        };
        smoothed.resize(fv.n_cells, 0.0);
        volume_fraction(Some(c), p, None, &fv.v, smoothed)?;
        avg.update_with(am, p, Some(smoothed))
            .map_err(|e| FoamError::msg(format!("MPPIC with coarse graining: {e}")))
    }

    /// Removes the parcels a pass lost (escaped through a patch).
    fn drop_lost(p: &mut Parcels, keep: &[bool]) {
        if keep.iter().any(|k| !k) {
            p.retain(keep);
        }
    }

    /// v1912's `MPPICCloud::motion` after the linear track: damping, packing and isotropy, in that
    /// order, on the parcels `p` moved by `motion` (its forces are off in the passes) over `dt`
    /// (s). `fv` is the carrier mesh and `rho_c` the carrier density (kg/m^3; used by implicit
    /// packing's gravity flux); stochastic isotropy draws from the cloud's stream `rnd`, in v1912's
    /// parcel order (injection order, `origId`) in v1912 mode. `keep`, `fates`, `stats`,
    /// `scratch` as in [`Motion::move_all`]; lost parcels are removed, and `keep` is left all true
    /// for the parcels that remain. Returns the performance of the implicit model's solve, if any,
    /// for the log (v1912 prints it before the cloud summary).
    #[allow(clippy::too_many_arguments)]
    pub fn correction_passes(
        &mut self,
        p: &mut Parcels,
        motion: &mut Motion,
        am: &AveragingMesh,
        fv: &FvMesh,
        dt: f64,
        rho_c: &VolField<f64>,
        rnd: &mut Rand48,
        keep: &mut Vec<bool>,
        fates: &mut Fates,
        stats: &mut TrackStats,
        scratch: &mut MoveScratch,
        mut coarse: Option<&mut SizeSmoother>,
    ) -> FoamResult<Option<SolverPerformance>> {
        let mut perf = None;
        let update =
            |avg: &mut Averages, sm: &mut Vec<f64>, p: &Parcels, c: Option<&mut SizeSmoother>| {
                Self::update_averages(avg, sm, am, fv, p, c)
            };
        if let Some(DampingModel::Relaxation { time_scale }) = &self.settings.damping {
            update(&mut self.avg, &mut self.smoothed, p, coarse.as_deref_mut())?;
            let obt = one_by_tau_average(am, &self.avg, time_scale);
            self.u_corr.clear();
            for i in 0..p.len() {
                let du = relaxation_damping_correction(am, &self.avg, &obt, p, i, dt);
                self.u_corr.push(du);
            }
            motion
                .move_corrected(p, dt, &self.u_corr, keep, fates, stats, scratch)
                .map_err(|e| FoamError::msg(format!("relaxation damping correction: {e}")))?;
            Self::drop_lost(p, keep);
        }
        if let Some(model) = &self.settings.packing {
            update(&mut self.avg, &mut self.smoothed, p, coarse.as_deref_mut())?;
            self.u_corr.clear();
            match model {
                PackingModel::Explicit { stress, limiting } => {
                    let tau = stress_average(am, &self.avg, stress);
                    for i in 0..p.len() {
                        let du = explicit_correction(am, &self.avg, &tau, limiting, p, i, dt);
                        self.u_corr.push(du);
                    }
                }
                PackingModel::Implicit { .. } => {
                    let Some(imp) = self.implicit.as_mut() else {
                        return Err(FoamError::msg("implicit packing was not prepared"));
                    };
                    let th = if coarse.is_some() {
                        self.smoothed.clone()
                    } else {
                        theta(p, &fv.v)
                    };
                    let (fields, sp) = imp.solve(fv, &th, &self.avg, rho_c, dt)?;
                    perf = Some(sp);
                    for i in 0..p.len() {
                        let du = implicit_correction(
                            fv,
                            &fields,
                            p.cell[i],
                            p.tet_face[i],
                            p.coords[i][0],
                        );
                        self.u_corr.push(du);
                    }
                    self.last_implicit = Some(fields);
                }
            }
            let smoothed = coarse.is_some();
            let what = match model {
                PackingModel::Explicit { .. } => "explicit",
                PackingModel::Implicit { .. } => "implicit",
            };
            motion
                .move_corrected(p, dt, &self.u_corr, keep, fates, stats, scratch)
                .map_err(|e| {
                    // The fraction the pass read: smoothed with coarse graining.
                    let th = if smoothed {
                        self.smoothed.clone()
                    } else {
                        theta(p, &fv.v)
                    };
                    let (c, t) =
                        th.iter()
                            .enumerate()
                            .fold(
                                (0, f64::NEG_INFINITY),
                                |m, (c, &t)| if t > m.1 { (c, t) } else { m },
                            );
                    // At a volume fraction of 1 the stress models' denominators are at their
                    // floor (HarrisCrighton: max(alphaPacked - alpha, eps (1 - alpha), SMALL)).
                    let singular = if t >= 1.0 {
                        ", where the particle stress is singular (more solid than space)"
                    } else {
                        ""
                    };
                    FoamError::msg(format!(
                        "{what} packing correction (the parcels' volume fraction reaches {t:.4} \
                         in cell {c}{singular}): {e}"
                    ))
                })?;
            Self::drop_lost(p, keep);
        }
        if let Some(IsotropyModel::Stochastic { time_scale }) = &self.settings.isotropy {
            update(&mut self.avg, &mut self.smoothed, p, coarse)?;
            self.order.clear();
            self.order.extend(0..p.len());
            if motion.quirks.orig_id_order {
                // v1912's parcel list is in injection order in a serial run; the draws follow it.
                self.order.sort_unstable_by_key(|&i| p.orig_id[i]);
            }
            stochastic_isotropy(
                am,
                &self.avg,
                time_scale,
                p,
                dt,
                rnd,
                &mut self.gauss,
                &self.order,
                motion.quirks.isotropy_draws_zyx,
            );
        }
        // Lost parcels are gone already: a caller that filters by `keep` afterwards keeps all.
        keep.clear();
        keep.resize(p.len(), true);
        Ok(perf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::schemes::SnGrad;
    use crate::cloud::motion::track::Tracker;
    use crate::cloud::mppic::averaging::AveragingKind;
    use crate::cloud::parcels::Parcel;
    use crate::linalg::{Smoother, SolverKind};
    use crate::mesh::Geometry;
    use crate::mesh::boxmesh::box_mesh;

    const HC: StressModel = StressModel::HarrisCrighton {
        alpha_packed: 0.6,
        p_solid: 10.0,
        beta: 2.0,
        eps: 1e-2,
    };

    fn model(apply_gravity: bool, apply_limiting: bool) -> PackingModel {
        PackingModel::Implicit {
            stress: HC,
            alpha_min: 1e-4,
            rho_min: 1.0,
            apply_limiting,
            apply_gravity,
        }
    }

    fn packing(m: &PackingModel, nc: usize) -> ImplicitPacking {
        let controls = SolverControls::new(SolverKind::Smooth {
            smoother: Smoother::SymGaussSeidel,
            n_sweeps: 1,
        })
        .with_tolerance(1e-15, 0.0);
        ImplicitPacking::from_parts(
            m,
            "kinematicCloud:alpha".into(),
            controls,
            Interp::Linear,
            LaplacianScheme {
                gamma: Interp::Linear,
                sn_grad: SnGrad::Corrected,
                grad: crate::case::schemes::GradScheme::GaussLinear,
            },
            Vector3::new(0.0, 0.0, -9.81),
            vec![0.0; nc],
        )
        .expect("implicit model")
    }

    /// A column of `n` unit cells along z, and parcels at rest: `per_cell[c]` parcels of 1 mm in
    /// cell `c`, 1e7 particles each, spread over the cell.
    fn column(
        n: usize,
        per_cell: &[usize],
    ) -> (
        crate::mesh::PolyMesh,
        Geometry,
        impl Fn(&Tracker) -> Parcels,
    ) {
        let m = box_mesh([1, 1, n], [1.0, 1.0, n as f64]);
        let g = Geometry::new(&m);
        let counts = per_cell.to_vec();
        let make = move |tr: &Tracker| {
            let mut p = Parcels::default();
            let mut id = 0;
            for (c, &k) in counts.iter().enumerate() {
                for j in 0..k {
                    let f = (j as f64 + 0.5) / k as f64;
                    let x = Vector3::new(0.2 + 0.6 * f, 0.7 - 0.4 * f, c as f64 + 0.1 + 0.8 * f);
                    let b = tr.locate(x, None).expect("inside");
                    p.push(Parcel {
                        x,
                        coords: b.coords,
                        cell: b.cell,
                        tet_face: b.tet_face,
                        tet_pt: b.tet_pt,
                        u: Vector3::zeros(),
                        d: 1e-3,
                        rho: 2500.0,
                        n_particle: 1e7,
                        type_id: -1,
                        orig_id: id,
                    });
                    id += 1;
                }
            }
            p
        };
        (m, g, make)
    }

    fn rho_c(fv: &FvMesh) -> VolField<f64> {
        VolField::uniform(
            fv,
            "rho",
            dimless(),
            1.2,
            fv.patches.iter().map(|_| Bc::Calculated).collect(),
        )
    }

    #[test]
    fn the_alpha_equation_conserves_volume() {
        // Unequal cells: the stress flux moves volume from the dense cells to the dilute ones.
        let (m, g, make) = column(5, &[60, 30, 10, 0, 5]);
        let tr = Tracker::new(&m, &g);
        let fv = FvMesh::new(&m, &g);
        let am = AveragingMesh::new(AveragingKind::Dual, &m, &g, tr.base_points()).expect("am");
        let p = make(&tr);
        let mut avg = Averages::new(&am);
        avg.update(&am, &p);
        let th = theta(&p, &fv.v);
        // 60 parcels of 1e7 particles of 1 mm in 1 m^3: alpha = 0.314.
        assert!((th[0] - 60.0 * 1e7 * (PI / 6.0 * 1e-9)).abs() < 1e-15);
        let dt = 0.01;
        for gravity in [false, true] {
            let mut imp = packing(&model(gravity, false), fv.n_cells);
            let (f, perf) = imp.solve(&fv, &th, &avg, &rho_c(&fv), dt).expect("solve");
            assert!(perf.converged, "{perf}");
            let star: Vec<f64> = th.iter().map(|t| t.max(1e-4)).collect();
            let before: f64 = star.iter().zip(&fv.v).map(|(a, v)| a * v).sum();
            let after: f64 = f.alpha.iter().zip(&fv.v).map(|(a, v)| a * v).sum();
            // Only the gravity flux crosses the walls: out through the bottom with the bottom
            // cell's alpha (zero gradient), in through the top with the top cell's. The equation
            // is V (alpha - alpha*)/dt + sum of face fluxes = 0.
            let out: f64 = f.phi_g.patches[0]
                .iter()
                .enumerate()
                .map(|(i, phi)| phi * f.alpha[fv.patches[0].face_cells[i] as usize])
                .sum();
            assert!(
                (after - before + dt * out).abs() < 1e-13 * before,
                "gravity {gravity}: {before} -> {after}, boundary outflow {out}"
            );
            assert_ne!(
                f.alpha, star,
                "gravity {gravity}: the equation moved volume"
            );
            // The correction flux times alpha_f is the equation's own face flux: cell by cell,
            // V (alpha - alpha*)/dt plus its net outflow vanishes.
            let mut res: Vec<f64> = (0..fv.n_cells)
                .map(|c| fv.v[c] * (f.alpha[c] - star[c]) / dt)
                .collect();
            for face in 0..fv.n_internal {
                let (o, n) = (fv.owner[face] as usize, fv.neighbour[face] as usize);
                let w = fv.weights[face];
                let flux = f.phi_correct.internal[face] * (w * f.alpha[o] + (1.0 - w) * f.alpha[n]);
                res[o] += flux;
                res[n] -= flux;
            }
            for (i, c) in fv.patches[0].face_cells.iter().enumerate() {
                res[*c as usize] += f.phi_correct.patches[0][i] * f.alpha[*c as usize];
            }
            for (c, r) in res.iter().enumerate() {
                assert!(r.abs() < 1e-12, "gravity {gravity}, cell {c}: residual {r}");
            }
            if !gravity {
                assert_eq!(out, 0.0);
                // The stress flux goes down the volume-fraction gradient: out of the densest cell.
                assert!(f.alpha[0] < star[0] && f.alpha[1] > star[1] - 1e-3);
                assert!(f.u_correct[0].z > 0.0, "{:?}", f.u_correct[0]);
            }
        }
    }

    #[test]
    fn a_uniform_alpha_below_packing_needs_no_correction() {
        let (m, g, make) = column(4, &[20, 20, 20, 20]);
        let tr = Tracker::new(&m, &g);
        let fv = FvMesh::new(&m, &g);
        let am = AveragingMesh::new(AveragingKind::Basic, &m, &g, tr.base_points()).expect("am");
        let p = make(&tr);
        let mut avg = Averages::new(&am);
        avg.update(&am, &p);
        let th = theta(&p, &fv.v);
        assert!(th.iter().all(|t| *t == th[0] && *t < 0.6), "{th:?}");
        for limiting in [false, true] {
            let mut imp = packing(&model(false, limiting), fv.n_cells);
            let (f, _) = imp.solve(&fv, &th, &avg, &rho_c(&fv), 1e-3).expect("solve");
            assert!(f.alpha.iter().all(|a| (a - th[0]).abs() < 1e-15 * th[0]));
            assert!(f.phi_correct.internal.iter().all(|x| x.abs() < 1e-18));
            for i in 0..p.len() {
                let du = implicit_correction(&fv, &f, p.cell[i], p.tet_face[i], p.coords[i][0]);
                assert!(du.norm() < 1e-15, "parcel {i}: {du}");
            }
        }
    }

    #[test]
    fn the_blend_reaches_the_face_flux_velocity_at_the_face() {
        let m = box_mesh([1, 1, 2], [1.0, 1.0, 2.0]);
        let g = Geometry::new(&m);
        let fv = FvMesh::new(&m, &g);
        let mut phi = SurfaceField::zeros(&fv, "phiCorrect", dimless(), true);
        phi.internal[0] = 0.3;
        for (i, v) in phi.patches[0].iter_mut().enumerate() {
            *v = -0.1 * (i as f64 + 1.0);
        }
        let u_cell = Vector3::new(0.05, -0.02, 0.1);
        let f = ImplicitFields {
            alpha: vec![0.1; 2],
            phi_correct: phi.clone(),
            phi_g: SurfaceField::zeros(&fv, "phiGByA", dimless(), true),
            u_correct: vec![u_cell; 2],
        };
        // Internal face 0 (between the two cells, area 1, normal +z) and every boundary face.
        let faces = std::iter::once((0usize, 0.3))
            .chain((0..fv.patches[0].size).map(|i| (fv.patches[0].start + i, phi.patches[0][i])));
        for (face, phi_f) in faces {
            let cell = if face < fv.n_internal {
                0
            } else {
                fv.patches[0].face_cells[face - fv.patches[0].start] as usize
            };
            let n = fv.sf[face] / fv.mag_sf[face];
            let at_face = implicit_correction(&fv, &f, cell, face, 0.0);
            assert!(
                (at_face.dot(&n) - phi_f / fv.mag_sf[face]).abs() < 1e-15,
                "face {face}"
            );
            let tangential = |v: Vector3<f64>| v - n * v.dot(&n);
            assert!((tangential(at_face) - tangential(u_cell)).norm() < 1e-15);
            assert_eq!(implicit_correction(&fv, &f, cell, face, 1.0), u_cell);
            // Halfway: the mean of the two normal components.
            let half = implicit_correction(&fv, &f, cell, face, 0.5);
            let mean = 0.5 * (u_cell.dot(&n) + phi_f / fv.mag_sf[face]);
            assert!((half.dot(&n) - mean).abs() < 1e-15, "face {face}");
        }
    }
}

//! The MPPIC sub-models of v1912 that act on the parcels after the linear track: the cloud
//! averages (`updateAverages`), packing (`explicit`; `implicit` is in `packing.rs`), damping
//! (`relaxation`) and isotropy (`stochastic`), with their dictionaries. `packing.rs` runs them as
//! v1912's correction passes.
//!
//! Dictionaries, in `subModels` of `constant/<cloud>Properties`:
//!
//! | selection | models | `<model>Coeffs` keys |
//! |---|---|---|
//! | `packingModel` | `none`, `explicit`, `implicit` | explicit: `particleStressModel`, `correctionLimitingMethod`; implicit: `alphaMin`, `rhoMin`, `applyLimiting`, `applyGravity`, `particleStressModel` |
//! | `dampingModel` | `none`, `relaxation` | `timeScaleModel` |
//! | `isotropyModel` | `none`, `stochastic` | `timeScaleModel` |
//!
//! The implicit model solves an equation for the volume fraction with the `kinematicCloud:alpha`
//! (`<cloud>:alpha`) entry of `system/fvSolution`, so that entry is required when it is selected.
//! A missing selection means `none` (v1912 requires the keys; accepting their absence is harmless).
//!
//! Every loop runs over the parcels in list order, sequentially, so results do not depend on the
//! thread count and follow v1912's order of deposits and random draws.

use nalgebra::Vector3;
use rayon::prelude::*;
use std::f64::consts::PI;

use crate::case::Case;
use crate::foam::{Dict, FoamError, FoamResult};

use super::averaging::{Average, AveragingMesh};
use super::closures::{CorrectionLimiting, StressModel, TimeScale, relaxation_correction};
use crate::cloud::motion::track::Bary;
use crate::cloud::parcels::Parcels;
use crate::cloud::random::Rand48;
use crate::constants::SMALL;

/// A packing model (`packingModel`).
#[derive(Clone, Debug, PartialEq)]
pub enum PackingModel {
    /// Stress gradient applied to parcels moving up the volume-fraction gradient.
    Explicit {
        /// `particleStressModel`.
        stress: StressModel,
        /// `correctionLimitingMethod`.
        limiting: CorrectionLimiting,
    },
    /// A volume-fraction equation whose flux gives the correction velocity.
    Implicit {
        /// `particleStressModel` (one with d tau / d alpha: not Lun).
        stress: StressModel,
        /// `alphaMin`: lower bound of the volume fraction in the equation.
        alpha_min: f64,
        /// `rhoMin` (kg/m^3): lower bound of the averaged particle density.
        rho_min: f64,
        /// `applyLimiting`: limit the correction flux by the mean particle flux.
        apply_limiting: bool,
        /// `applyGravity`: add the buoyancy-corrected gravity flux.
        apply_gravity: bool,
    },
}

/// A damping model (`dampingModel`).
#[derive(Clone, Debug, PartialEq)]
pub enum DampingModel {
    /// Relaxation of each parcel's velocity towards the mean over the collision time scale.
    Relaxation {
        /// `timeScaleModel`.
        time_scale: TimeScale,
    },
}

/// An isotropy model (`isotropyModel`).
#[derive(Clone, Debug, PartialEq)]
pub enum IsotropyModel {
    /// Random redistribution of the velocity fluctuation, then a correction conserving the mean and
    /// variance.
    Stochastic {
        /// `timeScaleModel`.
        time_scale: TimeScale,
    },
}

/// The MPPIC sub-models of a cloud; `None` for each one set to `none`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct MppicSettings {
    /// `packingModel`.
    pub packing: Option<PackingModel>,
    /// `dampingModel`.
    pub damping: Option<DampingModel>,
    /// `isotropyModel`.
    pub isotropy: Option<IsotropyModel>,
}

/// The word selected by `key` among `accepted`; `None` if the key is absent.
fn selection<'a>(sub: &'a Dict, key: &str, accepted: &[&str]) -> FoamResult<Option<&'a str>> {
    let Some(e) = sub.get(key) else {
        return Ok(None);
    };
    let w = sub.word(key)?;
    if accepted.contains(&w) {
        Ok(Some(w))
    } else {
        Err(FoamError::at(
            &e.pos,
            format!("unknown {key} '{w}'; accepted: {}", accepted.join(", ")),
        ))
    }
}

impl MppicSettings {
    /// True if no model is active (the correction passes are skipped).
    pub fn is_none(&self) -> bool {
        self.packing.is_none() && self.damping.is_none() && self.isotropy.is_none()
    }

    /// The selections in words, for the scene's log line (`packingModel implicit, dampingModel
    /// none, isotropyModel stochastic`).
    pub fn describe(&self) -> String {
        let packing = match &self.packing {
            None => "none",
            Some(PackingModel::Explicit { .. }) => "explicit",
            Some(PackingModel::Implicit { .. }) => "implicit",
        };
        let damping = if self.damping.is_some() {
            "relaxation"
        } else {
            "none"
        };
        let isotropy = if self.isotropy.is_some() {
            "stochastic"
        } else {
            "none"
        };
        format!("packingModel {packing}, dampingModel {damping}, isotropyModel {isotropy}")
    }

    /// Reads the three selections from `sub` (the cloud's `subModels`); `fv_solution_solvers` is the
    /// `solvers` dictionary of `system/fvSolution` (needed by the implicit packing model) and
    /// `cloud` the cloud's name (`kinematicCloud`).
    pub fn from_dict(
        sub: &Dict,
        cloud: &str,
        fv_solution_solvers: Option<&Dict>,
    ) -> FoamResult<MppicSettings> {
        let packing = match selection(sub, "packingModel", &["none", "explicit", "implicit"])? {
            Some("explicit") => {
                let c = sub.dict("explicitCoeffs")?;
                Some(PackingModel::Explicit {
                    stress: StressModel::read(c.dict("particleStressModel")?)?,
                    limiting: CorrectionLimiting::read(c.dict("correctionLimitingMethod")?)?,
                })
            }
            Some("implicit") => {
                let c = sub.dict("implicitCoeffs")?;
                let sd = c.dict("particleStressModel")?;
                let stress = StressModel::read(sd)?;
                if matches!(stress, StressModel::Lun { .. }) {
                    return Err(FoamError::at(
                        &sd.require("type")?.pos,
                        "the implicit packing model needs d tau / d alpha, which v1912's Lun stress \
                         model does not have; use HarrisCrighton or exponential, or packingModel explicit",
                    ));
                }
                let field = format!("{cloud}:alpha");
                let found = fv_solution_solvers.is_some_and(|s| s.get(&field).is_some());
                if !found {
                    let pos = &sub.require("packingModel")?.pos;
                    return Err(FoamError::at(
                        pos,
                        format!(
                            "packingModel implicit solves an equation for `{field}`: add a solver \
                             entry `{field}` (or a matching regex) to the solvers dictionary of \
                             system/fvSolution"
                        ),
                    ));
                }
                Some(PackingModel::Implicit {
                    stress,
                    alpha_min: c.scalar("alphaMin")?,
                    rho_min: c.scalar("rhoMin")?,
                    apply_limiting: c.switch("applyLimiting")?,
                    apply_gravity: c.switch("applyGravity")?,
                })
            }
            _ => None,
        };
        let damping = match selection(sub, "dampingModel", &["none", "relaxation"])? {
            Some("relaxation") => Some(DampingModel::Relaxation {
                time_scale: TimeScale::read(sub.dict("relaxationCoeffs")?.dict("timeScaleModel")?)?,
            }),
            _ => None,
        };
        let isotropy = match selection(sub, "isotropyModel", &["none", "stochastic"])? {
            Some("stochastic") => Some(IsotropyModel::Stochastic {
                time_scale: TimeScale::read(sub.dict("stochasticCoeffs")?.dict("timeScaleModel")?)?,
            }),
            _ => None,
        };
        Ok(MppicSettings {
            packing,
            damping,
            isotropy,
        })
    }

    /// As [`MppicSettings::from_dict`], with the case's fvSolution only if the implicit packing
    /// model is selected (its error is raised only then).
    pub fn read(sub: &Dict, cloud: &str, case: &Case) -> FoamResult<MppicSettings> {
        if sub.word("packingModel").ok() == Some("implicit") {
            let solvers = case.solution()?.dict.opt_dict("solvers")?;
            Self::from_dict(sub, cloud, solvers)
        } else {
            Self::from_dict(sub, cloud, None)
        }
    }
}

/// v1912's `Stochastic::sampleGauss`: Marsaglia's polar method with one cached value. The cache
/// flag starts set and the cached value at 0, so the first call returns 0 without drawing (a v1912
/// quirk kept for parity). One per cloud run (v1912: one per process).
#[derive(Clone, Debug)]
pub struct GaussSampler {
    cached: bool,
    x_cached: f64,
}

impl Default for GaussSampler {
    fn default() -> Self {
        GaussSampler {
            cached: true,
            x_cached: 0.0,
        }
    }
}

impl GaussSampler {
    /// The sampler's state between calls: whether a second sample is held, and its value.
    pub fn state(&self) -> (bool, f64) {
        (self.cached, self.x_cached)
    }

    /// A sampler in the state [`GaussSampler::state`] returned.
    pub fn from_state(cached: bool, x_cached: f64) -> GaussSampler {
        GaussSampler { cached, x_cached }
    }

    /// The next standard normal sample, drawing from `rnd` every other call.
    pub fn sample(&mut self, rnd: &mut Rand48) -> f64 {
        if self.cached {
            self.cached = false;
            return self.x_cached;
        }
        let (x, y, m) = loop {
            let x = 2.0 * rnd.sample01() - 1.0;
            let y = 2.0 * rnd.sample01() - 1.0;
            let m = x * x + y * y;
            if m < 1.0 && m != 0.0 {
                break (x, y, m);
            }
        };
        let f = (-2.0 * m.ln() / m).sqrt();
        self.x_cached = x * f;
        self.cached = true;
        y * f
    }
}

/// The barycentric state of parcel `i` (what the averaging methods read).
pub fn parcel_bary(p: &Parcels, i: usize) -> Bary {
    Bary {
        coords: p.coords[i],
        cell: p.cell[i],
        tet_face: p.tet_face[i],
        tet_pt: p.tet_pt[i],
        face: None,
        step_fraction: 0.0,
    }
}

/// Volume of one particle of diameter `d` (m^3): pi/6 d^3.
fn particle_volume(d: f64) -> f64 {
    PI / 6.0 * (d * d * d)
}

/// The cloud averages of v1912's MPPIC tracking data.
#[derive(Clone, Debug)]
pub struct Averages {
    /// Particle volume fraction.
    pub volume: Average<f64>,
    /// Mass-weighted particle density (kg/m^3).
    pub rho: Average<f64>,
    /// Mass-weighted particle velocity (m/s).
    pub u: Average<Vector3<f64>>,
    /// Mass-weighted squared velocity deviation (m^2/s^2).
    pub u_sqr: Average<f64>,
    /// Sum nV / sum nV^(2/3) (m): the "Sauter mean radius" of v1912 ((pi/6)^(1/3) d32).
    pub radius: Average<f64>,
    /// Collision frequency, sum n f^2 / sum n f (1/s).
    pub frequency: Average<f64>,
    /// Particle mass per unit volume (kg/m^3).
    pub mass: Average<f64>,
    scratch: UpdateScratch,
}

impl Averages {
    /// Zero averages on the mesh of `am`.
    pub fn new(am: &AveragingMesh) -> Averages {
        Averages {
            volume: Average::new(am),
            rho: Average::new(am),
            u: Average::new(am),
            u_sqr: Average::new(am),
            radius: Average::new(am),
            frequency: Average::new(am),
            mass: Average::new(am),
            scratch: UpdateScratch::default(),
        }
    }

    /// `updateAverages`: recomputes every average from the parcels, in v1912's order.
    pub fn update(&mut self, am: &AveragingMesh, p: &Parcels) {
        self.update_with(am, p, None)
            .expect("no volume fraction given: nothing to refuse");
    }

    /// [`Averages::update`], with the volume-fraction average replaced by the cell field `volume`
    /// if given (coarse graining's smoothed fraction) before the averages that read it (collision
    /// frequency; the time scales and stresses computed from these averages). The Sauter radius
    /// is still the ratio of the parcels' own deposits. Refused for `moment` averaging.
    pub fn update_with(
        &mut self,
        am: &AveragingMesh,
        p: &Parcels,
        volume_cells: Option<&[f64]>,
    ) -> Result<(), String> {
        let n = p.x.len();
        let sc = &mut self.scratch;
        sc.bary.clear();
        sc.bary.extend((0..n).map(|i| parcel_bary(p, i)));
        // Every average here is of the same kind (one averaging mesh): the parcel's triangle is
        // looked up once for the deposits and interpolations below (and by the passes that read
        // these averages before the parcels move again, see `Averages::parcel_tets`).
        sc.tris.clear();
        sc.tris
            .extend(sc.bary.iter().map(|b| self.volume.tri_of(am, b)));
        // Per-parcel values in v1912's order of operations, computed once for the loops below.
        sc.vol.clear();
        sc.vol.extend(p.d.iter().map(|&d| particle_volume(d)));
        sc.mass.clear();
        sc.mass
            .extend((0..n).map(|i| p.n_particle[i] * (p.rho[i] * sc.vol[i])));
        // vol^(2/3) per parcel: a pure function of the diameter, so kept from the last update
        // where the parcel at the same index has the same diameter (bit for bit).
        sc.w23_d.resize(n, f64::NAN);
        sc.w23.resize(n, 0.0);
        for (i, &v) in sc.vol.iter().enumerate() {
            if sc.w23_d[i].to_bits() != p.d[i].to_bits() {
                sc.w23_d[i] = p.d[i];
                sc.w23[i] = v.powf(2.0 / 3.0);
            }
        }
        let weight = sc.weight.get_or_insert_with(|| Average::<f64>::new(am));
        let Averages {
            volume,
            rho,
            u,
            u_sqr,
            radius,
            frequency,
            mass,
            ..
        } = self;
        let (bary, tris) = (&sc.bary[..], &sc.tris[..]);
        let (vol, pm, w23) = (&sc.vol[..], &sc.mass[..], &sc.w23[..]);

        // Each average receives its deposits in parcel order, whichever thread makes them, so the
        // sums are the same for any thread count. The radius weight reads nothing averaged: it is
        // deposited in the first sweep.
        let (set, ()) = rayon::join(
            || {
                volume.reset();
                rho.reset();
                mass.reset();
                weight.reset();
                let (mut dv, mut dr) = (volume.deposit(am), rho.deposit(am));
                let (mut dm, mut dw) = (mass.deposit(am), weight.deposit(am));
                for (i, (b, t)) in bary.iter().zip(tris).enumerate() {
                    dv.add(b, t, p.n_particle[i] * vol[i]);
                    dr.add(b, t, pm[i] * p.rho[i]);
                    dm.add(b, t, pm[i]);
                    dw.add(b, t, p.n_particle[i] * w23[i]);
                }
                volume.average(am);
                mass.average(am);
                rho.average_by(am, mass);
                // The radius starts as a copy of the volume fraction (v1912's assignment also
                // refreshes basic's gradient, which a copy already holds).
                radius.copy_from(volume);
                weight.average(am);
                if am.resyncs() {
                    radius.average_by(am, weight);
                } else {
                    radius.assigned_by(am, weight);
                }
                volume_cells.map_or(Ok(()), |c| volume.set_from_cells(am, c))
            },
            || {
                u.reset();
                let mut du = u.deposit(am);
                for (i, (b, t)) in bary.iter().zip(tris).enumerate() {
                    du.add(b, t, p.u[i] * pm[i]);
                }
            },
        );
        set?;
        u.average_by(am, mass);

        let (u, mass, volume, radius) = (&*u, &*mass, &*volume, &*radius);
        rayon::join(
            || {
                u_sqr.reset();
                let (vu, mut du2) = (u.values(am), u_sqr.deposit(am));
                for (i, (b, t)) in bary.iter().zip(tris).enumerate() {
                    let ub = vu.at(b, t);
                    du2.add(b, t, pm[i] * (p.u[i] - ub).norm_squared());
                }
                u_sqr.average_by(am, mass);
            },
            || {
                frequency.reset();
                weight.reset();
                let (va, vr, vu) = (volume.values(am), radius.values(am), u.values(am));
                let (mut df, mut dw) = (frequency.deposit(am), weight.deposit(am));
                for (i, (b, t)) in bary.iter().zip(tris).enumerate() {
                    let a = va.at(b, t);
                    let r = vr.at(b, t);
                    let ub = vu.at(b, t);
                    let s = 0.5 * p.d[i] + r;
                    let f = 0.75 * a / (r * r * r) * (s * s) * (p.u[i] - ub).norm();
                    df.add(b, t, p.n_particle[i] * f * f);
                    dw.add(b, t, p.n_particle[i] * f);
                }
                // v1912 divides by the frequency weight without finishing it first: on a cyclic
                // pair the weight is then one side's only; the default finishes it.
                if !am.resyncs() {
                    weight.average(am);
                }
                frequency.average_by(am, weight);
            },
        );
        sc.n_parcels = n;
        Ok(())
    }

    /// The parcels' tracking states and tet triangles of the last [`Averages::update`], for
    /// passes that read the averages at the same parcels (unchanged positions) and would
    /// otherwise look the triangles up again; `None` if `n` is not the number of parcels then.
    pub fn parcel_tets(&self, n: usize) -> Option<(&[Bary], &[[usize; 3]])> {
        let sc = &self.scratch;
        (sc.n_parcels == n && sc.bary.len() == n).then_some((&sc.bary[..], &sc.tris[..]))
    }
}

/// What [`Averages::update`] keeps between calls: its per-parcel arrays and the weight average,
/// so that a step allocates nothing.
#[derive(Clone, Debug, Default)]
struct UpdateScratch {
    bary: Vec<Bary>,
    tris: Vec<[usize; 3]>,
    /// Particle volume per parcel (m^3).
    vol: Vec<f64>,
    /// Parcel mass (kg).
    mass: Vec<f64>,
    weight: Option<Average<f64>>,
    /// The diameter (m) `w23` was computed from, per parcel index.
    w23_d: Vec<f64>,
    /// Particle volume to the power 2/3 (m^2).
    w23: Vec<f64>,
    /// Parcels at the last update.
    n_parcels: usize,
}

/// An average whose every stored value is `f` of the matching values of the inputs (v1912's
/// component-wise `FieldField` functions), finished with [`Average::assigned`] as v1912's assignment
/// refreshes `basic`'s gradient (and sums nothing over cyclic pairs again).
fn map4(
    am: &AveragingMesh,
    a: &Average<f64>,
    b: &Average<f64>,
    c: &Average<f64>,
    d: &Average<f64>,
    f: impl Fn(f64, f64, f64, f64) -> f64,
) -> Average<f64> {
    let mut out = Average::<f64>::new(am);
    for (k, o) in out.fields_mut().iter_mut().enumerate() {
        let (fa, fb, fc, fd) = (
            &a.fields()[k],
            &b.fields()[k],
            &c.fields()[k],
            &d.fields()[k],
        );
        for (j, v) in o.iter_mut().enumerate() {
            *v = f(fa[j], fb[j], fc[j], fd[j]);
        }
    }
    out.assigned(am);
    out
}

/// 1/tau (1/s) of `ts` on every stored value of the averages.
pub fn one_by_tau_average(am: &AveragingMesh, avg: &Averages, ts: &TimeScale) -> Average<f64> {
    map4(
        am,
        &avg.volume,
        &avg.radius,
        &avg.u_sqr,
        &avg.frequency,
        |a, r, u2, f| ts.one_by_tau(a, r, u2, f),
    )
}

/// The explicit packing model's cached stress average tau (Pa) on every stored value.
pub fn stress_average(am: &AveragingMesh, avg: &Averages, stress: &StressModel) -> Average<f64> {
    map4(
        am,
        &avg.volume,
        &avg.rho,
        &avg.u_sqr,
        &avg.volume,
        |a, rho, u2, _| stress.tau(a, rho, u2),
    )
}

/// The explicit packing correction (m/s) of parcel `i`: the stress gradient, applied only when the
/// parcel moves up the volume-fraction gradient, then limited.
#[allow(clippy::too_many_arguments)]
pub fn explicit_correction(
    am: &AveragingMesh,
    avg: &Averages,
    stress_avg: &Average<f64>,
    limiting: &CorrectionLimiting,
    p: &Parcels,
    i: usize,
    dt: f64,
) -> Vector3<f64> {
    let b = parcel_bary(p, i);
    let alpha = avg.volume.interpolate(am, &b);
    let alpha_grad = avg.volume.interpolate_grad(am, &b);
    let ub = avg.u.interpolate(am, &b);
    let tau_grad = stress_avg.interpolate_grad(am, &b);
    let u_rel = p.u[i] - ub;
    let du = if u_rel.dot(&alpha_grad) > 0.0 {
        tau_grad * (-dt) / (p.rho[i] * alpha)
    } else {
        Vector3::zeros()
    };
    limiting.limited(p.u[i], du, ub)
}

/// The relaxation damping correction (m/s) of parcel `i`, `one_by_tau` from
/// [`one_by_tau_average`].
pub fn relaxation_damping_correction(
    am: &AveragingMesh,
    avg: &Averages,
    one_by_tau: &Average<f64>,
    p: &Parcels,
    i: usize,
    dt: f64,
) -> Vector3<f64> {
    let b = parcel_bary(p, i);
    let x = dt * one_by_tau.interpolate(am, &b);
    let ub = avg.u.interpolate(am, &b);
    relaxation_correction(p.u[i], ub, x)
}

/// The three standard normal draws of a resampled parcel's velocity fluctuation: x, y, z in that
/// order, or z, y, x if `zyx` (v1912: GCC evaluates the vector constructor's arguments right to
/// left).
pub fn isotropic_draw(gauss: &mut GaussSampler, rnd: &mut Rand48, zyx: bool) -> Vector3<f64> {
    let (a, b, c) = (gauss.sample(rnd), gauss.sample(rnd), gauss.sample(rnd));
    if zyx {
        Vector3::new(c, b, a)
    } else {
        Vector3::new(a, b, c)
    }
}

/// Stochastic isotropy (`calculate`): changes the parcels' velocities in place. `avg` must be
/// up to date; visits the parcels (and draws from the cloud's `rnd` stream) in `order`, a
/// permutation of the parcel indices (v1912's list order for parity; `0..n` otherwise); the
/// Gaussian draws fill z, y, x if `draws_zyx` (v1912), else x, y, z ([`isotropic_draw`]).
#[allow(clippy::too_many_arguments)]
pub fn stochastic_isotropy(
    am: &AveragingMesh,
    avg: &Averages,
    ts: &TimeScale,
    p: &mut Parcels,
    dt: f64,
    rnd: &mut Rand48,
    gauss: &mut GaussSampler,
    order: &[usize],
    draws_zyx: bool,
) {
    let one_by_sqrt_three = (1.0f64 / 3.0).sqrt();
    let n = p.x.len();
    debug_assert_eq!(order.len(), n);
    // The parcels have not moved since `avg` was updated (the usual case): its tet triangles are
    // reused; otherwise they are looked up here.
    let own: (Vec<Bary>, Vec<[usize; 3]>);
    let (bary, tris) = match avg.parcel_tets(n) {
        Some(bt) => bt,
        None => {
            let b: Vec<Bary> = (0..n).map(|i| parcel_bary(p, i)).collect();
            let t = b.iter().map(|b| avg.volume.tri_of(am, b)).collect();
            own = (b, t);
            (&own.0[..], &own.1[..])
        }
    };
    let mut expo = one_by_tau_average(am, avg, ts);
    for f in expo.fields_mut() {
        for v in f.iter_mut() {
            *v = (-dt * *v).exp();
        }
    }
    expo.assigned(am);

    let (vx, vu, vu2) = (expo.values(am), avg.u.values(am), avg.u_sqr.values(am));
    for &i in order {
        let (b, t) = (&bary[i], &tris[i]);
        let x = vx.at(b, t);
        if x < rnd.sample01() {
            let r = isotropic_draw(gauss, rnd, draws_zyx);
            let ub = vu.at(b, t);
            let u_rms = vu2.at(b, t).max(0.0).sqrt();
            p.u[i] = ub + r * u_rms * one_by_sqrt_three;
        }
    }

    let mass = |p: &Parcels, i: usize| p.n_particle[i] * (p.rho[i] * particle_volume(p.d[i]));
    let mut u_tilde = Average::<Vector3<f64>>::new(am);
    let mut dut = u_tilde.deposit(am);
    for &i in order {
        dut.add(&bary[i], &tris[i], p.u[i] * mass(p, i));
    }
    u_tilde.average_by(am, &avg.mass);
    let mut u_tilde_sqr = Average::<f64>::new(am);
    let (vut, mut dut2) = (u_tilde.values(am), u_tilde_sqr.deposit(am));
    for &i in order {
        let (b, t) = (&bary[i], &tris[i]);
        let ut = vut.at(b, t);
        dut2.add(b, t, mass(p, i) * (p.u[i] - ut).norm_squared());
    }
    u_tilde_sqr.average_by(am, &avg.mass);

    let (vut, vut2) = (u_tilde.values(am), u_tilde_sqr.values(am));
    // Each parcel's new velocity reads only the averages and itself: parallel, any order.
    p.u.par_iter_mut().enumerate().for_each(|(i, u)| {
        let (b, t) = (&bary[i], &tris[i]);
        let ub = vu.at(b, t);
        let u_rms = vu2.at(b, t).max(0.0).sqrt();
        let ut = vut.at(b, t);
        let ut_rms = vut2.at(b, t).max(0.0).sqrt();
        *u = ub + (*u - ut) * u_rms / ut_rms.max(SMALL);
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::motion::track::Tracker;
    use crate::cloud::mppic::averaging::AveragingKind;
    use crate::cloud::parcels::Parcel;
    use crate::foam::parse_str;
    use crate::mesh::Geometry;
    use crate::mesh::boxmesh::box_mesh;

    fn sub(text: &str) -> Dict {
        parse_str(text, None)
            .map(|f| f.body)
            .expect("test dictionary parses")
    }

    const STRESS: &str = "particleStressModel { type HarrisCrighton; alphaPacked 0.6; pSolid 10; \
                          beta 2; eps 1e-7; }";

    #[test]
    fn selections_and_errors() {
        let s = MppicSettings::from_dict(&sub("packingModel none;"), "kinematicCloud", None)
            .expect("none reads");
        assert!(s.is_none());
        let e = MppicSettings::from_dict(&sub("dampingModel foo;"), "kinematicCloud", None)
            .expect_err("unknown damping");
        assert!(e.to_string().contains("accepted: none, relaxation"), "{e}");
        let explicit = format!(
            "packingModel explicit; explicitCoeffs {{ {STRESS} \
             correctionLimitingMethod {{ type absolute; e 0.9; }} }}"
        );
        let s = MppicSettings::from_dict(&sub(&explicit), "kinematicCloud", None)
            .expect("explicit reads");
        assert!(matches!(
            s.packing,
            Some(PackingModel::Explicit {
                limiting: CorrectionLimiting::Absolute { e: 0.9 },
                ..
            })
        ));
        let implicit = format!(
            "packingModel implicit; implicitCoeffs {{ alphaMin 1e-4; rhoMin 1; \
             applyLimiting true; applyGravity false; {STRESS} }}"
        );
        let e = MppicSettings::from_dict(&sub(&implicit), "kinematicCloud", None)
            .expect_err("no fvSolution entry");
        assert!(e.to_string().contains("kinematicCloud:alpha"), "{e}");
        let solvers = sub("\"kinematicCloud:alpha\" { solver PCG; }");
        let s = MppicSettings::from_dict(&sub(&implicit), "kinematicCloud", Some(&solvers))
            .expect("implicit reads");
        assert_eq!(
            s.packing,
            Some(PackingModel::Implicit {
                stress: StressModel::HarrisCrighton {
                    alpha_packed: 0.6,
                    p_solid: 10.0,
                    beta: 2.0,
                    eps: 1e-7
                },
                alpha_min: 1e-4,
                rho_min: 1.0,
                apply_limiting: true,
                apply_gravity: false,
            })
        );
        let lun = "packingModel implicit; implicitCoeffs { alphaMin 1e-4; rhoMin 1; \
                   applyLimiting true; applyGravity false; \
                   particleStressModel { type Lun; alphaPacked 0.6; e 0.9; eps 1e-7; } }";
        let e = MppicSettings::from_dict(&sub(lun), "kinematicCloud", Some(&solvers))
            .expect_err("Lun refused");
        assert!(e.to_string().contains("Lun"), "{e}");
        let iso = "isotropyModel stochastic; stochasticCoeffs { timeScaleModel \
                   { type isotropic; alphaPacked 0.6; e 0.9; } }";
        let s = MppicSettings::from_dict(&sub(iso), "kinematicCloud", None).expect("iso");
        assert!(matches!(s.isotropy, Some(IsotropyModel::Stochastic { .. })));
    }

    #[test]
    fn gauss_first_call_is_zero_without_drawing() {
        let mut rnd = Rand48::new(0);
        let mut g = GaussSampler::default();
        assert_eq!(g.sample(&mut rnd), 0.0);
        assert_eq!(rnd.state(), Rand48::new(0).state());
        // Second call: one polar pair from the stream, third call: its cached partner.
        let mut r2 = Rand48::new(0);
        let (x, y) = loop {
            let x = 2.0 * r2.sample01() - 1.0;
            let y = 2.0 * r2.sample01() - 1.0;
            let m = x * x + y * y;
            if m < 1.0 && m != 0.0 {
                let f = (-2.0 * m.ln() / m).sqrt();
                break (x * f, y * f);
            }
        };
        assert_eq!(g.sample(&mut rnd), y);
        let state = rnd.state();
        assert_eq!(g.sample(&mut rnd), x);
        assert_eq!(rnd.state(), state);
    }

    /// Parcels at fixed points of a 2x2x2 unit box, two per cell in some cells.
    fn setup(kind: AveragingKind) -> (crate::mesh::PolyMesh, Geometry) {
        let _ = kind;
        let m = box_mesh([2, 2, 2], [1.0, 1.0, 1.0]);
        let g = Geometry::new(&m);
        (m, g)
    }

    fn parcels(tr: &Tracker, pts: &[([f64; 3], [f64; 3], f64)]) -> Parcels {
        let mut p = Parcels::default();
        for (k, (x, u, d)) in pts.iter().enumerate() {
            let x = Vector3::new(x[0], x[1], x[2]);
            let b = tr.locate(x, None).expect("point inside the box");
            p.push(Parcel {
                x,
                coords: b.coords,
                cell: b.cell,
                tet_face: b.tet_face,
                tet_pt: b.tet_pt,
                u: Vector3::new(u[0], u[1], u[2]),
                d: *d,
                rho: 2500.0,
                n_particle: 10.0 + k as f64,
                type_id: -1,
                orig_id: k as i64,
            });
        }
        p
    }

    const PTS: &[([f64; 3], [f64; 3], f64)] = &[
        ([0.2, 0.3, 0.1], [1.0, 0.0, 0.5], 1e-3),
        ([0.3, 0.2, 0.4], [0.0, 2.0, 0.0], 2e-3),
        ([0.7, 0.6, 0.2], [0.3, -1.0, 0.1], 1.5e-3),
        ([0.8, 0.9, 0.8], [0.0, 0.0, -1.0], 1e-3),
        ([0.6, 0.8, 0.9], [0.5, 0.5, 0.5], 3e-3),
    ];

    /// On a box periodic in x, dual averages sum over the pair once in the default mode; with
    /// v1912's resync the radius is summed again (twice the default at coupled points, the same
    /// elsewhere) and the frequency's weight is left one-sided.
    #[test]
    fn dual_averages_over_a_cyclic_pair_once_by_default_and_as_v1912_with_its_quirk() {
        let m =
            crate::mesh::boxmesh::periodic_box([2, 2, 2], [1.0, 1.0, 1.0], [true, false, false]);
        let g = Geometry::new(&m);
        let tr = Tracker::new(&m, &g);
        let mut am = AveragingMesh::new(AveragingKind::Dual, &m, &g, tr.base_points())
            .expect("averaging mesh");
        let p = parcels(&tr, PTS);
        let mut own = Averages::new(&am);
        own.update(&am, &p);
        am.set_quirks(&crate::compat::Mode::V1912.quirks());
        let mut v1912 = Averages::new(&am);
        v1912.update(&am, &p);
        let groups = crate::mesh::coupled::point_groups(&m);
        let coupled: std::collections::HashSet<usize> = groups.iter().flatten().copied().collect();
        assert_eq!(coupled.len(), 18, "the x = 0 and x = 1 points");
        let (r0, r1) = (&own.radius.fields()[1], &v1912.radius.fields()[1]);
        let (f0, f1) = (&own.frequency.fields()[1], &v1912.frequency.fields()[1]);
        for k in 0..m.n_points() {
            if coupled.contains(&k) {
                assert_eq!(r1[k], 2.0 * r0[k], "point {k}");
            } else {
                assert_eq!(r1[k], r0[k], "point {k}");
            }
        }
        // The frequency reads the radius at the parcels: it differs wherever that did.
        assert!((0..m.n_points()).any(|k| coupled.contains(&k) && f1[k] != f0[k]));
        // Both sides of a pair hold the same values.
        for g in groups.iter() {
            assert!(
                g.iter().all(|&k| r0[k] == r0[g[0]]
                    && own.volume.fields()[1][k] == own.volume.fields()[1][g[0]])
            );
        }
    }

    #[test]
    fn basic_averages_conserve_and_match_hand_sums() {
        let (m, g) = setup(AveragingKind::Basic);
        let tr = Tracker::new(&m, &g);
        let am = AveragingMesh::new(AveragingKind::Basic, &m, &g, tr.base_points())
            .expect("averaging mesh");
        let p = parcels(&tr, PTS);
        let mut avg = Averages::new(&am);
        avg.update(&am, &p);
        // Cell volume 1/8: the volume fraction of a cell is 8 sum n V_p over its parcels.
        let total: f64 = (0..p.len())
            .map(|i| p.n_particle[i] * particle_volume(p.d[i]))
            .sum();
        let deposited: f64 = avg
            .volume
            .cell_values()
            .iter()
            .zip(&g.cell_volumes)
            .map(|(a, v)| a * v)
            .sum();
        assert!((deposited - total).abs() <= 1e-12 * total);
        // Uniform density: its mass-weighted average is the density in occupied cells.
        for (c, &r) in avg.rho.cell_values().iter().enumerate() {
            let occupied = p.cell.contains(&c);
            if occupied {
                assert!((r - 2500.0).abs() < 1e-9, "cell {c}: {r}");
            } else {
                assert_eq!(r, 0.0);
            }
        }
        // The mass-weighted mean velocity conserves each cell's momentum, and the velocity
        // variance is the mass-weighted spread about it.
        for c in 0..8 {
            let ids: Vec<usize> = (0..p.len()).filter(|&i| p.cell[i] == c).collect();
            if ids.is_empty() {
                continue;
            }
            let mass = |i: usize| p.n_particle[i] * p.rho[i] * particle_volume(p.d[i]);
            let mt: f64 = ids.iter().map(|&i| mass(i)).sum();
            let mom: Vector3<f64> = ids.iter().map(|&i| p.u[i] * mass(i)).sum();
            let ub = mom / mt;
            assert!((avg.u.cell_values()[c] - ub).norm() < 1e-12);
            let var: f64 = ids
                .iter()
                .map(|&i| mass(i) * (p.u[i] - ub).norm_squared())
                .sum::<f64>()
                / mt;
            assert!((avg.u_sqr.cell_values()[c] - var).abs() <= 1e-12 * (1.0 + var));
            // radius = sum nV / sum nV^(2/3); one size gives (pi/6)^(1/3) d.
            let nv: f64 = ids
                .iter()
                .map(|&i| p.n_particle[i] * particle_volume(p.d[i]))
                .sum();
            let nv23: f64 = ids
                .iter()
                .map(|&i| p.n_particle[i] * particle_volume(p.d[i]).powf(2.0 / 3.0))
                .sum();
            let r = avg.radius.cell_values()[c];
            assert!((r - nv / nv23).abs() <= 1e-12 * r, "cell {c}");
            if ids.len() == 1 {
                assert!(
                    (r - (PI / 6.0).cbrt() * p.d[ids[0]]).abs() <= 1e-12 * r,
                    "cell {c}"
                );
                // One parcel: no deviation from the mean, so no collision frequency.
                assert_eq!(avg.frequency.cell_values()[c], 0.0);
            }
        }
    }

    #[test]
    fn stochastic_isotropy_conserves_mean_and_variance() {
        for kind in [
            AveragingKind::Basic,
            AveragingKind::Dual,
            AveragingKind::Moment,
        ] {
            let (m, g) = setup(kind);
            let tr = Tracker::new(&m, &g);
            let am = AveragingMesh::new(kind, &m, &g, tr.base_points()).expect("averaging mesh");
            let mut p = parcels(&tr, PTS);
            let mut avg = Averages::new(&am);
            avg.update(&am, &p);
            let ts = TimeScale {
                kind: crate::cloud::mppic::closures::TimeScaleKind::Isotropic,
                alpha_packed: 0.6,
                e: 0.9,
            };
            let mut rnd = Rand48::new(0);
            let mut gs = GaussSampler::default();
            let before = p.u.clone();
            // A huge time step: every parcel is resampled (x = exp(-dt/tau) ~ 0 where f > 0).
            let order: Vec<usize> = (0..p.len()).collect();
            stochastic_isotropy(
                &am, &avg, &ts, &mut p, 1e6, &mut rnd, &mut gs, &order, false,
            );
            assert_ne!(rnd.state(), Rand48::new(0).state(), "{kind:?} drew");
            if kind == AveragingKind::Basic {
                // Per cell (basic: interpolation is the cell value), the correction restores the
                // mass-weighted mean and variance.
                let mut a2 = Averages::new(&am);
                a2.update(&am, &p);
                for c in 0..8 {
                    let u0 = avg.u.cell_values()[c];
                    let u1 = a2.u.cell_values()[c];
                    assert!((u0 - u1).norm() < 1e-12, "cell {c}: {u0} vs {u1}");
                    let (s0, s1) = (avg.u_sqr.cell_values()[c], a2.u_sqr.cell_values()[c]);
                    assert!(
                        (s0 - s1).abs() < 1e-12 * (1.0 + s0),
                        "cell {c}: {s0} vs {s1}"
                    );
                }
                assert_ne!(before, p.u);
            }
        }
    }

    /// The default mode's isotropy fills a resampled velocity's x, y, z from the first, second and
    /// third Gaussian draw (v1912: z, y, x). Two parcels of one cell, both resampled: the variance
    /// correction maps each to ub + (u - ut) k, so their velocity difference is parallel to the
    /// difference of their draw vectors.
    #[test]
    fn default_isotropy_draws_x_then_y_then_z() {
        let (m, g) = setup(AveragingKind::Basic);
        let tr = Tracker::new(&m, &g);
        let am = AveragingMesh::new(AveragingKind::Basic, &m, &g, tr.base_points())
            .expect("averaging mesh");
        let pts = [
            ([0.1, 0.2, 0.3], [1.0, 0.0, 0.5], 2e-2),
            ([0.3, 0.1, 0.2], [0.0, 2.0, -1.0], 2e-2),
        ];
        let ts = TimeScale {
            kind: crate::cloud::mppic::closures::TimeScaleKind::Isotropic,
            alpha_packed: 0.6,
            e: 0.9,
        };
        let draws_zyx = crate::compat::Mode::Accurate.quirks().isotropy_draws_zyx;
        let mut p = parcels(&tr, &pts);
        let mut avg = Averages::new(&am);
        avg.update(&am, &p);
        let (mut rnd, mut gs) = (Rand48::new(0), GaussSampler::default());
        stochastic_isotropy(
            &am,
            &avg,
            &ts,
            &mut p,
            1e6,
            &mut rnd,
            &mut gs,
            &[0, 1],
            draws_zyx,
        );
        // The stream replayed by hand: per parcel the acceptance draw, then three Gaussians.
        let (mut r2, mut g2) = (Rand48::new(0), GaussSampler::default());
        let mut draws = [[0.0; 3]; 2];
        for d in &mut draws {
            let _accept = r2.sample01();
            *d = [g2.sample(&mut r2), g2.sample(&mut r2), g2.sample(&mut r2)];
        }
        assert_eq!(rnd.state(), r2.state(), "both parcels resampled");
        let du = p.u[0] - p.u[1];
        let dr = |o: [usize; 3]| {
            Vector3::new(
                draws[0][o[0]] - draws[1][o[0]],
                draws[0][o[1]] - draws[1][o[1]],
                draws[0][o[2]] - draws[1][o[2]],
            )
        };
        let sine = |a: Vector3<f64>, b: Vector3<f64>| a.cross(&b).norm() / (a.norm() * b.norm());
        let (xyz, zyx) = (dr([0, 1, 2]), dr([2, 1, 0]));
        assert!(sine(zyx, xyz) > 0.1, "the draws tell the orders apart");
        assert!(
            sine(du, xyz) < 1e-9,
            "du {du} not along x, y, z draws {xyz} (z, y, x: {zyx})"
        );
    }

    #[test]
    fn relaxation_goes_towards_the_mean() {
        let (m, g) = setup(AveragingKind::Basic);
        let tr = Tracker::new(&m, &g);
        let am = AveragingMesh::new(AveragingKind::Basic, &m, &g, tr.base_points())
            .expect("averaging mesh");
        let p = parcels(&tr, PTS);
        let mut avg = Averages::new(&am);
        avg.update(&am, &p);
        let ts = TimeScale {
            kind: crate::cloud::mppic::closures::TimeScaleKind::NonEquilibrium,
            alpha_packed: 0.6,
            e: 0.9,
        };
        let obt = one_by_tau_average(&am, &avg, &ts);
        for i in 0..p.len() {
            let b = parcel_bary(&p, i);
            let x = 0.01 * obt.interpolate(&am, &b);
            let ub = avg.u.interpolate(&am, &b);
            let du = relaxation_damping_correction(&am, &avg, &obt, &p, i, 0.01);
            assert_eq!(du, (ub - p.u[i]) * x / (x + 2.0));
        }
    }

    #[test]
    fn correction_pass_moves_by_the_correction_only() {
        use crate::cloud::motion::track::TrackStats;
        use crate::cloud::motion::{Fates, Mode, Motion, MoveScratch};
        use crate::cloud::settings::Interaction;
        let m = box_mesh([2, 2, 2], [1.0, 1.0, 1.0]);
        let g = Geometry::new(&m);
        let tr = Tracker::new(&m, &g);
        let gravity = Some(Vector3::new(0.0, 0.0, -9.81));
        let mut motion = Motion {
            tracker: &tr,
            interaction: vec![Interaction::Rebound { e: 1.0, mu: 0.0 }; m.patches.len()],
            is_wall: vec![true; m.patches.len()],
            max_co: 0.3,
            cell_length: g.cell_volumes.iter().map(|v| v.cbrt()).collect(),
            gravity,
            rho_c: 1.2,
            integration: crate::cloud::motion::integration_for(&Mode::V1912.quirks()),
            quirks: Mode::V1912.quirks(),
            reduced: None,
            budget: Default::default(),
        };
        let mut p = parcels(&tr, &[([0.25, 0.25, 0.25], [1.0, 0.0, 0.0], 1e-3)]);
        p.age[0] = 3.0;
        let uc = [Vector3::new(0.5, 0.25, 0.0)];
        let (mut keep, mut fates, mut stats, mut scratch) = (
            Vec::new(),
            Fates::new(m.patches.len()),
            TrackStats::default(),
            MoveScratch::default(),
        );
        motion
            .move_corrected(
                &mut p,
                0.5,
                &uc,
                &mut keep,
                &mut fates,
                &mut stats,
                &mut scratch,
            )
            .expect("within the work bound");
        assert_eq!(keep, vec![true]);
        // Displaced by u_correct dt = (0.25, 0.125, 0): no gravity, no parcel velocity.
        let dx = p.x[0] - Vector3::new(0.25, 0.25, 0.25);
        assert!((dx - Vector3::new(0.25, 0.125, 0.0)).norm() < 1e-12, "{dx}");
        assert_eq!(p.u[0], Vector3::new(1.5, 0.25, 0.0));
        assert_eq!(p.age[0], 3.0);
        assert_eq!(p.u_correct[0], uc[0]);
        assert_eq!(motion.gravity, gravity);
    }
}

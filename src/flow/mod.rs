//! The carrier phase: incompressible PISO (icoFoam) and PIMPLE (pimpleFoam; DPMFoam's form with
//! alpha_c = 1 while no cloud acts on it), step for step as OpenFOAM v1912 does them, with its log.

// Face and cell loops index several parallel arrays (owner, neighbour, weights, coefficients) by
// the same face or cell number; explicit indices keep them in step and readable.
#![allow(clippy::needless_range_loop)]

mod coupling;
mod restart;
pub mod settings;
pub mod turbulence;

use std::path::Path;

use nalgebra::Vector3;

use crate::case::schemes::{DdtScheme, GradScheme, Interp, LaplacianScheme};
use crate::case::solution::FvSolution;
use crate::case::{Case, TimeDir};
use crate::constants::{SMALL, VSMALL};
use crate::field::{Bc, FvMesh, SurfaceField, VolField};
use crate::foam::write::{WriteOptions, fmt_scalar};
use crate::foam::{FoamError, FoamResult};
use crate::fv::{FvMatrix, ddt, fvc, fvm};
use crate::linalg::SolverPerformance;
pub use settings::{Algorithm, Controls};

type V3 = Vector3<f64>;

/// A Courant number beyond this stops the run as diverging (NaN also stops it).
pub const MAX_COURANT: f64 = 1e3;

/// Which OpenFOAM solver's equations the case is written for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// icoFoam: PISO, `nu` only, laplacian(nu,U).
    Ico,
    /// pimpleFoam (laminar): PIMPLE, divDevReff.
    Pimple,
    /// DPMFoam's continuous phase (`continuousPhase` in transportProperties): alpha_c-weighted
    /// PIMPLE with the gravity flux and the reconstructed velocity update.
    Dpm,
}

/// The schemes the solver uses, resolved once at start-up.
#[derive(Clone, Debug)]
struct Schemes {
    ddt_u: DdtScheme,
    /// `ddt(alpha)` (DPMFoam form; Euler for the others, where alpha is 1).
    ddt_alpha: DdtScheme,
    div_u: Interp,
    lap_u: LaplacianScheme,
    lap_p: LaplacianScheme,
    sn_grad_p: crate::case::schemes::SnGrad,
    /// `grad(p)`: the pressure gradient and p's non-orthogonal corrections.
    grad_p: GradScheme,
    /// `grad(U)`: the stress term's gradient and U's non-orthogonal corrections.
    grad_u: GradScheme,
    /// The gradient the convection scheme uses.
    div_grad: GradScheme,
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
    /// The level before `u_old`/`phi_old` (used by `backward`).
    u_old_old: VolField<V3>,
    phi_old_old: SurfaceField,
    /// Steps taken in this run (OpenFOAM's time index less the start index).
    step_index: u64,
    /// The previous step's length (s), once a step has been taken.
    dt_prev: Option<f64>,
    /// Kinematic viscosity (m^2/s).
    pub nu: f64,
    /// Continuous-phase volume fraction (1 for icoFoam/pimpleFoam and without a cloud).
    pub alpha: VolField<f64>,
    alpha_old: Vec<f64>,
    /// The level before `alpha_old` (used by `backward`).
    alpha_old_old: Vec<f64>,
    /// `alpha_old` came from a restart's state file ([`Flow::read_restart_state`]): the first
    /// step's rotation makes it the old-old level.
    alpha_old_restored: bool,
    /// Gravity (m/s^2); enters the DPMFoam form through the face-force flux.
    pub g: V3,
    solution: FvSolution,
    controls: Controls,
    schemes: Schemes,
    p_ref: Option<(usize, f64)>,
    /// Sum of the global continuity errors so far.
    pub cumulative_cont_err: f64,
    div_buf: Vec<f64>,
    /// Solver controls by fvSolution name ("p", "pFinal", "U", ...), looked up once: fvSolution is
    /// read once per run, and its regex keys cost more than a small solve on a small mesh.
    solver_cache: Vec<(String, crate::linalg::SolverControls)>,
    /// The momentum source without the explicit pressure gradient, kept while the predictor
    /// solves (instead of a copy of the whole matrix).
    source_buf: Vec<V3>,
    /// The case's fvOptions (sources in the momentum equation, `UEqn == fvOptions(U)`).
    pub options: crate::fv::options::FvOptions,
    /// An explicit momentum source per cell (m/s^2), added to the right-hand side of the momentum
    /// equation beside the fvOptions (for manufactured solutions and coupling code).
    pub momentum_source: Option<crate::fv::options::CellSource>,
    /// The time of the current fields (s); `step` advances it.
    pub time: f64,
    /// The cloud's momentum source for the next step (DPMFoam form only), set from outside.
    pub cloud_source: Option<crate::fv::source::CarrierSource>,
    /// True once alpha_c and its old value were set from outside for the coming step
    /// ([`Flow::set_alpha_c`]); `step` then keeps them.
    alpha_set: bool,
    /// True once [`Flow::set_alpha_c`] has been called (the start value is set).
    alpha_started: bool,
    /// v1912's zero `ddt(alphac)` in the first step of a run (`--compat v1912`,
    /// [`crate::compat::Quirks::first_ddt_alpha_zero`]).
    first_ddt_alpha_zero: bool,
    /// The default mode's state file beside the fields ([`restart`]); v1912 writes none and
    /// reads none ([`crate::compat::Quirks::restart_from_rounded`]).
    restart_state: bool,
    /// The semi-implicit coupling's carry between steps ([`coupling`]).
    carry: coupling::CouplingCarry,
    /// v1912's face forces of the cloud ([`crate::compat::Quirks::cloud_face_forces_leaning`]).
    cloud_faces_lean: bool,
    /// Crank-Nicolson's stored time derivatives (`None` for Euler and backward).
    cn: Option<CnState>,
    /// The turbulence model: the stress term's effective viscosity (pimpleFoam and DPMFoam
    /// forms; icoFoam's laplacian(nu, U) has none).
    pub turbulence: turbulence::Turbulence,
    /// OpenFOAM's time index of the start time (`index` of its uniform/time; 0 at a fresh start):
    /// the three-level schemes count steps from it, over restarts.
    start_index: i64,
    /// The old level written beside the start fields (`U_0`, `phi_0`), which a three-level
    /// scheme takes as the old-old level of the first step after a restart (as v1912 reads them).
    restart_old: Option<(VolField<V3>, SurfaceField)>,
}

/// One Crank-Nicolson `ddt0` field and the index it counts from.
#[derive(Clone, Debug)]
struct Ddt0<F> {
    field: F,
    start: ddt::Ddt0Start,
    /// This step's weights (set as the step begins).
    k: ddt::CnCoeffs,
}

impl<F> Ddt0<F> {
    /// A fresh field counts from `fresh` (the run's first step); a read one stays a restart.
    fn at_start(fresh: ddt::Ddt0Start, mut d: Ddt0<F>) -> Ddt0<F> {
        if d.start != ddt::Ddt0Start::Restart {
            d.start = fresh;
        }
        d
    }

    /// Sets this step's weights for time index `index`.
    fn begin_step(&mut self, psi: f64, dt: f64, dt0: f64, index: i64) {
        self.k = ddt::CnCoeffs::new(psi, dt, dt0, index, self.start);
    }
}

/// Crank-Nicolson's state: the previous step's time derivatives ESI keeps and writes with the
/// case (`ddt0(U)` of fvm::ddt, `ddtCorrDdt0(U)`/`ddtCorrDdt0(phi)` of ddtCorr; in the DPMFoam
/// form `ddt0(alpha.air,U.air)` and `ddt0(alpha.air)` of fvc::ddt(alphac)).
#[derive(Clone, Debug)]
struct CnState {
    /// The off-centring coefficient of ddt(U) (or ddt(alpha,U)).
    psi: f64,
    ddt0_u: Ddt0<VolField<V3>>,
    corr_u: Ddt0<VolField<V3>>,
    corr_phi: Ddt0<SurfaceField>,
    /// `ddt0(alpha)` when `ddt(alpha)` is Crank-Nicolson (DPMFoam form), with its coefficient.
    alpha: Option<(f64, Ddt0<VolField<f64>>)>,
}

/// `calculated` on every patch but the constraint ones (empty, cyclic, symmetry), which keep their
/// type: what OpenFOAM gives a field made from a value (the `ddt0` fields).
fn calculated_bcs<T: crate::field::FieldValue>(mesh: &FvMesh) -> Vec<Bc<T>> {
    mesh.patches
        .iter()
        .map(|p| match p.kind.as_str() {
            _ if p.is_empty_patch() => Bc::Empty,
            _ if p.coupled() => Bc::Cyclic,
            "symmetry" => Bc::Symmetry,
            "symmetryPlane" => Bc::SymmetryPlane,
            _ => Bc::Calculated,
        })
        .collect()
}

/// A `ddt0` vol field named `name`: read from `start_dir` if there (a restart), else zero.
fn ddt0_vol<T: crate::field::FieldValue>(
    mesh: &FvMesh,
    start_dir: &Path,
    name: &str,
    dims: &crate::foam::Dims,
) -> FoamResult<Ddt0<VolField<T>>> {
    let path = start_dir.join(name);
    let (field, start) = if path.exists() || path.with_extension("gz").exists() {
        (VolField::read(&path, mesh)?, ddt::Ddt0Start::Restart)
    } else {
        let mut dims = dims.clone();
        per_second(&mut dims);
        let f = VolField::uniform(mesh, name, dims, T::zero(), calculated_bcs(mesh));
        (f, ddt::Ddt0Start::Fresh(0))
    };
    Ok(Ddt0 {
        field,
        start,
        k: ddt::CnCoeffs::new(0.0, 1.0, 1.0, 0, start),
    })
}

/// Divides a dimension set by time (the dimensions of a time derivative).
fn per_second(dims: &mut crate::foam::Dims) {
    if let crate::foam::Dims::Numeric(v) = dims
        && v.len() > 2
    {
        v[2] -= 1.0;
    }
}

/// A number for the log, at OpenFOAM's log precision (controlDict's writePrecision).
/// `x` at the log precision (OpenFOAM's writePrecision), as v1912's log prints it.
pub fn g6(x: f64) -> String {
    let mut s = String::new();
    fmt_scalar(x, crate::linalg::log_precision(), &mut s);
    s
}

fn log_perfs(perfs: &[SolverPerformance], log: &mut dyn FnMut(&str)) {
    for p in perfs {
        log(&p.to_string());
    }
}

impl Flow {
    /// Reads the carrier fields of time directory `start_dir`; the settings (transport, gravity,
    /// fvSchemes, fvSolution, fvOptions, turbulence) are the case's.
    pub fn read(case: &Case, start_dir: &Path, mesh: &FvMesh) -> FoamResult<Flow> {
        let carrier = &case.transport;
        let mut solution = case.solution()?.clone();
        // GAMG agglomerates by faceAreaPair weights, computed once per mesh as OpenFOAM does; the
        // shared weights also let the agglomeration be cached between solves.
        let areas: Vec<[f64; 3]> = mesh.sf[..mesh.n_internal]
            .iter()
            .map(|s| [s.x, s.y, s.z])
            .collect();
        solution.set_face_weights(std::sync::Arc::from(crate::linalg::face_area_pair_weights(
            &areas,
        )));
        let controls = Controls::read(&solution)?;
        let form = match (controls.algorithm, &carrier.phase) {
            (Algorithm::Piso, _) => Form::Ico,
            (Algorithm::Pimple, None) => Form::Pimple,
            (Algorithm::Pimple, Some(_)) => Form::Dpm,
        };
        let u_name = carrier.field("U");
        let phi_name = carrier.field("phi");
        let u = VolField::<V3>::read(&start_dir.join(&u_name), mesh)?;
        let p = VolField::<f64>::read(&start_dir.join("p"), mesh)?;
        // Laminar (Stokes), a RAS or an LES model (turbulence::read refuses what is not solved).
        let turbulence = turbulence::read(
            case,
            start_dir,
            mesh,
            carrier.phase.as_deref(),
            carrier.nu,
            &u,
        )?;
        let phi_path = start_dir.join(&phi_name);
        let phi = if phi_path.exists() || phi_path.with_extension("gz").exists() {
            SurfaceField::read(&phi_path, mesh)?
        } else {
            fvc::flux(mesh, &u, &phi_name)
        };
        let fs = case.schemes()?;
        let alpha_name = carrier.field("alpha");
        let nu_eff = carrier.field("nuEff");
        let schemes = match form {
            Form::Ico | Form::Pimple => {
                let ddt_u = fs.ddt(&format!("ddt({u_name})"))?;
                let grad_p = fs.grad("grad(p)")?;
                // pisoFoam (PISO with a turbulence model) takes divDevReff as pimpleFoam does.
                let dev_reff = form == Form::Pimple || turbulence.is_modelled();
                let mut lap_u = if !dev_reff {
                    fs.laplacian(&format!("laplacian(nu,{u_name})"))?
                } else {
                    fs.div(&format!("div((nuEff*dev2(T(grad({u_name})))))"))?;
                    fs.laplacian(&format!("laplacian(nuEff,{u_name})"))?
                };
                // icoFoam asks for grad(U) only for a corrected laplacian's correction.
                let grad_u = if dev_reff || corrected(lap_u) {
                    fs.grad(&format!("grad({u_name})"))?
                } else {
                    GradScheme::GaussLinear
                };
                lap_u.grad = grad_u;
                let mut lap_p = fs.laplacian(&format!("laplacian((1|A({u_name})),p)"))?;
                lap_p.grad = grad_p;
                fs.interpolation(&format!("interpolate((1|A({u_name})))"))?;
                fs.interpolation("flux(HbyA)")?;
                let div_key = format!("div({phi_name},{u_name})");
                let div_u = fs.div(&div_key)?;
                Schemes {
                    ddt_u,
                    ddt_alpha: DdtScheme::Euler,
                    div_u,
                    lap_u,
                    lap_p,
                    sn_grad_p: crate::case::schemes::SnGrad::Corrected,
                    grad_p,
                    grad_u,
                    div_grad: fs.div_grad(&div_key, &u_name)?,
                }
            }
            Form::Dpm => {
                let ddt_u = fs.ddt(&format!("ddt({alpha_name},{u_name})"))?;
                let ddt_alpha = fs.ddt(&format!("ddt({alpha_name})"))?;
                let grad_u = fs.grad(&format!("grad({u_name})"))?;
                fs.div(&format!(
                    "div((({alpha_name}*{nu_eff})*dev2(T(grad({u_name})))))"
                ))?;
                fs.interpolation(&format!("interpolate({alpha_name})"))?;
                let mut lap_u =
                    fs.laplacian(&format!("laplacian(({alpha_name}*{nu_eff}),{u_name})"))?;
                lap_u.grad = grad_u;
                let mut lap_p = fs.laplacian("laplacian((alphacf*Dp),p)")?;
                let sn_grad_p = fs.sn_grad("snGrad(p)")?;
                let uses_grad_p = corrected(lap_p)
                    || matches!(
                        sn_grad_p,
                        crate::case::schemes::SnGrad::Corrected
                            | crate::case::schemes::SnGrad::Limited(_)
                    );
                let grad_p = if uses_grad_p {
                    fs.grad("grad(p)")?
                } else {
                    GradScheme::GaussLinear
                };
                lap_p.grad = grad_p;
                let div_key = format!("div({},{u_name})", carrier.field("alphaPhi"));
                Schemes {
                    ddt_u,
                    ddt_alpha,
                    div_u: fs.div(&div_key)?,
                    lap_u,
                    lap_p,
                    sn_grad_p,
                    grad_p,
                    grad_u,
                    div_grad: fs.div_grad(&div_key, &u_name)?,
                }
            }
        };
        // alpha_c: 1 until a cloud displaces the fluid (DPMFoam: max(1 - theta, alphacMin)).
        let alpha = VolField::uniform(
            mesh,
            &alpha_name,
            crate::foam::Dims::Numeric(vec![0.0; 7]),
            1.0,
            mesh.patches
                .iter()
                .map(|p| {
                    if p.is_empty_patch() {
                        Bc::Empty
                    } else {
                        Bc::Calculated
                    }
                })
                .collect(),
        );
        let g = if form == Form::Dpm {
            case.g
        } else {
            V3::zeros()
        };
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
        let (start_index, _) = read_time_index(start_dir)?;
        let restart_old = if three_level(schemes.ddt_u) {
            let up = start_dir.join(format!("{u_name}_0"));
            let pp = start_dir.join(format!("{phi_name}_0"));
            if (up.exists() || up.with_extension("gz").exists())
                && (pp.exists() || pp.with_extension("gz").exists())
            {
                let mut u0 = VolField::<V3>::read(&up, mesh)?;
                u0.name = u_name.clone();
                let mut p0 = SurfaceField::read(&pp, mesh)?;
                p0.name = phi_name.clone();
                Some((u0, p0))
            } else {
                None
            }
        } else {
            None
        };
        let cn = match schemes.ddt_u {
            DdtScheme::CrankNicolson(psi) => {
                let fresh = ddt::Ddt0Start::Fresh(start_index + 1);
                let ddt0_name = if form == Form::Dpm {
                    format!("ddt0({alpha_name},{u_name})")
                } else {
                    format!("ddt0({u_name})")
                };
                let alpha_cn = match schemes.ddt_alpha {
                    DdtScheme::CrankNicolson(pa) if form == Form::Dpm => Some((
                        pa,
                        Ddt0::at_start(
                            fresh,
                            ddt0_vol::<f64>(
                                mesh,
                                start_dir,
                                &format!("ddt0({alpha_name})"),
                                &crate::foam::Dims::Numeric(vec![0.0; 7]),
                            )?,
                        ),
                    )),
                    _ => None,
                };
                let corr_phi_name = format!("ddtCorrDdt0({phi_name})");
                let cp = start_dir.join(&corr_phi_name);
                let corr_phi = if cp.exists() || cp.with_extension("gz").exists() {
                    Ddt0 {
                        field: SurfaceField::read(&cp, mesh)?,
                        start: ddt::Ddt0Start::Restart,
                        k: ddt::CnCoeffs::new(0.0, 1.0, 1.0, 0, ddt::Ddt0Start::Restart),
                    }
                } else {
                    let mut dims = phi.dims.clone();
                    per_second(&mut dims);
                    Ddt0 {
                        field: SurfaceField::zeros(mesh, &corr_phi_name, dims, true),
                        start: fresh,
                        k: ddt::CnCoeffs::new(0.0, 1.0, 1.0, 0, fresh),
                    }
                };
                Some(CnState {
                    psi,
                    ddt0_u: Ddt0::at_start(fresh, ddt0_vol(mesh, start_dir, &ddt0_name, &u.dims)?),
                    corr_u: Ddt0::at_start(
                        fresh,
                        ddt0_vol(mesh, start_dir, &format!("ddtCorrDdt0({u_name})"), &u.dims)?,
                    ),
                    corr_phi,
                    alpha: alpha_cn,
                })
            }
            _ => None,
        };
        if form == Form::Dpm
            && matches!(schemes.ddt_alpha, DdtScheme::CrankNicolson(_))
            && !matches!(schemes.ddt_u, DdtScheme::CrankNicolson(_))
        {
            let key = format!("ddt({alpha_name})");
            let (_, pos) = fs.lookup("ddtSchemes", &key)?;
            return Err(FoamError::at(
                &pos,
                format!(
                    "'{key}': CrankNicolson is supported only with ddt({alpha_name},{u_name}) \
                     CrankNicolson too (accepted for '{key}' here: Euler, backward)"
                ),
            ));
        }
        Ok(Flow {
            form,
            u_old: u.clone(),
            phi_old: phi.clone(),
            u_old_old: u.clone(),
            phi_old_old: phi.clone(),
            step_index: 0,
            dt_prev: None,
            u,
            p,
            phi,
            nu: carrier.nu,
            alpha_old: alpha.internal.clone(),
            alpha_old_old: alpha.internal.clone(),
            alpha_old_restored: false,
            alpha,
            g,
            solution,
            controls,
            schemes,
            p_ref,
            cumulative_cont_err: 0.0,
            div_buf: Vec::new(),
            solver_cache: Vec::new(),
            source_buf: Vec::new(),
            options: {
                let mut o = crate::fv::options::FvOptions::read(case)?;
                o.read_state(start_dir)?;
                o
            },
            momentum_source: None,
            time: 0.0,
            cloud_source: None,
            alpha_set: false,
            alpha_started: false,
            first_ddt_alpha_zero: false,
            restart_state: true,
            carry: coupling::CouplingCarry::new(),
            cloud_faces_lean: false,
            cn,
            start_index,
            restart_old,
            turbulence,
        })
    }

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
    /// `ddt(alphac)`, no restart state of its own, no coupling carry and its face forces of the
    /// cloud.
    pub fn set_quirks(&mut self, quirks: &crate::compat::Quirks) {
        self.first_ddt_alpha_zero = quirks.first_ddt_alpha_zero;
        self.restart_state = !quirks.restart_from_rounded;
        self.carry.enabled = !quirks.semi_implicit_drag_unbalanced;
        self.cloud_faces_lean = quirks.cloud_face_forces_leaning;
    }

    /// Whether the first step's old alpha_c should count the parcels of a manual injection at the
    /// start instant where they are injected (the caller then sets it with [`Flow::set_alpha_c`]):
    /// in the default mode, so that the first `ddt(alphac)` comes from the parcels' motion, not
    /// from a start bed appearing in one step; not with [`Flow::first_ddt_alpha_zero`], whose
    /// lazy old value makes the first `ddt(alphac)` zero anyway.
    pub fn old_alpha_counts_start_bed(&self) -> bool {
        !self.first_ddt_alpha_zero
    }

    /// For `backward` on alpha: the old value becomes the old-old one before the old one is
    /// replaced (before the first step both are the start value; its weight is then zero).
    fn rotate_alpha_old_old(&mut self) {
        if three_level(self.schemes.ddt_alpha) || three_level(self.schemes.ddt_u) {
            if self.step_index == 0 && !self.alpha_old_restored {
                self.alpha_old_old.clone_from(&self.alpha.internal);
            } else {
                self.alpha_old_old.clone_from(&self.alpha_old);
            }
        }
    }

    /// `fvc::ddt(alpha)` in cell `c` (1/s) with the `ddt(alpha)` scheme and step `dt`.
    fn ddt_alpha(&self, c: usize, dt: f64) -> f64 {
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
    fn ddt_alpha_call(&mut self, mesh: &FvMesh, dt: f64) -> Vec<f64> {
        if let Some((_, d)) = self.cn.as_mut().and_then(|s| s.alpha.as_mut()) {
            let k = d.k;
            k.update_cells(&mut d.field, mesh, &self.alpha_old, &self.alpha_old_old);
        }
        (0..mesh.n_cells).map(|c| self.ddt_alpha(c, dt)).collect()
    }

    /// The velocity of the previous time level (m/s): after a step, the value before it.
    pub fn u_old(&self) -> &VolField<V3> {
        &self.u_old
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

    /// What the solver logs before its time loop: pimpleFoam the start flux's Courant numbers
    /// for step `dt` (icoFoam and DPMFoam nothing).
    pub fn log_start(&self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) {
        if self.form == Form::Pimple {
            let (mean, max) = self.courant(mesh, dt);
            log(&format!(
                "Courant Number mean: {} max: {}",
                g6(mean),
                g6(max)
            ));
        }
    }

    /// Whether the step's Courant line comes before its "Time = " line (pimpleFoam and DPMFoam:
    /// the previous step's flux, before adjustTimeStep) rather than in the step (icoFoam).
    pub fn courant_before_time(&self) -> bool {
        self.form != Form::Ico
    }

    /// The time loop's step of length `dt`: [`Flow::step`] for icoFoam (its Courant line comes
    /// in the step), [`Flow::advance`] for the others (logged before "Time = ").
    pub fn solve_step(
        &mut self,
        mesh: &FvMesh,
        dt: f64,
        log: &mut dyn FnMut(&str),
    ) -> FoamResult<()> {
        if self.courant_before_time() {
            self.advance(mesh, dt, log)
        } else {
            self.step(mesh, dt, log)
        }
    }

    /// Advances one time step of length `dt`, logging as OpenFOAM does (the Courant numbers
    /// first).
    pub fn step(&mut self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) -> FoamResult<()> {
        self.log_courant(mesh, dt, log)?;
        self.advance(mesh, dt, log)
    }

    /// Logs the Courant numbers of the current flux for step `dt` and stops a diverging run; the
    /// coupled loop calls it before its "Time = " line, as MPPICFoam does.
    pub fn log_courant(&self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) -> FoamResult<()> {
        let (mean, max) = self.courant(mesh, dt);
        log(&format!(
            "Courant Number mean: {} max: {}",
            g6(mean),
            g6(max)
        ));
        if max.is_nan() || max > MAX_COURANT {
            return Err(FoamError::msg(format!(
                "Courant number {} is beyond {MAX_COURANT}: the solution is diverging; stopped \
                 (the time directories written so far are complete)",
                g6(max)
            )));
        }
        Ok(())
    }

    /// Advances one time step of length `dt` without the Courant line (the caller logged it with
    /// `log_courant` while the flux was the one of the start of the step).
    pub fn advance(&mut self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) -> FoamResult<()> {
        self.time += dt;
        // The time-dependent conditions take the new time's values before anything reads them
        // (OpenFOAM's updateCoeffs as the first momentum matrix is built).
        self.u.update_time(mesh, self.time)?;
        self.p.update_time(mesh, self.time)?;
        // The new time level: the current fields become the old ones (and the old the old-old;
        // on the first step all three are the start fields, as OpenFOAM's lazily made copies).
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
        self.begin_crank_nicolson(dt);
        let n_outer = self.controls.n_outer;
        for outer in 1..=n_outer {
            let final_outer = outer == n_outer;
            // v1912's pimpleFoam and DPMFoam print it with one outer iteration too.
            if n_outer > 1 || self.form != Form::Ico {
                log(&format!("PIMPLE: iteration {outer}"));
            }
            if self.form == Form::Dpm {
                self.outer_iteration_dpm(mesh, dt, final_outer, log)?;
            } else {
                self.outer_iteration(mesh, dt, final_outer, log)?;
            }
        }
        // pimpleFoam corrects the model in the final outer iteration (turbOnFinalIterOnly),
        // pisoFoam after the PISO loop: both after the last pressure corrector.
        // DPMFoam's alphaPhic: alpha_c,f times the flux at the start of the step.
        let alpha_phi = (self.form == Form::Dpm && self.turbulence.is_modelled()).then(|| {
            let af = fvc::interpolate_scalar(mesh, &self.alpha, "alphacf");
            let mut ap = self.phi_old.clone();
            for (x, a) in ap.internal.iter_mut().zip(&af.internal) {
                *x *= a;
            }
            for (pv, pa) in ap.patches.iter_mut().zip(&af.patches) {
                for (x, a) in pv.iter_mut().zip(pa) {
                    *x *= a;
                }
            }
            ap
        });
        let mean = turbulence::MeanFlow {
            mesh,
            u: &self.u,
            phi: &self.phi,
            nu: self.nu,
            dt,
            solution: &self.solution,
            final_iter: self.controls.algorithm == Algorithm::Pimple,
            phase: alpha_phi.as_ref().map(|ap| turbulence::Phase {
                alpha: &self.alpha,
                alpha_old: &self.alpha_old,
                alpha_phi: ap,
            }),
        };
        self.turbulence.correct(&mean, log)?;
        self.dt_prev = Some(dt);
        Ok(())
    }

    /// `backward`'s weights for this step: v1912 takes the old-old step as `GREAT` while the time
    /// index is below 2 (the first step of a run).
    /// ESI's ddtCorr flux of U for the step's ddt scheme (Euler or backward), shared by the
    /// pimpleFoam and DPMFoam pressure correctors.
    fn ddt_corr(&self, mesh: &FvMesh, dt: f64) -> SurfaceField {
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

    /// OpenFOAM's time index of the current step (counting the steps of earlier runs).
    fn time_index(&self) -> i64 {
        self.start_index + self.step_index as i64
    }

    /// Crank-Nicolson: this step's weights. v1912 makes a `ddt0` field at its first use (its
    /// time index then stays that of its creation or of the restart), so it is brought up again at
    /// every later use, once per operator call: `ddt0(U)` once per momentum matrix,
    /// `ddtCorrDdt0(U)`/`ddtCorrDdt0(phi)` once per ddtCorr (per pressure corrector).
    fn begin_crank_nicolson(&mut self, dt: f64) {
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
    fn crank_nicolson_ddt0(&mut self) {
        if let Some(cn) = self.cn.as_mut() {
            let k = cn.ddt0_u.k;
            k.update_vol(&mut cn.ddt0_u.field, &self.u_old, &self.u_old_old);
        }
    }

    /// Brings `ddt0(alpha,U)` to the old time for DPMFoam's momentum matrix (if due this step).
    fn crank_nicolson_ddt0_dpm(&mut self, mesh: &FvMesh) {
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
    fn crank_nicolson_ddt_corr0(&mut self) {
        if let Some(cn) = self.cn.as_mut() {
            let k = cn.corr_u.k;
            k.update_vol(&mut cn.corr_u.field, &self.u_old, &self.u_old_old);
            let k = cn.corr_phi.k;
            k.update_surface(&mut cn.corr_phi.field, &self.phi_old, &self.phi_old_old);
        }
    }

    fn backward_coeffs(&self, dt: f64) -> ddt::BackwardCoeffs {
        // After a restart (time index 2 or more, no step taken in this run yet) the previous
        // step is v1912's deltaT0, the step itself with a fixed step.
        let dt0 = if self.time_index() < 2 {
            None
        } else {
            Some(self.dt_prev.unwrap_or(dt))
        };
        ddt::BackwardCoeffs::new(dt, dt0)
    }

    fn momentum_matrix(&self, mesh: &FvMesh, dt: f64) -> FoamResult<FvMatrix<V3>> {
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
            // solve(UEqn == -grad(p)) on UEqn itself, its source restored afterwards (exactly:
            // the saved values come back), so no copy of the whole matrix is made.
            self.source_buf.clone_from(&u_eqn.source);
            let gp = crate::fv::grad::scalar(mesh, &self.p, self.schemes.grad_p)?;
            let neg: Vec<V3> = gp.iter().map(|g| -g).collect();
            u_eqn.add_explicit_rhs(mesh, &neg);
            let name = if pimple && final_outer {
                format!("{}Final", self.u.name)
            } else {
                self.u.name.clone()
            };
            let ctl = cached_solver(&mut self.solver_cache, &self.solution, &name)?;
            let perfs = u_eqn.solve(mesh, &mut self.u, ctl);
            std::mem::swap(&mut u_eqn.source, &mut self.source_buf);
            let perfs = perfs?;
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
            constrain_hbya(mesh, &self.u, &mut hbya);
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
                if let Some((cell, value)) = self.p_ref {
                    p_eqn.set_reference(cell, value);
                }
                let final_inner = corr == n_corr && non_orth == n_non_orth && final_outer;
                let name = if final_inner { "pFinal" } else { "p" };
                let ctl = cached_solver(&mut self.solver_cache, &self.solution, name)?;
                let perfs = p_eqn.solve(mesh, &mut self.p, ctl)?;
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
            if let (Some(alpha), Some(prev)) = (p_relax, &p_prev) {
                // p = prev + alpha (p - prev), on the patches too (OpenFOAM's `operator==`).
                for (x, o) in self.p.internal.iter_mut().zip(&prev.internal) {
                    *x = o + alpha * (*x - o);
                }
                for (pf, po) in self.p.patches.iter_mut().zip(&prev.patches) {
                    for (x, o) in pf.value.iter_mut().zip(&po.value) {
                        *x = o + alpha * (*x - o);
                    }
                }
            }
            let gp = crate::fv::grad::scalar(mesh, &self.p, self.schemes.grad_p)?;
            for c in 0..mesh.n_cells {
                self.u.internal[c] = hbya.internal[c] - gp[c] * r_au[c];
            }
            self.u.update_fluxes(mesh, &self.phi);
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

    /// DPMFoam's momentum matrix: ddt(alpha, U) + div(alphaPhi, U) - Sp(ddt(alpha) + div(alphaPhi))
    /// + divDevRhoReff with alpha inside (laminar Stokes).
    fn momentum_matrix_dpm(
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
            // The default mode keeps the diagonal's explicit partner here ([`coupling`]).
            if self.carry.enabled {
                for (s, p) in m.source.iter_mut().zip(&self.carry.pair) {
                    *s += p;
                }
            }
        }
        // Sources beside the cloud's: the case's fvOptions (v1912's DPMFoam has none; coarsefoam
        // applies them as pimpleFoam does) and the explicit per-cell source.
        self.options
            .subtract_from(mesh, &self.u.name, self.time, &self.u.internal, &mut m);
        // meanVelocityForce (v1912's DPMFoam has no fvOptions): a uniform force per unit volume of
        // the mixture, as the pressure gradient acts in UcEqn (coarsefoam's extension; DESIGN.md).
        self.options
            .add_mean_velocity_force(mesh, &self.u.name, &mut m);
        if let Some(s) = &self.momentum_source {
            m.add_explicit_rhs(mesh, s);
        }
        Ok(m)
    }

    /// One PIMPLE outer iteration of DPMFoam's continuous phase (reference section 1.5/1.6).
    fn outer_iteration_dpm(
        &mut self,
        mesh: &FvMesh,
        dt: f64,
        final_outer: bool,
        log: &mut dyn FnMut(&str),
    ) -> FoamResult<()> {
        let alpha_f = fvc::interpolate_scalar(mesh, &self.alpha, "alphacf");
        let mut alpha_phi = self.phi.clone();
        alpha_phi.name = "alphaPhic".into();
        for (x, a) in alpha_phi.internal.iter_mut().zip(&alpha_f.internal) {
            *x *= a;
        }
        for (pv, pa) in alpha_phi.patches.iter_mut().zip(&alpha_f.patches) {
            for (x, a) in pv.iter_mut().zip(pa) {
                *x *= a;
            }
        }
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
        let mut r_au_f = SurfaceField::zeros(mesh, "Dp", self.p.dims.clone(), false);
        for f in 0..mesh.n_internal {
            let w = mesh.weights[f];
            r_au_f.internal[f] =
                w * r_au[mesh.owner[f] as usize] + (1.0 - w) * r_au[mesh.neighbour[f] as usize];
        }
        for (pi, p) in mesh.patches.iter().enumerate() {
            // Cyclic faces interpolate the cells on both sides.
            if let Some(v) = fvc::coupled_face_values(p, &r_au) {
                r_au_f.patches[pi] = v;
                continue;
            }
            for (i, c) in p.face_cells.iter().enumerate() {
                r_au_f.patches[pi][i] = r_au[*c as usize];
            }
        }
        // The face forces: (rAUc cloudVolSUSu / rhoc)_f . S_f + rAUcf (g . S_f) (no alpha_cf on
        // gravity in v1912).
        let mut phic_forces = SurfaceField::zeros(mesh, "phicForces", self.phi.dims.clone(), true);
        let cloud_f = self
            .cloud_source
            .as_ref()
            .map(|cs| match self.cloud_faces_lean {
                false => coupling::conservative_face_forces(mesh, cs, &r_au_f),
                true => cloud_face_forces(mesh, cs, &r_au),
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
        if self.controls.momentum_predictor {
            let (si, sb) = crate::fv::sn_grad::sn_grad_mag_sf(
                mesh,
                &self.p,
                self.schemes.sn_grad_p,
                self.schemes.grad_p,
            )?;
            let fi: Vec<f64> = (0..mesh.n_internal)
                .map(|f| phic_forces.internal[f] / r_au_f.internal[f] - si[f])
                .collect();
            let fb: Vec<Vec<f64>> = (0..mesh.patches.len())
                .map(|pi| {
                    (0..mesh.patches[pi].size)
                        .map(|i| phic_forces.patches[pi][i] / r_au_f.patches[pi][i] - sb[pi][i])
                        .collect()
                })
                .collect();
            let rhs = fvc::reconstruct(mesh, &fi, &fb);
            // As in the pimpleFoam predictor: solve on UcEqn itself with the reconstructed forces
            // added to its source, then put the saved source back (no copy of the matrix).
            self.source_buf.clone_from(&u_eqn.source);
            u_eqn.add_explicit_rhs(mesh, &rhs);
            let name = if final_outer {
                format!("{}Final", self.u.name)
            } else {
                self.u.name.clone()
            };
            let ctl = cached_solver(&mut self.solver_cache, &self.solution, &name)?;
            let perfs = u_eqn.solve(mesh, &mut self.u, ctl);
            std::mem::swap(&mut u_eqn.source, &mut self.source_buf);
            log_perfs(&perfs?, log);
            self.correct_options(mesh, log);
        }
        let n_corr = self.controls.n_corr;
        let n_non_orth = self.controls.n_non_orth;
        for corr in 1..=n_corr {
            let h = u_eqn.h(mesh, &self.u.internal);
            let mut hbya = self.u.clone();
            hbya.name = "HbyA".into();
            for (x, (h, ra)) in hbya.internal.iter_mut().zip(h.iter().zip(&r_au)) {
                *x = h * *ra;
            }
            constrain_hbya(mesh, &self.u, &mut hbya);
            let mut phi_hbya = fvc::flux(mesh, &hbya, "phiHbyA");
            self.crank_nicolson_ddt_corr0();
            let ddt_corr = self.ddt_corr(mesh, dt);
            for f in 0..mesh.n_internal {
                phi_hbya.internal[f] +=
                    alpha_f.internal[f] * r_au_f.internal[f] * ddt_corr.internal[f];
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
            for (x, y) in phi_hbya.internal.iter_mut().zip(&phic_forces.internal) {
                *x += y;
            }
            for (pv, pf) in phi_hbya.patches.iter_mut().zip(&phic_forces.patches) {
                for (x, y) in pv.iter_mut().zip(pf) {
                    *x += y;
                }
            }
            constrain_pressure(mesh, &mut self.p, &self.u, &phi_hbya, &r_au_f);
            self.p.update_fluxes(mesh, &self.phi);
            self.p.update_total_pressure(&self.phi, &self.u);
            let mut gamma = r_au_f.clone();
            let mut a_phi = phi_hbya.clone();
            for f in 0..mesh.n_internal {
                gamma.internal[f] *= alpha_f.internal[f];
                a_phi.internal[f] *= alpha_f.internal[f];
            }
            for pi in 0..mesh.patches.len() {
                for i in 0..mesh.patches[pi].size {
                    gamma.patches[pi][i] *= alpha_f.patches[pi][i];
                    a_phi.patches[pi][i] *= alpha_f.patches[pi][i];
                }
            }
            let mut div_a_phi = Vec::new();
            fvc::div(mesh, &a_phi, &mut div_a_phi);
            for non_orth in 0..=n_non_orth {
                // fvc::ddt(alphac) is called for each pressure equation built.
                let dadt = self.ddt_alpha_call(mesh, dt);
                let rhs: Vec<f64> = div_a_phi.iter().zip(&dadt).map(|(d, a)| d + a).collect();
                let mut p_eqn =
                    fvm::laplacian(mesh, fvm::Gamma::Faces(&gamma), &self.p, self.schemes.lap_p)?;
                p_eqn.add_explicit_rhs(mesh, &rhs);
                if let Some((cell, value)) = self.p_ref {
                    p_eqn.set_reference(cell, value);
                }
                let final_inner = corr == n_corr && non_orth == n_non_orth && final_outer;
                let name = if final_inner { "pFinal" } else { "p" };
                let ctl = cached_solver(&mut self.solver_cache, &self.solution, name)?;
                let perfs = p_eqn.solve(mesh, &mut self.p, ctl)?;
                log_perfs(&perfs, log);
                if non_orth == n_non_orth {
                    let (fi, fb) = p_eqn.flux(mesh, &self.p);
                    let mut ri = vec![0.0; mesh.n_internal];
                    for f in 0..mesh.n_internal {
                        let fl = fi[f] / alpha_f.internal[f];
                        self.phi.internal[f] = phi_hbya.internal[f] - fl;
                        ri[f] = (phic_forces.internal[f] - fl) / r_au_f.internal[f];
                    }
                    let mut rb: Vec<Vec<f64>> = Vec::with_capacity(mesh.patches.len());
                    for pi in 0..mesh.patches.len() {
                        let mut v = Vec::with_capacity(mesh.patches[pi].size);
                        for i in 0..mesh.patches[pi].size {
                            let fl = fb[pi][i] / alpha_f.patches[pi][i];
                            self.phi.patches[pi][i] = phi_hbya.patches[pi][i] - fl;
                            v.push((phic_forces.patches[pi][i] - fl) / r_au_f.patches[pi][i]);
                        }
                        rb.push(v);
                    }
                    if let (Some(alpha), Some(prev)) = (p_relax, &p_prev) {
                        for (x, o) in self.p.internal.iter_mut().zip(&prev.internal) {
                            *x = o + alpha * (*x - o);
                        }
                        for (pf, po) in self.p.patches.iter_mut().zip(&prev.patches) {
                            for (x, o) in pf.value.iter_mut().zip(&po.value) {
                                *x = o + alpha * (*x - o);
                            }
                        }
                    }
                    let rec = fvc::reconstruct(mesh, &ri, &rb);
                    for c in 0..mesh.n_cells {
                        self.u.internal[c] = hbya.internal[c] + rec[c] * r_au[c];
                    }
                    self.u.update_fluxes(mesh, &self.phi);
                    self.u.correct_boundary_conditions(mesh);
                    self.correct_options(mesh, log);
                }
            }
            self.continuity_errors_dpm(mesh, dt, &alpha_f, log);
        }
        Ok(())
    }

    fn continuity_errors_dpm(
        &mut self,
        mesh: &FvMesh,
        dt: f64,
        alpha_f: &SurfaceField,
        log: &mut dyn FnMut(&str),
    ) {
        let mut ap = self.phi.clone();
        for (x, a) in ap.internal.iter_mut().zip(&alpha_f.internal) {
            *x *= a;
        }
        for (pv, pa) in ap.patches.iter_mut().zip(&alpha_f.patches) {
            for (x, a) in pv.iter_mut().zip(pa) {
                *x *= a;
            }
        }
        fvc::div(mesh, &ap, &mut self.div_buf);
        let dadt = self.ddt_alpha_call(mesh, dt);
        for c in 0..mesh.n_cells {
            self.div_buf[c] += dadt[c];
        }
        self.log_continuity(mesh, dt, log);
    }

    fn continuity_errors(&mut self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) {
        fvc::div(mesh, &self.phi, &mut self.div_buf);
        self.log_continuity(mesh, dt, log);
    }

    /// Prints the continuity-error line of the cell field in `div_buf` (1/s).
    fn log_continuity(&mut self, mesh: &FvMesh, dt: f64, log: &mut dyn FnMut(&str)) {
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
        if self.schemes.ddt_u == DdtScheme::Backward {
            // The old levels, for a restart: backward uses both fields' old-old levels from the
            // first step, and v1912 writes U_0 and phi_0 from then on.
            let mut u0 = self.u_old.clone();
            u0.name = format!("{}_0", self.u.name);
            u0.write(mesh, &td.path(&u0.name)?, name, opts)?;
            let mut phi0 = self.phi_old.clone();
            phi0.name = format!("{}_0", self.phi.name);
            phi0.write(mesh, &td.path(&phi0.name)?, name, opts)?;
        }
        if let Some(cn) = &self.cn {
            // The old levels, for a restart, as v1912 writes them once a field's old-old level
            // exists: U's from the first step, phi's from the step after its first use.
            let mut u0 = self.u_old.clone();
            u0.name = format!("{}_0", self.u.name);
            u0.write(mesh, &td.path(&u0.name)?, name, opts)?;
            let phi0_from = match cn.corr_phi.start {
                ddt::Ddt0Start::Fresh(s) => s + 2,
                ddt::Ddt0Start::Restart => self.start_index + 2,
            };
            if self.time_index() >= phi0_from {
                let mut phi0 = self.phi_old.clone();
                phi0.name = format!("{}_0", self.phi.name);
                phi0.write(mesh, &td.path(&phi0.name)?, name, opts)?;
            }
            for f in [&cn.ddt0_u.field, &cn.corr_u.field] {
                f.write(mesh, &td.path(&f.name)?, name, opts)?;
            }
            let f = &cn.corr_phi.field;
            f.write(mesh, &td.path(&f.name)?, name, opts)?;
            if let Some((_, d)) = &cn.alpha {
                d.field.write(mesh, &td.path(&d.field.name)?, name, opts)?;
            }
        }
        self.options.write_state(td, name, opts)?;
        self.turbulence.write(mesh, td, name, opts)?;
        Ok(())
    }
}

/// True for the ddt schemes that use two old time levels.
fn three_level(s: DdtScheme) -> bool {
    matches!(s, DdtScheme::Backward | DdtScheme::CrankNicolson(_))
}

/// `index` and `deltaT` (s) of a start directory's uniform/time; `(0, None)` without one.
fn read_time_index(start_dir: &Path) -> FoamResult<(i64, Option<f64>)> {
    let path = start_dir.join("uniform/time");
    if !path.exists() {
        return Ok((0, None));
    }
    let f = crate::foam::read_file(&path)?;
    let index = f.body.label_or("index", 0)?.max(0);
    let dt = match f.body.get("deltaT") {
        Some(_) => Some(f.body.scalar("deltaT")?),
        None => None,
    };
    Ok((index, dt))
}

/// True if the laplacian scheme has an explicit non-orthogonal correction (which takes the
/// field's gradient scheme).
fn corrected(s: LaplacianScheme) -> bool {
    matches!(
        s.sn_grad,
        crate::case::schemes::SnGrad::Corrected | crate::case::schemes::SnGrad::Limited(_)
    )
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

/// `(rAUc cloudVolSUSu / rhoc)_f . S_f` (v1912's face forces).
fn cloud_face_forces(
    mesh: &FvMesh,
    cs: &crate::fv::source::CarrierSource,
    r_au: &[f64],
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let cell: Vec<V3> = cs
        .su
        .iter()
        .zip(r_au)
        .map(|(s, r)| s * *r / cs.rho_c)
        .collect();
    face_fluxes(mesh, &cell)
}

/// `cell_f . S_f` of a cell vector field: linear on internal faces; on the patches the cell value
/// (cloudVolSUSu is zeroGradient, rAUc extrapolated), reflected half-way on symmetry patches
/// (their constraint evaluation) and interpolated across cyclic ones.
fn face_fluxes(mesh: &FvMesh, cell: &[V3]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let fi = (0..mesh.n_internal)
        .map(|f| {
            let w = mesh.weights[f];
            let v = cell[mesh.owner[f] as usize] * w + cell[mesh.neighbour[f] as usize] * (1.0 - w);
            v.dot(&mesh.sf[f])
        })
        .collect();
    let fb = mesh
        .patches
        .iter()
        .map(|p| {
            let coupled = fvc::coupled_face_values(p, cell);
            (0..p.size)
                .map(|i| {
                    let c = cell[p.face_cells[i] as usize];
                    let v = match (&coupled, p.kind.as_str()) {
                        (Some(cv), _) => cv[i],
                        (None, "symmetry" | "symmetryPlane") => {
                            let n = p.nf[i];
                            (c + (c - n * (2.0 * n.dot(&c)))) / 2.0
                        }
                        _ => c,
                    };
                    v.dot(&mesh.sf[p.start + i])
                })
                .collect()
        })
        .collect();
    (fi, fb)
}

/// The controls of fvSolution's `solvers` entry for `name`, read on first use and kept in `cache`.
fn cached_solver<'a>(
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
fn constrain_pressure(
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

/// The ExecutionTime of a log line for `seconds`: at OpenFOAM's CPU-clock resolution (0.01 s), then
/// at the log precision, as v1912 prints its tick count (`0.42`, or `0.41999999999999998` at
/// writePrecision 17).
pub fn execution_time(seconds: f64) -> String {
    g6((seconds * 100.0).round() / 100.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Geometry;
    use crate::mesh::boxmesh::box_mesh;

    /// A DPMFoam-form case on disk (fields, schemes, solution, transport) for a mesh of one
    /// `walls` patch; the mesh itself stays in memory.
    fn dpm_case(name: &str) -> std::path::PathBuf {
        let case =
            std::env::temp_dir().join(format!("coarsefoam-flow-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&case);
        let write = |rel: &str, class: &str, body: &str| {
            let p = case.join(rel);
            std::fs::create_dir_all(p.parent().expect("parent")).expect("mkdir");
            let object = rel.rsplit('/').next().expect("file name");
            let header = format!(
                "FoamFile {{ version 2.0; format ascii; class {class}; object {object}; }}\n"
            );
            std::fs::write(p, format!("{header}{body}")).expect("write");
        };
        write(
            "system/fvSchemes",
            "dictionary",
            "ddtSchemes { default Euler; }\ngradSchemes { default Gauss linear; }\n\
             divSchemes { default none; div(alphaPhi.air,U.air) Gauss linear; \
             div(((alpha.air*nuEff.air)*dev2(T(grad(U.air))))) Gauss linear; }\n\
             laplacianSchemes { default Gauss linear corrected; }\n\
             interpolationSchemes { default linear; }\nsnGradSchemes { default corrected; }\n",
        );
        write(
            "system/fvSolution",
            "dictionary",
            "solvers {\n p { solver PCG; preconditioner DIC; tolerance 1e-12; relTol 0; }\n\
             pFinal { $p; }\n \"(U.air|U.airFinal)\" { solver smoothSolver; \
             smoother symGaussSeidel; tolerance 1e-12; relTol 0; }\n}\n\
             PIMPLE { momentumPredictor yes; nOuterCorrectors 1; nCorrectors 2; \
             nNonOrthogonalCorrectors 0; pRefCell 0; pRefValue 0; }\n",
        );
        write(
            "constant/transportProperties",
            "dictionary",
            "continuousPhase air;\nrho.air 1;\ntransportModel Newtonian;\nnu 1e-3;\n",
        );
        write(
            "constant/turbulenceProperties",
            "dictionary",
            "simulationType laminar;\n",
        );
        write(
            "0/U.air",
            "volVectorField",
            "dimensions [0 1 -1 0 0 0 0];\ninternalField uniform (0 0 0);\n\
             boundaryField { walls { type noSlip; } }\n",
        );
        write(
            "0/p",
            "volScalarField",
            "dimensions [0 2 -2 0 0 0 0];\ninternalField uniform 0;\n\
             boundaryField { walls { type zeroGradient; } }\n",
        );
        case
    }

    /// The first step's `ddt(alphac)` is the change from the start cloud's alpha_c (createFields)
    /// to the first step's in the default mode, and zero with v1912's lazily stored old value.
    #[test]
    fn first_step_ddt_alpha_sees_the_start_cloud_except_in_v1912() {
        let case = dpm_case("ddt-alpha");
        let m = box_mesh([2, 2, 2], [1.0, 1.0, 1.0]);
        let fv = FvMesh::try_new(&m, &Geometry::new(&m)).expect("fv mesh");
        let the_case = Case::without_control(&case).expect("case");
        let dt = 0.01;
        let a0 = vec![1.0, 0.9, 0.8, 1.0, 1.0, 0.95, 1.0, 0.7];
        let a1 = vec![0.9, 0.9, 0.85, 1.0, 0.6, 0.95, 1.0, 0.75];
        for mode in [crate::compat::Mode::Accurate, crate::compat::Mode::V1912] {
            let mut flow = Flow::read(&the_case, &case.join("0"), &fv).expect("flow");
            assert_eq!(flow.form, Form::Dpm);
            flow.set_quirks(&mode.quirks());
            flow.set_alpha_c(&fv, &a0);
            flow.set_alpha_c(&fv, &a1);
            for c in 0..8 {
                let want = match mode {
                    crate::compat::Mode::Accurate => (a1[c] - a0[c]) / dt,
                    crate::compat::Mode::V1912 => 0.0,
                };
                let got = flow.ddt_alpha(c, dt);
                assert!(
                    (got - want).abs() < 1e-12,
                    "{mode:?} cell {c}: {got} vs {want}"
                );
            }
        }
        let _ = std::fs::remove_dir_all(&case);
    }
}

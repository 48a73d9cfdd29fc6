//! The carrier phase: incompressible PISO (icoFoam) and PIMPLE (pimpleFoam; DPMFoam's form with
//! alpha_c = 1 while no cloud acts on it), step for step as OpenFOAM v1912 does them, with its log.
//!
//! This file holds the carrier's state (`Flow`, its schemes and time-level data); each concept's
//! behaviour has a file: `read.rs` (`Flow::read`), `step.rs` (the Courant numbers, one step, the
//! turbulence correction), `time_levels.rs` (old levels, backward, Crank-Nicolson, ddtCorr),
//! `momentum.rs` (the momentum matrices and predictor), `pressure.rs` (the PISO/PIMPLE
//! correctors and what both forms share), `dpm.rs` (DPMFoam's alpha_c-weighted form),
//! `write.rs` and `restart.rs` (the fields and state a restart reads).

// Face and cell loops index several parallel arrays (owner, neighbour, weights, coefficients) by
// the same face or cell number; explicit indices keep them in step and readable.
#![allow(clippy::needless_range_loop)]

mod coupling;
mod dpm;
mod momentum;
mod pressure;
mod read;
mod restart;
pub mod settings;
mod step;
mod time_levels;
pub mod turbulence;
mod write;

use nalgebra::Vector3;

use crate::case::schemes::{DdtScheme, GradScheme, Interp, LaplacianScheme};
use crate::case::solution::FvSolution;
use crate::field::{SurfaceField, VolField};
use crate::foam::write::fmt_scalar;
use crate::fv::ddt;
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
    carry: CouplingCarry,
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

/// What the semi-implicit coupling carries from one step to the next (flow/coupling.rs).
#[derive(Clone, Debug, Default)]
struct CouplingCarry {
    /// The case may ask for the conserving coupling (false in `--compat v1912`).
    allowed: bool,
    /// The current source asks for it (`sourceTerms.conservative`) and it is allowed.
    enabled: bool,
    /// The carrier velocity when the last source was set (U_old of that step).
    u_at_source: Vec<V3>,
    /// The last source's diagonal, `-UCoeff/(dt rho_c)` per cell (m^3/s).
    diag: Vec<f64>,
    /// The last source's time step (s).
    dt: f64,
    /// A difference read from a restart state, given to the first source after the restart.
    restored: Option<Vec<V3>>,
    /// The implicit drag's explicit partner, `UCoeff/(dt rho_c) U_old` per cell (m^4/s^2,
    /// volume-integrated), which the default mode keeps in the cell's equation beside the
    /// diagonal instead of moving it to the faces.
    pair: Vec<V3>,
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

/// `x` at the log precision (controlDict's writePrecision), as v1912's log prints it.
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
    /// The velocity of the previous time level (m/s): after a step, the value before it.
    pub fn u_old(&self) -> &VolField<V3> {
        &self.u_old
    }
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
    use crate::case::Case;
    use crate::field::FvMesh;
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

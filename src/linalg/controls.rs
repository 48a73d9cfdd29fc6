//! What a solve is asked to do (from an fvSolution `solvers` entry) and what it did.

use std::fmt;

/// A preconditioner of `PCG` / `PBiCGStab`, by OpenFOAM's name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preconditioner {
    /// `none`: the identity.
    None,
    /// `diagonal`: Jacobi, `1/diag`.
    Diagonal,
    /// `DIC`: diagonal incomplete Cholesky (symmetric matrices).
    Dic,
    /// `FDIC`: DIC with precomputed face factors (same numbers as DIC up to round-off; symmetric).
    Fdic,
    /// `DILU`: diagonal incomplete LU (asymmetric matrices).
    Dilu,
    /// `GAMG` (dictionary form `preconditioner { preconditioner GAMG; ... }`): V-cycles from zero,
    /// controlled by [`SolverControls::gamg_preconditioner`].
    Gamg,
}

impl Preconditioner {
    /// Every accepted name, for error messages.
    pub const NAMES: &'static [&'static str] = &["DIC", "DILU", "FDIC", "GAMG", "diagonal", "none"];

    /// OpenFOAM's name.
    pub fn name(self) -> &'static str {
        match self {
            Preconditioner::None => "none",
            Preconditioner::Diagonal => "diagonal",
            Preconditioner::Dic => "DIC",
            Preconditioner::Fdic => "FDIC",
            Preconditioner::Dilu => "DILU",
            Preconditioner::Gamg => "GAMG",
        }
    }

    /// The preconditioner called `name`, if there is one.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "none" => Preconditioner::None,
            "diagonal" => Preconditioner::Diagonal,
            "DIC" => Preconditioner::Dic,
            "FDIC" => Preconditioner::Fdic,
            "DILU" => Preconditioner::Dilu,
            "GAMG" => Preconditioner::Gamg,
            _ => return None,
        })
    }

    /// Whether OpenFOAM accepts it for a symmetric (`true`) or an asymmetric (`false`) matrix.
    pub fn accepts(self, symmetric: bool) -> bool {
        match self {
            Preconditioner::None | Preconditioner::Diagonal | Preconditioner::Gamg => true,
            Preconditioner::Dic | Preconditioner::Fdic => symmetric,
            Preconditioner::Dilu => !symmetric,
        }
    }

    /// The names OpenFOAM accepts for a symmetric or an asymmetric matrix.
    pub fn names_for(symmetric: bool) -> &'static str {
        if symmetric {
            "DIC FDIC GAMG diagonal none"
        } else {
            "DILU GAMG diagonal none"
        }
    }
}

/// A smoother of `smoothSolver` and `GAMG`, by OpenFOAM's name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Smoother {
    /// `GaussSeidel`: one forward sweep per sweep.
    GaussSeidel,
    /// `nonBlockingGaussSeidel`: the same as GaussSeidel on one process (symmetric matrices).
    NonBlockingGaussSeidel,
    /// `symGaussSeidel`: a forward then a backward sweep.
    SymGaussSeidel,
    /// `DIC`: residual correction through the DIC factorisation (symmetric).
    Dic,
    /// `FDIC`: as DIC (symmetric).
    Fdic,
    /// `DILU`: residual correction through the DILU factorisation (asymmetric).
    Dilu,
    /// `DICGaussSeidel`: DIC sweeps then Gauss-Seidel sweeps (symmetric).
    DicGaussSeidel,
    /// `DILUGaussSeidel`: DILU sweeps then Gauss-Seidel sweeps (asymmetric).
    DiluGaussSeidel,
}

impl Smoother {
    /// Every accepted name, for error messages.
    pub const NAMES: &'static [&'static str] = &[
        "DIC",
        "DICGaussSeidel",
        "DILU",
        "DILUGaussSeidel",
        "FDIC",
        "GaussSeidel",
        "nonBlockingGaussSeidel",
        "symGaussSeidel",
    ];

    /// OpenFOAM's name.
    pub fn name(self) -> &'static str {
        match self {
            Smoother::GaussSeidel => "GaussSeidel",
            Smoother::NonBlockingGaussSeidel => "nonBlockingGaussSeidel",
            Smoother::SymGaussSeidel => "symGaussSeidel",
            Smoother::Dic => "DIC",
            Smoother::Fdic => "FDIC",
            Smoother::Dilu => "DILU",
            Smoother::DicGaussSeidel => "DICGaussSeidel",
            Smoother::DiluGaussSeidel => "DILUGaussSeidel",
        }
    }

    /// The smoother called `name`, if there is one.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "GaussSeidel" => Smoother::GaussSeidel,
            "nonBlockingGaussSeidel" => Smoother::NonBlockingGaussSeidel,
            "symGaussSeidel" => Smoother::SymGaussSeidel,
            "DIC" => Smoother::Dic,
            "FDIC" => Smoother::Fdic,
            "DILU" => Smoother::Dilu,
            "DICGaussSeidel" => Smoother::DicGaussSeidel,
            "DILUGaussSeidel" => Smoother::DiluGaussSeidel,
            _ => return None,
        })
    }

    /// Whether OpenFOAM accepts it for a symmetric (`true`) or an asymmetric (`false`) matrix.
    pub fn accepts(self, symmetric: bool) -> bool {
        match self {
            Smoother::GaussSeidel | Smoother::SymGaussSeidel => true,
            Smoother::NonBlockingGaussSeidel
            | Smoother::Dic
            | Smoother::Fdic
            | Smoother::DicGaussSeidel => symmetric,
            Smoother::Dilu | Smoother::DiluGaussSeidel => !symmetric,
        }
    }

    /// The names OpenFOAM accepts for a symmetric or an asymmetric matrix.
    pub fn names_for(symmetric: bool) -> &'static str {
        if symmetric {
            "DIC DICGaussSeidel FDIC GaussSeidel nonBlockingGaussSeidel symGaussSeidel"
        } else {
            "DILU DILUGaussSeidel GaussSeidel symGaussSeidel"
        }
    }
}

/// How GAMG builds its coarse levels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Agglomerator {
    /// `faceAreaPair`: pairs cells across the faces of largest (perturbed) area; needs face weights
    /// from the mesh in [`GamgControls::face_weights`].
    FaceAreaPair,
    /// `algebraicPair`: pairs cells across the faces of largest off-diagonal coefficient magnitude.
    AlgebraicPair,
}

/// The controls of a `GAMG` solve (OpenFOAM v1912's keys and defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct GamgControls {
    /// `smoother`.
    pub smoother: Smoother,
    /// `agglomerator` (default faceAreaPair).
    pub agglomerator: Agglomerator,
    /// `nCellsInCoarsestLevel` (default 10).
    pub n_cells_in_coarsest_level: usize,
    /// `mergeLevels` (default 1).
    pub merge_levels: usize,
    /// `nPreSweeps` (default 0).
    pub n_pre_sweeps: usize,
    /// `preSweepsLevelMultiplier` (default 1).
    pub pre_sweeps_level_multiplier: usize,
    /// `maxPreSweeps` (default 4).
    pub max_pre_sweeps: usize,
    /// `nPostSweeps` (default 2).
    pub n_post_sweeps: usize,
    /// `postSweepsLevelMultiplier` (default 1).
    pub post_sweeps_level_multiplier: usize,
    /// `maxPostSweeps` (default 4).
    pub max_post_sweeps: usize,
    /// `nFinestSweeps` (default 2).
    pub n_finest_sweeps: usize,
    /// `interpolateCorrection` (default no).
    pub interpolate_correction: bool,
    /// `scaleCorrection`; `None`: OpenFOAM's default, yes for a symmetric matrix, no for an asymmetric one.
    pub scale_correction: Option<bool>,
    /// `directSolveCoarsest` (default no): factorise the coarsest level instead of iterating on it.
    pub direct_solve_coarsest: bool,
    /// Face weights for `faceAreaPair`, one per internal face, set by the caller from the mesh with
    /// [`super::face_area_pair_weights`]; without them GAMG weighs faces by `|upper|` (algebraicPair).
    pub face_weights: Option<std::sync::Arc<[f64]>>,
}

impl Default for GamgControls {
    fn default() -> Self {
        GamgControls {
            smoother: Smoother::GaussSeidel,
            agglomerator: Agglomerator::FaceAreaPair,
            n_cells_in_coarsest_level: 10,
            merge_levels: 1,
            n_pre_sweeps: 0,
            pre_sweeps_level_multiplier: 1,
            max_pre_sweeps: 4,
            n_post_sweeps: 2,
            post_sweeps_level_multiplier: 1,
            max_post_sweeps: 4,
            n_finest_sweeps: 2,
            interpolate_correction: false,
            scale_correction: None,
            direct_solve_coarsest: false,
            face_weights: None,
        }
    }
}

/// GAMG as a preconditioner: its own controls, the tolerance its coarsest level is solved to, and
/// `nVcycles` (default 2).
#[derive(Clone, Debug, PartialEq)]
pub struct GamgPreconditionerControls {
    /// The multigrid controls.
    pub gamg: GamgControls,
    /// `tolerance` of the preconditioner dictionary (default 1e-6), for the coarsest level.
    pub tolerance: f64,
    /// `relTol` of the preconditioner dictionary (default 0), for the coarsest level.
    pub rel_tol: f64,
    /// `nVcycles` (default 2).
    pub n_vcycles: usize,
}

/// Which algorithm solves the equation.
#[derive(Clone, Debug, PartialEq)]
pub enum SolverKind {
    /// `PCG` (symmetric matrices only) with its `preconditioner`.
    Pcg {
        /// The preconditioner.
        precond: Preconditioner,
    },
    /// `PBiCG` (asymmetric matrices only) with its `preconditioner`.
    PBiCG {
        /// The preconditioner.
        precond: Preconditioner,
    },
    /// `PBiCGStab` with its `preconditioner`.
    PBiCGStab {
        /// The preconditioner.
        precond: Preconditioner,
    },
    /// `smoothSolver`: `n_sweeps` smoother sweeps between residual checks (negative: that many sweeps,
    /// no residuals).
    Smooth {
        /// The smoother.
        smoother: Smoother,
        /// `nSweeps` (default 1).
        n_sweeps: i64,
    },
    /// `GAMG`.
    Gamg(Box<GamgControls>),
    /// `diagonal`: `x = b / diag` (OpenFOAM selects it itself for a matrix without off-diagonals).
    Diagonal,
}

/// How to solve one equation, from an fvSolution `solvers` entry.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverControls {
    /// The algorithm.
    pub kind: SolverKind,
    /// `tolerance`: absolute normalised residual to reach (default 1e-6).
    pub tolerance: f64,
    /// `relTol`: residual relative to the initial one to reach (default 0: off).
    pub rel_tol: f64,
    /// `maxIter` (default 1000).
    pub max_iter: usize,
    /// `minIter` (default 0).
    pub min_iter: usize,
    /// Where these controls were read (e.g. `system/fvSolution:21:5`), for error messages.
    pub origin: Option<String>,
    /// The controls of a GAMG preconditioner (when `kind` names `Preconditioner::Gamg`).
    pub gamg_preconditioner: Option<Box<GamgPreconditionerControls>>,
}

impl SolverControls {
    /// OpenFOAM's `lduMatrix::solver::defaultMaxIter_`.
    pub const DEFAULT_MAX_ITER: usize = 1000;

    /// `kind` with OpenFOAM's default tolerance 1e-6, relTol 0, maxIter 1000, minIter 0.
    pub fn new(kind: SolverKind) -> Self {
        SolverControls {
            kind,
            tolerance: 1e-6,
            rel_tol: 0.0,
            max_iter: Self::DEFAULT_MAX_ITER,
            min_iter: 0,
            origin: None,
            gamg_preconditioner: None,
        }
    }

    /// Sets the faceAreaPair face weights of GAMG, as solver or as preconditioner (share one `Arc` per
    /// mesh: the agglomeration is cached on the addressing by it).
    pub fn set_face_weights(&mut self, w: std::sync::Arc<[f64]>) {
        if let SolverKind::Gamg(g) = &mut self.kind {
            g.face_weights = Some(w.clone());
        }
        if let Some(p) = &mut self.gamg_preconditioner {
            p.gamg.face_weights = Some(w);
        }
    }

    /// The same controls with `tolerance` and `relTol` replaced.
    pub fn with_tolerance(mut self, tolerance: f64, rel_tol: f64) -> Self {
        self.tolerance = tolerance;
        self.rel_tol = rel_tol;
        self
    }
}

/// OpenFOAM's `solverPerformance::small_` (not `SMALL`), added to the normalisation factor and the relTol threshold.
pub const SOLVER_SMALL: f64 = 1e-20;

/// What one solve did, printed exactly as OpenFOAM prints it:
/// "DICPCG:  Solving for p, Initial residual = 1, Final residual = 7.55e-07, No Iterations 35"
#[derive(Clone, Debug, PartialEq)]
pub struct SolverPerformance {
    /// The solver's printed name (`DICPCG`, `smoothSolver`, `GAMG`, ...).
    pub solver: String,
    /// The field solved for.
    pub field: String,
    /// Normalised residual before the first iteration.
    pub initial_residual: f64,
    /// Normalised residual at the end.
    pub final_residual: f64,
    /// Iterations (sweeps for smoothSolver, V-cycles for GAMG).
    pub n_iterations: usize,
    /// Whether tolerance or relTol was reached.
    pub converged: bool,
    /// Whether the solver stopped on a singular matrix (printed as OpenFOAM's "solution singularity").
    pub singular: bool,
}

impl SolverPerformance {
    pub(crate) fn new(solver: impl Into<String>, field: &str) -> Self {
        SolverPerformance {
            solver: solver.into(),
            field: field.to_string(),
            initial_residual: 0.0,
            final_residual: 0.0,
            n_iterations: 0,
            converged: false,
            singular: false,
        }
    }

    /// OpenFOAM's `checkConvergence`: sets and returns `converged`.
    pub(crate) fn check_convergence(&mut self, tolerance: f64, rel_tol: f64) -> bool {
        self.converged = self.final_residual < tolerance
            || (rel_tol > SOLVER_SMALL && self.final_residual < rel_tol * self.initial_residual);
        self.converged
    }

    /// OpenFOAM's loop test after an iteration: go on while below `maxIter` and not converged, or
    /// below `minIter`. The convergence check (which sets `converged`) runs only below `maxIter`, as in
    /// OpenFOAM's short-circuited condition.
    pub(crate) fn keep_iterating(&mut self, ctl: &SolverControls) -> bool {
        (self.n_iterations < ctl.max_iter && !self.check_convergence(ctl.tolerance, ctl.rel_tol))
            || self.n_iterations < ctl.min_iter
    }

    /// OpenFOAM's `checkSingularity`: sets and returns `singular`.
    pub(crate) fn check_singularity(&mut self, residual: f64) -> bool {
        self.singular = residual < crate::constants::VSMALL;
        self.singular
    }
}

impl fmt::Display for SolverPerformance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:  Solving for {}", self.solver, self.field)?;
        if self.singular {
            write!(f, ":  solution singularity")
        } else {
            write!(
                f,
                ", Initial residual = {}, Final residual = {}, No Iterations {}",
                fmt_log(self.initial_residual),
                fmt_log(self.final_residual),
                self.n_iterations
            )
        }
    }
}

/// A number as C++'s default `ostream` writes it (`%g` with 6 significant digits): `1`, `0.0123457`,
/// `7.55e-07`, `1.23457e+06`.
pub fn fmt_g(v: f64) -> String {
    fmt_g_prec(v, 6)
}

/// The significant digits of the numbers in log lines: OpenFOAM's `IOstream::defaultPrecision`,
/// which controlDict's `writePrecision` sets for the whole process (6 until a run sets it).
static LOG_PRECISION: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(6);

/// Sets the significant digits of log numbers (a run sets its controlDict's `writePrecision`).
pub fn set_log_precision(p: usize) {
    LOG_PRECISION.store(p.max(1), std::sync::atomic::Ordering::Relaxed);
}

/// The significant digits of log numbers (see [`set_log_precision`]).
pub fn log_precision() -> usize {
    LOG_PRECISION.load(std::sync::atomic::Ordering::Relaxed)
}

/// A number for a log line as OpenFOAM's `Info` prints it: `%g` at the log precision.
pub fn fmt_log(v: f64) -> String {
    fmt_g_prec(v, log_precision())
}

/// A number as C++'s `ostream` writes it at precision `p` (`%.<p>g`; 0 counts as 1).
pub fn fmt_g_prec(v: f64, p: usize) -> String {
    if v.is_nan() {
        return "nan".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if v == 0.0 {
        return if v.is_sign_negative() {
            "-0".into()
        } else {
            "0".into()
        };
    }
    let p = p.max(1);
    // Round to p significant digits first: the exponent that decides the style is the rounded one.
    let sci = format!("{v:.*e}", p - 1);
    let (mant, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    if (-4..p as i32).contains(&exp) {
        let decimals = (p as i32 - 1 - exp).max(0) as usize;
        trim_zeros(&format!("{v:.decimals$}"))
    } else {
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{}e{}{:02}", trim_zeros(mant), sign, exp.abs())
    }
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    // The 17-digit literals are pimpleFoam's printed text, kept as printed.
    #[allow(clippy::excessive_precision)]
    fn g_format_as_cpp() {
        assert_eq!(fmt_g(1.0), "1");
        assert_eq!(fmt_g(7.55e-7), "7.55e-07");
        assert_eq!(fmt_g(0.0123456789), "0.0123457");
        assert_eq!(fmt_g(1.0e-4), "0.0001");
        assert_eq!(fmt_g(9.999996e-5), "0.0001");
        assert_eq!(fmt_g(123456.7), "123457");
        assert_eq!(fmt_g(999999.7), "1e+06");
        assert_eq!(fmt_g(2.5e-123), "2.5e-123");
        assert_eq!(fmt_g(0.0), "0");
        assert_eq!(fmt_g(-0.5), "-0.5");
        // writePrecision 17 and 16, as pimpleFoam printed these numbers.
        assert_eq!(
            fmt_g_prec(0.0023014591890552884, 17),
            "0.0023014591890552884"
        );
        assert_eq!(
            fmt_g_prec(7.4105581662958914e-08, 17),
            "7.4105581662958914e-08"
        );
        assert_eq!(fmt_g_prec(0.11971384943837945, 17), "0.11971384943837945");
        assert_eq!(fmt_g_prec(0.8166216052109736, 16), "0.8166216052109736");
        assert_eq!(fmt_g_prec(0.42, 17), "0.41999999999999998");
        assert_eq!(fmt_g_prec(1.0, 17), "1");
        assert_eq!(fmt_g_prec(123456.0, 3), "1.23e+05");
    }

    #[test]
    fn display_as_openfoam() {
        let p = SolverPerformance {
            solver: "DICPCG".into(),
            field: "p".into(),
            initial_residual: 1.0,
            final_residual: 7.55e-7,
            n_iterations: 35,
            converged: true,
            singular: false,
        };
        assert_eq!(
            p.to_string(),
            "DICPCG:  Solving for p, Initial residual = 1, Final residual = 7.55e-07, No Iterations 35"
        );
    }
}

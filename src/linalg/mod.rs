//! The LDU matrix of a finite-volume discretisation and its linear solvers, with OpenFOAM v1912's
//! semantics: residual normalisation, `tolerance` / `relTol` / `maxIter` / `minIter`, solver names and
//! log lines. Pure numerics: depends on nothing else of coarsefoam.
//!
//! Solvers: `PCG` (DIC, FDIC, diagonal, none), `PBiCG` (DILU, diagonal, none), `PBiCGStab` (DILU, diagonal, none; DIC for symmetric
//! matrices), `smoothSolver` (GaussSeidel, symGaussSeidel, DIC, DILU, DICGaussSeidel, DILUGaussSeidel),
//! `GAMG`, and the `diagonal` solve OpenFOAM uses for matrices without off-diagonal coefficients.

// Face loops index several arrays by the same face number, as the algorithms are written.
#![allow(clippy::needless_range_loop)]

mod addressing;
mod agglomeration;
mod controls;
mod gamg;
mod krylov;
mod matrix;
mod par;
mod precond;
mod smoother;
mod solvers;

pub use addressing::LduAddressing;
pub use agglomeration::face_area_pair_weights;
pub use controls::{
    Agglomerator, GamgControls, GamgPreconditionerControls, Preconditioner, SOLVER_SMALL, Smoother,
    SolverControls, SolverKind, SolverPerformance, fmt_g, fmt_g_prec, fmt_log, log_precision,
    set_log_precision,
};
pub use matrix::{Interface, LduMatrix, norm_factor, sum_mag, sum_prod, verify};
pub use solvers::solve;

/// Why a solve could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinalgError {
    /// The matrix, addressing, interfaces or vectors do not fit together.
    #[error("{0}")]
    Input(String),
    /// The requested solver, preconditioner or smoother does not apply to this matrix.
    #[error("{0}")]
    Selection(String),
}

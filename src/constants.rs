//! OpenFOAM's double-precision limits (`doubleScalar.H`), defined once for the whole crate. Each
//! expression that uses one keeps v1912's, so the constant is the same bits as OpenFOAM's.
//! (The linear solvers' `solverPerformance::small_`, 1e-20, is a different constant:
//! [`crate::linalg::SOLVER_SMALL`].)

/// `SMALL`: relative round-off guard (1e-15).
pub const SMALL: f64 = 1.0e-15;
/// `VSMALL`: guard against division by zero (1e-300).
pub const VSMALL: f64 = 1.0e-300;
/// `ROOTVSMALL`: the square root of `VSMALL` (1e-150).
pub const ROOTVSMALL: f64 = 1.0e-150;
/// `GREAT`: 1 / `SMALL` (1e15).
pub const GREAT: f64 = 1.0e15;
/// `VGREAT`: 1 / `VSMALL` (1e300).
pub const VGREAT: f64 = 1.0e300;

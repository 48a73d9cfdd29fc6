//! Geometric-algebraic multigrid (OpenFOAM's GAMG): pairwise agglomeration, V-cycles.

use super::addressing::LduAddressing;
use super::controls::{GamgControls, SolverControls, SolverPerformance};
use super::matrix::{Interface, LduMatrix};

/// Runs GAMG; `Err` carries a message (input problems only).
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve(
    _a: &LduMatrix,
    _addr: &LduAddressing,
    _ifs: &[Interface],
    _x: &mut [f64],
    _b: &[f64],
    _ctl: &SolverControls,
    _g: &GamgControls,
    _field: &str,
) -> Result<SolverPerformance, String> {
    Err("GAMG is not implemented yet".into())
}

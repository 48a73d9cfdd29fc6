//! The solvers and `solve`, the one entry point: checks the input, picks the algorithm as OpenFOAM's
//! `lduMatrix::solver::New` does, and runs it with OpenFOAM's residual and convergence semantics.

use super::LinalgError;
use super::addressing::LduAddressing;
use super::controls::{
    GamgPreconditionerControls, Preconditioner, SolverControls, SolverKind, SolverPerformance,
};
use super::gamg::{self, GamgPrecond};
use super::krylov::{context, pbicg, pbicgstab, pcg};
use super::matrix::{Interface, LduMatrix, norm_factor, sum_mag, verify};
use super::precond::{Precon, Precondition, System};
use super::smoother::Smooth;

/// Solve A x = b in place (x holds the initial guess) with OpenFOAM's semantics.
pub fn solve(
    a: &LduMatrix,
    addr: &LduAddressing,
    interfaces: &[Interface],
    x: &mut [f64],
    b: &[f64],
    ctl: &SolverControls,
    field: &str,
) -> Result<SolverPerformance, LinalgError> {
    check_input(a, addr, interfaces, x, b)
        .map_err(|m| LinalgError::Input(context(ctl, field, m)))?;
    if a.is_diagonal() {
        // OpenFOAM solves a matrix without off-diagonal coefficients directly, whatever was asked for.
        for ((xc, &bc), &d) in x.iter_mut().zip(b).zip(&a.diag) {
            *xc = bc / d;
        }
        let mut p = SolverPerformance::new("diagonal", field);
        p.converged = true;
        return Ok(p);
    }
    let sym = a.symmetric();
    let which = if sym { "symmetric" } else { "asymmetric" };
    match &ctl.kind {
        SolverKind::Pcg { precond } => {
            if !sym {
                return Err(LinalgError::Selection(context(
                    ctl,
                    field,
                    "solver PCG needs a symmetric matrix; for an asymmetric matrix use one of: GAMG \
                     PBiCGStab smoothSolver"
                        .into(),
                )));
            }
            check_precond(*precond, sym, ctl, field)?;
            pcg::<Selected>(a, addr, interfaces, x, b, ctl, *precond, field)
        }
        SolverKind::PBiCG { precond } => {
            if sym {
                return Err(LinalgError::Selection(context(
                    ctl,
                    field,
                    "solver PBiCG needs an asymmetric matrix; for a symmetric matrix use one of: GAMG \
                     PBiCGStab PCG smoothSolver"
                        .into(),
                )));
            }
            check_precond(*precond, sym, ctl, field)?;
            if *precond == Preconditioner::Gamg {
                return Err(LinalgError::Selection(context(
                    ctl,
                    field,
                    "PBiCG cannot use preconditioner GAMG (no transposed V-cycle); use PBiCGStab".into(),
                )));
            }
            pbicg::<Selected>(a, addr, interfaces, x, b, ctl, *precond, field)
        }
        SolverKind::PBiCGStab { precond } => {
            check_precond(*precond, sym, ctl, field)?;
            pbicgstab::<Selected>(a, addr, interfaces, x, b, ctl, *precond, field)
        }
        SolverKind::Smooth { smoother, n_sweeps } => {
            if !smoother.accepts(sym) {
                return Err(LinalgError::Selection(context(
                    ctl,
                    field,
                    format!(
                        "smoother {} cannot smooth a {which} matrix; accepted for a {which} matrix: {}",
                        smoother.name(),
                        super::Smoother::names_for(sym)
                    ),
                )));
            }
            let mut sm = Smooth::new(*smoother, a, addr);
            Ok(smooth_solver(
                a, addr, interfaces, x, b, ctl, &mut sm, *n_sweeps, field,
            ))
        }
        SolverKind::Gamg(g) => {
            if !g.smoother.accepts(sym) {
                return Err(LinalgError::Selection(context(
                    ctl,
                    field,
                    format!(
                        "GAMG smoother {} cannot smooth a {which} matrix; accepted for a {which} \
                         matrix: {}",
                        g.smoother.name(),
                        super::Smoother::names_for(sym)
                    ),
                )));
            }
            gamg::solve(a, addr, interfaces, x, b, ctl, g, field)
                .map_err(|m| LinalgError::Input(context(ctl, field, m)))
        }
        SolverKind::Diagonal => Err(LinalgError::Selection(context(
            ctl,
            field,
            "solver diagonal only solves a matrix without off-diagonal coefficients; accepted: GAMG \
             PBiCGStab PCG (symmetric) smoothSolver"
                .into(),
        ))),
    }
}

fn check_precond(
    p: Preconditioner,
    sym: bool,
    ctl: &SolverControls,
    field: &str,
) -> Result<(), LinalgError> {
    if p.accepts(sym) {
        return Ok(());
    }
    let which = if sym { "symmetric" } else { "asymmetric" };
    Err(LinalgError::Selection(context(
        ctl,
        field,
        format!(
            "preconditioner {} cannot precondition a {which} matrix; accepted for a {which} matrix: {}",
            p.name(),
            Preconditioner::names_for(sym)
        ),
    )))
}

fn check_input(
    a: &LduMatrix,
    addr: &LduAddressing,
    ifs: &[Interface],
    x: &[f64],
    b: &[f64],
) -> Result<(), String> {
    if x.len() != b.len() {
        return Err(format!(
            "size mismatch: {} unknowns, {} sources",
            x.len(),
            b.len()
        ));
    }
    verify(a, addr, ifs, x.len())
}

/// The preconditioner a solver's controls select: a factorised one, or GAMG's V-cycles.
enum Selected {
    Factorised(Precon),
    Gamg(Box<GamgPrecond>),
}

impl Precondition for Selected {
    fn build(
        kind: Preconditioner,
        sys: System<'_>,
        gamg: Option<&GamgPreconditionerControls>,
    ) -> Result<Self, String> {
        Ok(match kind {
            Preconditioner::Gamg => {
                let c = gamg.ok_or("preconditioner GAMG without its controls")?;
                Selected::Gamg(Box::new(GamgPrecond::new(sys, c)?))
            }
            _ => Selected::Factorised(Precon::build(kind, sys, None)?),
        })
    }

    fn apply(&mut self, sys: System<'_>, r: &[f64], w: &mut [f64]) {
        match self {
            Selected::Factorised(p) => p.apply(sys, r, w),
            Selected::Gamg(g) => g.apply(sys, r, w),
        }
    }

    fn apply_t(&mut self, sys: System<'_>, r: &[f64], w: &mut [f64]) {
        match self {
            Selected::Factorised(p) => p.apply_t(sys, r, w),
            // PBiCG refuses GAMG (solve); the V-cycle is applied as it is.
            Selected::Gamg(g) => g.apply(sys, r, w),
        }
    }
}

/// OpenFOAM's smoothSolver: `n_sweeps` sweeps between residual evaluations.
#[allow(clippy::too_many_arguments)]
pub(crate) fn smooth_solver(
    a: &LduMatrix,
    addr: &LduAddressing,
    ifs: &[Interface],
    x: &mut [f64],
    b: &[f64],
    ctl: &SolverControls,
    sm: &mut Smooth,
    n_sweeps: i64,
    field: &str,
) -> SolverPerformance {
    let n = x.len();
    let mut perf = SolverPerformance::new("smoothSolver", field);
    if n_sweeps < 0 {
        let k = n_sweeps.unsigned_abs() as usize;
        sm.smooth(a, addr, ifs, x, b, k);
        perf.n_iterations = k;
        return perf;
    }
    let sweeps = n_sweeps as usize;
    let mut ax = vec![0.0; n];
    let mut tmp = vec![0.0; n];
    a.amul_v(addr, ifs, x, &mut ax);
    let nf = norm_factor(a, addr, ifs, x, b, &ax, &mut tmp);
    for ((t, &bc), &axc) in tmp.iter_mut().zip(b).zip(&ax) {
        *t = bc - axc;
    }
    perf.initial_residual = sum_mag(&tmp) / nf;
    perf.final_residual = perf.initial_residual;
    if ctl.min_iter > 0 || !perf.check_convergence(ctl.tolerance, ctl.rel_tol) {
        loop {
            sm.smooth(a, addr, ifs, x, b, sweeps);
            perf.final_residual = a.residual_sum_mag_v(addr, ifs, x, b, &mut tmp) / nf;
            perf.n_iterations += sweeps;
            if !perf.keep_iterating(ctl) {
                break;
            }
            if sweeps == 0 {
                // nSweeps 0 would loop for ever in OpenFOAM; stop instead.
                break;
            }
        }
    }
    perf
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::{GamgControls, Smoother};

    /// A 1-D chain of `n` cells: diag `d`, upper `-1`, lower `-1 - skew` (symmetric when skew is None).
    fn chain(n: usize, d: f64, skew: Option<f64>) -> (LduMatrix, LduAddressing) {
        let lower: Vec<u32> = (0..n as u32 - 1).collect();
        let upper: Vec<u32> = (1..n as u32).collect();
        let a = LduMatrix {
            diag: vec![d; n],
            upper: vec![-1.0; n - 1],
            lower: skew.map(|s| vec![-1.0 - s; n - 1]),
        };
        (a, LduAddressing::new(n, lower, upper))
    }

    fn rhs(a: &LduMatrix, addr: &LduAddressing, ifs: &[Interface], x: &[f64]) -> Vec<f64> {
        let mut b = vec![0.0; x.len()];
        a.amul(addr, ifs, x, &mut b);
        b
    }

    fn ctl(kind: SolverKind) -> SolverControls {
        SolverControls::new(kind).with_tolerance(1e-13, 0.0)
    }

    fn all_kinds(sym: bool) -> Vec<SolverKind> {
        let mut k = vec![
            SolverKind::PBiCGStab {
                precond: Preconditioner::Diagonal,
            },
            SolverKind::PBiCGStab {
                precond: Preconditioner::None,
            },
        ];
        let pre: &[Preconditioner] = if sym {
            &[
                Preconditioner::Dic,
                Preconditioner::Fdic,
                Preconditioner::Diagonal,
                Preconditioner::None,
            ]
        } else {
            &[Preconditioner::Dilu]
        };
        if !sym {
            for p in [
                Preconditioner::Dilu,
                Preconditioner::Diagonal,
                Preconditioner::None,
            ] {
                k.push(SolverKind::PBiCG { precond: p });
            }
        }
        for &p in pre {
            if sym {
                k.push(SolverKind::Pcg { precond: p });
            }
            k.push(SolverKind::PBiCGStab { precond: p });
        }
        for s in Smoother::NAMES {
            let s = Smoother::from_name(s).unwrap();
            if s.accepts(sym) {
                k.push(SolverKind::Smooth {
                    smoother: s,
                    n_sweeps: 2,
                });
                k.push(SolverKind::Gamg(Box::new(GamgControls {
                    smoother: s,
                    agglomerator: crate::linalg::Agglomerator::AlgebraicPair,
                    n_cells_in_coarsest_level: 2,
                    ..GamgControls::default()
                })));
            }
        }
        k
    }

    fn solves_exactly(sym: bool, ifs: &[Interface], a: &LduMatrix, addr: &LduAddressing) {
        let n = addr.n_cells;
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 2.0).collect();
        let b = rhs(a, addr, ifs, &x_true);
        for kind in all_kinds(sym) {
            let mut x = vec![0.0; n];
            let p = solve(a, addr, ifs, &mut x, &b, &ctl(kind.clone()), "T");
            let p = p.unwrap_or_else(|e| panic!("{kind:?}: {e}"));
            assert!(p.converged, "{kind:?}: {p}");
            for (xi, ti) in x.iter().zip(&x_true) {
                assert!((xi - ti).abs() < 1e-10, "{kind:?}: {xi} vs {ti}; {p}");
            }
        }
    }

    #[test]
    fn symmetric_chain_all_solvers() {
        let (a, addr) = chain(12, 2.5, None);
        solves_exactly(true, &[], &a, &addr);
    }

    #[test]
    fn asymmetric_chain_all_solvers() {
        let (a, addr) = chain(12, 3.0, Some(0.4));
        solves_exactly(false, &[], &a, &addr);
    }

    #[test]
    fn cyclic_ring_all_solvers() {
        // A ring of 8 cells: the chain plus a cyclic pair joining cells 0 and 7, coefficient -1 in the
        // matrix, so interfaceBouCoeffs = +1 (A x gets -coeff * x_nbr).
        let (mut a, addr) = chain(8, 2.0, None);
        for d in &mut a.diag {
            *d += 0.05;
        }
        let ifs = [Interface {
            face_cells: vec![0, 7],
            nbr_cells: vec![7, 0],
            coeffs: vec![1.0, 1.0],
        }];
        let x = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0];
        let ax = rhs(&a, &addr, &ifs, &x);
        assert_eq!(ax[0], 2.05 - 2.0);
        assert_eq!(ax[7], 4.1 - 1.0);
        solves_exactly(true, &ifs, &a, &addr);
    }

    #[test]
    fn pcg_dic_on_tridiagonal_is_exact_in_one_iteration() {
        // DIC is the exact Cholesky factorisation of a tridiagonal matrix.
        let (a, addr) = chain(20, 2.0, None);
        let b = vec![1.0; 20];
        let mut x = vec![0.0; 20];
        let c = ctl(SolverKind::Pcg {
            precond: Preconditioner::Dic,
        })
        .with_tolerance(1e-12, 0.0);
        let p = solve(&a, &addr, &[], &mut x, &b, &c, "p").unwrap();
        assert_eq!(p.solver, "DICPCG");
        assert_eq!(p.n_iterations, 1);
        assert!(p.initial_residual > 0.0 && p.final_residual < 1e-12);
        // Exact: x_i = (i+1)(n-i)/2 for -x'' = 1 with zero values beyond both ends.
        for (i, xi) in x.iter().enumerate() {
            let e = (i + 1) as f64 * (20 - i) as f64 / 2.0;
            assert!((xi - e).abs() < 1e-10 * e, "{i}: {xi} vs {e}");
        }
    }

    #[test]
    fn min_and_max_iter() {
        let (a, addr) = chain(30, 2.0, None);
        let b = vec![1.0; 30];
        let none = SolverKind::Pcg {
            precond: Preconditioner::None,
        };
        let mut x = vec![0.0; 30];
        let mut c = SolverControls::new(none.clone()).with_tolerance(1e3, 0.0);
        c.min_iter = 3;
        let p = solve(&a, &addr, &[], &mut x, &b, &c, "p").unwrap();
        assert_eq!(p.n_iterations, 3);
        c.min_iter = 0;
        let mut x = vec![0.0; 30];
        let p = solve(&a, &addr, &[], &mut x, &b, &c, "p").unwrap();
        assert_eq!(p.n_iterations, 0);
        assert!(p.converged);
        let mut c = SolverControls::new(none).with_tolerance(0.0, 0.0);
        c.max_iter = 4;
        let mut x = vec![0.0; 30];
        let p = solve(&a, &addr, &[], &mut x, &b, &c, "p").unwrap();
        assert_eq!(p.n_iterations, 4);
        assert!(!p.converged);
        // smoothSolver counts sweeps: nSweeps 3 with maxIter 4 stops after 6 sweeps.
        let mut c = SolverControls::new(SolverKind::Smooth {
            smoother: Smoother::GaussSeidel,
            n_sweeps: 3,
        })
        .with_tolerance(0.0, 0.0);
        c.max_iter = 4;
        let mut x = vec![0.0; 30];
        let p = solve(&a, &addr, &[], &mut x, &b, &c, "p").unwrap();
        assert_eq!(p.n_iterations, 6);
    }

    #[test]
    fn rel_tol_stops_early() {
        let (a, addr) = chain(50, 2.0, None);
        let b = vec![1.0; 50];
        let mut x = vec![0.0; 50];
        let c = SolverControls::new(SolverKind::Pcg {
            precond: Preconditioner::Diagonal,
        })
        .with_tolerance(1e-14, 0.1);
        let p = solve(&a, &addr, &[], &mut x, &b, &c, "p").unwrap();
        assert!(p.converged);
        assert!(p.final_residual < 0.1 * p.initial_residual);
        assert!(p.final_residual > 1e-14);
    }

    #[test]
    fn singular_matrix_is_detected() {
        let (mut a, addr) = chain(4, 0.0, None);
        a.upper.iter_mut().for_each(|u| *u = 0.0);
        let mut x = vec![0.0; 4];
        let c = ctl(SolverKind::Pcg {
            precond: Preconditioner::None,
        });
        let p = solve(&a, &addr, &[], &mut x, &[1.0; 4], &c, "p").unwrap();
        assert!(p.singular);
        assert_eq!(p.n_iterations, 0);
        assert_eq!(
            p.to_string(),
            "nonePCG:  Solving for p:  solution singularity"
        );
    }

    #[test]
    fn diagonal_matrix_solved_directly() {
        let a = LduMatrix {
            diag: vec![2.0, 4.0],
            upper: vec![],
            lower: None,
        };
        let addr = LduAddressing::new(2, vec![0], vec![1]);
        let mut x = vec![0.0; 2];
        let c = ctl(SolverKind::Pcg {
            precond: Preconditioner::Dic,
        });
        let p = solve(&a, &addr, &[], &mut x, &[1.0, 1.0], &c, "T").unwrap();
        assert_eq!(x, vec![0.5, 0.25]);
        assert_eq!(
            p.to_string(),
            "diagonal:  Solving for T, Initial residual = 0, Final residual = 0, No Iterations 0"
        );
    }

    #[test]
    fn selection_errors_name_what_is_accepted() {
        let (a, addr) = chain(4, 3.0, Some(0.5));
        let mut x = vec![0.0; 4];
        let b = [1.0; 4];
        let e = solve(
            &a,
            &addr,
            &[],
            &mut x,
            &b,
            &ctl(SolverKind::Pcg {
                precond: Preconditioner::Dic,
            }),
            "U",
        )
        .unwrap_err();
        assert!(e.to_string().contains("PBiCGStab"), "{e}");
        let e = solve(
            &a,
            &addr,
            &[],
            &mut x,
            &b,
            &ctl(SolverKind::PBiCGStab {
                precond: Preconditioner::Dic,
            }),
            "U",
        )
        .unwrap_err();
        assert!(e.to_string().contains("DILU GAMG diagonal none"), "{e}");
        let (s, saddr) = chain(4, 3.0, None);
        let e = solve(
            &s,
            &saddr,
            &[],
            &mut x,
            &b,
            &ctl(SolverKind::Smooth {
                smoother: Smoother::Dilu,
                n_sweeps: 1,
            }),
            "p",
        )
        .unwrap_err();
        assert!(e.to_string().contains("symGaussSeidel"), "{e}");
        let e = solve(
            &s,
            &saddr,
            &[],
            &mut x[..3],
            &b,
            &ctl(SolverKind::Diagonal),
            "p",
        )
        .unwrap_err();
        assert!(matches!(e, LinalgError::Input(_)), "{e}");
    }
}

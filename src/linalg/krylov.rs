//! The Krylov solvers of OpenFOAM v1912 (PCG, PBiCG, PBiCGStab), generic over the preconditioner:
//! `solvers::solve` runs them with any selected one (GAMG included), GAMG's coarsest level with a
//! factorised one (DIC, DILU), so neither needs the other.

use super::LinalgError;
use super::addressing::LduAddressing;
use super::controls::{Preconditioner, SolverControls, SolverPerformance};
use super::matrix::{Interface, LduMatrix, norm_factor, sum_mag, sum_prod};
use super::par;
use super::precond::Precondition;

/// An error message with the place of the solver's controls and the field.
pub(super) fn context(ctl: &SolverControls, field: &str, msg: String) -> String {
    match &ctl.origin {
        Some(o) => format!("{o}: solving for {field}: {msg}"),
        None => format!("solving for {field}: {msg}"),
    }
}

/// Preconditioned conjugate gradients (OpenFOAM's PCG).
#[allow(clippy::too_many_arguments)]
pub(crate) fn pcg<P: Precondition>(
    a: &LduMatrix,
    addr: &LduAddressing,
    ifs: &[Interface],
    x: &mut [f64],
    b: &[f64],
    ctl: &SolverControls,
    precond: Preconditioner,
    field: &str,
) -> Result<SolverPerformance, LinalgError> {
    let n = x.len();
    let mut perf = SolverPerformance::new(format!("{}PCG", precond.name()), field);
    let mut pa = vec![0.0; n];
    let mut wa = vec![0.0; n];
    let mut ra = vec![0.0; n];
    a.amul_v(addr, ifs, x, &mut wa);
    for ((r, &bc), &w) in ra.iter_mut().zip(b).zip(&wa) {
        *r = bc - w;
    }
    let nf = norm_factor(a, addr, ifs, x, b, &wa, &mut pa);
    perf.initial_residual = sum_mag(&ra) / nf;
    perf.final_residual = perf.initial_residual;
    if ctl.min_iter > 0 || !perf.check_convergence(ctl.tolerance, ctl.rel_tol) {
        let mut pc = P::build(precond, (a, addr, ifs), ctl.gamg_preconditioner.as_deref())
            .map_err(|m| LinalgError::Input(context(ctl, field, m)))?;
        let mut wr = 1e20_f64;
        loop {
            let wr_old = wr;
            pc.apply((a, addr, ifs), &ra, &mut wa);
            wr = sum_prod(&wa, &ra);
            if perf.n_iterations == 0 {
                pa.copy_from_slice(&wa);
            } else {
                let beta = wr / wr_old;
                let wa = &wa[..];
                par::for_rows(&mut pa, |r0, pb| {
                    for (p, &w) in pb.iter_mut().zip(&wa[r0..]) {
                        *p = w + beta * *p;
                    }
                });
            }
            a.amul_v(addr, ifs, &pa, &mut wa);
            let wp = sum_prod(&wa, &pa);
            if perf.check_singularity(wp.abs() / nf) {
                break;
            }
            let alpha = wr / wp;
            // One pass: update, and sum |r| (the same blocks and order as a separate gSumMag).
            let (pa, wa) = (&pa[..], &wa[..]);
            let rsum = par::for_rows2_sum(x, &mut ra, |r0, xb, rb| {
                let mut s = 0.0;
                for (((xc, r), &p), &w) in xb.iter_mut().zip(rb).zip(&pa[r0..]).zip(&wa[r0..]) {
                    *xc += alpha * p;
                    *r -= alpha * w;
                    s += r.abs();
                }
                s
            });
            perf.final_residual = rsum / nf;
            perf.n_iterations += 1;
            if !perf.keep_iterating(ctl) {
                break;
            }
        }
    }
    Ok(perf)
}

/// Preconditioned bi-conjugate gradients (OpenFOAM's PBiCG).
#[allow(clippy::too_many_arguments)]
pub(crate) fn pbicg<P: Precondition>(
    a: &LduMatrix,
    addr: &LduAddressing,
    ifs: &[Interface],
    x: &mut [f64],
    b: &[f64],
    ctl: &SolverControls,
    precond: Preconditioner,
    field: &str,
) -> Result<SolverPerformance, LinalgError> {
    let n = x.len();
    let mut perf = SolverPerformance::new(format!("{}PBiCG", precond.name()), field);
    let mut pa = vec![0.0; n];
    let mut wa = vec![0.0; n];
    a.amul_v(addr, ifs, x, &mut wa);
    let mut ra: Vec<f64> = b.iter().zip(&wa).map(|(&bb, &w)| bb - w).collect();
    let nf = norm_factor(a, addr, ifs, x, b, &wa, &mut pa);
    perf.initial_residual = sum_mag(&ra) / nf;
    perf.final_residual = perf.initial_residual;
    if ctl.min_iter > 0 || !perf.check_convergence(ctl.tolerance, ctl.rel_tol) {
        let mut pt = vec![0.0; n];
        let mut wt = vec![0.0; n];
        // The transpose residual starts from b - A^T x.
        a.tmul_v(addr, ifs, x, &mut wt);
        let mut rt: Vec<f64> = b.iter().zip(&wt).map(|(&bb, &w)| bb - w).collect();
        let mut pc = P::build(precond, (a, addr, ifs), ctl.gamg_preconditioner.as_deref())
            .map_err(|m| LinalgError::Input(context(ctl, field, m)))?;
        let mut wrt = 0.0_f64;
        loop {
            let wrt_old = wrt;
            pc.apply((a, addr, ifs), &ra, &mut wa);
            pc.apply_t((a, addr, ifs), &rt, &mut wt);
            wrt = sum_prod(&wa, &rt);
            if perf.n_iterations == 0 {
                pa.copy_from_slice(&wa);
                pt.copy_from_slice(&wt);
            } else {
                let beta = wrt / wrt_old;
                for i in 0..n {
                    pa[i] = wa[i] + beta * pa[i];
                    pt[i] = wt[i] + beta * pt[i];
                }
            }
            a.amul_v(addr, ifs, &pa, &mut wa);
            a.tmul_v(addr, ifs, &pt, &mut wt);
            let wpt = sum_prod(&wa, &pt);
            if perf.check_singularity(wpt.abs() / nf) {
                break;
            }
            let alpha = wrt / wpt;
            for i in 0..n {
                x[i] += alpha * pa[i];
                ra[i] -= alpha * wa[i];
                rt[i] -= alpha * wt[i];
            }
            perf.final_residual = sum_mag(&ra) / nf;
            perf.n_iterations += 1;
            if !perf.keep_iterating(ctl) {
                break;
            }
        }
    }
    Ok(perf)
}

/// Preconditioned stabilised bi-conjugate gradients (OpenFOAM's PBiCGStab).
#[allow(clippy::too_many_arguments)]
pub(crate) fn pbicgstab<P: Precondition>(
    a: &LduMatrix,
    addr: &LduAddressing,
    ifs: &[Interface],
    x: &mut [f64],
    b: &[f64],
    ctl: &SolverControls,
    precond: Preconditioner,
    field: &str,
) -> Result<SolverPerformance, LinalgError> {
    let n = x.len();
    let mut perf = SolverPerformance::new(format!("{}PBiCGStab", precond.name()), field);
    let mut pa = vec![0.0; n];
    let mut ya = vec![0.0; n];
    let mut ra = vec![0.0; n];
    a.amul_v(addr, ifs, x, &mut ya);
    for ((r, &bc), &y) in ra.iter_mut().zip(b).zip(&ya) {
        *r = bc - y;
    }
    let nf = norm_factor(a, addr, ifs, x, b, &ya, &mut pa);
    perf.initial_residual = sum_mag(&ra) / nf;
    perf.final_residual = perf.initial_residual;
    if ctl.min_iter > 0 || !perf.check_convergence(ctl.tolerance, ctl.rel_tol) {
        let mut aya = vec![0.0; n];
        let mut sa = vec![0.0; n];
        let mut za = vec![0.0; n];
        let mut ta = vec![0.0; n];
        let r0 = ra.clone();
        let (mut r0r, mut alpha, mut omega) = (0.0_f64, 0.0_f64, 0.0_f64);
        let mut pc = P::build(precond, (a, addr, ifs), ctl.gamg_preconditioner.as_deref())
            .map_err(|m| LinalgError::Input(context(ctl, field, m)))?;
        loop {
            let r0r_old = r0r;
            r0r = sum_prod(&r0, &ra);
            if perf.check_singularity(r0r.abs()) {
                break;
            }
            if perf.n_iterations == 0 {
                pa.copy_from_slice(&ra);
            } else {
                if perf.check_singularity(omega.abs()) {
                    break;
                }
                let beta = (r0r / r0r_old) * (alpha / omega);
                for ((p, &r), &ay) in pa.iter_mut().zip(&ra).zip(&aya) {
                    *p = r + beta * (*p - omega * ay);
                }
            }
            pc.apply((a, addr, ifs), &pa, &mut ya);
            a.amul_v(addr, ifs, &ya, &mut aya);
            alpha = r0r / sum_prod(&r0, &aya);
            for ((s, &r), &ay) in sa.iter_mut().zip(&ra).zip(&aya) {
                *s = r - alpha * ay;
            }
            perf.final_residual = sum_mag(&sa) / nf;
            if perf.check_convergence(ctl.tolerance, ctl.rel_tol) {
                // OpenFOAM returns here even before minIter: the half step already converged.
                for (xc, &y) in x.iter_mut().zip(&ya) {
                    *xc += alpha * y;
                }
                perf.n_iterations += 1;
                return Ok(perf);
            }
            pc.apply((a, addr, ifs), &sa, &mut za);
            a.amul_v(addr, ifs, &za, &mut ta);
            let tt = ta.iter().fold(0.0, |s, &t| s + t * t);
            omega = sum_prod(&ta, &sa) / tt;
            let mut rsum = 0.0;
            for i in 0..n {
                x[i] += alpha * ya[i] + omega * za[i];
                ra[i] = sa[i] - omega * ta[i];
                rsum += ra[i].abs();
            }
            perf.final_residual = rsum / nf;
            perf.n_iterations += 1;
            if !perf.keep_iterating(ctl) {
                break;
            }
        }
    }
    Ok(perf)
}

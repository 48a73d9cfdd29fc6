//! Geometric-algebraic multigrid with OpenFOAM v1912's GAMG semantics: pairwise agglomeration by face
//! weights (faceAreaPair or algebraicPair), the coarse matrices as sums of fine coefficients, V-cycles
//! with restricted residuals, prolongation, correction scaling, post-smoothing and finest sweeps, and the
//! coarsest level solved by PCG/DIC (PBiCGStab/DILU if asymmetric) to the solver's own tolerance, or
//! directly (dense LU) with `directSolveCoarsest`.

use std::sync::Arc;

use super::addressing::{Agglomeration, Coarsening, LduAddressing};
use super::agglomeration::agglomeration;
use super::controls::{
    GamgControls, Preconditioner, SolverControls, SolverKind, SolverPerformance,
};
use super::krylov::{pbicgstab, pcg};
use super::matrix::{Interface, LduMatrix, norm_factor, sum_mag};
use super::precond::{Precon, System};
use super::smoother::Smooth;
use crate::constants::VSMALL;

/// The coarse matrix and interfaces of one coarsening step.
fn coarse_matrix(a: &LduMatrix, ifs: &[Interface], s: &Coarsening) -> (LduMatrix, Vec<Interface>) {
    let nc = s.addr.n_cells;
    let ncf = s.addr.n_faces();
    let mut diag = vec![0.0; nc];
    for (c, &d) in s.restrict.iter().zip(&a.diag) {
        diag[*c as usize] += d;
    }
    let mut upper = vec![0.0; ncf];
    let lower = if let Some(lo) = &a.lower {
        let mut cl = vec![0.0; ncf];
        for (f, &cf) in s.face_restrict.iter().enumerate() {
            if cf >= 0 {
                let cf = cf as usize;
                if s.flip[f] {
                    upper[cf] += lo[f];
                    cl[cf] += a.upper[f];
                } else {
                    upper[cf] += a.upper[f];
                    cl[cf] += lo[f];
                }
            } else {
                diag[(-1 - cf) as usize] += a.upper[f] + lo[f];
            }
        }
        Some(cl)
    } else {
        for (f, &cf) in s.face_restrict.iter().enumerate() {
            if cf >= 0 {
                upper[cf as usize] += a.upper[f];
            } else {
                diag[(-1 - cf) as usize] += 2.0 * a.upper[f];
            }
        }
        None
    };
    // Interfaces: fine faces with the same (coarse cell, coarse neighbour) pair become one coarse face.
    let cifs = ifs
        .iter()
        .map(|i| {
            let mut out = Interface::default();
            let mut seen: std::collections::HashMap<(u32, u32), usize> = Default::default();
            for ((&fc, &nb), &k) in i.face_cells.iter().zip(&i.nbr_cells).zip(&i.coeffs) {
                let key = (s.restrict[fc as usize], s.restrict[nb as usize]);
                let j = *seen.entry(key).or_insert_with(|| {
                    out.face_cells.push(key.0);
                    out.nbr_cells.push(key.1);
                    out.coeffs.push(0.0);
                    out.coeffs.len() - 1
                });
                out.coeffs[j] += k;
            }
            out
        })
        .collect();
    (LduMatrix { diag, upper, lower }, cifs)
}

/// `coarse[restrict[i]] += fine[i]` after zeroing `coarse`.
fn restrict_field(coarse: &mut [f64], fine: &[f64], restrict: &[u32]) {
    coarse.iter_mut().for_each(|v| *v = 0.0);
    for (&c, &v) in restrict.iter().zip(fine) {
        coarse[c as usize] += v;
    }
}

/// `fine[i] = coarse[restrict[i]]`.
fn prolong_field(fine: &mut [f64], coarse: &[f64], restrict: &[u32]) {
    for (f, &c) in fine.iter_mut().zip(restrict) {
        *f = coarse[c as usize];
    }
}

/// OpenFOAM's GAMG correction scaling: the factor minimising the energy error along `x`, plus a
/// Jacobi step. `ax` is scratch.
fn scale(
    x: &mut [f64],
    ax: &mut [f64],
    a: &LduMatrix,
    addr: &LduAddressing,
    ifs: &[Interface],
    b: &[f64],
) {
    a.amul_v(addr, ifs, x, ax);
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..x.len() {
        num += b[i] * x[i];
        den += ax[i] * x[i];
    }
    let den = if den >= 0.0 {
        den + VSMALL
    } else {
        den - VSMALL
    };
    let sf = num / den;
    for i in 0..x.len() {
        x[i] = sf * x[i] + (b[i] - sf * ax[i]) / a.diag[i];
    }
}

/// The coarsest-level solver.
enum Coarsest {
    Iterative(SolverControls),
    Direct(nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>),
}

fn dense(a: &LduMatrix, addr: &LduAddressing, ifs: &[Interface]) -> nalgebra::DMatrix<f64> {
    let n = addr.n_cells;
    let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
    for c in 0..n {
        m[(c, c)] = a.diag[c];
    }
    let lo = a.lower();
    for f in 0..addr.n_faces() {
        let (l, u) = (addr.lower[f] as usize, addr.upper[f] as usize);
        m[(l, u)] += a.upper[f];
        m[(u, l)] += lo[f];
    }
    for i in ifs {
        for ((&c, &nb), &k) in i.face_cells.iter().zip(&i.nbr_cells).zip(&i.coeffs) {
            m[(c as usize, nb as usize)] -= k;
        }
    }
    m
}

/// Everything a V-cycle needs for one matrix: the agglomeration, coarse matrices, smoothers, the
/// coarsest-level solver and scratch space.
pub(crate) struct Hierarchy {
    agg: Arc<Agglomeration>,
    mats: Vec<(LduMatrix, Vec<Interface>)>,
    smoothers: Vec<Smooth>,
    coarsest: Option<Coarsest>,
    cc: Vec<Vec<f64>>,
    cs: Vec<Vec<f64>>,
    scratch1: Vec<f64>,
    scratch2: Vec<f64>,
    scale_correction: bool,
    g: GamgControls,
}

impl Hierarchy {
    /// Builds the hierarchy of `a` (reusing a cached agglomeration); the coarsest level is solved to
    /// `tolerance` / `rel_tol`.
    pub(crate) fn build(
        a: &LduMatrix,
        addr: &LduAddressing,
        ifs: &[Interface],
        g: &GamgControls,
        tolerance: f64,
        rel_tol: f64,
    ) -> Result<Hierarchy, String> {
        if g.interpolate_correction {
            return Err(
                "GAMG interpolateCorrection yes is not supported; use no (the default)".into(),
            );
        }
        let n = addr.n_cells;
        let ctl = SolverControls::new(SolverKind::Diagonal).with_tolerance(tolerance, rel_tol);
        let agg = agglomeration(a, addr, g)?;
        // Coarse matrices: mats[l] is level l + 1.
        let mut mats: Vec<(LduMatrix, Vec<Interface>)> = Vec::with_capacity(agg.steps.len());
        for (l, s) in agg.steps.iter().enumerate() {
            let (fa, fifs) = if l == 0 {
                (a, ifs)
            } else {
                (&mats[l - 1].0, &mats[l - 1].1[..])
            };
            let m = coarse_matrix(fa, fifs, s);
            mats.push(m);
        }
        let nl = mats.len();
        let level_addr = |l: usize| &agg.steps[l].addr;
        let mut smoothers: Vec<Smooth> = Vec::with_capacity(nl + 1);
        smoothers.push(Smooth::new(g.smoother, a, addr));
        for (l, (m, _)) in mats.iter().enumerate() {
            smoothers.push(Smooth::new(g.smoother, m, level_addr(l)));
        }
        let coarsest = if nl == 0 {
            None
        } else {
            let (m, mifs) = &mats[nl - 1];
            Some(if g.direct_solve_coarsest {
                Coarsest::Direct(dense(m, level_addr(nl - 1), mifs).lu())
            } else {
                let kind = if m.symmetric() {
                    SolverKind::Pcg {
                        precond: Preconditioner::Dic,
                    }
                } else {
                    SolverKind::PBiCGStab {
                        precond: Preconditioner::Dilu,
                    }
                };
                Coarsest::Iterative(
                    SolverControls::new(kind).with_tolerance(ctl.tolerance, ctl.rel_tol),
                )
            })
        };
        let cc: Vec<Vec<f64>> = mats.iter().map(|(m, _)| vec![0.0; m.diag.len()]).collect();
        let cs: Vec<Vec<f64>> = cc.clone();
        let scratch1 = vec![0.0; n];
        let scratch2 = vec![0.0; n];

        Ok(Hierarchy {
            agg,
            mats,
            smoothers,
            coarsest,
            cc,
            cs,
            scratch1,
            scratch2,
            // OpenFOAM scales corrections by default only for symmetric matrices.
            scale_correction: g.scale_correction.unwrap_or(a.symmetric()),
            g: g.clone(),
        })
    }

    /// One V-cycle on `x` for `A x = b`, given the residual `res = b - A x`; `ax` and `corr` are
    /// finest-level scratch.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn cycle(
        &mut self,
        a: &LduMatrix,
        addr: &LduAddressing,
        ifs: &[Interface],
        x: &mut [f64],
        b: &[f64],
        ax: &mut [f64],
        corr: &mut [f64],
        res: &[f64],
    ) {
        if self.mats.is_empty() {
            // Too few cells for a coarse level: GAMG degenerates to smoothing the finest level.
            self.smoothers[0].smooth(a, addr, ifs, x, b, self.g.n_finest_sweeps.max(1));
            return;
        }
        v_cycle(
            a,
            addr,
            ifs,
            &self.g,
            self.scale_correction,
            &self.agg,
            &self.mats,
            &mut self.smoothers,
            self.coarsest.as_ref(),
            x,
            b,
            ax,
            corr,
            res,
            &mut self.cc,
            &mut self.cs,
            &mut self.scratch1,
            &mut self.scratch2,
        );
    }
}

/// GAMG used as a preconditioner (`preconditioner { preconditioner GAMG; ... }`): `nVcycles` V-cycles
/// from zero on `A w = r`.
pub(crate) struct GamgPrecond {
    h: Hierarchy,
    n_vcycles: usize,
    aw: Vec<f64>,
    corr: Vec<f64>,
    res: Vec<f64>,
}

impl GamgPrecond {
    pub(crate) fn new(
        (a, addr, ifs): System<'_>,
        c: &super::controls::GamgPreconditionerControls,
    ) -> Result<Self, String> {
        let n = addr.n_cells;
        Ok(GamgPrecond {
            h: Hierarchy::build(a, addr, ifs, &c.gamg, c.tolerance, c.rel_tol)?,
            n_vcycles: c.n_vcycles,
            aw: vec![0.0; n],
            corr: vec![0.0; n],
            res: vec![0.0; n],
        })
    }

    /// `nVcycles` V-cycles from zero on `A w = r`.
    pub(crate) fn apply(&mut self, (a, addr, ifs): System<'_>, r: &[f64], w: &mut [f64]) {
        w.iter_mut().for_each(|v| *v = 0.0);
        self.res.copy_from_slice(r);
        for cycle in 0..self.n_vcycles {
            self.h
                .cycle(a, addr, ifs, w, r, &mut self.aw, &mut self.corr, &self.res);
            if cycle + 1 < self.n_vcycles {
                a.amul_v(addr, ifs, w, &mut self.aw);
                for ((q, &rr), &aw) in self.res.iter_mut().zip(r).zip(&self.aw) {
                    *q = rr - aw;
                }
            }
        }
    }
}

/// Runs GAMG; `Err` carries a message (input problems only).
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve(
    a: &LduMatrix,
    addr: &LduAddressing,
    ifs: &[Interface],
    x: &mut [f64],
    b: &[f64],
    ctl: &SolverControls,
    g: &GamgControls,
    field: &str,
) -> Result<SolverPerformance, String> {
    let n = x.len();
    let mut perf = SolverPerformance::new("GAMG", field);
    let mut ax = vec![0.0; n];
    a.amul_v(addr, ifs, x, &mut ax);
    let mut corr = vec![0.0; n];
    let nf = norm_factor(a, addr, ifs, x, b, &ax, &mut corr);
    let mut res: Vec<f64> = b.iter().zip(&ax).map(|(&bb, &aa)| bb - aa).collect();
    perf.initial_residual = sum_mag(&res) / nf;
    perf.final_residual = perf.initial_residual;
    if ctl.min_iter == 0 && perf.check_convergence(ctl.tolerance, ctl.rel_tol) {
        return Ok(perf);
    }

    let mut h = Hierarchy::build(a, addr, ifs, g, ctl.tolerance, ctl.rel_tol)?;
    loop {
        h.cycle(a, addr, ifs, x, b, &mut ax, &mut corr, &res);
        a.amul_v(addr, ifs, x, &mut ax);
        // b - (A x), not the residual's b - D x - ...: OpenFOAM's GAMG subtracts the product.
        let ax = &ax[..];
        let rsum = super::par::for_rows_sum(&mut res, |r0, rb| {
            let mut s = 0.0;
            for ((r, &bb), &aa) in rb.iter_mut().zip(&b[r0..]).zip(&ax[r0..]) {
                *r = bb - aa;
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
    Ok(perf)
}

#[allow(clippy::too_many_arguments)]
fn v_cycle(
    a: &LduMatrix,
    addr: &LduAddressing,
    ifs: &[Interface],
    g: &GamgControls,
    scale_correction: bool,
    agg: &Agglomeration,
    mats: &[(LduMatrix, Vec<Interface>)],
    smoothers: &mut [Smooth],
    coarsest: Option<&Coarsest>,
    x: &mut [f64],
    b: &[f64],
    ax: &mut [f64],
    corr: &mut [f64],
    res: &[f64],
    cc: &mut [Vec<f64>],
    cs: &mut [Vec<f64>],
    scratch1: &mut [f64],
    scratch2: &mut [f64],
) {
    let nl = mats.len();
    let top = nl - 1;
    let la = |l: usize| &agg.steps[l].addr;
    restrict_field(&mut cs[0], res, &agg.steps[0].restrict);
    for l in 0..top {
        if g.n_pre_sweeps > 0 {
            let (m, mifs) = &mats[l];
            cc[l].iter_mut().for_each(|v| *v = 0.0);
            let sweeps = (g.n_pre_sweeps + g.pre_sweeps_level_multiplier * l).min(g.max_pre_sweeps);
            smoothers[l + 1].smooth(m, la(l), mifs, &mut cc[l], &cs[l], sweeps);
            let acf = &mut scratch1[..cc[l].len()];
            if scale_correction && l + 1 < top {
                scale(&mut cc[l], acf, m, la(l), mifs, &cs[l]);
            }
            m.amul_v(la(l), mifs, &cc[l], acf);
            for (s, &v) in cs[l].iter_mut().zip(acf.iter()) {
                *s -= v;
            }
        }
        let (lo, hi) = cs.split_at_mut(l + 1);
        restrict_field(&mut hi[0], &lo[l], &agg.steps[l + 1].restrict);
    }

    match coarsest {
        Some(Coarsest::Direct(lu)) => {
            let v = nalgebra::DVector::from_column_slice(&cs[top]);
            match lu.solve(&v) {
                Some(sol) => cc[top].copy_from_slice(sol.as_slice()),
                None => cc[top].iter_mut().for_each(|c| *c = 0.0),
            }
        }
        Some(Coarsest::Iterative(c)) => {
            let (m, mifs) = &mats[top];
            cc[top].iter_mut().for_each(|v| *v = 0.0);
            if m.symmetric() {
                let _ = pcg::<Precon>(
                    m,
                    la(top),
                    mifs,
                    &mut cc[top],
                    &cs[top],
                    c,
                    Preconditioner::Dic,
                    "coarsestLevelCorr",
                );
            } else {
                let _ = pbicgstab::<Precon>(
                    m,
                    la(top),
                    mifs,
                    &mut cc[top],
                    &cs[top],
                    c,
                    Preconditioner::Dilu,
                    "coarsestLevelCorr",
                );
            }
        }
        None => {}
    }

    for l in (0..top).rev() {
        let (m, mifs) = &mats[l];
        let nlc = cc[l].len();
        let pre = &mut scratch2[..nlc];
        if g.n_pre_sweeps > 0 {
            pre.copy_from_slice(&cc[l]);
        }
        {
            let (lo, hi) = cc.split_at_mut(l + 1);
            prolong_field(&mut lo[l], &hi[0], &agg.steps[l + 1].restrict);
        }
        let acf = &mut scratch1[..nlc];
        if scale_correction && (g.interpolate_correction || l + 1 < top) {
            scale(&mut cc[l], acf, m, la(l), mifs, &cs[l]);
        }
        if g.n_pre_sweeps > 0 {
            for (c, &p) in cc[l].iter_mut().zip(pre.iter()) {
                *c += p;
            }
        }
        let sweeps = (g.n_post_sweeps + g.post_sweeps_level_multiplier * l).min(g.max_post_sweeps);
        smoothers[l + 1].smooth(m, la(l), mifs, &mut cc[l], &cs[l], sweeps);
    }

    prolong_field(corr, &cc[0], &agg.steps[0].restrict);
    if scale_correction {
        scale(corr, ax, a, addr, ifs, res);
    }
    for (xi, &c) in x.iter_mut().zip(corr.iter()) {
        *xi += c;
    }
    smoothers[0].smooth(a, addr, ifs, x, b, g.n_finest_sweeps);
}

#[cfg(test)]
mod tests {
    use super::super::agglomeration::coarse_addressing;
    use super::*;

    #[test]
    fn coarse_matrix_sums_coefficients() {
        let addr = LduAddressing::new(4, vec![0, 1, 2], vec![1, 2, 3]);
        let a = LduMatrix {
            diag: vec![3.0, 3.0, 3.0, 3.0],
            upper: vec![-1.0, -2.0, -1.0],
            lower: Some(vec![-0.5, -0.25, -0.5]),
        };
        let s = coarse_addressing(&addr, &[0, 0, 1, 1], 2);
        let (c, _) = coarse_matrix(&a, &[], &s);
        assert_eq!(c.diag, vec![6.0 - 1.5, 6.0 - 1.5]);
        assert_eq!(c.upper, vec![-2.0]);
        assert_eq!(c.lower, Some(vec![-0.25]));
    }

    #[test]
    fn agglomeration_is_cached_per_weights() {
        let n = 40;
        let addr = LduAddressing::new(n, (0..n as u32 - 1).collect(), (1..n as u32).collect());
        let a = LduMatrix {
            diag: vec![2.01; n],
            upper: vec![-1.0; n - 1],
            lower: None,
        };
        let b = vec![1.0; n];
        let w: Arc<[f64]> = (0..n - 1).map(|f| 1.0 + (f % 3) as f64).collect();
        let g = GamgControls {
            face_weights: Some(w.clone()),
            ..GamgControls::default()
        };
        let ctl =
            SolverControls::new(SolverKind::Gamg(Box::new(g.clone()))).with_tolerance(1e-12, 0.0);
        let mut x1 = vec![0.0; n];
        let p1 = solve(&a, &addr, &[], &mut x1, &b, &ctl, &g, "p").unwrap();
        let first = addr
            .gamg_cache
            .0
            .lock()
            .unwrap()
            .as_ref()
            .unwrap()
            .agg
            .clone();
        let mut x2 = vec![0.0; n];
        let p2 = solve(&a, &addr, &[], &mut x2, &b, &ctl, &g, "p").unwrap();
        let second = addr
            .gamg_cache
            .0
            .lock()
            .unwrap()
            .as_ref()
            .unwrap()
            .agg
            .clone();
        assert!(
            Arc::ptr_eq(&first, &second),
            "the second solve rebuilt the agglomeration"
        );
        assert_eq!((p1, x1), (p2, x2));
        // New weights (a new Arc) replace the cached hierarchy.
        let g2 = GamgControls {
            face_weights: Some(w.iter().copied().collect()),
            ..g
        };
        let mut x3 = vec![0.0; n];
        solve(&a, &addr, &[], &mut x3, &b, &ctl, &g2, "p").unwrap();
        let third = addr
            .gamg_cache
            .0
            .lock()
            .unwrap()
            .as_ref()
            .unwrap()
            .agg
            .clone();
        assert!(!Arc::ptr_eq(&first, &third));
    }
}

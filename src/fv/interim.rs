//! A stand-in scalar linear solver (Jacobi-preconditioned CG and BiCGStab with OpenFOAM's residual
//! normalisation and convergence test), used until `linalg` lands. With tight tolerances the result
//! does not depend on which Krylov method reaches it, which is all the carrier comparison needs.

use std::fmt;

/// The controls of one solver entry of fvSolution.
#[derive(Clone, Debug)]
pub struct SolverControls {
    /// The solver name as written (`PCG`, `smoothSolver`, ...), for the log.
    pub solver: String,
    /// Absolute tolerance on the normalised residual.
    pub tolerance: f64,
    /// Tolerance relative to the initial residual (0: off).
    pub rel_tol: f64,
    /// Iteration cap (default 1000).
    pub max_iter: usize,
    /// Minimum iterations (default 0).
    pub min_iter: usize,
}

/// What one solve did.
#[derive(Clone, Debug)]
pub struct SolverPerformance {
    /// Solver name for the log.
    pub solver: String,
    /// Field (component) name.
    pub field: String,
    /// Normalised residual before iterating.
    pub initial_residual: f64,
    /// Normalised residual at the end.
    pub final_residual: f64,
    /// Iterations taken.
    pub n_iterations: usize,
}

impl fmt::Display for SolverPerformance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let g = |x: f64| {
            let mut s = String::new();
            crate::foam::write::fmt_scalar(x, 6, &mut s);
            s
        };
        write!(
            f,
            "{}:  Solving for {}, Initial residual = {}, Final residual = {}, No Iterations {}",
            self.solver,
            self.field,
            g(self.initial_residual),
            g(self.final_residual),
            self.n_iterations
        )
    }
}

/// A matrix in LDU form over internal faces `l[f] < u[f]`.
pub struct Ldu<'a> {
    /// Lower (owner) cell of each face.
    pub l: &'a [u32],
    /// Upper (neighbour) cell of each face.
    pub u: &'a [u32],
    /// Diagonal.
    pub diag: &'a [f64],
    /// Coefficient of x[u] in row l.
    pub upper: &'a [f64],
    /// Coefficient of x[l] in row u.
    pub lower: &'a [f64],
}

impl Ldu<'_> {
    fn amul(&self, x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = self.diag[i] * x[i];
        }
        for f in 0..self.l.len() {
            let (l, u) = (self.l[f] as usize, self.u[f] as usize);
            y[l] += self.upper[f] * x[u];
            y[u] += self.lower[f] * x[l];
        }
    }

    fn sum_a(&self, y: &mut [f64]) {
        y.copy_from_slice(self.diag);
        for f in 0..self.l.len() {
            y[self.l[f] as usize] += self.upper[f];
            y[self.u[f] as usize] += self.lower[f];
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn sum_mag(a: &[f64]) -> f64 {
    a.iter().map(|x| x.abs()).sum()
}

/// OpenFOAM's normalisation factor: sum(|Ax - A xbar| + |b - A xbar|) + 1e-20.
fn norm_factor(m: &Ldu, x: &[f64], b: &[f64], ax: &[f64]) -> f64 {
    let n = x.len().max(1) as f64;
    let xbar = x.iter().sum::<f64>() / n;
    let mut ra = vec![0.0; x.len()];
    m.sum_a(&mut ra);
    let mut s = 0.0;
    for i in 0..x.len() {
        let t = ra[i] * xbar;
        s += (ax[i] - t).abs() + (b[i] - t).abs();
    }
    s + 1e-20
}

fn converged(c: &SolverControls, init: f64, fin: f64) -> bool {
    fin < c.tolerance || (c.rel_tol > 1e-20 && fin < c.rel_tol * init)
}

/// Solves `m x = b` from the initial guess in `x`.
pub fn solve(
    m: &Ldu,
    x: &mut [f64],
    b: &[f64],
    c: &SolverControls,
    field: &str,
) -> SolverPerformance {
    let n = x.len();
    let symmetric = std::ptr::eq(m.upper, m.lower) || m.upper == m.lower;
    let mut ax = vec![0.0; n];
    m.amul(x, &mut ax);
    let norm = norm_factor(m, x, b, &ax);
    let mut r: Vec<f64> = b.iter().zip(&ax).map(|(b, a)| b - a).collect();
    let init = sum_mag(&r) / norm;
    let mut perf = SolverPerformance {
        solver: if symmetric { "PCG" } else { "PBiCGStab" }.to_string(),
        field: field.to_string(),
        initial_residual: init,
        final_residual: init,
        n_iterations: 0,
    };
    if c.min_iter == 0 && converged(c, init, init) {
        return perf;
    }
    let rd: Vec<f64> = m
        .diag
        .iter()
        .map(|d| if *d != 0.0 { 1.0 / d } else { 1.0 })
        .collect();
    let mut fin = init;
    let mut it = 0;
    if symmetric {
        let mut z: Vec<f64> = r.iter().zip(&rd).map(|(r, d)| r * d).collect();
        let mut p = z.clone();
        let mut rz = dot(&r, &z);
        let mut ap = vec![0.0; n];
        loop {
            m.amul(&p, &mut ap);
            let pap = dot(&p, &ap);
            if pap == 0.0 {
                break;
            }
            let alpha = rz / pap;
            for i in 0..n {
                x[i] += alpha * p[i];
                r[i] -= alpha * ap[i];
            }
            it += 1;
            fin = sum_mag(&r) / norm;
            if (it >= c.max_iter || converged(c, init, fin)) && it >= c.min_iter {
                break;
            }
            for i in 0..n {
                z[i] = r[i] * rd[i];
            }
            let rz_new = dot(&r, &z);
            let beta = rz_new / rz;
            rz = rz_new;
            for i in 0..n {
                p[i] = z[i] + beta * p[i];
            }
        }
    } else {
        let r0 = r.clone();
        let mut rho = 1.0;
        let mut alpha = 1.0;
        let mut omega = 1.0;
        let mut v = vec![0.0; n];
        let mut p = vec![0.0; n];
        let mut y = vec![0.0; n];
        let mut s = vec![0.0; n];
        let mut zz = vec![0.0; n];
        let mut t = vec![0.0; n];
        loop {
            let rho_new = dot(&r0, &r);
            if rho_new == 0.0 {
                break;
            }
            let beta = (rho_new / rho) * (alpha / omega);
            rho = rho_new;
            for i in 0..n {
                p[i] = r[i] + beta * (p[i] - omega * v[i]);
                y[i] = p[i] * rd[i];
            }
            m.amul(&y, &mut v);
            let r0v = dot(&r0, &v);
            if r0v == 0.0 {
                break;
            }
            alpha = rho / r0v;
            for i in 0..n {
                s[i] = r[i] - alpha * v[i];
            }
            it += 1;
            if sum_mag(&s) / norm < c.tolerance && it >= c.min_iter {
                for i in 0..n {
                    x[i] += alpha * y[i];
                }
                r.copy_from_slice(&s);
                fin = sum_mag(&r) / norm;
                break;
            }
            for i in 0..n {
                zz[i] = s[i] * rd[i];
            }
            m.amul(&zz, &mut t);
            let tt = dot(&t, &t);
            omega = if tt > 0.0 { dot(&t, &s) / tt } else { 0.0 };
            for i in 0..n {
                x[i] += alpha * y[i] + omega * zz[i];
                r[i] = s[i] - omega * t[i];
            }
            fin = sum_mag(&r) / norm;
            if (it >= c.max_iter || converged(c, init, fin)) && it >= c.min_iter {
                break;
            }
            if omega == 0.0 {
                break;
            }
        }
    }
    perf.final_residual = fin;
    perf.n_iterations = it;
    perf
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_small_system_both_ways() {
        // 1-D chain of 4 cells.
        let l = [0u32, 1, 2];
        let u = [1u32, 2, 3];
        let diag = [-3.0, -2.0, -2.0, -3.0];
        let off = [1.0, 1.0, 1.0];
        let lower_asym = [0.5, 0.5, 0.5];
        let b = [1.0, 2.0, 3.0, 4.0];
        let c = SolverControls {
            solver: "x".into(),
            tolerance: 1e-14,
            rel_tol: 0.0,
            max_iter: 100,
            min_iter: 0,
        };
        for lower in [&off[..], &lower_asym[..]] {
            let m = Ldu {
                l: &l,
                u: &u,
                diag: &diag,
                upper: &off,
                lower,
            };
            let mut x = [0.0; 4];
            let perf = solve(&m, &mut x, &b, &c, "p");
            let mut ax = [0.0; 4];
            m.amul(&x, &mut ax);
            for i in 0..4 {
                assert!((ax[i] - b[i]).abs() < 1e-12, "{perf}");
            }
            assert!(perf.final_residual < 1e-14);
        }
    }
}

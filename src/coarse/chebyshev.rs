//! The exact pseudo-time integration of d(phi)/d(tau) = -A phi (A = V^-1 L, L the orthogonal Gauss
//! Laplacian's coefficient matrix of [`super::explicit`]) by a Chebyshev expansion of exp(-T A).
//!
//! A is self-adjoint in the volume-weighted inner product with its spectrum in [0, lambda], lambda =
//! 1 / dtau_max (Gershgorin: the rows of A sum to 0 and its diagonal is sum k / V). With B = 2 A / lambda
//! - I, whose spectrum is in [-1, 1], and rho = T lambda / 2,
//!
//! exp(-T A) = e^-rho [ I_0(rho) + 2 sum_j (-1)^j I_j(rho) T_j(B) ]
//!
//! (I_j the modified Bessel functions, T_j the Chebyshev polynomials). The coefficients fall as
//! exp(-j^2 / 2 rho): the expansion is cut where they drop below [`COEFFICIENT_CUT`], after about
//! 8.5 sqrt(rho) terms, so a pseudo time that the explicit scheme integrates in M = T lambda sub-steps
//! costs about 6 sqrt(M) operator applications here (M = 2065 on the riser: 270 instead of 2065).
//! The result is the semi-discrete heat kernel exp(-T A) itself, which the explicit sub-steps
//! approach as their dtau goes to 0: no kernel shape of the scheme's own (unlike backward-Euler
//! steps), the variance per direction 2T on a uniform grid.
//!
//! The total sum(phi V) is kept: the coefficients are scaled so that the expansion is exactly 1 at A's
//! zero eigenvalue (where T_j(-1) = (-1)^j), and every application of B keeps -sum(phi V) to round-off
//! (flux form). Values may go negative by round-off (1e-16 of the peak), which the exact kernel does
//! not; nothing is clipped.
//!
//! Size classes need no separate passes: the sum over classes of exp(-T_i A) phi_i is one Clenshaw
//! recurrence whose j-th term is sum_i c_j(T_i) phi_i, so all classes cost the largest class's
//! applications of B plus one vector update per class and term. The row-wise operator runs on rayon's
//! threads; each row is summed in a fixed order, so the result does not depend on the thread count.

use rayon::prelude::*;

use super::explicit::{coefficients, dtau_max, neighbours};
use crate::field::FvMesh;

/// The expansion stops where e^-rho I_j(rho) falls below this (relative to the e^-rho I_0(rho)
/// term's order, 1/sqrt(2 pi rho)).
pub const COEFFICIENT_CUT: f64 = 1e-17;

/// Cells per rayon task of the operator.
const ROWS_PER_TASK: usize = 2048;

/// The operator and scratch on one mesh.
#[derive(Clone, Debug)]
pub struct Chebyshev {
    /// Row starts into `across`.
    start: Vec<u32>,
    /// Per row: (cell across, k of this row's faces to it).
    across: Vec<(u32, f64)>,
    /// 2 / (lambda V) per cell.
    scale: Vec<f64>,
    /// The spectral bound lambda (1/m^2).
    lambda: f64,
    b1: Vec<f64>,
    b2: Vec<f64>,
    bx: Vec<f64>,
    /// [`Chebyshev::advance`]'s result before it is copied back.
    out: Vec<f64>,
}

impl Chebyshev {
    /// The operator of `mesh` (cyclic faces coupled, zero flux through the other boundaries).
    pub fn new(mesh: &FvMesh) -> Self {
        let (k, coupled) = coefficients(mesh);
        let nb = neighbours(mesh, &k, &coupled);
        let mut start = Vec::with_capacity(mesh.n_cells + 1);
        let mut across = Vec::new();
        start.push(0u32);
        for list in &nb {
            across.extend(list.iter().copied());
            start.push(across.len() as u32);
        }
        let dt = dtau_max(mesh, &k, &coupled);
        let lambda = if dt.is_finite() { 1.0 / dt } else { 0.0 };
        let scale = mesh
            .v
            .iter()
            .map(|v| {
                if lambda > 0.0 {
                    2.0 / (lambda * v)
                } else {
                    0.0
                }
            })
            .collect();
        let n = mesh.n_cells;
        Chebyshev {
            start,
            across,
            scale,
            lambda,
            b1: vec![0.0; n],
            b2: vec![0.0; n],
            bx: vec![0.0; n],
            out: vec![0.0; n],
        }
    }

    /// The spectral bound lambda (1/m^2): the explicit scheme's sub-steps for pseudo time T are
    /// about T lambda.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// The expansion's coefficients for pseudo time `t` (m^2): c_0 + sum c_j T_j(B) = exp(-t A),
    /// scaled so that their alternating sum is 1 (the total is kept); empty for t <= 0 (the
    /// identity).
    pub fn coefficients(&self, t: f64) -> Vec<f64> {
        if t <= 0.0 || self.lambda <= 0.0 {
            return Vec::new();
        }
        scaled_bessel_series(t * self.lambda / 2.0)
    }

    /// The operator applications one [`Chebyshev::advance`] over pseudo time `t` takes.
    pub fn applications(&self, t: f64) -> usize {
        self.coefficients(t).len().saturating_sub(1)
    }

    /// out = B x.
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        let start = &self.start;
        let across = &self.across;
        let scale = &self.scale;
        out.par_chunks_mut(ROWS_PER_TASK)
            .enumerate()
            .for_each(|(task, rows)| {
                let first = task * ROWS_PER_TASK;
                for (i, o) in rows.iter_mut().enumerate() {
                    let c = first + i;
                    let xc = x[c];
                    let mut s = 0.0;
                    for &(n, k) in &across[start[c] as usize..start[c + 1] as usize] {
                        s += k * (xc - x[n as usize]);
                    }
                    *o = scale[c] * s - xc;
                }
            });
    }

    /// exp(-t A) phi in place.
    pub fn advance(&mut self, phi: &mut [f64], t: f64) {
        let c = self.coefficients(t);
        if c.is_empty() {
            return;
        }
        let terms = [(c.as_slice(), &*phi)];
        let mut out = std::mem::take(&mut self.out);
        out.resize(phi.len(), 0.0);
        self.clenshaw(&terms, &mut out);
        phi.copy_from_slice(&out);
        self.out = out;
    }

    /// out = sum_i exp(-t_i A) phi_i over `terms` = (coefficients of t_i, phi_i); a term with no
    /// coefficients is added as it is.
    pub fn clenshaw(&mut self, terms: &[(&[f64], &[f64])], out: &mut [f64]) {
        let m = terms.iter().map(|(c, _)| c.len()).max().unwrap_or(0);
        out.fill(0.0);
        for (c, phi) in terms {
            if c.is_empty() {
                for (o, p) in out.iter_mut().zip(phi.iter()) {
                    *o += p;
                }
            }
        }
        if m == 0 {
            return;
        }
        // b_j = w_j + 2 B b_(j+1) - b_(j+2) for j = m-1 .. 1; result = w_0 + B b_1 - b_2, with
        // w_j = sum_i c_ij phi_i.
        let mut b1 = std::mem::take(&mut self.b1);
        let mut b2 = std::mem::take(&mut self.b2);
        let mut bx = std::mem::take(&mut self.bx);
        b1.fill(0.0);
        b2.fill(0.0);
        for j in (1..m).rev() {
            self.apply(&b1, &mut bx);
            // bx becomes b_j: w_j + 2 B b1 - b2; then shift (b1, b2) <- (b_j, b1).
            for (x, y) in bx.iter_mut().zip(&b2) {
                *x = 2.0 * *x - y;
            }
            for (c, phi) in terms {
                if let Some(&cj) = c.get(j) {
                    for (x, p) in bx.iter_mut().zip(phi.iter()) {
                        *x += cj * p;
                    }
                }
            }
            std::mem::swap(&mut b2, &mut b1);
            std::mem::swap(&mut b1, &mut bx);
        }
        self.apply(&b1, &mut bx);
        for ((o, x), y) in out.iter_mut().zip(&bx).zip(&b2) {
            *o += x - y;
        }
        for (c, phi) in terms {
            if let Some(&c0) = c.first() {
                for (o, p) in out.iter_mut().zip(phi.iter()) {
                    *o += c0 * p;
                }
            }
        }
        self.b1 = b1;
        self.b2 = b2;
        self.bx = bx;
    }
}

/// The coefficients a_0 = e^-rho I_0(rho), a_j = 2 (-1)^j e^-rho I_j(rho) of exp(-rho (1 + y)) in
/// Chebyshev polynomials of y, cut after the last one above [`COEFFICIENT_CUT`] (relative to a_0) and
/// scaled so that sum_j a_j (-1)^j = 1 (the value at y = -1). Miller's backward recurrence
/// I_(j-1) = (2 j / rho) I_j + I_(j+1), normalised by e^rho = I_0 + 2 sum I_j.
fn scaled_bessel_series(rho: f64) -> Vec<f64> {
    // Start well past the cut: the terms fall as exp(-j^2 / 2 rho).
    let start = (12.0 * rho.sqrt() + 30.0 + rho.min(50.0)).ceil() as usize;
    let mut i = vec![0.0f64; start + 2];
    i[start] = 1e-300;
    for j in (1..=start).rev() {
        i[j - 1] = (2.0 * j as f64 / rho) * i[j] + i[j + 1];
        if i[j - 1] > 1e250 {
            for v in &mut i[j - 1..] {
                *v *= 1e-250;
            }
        }
    }
    let sum: f64 = i[0] + 2.0 * i[1..=start].iter().sum::<f64>();
    let mut a: Vec<f64> = i[..=start].iter().map(|v| v / sum).collect();
    let a0 = a[0];
    let last = a
        .iter()
        .rposition(|&v| v > COEFFICIENT_CUT * a0)
        .unwrap_or(0);
    a.truncate(last + 1);
    for (j, v) in a.iter_mut().enumerate().skip(1) {
        *v *= if j % 2 == 0 { 2.0 } else { -2.0 };
    }
    let at_minus_one: f64 = a
        .iter()
        .enumerate()
        .map(|(j, v)| if j % 2 == 0 { *v } else { -*v })
        .sum();
    for v in &mut a {
        *v /= at_minus_one;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coarse::explicit::Explicit;
    use crate::coarse::test_box as fv;

    #[test]
    fn bessel_series_matches_known_values_and_sums_to_one() {
        // e^-1 I_0(1) = 0.4657596075936404, e^-1 I_1(1) = 0.2079104153497085 (tables).
        let a = scaled_bessel_series(1.0);
        assert!((a[0] - 0.4657596075936404).abs() < 1e-15, "{}", a[0]);
        assert!((a[1] + 2.0 * 0.2079104153497085).abs() < 1e-15, "{}", a[1]);
        // e^-100 I_0(100) = 0.03994437929909668 (asymptotic series to 1e-16).
        let a = scaled_bessel_series(100.0);
        assert!((a[0] - 0.03994437929909668).abs() < 1e-15, "{}", a[0]);
        for rho in [0.01, 3.0, 1032.5, 5000.0] {
            let a = scaled_bessel_series(rho);
            let s: f64 = a
                .iter()
                .enumerate()
                .map(|(j, v)| if j % 2 == 0 { *v } else { -*v })
                .sum();
            assert!((s - 1.0).abs() < 1e-15, "rho {rho}: {s}");
            assert!(
                a.len() < (9.0 * rho.sqrt()) as usize + 20,
                "rho {rho}: {}",
                a.len()
            );
        }
    }

    #[test]
    fn the_kernel_is_the_limit_of_the_explicit_substeps_and_keeps_the_total() {
        // A deposit in a 3-D box with one flat wall side, smoothed to b = 40 mm on 10 mm cells:
        // the explicit scheme's error is first order in dtau, so halving its dtau halves its
        // distance to the Chebyshev result, which must be far smaller than the kernel's peak.
        let mesh = fv([21, 21, 12], [0.21, 0.21, 0.12]);
        let cell = |i: usize, j: usize, k: usize| i + 21 * (j + 21 * k);
        let mut phi = vec![0.0; mesh.n_cells];
        phi[cell(10, 10, 2)] = 1.44;
        phi[cell(3, 4, 0)] = 0.2;
        let t = 0.04f64.powi(2) / 4.0;
        let mut ch = Chebyshev::new(&mesh);
        let mut exact = phi.clone();
        ch.advance(&mut exact, t);
        let total = |f: &[f64]| -> f64 { f.iter().zip(&mesh.v).map(|(p, v)| p * v).sum() };
        let before = total(&phi);
        assert!(((total(&exact) - before) / before).abs() < 1e-14);
        let max = exact.iter().cloned().fold(0.0, f64::max);
        assert!(exact.iter().all(|&x| x > -1e-15 * max));
        let dist = |halvings: u32| {
            let mut e = Explicit::new(&mesh);
            e.set_whole_mesh_only();
            let mut f = phi.clone();
            // Integrate in 2^halvings equal parts: each part takes the same sub-step count, so the
            // sub-step shrinks by 2^halvings.
            let parts = 1usize << halvings;
            let n0 = e.substeps(t);
            let dtau = t / (n0 * parts) as f64;
            for _ in 0..n0 * parts {
                e.advance(&mut f, dtau);
            }
            f.iter()
                .zip(&exact)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        let (d0, d1) = (dist(0), dist(1));
        // Measured: 2.8 % of the peak at the explicit scheme's largest sub-step (49 of them here:
        // 3 (b/dx)^2 = 48, 49 by round-off).
        assert_eq!(Explicit::new(&mesh).substeps(t), 49);
        assert!(d0 < 0.05 * max, "explicit vs exact {d0} (peak {max})");
        assert!((d1 / d0 - 0.5).abs() < 0.05, "first order: {d0} -> {d1}");
    }

    #[test]
    fn variance_per_direction_is_2t_and_classes_add_up() {
        // A row of 301 cells: the semi-discrete heat kernel's second moment is exactly 2T. Two
        // classes in one Clenshaw pass equal each advanced alone, summed.
        let n = 301;
        let dx = 0.01;
        let mesh = fv([n, 1, 1], [n as f64 * dx, dx, dx]);
        let mut ch = Chebyshev::new(&mesh);
        let mut one = vec![0.0; n];
        one[n / 2] = 1.0;
        let t1 = 0.06f64.powi(2) / 4.0;
        let mut a = one.clone();
        ch.advance(&mut a, t1);
        let x0 = mesh.c[n / 2].x;
        let m2: f64 = a
            .iter()
            .zip(&mesh.c)
            .map(|(p, c)| p * (c.x - x0).powi(2))
            .sum();
        assert!(
            (m2 / (2.0 * t1) - 1.0).abs() < 1e-12,
            "{m2} vs {}",
            2.0 * t1
        );
        let mut two = vec![0.0; n];
        two[n / 2 + 30] = 0.5;
        let t2 = 0.02f64.powi(2) / 4.0;
        let mut b = two.clone();
        ch.advance(&mut b, t2);
        let (c1, c2) = (ch.coefficients(t1), ch.coefficients(t2));
        let mut both = vec![0.0; n];
        ch.clenshaw(&[(&c1, &one), (&c2, &two), (&[], &two)], &mut both);
        let err = both
            .iter()
            .zip(a.iter().zip(&b).zip(&two))
            .map(|(s, ((x, y), z))| (s - x - y - z).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-15, "{err}");
    }

    #[test]
    fn the_result_does_not_depend_on_the_thread_count() {
        let mesh = fv([40, 30, 20], [0.4, 0.3, 0.2]);
        let mut phi = vec![0.0; mesh.n_cells];
        phi[12345] = 1.0;
        phi[77] = 0.3;
        let t = 0.05f64.powi(2) / 4.0;
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            let mut f = phi.clone();
            pool.install(|| Chebyshev::new(&mesh).advance(&mut f, t));
            f
        };
        let (a, b) = (run(1), run(2));
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

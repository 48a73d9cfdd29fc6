//! The sub-grid k of v1912's algebraic LES models from the velocity gradient `A` (`A[i][j] =
//! d u_j / d x_i`) and the filter width `delta` (m).
//!
//! Smagorinsky (local equilibrium of production and dissipation), with `D = symm(A)`,
//! `a = Ce/delta`, `b = 2/3 tr(D)`, `c = 2 Ck delta (dev(D) && D)`:
//! `k = ((-b + sqrt(b^2 + 4 a c)) / (2 a))^2`.
//!
//! WALE, with `Sd = dev(symm(A & A))`:
//! `k = (Cw^2 delta / Ck)^2 |Sd|^6 / ((|symm(A)|^5 + |Sd|^2.5)^2 + SMALL)` (`|X|^2 = X && X`).

use nalgebra::Matrix3;

use crate::constants::SMALL;

type M3 = Matrix3<f64>;

/// `symm(A)`.
fn symm(a: &M3) -> M3 {
    (a + a.transpose()) * 0.5
}

/// `dev(S)`: S minus a third of its trace on the diagonal.
fn dev(s: &M3) -> M3 {
    let t = s.trace() / 3.0;
    let mut d = *s;
    for i in 0..3 {
        d[(i, i)] -= t;
    }
    d
}

/// `S && T` of two symmetric tensors, summed as v1912's symmTensor product (off-diagonal terms
/// twice).
fn dd(s: &M3, t: &M3) -> f64 {
    s[(0, 0)] * t[(0, 0)]
        + 2.0 * s[(0, 1)] * t[(0, 1)]
        + 2.0 * s[(0, 2)] * t[(0, 2)]
        + s[(1, 1)] * t[(1, 1)]
        + 2.0 * s[(1, 2)] * t[(1, 2)]
        + s[(2, 2)] * t[(2, 2)]
}

/// Smagorinsky's k (m^2/s^2) for gradient `a`, width `delta`, coefficients `ck`, `ce`.
pub fn smagorinsky_k(a: &M3, delta: f64, ck: f64, ce: f64) -> f64 {
    let d = symm(a);
    let aa = ce / delta;
    let b = (2.0 / 3.0) * d.trace();
    let c = 2.0 * ck * delta * dd(&dev(&d), &d);
    let r = (-b + (b * b + 4.0 * aa * c).sqrt()) / (2.0 * aa);
    r * r
}

/// WALE's k (m^2/s^2) for gradient `a`, width `delta`, coefficients `ck`, `cw`.
pub fn wale_k(a: &M3, delta: f64, ck: f64, cw: f64) -> f64 {
    let sd = dev(&symm(&(a * a)));
    let mag_sqr_sd = dd(&sd, &sd);
    let s = symm(a);
    let f = cw * cw * delta / ck;
    // v1912's order: pow(magSqr(symm(A)), 5/2) + pow(magSqrSd, 5/4).
    let den = dd(&s, &s).powf(5.0 / 2.0) + mag_sqr_sd.powf(5.0 / 4.0);
    (f * f) * (mag_sqr_sd * mag_sqr_sd * mag_sqr_sd / (den * den + SMALL))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smagorinsky_balances_production_and_dissipation() {
        // Simple shear du/dy = S: D has xy = yx = S/2, tr D = 0, dev(D) && D = S^2/2, so
        // k = c/a = 2 Ck delta (S^2/2) delta / Ce = Ck delta^2 S^2 / Ce.
        let mut a = M3::zeros();
        a[(1, 0)] = 3.0;
        let (delta, ck, ce) = (0.01, 0.094, 1.048);
        let want = ck * delta * delta * 9.0 / ce;
        assert!((smagorinsky_k(&a, delta, ck, ce) - want).abs() < 1e-15 * want.max(1.0));
    }

    #[test]
    fn wale_vanishes_in_pure_shear() {
        // WALE's point: no eddy viscosity from a pure shear (A & A = 0 for simple shear).
        let mut a = M3::zeros();
        a[(1, 0)] = 3.0;
        assert_eq!(wale_k(&a, 0.01, 0.094, 0.325), 0.0);
        // A pure rotation plus strain has some.
        a[(0, 1)] = 1.0;
        assert!(wale_k(&a, 0.01, 0.094, 0.325) > 0.0);
    }
}

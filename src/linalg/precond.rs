//! Preconditioners `w = M^-1 r` of the Krylov solvers, built once per solve from the matrix.
//! Like OpenFOAM's, the incomplete factorisations ignore the coupled interfaces.

use super::addressing::LduAddressing;
use super::controls::Preconditioner;
use super::matrix::LduMatrix;

/// A factorised preconditioner with its reciprocal diagonal (and FDIC's face factors).
pub(crate) struct Precon {
    kind: Preconditioner,
    rd: Vec<f64>,
    // FDIC: upper[f] / D[upper[f]] and upper[f] / D[lower[f]].
    rdu_upper: Vec<f64>,
    rdl_upper: Vec<f64>,
}

/// DIC's reciprocal diagonal: D_u -= a_f^2 / D_l over faces in order, then 1/D.
pub(crate) fn dic_reciprocal_d(a: &LduMatrix, addr: &LduAddressing) -> Vec<f64> {
    let mut rd = a.diag.clone();
    for (f, (&l, &u)) in addr.lower.iter().zip(&addr.upper).enumerate() {
        let uf = a.upper[f];
        rd[u as usize] -= uf * uf / rd[l as usize];
    }
    for v in &mut rd {
        *v = 1.0 / *v;
    }
    rd
}

/// DILU's reciprocal diagonal: D_u -= upper_f lower_f / D_l over faces in order, then 1/D.
pub(crate) fn dilu_reciprocal_d(a: &LduMatrix, addr: &LduAddressing) -> Vec<f64> {
    let mut rd = a.diag.clone();
    let lo = a.lower();
    for (f, (&l, &u)) in addr.lower.iter().zip(&addr.upper).enumerate() {
        rd[u as usize] -= a.upper[f] * lo[f] / rd[l as usize];
    }
    for v in &mut rd {
        *v = 1.0 / *v;
    }
    rd
}

impl Precon {
    pub(crate) fn new(kind: Preconditioner, a: &LduMatrix, addr: &LduAddressing) -> Self {
        let mut p = Precon {
            kind,
            rd: Vec::new(),
            rdu_upper: Vec::new(),
            rdl_upper: Vec::new(),
        };
        match kind {
            Preconditioner::None => {}
            Preconditioner::Diagonal => p.rd = a.diag.iter().map(|&d| 1.0 / d).collect(),
            Preconditioner::Dic => p.rd = dic_reciprocal_d(a, addr),
            Preconditioner::Fdic => {
                p.rd = dic_reciprocal_d(a, addr);
                p.rdu_upper = addr
                    .upper
                    .iter()
                    .zip(&a.upper)
                    .map(|(&u, &c)| p.rd[u as usize] * c)
                    .collect();
                p.rdl_upper = addr
                    .lower
                    .iter()
                    .zip(&a.upper)
                    .map(|(&l, &c)| p.rd[l as usize] * c)
                    .collect();
            }
            Preconditioner::Dilu => p.rd = dilu_reciprocal_d(a, addr),
        }
        p
    }

    /// `w = M^-1 r`.
    pub(crate) fn apply(&self, a: &LduMatrix, addr: &LduAddressing, r: &[f64], w: &mut [f64]) {
        let (lo_addr, up_addr) = (&addr.lower, &addr.upper);
        match self.kind {
            Preconditioner::None => w.copy_from_slice(r),
            Preconditioner::Diagonal => {
                for ((wc, &rc), &d) in w.iter_mut().zip(r).zip(&self.rd) {
                    *wc = d * rc;
                }
            }
            Preconditioner::Dic => {
                let rd = &self.rd;
                for ((wc, &rc), &d) in w.iter_mut().zip(r).zip(rd) {
                    *wc = d * rc;
                }
                for f in 0..up_addr.len() {
                    let (l, u) = (lo_addr[f] as usize, up_addr[f] as usize);
                    w[u] -= rd[u] * a.upper[f] * w[l];
                }
                for f in (0..up_addr.len()).rev() {
                    let (l, u) = (lo_addr[f] as usize, up_addr[f] as usize);
                    w[l] -= rd[l] * a.upper[f] * w[u];
                }
            }
            Preconditioner::Fdic => {
                for ((wc, &rc), &d) in w.iter_mut().zip(r).zip(&self.rd) {
                    *wc = d * rc;
                }
                for f in 0..up_addr.len() {
                    let (l, u) = (lo_addr[f] as usize, up_addr[f] as usize);
                    w[u] -= self.rdu_upper[f] * w[l];
                }
                for f in (0..up_addr.len()).rev() {
                    let (l, u) = (lo_addr[f] as usize, up_addr[f] as usize);
                    w[l] -= self.rdl_upper[f] * w[u];
                }
            }
            Preconditioner::Dilu => {
                let rd = &self.rd;
                let lo = a.lower();
                for ((wc, &rc), &d) in w.iter_mut().zip(r).zip(rd) {
                    *wc = d * rc;
                }
                // Forward substitution in upper-cell order, as OpenFOAM's DILU (losort).
                for &sf in &addr.losort {
                    let sf = sf as usize;
                    let (l, u) = (lo_addr[sf] as usize, up_addr[sf] as usize);
                    w[u] -= rd[u] * lo[sf] * w[l];
                }
                for f in (0..up_addr.len()).rev() {
                    let (l, u) = (lo_addr[f] as usize, up_addr[f] as usize);
                    w[l] -= rd[l] * a.upper[f] * w[u];
                }
            }
        }
    }
}

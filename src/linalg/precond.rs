//! Preconditioners `w = M^-1 r` of the Krylov solvers, built once per solve from the matrix.
//! Like OpenFOAM's, the incomplete factorisations ignore the coupled interfaces.

use super::addressing::LduAddressing;
use super::controls::{GamgPreconditionerControls, Preconditioner};
use super::matrix::{Interface, LduMatrix};

/// The system a preconditioner works on: the matrix, its addressing and its coupled interfaces.
pub(crate) type System<'a> = (&'a LduMatrix, &'a LduAddressing, &'a [Interface]);

/// What a Krylov solver asks of its preconditioner (`krylov.rs`): built once per solve from the
/// matrix (only when the initial residual has not converged), then applied once or twice per
/// iteration. Only called inside a solve, after `verify` accepted the matrix and addressing.
pub(crate) trait Precondition: Sized {
    /// Builds the preconditioner `kind` of the system; GAMG needs its controls and the interfaces.
    fn build(
        kind: Preconditioner,
        sys: System<'_>,
        gamg: Option<&GamgPreconditionerControls>,
    ) -> Result<Self, String>;

    /// `w = M^-1 r`.
    fn apply(&mut self, sys: System<'_>, r: &[f64], w: &mut [f64]);

    /// `w = M^-T r` (the transposed preconditioner of PBiCG).
    fn apply_t(&mut self, sys: System<'_>, r: &[f64], w: &mut [f64]);
}

/// A factorised preconditioner (none, diagonal, DIC, FDIC, DILU) with its reciprocal diagonal (and
/// FDIC's face factors). GAMG as a preconditioner is `solvers::Selected`'s.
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

impl Precondition for Precon {
    /// Builds the factorisation; GAMG is not one (`Selected` builds it), and is refused here.
    fn build(
        kind: Preconditioner,
        (a, addr, _): System<'_>,
        _gamg: Option<&GamgPreconditionerControls>,
    ) -> Result<Self, String> {
        let mut p = Precon {
            kind,
            rd: Vec::new(),
            rdu_upper: Vec::new(),
            rdl_upper: Vec::new(),
        };
        match kind {
            Preconditioner::None => {}
            Preconditioner::Diagonal => p.rd = a.diag.iter().map(|&d| 1.0 / d).collect(),
            Preconditioner::Dic | Preconditioner::Fdic => {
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
            Preconditioner::Gamg => {
                return Err("preconditioner GAMG is not a factorisation".into());
            }
        }
        Ok(p)
    }

    fn apply_t(&mut self, sys: System<'_>, r: &[f64], w: &mut [f64]) {
        if self.kind != Preconditioner::Dilu {
            // none, diagonal and the (symmetric) DIC family are their own transposes.
            return self.apply(sys, r, w);
        }
        let (a, addr, _) = sys;
        let (la, ua) = (&addr.lower[..], &addr.upper[..]);
        let rd = &self.rd[..];
        for ((wc, &rc), &d) in w.iter_mut().zip(r).zip(rd) {
            *wc = d * rc;
        }
        let (wp, rdp) = (w.as_mut_ptr(), rd.as_ptr());
        for ((&l, &u), &c) in la.iter().zip(ua).zip(&a.upper) {
            let (l, u) = (l as usize, u as usize);
            // SAFETY: `verify` accepted l < u < n == w.len() == rd.len().
            unsafe { *wp.add(u) -= *rdp.add(u) * c * *wp.add(l) };
        }
        let lo = a.lower();
        for &sf in addr.losort.iter().rev() {
            let sf = sf as usize;
            // SAFETY: `verify` accepted losort < n_faces and l < u < n.
            unsafe {
                let (l, u) = (
                    *la.get_unchecked(sf) as usize,
                    *ua.get_unchecked(sf) as usize,
                );
                *wp.add(l) -= *rdp.add(l) * *lo.get_unchecked(sf) * *wp.add(u);
            }
        }
    }

    fn apply(&mut self, (a, addr, _): System<'_>, r: &[f64], w: &mut [f64]) {
        let (la, ua) = (&addr.lower[..], &addr.upper[..]);
        let n = w.len();
        debug_assert!(r.len() == n && ua.iter().all(|&u| (u as usize) < n));
        match self.kind {
            Preconditioner::None | Preconditioner::Gamg => w.copy_from_slice(r),
            Preconditioner::Diagonal => {
                for ((wc, &rc), &d) in w.iter_mut().zip(r).zip(&self.rd) {
                    *wc = d * rc;
                }
            }
            Preconditioner::Dilu => {
                let rd = &self.rd[..];
                for ((wc, &rc), &d) in w.iter_mut().zip(r).zip(rd) {
                    *wc = d * rc;
                }
                let (wp, rdp) = (w.as_mut_ptr(), rd.as_ptr());
                {
                    // Forward substitution in upper-cell order, as OpenFOAM's DILU (losort).
                    let lo = a.lower();
                    for &sf in &addr.losort {
                        let sf = sf as usize;
                        // SAFETY: `verify` accepted losort < n_faces and l < u < n.
                        unsafe {
                            let (l, u) = (
                                *la.get_unchecked(sf) as usize,
                                *ua.get_unchecked(sf) as usize,
                            );
                            *wp.add(u) -= *rdp.add(u) * *lo.get_unchecked(sf) * *wp.add(l);
                        }
                    }
                }
                for ((&l, &u), &c) in la.iter().zip(ua).zip(&a.upper).rev() {
                    let (l, u) = (l as usize, u as usize);
                    // SAFETY: as above.
                    unsafe { *wp.add(l) -= *rdp.add(l) * c * *wp.add(u) };
                }
            }
            Preconditioner::Dic | Preconditioner::Fdic => {
                // DIC's `rD[u] upper[f] w[l]` is evaluated as `(rD[u] upper[f]) w[l]`, so the
                // products FDIC stores give DIC's bits too. The faces are walked by their lower
                // cell (`owner_start`): in the forward sweep w[l] is final before its faces are
                // reached, and in the backward sweep each cell gathers from cells already done,
                // in the face order of the face loop, so no value or order changes.
                for ((wc, &rc), &d) in w.iter_mut().zip(r).zip(&self.rd) {
                    *wc = d * rc;
                }
                let os = &addr.owner_start;
                let (ku, kl) = (&self.rdu_upper[..], &self.rdl_upper[..]);
                if ku.len() != ua.len() {
                    // A matrix without off-diagonal coefficients: D^-1 is all there is.
                    return;
                }
                // SAFETY: `verify` accepted owner_start (non-decreasing, ending at n_faces, n + 1
                // entries) and every upper address < n == w.len(); ku and kl have n_faces entries.
                unsafe {
                    for c in 0..n {
                        let wc = *w.get_unchecked(c);
                        for f in *os.get_unchecked(c) as usize..*os.get_unchecked(c + 1) as usize {
                            *w.get_unchecked_mut(*ua.get_unchecked(f) as usize) -=
                                *ku.get_unchecked(f) * wc;
                        }
                    }
                    for c in (0..n).rev() {
                        let mut wc = *w.get_unchecked(c);
                        for f in
                            (*os.get_unchecked(c) as usize..*os.get_unchecked(c + 1) as usize).rev()
                        {
                            wc -= *kl.get_unchecked(f)
                                * *w.get_unchecked(*ua.get_unchecked(f) as usize);
                        }
                        *w.get_unchecked_mut(c) = wc;
                    }
                }
            }
        }
    }
}

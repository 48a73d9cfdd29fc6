//! Smoothers of `smoothSolver` and GAMG: a number of sweeps improving `x` for `A x = b`.

use super::addressing::LduAddressing;
use super::controls::Smoother;
use super::matrix::{Interface, LduMatrix};
use super::precond::{dic_reciprocal_d, dilu_reciprocal_d};

/// A smoother with its factorisation and scratch space, built once per matrix.
pub(crate) struct Smooth {
    kind: Smoother,
    rd: Vec<f64>,
    scratch: Vec<f64>,
}

impl Smooth {
    pub(crate) fn new(kind: Smoother, a: &LduMatrix, addr: &LduAddressing) -> Self {
        let rd = match kind {
            Smoother::Dic | Smoother::Fdic | Smoother::DicGaussSeidel => dic_reciprocal_d(a, addr),
            Smoother::Dilu | Smoother::DiluGaussSeidel => dilu_reciprocal_d(a, addr),
            _ => Vec::new(),
        };
        Smooth {
            kind,
            rd,
            scratch: vec![0.0; a.diag.len()],
        }
    }

    /// `n_sweeps` sweeps on `x`.
    pub(crate) fn smooth(
        &mut self,
        a: &LduMatrix,
        addr: &LduAddressing,
        ifs: &[Interface],
        x: &mut [f64],
        b: &[f64],
        n_sweeps: usize,
    ) {
        match self.kind {
            Smoother::GaussSeidel | Smoother::NonBlockingGaussSeidel => {
                gauss_seidel(a, addr, ifs, x, b, &mut self.scratch, n_sweeps, false)
            }
            Smoother::SymGaussSeidel => {
                gauss_seidel(a, addr, ifs, x, b, &mut self.scratch, n_sweeps, true)
            }
            Smoother::Dic | Smoother::Fdic => ic_sweeps(
                a,
                addr,
                ifs,
                x,
                b,
                &self.rd,
                &mut self.scratch,
                n_sweeps,
                true,
            ),
            Smoother::Dilu => ic_sweeps(
                a,
                addr,
                ifs,
                x,
                b,
                &self.rd,
                &mut self.scratch,
                n_sweeps,
                false,
            ),
            Smoother::DicGaussSeidel | Smoother::DiluGaussSeidel => {
                let sym = self.kind == Smoother::DicGaussSeidel;
                ic_sweeps(
                    a,
                    addr,
                    ifs,
                    x,
                    b,
                    &self.rd,
                    &mut self.scratch,
                    n_sweeps,
                    sym,
                );
                gauss_seidel(a, addr, ifs, x, b, &mut self.scratch, n_sweeps, false);
            }
        }
    }
}

/// Gauss-Seidel sweeps in cell order (and back, if `symmetric`). Interfaces are treated explicitly with
/// the `x` of the start of each sweep, as OpenFOAM does.
#[allow(clippy::too_many_arguments)]
fn gauss_seidel(
    a: &LduMatrix,
    addr: &LduAddressing,
    ifs: &[Interface],
    x: &mut [f64],
    b: &[f64],
    bp: &mut [f64],
    n_sweeps: usize,
    symmetric: bool,
) {
    let n = x.len();
    let lo = a.lower();
    let up = &a.upper;
    let ua = &addr.upper;
    let os = &addr.owner_start;
    for _ in 0..n_sweeps {
        bp.copy_from_slice(b);
        for i in ifs {
            for ((&c, &nb), &k) in i.face_cells.iter().zip(&i.nbr_cells).zip(&i.coeffs) {
                bp[c as usize] += k * x[nb as usize];
            }
        }
        let (xp, bpp) = (x.as_mut_ptr(), bp.as_mut_ptr());
        for c in 0..n {
            let (fs, fe) = (os[c] as usize, os[c + 1] as usize);
            // SAFETY: `verify` accepted owner_start non-decreasing up to n_faces and every upper
            // address < n == x.len() == bp.len().
            unsafe {
                let mut xi = *bpp.add(c);
                for f in fs..fe {
                    xi -= *up.get_unchecked(f) * *xp.add(*ua.get_unchecked(f) as usize);
                }
                xi /= *a.diag.get_unchecked(c);
                for f in fs..fe {
                    *bpp.add(*ua.get_unchecked(f) as usize) -= *lo.get_unchecked(f) * xi;
                }
                *xp.add(c) = xi;
            }
        }
        if symmetric {
            // bp[c] still holds b minus the lower-side products of the forward sweep; the upper side
            // is taken from the values this backward sweep has just produced.
            for c in (0..n).rev() {
                let (fs, fe) = (os[c] as usize, os[c + 1] as usize);
                // SAFETY: as above.
                unsafe {
                    let mut xi = *bpp.add(c);
                    for f in fs..fe {
                        xi -= *up.get_unchecked(f) * *xp.add(*ua.get_unchecked(f) as usize);
                    }
                    *xp.add(c) = xi / *a.diag.get_unchecked(c);
                }
            }
        }
    }
}

/// DIC / DILU smoothing: `x += M^-1 (b - A x)`, `n_sweeps` times.
#[allow(clippy::too_many_arguments)]
fn ic_sweeps(
    a: &LduMatrix,
    addr: &LduAddressing,
    ifs: &[Interface],
    x: &mut [f64],
    b: &[f64],
    rd: &[f64],
    r: &mut [f64],
    n_sweeps: usize,
    symmetric: bool,
) {
    let lo = if symmetric { &a.upper[..] } else { a.lower() };
    let (la, ua) = (&addr.lower, &addr.upper);
    for _ in 0..n_sweeps {
        a.residual_v(addr, ifs, x, b, r);
        for (rc, &d) in r.iter_mut().zip(rd) {
            *rc *= d;
        }
        let (rp, rdp) = (r.as_mut_ptr(), rd.as_ptr());
        for ((&l, &u), &c) in la.iter().zip(ua.iter()).zip(lo) {
            let (l, u) = (l as usize, u as usize);
            // SAFETY: `verify` accepted l < u < n == r.len() == rd.len().
            unsafe { *rp.add(u) -= *rdp.add(u) * c * *rp.add(l) };
        }
        for ((&l, &u), &c) in la.iter().zip(ua.iter()).zip(&a.upper).rev() {
            let (l, u) = (l as usize, u as usize);
            // SAFETY: as above.
            unsafe { *rp.add(l) -= *rdp.add(l) * c * *rp.add(u) };
        }
        for (xc, &rc) in x.iter_mut().zip(r.iter()) {
            *xc += rc;
        }
    }
}

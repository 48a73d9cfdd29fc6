//! The LDU matrix, its coupled interfaces, and the products every solver needs (`A x`, `b - A x`,
//! row sums, OpenFOAM's residual normalisation). Summation orders follow OpenFOAM's loops (cells, then
//! faces in face order, then interfaces) so residuals agree with OpenFOAM's to round-off.

use super::addressing::LduAddressing;

/// Matrix coefficients: diag per cell; upper[f] is A[lower[f]][upper[f]], lower[f] is A[upper[f]][lower[f]];
/// lower None = symmetric (lower == upper).
#[derive(Clone, Debug, Default)]
pub struct LduMatrix {
    /// Diagonal coefficient of each cell.
    pub diag: Vec<f64>,
    /// Upper coefficient of each face: row lower[f], column upper[f].
    pub upper: Vec<f64>,
    /// Lower coefficient of each face (row upper[f], column lower[f]); `None` for a symmetric matrix.
    pub lower: Option<Vec<f64>>,
}

/// A coupled boundary (cyclic): in A x, row face_cells[i] gets  - coeffs[i] * x[nbr_cells[i]]
/// (OpenFOAM's interfaceBouCoeffs sign convention; the matching internalCoeffs are already in diag).
#[derive(Clone, Debug, Default)]
pub struct Interface {
    /// The cell next to each interface face (the row).
    pub face_cells: Vec<u32>,
    /// The cell across the interface (the column).
    pub nbr_cells: Vec<u32>,
    /// Boundary coefficient of each interface face (subtracted, as OpenFOAM's `interfaceBouCoeffs`).
    pub coeffs: Vec<f64>,
}

impl LduMatrix {
    /// True if the matrix has no lower coefficients of its own (it is symmetric).
    pub fn symmetric(&self) -> bool {
        self.lower.is_none()
    }

    /// The lower coefficients (the upper ones for a symmetric matrix).
    pub fn lower(&self) -> &[f64] {
        self.lower.as_deref().unwrap_or(&self.upper)
    }

    /// True if the matrix has no off-diagonal coefficients at all (OpenFOAM's diagonal matrix).
    pub fn is_diagonal(&self) -> bool {
        self.upper.is_empty() && self.lower.as_ref().is_none_or(|l| l.is_empty())
    }

    /// `y = A x` with the interfaces.
    ///
    /// # Panics
    /// If the matrix, addressing, interfaces and vectors do not fit together (see [`verify`]).
    pub fn amul(&self, addr: &LduAddressing, ifs: &[Interface], x: &[f64], y: &mut [f64]) {
        if let Err(e) = verify(self, addr, ifs, x.len()).and(same_len(x, y)) {
            panic!("LduMatrix::amul: {e}");
        }
        self.amul_v(addr, ifs, x, y);
    }

    /// `amul` for input that [`verify`] accepted (every solve checks once, then calls this).
    pub(crate) fn amul_v(&self, addr: &LduAddressing, ifs: &[Interface], x: &[f64], y: &mut [f64]) {
        debug_assert!(verify(self, addr, ifs, x.len()).is_ok() && y.len() == x.len());
        for ((yc, &d), &xc) in y.iter_mut().zip(&self.diag).zip(x) {
            *yc = d * xc;
        }
        let (xp, yp) = (x.as_ptr(), y.as_mut_ptr());
        let faces = addr.lower.iter().zip(&addr.upper);
        for ((&l, &u), (&lo, &up)) in faces.zip(self.lower().iter().zip(&self.upper)) {
            let (l, u) = (l as usize, u as usize);
            // SAFETY: `verify` accepted l < u < n == x.len() == y.len().
            unsafe {
                *yp.add(u) += lo * *xp.add(l);
                *yp.add(l) += up * *xp.add(u);
            }
        }
        for i in ifs {
            for ((&c, &n), &k) in i.face_cells.iter().zip(&i.nbr_cells).zip(&i.coeffs) {
                y[c as usize] -= k * x[n as usize];
            }
        }
    }

    /// `y = A^T x` for input that [`verify`] accepted; the interfaces use their coefficients for the
    /// transpose too (exact when the coupling is symmetric, as for a laplacian across a cyclic).
    pub(crate) fn tmul_v(&self, addr: &LduAddressing, ifs: &[Interface], x: &[f64], y: &mut [f64]) {
        debug_assert!(verify(self, addr, ifs, x.len()).is_ok() && y.len() == x.len());
        for ((yc, &d), &xc) in y.iter_mut().zip(&self.diag).zip(x) {
            *yc = d * xc;
        }
        let (xp, yp) = (x.as_ptr(), y.as_mut_ptr());
        let faces = addr.lower.iter().zip(&addr.upper);
        for ((&l, &u), (&lo, &up)) in faces.zip(self.lower().iter().zip(&self.upper)) {
            let (l, u) = (l as usize, u as usize);
            // SAFETY: `verify` accepted l < u < n == x.len() == y.len().
            unsafe {
                *yp.add(u) += up * *xp.add(l);
                *yp.add(l) += lo * *xp.add(u);
            }
        }
        for i in ifs {
            for ((&c, &n), &k) in i.face_cells.iter().zip(&i.nbr_cells).zip(&i.coeffs) {
                y[c as usize] -= k * x[n as usize];
            }
        }
    }

    /// `r = b - A x` with the interfaces, accumulated as OpenFOAM's `lduMatrix::residual`.
    ///
    /// # Panics
    /// If the matrix, addressing, interfaces and vectors do not fit together (see [`verify`]).
    pub fn residual(
        &self,
        addr: &LduAddressing,
        ifs: &[Interface],
        x: &[f64],
        b: &[f64],
        r: &mut [f64],
    ) {
        if let Err(e) = verify(self, addr, ifs, x.len())
            .and(same_len(x, b))
            .and(same_len(x, r))
        {
            panic!("LduMatrix::residual: {e}");
        }
        self.residual_v(addr, ifs, x, b, r);
    }

    /// `residual` for input that [`verify`] accepted.
    pub(crate) fn residual_v(
        &self,
        addr: &LduAddressing,
        ifs: &[Interface],
        x: &[f64],
        b: &[f64],
        r: &mut [f64],
    ) {
        debug_assert!(verify(self, addr, ifs, x.len()).is_ok() && r.len() == x.len());
        for (((rc, &bc), &d), &xc) in r.iter_mut().zip(b).zip(&self.diag).zip(x) {
            *rc = bc - d * xc;
        }
        let (xp, rp) = (x.as_ptr(), r.as_mut_ptr());
        let faces = addr.lower.iter().zip(&addr.upper);
        for ((&l, &u), (&lo, &up)) in faces.zip(self.lower().iter().zip(&self.upper)) {
            let (l, u) = (l as usize, u as usize);
            // SAFETY: `verify` accepted l < u < n == x.len() == r.len().
            unsafe {
                *rp.add(u) -= lo * *xp.add(l);
                *rp.add(l) -= up * *xp.add(u);
            }
        }
        for i in ifs {
            for ((&c, &n), &k) in i.face_cells.iter().zip(&i.nbr_cells).zip(&i.coeffs) {
                r[c as usize] += k * x[n as usize];
            }
        }
    }

    /// Row sums of A (interfaces included), as OpenFOAM's `sumA`.
    pub fn sum_a(&self, addr: &LduAddressing, ifs: &[Interface], s: &mut [f64]) {
        s.copy_from_slice(&self.diag);
        let lo = self.lower();
        for (f, (&l, &u)) in addr.lower.iter().zip(&addr.upper).enumerate() {
            // Row sums: row u holds lower[f], row l holds upper[f].
            s[u as usize] += lo[f];
            s[l as usize] += self.upper[f];
        }
        for i in ifs {
            for (&c, &k) in i.face_cells.iter().zip(&i.coeffs) {
                s[c as usize] -= k;
            }
        }
    }
}

fn same_len(a: &[f64], b: &[f64]) -> Result<(), String> {
    if a.len() == b.len() {
        Ok(())
    } else {
        Err(format!("vectors of {} and {} values", a.len(), b.len()))
    }
}

/// Checks that `a`, `addr` and `ifs` fit together for `n` unknowns: sizes, every address in range,
/// lower < upper, the derived addressing consistent. The solvers' inner loops rely on it.
pub fn verify(
    a: &LduMatrix,
    addr: &LduAddressing,
    ifs: &[Interface],
    n: usize,
) -> Result<(), String> {
    addr.check()?;
    if addr.n_cells != n || a.diag.len() != n {
        return Err(format!(
            "size mismatch: {} cells in the addressing, {} diagonal coefficients, {n} unknowns",
            addr.n_cells,
            a.diag.len()
        ));
    }
    let nf = addr.lower.len();
    if addr.upper.len() != nf {
        return Err(format!(
            "{nf} lower but {} upper addresses",
            addr.upper.len()
        ));
    }
    if !a.is_diagonal() && (a.upper.len() != nf || a.lower().len() != nf) {
        return Err(format!(
            "size mismatch: {nf} faces in the addressing, {} upper and {} lower coefficients",
            a.upper.len(),
            a.lower().len()
        ));
    }
    if let Some(f) = (0..nf).find(|&f| {
        let (l, u) = (addr.lower[f] as usize, addr.upper[f] as usize);
        l >= u || u >= n
    }) {
        return Err(format!(
            "face {f}: lower {} upper {} with {n} cells",
            addr.lower[f], addr.upper[f]
        ));
    }
    let os = &addr.owner_start;
    if os.len() != n + 1
        || os.first().is_some_and(|&s| s != 0)
        || os.windows(2).any(|w| w[0] > w[1])
        || os.last().is_some_and(|&s| s as usize != nf)
        || addr.losort.len() != nf
        || addr.losort.iter().any(|&f| f as usize >= nf)
    {
        return Err("derived addressing (owner_start, losort) does not match the faces".into());
    }
    for (k, i) in ifs.iter().enumerate() {
        let m = i.face_cells.len();
        if i.nbr_cells.len() != m || i.coeffs.len() != m {
            return Err(format!(
                "interface {k}: {m} face cells, {} neighbour cells, {} coefficients",
                i.nbr_cells.len(),
                i.coeffs.len()
            ));
        }
        if let Some(&c) = i
            .face_cells
            .iter()
            .chain(&i.nbr_cells)
            .find(|&&c| c as usize >= n)
        {
            return Err(format!("interface {k} addresses cell {c} of {n}"));
        }
    }
    Ok(())
}

/// OpenFOAM's `solverPerformance::small_`, added to the normalisation factor and the relTol threshold.
pub const SMALL: f64 = 1e-20;
/// OpenFOAM's `VSMALL`: below it a solver declares the matrix singular.
pub const VSMALL: f64 = 1.0e-300;

/// Sum of `|v|` in index order (OpenFOAM's `gSumMag`).
pub fn sum_mag(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |s, &x| s + x.abs())
}

/// Sum of `a * b` in index order (OpenFOAM's `gSumProd`).
pub fn sum_prod(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |s, (&x, &y)| s + x * y)
}

/// Residual normalisation factor of OpenFOAM's `lduMatrix::solver::normFactor`:
/// `sum(|A x - xRef sumA| + |b - xRef sumA|) + 1e-20` with `xRef = average(x)`. `ax` holds `A x`;
/// `tmp` is scratch.
pub fn norm_factor(
    a: &LduMatrix,
    addr: &LduAddressing,
    ifs: &[Interface],
    x: &[f64],
    b: &[f64],
    ax: &[f64],
    tmp: &mut [f64],
) -> f64 {
    a.sum_a(addr, ifs, tmp);
    let n = x.len();
    let x_ref = if n == 0 {
        0.0
    } else {
        x.iter().fold(0.0, |s, &v| s + v) / n as f64
    };
    let mut s = 0.0;
    for ((&t, &axc), &bc) in tmp.iter().zip(ax).zip(b) {
        let t = t * x_ref;
        s += (axc - t).abs() + (bc - t).abs();
    }
    s + SMALL
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_by_two() -> (LduMatrix, LduAddressing) {
        // [[4, -1], [-2, 3]]
        let a = LduMatrix {
            diag: vec![4.0, 3.0],
            upper: vec![-1.0],
            lower: Some(vec![-2.0]),
        };
        (a, LduAddressing::new(2, vec![0], vec![1]))
    }

    #[test]
    fn amul_residual_sum_a() {
        let (a, addr) = two_by_two();
        let mut y = [0.0; 2];
        a.amul(&addr, &[], &[1.0, 2.0], &mut y);
        assert_eq!(y, [2.0, 4.0]);
        let mut r = [0.0; 2];
        a.residual(&addr, &[], &[1.0, 2.0], &[3.0, 3.0], &mut r);
        assert_eq!(r, [1.0, -1.0]);
        let mut s = [0.0; 2];
        a.sum_a(&addr, &[], &mut s);
        assert_eq!(s, [3.0, 1.0]);
    }

    #[test]
    fn interface_sign() {
        // Two cells coupled only through an interface pair: row 0 gets -(-1.5) x1, row 1 gets -(-1.5) x0.
        let a = LduMatrix {
            diag: vec![2.0, 2.0],
            upper: vec![],
            lower: None,
        };
        let addr = LduAddressing::new(2, vec![], vec![]);
        let ifs = [Interface {
            face_cells: vec![0, 1],
            nbr_cells: vec![1, 0],
            coeffs: vec![1.5, 1.5],
        }];
        let mut y = [0.0; 2];
        a.amul(&addr, &ifs, &[1.0, 10.0], &mut y);
        assert_eq!(y, [2.0 - 15.0, 20.0 - 1.5]);
        let mut s = [0.0; 2];
        a.sum_a(&addr, &ifs, &mut s);
        assert_eq!(s, [0.5, 0.5]);
    }

    #[test]
    fn norm_factor_by_hand() {
        let (a, addr) = two_by_two();
        let x = [1.0, 3.0];
        let b = [0.0, 1.0];
        let mut ax = [0.0; 2];
        a.amul(&addr, &[], &x, &mut ax);
        assert_eq!(ax, [1.0, 7.0]);
        let mut tmp = [0.0; 2];
        // xRef = 2, sumA = (3, 1): |1-6| + |0-6| + |7-2| + |1-2| = 17
        let nf = norm_factor(&a, &addr, &[], &x, &b, &ax, &mut tmp);
        assert_eq!(nf, 17.0 + SMALL);
    }
}

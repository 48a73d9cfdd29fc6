//! The LDU matrix, its coupled interfaces, and the products every solver needs (`A x`, `b - A x`,
//! row sums, OpenFOAM's residual normalisation). Summation orders follow OpenFOAM's loops (cells, then
//! faces in face order, then interfaces) so residuals agree with OpenFOAM's to round-off.

use super::addressing::LduAddressing;
use super::controls::SOLVER_SMALL;
use super::par;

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

    /// (lower, upper) coefficients, one per face, once [`verify`] accepted the matrix; `None` for a
    /// matrix without off-diagonal coefficients (which `verify` accepts on any addressing).
    fn face_coeffs(&self) -> Option<(&[f64], &[f64])> {
        (!self.is_diagonal()).then(|| (self.lower(), &self.upper[..]))
    }

    /// `y = D x + faces` by OpenFOAM's face loop (`transpose`: `A^T`), interfaces excluded; on one
    /// thread it streams faster than the row walk of [`product_rows`], which gives the same bits.
    fn amul_faces(&self, addr: &LduAddressing, x: &[f64], y: &mut [f64], transpose: bool) {
        for ((yc, &d), &xc) in y.iter_mut().zip(&self.diag).zip(x) {
            *yc = d * xc;
        }
        let Some((lo, up)) = self.face_coeffs() else {
            return;
        };
        let (lo, up) = if transpose { (up, lo) } else { (lo, up) };
        let (xp, yp) = (x.as_ptr(), y.as_mut_ptr());
        let faces = addr.lower.iter().zip(&addr.upper);
        for ((&l, &u), (&lc, &uc)) in faces.zip(lo.iter().zip(up)) {
            let (l, u) = (l as usize, u as usize);
            // SAFETY: `verify` accepted l < u < n == x.len() == y.len().
            unsafe {
                *yp.add(u) += lc * *xp.add(l);
                *yp.add(l) += uc * *xp.add(u);
            }
        }
    }

    /// `r = b - D x - faces` by OpenFOAM's face loop, interfaces excluded (see [`Self::amul_faces`]).
    fn residual_faces(&self, addr: &LduAddressing, x: &[f64], b: &[f64], r: &mut [f64]) {
        for (((rc, &bc), &d), &xc) in r.iter_mut().zip(b).zip(&self.diag).zip(x) {
            *rc = bc - d * xc;
        }
        let Some((lo, up)) = self.face_coeffs() else {
            return;
        };
        let (xp, rp) = (x.as_ptr(), r.as_mut_ptr());
        let faces = addr.lower.iter().zip(&addr.upper);
        for ((&l, &u), (&lc, &uc)) in faces.zip(lo.iter().zip(up)) {
            let (l, u) = (l as usize, u as usize);
            // SAFETY: `verify` accepted l < u < n == x.len() == r.len().
            unsafe {
                *rp.add(u) -= lc * *xp.add(l);
                *rp.add(l) -= uc * *xp.add(u);
            }
        }
    }

    /// `amul` for input that [`verify`] accepted (every solve checks once, then calls this).
    pub(crate) fn amul_v(&self, addr: &LduAddressing, ifs: &[Interface], x: &[f64], y: &mut [f64]) {
        debug_assert!(verify(self, addr, ifs, x.len()).is_ok() && y.len() == x.len());
        if !par::parallel(x.len()) {
            self.amul_faces(addr, x, y, false);
        } else {
            let faces = self.face_coeffs();
            par::for_rows(y, |r0, yb| {
                // SAFETY: `verify` accepted the matrix, addressing and vector sizes.
                unsafe { product_rows(&self.diag, faces, addr, x, r0, yb) }
            });
        }
        interfaces_sub(ifs, x, y);
    }

    /// `y = A^T x` for input that [`verify`] accepted; the interfaces use their coefficients for the
    /// transpose too (exact when the coupling is symmetric, as for a laplacian across a cyclic).
    pub(crate) fn tmul_v(&self, addr: &LduAddressing, ifs: &[Interface], x: &[f64], y: &mut [f64]) {
        debug_assert!(verify(self, addr, ifs, x.len()).is_ok() && y.len() == x.len());
        if !par::parallel(x.len()) {
            self.amul_faces(addr, x, y, true);
        } else {
            let faces = self.face_coeffs().map(|(lo, up)| (up, lo));
            par::for_rows(y, |r0, yb| {
                // SAFETY: as in `amul_v`; the transpose swaps the roles of lower and upper.
                unsafe { product_rows(&self.diag, faces, addr, x, r0, yb) }
            });
        }
        interfaces_sub(ifs, x, y);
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
        if !par::parallel(x.len()) {
            self.residual_faces(addr, x, b, r);
        } else {
            let faces = self.face_coeffs();
            par::for_rows(r, |r0, rb| {
                // SAFETY: `verify` accepted the matrix, addressing and vector sizes.
                unsafe { residual_rows(&self.diag, faces, addr, x, b, r0, rb) };
            });
        }
        interfaces_add(ifs, x, r);
    }

    /// `residual_v` that also returns `sum |r|` (OpenFOAM's `gSumMag` of the residual), summed in
    /// fixed blocks as [`sum_mag`].
    pub(crate) fn residual_sum_mag_v(
        &self,
        addr: &LduAddressing,
        ifs: &[Interface],
        x: &[f64],
        b: &[f64],
        r: &mut [f64],
    ) -> f64 {
        if !ifs.is_empty() || !par::parallel(x.len()) {
            // The interfaces change rows after the face products: sum once they are in. On one
            // thread the face loop is quicker than rows (the same bits either way).
            self.residual_v(addr, ifs, x, b, r);
            return sum_mag(r);
        }
        debug_assert!(verify(self, addr, ifs, x.len()).is_ok() && r.len() == x.len());
        let faces = self.face_coeffs();
        par::for_rows_sum(r, |r0, rb| {
            // SAFETY: `verify` accepted the matrix, addressing and vector sizes.
            unsafe { residual_rows(&self.diag, faces, addr, x, b, r0, rb) };
            rb.iter().fold(0.0, |s, &v| s + v.abs())
        })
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

/// Rows `r0..r0 + y.len()` of `y = D x + L x + U x`, row by row; `faces` is `(lo_part, up_part)`,
/// `lo_part[f]` the coefficient of face f's lower cell in its upper cell's row and `up_part[f]` the
/// other way round (`None`: a diagonal matrix).
///
/// Each row adds its terms in the order OpenFOAM's face loop adds them to that row: the diagonal,
/// the faces it is the upper cell of (in face order, which is `losort` order), then the faces it is
/// the lower cell of (in face order), so the bits equal the face loop's for any blocking.
///
/// # Safety
/// `verify` must have accepted the matrix and addressing for `x.len()` unknowns, and the rows must
/// lie inside `0..x.len()`.
#[inline]
unsafe fn product_rows(
    diag: &[f64],
    faces: Option<(&[f64], &[f64])>,
    addr: &LduAddressing,
    x: &[f64],
    r0: usize,
    y: &mut [f64],
) {
    let Some((lo_part, up_part)) = faces else {
        for (i, yc) in y.iter_mut().enumerate() {
            *yc = diag[r0 + i] * x[r0 + i];
        }
        return;
    };
    let (os, ls) = (&addr.owner_start, &addr.losort_start);
    let (ua, ll, lsort) = (&addr.upper, &addr.losort_lower, &addr.losort);
    // SAFETY: the caller's contract: every index below was range-checked by `verify`.
    unsafe {
        for (i, yc) in y.iter_mut().enumerate() {
            let c = r0 + i;
            let mut s = *diag.get_unchecked(c) * *x.get_unchecked(c);
            for k in *ls.get_unchecked(c) as usize..*ls.get_unchecked(c + 1) as usize {
                let f = *lsort.get_unchecked(k) as usize;
                s += *lo_part.get_unchecked(f) * *x.get_unchecked(*ll.get_unchecked(k) as usize);
            }
            for f in *os.get_unchecked(c) as usize..*os.get_unchecked(c + 1) as usize {
                s += *up_part.get_unchecked(f) * *x.get_unchecked(*ua.get_unchecked(f) as usize);
            }
            *yc = s;
        }
    }
}

/// Rows `r0..r0 + r.len()` of `r = b - A x` (interfaces excluded), in the order of
/// [`product_rows`].
///
/// # Safety
/// As [`product_rows`]; `b.len() == x.len()`.
#[inline]
unsafe fn residual_rows(
    diag: &[f64],
    faces: Option<(&[f64], &[f64])>,
    addr: &LduAddressing,
    x: &[f64],
    b: &[f64],
    r0: usize,
    r: &mut [f64],
) {
    let Some((lo_part, up_part)) = faces else {
        for (i, rc) in r.iter_mut().enumerate() {
            *rc = b[r0 + i] - diag[r0 + i] * x[r0 + i];
        }
        return;
    };
    let (os, ls) = (&addr.owner_start, &addr.losort_start);
    let (ua, ll, lsort) = (&addr.upper, &addr.losort_lower, &addr.losort);
    // SAFETY: the caller's contract: every index below was range-checked by `verify`.
    unsafe {
        for (i, rc) in r.iter_mut().enumerate() {
            let c = r0 + i;
            let mut s = *b.get_unchecked(c) - *diag.get_unchecked(c) * *x.get_unchecked(c);
            for k in *ls.get_unchecked(c) as usize..*ls.get_unchecked(c + 1) as usize {
                let f = *lsort.get_unchecked(k) as usize;
                s -= *lo_part.get_unchecked(f) * *x.get_unchecked(*ll.get_unchecked(k) as usize);
            }
            for f in *os.get_unchecked(c) as usize..*os.get_unchecked(c + 1) as usize {
                s -= *up_part.get_unchecked(f) * *x.get_unchecked(*ua.get_unchecked(f) as usize);
            }
            *rc = s;
        }
    }
}

/// `y -= coupled boundary products` (after the face products, in interface order).
fn interfaces_sub(ifs: &[Interface], x: &[f64], y: &mut [f64]) {
    for i in ifs {
        for ((&c, &n), &k) in i.face_cells.iter().zip(&i.nbr_cells).zip(&i.coeffs) {
            y[c as usize] -= k * x[n as usize];
        }
    }
}

/// `r += coupled boundary products` (the residual's sign of [`interfaces_sub`]).
fn interfaces_add(ifs: &[Interface], x: &[f64], r: &mut [f64]) {
    for i in ifs {
        for ((&c, &n), &k) in i.face_cells.iter().zip(&i.nbr_cells).zip(&i.coeffs) {
            r[c as usize] += k * x[n as usize];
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
    let ls = &addr.losort_start;
    if ls.len() != n + 1
        || ls.first().is_some_and(|&s| s != 0)
        || ls.windows(2).any(|w| w[0] > w[1])
        || ls.last().is_some_and(|&s| s as usize != nf)
        || addr.losort_lower.len() != nf
        || addr.losort_lower.iter().any(|&c| c as usize >= n)
    {
        return Err(
            "derived addressing (losort_start, losort_lower) does not match the faces".into(),
        );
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

/// Sum of `|v|` (OpenFOAM's `gSumMag`): in index order within fixed blocks, the block sums in block
/// order (see [`par`](super::par)), so the same bits for any thread count.
pub fn sum_mag(v: &[f64]) -> f64 {
    par::block_sum(v.len(), |r| v[r].iter().fold(0.0, |s, &x| s + x.abs()))
}

/// Sum of `a * b` (OpenFOAM's `gSumProd`), summed as [`sum_mag`].
pub fn sum_prod(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    par::block_sum(n, |r| {
        a[r.clone()]
            .iter()
            .zip(&b[r])
            .fold(0.0, |s, (&x, &y)| s + x * y)
    })
}

/// Residual normalisation factor of OpenFOAM's `lduMatrix::solver::normFactor`:
/// `sum(|A x - xRef sumA| + |b - xRef sumA|) + 1e-20` with `xRef = average(x)`. `ax` holds `A x`;
/// `tmp` is scratch. Sums as [`sum_mag`].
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
        par::block_sum(n, |r| x[r].iter().fold(0.0, |s, &v| s + v)) / n as f64
    };
    let tmp = &*tmp;
    let s = par::block_sum(n, |r| {
        let mut s = 0.0;
        for ((&t, &axc), &bc) in tmp[r.clone()].iter().zip(&ax[r.clone()]).zip(&b[r]) {
            let t = t * x_ref;
            s += (axc - t).abs() + (bc - t).abs();
        }
        s
    });
    s + SOLVER_SMALL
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

    /// A box of nx * ny * nz cells with faces in upper-triangular order and pseudo-random,
    /// asymmetric coefficients.
    fn random_box(nx: usize, ny: usize, nz: usize) -> (LduMatrix, LduAddressing) {
        let id = |i, j, k| (i + nx * (j + ny * k)) as u32;
        let (mut lower, mut upper) = (Vec::new(), Vec::new());
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let c = id(i, j, k);
                    for (ok, n) in [
                        (i + 1 < nx, id(i + 1, j, k)),
                        (j + 1 < ny, id(i, j + 1, k)),
                        (k + 1 < nz, id(i, j, k + 1)),
                    ] {
                        if ok {
                            lower.push(c);
                            upper.push(n);
                        }
                    }
                }
            }
        }
        let n = nx * ny * nz;
        let r = |i: usize, s: f64| ((i as f64 + 0.5) * s).sin();
        let a = LduMatrix {
            diag: (0..n).map(|i| 7.0 + r(i, 0.37)).collect(),
            upper: (0..lower.len()).map(|f| -1.0 + 0.3 * r(f, 1.91)).collect(),
            lower: Some((0..lower.len()).map(|f| -1.0 + 0.3 * r(f, 2.73)).collect()),
        };
        (a, LduAddressing::new(n, lower, upper))
    }

    #[test]
    fn row_walk_equals_face_loop_bit_for_bit() {
        // 26^3 cells: above the size where the products are spread over threads, so the
        // two-thread run walks rows and the one-thread run loops over faces.
        let (a, addr) = random_box(26, 26, 26);
        let n = addr.n_cells;
        let x: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.11).cos() * 3.0).collect();
        let b: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.07).sin()).collect();
        let ifs = [Interface {
            face_cells: vec![0, (n - 1) as u32],
            nbr_cells: vec![(n - 1) as u32, 0],
            coeffs: vec![0.25, 0.5],
        }];
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                assert_eq!(
                    par::parallel(n),
                    threads > 1,
                    "the row walk is not exercised"
                );
                let (mut y, mut t, mut r, mut r2) =
                    (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                a.amul_v(&addr, &ifs, &x, &mut y);
                a.tmul_v(&addr, &ifs, &x, &mut t);
                a.residual_v(&addr, &ifs, &x, &b, &mut r);
                let s = a.residual_sum_mag_v(&addr, &[], &x, &b, &mut r2);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                (
                    bits(&y),
                    bits(&t),
                    bits(&r),
                    bits(&r2),
                    s.to_bits(),
                    sum_prod(&x, &b),
                )
            })
        };
        let (one, two) = (run(1), run(2));
        assert!(one == two, "one and two threads differ");
        // And the face loop is the plain definition: y[c] = d x[c] + sum of row terms.
        let (y, ..) = one;
        let c = 26 * 26 + 26 + 1;
        let mut yc = a.diag[c] * x[c];
        for f in 0..addr.n_faces() {
            if addr.upper[f] as usize == c {
                yc += a.lower()[f] * x[addr.lower[f] as usize];
            }
        }
        for f in 0..addr.n_faces() {
            if addr.lower[f] as usize == c {
                yc += a.upper[f] * x[addr.upper[f] as usize];
            }
        }
        assert_eq!(f64::from_bits(y[c]), yc);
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
        assert_eq!(nf, 17.0 + SOLVER_SMALL);
    }
}

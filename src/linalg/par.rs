//! Deterministic parallel loops: vectors are cut into fixed blocks of [`BLOCK`] rows, whatever the
//! number of threads. Row loops write disjoint blocks; a sum is taken in index order inside each
//! block and the block sums are added in block order, so a result has the same bits for any thread
//! count (and, for a vector of at most one block, the bits of a plain sequential sum).

use std::ops::Range;

use rayon::prelude::*;

/// Rows per block (the unit of work and of summation).
pub const BLOCK: usize = 4096;

/// Below this many rows the blocks run on the calling thread: the same blocks and the same bits,
/// without the cost of handing small pieces of work to other threads.
const PAR_MIN: usize = 4 * BLOCK;

/// True if a loop over `n` rows should be spread over the thread pool.
pub(crate) fn parallel(n: usize) -> bool {
    n >= PAR_MIN && rayon::current_num_threads() > 1
}

/// The rows of block `b` of a vector of `n` rows.
fn block(b: usize, n: usize) -> Range<usize> {
    b * BLOCK..((b + 1) * BLOCK).min(n)
}

/// `sum over blocks of f(rows)`: each block's partial sum in index order, added in block order.
pub(crate) fn block_sum(n: usize, f: impl Fn(Range<usize>) -> f64 + Sync) -> f64 {
    let nb = n.div_ceil(BLOCK);
    if nb <= 1 {
        return f(0..n);
    }
    if parallel(n) {
        let parts: Vec<f64> = (0..nb).into_par_iter().map(|b| f(block(b, n))).collect();
        parts[1..].iter().fold(parts[0], |s, &p| s + p)
    } else {
        (1..nb).fold(f(block(0, n)), |s, b| s + f(block(b, n)))
    }
}

/// Runs `f(first row, rows of y)` on every block of `y` (in parallel when it is large).
pub(crate) fn for_rows(y: &mut [f64], f: impl Fn(usize, &mut [f64]) + Sync) {
    if parallel(y.len()) {
        y.par_chunks_mut(BLOCK)
            .enumerate()
            .for_each(|(b, yb)| f(b * BLOCK, yb));
    } else {
        f(0, y);
    }
}

/// Like [`for_rows`] on two vectors cut into the same blocks, returning the block sums of `f`
/// added in block order (see [`block_sum`]).
pub(crate) fn for_rows2_sum(
    y: &mut [f64],
    z: &mut [f64],
    f: impl Fn(usize, &mut [f64], &mut [f64]) -> f64 + Sync,
) -> f64 {
    debug_assert_eq!(y.len(), z.len());
    let n = y.len();
    let nb = n.div_ceil(BLOCK);
    if nb <= 1 {
        return f(0, y, z);
    }
    if parallel(n) {
        let parts: Vec<f64> = y
            .par_chunks_mut(BLOCK)
            .zip(z.par_chunks_mut(BLOCK))
            .enumerate()
            .map(|(b, (yb, zb))| f(b * BLOCK, yb, zb))
            .collect();
        parts[1..].iter().fold(parts[0], |s, &p| s + p)
    } else {
        let mut it = y
            .chunks_mut(BLOCK)
            .zip(z.chunks_mut(BLOCK))
            .enumerate()
            .map(|(b, (yb, zb))| f(b * BLOCK, yb, zb));
        let first = it.next().unwrap_or(0.0);
        it.fold(first, |s, p| s + p)
    }
}

/// Like [`for_rows`], returning the block sums of `f` added in block order.
pub(crate) fn for_rows_sum(y: &mut [f64], f: impl Fn(usize, &mut [f64]) -> f64 + Sync) -> f64 {
    let n = y.len();
    let nb = n.div_ceil(BLOCK);
    if nb <= 1 {
        return f(0, y);
    }
    if parallel(n) {
        let parts: Vec<f64> = y
            .par_chunks_mut(BLOCK)
            .enumerate()
            .map(|(b, yb)| f(b * BLOCK, yb))
            .collect();
        parts[1..].iter().fold(parts[0], |s, &p| s + p)
    } else {
        let mut it = y
            .chunks_mut(BLOCK)
            .enumerate()
            .map(|(b, yb)| f(b * BLOCK, yb));
        let first = it.next().unwrap_or(0.0);
        it.fold(first, |s, p| s + p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_block_sums_in_index_order() {
        // Within one block the sum is the plain left-to-right sum: 1e16 + 1 + 1 loses both ones.
        let v = [1e16, 1.0, 1.0];
        let s = block_sum(v.len(), |r| v[r].iter().fold(0.0, |s, &x| s + x));
        assert_eq!(s, 1e16);
    }

    #[test]
    fn blocks_are_summed_separately_then_in_order() {
        // Block 0 holds 1e16 then ones, block 1 holds ones: block 1's ones survive as a block sum.
        let n = BLOCK + 2;
        let mut v = vec![1.0; n];
        v[0] = 1e16;
        let s = block_sum(n, |r| v[r].iter().fold(0.0, |s, &x| s + x));
        assert_eq!(s, 1e16 + 2.0);
        let mut y = v.clone();
        let mut z = vec![0.0; n];
        let s2 = for_rows2_sum(&mut y, &mut z, |r0, yb, zb| {
            let mut s = 0.0;
            for (i, (a, b)) in yb.iter_mut().zip(zb.iter_mut()).enumerate() {
                *b = (r0 + i) as f64;
                s += *a;
            }
            s
        });
        assert_eq!(s2, s);
        assert_eq!(z[n - 1], (n - 1) as f64);
        let s3 = for_rows_sum(&mut y, |_, yb| yb.iter().fold(0.0, |s, &x| s + x));
        assert_eq!(s3, s);
    }

    #[test]
    fn same_bits_for_one_and_two_threads() {
        let n = 10 * BLOCK + 17;
        let v: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.37).sin() * 1e3).collect();
        let sum = |v: &[f64]| block_sum(v.len(), |r| v[r].iter().fold(0.0, |s, &x| s + x));
        let run = |t: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map(|p| p.install(|| sum(&v)))
        };
        let (a, b) = (run(1), run(2));
        assert!(a.is_ok() && b.is_ok());
        assert_eq!(a.ok().map(f64::to_bits), b.ok().map(f64::to_bits));
    }
}

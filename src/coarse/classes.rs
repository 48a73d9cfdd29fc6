//! Smoothing a polydisperse cloud: each size class to its own pseudo time, in one pass.
//!
//! A parcel of diameter d is smoothed with the bandwidth b(d) (a multiple of d, or one fixed length),
//! to the pseudo time T(d) = b(d)^2 / 4. The heat kernel is a semigroup, K(T1) = K(T1 - T2) K(T2), so the
//! classes need not be smoothed one by one: starting from the class of the largest T, the running field
//! is diffused over T_i - T_(i+1), then the next class's deposit is added, and so on down to the
//! smallest T; every class has then been diffused over exactly its own T, and the cost is that of the
//! largest T alone (plus at most one sub-step per class for rounding). The explicit scheme does this
//! to round-off in the total: each of its sub-steps is a step of the same discrete semigroup (forward
//! Euler sub-steps of different lengths do not compose exactly, so the kernels differ from smoothing
//! each class alone by a fraction of a per cent of the peak).
//!
//! Classes are bins of the bandwidth on a geometric scale ([`BINS_PER_OCTAVE`] per factor 2), so a
//! continuous size distribution gives a few dozen classes, each parcel's bandwidth within 4.4 % of the
//! class's. A class's bandwidth is set by its parcels ([`ClassFields::set_bandwidth`]): exactly theirs
//! when they are all of one size (a monodisperse cloud is smoothed exactly as by
//! [`super::DiffusionSmoother`]). The class [`PCM_BIN`] has bandwidth 0: its deposit is added last and
//! not diffused (particles much smaller than the cells).
//!
//! [`ClassFields`] holds the deposits: for each class, `n_fields` cell fields (e.g. theta and the four
//! momentum-source components), kept between steps so that a steady size mix allocates nothing.

use super::explicit::Explicit;
use crate::field::FvMesh;

/// Bandwidth bins per factor of two in b.
pub const BINS_PER_OCTAVE: f64 = 8.0;

/// The class of particles that are not smoothed (bandwidth 0).
pub const PCM_BIN: i32 = i32::MIN;

/// The bandwidth of one class: the bin's centre on the geometric scale (m); 0 for [`PCM_BIN`].
pub fn class_bandwidth(bin: i32) -> f64 {
    if bin == PCM_BIN {
        0.0
    } else {
        (bin as f64 / BINS_PER_OCTAVE).exp2()
    }
}

/// The bin of bandwidth `b` (m, > 0): the nearest centre on the geometric scale.
pub fn bin_of(b: f64) -> i32 {
    (b.log2() * BINS_PER_OCTAVE).round() as i32
}

/// Per-class deposits: `n_fields` cell fields per class, each class with its bandwidth.
#[derive(Clone, Debug)]
pub struct ClassFields {
    n_cells: usize,
    n_fields: usize,
    /// The classes' bins, in the order they were made (a class's index never changes).
    bins: Vec<i32>,
    /// Each class's bandwidth b (m) for the next smoothing (0: not smoothed).
    bandwidth: Vec<f64>,
    /// Class i's field k at `data[i * n_fields + k]` (per cell, per unit volume).
    data: Vec<Vec<f64>>,
}

impl ClassFields {
    /// No classes yet, `n_fields` fields per class on `n_cells` cells.
    pub fn new(n_cells: usize, n_fields: usize) -> Self {
        ClassFields {
            n_cells,
            n_fields,
            bins: Vec::new(),
            bandwidth: Vec::new(),
            data: Vec::new(),
        }
    }

    /// The number of classes.
    pub fn len(&self) -> usize {
        self.bins.len()
    }

    /// True if there are no classes.
    pub fn is_empty(&self) -> bool {
        self.bins.is_empty()
    }

    /// The index of the class of `bin`, made on first use with bandwidth `b` (m; ignored, 0, for
    /// [`PCM_BIN`]).
    pub fn index(&mut self, bin: i32, b: f64) -> usize {
        if let Some(i) = self.bins.iter().position(|&x| x == bin) {
            return i;
        }
        self.bins.push(bin);
        self.bandwidth.push(if bin == PCM_BIN { 0.0 } else { b });
        for _ in 0..self.n_fields {
            self.data.push(vec![0.0; self.n_cells]);
        }
        self.bins.len() - 1
    }

    /// Class `i`'s bin.
    pub fn bin(&self, i: usize) -> i32 {
        self.bins[i]
    }

    /// Class `i`'s bandwidth (m).
    pub fn bandwidth(&self, i: usize) -> f64 {
        self.bandwidth[i]
    }

    /// Sets class `i`'s bandwidth (m); the PCM class keeps 0.
    pub fn set_bandwidth(&mut self, i: usize, b: f64) {
        if self.bins[i] != PCM_BIN {
            self.bandwidth[i] = b;
        }
    }

    /// Class `i`'s pseudo time T = b^2/4 (m^2).
    pub fn pseudo_time(&self, i: usize) -> f64 {
        let b = self.bandwidth[i];
        b * b / 4.0
    }

    /// Class `i`'s field `k`.
    pub fn field(&self, i: usize, k: usize) -> &[f64] {
        &self.data[i * self.n_fields + k]
    }

    /// Class `i`'s field `k`, to deposit into.
    pub fn field_mut(&mut self, i: usize, k: usize) -> &mut [f64] {
        &mut self.data[i * self.n_fields + k]
    }

    /// Zeroes field `k` of every class.
    pub fn clear_field(&mut self, k: usize) {
        for i in 0..self.bins.len() {
            self.data[i * self.n_fields + k].fill(0.0);
        }
    }

    /// The class indices by descending bandwidth (ties by index) into `order`.
    pub fn by_descending_bandwidth(&self, order: &mut Vec<usize>) {
        order.clear();
        order.extend(0..self.bins.len());
        order.sort_by(|&a, &b| {
            self.bandwidth[b]
                .total_cmp(&self.bandwidth[a])
                .then(a.cmp(&b))
        });
    }
}

/// The explicit integration that smooths every class of a [`ClassFields`] to its own pseudo time.
#[derive(Clone, Debug)]
pub struct ClassSmoother {
    integration: Explicit,
    order: Vec<usize>,
    work: Vec<f64>,
}

impl ClassSmoother {
    /// A smoother on `mesh`.
    pub fn new(mesh: &FvMesh) -> Self {
        ClassSmoother {
            integration: Explicit::new(mesh),
            order: Vec::new(),
            work: vec![0.0; mesh.n_cells],
        }
    }

    /// Every sub-step visits the whole mesh from now on (for comparisons).
    pub fn whole_mesh_only(mut self) -> Self {
        self.integration.set_whole_mesh_only();
        self
    }

    /// The explicit sub-steps one [`ClassSmoother::smooth_into`] of `classes` takes.
    pub fn substeps(&mut self, classes: &ClassFields) -> usize {
        classes.by_descending_bandwidth(&mut self.order);
        let mut n = 0;
        for (j, &i) in self.order.iter().enumerate() {
            let dt = self.interval(classes, j, i);
            if dt > 0.0 {
                n += self.integration.substeps(dt);
            }
        }
        n
    }

    /// The explicit sub-steps of one class of bandwidth `b` (m) alone.
    pub fn substeps_for(&self, b: f64) -> usize {
        self.integration.substeps(b * b / 4.0)
    }

    /// The pseudo time (m^2) from the T of class `i` (at place `j` of the order) down to the next
    /// smaller class's T (to 0 for the last class).
    fn interval(&self, classes: &ClassFields, j: usize, i: usize) -> f64 {
        let next = self
            .order
            .get(j + 1)
            .map_or(0.0, |&n| classes.pseudo_time(n));
        classes.pseudo_time(i) - next
    }

    /// The sum of every class's field `k`, each diffused to its own pseudo time, into `out`, in one
    /// pass.
    pub fn smooth_into(&mut self, classes: &ClassFields, k: usize, out: &mut [f64]) {
        classes.by_descending_bandwidth(&mut self.order);
        if self.order.is_empty() {
            out.fill(0.0);
        }
        for j in 0..self.order.len() {
            let i = self.order[j];
            let d = classes.field(i, k);
            if j == 0 {
                // A copy, not 0 + d: a single class is smoothed bit for bit as on its own.
                out.copy_from_slice(d);
            } else {
                for (o, x) in out.iter_mut().zip(d) {
                    *o += x;
                }
            }
            let dt = self.interval(classes, j, i);
            self.integration.advance(out, dt);
        }
    }

    /// The same sum, each class diffused on its own (the cost the one pass saves).
    pub fn smooth_each_into(&mut self, classes: &ClassFields, k: usize, out: &mut [f64]) {
        classes.by_descending_bandwidth(&mut self.order);
        if self.order.is_empty() {
            out.fill(0.0);
        }
        for j in 0..self.order.len() {
            let i = self.order[j];
            self.work.copy_from_slice(classes.field(i, k));
            self.integration
                .advance(&mut self.work, classes.pseudo_time(i));
            if j == 0 {
                out.copy_from_slice(&self.work);
            } else {
                for (o, w) in out.iter_mut().zip(&self.work) {
                    *o += w;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coarse::test_box as fv;

    #[test]
    fn bins_are_geometric_and_within_the_stated_spread() {
        for b in [0.003, 0.006, 0.0141, 0.042, 0.09] {
            let c = class_bandwidth(bin_of(b));
            assert!(
                (c / b - 1.0).abs() <= 2f64.powf(0.5 / 8.0) - 1.0 + 1e-12,
                "{b} -> {c}"
            );
        }
        assert_eq!(bin_of(0.006), bin_of(0.003) + 8);
        assert_eq!(class_bandwidth(PCM_BIN), 0.0);
    }

    /// Three sizes (2, 8 and 20 mm beads, b = 3 d, each class at its bin's centre) deposited in a
    /// row of 10 mm cells, plus a PCM deposit.
    fn three_classes(n: usize) -> (FvMesh, ClassFields) {
        let dx = 0.01;
        let mesh = fv([n, 1, 1], [n as f64 * dx, dx, dx]);
        let mut c = ClassFields::new(n, 2);
        for (k, d) in [0.002, 0.008, 0.020].iter().enumerate() {
            let bin = bin_of(3.0 * d);
            let i = c.index(bin, class_bandwidth(bin));
            c.field_mut(i, 0)[n / 2 + 40 * k] += 0.1 * (k + 1) as f64;
            c.field_mut(i, 1)[n / 2 - 40 * k] -= 0.2;
        }
        let p = c.index(PCM_BIN, 0.5);
        c.field_mut(p, 0)[3] = 0.05;
        (mesh, c)
    }

    #[test]
    fn one_pass_equals_each_class_alone_and_keeps_every_total() {
        // Each class has a variance 2 T of its own bandwidth, the one pass equals smoothing each
        // class separately to the sub-steps' partition of the pseudo time, the PCM deposit stays in
        // its cell, and the total is kept to round-off.
        let n = 401;
        let (mesh, classes) = three_classes(n);
        assert_eq!(classes.len(), 4);
        let mut s = ClassSmoother::new(&mesh);
        let mut one = vec![0.0; n];
        s.smooth_into(&classes, 0, &mut one);
        let mut each = vec![0.0; n];
        s.smooth_each_into(&classes, 0, &mut each);
        let max = one.iter().cloned().fold(0.0, f64::max);
        let diff = one
            .iter()
            .zip(&each)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // Measured 0.35 % of the peak.
        assert!(
            diff < 1e-2 * max,
            "one pass vs each class {diff} (max {max})"
        );
        let total: f64 = one.iter().sum();
        assert!((total / 0.65 - 1.0).abs() < 1e-13, "{total}");
        let total1: f64 = {
            let mut f = vec![0.0; n];
            s.smooth_into(&classes, 1, &mut f);
            f.iter().sum()
        };
        assert!((total1 / -0.6 - 1.0).abs() < 1e-13, "{total1}");
        // The PCM deposit (bandwidth 0 whatever was asked) is not diffused: cell 3 is far from the
        // other deposits' kernels.
        assert_eq!(classes.bandwidth(3), 0.0);
        assert!(
            (one[3] - 0.05).abs() < 1e-15 && one[2] < 1e-15,
            "{}",
            one[3]
        );
        // Each class alone: its second moment about its deposit is 2T of its bin's bandwidth.
        for (k, d) in [0.002, 0.008, 0.020].iter().enumerate() {
            let mut single = ClassFields::new(n, 1);
            let at = n / 2 + 40 * k;
            let bin = bin_of(3.0 * d);
            let i = single.index(bin, class_bandwidth(bin));
            single.field_mut(i, 0)[at] = 1.0;
            let mut f = vec![0.0; n];
            s.smooth_into(&single, 0, &mut f);
            let x0 = mesh.c[at].x;
            let m2: f64 = f
                .iter()
                .zip(&mesh.c)
                .map(|(p, c)| p * (c.x - x0).powi(2))
                .sum();
            let b = class_bandwidth(bin);
            assert!((m2 / (b * b / 2.0) - 1.0).abs() < 1e-9, "d {d}: {m2}");
        }
        // The one pass takes the largest class's sub-steps (plus at most one per class), the
        // separate passes the sum of all.
        let largest = s.substeps_for(classes.bandwidth(2));
        assert!(
            s.substeps(&classes) <= largest + 2,
            "{} vs {largest}",
            s.substeps(&classes)
        );
    }

    #[test]
    fn one_class_is_smoothed_as_by_the_diffusion_smoother_bit_for_bit() {
        let n = 61;
        let mesh = fv([n, 3, 1], [n as f64 * 0.01, 0.03, 0.01]);
        let mut c = ClassFields::new(mesh.n_cells, 1);
        let i = c.index(bin_of(0.042), 0.042);
        c.field_mut(i, 0)[100] = 1.44;
        c.field_mut(i, 0)[101] = 0.3;
        let mut want = c.field(i, 0).to_vec();
        crate::coarse::DiffusionSmoother::new_explicit(&mesh, 0.042)
            .unwrap()
            .smooth(&mut want)
            .unwrap();
        let mut got = vec![7.0; mesh.n_cells];
        ClassSmoother::new(&mesh).smooth_into(&c, 0, &mut got);
        assert!(
            got.iter()
                .zip(&want)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }

    #[test]
    fn clear_keeps_the_classes_and_empties_them() {
        let mesh = fv([4, 1, 1], [0.04, 0.01, 0.01]);
        let mut c = ClassFields::new(4, 1);
        let i = c.index(bin_of(0.03), 0.03);
        c.field_mut(i, 0)[1] = 1.0;
        c.clear_field(0);
        assert_eq!(c.len(), 1);
        assert_eq!(c.index(bin_of(0.03), 0.5), i);
        let mut out = vec![1.0; 4];
        ClassSmoother::new(&mesh).smooth_into(&c, 0, &mut out);
        assert!(out.iter().all(|&x| x == 0.0));
        let mut out = vec![1.0; 4];
        ClassSmoother::new(&mesh).smooth_into(&ClassFields::new(4, 1), 0, &mut out);
        assert!(out.iter().all(|&x| x == 0.0));
    }
}

//! The coarse graining of a run's cloud, of one size or many: each parcel's volume (theta) and its
//! momentum exchange with the carrier (UTrans, UCoeff) are smoothed to the pseudo time of its own
//! size, T(d) = b(d)^2/4 with b(d) = `bandWidthDiameters` d (or one fixed `diffusionBandWidth`).
//!
//! Parcels are sorted into size classes ([`super::ClassFields`], bandwidth bins 2^(1/8) apart);
//! each class's deposits are smoothed to the class's bandwidth, which is its parcels' own when they
//! are of one size (a monodisperse cloud is smoothed exactly as one [`super::DiffusionSmoother`]
//! would), else the root of their volume-weighted mean b^2 (the class's second moment is then
//! exact). With the explicit scheme every class is smoothed in one pass (semigroup, see
//! `classes.rs`), or each on its own (`classSmoothing eachClass`, for comparisons); with the
//! Chebyshev expansion (large kernels on fine cells, `chebyshev.rs`) every class is one term of one
//! Clenshaw recurrence, at the cost of the largest class; with the implicit scheme
//! (`diffusionSteps N`) each class is solved on its own (its matrix is rebuilt when the class's
//! bandwidth changes).
//! Particles whose kernel would be narrower than the smallest cell, b(d) < dx_min, stay PCM: their
//! class has bandwidth 0 and is added unsmoothed (unless `method diffusion` or a fixed bandwidth asks
//! for every particle to be smoothed).

use std::f64::consts::PI;

use nalgebra::Vector3;

use super::chebyshev::Chebyshev;
use super::classes::{ClassFields, ClassSmoother, PCM_BIN, bin_of};
use super::diffusion::{
    DiffusionSmoother, EXPLICIT_MAX_SUBSTEPS, SmoothingError, chebyshev_description,
};
use super::{ClassPass, CoarseGrainingSettings};
use crate::field::FvMesh;

/// The theta field of a class.
const THETA: usize = 0;
/// The UTrans components' fields.
const U_TRANS: [usize; 3] = [1, 2, 3];
/// The UCoeff field.
const U_COEFF: usize = 4;
/// Fields per class.
const N_FIELDS: usize = 5;

/// How a parcel's diameter sets its smoothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SizeRule {
    /// `bandWidthDiameters`: b = this times d, unless `fixed`.
    pub diameters: f64,
    /// `diffusionBandWidth` (m): one bandwidth for every size.
    pub fixed: Option<f64>,
    /// Particles with b(d) below this (m) stay PCM (0: every particle is smoothed).
    pub pcm_below: f64,
}

impl SizeRule {
    /// The bandwidth (m) of a particle of diameter `d` (m).
    pub fn bandwidth(&self, d: f64) -> f64 {
        self.fixed.unwrap_or(self.diameters * d)
    }

    /// The class bin of diameter `d` (m): [`PCM_BIN`] where b(d) < `pcm_below` (or b(d) is 0).
    pub fn bin(&self, d: f64) -> i32 {
        let b = self.bandwidth(d);
        if b < self.pcm_below || b.is_nan() || b <= 0.0 {
            PCM_BIN
        } else {
            bin_of(b)
        }
    }
}

/// How the classes are integrated.
#[derive(Clone, Debug)]
enum Engine {
    /// Forward-Euler sub-steps: every class in one pass, or each on its own.
    Explicit {
        smoother: Box<ClassSmoother>,
        pass: ClassPass,
    },
    /// The Chebyshev expansion of exp(-T A): every class in one Clenshaw pass, or each on its own.
    Chebyshev {
        integration: Box<Chebyshev>,
        pass: ClassPass,
        /// Per class index: the pseudo time (bits) its coefficients were made for, and them
        /// (remade only when the class's bandwidth changes, not for every field and step).
        coefficients: Vec<(u64, Vec<f64>)>,
    },
    /// `steps` backward-Euler steps per class, each class with its own matrix.
    Implicit {
        steps: usize,
        mesh: Box<FvMesh>,
        /// Per class index: the smoother and the bandwidth it was built for.
        per_class: Vec<Option<DiffusionSmoother>>,
        work: Vec<f64>,
    },
}

/// The coarse graining of one cloud on one mesh (see the module's documentation).
#[derive(Clone, Debug)]
pub struct SizeSmoother {
    rule: SizeRule,
    classes: ClassFields,
    engine: Engine,
    smooth_sources: bool,
    /// The largest bandwidth the scene expects (m), which chose the scheme.
    b_max: f64,
    /// Per class, this theta's deposits: volume, volume b^2, smallest b, largest b.
    stats: Vec<[f64; 4]>,
    /// Each parcel's class, from [`SizeSmoother::classify`].
    class_of: Vec<u32>,
    /// The last diameter looked up (bits) and its class.
    last: Option<(u64, usize)>,
    /// The classes made since [`SizeSmoother::take_class_news`] was last called.
    new_classes: Vec<usize>,
    /// Whether this step's sources were routed into the classes.
    routed: bool,
    out: [Vec<f64>; 4],
}

impl SizeSmoother {
    /// The smoother of a cloud whose largest particle is `d_max` (m) on `mesh`, whose smallest cell
    /// is `dx_min` across (m): the scheme is chosen for the largest bandwidth as
    /// [`DiffusionSmoother::automatic`] chooses it. `every_size`: smooth every particle (`method
    /// diffusion`), else those with b(d) < dx_min stay PCM (with a fixed bandwidth every particle
    /// is smoothed).
    pub fn new(
        mesh: &FvMesh,
        settings: &CoarseGrainingSettings,
        d_max: f64,
        dx_min: f64,
        every_size: bool,
    ) -> Result<Self, SmoothingError> {
        let rule = SizeRule {
            diameters: settings.bandwidth_diameters,
            fixed: settings.bandwidth,
            pcm_below: if every_size || settings.bandwidth.is_some() {
                0.0
            } else {
                dx_min
            },
        };
        let b_max = rule.bandwidth(d_max);
        if !(b_max.is_finite() && b_max > 0.0) {
            return Err(SmoothingError::Setting(format!(
                "smoothing bandwidth {b_max} (largest particle {d_max} m): a length above 0 (m) is \
                 accepted"
            )));
        }
        let engine = match settings.steps {
            Some(n) => Self::implicit(mesh, n),
            None if DiffusionSmoother::explicit_substeps(mesh, b_max) <= EXPLICIT_MAX_SUBSTEPS => {
                Engine::Explicit {
                    smoother: Box::new(ClassSmoother::new(mesh)),
                    pass: settings.class_pass,
                }
            }
            None => Engine::Chebyshev {
                integration: Box::new(Chebyshev::new(mesh)),
                pass: settings.class_pass,
                coefficients: Vec::new(),
            },
        };
        Ok(SizeSmoother {
            rule,
            classes: ClassFields::new(mesh.n_cells, N_FIELDS),
            engine,
            smooth_sources: settings.smooth_sources,
            b_max,
            stats: Vec::new(),
            class_of: Vec::new(),
            last: None,
            new_classes: Vec::new(),
            routed: false,
            out: std::array::from_fn(|_| vec![0.0; mesh.n_cells]),
        })
    }

    fn implicit(mesh: &FvMesh, steps: usize) -> Engine {
        Engine::Implicit {
            steps,
            mesh: Box::new(mesh.clone()),
            per_class: Vec::new(),
            work: vec![0.0; mesh.n_cells],
        }
    }

    /// The size rule.
    pub fn rule(&self) -> &SizeRule {
        &self.rule
    }

    /// The largest bandwidth the scene expects (m).
    pub fn max_bandwidth(&self) -> f64 {
        self.b_max
    }

    /// What the smoother does for the largest bandwidth, for the log: "53 explicit pseudo-time
    /// sub-steps", "exp(-T A) by 285 Chebyshev terms ..." or "6 implicit pseudo-time steps".
    pub fn describe(&self) -> String {
        match &self.engine {
            Engine::Explicit { smoother, .. } => format!(
                "{} explicit pseudo-time sub-steps",
                smoother.substeps_for(self.b_max)
            ),
            Engine::Chebyshev { integration, .. } => {
                chebyshev_description(integration, self.b_max * self.b_max / 4.0)
            }
            Engine::Implicit { steps, .. } => format!("{steps} implicit pseudo-time steps"),
        }
    }

    /// Whether the momentum sources are smoothed (`smoothSources`).
    pub fn smooths_sources(&self) -> bool {
        self.smooth_sources
    }

    /// The number of size classes so far.
    pub fn n_classes(&self) -> usize {
        self.classes.len()
    }

    /// Class `i`'s bandwidth (m; 0 for the PCM class) and whether it is the PCM class.
    pub fn class(&self, i: usize) -> (f64, bool) {
        (self.classes.bandwidth(i), self.classes.bin(i) == PCM_BIN)
    }

    /// A log line for each class made since the last call.
    pub fn take_class_news(&mut self) -> Vec<String> {
        let new = std::mem::take(&mut self.new_classes);
        new.iter()
            .map(|&i| {
                let b = self.classes.bandwidth(i);
                if self.classes.bin(i) == PCM_BIN {
                    format!(
                        "Coarse graining: size class {}: particles with b(d) < {} (the smallest \
                         cell), not smoothed (PCM)",
                        i + 1,
                        mm(self.rule.pcm_below)
                    )
                } else {
                    format!(
                        "Coarse graining: size class {}: bandwidth {} (pseudo time b^2/4 = {:.4e} \
                         m^2), smoothed",
                        i + 1,
                        mm(b),
                        b * b / 4.0
                    )
                }
            })
            .collect()
    }

    /// The log lines of the setup: the scheme for the largest particle (`d_max`, m), the size
    /// rule, which sizes stay PCM, and a warning if the largest bandwidth is below the smallest
    /// cell (`dx_min`, m), with the kernel it gives on `mesh`.
    pub fn report(
        &self,
        mesh: &FvMesh,
        d_max: f64,
        dx_min: f64,
    ) -> Result<Vec<String>, SmoothingError> {
        let b = self.b_max;
        let mut lines = vec![format!(
            "Coarse graining: diffusion of theta{}, bandwidth {b} m ({:.3} d_max), {}",
            if self.smooth_sources {
                " and the momentum source"
            } else {
                ""
            },
            b / d_max,
            self.describe()
        )];
        let pass = match &self.engine {
            Engine::Explicit {
                pass: ClassPass::OnePass,
                ..
            } => "every class in one pass",
            Engine::Explicit {
                pass: ClassPass::EachClass,
                ..
            } => "each class on its own (classSmoothing eachClass)",
            Engine::Chebyshev {
                pass: ClassPass::OnePass,
                ..
            } => "every class in one Chebyshev pass",
            Engine::Chebyshev {
                pass: ClassPass::EachClass,
                ..
            } => "each class on its own (classSmoothing eachClass)",
            Engine::Implicit { .. } => "each class solved on its own",
        };
        lines.push(match self.rule.fixed {
            Some(f) => format!(
                "Coarse graining: one bandwidth {f} m for every particle size (diffusionBandWidth)"
            ),
            None if self.rule.pcm_below > 0.0 => format!(
                "Coarse graining: per size class, b(d) = {} d ({pass}); particles below d = {} \
                 (b(d) under the smallest cell, {}) stay PCM",
                self.rule.diameters,
                mm(self.rule.pcm_below / self.rule.diameters),
                mm(dx_min)
            ),
            None => format!(
                "Coarse graining: per size class, b(d) = {} d ({pass}); every size smoothed \
                 (method diffusion)",
                self.rule.diameters
            ),
        });
        if b < dx_min {
            let own = own_cell_fraction(mesh, b)?;
            let gauss = libm::erf(dx_min / (2.0 * b)).powi(3);
            lines.push(format!(
                "Warning: coarseGraining: bandwidth {} is below the smallest cell ({}): \
                 the kernel cannot be narrower than a cell; on this mesh it keeps {own:.4} of a \
                 particle's volume in the particle's cell (a Gaussian of width b would keep \
                 {gauss:.4}, PCM keeps 1); a bandwidth of at least the cell size spreads it",
                mm(b),
                mm(dx_min)
            ));
        }
        Ok(lines)
    }

    /// The class of a particle of diameter `d` (m), made on first use.
    fn class_of_diameter(&mut self, d: f64) -> usize {
        if let Some((bits, i)) = self.last
            && bits == d.to_bits()
        {
            return i;
        }
        let n = self.classes.len();
        let i = self.classes.index(self.rule.bin(d), self.rule.bandwidth(d));
        if i == n {
            self.stats.push([0.0, 0.0, f64::INFINITY, 0.0]);
            self.new_classes.push(i);
        }
        self.last = Some((d.to_bits(), i));
        i
    }

    /// Each parcel's class from the parcels' diameters `d` (m), for [`SizeSmoother::add_source`];
    /// starts a step's source deposits (all zero).
    pub fn classify(&mut self, d: &[f64]) -> &[u32] {
        self.class_of.clear();
        for &di in d {
            let i = self.class_of_diameter(di);
            self.class_of.push(i as u32);
        }
        for k in U_TRANS.into_iter().chain([U_COEFF]) {
            self.classes.clear_field(k);
        }
        self.routed = true;
        &self.class_of
    }

    /// Adds a parcel's exchange in `cell` to its class `class` (from [`SizeSmoother::classify`]).
    #[inline]
    pub fn add_source(&mut self, class: u32, cell: usize, u_trans: Vector3<f64>, u_coeff: f64) {
        let i = class as usize;
        for (d, &k) in U_TRANS.iter().enumerate() {
            self.classes.field_mut(i, k)[cell] += u_trans[d];
        }
        self.classes.field_mut(i, U_COEFF)[cell] += u_coeff;
    }

    /// Adds the exchange of parcel `parcel` (its index in the last [`SizeSmoother::classify`]) in
    /// `cell` to its class.
    #[inline]
    pub fn add_parcel_source(
        &mut self,
        parcel: usize,
        cell: usize,
        u_trans: Vector3<f64>,
        u_coeff: f64,
    ) {
        let class = self.class_of[parcel];
        self.add_source(class, cell, u_trans, u_coeff);
    }

    /// Scales the routed sources by the relaxation coefficient `relax` (as `Sources::scale`).
    pub fn scale_sources(&mut self, relax: f64) {
        for i in 0..self.classes.len() {
            for k in U_TRANS.into_iter().chain([U_COEFF]) {
                for x in self.classes.field_mut(i, k) {
                    *x *= relax;
                }
            }
        }
    }

    /// The smoothed particle volume fraction into `out` (per cell) of the parcels `parcels` (cell,
    /// diameter (m), particles per parcel) in the order given, the cells' volumes `volumes` (m^3):
    /// each class's PCM theta (summed as `cloud::state::cell_theta` sums it) smoothed to its own
    /// bandwidth. Sets each class's bandwidth from these parcels.
    pub fn theta(
        &mut self,
        parcels: impl IntoIterator<Item = (usize, f64, f64)>,
        volumes: &[f64],
        out: &mut [f64],
    ) -> Result<(), SmoothingError> {
        if volumes.len() != out.len() || out.len() != self.out[0].len() {
            return Err(SmoothingError::Size {
                got: out.len(),
                cells: self.out[0].len(),
            });
        }
        self.classes.clear_field(THETA);
        for s in &mut self.stats {
            *s = [0.0, 0.0, f64::INFINITY, 0.0];
        }
        for (cell, d, n) in parcels {
            let i = self.class_of_diameter(d);
            let v = n * (PI / 6.0 * (d * d * d));
            self.classes.field_mut(i, THETA)[cell] += v;
            let b = self.rule.bandwidth(d);
            let s = &mut self.stats[i];
            s[0] += v;
            s[1] += v * b * b;
            s[2] = s[2].min(b);
            s[3] = s[3].max(b);
        }
        for i in 0..self.classes.len() {
            for (t, v) in self.classes.field_mut(i, THETA).iter_mut().zip(volumes) {
                *t /= v;
            }
            let [w, wb2, lo, hi] = self.stats[i];
            if lo == hi {
                self.classes.set_bandwidth(i, lo);
            } else if lo < hi && w > 0.0 {
                self.classes.set_bandwidth(i, (wb2 / w).sqrt());
            }
        }
        self.smooth(THETA, out)
    }

    /// Smooths the sources: `u_trans` (kg m/s) and `u_coeff` (kg) per cell are replaced by the sum of
    /// each class's routed sources, per unit volume, smoothed to the class's bandwidth (times the
    /// cell volume `volumes`). Sources that were not routed this step (the serial move of
    /// `cellValueSourceCorrection`) are smoothed as one class of the largest bandwidth seen.
    pub fn smooth_sources(
        &mut self,
        volumes: &[f64],
        u_trans: &mut [Vector3<f64>],
        u_coeff: &mut [f64],
    ) -> Result<(), SmoothingError> {
        if !self.routed {
            self.route_totals(u_trans, u_coeff);
        }
        self.routed = false;
        for i in 0..self.classes.len() {
            for k in U_TRANS.into_iter().chain([U_COEFF]) {
                for (x, v) in self.classes.field_mut(i, k).iter_mut().zip(volumes) {
                    *x /= v;
                }
            }
        }
        let mut out = std::mem::take(&mut self.out);
        for (j, &k) in U_TRANS.iter().enumerate() {
            self.smooth(k, &mut out[j])?;
        }
        self.smooth(U_COEFF, &mut out[3])?;
        for (c, u) in u_trans.iter_mut().enumerate() {
            *u = Vector3::new(out[0][c], out[1][c], out[2][c]);
            *u *= volumes[c];
        }
        for ((x, o), v) in u_coeff.iter_mut().zip(&out[3]).zip(volumes) {
            *x = *o;
            *x *= v;
        }
        self.out = out;
        Ok(())
    }

    /// Puts the cell totals into the class of the largest bandwidth (made if there is none).
    fn route_totals(&mut self, u_trans: &[Vector3<f64>], u_coeff: &[f64]) {
        for k in U_TRANS.into_iter().chain([U_COEFF]) {
            self.classes.clear_field(k);
        }
        let mut order = Vec::new();
        self.classes.by_descending_bandwidth(&mut order);
        let i = match order.first() {
            Some(&i) => i,
            None => self.classes.index(bin_of(self.b_max), self.b_max),
        };
        self.stats
            .resize(self.classes.len(), [0.0, 0.0, f64::INFINITY, 0.0]);
        for (c, (u, x)) in u_trans.iter().zip(u_coeff).enumerate() {
            self.add_source(i as u32, c, *u, *x);
        }
    }

    /// Field `k` of every class, each smoothed to its bandwidth, summed into `out`.
    fn smooth(&mut self, k: usize, out: &mut [f64]) -> Result<(), SmoothingError> {
        let classes = &self.classes;
        match &mut self.engine {
            Engine::Explicit { smoother, pass } => match pass {
                ClassPass::OnePass => smoother.smooth_into(classes, k, out),
                ClassPass::EachClass => smoother.smooth_each_into(classes, k, out),
            },
            Engine::Chebyshev {
                integration,
                pass,
                coefficients,
            } => {
                coefficients.resize_with(classes.len(), || (f64::NAN.to_bits(), Vec::new()));
                for (i, (bits, c)) in coefficients.iter_mut().enumerate() {
                    let t = classes.pseudo_time(i);
                    if *bits != t.to_bits() {
                        *c = integration.coefficients(t);
                        *bits = t.to_bits();
                    }
                }
                let terms: Vec<(&[f64], &[f64])> = coefficients
                    .iter()
                    .enumerate()
                    .map(|(i, (_, c))| (c.as_slice(), classes.field(i, k)))
                    .collect();
                match pass {
                    ClassPass::OnePass => integration.clenshaw(&terms, out),
                    ClassPass::EachClass => {
                        let mut one = vec![0.0; out.len()];
                        out.fill(0.0);
                        for t in &terms {
                            integration.clenshaw(std::slice::from_ref(t), &mut one);
                            for (o, x) in out.iter_mut().zip(&one) {
                                *o += x;
                            }
                        }
                    }
                }
            }
            Engine::Implicit {
                steps,
                mesh,
                per_class,
                work,
            } => {
                per_class.resize(classes.len(), None);
                out.fill(0.0);
                for (i, slot) in per_class.iter_mut().enumerate() {
                    work.copy_from_slice(classes.field(i, k));
                    let b = classes.bandwidth(i);
                    if b > 0.0 {
                        if slot
                            .as_ref()
                            .is_none_or(|s| s.bandwidth().to_bits() != b.to_bits())
                        {
                            *slot = Some(DiffusionSmoother::new(mesh, b, *steps)?);
                        }
                        if let Some(s) = slot.as_mut() {
                            s.smooth(work)?;
                        }
                    }
                    if i == 0 {
                        out.copy_from_slice(work);
                    } else {
                        for (o, w) in out.iter_mut().zip(work.iter()) {
                            *o += w;
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// A length (m) in millimetres for the log, to 3 decimals.
fn mm(x: f64) -> String {
    format!("{:.3} mm", x * 1e3)
}

/// The fraction of a unit deposit in the smallest cell of `mesh` that stays in that cell after
/// smoothing with bandwidth `b` (m) by the explicit scheme: the effective kernel's peak, for the
/// warning about a bandwidth below the cell size (PCM keeps 1).
pub fn own_cell_fraction(mesh: &FvMesh, b: f64) -> Result<f64, SmoothingError> {
    let cell = (0..mesh.n_cells)
        .min_by(|&a, &c| mesh.v[a].total_cmp(&mesh.v[c]))
        .unwrap_or(0);
    let mut phi = vec![0.0; mesh.n_cells];
    if phi.is_empty() {
        return Ok(1.0);
    }
    phi[cell] = 1.0;
    DiffusionSmoother::new_explicit(mesh, b)?.smooth(&mut phi)?;
    Ok(phi[cell])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coarse::test_box as fv;

    fn settings(fixed: Option<f64>) -> CoarseGrainingSettings {
        CoarseGrainingSettings {
            bandwidth: fixed,
            ..Default::default()
        }
    }

    /// A 2/8/20 mm mix in a 10 mm box: parcels (cell, d, n).
    fn mix(mesh: &FvMesh) -> Vec<(usize, f64, f64)> {
        let mut p = Vec::new();
        for k in 0..60 {
            let d = [0.002, 0.008, 0.020][k % 3];
            p.push(((k * 7919) % mesh.n_cells, d, 1.0 + (k % 4) as f64));
        }
        p
    }

    #[test]
    fn a_mix_keeps_its_volume_and_momentum_to_round_off() {
        let mesh = fv([12, 10, 14], [0.12, 0.10, 0.14]);
        let mut s = SizeSmoother::new(&mesh, &settings(None), 0.020, 0.01, false).unwrap();
        let p = mix(&mesh);
        let mut theta = vec![0.0; mesh.n_cells];
        s.theta(p.iter().copied(), &mesh.v, &mut theta).unwrap();
        // 2 mm (b 6 mm < 10 mm cells) stays PCM; 8 and 20 mm are smoothed.
        assert_eq!(s.n_classes(), 3);
        let pcm: Vec<bool> = (0..3).map(|i| s.class(i).1).collect();
        assert_eq!(pcm, [true, false, false]);
        assert_eq!(s.class(2).0, 0.060);
        let want: f64 = p.iter().map(|&(_, d, n)| n * PI / 6.0 * d * d * d).sum();
        let got: f64 = theta.iter().zip(&mesh.v).map(|(t, v)| t * v).sum();
        assert!((got / want - 1.0).abs() < 1e-13, "{got} vs {want}");
        // Bounded: a 20 mm bead alone in a 10 mm cell is 4.19 PCM.
        assert!(theta.iter().all(|&t| (0.0..1.0).contains(&t)));
        let d: Vec<f64> = p.iter().map(|x| x.1).collect();
        let class_of = s.classify(&d).to_vec();
        let mut u_total = Vector3::zeros();
        let mut c_total = 0.0;
        for (j, &(cell, _, n)) in p.iter().enumerate() {
            let u = Vector3::new(0.1 * n, -0.3, 1e-3 * j as f64);
            s.add_source(class_of[j], cell, u, 2.0 * n);
            u_total += u;
            c_total += 2.0 * n;
        }
        let mut u = vec![Vector3::zeros(); mesh.n_cells];
        let mut c = vec![0.0; mesh.n_cells];
        s.smooth_sources(&mesh.v, &mut u, &mut c).unwrap();
        let su = u.iter().fold(Vector3::zeros(), |a, b| a + b);
        let sc: f64 = c.iter().sum();
        assert!(
            (su - u_total).norm() < 1e-13 * u_total.norm(),
            "{su} vs {u_total}"
        );
        assert!((sc / c_total - 1.0).abs() < 1e-13);
    }

    #[test]
    fn one_size_is_smoothed_as_by_the_diffusion_smoother() {
        let mesh = fv([10, 10, 12], [0.1, 0.1, 0.12]);
        let mut s = SizeSmoother::new(&mesh, &settings(None), 0.014, 0.01, false).unwrap();
        assert_eq!(s.describe(), "53 explicit pseudo-time sub-steps");
        let parcels = [(555, 0.014, 1.0), (556, 0.014, 1.0)];
        let mut got = vec![0.0; mesh.n_cells];
        s.theta(parcels, &mesh.v, &mut got).unwrap();
        let mut want = vec![0.0; mesh.n_cells];
        for &(c, d, n) in &parcels {
            want[c] += n * (PI / 6.0 * (d * d * d));
        }
        for (t, v) in want.iter_mut().zip(&mesh.v) {
            *t /= v;
        }
        let mut ds = DiffusionSmoother::automatic(&mesh, 3.0 * 0.014, None).unwrap();
        ds.smooth(&mut want).unwrap();
        assert!(
            got.iter()
                .zip(&want)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }

    #[test]
    fn one_pass_costs_the_largest_class_and_equals_each_class() {
        let mesh = fv([20, 20, 20], [0.2; 3]);
        let p: Vec<(usize, f64, f64)> = [0.008, 0.014, 0.020]
            .iter()
            .enumerate()
            .map(|(k, &d)| (4210 + 3 * k, d, 1.0))
            .collect();
        let mut one = vec![0.0; mesh.n_cells];
        let mut each = vec![0.0; mesh.n_cells];
        for (pass, out) in [
            (ClassPass::OnePass, &mut one),
            (ClassPass::EachClass, &mut each),
        ] {
            let st = CoarseGrainingSettings {
                class_pass: pass,
                ..settings(None)
            };
            let mut s = SizeSmoother::new(&mesh, &st, 0.020, 0.01, false).unwrap();
            s.theta(p.iter().copied(), &mesh.v, out).unwrap();
        }
        let max = one.iter().cloned().fold(0.0, f64::max);
        let diff = one
            .iter()
            .zip(&each)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(diff < 1e-2 * max, "{diff} of {max}");
        let (a, b): (f64, f64) = (one.iter().sum(), each.iter().sum());
        assert!((a / b - 1.0).abs() < 1e-13);
    }

    #[test]
    fn large_kernels_on_fine_cells_take_the_chebyshev_pass() {
        // 4 mm cells, beads up to 20 mm (b = 60 mm: 3 (b/dx)^2 = 675 explicit sub-steps, over
        // EXPLICIT_MAX_SUBSTEPS): one Clenshaw pass equals each class alone to round-off, keeps the
        // total, and equals the explicit sub-steps' result to their first-order error.
        let mesh = fv([24, 24, 24], [0.096; 3]);
        let p: Vec<(usize, f64, f64)> = [0.004, 0.010, 0.020]
            .iter()
            .enumerate()
            .map(|(k, &d)| (24 * 24 * 12 + 24 * 12 + 6 + 5 * k, d, 1.0))
            .collect();
        let mut out = Vec::new();
        for pass in [ClassPass::OnePass, ClassPass::EachClass] {
            let st = CoarseGrainingSettings {
                class_pass: pass,
                ..settings(None)
            };
            let mut s = SizeSmoother::new(&mesh, &st, 0.020, 0.004, false).unwrap();
            assert!(s.describe().contains("Chebyshev terms"), "{}", s.describe());
            let mut theta = vec![0.0; mesh.n_cells];
            s.theta(p.iter().copied(), &mesh.v, &mut theta).unwrap();
            out.push(theta);
        }
        let max = out[0].iter().cloned().fold(0.0, f64::max);
        let diff = out[0]
            .iter()
            .zip(&out[1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(diff < 1e-13 * max, "{diff} of {max}");
        let want: f64 = p.iter().map(|&(_, d, n)| n * PI / 6.0 * d * d * d).sum();
        let got: f64 = out[0].iter().zip(&mesh.v).map(|(t, v)| t * v).sum();
        assert!((got / want - 1.0).abs() < 1e-13, "{got} vs {want}");
        let mut explicit = vec![0.0; mesh.n_cells];
        let mut cs = ClassSmoother::new(&mesh);
        let mut classes = ClassFields::new(mesh.n_cells, 1);
        for &(c, d, n) in &p {
            let bin = bin_of(3.0 * d);
            let i = classes.index(bin, 3.0 * d);
            classes.field_mut(i, 0)[c] += n * PI / 6.0 * d * d * d / mesh.v[c];
        }
        cs.smooth_into(&classes, 0, &mut explicit);
        let diff = out[0]
            .iter()
            .zip(&explicit)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // Measured 2.9 % of the peak: the explicit pass's first-order error where it is largest,
        // at the 4 mm class's peak (b = 12 mm, 27 sub-steps; chebyshev.rs's tests show the
        // sub-steps converging to the expansion).
        assert!(diff < 0.05 * max, "Chebyshev vs explicit {diff} of {max}");
    }

    #[test]
    fn implicit_classes_keep_the_total() {
        let mesh = fv([8, 8, 8], [0.08; 3]);
        let st = CoarseGrainingSettings {
            steps: Some(6),
            ..settings(None)
        };
        let mut s = SizeSmoother::new(&mesh, &st, 0.020, 0.01, false).unwrap();
        assert_eq!(s.describe(), "6 implicit pseudo-time steps");
        let p = mix(&mesh);
        let mut theta = vec![0.0; mesh.n_cells];
        s.theta(p.iter().copied(), &mesh.v, &mut theta).unwrap();
        let want: f64 = p.iter().map(|&(_, d, n)| n * PI / 6.0 * d * d * d).sum();
        let got: f64 = theta.iter().zip(&mesh.v).map(|(t, v)| t * v).sum();
        assert!((got / want - 1.0).abs() < 1e-10, "{got} vs {want}");
    }

    #[test]
    fn a_fixed_bandwidth_smooths_every_size_and_a_class_takes_its_parcels_bandwidth() {
        let rule = SizeRule {
            diameters: 3.0,
            fixed: Some(0.005),
            pcm_below: 0.0,
        };
        assert_ne!(rule.bin(0.001), PCM_BIN);
        let rule = SizeRule {
            fixed: None,
            pcm_below: 0.01,
            ..rule
        };
        assert_eq!(rule.bin(0.003), PCM_BIN);
        assert_eq!(rule.bin(0.0034), bin_of(3.0 * 0.0034));
        // Two sizes in one bin: the class's bandwidth is the root of the volume-weighted mean b^2.
        let mesh = fv([6, 6, 6], [0.06; 3]);
        let mut s = SizeSmoother::new(&mesh, &settings(None), 0.014, 0.01, false).unwrap();
        let mut theta = vec![0.0; mesh.n_cells];
        s.theta([(10, 0.014, 1.0), (20, 0.0139, 1.0)], &mesh.v, &mut theta)
            .unwrap();
        assert_eq!(s.n_classes(), 1);
        let (v1, v2) = (0.014f64.powi(3), 0.0139f64.powi(3));
        let want = ((v1 * 0.042f64.powi(2) + v2 * 0.0417f64.powi(2)) / (v1 + v2)).sqrt();
        assert!((s.class(0).0 / want - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_effective_kernel_of_a_narrow_bandwidth_keeps_most_in_the_cell() {
        let mesh = fv([9, 9, 9], [0.09; 3]);
        let f = own_cell_fraction(&mesh, 0.003).unwrap();
        // b = 0.3 dx: one sub-step of dtau = T = b^2/4 takes 6 T / dx^2 = 0.135 out of the cell.
        assert!(
            (f - (1.0 - 6.0 * 0.003f64.powi(2) / 4.0 / 1e-4)).abs() < 1e-12,
            "{f}"
        );
        assert!(own_cell_fraction(&mesh, 0.03).unwrap() < 0.05);
    }
}

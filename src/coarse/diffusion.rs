//! The diffusion smoother: d(phi)/d(tau) = laplacian(phi) integrated to tau = T = b^2/4 with zero
//! flux through every non-coupled boundary and cyclic patches coupled, in one of two ways:
//!
//! * implicit: N backward-Euler steps (Sun & Xiao's and SediFoam's scheme, `diffusionSteps N`), each one
//!   PCG (DIC) solve to a normalised residual of 1e-13; few steps give a kernel more peaked than the
//!   Gaussian (reference/coarse-graining.md's table);
//! * Chebyshev: exp(-T A) itself by its Chebyshev expansion ([`super::chebyshev`]), about 6 sqrt(M)
//!   operator applications for the M explicit sub-steps it replaces; taken when M exceeds
//!   [`EXPLICIT_MAX_SUBSTEPS`];
//! * explicit: M forward-Euler sub-steps, each one face loop, with dtau small enough that every cell
//!   keeps at least half of its own value (dtau <= V / (2 sum k)): a convex combination of neighbours,
//!   so bounded and without odd-even oscillation. Many small steps approach the continuous Gaussian (the
//!   paper's analytic kernel) and conserve sum(phi V) to round-off. Chosen when `diffusionSteps` is not
//!   given and M <= [`EXPLICIT_MAX_SUBSTEPS`]: on a uniform mesh M = 3 b^2 / dx^2, about 50 for
//!   b = 4.2 dx, some 20 times cheaper than 6 implicit solves.
//!
//! Both use the orthogonal part of the Gauss linear Laplacian (OpenFOAM's `uncorrected` form,
//! coefficient k = |Sf| / max(n.d, 0.05|d|) per face): its off-diagonals are all negative, so the smoothed
//! field stays non-negative and within the extremes it started from on any mesh. On a non-orthogonal
//! mesh the kernel is therefore not exactly the heat kernel; positivity matters more here than the last
//! per cent of kernel shape. Everything that depends only on the mesh, b and the scheme is built once.
//! On a uniform grid, away from walls, both give a kernel of variance 2T per direction exactly.

use nalgebra::Vector3;

use super::chebyshev::Chebyshev;
use super::explicit::{Explicit, coefficients, dtau_max};
use crate::field::FvMesh;
use crate::linalg::{
    Interface, LduMatrix, LinalgError, Preconditioner, SolverControls, SolverKind, solve,
};

/// Why smoothing could not be set up or run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SmoothingError {
    /// A setting is out of range (the message says which and what is accepted).
    #[error("{0}")]
    Setting(String),
    /// A field does not have one value per cell.
    #[error("smoothing: the field has {got} values, the mesh {cells} cells")]
    Size {
        /// Values given.
        got: usize,
        /// Cells of the mesh.
        cells: usize,
    },
    /// The linear solver failed (it should not on this SPD matrix).
    #[error("smoothing: {0}")]
    Solve(#[from] LinalgError),
}

/// Normalised residual each implicit pseudo-time step is solved to.
const TOLERANCE: f64 = 1e-13;

/// The most explicit sub-steps [`DiffusionSmoother::automatic`] accepts before it takes the
/// Chebyshev expansion of exp(-T A) ([`super::chebyshev`]): 3 (b/dx)^2 on a uniform mesh, so b up to
/// about 13 cells. One sub-step costs one face loop, the expansion about 6 sqrt(M) of them for the
/// M sub-steps it replaces (134 at 500), and the sub-steps' kernel approaches the expansion's at
/// first order in their size (2.8 % of the peak at 49 sub-steps, 0.38 % at 507 in a test): the
/// switch does not move the answer. Below it the explicit scheme keeps its local sub-steps (a few
/// particles in a large mesh visit only the cells their kernels reach).
pub const EXPLICIT_MAX_SUBSTEPS: usize = 500;

/// The kernel peak's excess over the Gaussian's that [`DiffusionSmoother::automatic`] accepts when it
/// takes the implicit scheme.
pub const IMPLICIT_PEAK_TOLERANCE: f64 = 0.05;

/// The ratio of the peak of N backward-Euler steps' continuum kernel to the Gaussian's, in `dims`
/// dimensions: the kernel's Fourier symbol is (1 + k^2 T/N)^-N against exp(-k^2 T), and integrating
/// both over k-space gives N^(d/2) Gamma(N - d/2) / Gamma(N) (in 3-D 1.42 for N = 6, 1.05 for N = 40;
/// it tends to 1 as 1 + d(d+2)/(8N)). Defined for N > d/2.
pub fn implicit_peak_ratio(steps: usize, dims: usize) -> f64 {
    let (n, h) = (steps as f64, dims as f64 / 2.0);
    (h * n.ln() + libm::lgamma(n - h) - libm::lgamma(n)).exp()
}

/// The fewest backward-Euler steps whose 3-D kernel peak is within `tolerance` (e.g. 0.05) of the
/// Gaussian's.
pub fn implicit_steps_for_peak(tolerance: f64) -> usize {
    (2..10_000)
        .find(|&n| implicit_peak_ratio(n, 3) <= 1.0 + tolerance)
        .unwrap_or(10_000)
}

/// The implicit scheme's matrix and scratch.
#[derive(Clone, Debug)]
struct Implicit {
    steps: usize,
    /// V / dtau per cell (m).
    v_over_dtau: Vec<f64>,
    matrix: LduMatrix,
    interfaces: Vec<Interface>,
    addr: crate::linalg::LduAddressing,
    controls: SolverControls,
    rhs: Vec<f64>,
}

/// How the pseudo time is integrated.
#[derive(Clone, Debug)]
enum Scheme {
    /// N backward-Euler steps.
    Implicit(Box<Implicit>),
    /// M forward-Euler sub-steps (M fixed by the mesh and b).
    Explicit {
        substeps: usize,
        integration: Box<Explicit>,
    },
    /// The Chebyshev expansion of exp(-T A).
    Chebyshev(Box<Chebyshev>),
}

/// Diffusion smoothing of cell fields on one mesh.
#[derive(Clone, Debug)]
pub struct DiffusionSmoother {
    /// The kernel bandwidth b (m).
    bandwidth: f64,
    n_cells: usize,
    scheme: Scheme,
}

fn check_bandwidth(bandwidth: f64) -> Result<(), SmoothingError> {
    if bandwidth.is_finite() && bandwidth > 0.0 {
        Ok(())
    } else {
        Err(SmoothingError::Setting(format!(
            "smoothing bandwidth {bandwidth}: a length above 0 (m) is accepted"
        )))
    }
}

impl DiffusionSmoother {
    /// The implicit smoother of bandwidth `bandwidth` (m, > 0) in `steps` (>= 1) backward-Euler
    /// pseudo-time steps on `mesh`.
    pub fn new(mesh: &FvMesh, bandwidth: f64, steps: usize) -> Result<Self, SmoothingError> {
        check_bandwidth(bandwidth)?;
        if steps == 0 {
            return Err(SmoothingError::Setting(
                "smoothing steps 0: 1 or more pseudo-time steps are accepted".into(),
            ));
        }
        let dtau = bandwidth * bandwidth / 4.0 / steps as f64;
        let v_over_dtau: Vec<f64> = mesh.v.iter().map(|v| v / dtau).collect();
        let (k, coupled) = coefficients(mesh);
        let mut diag = v_over_dtau.clone();
        for (f, &kf) in k.iter().enumerate() {
            diag[mesh.owner[f] as usize] += kf;
            diag[mesh.neighbour[f] as usize] += kf;
        }
        let upper = k.iter().map(|kf| -kf).collect();
        let mut interfaces = Vec::new();
        for p in &mesh.patches {
            let Some(c) = &p.coupling else { continue };
            let coeffs: Vec<f64> = mesh
                .patch_mag_sf(p)
                .iter()
                .zip(&c.non_orth_delta_coeffs)
                .map(|(a, d)| a * d)
                .collect();
            interfaces.push(Interface {
                face_cells: p.face_cells.clone(),
                nbr_cells: c.nbr_cells.clone(),
                coeffs,
            });
        }
        for &(cell, _, kf) in &coupled {
            diag[cell as usize] += kf;
        }
        let controls = SolverControls::new(SolverKind::Pcg {
            precond: Preconditioner::Dic,
        })
        .with_tolerance(TOLERANCE, 0.0);
        Ok(DiffusionSmoother {
            bandwidth,
            n_cells: mesh.n_cells,
            scheme: Scheme::Implicit(Box::new(Implicit {
                steps,
                rhs: vec![0.0; mesh.n_cells],
                v_over_dtau,
                matrix: LduMatrix {
                    diag,
                    upper,
                    lower: None,
                },
                interfaces,
                addr: mesh.addr.clone(),
                controls,
            })),
        })
    }

    /// The explicit smoother of bandwidth `bandwidth` (m, > 0) on `mesh`: the fewest equal forward-Euler
    /// sub-steps with dtau <= V / (2 sum k) in every cell.
    pub fn new_explicit(mesh: &FvMesh, bandwidth: f64) -> Result<Self, SmoothingError> {
        check_bandwidth(bandwidth)?;
        let integration = Explicit::new(mesh);
        Ok(DiffusionSmoother {
            bandwidth,
            n_cells: mesh.n_cells,
            scheme: Scheme::Explicit {
                substeps: integration.substeps(bandwidth * bandwidth / 4.0),
                integration: Box::new(integration),
            },
        })
    }

    /// The explicit sub-steps bandwidth `bandwidth` (m) needs on `mesh`.
    pub fn explicit_substeps(mesh: &FvMesh, bandwidth: f64) -> usize {
        let (k, coupled) = coefficients(mesh);
        let dtau_max = dtau_max(mesh, &k, &coupled);
        let t = bandwidth * bandwidth / 4.0;
        if dtau_max.is_finite() {
            ((t / dtau_max).ceil() as usize).max(1)
        } else {
            1
        }
    }

    /// The smoother of bandwidth `bandwidth` (m, > 0) on `mesh` by the Chebyshev expansion of
    /// exp(-T A).
    pub fn new_chebyshev(mesh: &FvMesh, bandwidth: f64) -> Result<Self, SmoothingError> {
        check_bandwidth(bandwidth)?;
        Ok(DiffusionSmoother {
            bandwidth,
            n_cells: mesh.n_cells,
            scheme: Scheme::Chebyshev(Box::new(Chebyshev::new(mesh))),
        })
    }

    /// `steps` implicit steps if given; otherwise explicit if it needs at most
    /// [`EXPLICIT_MAX_SUBSTEPS`] sub-steps, else the Chebyshev expansion.
    pub fn automatic(
        mesh: &FvMesh,
        bandwidth: f64,
        steps: Option<usize>,
    ) -> Result<Self, SmoothingError> {
        check_bandwidth(bandwidth)?;
        match steps {
            Some(n) => Self::new(mesh, bandwidth, n),
            None if Self::explicit_substeps(mesh, bandwidth) <= EXPLICIT_MAX_SUBSTEPS => {
                Self::new_explicit(mesh, bandwidth)
            }
            None => Self::new_chebyshev(mesh, bandwidth),
        }
    }

    /// The same smoother with the explicit scheme's local sub-step switched off (every sub-step
    /// visits the whole mesh): for comparisons.
    pub fn whole_mesh_only(mut self) -> Self {
        if let Scheme::Explicit { integration, .. } = &mut self.scheme {
            integration.set_whole_mesh_only();
        }
        self
    }

    /// The kernel bandwidth b (m).
    pub fn bandwidth(&self) -> f64 {
        self.bandwidth
    }

    /// What the smoother does, for the log: "6 implicit steps" or "52 explicit sub-steps".
    pub fn describe(&self) -> String {
        match &self.scheme {
            Scheme::Implicit(i) => format!("{} implicit pseudo-time steps", i.steps),
            Scheme::Explicit { substeps, .. } => {
                format!("{substeps} explicit pseudo-time sub-steps")
            }
            Scheme::Chebyshev(c) => chebyshev_description(c, self.pseudo_time()),
        }
    }

    /// The pseudo time T = b^2/4 (m^2) the field is diffused to; the kernel's variance per direction
    /// is 2T.
    pub fn pseudo_time(&self) -> f64 {
        self.bandwidth * self.bandwidth / 4.0
    }

    /// Smooths a cell field in place (any quantity per unit volume, e.g. a volume fraction).
    pub fn smooth(&mut self, phi: &mut [f64]) -> Result<(), SmoothingError> {
        if phi.len() != self.n_cells {
            return Err(SmoothingError::Size {
                got: phi.len(),
                cells: self.n_cells,
            });
        }
        if phi.iter().all(|&x| x == 0.0) {
            return Ok(());
        }
        match &mut self.scheme {
            Scheme::Implicit(i) => {
                let i = &mut **i;
                for _ in 0..i.steps {
                    for ((r, &x), &k) in i.rhs.iter_mut().zip(phi.iter()).zip(&i.v_over_dtau) {
                        *r = k * x;
                    }
                    solve(
                        &i.matrix,
                        &i.addr,
                        &i.interfaces,
                        phi,
                        &i.rhs,
                        &i.controls,
                        "smooth",
                    )?;
                }
            }
            Scheme::Explicit { integration, .. } => {
                integration.advance(phi, self.bandwidth * self.bandwidth / 4.0);
            }
            Scheme::Chebyshev(c) => c.advance(phi, self.bandwidth * self.bandwidth / 4.0),
        }
        Ok(())
    }

    /// Smooths a vector cell field in place, component by component.
    pub fn smooth_vector(&mut self, u: &mut [Vector3<f64>]) -> Result<(), SmoothingError> {
        let mut comp = vec![0.0; u.len()];
        for d in 0..3 {
            for (c, v) in comp.iter_mut().zip(u.iter()) {
                *c = v[d];
            }
            self.smooth(&mut comp)?;
            for (v, c) in u.iter_mut().zip(&comp) {
                v[d] = *c;
            }
        }
        Ok(())
    }

    /// Smooths `values` as a weighted average: (w values) and w are smoothed and divided, so that the
    /// smoothed sum of w values is conserved (e.g. the particle velocity weighted by alpha_d). Where
    /// the smoothed weight is 0 the value is left as it was. `weights` is left unchanged.
    pub fn smooth_weighted(
        &mut self,
        values: &mut [f64],
        weights: &[f64],
    ) -> Result<(), SmoothingError> {
        if weights.len() != values.len() {
            return Err(SmoothingError::Size {
                got: weights.len(),
                cells: values.len(),
            });
        }
        let mut wv: Vec<f64> = values.iter().zip(weights).map(|(v, w)| v * w).collect();
        let mut w = weights.to_vec();
        self.smooth(&mut wv)?;
        self.smooth(&mut w)?;
        for ((v, &a), &b) in values.iter_mut().zip(&wv).zip(&w) {
            if b > 0.0 {
                *v = a / b;
            }
        }
        Ok(())
    }
}

/// The log's description of the Chebyshev expansion over pseudo time `t` (m^2).
pub(super) fn chebyshev_description(c: &Chebyshev, t: f64) -> String {
    format!(
        "exp(-T A) by {} Chebyshev terms (for {} explicit sub-steps)",
        c.applications(t),
        (t * c.lambda()).ceil()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coarse::test_box as fv;

    /// A unit deposit in the middle of a 1-D row of 201 cells of size `dx`, smoothed by the smoother
    /// `make` builds: its total and its second moment in x about the deposit, divided by the total.
    fn row_deposit_moments(
        dx: f64,
        make: &dyn Fn(&FvMesh) -> Result<DiffusionSmoother, SmoothingError>,
    ) -> (f64, f64) {
        let n = 201;
        let mesh = fv([n, 1, 1], [n as f64 * dx, dx, dx]);
        let mut phi = vec![0.0; n];
        phi[n / 2] = 1.0;
        make(&mesh).unwrap().smooth(&mut phi).unwrap();
        moments_x(&mesh, &phi, n / 2)
    }

    /// Total of `phi` and its second moment in x about cell `centre`, divided by the total.
    fn moments_x(mesh: &FvMesh, phi: &[f64], centre: usize) -> (f64, f64) {
        let x0 = mesh.c[centre].x;
        let m0: f64 = phi.iter().sum();
        let m2: f64 = phi
            .iter()
            .zip(&mesh.c)
            .map(|(p, c)| p * (c.x - x0).powi(2))
            .sum();
        (m0, m2 / m0)
    }

    fn total(mesh: &FvMesh, phi: &[f64]) -> f64 {
        phi.iter().zip(&mesh.v).map(|(p, v)| p * v).sum()
    }

    /// Fraction of a single deposit left in its own cell after smoothing, on a uniform 3-D grid large
    /// enough that the walls do not matter.
    fn own_cell_fraction(b_over_dx: f64, steps: usize) -> f64 {
        let n = 21;
        let dx = 0.01;
        let mesh = fv([n; 3], [n as f64 * dx; 3]);
        let centre = (n / 2) + n * ((n / 2) + n * (n / 2));
        let mut phi = vec![0.0; mesh.n_cells];
        phi[centre] = 1.0;
        let mut s = DiffusionSmoother::new(&mesh, b_over_dx * dx, steps).unwrap();
        s.smooth(&mut phi).unwrap();
        phi[centre]
    }

    #[test]
    fn own_cell_fraction_matches_the_reference_table() {
        // reference/coarse-graining.md, "Fraction of a single deposit left in its own cell", given to
        // 2-3 significant digits there.
        for (b, n, want) in [
            (1.4, 1, 0.286),
            (1.4, 6, 0.138),
            (2.8, 1, 0.099),
            (2.8, 6, 0.0145),
            (4.2, 3, 0.0067),
        ] {
            let got = own_cell_fraction(b, n);
            assert!(
                (got - want).abs() <= 0.006 * want + 5e-5,
                "b/dx {b}, N {n}: {got} vs table {want}"
            );
        }
    }

    #[test]
    fn variance_per_direction_is_2t_for_any_step_count() {
        // 1-D row of 201 cells, deposit in the middle: the discrete kernel's second moment about the
        // deposit is 2T = b^2/2 exactly (backward Euler of the 3-point Laplacian), for any N and dx.
        for (dx, b, steps) in [(0.01, 0.04, 1), (0.01, 0.04, 7), (0.002, 0.01, 3)] {
            let (_, var) = row_deposit_moments(dx, &|m| DiffusionSmoother::new(m, b, steps));
            assert!(
                (var / (b * b / 2.0) - 1.0).abs() < 1e-9,
                "dx {dx}, b {b}, N {steps}: variance {var}, 2T {}",
                b * b / 2.0
            );
        }
    }

    #[test]
    fn conserves_the_total_next_to_walls() {
        // A deposit in a corner cell: the zero-flux walls keep sum(phi V) to the solver's tolerance.
        let mesh = fv([8, 6, 5], [0.08, 0.06, 0.05]);
        let mut phi = vec![0.0; mesh.n_cells];
        phi[0] = 1.44;
        phi[7] = 0.3;
        let before = total(&mesh, &phi);
        let mut s = DiffusionSmoother::new(&mesh, 0.042, 6).unwrap();
        s.smooth(&mut phi).unwrap();
        let after = total(&mesh, &phi);
        assert!(
            ((after - before) / before).abs() < 1e-11,
            "{before} -> {after}"
        );
        // The 1.44 of a 14 mm bead in a 10 mm cell is spread below 1.
        let max = phi.iter().cloned().fold(0.0, f64::max);
        assert!(max < 0.1, "max {max}");
        assert!(phi.iter().all(|&x| x >= 0.0));
    }

    #[test]
    fn a_uniform_field_stays_uniform_walls_are_mirrors() {
        let mesh = fv([7, 5, 4], [0.07, 0.05, 0.04]);
        let mut phi = vec![0.37; mesh.n_cells];
        let mut s = DiffusionSmoother::new(&mesh, 0.03, 4).unwrap();
        s.smooth(&mut phi).unwrap();
        for (c, &x) in phi.iter().enumerate() {
            assert!((x - 0.37).abs() < 1e-12, "cell {c}: {x}");
        }
    }

    #[test]
    fn bounded_by_the_initial_extremes() {
        let mesh = fv([9, 9, 3], [0.09, 0.09, 0.03]);
        let mut phi: Vec<f64> = (0..mesh.n_cells)
            .map(|c| ((c * 7919) % 13) as f64 / 12.0)
            .collect();
        let (lo, hi) = (0.0, 1.0);
        let mut s = DiffusionSmoother::new(&mesh, 0.02, 3).unwrap();
        s.smooth(&mut phi).unwrap();
        assert!(phi.iter().all(|&x| x >= lo - 1e-14 && x <= hi + 1e-14));
    }

    #[test]
    fn weighted_smoothing_conserves_the_weighted_sum() {
        let mesh = fv([6, 6, 6], [0.06; 3]);
        let mut w = vec![0.0; mesh.n_cells];
        let mut u = vec![0.0; mesh.n_cells];
        w[43] = 1.2;
        u[43] = -0.4;
        w[100] = 0.5;
        u[100] = 2.0;
        let wu_before: f64 = w
            .iter()
            .zip(&u)
            .zip(&mesh.v)
            .map(|((a, b), v)| a * b * v)
            .sum();
        let mut s = DiffusionSmoother::new(&mesh, 0.03, 6).unwrap();
        s.smooth_weighted(&mut u, &w).unwrap();
        let mut ws = w.clone();
        s.smooth(&mut ws).unwrap();
        let wu_after: f64 = ws
            .iter()
            .zip(&u)
            .zip(&mesh.v)
            .map(|((a, b), v)| a * b * v)
            .sum();
        assert!(
            (wu_after - wu_before).abs() < 1e-12,
            "{wu_before} -> {wu_after}"
        );
        // Every smoothed velocity lies between the two deposited ones.
        assert!(u.iter().all(|&x| (-0.4 - 1e-12..=2.0 + 1e-12).contains(&x)));
    }

    #[test]
    fn explicit_variance_is_2t_and_total_is_kept_to_round_off() {
        for (dx, b) in [(0.01, 0.04), (0.002, 0.013)] {
            let (m0, var) = row_deposit_moments(dx, &|m| DiffusionSmoother::new_explicit(m, b));
            assert!((m0 - 1.0).abs() < 1e-12, "total {m0}");
            assert!(
                (var / (b * b / 2.0) - 1.0).abs() < 1e-9,
                "dx {dx}, b {b}: variance {var}, 2T {}",
                b * b / 2.0
            );
        }
    }

    #[test]
    fn explicit_approaches_the_gaussian_and_is_bounded() {
        // Continuum Gaussian column of reference/coarse-graining.md's table.
        for (b, want) in [(2.8, 0.0079), (4.2, 0.0024)] {
            let n = 21;
            let dx = 0.01;
            let mesh = fv([n; 3], [n as f64 * dx; 3]);
            let centre = (n / 2) + n * ((n / 2) + n * (n / 2));
            let mut phi = vec![0.0; mesh.n_cells];
            phi[centre] = 1.0;
            let mut s = DiffusionSmoother::new_explicit(&mesh, b * dx).unwrap();
            // 3 b^2 / dx^2 sub-steps on a uniform 3-D grid (sum k = 6 dx, V = dx^3).
            assert_eq!(
                s.describe(),
                format!("{} explicit pseudo-time sub-steps", (3.0 * b * b).ceil())
            );
            s.smooth(&mut phi).unwrap();
            assert!(
                (phi[centre] / want - 1.0).abs() < 0.1,
                "b/dx {b}: own cell {} vs Gaussian {want}",
                phi[centre]
            );
            assert!(phi.iter().all(|&x| (0.0..=1.0).contains(&x)));
            let total: f64 = phi.iter().sum();
            assert!((total - 1.0).abs() < 1e-12, "total {total}");
        }
    }

    #[test]
    fn automatic_takes_explicit_when_cheap_chebyshev_when_not_and_implicit_when_steps_are_given() {
        let mesh = fv([10, 10, 10], [0.1; 3]);
        let s = DiffusionSmoother::automatic(&mesh, 0.042, None).unwrap();
        assert_eq!(s.describe(), "53 explicit pseudo-time sub-steps");
        let s = DiffusionSmoother::automatic(&mesh, 0.042, Some(4)).unwrap();
        assert_eq!(s.describe(), "4 implicit pseudo-time steps");
        // b = 10 dx needs 300 sub-steps (301 by round-off): still explicit (was 6 implicit steps, whose kernel peak is
        // 42 % above the Gaussian's).
        let s = DiffusionSmoother::automatic(&mesh, 0.1, None).unwrap();
        assert_eq!(s.describe(), "301 explicit pseudo-time sub-steps");
        // b = 41 dx needs 5043 (5044 in the expansion's rounding): the Chebyshev expansion of
        // exp(-T A) instead, 444 terms (6.3 sqrt(M)).
        let s = DiffusionSmoother::automatic(&mesh, 0.41, None).unwrap();
        assert_eq!(
            s.describe(),
            "exp(-T A) by 444 Chebyshev terms (for 5044 explicit sub-steps)"
        );
        // b = 13 dx: 507 sub-steps, just over the bound.
        let s = DiffusionSmoother::automatic(&mesh, 0.13, None).unwrap();
        assert!(s.describe().contains("Chebyshev terms"), "{}", s.describe());
    }

    #[test]
    fn at_the_switch_explicit_and_chebyshev_agree() {
        // b = 13 dx, just over EXPLICIT_MAX_SUBSTEPS: the explicit sub-steps' kernel and the
        // expansion's differ by their first-order error, a fraction of a per cent of the peak, so
        // the automatic choice does not move the answer where it switches.
        let n = 31;
        let dx = 0.004;
        let mesh = fv([n; 3], [n as f64 * dx; 3]);
        let centre = n / 2 + n * (n / 2 + n * (n / 2));
        let b = 13.0 * dx;
        let mut e = vec![0.0; mesh.n_cells];
        e[centre] = 1.0;
        let mut c = e.clone();
        DiffusionSmoother::new_explicit(&mesh, b)
            .unwrap()
            .whole_mesh_only()
            .smooth(&mut e)
            .unwrap();
        DiffusionSmoother::new_chebyshev(&mesh, b)
            .unwrap()
            .smooth(&mut c)
            .unwrap();
        let peak = c.iter().cloned().fold(0.0, f64::max);
        let diff = e
            .iter()
            .zip(&c)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // Measured 0.38 % of the peak.
        assert!(diff < 5e-3 * peak, "{diff} of {peak}");
        let (te, tc): (f64, f64) = (e.iter().sum(), c.iter().sum());
        assert!(
            (te - 1.0).abs() < 1e-13 && (tc - 1.0).abs() < 1e-13,
            "{te} {tc}"
        );
    }

    #[test]
    fn implicit_peak_ratio_is_the_continuum_one() {
        // N^(3/2) Gamma(N - 3/2) / Gamma(N) by hand: N = 2: 2^1.5 sqrt(pi) / 1 = 5.0133;
        // N = 6: 6^1.5 Gamma(4.5) / 120 = 14.6969 * 11.6317 / 120 = 1.42459.
        assert!((implicit_peak_ratio(2, 3) - 5.013_257).abs() < 1e-5);
        assert!((implicit_peak_ratio(6, 3) - 1.424_59).abs() < 1e-5);
        // 1-D, N = 2: sqrt(2) Gamma(1.5) / Gamma(2) = 1.41421 * 0.886227 = 1.253314.
        assert!((implicit_peak_ratio(2, 1) - 1.253_314).abs() < 1e-5);
        // Tends to 1 + 15/(8N) in 3-D.
        let n = 2000;
        assert!(((implicit_peak_ratio(n, 3) - 1.0) * n as f64 / 1.875 - 1.0).abs() < 0.01);
        let n = implicit_steps_for_peak(0.05);
        assert_eq!(n, 40);
        assert!(implicit_peak_ratio(n, 3) <= 1.05 && implicit_peak_ratio(n - 1, 3) > 1.05);
    }

    #[test]
    fn implicit_peak_on_a_fine_row_is_the_continuum_ratio() {
        // b = 40 dx on a 1-D row: the own-cell fraction of N backward-Euler steps over the explicit
        // scheme's (which is the Gaussian's to 0.1 % here) equals the 1-D continuum ratio.
        let n = 2001;
        let dx = 0.001;
        let b = 40.0 * dx;
        let mesh = fv([n, 1, 1], [n as f64 * dx, dx, dx]);
        let own = |s: &mut DiffusionSmoother| {
            let mut phi = vec![0.0; n];
            phi[n / 2] = 1.0;
            s.smooth(&mut phi).unwrap();
            phi[n / 2]
        };
        let explicit = own(&mut DiffusionSmoother::new_explicit(&mesh, b).unwrap());
        // The Gaussian's own-cell fraction: erf(dx / (2 b)).
        let gauss = libm::erf(dx / (2.0 * b));
        assert!(
            (explicit / gauss - 1.0).abs() < 1e-3,
            "{explicit} vs {gauss}"
        );
        for steps in [3, 6, 40] {
            let implicit = own(&mut DiffusionSmoother::new(&mesh, b, steps).unwrap());
            let want = implicit_peak_ratio(steps, 1);
            assert!(
                (implicit / explicit / want - 1.0).abs() < 2e-3,
                "N {steps}: {} vs continuum {want}",
                implicit / explicit
            );
        }
    }

    /// Own-cell fraction of a unit deposit in the middle of a 3-D grid of `n`^3 cells of 10 mm,
    /// smoothed by the smoother `make` builds.
    fn own_cell_with(
        n: usize,
        make: &dyn Fn(&FvMesh) -> Result<DiffusionSmoother, SmoothingError>,
    ) -> f64 {
        let dx = 0.01;
        let mesh = fv([n; 3], [n as f64 * dx; 3]);
        let centre = (n / 2) + n * ((n / 2) + n * (n / 2));
        let mut phi = vec![0.0; mesh.n_cells];
        phi[centre] = 1.0;
        make(&mesh).unwrap().smooth(&mut phi).unwrap();
        phi[centre]
    }

    #[test]
    fn implicit_with_the_automatic_steps_gives_the_explicit_kernel() {
        // b = 5 dx: the explicit kernel's own-cell fraction against 40 and 6 implicit steps. On this
        // coarse grid the automatic choice's implicit steps give a kernel 8 % more peaked than the
        // explicit one (5 % of it the continuum ratio, the rest the grid; the automatic choice takes
        // the explicit scheme here anyway); SediFoam's 6 steps are 40 % off.
        let b = 0.05;
        let explicit = own_cell_with(25, &|m| DiffusionSmoother::new_explicit(m, b));
        let steps = implicit_steps_for_peak(IMPLICIT_PEAK_TOLERANCE);
        let implicit = own_cell_with(25, &|m| DiffusionSmoother::new(m, b, steps));
        let six = own_cell_with(25, &|m| DiffusionSmoother::new(m, b, 6));
        assert!(
            (implicit / explicit - 1.0).abs() < 0.1,
            "explicit {explicit}, {steps} implicit steps {implicit}"
        );
        assert!(
            six / explicit - 1.0 > 0.3,
            "explicit {explicit}, 6 steps {six}"
        );
    }

    #[test]
    fn bad_settings_are_refused() {
        let mesh = fv([2, 2, 2], [1.0; 3]);
        assert!(matches!(
            DiffusionSmoother::new(&mesh, 0.0, 3),
            Err(SmoothingError::Setting(_))
        ));
        assert!(matches!(
            DiffusionSmoother::new(&mesh, f64::NAN, 3),
            Err(SmoothingError::Setting(_))
        ));
        assert!(matches!(
            DiffusionSmoother::new(&mesh, 0.1, 0),
            Err(SmoothingError::Setting(_))
        ));
        let mut s = DiffusionSmoother::new(&mesh, 0.1, 1).unwrap();
        assert!(matches!(
            s.smooth(&mut [0.0; 3]),
            Err(SmoothingError::Size { got: 3, cells: 8 })
        ));
    }
}

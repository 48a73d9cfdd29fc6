//! The diffusion smoother: N implicit (backward Euler) pseudo-time steps of d(phi)/d(tau) =
//! laplacian(phi) to tau = b^2/4, with zero flux through every non-coupled boundary and cyclic patches
//! coupled.
//!
//! Discretisation: the orthogonal part of the Gauss linear Laplacian (OpenFOAM's `uncorrected` form,
//! coefficient |Sf| / max(n.d, 0.05|d|) per face). Its off-diagonals are all negative, so each step's
//! matrix (V/dtau + L) is an M-matrix: the smoothed field stays non-negative and below the maximum of
//! the field it started from, on any mesh. On a non-orthogonal mesh the kernel is therefore not exactly
//! the heat kernel; positivity matters more here than the last per cent of kernel shape.
//!
//! The matrix depends only on the mesh, b and N: it is built once and reused for every step and every
//! field. Each step is one PCG (DIC) solve to a normalised residual of 1e-13, so sum(phi V) is kept to
//! about that relative accuracy (the column sums of L are zero).

use nalgebra::Vector3;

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

/// Normalised residual each pseudo-time step is solved to.
const TOLERANCE: f64 = 1e-13;

/// Diffusion smoothing of cell fields on one mesh, with the matrix built once.
#[derive(Clone, Debug)]
pub struct DiffusionSmoother {
    /// The kernel bandwidth b (m).
    bandwidth: f64,
    /// Pseudo-time steps N.
    steps: usize,
    /// V / dtau per cell (m / 1: volume over pseudo-time step, m^3 / m^2).
    v_over_dtau: Vec<f64>,
    matrix: LduMatrix,
    interfaces: Vec<Interface>,
    addr: crate::linalg::LduAddressing,
    controls: SolverControls,
    rhs: Vec<f64>,
}

impl DiffusionSmoother {
    /// The smoother of bandwidth `bandwidth` (m, > 0) in `steps` (>= 1) pseudo-time steps on `mesh`.
    pub fn new(mesh: &FvMesh, bandwidth: f64, steps: usize) -> Result<Self, SmoothingError> {
        if !(bandwidth.is_finite() && bandwidth > 0.0) {
            return Err(SmoothingError::Setting(format!(
                "smoothing bandwidth {bandwidth}: a length above 0 (m) is accepted"
            )));
        }
        if steps == 0 {
            return Err(SmoothingError::Setting(
                "smoothing steps 0: 1 or more pseudo-time steps are accepted".into(),
            ));
        }
        let dtau = bandwidth * bandwidth / 4.0 / steps as f64;
        let v_over_dtau: Vec<f64> = mesh.v.iter().map(|v| v / dtau).collect();
        let mut diag = v_over_dtau.clone();
        let mut upper = Vec::with_capacity(mesh.n_internal);
        for f in 0..mesh.n_internal {
            let coeff = mesh.mag_sf[f] * mesh.non_orth_delta_coeffs[f];
            diag[mesh.owner[f] as usize] += coeff;
            diag[mesh.neighbour[f] as usize] += coeff;
            upper.push(-coeff);
        }
        let mut interfaces = Vec::new();
        for p in &mesh.patches {
            let Some(c) = &p.coupling else { continue };
            let coeffs: Vec<f64> = mesh
                .patch_mag_sf(p)
                .iter()
                .zip(&c.non_orth_delta_coeffs)
                .map(|(a, d)| a * d)
                .collect();
            for (&cell, k) in p.face_cells.iter().zip(&coeffs) {
                diag[cell as usize] += k;
            }
            interfaces.push(Interface {
                face_cells: p.face_cells.clone(),
                nbr_cells: c.nbr_cells.clone(),
                coeffs,
            });
        }
        let controls = SolverControls::new(SolverKind::Pcg {
            precond: Preconditioner::Dic,
        })
        .with_tolerance(TOLERANCE, 0.0);
        Ok(DiffusionSmoother {
            bandwidth,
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
        })
    }

    /// The kernel bandwidth b (m).
    pub fn bandwidth(&self) -> f64 {
        self.bandwidth
    }

    /// The number of pseudo-time steps.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The pseudo time T = b^2/4 (m^2) the field is diffused to; the kernel's variance per direction
    /// is 2T.
    pub fn pseudo_time(&self) -> f64 {
        self.bandwidth * self.bandwidth / 4.0
    }

    /// Smooths a cell field in place (any quantity per unit volume, e.g. a volume fraction).
    pub fn smooth(&mut self, phi: &mut [f64]) -> Result<(), SmoothingError> {
        if phi.len() != self.v_over_dtau.len() {
            return Err(SmoothingError::Size {
                got: phi.len(),
                cells: self.v_over_dtau.len(),
            });
        }
        if phi.iter().all(|&x| x == 0.0) {
            return Ok(());
        }
        for _ in 0..self.steps {
            for ((r, &x), &k) in self.rhs.iter_mut().zip(phi.iter()).zip(&self.v_over_dtau) {
                *r = k * x;
            }
            solve(
                &self.matrix,
                &self.addr,
                &self.interfaces,
                phi,
                &self.rhs,
                &self.controls,
                "smooth",
            )?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Geometry;
    use crate::mesh::boxmesh::box_mesh;

    fn fv(n: [usize; 3], l: [f64; 3]) -> FvMesh {
        let m = box_mesh(n, l);
        let g = Geometry::new(&m);
        FvMesh::new(&m, &g)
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
        let n = 201;
        for (dx, b, steps) in [(0.01, 0.04, 1), (0.01, 0.04, 7), (0.002, 0.01, 3)] {
            let mesh = fv([n, 1, 1], [n as f64 * dx, dx, dx]);
            let mut phi = vec![0.0; n];
            phi[n / 2] = 1.0;
            let mut s = DiffusionSmoother::new(&mesh, b, steps).unwrap();
            s.smooth(&mut phi).unwrap();
            let x0 = mesh.c[n / 2].x;
            let m0: f64 = phi.iter().sum();
            let m2: f64 = phi
                .iter()
                .zip(&mesh.c)
                .map(|(p, c)| p * (c.x - x0).powi(2))
                .sum();
            let var = m2 / m0;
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

//! The finite-volume matrix: an LDU matrix over the internal faces, a source, and per-patch internal
//! and boundary coefficients (OpenFOAM's `fvMatrix`). The equation is `M x = source`, with the patch
//! coefficients added to the diagonal and the source when solving.

use crate::field::{FieldValue, FvMesh, VolField};
use crate::foam::{FoamError, FoamResult};
use crate::linalg::{self, LduMatrix, SolverControls, SolverPerformance};

/// A matrix for a field of `T`.
#[derive(Clone, Debug)]
pub struct FvMatrix<T> {
    /// Diagonal, per cell.
    pub diag: Vec<f64>,
    /// Coefficient of the neighbour in the owner's row, per internal face.
    pub upper: Vec<f64>,
    /// Coefficient of the owner in the neighbour's row; `None` when equal to `upper`.
    pub lower: Option<Vec<f64>>,
    /// Right-hand side, per cell (volume-integrated).
    pub source: Vec<T>,
    /// Per patch face: added to the diagonal of the face's cell (per component).
    pub internal_coeffs: Vec<Vec<T>>,
    /// Per patch face: added to the source of the face's cell.
    pub boundary_coeffs: Vec<Vec<T>>,
    /// Explicit face-flux correction (non-orthogonal part of a laplacian), added by `flux()`.
    pub face_flux_correction: Option<(Vec<T>, Vec<Vec<T>>)>,
}

impl<T: FieldValue> FvMatrix<T> {
    /// An empty (all-zero, symmetric) matrix on `mesh`.
    pub fn new(mesh: &FvMesh) -> Self {
        FvMatrix {
            diag: vec![0.0; mesh.n_cells],
            upper: vec![0.0; mesh.n_internal],
            lower: None,
            source: vec![T::zero(); mesh.n_cells],
            internal_coeffs: mesh
                .patches
                .iter()
                .map(|p| vec![T::zero(); p.size])
                .collect(),
            boundary_coeffs: mesh
                .patches
                .iter()
                .map(|p| vec![T::zero(); p.size])
                .collect(),
            face_flux_correction: None,
        }
    }

    /// The lower coefficients (the upper ones for a symmetric matrix).
    pub fn lower(&self) -> &[f64] {
        self.lower.as_deref().unwrap_or(&self.upper)
    }

    /// Makes the lower coefficients explicit (the matrix becomes asymmetric).
    pub fn lower_mut(&mut self) -> &mut Vec<f64> {
        if self.lower.is_none() {
            self.lower = Some(self.upper.clone());
        }
        self.lower.get_or_insert_with(Vec::new)
    }

    /// Sets the diagonal to minus the sum of the row's off-diagonal coefficients.
    pub fn neg_sum_diag(&mut self, mesh: &FvMesh) {
        let lower = self.lower.as_deref().unwrap_or(&self.upper);
        for f in 0..mesh.n_internal {
            self.diag[mesh.owner[f] as usize] -= lower[f];
            self.diag[mesh.neighbour[f] as usize] -= self.upper[f];
        }
    }

    /// `self += scale * other`.
    pub fn add_scaled(&mut self, other: &FvMatrix<T>, scale: f64) {
        for (a, b) in self.diag.iter_mut().zip(&other.diag) {
            *a += scale * b;
        }
        if other.lower.is_some() && self.lower.is_none() {
            self.lower = Some(self.upper.clone());
        }
        if let Some(l) = self.lower.as_mut() {
            for (a, b) in l.iter_mut().zip(other.lower()) {
                *a += scale * b;
            }
        }
        for (a, b) in self.upper.iter_mut().zip(&other.upper) {
            *a += scale * b;
        }
        for (a, b) in self.source.iter_mut().zip(&other.source) {
            *a += *b * scale;
        }
        for (pa, pb) in self.internal_coeffs.iter_mut().zip(&other.internal_coeffs) {
            for (a, b) in pa.iter_mut().zip(pb) {
                *a += *b * scale;
            }
        }
        for (pa, pb) in self.boundary_coeffs.iter_mut().zip(&other.boundary_coeffs) {
            for (a, b) in pa.iter_mut().zip(pb) {
                *a += *b * scale;
            }
        }
        if let Some((oi, ob)) = &other.face_flux_correction {
            let (si, sb) = self.face_flux_correction.get_or_insert_with(|| {
                (
                    vec![T::zero(); oi.len()],
                    ob.iter().map(|p| vec![T::zero(); p.len()]).collect(),
                )
            });
            for (a, b) in si.iter_mut().zip(oi) {
                *a += *b * scale;
            }
            for (pa, pb) in sb.iter_mut().zip(ob) {
                for (a, b) in pa.iter_mut().zip(pb) {
                    *a += *b * scale;
                }
            }
        }
    }

    /// `self == su` for a cell field `su` (per unit volume): `source += V su`.
    pub fn add_explicit_rhs(&mut self, mesh: &FvMesh, su: &[T]) {
        for ((s, v), x) in self.source.iter_mut().zip(&mesh.v).zip(su) {
            *s += *x * *v;
        }
    }

    /// Under-relaxes the equation by `alpha` (OpenFOAM v1912's `fvMatrix::relax(alpha)`): the
    /// diagonal, with the largest patch contribution, is made at least the sum of the off-diagonal
    /// magnitudes, divided by alpha, the smallest patch contribution removed again, and the
    /// increase times the current `psi` added to the source.
    pub fn relax(&mut self, mesh: &FvMesh, psi: &[T], alpha: f64) {
        if alpha <= 0.0 {
            return;
        }
        let d0 = self.diag.clone();
        let mut sum_off = vec![0.0; mesh.n_cells];
        let lower = self.lower.as_deref().unwrap_or(&self.upper);
        for f in 0..mesh.n_internal {
            sum_off[mesh.neighbour[f] as usize] += lower[f].abs();
            sum_off[mesh.owner[f] as usize] += self.upper[f].abs();
        }
        let cmpt_max_mag = |x: &T| (0..T::N).map(|d| x.cmpt(d).abs()).fold(0.0, f64::max);
        let cmpt_min = |x: &T| (0..T::N).map(|d| x.cmpt(d)).fold(f64::INFINITY, f64::min);
        for (p, ic) in mesh.patches.iter().zip(&self.internal_coeffs) {
            for (c, k) in p.face_cells.iter().zip(ic) {
                self.diag[*c as usize] += cmpt_max_mag(k);
            }
        }
        for (d, s) in self.diag.iter_mut().zip(&sum_off) {
            *d = d.abs().max(*s) / alpha;
        }
        for (p, ic) in mesh.patches.iter().zip(&self.internal_coeffs) {
            for (c, k) in p.face_cells.iter().zip(ic) {
                self.diag[*c as usize] -= cmpt_min(k);
            }
        }
        for c in 0..mesh.n_cells {
            self.source[c] += psi[c] * (self.diag[c] - d0[c]);
        }
    }

    /// Diagonal with the component-averaged patch coefficients, per unit volume (`fvMatrix::A()`).
    pub fn a(&self, mesh: &FvMesh) -> Vec<f64> {
        let mut d = self.diag.clone();
        for (p, ic) in mesh.patches.iter().zip(&self.internal_coeffs) {
            for (c, x) in p.face_cells.iter().zip(ic) {
                d[*c as usize] += x.cmpt_av();
            }
        }
        for (d, v) in d.iter_mut().zip(&mesh.v) {
            *d /= v;
        }
        d
    }

    /// The off-diagonal and source part per unit volume (`fvMatrix::H()`), cell values; components
    /// that are not solved are zero.
    pub fn h(&self, mesh: &FvMesh, psi: &[T]) -> Vec<T> {
        let mut h = vec![T::zero(); mesh.n_cells];
        for (p, ic) in mesh.patches.iter().zip(&self.internal_coeffs) {
            for (c, x) in p.face_cells.iter().zip(ic) {
                let c = *c as usize;
                let av = x.cmpt_av();
                let mut corr = T::zero();
                for d in 0..T::N {
                    corr.set_cmpt(d, (av - x.cmpt(d)) * psi[c].cmpt(d));
                }
                h[c] += corr;
            }
        }
        let lower = self.lower();
        for f in 0..mesh.n_internal {
            let (l, u) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
            h[u] -= psi[l] * lower[f];
            h[l] -= psi[u] * self.upper[f];
        }
        for (hc, s) in h.iter_mut().zip(&self.source) {
            *hc += *s;
        }
        for (p, bc) in mesh.patches.iter().zip(&self.boundary_coeffs) {
            match &p.coupling {
                // Coupled: the boundary coefficient times the neighbour cell's value.
                Some(cp) => {
                    for (i, (c, x)) in p.face_cells.iter().zip(bc).enumerate() {
                        h[*c as usize] += x.cmpt_mul(psi[cp.nbr_cells[i] as usize]);
                    }
                }
                None => {
                    for (c, x) in p.face_cells.iter().zip(bc) {
                        h[*c as usize] += *x;
                    }
                }
            }
        }
        for (hc, v) in h.iter_mut().zip(&mesh.v) {
            *hc = *hc * (1.0 / v);
        }
        if T::N == 3 {
            for d in 0..3 {
                if !mesh.solution_d[d] {
                    h.iter_mut().for_each(|x| x.set_cmpt(d, 0.0));
                }
            }
        }
        h
    }

    /// Face fluxes of the matrix applied to `psi` (`fvMatrix::flux()`): internal faces and patches.
    pub fn flux(&self, mesh: &FvMesh, psi: &VolField<T>) -> (Vec<T>, Vec<Vec<T>>) {
        let lower = self.lower();
        let mut fi: Vec<T> = (0..mesh.n_internal)
            .map(|f| {
                let (l, u) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
                psi.internal[u] * self.upper[f] - psi.internal[l] * lower[f]
            })
            .collect();
        let mut fb: Vec<Vec<T>> = mesh
            .patches
            .iter()
            .enumerate()
            .map(|(pi, p)| {
                p.face_cells
                    .iter()
                    .enumerate()
                    .map(|(i, c)| {
                        let own = self.internal_coeffs[pi][i].cmpt_mul(psi.internal[*c as usize]);
                        match &p.coupling {
                            Some(cp) => {
                                own - self.boundary_coeffs[pi][i]
                                    .cmpt_mul(psi.internal[cp.nbr_cells[i] as usize])
                            }
                            None => own - self.boundary_coeffs[pi][i],
                        }
                    })
                    .collect()
            })
            .collect();
        if let Some((ci, cb)) = &self.face_flux_correction {
            for (a, b) in fi.iter_mut().zip(ci) {
                *a += *b;
            }
            for (pa, pb) in fb.iter_mut().zip(cb) {
                for (a, b) in pa.iter_mut().zip(pb) {
                    *a += *b;
                }
            }
        }
        (fi, fb)
    }

    /// Solves for `psi` component by component (only the solved directions), then re-evaluates its
    /// patches. Returns the log of each component solve.
    ///
    /// The components are independent systems (same off-diagonal coefficients, their own diagonal
    /// and source), so with several threads and a mesh of at least [`PAR_COMPONENTS_MIN`] cells
    /// they are solved at the same time; each solve is the same sequence of operations either way,
    /// so the results do not depend on the number of threads.
    pub fn solve(
        &self,
        mesh: &FvMesh,
        psi: &mut VolField<T>,
        controls: &SolverControls,
    ) -> FoamResult<Vec<SolverPerformance>> {
        let n = mesh.n_cells;
        let comps: Vec<usize> = (0..T::N)
            .filter(|&d| T::N != 3 || mesh.solution_d[d])
            .collect();
        let mut perfs = Vec::with_capacity(comps.len());
        if comps.len() > 1 && n >= PAR_COMPONENTS_MIN && rayon::current_num_threads() > 1 {
            use rayon::prelude::*;
            let psi_in = &psi.internal;
            let solved: Vec<FoamResult<(Vec<f64>, SolverPerformance)>> = comps
                .par_iter()
                .map(|&d| {
                    let (mut a, mut b, mut ifs) = self.component_workspace(mesh);
                    let mut x = vec![0.0; n];
                    let perf = self.solve_component(
                        mesh, psi_in, &psi.name, controls, d, &mut a, &mut b, &mut ifs, &mut x,
                    )?;
                    Ok((x, perf))
                })
                .collect();
            for (&d, r) in comps.iter().zip(solved) {
                let (x, perf) = r?;
                for (v, xi) in psi.internal.iter_mut().zip(&x) {
                    v.set_cmpt(d, *xi);
                }
                perfs.push(perf);
            }
        } else {
            let (mut a, mut b, mut ifs) = self.component_workspace(mesh);
            let mut x = vec![0.0; n];
            for &d in &comps {
                let perf = self.solve_component(
                    mesh,
                    &psi.internal,
                    &psi.name,
                    controls,
                    d,
                    &mut a,
                    &mut b,
                    &mut ifs,
                    &mut x,
                )?;
                for (v, xi) in psi.internal.iter_mut().zip(&x) {
                    v.set_cmpt(d, *xi);
                }
                perfs.push(perf);
            }
        }
        psi.correct_boundary_conditions(mesh);
        Ok(perfs)
    }

    /// The LDU matrix (off-diagonal coefficients; the diagonal is per component), the source and
    /// the coupled-patch interfaces that [`Self::solve_component`] fills in.
    fn component_workspace(&self, mesh: &FvMesh) -> (LduMatrix, Vec<f64>, Vec<linalg::Interface>) {
        let n = mesh.n_cells;
        let a = LduMatrix {
            diag: vec![0.0; n],
            upper: self.upper.clone(),
            lower: self.lower.clone(),
        };
        // Coupled patches become matrix interfaces: their boundary coefficients multiply the
        // neighbour cells inside the solver instead of entering the source.
        let ifs: Vec<linalg::Interface> = mesh
            .patches
            .iter()
            .filter_map(|p| {
                p.coupling.as_ref().map(|cp| linalg::Interface {
                    face_cells: p.face_cells.clone(),
                    nbr_cells: cp.nbr_cells.clone(),
                    coeffs: vec![0.0; p.size],
                })
            })
            .collect();
        (a, vec![0.0; n], ifs)
    }

    /// Solves component `d` into `x` (started from `psi`'s values), with the workspace of
    /// [`Self::component_workspace`].
    #[allow(clippy::too_many_arguments)]
    fn solve_component(
        &self,
        mesh: &FvMesh,
        psi: &[T],
        psi_name: &str,
        controls: &SolverControls,
        d: usize,
        a: &mut LduMatrix,
        b: &mut [f64],
        ifs: &mut [linalg::Interface],
        x: &mut [f64],
    ) -> FoamResult<SolverPerformance> {
        a.diag.copy_from_slice(&self.diag);
        for (p, ic) in mesh.patches.iter().zip(&self.internal_coeffs) {
            for (c, k) in p.face_cells.iter().zip(ic) {
                a.diag[*c as usize] += k.cmpt(d);
            }
        }
        for (bi, s) in b.iter_mut().zip(&self.source) {
            *bi = s.cmpt(d);
        }
        let mut k = 0;
        for (p, bc) in mesh.patches.iter().zip(&self.boundary_coeffs) {
            if p.coupled() {
                for (o, s) in ifs[k].coeffs.iter_mut().zip(bc) {
                    *o = s.cmpt(d);
                }
                k += 1;
                continue;
            }
            for (c, s) in p.face_cells.iter().zip(bc) {
                b[*c as usize] += s.cmpt(d);
            }
        }
        for (xi, v) in x.iter_mut().zip(psi) {
            *xi = v.cmpt(d);
        }
        let name = format!("{psi_name}{}", T::CMPT_NAMES[d]);
        let perf = linalg::solve(a, &mesh.addr, ifs, x, b, controls, &name)
            .map_err(|e| FoamError::msg(format!("solving for {name}: {e}")))?;
        if !perf.final_residual.is_finite() || x.iter().any(|v| !v.is_finite()) {
            return Err(FoamError::msg(format!(
                "solving for {name}: the solution is not finite (diverged)"
            )));
        }
        Ok(perf)
    }
}

/// Cells from which the components of a vector equation are solved at the same time when there
/// are several threads (below it a solve is too short to be worth handing to another thread).
pub const PAR_COMPONENTS_MIN: usize = 4096;

impl FvMatrix<f64> {
    /// Fixes the value of `psi` in `cells` to `values` (OpenFOAM's `fvMatrix::setValues`): each
    /// such row becomes `diag x = diag value`, its coefficients to other cells and to its patch
    /// faces are removed, and the unconstrained neighbours take the fixed values into their
    /// sources. `psi` takes the values too (the solver's starting point).
    pub fn set_values(&mut self, mesh: &FvMesh, cells: &[usize], values: &[f64], psi: &mut [f64]) {
        let mut fixed = vec![false; mesh.n_cells];
        for (&c, &v) in cells.iter().zip(values) {
            fixed[c] = true;
            psi[c] = v;
            self.source[c] = v * self.diag[c];
        }
        let mut lower = self.lower.take();
        for f in 0..mesh.n_internal {
            let (o, n) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
            if !fixed[o] && !fixed[n] {
                continue;
            }
            let lo = lower.as_ref().map_or(self.upper[f], |l| l[f]);
            if fixed[o] && !fixed[n] {
                self.source[n] -= lo * psi[o];
            } else if fixed[n] && !fixed[o] {
                self.source[o] -= self.upper[f] * psi[n];
            }
            self.upper[f] = 0.0;
            if let Some(l) = lower.as_mut() {
                l[f] = 0.0;
            }
        }
        self.lower = lower;
        for (pi, p) in mesh.patches.iter().enumerate() {
            for (i, c) in p.face_cells.iter().enumerate() {
                if fixed[*c as usize] && i < self.internal_coeffs[pi].len() {
                    self.internal_coeffs[pi][i] = 0.0;
                    self.boundary_coeffs[pi][i] = 0.0;
                }
            }
        }
    }

    /// Fixes the level of a field with no fixed-value patch: `source[c] += diag[c] value`,
    /// `diag[c] *= 2` (OpenFOAM's `setReference`).
    pub fn set_reference(&mut self, cell: usize, value: f64) {
        if cell < self.diag.len() {
            self.source[cell] += self.diag[cell] * value;
            self.diag[cell] += self.diag[cell];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Geometry;
    use crate::mesh::boxmesh::box_mesh;

    #[test]
    fn a_and_h_split_the_operator() {
        // A psi - H = (M psi - source - boundary source)/V for any matrix.
        let m = box_mesh([3, 1, 1], [3.0, 1.0, 1.0]);
        let fv = FvMesh::new(&m, &Geometry::new(&m));
        let mut mat = FvMatrix::<f64>::new(&fv);
        mat.upper = vec![1.0, 2.0];
        *mat.lower_mut() = vec![0.5, -1.0];
        mat.neg_sum_diag(&fv);
        for d in mat.diag.iter_mut() {
            *d += 10.0;
        }
        mat.source = vec![1.0, 2.0, 3.0];
        for (i, c) in mat.internal_coeffs[0].iter_mut().enumerate() {
            *c = i as f64;
        }
        let psi = [1.0, -2.0, 4.0];
        let a = mat.a(&fv);
        let h = mat.h(&fv, &psi);
        // Full operator by hand.
        let mut full = [0.0; 3];
        for c in 0..3 {
            full[c] = mat.diag[c] * psi[c];
        }
        full[0] += 1.0 * psi[1];
        full[1] += 0.5 * psi[0] + 2.0 * psi[2];
        full[2] -= psi[1];
        for (i, c) in fv.patches[0].face_cells.iter().enumerate() {
            full[*c as usize] += i as f64 * psi[*c as usize];
        }
        for c in 0..3 {
            let lhs = a[c] * psi[c] - h[c];
            let rhs = (full[c] - mat.source[c]) / fv.v[c];
            assert!((lhs - rhs).abs() < 1e-12, "{c}: {lhs} {rhs}");
        }
    }
}

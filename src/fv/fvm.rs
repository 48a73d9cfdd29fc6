//! Implicit operators: they build matrices (OpenFOAM's `fvm`).

use nalgebra::Vector3;

use super::matrix::FvMatrix;
use crate::case::schemes::{GradScheme, Interp, LaplacianScheme, SnGrad};
use crate::constants::SMALL;
use crate::field::{FieldValue, FvMesh, SurfaceField, VolField};
use crate::foam::FoamResult;

/// `fvm::ddt(psi)`, Euler: `V (psi - psi_old)/dt`.
pub fn ddt_euler<T: FieldValue>(mesh: &FvMesh, old: &[T], dt: f64) -> FvMatrix<T> {
    let mut m = FvMatrix::new(mesh);
    let r = 1.0 / dt;
    for c in 0..mesh.n_cells {
        m.diag[c] = r * mesh.v[c];
        m.source[c] = old[c] * (r * mesh.v[c]);
    }
    m
}

/// `fvm::div(phi, psi)` with Gauss and the given face interpolation (gradients, where the scheme
/// needs them, Gauss linear).
pub fn div<T: FieldValue>(
    mesh: &FvMesh,
    phi: &SurfaceField,
    psi: &VolField<T>,
    scheme: Interp,
) -> FoamResult<FvMatrix<T>> {
    div_with(mesh, phi, psi, scheme, GradScheme::GaussLinear)
}

/// `fvm::div(phi, psi)` with Gauss, the given face interpolation and the gradient scheme it uses
/// (see [`crate::case::schemes::FvSchemes::div_grad`]).
pub fn div_with<T: FieldValue>(
    mesh: &FvMesh,
    phi: &SurfaceField,
    psi: &VolField<T>,
    scheme: Interp,
    grad_scheme: GradScheme,
) -> FoamResult<FvMatrix<T>> {
    let mut m = FvMatrix::new(mesh);
    let mut lower = vec![0.0; mesh.n_internal];
    let limited = super::interp_schemes::limited_weights(mesh, phi, psi, scheme, grad_scheme)?;
    for f in 0..mesh.n_internal {
        let w = match scheme {
            Interp::LimitedLinear(_) | Interp::VanLeer | Interp::LimitedLinearV(_) => {
                limited.as_ref().map_or(1.0, |l| l.internal[f])
            }
            Interp::LinearUpwind | Interp::Lust | Interp::LinearUpwindV => {
                let up = if phi.internal[f] >= 0.0 { 1.0 } else { 0.0 };
                if scheme == Interp::Lust {
                    0.75 * mesh.weights[f] + 0.25 * up
                } else {
                    up
                }
            }
            Interp::Linear => mesh.weights[f],
            Interp::Upwind => {
                if phi.internal[f] >= 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
        };
        lower[f] = -w * phi.internal[f];
        m.upper[f] = lower[f] + phi.internal[f];
    }
    m.lower = Some(lower);
    m.neg_sum_diag(mesh);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for (pi, p) in mesh.patches.iter().enumerate() {
        if let Some(cp) = &p.coupling {
            // The scheme's weights on the coupled faces; the boundary coefficient multiplies the
            // neighbour cell's value.
            for i in 0..p.size {
                let pf = phi.patches[pi][i];
                let up = f64::from(u8::from(pf >= 0.0));
                let w = match scheme {
                    Interp::Linear => cp.weights[i],
                    Interp::Upwind | Interp::LinearUpwind | Interp::LinearUpwindV => up,
                    Interp::Lust => 0.75 * cp.weights[i] + 0.25 * up,
                    Interp::LimitedLinear(_) | Interp::VanLeer | Interp::LimitedLinearV(_) => {
                        limited.as_ref().map_or(cp.weights[i], |l| l.patches[pi][i])
                    }
                };
                m.internal_coeffs[pi][i] = T::splat(w * pf);
                m.boundary_coeffs[pi][i] = T::splat(-(1.0 - w) * pf);
            }
            continue;
        }
        psi.patches[pi].value_coeffs(p, &psi.internal, &mut a, &mut b)?;
        for i in 0..p.size {
            let pf = phi.patches[pi][i];
            m.internal_coeffs[pi][i] = a[i] * pf;
            m.boundary_coeffs[pi][i] = -(b[i] * pf);
        }
    }
    // Corrected schemes (linearUpwind, LUST): fvm += surfaceIntegrate(phi corr), i.e. the source
    // loses V times it.
    if let Some(c) =
        super::interp_schemes::explicit_correction(mesh, phi, psi, scheme, grad_scheme)?
    {
        for ((s, v), x) in m.source.iter_mut().zip(&mesh.v).zip(&c) {
            *s -= *x * *v;
        }
    }
    Ok(m)
}

/// `fvm::Sp(sp, psi)` added to `m`: an implicit source, `diag += V sp` (sp per cell, 1/s).
pub fn add_sp(m: &mut FvMatrix<f64>, mesh: &FvMesh, sp: &[f64]) {
    for ((d, v), s) in m.diag.iter_mut().zip(&mesh.v).zip(sp) {
        *d += v * s;
    }
}

/// `fvm::SuSp(susp, psi)` added to `m`: implicit where `susp` is positive (`diag += V susp`),
/// explicit where negative (`source -= V susp psi`), so the diagonal never weakens.
pub fn add_su_sp(m: &mut FvMatrix<f64>, mesh: &FvMesh, susp: &[f64], psi: &[f64]) {
    for c in 0..mesh.n_cells {
        m.diag[c] += mesh.v[c] * susp[c].max(0.0);
        m.source[c] -= mesh.v[c] * susp[c].min(0.0) * psi[c];
    }
}

/// A diffusivity: one number, or face values.
#[derive(Clone, Copy, Debug)]
pub enum Gamma<'a> {
    /// The same everywhere.
    Uniform(f64),
    /// Per face (internal and patches).
    Faces(&'a SurfaceField),
}

impl Gamma<'_> {
    fn internal(&self, f: usize) -> f64 {
        match self {
            Gamma::Uniform(g) => *g,
            Gamma::Faces(s) => s.internal[f],
        }
    }
    fn patch(&self, p: usize, i: usize) -> f64 {
        match self {
            Gamma::Uniform(g) => *g,
            Gamma::Faces(s) => s.patches[p][i],
        }
    }
}

/// `fvm::laplacian(gamma, psi)` with Gauss, linear diffusivity and the scheme's normal gradient.
pub fn laplacian<T: FieldValue>(
    mesh: &FvMesh,
    gamma: Gamma,
    psi: &VolField<T>,
    scheme: LaplacianScheme,
) -> FoamResult<FvMatrix<T>> {
    let mut m = FvMatrix::new(mesh);
    let dc = match scheme.sn_grad {
        SnGrad::Orthogonal => &mesh.delta_coeffs,
        SnGrad::Corrected | SnGrad::Uncorrected | SnGrad::Limited(_) => &mesh.non_orth_delta_coeffs,
    };
    for f in 0..mesh.n_internal {
        m.upper[f] = dc[f] * gamma.internal(f) * mesh.mag_sf[f];
    }
    m.neg_sum_diag(mesh);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for (pi, p) in mesh.patches.iter().enumerate() {
        if let Some(cp) = &p.coupling {
            // -gamma |S| dc on the diagonal and as the coefficient of the neighbour cell, dc the
            // scheme's delta coefficients across the pair.
            for i in 0..p.size {
                let dc = match scheme.sn_grad {
                    SnGrad::Orthogonal => p.delta_coeffs[i],
                    SnGrad::Corrected | SnGrad::Uncorrected | SnGrad::Limited(_) => {
                        cp.non_orth_delta_coeffs[i]
                    }
                };
                let g = gamma.patch(pi, i) * mesh.mag_sf[p.start + i] * dc;
                m.internal_coeffs[pi][i] = T::splat(-g);
                m.boundary_coeffs[pi][i] = T::splat(-g);
            }
            continue;
        }
        psi.patches[pi].gradient_coeffs(p, &psi.internal, &mut a, &mut b)?;
        for i in 0..p.size {
            let g = gamma.patch(pi, i) * mesh.mag_sf[p.start + i];
            m.internal_coeffs[pi][i] = a[i] * g;
            m.boundary_coeffs[pi][i] = -(b[i] * g);
        }
    }
    if matches!(scheme.sn_grad, SnGrad::Corrected | SnGrad::Limited(_)) {
        // The explicit non-orthogonal part: gamma |S| (k · (grad psi)_f) per face, k the correction
        // vector; zero on non-coupled patches.
        let mut corr = vec![T::zero(); mesh.n_internal];
        let mut corr_b: Vec<Vec<T>> = mesh
            .patches
            .iter()
            .map(|p| vec![T::zero(); p.size])
            .collect();
        let mut g: Vec<Vector3<f64>> = Vec::new();
        for d in 0..T::N {
            super::grad::component(mesh, psi, d, scheme.grad, &mut g)?;
            for f in 0..mesh.n_internal {
                let w = mesh.weights[f];
                let gf = g[mesh.owner[f] as usize] * w + g[mesh.neighbour[f] as usize] * (1.0 - w);
                corr[f].set_cmpt(d, mesh.non_orth_corr[f].dot(&gf));
            }
            for (pi, p) in mesh.patches.iter().enumerate() {
                let Some(cp) = &p.coupling else { continue };
                for (i, c) in p.face_cells.iter().enumerate() {
                    let gf = cp.interpolate(*c, i, &g);
                    corr_b[pi][i].set_cmpt(d, cp.non_orth_corr[i].dot(&gf));
                }
            }
        }
        if let SnGrad::Limited(psi_lim) = scheme.sn_grad {
            // limited: the correction scaled by min(c |snGrad_uncorrected| / ((1 - c) |corr| +
            // SMALL), 1), so it never exceeds c/(1-c) times the orthogonal part.
            for f in 0..mesh.n_internal {
                let (o, n) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
                let sn = (psi.internal[n] - psi.internal[o]) * dc[f];
                let l = (psi_lim * sn.mag() / ((1.0 - psi_lim) * corr[f].mag() + SMALL)).min(1.0);
                corr[f] = corr[f] * l;
            }
            // Coupled faces the same way, between the cells on the two sides.
            for (pi, p) in mesh.patches.iter().enumerate() {
                let Some(cp) = &p.coupling else { continue };
                for (i, c) in p.face_cells.iter().enumerate() {
                    let nb = cp.nbr_cells[i] as usize;
                    let sn = (psi.internal[nb] - psi.internal[*c as usize])
                        * cp.non_orth_delta_coeffs[i];
                    let x = &mut corr_b[pi][i];
                    let l = (psi_lim * sn.mag() / ((1.0 - psi_lim) * x.mag() + SMALL)).min(1.0);
                    *x = *x * l;
                }
            }
        }
        for (pi, p) in mesh.patches.iter().enumerate() {
            if p.coupling.is_some() {
                for (i, x) in corr_b[pi].iter_mut().enumerate() {
                    *x = *x * (gamma.patch(pi, i) * mesh.mag_sf[p.start + i]);
                }
            }
        }
        for f in 0..mesh.n_internal {
            corr[f] = corr[f] * (gamma.internal(f) * mesh.mag_sf[f]);
        }
        for f in 0..mesh.n_internal {
            m.source[mesh.owner[f] as usize] -= corr[f];
            m.source[mesh.neighbour[f] as usize] += corr[f];
        }
        for (p, cb) in mesh.patches.iter().zip(&corr_b) {
            for (c, x) in p.face_cells.iter().zip(cb) {
                m.source[*c as usize] -= *x;
            }
        }
        m.face_flux_correction = Some((corr, corr_b));
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Bc;
    use crate::foam::Dims;
    use crate::mesh::Geometry;
    use crate::mesh::boxmesh::box_mesh;

    #[test]
    fn laplacian_of_a_linear_field_is_zero_with_fixed_values() {
        let m = box_mesh([4, 3, 2], [2.0, 1.5, 1.0]);
        let fv = FvMesh::new(&m, &Geometry::new(&m));
        let f = |x: &Vector3<f64>| 1.0 + x.x - 2.0 * x.y + 0.5 * x.z;
        let mut p = VolField::uniform(
            &fv,
            "p",
            Dims::Numeric(vec![0.0; 7]),
            0.0,
            vec![Bc::FixedValue],
        );
        for (v, c) in p.internal.iter_mut().zip(&fv.c) {
            *v = f(c);
        }
        for (i, v) in p.patches[0].value.iter_mut().enumerate() {
            *v = f(&fv.cf[fv.patches[0].start + i]);
        }
        for sn in [SnGrad::Orthogonal, SnGrad::Corrected] {
            let mat = laplacian(
                &fv,
                Gamma::Uniform(0.7),
                &p,
                LaplacianScheme {
                    gamma: Interp::Linear,
                    sn_grad: sn,
                    grad: crate::case::schemes::GradScheme::GaussLinear,
                },
            )
            .unwrap();
            // M p - source - boundary source = laplacian * V = 0.
            let h = mat.h(&fv, &p.internal);
            let a = mat.a(&fv);
            for c in 0..fv.n_cells {
                assert!((a[c] * p.internal[c] - h[c]).abs() < 1e-10, "{sn:?} {c}");
            }
        }
    }

    #[test]
    fn upwind_div_takes_the_upstream_value() {
        let m = box_mesh([2, 1, 1], [2.0, 1.0, 1.0]);
        let fv = FvMesh::new(&m, &Geometry::new(&m));
        let psi = VolField::uniform(
            &fv,
            "T",
            Dims::Numeric(vec![0.0; 7]),
            0.0,
            vec![Bc::ZeroGradient],
        );
        let mut phi = SurfaceField::zeros(&fv, "phi", Dims::Numeric(vec![0.0; 7]), true);
        phi.internal[0] = 2.0;
        let mat = div(&fv, &phi, &psi, Interp::Upwind).unwrap();
        // Owner row: +2 T0 (outflow), neighbour row: -2 T0.
        assert_eq!(mat.diag, vec![2.0, 0.0]);
        assert_eq!(mat.upper, vec![0.0]);
        assert_eq!(mat.lower(), &[-2.0]);
    }
}

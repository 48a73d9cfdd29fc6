//! TVD-limited convection weights (OpenFOAM's `limitedLinear k` and `vanLeer` with the NVD/TVD `r`
//! of the field for a scalar, of its `magSqr` otherwise): face weight `l w_linear + (1 - l) pos0(phi)` with the
//! limiter `l` of each internal face.

use nalgebra::Vector3;

use super::grad;
use crate::case::schemes::{GradScheme, Interp};
use crate::constants::{SMALL, VSMALL};
use crate::field::{Bc, FieldValue, FvMesh, PatchField, SurfaceField, VolField};
use crate::foam::FoamResult;

/// The TVD gradient ratio `r` of a face: `2 (d · grad_upwind)/(phiN - phiP) - 1`, capped at
/// `±1999` where the face difference is tiny against the upwind cell's.
pub fn tvd_r(
    face_flux: f64,
    phi_p: f64,
    phi_n: f64,
    grad_p: &Vector3<f64>,
    grad_n: &Vector3<f64>,
    d: &Vector3<f64>,
) -> f64 {
    let gradf = phi_n - phi_p;
    let gradcf = if face_flux > 0.0 {
        d.dot(grad_p)
    } else {
        d.dot(grad_n)
    };
    // OpenFOAM's sign(): +1 at zero.
    let sign = |x: f64| if x >= 0.0 { 1.0 } else { -1.0 };
    if gradcf.abs() >= 1000.0 * gradf.abs() {
        2.0 * 1000.0 * sign(gradcf) * sign(gradf) - 1.0
    } else {
        2.0 * (gradcf / gradf) - 1.0
    }
}

/// The limiter of `scheme` for gradient ratio `r` (`None` for schemes without one).
pub fn limiter(scheme: Interp, r: f64) -> Option<f64> {
    match scheme {
        Interp::LimitedLinear(k) => {
            let two_by_k = 2.0 / k.max(SMALL);
            Some((two_by_k * r).clamp(0.0, 1.0))
        }
        Interp::VanLeer => Some((r + r.abs()) / (1.0 + r.abs())),
        Interp::LimitedLinearV(k) => limiter(Interp::LimitedLinear(k), r),
        Interp::Linear
        | Interp::Upwind
        | Interp::LinearUpwind
        | Interp::Lust
        | Interp::LinearUpwindV => None,
    }
}

/// The vector form of the TVD ratio (`limitedLinearV`): the face difference `dV = psiN - psiP`
/// projected on itself and on the upwind cell's gradient along `d`,
/// `2 (dV · (d · G_upwind))/(dV · dV) - 1`, capped as [`tvd_r`].
pub fn tvd_r_v(face_flux: f64, dv: &[f64], d_grad_p: &[f64], d_grad_n: &[f64]) -> f64 {
    let gradf: f64 = dv.iter().map(|x| x * x).sum();
    let dg = if face_flux > 0.0 { d_grad_p } else { d_grad_n };
    let gradcf: f64 = dv.iter().zip(dg).map(|(a, b)| a * b).sum();
    let sign = |x: f64| if x >= 0.0 { 1.0 } else { -1.0 };
    if gradcf.abs() >= 1000.0 * gradf.abs() {
        2.0 * 1000.0 * sign(gradcf) * sign(gradf) - 1.0
    } else {
        2.0 * (gradcf / gradf) - 1.0
    }
}

/// The face weights of a limited scheme: internal faces, and per patch the coupled (cyclic)
/// faces' weights (empty for the other patches, whose values come from their conditions).
#[derive(Clone, Debug)]
pub struct LimitedWeights {
    /// Weight of the owner's value per internal face.
    pub internal: Vec<f64>,
    /// Weight of this side's cell per coupled patch face (empty on other patches).
    pub patches: Vec<Vec<f64>>,
}

/// The limiter weight `l w + (1 - l) pos0(phi)` of a face.
fn blend(l: f64, w: f64, flux: f64) -> f64 {
    let up = if flux >= 0.0 { 1.0 } else { 0.0 };
    l * w + (1.0 - l) * up
}

/// The weights of a limited scheme for convecting `psi` by `phi`, or `None` for a scheme whose
/// weights are not limited (linear, upwind). A coupled face is limited as an internal face
/// between its cell and the cell on the other side (OpenFOAM's patchNeighbourField values and
/// gradients, the delta across the pair).
pub fn limited_weights<T: FieldValue>(
    mesh: &FvMesh,
    phi: &SurfaceField,
    psi: &VolField<T>,
    scheme: Interp,
    grad_scheme: GradScheme,
) -> FoamResult<Option<LimitedWeights>> {
    if limiter(scheme, 0.0).is_none() {
        return Ok(None);
    }
    if let Interp::LimitedLinearV(_) = scheme {
        // The gradient of psi itself (grad(U)), one column per component.
        let mut grads: Vec<Vec<Vector3<f64>>> = Vec::with_capacity(T::N);
        for k in 0..T::N {
            let mut g = Vec::new();
            grad::component(mesh, psi, k, grad_scheme, &mut g)?;
            grads.push(g);
        }
        let (mut dv, mut dgp, mut dgn) = (vec![0.0; T::N], vec![0.0; T::N], vec![0.0; T::N]);
        let face = |o: usize, n: usize, d: Vector3<f64>, flux: f64, w: f64| {
            for k in 0..T::N {
                dv[k] = psi.internal[n].cmpt(k) - psi.internal[o].cmpt(k);
                dgp[k] = d.dot(&grads[k][o]);
                dgn[k] = d.dot(&grads[k][n]);
            }
            let r = tvd_r_v(flux, &dv, &dgp, &dgn);
            blend(limiter(scheme, r).unwrap_or(1.0), w, flux)
        };
        return Ok(Some(limited_faces(mesh, phi, face)));
    }
    // v1912's limit function magSqr: the field itself for a scalar, |psi|^2 otherwise.
    let mag_sqr = |v: &T| {
        if T::N == 1 {
            v.cmpt(0)
        } else {
            (0..T::N).map(|d| v.cmpt(d) * v.cmpt(d)).sum::<f64>()
        }
    };
    // magSqr(psi) as a field (patch values from psi's) and its gradient.
    let lphi = VolField::<f64> {
        name: if T::N == 1 {
            psi.name.clone()
        } else {
            format!("magSqr({})", psi.name)
        },
        dims: psi.dims.clone(),
        internal: psi.internal.iter().map(mag_sqr).collect(),
        patches: psi
            .patches
            .iter()
            .map(|p| PatchField {
                bc: Bc::Calculated,
                value: p.value.iter().map(mag_sqr).collect(),
            })
            .collect(),
    };
    let grad = grad::scalar(mesh, &lphi, grad_scheme)?;
    let face = |o: usize, n: usize, d: Vector3<f64>, flux: f64, w: f64| {
        let r = tvd_r(
            flux,
            lphi.internal[o],
            lphi.internal[n],
            &grad[o],
            &grad[n],
            &d,
        );
        blend(limiter(scheme, r).unwrap_or(1.0), w, flux)
    };
    Ok(Some(limited_faces(mesh, phi, face)))
}

/// The limited weights of every internal face and every cyclic patch face (other patches: none) from
/// `face(owner cell, neighbour cell, d, flux, linear weight)`, d from the owner's centre to the
/// neighbour's (across a cyclic pair: to the neighbour moved across).
fn limited_faces(
    mesh: &FvMesh,
    phi: &SurfaceField,
    mut face: impl FnMut(usize, usize, Vector3<f64>, f64, f64) -> f64,
) -> LimitedWeights {
    let internal = (0..mesh.n_internal)
        .map(|f| {
            let (o, n) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
            face(
                o,
                n,
                mesh.c[n] - mesh.c[o],
                phi.internal[f],
                mesh.weights[f],
            )
        })
        .collect();
    let patches = mesh
        .patches
        .iter()
        .enumerate()
        .map(|(pi, p)| match &p.coupling {
            Some(cp) => (0..p.size)
                .map(|i| {
                    face(
                        p.face_cells[i] as usize,
                        cp.nbr_cells[i] as usize,
                        cp.delta[i],
                        phi.patches[pi][i],
                        cp.weights[i],
                    )
                })
                .collect(),
            None => Vec::new(),
        })
        .collect();
    LimitedWeights { internal, patches }
}

/// The explicit part of a corrected convection scheme, `surfaceIntegrate(phi corr)` per unit
/// volume, where `corr` is linearUpwind's `(C_f - C_upwind) · grad(psi)_upwind` (the upwind cell
/// on `phi > 0`, strictly), times 1/4 for LUST; `None` for uncorrected schemes. Coupled (cyclic)
/// patch faces carry it too, into their own cell (the upwind cell across the pair is the
/// neighbour cell, with the face centre taken relative to it moved across); the other patch faces
/// carry none.
pub fn explicit_correction<T: FieldValue>(
    mesh: &FvMesh,
    phi: &SurfaceField,
    psi: &VolField<T>,
    scheme: Interp,
    grad_scheme: GradScheme,
) -> FoamResult<Option<Vec<T>>> {
    let scale = match scheme {
        Interp::LinearUpwind | Interp::LinearUpwindV => None,
        Interp::Lust => Some(0.25),
        _ => return Ok(None),
    };
    // The gradient of each component with the scheme named (grad(U)'s column j is grad(U_j)).
    let mut grads: Vec<Vec<Vector3<f64>>> = Vec::with_capacity(T::N);
    for d in 0..T::N {
        let mut g = Vec::new();
        grad::component(mesh, psi, d, grad_scheme, &mut g)?;
        grads.push(g);
    }
    // The correction of one face: `d` from the upwind cell centre to the face centre, `g` the
    // upwind cell's gradients, `max_corr` the linear scheme's correction (linearUpwindV's clip).
    let corr_of = |d: Vector3<f64>, up: usize, max_corr: T| {
        let mut corr = T::zero();
        for (k, g) in grads.iter().enumerate() {
            let gc = &g[up];
            corr.set_cmpt(k, d.x * gc.x + d.y * gc.y + d.z * gc.z);
        }
        if let Some(s) = scale {
            corr = corr * s;
        }
        if scheme == Interp::LinearUpwindV {
            // Clipped to the linear scheme's correction from the upwind value: no reversal, and
            // no longer than its projection.
            let sf_corrs: f64 = (0..T::N).map(|k| corr.cmpt(k) * corr.cmpt(k)).sum();
            let max_corrs: f64 = (0..T::N).map(|k| corr.cmpt(k) * max_corr.cmpt(k)).sum();
            if sf_corrs > 0.0 {
                if max_corrs < 0.0 {
                    corr = T::zero();
                } else if sf_corrs > max_corrs {
                    corr = corr * (max_corrs / (sf_corrs + VSMALL));
                }
            }
        }
        corr
    };
    let mut out = vec![T::zero(); mesh.n_cells];
    for f in 0..mesh.n_internal {
        let (o, n) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
        let w = mesh.weights[f];
        let corr = if phi.internal[f] > 0.0 {
            corr_of(
                mesh.cf[f] - mesh.c[o],
                o,
                (psi.internal[n] - psi.internal[o]) * (1.0 - w),
            )
        } else {
            corr_of(
                mesh.cf[f] - mesh.c[n],
                n,
                (psi.internal[o] - psi.internal[n]) * w,
            )
        };
        let x = corr * phi.internal[f];
        out[o] += x;
        out[n] -= x;
    }
    for (pi, p) in mesh.patches.iter().enumerate() {
        let Some(cp) = &p.coupling else {
            continue;
        };
        for i in 0..p.size {
            let (c, nb) = (p.face_cells[i] as usize, cp.nbr_cells[i] as usize);
            let (flux, w, cf) = (phi.patches[pi][i], cp.weights[i], mesh.cf[p.start + i]);
            let corr = if flux > 0.0 {
                corr_of(
                    cf - mesh.c[c],
                    c,
                    (psi.internal[nb] - psi.internal[c]) * (1.0 - w),
                )
            } else {
                corr_of(
                    cf - cp.delta[i] - mesh.c[c],
                    nb,
                    (psi.internal[c] - psi.internal[nb]) * w,
                )
            };
            out[c] += corr * flux;
        }
    }
    // Divided per component, as OpenFOAM's `/= V` does (not times 1/V).
    for (x, v) in out.iter_mut().zip(&mesh.v) {
        for k in 0..T::N {
            x.set_cmpt(k, x.cmpt(k) / *v);
        }
    }
    Ok(Some(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tvd_ratio_and_limiters() {
        let z = Vector3::zeros();
        let d = Vector3::new(1.0, 0.0, 0.0);
        let g = Vector3::new(2.0, 0.0, 0.0);
        // Flux from P: d·gradP = 2, phiN - phiP = 1: r = 3.
        assert_eq!(tvd_r(1.0, 0.0, 1.0, &g, &z, &d), 3.0);
        // Flux from N uses gradN = 0: r = -1.
        assert_eq!(tvd_r(-1.0, 0.0, 1.0, &g, &z, &d), -1.0);
        // A flat face difference caps r at 2*1000 - 1.
        assert_eq!(tvd_r(1.0, 1.0, 1.0, &g, &z, &d), 1999.0);
        assert_eq!(limiter(Interp::LimitedLinear(1.0), 0.25), Some(0.5));
        assert_eq!(limiter(Interp::LimitedLinear(1.0), 3.0), Some(1.0));
        assert_eq!(limiter(Interp::LimitedLinear(1.0), -1.0), Some(0.0));
        assert_eq!(limiter(Interp::VanLeer, 1.0), Some(1.0));
        assert_eq!(limiter(Interp::VanLeer, 3.0), Some(1.5));
        assert_eq!(limiter(Interp::VanLeer, -2.0), Some(0.0));
        assert_eq!(limiter(Interp::Linear, 1.0), None);
    }
}

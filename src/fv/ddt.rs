//! Second-order time derivatives: ESI v1912's `backward` scheme for `fvm::ddt(U)` and its
//! `fvc::ddtCorr(U, phi)` flux correction.

use nalgebra::Vector3;

use super::fvc;
use super::matrix::FvMatrix;
use crate::field::{FieldValue, FvMesh, SurfaceField, VolField};

/// OpenFOAM's `GREAT` (1e15): the old-old step length assumed while only one old level exists.
const GREAT: f64 = 1e15;

/// The three-level weights of `backward`: `ddt(psi) = (c psi - c0 psi_old + c00 psi_oldold)/dt`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BackwardCoeffs {
    /// 1/s: `1/dt`.
    pub r_dt: f64,
    /// Weight of the new level, `1 + dt/(dt + dt0)`.
    pub c: f64,
    /// Weight of the old level, `c + c00`.
    pub c0: f64,
    /// Weight of the old-old level, `dt^2/(dt0 (dt + dt0))`.
    pub c00: f64,
}

impl BackwardCoeffs {
    /// The weights for step `dt` (s) after a step `dt0` (s); `dt0 = None` on the first step of a
    /// run (v1912 tests the time index: below 2 it takes `GREAT`, which makes the step Euler to
    /// round-off).
    pub fn new(dt: f64, dt0: Option<f64>) -> BackwardCoeffs {
        let dt0 = dt0.unwrap_or(GREAT);
        let c = 1.0 + dt / (dt + dt0);
        let c00 = dt * dt / (dt0 * (dt + dt0));
        BackwardCoeffs {
            r_dt: 1.0 / dt,
            c,
            c0: c + c00,
            c00,
        }
    }
}

/// `fvm::ddt(psi)` with `backward`: diagonal `c V/dt`, source `V/dt (c0 psi_old - c00 psi_oldold)`.
pub fn fvm_backward<T: FieldValue>(
    mesh: &FvMesh,
    old: &[T],
    old_old: &[T],
    k: BackwardCoeffs,
) -> FvMatrix<T> {
    let mut m = FvMatrix::new(mesh);
    for c in 0..mesh.n_cells {
        m.diag[c] = (k.c * k.r_dt) * mesh.v[c];
        m.source[c] = (old[c] * k.c0 - old_old[c] * k.c00) * (k.r_dt * mesh.v[c]);
    }
    m
}

/// `fvc::ddtCorr(U, phi)` with `backward`: the coupling coefficient of the old level (as for
/// Euler) times `((c0 phi_old - c00 phi_oldold) - (c0 U_old - c00 U_oldold)_f · S_f)/dt`; zero on
/// patches where U fixes the value.
pub fn ddt_corr_backward(
    mesh: &FvMesh,
    u_old: &VolField<Vector3<f64>>,
    u_old_old: &VolField<Vector3<f64>>,
    phi_old: &SurfaceField,
    phi_old_old: &SurfaceField,
    k: BackwardCoeffs,
) -> SurfaceField {
    const SMALL: f64 = 1e-15;
    let fu = fvc::flux(mesh, u_old, "ddtCorr");
    // The combined velocity as a whole field (cells and patch values), then its flux.
    let mut uc = u_old.clone();
    for (x, y) in uc.internal.iter_mut().zip(&u_old_old.internal) {
        *x = *x * k.c0 - *y * k.c00;
    }
    for (p, q) in uc.patches.iter_mut().zip(&u_old_old.patches) {
        for (x, y) in p.value.iter_mut().zip(&q.value) {
            *x = *x * k.c0 - *y * k.c00;
        }
    }
    let fuc = fvc::flux(mesh, &uc, "ddtCorr");
    let corr = |phi: f64, fluxu: f64, phi00: f64, fluxuc: f64| {
        let coeff = 1.0 - ((phi - fluxu).abs() / (phi.abs() + SMALL)).min(1.0);
        coeff * k.r_dt * ((k.c0 * phi - k.c00 * phi00) - fluxuc)
    };
    let internal = (0..phi_old.internal.len())
        .map(|f| {
            corr(
                phi_old.internal[f],
                fu.internal[f],
                phi_old_old.internal[f],
                fuc.internal[f],
            )
        })
        .collect();
    let patches = (0..phi_old.patches.len())
        .map(|pi| {
            let p = &phi_old.patches[pi];
            if u_old.patches[pi].bc.fixes_value() {
                vec![0.0; p.len()]
            } else {
                (0..p.len())
                    .map(|i| {
                        corr(
                            p[i],
                            fu.patches[pi][i],
                            phi_old_old.patches[pi][i],
                            fuc.patches[pi][i],
                        )
                    })
                    .collect()
            }
        })
        .collect();
    SurfaceField {
        name: format!("ddtCorr({},{})", u_old.name, phi_old.name),
        dims: phi_old.dims.clone(),
        oriented: true,
        internal,
        patches,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_for_equal_steps_and_the_first_step() {
        let k = BackwardCoeffs::new(0.01, Some(0.01));
        assert_eq!((k.c, k.c0, k.c00), (1.5, 2.0, 0.5));
        // First step: dt/(dt + 1e15) and dt^2/(1e15 (dt + 1e15)) vanish against 1.
        let k = BackwardCoeffs::new(0.01, None);
        assert_eq!((k.c, k.c0), (1.0, 1.0));
        assert!(k.c00 > 0.0 && k.c00 < 1e-33, "{}", k.c00);
        // Unequal steps: dt = 2, dt0 = 1 gives c = 1 + 2/3, c00 = 4/3.
        let k = BackwardCoeffs::new(2.0, Some(1.0));
        assert_eq!(k.c, 1.0 + 2.0 / 3.0);
        assert_eq!(k.c00, 4.0 / 3.0);
        assert_eq!(k.c0, k.c + 4.0 / 3.0);
    }
}

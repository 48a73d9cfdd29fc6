//! Second-order time derivatives: ESI v1912's `backward` and `CrankNicolson psi` schemes for
//! `fvm::ddt(U)`, `fvm::ddt(alpha, U)`, `fvc::ddt(alpha)` and their `fvc::ddtCorr(U, phi)` flux
//! corrections.
//!
//! Crank-Nicolson, as ESI writes it, keeps the previous step's time derivative `ddt0` of each
//! term (a field stored with the case and written to every time directory, e.g. `ddt0(U)`,
//! `ddtCorrDdt0(U)`, `ddtCorrDdt0(phi)`). With `k = 1 + psi` the step is
//! `ddt(x) = k/dt (x - x_old) - psi ddt0`, and before it `ddt0` becomes the derivative at the old
//! time, `k0/dt0 (x_old - x_oldold) - psi ddt0`. A fresh `ddt0` is zero and the first step of a
//! run is Euler (`k = 1`, ddt0 left zero), the second uses `k0 = 1`; a `ddt0` read back from the
//! start time directory (a restart) takes `k = k0 = 1 + psi` from the first step.

use nalgebra::Vector3;

use super::fvc;
use super::matrix::FvMatrix;
use crate::constants::{GREAT, SMALL};
use crate::field::{FieldValue, FvMesh, SurfaceField, VolField};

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
    ddt_corr_faces(u_old, phi_old, [&fu, phi_old_old, &fuc], corr)
}

/// The Crank-Nicolson weights of one step for one `ddt0` field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CnCoeffs {
    /// The off-centring coefficient in [0, 1].
    pub psi: f64,
    /// 1/s: `k/dt` with `k = 1 + psi` (1 on the step the field was created in).
    pub r_dt: f64,
    /// 1/s: `k0/dt0` for the update of `ddt0` (`k0 = 1` on the step after its creation).
    pub r_dt0: f64,
    /// True if `ddt0` is brought to the old time in this step (not on its creation step).
    pub evaluate: bool,
}

/// The time index from which a `ddt0` field counts (OpenFOAM's `startTimeIndex` of the field).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ddt0Start {
    /// Created (zero) in the step of time index `n`: that step is Euler.
    Fresh(i64),
    /// Read from the start time directory: full Crank-Nicolson from the first step.
    Restart,
}

impl CnCoeffs {
    /// The weights at time index `index` (OpenFOAM's, counting the steps of all runs) for step `dt`
    /// after step `dt0` (s).
    pub fn new(psi: f64, dt: f64, dt0: f64, index: i64, start: Ddt0Start) -> CnCoeffs {
        let k = 1.0 + psi;
        let (coef, coef0, evaluate) = match start {
            Ddt0Start::Restart => (k, k, true),
            Ddt0Start::Fresh(s) => (
                if index > s { k } else { 1.0 },
                if index > s + 1 { k } else { 1.0 },
                index > s,
            ),
        };
        CnCoeffs {
            psi,
            r_dt: coef / dt,
            r_dt0: coef0 / dt0,
            evaluate,
        }
    }

    /// `psi x` (ESI skips the product when psi is 1).
    pub fn off_centre<T: FieldValue>(&self, x: T) -> T {
        if self.psi < 1.0 { x * self.psi } else { x }
    }

    /// `ddt0 = r_dt0 (x_old - x_oldold) - psi ddt0` on cells and patches, if due this step.
    pub fn update_vol<T: FieldValue>(
        &self,
        ddt0: &mut VolField<T>,
        old: &VolField<T>,
        old_old: &VolField<T>,
    ) {
        if !self.evaluate {
            return;
        }
        let upd = |d: &mut T, o: T, oo: T| *d = (o - oo) * self.r_dt0 - self.off_centre(*d);
        for ((d, o), oo) in ddt0
            .internal
            .iter_mut()
            .zip(&old.internal)
            .zip(&old_old.internal)
        {
            upd(d, *o, *oo);
        }
        for ((dp, op), oop) in ddt0
            .patches
            .iter_mut()
            .zip(&old.patches)
            .zip(&old_old.patches)
        {
            for ((d, o), oo) in dp.value.iter_mut().zip(&op.value).zip(&oop.value) {
                upd(d, *o, *oo);
            }
        }
    }

    /// As [`CnCoeffs::update_vol`] for `alpha x` (`ddt0(alpha,U)`): the old levels are
    /// `alpha_old x_old` and `alpha_oldold x_oldold`. alpha is given per cell; on the patches it
    /// is the adjacent cell's value (alpha_c's calculated patches, as DPMFoam sets them).
    pub fn update_vol_weighted<T: FieldValue>(
        &self,
        mesh: &FvMesh,
        ddt0: &mut VolField<T>,
        (old, alpha_old): (&VolField<T>, &[f64]),
        (old_old, alpha_old_old): (&VolField<T>, &[f64]),
    ) {
        if !self.evaluate {
            return;
        }
        let upd = |d: &mut T, o: T, a: f64, oo: T, aa: f64| {
            *d = (o * a - oo * aa) * self.r_dt0 - self.off_centre(*d)
        };
        for c in 0..ddt0.internal.len() {
            upd(
                &mut ddt0.internal[c],
                old.internal[c],
                alpha_old[c],
                old_old.internal[c],
                alpha_old_old[c],
            );
        }
        for (pi, dp) in ddt0.patches.iter_mut().enumerate() {
            let fc = &mesh.patches[pi].face_cells;
            for (i, d) in dp.value.iter_mut().enumerate() {
                let c = fc[i] as usize;
                upd(
                    d,
                    old.patches[pi].value[i],
                    alpha_old[c],
                    old_old.patches[pi].value[i],
                    alpha_old_old[c],
                );
            }
        }
    }

    /// As [`CnCoeffs::update_vol`] for a scalar given per cell (`ddt0(alpha)`); the patches take
    /// the adjacent cells' values.
    pub fn update_cells(
        &self,
        ddt0: &mut VolField<f64>,
        mesh: &FvMesh,
        old: &[f64],
        old_old: &[f64],
    ) {
        if !self.evaluate {
            return;
        }
        for c in 0..ddt0.internal.len() {
            ddt0.internal[c] =
                self.r_dt0 * (old[c] - old_old[c]) - self.off_centre(ddt0.internal[c]);
        }
        for (pi, dp) in ddt0.patches.iter_mut().enumerate() {
            let fc = &mesh.patches[pi].face_cells;
            for (i, d) in dp.value.iter_mut().enumerate() {
                let c = fc[i] as usize;
                *d = self.r_dt0 * (old[c] - old_old[c]) - self.off_centre(*d);
            }
        }
    }

    /// `ddt0 = r_dt0 (phi_old - phi_oldold) - psi ddt0` on the faces, if due this step.
    pub fn update_surface(
        &self,
        ddt0: &mut SurfaceField,
        old: &SurfaceField,
        old_old: &SurfaceField,
    ) {
        if !self.evaluate {
            return;
        }
        let upd = |d: &mut f64, o: f64, oo: f64| *d = self.r_dt0 * (o - oo) - self.off_centre(*d);
        for ((d, o), oo) in ddt0
            .internal
            .iter_mut()
            .zip(&old.internal)
            .zip(&old_old.internal)
        {
            upd(d, *o, *oo);
        }
        for ((dp, op), oop) in ddt0
            .patches
            .iter_mut()
            .zip(&old.patches)
            .zip(&old_old.patches)
        {
            for ((d, o), oo) in dp.iter_mut().zip(op).zip(oop) {
                upd(d, *o, *oo);
            }
        }
    }
}

/// `fvm::ddt(psi)` with Crank-Nicolson: diagonal `V k/dt`, source `V (k/dt psi_old + psi ddt0)`
/// (`ddt0` already brought to the old time).
pub fn fvm_crank_nicolson<T: FieldValue>(
    mesh: &FvMesh,
    old: &[T],
    ddt0: &[T],
    k: CnCoeffs,
) -> FvMatrix<T> {
    let mut m = FvMatrix::new(mesh);
    for c in 0..mesh.n_cells {
        m.diag[c] = k.r_dt * mesh.v[c];
        m.source[c] = (old[c] * k.r_dt + k.off_centre(ddt0[c])) * mesh.v[c];
    }
    m
}

/// `fvc::ddtCorr(U, phi)` with Crank-Nicolson: the coupling coefficient of the old level (as for
/// Euler) times `(k/dt phi_old + psi dphidt0) - (k/dt U_old + psi dUdt0)_f · S_f`; zero on patches
/// where U fixes the value. `ddt0_u` is `ddtCorrDdt0(U)`, `ddt0_phi` `ddtCorrDdt0(phi)`.
pub fn ddt_corr_crank_nicolson(
    mesh: &FvMesh,
    u_old: &VolField<Vector3<f64>>,
    phi_old: &SurfaceField,
    ddt0_u: &VolField<Vector3<f64>>,
    ddt0_phi: &SurfaceField,
    k: CnCoeffs,
) -> SurfaceField {
    let fu = fvc::flux(mesh, u_old, "ddtCorr");
    let mut w = u_old.clone();
    for (x, d) in w.internal.iter_mut().zip(&ddt0_u.internal) {
        *x = *x * k.r_dt + k.off_centre(*d);
    }
    for (p, q) in w.patches.iter_mut().zip(&ddt0_u.patches) {
        for (x, d) in p.value.iter_mut().zip(&q.value) {
            *x = *x * k.r_dt + k.off_centre(*d);
        }
    }
    let fw = fvc::flux(mesh, &w, "ddtCorr");
    let corr = |phi: f64, fluxu: f64, dphi: f64, fluxw: f64| {
        let coeff = 1.0 - ((phi - fluxu).abs() / (phi.abs() + SMALL)).min(1.0);
        coeff * ((k.r_dt * phi + k.off_centre(dphi)) - fluxw)
    };
    ddt_corr_faces(u_old, phi_old, [&fu, ddt0_phi, &fw], corr)
}

/// ddtCorr's face field `corr(phi_old, a, b, c)` per face of `phi_old` and the three face fields
/// `abc`, zero on the patches where `u_old` fixes the value.
fn ddt_corr_faces(
    u_old: &VolField<Vector3<f64>>,
    phi_old: &SurfaceField,
    abc: [&SurfaceField; 3],
    corr: impl Fn(f64, f64, f64, f64) -> f64,
) -> SurfaceField {
    let [a, b, c] = abc;
    let internal = (0..phi_old.internal.len())
        .map(|f| {
            corr(
                phi_old.internal[f],
                a.internal[f],
                b.internal[f],
                c.internal[f],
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
                    .map(|i| corr(p[i], a.patches[pi][i], b.patches[pi][i], c.patches[pi][i]))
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
    fn crank_nicolson_weights_fresh_and_restarted() {
        // Fresh field made at index 5: Euler at 5, k = 1.9 with k0 = 1 at 6, both 1.9 from 7.
        let at = |i| CnCoeffs::new(0.9, 0.5, 0.25, i, Ddt0Start::Fresh(5));
        assert_eq!((at(5).r_dt, at(5).r_dt0, at(5).evaluate), (2.0, 4.0, false));
        assert_eq!((at(6).r_dt, at(6).r_dt0, at(6).evaluate), (3.8, 4.0, true));
        assert_eq!((at(7).r_dt, at(7).r_dt0), (3.8, 7.6));
        let r = CnCoeffs::new(0.9, 0.5, 0.25, 1, Ddt0Start::Restart);
        assert_eq!((r.r_dt, r.r_dt0, r.evaluate), (3.8, 7.6, true));
        // psi = 1 is centred: the off-centring leaves ddt0 as it is.
        let c = CnCoeffs::new(1.0, 1.0, 1.0, 3, Ddt0Start::Restart);
        assert_eq!(c.off_centre(0.3), 0.3);
        assert_eq!(at(7).off_centre(2.0), 1.8);
    }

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

//! The coefficients of a parcel's velocity equation for one sub-step: the carrier values at the
//! parcel (v1912's `setCellValues` and `cellValueSourceCorrection`) and the forces' sums
//! ([`crate::cloud::forces::sum`]) turned into dU/dt = acp + ancp - bcp U.

use nalgebra::Vector3;

use super::sink::Sink;
use super::{Motion, track};
use crate::cloud::carrier::ParcelForces;
use crate::cloud::forces::{self, ForceSums, Particle};
use crate::constants::ROOTVSMALL;

/// The integration coefficients of one parcel for one sub-step (v1912's `calcVelocity`, shortcut
/// splitting): dU/dt = acp + ancp - bcp U.
#[derive(Clone, Copy, Debug)]
pub(super) struct Coeffs {
    /// Coupled part of A (m/s^2): (Sp Uc + Su_coupled) / massEff.
    pub(super) acp: Vector3<f64>,
    /// Non-coupled part of A (m/s^2): Su_nonCoupled / massEff (a non-coupled Sp is ignored).
    pub(super) ancp: Vector3<f64>,
    /// B (1/s): Sp / massEff.
    pub(super) bcp: f64,
    /// Particle mass plus the added masses (kg).
    pub(super) mass_eff: f64,
    /// The coupled forces' implicit coefficient Sp (kg/s).
    pub(super) sp: f64,
}

impl Motion<'_, '_> {
    /// v1912's `setCellValues`, `cellValueSourceCorrection` and force sums for a parcel of
    /// velocity `u`, density `rho_p` and diameter `d` in tet `b`.
    pub(super) fn coeffs(
        &self,
        pf: &ParcelForces,
        b: &track::Bary,
        u: Vector3<f64>,
        rho_p: f64,
        d: f64,
        sink: &dyn Sink,
    ) -> Coeffs {
        let c = pf.carrier;
        let cell = b.cell;
        // The tet triangle is looked up once for every cellPoint field read here.
        let needs_tri = c.rho.needs_tri()
            || c.u.needs_tri()
            || c.mu.needs_tri()
            || c.du_dt.as_ref().is_some_and(|f| f.needs_tri());
        let tri = if needs_tri { pf.tris.tri_of(b) } else { [0; 3] };
        let mut rhoc = c.rho.at_tri(b, &tri);
        if rhoc < pf.rho_min {
            rhoc = pf.rho_min;
        }
        let mut uc = c.u.at_tri(b, &tri);
        let muc = c.mu.at_tri(b, &tri);
        if pf.cell_value_source_correction {
            uc += sink.u_trans(cell) / (rhoc * pf.cell_volumes[cell]);
        }
        // v1912's order: mass = rho (pi/6 d^3), Re = rhoc |U - Uc| d / max(muc, ROOTVSMALL).
        let mass = rho_p * (std::f64::consts::PI / 6.0 * (d * d * d));
        let re = rhoc * (u - uc).norm() * d / muc.max(ROOTVSMALL);
        let particle = Particle {
            mass,
            d,
            rho_p,
            re,
            mu_c: muc,
            alpha_c: c.alpha_c.get(cell).copied().unwrap_or(1.0),
            rho_c: rhoc,
        };
        let du_dt = || {
            c.du_dt
                .as_ref()
                .map_or_else(Vector3::zeros, |f| f.at_tri(b, &tri))
        };
        let ForceSums {
            su_coupled: su_c,
            sp,
            su_non_coupled: su_nc,
            mass_eff,
        } = forces::sum(pf.forces, &particle, pf.g, pf.coupled_forces, du_dt);
        Coeffs {
            acp: (uc * sp + su_c) / mass_eff,
            ancp: su_nc / mass_eff,
            bcp: sp / mass_eff,
            mass_eff,
            sp,
        }
    }
}

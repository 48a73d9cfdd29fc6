//! v1912's integration (`--compat v1912`, [`crate::compat::Quirks::explicit_sub_steps`]):
//! `KinematicParcel::move` step for step: each sub-step, limited by maxCo of the cell, is tracked
//! with the velocity at its start, then the velocity is updated (explicit in the position).

use super::sink::Sink;
use super::track::TrackStats;
use super::{Fates, Integrate, Motion, MoveState};
use crate::cloud::carrier::ParcelForces;
use crate::cloud::settings::Integration;
use crate::constants::{ROOTVSMALL, SMALL};

/// v1912's integration.
pub struct V1912;

impl Integrate for V1912 {
    /// v1912's `KinematicParcel::move` with `stepFraction` starting at `s.bary.step_fraction`.
    fn free(
        &self,
        m: &Motion,
        s: &mut MoveState,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
    ) -> bool {
        let a = m.accel(s.rho);
        // Euler with no coupled force: dtEff = dt, U += a dt; then v1912's calc projects the new
        // velocity on the solution directions.
        sub_steps(m, s, dt, fates, stats, |s, h| {
            s.u = m.constrain_direction(s.u + a * h)
        })
    }

    /// v1912's `KinematicParcel::move` with the forces (see [`Motion::move_all_forced`]).
    fn forced(
        &self,
        m: &Motion,
        pf: &ParcelForces,
        s: &mut MoveState,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
        sink: &mut dyn Sink,
    ) -> bool {
        // Carrier values at the new position, in the tet reached, before any face change.
        sub_steps(m, s, dt, fates, stats, |s, h| m.calc_v1912(pf, s, h, sink))
    }
}

impl Motion<'_, '_> {
    /// One sub-step of v1912's `KinematicParcel::move`: the fraction limited by maxCo of the cell,
    /// tracked (or only counted for a stuck parcel); returns the sub-step's time (s).
    #[inline]
    fn v1912_substep(&self, s: &mut MoveState, dt: f64, stats: &mut TrackStats) -> f64 {
        let disp = dt * s.u;
        let l = self.cell_length[s.bary.cell];
        // v1912 subtracts the deviation from the centre plane (zero in 3-D) from the tracked
        // displacement, not from the one that limits the fraction.
        let dev = self.deviation(&s.bary);
        let f = (1.0 - s.bary.step_fraction)
            .min(self.max_co)
            .min(self.max_co * l / (SMALL * l).max(disp.norm()));
        let sf0 = s.bary.step_fraction;
        if s.active {
            self.tracker
                .track_to_face_stats(&mut s.bary, f * disp - dev, f, stats);
        } else {
            s.bary.step_fraction += f;
        }
        (s.bary.step_fraction - sf0) * dt
    }

    /// v1912's `calc` for a sub-step of `h` (s): new velocity and the exchange with the cell.
    fn calc_v1912(&self, pf: &ParcelForces, s: &mut MoveState, h: f64, sink: &mut dyn Sink) {
        let k = self.coeffs(pf, &s.bary, s.u, s.rho, s.d, sink);
        let dt_eff = match pf.integration {
            Integration::Euler => h / (1.0 + k.bcp * h),
            Integration::Analytical => {
                if (k.bcp * h).abs() > SMALL {
                    (1.0 - (-k.bcp * h).exp()) / k.bcp
                } else {
                    h
                }
            }
        };
        let du = ((k.acp + k.ancp) - s.u * k.bcp) * dt_eff;
        let du_c = du - k.ancp * h;
        s.u = self.constrain_direction(s.u + du);
        if pf.coupled {
            let du_trans = self.constrain_direction(-(du_c * k.mass_eff));
            let spu = h * k.sp;
            sink.add(s.bary.cell, du_trans * s.n_particle, s.n_particle * spu);
        }
    }
}

/// v1912's sub-step loop of `KinematicParcel::move`: until the step fraction reaches 1, a
/// sub-step limited by maxCo, `update(s, h)` of the parcel over it (skipped below ROOTVSMALL),
/// the age, the face hit. False if the parcel left the domain; true also when the tracking budget
/// ends the move.
fn sub_steps(
    m: &Motion,
    s: &mut MoveState,
    dt: f64,
    fates: &mut Fates,
    stats: &mut TrackStats,
    mut update: impl FnMut(&mut MoveState, f64),
) -> bool {
    let mut taken = 0usize;
    while s.bary.step_fraction < 1.0 {
        let Some(w0) = m.budget.begin_sub_step(&mut taken, stats) else {
            return true;
        };
        let h = m.v1912_substep(s, dt, stats);
        if h > ROOTVSMALL {
            update(s, h);
        }
        s.age += h;
        if !m.hit_face(s, fates) {
            return false;
        }
        if m.budget.end_sub_step(w0, stats) {
            return true;
        }
    }
    true
}

//! One cloud step with the carrier acting on the parcels (v1912's `MPPICCloud::evolve`, reference
//! section 2.1/2.2): the carrier values the forces read, the linear track with every force on, the
//! per-cell momentum exchange gathered in a fixed order, and the place where the MPPIC correction
//! passes run after the linear track.
//!
//! Determinism: parcels move in parallel blocks, but each parcel's exchange with the carrier is
//! recorded (one [`Contribution`] per sub-step) and added to the cells afterwards in one serial
//! sweep, in v1912's order (`--compat v1912`: injection moves first, then the step's moves, each
//! in `origId` order) or in storage order (default mode). The sums are then the same whatever the
//! thread count. With `cellValueSourceCorrection on` a parcel reads the exchange of the parcels
//! moved before it, so that case moves the parcels one after the other, as v1912 does.

use crate::coarse::SizeSmoother;
use crate::foam::FoamResult;

use super::carrier::coupling::Sources;
pub use super::carrier::{CarrierField, CarrierState, Contribution, ParcelForces};
use super::motion::track::TrackStats;
use super::motion::{Fates, Motion, MoveScratch};
use super::parcels::Parcels;

/// Scratch space of [`evolve`], reused across steps.
#[derive(Default)]
pub struct EvolveScratch {
    /// Per-block contributions.
    pub(crate) blocks: Vec<Vec<Contribution>>,
    /// Start of each parcel's contributions in the concatenated list.
    offsets: Vec<usize>,
    flat: Vec<Contribution>,
    /// The motion's own scratch.
    pub moves: MoveScratch,
}

/// An error naming the first parcel (storage index, `origId`, cell and position) whose velocity or
/// position is not finite: the step has become non-physical.
pub fn check_finite(p: &Parcels) -> FoamResult<()> {
    for i in 0..p.len() {
        let (u, x) = (p.u[i], p.x[i]);
        if !(u.iter().all(|v| v.is_finite()) && x.iter().all(|v| v.is_finite())) {
            return Err(crate::foam::FoamError::msg(format!(
                "parcel {i} (origId {}, cell {}, position ({} {} {})) has velocity ({} {} {}): the \
                 cloud step is not physical (time step too large for the forces, or a diverging \
                 carrier); stopped, the time directories written so far are complete",
                p.orig_id[i], p.cell[i], x.x, x.y, x.z, u.x, u.y, u.z
            )));
        }
    }
    Ok(())
}

/// Adds the recorded contributions to `sources`: injection moves first, then the step's moves,
/// each in the parcel order `order` (storage indices; `None`: storage order). Within a parcel its
/// sub-steps are added in the order they happened.
pub fn gather(
    scratch: &mut EvolveScratch,
    n_parcels: usize,
    order: Option<&[usize]>,
    sources: &mut Sources,
) {
    gather_with(scratch, n_parcels, order, &mut |c| {
        sources.u_trans[c.cell as usize] += c.u_trans;
        sources.u_coeff[c.cell as usize] += c.u_coeff;
    });
}

/// [`gather`] with each contribution given to `add`, in the order `gather` adds them (coarse
/// graining routes them into the parcel's size class).
pub fn gather_with(
    scratch: &mut EvolveScratch,
    n_parcels: usize,
    order: Option<&[usize]>,
    add: &mut dyn FnMut(&Contribution),
) {
    // Storage order with no injection moves (the default mode records none): the blocks already
    // hold the sub-steps parcel after parcel, in order, so they are added as they stand.
    if order.is_none() && scratch.blocks.iter().flatten().all(|c| c.pass == 1) {
        scratch.blocks.iter().flatten().for_each(&mut *add);
        return;
    }
    scratch.flat.clear();
    for b in &scratch.blocks {
        scratch.flat.extend_from_slice(b);
    }
    scratch.offsets.clear();
    scratch.offsets.resize(n_parcels + 1, 0);
    for c in &scratch.flat {
        scratch.offsets[c.parcel as usize + 1] += 1;
    }
    for i in 0..n_parcels {
        scratch.offsets[i + 1] += scratch.offsets[i];
    }
    let flat = &scratch.flat;
    let offsets = &scratch.offsets;
    let mut add_parcel = |i: usize, pass: u8| {
        for c in &flat[offsets[i]..offsets[i + 1]] {
            if c.pass == pass {
                add(c);
            }
        }
    };
    for pass in 0..2u8 {
        match order {
            Some(o) => o.iter().for_each(|&i| add_parcel(i, pass)),
            None => (0..n_parcels).for_each(|i| add_parcel(i, pass)),
        }
    }
}

/// The hook of the MPPIC correction passes (damping, packing, isotropy; reference section 2.2,
/// steps 2-5), called once per step right after the linear track, with the forces switched off.
/// It may move parcels (`Motion::move_corrected`), change their velocities, and remove parcels by
/// setting `keep[i]` false; it must not touch `sources` (v1912 adds nothing to UTrans/UCoeff in
/// these passes).
pub struct CorrectionInput<'a, 't, 'm> {
    /// The motion (forces off in its own passes).
    pub motion: &'a mut Motion<'t, 'm>,
    /// The parcels after the linear track (leavers already removed).
    pub parcels: &'a mut Parcels,
    /// The step (s).
    pub dt: f64,
    /// The carrier values of this step.
    pub carrier: &'a CarrierState,
    /// Out: parcels to keep after the passes (filled by the passes when they move parcels).
    pub keep: &'a mut Vec<bool>,
    /// Fates of the passes' wall hits.
    pub fates: &'a mut Fates,
    /// Tracking counters.
    pub stats: &'a mut TrackStats,
    /// The motion's scratch.
    pub scratch: &'a mut MoveScratch,
    /// The coarse graining, if any (the passes then read the smoothed volume fraction).
    pub coarse: Option<&'a mut SizeSmoother>,
}

/// A correction pass: given the step's state after the linear track.
pub type CorrectionHook<'h> = dyn FnMut(&mut CorrectionInput) -> FoamResult<()> + 'h;

/// Everything a step's cloud evolution reads besides the parcels.
pub struct EvolveInput<'a> {
    /// The step (s).
    pub dt: f64,
    /// Parcels `n_old..` were injected in this step.
    pub n_old: usize,
    /// Time between injection and the end of the step, per injected parcel (s).
    pub since_inj: &'a [f64],
    /// v1912's list order (storage indices in `origId` order), for v1912's summation order; `None`
    /// in the default mode.
    pub order: Option<&'a [usize]>,
}

/// One cloud step after injection: resets the sources, moves every parcel with all forces
/// (`tpLinearTrack`), gathers the momentum exchange into `sources` in a fixed order (or, with
/// `classes`, into each parcel's size class of the coarse graining; `sources` stays zero then),
/// removes the parcels that left, runs the MPPIC correction passes (`corrections`), then scales the
/// sources by the relaxation coefficient `relax` (`scaleSources`).
#[allow(clippy::too_many_arguments)]
pub fn evolve(
    motion: &mut Motion,
    parcels: &mut Parcels,
    input: &EvolveInput,
    pf: &ParcelForces,
    relax: f64,
    sources: &mut Sources,
    mut classes: Option<&mut SizeSmoother>,
    corrections: Option<&mut CorrectionHook>,
    keep: &mut Vec<bool>,
    fates: &mut Fates,
    stats: &mut TrackStats,
    scratch: &mut EvolveScratch,
) -> FoamResult<()> {
    sources.reset();
    if pf.cell_value_source_correction && pf.coupled {
        motion.move_all_serial(
            parcels,
            input.dt,
            input.n_old,
            input.since_inj,
            input.order,
            pf,
            sources,
            keep,
            fates,
            stats,
            &mut scratch.moves,
        )?;
    } else {
        // The classes of the parcels as they are moved (contributions name their storage index).
        let route = pf.coupled && classes.as_ref().is_some_and(|c| c.smooths_sources());
        if route && let Some(c) = classes.as_deref_mut() {
            c.classify(&parcels.d);
        }
        motion.move_all_forced(
            parcels,
            input.dt,
            input.n_old,
            input.since_inj,
            pf,
            keep,
            fates,
            stats,
            &mut scratch.moves,
            &mut scratch.blocks,
        )?;
        if pf.coupled {
            // The order is of the parcels as they were moved (before leavers are removed).
            match classes.as_deref_mut().filter(|_| route) {
                Some(c) => gather_with(scratch, parcels.len(), input.order, &mut |x| {
                    c.add_parcel_source(x.parcel as usize, x.cell as usize, x.u_trans, x.u_coeff)
                }),
                None => gather(scratch, parcels.len(), input.order, sources),
            }
        }
    }
    check_finite(parcels)?;
    if keep.iter().any(|k| !k) {
        parcels.retain(keep);
    }
    // ---- MPPIC correction passes go here (damping, packing, isotropy; forces off). ----
    if let Some(hook) = corrections {
        keep.clear();
        let mut ci = CorrectionInput {
            motion,
            parcels,
            dt: input.dt,
            carrier: pf.carrier,
            keep,
            fates,
            stats,
            scratch: &mut scratch.moves,
            coarse: classes.as_deref_mut(),
        };
        hook(&mut ci)?;
        let CorrectionInput { parcels, keep, .. } = ci;
        check_finite(parcels)?;
        if keep.len() == parcels.len() && keep.iter().any(|k| !k) {
            parcels.retain(keep);
        }
    }
    if pf.coupled {
        sources.scale(relax);
        if let Some(c) = classes.filter(|c| c.smooths_sources()) {
            c.scale_sources(relax);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    type V3 = nalgebra::Vector3<f64>;

    #[test]
    fn a_nan_velocity_is_an_error_naming_the_parcel() {
        let mut p = Parcels::default();
        for (id, u) in [
            (7, V3::new(0.0, 0.0, -1.0)),
            (9, V3::new(f64::NAN, 0.0, 0.0)),
        ] {
            p.push(super::super::parcels::Parcel::test_at(3, u, id));
        }
        let e = check_finite(&p).unwrap_err().to_string();
        assert!(
            e.contains("parcel 1 (origId 9, cell 3") && e.contains("NaN"),
            "{e}"
        );
        p.u[1] = V3::zeros();
        assert!(check_finite(&p).is_ok());
    }

    #[test]
    fn gather_adds_injection_moves_first_then_in_the_given_order() {
        let c = |parcel: u32, pass: u8, cell: u32, x: f64| Contribution {
            parcel,
            pass,
            cell,
            u_trans: V3::new(x, 0.0, 0.0),
            u_coeff: x,
        };
        // Parcel 1 was injected in this step (pass 0 then 1); values whose sum depends on the
        // order: 1 + 1e-16 + 1e-16 differs from 1e-16 + 1e-16 + 1.
        let mut s = EvolveScratch {
            blocks: vec![
                vec![c(0, 1, 0, 1.0)],
                vec![c(1, 0, 0, 1e-16), c(1, 1, 0, 1e-16)],
            ],
            ..Default::default()
        };
        let mut src = Sources::new(1);
        gather(&mut s, 2, Some(&[1, 0]), &mut src);
        // Order: (1, pass 0), then pass 1 in order [1, 0]: 1e-16 + 1e-16 + 1.
        assert_eq!(src.u_coeff[0], (1e-16 + 1e-16) + 1.0);
        let mut src = Sources::new(1);
        gather(&mut s, 2, None, &mut src);
        // Pass 0 of parcel 1 first, then parcel 0's and parcel 1's pass-1 steps: 1e-16 + 1 + 1e-16.
        assert_eq!(src.u_coeff[0], (1e-16 + 1.0) + 1e-16);
        assert_eq!(src.u_trans[0].x, src.u_coeff[0]);
    }
}

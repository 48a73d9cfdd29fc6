//! Moving parcels through a time step: the drivers (every parcel, in parallel blocks or one after
//! the other, injected parcels, MPPIC correction passes), patch interactions and fates.
//!
//! Two velocity integrations, one [`Integrate`] each, chosen once for the run:
//! * [`exact::Exact`] (the default): each sub-step moves a parcel along the exact trajectory of
//!   its velocity equation, so a parcel under gravity alone lands exactly on its parabola; each
//!   parcel is moved once per step, injected parcels for the part of the step after their
//!   injection.
//! * [`v1912::V1912`] (`--compat v1912`): MPPICFoam v1912's `KinematicParcel::move` step for step
//!   (section 2.3 of `reference/mppicfoam-v1912.md`): move with the velocity at the start of the
//!   sub-step, then update it; parcels injected in a step are moved in the injection and again for
//!   the whole step.
//!
//! `coeffs.rs`: the velocity equation's coefficients (carrier values at the parcel and the force
//! sums); `sink.rs`: where the momentum exchange goes; `track.rs`: barycentric tracking;
//! `budget.rs`: the bound on a move's tracking work; `fates.rs`, `reduced.rs`.

pub mod budget;
mod coeffs;
pub mod exact;
mod fates;
mod reduced;
mod setup;
pub mod sink;
pub mod track;
pub mod v1912;

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::cloud::carrier::coupling::Sources;
use crate::cloud::carrier::{Contribution, ParcelForces};
use crate::cloud::parcels::Parcels;
use crate::cloud::settings::Interaction;
pub use crate::compat::Mode;
use crate::compat::Quirks;
use crate::foam::{FoamError, FoamResult};
use budget::WorkBudget;
use fates::FateEvent;
pub use fates::Fates;
pub use reduced::Reduced;
use reduced::is_constraint;
pub use setup::integration_for;
use sink::{Live, Record, Sink};
use track::{Bary, TrackStats, Tracker, rebound};

/// What one parcel's move reads and changes, copied out of the [`Parcels`] arrays so that parcels
/// can move independently (in parallel).
#[derive(Clone, Copy, Debug)]
pub struct MoveState {
    /// Tracking state.
    pub bary: Bary,
    /// Velocity (m/s).
    pub u: Vector3<f64>,
    /// Age (s).
    pub age: f64,
    /// Active (false once stuck).
    pub active: bool,
    /// Density (kg/m^3).
    pub rho: f64,
    /// Parcel mass, nParticle times the particle mass (kg).
    pub mass: f64,
    /// Kept after the move (false once escaped).
    pub keep: bool,
    /// Position after the move (m).
    pub x: Vector3<f64>,
    /// Diameter (m).
    pub d: f64,
    /// Particles in the parcel.
    pub n_particle: f64,
}

/// Parcels per fate block: the fates of a block's parcels are summed in parcel order, and the
/// blocks' sums added in block order, so results do not depend on how the work is spread over
/// threads (this size is part of the summation order: changing it changes escaped-mass bits).
const CHUNK: usize = 1024;

/// Parcels moved per parallel work item (a divisor of [`CHUNK`]): items log their fates, which
/// are replayed into their block's counters in order.
const ITEM: usize = 256;

/// Scratch space of [`Motion::move_all`], reused across steps.
#[derive(Default)]
pub struct MoveScratch {
    states: Vec<MoveState>,
    fates: Vec<Fates>,
    stats: Vec<TrackStats>,
    /// Counters of one fate block while the items' logs are replayed.
    block: Fates,
    /// `move_corrected`: velocities (m/s) and ages (s) before the pass.
    u_old: Vec<Vector3<f64>>,
    age_old: Vec<f64>,
}

/// The velocity integration of a parcel's move: the default mode's exact one ([`exact::Exact`])
/// or v1912's explicit sub-steps ([`v1912::V1912`]), chosen once for the run
/// ([`integration_for`]). Each returns false once the parcel has left the domain.
pub trait Integrate: Sync {
    /// Moves `s` for `dt` (s) with the non-coupled acceleration alone ([`Motion::gravity`]).
    fn free(
        &self,
        m: &Motion,
        s: &mut MoveState,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
    ) -> bool;

    /// Moves `s` for `dt` (s) with the forces of `pf`, the momentum exchange into `sink`.
    #[allow(clippy::too_many_arguments)]
    fn forced(
        &self,
        m: &Motion,
        pf: &ParcelForces,
        s: &mut MoveState,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
        sink: &mut dyn Sink,
    ) -> bool;
}

/// What the motion needs besides the parcels: the tracker, the per-patch interactions and the
/// carrier properties the forces use.
pub struct Motion<'t, 'm> {
    /// The tracker of the mesh.
    pub tracker: &'t Tracker<'m>,
    /// Interaction per patch.
    pub interaction: Vec<Interaction>,
    /// Wall patches.
    pub is_wall: Vec<bool>,
    /// `maxCo`.
    pub max_co: f64,
    /// Length scale of each cell, cbrt(V) (m).
    pub cell_length: Vec<f64>,
    /// Gravity (m/s^2), if the gravity force is on.
    pub gravity: Option<Vector3<f64>>,
    /// Carrier density (kg/m^3), uniform while the carrier is frozen.
    pub rho_c: f64,
    /// The velocity integration ([`integration_for`] the run's quirks).
    pub integration: &'static dyn Integrate,
    /// The v1912 behaviours of the run mode (injection moves).
    pub quirks: Quirks,
    /// The reduced directions of a 2-D (or 1-D) mesh, `None` in 3-D.
    pub reduced: Option<Reduced>,
    /// The bound on each move's tracking work (see [`budget`]).
    pub budget: WorkBudget,
}

impl<'t, 'm> Motion<'t, 'm> {
    /// The acceleration of a parcel of density `rho_p` from the non-coupled forces (m/s^2).
    fn accel(&self, rho_p: f64) -> Vector3<f64> {
        match self.gravity {
            Some(g) => g * (1.0 - self.rho_c / rho_p),
            None => Vector3::zeros(),
        }
    }

    /// `v` without its unsolved components (unchanged in 3-D).
    pub fn constrain_direction(&self, v: Vector3<f64>) -> Vector3<f64> {
        match &self.reduced {
            Some(r) => r.constrain_direction(v),
            None => v,
        }
    }

    /// `x` (m) on the mesh centre plane (unchanged in 3-D).
    pub fn constrain_to_centre(&self, x: Vector3<f64>) -> Vector3<f64> {
        match &self.reduced {
            Some(r) => r.constrain_to_centre(x),
            None => x,
        }
    }

    /// The parcel's deviation from the mesh centre plane (m): zero in 3-D (`deviationFromMeshCentre`).
    fn deviation(&self, b: &Bary) -> Vector3<f64> {
        match &self.reduced {
            Some(r) => {
                let x = self.tracker.position(b);
                x - r.constrain_to_centre(x)
            }
            None => Vector3::zeros(),
        }
    }

    /// Applies a boundary hit to velocity `u`: returns `(keep, active, new velocity)`, counting fates.
    fn hit_patch(
        &self,
        patch: usize,
        normal: Vector3<f64>,
        u: Vector3<f64>,
        mass: f64,
        fates: &mut Fates,
    ) -> (bool, bool, Vector3<f64>) {
        let mesh = self.tracker.mesh();
        let kind = mesh.patches.get(patch).map_or("patch", |p| p.kind.as_str());
        if kind != "wall" && !is_constraint(kind) {
            fates.count(FateEvent::System(mass));
        }
        match self
            .interaction
            .get(patch)
            .copied()
            .unwrap_or(Interaction::None)
        {
            Interaction::Rebound { e, mu } => (true, true, rebound(u, normal, e, mu)),
            Interaction::Stick => {
                fates.count(FateEvent::Stick(patch, mass));
                (true, false, Vector3::zeros())
            }
            Interaction::Escape => {
                fates.count(FateEvent::Escape(patch, mass));
                (false, false, Vector3::zeros())
            }
            Interaction::None => match kind {
                "symmetry" | "symmetryPlane" => (true, true, u - 2.0 * u.dot(&normal) * normal),
                "wall" => (true, true, u),
                _ => {
                    fates.count(FateEvent::Escape(patch, mass));
                    (false, false, u)
                }
            },
        }
    }

    /// True if parcels pass through patch `patch` when it is one side of a cyclic pair: no patch
    /// interaction is set on it (a `localInteraction` entry that names it applies instead, as
    /// v1912's `LocalInteraction::correct` does before the cyclic transfer).
    fn passes(&self, patch: usize) -> bool {
        matches!(
            self.interaction
                .get(patch)
                .copied()
                .unwrap_or(Interaction::None),
            Interaction::None
        )
    }

    /// Tracks the parcel along `chord` (m), standing for step fraction `fraction`, across internal
    /// faces and the cyclic pairs parcels pass (the rest of the chord goes on from the coupled
    /// face, so the path is that of an unbounded domain): returns the fraction of `chord` not done
    /// (0 when done; otherwise the parcel stands on a boundary face to be hit).
    fn track_chord(
        &self,
        b: &mut Bary,
        chord: Vector3<f64>,
        fraction: f64,
        stats: &mut TrackStats,
    ) -> f64 {
        let mut r = self.tracker.track(b, chord, fraction, stats);
        while r > 0.0
            && self.tracker.on_coupled_face(b)
            && self.passes(
                b.face
                    .and_then(|f| self.tracker.patch_of_face(f))
                    .unwrap_or(usize::MAX),
            )
        {
            self.tracker.cross_coupled_face(b);
            r *= self.tracker.track(b, r * chord, r * fraction, stats);
        }
        r
    }

    /// The move state of parcel `i`, from step fraction 0.
    pub fn state(p: &Parcels, i: usize) -> MoveState {
        MoveState {
            bary: Bary {
                coords: p.coords[i],
                cell: p.cell[i],
                tet_face: p.tet_face[i],
                tet_pt: p.tet_pt[i],
                face: None,
                step_fraction: 0.0,
            },
            u: p.u[i],
            age: p.age[i],
            active: p.active[i],
            rho: p.rho[i],
            mass: p.parcel_mass(i),
            keep: true,
            x: p.x[i],
            d: p.d[i],
            n_particle: p.n_particle[i],
        }
    }

    /// Stores a move state back into parcel `i` (with its position).
    fn store(&self, p: &mut Parcels, i: usize, s: &MoveState) {
        p.coords[i] = s.bary.coords;
        p.cell[i] = s.bary.cell;
        p.tet_face[i] = s.bary.tet_face;
        p.tet_pt[i] = s.bary.tet_pt;
        p.x[i] = s.x;
        p.u[i] = s.u;
        p.age[i] = s.age;
        p.active[i] = s.active;
    }

    /// Moves parcel `i` for `trackTime` `dt` (s), from step fraction `sf0` (v1912 mode; 0 for a normal
    /// move). Returns false if the parcel leaves the domain; errs, leaving the parcel as it was, if
    /// the move is beyond the work bound of [`budget`].
    #[allow(clippy::too_many_arguments)]
    pub fn move_parcel(
        &self,
        p: &mut Parcels,
        i: usize,
        dt: f64,
        sf0: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
    ) -> FoamResult<bool> {
        self.budget.start(1, self.cell_length.len());
        let mut s = Self::state(p, i);
        s.bary.step_fraction = sf0;
        let mut own = TrackStats::default();
        self.move_state(&mut s, dt, fates, &mut own);
        *stats += own;
        if self.budget.beyond(own.work()) {
            return Err(self.overload(p, dt));
        }
        self.store(p, i, &s);
        Ok(s.keep)
    }

    /// The error of a move beyond its work bound, from the parcels `p` as they were at its start.
    fn overload(&self, p: &Parcels, dt: f64) -> FoamError {
        self.budget.error(p, dt, &self.cell_length, self.max_co)
    }

    /// Moves one parcel for `trackTime` `dt` (s) from its step fraction; sets `s.keep` to false if
    /// it leaves the domain.
    pub fn move_state(
        &self,
        s: &mut MoveState,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
    ) {
        s.keep = self.integration.free(self, s, dt, fates, stats);
        s.x = self.tracker.position(&s.bary);
    }

    /// Moves all parcels through a step of `dt` (s). Parcels `n_old..` were injected in this step,
    /// `since_inj[k]` (s) before its end for parcel `n_old + k`: in v1912 mode they make v1912's
    /// injection move first (trackTime `since_inj` from step fraction `(dt - since_inj)/dt`), then
    /// the step's move like every parcel; in the default mode they move for `since_inj` only.
    /// Sets `keep[i]` false for parcels that left, adds the fates and tracking counters. The result
    /// does not depend on the number of threads. Errs, leaving the parcels as they were (the
    /// counters have the work done), if the move is beyond the work bound of [`budget`].
    #[allow(clippy::too_many_arguments)]
    pub fn move_all(
        &self,
        p: &mut Parcels,
        dt: f64,
        n_old: usize,
        since_inj: &[f64],
        keep: &mut Vec<bool>,
        fates: &mut Fates,
        stats: &mut TrackStats,
        scratch: &mut MoveScratch,
    ) -> FoamResult<()> {
        let n = p.len();
        self.budget.start(n, self.cell_length.len());
        scratch.states.clear();
        scratch.states.extend((0..n).map(|i| Self::state(p, i)));
        let n_items = n.div_ceil(ITEM);
        Self::prepare_items(scratch, n_items);
        let work =
            |(c, ((states, f), st)): (usize, ((&mut [MoveState], &mut Fates), &mut TrackStats))| {
                for (k, s) in states.iter_mut().enumerate() {
                    if self.budget.exhausted() {
                        break;
                    }
                    let i = c * ITEM + k;
                    let mut track_time = dt;
                    if i >= n_old {
                        let tt = since_inj[i - n_old];
                        if self.quirks.injection_double_move {
                            s.bary.step_fraction = (dt - tt) / dt;
                            self.move_state(s, tt, f, st);
                            if !s.keep {
                                continue;
                            }
                            s.bary.step_fraction = 0.0;
                        } else {
                            track_time = tt;
                        }
                    }
                    self.move_state(s, track_time, f, st);
                }
            };
        scratch
            .states
            .par_chunks_mut(ITEM)
            .zip(scratch.fates.par_iter_mut())
            .zip(scratch.stats.par_iter_mut())
            .enumerate()
            .for_each(work);
        if self.budget.beyond(budget::total_work(&scratch.stats)) {
            scratch.stats.iter().for_each(|st| *stats += *st);
            return Err(self.overload(p, dt));
        }
        self.finish_moves(p, keep, fates, stats, scratch);
        Ok(())
    }

    /// One logging fate recorder and one counter set per work item.
    fn prepare_items(scratch: &mut MoveScratch, n_items: usize) {
        scratch.fates.truncate(n_items);
        scratch.fates.iter_mut().for_each(Fates::clear);
        scratch.fates.resize_with(n_items, Fates::logging);
        scratch.stats.clear();
        scratch.stats.resize(n_items, TrackStats::default());
    }

    /// An MPPIC correction pass (v1912's `tpCorrectTrack`): every parcel moves for `dt` (s) with
    /// the velocity `u_correct[i]` (m/s) alone, forces off (gravity is switched off for the pass),
    /// with the usual sub-steps and patch interactions applied to that temporary velocity; its
    /// velocity then becomes the old one plus the step fraction done times the correction, and its
    /// age is restored. `u_correct` is also stored as the parcels' `UCorrect`. `keep`, `fates`,
    /// `stats` as in [`Motion::move_all`]; errs as it does (the message then names the parcels'
    /// correction velocities).
    #[allow(clippy::too_many_arguments)]
    pub fn move_corrected(
        &mut self,
        p: &mut Parcels,
        dt: f64,
        u_correct: &[Vector3<f64>],
        keep: &mut Vec<bool>,
        fates: &mut Fates,
        stats: &mut TrackStats,
        scratch: &mut MoveScratch,
    ) -> FoamResult<()> {
        // The old velocities and ages are kept in the scratch (no allocation per pass).
        let mut u_old = std::mem::take(&mut scratch.u_old);
        let mut age_old = std::mem::take(&mut scratch.age_old);
        u_old.clone_from(&p.u);
        age_old.clone_from(&p.age);
        p.u.copy_from_slice(u_correct);
        let gravity = self.gravity.take();
        let moved = self.move_all(p, dt, p.len(), &[], keep, fates, stats, scratch);
        self.gravity = gravity;
        if let Err(e) = moved {
            p.u.clone_from(&u_old);
            scratch.u_old = u_old;
            scratch.age_old = age_old;
            return Err(e);
        }
        for (i, s) in scratch.states.iter().enumerate() {
            // The pass starts every parcel at step fraction 0 (v1912's Cloud::move resets it).
            p.u[i] = u_old[i] + u_correct[i] * s.bary.step_fraction;
            p.age[i] = age_old[i];
        }
        scratch.u_old = u_old;
        scratch.age_old = age_old;
        p.u_correct.copy_from_slice(u_correct);
        Ok(())
    }

    /// v1912's `hitFace` for a parcel standing on a face: crosses an internal face, applies the patch
    /// interaction on a boundary face. Returns false if the parcel leaves the domain.
    fn hit_face(&self, s: &mut MoveState, fates: &mut Fates) -> bool {
        let b = &mut s.bary;
        let Some(face) = b.face else {
            return true;
        };
        if self.tracker.on_internal_face(b) {
            self.tracker.cross_internal_face(b);
            return true;
        }
        let patch = self.tracker.patch_of_face(face).unwrap_or(usize::MAX);
        if self.passes(patch) && self.tracker.on_coupled_face(b) {
            // v1912: a cyclic is a constraint type (no "system" escape), the interaction model
            // does nothing there (`correct` false), and `hitCyclicPatch` moves the parcel across.
            self.tracker.cross_coupled_face(b);
            return true;
        }
        let n = self.tracker.tri_normal(b);
        let (keep, active, u) = self.hit_patch(patch, n, s.u, s.mass, fates);
        s.u = u;
        s.active = active;
        keep
    }
}

/// One parallel work item of [`Motion::move_all_forced`]: block index, its states, fates, counters
/// and contributions.
type ForcedItem<'a> = (
    usize,
    (
        ((&'a mut [MoveState], &'a mut Fates), &'a mut TrackStats),
        &'a mut Vec<Contribution>,
    ),
);

impl Motion<'_, '_> {
    fn move_state_forced(
        &self,
        pf: &ParcelForces,
        s: &mut MoveState,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
        sink: &mut dyn Sink,
    ) {
        s.keep = self.integration.forced(self, pf, s, dt, fates, stats, sink);
        s.x = self.tracker.position(&s.bary);
    }

    /// Moves all parcels through a step of `dt` (s) with the forces of `pf`, as
    /// [`Motion::move_all`] does without them (same injection handling, same parallel blocks), and
    /// records each sub-step's momentum exchange in `blocks` (one list per block of parcels, in
    /// the order the sub-steps happened) when the cloud is coupled. Errs as [`Motion::move_all`].
    #[allow(clippy::too_many_arguments)]
    pub fn move_all_forced(
        &self,
        p: &mut Parcels,
        dt: f64,
        n_old: usize,
        since_inj: &[f64],
        pf: &ParcelForces,
        keep: &mut Vec<bool>,
        fates: &mut Fates,
        stats: &mut TrackStats,
        scratch: &mut MoveScratch,
        blocks: &mut Vec<Vec<Contribution>>,
    ) -> FoamResult<()> {
        let n = p.len();
        self.budget.start(n, self.cell_length.len());
        scratch.states.clear();
        scratch.states.extend((0..n).map(|i| Self::state(p, i)));
        let n_items = n.div_ceil(ITEM);
        Self::prepare_items(scratch, n_items);
        blocks.resize_with(n_items, Vec::new);
        blocks.truncate(n_items);
        blocks.iter_mut().for_each(Vec::clear);
        let work = |(c, (((states, f), st), out)): ForcedItem| {
            for (k, s) in states.iter_mut().enumerate() {
                if self.budget.exhausted() {
                    break;
                }
                let i = c * ITEM + k;
                let mut track_time = dt;
                if i >= n_old {
                    let tt = since_inj[i - n_old];
                    if self.quirks.injection_double_move {
                        s.bary.step_fraction = (dt - tt) / dt;
                        let mut sink = Record {
                            parcel: i as u32,
                            pass: 0,
                            out: &mut *out,
                        };
                        self.move_state_forced(pf, s, tt, f, st, &mut sink);
                        if !s.keep {
                            continue;
                        }
                        s.bary.step_fraction = 0.0;
                    } else {
                        track_time = tt;
                    }
                }
                let mut sink = Record {
                    parcel: i as u32,
                    pass: 1,
                    out: &mut *out,
                };
                self.move_state_forced(pf, s, track_time, f, st, &mut sink);
            }
        };
        scratch
            .states
            .par_chunks_mut(ITEM)
            .zip(scratch.fates.par_iter_mut())
            .zip(scratch.stats.par_iter_mut())
            .zip(blocks.par_iter_mut())
            .enumerate()
            .for_each(work);
        if self.budget.beyond(budget::total_work(&scratch.stats)) {
            scratch.stats.iter().for_each(|st| *stats += *st);
            return Err(self.overload(p, dt));
        }
        if !pf.coupled {
            blocks.iter_mut().for_each(Vec::clear);
        }
        self.finish_moves(p, keep, fates, stats, scratch);
        Ok(())
    }

    /// As [`Motion::move_all_forced`], one parcel after the other, adding the exchange straight
    /// into `sources` so that `cellValueSourceCorrection` sees the exchange of the parcels moved
    /// before (v1912: injection moves in injection order, then every parcel in `order`, storage
    /// order if `None`). Errs as [`Motion::move_all`].
    #[allow(clippy::too_many_arguments)]
    pub fn move_all_serial(
        &self,
        p: &mut Parcels,
        dt: f64,
        n_old: usize,
        since_inj: &[f64],
        order: Option<&[usize]>,
        pf: &ParcelForces,
        sources: &mut Sources,
        keep: &mut Vec<bool>,
        fates: &mut Fates,
        stats: &mut TrackStats,
        scratch: &mut MoveScratch,
    ) -> FoamResult<()> {
        let n = p.len();
        self.budget.start(n, self.cell_length.len());
        let work0 = stats.work();
        scratch.states.clear();
        scratch.states.extend((0..n).map(|i| Self::state(p, i)));
        let mut sink = Live(sources);
        let mut track_time = vec![dt; n];
        for i in n_old..n {
            let tt = since_inj[i - n_old];
            let s = &mut scratch.states[i];
            if self.budget.exhausted() {
                break;
            }
            if self.quirks.injection_double_move {
                s.bary.step_fraction = (dt - tt) / dt;
                self.move_state_forced(pf, s, tt, fates, stats, &mut sink);
                s.bary.step_fraction = 0.0;
            } else {
                track_time[i] = tt;
            }
        }
        let mut one = |i: usize| {
            let s = &mut scratch.states[i];
            if s.keep && !self.budget.exhausted() {
                self.move_state_forced(pf, s, track_time[i], fates, stats, &mut sink);
            }
        };
        match order {
            Some(o) => o.iter().for_each(|&i| one(i)),
            None => (0..n).for_each(one),
        }
        if self.budget.beyond(stats.work() - work0) {
            return Err(self.overload(p, dt));
        }
        scratch.fates.clear();
        scratch.stats.clear();
        self.finish_moves(
            p,
            keep,
            &mut Fates::new(0),
            &mut TrackStats::default(),
            scratch,
        );
        Ok(())
    }

    /// Stores the moved states back and adds the blocks' fates and counters.
    fn finish_moves(
        &self,
        p: &mut Parcels,
        keep: &mut Vec<bool>,
        fates: &mut Fates,
        stats: &mut TrackStats,
        scratch: &mut MoveScratch,
    ) {
        keep.clear();
        keep.extend(scratch.states.iter().map(|s| s.keep));
        for (i, s) in scratch.states.iter().enumerate() {
            self.store(p, i, s);
        }
        // Each fate block's items replayed in order, then the blocks added in order: the same
        // sums as one sequential pass per block.
        let n_patches = fates.n_escape.len();
        if scratch.block.n_escape.len() != n_patches {
            scratch.block = Fates::new(n_patches);
        }
        for items in scratch.fates.chunks(CHUNK / ITEM) {
            scratch.block.clear();
            for f in items {
                scratch.block.replay(f);
            }
            fates.add(&scratch.block);
        }
        for st in &scratch.stats {
            *stats += *st;
        }
    }
}

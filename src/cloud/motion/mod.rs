//! Moving parcels through a time step: sub-stepping, forces, velocity integration and walls.
//!
//! Two modes:
//! * [`Mode::Accurate`] (the default): each sub-step moves a parcel along the exact trajectory of
//!   constant acceleration, `s = U h + a h^2 / 2`, `U += a h`, so a parcel under gravity alone lands
//!   exactly on its parabola; each parcel is moved once per step, injected parcels for the part of the
//!   step after their injection.
//! * [`Mode::V1912`]: MPPICFoam v1912's `KinematicParcel::move` step for step (section 2.3 of
//!   `reference/mppicfoam-v1912.md`): move with the velocity at the start of the sub-step, then update
//!   it; parcels injected in a step are moved in the injection and again for the whole step.

pub mod budget;
pub mod track;

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::foam::{FoamError, FoamResult};
use crate::mesh::PolyMesh;

use crate::cloud::carrier::coupling::Sources;
use crate::cloud::carrier::{Contribution, ParcelForces};
use crate::cloud::forces::{DragInput, ForceModel};
use crate::cloud::parcels::Parcels;
use crate::cloud::settings::{CloudSettings, Force, Integration, Interaction, PatchInteraction};
use budget::WorkBudget;
use track::{Bary, TrackStats, Tracker, rebound};

pub use crate::compat::Mode;
use crate::compat::Quirks;
use crate::constants::{ROOTVSMALL, SMALL};

/// The solution directions of a reduced-dimension (2-D or 1-D) mesh, as v1912's `polyMesh::solutionD`
/// finds them, and the mesh centre plane parcels are kept on.
///
/// A direction is not solved when the summed component magnitudes of the `empty` patches' face area
/// vectors, normalised, exceed 1e-6 in it. v1912 then (`meshTools::constrainDirection`,
/// `constrainToMeshCentre`) zeroes that velocity component after every velocity update and at
/// injection, puts injected points on the centre plane, and subtracts each parcel's deviation from
/// that plane from its next displacement, so parcels never reach the `empty` faces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reduced {
    /// True for each solved direction (x, y, z).
    pub solved: [bool; 3],
    /// Midpoint of the mesh's bounding box (m); its unsolved components are the centre plane.
    pub centre: Vector3<f64>,
}

impl Reduced {
    /// The reduced directions of `mesh`, `None` for a 3-D mesh. Wedge (axisymmetric) meshes are
    /// refused: v1912 stops with "Hitting a wedge patch should not be possible" when a parcel meets
    /// a wedge patch, and coarsefoam does not implement axisymmetric parcel tracking either.
    pub fn from_mesh(mesh: &PolyMesh) -> FoamResult<Option<Reduced>> {
        if let Some(p) = mesh.patches.iter().find(|p| p.kind == "wedge") {
            return Err(FoamError::msg(format!(
                "patch '{}' is a wedge: parcels on axisymmetric (wedge) meshes are not supported \
                 (v1912 stops when a parcel meets a wedge patch); use a 3-D sector or a 2-D planar \
                 mesh with empty front and back patches",
                p.name
            )));
        }
        let mut dir = Vector3::<f64>::zeros();
        let mut n_empty = 0;
        for p in mesh.patches.iter().filter(|p| p.kind == "empty") {
            n_empty += 1;
            for f in p.start..p.start + p.size {
                let pts = mesh.faces.get(f);
                // Face area vector: half the sum of the edge cross products (exact for planar faces).
                let mut a = Vector3::zeros();
                for (k, &i) in pts.iter().enumerate() {
                    let j = pts[(k + 1) % pts.len()];
                    a += mesh.points[i].cross(&mesh.points[j]);
                }
                dir += (0.5 * a).abs();
            }
        }
        let m = dir.norm();
        if n_empty == 0 || m == 0.0 {
            return Ok(None);
        }
        let solved = [0, 1, 2].map(|c| dir[c] / m <= 1e-6);
        if solved == [true; 3] {
            return Ok(None);
        }
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in &mesh.points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        Ok(Some(Reduced {
            solved,
            centre: 0.5 * (lo + hi),
        }))
    }

    /// Number of solved directions.
    pub fn n_solved(&self) -> usize {
        self.solved.iter().filter(|&&s| s).count()
    }

    /// `v` with its unsolved components set to zero (`constrainDirection`).
    pub fn constrain_direction(&self, mut v: Vector3<f64>) -> Vector3<f64> {
        for c in 0..3 {
            if !self.solved[c] {
                v[c] = 0.0;
            }
        }
        v
    }

    /// `x` (m) moved onto the centre plane (`constrainToMeshCentre`).
    pub fn constrain_to_centre(&self, mut x: Vector3<f64>) -> Vector3<f64> {
        for c in 0..3 {
            if !self.solved[c] {
                x[c] = self.centre[c];
            }
        }
        x
    }
}

/// OpenFOAM's constraint patch types (`polyPatch::constraintType`).
fn is_constraint(kind: &str) -> bool {
    matches!(
        kind,
        "empty"
            | "symmetry"
            | "symmetryPlane"
            | "wedge"
            | "cyclic"
            | "cyclicAMI"
            | "cyclicACMI"
            | "cyclicSlip"
            | "processor"
            | "processorCyclic"
            | "nonuniformTransformCyclic"
    )
}

/// Per-patch parcel fates, as MPPICFoam counts them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Fates {
    /// Parcels escaped through each patch.
    pub n_escape: Vec<u64>,
    /// Mass escaped through each patch (kg).
    pub mass_escape: Vec<f64>,
    /// Parcels stuck on each patch.
    pub n_stick: Vec<u64>,
    /// Mass stuck on each patch (kg).
    pub mass_stick: Vec<f64>,
    /// v1912's "system" escapes: every hit of a patch that is neither a wall nor a constraint
    /// (empty, symmetry, cyclic, ...) counts, whatever the interaction then does (v1912's
    /// `KinematicParcel::hitPatch`; its `localInteraction` escapes on walls do not count here).
    pub system_escape: u64,
    /// Mass of those hits (kg).
    pub system_escape_mass: f64,
    /// When set, the counts go here as events (in the order they happen) instead of into the
    /// counters: a parallel work item's events are replayed into its block's counters in order
    /// ([`Fates::replay`]), so the sums do not depend on how the blocks are split.
    log: Option<Vec<FateEvent>>,
}

/// One counted fate (see [`Fates::replay`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum FateEvent {
    /// A hit of a patch that is neither a wall nor a constraint, of the parcel mass (kg).
    System(f64),
    /// Stuck on the patch, with the mass (kg).
    Stick(usize, f64),
    /// Escaped through the patch, with the mass (kg).
    Escape(usize, f64),
}

impl Fates {
    /// Counters that record their events only (see [`Fates::replay`]).
    fn logging() -> Fates {
        Fates {
            log: Some(Vec::new()),
            ..Fates::default()
        }
    }

    /// Counts one event (into the log, if logging).
    #[inline]
    fn count(&mut self, e: FateEvent) {
        if let Some(log) = &mut self.log {
            log.push(e);
            return;
        }
        match e {
            FateEvent::System(m) => {
                self.system_escape += 1;
                self.system_escape_mass += m;
            }
            FateEvent::Stick(p, m) => {
                self.n_stick[p] += 1;
                self.mass_stick[p] += m;
            }
            FateEvent::Escape(p, m) => {
                if let Some(n) = self.n_escape.get_mut(p) {
                    *n += 1;
                    self.mass_escape[p] += m;
                }
            }
        }
    }

    /// Counts the events `other` logged, in their order.
    fn replay(&mut self, other: &Fates) {
        for &e in other.log.iter().flatten() {
            self.count(e);
        }
    }

    /// Zero counters for `n` patches.
    pub fn new(n: usize) -> Fates {
        Fates {
            n_escape: vec![0; n],
            mass_escape: vec![0.0; n],
            n_stick: vec![0; n],
            mass_stick: vec![0.0; n],
            system_escape: 0,
            system_escape_mass: 0.0,
            log: None,
        }
    }

    /// Parcels removed on any patch (by an `escape` interaction or by the generic patch rule).
    pub fn removed(&self) -> u64 {
        self.n_escape.iter().sum::<u64>()
    }

    /// Adds `other`'s counters to these (same patches).
    pub fn add(&mut self, other: &Fates) {
        for (a, b) in self.n_escape.iter_mut().zip(&other.n_escape) {
            *a += b;
        }
        for (a, b) in self.mass_escape.iter_mut().zip(&other.mass_escape) {
            *a += b;
        }
        for (a, b) in self.n_stick.iter_mut().zip(&other.n_stick) {
            *a += b;
        }
        for (a, b) in self.mass_stick.iter_mut().zip(&other.mass_stick) {
            *a += b;
        }
        self.system_escape += other.system_escape;
        self.system_escape_mass += other.system_escape_mass;
    }

    /// Sets every counter to zero.
    pub fn clear(&mut self) {
        self.n_escape.iter_mut().for_each(|v| *v = 0);
        self.mass_escape.iter_mut().for_each(|v| *v = 0.0);
        self.n_stick.iter_mut().for_each(|v| *v = 0);
        self.mass_stick.iter_mut().for_each(|v| *v = 0.0);
        self.system_escape = 0;
        self.system_escape_mass = 0.0;
        if let Some(log) = &mut self.log {
            log.clear();
        }
    }
}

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
    /// The v1912 behaviours of the run mode (integration, injection moves).
    pub quirks: Quirks,
    /// The reduced directions of a 2-D (or 1-D) mesh, `None` in 3-D.
    pub reduced: Option<Reduced>,
    /// The bound on each move's tracking work (see [`budget`]).
    pub budget: WorkBudget,
}

impl<'t, 'm> Motion<'t, 'm> {
    /// Prepares the motion of a cloud on the tracker's mesh (refuses wedge meshes, see
    /// [`Reduced::from_mesh`]).
    pub fn new(
        tracker: &'t Tracker<'m>,
        cell_volumes: &[f64],
        settings: &CloudSettings,
        g: Vector3<f64>,
        rho_c: f64,
        mode: Mode,
    ) -> FoamResult<Self> {
        let mesh = tracker.mesh();
        let is_wall: Vec<bool> = mesh.patches.iter().map(|p| p.kind == "wall").collect();
        let interaction = mesh
            .patches
            .iter()
            .zip(&is_wall)
            .map(|(p, &w)| match &settings.interaction {
                PatchInteraction::None => Interaction::None,
                pi => pi.for_patch(&p.name, w),
            })
            .collect();
        Ok(Motion {
            tracker,
            interaction,
            is_wall,
            max_co: settings.max_co,
            cell_length: cell_volumes.iter().map(|v| v.cbrt()).collect(),
            gravity: settings.forces.contains(&Force::Gravity).then_some(g),
            rho_c,
            quirks: mode.quirks(),
            reduced: Reduced::from_mesh(mesh)?,
            budget: WorkBudget::default(),
        })
    }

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
        s.keep = if self.quirks.explicit_sub_steps {
            self.move_v1912(s, dt, fates, stats)
        } else {
            self.move_accurate(s, dt, fates, stats)
        };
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
        let n = self.tracker.tri_normal(b);
        let (keep, active, u) = self.hit_patch(patch, n, s.u, s.mass, fates);
        s.u = u;
        s.active = active;
        keep
    }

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

    /// v1912's `KinematicParcel::move` with `stepFraction` starting at `s.bary.step_fraction`.
    fn move_v1912(
        &self,
        s: &mut MoveState,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
    ) -> bool {
        let a = self.accel(s.rho);
        let mut taken = 0usize;
        while s.bary.step_fraction < 1.0 {
            let Some(w0) = self.budget.begin_sub_step(&mut taken, stats) else {
                return true;
            };
            let h = self.v1912_substep(s, dt, stats);
            if h > ROOTVSMALL {
                // Euler with no coupled force: dtEff = dt, U += a dt; then v1912's calc projects
                // the new velocity on the solution directions.
                s.u = self.constrain_direction(s.u + a * h);
            }
            s.age += h;
            if !self.hit_face(s, fates) {
                return false;
            }
            if self.budget.end_sub_step(w0, stats) {
                return true;
            }
        }
        true
    }

    /// Exact constant-acceleration sub-steps; a wall hit at a fraction of the chord is taken at that
    /// fraction of the sub-step. On a reduced mesh the velocity and acceleration are projected on the
    /// solution directions and the deviation from the centre plane is removed from each chord.
    fn move_accurate(
        &self,
        s: &mut MoveState,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
    ) -> bool {
        let a = self.constrain_direction(self.accel(s.rho));
        let mut t = 0.0;
        let mut taken = 0usize;
        while dt - t > 1e-12 * dt {
            let Some(w0) = self.budget.begin_sub_step(&mut taken, stats) else {
                return true;
            };
            let mut h = dt - t;
            let u = self.constrain_direction(s.u);
            if !s.active {
                s.age += h;
                break;
            }
            let l = self.cell_length[s.bary.cell];
            // Limit the sub-step so the chord crosses at most maxCo of a cell.
            for _ in 0..3 {
                let chord = u * h + 0.5 * h * h * a;
                let ls = chord.norm();
                if ls <= self.max_co * l {
                    break;
                }
                h *= self.max_co * l / ls;
            }
            let chord = u * h + 0.5 * h * h * a - self.deviation(&s.bary);
            let r = self.tracker.track(&mut s.bary, chord, h / dt, stats);
            let done = if r == 0.0 { h } else { (1.0 - r) * h };
            t += done;
            s.age += done;
            s.u = u + a * done;
            if r > 0.0 && !self.hit_face(s, fates) {
                return false;
            }
            if self.budget.end_sub_step(w0, stats) {
                return true;
            }
        }
        true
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

/// Where a parcel's momentum exchange goes, sub-step by sub-step.
trait Sink {
    /// Adds one sub-step's exchange (already multiplied by nParticle) in `cell`.
    fn add(&mut self, cell: usize, u_trans: Vector3<f64>, u_coeff: f64);
    /// The exchange accumulated so far in `cell` (for `cellValueSourceCorrection`).
    fn u_trans(&self, cell: usize) -> Vector3<f64>;
}

/// Records contributions of one parcel into a block's list (parallel moves).
struct Record<'a> {
    parcel: u32,
    pass: u8,
    out: &'a mut Vec<Contribution>,
}

impl Sink for Record<'_> {
    fn add(&mut self, cell: usize, u_trans: Vector3<f64>, u_coeff: f64) {
        self.out.push(Contribution {
            parcel: self.parcel,
            pass: self.pass,
            cell: cell as u32,
            u_trans,
            u_coeff,
        });
    }
    fn u_trans(&self, _cell: usize) -> Vector3<f64> {
        Vector3::zeros()
    }
}

/// Adds straight into the cells (serial moves with `cellValueSourceCorrection`).
struct Live<'a>(&'a mut Sources);

impl Sink for Live<'_> {
    fn add(&mut self, cell: usize, u_trans: Vector3<f64>, u_coeff: f64) {
        self.0.u_trans[cell] += u_trans;
        self.0.u_coeff[cell] += u_coeff;
    }
    fn u_trans(&self, cell: usize) -> Vector3<f64> {
        self.0.u_trans[cell]
    }
}

/// A wall sub-step shorter than this fraction of the step counts towards resting contact.
const RESTING: f64 = 1e-3;

/// Consecutive short wall sub-steps after which a parcel rests on the wall for the rest of the step.
const RESTING_HITS: usize = 3;

/// The walls a parcel rests on during one step (default mode's forced move).
#[derive(Clone, Copy, Debug, Default)]
struct Contact {
    /// Outward unit normals of the walls rested on (at most three).
    normals: [Option<Vector3<f64>>; 3],
    /// Consecutive wall hits after a sub-step shorter than [`RESTING`] of the step.
    short_hits: usize,
}

impl Contact {
    /// Records a wall hit of outward normal `n` after a sub-step that was `short`.
    fn hit(&mut self, n: Vector3<f64>, short: bool) {
        self.short_hits = if short { self.short_hits + 1 } else { 0 };
        if self.short_hits >= RESTING_HITS
            && !self
                .normals
                .iter()
                .flatten()
                .any(|m| m.dot(&n) > 1.0 - 1e-9)
            && let Some(slot) = self.normals.iter_mut().find(|m| m.is_none())
        {
            *slot = Some(n);
        }
    }

    /// The velocity `u` without its components into the walls rested on, and the reaction
    /// acceleration that cancels `a`'s components into them.
    fn project(&self, mut u: Vector3<f64>, a: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let mut reaction = Vector3::zeros();
        for n in self.normals.iter().flatten() {
            let un = u.dot(n);
            if un > 0.0 {
                u -= n * un;
            }
            let an = (a + reaction).dot(n);
            if an > 0.0 {
                reaction -= n * an;
            }
        }
        (u, reaction)
    }
}

/// The integration coefficients of one parcel for one sub-step (v1912's `calcVelocity`, shortcut
/// splitting): dU/dt = acp + ancp - bcp U.
#[derive(Clone, Copy, Debug)]
struct Coeffs {
    /// Coupled part of A (m/s^2): (Sp Uc + Su_coupled) / massEff.
    acp: Vector3<f64>,
    /// Non-coupled part of A (m/s^2): Su_nonCoupled / massEff (a non-coupled Sp is ignored).
    ancp: Vector3<f64>,
    /// B (1/s): Sp / massEff.
    bcp: f64,
    /// Particle mass plus the added masses (kg).
    mass_eff: f64,
    /// The coupled forces' implicit coefficient Sp (kg/s).
    sp: f64,
}

/// phi1(x) = (1 - e^-x)/x and phi2(x) = (x - 1 + e^-x)/x^2, accurate for small x too: the exact
/// solution of dU/dt = A - bU over h is U + (A - bU) h phi1(bh), its displacement
/// U h phi1(bh) + A h^2 phi2(bh).
fn phi12(x: f64) -> (f64, f64) {
    if x.abs() < 1.0 {
        // The closed forms cancel for small x: sum the series (-x)^k / (k+1)! and / (k+2)!; 20
        // terms reach round-off below |x| = 1.
        phi12_series(x)
    } else {
        let e = -(-x).exp_m1();
        (e / x, (x - e) / (x * x))
    }
}

/// The two series of [`phi12`], lane by lane in one SSE2 register (x86_64): the same IEEE
/// operations as the scalar loop below, so the same bits, with half the divisions issued.
#[cfg(target_arch = "x86_64")]
#[inline]
fn phi12_series(x: f64) -> (f64, f64) {
    use std::arch::x86_64::{
        _mm_add_pd, _mm_div_pd, _mm_mul_pd, _mm_set_pd, _mm_set1_pd, _mm_setzero_pd, _mm_storeu_pd,
    };
    // SAFETY: SSE2 is part of the x86_64 baseline; the intrinsics only compute on registers and
    // the store writes two f64 into a local array of two.
    unsafe {
        let mx = _mm_set1_pd(-x);
        // Lane 0: phi1's series (t1, k + 2); lane 1: phi2's (t2, k + 3).
        let mut t = _mm_set_pd(0.5, 1.0);
        let mut s = _mm_setzero_pd();
        for k in 0..20 {
            s = _mm_add_pd(s, t);
            let kf = k as f64;
            t = _mm_mul_pd(t, _mm_div_pd(mx, _mm_set_pd(kf + 3.0, kf + 2.0)));
        }
        let mut out = [0.0; 2];
        _mm_storeu_pd(out.as_mut_ptr(), s);
        (out[0], out[1])
    }
}

/// The two series of [`phi12`], term by term.
#[cfg(not(target_arch = "x86_64"))]
fn phi12_series(x: f64) -> (f64, f64) {
    let (mut t1, mut t2) = (1.0, 0.5);
    let (mut s1, mut s2) = (0.0, 0.0);
    for k in 0..20 {
        s1 += t1;
        s2 += t2;
        t1 *= -x / (k as f64 + 2.0);
        t2 *= -x / (k as f64 + 3.0);
    }
    (s1, s2)
}

impl Motion<'_, '_> {
    /// v1912's `setCellValues`, `cellValueSourceCorrection` and force sums for a parcel of
    /// velocity `u`, density `rho_p` and diameter `d` in tet `b`.
    fn coeffs(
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
        let mut su_c = Vector3::zeros();
        let mut sp = 0.0;
        let mut su_nc = Vector3::zeros();
        let mut mass_eff = mass;
        let du_dt = || {
            c.du_dt
                .as_ref()
                .map_or_else(Vector3::zeros, |f| f.at_tri(b, &tri))
        };
        for f in pf.forces {
            if !pf.coupled_forces && f.coupled() {
                // The added mass still counts (v1912's massEff sums every force's massAdd).
                if let ForceModel::VirtualMass { cvm, .. } = f {
                    mass_eff += mass * rhoc / rho_p * *cvm;
                }
                continue;
            }
            match f {
                ForceModel::Gravity => su_nc += mass * pf.g * (1.0 - rhoc / rho_p),
                ForceModel::Drag(drag) => {
                    sp += drag.sp(&DragInput {
                        mass,
                        d,
                        rho_p,
                        re,
                        mu_c: muc,
                        alpha_c: c.alpha_c.get(cell).copied().unwrap_or(1.0),
                    })
                }
                ForceModel::PressureGradient { .. } => su_c += mass * rhoc / rho_p * du_dt(),
                ForceModel::VirtualMass { cvm, .. } => {
                    su_c += mass * rhoc / rho_p * du_dt() * *cvm;
                    mass_eff += mass * rhoc / rho_p * *cvm;
                }
            }
        }
        Coeffs {
            acp: (uc * sp + su_c) / mass_eff,
            ancp: su_nc / mass_eff,
            bcp: sp / mass_eff,
            mass_eff,
            sp,
        }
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

    /// v1912's `KinematicParcel::move` with the forces (see [`Motion::move_all_forced`]).
    fn move_v1912_forced(
        &self,
        pf: &ParcelForces,
        s: &mut MoveState,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
        sink: &mut dyn Sink,
    ) -> bool {
        let mut taken = 0usize;
        while s.bary.step_fraction < 1.0 {
            let Some(w0) = self.budget.begin_sub_step(&mut taken, stats) else {
                return true;
            };
            let h = self.v1912_substep(s, dt, stats);
            if h > ROOTVSMALL {
                // Carrier values at the new position, in the tet reached, before any face change.
                self.calc_v1912(pf, s, h, sink);
            }
            s.age += h;
            if !self.hit_face(s, fates) {
                return false;
            }
            if self.budget.end_sub_step(w0, stats) {
                return true;
            }
        }
        true
    }

    /// The default mode with forces: each sub-step integrates dU/dt = A - bU exactly with the
    /// coefficients at the sub-step's start (carrier values where the parcel is), moving the parcel
    /// along the matching exact trajectory; the exchange is v1912's -massEff (dU - dU_nonCoupled)
    /// and h Sp, in the cell the sub-step started in.
    fn move_accurate_forced(
        &self,
        pf: &ParcelForces,
        s: &mut MoveState,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
        sink: &mut dyn Sink,
    ) -> bool {
        let mut t = 0.0;
        let mut taken = 0usize;
        // Walls the parcel rests on in this step (outward normals), and the run of sub-steps that
        // ended on a wall having done almost nothing.
        let mut contact = Contact::default();
        while dt - t > 1e-12 * dt {
            let Some(w0) = self.budget.begin_sub_step(&mut taken, stats) else {
                return true;
            };
            let mut h = dt - t;
            let mut k = self.coeffs(pf, &s.bary, self.constrain_direction(s.u), s.rho, s.d, sink);
            // Resting on a wall: the wall's reaction takes the acceleration's part into it (as a
            // non-coupled force: it is not exchanged with the carrier), and no velocity goes into
            // it; without this an inelastic bounce repeats ever smaller (Zeno) until the step's
            // sub-step budget is spent.
            let (u, reaction) = contact.project(self.constrain_direction(s.u), k.acp + k.ancp);
            k.ancp += reaction;
            let u = self.constrain_direction(u);
            let cell = s.bary.cell;
            let a = self.constrain_direction(k.acp + k.ancp);
            let b = k.bcp;
            if !s.active {
                // A stuck parcel keeps its place; v1912 still integrates its velocity.
                let (p1, _) = phi12(b * h);
                let du = (a - u * b) * (h * p1);
                s.u = u + du;
                self.exchange(pf, s, cell, du, k, h, sink);
                s.age += h;
                break;
            }
            let l = self.cell_length[cell];
            let chord_of = |h: f64, (p1, p2): (f64, f64)| u * (h * p1) + a * (h * h * p2);
            // phi12 of the sub-step is computed once per trial length and reused for the chord
            // and, when the whole sub-step is done, for the velocity (same arguments, same bits).
            let mut ph = phi12(b * h);
            let mut chord = chord_of(h, ph);
            for _ in 0..3 {
                let ls = chord.norm();
                if ls <= self.max_co * l {
                    break;
                }
                h *= self.max_co * l / ls;
                ph = phi12(b * h);
                chord = chord_of(h, ph);
            }
            let chord = chord - self.deviation(&s.bary);
            let r = self.tracker.track(&mut s.bary, chord, h / dt, stats);
            let done = if r == 0.0 { h } else { (1.0 - r) * h };
            t += done;
            s.age += done;
            let p1 = if done == h { ph.0 } else { phi12(b * done).0 };
            let du = (a - u * b) * (done * p1);
            s.u = u + du;
            self.exchange(pf, s, cell, du, k, done, sink);
            if r > 0.0 {
                let wall = self.tracker.on_boundary_face(&s.bary).then(|| {
                    let n = self.tracker.tri_normal(&s.bary);
                    if n.dot(&chord) < 0.0 { -n } else { n }
                });
                if !self.hit_face(s, fates) {
                    return false;
                }
                if let Some(n) = wall
                    && s.active
                {
                    contact.hit(n, done <= RESTING * dt);
                }
            }
            if self.budget.end_sub_step(w0, stats) {
                return true;
            }
        }
        true
    }

    /// Adds the exchange of a default-mode sub-step of `h` (s) with velocity change `du`.
    #[allow(clippy::too_many_arguments)]
    fn exchange(
        &self,
        pf: &ParcelForces,
        s: &MoveState,
        cell: usize,
        du: Vector3<f64>,
        k: Coeffs,
        h: f64,
        sink: &mut dyn Sink,
    ) {
        if pf.coupled {
            let du_c = du - self.constrain_direction(k.ancp) * h;
            let du_trans = self.constrain_direction(-(du_c * k.mass_eff));
            sink.add(cell, du_trans * s.n_particle, s.n_particle * (h * k.sp));
        }
    }

    fn move_state_forced(
        &self,
        pf: &ParcelForces,
        s: &mut MoveState,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
        sink: &mut dyn Sink,
    ) {
        s.keep = if self.quirks.explicit_sub_steps {
            self.move_v1912_forced(pf, s, dt, fates, stats, sink)
        } else {
            self.move_accurate_forced(pf, s, dt, fates, stats, sink)
        };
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

#[cfg(test)]
mod forced_tests {
    use super::phi12;
    use super::{FateEvent, Fates};

    /// Work items' logged fates replayed into a block give the sequential sums, where summing
    /// each item first would not: 1 + 1e-16 + 1e-16 is 1 one at a time, 1 + 2.2e-16 in pairs.
    #[test]
    fn replayed_fate_logs_sum_in_sequence() {
        let events = [
            FateEvent::Escape(1, 1.0),
            FateEvent::Escape(1, 1e-16),
            FateEvent::Escape(1, 1e-16),
            FateEvent::Stick(0, 2.0),
            FateEvent::System(3.0),
        ];
        let mut seq = Fates::new(2);
        events.iter().for_each(|&e| seq.count(e));
        let (mut a, mut b) = (Fates::logging(), Fates::logging());
        a.count(events[0]);
        events[1..].iter().for_each(|&e| b.count(e));
        let mut block = Fates::new(2);
        block.replay(&a);
        block.replay(&b);
        assert_eq!(block, seq);
        assert_eq!(seq.mass_escape[1], 1.0);
        assert_eq!(
            (seq.n_escape[1], seq.n_stick[0], seq.system_escape),
            (3, 1, 1)
        );
        // Summed item by item instead, the bits differ: the reason for the logs.
        assert_ne!(1.0 + (1e-16 + 1e-16), seq.mass_escape[1]);
    }

    /// The series (SSE2 lanes on x86_64) gives the bits of the plain scalar loop.
    #[test]
    fn phi_series_is_the_scalar_loop() {
        for x in [0.0, 1e-12, -3e-7, 2.5e-4, 0.01, -0.3, 0.731, 0.999_999] {
            let (mut t1, mut t2) = (1.0, 0.5);
            let (mut s1, mut s2) = (0.0_f64, 0.0_f64);
            for k in 0..20 {
                s1 += t1;
                s2 += t2;
                t1 *= -x / (k as f64 + 2.0);
                t2 *= -x / (k as f64 + 3.0);
            }
            let (p1, p2) = super::phi12_series(x);
            assert_eq!(
                (p1.to_bits(), p2.to_bits()),
                (s1.to_bits(), s2.to_bits()),
                "x = {x}"
            );
        }
    }

    /// phi1, phi2 against accurate references (expm1; the alternating series of phi2 below 1),
    /// on both sides of the switch to the short series.
    #[test]
    fn phi_functions_match_accurate_references() {
        for x in [0.0, 1e-8, 1e-5, 0.99e-4, 1.01e-4, 1e-2, 0.5, 3.0, 40.0] {
            let (p1, p2) = phi12(x);
            let r1 = if x == 0.0 { 1.0 } else { -(-x).exp_m1() / x };
            let r2 = if x <= 1.0 {
                // sum over k of (-x)^k / (k + 2)!
                let (mut term, mut sum) = (0.5, 0.0);
                for k in 0..40 {
                    sum += term;
                    term *= -x / (k as f64 + 3.0);
                }
                sum
            } else {
                (x - 1.0 + (-x).exp()) / (x * x)
            };
            assert!((p1 / r1 - 1.0).abs() < 1e-13, "phi1({x}) {p1} vs {r1}");
            assert!((p2 / r2 - 1.0).abs() < 1e-13, "phi2({x}) {p2} vs {r2}");
        }
    }
}

//! The bound on one move's tracking work (issue 16, bounded overload).
//!
//! A parcel's move takes one sub-step per `maxCo` of a cell and one per face it stands on, and each
//! sub-step some tet steps, so the work of a move grows with the parcels' Courant numbers
//! `|U| deltaT / cell length` and with their wall bounces. Nothing bounds those: v1912 tracks a
//! parcel for as long as it takes (an over-packed column's implicit packing correction of about
//! 10^5 m/s tracks for minutes in step 1, bouncing between the e = 1 walls of the one-cell column;
//! MPPICFoam does the same). [`WorkBudget`] bounds it: a move (the linear track, or one MPPIC
//! correction pass) may spend at most [`WORK_PER_ITEM`] work units (tet steps plus sub-steps, the
//! counters of [`TrackStats::work`]) per parcel and per cell on average, and one parcel at most
//! [`MAX_SUB_STEPS`] sub-steps; beyond either the move stops and the run stops with
//! [`WorkBudget::error`], naming the fastest parcel and its Courant number.
//!
//! The decision does not depend on the threads: each parcel's work is a function of the parcel, so
//! the move's total is too. Workers charge their work to the shared counter in chunks of
//! 2^[`CHUNK_SHIFT`] units (a relaxed atomic add per chunk, not per sub-step) and give up once the
//! counter is beyond the bound, which only happens when the whole move would be; the caller then
//! checks the exact total. The message is built from the parcels as they were at the move's start,
//! so it is the same for any thread count too. Below the bound nothing changes, bit for bit, in
//! either mode (`--compat v1912` included).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use nalgebra::Vector3;

use crate::cloud::parcels::Parcels;
use crate::foam::FoamError;

use super::track::TrackStats;

/// Work units (tet steps plus sub-steps) a move may spend per parcel and per cell on average.
pub const WORK_PER_ITEM: u64 = 64;

/// Sub-steps one parcel may take in one move.
pub const MAX_SUB_STEPS: usize = 100_000;

/// Workers charge the shared counter in chunks of 2^`CHUNK_SHIFT` work units.
pub const CHUNK_SHIFT: u32 = 12;

/// The work bound of the move under way (shared by the threads of the move).
#[derive(Debug, Default)]
pub struct WorkBudget {
    limit: AtomicU64,
    spent: AtomicU64,
    exhausted: AtomicBool,
}

impl WorkBudget {
    /// Starts a move of `n_parcels` parcels on a mesh of `n_cells` cells.
    pub fn start(&self, n_parcels: usize, n_cells: usize) {
        let items = (n_parcels as u64).saturating_add(n_cells as u64);
        self.limit
            .store(WORK_PER_ITEM.saturating_mul(items), Ordering::Relaxed);
        self.spent.store(0, Ordering::Relaxed);
        self.exhausted.store(false, Ordering::Relaxed);
    }

    /// The move's bound (work units).
    pub fn limit(&self) -> u64 {
        self.limit.load(Ordering::Relaxed)
    }

    /// Charges a worker's work: `before` and `after` are its [`TrackStats::work`] around a
    /// sub-step. Returns true when the move is beyond its bound and the worker should stop.
    #[inline]
    pub fn charge(&self, before: u64, after: u64) -> bool {
        let chunks = (after >> CHUNK_SHIFT).saturating_sub(before >> CHUNK_SHIFT);
        chunks > 0 && self.charge_chunks(chunks)
    }

    #[cold]
    fn charge_chunks(&self, chunks: u64) -> bool {
        let add = chunks << CHUNK_SHIFT;
        let spent = self.spent.fetch_add(add, Ordering::Relaxed) + add;
        if spent > self.limit() {
            self.exhausted.store(true, Ordering::Relaxed);
        }
        self.exhausted()
    }

    /// Begins sub-step `taken + 1` of a parcel's move (`taken` counts them): returns the worker's
    /// work so far, or `None` when the parcel has taken [`MAX_SUB_STEPS`] already (the move is then
    /// beyond its bound).
    #[inline]
    pub fn begin_sub_step(&self, taken: &mut usize, stats: &TrackStats) -> Option<u64> {
        *taken += 1;
        if *taken > MAX_SUB_STEPS {
            self.exhaust();
            return None;
        }
        Some(stats.work())
    }

    /// Ends a sub-step begun at work `before`: counts it and charges its work. True when the move
    /// is beyond its bound and the worker should stop.
    #[inline]
    pub fn end_sub_step(&self, before: u64, stats: &mut TrackStats) -> bool {
        stats.sub_steps += 1;
        self.charge(before, stats.work())
    }

    /// Marks the move beyond its bound (a parcel reached [`MAX_SUB_STEPS`]).
    pub fn exhaust(&self) {
        self.exhausted.store(true, Ordering::Relaxed);
    }

    /// True once a worker found the move beyond its bound.
    #[inline]
    pub fn exhausted(&self) -> bool {
        self.exhausted.load(Ordering::Relaxed)
    }

    /// The exact check after the move: `work` is its total (the sum of its workers'
    /// [`TrackStats::work`] over the move).
    pub fn beyond(&self, work: u64) -> bool {
        self.exhausted() || work > self.limit()
    }

    /// The error of a move beyond its bound: `p` are the parcels as they were at the move's start
    /// (velocities (m/s) the ones tracked), `dt` the move's time (s), `cell_length` the cells'
    /// length scales (m), `max_co` the sub-step Courant number.
    pub fn error(&self, p: &Parcels, dt: f64, cell_length: &[f64], max_co: f64) -> FoamError {
        let courant = |i: usize| {
            let l = cell_length.get(p.cell[i]).copied().unwrap_or(f64::NAN);
            p.u[i].norm() * dt / l
        };
        let n = p.len();
        // The fastest parcel, the first one of the largest Courant number (a NaN counts as the
        // largest).
        let mut fastest: Option<(usize, f64)> = None;
        let mut sum = 0.0;
        for i in 0..n {
            let c = courant(i);
            sum += c;
            let faster = match fastest {
                None => true,
                Some((_, m)) => !m.is_nan() && (c.is_nan() || c > m),
            };
            if faster {
                fastest = Some((i, c));
            }
        }
        let bound = format!(
            "the parcels' tracking in this move is beyond its bound ({WORK_PER_ITEM} tet steps and \
             sub-steps per parcel and per cell, {} for {n} parcel(s) on {} cells, or \
             {MAX_SUB_STEPS} sub-steps for one parcel)",
            self.limit(),
            cell_length.len()
        );
        let Some((i, co)) = fastest else {
            return FoamError::msg(format!("{bound}; stopped"));
        };
        let (x, u): (Vector3<f64>, Vector3<f64>) = (p.x[i], p.u[i]);
        let cause = if co >= 1.0 || co.is_nan() {
            "the time step is too large for the parcels' velocities, or a model gives them \
             velocities far beyond the flow's"
        } else {
            "no parcel crosses a cell in the step, so the tracking itself is trapped (round-off \
             loops at tet faces)"
        };
        FoamError::msg(format!(
            "{bound}: the fastest parcel is parcel {i} (origId {}, cell {}, position ({} {} {})) \
             with |U| = {:.4e} m/s, Courant number |U| deltaT / cell length = {co:.4e} (deltaT \
             {dt}; sub-steps of maxCo {max_co} take it about {:.1e} times), the parcels' mean \
             Courant number {:.4e}: {cause}; stopped, the time directories written so far are \
             complete",
            p.orig_id[i],
            p.cell[i],
            x.x,
            x.y,
            x.z,
            u.norm(),
            co / max_co,
            sum / n as f64,
        ))
    }
}

/// The [`TrackStats::work`] of a set of work items' counters.
pub fn total_work(stats: &[TrackStats]) -> u64 {
    stats.iter().map(TrackStats::work).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charges_in_chunks_and_stops_beyond_the_bound() {
        let b = WorkBudget::default();
        b.start(1, 0);
        assert_eq!(b.limit(), WORK_PER_ITEM);
        // Below a chunk nothing is charged, so nothing stops.
        assert!(!b.charge(0, (1 << CHUNK_SHIFT) - 1));
        assert!(!b.beyond(WORK_PER_ITEM));
        assert!(b.beyond(WORK_PER_ITEM + 1));
        // A chunk beyond the limit stops every worker from then on.
        assert!(b.charge(1, 1 << CHUNK_SHIFT));
        assert!(b.exhausted() && b.beyond(0));
        // A new move starts afresh.
        b.start(1 << 20, 0);
        assert!(!b.exhausted() && !b.charge(0, 1 << CHUNK_SHIFT));
    }

    #[test]
    fn the_error_names_the_fastest_parcel_and_its_courant_number() {
        let mut p = Parcels::default();
        for (id, ux) in [(3, 1.0), (4, 500.0), (5, 2.0)] {
            p.push(crate::cloud::parcels::Parcel::test_at(
                1,
                Vector3::new(ux, 0.0, 0.0),
                id,
            ));
        }
        let b = WorkBudget::default();
        b.start(3, 2);
        let e = b.error(&p, 0.01, &[0.1, 0.1], 0.3).to_string();
        assert!(e.contains("parcel 1 (origId 4, cell 1"), "{e}");
        assert!(
            e.contains("Courant number |U| deltaT / cell length = 5.0000e1"),
            "{e}"
        );
        assert!(e.contains("320 for 3 parcel(s) on 2 cells"), "{e}");
        assert!(e.contains("too large for the parcels' velocities"), "{e}");
    }
}

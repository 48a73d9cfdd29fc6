//! Per-patch parcel fates (escaped, stuck, v1912's "system" escapes), summed in an order that
//! does not depend on the thread count.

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
pub(super) enum FateEvent {
    /// A hit of a patch that is neither a wall nor a constraint, of the parcel mass (kg).
    System(f64),
    /// Stuck on the patch, with the mass (kg).
    Stick(usize, f64),
    /// Escaped through the patch, with the mass (kg).
    Escape(usize, f64),
}

impl Fates {
    /// Counters that record their events only (see [`Fates::replay`]).
    pub(super) fn logging() -> Fates {
        Fates {
            log: Some(Vec::new()),
            ..Fates::default()
        }
    }

    /// Counts one event (into the log, if logging).
    #[inline]
    pub(super) fn count(&mut self, e: FateEvent) {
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
    pub(super) fn replay(&mut self, other: &Fates) {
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

#[cfg(test)]
mod tests {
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
}

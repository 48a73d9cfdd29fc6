//! Where a parcel's momentum exchange goes, sub-step by sub-step: recorded per parcel block
//! (parallel moves, summed later in a fixed order) or added straight into the cells (serial moves
//! with `cellValueSourceCorrection`).

use nalgebra::Vector3;

use crate::cloud::carrier::Contribution;
use crate::cloud::carrier::coupling::Sources;

/// Where a parcel's momentum exchange goes, sub-step by sub-step.
pub trait Sink {
    /// Adds one sub-step's exchange (already multiplied by nParticle) in `cell`.
    fn add(&mut self, cell: usize, u_trans: Vector3<f64>, u_coeff: f64);
    /// The exchange accumulated so far in `cell` (for `cellValueSourceCorrection`).
    fn u_trans(&self, cell: usize) -> Vector3<f64>;
}

/// Records contributions of one parcel into a block's list (parallel moves).
pub(super) struct Record<'a> {
    pub(super) parcel: u32,
    pub(super) pass: u8,
    pub(super) out: &'a mut Vec<Contribution>,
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
pub(super) struct Live<'a>(pub(super) &'a mut Sources);

impl Sink for Live<'_> {
    fn add(&mut self, cell: usize, u_trans: Vector3<f64>, u_coeff: f64) {
        self.0.u_trans[cell] += u_trans;
        self.0.u_coeff[cell] += u_coeff;
    }
    fn u_trans(&self, cell: usize) -> Vector3<f64> {
        self.0.u_trans[cell]
    }
}

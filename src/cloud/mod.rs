//! Lagrangian parcels: storage, tracking, injection, size distributions, forces, patch interaction,
//! interpolation, averaging, MPPIC corrections, coupling, IO.

pub mod distribution;
pub mod random;
pub mod track;

pub use distribution::SizeDistribution;
pub use random::Rand48;

//! Lagrangian parcels: storage, tracking, injection, size distributions, forces, patch interaction,
//! interpolation, averaging, MPPIC corrections, coupling, IO.

pub mod averaging;
pub mod carrier;
pub mod coupled_output;
pub mod coupling;
pub mod distribution;
pub mod evolve;
pub mod forces;
pub mod fraction;
pub mod injection;
pub mod interpolation;
pub mod motion;
pub mod mppic;
pub mod mppic_models;
pub mod nonphysical;
pub mod output;
pub mod packing;
pub mod parcels;
pub mod random;
pub mod settings;
pub mod state;
pub mod track;

pub use distribution::SizeDistribution;
pub use random::Rand48;
pub use state::Cloud;

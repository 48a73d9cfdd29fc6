//! Lagrangian parcels, a folder per model family: the cloud of a run (`state`) and its step
//! (`evolve`), its settings, parcel storage and random stream at the top; `carrier/` (the carrier
//! at the parcels, interpolation, coupling sources), `motion/` (sub-stepping, integration, walls,
//! tracking), `forces/`, `injection/` (injectors, size distributions), `mppic/` (averaging,
//! closures, packing/damping/isotropy, correction passes, over-packing stop), `output/`.

pub mod carrier;
pub mod evolve;
pub mod forces;
pub mod fraction;
pub mod injection;
pub mod motion;
pub mod mppic;
pub mod output;
pub mod parcels;
pub mod random;
pub mod settings;
pub mod state;

pub use injection::distribution::SizeDistribution;
pub use random::Rand48;
pub use state::Cloud;

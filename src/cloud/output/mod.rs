//! What the cloud writes besides its parcels: the injectors' and patch interaction's counters and
//! the per-step cloud info (`properties`), and the carrier-side fields of a coupled cloud
//! (`carrier_fields`).

pub mod carrier_fields;
pub mod properties;

//! A case on disk: the `Case` of a run (read once), controlDict and time control, time-directory
//! names, fvSchemes, fvSolution, transport properties, atomic writing.

#[allow(clippy::module_inception)]
pub mod case;
pub mod control;
pub mod decomposed;
pub mod exact;
pub mod schemes;
pub mod solution;
pub mod time;
pub mod transport;

pub use case::{Case, read_g, require_g};
pub use control::{Control, StartFrom, WriteControl};
pub use decomposed::refuse_decomposed;
pub use time::{TimeDir, TimeFormat, list_times, time_name};
pub use transport::Carrier;

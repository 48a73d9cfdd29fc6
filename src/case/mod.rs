//! A case on disk: controlDict and time control, time-directory names, atomic writing.

pub mod control;
pub mod decomposed;
pub mod exact;
pub mod schemes;
pub mod solution;
pub mod time;
pub mod transport;

pub use control::{Control, StartFrom, WriteControl};
pub use decomposed::refuse_decomposed;
pub use time::{TimeDir, TimeFormat, list_times, time_name};
pub use transport::Carrier;

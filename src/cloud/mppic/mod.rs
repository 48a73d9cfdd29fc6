//! MPPIC: the cloud averages (`averaging`), the sub-model closures (`closures`: particle stress,
//! correction limiting, time scales), the packing, damping and isotropy models (`models`), their
//! correction passes after the linear track (`packing`) and the over-packing stop (`nonphysical`).

pub mod averaging;
pub mod closures;
pub mod models;
pub mod nonphysical;
pub mod packing;

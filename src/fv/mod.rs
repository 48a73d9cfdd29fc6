//! Finite-volume discretisation: implicit operators that build a matrix (`fvm`) and explicit ones
//! that return fields (`fvc`), on the matrix type [`FvMatrix`].

// Face and cell loops index several parallel arrays (owner, neighbour, weights, coefficients) by
// the same face or cell number; explicit indices keep them in step and readable.
#![allow(clippy::needless_range_loop)]

pub mod ddt;
pub mod fvc;
pub mod fvm;
pub mod grad;
pub mod interp_schemes;
pub mod matrix;
pub mod options;
pub mod sn_grad;
pub mod source;

pub use matrix::FvMatrix;

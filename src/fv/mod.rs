//! Finite-volume discretisation: implicit operators that build a matrix (`fvm`) and explicit ones
//! that return fields (`fvc`), on the matrix type [`FvMatrix`].

pub mod fvc;
pub mod fvm;
pub mod interim;
pub mod matrix;

pub use matrix::FvMatrix;

//! coarsefoam: an OpenFOAM-case-driven solver for solid-liquid flow with coarse particles
//! (CoarseMP-PIC). See `README.md` and `DESIGN.md`.

pub mod case;
pub mod cloud;
pub mod coarse;
pub mod compare;
pub mod compat;
pub mod constants;
pub mod demo;
pub mod field;
pub mod flow;
pub mod foam;
pub mod functions;
pub mod fv;
pub mod linalg;
pub mod mesh;
pub mod post;
pub mod preflight;
pub mod progress;
pub mod run;
pub mod scene;
pub mod vtk;

//! CoarseMP-PIC's coarse graining: the particle-centroid (PCM) fields of the cloud are smoothed by a
//! diffusion equation in pseudo time before the carrier sees them, so that a particle larger than a CFD
//! cell no longer gives a cell volume fraction above 1 (the seed paper, after Sun & Xiao 2015; see
//! `reference/coarse-graining.md`).
//!
//! [`DiffusionSmoother`] solves d(phi)/d(tau) = laplacian(phi) from tau = 0 (the PCM field) to
//! tau = T = b^2/4, b the kernel bandwidth (m), in N backward-Euler steps with zero-flux boundaries. In
//! an unbounded uniform medium this convolves the PCM field with exp(-|x|^2/b^2) (normalised): b is set
//! by the particle size, not by the cell size.

mod diffusion;

pub use diffusion::{DiffusionSmoother, SmoothingError};

//! Meshes: polyMesh topology, geometry, addressing, blockMesh, tet decomposition, point location.

pub mod blockmesh;
pub mod polymesh;

pub use polymesh::{CompactLists, Patch, PolyMesh};

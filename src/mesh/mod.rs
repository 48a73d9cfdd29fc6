//! Meshes: polyMesh topology, geometry, addressing, blockMesh, tet decomposition, point location.

pub mod addressing;
pub mod blockmesh;
pub mod boxmesh;
pub mod check;
pub mod coupled;
pub mod decomposed;
pub mod geometry;
pub mod io;
pub mod polymesh;
pub mod search;
pub mod tets;

pub use addressing::Addressing;
pub use check::{CheckReport, check};
pub use geometry::Geometry;
pub use io::{read_polymesh, write_polymesh};
pub use polymesh::{CompactLists, Patch, PolyMesh};
pub use search::CellLocator;
pub use tets::{Tet, tet_base_points};

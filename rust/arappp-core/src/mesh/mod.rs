//! Layer 1, the mesh: topology, cuts, islands, intrinsic geometry, reading and generating meshes.
//! Uses only `error` (docs/DESIGN.md, "Layers").

pub mod cut;
pub mod cut_islands;
pub mod cutgraph;
pub mod face_islands;
pub mod generate;
pub mod geometry;
pub mod io;
pub mod topology;

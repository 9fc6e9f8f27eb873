//! # quadlod
//!
//! Quad meshes at any level of detail: tri-to-quad conversion, quad mesh simplification by
//! strictly local operations ("Practical quad mesh simplification", Tarini, Pietroni, Cignoni,
//! Panozzo, Puppo, 2010) and a progressive `.qlod` format.
#![deny(missing_docs)]
#![deny(unsafe_code)]

pub mod mesh;
pub mod render;

pub use mesh::{MeshError, PolyMesh, QuadMesh, TriMesh};

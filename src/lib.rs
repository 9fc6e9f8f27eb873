//! # quadlod
//!
//! Quad meshes at any level of detail: tri-to-quad conversion, quad mesh simplification by
//! strictly local operations ("Practical quad mesh simplification", Tarini, Pietroni, Cignoni,
//! Panozzo, Puppo, 2010) and a progressive `.qlod` format.
//!
//! Reading and checking a mesh:
//! ```
//! use quadlod::{io, validate, RepairOptions, ValidMesh};
//! let obj = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nf 1 2 3 4\nf 2 5 6 3\n";
//! let poly = io::read_mesh_bytes(obj, io::Format::Obj, "two-quads.obj")?;
//! let checked = validate(&poly, &RepairOptions::default())?;
//! let ValidMesh::Quad(quads) = checked.mesh else { panic!("expected quads") };
//! assert_eq!(quads.quad_count(), 2);
//! assert!(checked.report.is_empty());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]
#![deny(unsafe_code)]

pub mod features;
pub mod format;
pub mod io;
pub mod lod;
pub mod mesh;
pub mod metrics;
pub mod oplog;
pub mod quadrangulate;
pub mod render;
pub mod simplify;
pub mod surface;
pub mod validate;

pub use mesh::{MeshError, PolyMesh, QuadMesh, TriMesh};
pub use validate::{validate, Repair, RepairOptions, RepairReport, ValidMesh, Validated};

/// The README's code blocks, compiled as doctests so that they stay true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

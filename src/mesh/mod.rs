//! Mesh types: [`PolyMesh`] as read, and the checked [`TriMesh`] / [`QuadMesh`] with
//! half-edge adjacency; input validation and repairs live in [`validate`](mod@crate::validate).

mod error;
pub(crate) mod halfedge;
mod ngon;
mod poly;

pub use error::MeshError;
pub use halfedge::INVALID;
pub use ngon::{bbox, NGonMesh, Outgoing, QuadMesh, TriMesh};
pub use poly::PolyMesh;

//! Mesh types: [`PolyMesh`] as read, and the checked [`TriMesh`] / [`QuadMesh`] with
//! half-edge adjacency; input validation and repairs live in [`validate`](mod@crate::validate).

pub(crate) mod diagonals;
mod error;
pub(crate) mod halfedge;
mod ngon;
mod poly;

pub use error::MeshError;
pub use halfedge::INVALID;
pub use ngon::{bbox, NGonMesh, Outgoing, QuadMesh, TriMesh};
pub use poly::PolyMesh;

/// Newell normal of the polygon `pts`: twice its vector area (a fan of cross products from
/// the first corner), zero for fewer than three corners.
pub(crate) fn newell(pts: &[glam::DVec3]) -> glam::DVec3 {
    let p0 = pts[0];
    (1..pts.len().saturating_sub(1)).map(|i| (pts[i] - p0).cross(pts[i + 1] - p0)).sum()
}

/// Test fixture: an `n` x `m` grid of unit cells in the z = 0 plane, as positions and quads
/// (row by row, counter-clockwise seen from +z).
#[cfg(test)]
pub(crate) fn test_grid(n: u32, m: u32) -> (Vec<glam::DVec3>, Vec<[u32; 4]>) {
    let p = (0..=m).flat_map(|j| (0..=n).map(move |i| glam::DVec3::new(i as f64, j as f64, 0.0))).collect();
    let f =
        (0..m).flat_map(|j| (0..n).map(move |i| j * (n + 1) + i)).map(|a| [a, a + 1, a + n + 2, a + n + 1]).collect();
    (p, f)
}

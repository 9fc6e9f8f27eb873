//! The reference surface: a spatial index for closest-point queries on a triangle mesh.
//!
//! [`TriangleBvh`] answers "which point of the triangle soup is nearest to `p`?" exactly
//! (up to floating-point rounding in [`closest_point_on_triangle`]). The simplifier uses it
//! to keep vertices on the original surface M0 (warm-started from the vertex's last
//! triangle with [`TriangleBvh::closest_hinted`]); [`crate::metrics`] uses it for Hausdorff
//! distances and flipped-face tests.
//!
//! # Determinism
//! Every query returns the triangle that minimises `(dist_sq, triangle index)`
//! lexicographically, where `dist_sq` is computed by [`closest_point_on_triangle`] on the
//! triangle's three corners as given. The answer therefore does not depend on the tree
//! shape, on the hint, or on the order of queries, and it is bit-identical between runs
//! and thread counts.
//!
//! ```
//! use glam::DVec3;
//! use quadlod::surface::TriangleBvh;
//!
//! let positions = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
//! let bvh = TriangleBvh::new(&positions, &[[0, 1, 2], [1, 3, 2]]).unwrap();
//! let hit = bvh.closest(DVec3::new(0.9, 0.9, 2.0));
//! assert_eq!(hit.triangle, 1);
//! assert!((hit.dist_sq - 4.0).abs() < 1e-12);
//! assert!((hit.point - DVec3::new(0.9, 0.9, 0.0)).length() < 1e-12);
//! // a warm-started query gives the same answer
//! assert_eq!(bvh.closest_hinted(DVec3::new(0.9, 0.9, 2.0), 0), hit);
//! ```

mod bvh;
pub(crate) mod triangle;

pub use bvh::{Hit, TriangleBvh};
pub use triangle::closest_point_on_triangle;

/// Why a [`TriangleBvh`] could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SurfaceError {
    /// No triangles were given.
    #[error("no triangles to index")]
    Empty,
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {index}, but there are only {vertex_count} vertices")]
    IndexOutOfRange {
        /// The triangle.
        triangle: u32,
        /// The index found.
        index: u32,
        /// Number of positions given.
        vertex_count: usize,
    },
    /// A vertex used by a triangle has a NaN or infinite coordinate.
    #[error("vertex {vertex} has a non-finite coordinate ({value})")]
    NonFiniteCoordinate {
        /// The vertex.
        vertex: u32,
        /// The offending value.
        value: f64,
    },
    /// More triangles than 32-bit indices can address.
    #[error("{count} triangles exceed the limit of {max}")]
    TooLarge {
        /// Triangle count given.
        count: usize,
        /// The limit.
        max: usize,
    },
}

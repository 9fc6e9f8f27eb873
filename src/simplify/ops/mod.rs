//! The paper's local operations on the working quad mesh (Sec. 3.2), each as a pair: a
//! `check_*` that returns a plan or a [`Reject`], and the function that executes the plan
//! and returns the log record. Every operation keeps the invariants of
//! [`WorkMesh::check_with`](super::work::WorkMesh::check_with) when its check passed (tested after
//! every operation in the tests).
//!
//! Consistency (Sec. 3.2.4): the checks refuse any result with an edge from a vertex to
//! itself, a face with a repeated vertex, two edges joining the same pair of vertices, or a
//! pinched border. Singlets are never created: a collapse that would fold a quad (next to a
//! doublet) is refused, so every intermediate state is a valid mesh, which the progressive
//! format needs for its levels. [`singlet::remove_singlet`] still heals a singlet wherever one
//! appears (e.g. built by hand, as in Fig. 3).

pub(crate) mod diagonal_collapse;
pub(crate) mod doublet;
pub(crate) mod edge_collapse;
pub(crate) mod edge_rotate;
pub(crate) mod singlet;
pub(crate) mod vertex_rotate;

/// Why an operation cannot be applied: a cheap verdict the queue logs and skips, not an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Reject {
    /// The element no longer exists.
    Dead,
    /// The operation needs an interior element.
    Border,
    /// The result would join a vertex to itself.
    WouldJoinVertexToItself,
    /// The result would have a face using a vertex twice.
    WouldRepeatVertex,
    /// The result would have two edges joining the same pair of vertices.
    WouldDuplicateEdge,
    /// The result would have a face with two corners at one point (distinct vertices at the
    /// same position: the copies validation makes of a non-manifold vertex, as on the
    /// beetle): an edge or diagonal of length 0.
    WouldJoinCoincident,
    /// The result would touch the border twice at one vertex (changing the topology).
    WouldPinchBorder,
    /// The face is a whole component on its own.
    IsolatedFace,
    /// The result would leave a vertex with too few edges (a doublet or less).
    WouldLowerValence,
    /// Two doublet quads that form a whole closed component (a pillow).
    Pillow,
    /// Not the configuration the operation applies to.
    NotApplicable,
    /// A feature or constraint forbids it.
    Constraint,
    /// A quad around the merged vertex would turn over.
    WouldFlip,
}

#[cfg(test)]
pub(crate) mod testutil;

#[cfg(test)]
mod proptests;

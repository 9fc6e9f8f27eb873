//! The records of the operation log: every change the simplifier makes to its working mesh.
//!
//! Records name vertices and faces by their ids in the input mesh `M0` (the simplifier's
//! slots are stable, see `simplify::work`) and carry full before/after information, so each
//! can be applied forward (coarsen) and backward (refine) on a plain face-corner mesh; no
//! half-edge structure is needed to replay them. The `.qlod` writer turns them into its
//! compact on-disk records.

use glam::DVec3;

/// One change to the working mesh, with what is needed to undo it.
#[derive(Debug, Clone, PartialEq)]
pub enum Record {
    /// A coarsening or cleaning operation: one face and one (or two) vertices disappear.
    Collapse(Collapse),
    /// A rotation: faces change corners, counts stay.
    Rewrite(Rewrite),
    /// A vertex moves (smoothing).
    Move(Move),
}

/// Which operation produced a [`Collapse`] record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CollapseKind {
    /// Diagonal collapse (paper Sec. 3.2.2), also the second half of an edge collapse.
    Diagonal,
    /// Doublet removal (Sec. 3.2.3): `gone` is the valence-2 vertex, `keep` the far corner of
    /// the removed face; `keep` does not move.
    Doublet,
    /// Singlet removal (Sec. 3.2.3): the folded face and its valence-1 vertex `gone`.
    Singlet,
}

/// Face `face` (corners `corners`) is removed and vertex `gone` is merged into `keep`: every
/// face in `renamed` has its corner `gone` replaced by `keep`, and `keep` moves from
/// `keep_from` to `keep_to`. `dangling`, if set, is a border corner vertex whose only face was
/// `face`; it disappears too.
#[derive(Debug, Clone, PartialEq)]
pub struct Collapse {
    /// The operation.
    pub kind: CollapseKind,
    /// The removed face.
    pub face: u32,
    /// Its corners before removal.
    pub corners: [u32; 4],
    /// The surviving vertex.
    pub keep: u32,
    /// The vertex merged into `keep`.
    pub gone: u32,
    /// A border corner removed along with the face.
    pub dangling: Option<u32>,
    /// Faces whose `gone` corner becomes `keep`, in a fixed order.
    pub renamed: Vec<u32>,
    /// Position of `keep` before.
    pub keep_from: DVec3,
    /// Position of `keep` after.
    pub keep_to: DVec3,
    /// Position of `gone` before.
    pub gone_at: DVec3,
    /// Position of `dangling` before (unused when `dangling` is `None`).
    pub dangling_at: DVec3,
}

/// Edge-rotation direction (paper Sec. 3.2.1). With the hexagon left by dissolving the edge
/// listed counter-clockwise, [`Spin::Ccw`] advances both endpoints of the edge one vertex
/// counter-clockwise, [`Spin::Cw`] one vertex clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Spin {
    /// Counter-clockwise.
    Ccw,
    /// Clockwise.
    Cw,
}

/// Which operation produced a [`Rewrite`] record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RewriteKind {
    /// Edge rotation.
    EdgeRotate(Spin),
    /// Vertex rotation.
    VertexRotate,
}

/// Faces whose corners change.
#[derive(Debug, Clone, PartialEq)]
pub struct Rewrite {
    /// The operation.
    pub kind: RewriteKind,
    /// The changed faces.
    pub faces: Vec<FaceChange>,
}

/// One face's corners before and after a [`Rewrite`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaceChange {
    /// The face.
    pub face: u32,
    /// Corners before.
    pub before: [u32; 4],
    /// Corners after.
    pub after: [u32; 4],
}

/// Vertex `vertex` moves from `from` to `to`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    /// The vertex.
    pub vertex: u32,
    /// Position before.
    pub from: DVec3,
    /// Position after.
    pub to: DVec3,
}

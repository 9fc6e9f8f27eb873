//! Typed errors for mesh structure problems.

/// A structural problem in a mesh, with the element where it was found.
///
/// Indices are 0-based positions in the mesh as it was given (after any repairs that were
/// applied first, see [`crate::RepairReport`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The mesh has no faces (or no vertices).
    #[error("mesh is empty ({vertices} vertices, {faces} faces)")]
    Empty {
        /// Vertex count.
        vertices: usize,
        /// Face count.
        faces: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate ({value})")]
    NonFiniteCoordinate {
        /// The vertex.
        vertex: u32,
        /// The offending coordinate value.
        value: f64,
    },
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but there are only {vertex_count} vertices")]
    IndexOutOfRange {
        /// The face.
        face: u32,
        /// The index found in the face.
        index: u32,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// A face has fewer than 3 corners.
    #[error("face {face} has {arity} corners (at least 3 are needed)")]
    TooFewCorners {
        /// The face.
        face: u32,
        /// Its corner count.
        arity: usize,
    },
    /// A face uses the same vertex twice.
    #[error("face {face} uses vertex {vertex} more than once")]
    RepeatedVertex {
        /// The face.
        face: u32,
        /// The repeated vertex.
        vertex: u32,
    },
    /// A face does not have the arity the mesh type needs.
    #[error("face {face} has {arity} corners, expected {expected}")]
    WrongArity {
        /// The face.
        face: u32,
        /// Its corner count.
        arity: usize,
        /// The arity required (3 for a triangle mesh, 4 for a quad mesh).
        expected: usize,
    },
    /// An edge is shared by more than two faces.
    #[error("edge ({a}, {b}) is shared by {count} faces (first: {first_face}); at most 2 allowed")]
    NonManifoldEdge {
        /// First endpoint.
        a: u32,
        /// Second endpoint.
        b: u32,
        /// Number of faces on the edge.
        count: usize,
        /// One of the faces.
        first_face: u32,
    },
    /// Two faces traverse their shared edge in the same direction.
    #[error("faces {face_a} and {face_b} traverse edge ({a}, {b}) in the same direction (inconsistent orientation)")]
    InconsistentOrientation {
        /// First endpoint.
        a: u32,
        /// Second endpoint.
        b: u32,
        /// One face.
        face_a: u32,
        /// The other face.
        face_b: u32,
    },
    /// The faces around a vertex form more than one fan (a "bowtie").
    #[error("vertex {vertex} is non-manifold: its {corners} incident faces form more than one fan")]
    NonManifoldVertex {
        /// The vertex.
        vertex: u32,
        /// Number of incident face corners.
        corners: usize,
    },
    /// A half-edge twin link is not symmetric or joins edges with different endpoints.
    #[error("half-edge {halfedge} has an inconsistent twin {twin}")]
    TwinMismatch {
        /// The half-edge.
        halfedge: u32,
        /// Its twin.
        twin: u32,
    },
    /// An edge joins a vertex to itself.
    #[error("half-edge {halfedge} joins vertex {vertex} to itself")]
    SelfEdge {
        /// The half-edge.
        halfedge: u32,
        /// The vertex.
        vertex: u32,
    },
    /// A vertex has exactly one incident edge (a folded quad, paper Fig. 3).
    #[error("vertex {vertex} is a singlet (valence 1)")]
    Singlet {
        /// The vertex.
        vertex: u32,
    },
    /// A vertex is used by no face.
    #[error("vertex {vertex} is not used by any face")]
    IsolatedVertex {
        /// The vertex.
        vertex: u32,
    },
    /// The outgoing half-edge stored for a vertex is wrong.
    #[error("vertex {vertex}: stored outgoing half-edge {halfedge} is invalid")]
    BadVertexHalfedge {
        /// The vertex.
        vertex: u32,
        /// The stored half-edge.
        halfedge: u32,
    },
    /// An interior vertex of valence 2 where doublets are not allowed.
    #[error("vertex {vertex} is a doublet (interior valence 2)")]
    Doublet {
        /// The vertex.
        vertex: u32,
    },
    /// The face offsets of a [`crate::PolyMesh`] are inconsistent (`starts` must begin at
    /// 0, never decrease, and end at the corner count).
    #[error("face {face}: face offsets are inconsistent (starts must begin at 0, never decrease and end at the corner count)")]
    BadFaceOffsets {
        /// The first face whose offsets are wrong.
        face: u32,
    },
    /// A face has (numerically) zero area.
    #[error("face {face} has zero area")]
    ZeroAreaFace {
        /// The face.
        face: u32,
    },
    /// A face uses the same vertex set as an earlier face.
    #[error("face {face} duplicates face {first} (same vertex set)")]
    DuplicateFace {
        /// The later face.
        face: u32,
        /// The first face with that vertex set.
        first: u32,
    },
    /// A connected component cannot be oriented consistently (e.g. a Moebius strip).
    #[error("the component containing face {face} is not orientable")]
    NonOrientable {
        /// A face of the component, where the orientation conflict was found.
        face: u32,
    },
    /// An explicit edge ([`crate::PolyMesh::edges`]) refers to a vertex that does not exist.
    #[error("edge {edge} refers to vertex {index}, but there are only {vertex_count} vertices")]
    EdgeIndexOutOfRange {
        /// The edge.
        edge: u32,
        /// The index found.
        index: u32,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// A per-vertex scalar array does not have one value per vertex.
    #[error("vertex scalar {name:?} has {len} values for {vertex_count} vertices")]
    ScalarLengthMismatch {
        /// The scalar's name.
        name: String,
        /// Its length.
        len: usize,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// The mesh is larger than this library supports (u32 indices).
    #[error("mesh too large: {what} count {count} exceeds {max}")]
    TooLarge {
        /// What overflowed.
        what: &'static str,
        /// The count.
        count: usize,
        /// The limit.
        max: usize,
    },
}

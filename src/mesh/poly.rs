//! `PolyMesh`: a mesh exactly as read from a file.

use glam::DVec3;
use std::collections::BTreeMap;

/// A polygon mesh as read: positions and faces of any arity, nothing checked.
///
/// Faces are stored compactly (CSR): the corners of face `f` are
/// `corners[starts[f] as usize..starts[f + 1] as usize]`. Nothing is triangulated, welded
/// or reordered. Use [`crate::validate()`] to turn it into a checked [`crate::TriMesh`] or
/// [`crate::QuadMesh`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PolyMesh {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Face start offsets into `corners`; `starts.len() == face_count() + 1`, `starts[0] == 0`.
    pub starts: Vec<u32>,
    /// Corner vertex indices of all faces, concatenated.
    pub corners: Vec<u32>,
    /// Per-vertex scalar properties found in the file other than positions (for PLY: every
    /// scalar vertex property by name, e.g. `"quality"`; used for density maps).
    pub vertex_scalars: BTreeMap<String, Vec<f64>>,
    /// Edges listed explicitly in the file (PLY `edge` element with `vertex1`/`vertex2`);
    /// used as user feature lines.
    pub edges: Vec<[u32; 2]>,
}

impl PolyMesh {
    /// An empty mesh.
    pub fn new() -> Self {
        PolyMesh { starts: vec![0], ..Default::default() }
    }

    /// Builds a mesh from positions and faces given as slices.
    ///
    /// # Panics
    /// If the total corner count exceeds `u32::MAX`.
    pub fn from_faces<F: AsRef<[u32]>>(positions: Vec<DVec3>, faces: &[F]) -> Self {
        let mut m = PolyMesh { positions, ..PolyMesh::new() };
        for f in faces {
            m.push_face(f.as_ref());
        }
        m
    }

    /// Appends a face.
    ///
    /// # Panics
    /// If the total corner count exceeds `u32::MAX`.
    pub fn push_face(&mut self, corners: &[u32]) {
        if self.starts.is_empty() {
            self.starts.push(0);
        }
        self.corners.extend_from_slice(corners);
        let end = u32::try_from(self.corners.len()).expect("more than u32::MAX corners");
        self.starts.push(end);
    }

    /// Number of faces.
    #[must_use]
    pub fn face_count(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    /// Number of vertices (including unreferenced ones).
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Corners of face `f`.
    ///
    /// # Panics
    /// If `f >= face_count()`.
    #[must_use]
    pub fn face(&self, f: usize) -> &[u32] {
        &self.corners[self.starts[f] as usize..self.starts[f + 1] as usize]
    }

    /// Iterates over all faces.
    pub fn faces(&self) -> impl Iterator<Item = &[u32]> + '_ {
        (0..self.face_count()).map(move |f| self.face(f))
    }

    /// Histogram of face arities: `(arity, count)` sorted by arity.
    #[must_use]
    pub fn arity_histogram(&self) -> Vec<(usize, usize)> {
        let mut h: BTreeMap<usize, usize> = BTreeMap::new();
        for f in self.faces() {
            *h.entry(f.len()).or_default() += 1;
        }
        h.into_iter().collect()
    }

    /// True if every face has exactly `n` corners (and there is at least one face).
    #[must_use]
    pub fn all_faces_have_arity(&self, n: usize) -> bool {
        self.face_count() > 0 && self.faces().all(|f| f.len() == n)
    }
}

//! `NGonMesh<N>`: a checked, oriented, manifold mesh of `N`-gons with half-edge adjacency.
//! [`TriMesh`] and [`QuadMesh`] are its two instances.

use super::halfedge::{self, INVALID};
use super::{MeshError, PolyMesh};
use glam::DVec3;

/// A pure `N`-gon mesh that is an oriented 2-manifold, possibly with border.
///
/// Face `f` owns half-edges `N*f .. N*f+N`; half-edge `h` leaves vertex `corners()[h]`.
/// Every value of this type satisfies [`NGonMesh::check_invariants`]: faces have `N` distinct
/// vertices, every edge has one or two faces and is traversed in opposite directions by
/// them, no two edges join the same pair of vertices, every vertex is used and its faces form
/// a single fan. Positions may be changed freely; connectivity is fixed at construction.
#[derive(Debug, Clone, PartialEq)]
pub struct NGonMesh<const N: usize> {
    positions: Vec<DVec3>,
    corners: Vec<u32>,
    twin: Vec<u32>,
    vert_he: Vec<u32>,
}

/// A checked triangle mesh (see [`NGonMesh`]).
pub type TriMesh = NGonMesh<3>;
/// A checked pure quad mesh (see [`NGonMesh`]).
pub type QuadMesh = NGonMesh<4>;

impl<const N: usize> NGonMesh<N> {
    /// Builds and checks a mesh from positions and faces.
    ///
    /// O(faces · log(max valence)).
    ///
    /// # Errors
    /// [`MeshError`] naming the first face, edge or vertex that breaks an invariant of the
    /// type (empty, non-finite coordinate, bad index, repeated vertex, non-manifold edge or
    /// vertex, inconsistent orientation, unreferenced vertex).
    pub fn from_faces(positions: Vec<DVec3>, faces: &[[u32; N]]) -> Result<Self, MeshError> {
        let corners: Vec<u32> = faces.iter().flatten().copied().collect();
        Self::from_corners(positions, corners)
    }

    /// Like [`NGonMesh::from_faces`], from a flat corner array (`N` per face).
    ///
    /// # Errors
    /// As [`NGonMesh::from_faces`]; also [`MeshError::WrongArity`] if the length is not a
    /// multiple of `N`.
    pub fn from_corners(positions: Vec<DVec3>, corners: Vec<u32>) -> Result<Self, MeshError> {
        if !corners.len().is_multiple_of(N) {
            return Err(MeshError::WrongArity {
                face: (corners.len() / N) as u32,
                arity: corners.len() % N,
                expected: N,
            });
        }
        if corners.is_empty() || positions.is_empty() {
            return Err(MeshError::Empty { vertices: positions.len(), faces: corners.len() / N });
        }
        for (v, p) in positions.iter().enumerate() {
            for c in p.to_array() {
                if !c.is_finite() {
                    return Err(MeshError::NonFiniteCoordinate { vertex: v as u32, value: c });
                }
            }
        }
        let k = halfedge::build::<N>(&corners, positions.len())?;
        if let Some(v) = k.vert_he.iter().position(|&h| h == INVALID) {
            return Err(MeshError::IsolatedVertex { vertex: v as u32 });
        }
        Ok(NGonMesh { positions, corners, twin: k.twin, vert_he: k.vert_he })
    }

    /// Like [`NGonMesh::from_corners`], with the twin of every half-edge given (`INVALID` on
    /// the border), for code that already knows the adjacency. The twins are verified, not
    /// trusted, in O(corners) without sorting; the result equals what
    /// [`NGonMesh::from_corners`] would build.
    ///
    /// # Errors
    /// As [`NGonMesh::from_corners`]; also [`MeshError::TwinMismatch`] for a wrong twin.
    pub(crate) fn from_corners_and_twins(
        positions: Vec<DVec3>,
        corners: Vec<u32>,
        twin: Vec<u32>,
    ) -> Result<Self, MeshError> {
        if !corners.len().is_multiple_of(N) {
            return Err(MeshError::WrongArity {
                face: (corners.len() / N) as u32,
                arity: corners.len() % N,
                expected: N,
            });
        }
        if corners.is_empty() || positions.is_empty() {
            return Err(MeshError::Empty { vertices: positions.len(), faces: corners.len() / N });
        }
        for (v, p) in positions.iter().enumerate() {
            for c in p.to_array() {
                if !c.is_finite() {
                    return Err(MeshError::NonFiniteCoordinate { vertex: v as u32, value: c });
                }
            }
        }
        let k = halfedge::verify::<N>(&corners, twin, positions.len())?;
        if let Some(v) = k.vert_he.iter().position(|&h| h == INVALID) {
            return Err(MeshError::IsolatedVertex { vertex: v as u32 });
        }
        Ok(NGonMesh { positions, corners, twin: k.twin, vert_he: k.vert_he })
    }

    /// Number of faces.
    #[must_use]
    pub fn face_count(&self) -> usize {
        self.corners.len() / N
    }

    /// Number of vertices.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of half-edges (`N * face_count()`).
    #[must_use]
    pub fn halfedge_count(&self) -> usize {
        self.corners.len()
    }

    /// All vertex positions.
    #[must_use]
    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }

    /// Mutable positions (connectivity cannot change through this).
    pub fn positions_mut(&mut self) -> &mut [DVec3] {
        &mut self.positions
    }

    /// Position of vertex `v`.
    #[must_use]
    pub fn position(&self, v: u32) -> DVec3 {
        self.positions[v as usize]
    }

    /// The flat corner array: corner `h` of face `h / N` is vertex `corners()[h]`.
    #[must_use]
    pub fn corners(&self) -> &[u32] {
        &self.corners
    }

    /// Vertices of face `f`, counter-clockwise.
    ///
    /// # Panics
    /// If `f >= face_count()`.
    #[must_use]
    pub fn face(&self, f: u32) -> [u32; N] {
        let s = f as usize * N;
        let mut out = [0u32; N];
        out.copy_from_slice(&self.corners[s..s + N]);
        out
    }

    /// Iterates over the faces.
    pub fn faces(&self) -> impl Iterator<Item = [u32; N]> + '_ {
        self.corners.chunks_exact(N).map(|c| {
            let mut out = [0u32; N];
            out.copy_from_slice(c);
            out
        })
    }

    /// Corner positions of face `f`.
    #[must_use]
    pub fn face_positions(&self, f: u32) -> [DVec3; N] {
        self.face(f).map(|v| self.positions[v as usize])
    }

    /// Origin vertex of half-edge `h`.
    #[inline]
    #[must_use]
    pub fn origin(&self, h: u32) -> u32 {
        self.corners[h as usize]
    }

    /// Destination vertex of half-edge `h`.
    #[inline]
    #[must_use]
    pub fn dest(&self, h: u32) -> u32 {
        self.corners[halfedge::next::<N>(h) as usize]
    }

    /// Next half-edge in the same face.
    #[inline]
    #[must_use]
    pub fn next(&self, h: u32) -> u32 {
        halfedge::next::<N>(h)
    }

    /// Previous half-edge in the same face.
    #[inline]
    #[must_use]
    pub fn prev(&self, h: u32) -> u32 {
        halfedge::prev::<N>(h)
    }

    /// The opposite half-edge, or `None` on the border.
    #[inline]
    #[must_use]
    pub fn twin(&self, h: u32) -> Option<u32> {
        let t = self.twin[h as usize];
        (t != INVALID).then_some(t)
    }

    /// Face of half-edge `h`.
    #[inline]
    #[must_use]
    pub fn face_of(&self, h: u32) -> u32 {
        h / N as u32
    }

    /// True if `h` has no twin.
    #[inline]
    #[must_use]
    pub fn is_border_halfedge(&self, h: u32) -> bool {
        self.twin[h as usize] == INVALID
    }

    /// An outgoing half-edge of `v`; for a border vertex, the outgoing border half-edge.
    #[inline]
    #[must_use]
    pub fn vertex_halfedge(&self, v: u32) -> u32 {
        self.vert_he[v as usize]
    }

    /// True if `v` lies on the border.
    #[must_use]
    pub fn is_border_vertex(&self, v: u32) -> bool {
        self.is_border_halfedge(self.vert_he[v as usize])
    }

    /// Outgoing half-edges of `v`, counter-clockwise, starting at [`Self::vertex_halfedge`].
    pub fn outgoing(&self, v: u32) -> Outgoing<'_, N> {
        let first = self.vert_he[v as usize];
        Outgoing { mesh: self, first, cur: first }
    }

    /// Number of distinct edges at `v` (faces around it, plus one on the border).
    #[must_use]
    pub fn valence(&self, v: u32) -> usize {
        self.outgoing(v).count() + usize::from(self.is_border_vertex(v))
    }

    /// Vertices adjacent to `v` along edges, counter-clockwise.
    pub fn neighbors(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        let border = self.is_border_vertex(v);
        let last = border.then(|| {
            let mut h = self.vert_he[v as usize];
            for g in self.outgoing(v) {
                h = g;
            }
            self.origin(self.prev(h))
        });
        self.outgoing(v).map(|h| self.dest(h)).chain(last)
    }

    /// One half-edge per undirected edge (the border one, or the lower-numbered of a pair).
    pub fn edges(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.corners.len() as u32).filter(|&h| {
            let t = self.twin[h as usize];
            t == INVALID || h < t
        })
    }

    /// Number of undirected edges.
    #[must_use]
    pub fn edge_count(&self) -> usize {
        let border = self.twin.iter().filter(|&&t| t == INVALID).count();
        (self.corners.len() - border) / 2 + border
    }

    /// Border loops as vertex sequences, each following the border half-edges; loops are
    /// listed in order of their lowest half-edge.
    #[must_use]
    pub fn border_loops(&self) -> Vec<Vec<u32>> {
        let mut seen = vec![false; self.corners.len()];
        let mut loops = Vec::new();
        for h0 in 0..self.corners.len() as u32 {
            if self.twin[h0 as usize] != INVALID || seen[h0 as usize] {
                continue;
            }
            let mut lp = Vec::new();
            let mut h = h0;
            while !seen[h as usize] {
                seen[h as usize] = true;
                lp.push(self.origin(h));
                // the outgoing border half-edge of the destination continues the loop
                h = self.vert_he[self.dest(h) as usize];
            }
            loops.push(lp);
        }
        loops
    }

    /// Connected components (over edges): the component index of each face, and the count.
    #[must_use]
    pub fn face_components(&self) -> (Vec<u32>, usize) {
        let mut comp = vec![INVALID; self.face_count()];
        let mut count = 0u32;
        let mut stack = Vec::new();
        for f0 in 0..self.face_count() {
            if comp[f0] != INVALID {
                continue;
            }
            comp[f0] = count;
            stack.push(f0 as u32);
            while let Some(f) = stack.pop() {
                for h in f * N as u32..(f + 1) * N as u32 {
                    if let Some(t) = self.twin(h) {
                        let g = self.face_of(t) as usize;
                        if comp[g] == INVALID {
                            comp[g] = count;
                            stack.push(g as u32);
                        }
                    }
                }
            }
            count += 1;
        }
        (comp, count as usize)
    }

    /// Euler characteristic V - E + F.
    #[must_use]
    pub fn euler_characteristic(&self) -> i64 {
        self.vertex_count() as i64 - self.edge_count() as i64 + self.face_count() as i64
    }

    /// Total genus: `(2C - chi - B) / 2` summed over components.
    #[must_use]
    pub fn genus(&self) -> i64 {
        let c = self.face_components().1 as i64;
        let b = self.border_loops().len() as i64;
        (2 * c - self.euler_characteristic() - b) / 2
    }

    /// Axis-aligned bounding box `(min, max)`.
    #[must_use]
    pub fn bbox(&self) -> (DVec3, DVec3) {
        bbox(&self.positions)
    }

    /// Length of the bounding-box diagonal.
    #[must_use]
    pub fn bbox_diagonal(&self) -> f64 {
        let (lo, hi) = self.bbox();
        (hi - lo).length()
    }

    /// Re-checks every invariant of the type from scratch (for tests and debugging; the
    /// constructor already guarantees them and positions cannot break them, except
    /// finiteness, which is checked too). O(faces · log valence).
    ///
    /// # Errors
    /// The first broken invariant.
    pub fn check_invariants(&self) -> Result<(), MeshError> {
        for (v, p) in self.positions.iter().enumerate() {
            for c in p.to_array() {
                if !c.is_finite() {
                    return Err(MeshError::NonFiniteCoordinate { vertex: v as u32, value: c });
                }
            }
        }
        let k = halfedge::build::<N>(&self.corners, self.positions.len())?;
        for h in 0..self.corners.len() {
            if k.twin[h] != self.twin[h] {
                return Err(MeshError::TwinMismatch { halfedge: h as u32, twin: self.twin[h] });
            }
        }
        for (v, &h) in self.vert_he.iter().enumerate() {
            if h == INVALID {
                return Err(MeshError::IsolatedVertex { vertex: v as u32 });
            }
            let border = k.vert_he[v] != INVALID && k.twin[k.vert_he[v] as usize] == INVALID;
            if h as usize >= self.corners.len()
                || self.corners[h as usize] != v as u32
                || (border && self.twin[h as usize] != INVALID)
            {
                return Err(MeshError::BadVertexHalfedge { vertex: v as u32, halfedge: h });
            }
        }
        Ok(())
    }

    /// Panics with the broken invariant if [`Self::check_invariants`] fails.
    ///
    /// # Panics
    /// If any invariant is broken.
    #[track_caller]
    pub fn assert_invariants(&self) {
        if let Err(e) = self.check_invariants() {
            panic!("mesh invariant broken: {e}");
        }
    }

    /// Converts to a [`PolyMesh`] (same vertex and face order).
    #[must_use]
    pub fn to_poly(&self) -> PolyMesh {
        let mut p = PolyMesh::new();
        p.positions = self.positions.clone();
        p.corners = self.corners.clone();
        p.starts = (0..=self.face_count() as u32).map(|f| f * N as u32).collect();
        p
    }
}

/// Iterator over the outgoing half-edges of a vertex, counter-clockwise.
#[derive(Debug, Clone)]
pub struct Outgoing<'a, const N: usize> {
    mesh: &'a NGonMesh<N>,
    first: u32,
    cur: u32,
}

impl<const N: usize> Iterator for Outgoing<'_, N> {
    type Item = u32;
    fn next(&mut self) -> Option<u32> {
        if self.cur == INVALID {
            return None;
        }
        let h = self.cur;
        let t = self.mesh.twin[halfedge::prev::<N>(h) as usize];
        self.cur = if t == self.first { INVALID } else { t };
        Some(h)
    }
}

/// Bounding box of a point set (`(+inf, -inf)` for an empty set).
#[must_use]
pub fn bbox(points: &[DVec3]) -> (DVec3, DVec3) {
    points.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)))
}

impl QuadMesh {
    /// Number of quads.
    #[must_use]
    pub fn quad_count(&self) -> usize {
        self.face_count()
    }

    /// Splits every quad on its shorter diagonal (ties: the 0-2 diagonal) into a triangle
    /// mesh with the same vertices. Returns the triangles; face `f` gives triangles `2f`, `2f+1`.
    #[must_use]
    pub fn triangulate_shorter_diagonal(&self) -> Vec<[u32; 3]> {
        let mut out = Vec::with_capacity(self.face_count() * 2);
        for q in self.faces() {
            let p = q.map(|v| self.positions[v as usize]);
            if p[0].distance_squared(p[2]) <= p[1].distance_squared(p[3]) {
                out.push([q[0], q[1], q[2]]);
                out.push([q[0], q[2], q[3]]);
            } else {
                out.push([q[0], q[1], q[3]]);
                out.push([q[1], q[2], q[3]]);
            }
        }
        out
    }
}

impl TriMesh {
    /// Number of triangles.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.face_count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: u32) -> QuadMesh {
        let (p, f) = crate::mesh::test_grid(n, n);
        QuadMesh::from_faces(p, &f).unwrap()
    }

    #[test]
    fn grid_topology() {
        let m = grid(3);
        m.assert_invariants();
        assert_eq!(m.quad_count(), 9);
        assert_eq!(m.edge_count(), 24);
        assert_eq!(m.euler_characteristic(), 1);
        assert_eq!(m.border_loops().len(), 1);
        assert_eq!(m.border_loops()[0].len(), 12);
        assert_eq!(m.genus(), 0);
        assert_eq!(m.valence(5), 4);
        assert_eq!(m.valence(0), 2);
        assert_eq!(m.valence(1), 3);
        let mut nb: Vec<u32> = m.neighbors(1).collect();
        nb.sort();
        assert_eq!(nb, vec![0, 2, 5]);
        let mut nb: Vec<u32> = m.neighbors(5).collect();
        nb.sort();
        assert_eq!(nb, vec![1, 4, 6, 9]);
    }

    #[test]
    fn rejects_unused_vertex_and_nan() {
        let mut p = vec![DVec3::ZERO; 5];
        p[1] = DVec3::X;
        assert!(matches!(TriMesh::from_faces(p.clone(), &[[0, 1, 2]]), Err(MeshError::IsolatedVertex { vertex: 3 })));
        p[2] = DVec3::new(f64::NAN, 0.0, 0.0);
        assert!(matches!(TriMesh::from_faces(p, &[[0, 1, 2]]), Err(MeshError::NonFiniteCoordinate { vertex: 2, .. })));
    }
}

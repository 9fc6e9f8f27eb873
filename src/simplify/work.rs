//! The simplifier's working mesh: a quad half-edge structure with **stable slots**.
//!
//! Face `f` owns half-edges `4f..4f+4` as in [`QuadMesh`]; half-edge `h` leaves `hv[h]`.
//! Unlike `QuadMesh`, elements are never moved: a removed face keeps its slot with origins set
//! to [`INVALID`], a removed vertex has `vhe == INVALID`. Stable slots mean that vertex and
//! face ids stay the ids of the mesh it was made from for the whole run (the simplifier's
//! spatially renumbered copy of `M0`; the driver translates records back), so heap entries
//! and log records never need renaming (the alternative, swap-remove, renames the last element on
//! every removal and would force every record and heap entry that mentions it to be fixed up).
//! [`WorkMesh::to_quad_mesh`] compacts the live elements at the end.

use crate::mesh::{MeshError, QuadMesh, INVALID};
use glam::DVec3;

/// Next half-edge in the same quad.
#[inline]
pub(crate) const fn next(h: u32) -> u32 {
    (h & !3) | ((h + 1) & 3)
}

/// Previous half-edge in the same quad.
#[inline]
pub(crate) const fn prev(h: u32) -> u32 {
    (h & !3) | ((h + 3) & 3)
}

/// Half-edge `i` steps after `h` in the same quad.
#[inline]
pub(crate) const fn step(h: u32, i: u32) -> u32 {
    (h & !3) | ((h + i) & 3)
}

/// The quad of half-edge `h`.
#[inline]
pub(crate) const fn face_of(h: u32) -> u32 {
    h >> 2
}

/// A quad's normal direction (not normalised): the cross product of its diagonals, which is
/// robust for non-planar quads and twice the area vector of a planar one.
#[inline]
pub(crate) fn quad_normal(p: [DVec3; 4]) -> DVec3 {
    (p[2] - p[0]).cross(p[3] - p[1])
}

/// Working quad mesh with stable slots (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct WorkMesh {
    /// Vertex positions (meaningless for dead vertices).
    pub pos: Vec<DVec3>,
    /// Origin vertex of each half-edge; `INVALID` for half-edges of dead faces.
    pub(crate) hv: Vec<u32>,
    /// Twin of each half-edge; `INVALID` on the border (and for dead faces).
    pub(crate) twin: Vec<u32>,
    /// One outgoing half-edge per vertex, the border one for border vertices; `INVALID` when
    /// the vertex is dead.
    pub(crate) vhe: Vec<u32>,
    live_faces: usize,
    live_verts: usize,
}

impl WorkMesh {
    /// Copies a checked quad mesh.
    pub fn from_quad_mesh(m: &QuadMesh) -> Self {
        let twin = (0..m.halfedge_count() as u32).map(|h| m.twin(h).unwrap_or(INVALID)).collect();
        WorkMesh {
            pos: m.positions().to_vec(),
            hv: m.corners().to_vec(),
            twin,
            vhe: (0..m.vertex_count() as u32).map(|v| m.vertex_halfedge(v)).collect(),
            live_faces: m.quad_count(),
            live_verts: m.vertex_count(),
        }
    }

    /// Live quads.
    pub fn quad_count(&self) -> usize {
        self.live_faces
    }

    /// Live vertices.
    #[cfg(test)]
    pub fn vertex_count(&self) -> usize {
        self.live_verts
    }

    /// Number of face slots (live or dead).
    pub fn face_slots(&self) -> usize {
        self.hv.len() / 4
    }

    /// Number of vertex slots (live or dead).
    pub fn vertex_slots(&self) -> usize {
        self.vhe.len()
    }

    #[inline]
    pub fn face_alive(&self, f: u32) -> bool {
        self.hv[4 * f as usize] != INVALID
    }

    #[inline]
    pub fn vertex_alive(&self, v: u32) -> bool {
        self.vhe[v as usize] != INVALID
    }

    #[inline]
    pub fn origin(&self, h: u32) -> u32 {
        self.hv[h as usize]
    }

    #[inline]
    pub fn dest(&self, h: u32) -> u32 {
        self.hv[next(h) as usize]
    }

    #[inline]
    pub fn twin(&self, h: u32) -> u32 {
        self.twin[h as usize]
    }

    /// Corners of quad `f` (for a dead face, four `INVALID`).
    #[inline]
    pub fn quad(&self, f: u32) -> [u32; 4] {
        let b = 4 * f as usize;
        [self.hv[b], self.hv[b + 1], self.hv[b + 2], self.hv[b + 3]]
    }

    #[inline]
    pub fn is_border_he(&self, h: u32) -> bool {
        self.twin[h as usize] == INVALID
    }

    #[inline]
    pub fn is_border_vertex(&self, v: u32) -> bool {
        self.is_border_he(self.vhe[v as usize])
    }

    /// Outgoing half-edges of `v`, counter-clockwise from `vhe[v]`.
    #[inline]
    pub fn outgoing(&self, v: u32) -> Fan<'_> {
        let first = self.vhe[v as usize];
        Fan { m: self, first, cur: first, guard: 0 }
    }

    /// Number of edges at `v`.
    pub fn valence(&self, v: u32) -> usize {
        self.outgoing(v).count() + usize::from(self.is_border_vertex(v))
    }

    /// The other corners of the faces around `v`, face by face (a corner shared by two faces
    /// comes twice).
    pub fn star_corners(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        self.outgoing(v).flat_map(move |h| (1..4).map(move |k| self.origin(step(h, k))))
    }

    /// Edge neighbours of `v` (counter-clockwise), appended to `out`.
    pub fn neighbors_into(&self, v: u32, out: &mut Vec<u32>) {
        self.for_each_neighbor(v, |u| out.push(u));
    }

    /// `f` for each edge neighbour of `v`, counter-clockwise (as [`Self::neighbors_into`]
    /// lists them, without a buffer).
    #[inline]
    pub fn for_each_neighbor(&self, v: u32, mut f: impl FnMut(u32)) {
        let mut last = INVALID;
        for h in self.outgoing(v) {
            f(self.dest(h));
            last = h;
        }
        if self.is_border_vertex(v) && last != INVALID {
            f(self.origin(prev(last)));
        }
    }

    /// The border neighbours `(previous, next)` of border vertex `v` along its border loop.
    pub fn border_neighbors(&self, v: u32) -> (u32, u32) {
        let h = self.vhe[v as usize];
        let mut last = h;
        for g in self.outgoing(v) {
            last = g;
        }
        (self.origin(prev(last)), self.dest(h))
    }

    /// True if `a` and `b` are joined by an edge.
    pub fn adjacent(&self, a: u32, b: u32) -> bool {
        let mut last = INVALID;
        for h in self.outgoing(a) {
            if self.dest(h) == b {
                return true;
            }
            last = h;
        }
        self.is_border_vertex(a) && last != INVALID && self.origin(prev(last)) == b
    }

    /// True if putting the vertices `movers` at `to` turns some quad around them (other than
    /// `skip`) over: its normal reverses or vanishes. Checked before collapses and smoothing
    /// moves so that no step folds the surface (the tests measure flipped faces against the
    /// reference).
    pub fn would_flip(&self, movers: &[u32], to: DVec3, skip: u32) -> bool {
        for &v in movers {
            for h in self.outgoing(v) {
                let f = face_of(h);
                if f == skip {
                    continue;
                }
                let q = self.quad(f);
                let old = quad_normal(q.map(|x| self.pos[x as usize]));
                let new = quad_normal(q.map(|x| if movers.contains(&x) { to } else { self.pos[x as usize] }));
                // reversed, or collapsed to (almost) nothing relative to the old area
                if old.dot(new) <= 1e-6 * old.length_squared() {
                    return true;
                }
            }
        }
        false
    }

    /// [`Self::would_flip`] for one vertex and no skipped face: the hot path of smoothing.
    /// The same test (quad normal `(p2 - p0) x (p3 - p1)`, which does not depend on the corner
    /// it starts from), walking the fan directly: only the diagonal through `v` changes.
    pub fn would_flip_one(&self, v: u32, to: DVec3) -> bool {
        let (hv, twin, pos) = (&self.hv, &self.twin, &self.pos);
        let x = pos[v as usize];
        let first = self.vhe[v as usize];
        if first == INVALID {
            return false;
        }
        let mut h = first;
        // a fan has at most one half-edge per face, which bounds the walk
        for _ in 0..hv.len() / 4 {
            let h1 = next(h);
            let a = pos[hv[h1 as usize] as usize];
            let b = pos[hv[next(h1) as usize] as usize];
            let c = pos[hv[prev(h) as usize] as usize];
            let d = c - a;
            let old = (b - x).cross(d);
            let new = (b - to).cross(d);
            if old.dot(new) <= 1e-6 * old.length_squared() {
                return true;
            }
            let t = twin[prev(h) as usize];
            if t == INVALID || t == first {
                break;
            }
            h = t;
        }
        false
    }

    /// True if moving `v` to `to` makes more corners of its quads fold back (a corner
    /// triangle's normal against its quad's normal) than before. [`Self::would_flip_one`]
    /// sees only a quad's vector area, which a thin quad lying along a feature line can keep
    /// while it folds over itself; vertices sliding along lines, and over-relaxed free
    /// vertices, are checked with this too.
    pub fn would_fold(&self, v: u32, to: DVec3) -> bool {
        let folded = |p: [DVec3; 4]| {
            let n = quad_normal(p);
            (0..4).filter(|&i| (p[(i + 1) % 4] - p[i]).cross(p[(i + 3) % 4] - p[i]).dot(n) <= 0.0).count()
        };
        self.outgoing(v).any(|h| {
            let corners = self.quad(face_of(h));
            let q = corners.map(|u| self.pos[u as usize]);
            let moved = corners.map(|u| if u == v { to } else { self.pos[u as usize] });
            folded(moved) > folded(q)
        })
    }

    /// Links two half-edges as twins (either may be `INVALID`, which makes the other a border
    /// half-edge).
    #[inline]
    pub(crate) fn link(&mut self, a: u32, b: u32) {
        if a != INVALID {
            self.twin[a as usize] = b;
        }
        if b != INVALID {
            self.twin[b as usize] = a;
        }
    }

    /// Re-establishes `vhe[v]` from a known outgoing half-edge `h` of `v`: rotates clockwise
    /// to the border half-edge if there is one.
    pub(crate) fn set_vertex_he(&mut self, v: u32, h: u32) {
        debug_assert_eq!(self.hv[h as usize], v);
        let mut g = h;
        // A fan cannot be longer than the number of half-edges; the guard only protects
        // against a corrupted structure in debug builds.
        for _ in 0..self.hv.len() {
            let t = self.twin[g as usize];
            if t == INVALID {
                break;
            }
            g = next(t);
            if g == h {
                break;
            }
        }
        self.vhe[v as usize] = g;
    }

    /// Marks face `f` dead.
    pub(crate) fn kill_face(&mut self, f: u32) {
        for h in 4 * f..4 * f + 4 {
            self.hv[h as usize] = INVALID;
            self.twin[h as usize] = INVALID;
        }
        self.live_faces -= 1;
    }

    /// Marks vertex `v` dead.
    pub(crate) fn kill_vertex(&mut self, v: u32) {
        self.vhe[v as usize] = INVALID;
        self.live_verts -= 1;
    }

    /// True if `v` is a doublet whose two quads share all four corners (a two-quad closed
    /// component, which no operation can simplify further).
    pub fn is_pillow_vertex(&self, v: u32) -> bool {
        let h = self.vhe[v as usize];
        let g = self.twin[prev(h) as usize];
        if g == INVALID {
            return false;
        }
        let (mut a, mut b) = (self.quad(face_of(h)), self.quad(face_of(g)));
        a.sort_unstable();
        b.sort_unstable();
        a == b
    }

    /// Compacts live elements into a [`QuadMesh`]; returns it and, for each output vertex,
    /// its slot here. Vertex and face order follow slot order.
    ///
    /// # Errors
    /// Only if the working mesh is broken (a bug), as the `QuadMesh` constructor checks.
    pub fn to_quad_mesh(&self) -> Result<(QuadMesh, Vec<u32>), MeshError> {
        let (vs, fs): (Vec<u32>, Vec<u32>) =
            ((0..self.vertex_slots() as u32).collect(), (0..self.face_slots() as u32).collect());
        let slots = vs.iter().copied().filter(|&v| self.vertex_alive(v)).collect();
        Ok((self.to_quad_mesh_in(&vs, &fs)?, slots))
    }

    /// [`Self::to_quad_mesh`] with the live vertices and faces in the order they have in
    /// `vertices` and `faces` (orders of all the slots).
    pub fn to_quad_mesh_in(&self, vertices: &[u32], faces: &[u32]) -> Result<QuadMesh, MeshError> {
        let mut map = vec![INVALID; self.vhe.len()];
        let mut positions = Vec::with_capacity(self.live_verts);
        for &v in vertices {
            if self.vertex_alive(v) {
                map[v as usize] = positions.len() as u32;
                positions.push(self.pos[v as usize]);
            }
        }
        let mut corners = Vec::with_capacity(self.live_faces * 4);
        for &f in faces {
            if self.face_alive(f) {
                corners.extend(self.quad(f).map(|v| map[v as usize]));
            }
        }
        QuadMesh::from_corners(positions, corners)
    }

    /// Checks every structural invariant (O(n)); for tests and debug assertions.
    ///
    /// Faces have four distinct live vertices, twins are symmetric and reversed, no two edges
    /// join the same vertex pair, `vhe` is an outgoing (border, where there is one) half-edge,
    /// each vertex's corners form one fan, no live vertex is unused, no singlet, and doublets
    /// (interior valence 2) only if `allow_doublets`.
    #[cfg(test)]
    pub fn check(&self, allow_doublets: bool) -> Result<(), MeshError> {
        self.check_with(|_| allow_doublets)
    }

    /// Checks every structural invariant, as `check` (for tests) does, with doublets allowed
    /// exactly at the vertices `allow_doublet` accepts.
    pub fn check_with(&self, allow_doublet: impl Fn(u32) -> bool) -> Result<(), MeshError> {
        let mut corners_of = vec![0usize; self.vhe.len()];
        let mut live_f = 0;
        for f in 0..self.face_slots() as u32 {
            if !self.face_alive(f) {
                if (4 * f..4 * f + 4).any(|h| self.hv[h as usize] != INVALID || self.twin[h as usize] != INVALID) {
                    return Err(MeshError::TwinMismatch { halfedge: 4 * f, twin: self.twin[4 * f as usize] });
                }
                continue;
            }
            live_f += 1;
            let q = self.quad(f);
            for i in 0..4 {
                let v = q[i];
                if v as usize >= self.vhe.len() || self.vhe[v as usize] == INVALID {
                    return Err(MeshError::IndexOutOfRange { face: f, index: v, vertex_count: self.vhe.len() });
                }
                if q[..i].contains(&v) {
                    return Err(MeshError::RepeatedVertex { face: f, vertex: v });
                }
                corners_of[v as usize] += 1;
            }
            for h in 4 * f..4 * f + 4 {
                let t = self.twin[h as usize];
                if t == INVALID {
                    continue;
                }
                if self.twin[t as usize] != h || self.origin(t) != self.dest(h) || self.dest(t) != self.origin(h) {
                    return Err(MeshError::TwinMismatch { halfedge: h, twin: t });
                }
            }
        }
        let mut live_v = 0;
        let mut nb = Vec::new();
        for v in 0..self.vhe.len() as u32 {
            let h = self.vhe[v as usize];
            if h == INVALID {
                continue;
            }
            live_v += 1;
            if h as usize >= self.hv.len() || self.hv[h as usize] != v {
                return Err(MeshError::BadVertexHalfedge { vertex: v, halfedge: h });
            }
            // vhe must be the border half-edge if v is on the border
            let seen = self.outgoing(v).count();
            let mut has_border = false;
            for g in self.outgoing(v) {
                has_border |= self.is_border_he(g);
            }
            if has_border && !self.is_border_he(h) {
                return Err(MeshError::BadVertexHalfedge { vertex: v, halfedge: h });
            }
            if seen != corners_of[v as usize] {
                return Err(MeshError::NonManifoldVertex { vertex: v, corners: corners_of[v as usize] });
            }
            nb.clear();
            self.neighbors_into(v, &mut nb);
            let n = nb.len();
            if n < 2 {
                return Err(MeshError::Singlet { vertex: v });
            }
            if n == 2 && !self.is_border_vertex(v) && !allow_doublet(v) && !self.is_pillow_vertex(v) {
                return Err(MeshError::Doublet { vertex: v });
            }
            nb.sort_unstable();
            if nb.windows(2).any(|w| w[0] == w[1]) {
                let other = nb.windows(2).find(|w| w[0] == w[1]).map_or(v, |w| w[0]);
                return Err(MeshError::NonManifoldEdge {
                    a: v.min(other),
                    b: v.max(other),
                    count: 2,
                    first_face: face_of(h),
                });
            }
            if nb.contains(&v) {
                return Err(MeshError::SelfEdge { halfedge: h, vertex: v });
            }
        }
        if live_f != self.live_faces || live_v != self.live_verts {
            return Err(MeshError::Empty { vertices: live_v, faces: live_f });
        }
        // Cross-check against the from-scratch builder on the compacted mesh (catches any
        // twin that is symmetric but wrong).
        let (m, _) = self.to_quad_mesh()?;
        m.check_invariants()
    }
}

/// The connectivity of a few faces and their corners, saved so that a tentative operation
/// can be undone exactly (see [`WorkMesh::snapshot`]).
#[derive(Debug, Clone)]
pub(crate) struct Snapshot {
    he: Vec<(u32, u32, u32)>,
    vhe: Vec<(u32, u32)>,
}

impl Snapshot {
    /// Puts the saved half-edges and vertex half-edges back.
    pub fn restore(&self, m: &mut WorkMesh) {
        for &(g, v, t) in &self.he {
            m.hv[g as usize] = v;
            m.twin[g as usize] = t;
        }
        for &(v, h) in self.vhe.iter().rev() {
            m.vhe[v as usize] = h;
        }
    }
}

impl WorkMesh {
    /// Saves the half-edges of `faces`, the twins pointing into them and the outgoing
    /// half-edges of their corners: everything an operation that rewrites only these faces
    /// (a rotation) can change.
    pub(crate) fn snapshot(&self, faces: &[u32]) -> Snapshot {
        let mut he = Vec::with_capacity(faces.len() * 6);
        let mut vhe = Vec::with_capacity(faces.len() * 4);
        for &f in faces {
            for g in 4 * f..4 * f + 4 {
                he.push((g, self.hv[g as usize], self.twin[g as usize]));
                let t = self.twin[g as usize];
                if t != INVALID && !faces.contains(&face_of(t)) {
                    he.push((t, self.hv[t as usize], self.twin[t as usize]));
                }
                let v = self.hv[g as usize];
                vhe.push((v, self.vhe[v as usize]));
            }
        }
        Snapshot { he, vhe }
    }
}

/// Counter-clockwise fan of outgoing half-edges around a vertex.
#[derive(Debug, Clone)]
pub(crate) struct Fan<'a> {
    m: &'a WorkMesh,
    first: u32,
    cur: u32,
    guard: u32,
}

impl Iterator for Fan<'_> {
    type Item = u32;
    #[inline]
    fn next(&mut self) -> Option<u32> {
        if self.cur == INVALID {
            return None;
        }
        let h = self.cur;
        let t = self.m.twin[prev(h) as usize];
        self.guard += 1;
        // The guard bounds the walk on a corrupted structure (never reached on a valid one:
        // a fan has at most one half-edge per face).
        self.cur = if t == self.first || self.guard as usize > self.m.hv.len() / 4 { INVALID } else { t };
        Some(h)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// An `n` x `m` grid of unit quads in the z = 0 plane.
    pub(crate) fn grid(n: u32, m: u32) -> QuadMesh {
        let (p, f) = crate::mesh::test_grid(n, m);
        QuadMesh::from_faces(p, &f).unwrap()
    }

    #[test]
    fn a_fold_that_keeps_the_vector_area_is_caught() {
        // one unit quad: corners 0 (0,0), 1 (1,0), 3 (1,1), 2 (0,1)
        let w = WorkMesh::from_quad_mesh(&grid(1, 1));
        let inward = DVec3::new(0.2, 0.2, 0.0); // corner (1,1) pulled past the diagonal 1-2
        assert!(!w.would_flip_one(3, inward), "the vector area keeps its sign");
        assert!(w.would_fold(3, inward));
        assert!(!w.would_fold(3, DVec3::new(0.8, 1.3, 0.0)), "still convex");
    }

    #[test]
    fn round_trips_a_grid() {
        let g = grid(4, 3);
        let w = WorkMesh::from_quad_mesh(&g);
        w.check(false).unwrap();
        let (back, slots) = w.to_quad_mesh().unwrap();
        assert_eq!(back, g);
        assert_eq!(slots, (0..20).collect::<Vec<u32>>());
        assert_eq!(w.valence(6), 4);
        assert!(w.adjacent(6, 7) && !w.adjacent(6, 12));
    }

    #[test]
    fn would_flip_one_agrees_with_would_flip() {
        // every vertex of a grid (corners, border, interior) moved to points around it, near
        // and across its neighbours: the fast path gives the general test's answer
        let w = WorkMesh::from_quad_mesh(&grid(4, 3));
        let mut flips = 0;
        for v in 0..w.vertex_slots() as u32 {
            for k in 0..48 {
                let a = k as f64 * 0.7;
                let r = 0.2 + 0.1 * (k % 16) as f64;
                let to = w.pos[v as usize] + DVec3::new(r * a.cos(), r * a.sin(), 0.3 * (k % 3) as f64 - 0.3);
                let general = w.would_flip(&[v], to, INVALID);
                assert_eq!(w.would_flip_one(v, to), general, "vertex {v} to {to}");
                flips += usize::from(general);
            }
        }
        assert!(flips > 50, "the moves must include flipping ones ({flips})");
    }
}

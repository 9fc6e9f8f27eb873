//! What the rasterizer needs from a [`PolyMesh`]: the drawable faces, their triangles and
//! normals, the unique polygon edges with the faces on each side, and vertex valences.
//!
//! A face is drawable when it has at least 3 corners, every corner index is in range and
//! every corner position is finite. Other faces are skipped (not drawn, their edges neither);
//! `PolyMesh` is unchecked input, so this is the only validation the renderer relies on.

use crate::PolyMesh;
use glam::DVec3;

/// "No face" in face-id buffers and edge records.
pub(crate) const NO_FACE: u32 = u32::MAX;

/// A polygon edge (`a < b`) and up to two of the faces that use it (`f1 == NO_FACE` on a
/// border; on a non-manifold edge the faces after the second are not recorded).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Edge {
    pub(crate) a: u32,
    pub(crate) b: u32,
    pub(crate) f0: u32,
    pub(crate) f1: u32,
}

/// Irregular-vertex classes for the valence highlight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum ValenceClass {
    /// Valence 2 or less.
    Two,
    /// Valence 3.
    Three,
    /// Valence 5.
    Five,
    /// Valence 6 or more.
    SixPlus,
}

/// A mesh prepared for drawing.
#[derive(Debug)]
pub(crate) struct Scene<'a> {
    pub(crate) mesh: &'a PolyMesh,
    /// Triangles to fill: corner vertex ids and the face they belong to.
    pub(crate) tris: Vec<([u32; 3], u32)>,
    /// Newell normal (not normalised; zero for skipped or zero-area faces) per face.
    pub(crate) normals: Vec<DVec3>,
    /// Centroid per face (zero for skipped faces).
    pub(crate) centroids: Vec<DVec3>,
    /// Unique polygon edges, sorted by `(a, b)`.
    pub(crate) edges: Vec<Edge>,
    /// True for vertices used by at least one drawable face.
    pub(crate) used: Vec<bool>,
    /// Per face: +1 if it belongs to a closed, consistently oriented component whose signed
    /// volume is positive (normals point out), -1 if negative (normals point in), 0 if
    /// unknown (open, non-manifold, inconsistent or flat component; skipped faces).
    pub(crate) orientation: Vec<i8>,
    /// Drawable faces around each vertex (CSR: `ring_faces[ring_starts[v]..ring_starts[v + 1]]`),
    /// in face order.
    ring_starts: Vec<u32>,
    ring_faces: Vec<u32>,
}

impl<'a> Scene<'a> {
    /// Prepares `mesh`. O(corners · log corners).
    pub(crate) fn new(mesh: &'a PolyMesh) -> Scene<'a> {
        let n = mesh.positions.len();
        let fc = mesh.face_count();
        let mut tris = Vec::with_capacity(mesh.corners.len().saturating_sub(2 * fc));
        let mut normals = vec![DVec3::ZERO; fc];
        let mut centroids = vec![DVec3::ZERO; fc];
        let mut used = vec![false; n];
        // (min, max, face, traversed from max to min)
        let mut half: Vec<(u32, u32, u32, bool)> = Vec::with_capacity(mesh.corners.len());
        for f in 0..fc {
            let Some(face) = checked_face(mesh, f) else { continue };
            let p = |i: usize| mesh.positions[face[i] as usize];
            let k = face.len();
            let mut nrm = DVec3::ZERO;
            let mut c = DVec3::ZERO;
            for i in 0..k {
                let (u, v) = (p(i), p((i + 1) % k));
                // Newell's method: exact for planar polygons, a robust average otherwise.
                nrm += DVec3::new((u.y - v.y) * (u.z + v.z), (u.z - v.z) * (u.x + v.x), (u.x - v.x) * (u.y + v.y));
                c += u;
            }
            normals[f] = nrm;
            centroids[f] = c / k as f64;
            let fid = f as u32;
            match k {
                3 => tris.push(([face[0], face[1], face[2]], fid)),
                4 => {
                    let [d0, d1] = quad_split(face, [p(0), p(1), p(2), p(3)], nrm);
                    tris.push((d0, fid));
                    tris.push((d1, fid));
                }
                // Fan from the first corner: right for convex polygons, which is what
                // meshes carry beyond quads in practice (e.g. Catmull-Clark control cages).
                _ => tris.extend((1..k - 1).map(|i| ([face[0], face[i], face[i + 1]], fid))),
            }
            for i in 0..k {
                let (a, b) = (face[i], face[(i + 1) % k]);
                used[a as usize] = true;
                if a != b {
                    half.push((a.min(b), a.max(b), fid, a > b));
                }
            }
        }
        half.sort_unstable();
        let mut edges: Vec<Edge> = Vec::with_capacity(half.len() / 2 + 1);
        // Union-find over faces sharing an edge; a component is "sealed" when each of its
        // edges has exactly two uses, in opposite directions, by two different faces.
        let mut parent: Vec<u32> = (0..fc as u32).collect();
        let mut unsealed = vec![false; fc];
        for group in half.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
            let (a, b, f, _) = group[0];
            let f1 = group.iter().map(|h| h.2).find(|&g| g != f).unwrap_or(NO_FACE);
            edges.push(Edge { a, b, f0: f, f1 });
            let sealed = group.len() == 2 && group[0].3 != group[1].3 && f1 != NO_FACE;
            for h in group {
                union(&mut parent, f, h.2);
            }
            if !sealed {
                unsealed[f as usize] = true;
            }
        }
        let mut volume = vec![0.0f64; fc];
        for &(t, f) in &tris {
            let p = t.map(|v| mesh.positions[v as usize]);
            volume[find(&mut parent, f) as usize] += p[0].dot(p[1].cross(p[2]));
        }
        for f in 0..fc {
            let r = find(&mut parent, f as u32) as usize;
            if unsealed[f] {
                unsealed[r] = true;
            }
        }
        let orientation: Vec<i8> = (0..fc)
            .map(|f| {
                let r = find(&mut parent, f as u32) as usize;
                let v = volume[r];
                if unsealed[r] || checked_face(mesh, f).is_none() || v == 0.0 || !v.is_finite() {
                    0
                } else if v > 0.0 {
                    1
                } else {
                    -1
                }
            })
            .collect();
        // Vertex rings by counting sort over the (a, b, f) list would miss repeated
        // corners; build from the faces directly (each face once per distinct corner).
        let mut ring_starts = vec![0u32; n + 1];
        let mut drawable = Vec::with_capacity(fc);
        for f in 0..fc {
            if let Some(face) = checked_face(mesh, f) {
                drawable.push(f);
                for (i, &v) in face.iter().enumerate() {
                    if !face[..i].contains(&v) {
                        ring_starts[v as usize + 1] += 1;
                    }
                }
            }
        }
        for v in 0..n {
            ring_starts[v + 1] += ring_starts[v];
        }
        let mut ring_faces = vec![0u32; ring_starts[n] as usize];
        let mut next = ring_starts.clone();
        for &f in &drawable {
            let face = mesh.face(f);
            for (i, &v) in face.iter().enumerate() {
                if !face[..i].contains(&v) {
                    ring_faces[next[v as usize] as usize] = f as u32;
                    next[v as usize] += 1;
                }
            }
        }
        Scene { mesh, tris, normals, centroids, edges, used, orientation, ring_starts, ring_faces }
    }

    /// The drawable faces that have `v` as a corner, in face order.
    #[inline]
    pub(crate) fn ring(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.ring_faces[self.ring_starts[v] as usize..self.ring_starts[v + 1] as usize]
    }

    /// Positions of the vertices used by drawable faces (what the camera is fitted to).
    pub(crate) fn used_points(&self) -> impl Iterator<Item = &DVec3> + Clone + '_ {
        self.mesh.positions.iter().zip(&self.used).filter_map(|(p, &u)| u.then_some(p))
    }

    /// The irregular vertices and their class, in vertex order.
    ///
    /// The valence of a vertex is its number of distinct incident edges. Interior vertices
    /// are regular at valence 4. A border vertex counts one more than its edges (the missing
    /// face side), so a border vertex with 3 edges is regular and a corner with 2 edges shows
    /// as valence 3: the usual convention for quad meshes, where a straight border is
    /// regular and a convex corner is a valence-3 singularity.
    pub(crate) fn irregular_vertices(&self) -> Vec<(u32, ValenceClass)> {
        let n = self.mesh.positions.len();
        let mut valence = vec![0u32; n];
        let mut border = vec![false; n];
        for e in &self.edges {
            valence[e.a as usize] += 1;
            valence[e.b as usize] += 1;
            if e.f1 == NO_FACE {
                border[e.a as usize] = true;
                border[e.b as usize] = true;
            }
        }
        (0..n)
            .filter(|&v| self.used[v])
            .filter_map(|v| {
                let k = valence[v] + u32::from(border[v]);
                let class = match k {
                    4 => return None,
                    0..=2 => ValenceClass::Two,
                    3 => ValenceClass::Three,
                    5 => ValenceClass::Five,
                    _ => ValenceClass::SixPlus,
                };
                Some((v as u32, class))
            })
            .collect()
    }
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let up = parent[parent[x as usize] as usize];
        parent[x as usize] = up; // path halving
        x = up;
    }
    x
}

/// Joins the sets of `a` and `b`, keeping the smaller root (deterministic).
fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        parent[ra.max(rb) as usize] = ra.min(rb);
    }
}

/// Face `f` if it is drawable.
fn checked_face(mesh: &PolyMesh, f: usize) -> Option<&[u32]> {
    let (s, e) = (*mesh.starts.get(f)? as usize, *mesh.starts.get(f + 1)? as usize);
    let face = mesh.corners.get(s..e)?;
    let ok = face.len() >= 3 && face.iter().all(|&v| mesh.positions.get(v as usize).is_some_and(|p| p.is_finite()));
    ok.then_some(face)
}

/// Splits a quad into two triangles along a diagonal whose two triangles both face the
/// same way as the quad's Newell normal `n` (so concave quads are covered exactly), the
/// shorter one if both qualify.
fn quad_split(q: &[u32], p: [DVec3; 4], n: DVec3) -> [[u32; 3]; 2] {
    let agrees = |a: usize, b: usize, c: usize| (p[b] - p[a]).cross(p[c] - p[a]).dot(n) > 0.0;
    let ok02 = agrees(0, 1, 2) && agrees(0, 2, 3);
    let ok13 = agrees(1, 2, 3) && agrees(1, 3, 0);
    let use02 = match (ok02, ok13) {
        (true, false) => true,
        (false, true) => false,
        _ => p[0].distance_squared(p[2]) <= p[1].distance_squared(p[3]),
    };
    if use02 {
        [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
    } else {
        [[q[1], q[2], q[3]], [q[1], q[3], q[0]]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_edges_are_listed_once_with_both_faces() {
        let pos = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y, DVec3::new(2.0, 0.0, 0.0)];
        let m = PolyMesh::from_faces(pos, &[vec![0, 1, 2, 3], vec![1, 4, 2]]);
        let s = Scene::new(&m);
        assert_eq!(s.edges.len(), 6);
        let shared = s.edges.iter().find(|e| (e.a, e.b) == (1, 2)).unwrap();
        assert_eq!((shared.f0, shared.f1), (0, 1));
        assert_eq!(s.edges.iter().filter(|e| e.f1 == NO_FACE).count(), 5);
        assert_eq!(s.tris.len(), 3);
        assert_eq!((s.ring(0), s.ring(1), s.ring(4)), (&[0][..], &[0, 1][..], &[1][..]));
    }

    fn cube(flip_one: bool, open: bool) -> PolyMesh {
        let p: Vec<DVec3> =
            (0..8).map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64)).collect();
        let mut faces = vec![
            vec![0, 2, 3, 1],
            vec![4, 5, 7, 6],
            vec![0, 1, 5, 4],
            vec![2, 6, 7, 3],
            vec![0, 4, 6, 2],
            vec![1, 3, 7, 5],
        ];
        if flip_one {
            faces[0].reverse();
        }
        if open {
            faces.pop();
        }
        PolyMesh::from_faces(p, &faces)
    }

    #[test]
    fn orientation_is_known_only_for_sealed_components() {
        assert_eq!(Scene::new(&cube(false, false)).orientation, vec![1; 6]);
        let mut inward = cube(false, false);
        inward.corners.reverse();
        inward.starts = vec![0, 4, 8, 12, 16, 20, 24];
        assert_eq!(Scene::new(&inward).orientation, vec![-1; 6]);
        assert_eq!(Scene::new(&cube(true, false)).orientation, vec![0; 6]);
        assert_eq!(Scene::new(&cube(false, true)).orientation, vec![0; 5]);
        // Two components: an outward cube and an open one.
        let mut two = cube(false, false);
        let open = cube(false, true);
        two.positions.extend(open.positions.iter().map(|p| *p + DVec3::X * 3.0));
        for f in open.faces() {
            let shifted: Vec<u32> = f.iter().map(|v| v + 8).collect();
            two.push_face(&shifted);
        }
        let o = Scene::new(&two).orientation;
        assert_eq!((&o[..6], &o[6..]), (&[1; 6][..], &[0; 5][..]));
    }

    #[test]
    fn concave_quad_is_split_inside() {
        // A dart: corner 2 is reflex, so only the diagonal 0-2 lies inside.
        let pos = vec![DVec3::ZERO, DVec3::new(2.0, -1.0, 0.0), DVec3::new(0.5, 0.0, 0.0), DVec3::new(2.0, 1.0, 0.0)];
        let m = PolyMesh::from_faces(pos, &[[0, 1, 2, 3]]);
        let s = Scene::new(&m);
        for (t, _) in &s.tris {
            assert!(t.contains(&0) && t.contains(&2), "split along 1-3: {t:?}");
        }
    }

    #[test]
    fn bad_faces_are_skipped() {
        let pos = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::NAN];
        let m = PolyMesh::from_faces(pos, &[vec![0, 1, 2], vec![0, 1, 3], vec![0, 1, 9], vec![0, 1]]);
        let s = Scene::new(&m);
        assert_eq!(s.tris.len(), 1);
        assert_eq!(s.edges.len(), 3);
        assert_eq!(s.used_points().count(), 3);
        assert_eq!((s.ring(0), s.ring(3)), (&[0][..], &[][..]));
    }

    #[test]
    fn grid_border_is_regular_and_corners_are_valence_three() {
        // 2x2 quads: 4 corners (2 edges), 4 border mid-points (3 edges), 1 interior (4 edges).
        let pos: Vec<DVec3> = (0..9).map(|i| DVec3::new((i % 3) as f64, (i / 3) as f64, 0.0)).collect();
        let m = PolyMesh::from_faces(pos, &[[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]]);
        let irr = Scene::new(&m).irregular_vertices();
        assert_eq!(
            irr,
            vec![
                (0, ValenceClass::Three),
                (2, ValenceClass::Three),
                (6, ValenceClass::Three),
                (8, ValenceClass::Three)
            ]
        );
    }
}

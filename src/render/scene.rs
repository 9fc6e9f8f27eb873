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
        let mut half: Vec<(u32, u32, u32)> = Vec::with_capacity(mesh.corners.len());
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
                    half.push((a.min(b), a.max(b), fid));
                }
            }
        }
        half.sort_unstable();
        let mut edges: Vec<Edge> = Vec::with_capacity(half.len() / 2 + 1);
        for &(a, b, f) in &half {
            match edges.last_mut() {
                Some(e) if e.a == a && e.b == b => {
                    if e.f1 == NO_FACE && e.f0 != f {
                        e.f1 = f;
                    }
                }
                _ => edges.push(Edge { a, b, f0: f, f1: NO_FACE }),
            }
        }
        Scene { mesh, tris, normals, centroids, edges, used }
    }

    /// Positions of the vertices used by drawable faces (what the camera is fitted to).
    pub(crate) fn used_points(&self) -> impl Iterator<Item = &DVec3> + Clone + '_ {
        self.mesh.positions.iter().zip(&self.used).filter_map(|(p, &u)| u.then_some(p))
    }

    /// True if face `f` has `v` as a corner.
    #[inline]
    pub(crate) fn face_has_vertex(&self, f: u32, v: u32) -> bool {
        self.mesh.face(f as usize).contains(&v)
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

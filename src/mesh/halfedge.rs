//! Half-edge connectivity shared by [`crate::TriMesh`] and [`crate::QuadMesh`].
//!
//! Face `f` of an `N`-gon mesh owns half-edges `N*f .. N*f + N`; half-edge `h` leaves the
//! vertex `corners[h]` and ends at `corners[next(h)]`, so next/prev are arithmetic and only
//! the `twin` array and one outgoing half-edge per vertex are stored.

use super::MeshError;

/// Marks "no element" (a border half-edge's twin, an isolated vertex's half-edge).
pub const INVALID: u32 = u32::MAX;

/// Next half-edge inside the same `N`-gon.
#[inline]
#[must_use]
pub const fn next<const N: usize>(h: u32) -> u32 {
    let n = N as u32;
    let base = h - h % n;
    base + (h + 1) % n
}

/// Previous half-edge inside the same `N`-gon.
#[inline]
#[must_use]
pub const fn prev<const N: usize>(h: u32) -> u32 {
    let n = N as u32;
    let base = h - h % n;
    base + (h + n - 1) % n
}

/// The connectivity of a pure `N`-gon mesh.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub(crate) struct Connectivity {
    /// Twin of each half-edge, or [`INVALID`] on the border.
    pub twin: Vec<u32>,
    /// One outgoing half-edge per vertex: for a border vertex the one whose twin is
    /// [`INVALID`] (so a counter-clockwise walk from it sees the whole fan); `INVALID` for an
    /// unreferenced vertex.
    pub vert_he: Vec<u32>,
}

/// Builds twins and vertex half-edges for an `N`-gon mesh given by its corner array, and
/// checks that the mesh is an oriented 2-manifold (with border).
///
/// Runs in O(corners · log(max valence)); deterministic. Faces with a repeated vertex,
/// out-of-range indices, edges with more than two faces (including two distinct edges that
/// join the same pair of vertices), inconsistent orientation and non-manifold vertices are
/// reported as the first error found in a fixed scan order. Unreferenced vertices are allowed
/// here (their `vert_he` is `INVALID`).
pub(crate) fn build<const N: usize>(corners: &[u32], vertex_count: usize) -> Result<Connectivity, MeshError> {
    let n = N;
    debug_assert_eq!(corners.len() % n, 0);
    if corners.len() >= INVALID as usize {
        return Err(MeshError::TooLarge { what: "half-edge", count: corners.len(), max: INVALID as usize - 1 });
    }
    if vertex_count >= INVALID as usize {
        return Err(MeshError::TooLarge { what: "vertex", count: vertex_count, max: INVALID as usize - 1 });
    }
    // Per-face checks first, so that later stages may assume valid, distinct indices.
    for (f, face) in corners.chunks_exact(n).enumerate() {
        for (i, &v) in face.iter().enumerate() {
            if v as usize >= vertex_count {
                return Err(MeshError::IndexOutOfRange { face: f as u32, index: v, vertex_count });
            }
            if face[..i].contains(&v) {
                return Err(MeshError::RepeatedVertex { face: f as u32, vertex: v });
            }
        }
    }
    // Outgoing half-edges grouped by origin vertex (counting sort), each group sorted by
    // destination so that the twin of a -> b is found by binary search in b's group.
    let mut start = vec![0u32; vertex_count + 1];
    for &v in corners {
        start[v as usize + 1] += 1;
    }
    for i in 0..vertex_count {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut out = vec![0u32; corners.len()];
    for (h, &v) in corners.iter().enumerate() {
        out[fill[v as usize] as usize] = h as u32;
        fill[v as usize] += 1;
    }
    let dest = |h: u32| corners[next::<N>(h) as usize];
    for v in 0..vertex_count {
        out[start[v] as usize..start[v + 1] as usize].sort_unstable_by_key(|&h| (dest(h), h));
    }
    // Range of half-edges leaving `a` towards `b`.
    let group = |a: u32, b: u32| -> &[u32] {
        let g = &out[start[a as usize] as usize..start[a as usize + 1] as usize];
        let lo = g.partition_point(|&h| dest(h) < b);
        let hi = g.partition_point(|&h| dest(h) <= b);
        &g[lo..hi]
    };
    let mut twin = vec![INVALID; corners.len()];
    for h in 0..corners.len() as u32 {
        let a = corners[h as usize];
        let b = dest(h);
        let same = group(a, b);
        let opposite = group(b, a);
        if same.len() + opposite.len() > 2 {
            return Err(MeshError::NonManifoldEdge {
                a: a.min(b),
                b: a.max(b),
                count: same.len() + opposite.len(),
                first_face: same.iter().chain(opposite).map(|&x| x / N as u32).min().unwrap_or(h / N as u32),
            });
        }
        if same.len() == 2 {
            return Err(MeshError::InconsistentOrientation {
                a,
                b,
                face_a: same[0] / N as u32,
                face_b: same[1] / N as u32,
            });
        }
        if let [t] = opposite {
            twin[h as usize] = *t;
        }
    }
    // One fan per vertex: the counter-clockwise walk from the (unique) border half-edge, or
    // from any half-edge of an interior vertex, must visit every incident corner.
    let mut vert_he = vec![INVALID; vertex_count];
    for v in 0..vertex_count {
        let g = &out[start[v] as usize..start[v + 1] as usize];
        if g.is_empty() {
            continue;
        }
        let mut border = g.iter().filter(|&&h| twin[h as usize] == INVALID);
        let first = match (border.next(), border.next()) {
            (Some(&b), None) => b,
            (None, _) => g[0],
            (Some(_), Some(_)) => return Err(MeshError::NonManifoldVertex { vertex: v as u32, corners: g.len() }),
        };
        let mut h = first;
        let mut seen = 0usize;
        loop {
            seen += 1;
            if seen > g.len() {
                break;
            }
            let t = twin[prev::<N>(h) as usize];
            if t == INVALID || t == first {
                break;
            }
            h = t;
        }
        if seen != g.len() {
            return Err(MeshError::NonManifoldVertex { vertex: v as u32, corners: g.len() });
        }
        vert_he[v] = first;
    }
    Ok(Connectivity { twin, vert_he })
}

/// Checks given twins against a corner array and derives the vertex half-edges: the same
/// checks and the same result as [`build`], in O(corners) without sorting.
///
/// The twins are verified, not trusted: each must be an involution between half-edges with
/// swapped endpoints (else [`MeshError::TwinMismatch`]); every vertex must have one fan
/// ([`MeshError::NonManifoldVertex`]) in which no neighbour appears twice (two edges joining
/// the same pair, [`MeshError::NonManifoldEdge`]). Faces are checked as in [`build`].
pub(crate) fn verify<const N: usize>(
    corners: &[u32],
    twin: Vec<u32>,
    vertex_count: usize,
) -> Result<Connectivity, MeshError> {
    if corners.len() >= INVALID as usize {
        return Err(MeshError::TooLarge { what: "half-edge", count: corners.len(), max: INVALID as usize - 1 });
    }
    if vertex_count >= INVALID as usize {
        return Err(MeshError::TooLarge { what: "vertex", count: vertex_count, max: INVALID as usize - 1 });
    }
    for (f, face) in corners.chunks_exact(N).enumerate() {
        for (i, &v) in face.iter().enumerate() {
            if v as usize >= vertex_count {
                return Err(MeshError::IndexOutOfRange { face: f as u32, index: v, vertex_count });
            }
            if face[..i].contains(&v) {
                return Err(MeshError::RepeatedVertex { face: f as u32, vertex: v });
            }
        }
    }
    if twin.len() != corners.len() {
        return Err(MeshError::TwinMismatch { halfedge: twin.len().min(corners.len()) as u32, twin: INVALID });
    }
    let dest = |h: u32| corners[next::<N>(h) as usize];
    for h in 0..corners.len() as u32 {
        let t = twin[h as usize];
        if t != INVALID
            && (t as usize >= corners.len()
                || twin[t as usize] != h
                || corners[t as usize] != dest(h)
                || dest(t) != corners[h as usize])
        {
            return Err(MeshError::TwinMismatch { halfedge: h, twin: t });
        }
    }
    // corners per vertex, and where to start its fan: the border half-edge if it has one
    let mut count = vec![0u32; vertex_count];
    let mut start = vec![INVALID; vertex_count];
    for (h, &v) in corners.iter().enumerate() {
        count[v as usize] += 1;
        if start[v as usize] == INVALID || twin[h] == INVALID {
            start[v as usize] = h as u32;
        }
    }
    let mut stamp = vec![0u32; vertex_count];
    let mut vert_he = vec![INVALID; vertex_count];
    for v in 0..vertex_count {
        let s = start[v];
        if s == INVALID {
            continue;
        }
        let mark = v as u32 + 1;
        let mut seen_edge = |w: u32, h: u32| -> Result<(), MeshError> {
            if stamp[w as usize] == mark {
                let (a, b) = (v as u32, w);
                return Err(MeshError::NonManifoldEdge {
                    a: a.min(b),
                    b: a.max(b),
                    count: 2,
                    first_face: h / N as u32,
                });
            }
            stamp[w as usize] = mark;
            Ok(())
        };
        let (mut h, mut seen, mut best) = (s, 0u32, (dest(s), s));
        loop {
            seen += 1;
            if seen > count[v] {
                break;
            }
            seen_edge(dest(h), h)?;
            best = best.min((dest(h), h));
            let p = prev::<N>(h);
            let t = twin[p as usize];
            if t == INVALID {
                seen_edge(corners[p as usize], p)?;
                break;
            }
            if t == s {
                break;
            }
            h = t;
        }
        if seen != count[v] {
            return Err(MeshError::NonManifoldVertex { vertex: v as u32, corners: count[v] as usize });
        }
        vert_he[v] = if twin[s as usize] == INVALID { s } else { best.1 };
    }
    Ok(Connectivity { twin, vert_he })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_prev_wrap_within_face() {
        assert_eq!(next::<4>(7), 4);
        assert_eq!(prev::<4>(4), 7);
        assert_eq!(next::<3>(5), 3);
        assert_eq!(prev::<3>(3), 5);
    }

    #[test]
    fn two_quads_share_one_edge() {
        // 3---2---5
        // |   |   |
        // 0---1---4
        let c = [0, 1, 2, 3, 1, 4, 5, 2];
        let k = build::<4>(&c, 6).unwrap();
        assert_eq!(k.twin[1], 7); // 1->2 and 2->1
        assert_eq!(k.twin[7], 1);
        assert_eq!(k.twin.iter().filter(|&&t| t == INVALID).count(), 6);
        // border vertex 1: outgoing border half-edge is 1->4 (h = 4)
        assert_eq!(k.vert_he[1], 4);
    }

    #[test]
    fn rejects_flipped_neighbour() {
        let c = [0, 1, 2, 3, 2, 1, 4, 5];
        assert!(build::<4>(&c, 6).is_ok());
        let c = [0, 1, 2, 3, 5, 4, 1, 2];
        assert!(matches!(build::<4>(&c, 6), Err(MeshError::InconsistentOrientation { .. })));
    }

    #[test]
    fn rejects_bowtie_vertex() {
        // two triangles touching only at vertex 0
        let c = [0, 1, 2, 0, 3, 4];
        assert!(matches!(build::<3>(&c, 5), Err(MeshError::NonManifoldVertex { vertex: 0, .. })));
    }

    #[test]
    fn rejects_three_faces_on_an_edge() {
        let c = [0, 1, 2, 1, 0, 3, 0, 1, 4];
        assert!(matches!(build::<3>(&c, 5), Err(MeshError::NonManifoldEdge { a: 0, b: 1, count: 3, .. })));
    }

    #[test]
    fn verify_agrees_with_build_and_rejects_bad_twins() {
        // a 3x3 grid of quads, and an octahedron of triangles
        let mut c = Vec::new();
        for j in 0..3u32 {
            for i in 0..3u32 {
                let a = j * 4 + i;
                c.extend_from_slice(&[a, a + 1, a + 5, a + 4]);
            }
        }
        let k = build::<4>(&c, 16).unwrap();
        assert_eq!(verify::<4>(&c, k.twin.clone(), 16).unwrap(), k);
        let t = [0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4, 1, 0, 5, 2, 1, 5, 3, 2, 5, 0, 3, 5];
        let kt = build::<3>(&t, 6).unwrap();
        assert_eq!(verify::<3>(&t, kt.twin.clone(), 6).unwrap(), kt);
        // a twin that does not point back, one with wrong endpoints, a lost twin
        let mut bad = k.twin.clone();
        bad.swap(1, 2);
        assert!(matches!(verify::<4>(&c, bad, 16), Err(MeshError::TwinMismatch { .. })));
        let mut bad = kt.twin.clone();
        let (h, o) = (0usize, kt.twin[0] as usize);
        bad[h] = INVALID;
        bad[o] = INVALID;
        // vertex 0 and 1 now have two border half-edges leaving them
        assert!(verify::<3>(&t, bad, 6).is_err());
        assert!(matches!(verify::<3>(&t, vec![INVALID; 3], 6), Err(MeshError::TwinMismatch { .. })));
    }

    #[test]
    fn verify_rejects_two_edges_joining_the_same_pair() {
        // (0,1,2), (0,2,3), (2,0,4): three faces on 0-2, which build rejects; with two of them
        // twinned (0→2 of face 1 and 2→0 of face 2), 2→0 of face 0 is a second edge 0-2
        let c = [0, 1, 2, 0, 2, 3, 2, 0, 4];
        assert!(build::<3>(&c, 5).is_err());
        let mut twin = vec![INVALID; 9];
        twin[3] = 6;
        twin[6] = 3;
        assert!(verify::<3>(&c, twin, 5).is_err());
    }
}

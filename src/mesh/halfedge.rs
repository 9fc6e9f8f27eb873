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
}

//! The diagonal a quad is split on when a polygon mesh becomes triangles, so that no edge
//! gets a third triangle: shared by input triangulation ([`crate::validate()`]) and GLB
//! output ([`crate::io::glb`]).

use std::collections::HashSet;

/// The undirected edge `a-b` as one number: `(min << 32) | max`.
pub(crate) fn edge_key(a: u32, b: u32) -> u64 {
    (u64::from(a.min(b)) << 32) | u64::from(a.max(b))
}

/// The edges of a mesh and the diagonals chosen so far. A quad is split on the diagonal it
/// prefers unless that one is an edge of the mesh already, or the diagonal of a quad split
/// before, and the other is free: such a split would put a third triangle on it (a closed
/// two-quad pillow, split twice on one diagonal, would put four there).
#[derive(Debug)]
pub(crate) struct Diagonals {
    /// Sorted keys of every edge.
    edges: Vec<u64>,
    /// Keys of the diagonals chosen so far.
    taken: HashSet<u64>,
}

impl Diagonals {
    /// The edges of the polygons `faces` (any arity), none taken yet.
    pub(crate) fn new<'a>(faces: impl Iterator<Item = &'a [u32]>) -> Diagonals {
        let mut edges = Vec::new();
        for f in faces {
            edges.extend((0..f.len()).map(|i| edge_key(f[i], f[(i + 1) % f.len()])));
        }
        edges.sort_unstable();
        edges.dedup();
        Diagonals { edges, taken: HashSet::new() }
    }

    /// Whether quad `q` is split on its `0-2` diagonal, given that it prefers that one
    /// (`prefer02`) or `1-3`; the choice is taken.
    pub(crate) fn choose(&mut self, q: [u32; 4], prefer02: bool) -> bool {
        let bad = |a: u32, b: u32| {
            let k = edge_key(a, b);
            self.edges.binary_search(&k).is_ok() || self.taken.contains(&k)
        };
        let (b02, b13) = (bad(q[0], q[2]), bad(q[1], q[3]));
        let on02 = if prefer02 { !b02 || b13 } else { b13 && !b02 };
        self.taken.insert(if on02 { edge_key(q[0], q[2]) } else { edge_key(q[1], q[3]) });
        on02
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_diagonal_that_is_an_edge_or_taken_is_left_when_the_other_is_free() {
        // a quad 0 1 2 3 whose 0-2 diagonal is also an edge of a triangle
        let faces: [&[u32]; 2] = [&[0, 1, 2, 3], &[0, 2, 4]];
        let mut d = Diagonals::new(faces.into_iter());
        assert!(!d.choose([0, 1, 2, 3], true));
        // the pillow: its second quad, preferring the diagonal 2-0 (its corners 1 and 3)
        // that the first took, is split on the other one, 3-1 (its corners 0 and 2)
        let mut d = Diagonals::new([&[0u32, 1, 2, 3][..], &[3, 2, 1, 0]].into_iter());
        assert!(d.choose([0, 1, 2, 3], true));
        assert!(d.choose([3, 2, 1, 0], false));
        // both bad: the preferred one stays
        let mut d = Diagonals::new([&[0u32, 1, 2, 3][..], &[0, 2, 4], &[1, 3, 5]].into_iter());
        assert!(!d.choose([0, 1, 2, 3], false));
        assert_eq!(edge_key(7, 3), edge_key(3, 7));
    }
}

//! Working triangles, connected components, and the border split that makes every
//! component's triangle count even (paper Sec. 6.1: "any border edge can be split in half").
//!
//! ```text
//!        c                    c
//!       / \                  /|\
//!      /   \                / | \         the border edge a→b of triangle (a,b,c) is cut
//!     /  t  \      →       / t|t'\        at its midpoint m: t becomes (a,m,c) and the
//!    a───────b            a───m───b       new triangle t' = (m,b,c) takes t's old b→c twin
//! ```
//!
//! Which edge: the **longest** border edge of the component (ties: the lowest half-edge
//! index). The two halves are then the least stretched new triangles the split can make,
//! and the choice needs no look-ahead.

use super::QuadrangulateError;
use crate::mesh::{TriMesh, INVALID};
use glam::DVec3;

/// A triangle mesh as flat arrays that step 1 and 2 can extend (border splits).
///
/// Triangle `t` owns half-edges `3t .. 3t+3`; half-edge `h` leaves `corner[h]`.
#[derive(Debug, Clone)]
pub(crate) struct Tris {
    pub pos: Vec<DVec3>,
    pub corner: Vec<u32>,
    pub twin: Vec<u32>,
}

/// Per-triangle component ids plus what the later stages need to know per component.
#[derive(Debug, Clone)]
pub(crate) struct Components {
    /// Component of each triangle.
    pub of: Vec<u32>,
    /// Whether each component is closed (no border edge).
    pub closed: Vec<bool>,
}

/// A border split that was made: vertex `vertex` is the midpoint of input edge `(a, b)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BorderSplit {
    /// The new vertex (an index into the output mesh, after all input vertices).
    pub vertex: u32,
    /// One endpoint of the split input edge (its origin, in the input's orientation).
    pub a: u32,
    /// The other endpoint.
    pub b: u32,
}

#[inline]
pub(crate) const fn next3(h: u32) -> u32 {
    if h % 3 == 2 {
        h - 2
    } else {
        h + 1
    }
}

#[inline]
pub(crate) const fn prev3(h: u32) -> u32 {
    if h % 3 == 0 {
        h + 2
    } else {
        h - 1
    }
}

impl Tris {
    pub fn from_mesh(m: &TriMesh) -> Self {
        let twin = (0..m.halfedge_count() as u32).map(|h| m.twin(h).unwrap_or(INVALID)).collect();
        Tris { pos: m.positions().to_vec(), corner: m.corners().to_vec(), twin }
    }

    #[inline]
    pub fn count(&self) -> usize {
        self.corner.len() / 3
    }

    #[inline]
    pub fn dest(&self, h: u32) -> u32 {
        self.corner[next3(h) as usize]
    }

    /// The vertex of `h`'s triangle opposite `h`.
    #[inline]
    pub fn apex(&self, h: u32) -> u32 {
        self.corner[prev3(h) as usize]
    }

    /// True if the triangles on the two sides of interior half-edge `h` can form a quad:
    /// their apexes differ. They are equal only in a closed two-triangle "pillow".
    #[inline]
    pub fn can_pair(&self, h: u32) -> bool {
        let t = self.twin[h as usize];
        t != INVALID && self.apex(h) != self.apex(t)
    }

    /// Labels the edge-connected components of the triangles.
    pub fn components(&self) -> Components {
        let n = self.count();
        let mut of = vec![INVALID; n];
        let mut closed = Vec::new();
        let mut stack = Vec::new();
        for t0 in 0..n {
            if of[t0] != INVALID {
                continue;
            }
            let c = closed.len() as u32;
            let mut is_closed = true;
            of[t0] = c;
            stack.push(t0 as u32);
            while let Some(t) = stack.pop() {
                for h in 3 * t..3 * t + 3 {
                    let o = self.twin[h as usize];
                    if o == INVALID {
                        is_closed = false;
                    } else if of[(o / 3) as usize] == INVALID {
                        of[(o / 3) as usize] = c;
                        stack.push(o / 3);
                    }
                }
            }
            closed.push(is_closed);
        }
        Components { of, closed }
    }

    /// Makes every component's triangle count even by splitting its longest border edge,
    /// and rejects components that no pure quad mesh can replace.
    ///
    /// # Errors
    /// [`QuadrangulateError::ClosedPillow`] for a closed component of two triangles (its
    /// only "quad" would use a vertex twice); [`QuadrangulateError::TooLarge`] if the new
    /// vertices or triangles overflow `u32` indices.
    /// The new triangles are appended to `comps.of` with their component.
    pub fn split_odd_components(&mut self, comps: &mut Components) -> Result<Vec<BorderSplit>, QuadrangulateError> {
        let nc = comps.closed.len();
        let mut count = vec![0u32; nc];
        let mut best = vec![(f64::NEG_INFINITY, INVALID); nc];
        let mut first = vec![INVALID; nc];
        for t in 0..self.count() as u32 {
            let c = comps.of[t as usize] as usize;
            count[c] += 1;
            if first[c] == INVALID {
                first[c] = t;
            }
            for h in 3 * t..3 * t + 3 {
                if self.twin[h as usize] == INVALID {
                    let l =
                        self.pos[self.corner[h as usize] as usize].distance_squared(self.pos[self.dest(h) as usize]);
                    // strictly greater: ties keep the lowest half-edge
                    if l > best[c].0 {
                        best[c] = (l, h);
                    }
                }
            }
        }
        let mut splits = Vec::new();
        for c in 0..nc {
            if count[c] == 2 && comps.closed[c] && !self.can_pair(3 * first[c]) {
                return Err(QuadrangulateError::ClosedPillow {
                    triangles: [first[c], self.twin[3 * first[c] as usize] / 3],
                });
            }
            if count[c] % 2 == 1 {
                // an odd component always has a border: a closed one has 3F = 2E
                debug_assert!(best[c].1 != INVALID);
                splits.push(self.split_border(best[c].1)?);
                comps.of.push(c as u32);
            }
        }
        Ok(splits)
    }

    /// Splits border half-edge `h` at its midpoint (see the module diagram).
    fn split_border(&mut self, h: u32) -> Result<BorderSplit, QuadrangulateError> {
        let too_large = || QuadrangulateError::TooLarge { vertices: self.pos.len() + 1, triangles: self.count() + 1 };
        if self.pos.len() >= INVALID as usize - 1 || self.corner.len() + 3 >= INVALID as usize - 1 {
            return Err(too_large());
        }
        let (a, b, c) = (self.corner[h as usize], self.dest(h), self.apex(h));
        let m = self.pos.len() as u32;
        self.pos.push((self.pos[a as usize] + self.pos[b as usize]) * 0.5);
        let t2 = self.count() as u32;
        let hb = next3(h); // b→c, becomes m→c
        let old = self.twin[hb as usize];
        self.corner[hb as usize] = m;
        self.corner.extend_from_slice(&[m, b, c]);
        self.twin.extend_from_slice(&[INVALID, old, hb]);
        if old != INVALID {
            self.twin[old as usize] = 3 * t2 + 1;
        }
        self.twin[hb as usize] = 3 * t2 + 2;
        Ok(BorderSplit { vertex: m, a, b })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strip(n: u32) -> TriMesh {
        // an open strip of n triangles, one triangle wide
        let mut p = Vec::new();
        for i in 0..n / 2 + 2 {
            p.push(DVec3::new(i as f64, 0.0, 0.0));
            p.push(DVec3::new(i as f64, 1.0, 0.0));
        }
        let mut f = Vec::new();
        for k in 0..n {
            let i = k / 2;
            let (a, b, c, d) = (2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1);
            f.push(if k % 2 == 0 { [a, b, d] } else { [b, c, d] });
        }
        let used = (f.iter().flatten().max().copied().unwrap_or(0) + 1) as usize;
        p.truncate(used);
        TriMesh::from_faces(p, &f).unwrap()
    }

    #[test]
    fn odd_strip_gets_one_split_and_stays_consistent() {
        let m = strip(5);
        let mut t = Tris::from_mesh(&m);
        let mut comps = t.components();
        assert_eq!(comps.closed, vec![false]);
        let s = t.split_odd_components(&mut comps).unwrap();
        assert_eq!(s.len(), 1);
        assert_eq!(t.count(), 6);
        for h in 0..t.corner.len() as u32 {
            let o = t.twin[h as usize];
            if o != INVALID {
                assert_eq!(t.twin[o as usize], h);
                assert_eq!(t.corner[o as usize], t.dest(h));
                assert_eq!(t.dest(o), t.corner[h as usize]);
            }
        }
        let faces: Vec<[u32; 3]> = t.corner.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        TriMesh::from_faces(t.pos.clone(), &faces).unwrap().assert_invariants();
    }

    #[test]
    fn even_strip_is_untouched() {
        let mut t = Tris::from_mesh(&strip(6));
        let mut comps = t.components();
        assert!(t.split_odd_components(&mut comps).unwrap().is_empty());
        assert_eq!(t.count(), 6);
    }

    #[test]
    fn pillow_is_refused() {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y];
        let m = TriMesh::from_faces(p, &[[0, 1, 2], [1, 0, 2]]).unwrap();
        let mut t = Tris::from_mesh(&m);
        let mut comps = t.components();
        assert!(matches!(t.split_odd_components(&mut comps), Err(QuadrangulateError::ClosedPillow { .. })));
    }
}

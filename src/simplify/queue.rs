//! Candidate operations and their priorities (paper Secs. 3.3 and 5).
//!
//! Collapses: the shortest element first — an edge by its length, a diagonal by its length
//! divided by sqrt 2 — each divided by the density `lambda` at its centre (Sec. 4.1).
//! Rotations: only profitable ones, most profitable first (profit rules in [`edge_rotation_profit`]
//! and [`vertex_rotation_profit`]).
//!
//! Both queues are binary heaps with lazy deletion: an entry carries the priority it was pushed
//! with; when popped, the priority is recomputed, and an entry whose element changed since is
//! re-pushed or dropped. An element is pushed again whenever its priority *improves* or its
//! neighbourhood changes, so the heap never needs a linear scan.

use super::ops::edge_rotate::hexagon;
use super::work::{step, WorkMesh};
use crate::mesh::INVALID;
use crate::oplog::Spin;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A candidate collapse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum CollapseElem {
    /// The diagonal of quad `f` from corner `k` (0 or 1) to corner `k + 2`.
    Diagonal(u32, u32),
    /// The interior edge of half-edge `h`.
    Edge(u32),
}

/// A candidate rotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RotateElem {
    /// Rotation of the edge of half-edge `h`.
    Edge(u32, Spin),
    /// Rotation around a vertex.
    Vertex(u32),
}

/// Element ids: diagonals `0..2F`, edges `2F..6F` for collapses; edge rotations `0..8F`,
/// vertex rotations `8F..` for rotations (F = face slots).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ids {
    faces: u32,
}

impl Ids {
    pub fn new(face_slots: usize) -> Ids {
        Ids { faces: face_slots as u32 }
    }
    pub fn collapse_count(&self) -> usize {
        6 * self.faces as usize
    }
    pub fn rotate_count(&self, vertex_slots: usize) -> usize {
        8 * self.faces as usize + vertex_slots
    }
    pub fn collapse(&self, e: CollapseElem) -> u32 {
        match e {
            CollapseElem::Diagonal(f, k) => 2 * f + k,
            CollapseElem::Edge(h) => 2 * self.faces + h,
        }
    }
    pub fn collapse_elem(&self, id: u32) -> CollapseElem {
        if id < 2 * self.faces {
            CollapseElem::Diagonal(id / 2, id % 2)
        } else {
            CollapseElem::Edge(id - 2 * self.faces)
        }
    }
    pub fn rotate(&self, e: RotateElem) -> u32 {
        match e {
            RotateElem::Edge(h, s) => 2 * h + u32::from(s == Spin::Cw),
            RotateElem::Vertex(v) => 8 * self.faces + v,
        }
    }
    pub fn rotate_elem(&self, id: u32) -> RotateElem {
        if id < 8 * self.faces {
            RotateElem::Edge(id / 2, if id.is_multiple_of(2) { Spin::Ccw } else { Spin::Cw })
        } else {
            RotateElem::Vertex(id - 8 * self.faces)
        }
    }
}

/// Min-heap of `(priority, element)`, ties to the lower element id. Priorities are stored as
/// `f32` (plenty to order lengths) packed with the id into one `u64`, which halves the heap's
/// memory traffic against `(f64, u32)` entries.
#[derive(Debug, Default, Clone)]
pub(crate) struct MinQueue {
    heap: BinaryHeap<Reverse<u64>>,
}

/// Max-heap of `(priority, element)`, ties to the lower element id (same packing).
#[derive(Debug, Default, Clone)]
pub(crate) struct MaxQueue {
    heap: BinaryHeap<(u32, Reverse<u32>)>,
}

/// A priority as queued: non-negative, rounded to `f32`.
#[inline]
pub(crate) fn quantize(p: f64) -> f32 {
    debug_assert!(p >= 0.0);
    p.max(0.0) as f32
}

impl MinQueue {
    /// Pushes `e` with priority `p` (already [`quantize`]d).
    pub fn push(&mut self, p: f32, e: u32) {
        self.heap.push(Reverse((u64::from(p.to_bits()) << 32) | u64::from(e)));
    }
    pub fn pop(&mut self) -> Option<(f32, u32)> {
        self.heap.pop().map(|Reverse(x)| (f32::from_bits((x >> 32) as u32), x as u32))
    }
    pub fn len(&self) -> usize {
        self.heap.len()
    }
    /// Drops entries `keep` rejects (stale ones), in O(n).
    pub fn retain(&mut self, mut keep: impl FnMut(f32, u32) -> bool) {
        self.heap.retain(|Reverse(x)| keep(f32::from_bits((*x >> 32) as u32), *x as u32));
    }
}

impl MaxQueue {
    /// Pushes `e` with priority `p` (already [`quantize`]d).
    pub fn push(&mut self, p: f32, e: u32) {
        self.heap.push((p.to_bits(), Reverse(e)));
    }
    pub fn pop(&mut self) -> Option<(f32, u32)> {
        self.heap.pop().map(|(k, Reverse(e))| (f32::from_bits(k), e))
    }
}

/// Length of the diagonal of quad `f` from corner `k`, divided by sqrt 2.
#[inline]
pub(crate) fn diagonal_length(m: &WorkMesh, f: u32, k: u32) -> f64 {
    let q = m.quad(f);
    m.pos[q[k as usize] as usize].distance(m.pos[q[k as usize + 2] as usize]) * std::f64::consts::FRAC_1_SQRT_2
}

/// Length of the edge of half-edge `h`.
#[inline]
pub(crate) fn edge_length(m: &WorkMesh, h: u32) -> f64 {
    m.pos[m.origin(h) as usize].distance(m.pos[m.dest(h) as usize])
}

/// The profit of rotating the edge of `h` (Sec. 3.3): an edge rotation changes one edge and
/// one diagonal in each of the two quads; it is profitable only if it shortens all three,
/// and the profit is the total shortening (diagonals divided by sqrt 2, like their priority).
/// Returns 0 when not profitable or not applicable (border edge).
pub(crate) fn edge_rotation_profit(m: &WorkMesh, h: u32, spin: Spin) -> f64 {
    if m.twin(h) == INVALID {
        return 0.0;
    }
    let [a, b, c, d, e, f] = hexagon(m, h);
    let p = |x: u32| m.pos[x as usize];
    let len = |x: u32, y: u32| p(x).distance(p(y));
    // (old edge, new edge), then the two (old diagonal, new diagonal) pairs
    let (edge, d1, d2) = match spin {
        Spin::Ccw => ((len(a, b), len(c, e)), (len(b, d), len(e, d)), (len(a, f), len(c, f))),
        Spin::Cw => ((len(a, b), len(d, f)), (len(a, c), len(f, c)), (len(b, e), len(d, e))),
    };
    if edge.1 < edge.0 && d1.1 < d1.0 && d2.1 < d2.0 {
        (edge.0 - edge.1) + (d1.0 - d1.1 + d2.0 - d2.1) * std::f64::consts::FRAC_1_SQRT_2
    } else {
        0.0
    }
}

/// The profit of rotating around `v` (Sec. 3.3): the sum of the lengths of the edges at `v`
/// minus the sum of the diagonals at `v`, over its star; positive means profitable. Returns 0
/// for border vertices and doublets.
pub(crate) fn vertex_rotation_profit(m: &WorkMesh, v: u32) -> f64 {
    if !m.vertex_alive(v) || m.is_border_vertex(v) {
        return 0.0;
    }
    let x = m.pos[v as usize];
    let (mut edges, mut diags, mut k) = (0.0, 0.0, 0);
    for h in m.outgoing(v) {
        edges += x.distance(m.pos[m.dest(h) as usize]);
        diags += x.distance(m.pos[m.origin(step(h, 2)) as usize]);
        k += 1;
    }
    if k < 3 {
        return 0.0;
    }
    (edges - diags).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heaps_order_and_break_ties_by_id() {
        let mut q = MinQueue::default();
        for (p, e) in [(2.0, 5), (1.0, 9), (1.0, 3), (0.5, 7)] {
            q.push(p, e);
        }
        let order: Vec<u32> = std::iter::from_fn(|| q.pop().map(|x| x.1)).collect();
        assert_eq!(order, vec![7, 3, 9, 5]);
        let mut q = MaxQueue::default();
        for (p, e) in [(2.0, 5), (1.0, 9), (2.0, 3)] {
            q.push(p, e);
        }
        let order: Vec<u32> = std::iter::from_fn(|| q.pop().map(|x| x.1)).collect();
        assert_eq!(order, vec![3, 5, 9]);
    }

    #[test]
    fn ids_round_trip() {
        let ids = Ids::new(10);
        for e in [CollapseElem::Diagonal(3, 1), CollapseElem::Edge(39), CollapseElem::Diagonal(0, 0)] {
            assert_eq!(ids.collapse_elem(ids.collapse(e)), e);
        }
        for e in [RotateElem::Edge(7, Spin::Cw), RotateElem::Edge(0, Spin::Ccw), RotateElem::Vertex(4)] {
            assert_eq!(ids.rotate_elem(ids.rotate(e)), e);
        }
    }
}

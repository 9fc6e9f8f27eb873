//! Candidate operations and their priorities (paper Secs. 3.3 and 5).
//!
//! Collapses: the shortest element first — an edge by its length, a diagonal by its length
//! divided by sqrt 2 — each divided by the density `lambda` at its centre (Sec. 4.1).
//! Rotations: only profitable ones, most profitable first (profit rules in [`edge_rotation_profit`]
//! and [`vertex_rotation_profit`]). An edge rotation's profit also counts the valences it
//! makes regular (see [`edge_rotation_profit`]; the paper's rule counts lengths only).
//!
//! Both queues are (4-ary) heaps with lazy deletion: an entry carries the priority it was pushed
//! with; when popped, the priority is recomputed, and an entry whose element changed since is
//! re-pushed or dropped. An element is pushed again whenever its priority *improves* or its
//! neighbourhood changes, so the heap never needs a linear scan.

use super::ops::edge_rotate::hexagon;
use super::work::{step, WorkMesh};
use crate::mesh::INVALID;
use crate::oplog::Spin;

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
    /// Where the state of collapse `id` is kept: the six candidates of a face (its two
    /// diagonals, then the edges of its four half-edges) side by side, so that refreshing
    /// the candidates around a vertex touches a few cache lines, not one per candidate. (The
    /// ids themselves order ties in the heap, so they keep their numbering.)
    #[inline]
    pub fn collapse_slot(&self, id: u32) -> usize {
        self.collapse_slot_of(self.collapse_elem(id))
    }
    /// [`Self::collapse_slot`] of element `e`.
    #[inline]
    pub fn collapse_slot_of(&self, e: CollapseElem) -> usize {
        match e {
            CollapseElem::Diagonal(f, k) => 6 * f as usize + k as usize,
            CollapseElem::Edge(h) => 6 * (h >> 2) as usize + 2 + (h & 3) as usize,
        }
    }
    /// The face of collapse `id`.
    #[inline]
    pub fn collapse_face(&self, id: u32) -> u32 {
        match self.collapse_elem(id) {
            CollapseElem::Diagonal(f, _) => f,
            CollapseElem::Edge(h) => h / 4,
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

/// The queue state of one collapse candidate: the priority of its current heap entry
/// ([`UNQUEUED`] if it has none) and the [`Simplifier::refresh_queues`] call that last
/// evaluated it. One 8-byte record, so that the candidate's state is one cache miss, not three.
///
/// [`Simplifier::refresh_queues`]: super::driver::Simplifier
#[derive(Clone, Copy, Debug)]
pub(crate) struct CollapseSlot {
    pub key: f32,
    pub seen: u32,
}

/// The queue state of one rotation candidate ([`CollapseSlot`]'s, and whether its check
/// refused it: then it is retried only after a topology change near it).
#[derive(Clone, Copy, Debug)]
pub(crate) struct RotateSlot {
    pub key: f32,
    pub seen: u32,
    pub refused: bool,
}

/// The key of a candidate with no current heap entry (priorities are non-negative).
pub(crate) const UNQUEUED: f32 = -1.0;

impl CollapseSlot {
    pub const NEW: CollapseSlot = CollapseSlot { key: UNQUEUED, seen: 0 };
    /// Whether the candidate has a current heap entry.
    #[inline]
    pub fn queued(&self) -> bool {
        self.key >= 0.0
    }
}

impl RotateSlot {
    pub const NEW: RotateSlot = RotateSlot { key: UNQUEUED, seen: 0, refused: false };
    /// Whether the candidate has a current heap entry.
    #[inline]
    pub fn queued(&self) -> bool {
        self.key >= 0.0
    }
}

/// A 4-ary min-heap of `u64`s. Against `std`'s binary heap it halves the depth, and the four
/// children of a node share a cache line: a pop on a heap of the bunny's size (10^5 to 10^6
/// entries, beyond the L2 cache) misses the cache about half as often, and the pops were
/// 12 % of a simplification's time. The keys the queues push are unique up to identical
/// entries, so the order of pops does not depend on the heap's shape.
#[derive(Debug, Default, Clone)]
struct Heap4 {
    v: Vec<u64>,
}

impl Heap4 {
    fn push(&mut self, x: u64) {
        let i = self.v.len();
        self.v.push(x);
        self.sift_up(i, x);
    }

    /// Puts `x` at hole `i` or above it, moving the larger parents down.
    #[inline]
    fn sift_up(&mut self, mut i: usize, x: u64) {
        let v = &mut self.v;
        while i > 0 {
            let p = (i - 1) / 4;
            if v[p] <= x {
                break;
            }
            v[i] = v[p];
            i = p;
        }
        v[i] = x;
    }

    fn pop(&mut self) -> Option<u64> {
        let last = self.v.pop()?;
        let v = &mut self.v;
        let n = v.len();
        if n == 0 {
            return Some(last);
        }
        let top = v[0];
        // move the hole down to a leaf along the smallest children, then sift `last` up from
        // there (it came from the bottom, so it rarely climbs far)
        let mut i = 0;
        loop {
            let c = 4 * i + 1;
            let b = if let Some(ch) = v.get(c..c + 4) {
                // all four children: the smaller of each pair, then of the two
                let (i0, x0) = if ch[1] < ch[0] { (1, ch[1]) } else { (0, ch[0]) };
                let (i1, x1) = if ch[3] < ch[2] { (3, ch[3]) } else { (2, ch[2]) };
                c + if x1 < x0 { i1 } else { i0 }
            } else if c < n {
                (c..n).min_by_key(|&j| v[j]).unwrap_or(c)
            } else {
                break;
            };
            v[i] = v[b];
            i = b;
        }
        self.sift_up(i, last);
        Some(top)
    }

    /// Keeps the entries `keep` accepts, and restores the heap order in O(n) (Floyd: sifts
    /// each parent down, from the last one up).
    fn retain(&mut self, keep: impl FnMut(&u64) -> bool) {
        self.v.retain(keep);
        let v = &mut self.v;
        let n = v.len();
        if n < 2 {
            return;
        }
        for start in (0..=(n - 2) / 4).rev() {
            let x = v[start];
            let mut i = start;
            loop {
                let c = 4 * i + 1;
                if c >= n {
                    break;
                }
                let b = (c..(c + 4).min(n)).min_by_key(|&j| v[j]).unwrap_or(c);
                if v[b] >= x {
                    break;
                }
                v[i] = v[b];
                i = b;
            }
            v[i] = x;
        }
    }
}

/// Min-heap of `(priority, element)`, ties to the lower element id. Priorities are stored as
/// `f32` (plenty to order lengths) packed with the id into one `u64`, which halves the heap's
/// memory traffic against `(f64, u32)` entries.
#[derive(Debug, Default, Clone)]
pub(crate) struct MinQueue {
    heap: Heap4,
}

/// Max-heap of `(priority, element)`, ties to the lower element id (same packing, with the
/// priority's bits complemented: for non-negative `f32`s the bits order as the values).
#[derive(Debug, Default, Clone)]
pub(crate) struct MaxQueue {
    heap: Heap4,
}

/// A priority as queued: non-negative, rounded to `f32`.
#[inline]
pub(crate) fn quantize(p: f64) -> f32 {
    debug_assert!(p >= 0.0);
    p.max(0.0) as f32
}

#[inline]
fn pack(bits: u32, e: u32) -> u64 {
    (u64::from(bits) << 32) | u64::from(e)
}

#[inline]
fn unpack(x: u64) -> (u32, u32) {
    ((x >> 32) as u32, x as u32)
}

impl MinQueue {
    /// Pushes `e` with priority `p` (already [`quantize`]d).
    pub fn push(&mut self, p: f32, e: u32) {
        self.heap.push(pack(p.to_bits(), e));
    }
    pub fn pop(&mut self) -> Option<(f32, u32)> {
        self.heap.pop().map(|x| {
            let (k, e) = unpack(x);
            (f32::from_bits(k), e)
        })
    }
    pub fn len(&self) -> usize {
        self.heap.v.len()
    }
    /// Drops entries `keep` rejects (stale ones), in O(n).
    pub fn retain(&mut self, mut keep: impl FnMut(f32, u32) -> bool) {
        self.heap.retain(|&x| {
            let (k, e) = unpack(x);
            keep(f32::from_bits(k), e)
        });
    }
}

impl MaxQueue {
    /// Pushes `e` with priority `p` (already [`quantize`]d).
    pub fn push(&mut self, p: f32, e: u32) {
        self.heap.push(pack(!p.to_bits(), e));
    }
    pub fn pop(&mut self) -> Option<(f32, u32)> {
        self.heap.pop().map(|x| {
            let (k, e) = unpack(x);
            (f32::from_bits(!k), e)
        })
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

/// The profit of rotating the edge of `h` (Sec. 3.3), with `unit` the worth of one step of
/// valence toward regular (`Options::valence_weight` times `mu`; 0 gives the paper's rule).
///
/// An edge rotation changes one edge and one diagonal in each of the two quads, and the
/// valences of four vertices: the edge's ends lose one each, the new edge's ends gain one.
/// Its profit is the decrease of `L + unit * I`, where `L` sums those three lengths
/// (diagonals divided by sqrt 2, like their priority) and `I` is the distance from regular
/// (`|valence - 4|`, `|valence - 3|` on a border) of those of the four vertices that count:
/// `off` gives `valence - regular` of a hexagon vertex, or `None` if its valence does not
/// count (the driver leaves out pinned corners and kept doublets). Only two kinds of
/// rotation are candidates: those that shorten all three elements (the paper's rule) and
/// those that make `I` smaller. Returns 0 when not profitable or not applicable (border
/// edge).
///
/// Why the valence term: the paper lets regularity follow from lengths alone, but a rotation
/// that trades a little length for two regular vertices is rejected by its rule, and the
/// smoothing that follows would have evened the lengths out again. With the default weight
/// (0.3) the bunny at 3K quads is 80% regular instead of 67%, with a lower homeometry
/// deviation (0.105 against 0.122) and the same mean distance to the original. A rotation
/// made for valence must leave both new quads convex.
pub(crate) fn edge_rotation_profit(
    m: &WorkMesh,
    h: u32,
    spin: Spin,
    unit: f64,
    off: &mut dyn FnMut(u32) -> Option<i64>,
) -> f64 {
    if m.twin(h) == INVALID {
        return 0.0;
    }
    let hex = hexagon(m, h);
    let offs = if unit > 0.0 { hex.map(&mut *off) } else { [None; 6] };
    spin_profit(m, hex, edge_length(m, h), spin, unit, &offs)
}

/// [`edge_rotation_profit`] for both spins, `[Ccw, Cw]`: the hexagon and the old edge are
/// looked up once.
pub(crate) fn edge_rotation_profits(
    m: &WorkMesh,
    h: u32,
    unit: f64,
    off: &mut dyn FnMut(u32) -> Option<i64>,
) -> [f64; 2] {
    if m.twin(h) == INVALID {
        return [0.0; 2];
    }
    let hex = hexagon(m, h);
    let old = edge_length(m, h);
    let offs = if unit > 0.0 { hex.map(&mut *off) } else { [None; 6] };
    [spin_profit(m, hex, old, Spin::Ccw, unit, &offs), spin_profit(m, hex, old, Spin::Cw, unit, &offs)]
}

/// The profit of one spin of the rotation of the edge `a-b` of hexagon `[a, b, c, d, e, f]`
/// ([`hexagon`]), whose length is `old`: the new edge `g-k` (`c-e` or `d-f`), the two
/// (old diagonal, new diagonal) pairs, and the valence term of [`edge_rotation_profit`].
#[inline]
fn spin_profit(
    m: &WorkMesh,
    [a, b, c, d, e, f]: [u32; 6],
    old: f64,
    spin: Spin,
    unit: f64,
    offs: &[Option<i64>; 6],
) -> f64 {
    let len = |x: u32, y: u32| m.pos[x as usize].distance(m.pos[y as usize]);
    let (g, k, gi, ki) = match spin {
        Spin::Ccw => (c, e, 2, 4),
        Spin::Cw => (d, f, 3, 5),
    };
    let diagonals = || match spin {
        Spin::Ccw => ((len(b, d), len(e, d)), (len(a, f), len(c, f))),
        Spin::Cw => ((len(a, c), len(f, c)), (len(b, e), len(d, e))),
    };
    let gain = if unit > 0.0 { regularity_gain([offs[0], offs[1]], [offs[gi], offs[ki]]) } else { 0 };
    let new = len(g, k);
    // a profit of the paper's rule, with the valence term (a rotation that makes valences
    // worse pays for it)
    let with_bonus = |p: f64| if p > 0.0 { (p + unit * gain as f64).max(0.0) } else { 0.0 };
    if gain <= 0 {
        return with_bonus(rotation_profit(old, new, diagonals));
    }
    let (d1, d2) = diagonals();
    let shortening = (old - new) + (d1.0 - d1.1 + d2.0 - d2.1) * std::f64::consts::FRAC_1_SQRT_2;
    let total = shortening + unit * gain as f64;
    if total <= 0.0 {
        return 0.0; // (and `with_bonus` of the paper's profit, at most `shortening`, is no more)
    }
    // the new faces (see `rotate_edge`): a rotation for valence must leave them convex
    let faces = match spin {
        Spin::Ccw => [[a, e, c, d], [b, c, e, f]],
        Spin::Cw => [[f, b, c, d], [d, a, e, f]],
    };
    if faces.iter().all(|q| convex(m, *q)) {
        total
    } else {
        with_bonus(rotation_profit(old, new, || (d1, d2)))
    }
}

/// True if the quad `q` is convex: the cross products at its four corners all point to the
/// side of their sum (a reflex or folded corner points away).
#[inline]
fn convex(m: &WorkMesh, q: [u32; 4]) -> bool {
    let p = q.map(|v| m.pos[v as usize]);
    let n = [0, 1, 2, 3].map(|i| (p[(i + 1) % 4] - p[i]).cross(p[(i + 3) % 4] - p[i]));
    let sum = n[0] + n[1] + n[2] + n[3];
    n.iter().all(|x| x.dot(sum) > 0.0)
}

/// How much closer to regular the four vertices get when those with offsets `lose` lose an
/// edge each and those with `gain` gain one, from their offsets `valence - regular` (regular:
/// 4 inside, 3 on a border; `None`: not counted): the decrease of the sum of `|offset|`.
#[inline]
fn regularity_gain(lose: [Option<i64>; 2], gain: [Option<i64>; 2]) -> i64 {
    let d = |o: Option<i64>, dv: i64| o.map_or(0, |o| o.abs() - (o + dv).abs());
    d(lose[0], -1) + d(lose[1], -1) + d(gain[0], 1) + d(gain[1], 1)
}

/// The profit of an edge rotation from the old and new edge lengths and the two (old
/// diagonal, new diagonal) pairs, which are only measured if the edge gets shorter.
#[inline]
fn rotation_profit(old: f64, new: f64, diagonals: impl FnOnce() -> ((f64, f64), (f64, f64))) -> f64 {
    if new < old {
        let (d1, d2) = diagonals();
        if d1.1 < d1.0 && d2.1 < d2.0 {
            return (old - new) + (d1.0 - d1.1 + d2.0 - d2.1) * std::f64::consts::FRAC_1_SQRT_2;
        }
    }
    0.0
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
    fn regularity_gain_counts_steps_toward_regular() {
        // ends of the old edge at valence 5 and 4 lose one: +1 - 1; ends of the new one at
        // valence 3 (twice) gain one: +1 + 1
        assert_eq!(regularity_gain([Some(1), Some(0)], [Some(-1), Some(-1)]), 2);
        // the reverse rotation undoes it
        assert_eq!(regularity_gain([Some(0), Some(0)], [Some(0), Some(-1)]), -2);
        // vertices that do not count (pinned corners, kept doublets) add nothing
        assert_eq!(regularity_gain([None, Some(2)], [None, Some(-2)]), 2);
        assert_eq!(regularity_gain([None; 2], [None; 2]), 0);
    }

    proptest::proptest! {
        /// Interleaved pushes, pops and retains give the pops of a sorted model.
        #[test]
        fn heap4_pops_in_order(ops in proptest::collection::vec((0u8..4, 0u64..40), 0..400)) {
            let (mut h, mut model) = (Heap4::default(), Vec::<u64>::new());
            for (op, x) in ops {
                match op {
                    0 | 1 => {
                        h.push(x);
                        model.push(x);
                    }
                    2 => {
                        model.sort_unstable();
                        let want = (!model.is_empty()).then(|| model.remove(0));
                        proptest::prop_assert_eq!(h.pop(), want);
                    }
                    _ => {
                        h.retain(|&y| y % 3 != x % 3);
                        model.retain(|&y| y % 3 != x % 3);
                    }
                }
            }
            model.sort_unstable();
            let rest: Vec<u64> = std::iter::from_fn(|| h.pop()).collect();
            proptest::prop_assert_eq!(rest, model);
        }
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
        // the collapse slots are a permutation of the ids, grouped by face
        let mut slots: Vec<usize> = (0..ids.collapse_count() as u32).map(|id| ids.collapse_slot(id)).collect();
        for id in 0..ids.collapse_count() as u32 {
            assert_eq!(ids.collapse_slot(id) / 6, ids.collapse_face(id) as usize);
            assert_eq!(ids.collapse_slot(id), ids.collapse_slot_of(ids.collapse_elem(id)));
        }
        slots.sort_unstable();
        assert_eq!(slots, (0..ids.collapse_count()).collect::<Vec<_>>());
    }
}

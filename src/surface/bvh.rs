//! `TriangleBvh`: a flattened bounding-volume hierarchy over triangles for exact
//! closest-point queries.
//!
//! Layout: internal nodes are stored depth-first in one `Vec`, 64 bytes each (one cache
//! line) holding the boxes of *both* children (in `f32`, rounded outwards so they stay
//! conservative) and, per child, a node index or a leaf's range of triangle *slots*. Triangle corners are copied into slot order (72 bytes per triangle) so a leaf
//! reads contiguous memory.
//!
//! Build: binned SAH (16 bins on each axis, centroids), leaves of at most
//! [`MAX_LEAF`] triangles; below depth [`SAH_DEPTH`] the split becomes an object median
//! (so the depth stays bounded on any input), and at [`MAX_DEPTH`] a leaf is forced, which
//! bounds the traversal stack. O(n log n), single-threaded, deterministic.
//!
//! Query: depth-first, nearer child first, a fixed-size stack on the call stack (no
//! allocation), pruning a subtree whose box is farther than the best distance so far.
//! To make the answer independent of traversal order, ties (equal `dist_sq`) go to the
//! lower triangle index, and the pruning test keeps boxes that are *equal* to the current
//! best up to a tiny slack that covers rounding in the box distance.

use super::{closest_point_on_triangle, SurfaceError};
use glam::DVec3;

/// Largest leaf the SAH builder creates.
const MAX_LEAF: usize = 4;
/// SAH bins per axis.
const BINS: usize = 16;
/// Below this depth splits are object medians (each halves the count).
const SAH_DEPTH: usize = 48;
/// A node at this depth is always a leaf. `SAH_DEPTH + 32` median levels suffice for
/// 2^32 triangles, so this only bounds pathological inputs.
const MAX_DEPTH: usize = 88;
/// Traversal stack size: at most one entry per level.
const STACK: usize = MAX_DEPTH + 2;
/// Relative slack of the pruning test in tie-exact queries.
const PRUNE_REL: f64 = 1e-12;

/// The answer to a closest-point query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Index of the nearest triangle in the input order.
    pub triangle: u32,
    /// The nearest point on that triangle.
    pub point: DVec3,
    /// Barycentric weights of the triangle's three corners at `point` (sum 1, each in
    /// `[0, 1]`).
    pub bary: DVec3,
    /// Squared distance from the query point to `point`.
    pub dist_sq: f64,
}

/// An internal node: the boxes of both children in one cache line, so one visit costs one
/// memory access.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Node {
    lo: [[f32; 3]; 2],
    hi: [[f32; 3]; 2],
    /// Per child: node index (internal) or first triangle slot (leaf).
    child: [u32; 2],
    /// Per child: 0 for an internal node, else the leaf's triangle count.
    count: [u32; 2],
}

/// A reference to a subtree: a node (`count == 0`) or a leaf's slot range.
#[derive(Debug, Clone, Copy)]
struct Child {
    index: u32,
    count: u32,
}

/// A bounding-volume hierarchy over a triangle soup, for closest-point queries.
///
/// Owns a copy of the triangles' corners (72 bytes per triangle) plus about 16 bytes of
/// nodes per triangle; it does not borrow the input. See the [module docs](super) for the
/// determinism guarantee.
#[derive(Debug, Clone)]
pub struct TriangleBvh {
    nodes: Vec<Node>,
    /// The whole tree: node 0, or a single leaf for tiny inputs.
    root: Child,
    /// Conservative bounds of everything.
    lo: DVec3,
    hi: DVec3,
    /// Corners per slot.
    tris: Vec<[DVec3; 3]>,
    /// Input index per slot.
    ids: Vec<u32>,
    /// Slot per input index.
    slot_of: Vec<u32>,
    /// Absolute slack of the pruning test (rounding of coordinates near the box faces).
    slack_abs: f64,
}

/// The best candidate of a running query.
#[derive(Clone, Copy)]
struct Best {
    d: f64,
    /// Input index, `u32::MAX` for none.
    id: u32,
    point: DVec3,
    bary: DVec3,
}

impl Best {
    const NONE: Best = Best { d: f64::INFINITY, id: u32::MAX, point: DVec3::NAN, bary: DVec3::NAN };
}

impl TriangleBvh {
    /// Builds the hierarchy over `triangles` (indices into `positions`).
    ///
    /// Zero-area and other degenerate triangles are indexed like any other (queries handle
    /// them, see [`closest_point_on_triangle`]). Positions not used by any triangle are
    /// ignored. O(n log n) time for n triangles.
    ///
    /// # Errors
    /// [`SurfaceError::Empty`] without triangles, [`SurfaceError::IndexOutOfRange`],
    /// [`SurfaceError::NonFiniteCoordinate`] for a used vertex with NaN/inf, and
    /// [`SurfaceError::TooLarge`] beyond `u32::MAX - 1` triangles.
    pub fn new(positions: &[DVec3], triangles: &[[u32; 3]]) -> Result<TriangleBvh, SurfaceError> {
        if triangles.is_empty() {
            return Err(SurfaceError::Empty);
        }
        if triangles.len() >= u32::MAX as usize {
            return Err(SurfaceError::TooLarge { count: triangles.len(), max: u32::MAX as usize - 1 });
        }
        let mut corners = Vec::with_capacity(triangles.len());
        let mut max_abs = 0.0f64;
        for (t, tri) in triangles.iter().enumerate() {
            let mut c = [DVec3::ZERO; 3];
            for (k, &v) in tri.iter().enumerate() {
                let p = *positions.get(v as usize).ok_or(SurfaceError::IndexOutOfRange {
                    triangle: t as u32,
                    index: v,
                    vertex_count: positions.len(),
                })?;
                if let Some(&value) = p.to_array().iter().find(|x| !x.is_finite()) {
                    return Err(SurfaceError::NonFiniteCoordinate { vertex: v, value });
                }
                max_abs = max_abs.max(p.abs().max_element());
                c[k] = p;
            }
            corners.push(c);
        }
        let mut b = Builder {
            lo: corners.iter().map(|c| c[0].min(c[1]).min(c[2])).collect(),
            hi: corners.iter().map(|c| c[0].max(c[1]).max(c[2])).collect(),
            centroid: corners.iter().map(|c| (c[0] + c[1] + c[2]) / 3.0).collect(),
            prims: (0..triangles.len() as u32).collect(),
            nodes: Vec::with_capacity(triangles.len() / 2 + 1),
        };
        let (root, lo, hi) = b.build(0, triangles.len(), 0);
        let ids = b.prims;
        let mut slot_of = vec![0u32; ids.len()];
        for (slot, &id) in ids.iter().enumerate() {
            slot_of[id as usize] = slot as u32;
        }
        let tris = ids.iter().map(|&id| corners[id as usize]).collect();
        let slack_abs = (16.0 * f64::EPSILON * max_abs).powi(2);
        Ok(TriangleBvh { nodes: b.nodes, root, lo, hi, tris, ids, slot_of, slack_abs })
    }

    /// Number of triangles indexed.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.ids.len()
    }

    /// The three corners of input triangle `t`.
    ///
    /// # Panics
    /// If `t >= triangle_count()`.
    #[must_use]
    pub fn triangle(&self, t: u32) -> [DVec3; 3] {
        self.tris[self.slot_of[t as usize] as usize]
    }

    /// Axis-aligned bounds of all triangles `(min, max)` (conservative: rounded outwards to
    /// `f32`).
    #[must_use]
    pub fn bounds(&self) -> (DVec3, DVec3) {
        (self.lo, self.hi)
    }

    /// The closest point to `p` on input triangle `t` (no search).
    ///
    /// # Panics
    /// If `t >= triangle_count()`.
    #[must_use]
    pub fn closest_on_triangle(&self, p: DVec3, t: u32) -> Hit {
        let [a, b, c] = self.triangle(t);
        let (point, bary) = closest_point_on_triangle(p, a, b, c);
        Hit { triangle: t, point, bary, dist_sq: (point - p).length_squared() }
    }

    /// The closest point to `p` on the whole surface.
    ///
    /// Ties go to the lowest triangle index. If `p` has a NaN or infinite coordinate the
    /// result is triangle 0's first corner with `dist_sq = NaN`. Typically O(log n).
    #[must_use]
    pub fn closest(&self, p: DVec3) -> Hit {
        self.finish(p, self.search::<true>(p, Best::NONE))
    }

    /// Like [`Self::closest`] (same answer, bit for bit), but first measures the distance to
    /// triangle `hint` and uses it as the initial pruning bound. Much cheaper when the
    /// hint is at or near the answer (e.g. the previous answer for a vertex that moved a
    /// little). An out-of-range hint is ignored.
    #[must_use]
    pub fn closest_hinted(&self, p: DVec3, hint: u32) -> Hit {
        let init = match self.slot_of.get(hint as usize) {
            Some(&slot) if p.is_finite() => {
                let [a, b, c] = self.tris[slot as usize];
                let (point, bary) = closest_point_on_triangle(p, a, b, c);
                Best { d: (point - p).length_squared(), id: hint, point, bary }
            }
            _ => Best::NONE,
        };
        self.finish(p, self.search::<true>(p, init))
    }

    /// The closest point to `p` if it is within `max_dist` (inclusive), else `None`.
    ///
    /// Same tie rule as [`Self::closest`]; cheaper when `max_dist` is small, as every box
    /// farther than `max_dist` is skipped. `None` also for a non-finite `p` or a negative
    /// or NaN `max_dist`.
    #[must_use]
    pub fn closest_within(&self, p: DVec3, max_dist: f64) -> Option<Hit> {
        if max_dist.is_nan() || max_dist < 0.0 {
            return None;
        }
        let init = Best { d: max_dist * max_dist, ..Best::NONE };
        let best = self.search::<true>(p, init);
        (best.id != u32::MAX).then_some(Hit { triangle: best.id, point: best.point, bary: best.bary, dist_sq: best.d })
    }

    /// Squared distance to the surface and a triangle realising it, warm-started from
    /// `hint` (any valid triangle index; `u32::MAX` for none).
    ///
    /// The distance is the same minimum as [`Self::closest`]'s, except that the search stops
    /// at the first triangle closer than the rounding level `16 ε · max |coordinate|`
    /// (ε = `f64::EPSILON`), which counts as distance zero: a point on the surface costs
    /// one triangle test when the hint is right. The triangle is any one realising the
    /// distance (among ties it may differ from `closest`'s). Deterministic for a given
    /// `(p, hint)`. `NaN` for a non-finite `p`.
    #[must_use]
    pub fn distance_sq_hinted(&self, p: DVec3, hint: u32) -> (f64, u32) {
        if !p.is_finite() {
            return (f64::NAN, 0);
        }
        let mut init = Best::NONE;
        if let Some(&slot) = self.slot_of.get(hint as usize) {
            let [a, b, c] = self.tris[slot as usize];
            let (point, _) = closest_point_on_triangle(p, a, b, c);
            init.d = (point - p).length_squared();
            init.id = hint;
        }
        let best = self.search::<false>(p, init);
        (best.d, best.id)
    }

    fn finish(&self, p: DVec3, best: Best) -> Hit {
        if best.id == u32::MAX {
            // only reachable for a non-finite query point
            return Hit { triangle: 0, point: self.triangle(0)[0], bary: DVec3::X, dist_sq: f64::NAN };
        }
        debug_assert!(p.is_finite());
        Hit { triangle: best.id, point: best.point, bary: best.bary, dist_sq: best.d }
    }

    /// The pruning limit for the current best distance: a box at squared distance `b` is
    /// visited iff `b <= limit`. The slack keeps boxes whose computed distance rounds
    /// slightly above a triangle at the same true distance.
    #[inline]
    fn limit(&self, best: f64) -> f64 {
        best * (1.0 + PRUNE_REL) + self.slack_abs
    }

    fn search<const TIES: bool>(&self, p: DVec3, init: Best) -> Best {
        let mut best = init;
        if !p.is_finite() || (!TIES && best.d <= self.slack_abs) {
            return best;
        }
        let mut limit = self.limit(best.d);
        if dist_sq(self.lo, self.hi, p) > limit {
            return best;
        }
        let mut stack = [(Child { index: 0, count: 0 }, 0.0f64); STACK];
        let mut sp = 0usize;
        let mut cur = self.root;
        'walk: loop {
            if cur.count > 0 {
                let first = cur.index as usize;
                for slot in first..first + cur.count as usize {
                    let [a, b, c] = self.tris[slot];
                    let (q, w) = closest_point_on_triangle(p, a, b, c);
                    let d = (q - p).length_squared();
                    let id = self.ids[slot];
                    if d < best.d || (TIES && d == best.d && id < best.id) {
                        best = Best { d, id, point: q, bary: w };
                        if !TIES && d <= self.slack_abs {
                            return best;
                        }
                        limit = self.limit(d);
                    }
                }
            } else {
                let n = &self.nodes[cur.index as usize];
                let d0 = box_dist_sq(n.lo[0], n.hi[0], p);
                let d1 = box_dist_sq(n.lo[1], n.hi[1], p);
                let (near, dn, far, df) = if d0 <= d1 { (0, d0, 1, d1) } else { (1, d1, 0, d0) };
                if dn <= limit {
                    if df <= limit {
                        stack[sp] = (Child { index: n.child[far], count: n.count[far] }, df);
                        sp += 1;
                    }
                    cur = Child { index: n.child[near], count: n.count[near] };
                    continue 'walk;
                }
            }
            while sp > 0 {
                sp -= 1;
                let (next, d) = stack[sp];
                if d <= limit {
                    cur = next;
                    continue 'walk;
                }
            }
            return best;
        }
    }

    /// Depth of the tree (a single leaf has depth 0); for tests and diagnostics.
    #[must_use]
    pub fn depth(&self) -> usize {
        let mut max = 0;
        let mut stack = vec![(self.root, 0usize)];
        while let Some((c, d)) = stack.pop() {
            max = max.max(d);
            if c.count == 0 {
                let n = &self.nodes[c.index as usize];
                for k in 0..2 {
                    stack.push((Child { index: n.child[k], count: n.count[k] }, d + 1));
                }
            }
        }
        max
    }
}

/// Squared distance from `p` to an `f32` box (0 inside).
#[inline(always)]
fn box_dist_sq(lo: [f32; 3], hi: [f32; 3], p: DVec3) -> f64 {
    let lo = DVec3::new(lo[0] as f64, lo[1] as f64, lo[2] as f64);
    let hi = DVec3::new(hi[0] as f64, hi[1] as f64, hi[2] as f64);
    dist_sq(lo, hi, p)
}

#[inline(always)]
fn dist_sq(lo: DVec3, hi: DVec3, p: DVec3) -> f64 {
    (lo - p).max(p - hi).max(DVec3::ZERO).length_squared()
}

/// `x` rounded to an `f32` that is `<= x`.
fn f32_down(x: f64) -> f32 {
    let f = x as f32;
    if f as f64 > x {
        f.next_down()
    } else {
        f
    }
}

/// `x` rounded to an `f32` that is `>= x`.
fn f32_up(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x {
        f.next_up()
    } else {
        f
    }
}

struct Builder {
    lo: Vec<DVec3>,
    hi: Vec<DVec3>,
    centroid: Vec<DVec3>,
    prims: Vec<u32>,
    nodes: Vec<Node>,
}

fn half_area(lo: DVec3, hi: DVec3) -> f64 {
    let d = (hi - lo).max(DVec3::ZERO);
    d.x * d.y + d.y * d.z + d.z * d.x
}

impl Builder {
    /// Builds the subtree over `prims[start..end]`; returns it with its conservative
    /// (`f32`-rounded) bounds.
    fn build(&mut self, start: usize, end: usize, depth: usize) -> (Child, DVec3, DVec3) {
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        let (mut clo, mut chi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for &p in &self.prims[start..end] {
            lo = lo.min(self.lo[p as usize]);
            hi = hi.max(self.hi[p as usize]);
            clo = clo.min(self.centroid[p as usize]);
            chi = chi.max(self.centroid[p as usize]);
        }
        let lo32 = lo.to_array().map(f32_down);
        let hi32 = hi.to_array().map(f32_up);
        let (lo, hi) = (DVec3::from_array(lo32.map(f64::from)), DVec3::from_array(hi32.map(f64::from)));
        let n = end - start;
        if n <= MAX_LEAF || depth >= MAX_DEPTH {
            return (Child { index: start as u32, count: n as u32 }, lo, hi);
        }
        let idx = self.nodes.len();
        self.nodes.push(Node { lo: [[0.0; 3]; 2], hi: [[0.0; 3]; 2], child: [0; 2], count: [0; 2] });
        let mid = if depth < SAH_DEPTH { self.sah_split(start, end, clo, chi) } else { None };
        let mid = mid.unwrap_or_else(|| self.median_split(start, end, clo, chi));
        let (left, llo, lhi) = self.build(start, mid, depth + 1);
        let (right, rlo, rhi) = self.build(mid, end, depth + 1);
        self.nodes[idx] = Node {
            lo: [llo.to_array().map(|x| x as f32), rlo.to_array().map(|x| x as f32)],
            hi: [lhi.to_array().map(|x| x as f32), rhi.to_array().map(|x| x as f32)],
            child: [left.index, right.index],
            count: [left.count, right.count],
        };
        (Child { index: idx as u32, count: 0 }, lo, hi)
    }

    /// Binned SAH: partitions `prims[start..end]` and returns the split position, or
    /// `None` if no bin boundary separates the centroids.
    fn sah_split(&mut self, start: usize, end: usize, clo: DVec3, chi: DVec3) -> Option<usize> {
        let ext = chi - clo;
        let mut best: Option<(f64, usize, usize)> = None; // (cost, axis, first bin on the right)
        for axis in 0..3 {
            // centroids are finite, so the extent is finite and >= 0
            if ext[axis] <= 0.0 {
                continue;
            }
            let scale = BINS as f64 / ext[axis];
            let mut count = [0usize; BINS];
            let mut blo = [DVec3::INFINITY; BINS];
            let mut bhi = [DVec3::NEG_INFINITY; BINS];
            for &p in &self.prims[start..end] {
                let b = bin(self.centroid[p as usize][axis], clo[axis], scale);
                count[b] += 1;
                blo[b] = blo[b].min(self.lo[p as usize]);
                bhi[b] = bhi[b].max(self.hi[p as usize]);
            }
            // right-to-left sweep: cost of the right side starting at bin i
            let mut right_cost = [0.0f64; BINS];
            let (mut rlo, mut rhi, mut rn) = (DVec3::INFINITY, DVec3::NEG_INFINITY, 0usize);
            for i in (1..BINS).rev() {
                rlo = rlo.min(blo[i]);
                rhi = rhi.max(bhi[i]);
                rn += count[i];
                right_cost[i] = if rn > 0 { half_area(rlo, rhi) * rn as f64 } else { 0.0 };
            }
            let (mut llo, mut lhi, mut ln) = (DVec3::INFINITY, DVec3::NEG_INFINITY, 0usize);
            for i in 1..BINS {
                llo = llo.min(blo[i - 1]);
                lhi = lhi.max(bhi[i - 1]);
                ln += count[i - 1];
                if ln == 0 || ln == end - start {
                    continue;
                }
                let cost = half_area(llo, lhi) * ln as f64 + right_cost[i];
                if best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, axis, i));
                }
            }
        }
        let (_, axis, split) = best?;
        let scale = BINS as f64 / ext[axis];
        // in-place partition: bins < split to the left
        let (mut i, mut j) = (start, end);
        while i < j {
            if bin(self.centroid[self.prims[i] as usize][axis], clo[axis], scale) < split {
                i += 1;
            } else {
                j -= 1;
                self.prims.swap(i, j);
            }
        }
        (i > start && i < end).then_some(i)
    }

    /// Object median along the longest centroid axis (ties by triangle index).
    fn median_split(&mut self, start: usize, end: usize, clo: DVec3, chi: DVec3) -> usize {
        let axis = (chi - clo).max_position();
        let mid = start + (end - start) / 2;
        let c = &self.centroid;
        self.prims[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            c[a as usize][axis].total_cmp(&c[b as usize][axis]).then(a.cmp(&b))
        });
        mid
    }
}

#[inline]
fn bin(x: f64, lo: f64, scale: f64) -> usize {
    (((x - lo) * scale) as usize).min(BINS - 1)
}

#[cfg(test)]
mod tests;

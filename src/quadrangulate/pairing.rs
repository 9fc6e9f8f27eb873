//! Step 1 (paper Sec. 6.1): pair triangles across shared edges into quads.
//!
//! A pairing is a matching of the dual graph (triangles are nodes, interior edges are
//! arcs). Two passes:
//!
//! 1. **Greedy by squareness.** Every interior edge is scored by the squareness of the quad
//!    its two triangles would make ([`super::score`]); edges are visited from squarest to
//!    least square and an edge is flagged (dissolved) when neither of its triangles has a
//!    flagged edge yet. This is the paper's rule ("flag an edge only if this does not
//!    invalidate the selection of edges with a better score"), extended from each
//!    triangle's single best edge to all of its edges, so a triangle whose best partner was
//!    taken still pairs with its second or third choice. Sorting is a counting sort on the
//!    quantized score (ties by half-edge index): O(n) and deterministic.
//! 2. **Augmenting paths.** Each triangle left over searches for an augmenting path
//!    (free – matched – … – free) with Edmonds' blossom algorithm and flips the matching
//!    along it, which pairs two more triangles without creating any edge. The search is
//!    breadth-first, so the path found is a shortest one (the fewest quads change), and it
//!    stops after visiting `budget` triangles, so the pass is linear; what is left goes to
//!    step 2. With an unlimited budget this pass computes a maximum matching, which on a
//!    closed mesh is perfect: the dual of a closed triangulated surface is cubic and
//!    bridgeless (a bridge would be an edge whose two endpoints bound a face set by
//!    themselves), so it has a perfect matching by Petersen's theorem, and Edmonds' search
//!    finds an augmenting path whenever the matching is not maximum.

use super::border::{next3, prev3, Tris};
use super::score::{squareness, WORST};
use crate::mesh::INVALID;

/// Number of buckets of the counting sort on quantized scores.
const SCORE_BUCKETS: usize = 1 << 14;

/// The matching: `mate[t]` is the triangle paired with `t`, or `INVALID`.
#[derive(Debug, Clone)]
pub(crate) struct Matching {
    pub mate: Vec<u32>,
}

/// Squareness of the quad made by the two triangles of interior half-edge `h`, or
/// `None` if they cannot pair.
pub(crate) fn edge_score(tris: &Tris, h: u32) -> Option<f64> {
    if !tris.can_pair(h) {
        return None;
    }
    let t = tris.twin[h as usize];
    // h = a→b in (a,b,c), its twin b→a in (b,a,d): the quad is (b, c, a, d), made of the
    // triangles (b,c,a) and (a,d,b), so the dissolved diagonal a-b is its p0-p2
    let q = [tris.corner[t as usize], tris.apex(h), tris.corner[h as usize], tris.apex(t)];
    Some(squareness(&q.map(|v| tris.pos[v as usize])))
}

/// Greedy matching by squareness (pass 1). Returns the matching, the number of pairs, and
/// each triangle's possible partners (see [`partners`]).
pub(crate) fn greedy(tris: &Tris) -> (Matching, usize, Vec<[u32; 3]>) {
    let n = tris.count();
    let nb = partners(tris);
    // (bucket, half-edge) for every pairable edge once (h < twin)
    let mut keyed: Vec<(u16, u32)> = Vec::with_capacity(tris.corner.len() / 2);
    for (t, ts) in nb.iter().enumerate() {
        for (j, &u) in ts.iter().enumerate() {
            let h = 3 * t as u32 + j as u32;
            if u == INVALID || tris.twin[h as usize] < h {
                continue;
            }
            let s = edge_score(tris, h).unwrap_or(WORST);
            let b = ((s / WORST) * (SCORE_BUCKETS - 1) as f64).round() as usize;
            keyed.push((b.min(SCORE_BUCKETS - 1) as u16, h));
        }
    }
    let mut start = vec![0u32; SCORE_BUCKETS + 1];
    for &(b, _) in &keyed {
        start[b as usize + 1] += 1;
    }
    for i in 0..SCORE_BUCKETS {
        start[i + 1] += start[i];
    }
    let mut order = vec![0u32; keyed.len()];
    for &(b, h) in &keyed {
        order[start[b as usize] as usize] = h;
        start[b as usize] += 1;
    }
    let mut mate = vec![INVALID; n];
    let mut pairs = 0;
    for h in order {
        let (t, u) = (h / 3, tris.twin[h as usize] / 3);
        if mate[t as usize] == INVALID && mate[u as usize] == INVALID {
            mate[t as usize] = u;
            mate[u as usize] = t;
            pairs += 1;
        }
    }
    (Matching { mate }, pairs, nb)
}

/// Outcome of the augmenting pass.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct AugmentStats {
    /// Augmenting paths applied.
    pub paths: usize,
    /// Total number of pairs changed by them (a path of k pairs adds one and changes k).
    pub pairs_changed: usize,
}

/// The triangles each triangle can pair with (across its three edges; `INVALID` across a
/// border edge or a pillow's edge). Computed once: the searches read it many times.
pub(crate) fn partners(tris: &Tris) -> Vec<[u32; 3]> {
    (0..tris.count() as u32)
        .map(|t| {
            let h = 3 * t;
            [h, h + 1, h + 2].map(|x| if tris.can_pair(x) { tris.twin[x as usize] / 3 } else { INVALID })
        })
        .collect()
}

/// Edmonds' blossom search. All per-search state is stamped, so a search costs only what it
/// touches, and blossom bases live in a union-find, so contracting a blossom costs the
/// length of its cycle rather than a scan of the whole search tree.
pub(crate) struct Augmenter {
    seen: Vec<u32>,
    stamp: u32,
    /// Union-find parent of each touched triangle; a root is its blossom's base.
    uf: Vec<u32>,
    parent: Vec<u32>,
    outer: Vec<bool>,
    mark: Vec<u32>,
    mark_stamp: u32,
    touched: usize,
    queue: Vec<u32>,
}

impl Augmenter {
    pub fn new(n: usize) -> Self {
        Augmenter {
            seen: vec![0; n],
            stamp: 0,
            uf: vec![0; n],
            parent: vec![INVALID; n],
            outer: vec![false; n],
            mark: vec![0; n],
            mark_stamp: 0,
            touched: 0,
            queue: Vec::new(),
        }
    }

    fn bump(s: &mut u32, arr: &mut [u32]) {
        if *s == u32::MAX {
            arr.fill(0);
            *s = 0;
        }
        *s += 1;
    }

    #[inline]
    fn ensure(&mut self, x: u32) {
        let i = x as usize;
        if self.seen[i] != self.stamp {
            self.seen[i] = self.stamp;
            self.uf[i] = x;
            self.parent[i] = INVALID;
            self.outer[i] = false;
            self.touched += 1;
        }
    }

    /// The base of the blossom containing touched triangle `x` (with path halving).
    #[inline]
    fn base(&mut self, mut x: u32) -> u32 {
        while self.uf[x as usize] != x {
            let p = self.uf[x as usize];
            let g = self.uf[p as usize];
            self.uf[x as usize] = g;
            x = g;
        }
        x
    }

    fn lca(&mut self, m: &Matching, mut a: u32, mut b: u32) -> u32 {
        Self::bump(&mut self.mark_stamp, &mut self.mark);
        let s = self.mark_stamp;
        loop {
            a = self.base(a);
            self.mark[a as usize] = s;
            let ma = m.mate[a as usize];
            if ma == INVALID {
                break;
            }
            a = self.parent[ma as usize];
        }
        loop {
            b = self.base(b);
            if self.mark[b as usize] == s {
                return b;
            }
            b = self.parent[m.mate[b as usize] as usize];
        }
    }

    /// Walks from `v` up to blossom base `b`, re-pointing parents across the new blossom
    /// (toward `child`), merging every base met into `b` and making the inner triangles on
    /// the way outer (queued). Triangles of blossoms contracted earlier are outer already.
    fn contract_path(&mut self, m: &Matching, mut v: u32, b: u32, mut child: u32) {
        while self.base(v) != b {
            let mv = m.mate[v as usize];
            let (bv, bm) = (self.base(v), self.base(mv));
            self.uf[bv as usize] = b;
            self.uf[bm as usize] = b;
            if !self.outer[mv as usize] {
                self.outer[mv as usize] = true;
                self.queue.push(mv);
            }
            self.parent[v as usize] = child;
            child = mv;
            v = self.parent[mv as usize];
        }
    }

    /// Searches an augmenting path from free triangle `root`, visiting at most `budget`
    /// triangles, and applies it. Returns the number of pairs on the path (0: none found).
    pub fn augment_from(&mut self, nb: &[[u32; 3]], m: &mut Matching, root: u32, budget: usize) -> usize {
        debug_assert_eq!(m.mate[root as usize], INVALID);
        Self::bump(&mut self.stamp, &mut self.seen);
        self.touched = 0;
        self.queue.clear();
        self.ensure(root);
        self.outer[root as usize] = true;
        self.queue.push(root);
        let mut head = 0;
        while head < self.queue.len() {
            let v = self.queue[head];
            head += 1;
            for to in nb[v as usize] {
                if to == INVALID {
                    continue;
                }
                self.ensure(to);
                if m.mate[v as usize] == to || self.base(v) == self.base(to) {
                    continue;
                }
                let mt = m.mate[to as usize];
                let to_outer = to == root
                    || (mt != INVALID && self.seen[mt as usize] == self.stamp && self.parent[mt as usize] != INVALID);
                if to_outer {
                    let cur = self.lca(m, v, to);
                    self.contract_path(m, v, cur, to);
                    self.contract_path(m, to, cur, v);
                } else if self.parent[to as usize] == INVALID {
                    self.parent[to as usize] = v;
                    if mt == INVALID {
                        return self.apply(m, to);
                    }
                    self.ensure(mt);
                    self.outer[mt as usize] = true;
                    self.queue.push(mt);
                }
            }
            if self.touched > budget {
                return 0;
            }
        }
        0
    }

    /// Flips the matching along the path ending at free triangle `end`.
    fn apply(&mut self, m: &mut Matching, end: u32) -> usize {
        let mut v = end;
        let mut pairs = 0;
        while v != INVALID {
            let pv = self.parent[v as usize];
            let next = m.mate[pv as usize];
            m.mate[v as usize] = pv;
            m.mate[pv as usize] = v;
            pairs += 1;
            v = next;
        }
        pairs
    }
}

/// Pass 2: augmenting paths from every free triangle for which `eligible(t)` holds.
pub(crate) fn augment(
    nb: &[[u32; 3]],
    m: &mut Matching,
    budget: impl Fn(u32) -> usize,
    mut tick: impl FnMut(usize, usize),
) -> AugmentStats {
    let mut st = AugmentStats::default();
    let free: Vec<u32> = (0..nb.len() as u32).filter(|&t| m.mate[t as usize] == INVALID).collect();
    if free.is_empty() {
        return st;
    }
    let mut aug = Augmenter::new(nb.len());
    for (i, &t) in free.iter().enumerate() {
        if i % 4096 == 0 {
            tick(i, free.len());
        }
        let b = budget(t);
        if m.mate[t as usize] != INVALID || b == 0 {
            continue;
        }
        let k = aug.augment_from(nb, m, t, b);
        if k > 0 {
            st.paths += 1;
            st.pairs_changed += k;
        }
    }
    tick(free.len(), free.len());
    st
}

/// The half-edge of `t` shared with its mate `u` (unique: two triangles sharing two edges
/// form a pillow, which is never paired).
#[inline]
pub(crate) fn shared_halfedge(tris: &Tris, t: u32, u: u32) -> u32 {
    let h = 3 * t;
    if tris.twin[h as usize] != INVALID && tris.twin[h as usize] / 3 == u {
        h
    } else if tris.twin[next3(h) as usize] != INVALID && tris.twin[next3(h) as usize] / 3 == u {
        next3(h)
    } else {
        prev3(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// A path of triangles (a strip): the dual is a path, so a perfect matching exists and
    /// greedy may miss it.
    fn strip_tris(n: u32) -> Tris {
        let mut pos = Vec::new();
        for i in 0..n / 2 + 2 {
            pos.push(DVec3::new(i as f64, 0.0, 0.0));
            pos.push(DVec3::new(i as f64, 1.0, 0.0));
        }
        let mut f = Vec::new();
        for k in 0..n {
            let i = k / 2;
            let (a, b, c, d) = (2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1);
            f.push(if k % 2 == 0 { [a, b, d] } else { [b, c, d] });
        }
        pos.truncate((n + 2) as usize);
        let m = crate::TriMesh::from_faces(pos, &f).unwrap();
        Tris::from_mesh(&m)
    }

    fn check_matching(tris: &Tris, m: &Matching) {
        for t in 0..tris.count() as u32 {
            let u = m.mate[t as usize];
            if u != INVALID {
                assert_eq!(m.mate[u as usize], t);
                let h = shared_halfedge(tris, t, u);
                assert_eq!(tris.twin[h as usize] / 3, u, "mates must be adjacent");
            }
        }
    }

    #[test]
    fn augmenting_completes_a_strip() {
        for n in [2u32, 4, 6, 10, 20, 50] {
            let tris = strip_tris(n);
            let (mut m, _, nb) = greedy(&tris);
            check_matching(&tris, &m);
            augment(&nb, &mut m, |_| usize::MAX, |_, _| {});
            check_matching(&tris, &m);
            assert!(m.mate.iter().all(|&x| x != INVALID), "strip {n} not perfectly matched");
        }
    }

    #[test]
    fn worst_greedy_order_is_repaired_by_augmenting() {
        // force a bad matching on a strip: pair (1,2), (3,4): leaves 0 and 5 free
        let tris = strip_tris(6);
        let mut m = Matching { mate: vec![INVALID; 6] };
        for (a, b) in [(1u32, 2u32), (3, 4)] {
            m.mate[a as usize] = b;
            m.mate[b as usize] = a;
        }
        let st = augment(&partners(&tris), &mut m, |_| usize::MAX, |_, _| {});
        assert_eq!(st.paths, 1);
        assert_eq!(st.pairs_changed, 3);
        check_matching(&tris, &m);
        assert!(m.mate.iter().all(|&x| x != INVALID));
    }

    #[test]
    fn budget_limits_the_search() {
        let tris = strip_tris(40);
        let mut m = Matching { mate: vec![INVALID; 40] };
        for k in 0..19u32 {
            let (a, b) = (2 * k + 1, 2 * k + 2);
            m.mate[a as usize] = b;
            m.mate[b as usize] = a;
        }
        let nb = partners(&tris);
        let st = augment(&nb, &mut m, |_| 8, |_, _| {});
        assert_eq!(st.paths, 0, "the only path is 40 triangles long");
        let st = augment(&nb, &mut m, |_| usize::MAX, |_, _| {});
        assert_eq!(st.paths, 1);
    }
}

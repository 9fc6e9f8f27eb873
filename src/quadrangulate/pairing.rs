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

/// Greedy matching by squareness (pass 1). Returns the matching, the number of pairs, and
/// each triangle's possible partners (see [`partners`]).
///
/// `polygon` is empty, or gives each triangle the input polygon it was cut from
/// ([`INVALID`]: none). Then the pairs of two triangles of one polygon come first (by
/// squareness among themselves), so a quad that was triangulated is paired back into itself
/// unless it is the only way to pair the triangles around it. Empty: the order is exactly
/// that of squareness alone.
pub(crate) fn greedy(tris: &Tris, polygon: &[u32]) -> (Matching, usize, Vec<[u32; 3]>) {
    let n = tris.count();
    let nb = partners(tris);
    // (two classes of buckets with polygons: same-polygon pairs, then the others)
    let grouped = !polygon.is_empty();
    let classes = 1 + usize::from(grouped);
    // (bucket, half-edge) for every pairable edge once (h < twin)
    let mut keyed: Vec<(u16, u32)> = Vec::with_capacity(tris.corner.len() / 2);
    for (t, ts) in nb.iter().enumerate() {
        let c = &tris.corner[3 * t..3 * t + 3];
        for (j, &u) in ts.iter().enumerate() {
            let h = 3 * t + j;
            let o = tris.twin[h] as usize;
            if u == INVALID || o < h {
                continue;
            }
            // h = a→b in (a,b,c), its twin b→a in (b,a,d): the quad is (b, c, a, d), made of
            // the triangles (b,c,a) and (a,d,b), so the dissolved diagonal a-b is its p0-p2
            let (a, b, apex) = (c[j], c[(j + 1) % 3], c[(j + 2) % 3]);
            let d = tris.apex(o as u32);
            let s = squareness(&[b, apex, a, d].map(|v| tris.pos[v as usize]));
            let k = ((s / WORST) * (SCORE_BUCKETS - 1) as f64).round() as usize;
            let same = grouped && {
                let g = polygon.get(t).copied().unwrap_or(INVALID);
                g != INVALID && polygon.get(u as usize) == Some(&g)
            };
            let class = if grouped && !same { SCORE_BUCKETS } else { 0 };
            keyed.push(((k.min(SCORE_BUCKETS - 1) + class) as u16, h as u32));
        }
    }
    let buckets = classes * SCORE_BUCKETS;
    let mut start = vec![0u32; buckets + 1];
    for &(b, _) in &keyed {
        start[b as usize + 1] += 1;
    }
    for i in 0..buckets {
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
    /// Searches abandoned because a walk broke its bound (never, unless there is a bug).
    pub broken: usize,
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
    merged: Vec<u32>,
    /// Set if a walk exceeded its bound (a broken invariant): the search gives up.
    broken: bool,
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
            merged: Vec::new(),
            broken: false,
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
        let mut steps = 0;
        while self.uf[x as usize] != x {
            let p = self.uf[x as usize];
            let g = self.uf[p as usize];
            self.uf[x as usize] = g;
            x = g;
            steps += 1;
            if steps > self.touched {
                // a cycle: impossible, but a search must end whatever happens
                self.broken = true;
                break;
            }
        }
        x
    }

    fn lca(&mut self, m: &Matching, mut a: u32, mut b: u32) -> u32 {
        Self::bump(&mut self.mark_stamp, &mut self.mark);
        let s = self.mark_stamp;
        let limit = self.touched + 1;
        for _ in 0..limit {
            a = self.base(a);
            self.mark[a as usize] = s;
            let ma = m.mate[a as usize];
            if ma == INVALID {
                break;
            }
            a = self.parent[ma as usize];
        }
        for _ in 0..limit {
            b = self.base(b);
            if self.mark[b as usize] == s {
                return b;
            }
            b = self.parent[m.mate[b as usize] as usize];
        }
        self.broken = true;
        b
    }

    /// Walks from `v` up to blossom base `b`, re-pointing parents across the new blossom
    /// (toward `child`), recording every base met (merged into `b` by the caller once both
    /// sides are walked: merging earlier would stop the walk inside an older blossom) and
    /// making the inner triangles on the way outer (queued). The triangles of older
    /// blossoms are outer already.
    fn contract_path(&mut self, m: &Matching, mut v: u32, b: u32, mut child: u32) {
        let mut steps = 0;
        while self.base(v) != b && !self.broken {
            steps += 1;
            if steps > self.touched {
                self.broken = true;
                break;
            }
            let mv = m.mate[v as usize];
            let (bv, bm) = (self.base(v), self.base(mv));
            self.merged.push(bv);
            self.merged.push(bm);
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
        self.broken = false;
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
                    self.merged.clear();
                    self.contract_path(m, v, cur, to);
                    self.contract_path(m, to, cur, v);
                    for &x in &self.merged {
                        self.uf[x as usize] = cur;
                    }
                    if self.broken {
                        return 0;
                    }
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

    /// Flips the matching along the path ending at free triangle `end`. The path is walked
    /// (and bounded) before anything changes, so a broken tree cannot corrupt the matching.
    fn apply(&mut self, m: &mut Matching, end: u32) -> usize {
        self.merged.clear();
        Self::bump(&mut self.mark_stamp, &mut self.mark);
        let s = self.mark_stamp;
        let mut v = end;
        while v != INVALID {
            let pv = self.parent[v as usize];
            if pv == INVALID || self.mark[v as usize] == s || self.mark[pv as usize] == s {
                self.broken = true;
                return 0;
            }
            self.mark[v as usize] = s;
            self.mark[pv as usize] = s;
            self.merged.push(v);
            self.merged.push(pv);
            v = m.mate[pv as usize];
        }
        for pair in self.merged.chunks_exact(2) {
            m.mate[pair[0] as usize] = pair[1];
            m.mate[pair[1] as usize] = pair[0];
        }
        self.merged.len() / 2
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
        st.broken += usize::from(aug.broken);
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
            let (mut m, _, nb) = greedy(&tris, &[]);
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

    /// Maximum matching size by exhaustive search over subsets (graphs of ≤ 22 nodes).
    fn brute_force_max(nb: &[[u32; 3]]) -> usize {
        fn go(mask: u32, nb: &[[u32; 3]], memo: &mut std::collections::HashMap<u32, usize>) -> usize {
            if mask == 0 {
                return 0;
            }
            if let Some(&r) = memo.get(&mask) {
                return r;
            }
            let i = mask.trailing_zeros();
            let rest = mask & !(1 << i);
            let mut best = go(rest, nb, memo);
            for &j in &nb[i as usize] {
                if j != INVALID && rest & (1 << j) != 0 {
                    best = best.max(1 + go(rest & !(1 << j), nb, memo));
                }
            }
            memo.insert(mask, best);
            best
        }
        go((1u32 << nb.len()) - 1, nb, &mut std::collections::HashMap::new())
    }

    /// Small random triangle meshes: random patches of a jittered grid with random
    /// diagonals, so that the dual graphs have odd cycles (blossoms) and borders.
    fn random_patch(seed: u64) -> Option<Tris> {
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut rnd = |n: u64| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x % n
        };
        let (w, h) = (2 + rnd(4) as u32, 2 + rnd(3) as u32);
        let id = |i: u32, j: u32| j * (w + 1) + i;
        let mut f = Vec::new();
        for j in 0..h {
            for i in 0..w {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                if rnd(2) == 0 {
                    f.push([a, b, c]);
                    f.push([a, c, d]);
                } else {
                    f.push([a, b, d]);
                    f.push([b, c, d]);
                }
            }
        }
        // drop some triangles, keep the result only if it is still a valid mesh
        let keep: Vec<[u32; 3]> = f.into_iter().filter(|_| rnd(5) != 0).take(22).collect();
        let mut used = vec![u32::MAX; ((w + 1) * (h + 1)) as usize];
        let mut pos = Vec::new();
        let faces: Vec<[u32; 3]> = keep
            .iter()
            .map(|t| {
                t.map(|v| {
                    if used[v as usize] == u32::MAX {
                        used[v as usize] = pos.len() as u32;
                        pos.push(DVec3::new((v % (w + 1)) as f64, (v / (w + 1)) as f64, 0.0));
                    }
                    used[v as usize]
                })
            })
            .collect();
        let m = crate::TriMesh::from_faces(pos, &faces).ok()?;
        Some(Tris::from_mesh(&m))
    }

    #[test]
    fn unlimited_augmenting_reaches_a_maximum_matching() {
        let mut cases = 0;
        for seed in 0..1500u64 {
            let Some(tris) = random_patch(seed) else { continue };
            let nb = partners(&tris);
            let best = brute_force_max(&nb);
            for start in [0, 1] {
                // from the greedy matching, and from the empty one
                let mut m = if start == 0 { greedy(&tris, &[]).0 } else { Matching { mate: vec![INVALID; nb.len()] } };
                let st = augment(&nb, &mut m, |_| usize::MAX, |_, _| {});
                assert_eq!(st.broken, 0, "seed {seed}");
                check_matching(&tris, &m);
                let size = m.mate.iter().filter(|&&x| x != INVALID).count() / 2;
                assert_eq!(size, best, "seed {seed}: matching of {size} pairs, maximum {best}");
            }
            cases += 1;
        }
        assert!(cases >= 200, "only {cases} random patches were valid meshes");
    }

    /// The textbook O(V^3) Edmonds algorithm (full scans, no union-find): the reference.
    fn reference_max(nb: &[[u32; 3]]) -> usize {
        let n = nb.len();
        let none = usize::MAX;
        let mut mate = vec![none; n];
        let adj = |v: usize| nb[v].iter().filter(|&&u| u != INVALID).map(|&u| u as usize).collect::<Vec<_>>();
        let mut size = 0;
        for root in 0..n {
            if mate[root] != none {
                continue;
            }
            let (mut used, mut p, mut base) = (vec![false; n], vec![none; n], (0..n).collect::<Vec<_>>());
            used[root] = true;
            let mut q = std::collections::VecDeque::from([root]);
            let mut found = none;
            'bfs: while let Some(v) = q.pop_front() {
                for to in adj(v) {
                    if base[v] == base[to] || mate[v] == to {
                        continue;
                    }
                    if to == root || (mate[to] != none && p[mate[to]] != none) {
                        // lca
                        let mut seen = vec![false; n];
                        let mut a = v;
                        loop {
                            a = base[a];
                            seen[a] = true;
                            if mate[a] == none {
                                break;
                            }
                            a = p[mate[a]];
                        }
                        let mut b = to;
                        let cur = loop {
                            b = base[b];
                            if seen[b] {
                                break b;
                            }
                            b = p[mate[b]];
                        };
                        let mut blossom = vec![false; n];
                        for (start, child) in [(v, to), (to, v)] {
                            let (mut x, mut c) = (start, child);
                            while base[x] != cur {
                                blossom[base[x]] = true;
                                blossom[base[mate[x]]] = true;
                                p[x] = c;
                                c = mate[x];
                                x = p[mate[x]];
                            }
                        }
                        for i in 0..n {
                            if blossom[base[i]] {
                                base[i] = cur;
                                if !used[i] {
                                    used[i] = true;
                                    q.push_back(i);
                                }
                            }
                        }
                    } else if p[to] == none {
                        p[to] = v;
                        if mate[to] == none {
                            found = to;
                            break 'bfs;
                        }
                        used[mate[to]] = true;
                        q.push_back(mate[to]);
                    }
                }
            }
            let mut v = found;
            if v != none {
                size += 1;
            }
            while v != none {
                let pv = p[v];
                let ppv = mate[pv];
                mate[v] = pv;
                mate[pv] = v;
                v = ppv;
            }
        }
        size
    }

    #[test]
    fn augmenting_matches_the_textbook_algorithm_on_larger_meshes() {
        // jittered grids with random diagonals and holes, up to a few hundred triangles:
        // big enough for blossoms nested in blossoms
        let mut cases = 0;
        for seed in 0..600u64 {
            let mut x = seed.wrapping_mul(0x2545_F491_4F6C_DD1D) | 1;
            let mut rnd = |n: u64| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x % n
            };
            let (w, h) = (3 + rnd(14) as u32, 3 + rnd(10) as u32);
            let id = |i: u32, j: u32| j * (w + 1) + i;
            let mut f = Vec::new();
            for j in 0..h {
                for i in 0..w {
                    let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                    let pair = if rnd(2) == 0 { [[a, b, c], [a, c, d]] } else { [[a, b, d], [b, c, d]] };
                    for t in pair {
                        if rnd(40) != 0 {
                            f.push(t);
                        }
                    }
                }
            }
            let pos: Vec<DVec3> =
                (0..(w + 1) * (h + 1)).map(|v| DVec3::new((v % (w + 1)) as f64, (v / (w + 1)) as f64, 0.0)).collect();
            let mut used = vec![false; pos.len()];
            f.iter().flatten().for_each(|&v| used[v as usize] = true);
            let mut remap = vec![0u32; pos.len()];
            let mut p2 = Vec::new();
            for (v, &u) in used.iter().enumerate() {
                if u {
                    remap[v] = p2.len() as u32;
                    p2.push(pos[v]);
                }
            }
            let faces: Vec<[u32; 3]> = f.iter().map(|t| t.map(|v| remap[v as usize])).collect();
            let Ok(m) = crate::TriMesh::from_faces(p2, &faces) else { continue };
            let tris = Tris::from_mesh(&m);
            let nb = partners(&tris);
            let best = reference_max(&nb);
            for start in [0, 1] {
                let mut mt = if start == 0 { greedy(&tris, &[]).0 } else { Matching { mate: vec![INVALID; nb.len()] } };
                let st = augment(&nb, &mut mt, |_| usize::MAX, |_, _| {});
                assert_eq!(st.broken, 0, "seed {seed}");
                check_matching(&tris, &mt);
                let size = mt.mate.iter().filter(|&&x| x != INVALID).count() / 2;
                assert_eq!(size, best, "seed {seed}: {size} pairs, maximum {best}");
            }
            cases += 1;
        }
        assert!(cases >= 100, "only {cases} meshes were valid");
    }
}

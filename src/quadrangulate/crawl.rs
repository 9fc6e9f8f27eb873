//! Step 2 (paper Sec. 6.1): the triangles step 1 left crawl toward each other and merge.
//!
//! For each remaining triangle `t_i` (in slot order): a breadth-first visit across edges
//! labels faces with their distance from `t_i` until it reaches another triangle `t_j`.
//! Then `t_j` moves: with `T` the moving triangle and `Q` a labelled quad next to it, the
//! edge between them is dissolved, leaving a pentagon, and the pentagon is split again into
//! a triangle and a quad ([`Mixed::resplit`]). Of the four new splits we take the one whose
//! triangle touches the face of lowest label (the fastest toward `t_i`), ties broken by the
//! squareness of the new quad. When `T` touches a triangle (`t_i` or any other) the two
//! merge ([`Mixed::merge`]).
//!
//! ## Degenerate cases
//!
//! - **`T` and `Q` share two edges.** Their common vertex has valence 2 and the "pentagon"
//!   repeats a corner. The disk is then a triangle with that vertex inside, and the triangle
//!   moves by rotating around it ([`Mixed::rotate`]); that is always valid.
//! - **A split whose diagonal is already an edge** (it would join two vertices twice) is
//!   never taken ([`Mixed::has_edge`]).
//! - **Border edges** have no face across; they are never crossed, and labels ignore them.
//!
//! ## Termination
//!
//! Let `φ(T) = 1 + min label of the faces across T's edges`. `T`'s breadth-first parent
//! `Q` has label `φ(T) - 1` and its own parent `R` label `φ(T) - 2`, across an edge `e` of
//! `Q` not shared with `T`. The two ears of the pentagon that contain `e` both give
//! `φ(T') <= φ(T) - 1`; we only take moves that decrease `φ`, and the rewritten faces lose
//! their labels, so a crawl makes at most `label(t_j)` moves and ends next to `t_i` (label
//! 0), where the two merge.
//!
//! The two ears containing `e = p_i p_{i+1}` need the diagonals `p_{i-1} p_{i+1}` and
//! `p_i p_{i+2}`, whose endpoints interleave on the pentagon's boundary. Both can be edges
//! already only if they avoid crossing each other outside the pentagon, which is impossible
//! on a surface of genus 0 (the outside of a disk on a sphere is a disk, and two chords with
//! interleaved ends of a disk cross). So on genus 0 some progressing move always exists and
//! every crawl succeeds. On a surface with handles both diagonals can exist (short loops
//! around a handle); then the quad is marked *forbidden* for the rest of `t_i`'s search and
//! the breadth-first visit is redone around it. Each redo forbids one more face, so this
//! terminates too; if `t_i` can reach no triangle at all, the crawl reports
//! [`Blocked`] and the caller falls back (see [`crate::quadrangulate`]).

use super::mixed::{Mixed, Pentagon};
use super::score::squareness;
use crate::mesh::INVALID;

/// Statistics of step 2.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct CrawlStats {
    /// Triangle pairs merged.
    pub merges: usize,
    /// Re-splits and rotations made.
    pub steps: usize,
    /// Of which rotations around a valence-2 vertex.
    pub rotations: usize,
    /// Largest breadth-first distance between the two triangles of a merged pair.
    pub max_distance: usize,
    /// Quads marked forbidden because no progressing split existed.
    pub forbidden: usize,
    /// Non-progressing moves made when every route was forbidden.
    pub escapes: usize,
}

/// At most this many escape moves per run; then the crawl reports [`Blocked`].
pub(crate) const ESCAPE_LIMIT: usize = 4096;

/// The crawl could not bring triangle `face` to any other triangle.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Blocked {
    /// A face slot of the stuck triangle.
    pub face: u32,
}

/// A candidate move of the moving triangle.
#[derive(Debug, Clone, Copy)]
struct Move {
    /// The half-edge of `T` toward the quad.
    ht: u32,
    /// Ear index (proper pentagon) or sector index (doublet).
    k: usize,
    /// Smallest label next to the new triangle (0 also when it touches any triangle).
    reach: u32,
    /// Squareness of the new quad.
    score: f64,
}

struct Labels {
    stamp: Vec<u32>,
    cur: u32,
    dist: Vec<u32>,
    forbid: Vec<u32>,
    forbid_cur: u32,
    queue: Vec<u32>,
}

impl Labels {
    fn get(&self, f: u32) -> Option<u32> {
        (self.stamp[f as usize] == self.cur).then(|| self.dist[f as usize])
    }
    fn clear(&mut self, f: u32) {
        self.stamp[f as usize] = 0;
    }
}

fn bump(s: &mut u32, arr: &mut [u32]) {
    if *s == u32::MAX {
        arr.fill(0);
        *s = 0;
    }
    *s += 1;
}

/// Runs step 2 on every triangle of `mx`. `tick(done, total)` reports progress.
pub(crate) fn crawl(
    mx: &mut Mixed,
    escape_limit: usize,
    mut tick: impl FnMut(usize, usize),
) -> Result<CrawlStats, Blocked> {
    let nf = mx.face_count();
    let mut st = CrawlStats::default();
    let free: Vec<u32> = (0..nf as u32).filter(|&f| mx.arity[f as usize] == 3).collect();
    let mut escapes = escape_limit;
    let mut rng = 0x9E37_79B9_7F4A_7C15u64;
    let mut lab =
        Labels { stamp: vec![0; nf], cur: 0, dist: vec![0; nf], forbid: vec![0; nf], forbid_cur: 0, queue: Vec::new() };
    for (i, &ti) in free.iter().enumerate() {
        if i % 256 == 0 {
            tick(i, free.len());
        }
        if mx.arity[ti as usize] != 3 {
            continue;
        }
        bump(&mut lab.forbid_cur, &mut lab.forbid);
        let mut blocked = None;
        while mx.arity[ti as usize] == 3 {
            let Some(tj) = bfs(mx, &mut lab, ti) else {
                // every route is forbidden: move one of the two triangles anywhere it can go,
                // which changes the edges around it, and search again from scratch
                if escapes == 0 || !escape(mx, &lab, [ti, blocked.unwrap_or(ti)], &mut rng, &mut st) {
                    return Err(Blocked { face: ti });
                }
                escapes -= 1;
                bump(&mut lab.forbid_cur, &mut lab.forbid);
                continue;
            };
            let d = lab.get(tj).unwrap_or(0) as usize;
            match walk(mx, &mut lab, tj, &mut st) {
                Ok(()) => {
                    st.merges += 1;
                    st.max_distance = st.max_distance.max(d);
                }
                Err(q) => {
                    lab.forbid[q as usize] = lab.forbid_cur;
                    st.forbidden += 1;
                    blocked = Some(tj);
                }
            }
        }
    }
    tick(free.len(), free.len());
    Ok(st)
}

/// Makes one valid move of triangle `ts[0]` or `ts[1]` (chosen by `rng`) into any quad
/// next to it, progressing or not. Returns false if neither can move.
fn escape(mx: &mut Mixed, lab: &Labels, ts: [u32; 2], rng: &mut u64, st: &mut CrawlStats) -> bool {
    let mut moves = Vec::new();
    for (i, &t) in ts.iter().enumerate() {
        if (i == 1 && t == ts[0]) || mx.arity[t as usize] != 3 {
            continue;
        }
        for ht in mx.halfedges(t) {
            let o = mx.twin(ht);
            if o != INVALID && mx.arity[(o / 4) as usize] == 4 {
                moves.extend(candidates(mx, lab, ht).into_iter().map(|m| (t, m)));
            }
        }
    }
    if moves.is_empty() {
        return false;
    }
    // xorshift64: deterministic
    *rng ^= *rng << 13;
    *rng ^= *rng >> 7;
    *rng ^= *rng << 17;
    let (t, mv) = moves[(*rng % moves.len() as u64) as usize];
    let q = mx.twin(mv.ht) / 4;
    apply(mx, mv, t, q, st);
    st.escapes += 1;
    true
}

/// Labels faces by breadth-first distance from `ti` (not crossing forbidden faces) and
/// returns the first other triangle reached.
fn bfs(mx: &Mixed, lab: &mut Labels, ti: u32) -> Option<u32> {
    bump(&mut lab.cur, &mut lab.stamp);
    lab.queue.clear();
    lab.stamp[ti as usize] = lab.cur;
    lab.dist[ti as usize] = 0;
    lab.queue.push(ti);
    let mut head = 0;
    while head < lab.queue.len() {
        let f = lab.queue[head];
        head += 1;
        let d = lab.dist[f as usize];
        for h in mx.halfedges(f) {
            let o = mx.twin(h);
            if o == INVALID {
                continue;
            }
            let g = o / 4;
            if lab.stamp[g as usize] == lab.cur || lab.forbid[g as usize] == lab.forbid_cur {
                continue;
            }
            lab.stamp[g as usize] = lab.cur;
            lab.dist[g as usize] = d + 1;
            if mx.arity[g as usize] == 3 {
                return Some(g);
            }
            lab.queue.push(g);
        }
    }
    None
}

/// How close a new triangle bounded by the outside half-edges `outer` gets.
fn reach(mx: &Mixed, lab: &Labels, outer: &[u32]) -> u32 {
    let mut best = u32::MAX;
    for &o in outer {
        if o == INVALID {
            continue;
        }
        let g = o / 4;
        if mx.arity[g as usize] == 3 {
            return 0;
        }
        if let Some(d) = lab.get(g) {
            best = best.min(d);
        }
    }
    best
}

/// Moves triangle `t` until it merges. `Err(q)`: no move from next to quad `q` progresses.
fn walk(mx: &mut Mixed, lab: &mut Labels, mut t: u32, st: &mut CrawlStats) -> Result<(), u32> {
    loop {
        // merge with an adjacent triangle: the lowest label first (t_i itself has 0)
        let mut merge: Option<(u32, u32)> = None;
        let mut phi = u32::MAX;
        let mut nearest_quad = INVALID;
        for h in mx.halfedges(t) {
            let o = mx.twin(h);
            if o == INVALID {
                continue;
            }
            let g = o / 4;
            let d = lab.get(g).unwrap_or(u32::MAX);
            if mx.arity[g as usize] == 3 {
                if merge.is_none_or(|(_, md)| d < md) {
                    merge = Some((h, d));
                }
            } else if d < phi {
                phi = d;
                nearest_quad = g;
            }
        }
        if let Some((h, _)) = merge {
            mx.merge(h);
            return Ok(());
        }
        if nearest_quad == INVALID {
            // no labelled neighbour: cannot happen for a triangle found by the search, whose
            // parent is labelled, nor after a progressing move
            return Err(t);
        }
        let mut best: Option<Move> = None;
        for ht in mx.halfedges(t) {
            let o = mx.twin(ht);
            if o == INVALID || mx.arity[(o / 4) as usize] != 4 || lab.get(o / 4).is_none() {
                continue;
            }
            for mv in candidates(mx, lab, ht) {
                if mv.reach < phi && best.is_none_or(|b| (mv.reach, mv.score) < (b.reach, b.score)) {
                    best = Some(mv);
                }
            }
        }
        let Some(mv) = best else {
            return Err(nearest_quad);
        };
        let q = mx.twin(mv.ht) / 4;
        t = apply(mx, mv, t, q, st);
        lab.clear(t);
        lab.clear(q);
    }
}

/// The valid moves of `T` into the quad across `ht`.
fn candidates(mx: &Mixed, lab: &Labels, ht: u32) -> Vec<Move> {
    let mut out = Vec::with_capacity(4);
    match mx.pentagon(ht) {
        Pentagon::Proper { p, outer } => {
            // the boundary half-edge p[k] → p[k+1] of the disk, as a current half-edge id
            // leaving p[k]: found again from T and Q (used for the has_edge walk)
            let q0 = mx.twin(ht);
            let leaving = [mx.next(ht), mx.prev(ht), mx.next(q0), mx.next(mx.next(q0)), mx.prev(q0)];
            for k in [0usize, 2, 3, 4] {
                let (km, kp) = ((k + 4) % 5, (k + 1) % 5);
                if mx.has_edge(leaving[km], p[kp]) {
                    continue;
                }
                let quad = [p[kp], p[(k + 2) % 5], p[(k + 3) % 5], p[km]];
                // the quad is made of triangles (p[k+1], p[k+2], p[k+3]) and (p[k+3], p[k-1], p[k+1])
                let pos = mx.corner_positions(quad);
                let score = squareness(&[pos[0], pos[1], pos[2], pos[3]]);
                out.push(Move { ht, k, reach: reach(mx, lab, &[outer[km], outer[k]]), score });
            }
        }
        Pentagon::Doublet { x, u, outer } => {
            for i in [1usize, 2] {
                let quad = [x, u[(i + 1) % 3], u[(i + 2) % 3], u[i]];
                let score = squareness(&mx.corner_positions(quad));
                out.push(Move { ht, k: i, reach: reach(mx, lab, &[outer[i]]), score });
            }
        }
    }
    out
}

/// Applies a move; returns the slot of the new triangle.
fn apply(mx: &mut Mixed, mv: Move, t: u32, q: u32, st: &mut CrawlStats) -> u32 {
    st.steps += 1;
    match mx.pentagon(mv.ht) {
        Pentagon::Proper { p, outer } => mx.resplit(p, outer, mv.k, t, q),
        Pentagon::Doublet { x, u, outer } => {
            st.rotations += 1;
            mx.rotate(x, u, outer, mv.k, t, q)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quadrangulate::border::Tris;
    use crate::quadrangulate::pairing::Matching;
    use crate::TriMesh;
    use glam::DVec3;

    /// A fan of `k` triangles around vertex 0 (open, or closed into a cone with a base).
    fn fan(k: u32) -> TriMesh {
        let mut p = vec![DVec3::ZERO];
        for i in 0..k {
            let a = std::f64::consts::TAU * i as f64 / k as f64;
            p.push(DVec3::new(a.cos(), a.sin(), 0.0));
        }
        let f: Vec<[u32; 3]> = (0..k).map(|i| [0, 1 + i, 1 + (i + 1) % k]).collect();
        TriMesh::from_faces(p, &f).unwrap()
    }

    fn run_matching(m: &TriMesh, pairs: &[(u32, u32)]) -> (Mixed, CrawlStats) {
        let tris = Tris::from_mesh(m);
        let mut mt = Matching { mate: vec![INVALID; tris.count()] };
        for &(a, b) in pairs {
            mt.mate[a as usize] = b;
            mt.mate[b as usize] = a;
        }
        let comp = vec![0; tris.count()];
        let mut mx = Mixed::from_matching(&tris, &mt, &comp);
        mx.check().unwrap();
        let st = crawl(&mut mx, ESCAPE_LIMIT, |_, _| {}).unwrap();
        mx.check().unwrap();
        assert!(mx.quads().is_some(), "a triangle is left");
        (mx, st)
    }

    #[test]
    fn triangles_on_both_sides_of_a_quad_crawl_through_it() {
        // fan of 4: pair (1,2); triangles 0 and 3 are adjacent → merge directly
        let (_, st) = run_matching(&fan(4), &[(1, 2)]);
        assert_eq!(st.merges, 1);
        // fan of 6 with pairs (1,2), (4,5): triangles 0 and 3 are separated by quads
        let (mx, st) = run_matching(&fan(6), &[(1, 2), (4, 5)]);
        assert_eq!(st.merges, 1);
        assert!(st.steps >= 1);
        assert_eq!(mx.quads().unwrap().len(), 3);
    }

    #[test]
    fn doublet_rotation() {
        // vertex 0 has valence 3 (triangles A, B, C); A+B are paired, so C shares two edges
        // with that quad and vertex 0 is a doublet. E is free on the other side of the quad:
        //
        //        6
        //       / \
        //      2---4          A = (0,1,2)  B = (0,2,3)  C = (0,3,1)
        //    / |\ A \         E = (2,5,3)  D = (1,4,2)  G = (2,4,6), D+G paired
        //   5 B| 0---1
        //    \ |/ C /
        //      3----
        let p = [(0.0, 0.0), (1.0, 0.0), (-0.5, 0.8), (-0.5, -0.8), (0.6, 1.0), (-1.2, 0.0), (0.0, 1.8)];
        let m = TriMesh::from_faces(
            p.iter().map(|&(x, y)| DVec3::new(x, y, 0.0)).collect(),
            &[[0, 1, 2], [0, 2, 3], [2, 5, 3], [0, 3, 1], [1, 4, 2], [2, 4, 6]],
        )
        .unwrap();
        // slots: AB = 0, E = 1, C = 2, DG = 3; the crawl starts from E and moves C
        let (mx, st) = run_matching(&m, &[(0, 1), (4, 5)]);
        assert_eq!(st.rotations, 1, "{st:?}");
        assert_eq!(st.merges, 1);
        assert_eq!(mx.quads().unwrap().len(), 3);
    }
}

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
//! Before reach and squareness come splits that do not fold ([`folds`]: their new quad and
//! triangle face the way the disk does). On a non-convex pentagon the best split can run along a
//! diagonal outside it, and its quad then lies turned over on its neighbours. Taking the
//! fastest split regardless, the bunny's conversion had 13 quads facing away from the input,
//! amo's 12, fertility's 7 and moai's 2 (`quadlod stats --reference`); now none (beetle
//! 8 -> 5, knight 2 -> 3), at the same regularity (bunny 88.2%). A folding split is still
//! taken when no other progresses, so termination (below) is unchanged.
//!
//! ## Degenerate cases
//!
//! - **`T` and `Q` share two edges.** Their common vertex has valence 2 (a doublet, which
//!   step 1 makes next to any vertex of triangle valence 3 or 4) and the "pentagon" repeats
//!   a corner. The disk is then a triangle with that vertex inside, and the triangle moves
//!   by rotating around it ([`Mixed::rotate`]); that is always valid, and it reaches either
//!   of the disk's two other outer edges, so it progresses like an ear.
//! - **A split whose diagonal is already an edge** elsewhere would join two vertices twice;
//!   it is never taken ([`Mixed::has_edge`], a walk around one corner). A proper pentagon
//!   has five distinct corners, so no split repeats a vertex.
//! - **`T` next to a triangle**: they merge at once, whether or not it is `t_i`. Two
//!   triangles sharing an edge always have different apexes, except in a closed
//!   two-triangle pillow, which is rejected before step 1.
//! - **Border edges** have no face across; they are never crossed, and labels ignore them.
//!   A path along the border is an ordinary path: the ears touching the border simply have
//!   no label on that side.
//!
//! ## Termination
//!
//! Let `φ(T) = 1 + min label of the quads across T's edges`. A neighbour `Q` of label
//! `φ(T) - 1` has a breadth-first parent `R` of label `φ(T) - 2` across an edge `e` of `Q`
//! not shared with `T` (`R` is not `T`: its label is lower). The two ears of the pentagon
//! that contain `e` (or, for a doublet disk, the rotation onto `e`) give `φ(T') <= φ(T) - 1`.
//! Only moves that decrease `φ` are taken and the two rewritten faces lose their labels
//! (faces of lower label are never rewritten, so the chains toward `t_i` stay intact);
//! hence a crawl makes at most `label(t_j)` moves and ends next to `t_i` (label 0), where
//! the two merge.
//!
//! The two ears containing `e = p_i p_{i+1}` need the diagonals `p_{i-1} p_{i+1}` and
//! `p_i p_{i+2}`, whose endpoints interleave on the pentagon's boundary. Both can be edges
//! already only if they avoid crossing each other outside the pentagon, which is impossible
//! on a surface of genus 0 (the outside of a disk on a sphere with holes lies in a disk,
//! and two chords of a disk with interleaved ends cross). So on genus 0 some progressing
//! move always exists and every crawl succeeds.
//!
//! On a surface with handles both diagonals can exist (loops of three edges around a
//! handle). Then the quad is marked *forbidden* for the rest of `t_i`'s search and the
//! breadth-first visit is redone around it; each redo forbids a face that was not forbidden
//! (it was labelled), so redos are bounded by the face count. If `t_i` then reaches no
//! triangle at all, one of the two triangles makes an *escape*: any valid move, chosen by a
//! fixed-seed generator (deterministic), which changes the edges around it; the forbidden
//! marks are cleared and the search starts again. Escapes are bounded by [`ESCAPE_LIMIT`]
//! per run; when they run out the crawl reports [`Blocked`] and the caller falls back (see
//! [`crate::quadrangulate`]). So every loop here ends: merges are bounded by the triangle
//! count, moves within a crawl by the label, redos by the faces, escapes by the limit.

use super::mixed::{Mixed, Pentagon};
use super::score::squareness;
use crate::mesh::{newell, INVALID};
use glam::DVec3;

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

/// At most this many escape moves per run; then the crawl reports [`Blocked`]. Needed at
/// most twice per run in the stress search (`examples/quadrangulate_stress.rs`).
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
    /// The new quad or triangle faces away from the disk (see [`folds`]).
    fold: bool,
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
                let key = |m: &Move| (m.fold, m.reach, m.score);
                if mv.reach < phi && best.is_none_or(|b| key(&mv) < key(&b)) {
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
            let disk = newell(&mx.corner_positions(p));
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
                let score = squareness(&pos);
                let fold = folds(disk, &pos, &mx.corner_positions([p[km], p[k], p[kp]]));
                out.push(Move { ht, k, reach: reach(mx, lab, &[outer[km], outer[k]]), fold, score });
            }
        }
        Pentagon::Doublet { x, u, outer } => {
            let disk = newell(&mx.corner_positions(u));
            for i in [1usize, 2] {
                let pos = mx.corner_positions([x, u[(i + 1) % 3], u[(i + 2) % 3], u[i]]);
                let score = squareness(&pos);
                let fold = folds(disk, &pos, &mx.corner_positions([x, u[i], u[(i + 1) % 3]]));
                out.push(Move { ht, k: i, reach: reach(mx, lab, &[outer[i]]), fold, score });
            }
        }
    }
    out
}

/// Whether a move's new quad or new triangle faces away from the disk they split: its
/// normal makes an angle of 90 degrees or more with the disk's Newell normal `disk`. On a
/// non-convex pentagon the best-scoring split can run along a diagonal outside it, and the
/// quad it leaves is folded over its neighbours (a flipped face of the output).
fn folds(disk: DVec3, quad: &[DVec3; 4], tri: &[DVec3; 3]) -> bool {
    newell(quad).dot(disk) <= 0.0 || newell(tri).dot(disk) <= 0.0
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
    fn a_split_outside_a_non_convex_pentagon_folds() {
        // the pentagon (0,0) (4,0) (4,4) (2,1) (0,4), counter-clockwise, reflex at (2,1)
        let p = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (2.0, 1.0), (0.0, 4.0)].map(|(x, y)| DVec3::new(x, y, 0.0));
        let disk = newell(&p);
        assert!(disk.z > 0.0);
        // the ear at p0 and the quad (p1, p2, p3, p4): both inside
        assert!(!folds(disk, &[p[1], p[2], p[3], p[4]], &[p[4], p[0], p[1]]));
        // the ear at p3, cut by the diagonal p2-p4 outside the pentagon, is a triangle
        // turned over; the quad (p4, p0, p1, p2) left beside it covers it
        assert!(folds(disk, &[p[4], p[0], p[1], p[2]], &[p[2], p[3], p[4]]));
        // a quad turned over with an upright ear folds too
        assert!(folds(disk, &[p[4], p[3], p[2], p[1]], &[p[4], p[0], p[1]]));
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

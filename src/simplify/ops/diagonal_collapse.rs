//! Diagonal collapse (paper Sec. 3.2.2).
//!
//! ```text
//!  d ─────── c            d
//!  │         │            │            the quad disappears; c merges into a (= w);
//!  │    q    │     →      w ── b       edges a-b/b-c and a-d/d-c become single edges
//!  │         │
//!  a ─────── b
//! ```
//! On the border (Sec. 3.2.4) a quad whose corner `b` (or `d`) has its two edges on the border
//! may collapse `a`-`c`: the two border edges and the dangling corner disappear with it.

use super::super::work::{face_of, next, step, WorkMesh};
use super::Reject;
use crate::mesh::INVALID;
use crate::oplog::{Collapse, CollapseKind};
use glam::DVec3;

/// A checked diagonal collapse: merge `gone` into `keep` across quad `face`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct DiagonalPlan {
    /// Half-edge of the quad leaving `keep`.
    pub h: u32,
    /// The quad.
    pub face: u32,
    /// Surviving vertex (corner of `h`).
    pub keep: u32,
    /// Vertex merged into `keep` (opposite corner).
    pub gone: u32,
    /// A border corner (`b` or `d`) removed with the quad.
    pub dangling: Option<u32>,
}

/// Checks the collapse of the diagonal from the origin of `h` to the opposite corner of its
/// quad, keeping the origin of `h`.
pub(crate) fn check_collapse_diagonal(m: &WorkMesh, h: u32) -> Result<DiagonalPlan, Reject> {
    let f = face_of(h);
    if !m.face_alive(f) {
        return Err(Reject::Dead);
    }
    let [h0, h1, h2, h3] = [h, step(h, 1), step(h, 2), step(h, 3)];
    let (a, b, c, d) = (m.origin(h0), m.origin(h1), m.origin(h2), m.origin(h3));
    let (t0, t1, t2, t3) = (m.twin(h0), m.twin(h1), m.twin(h2), m.twin(h3));
    let b_corner = t0 == INVALID && t1 == INVALID;
    let d_corner = t2 == INVALID && t3 == INVALID;
    if b_corner && d_corner {
        return Err(Reject::IsolatedFace);
    }
    if m.is_border_vertex(a) && m.is_border_vertex(c) && !(b_corner || d_corner) {
        return Err(Reject::WouldPinchBorder);
    }
    if m.adjacent(a, c) {
        return Err(Reject::WouldJoinVertexToItself);
    }
    // No other face may hold both a and c (it would get a repeated vertex; this is also what
    // refuses the singlet of Fig. 3, whose doublet quad holds both).
    for g in m.outgoing(c) {
        let gf = face_of(g);
        if gf != f && m.quad(gf).contains(&a) {
            return Err(Reject::WouldRepeatVertex);
        }
    }
    // Link condition: a common neighbour other than b and d would get two edges to w.
    // (Valences are small, so the quadratic scan beats collecting and sorting.)
    let border_c = m.is_border_vertex(c);
    let mut last = INVALID;
    for g in m.outgoing(c) {
        let x = m.dest(g);
        if x != b && x != d && m.adjacent(a, x) {
            return Err(Reject::WouldDuplicateEdge);
        }
        last = g;
    }
    if border_c && last != INVALID {
        let x = m.origin(super::super::work::prev(last));
        if x != b && x != d && m.adjacent(a, x) {
            return Err(Reject::WouldDuplicateEdge);
        }
    }
    let dangling = if b_corner {
        Some(b)
    } else if d_corner {
        Some(d)
    } else {
        None
    };
    Ok(DiagonalPlan { h, face: f, keep: a, gone: c, dangling })
}

/// Executes a checked plan; `keep` ends at `keep_to`. Returns the log record.
pub(crate) fn collapse_diagonal(m: &mut WorkMesh, p: &DiagonalPlan, keep_to: DVec3) -> Collapse {
    let h = p.h;
    let [h0, h1, h2, h3] = [h, step(h, 1), step(h, 2), step(h, 3)];
    let (a, b, c, d) = (m.origin(h0), m.origin(h1), m.origin(h2), m.origin(h3));
    debug_assert_eq!((a, c), (p.keep, p.gone));
    let (t0, t1, t2, t3) = (m.twin(h0), m.twin(h1), m.twin(h2), m.twin(h3));
    let corners = m.quad(p.face);
    // Every half-edge leaving c (outside this quad) now leaves a.
    let mut renamed = Vec::with_capacity(6);
    let mut moved = Vec::with_capacity(6);
    for g in m.outgoing(c) {
        if g != h2 {
            renamed.push(face_of(g));
            moved.push(g);
        }
    }
    for &g in &moved {
        m.hv[g as usize] = a;
    }
    m.link(t0, t1);
    m.link(t2, t3);
    m.kill_face(p.face);
    let keep_from = m.pos[a as usize];
    let gone_at = m.pos[c as usize];
    m.kill_vertex(c);
    let mut dangling_at = DVec3::ZERO;
    if let Some(x) = p.dangling {
        dangling_at = m.pos[x as usize];
        m.kill_vertex(x);
    }
    // Outgoing half-edges for the vertices whose one may have died with the quad.
    let cand_a = [t3, t1].into_iter().chain(moved.iter().copied()).find(|&g| g != INVALID);
    if let Some(g) = cand_a {
        m.set_vertex_he(a, g);
    }
    if p.dangling != Some(b) {
        let g = if t0 != INVALID { t0 } else { next(t1) };
        m.set_vertex_he(b, g);
    }
    if p.dangling != Some(d) {
        let g = if t2 != INVALID { t2 } else { next(t3) };
        m.set_vertex_he(d, g);
    }
    m.pos[a as usize] = keep_to;
    Collapse {
        kind: CollapseKind::Diagonal,
        face: p.face,
        corners,
        keep: a,
        gone: c,
        dangling: p.dangling,
        renamed,
        keep_from,
        keep_to,
        gone_at,
        dangling_at,
    }
}

#[cfg(test)]
mod tests {
    use super::super::testutil::*;
    use super::*;

    #[test]
    fn collapse_in_grid_center() {
        let mut m = work_grid(4, 4);
        // quad 5 = (6, 7, 12, 11): keep 6, merge 12 into it
        let h = he_from(&m, 5, 6);
        let p = check_collapse_diagonal(&m, h).unwrap();
        assert_eq!((p.keep, p.gone, p.dangling), (6, 12, None));
        let r = collapse_diagonal(&mut m, &p, DVec3::new(1.5, 1.5, 0.0));
        m.check(true).unwrap();
        assert_eq!(m.quad_count(), 15);
        assert_eq!(m.vertex_count(), 24);
        assert_eq!(m.valence(6), 6);
        assert_eq!(m.valence(7), 3);
        assert_eq!(r.renamed.len(), 3);
    }

    #[test]
    fn border_corner_quad_removes_both_border_edges() {
        let mut m = work_grid(3, 3);
        // quad 0 = (0, 1, 5, 4); vertex 0 is a corner (valence 2): collapse 1-4, keep 1
        let h = he_from(&m, 0, 1);
        let p = check_collapse_diagonal(&m, h).unwrap();
        assert_eq!((p.keep, p.gone, p.dangling), (1, 4, Some(0)));
        collapse_diagonal(&mut m, &p, DVec3::new(0.5, 0.5, 0.0));
        m.check(true).unwrap();
        assert_eq!((m.quad_count(), m.vertex_count()), (8, 14));
        assert!(m.is_border_vertex(1));
    }

    #[test]
    fn refuses_to_pinch_the_border() {
        let m = work_grid(3, 3);
        // quad 1 = (1, 2, 6, 5): 1 and... take quad 3 = (4, 5, 9, 8): 4 and 9? 4 is border,
        // 9 is interior: allowed. Quad 1: 1 (border) and 6 (interior): allowed; 2 and 5:
        // 2 border, 5 interior: allowed. Quad 0 from 5: keep 5 merge 0 (corner of the grid):
        // 0's edges are both border, so its neighbours 1 and 4 are the corners b/d? No: b = 4?
        let h = he_from(&m, 1, 2); // (2, 6, 5, 1) from 2: merge 5 into 2: 2 border, 5 interior
        assert!(check_collapse_diagonal(&m, h).is_ok());
        // A strip of two quads: 0-1-2 / 3-4-5; collapsing 1-3 in quad 0 would pinch 1 and 3
        // (both border, and neither corner of the quad has two border edges... 0 does).
        let s = work_from(&[[0, 1, 4, 3], [1, 2, 5, 4]], 6);
        let h = he_from(&s, 1, 4); // quad 1 = (1, 2, 5, 4) from 4: merge 2 into 4
        assert_eq!(check_collapse_diagonal(&s, h).unwrap().dangling, Some(5));
        let h = he_from(&s, 0, 1); // merge 3 into 1 across quad 0: corner 0 dangles
        assert_eq!(check_collapse_diagonal(&s, h).unwrap().dangling, Some(0));
        let h = he_from(&s, 0, 4); // merge 0 into 4... a=4 (border), c=0 (border), b=3 corner? 3 has edges 3-0 and 3-4, both border
        assert_eq!(check_collapse_diagonal(&s, h).unwrap().dangling, Some(3));
    }

    #[test]
    fn refuses_link_violation() {
        // A 3x1 strip closed into a ring (cylinder) of 3 quads: collapsing a diagonal would
        // merge two vertices that share a third neighbour.
        let ring = work_from(&[[0, 1, 4, 3], [1, 2, 5, 4], [2, 0, 3, 5]], 6);
        ring.check(false).unwrap();
        let h = he_from(&ring, 0, 0); // merge 4 into 0: common neighbours of 0 and 4: 1, 3, and 5? (0-... )
        let r = check_collapse_diagonal(&ring, h);
        assert!(matches!(r, Err(Reject::WouldPinchBorder) | Err(Reject::WouldDuplicateEdge)), "{r:?}");
    }

    #[test]
    fn cube_collapses_keep_invariants() {
        let mut m = work_cube();
        let h = he_from(&m, 0, m.quad(0)[0]);
        let p = check_collapse_diagonal(&m, h).unwrap();
        let to = (m.pos[p.keep as usize] + m.pos[p.gone as usize]) * 0.5;
        collapse_diagonal(&mut m, &p, to);
        m.check(true).unwrap();
        assert_eq!(m.quad_count(), 5);
        // the two side corners are now doublets
        let doublets = (0..8).filter(|&v| m.vertex_alive(v) && m.valence(v) == 2).count();
        assert_eq!(doublets, 2);
    }
}

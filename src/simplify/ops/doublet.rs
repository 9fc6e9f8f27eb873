//! Doublet removal (paper Sec. 3.2.3).
//!
//! ```text
//!        x                    x
//!      /   \                /   \
//!     a──v──b      →       a     b        the valence-2 vertex v and the two edges it
//!      \   /                \   /         shares disappear; the two quads become one
//!        y                    y
//! ```
//! Seen as a diagonal collapse of `v` into `y` that keeps `y` in place (Sec. 3.2.4): quad
//! `A = (v, a, x, b)` gets `y` in place of `v`, quad `B = (v, b, y, a)` disappears.

use super::super::work::{face_of, prev, step, WorkMesh};
use super::Reject;
use crate::oplog::{Collapse, CollapseKind};

/// A checked doublet removal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct DoubletPlan {
    /// The valence-2 vertex.
    pub v: u32,
    /// Half-edge `v -> a` of the surviving quad.
    pub keep_he: u32,
    /// Half-edge `v -> b` of the removed quad.
    pub gone_he: u32,
    /// The far corner of the removed quad, which takes `v`'s place.
    pub y: u32,
}

/// True if `v` is a live interior vertex of valence 2.
pub(crate) fn is_doublet(m: &WorkMesh, v: u32) -> bool {
    m.vertex_alive(v) && !m.is_border_vertex(v) && m.outgoing(v).nth(2).is_none()
}

/// Checks the removal of doublet `v`; the quad with the lower slot survives.
pub(crate) fn check_remove_doublet(m: &WorkMesh, v: u32) -> Result<DoubletPlan, Reject> {
    if !is_doublet(m, v) {
        return Err(if m.vertex_alive(v) { Reject::NotApplicable } else { Reject::Dead });
    }
    let h0 = m.vhe[v as usize];
    let h1 = m.twin(prev(h0));
    // The two quads (v, a, x, b) and (v, b, y, a); x == y means they are the whole component.
    let (keep_he, gone_he) = if face_of(h0) < face_of(h1) { (h0, h1) } else { (h1, h0) };
    let x = m.origin(step(keep_he, 2));
    let y = m.origin(step(gone_he, 2));
    if x == y {
        return Err(Reject::Pillow);
    }
    Ok(DoubletPlan { v, keep_he, gone_he, y })
}

/// Executes a checked doublet removal and returns its record.
pub(crate) fn remove_doublet(m: &mut WorkMesh, p: &DoubletPlan) -> Collapse {
    let (k, g) = (p.keep_he, p.gone_he);
    let (keep_face, gone_face) = (face_of(k), face_of(g));
    let corners = m.quad(gone_face);
    let a = m.origin(step(k, 1));
    let b = m.origin(step(k, 3));
    let o1 = m.twin(step(g, 1)); // twin of b -> y
    let o2 = m.twin(step(g, 2)); // twin of y -> a
    m.kill_face(gone_face);
    m.hv[k as usize] = p.y; // v -> a becomes y -> a
    m.link(k, o2);
    m.link(step(k, 3), o1); // b -> v becomes b -> y
    let gone_at = m.pos[p.v as usize];
    m.kill_vertex(p.v);
    m.set_vertex_he(a, step(k, 1));
    m.set_vertex_he(b, step(k, 3));
    m.set_vertex_he(p.y, k);
    let at = m.pos[p.y as usize];
    Collapse {
        kind: CollapseKind::Doublet,
        face: gone_face,
        corners,
        keep: p.y,
        gone: p.v,
        dangling: None,
        renamed: vec![keep_face],
        keep_from: at,
        keep_to: at,
        gone_at,
        dangling_at: glam::DVec3::ZERO,
    }
}

#[cfg(test)]
mod tests {
    use super::super::diagonal_collapse::{check_collapse_diagonal, collapse_diagonal};
    use super::super::testutil::*;
    use super::*;

    #[test]
    fn cube_doublets_are_removed() {
        let mut m = work_cube();
        let h = he_from(&m, 0, 0);
        let p = check_collapse_diagonal(&m, h).unwrap();
        let to = m.pos[0];
        collapse_diagonal(&mut m, &p, to);
        let ds: Vec<u32> = (0..8).filter(|&v| is_doublet(&m, v)).collect();
        assert_eq!(ds.len(), 2);
        let p = check_remove_doublet(&m, ds[0]).unwrap();
        let r = remove_doublet(&mut m, &p);
        m.check(true).unwrap();
        assert_eq!((m.quad_count(), m.vertex_count()), (4, 6));
        assert_eq!(r.renamed.len(), 1);
        // keep removing doublets while possible: it ends at the two-quad pillow
        let mut removed = 0;
        while let Some(v) = (0..8).find(|&v| is_doublet(&m, v) && check_remove_doublet(&m, v).is_ok()) {
            let p = check_remove_doublet(&m, v).unwrap();
            remove_doublet(&mut m, &p);
            m.check(true).unwrap();
            removed += 1;
        }
        assert!(removed >= 1);
        assert_eq!(m.vertex_count() - m.quad_count(), 2); // a sphere: V - E + F = 2 with E = 2F
    }

    #[test]
    fn pillow_is_left_alone() {
        let m = work_from(&[[0, 1, 2, 3], [3, 2, 1, 0]], 4);
        m.check(true).unwrap();
        assert_eq!(check_remove_doublet(&m, 0), Err(Reject::Pillow));
    }
}

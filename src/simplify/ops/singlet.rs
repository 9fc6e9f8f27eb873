//! Singlet removal (paper Sec. 3.2.3, Fig. 3).
//!
//! ```text
//!      x ──── a                x ──── a
//!       \  c  |                 \     |      the folded quad (x, c, x, a) — two of its
//!        \ |  |        →         \    |      edges coincide on x-c — is replaced by the
//!         \|  |                   \   |      single edge x-a; the valence-1 vertex c
//!          x                       x         disappears
//! ```
//! Our operations never create singlets (see [`super`]), but a mesh may hold one, and this
//! operation heals it.

use super::super::work::{face_of, step, WorkMesh};
use super::Reject;
use crate::oplog::{Collapse, CollapseKind};

/// A checked singlet removal: the half-edge `x -> c` of the folded quad.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct SingletPlan {
    /// Half-edge `x -> c` whose twin is `c -> x` in the same quad.
    pub h: u32,
}

/// Finds the fold of quad `f`, if it is a singlet.
pub(crate) fn check_remove_singlet(m: &WorkMesh, f: u32) -> Result<SingletPlan, Reject> {
    if !m.face_alive(f) {
        return Err(Reject::Dead);
    }
    let h = (4 * f..4 * f + 4).find(|&h| m.twin(h) == step(h, 1)).ok_or(Reject::NotApplicable)?;
    if m.twin(step(h, 2)) == crate::mesh::INVALID && m.twin(step(h, 3)) == crate::mesh::INVALID {
        // the fold is all that is left of its component: removing it would leave a bare edge
        return Err(Reject::IsolatedFace);
    }
    Ok(SingletPlan { h })
}

/// Executes a checked singlet removal and returns its record.
pub(crate) fn remove_singlet(m: &mut WorkMesh, p: &SingletPlan) -> Collapse {
    let h = p.h;
    let f = face_of(h);
    let corners = m.quad(f);
    let x = m.origin(h);
    let c = m.origin(step(h, 1));
    let a = m.origin(step(h, 3));
    let u = m.twin(step(h, 2)); // a -> x outside
    let w = m.twin(step(h, 3)); // x -> a outside
    m.kill_face(f);
    m.link(u, w);
    let gone_at = m.pos[c as usize];
    m.kill_vertex(c);
    let cx = [w, u].into_iter().find(|&g| g != crate::mesh::INVALID && m.origin(g) == x);
    if let Some(g) = cx {
        m.set_vertex_he(x, g);
    }
    let ca = [u, w].into_iter().find(|&g| g != crate::mesh::INVALID && m.origin(g) == a);
    if let Some(g) = ca {
        m.set_vertex_he(a, g);
    }
    let at = m.pos[x as usize];
    Collapse {
        kind: CollapseKind::Singlet,
        face: f,
        corners,
        keep: x,
        gone: c,
        dangling: None,
        renamed: Vec::new(),
        keep_from: at,
        keep_to: at,
        gone_at,
        dangling_at: glam::DVec3::ZERO,
    }
}

#[cfg(test)]
mod tests {
    use super::super::diagonal_collapse::{collapse_diagonal, DiagonalPlan};
    use super::super::testutil::*;
    use super::*;
    use crate::mesh::QuadMesh;
    use glam::DVec3;

    /// Fig. 3: a quad next to a doublet; collapsing the quad's diagonal that avoids the
    /// doublet vertex folds the doublet's other quad into a singlet.
    #[test]
    fn fig3_singlet_is_detected_and_removed() {
        // A 3x3 grid whose centre quad (5, 6, 10, 9) is split by a doublet vertex 16.
        let mut p: Vec<DVec3> = (0..16).map(|i| DVec3::new((i % 4) as f64, (i / 4) as f64, 0.0)).collect();
        p.push(DVec3::new(1.4, 1.6, 0.0)); // 16: the doublet
        let mut f: Vec<[u32; 4]> = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                let a = j * 4 + i;
                if (i, j) != (1, 1) {
                    f.push([a, a + 1, a + 5, a + 4]);
                }
            }
        }
        // centre quad (5, 6, 10, 9) replaced by two quads sharing edges 6-16 and 16-9
        f.push([5, 6, 16, 9]);
        f.push([6, 10, 9, 16]);
        let mut m = WorkMesh::from_quad_mesh(&QuadMesh::from_faces(p, &f).unwrap());
        m.check(true).unwrap();
        // quad 8 = (5, 6, 16, 9): its diagonal 6-9 avoids the doublet 16; the checked
        // operation refuses it ...
        let h = he_from(&m, 8, 6);
        assert!(super::super::diagonal_collapse::check_collapse_diagonal(&m, h).is_err());
        // ... but forced, it folds quad 9 into a singlet (a quad using vertex 6 twice)
        let plan = DiagonalPlan { h, face: 8, keep: 6, gone: 9, dangling: None };
        collapse_diagonal(&mut m, &plan, DVec3::new(1.5, 1.5, 0.0));
        let q = m.quad(9);
        assert_eq!(q.iter().filter(|&&v| v == 6).count(), 2, "{q:?}");
        assert!(m.check(true).is_err());
        let s = check_remove_singlet(&m, 9).unwrap();
        let r = remove_singlet(&mut m, &s);
        assert_eq!(r.gone, 16);
        m.check(true).unwrap();
        assert_eq!((m.quad_count(), m.vertex_count()), (8, 15));
    }
}

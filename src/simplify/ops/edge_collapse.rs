//! Edge collapse (paper Sec. 3.2.2): a vertex rotation around one endpoint turns the edge
//! into a quad diagonal, which is then collapsed. Two variants per interior edge, one per
//! endpoint (the rotated endpoint must be interior, so an edge joining two border vertices
//! cannot be collapsed).
//!
//! ```text
//!   ── q ──── b ──── q' ──         after rotating around a, the edge a-b is the diagonal
//!      │ ╲    │    ╱ │             of (a, q, b, q'); collapsing it merges b into a
//!      │   ╲  │  ╱   │
//!   ── p ──── a ──── p' ──
//! ```
//! Executed as the two operations, each with its own record; if the diagonal collapse is
//! refused after the rotation, the rotation is undone exactly (from a snapshot of the touched
//! slots) and nothing is recorded.

use super::super::work::{face_of, WorkMesh};
use super::diagonal_collapse::{check_collapse_diagonal, DiagonalPlan};
use super::vertex_rotate::{check_rotate_vertex, rotate_vertex, VertexRotatePlan};
use super::Reject;
use crate::oplog::Rewrite;

/// Cheap pre-check of the collapse of the edge of `h` by rotation around `origin(h)`: the
/// rotation must be legal, except that spoke ends may become doublets (the far endpoint is
/// merged next, and cleaning removes the others).
pub(crate) fn check_collapse_edge(m: &WorkMesh, h: u32) -> Result<VertexRotatePlan, Reject> {
    if !m.face_alive(face_of(h)) {
        return Err(Reject::Dead);
    }
    if m.is_border_he(h) {
        return Err(Reject::Border);
    }
    check_rotate_vertex(m, m.origin(h), true)
}

/// Rotates around `origin(h)` and checks the diagonal collapse that completes the edge
/// collapse. On success the rotation is applied and its record returned with the diagonal
/// plan (which the caller executes); on refusal the mesh is exactly as before.
pub(crate) fn begin_collapse_edge(
    m: &mut WorkMesh,
    h: u32,
    rot: &VertexRotatePlan,
) -> Result<(Rewrite, DiagonalPlan), Reject> {
    debug_assert!(rot.fan.contains(&h));
    let faces: Vec<u32> = rot.fan.iter().map(|&g| face_of(g)).collect();
    let snap = m.snapshot(&faces);
    let rec = rotate_vertex(m, rot);
    // The rotated quad in h's slot is (a, q, b, q') with a at h's corner.
    match check_collapse_diagonal(m, h) {
        Ok(plan) => Ok((rec, plan)),
        Err(r) => {
            snap.restore(m);
            Err(r)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::diagonal_collapse::collapse_diagonal;
    use super::super::testutil::*;
    use super::*;

    #[test]
    fn edge_collapse_in_a_grid() {
        let mut m = work_grid(5, 5);
        // edge 14 -> 15 (interior vertices at (2,2) and (3,2))
        let h = (0..100).find(|&g| m.origin(g) == 14 && m.dest(g) == 15).unwrap();
        let rot = check_collapse_edge(&m, h).unwrap();
        let (_, plan) = begin_collapse_edge(&mut m, h, &rot).unwrap();
        assert_eq!((plan.keep, plan.gone), (14, 15));
        let to = m.pos[14];
        collapse_diagonal(&mut m, &plan, to);
        m.check(true).unwrap();
        assert_eq!(m.quad_count(), 24);
    }

    #[test]
    fn refused_collapse_leaves_mesh_untouched() {
        // Try every edge collapse of a subdivided cube: each either keeps the invariants or
        // is refused and leaves the mesh bit for bit as it was.
        let m0 = WorkMesh::from_quad_mesh(&cube_n(2));
        let (mut refused, mut done) = (0, 0);
        for h in 0..96 {
            let mut m = m0.clone();
            let Ok(rot) = check_collapse_edge(&m, h) else { continue };
            // the undo path: rotate, restore, compare
            let faces: Vec<u32> = rot.fan.iter().map(|&g| face_of(g)).collect();
            let snap = m.snapshot(&faces);
            rotate_vertex(&mut m, &rot);
            assert_ne!(m, m0);
            snap.restore(&mut m);
            assert_eq!(m, m0);
            if begin_collapse_edge(&mut m, h, &rot).is_err() {
                assert_eq!(m, m0);
                refused += 1;
            } else {
                m.check(true).unwrap();
                done += 1;
            }
        }
        assert!(done + refused >= 48, "{done} collapses done, {refused} refused");
    }
}

//! Vertex rotation (paper Sec. 3.2.1).
//!
//! ```text
//!   q3 ── p0 ── q0          q3 ── p0 ── q0
//!   │     │     │            │  ╲    ╱  │       each quad around v is cut along its
//!   p3 ── v ─── p1    →     p3    v    p1      diagonal from v; the triangles are joined
//!   │     │     │            │  ╱    ╲  │       across the old edges: the diagonals v-q
//!   q2 ── p2 ── q1          q2 ── p2 ── q1      become edges, the edges v-p diagonals
//! ```
//! The quad in the slot of `Q_i = (v, p_i, q_i, p_(i+1))` becomes `(v, q_(i-1), p_i, q_i)`,
//! with `v` at the same corner position. Rotating twice gives the original faces back.

use super::super::work::{face_of, step, WorkMesh};
use super::Reject;
use crate::oplog::{FaceChange, Rewrite, RewriteKind};

/// A checked vertex rotation around `v`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct VertexRotatePlan {
    /// The centre.
    pub v: u32,
    /// Its outgoing half-edges, counter-clockwise.
    pub fan: Vec<u32>,
}

/// Checks the rotation around `v`. Each spoke end loses an edge; unless `doublets_ok`, a
/// spoke end of interior valence 3 (which would become a doublet) refuses the rotation. The
/// edge collapse passes `true`: it merges one spoke end right after, and the cleaning step
/// removes any other doublet the rotation leaves.
pub(crate) fn check_rotate_vertex(m: &WorkMesh, v: u32, doublets_ok: bool) -> Result<VertexRotatePlan, Reject> {
    if !m.vertex_alive(v) {
        return Err(Reject::Dead);
    }
    if m.is_border_vertex(v) {
        return Err(Reject::Border);
    }
    let fan: Vec<u32> = m.outgoing(v).collect();
    if fan.len() < 3 {
        return Err(Reject::NotApplicable);
    }
    let mut q = Vec::with_capacity(fan.len());
    for &h in &fan {
        let p = m.dest(h);
        let qi = m.origin(step(h, 2));
        // the new edge v-q must not exist already, nor be repeated
        if q.contains(&qi) || m.adjacent(v, qi) {
            return Err(Reject::WouldDuplicateEdge);
        }
        // (the new quad holding q_(i-1) and q_i joins them as a diagonal, the only corner
        // pair the rotation makes that no face had)
        if q.last().is_some_and(|&l: &u32| m.pos[l as usize] == m.pos[qi as usize]) {
            return Err(Reject::WouldJoinCoincident);
        }
        q.push(qi);
        if !doublets_ok {
            let border = m.is_border_vertex(p);
            if m.valence(p) <= if border { 2 } else { 3 } {
                return Err(Reject::WouldLowerValence);
            }
        }
    }
    if q.len() > 1 && m.pos[q[0] as usize] == m.pos[q[q.len() - 1] as usize] {
        return Err(Reject::WouldJoinCoincident);
    }
    Ok(VertexRotatePlan { v, fan })
}

/// Executes a checked rotation and returns its record.
pub(crate) fn rotate_vertex(m: &mut WorkMesh, p: &VertexRotatePlan) -> Rewrite {
    let k = p.fan.len();
    let fan = &p.fan;
    let before: Vec<[u32; 4]> = fan.iter().map(|&h| m.quad(face_of(h))).collect();
    let pv: Vec<u32> = fan.iter().map(|&h| m.dest(h)).collect();
    let qv: Vec<u32> = fan.iter().map(|&h| m.origin(step(h, 2))).collect();
    let o1: Vec<u32> = fan.iter().map(|&h| m.twin(step(h, 1))).collect(); // twin of p_i -> q_i
    let o2: Vec<u32> = fan.iter().map(|&h| m.twin(step(h, 2))).collect(); // twin of q_i -> p_(i+1)
    for i in 0..k {
        let h = fan[i];
        let im = (i + k - 1) % k;
        m.hv[step(h, 1) as usize] = qv[im];
        m.hv[step(h, 2) as usize] = pv[i];
        m.hv[step(h, 3) as usize] = qv[i];
    }
    for i in 0..k {
        let h = fan[i];
        let im = (i + k - 1) % k;
        let ip = (i + 1) % k;
        m.link(h, step(fan[im], 3));
        m.link(step(h, 1), o2[im]);
        m.link(step(h, 2), o1[i]);
        m.link(step(h, 3), fan[ip]);
    }
    m.set_vertex_he(p.v, fan[0]);
    for i in 0..k {
        m.set_vertex_he(pv[i], step(fan[i], 2));
        m.set_vertex_he(qv[i], step(fan[i], 3));
    }
    let faces = fan
        .iter()
        .zip(before)
        .map(|(&h, before)| FaceChange { face: face_of(h), before, after: m.quad(face_of(h)) })
        .collect();
    Rewrite { kind: RewriteKind::VertexRotate, faces }
}

#[cfg(test)]
mod tests {
    use super::super::testutil::*;
    use super::*;

    #[test]
    fn rotating_twice_restores_the_faces() {
        let mut m = work_grid(4, 4);
        let orig: Vec<[u32; 4]> = (0..16).map(|f| m.quad(f)).collect();
        let p = check_rotate_vertex(&m, 12, false).unwrap();
        let r = rotate_vertex(&mut m, &p);
        m.check(false).unwrap();
        assert_eq!(r.faces.len(), 4);
        assert_eq!(m.valence(12), 4);
        assert!(m.adjacent(12, 18) && !m.adjacent(12, 13));
        let p = check_rotate_vertex(&m, 12, false).unwrap();
        rotate_vertex(&mut m, &p);
        m.check(false).unwrap();
        let mut now: Vec<Vec<u32>> = (0..16).map(|f| canonical(m.quad(f))).collect();
        let mut was: Vec<Vec<u32>> = orig.into_iter().map(canonical).collect();
        now.sort();
        was.sort();
        assert_eq!(now, was);
    }

    #[test]
    fn a_rotation_never_joins_two_vertices_at_one_point() {
        // in the 4 x 4 grid, vertex 12's diagonal neighbours are 6, 8, 16 and 18; the
        // rotation makes 6-8 (and the others) diagonals of new quads
        let mut m = work_grid(4, 4);
        assert!(check_rotate_vertex(&m, 12, false).is_ok());
        m.pos[8] = m.pos[6];
        assert_eq!(check_rotate_vertex(&m, 12, false).unwrap_err(), Reject::WouldJoinCoincident);
        // (first and last of the fan too)
        let mut m = work_grid(4, 4);
        m.pos[18] = m.pos[6];
        assert!(check_rotate_vertex(&m, 12, false).is_ok(), "6 and 18 stay opposite");
        m.pos[16] = m.pos[18];
        assert_eq!(check_rotate_vertex(&m, 12, false).unwrap_err(), Reject::WouldJoinCoincident);
    }

    #[test]
    fn border_vertices_do_not_rotate() {
        let m = work_grid(3, 3);
        assert_eq!(check_rotate_vertex(&m, 1, false).unwrap_err(), Reject::Border);
    }

    /// Rotation of the corners so the smallest vertex comes first.
    fn canonical(q: [u32; 4]) -> Vec<u32> {
        let i = (0..4).min_by_key(|&i| q[i]).unwrap();
        (0..4).map(|j| q[(i + j) % 4]).collect()
    }
}

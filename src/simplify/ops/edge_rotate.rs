//! Edge rotation (paper Sec. 3.2.1).
//!
//! ```text
//!   d ──── c ──── f'         d ──── c ──── f'       dissolve the edge a-b shared by
//!   │      │      │          │     ╱       │        F1 = (a, b, c, d) and F2 = (b, a, e, f):
//!   │  F1  │  F2  │    →     │   ╱         │        the hexagon (b, c, d, a, e, f) is split
//!   │      │      │          │ ╱           │        again on c-e (Ccw) or on d-f (Cw)
//!   a ──── b ──── e          a ──── b ──── e
//! ```
//! (drawn flat with F2 = (b, a, e, f) folded to the right; `f'` stands for f.)
//! Ccw: F1 becomes (a, e, c, d), F2 becomes (b, c, e, f). Cw: F1 becomes (f, b, c, d), F2
//! becomes (d, a, e, f). Each face changes one corner.

use super::super::work::{face_of, step, WorkMesh};
use super::Reject;
use crate::mesh::INVALID;
use crate::oplog::{FaceChange, Rewrite, RewriteKind, Spin};

/// A checked edge rotation of the edge of half-edge `h`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct EdgeRotatePlan {
    /// Half-edge `a -> b` in F1.
    pub h: u32,
    /// Direction.
    pub spin: Spin,
}

/// The six hexagon vertices `[a, b, c, d, e, f]` of the edge of `h` (which must be interior).
pub(crate) fn hexagon(m: &WorkMesh, h: u32) -> [u32; 6] {
    let t = m.twin(h);
    [m.origin(h), m.dest(h), m.origin(step(h, 2)), m.origin(step(h, 3)), m.origin(step(t, 2)), m.origin(step(t, 3))]
}

/// The endpoints of the edge that replaces the edge of `h` when rotated by `spin`.
pub(crate) fn rotated_edge(m: &WorkMesh, h: u32, spin: Spin) -> (u32, u32) {
    let [_, _, c, d, e, f] = hexagon(m, h);
    match spin {
        Spin::Ccw => (c, e),
        Spin::Cw => (d, f),
    }
}

/// Checks the rotation of the edge of `h`.
pub(crate) fn check_rotate_edge(m: &WorkMesh, h: u32, spin: Spin) -> Result<EdgeRotatePlan, Reject> {
    check_rotate_edge_leaving(m, h, spin, INVALID)
}

/// [`check_rotate_edge`], except that the end `doublet` may be left with two edges (a doublet,
/// for a caller that removes it next).
pub(crate) fn check_rotate_edge_leaving(
    m: &WorkMesh,
    h: u32,
    spin: Spin,
    doublet: u32,
) -> Result<EdgeRotatePlan, Reject> {
    if !m.face_alive(face_of(h)) {
        return Err(Reject::Dead);
    }
    let t = m.twin(h);
    if t == INVALID {
        return Err(Reject::Border);
    }
    let [a, b, c, d, e, f] = hexagon(m, h);
    // new faces must have distinct corners: the hexagon must be simple
    let hex = [a, b, c, d, e, f];
    for i in 0..6 {
        if hex[..i].contains(&hex[i]) {
            return Err(Reject::WouldRepeatVertex);
        }
    }
    let (x, y) = rotated_edge(m, h, spin);
    if m.adjacent(x, y) {
        return Err(Reject::WouldDuplicateEdge);
    }
    // the corner pairs the new faces join for the first time: the new edge and two diagonals
    let fresh = match spin {
        Spin::Ccw => [(c, e), (e, d), (c, f)],
        Spin::Cw => [(d, f), (f, c), (d, e)],
    };
    if fresh.iter().any(|&(u, w)| m.pos[u as usize] == m.pos[w as usize]) {
        return Err(Reject::WouldJoinCoincident);
    }
    for v in [a, b] {
        let min = if m.is_border_vertex(v) || v == doublet { 2 } else { 3 };
        if m.valence(v) <= min {
            return Err(Reject::WouldLowerValence);
        }
    }
    Ok(EdgeRotatePlan { h, spin })
}

/// Executes a checked edge rotation and returns its record.
pub(crate) fn rotate_edge(m: &mut WorkMesh, p: &EdgeRotatePlan) -> Rewrite {
    let h = p.h;
    let t = m.twin(h);
    let (f1, f2) = (face_of(h), face_of(t));
    let (b1, b2) = (m.quad(f1), m.quad(f2));
    let [a, b, c, d, e, f] = hexagon(m, h);
    let (h1, h2, h3) = (step(h, 1), step(h, 2), step(h, 3));
    let (t1, t2, t3) = (step(t, 1), step(t, 2), step(t, 3));
    match p.spin {
        Spin::Ccw => {
            let u1 = m.twin(t1); // e -> a
            let u2 = m.twin(h1); // c -> b
            m.hv[h1 as usize] = e;
            m.hv[t1 as usize] = c;
            m.link(h, u1);
            m.link(h1, t1);
            m.link(t, u2);
            for (v, g) in [(a, h), (b, t), (c, h2), (d, h3), (e, h1), (f, t3)] {
                m.set_vertex_he(v, g);
            }
        }
        Spin::Cw => {
            let u3 = m.twin(t3); // b -> f
            let u4 = m.twin(h3); // a -> d
            m.hv[h as usize] = f;
            m.hv[t as usize] = d;
            m.link(h, u3);
            m.link(h3, t3);
            m.link(t, u4);
            for (v, g) in [(a, t1), (b, h1), (c, h2), (d, t), (e, t2), (f, h)] {
                m.set_vertex_he(v, g);
            }
        }
    }
    Rewrite {
        kind: RewriteKind::EdgeRotate(p.spin),
        faces: vec![
            FaceChange { face: f1, before: b1, after: m.quad(f1) },
            FaceChange { face: f2, before: b2, after: m.quad(f2) },
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::super::testutil::*;
    use super::*;

    #[test]
    fn a_rotation_never_joins_two_vertices_at_one_point() {
        // each spin joins three corner pairs for the first time: the new edge and two
        // diagonals; any of them at one point refuses that spin only
        let m = work_grid(4, 4);
        let h = (0..64).find(|&h| m.twin(h) != INVALID && check_rotate_edge(&m, h, Spin::Ccw).is_ok()).unwrap();
        let [a, b, c, d, e, f] = hexagon(&m, h);
        let pairs = [(Spin::Ccw, [(c, e), (e, d), (c, f)]), (Spin::Cw, [(d, f), (f, c), (d, e)])];
        for (spin, fresh) in pairs {
            let other = if spin == Spin::Ccw { Spin::Cw } else { Spin::Ccw };
            for (u, w) in fresh {
                let mut g = m.clone();
                g.pos[w as usize] = g.pos[u as usize];
                assert_eq!(check_rotate_edge(&g, h, spin).unwrap_err(), Reject::WouldJoinCoincident);
                let ok = check_rotate_edge(&g, h, other);
                // (unless the same pair is also fresh for the other spin)
                if !pairs.iter().any(|(s, p)| *s == other && p.iter().any(|&x| x == (u, w) || x == (w, u))) {
                    assert!(ok.is_ok(), "{other:?} refused for {u}-{w}: {ok:?}");
                }
            }
        }
        // pairs that already share a face do not count: a and b are an edge of F1 already
        let mut g = m.clone();
        g.pos[b as usize] = g.pos[a as usize];
        assert!(check_rotate_edge(&g, h, Spin::Ccw).is_ok());
    }

    #[test]
    fn rotations_keep_invariants_and_invert() {
        let mut m = work_grid(4, 4);
        let orig = m.clone();
        let mut checked = 0;
        for h in 0..64 {
            for spin in [Spin::Ccw, Spin::Cw] {
                let Ok(p) = check_rotate_edge(&m, h, spin) else { continue };
                let (x, y) = rotated_edge(&m, h, spin);
                rotate_edge(&mut m, &p);
                m.check(false).unwrap();
                assert!(m.adjacent(x, y));
                // rotating the new edge back the other way restores the faces
                let back = (0..64).find(|&g| m.face_alive(g / 4) && m.origin(g) == x && m.dest(g) == y).unwrap();
                let other = if spin == Spin::Ccw { Spin::Cw } else { Spin::Ccw };
                let p = check_rotate_edge(&m, back, other).unwrap();
                rotate_edge(&mut m, &p);
                m.check(false).unwrap();
                let mut a: Vec<Vec<u32>> = (0..16).map(|f| sorted(m.quad(f))).collect();
                let mut b: Vec<Vec<u32>> = (0..16).map(|f| sorted(orig.quad(f))).collect();
                a.sort();
                b.sort();
                assert_eq!(a, b);
                checked += 1;
            }
        }
        assert!(checked >= 24, "only {checked} rotations checked");
    }

    fn sorted(q: [u32; 4]) -> Vec<u32> {
        let mut v = q.to_vec();
        v.sort();
        v
    }
}

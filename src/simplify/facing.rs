//! Quads that face away from the surface.
//!
//! The flip tests of the operations ([`WorkMesh::would_flip`]) compare a quad's normal after a
//! change with its normal before, so each step can turn a quad by up to nearly 90 degrees. A
//! rotation or an edge collapse (a vertex rotation first) can make quads on a non-convex
//! hexagon or star face away, and a vertex sliding along a line can turn a thin quad over
//! in a few steps. So these changes must also not make more quads face away from the
//! original surface than before (paper Sec. 3.2.4: no operation may fold the mesh):
//! rotations ([`Simplifier::rotation_turns_away`]), diagonal and edge collapses
//! ([`collapse_count_away`]), the placement of a merged vertex, the heal of Fig. 5 and
//! smoothing moves of vertices on lines ([`Simplifier::turns_away`]). A quad faces away
//! when its normal `(p2 - p0) x (p3 - p1)` is less than [`MIN_COS`] from the surface normal
//! near it, or points away from it.
//!
//! The surface normal near a quad is the sum of the reference-triangle normals of its free
//! corners (each free vertex knows its triangle on M0). A quad with no free corner (all on
//! lines or pinned) takes the normal of the reference triangle nearest its centroid.
//! Smoothing moves of free vertices are not tested: there the springs pull in the tangent
//! plane, and testing them (against the normal of the vertex's reference triangle) made the
//! bunny's mean distance to M0 7 % worse (one triangle of a noisy scan is a poor guide) and,
//! next to box creases, kept quads from following them. (It did stop the folds a few random
//! user lines on a wavy grid still leave at coarse levels: see the closing note of issue 4.)

use super::driver::Simplifier;
use super::ops::diagonal_collapse::DiagonalPlan;
use super::ops::edge_rotate::hexagon;
use super::queue::RotateElem;
use super::reference::ReferenceSurface;
use super::smooth::Constraint;
use super::work::{face_of, step};
use super::work::{quad_normal, WorkMesh};
use crate::mesh::INVALID;
use crate::oplog::Spin;
use glam::DVec3;

/// The surface normal near the quad with corners `c` at `p` (see the module docs).
fn surface_normal(cons: &[Constraint], reference: &ReferenceSurface, c: [u32; 4], p: &[DVec3; 4]) -> DVec3 {
    let mut n = DVec3::ZERO;
    for v in c {
        if let Constraint::Free(t) = cons[v as usize] {
            n += reference.normal(t);
        }
    }
    if n == DVec3::ZERO {
        let (_, t) = reference.nearest((p[0] + p[1] + p[2] + p[3]) * 0.25);
        n = reference.normal(t);
    }
    n
}

/// A quad whose normal is less than this cosine from the surface normal near it (nearly
/// perpendicular to the surface, or facing away) counts as facing away: the normals of a
/// quad's corners and of the triangle nearest its centroid differ a little, and a quad
/// standing on edge is as good as folded.
pub(crate) const MIN_COS: f64 = 0.1;

/// The cosine between the quad normal `nq` and the surface normal `n` (1 if `n` is zero:
/// nothing to test; 0 for a quad of no area).
#[inline]
fn cosine(nq: DVec3, n: DVec3) -> f64 {
    let l = nq.length() * n.length();
    if n == DVec3::ZERO {
        1.0
    } else if l > 0.0 {
        nq.dot(n) / l
    } else {
        0.0
    }
}

/// True if the quad with corners `c` at `p` faces away from the surface.
pub(crate) fn faces_away(cons: &[Constraint], reference: &ReferenceSurface, c: [u32; 4], p: &[DVec3; 4]) -> bool {
    cosine(quad_normal(*p), surface_normal(cons, reference, c, p)) < MIN_COS
}

/// How many of `quads` face away from the surface with the positions of `m`, except that the
/// vertices `movers` are at `to`.
pub(crate) fn count_away(
    m: &WorkMesh,
    cons: &[Constraint],
    reference: &ReferenceSurface,
    quads: impl IntoIterator<Item = [u32; 4]>,
    movers: &[u32],
    to: DVec3,
) -> usize {
    quads
        .into_iter()
        .filter(|&c| {
            let p = c.map(|v| if movers.contains(&v) { to } else { m.pos[v as usize] });
            faces_away(cons, reference, c, &p)
        })
        .count()
}

/// How many live quads around `keep` or `gone` (each once; not `skip`) face away from the
/// surface, with `keep` and `gone` at `to` if `moved`: before (`moved` false, `skip` none)
/// and after a diagonal collapse of the two (its face skipped). No allocation: the quads of
/// `gone` that also hold `keep` are the ones already counted.
pub(crate) fn count_away_around(
    m: &WorkMesh,
    cons: &[Constraint],
    reference: &ReferenceSurface,
    [keep, gone]: [u32; 2],
    skip: u32,
    moved: Option<DVec3>,
) -> usize {
    let movers: &[u32] = if moved.is_some() { &[keep, gone] } else { &[] };
    let to = moved.unwrap_or(DVec3::ZERO);
    let mut n = 0;
    for v in [keep, gone] {
        if !m.vertex_alive(v) {
            continue;
        }
        for h in m.outgoing(v) {
            let f = face_of(h);
            let c = m.quad(f);
            if f == skip || (v == gone && c.contains(&keep)) {
                continue;
            }
            n += count_away(m, cons, reference, [c], movers, to);
        }
    }
    n
}

/// How many quads around the merged vertex face away after the diagonal collapse `p` with
/// the merged vertex at `to` (its collapsed face gone).
pub(crate) fn collapse_count_away(
    m: &WorkMesh,
    cons: &[Constraint],
    reference: &ReferenceSurface,
    p: &DiagonalPlan,
    to: DVec3,
) -> usize {
    count_away_around(m, cons, reference, [p.keep, p.gone], p.face, Some(to))
}

impl Simplifier {
    /// True if the diagonal collapse `p` with the merged vertex at `to` leaves more quads
    /// around it facing away from the surface than there are now (its own face included).
    pub(crate) fn collapse_turns_away(&self, p: &DiagonalPlan, to: DVec3) -> bool {
        let (m, cons, r) = (&self.m, &self.cons, &self.reference);
        collapse_count_away(m, cons, r, p, to) > count_away_around(m, cons, r, [p.keep, p.gone], INVALID, None)
    }

    /// True if the rotation `e` (already checked: an interior edge, or an interior vertex
    /// with at least three faces) makes more of the quads it rewrites face away from the
    /// surface than before.
    pub(crate) fn rotation_turns_away(&self, e: RotateElem) -> bool {
        let m = &self.m;
        let (old, new): (Vec<[u32; 4]>, Vec<[u32; 4]>) = match e {
            RotateElem::Edge(h, spin) => {
                if m.twin(h) == INVALID {
                    return false;
                }
                let [a, b, c, d, e, f] = hexagon(m, h);
                let new = match spin {
                    Spin::Ccw => vec![[a, e, c, d], [b, c, e, f]],
                    Spin::Cw => vec![[f, b, c, d], [d, a, e, f]],
                };
                (vec![[a, b, c, d], [b, a, e, f]], new)
            }
            RotateElem::Vertex(v) => {
                let fan: Vec<u32> = m.outgoing(v).collect();
                let k = fan.len();
                let p: Vec<u32> = fan.iter().map(|&h| m.dest(h)).collect();
                let q: Vec<u32> = fan.iter().map(|&h| m.origin(step(h, 2))).collect();
                let new = (0..k).map(|i| [v, q[(i + k - 1) % k], p[i], q[i]]).collect();
                (fan.iter().map(|&h| m.quad(face_of(h))).collect(), new)
            }
        };
        let (cons, r) = (&self.cons, &self.reference);
        count_away(m, cons, r, new, &[], DVec3::ZERO) > count_away(m, cons, r, old, &[], DVec3::ZERO)
    }

    /// True if moving `v` from where it is to `q` turns a quad of its fan to face away from
    /// the surface, and more so than before. A free vertex tests its fan against the normal
    /// of its reference triangle ([`WorkMesh::would_turn`]); a vertex on a line tests each
    /// quad against the surface normal near that quad (the quads around a vertex on a crease
    /// lie on both of its sides, up to 90 degrees and more apart).
    pub(crate) fn turns_away(&self, v: u32, q: DVec3) -> bool {
        if let Constraint::Free(t) = self.cons[v as usize] {
            return self.m.would_turn(v, q, self.reference.normal(t), MIN_COS);
        }
        let (m, x) = (&self.m, self.m.pos[v as usize]);
        m.outgoing(v).any(|h| {
            let c = m.quad(face_of(h));
            let at = |y: DVec3| c.map(|u| if u == v { y } else { m.pos[u as usize] });
            let (before, after) = (at(x), at(q));
            let n = surface_normal(&self.cons, &self.reference, c, &after);
            let cos = cosine(quad_normal(after), n);
            cos < MIN_COS && cos < cosine(quad_normal(before), n)
        })
    }
}

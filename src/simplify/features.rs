//! Feature lines and density in the smoothing (paper Sec. 4).
//!
//! A free vertex within `R = feature_radius * mu * lambda` of a feature line is pulled toward
//! the nearest point on it with weight `1 - d / R` (1 on the line, 0 at `R`), and snaps onto
//! it — becoming a curve vertex that slides along the line — once it is within
//! [`SNAP_REL`] of `R`. When a vertex snaps and the opposite corner of one of its quads is on
//! the same line while the other two corners are not, the quad lies across the line with its
//! diagonal on it (Fig. 5): the nearer of the other two corners is pulled onto the line too,
//! so that the line runs along edges.

use super::driver::Simplifier;
use super::ops::doublet::is_doublet;
use super::setup::lambda_on;
use super::smooth::Constraint;
use super::work::step;
use glam::DVec3;

/// A healing snap (see [`Simplifier::heal_across`]) is refused if it brings the vertex nearer
/// than this, in `mu`, to a neighbour or a corner of the line. Only (nearly) coincident points
/// are refused: a wider gap, such as smoothing's, changes which quads heal, and on the box of
/// `tests/features.rs` that left a corner with two faces.
const HEAL_MIN_GAP_REL_MU: f64 = 1e-6;

/// A pulled vertex closer to its feature line than this fraction of the attraction radius
/// snaps onto it.
const SNAP_REL: f64 = 0.05;

impl Simplifier {
    /// `lambda` at working vertex `v` after it moved to `p` (1 without a density map).
    #[inline]
    pub(crate) fn update_lambda(&mut self, v: u32) {
        let Some(rl) = &self.ref_lambda else { return };
        let p = self.m.pos[v as usize];
        self.lam[v as usize] = match self.cons[v as usize] {
            Constraint::Free(t) => lambda_on(&self.reference, rl, p, t),
            Constraint::Curve(s) => self.curves.lambda_at(p, s),
            Constraint::Pinned => self.lam[v as usize],
        };
    }

    /// Pulls the free vertex `v`, just projected to `q`, toward a nearby feature line.
    /// Returns the new position; may turn `v` into a curve vertex.
    pub(crate) fn attract(&mut self, v: u32, q: DVec3) -> DVec3 {
        let r = self.opts.feature_radius * self.mu * self.lam[v as usize];
        let Some((f, s)) = self.curves.nearest_attractor(q, r) else { return q };
        let d = q.distance(f);
        if d <= SNAP_REL * r && !self.would_flatten(v, s) {
            self.cons[v as usize] = Constraint::Curve(s);
            return f;
        }
        let target = q + (f - q) * (1.0 - d / r);
        match self.cons[v as usize] {
            Constraint::Free(t) => {
                let (p, t) = self.reference.project(target, t);
                self.cons[v as usize] = Constraint::Free(t);
                p
            }
            _ => q,
        }
    }

    /// True if `v` snapping onto the line of segment `s` would put all four corners of one
    /// of its quads on that line (a pinned corner counts as on it): the quad would have no
    /// area, folded along the line. (Three on the line is the healed Fig. 5 case.)
    fn would_flatten(&self, v: u32, s: u32) -> bool {
        let line = self.curves.curve_of[s as usize];
        let on = |x: u32| match self.cons[x as usize] {
            Constraint::Curve(t) => self.curves.curve_of[t as usize] == line,
            Constraint::Pinned => true,
            Constraint::Free(_) => false,
        };
        self.m.outgoing(v).any(|h| (1..4).all(|i| on(self.m.origin(step(h, i)))))
    }

    /// Fig. 5: after `v` snapped onto a line, heals the quads around it that lie across the
    /// line (their diagonal on it) by pulling a third corner onto the line.
    pub(crate) fn heal_across(&mut self, v: u32) {
        let Constraint::Curve(sv) = self.cons[v as usize] else { return };
        let line = self.curves.curve_of[sv as usize];
        let on_line = |s: &Self, x: u32| match s.cons[x as usize] {
            Constraint::Curve(t) => s.curves.curve_of[t as usize] == line,
            _ => false,
        };
        let fan: Vec<u32> = self.m.outgoing(v).collect();
        for h in fan {
            let (b, w, d) = (self.m.origin(step(h, 1)), self.m.origin(step(h, 2)), self.m.origin(step(h, 3)));
            if !on_line(self, w) || on_line(self, b) || on_line(self, d) {
                continue;
            }
            // the nearer of b and d goes onto the line (pinned or other-line corners stay)
            let mut cands = Vec::with_capacity(2);
            for x in [b, d] {
                if let Constraint::Free(_) = self.cons[x as usize] {
                    let (p, s) = self.curves.project(self.m.pos[x as usize], sv);
                    cands.push((p.distance(self.m.pos[x as usize]), x, p, s));
                }
            }
            cands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            for (_, x, p, s) in cands {
                let (from, free) = (self.m.pos[x as usize], self.cons[x as usize]);
                // (as on the line: the squeeze test also reads its corners; the projection
                // can land exactly on a neighbour already on the line, or on a corner, and two
                // vertices at one point never part again: random lines on a wavy grid)
                self.cons[x as usize] = Constraint::Curve(s);
                if !self.m.would_flip_one(x, p) && !self.squeezes_within(x, from, p, HEAL_MIN_GAP_REL_MU * self.mu) {
                    self.m.pos[x as usize] = p;
                    self.update_lambda(x);
                    self.note_moved(x, from);
                    break;
                }
                self.cons[x as usize] = free;
            }
        }
    }
}

impl Simplifier {
    /// Retires the feature lines now shorter than `feature_min_length_rel_mu * mu`
    /// ([`Curves::retire_shorter_than`](super::reference::Curves::retire_shorter_than)) and
    /// releases the corners of clusters closer than `corner_cluster_rel_mu * mu`
    /// ([`Curves::release_clusters`](super::reference::Curves::release_clusters)): the
    /// retired lines' vertices become free, the corners no longer alive are released
    /// (unless they carry a doublet; a released corner moves to a live line through it if
    /// there is one), and the collapses around those vertices are queued again.
    /// Returns whether any line retired.
    pub(crate) fn retire_features(&mut self) -> bool {
        if !self.curves.has_attractors() {
            return false;
        }
        let retired = self.curves.retire_shorter_than(self.opts.feature_min_length_rel_mu * self.mu);
        let released = self.curves.release_clusters(self.opts.corner_cluster_rel_mu * self.mu);
        if !retired && !released {
            return false;
        }
        let tol = self.pin_tol;
        for v in 0..self.m.vertex_slots() as u32 {
            if !self.m.vertex_alive(v) {
                continue;
            }
            let p = self.m.pos[v as usize];
            let now = match self.cons[v as usize] {
                // a curve vertex lies inside its line, where no other line passes (lines meet
                // at corners); if one crosses there, attraction snaps the vertex back onto it
                Constraint::Curve(s) if !self.curves.live(self.curves.curve_of[s as usize]) => {
                    Constraint::Free(self.reference.nearest(p).1)
                }
                Constraint::Pinned => match self.curves.corner_index_near(p, tol) {
                    // a doublet at a corner (Fig. 4) is kept while the corner is pinned, and
                    // stays so: released, it would go, and the removal can cascade through a
                    // coarse mesh far below the target
                    Some(c) if !self.curves.corner_alive(c) && !is_doublet(&self.m, v) => {
                        match self.curves.live_segment_near(p, tol) {
                            Some((_, s)) => Constraint::Curve(s),
                            None => Constraint::Free(self.reference.nearest(p).1),
                        }
                    }
                    _ => continue,
                },
                _ => continue,
            };
            self.cons[v as usize] = now;
            self.update_lambda(v);
            self.mark_topology(v);
        }
        true
    }

    /// True if the edge `a`-`b` runs along a feature line: both ends are on one line (a
    /// pinned corner counts as on every line) and the edge's midpoint is on it too. Rotations
    /// never remove such an edge (that would tear the feature the mesh already follows):
    /// edge rotations of it, and vertex rotations (also the one inside an edge collapse)
    /// around an end of it, are refused.
    pub(crate) fn is_feature_edge(&self, a: u32, b: u32) -> bool {
        if !self.curves.has_attractors() {
            return false;
        }
        let seg = |x: u32| match self.cons[x as usize] {
            Constraint::Curve(s) => Some(s),
            _ => None,
        };
        let (sa, sb) = (seg(a), seg(b));
        let pinned = |x: u32| self.cons[x as usize] == Constraint::Pinned;
        let s = match (sa, sb) {
            (Some(x), Some(y)) if self.curves.curve_of[x as usize] == self.curves.curve_of[y as usize] => x,
            (Some(x), None) if pinned(b) => x,
            (None, Some(y)) if pinned(a) => y,
            _ => return false,
        };
        if !self.curves.attracts[self.curves.curve_of[s as usize] as usize] {
            return false; // border edges are held by topology already
        }
        let (pa, pb) = (self.m.pos[a as usize], self.m.pos[b as usize]);
        let mid = (pa + pb) * 0.5;
        let (q, _) = self.curves.project(mid, s);
        q.distance(mid) <= FEATURE_EDGE_REL * pa.distance(pb)
    }

    /// The other ends of the edges at `v` that run along a feature line, over its outgoing
    /// half-edges (see [`Self::is_feature_edge`]).
    pub(crate) fn line_ends(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        self.m.outgoing(v).map(|g| self.m.dest(g)).filter(move |&u| self.is_feature_edge(v, u))
    }

    /// True if some edge at `v` runs along a feature line (other than the edge to `except`).
    pub(crate) fn has_feature_edge(&self, v: u32, except: u32) -> bool {
        if !self.curves.has_attractors() || matches!(self.cons[v as usize], Constraint::Free(_)) {
            return false;
        }
        let mut nb = Vec::with_capacity(8);
        self.m.neighbors_into(v, &mut nb);
        nb.into_iter().any(|u| u != except && self.is_feature_edge(v, u))
    }
}

/// An edge whose midpoint is within this fraction of its length from the line runs along it.
const FEATURE_EDGE_REL: f64 = 0.1;

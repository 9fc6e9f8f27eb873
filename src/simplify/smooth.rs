//! Tangent-space smoothing (paper Secs. 3.4 and 5): a mass-spring relaxation toward rest
//! lengths `mu` (edges) and `sqrt(2) mu` (diagonals), each vertex projected back onto its
//! constraint — the reference surface, a border curve, or a fixed corner — after every move.
//!
//! The update of one vertex is an explicit step of the spring system, Gauss-Seidel style (in
//! a fixed order, so the result is deterministic): `x += r * mean over springs of
//! (|d| - rest) * d / |d|`, with `d` the vector to the other end and `r` the relaxation
//! step. One spring per incident edge and one per diagonal of each incident quad, equally
//! weighted, as in objective (1), except that a border vertex's two border edges count
//! twice (see [`Simplifier::relaxed_and_safe`]).

use super::driver::Simplifier;
use super::work::{next, prev, step};
use crate::mesh::INVALID;
use crate::oplog::{Move, OpSink, Record};
use glam::DVec3;

/// A curve vertex does not slide closer to a neighbour than this fraction of `mu`
/// (see [`Simplifier::squeezes_an_edge`]).
const MIN_EDGE_REL_MU: f64 = 0.05;

/// A border vertex does not slide toward a border neighbour that is a corner (pinned) once
/// it is nearer than this fraction of `mu`. Shortest-first collapsing leaves no element much
/// under 0.75 mu, but smoothing slid border vertices toward the pinned corners of the
/// bunny's holes: there the shortest element of the mesh was a border edge to a corner,
/// 0.674 mu before the final smoothing and 0.642 after, at 5,000 quads (0.714 with this
/// rule). Mean homeometry min of 5 targets around 11K / 5K / 3K quads: 0.682 / 0.686 /
/// 0.708 without it, 0.717 / 0.715 / 0.705 with it. Held to every border neighbour (or
/// every edge and diagonal) instead of corners only, it made the over-relaxed smoothing of
/// an open wavy grid lose homeometry (std 0.090 -> 0.101; see
/// `over_relaxed_smoothing_needs_fewer_updates_for_the_same_quality`).
const BORDER_MIN_GAP_REL_MU: f64 = 0.6;

/// An over-relaxed step longer than this fraction of the distance to the nearest neighbour
/// (edge or diagonal) is cut back to the plain step: overshooting there squeezes edges
/// (knight at 71 quads: an edge of 0.02 mu to a doublet corner with relaxation 1.7).
const NEAR_STEP: f64 = 0.5;

/// With over-relaxation, no vertex moves closer than this fraction of `mu` to a neighbour
/// it is approaching (curve vertices: instead of [`MIN_EDGE_REL_MU`]). Overshooting steps
/// squeeze edges: knight at 167 quads, a line vertex 0.054 mu from a doublet corner;
/// demosthenes at 2,787, a free vertex 0.13 mu from a corner it was attracted to.
const OVER_MIN_GAP_REL_MU: f64 = 0.3;

/// Over-relaxation is not applied when the squared normal part of the spring pull exceeds
/// this fraction of the squared whole (a normal part above about 30 % of it).
const CURVED_PULL: f64 = 0.1;

/// What a vertex is held to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Constraint {
    /// On the reference surface; the triangle it was last projected to.
    Free(u32),
    /// On a curve (border); the segment it was last projected to.
    Curve(u32),
    /// Fixed (a corner).
    Pinned,
}

impl Constraint {
    /// Precedence when two vertices merge: the stronger constraint wins.
    pub fn rank(self) -> u8 {
        match self {
            Constraint::Free(_) => 0,
            Constraint::Curve(_) => 1,
            Constraint::Pinned => 2,
        }
    }
}

/// `(|d| - rest) d / |d|` for `d = to - from`; zero for coincident points. `near` becomes
/// `|d|` if that is less.
#[inline]
fn spring(from: DVec3, to: DVec3, rest: f64, near: &mut f64) -> DVec3 {
    let d = to - from;
    let l = d.length();
    // (`near.min(l)` without its NaN handling: `near` is never NaN, and a NaN `l` leaves it
    // as `min` would)
    if l < *near {
        *near = l;
    }
    if l > 0.0 {
        d * ((l - rest) / l)
    } else {
        DVec3::ZERO
    }
}

/// For the quad `x, a, b, c` (normal `(b - x) x (c - a)`), the square of a distance `x` can
/// move without the test of [`WorkMesh::would_flip_one`](super::work::WorkMesh::would_flip_one)
/// firing: moving `x` by `e` changes the normal by `e x (c - a)`, at most `|e| |c - a|`, and
/// the test needs a change of nearly `|n|`; half of `|n| / |c - a|` keeps a wide margin.
#[inline]
fn flip_safe_sq(x: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let d = c - a;
    let dd = d.length_squared();
    if dd > 0.0 {
        0.25 * (b - x).cross(d).length_squared() / dd
    } else {
        0.0
    }
}

/// `*safe = safe.min(s)` for a `safe` that is never NaN (a NaN `s` leaves it, as `min` does).
#[inline]
fn lower(safe: &mut f64, s: f64) {
    if s < *safe {
        *safe = s;
    }
}

impl Simplifier {
    /// [`Self::relaxed_and_safe`] with a density map (Sec. 4.1): the rest length of the spring from
    /// `v` to `u` is `mu * (lambda_v + lambda_u) / 2` (times sqrt 2 for diagonals).
    fn relaxed_with_density(&self, v: u32) -> (DVec3, f64) {
        let m = &self.m;
        let x = m.pos[v as usize];
        let lv = self.lam[v as usize];
        let rest = |u: u32| self.mu * 0.5 * (lv + self.lam[u as usize]);
        let mut near = f64::INFINITY;
        let mut f = DVec3::ZERO;
        let mut n = 0u32;
        let mut last = INVALID;
        for h in m.outgoing(v) {
            let (u, w) = (m.dest(h), m.origin(step(h, 2)));
            f += spring(x, m.pos[u as usize], rest(u), &mut near)
                + spring(x, m.pos[w as usize], std::f64::consts::SQRT_2 * rest(w), &mut near);
            n += 2;
            last = h;
        }
        if m.is_border_vertex(v) && last != INVALID {
            let (p, u0) = (m.origin(prev(last)), m.dest(m.vhe[v as usize]));
            f += spring(x, m.pos[p as usize], rest(p), &mut near) * 2.0
                + spring(x, m.pos[u0 as usize], rest(u0), &mut near);
            n += 3;
        }
        if n == 0 {
            return (x, near);
        }
        (x + f * (self.opts.relaxation / n as f64), near)
    }

    /// Where the springs pull `v` to, before projection, and the square of a radius within which `v` can move without
    /// turning any quad of its fan over (0 if unknown): see [`flip_safe_sq`].
    pub(crate) fn relaxed_and_safe(&self, v: u32) -> (DVec3, f64, f64) {
        let m = &self.m;
        let (hv, twin, pos) = (&m.hv, &m.twin, &m.pos);
        let x = pos[v as usize];
        if self.ref_lambda.is_some() {
            let (r, near) = self.relaxed_with_density(v);
            return (r, 0.0, near);
        }
        let mut near = f64::INFINITY;
        // the radius is only known once the fan has been walked to its end
        let mut safe = 0.0;
        let mut closed = false;
        let mut prev_ab: Option<(DVec3, DVec3)> = None;
        let mut a0 = DVec3::ZERO;
        let rest_e = self.mu;
        let rest_d = std::f64::consts::SQRT_2 * rest_e;
        let mut f = DVec3::ZERO;
        let mut n = 0u32;
        let first = m.vhe[v as usize];
        let mut h = first;
        // The fan walk of `WorkMesh::outgoing`, unrolled here: this is the innermost loop of
        // the whole simplifier. A fan has at most one half-edge per face, which bounds it.
        for _ in 0..hv.len() / 4 {
            let h1 = next(h);
            let u = pos[hv[h1 as usize] as usize];
            let w = pos[hv[next(h1) as usize] as usize];
            f += spring(x, u, rest_e, &mut near) + spring(x, w, rest_d, &mut near);
            n += 2;
            // the previous face's last corner is this face's first one
            match prev_ab {
                Some((a, b)) => lower(&mut safe, flip_safe_sq(x, a, b, u)),
                None => {
                    a0 = u;
                    safe = f64::INFINITY;
                }
            }
            prev_ab = Some((u, w));
            let t = twin[prev(h) as usize];
            if t == INVALID {
                // border: the last edge, arriving from the previous corner
                // The two border edges count twice: projected onto the border, they are what
                // spaces border vertices along it (interior springs mostly pull across it), and
                // without the extra weight short border edges linger (bunny: homeometry min
                // 0.65 instead of 0.73, all from border edges).
                let p = pos[hv[prev(h) as usize] as usize];
                let u0 = pos[hv[next(first) as usize] as usize];
                f += spring(x, p, rest_e, &mut near) * 2.0 + spring(x, u0, rest_e, &mut near);
                n += 3;
                lower(&mut safe, flip_safe_sq(x, u, w, p));
                closed = true;
                break;
            }
            if t == first {
                lower(&mut safe, flip_safe_sq(x, u, w, a0));
                closed = true;
                break;
            }
            h = t;
        }
        if !closed {
            safe = 0.0;
        }
        if n == 0 {
            return (x, 0.0, near);
        }
        (x + f * (self.opts.relaxation / n as f64), safe, near)
    }

    /// Projects `p` onto the constraint of `v` (updating its hint) and returns the result.
    pub(crate) fn constrain(&mut self, v: u32, p: DVec3) -> DVec3 {
        match self.cons[v as usize] {
            Constraint::Free(t) => {
                let (q, t) = self.reference.project(p, t);
                self.cons[v as usize] = Constraint::Free(t);
                q
            }
            Constraint::Curve(s) => {
                let (q, s) = self.curves.project(p, s);
                self.cons[v as usize] = Constraint::Curve(s);
                q
            }
            Constraint::Pinned => self.m.pos[v as usize],
        }
    }

    /// The relaxed position of `v` with the displacement restricted to the tangent space of
    /// its constraint: the tangent plane of its reference triangle, or the direction of its
    /// curve segment. Without this, the normal part of the spring forces (which points inward
    /// wherever the surface is convex) drags vertices off tips and ridges before the
    /// projection puts them back on the surface: thin tips such as the bunny's ears get cut.
    pub(crate) fn relaxed_tangent(&self, v: u32) -> DVec3 {
        self.relaxed_tangent_and_safe(v).0
    }

    /// [`Self::relaxed_tangent`] and the flip-safe radius of [`Self::relaxed_and_safe`].
    /// Also the distance to the nearest neighbour, and whether the step is over-relaxed
    /// (then `x + (p - x) / relaxation` is the plain step).
    fn relaxed_tangent_and_safe(&self, v: u32) -> (DVec3, f64, f64, bool) {
        let x = self.m.pos[v as usize];
        let (r, safe, near) = self.relaxed_and_safe(v);
        let d = r - x;
        let relax = self.opts.relaxation;
        // the full step: with over-relaxation, `d / relax`
        let full = relax.max(1.0);
        // Over-relaxation only where it is safe (see [`Options::relaxation`]): not along a
        // curve, not for a step long against the distance to the nearest neighbour, and not
        // where the springs pull mostly out of the tangent plane (the surface is curved at
        // the scale of the quads, as at the bunny's ear tips, which an overshooting step
        // slides the vertices off).
        let (p, over) = match self.cons[v as usize] {
            Constraint::Free(t) => {
                let n = self.reference.normal(t);
                let dn = d.dot(n);
                let dt = d - n * dn;
                let dd = d.length_squared();
                let over = relax > 1.0 && dd <= (NEAR_STEP * near).powi(2) && dn * dn <= CURVED_PULL * dd;
                (x + if over { dt } else { dt / full }, over)
            }
            Constraint::Curve(s) => {
                let u = self.curves.direction(s);
                (x + u * (d.dot(u) / full), false)
            }
            Constraint::Pinned => (x, false),
        };
        (p, safe, near, over)
    }

    /// True if moving curve vertex `v` from `old` to `q` brings it closer to a neighbour
    /// that is already nearer than [`MIN_EDGE_REL_MU`] of `mu`. Springs push neighbours
    /// apart, but sliding along a short curve (a small hole's border, or a line ending at a
    /// corner) can still bring two vertices together: the spring between coincident points
    /// has no direction, so nothing would part them again.
    pub(crate) fn squeezes_an_edge(&self, v: u32, old: DVec3, q: DVec3) -> bool {
        self.squeezes_within(v, old, q, MIN_EDGE_REL_MU * self.mu)
    }

    /// True if moving `v` from `old` to `q` brings it closer to a neighbour (edge or
    /// diagonal) that is then nearer than `min`, or, for a vertex on a line, to a corner of
    /// the line (see [`Curves::squeezes_corner`](super::reference::Curves::squeezes_corner)).
    pub(crate) fn squeezes_within(&self, v: u32, old: DVec3, q: DVec3, min: f64) -> bool {
        if let Constraint::Curve(s) = self.cons[v as usize] {
            if self.curves.squeezes_corner(s, old, q, min) {
                return true;
            }
        }
        self.m.outgoing(v).any(|h| {
            // the two edge neighbours in this face, and the diagonal one (a curve vertex can
            // slide onto the corner across its face: beetle at 149 quads, a diagonal of 0)
            let u = self.m.pos[self.m.dest(h) as usize];
            let w = self.m.pos[self.m.origin(prev(h)) as usize];
            let d = self.m.pos[self.m.origin(step(h, 2)) as usize];
            [u, w, d].iter().any(|&p| p.distance(q) < min && p.distance(q) < p.distance(old))
        })
    }

    /// True if moving border vertex `v` from `old` to `q` brings a border neighbour that is a
    /// corner (pinned) nearer than both `min` and it was before.
    pub(crate) fn squeezes_a_corner_edge(&self, v: u32, old: DVec3, q: DVec3, min: f64) -> bool {
        let (p, n) = self.m.border_neighbors(v);
        [p, n].iter().any(|&c| {
            let at = self.m.pos[c as usize];
            let d = at.distance(q);
            self.cons[c as usize] == Constraint::Pinned && d < min && d < at.distance(old)
        })
    }

    /// One smoothing update of `v`; returns how far it moved.
    pub(crate) fn smooth_vertex(&mut self, v: u32) -> f64 {
        if self.cons[v as usize] == Constraint::Pinned {
            return 0.0;
        }
        let old = self.m.pos[v as usize];
        let (p, safe, near, over) = self.relaxed_tangent_and_safe(v);
        let saved = self.cons[v as usize];
        let mut q = self.place(v, p, saved);
        if self.refuses(v, old, q, saved, safe, near) {
            self.cons[v as usize] = saved;
            if !over {
                return 0.0;
            }
            // the over-relaxed step is refused: the plain one may still be taken
            q = self.place(v, old + (p - old) / self.opts.relaxation, saved);
            if self.refuses(v, old, q, saved, safe, near) {
                self.cons[v as usize] = saved;
                return 0.0;
            }
        }
        self.m.pos[v as usize] = q;
        self.update_lambda(v);
        if matches!(self.cons[v as usize], Constraint::Curve(_)) && self.curves.has_attractors() {
            self.heal_across(v);
        }
        old.distance(q)
    }

    /// Where `v` (constraint `saved`) goes for the relaxed point `p`: onto its constraint,
    /// then pulled toward a nearby feature line if it is free.
    fn place(&mut self, v: u32, p: DVec3, saved: Constraint) -> DVec3 {
        let q = self.constrain(v, p);
        if matches!(saved, Constraint::Free(_)) && self.curves.has_attractors() {
            self.attract(v, q)
        } else {
            q
        }
    }

    /// True if the move of `v` from `old` to `q` is not taken: it would turn a quad over or
    /// fold one, or squeeze an edge. `saved` is `v`'s constraint before the move, `safe` and
    /// `near` what [`Self::relaxed_and_safe`] found.
    fn refuses(&self, v: u32, old: DVec3, q: DVec3, saved: Constraint, safe: f64, near: f64) -> bool {
        // Over-relaxed smoothing overshoots: it also checks free vertices for folds (where the
        // flip test runs) and for squeezed edges, checks a vertex that has just snapped onto a
        // line as a curve vertex, and keeps curve vertices farther apart.
        let over = self.opts.relaxation > 1.0;
        let on_curve =
            matches!(saved, Constraint::Curve(_)) || (over && matches!(self.cons[v as usize], Constraint::Curve(_)));
        // (the flip test is exact; the safe radius only skips it where it cannot fire)
        if old.distance_squared(q) >= safe && (self.m.would_flip_one(v, q) || (over && self.m.would_fold(v, q))) {
            return true;
        }
        if on_curve {
            let min = if over { OVER_MIN_GAP_REL_MU } else { MIN_EDGE_REL_MU } * self.mu;
            return self.squeezes_within(v, old, q, min)
                || self.m.would_fold(v, q)
                || (self.m.is_border_vertex(v)
                    && self.squeezes_a_corner_edge(v, old, q, BORDER_MIN_GAP_REL_MU * self.mu));
        }
        // (no neighbour can come nearer than `near - |q - old|`)
        let gap = OVER_MIN_GAP_REL_MU * self.mu;
        over && near - old.distance(q) < gap && self.squeezes_within(v, old, q, gap)
    }

    /// Local smoothing (step b): up to `local_iterations` passes over the scheduled vertices;
    /// a vertex that moves more than the spread threshold schedules its neighbours for the
    /// next pass. Reports one move per vertex that moved, and marks them dirty.
    pub(crate) fn smooth_local(&mut self, seeds: &[u32], sink: &mut dyn OpSink) {
        let thr = self.opts.spread_threshold_rel_mu * self.mu;
        // (a topology change next to a feature vertex touches it)
        for &v in seeds {
            self.mark_near_feature(v);
        }
        self.stamp = self.stamp.wrapping_add(1);
        let [mut active, mut next] = std::mem::take(&mut self.smooth_bufs);
        active.clear();
        for &v in seeds {
            if self.m.vertex_alive(v) && self.sched[v as usize] != self.stamp {
                self.sched[v as usize] = self.stamp;
                active.push(v);
            }
        }
        for _ in 0..self.opts.local_iterations {
            if active.is_empty() {
                break;
            }
            self.stamp = self.stamp.wrapping_add(1);
            next.clear();
            for &v in &active {
                self.note_moved(v, self.m.pos[v as usize]);
                let moved = self.smooth_vertex(v);
                self.report.smoothing_updates += 1;
                if moved > thr {
                    // `v`, then its edge neighbours
                    let (m, sched, stamp) = (&self.m, &mut self.sched, self.stamp);
                    let mut schedule = |u: u32| {
                        if sched[u as usize] != stamp {
                            sched[u as usize] = stamp;
                            next.push(u);
                        }
                    };
                    schedule(v);
                    m.for_each_neighbor(v, schedule);
                }
            }
            std::mem::swap(&mut active, &mut next);
        }
        self.smooth_bufs = [active, next];
        self.flush_moves(sink);
    }

    /// Remembers where `v` was before the first move of the current smoothing pass.
    pub(crate) fn note_moved(&mut self, v: u32, from: DVec3) {
        if self.seen[v as usize] != self.move_epoch {
            self.seen[v as usize] = self.move_epoch;
            self.moved_from.push((v, from));
        }
    }

    /// Ends a smoothing pass: one move record per vertex that moved, and marks them dirty.
    pub(crate) fn flush_moves(&mut self, sink: &mut dyn OpSink) {
        self.move_epoch = self.move_epoch.wrapping_add(1);
        // (taken and put back, so that its memory serves the next pass)
        let mut moved = std::mem::take(&mut self.moved_from);
        for &(v, from) in &moved {
            let to = self.m.pos[v as usize];
            if to != from && self.m.vertex_alive(v) {
                sink.record(&Record::Move(Move { vertex: v, from, to }));
                self.report.moves += 1;
                self.mark_moved(v, from.distance(to));
            }
        }
        moved.clear();
        self.moved_from = moved;
    }

    /// Global smoothing (steps 1 and 3): passes over all live vertices in id order until the
    /// root-mean-square move of a pass is below the global tolerance (a few vertices that
    /// keep oscillating must not hold up the whole mesh), at most `global_iterations` passes.
    /// Reports one move per vertex that moved.
    pub(crate) fn smooth_global(&mut self, sink: &mut dyn OpSink, mut progress: Option<&mut dyn FnMut(u64, u64)>) {
        let tol = self.opts.global_tolerance_rel_mu * self.mu;
        let total = self.opts.global_iterations as u64;
        for it in 0..self.opts.global_iterations {
            let (mut sum_sq, mut n) = (0.0f64, 0usize);
            for v in 0..self.m.vertex_slots() as u32 {
                if self.m.vertex_alive(v) {
                    self.note_moved(v, self.m.pos[v as usize]);
                    let d = self.smooth_vertex(v);
                    sum_sq += d * d;
                    n += 1;
                }
            }
            let rms_move = (sum_sq / n.max(1) as f64).sqrt();
            if let Some(p) = progress.as_deref_mut() {
                p(it as u64 + 1, total);
            }
            self.report.smoothing_updates += n as u64;
            if rms_move <= tol {
                break;
            }
        }
        self.flush_moves(sink);
    }
}

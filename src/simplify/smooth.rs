//! Tangent-space smoothing (paper Secs. 3.4 and 5): a mass-spring relaxation toward rest
//! lengths `mu` (edges) and `sqrt(2) mu` (diagonals), each vertex projected back onto its
//! constraint — the reference surface, a border curve, or a fixed corner — after every move.
//!
//! The update of one vertex is an explicit step of the spring system, Gauss-Seidel style (in
//! a fixed order, so the result is deterministic): `x += r * mean over springs of
//! (|d| - rest) * d / |d|`, with `d` the vector to the other end and `r` the relaxation
//! step. One spring per incident edge and one per diagonal of each incident quad, equally
//! weighted, as in objective (1).

use super::driver::Simplifier;
use super::work::{next, prev};
use crate::mesh::INVALID;
use crate::oplog::{Move, OpSink, Record};
use glam::DVec3;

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

/// `(|d| - rest) d / |d|` for `d = to - from`; zero for coincident points.
#[inline]
fn spring(from: DVec3, to: DVec3, rest: f64) -> DVec3 {
    let d = to - from;
    let l = d.length();
    if l > 0.0 {
        d * ((l - rest) / l)
    } else {
        DVec3::ZERO
    }
}

impl Simplifier {
    /// Rest length of an edge between `a` and `b` (`mu`; the density map of Sec. 4.1 scales it).
    #[inline]
    pub(crate) fn rest_length(&self, _a: DVec3, _b: DVec3) -> f64 {
        self.mu
    }

    /// Where the springs pull `v` to, before projection.
    pub(crate) fn relaxed(&self, v: u32) -> DVec3 {
        let m = &self.m;
        let (hv, twin, pos) = (&m.hv, &m.twin, &m.pos);
        let x = pos[v as usize];
        let rest_e = self.rest_length(x, x);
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
            f += spring(x, u, rest_e) + spring(x, w, rest_d);
            n += 2;
            let t = twin[prev(h) as usize];
            if t == INVALID {
                // border: the last edge, arriving from the previous corner
                f += spring(x, pos[hv[prev(h) as usize] as usize], rest_e);
                n += 1;
                break;
            }
            if t == first {
                break;
            }
            h = t;
        }
        if n == 0 {
            return x;
        }
        x + f * (self.opts.relaxation / n as f64)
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
        let x = self.m.pos[v as usize];
        let d = self.relaxed(v) - x;
        match self.cons[v as usize] {
            Constraint::Free(t) => {
                let n = self.reference.normal[t as usize];
                x + (d - n * d.dot(n))
            }
            Constraint::Curve(s) => {
                let u = self.curves.direction(s);
                x + u * d.dot(u)
            }
            Constraint::Pinned => x,
        }
    }

    /// One smoothing update of `v`; returns how far it moved.
    pub(crate) fn smooth_vertex(&mut self, v: u32) -> f64 {
        if self.cons[v as usize] == Constraint::Pinned {
            return 0.0;
        }
        let old = self.m.pos[v as usize];
        let p = self.relaxed_tangent(v);
        let q = self.constrain(v, p);
        self.m.pos[v as usize] = q;
        old.distance(q)
    }

    /// Local smoothing (step b): up to `local_iterations` passes over the scheduled vertices;
    /// a vertex that moves more than the spread threshold schedules its neighbours for the
    /// next pass. Reports one move per vertex that moved, and marks them dirty.
    pub(crate) fn smooth_local(&mut self, seeds: &[u32], sink: &mut dyn OpSink) {
        let thr = self.opts.spread_threshold_rel_mu * self.mu;
        self.stamp = self.stamp.wrapping_add(1);
        let mut active: Vec<u32> = Vec::with_capacity(seeds.len() * 2);
        let mut started: Vec<(u32, DVec3)> = Vec::with_capacity(seeds.len() * 4);
        for &v in seeds {
            if self.m.vertex_alive(v) && self.sched[v as usize] != self.stamp {
                self.sched[v as usize] = self.stamp;
                active.push(v);
            }
        }
        let mut next = Vec::new();
        let mut nb = Vec::new();
        for _ in 0..self.opts.local_iterations {
            if active.is_empty() {
                break;
            }
            self.stamp = self.stamp.wrapping_add(1);
            next.clear();
            for &v in &active {
                if self.seen[v as usize] != self.move_epoch {
                    self.seen[v as usize] = self.move_epoch;
                    started.push((v, self.m.pos[v as usize]));
                }
                let moved = self.smooth_vertex(v);
                self.report.smoothing_updates += 1;
                if moved > thr {
                    if self.sched[v as usize] != self.stamp {
                        self.sched[v as usize] = self.stamp;
                        next.push(v);
                    }
                    nb.clear();
                    self.m.neighbors_into(v, &mut nb);
                    for &u in &nb {
                        if self.sched[u as usize] != self.stamp {
                            self.sched[u as usize] = self.stamp;
                            next.push(u);
                        }
                    }
                }
            }
            std::mem::swap(&mut active, &mut next);
        }
        self.move_epoch = self.move_epoch.wrapping_add(1);
        for (v, from) in started {
            let to = self.m.pos[v as usize];
            if to != from {
                sink.record(&Record::Move(Move { vertex: v, from, to }));
                self.report.moves += 1;
                self.mark_moved(v, from.distance(to));
            }
        }
    }

    /// Global smoothing (steps 1 and 3): passes over all live vertices in id order until the
    /// root-mean-square move of a pass is below the global tolerance (a few vertices that
    /// keep oscillating must not hold up the whole mesh), at most `global_iterations` passes.
    /// Reports one move per vertex that moved.
    pub(crate) fn smooth_global(&mut self, sink: &mut dyn OpSink, mut progress: Option<&mut dyn FnMut(u64, u64)>) {
        let start: Vec<DVec3> = self.m.pos.clone();
        let tol = self.opts.global_tolerance_rel_mu * self.mu;
        let total = self.opts.global_iterations as u64;
        for it in 0..self.opts.global_iterations {
            let (mut sum_sq, mut n) = (0.0f64, 0usize);
            for v in 0..self.m.vertex_slots() as u32 {
                if self.m.vertex_alive(v) {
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
        for v in 0..self.m.vertex_slots() as u32 {
            let (from, to) = (start[v as usize], self.m.pos[v as usize]);
            if self.m.vertex_alive(v) && from != to {
                sink.record(&Record::Move(Move { vertex: v, from, to }));
                self.report.moves += 1;
                self.mark_moved(v, from.distance(to));
            }
        }
    }
}

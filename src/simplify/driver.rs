//! The simplification loop (paper Sec. 3.1, steps 1-3).

use super::ops::diagonal_collapse::{check_collapse_diagonal, collapse_diagonal};
use super::ops::doublet::{check_remove_doublet, is_doublet, remove_doublet};
use super::ops::edge_collapse::{begin_collapse_edge, check_collapse_edge};
use super::ops::edge_rotate::{check_rotate_edge, check_rotate_edge_leaving, rotate_edge};
use super::ops::singlet::{check_remove_singlet, remove_singlet};
use super::ops::vertex_rotate::{check_rotate_vertex, rotate_vertex};
use super::ops::Reject;
use super::queue::{
    diagonal_length, edge_length, edge_rotation_profit, edge_rotation_profits, quantize, vertex_rotation_profit,
    CollapseElem, CollapseSlot, Ids, MaxQueue, MinQueue, RotateElem, RotateSlot, UNQUEUED,
};
use super::reference::{Curves, ReferenceSurface};
use super::smooth::Constraint;
use super::work::{face_of, step, WorkMesh};
use super::{Options, Phase, Progress, Report, Target};
use crate::mesh::{QuadMesh, INVALID};
use crate::oplog::{OpSink, Record, Spin};
use crate::surface::triangle::closest_on_segment;
use glam::DVec3;

/// Vertex mark: its position changed.
const MOVED: u8 = 1;
/// Vertex mark: the faces around it changed.
const TOPO: u8 = 2;
/// Vertex mark: it moved by more than [`ROTATION_MOVE_REL_MU`] (its rotations are
/// re-evaluated; small moves only re-key collapses, which dominate otherwise: a rotation
/// becomes profitable through topology changes and large moves, not through the small
/// adjustments most smoothing updates make).
const BIG_MOVE: u8 = 4;
/// See [`BIG_MOVE`].
const ROTATION_MOVE_REL_MU: f64 = 0.1;
/// Relative priority change below which a queued entry is left as it is (the queue order is
/// exact up to this factor; it saves most re-pushes while smoothing moves vertices a little).
const SLACK: f32 = 0.02;
/// Position-optimization iterations for the vertex a collapse creates ("placed to minimize
/// objective (1) in its star", Sec. 3.2.2).
const PLACE_ITERATIONS: usize = 4;

/// A quad mesh being simplified. See the [module docs](super).
pub struct Simplifier {
    pub(crate) m: WorkMesh,
    pub(crate) reference: ReferenceSurface,
    pub(crate) curves: Curves,
    pub(crate) cons: Vec<Constraint>,
    pub(crate) opts: Options,
    pub(crate) mu: f64,
    pub(crate) area: f64,
    pub(crate) quads_in: usize,
    pub(crate) ids: Ids,
    pub(crate) cq: MinQueue,
    /// Per collapse, at [`Ids::collapse_slot`]: its queue state.
    pub(crate) cs: Vec<CollapseSlot>,
    pub(crate) rq: MaxQueue,
    /// Per rotation id: its queue state.
    pub(crate) rs: Vec<RotateSlot>,
    pub(crate) mark: Vec<u8>,
    pub(crate) dirty: Vec<u32>,
    /// The current [`Self::refresh_queues`] call (the slots' `seen`).
    pub(crate) refresh_epoch: u32,
    pub(crate) sched: Vec<u32>,
    pub(crate) seen: Vec<u32>,
    pub(crate) stamp: u32,
    pub(crate) move_epoch: u32,
    pub(crate) touched: Vec<u32>,
    pub(crate) fan_buf: Vec<u32>,
    /// Per vertex: `(refresh epoch, valence offset)`, valences read by one
    /// [`Self::refresh_queues`] call (see [`valence_offset`]).
    pub(crate) valence_cache: Vec<(u32, Option<i64>)>,
    pub(crate) report: Report,
    pub(crate) started: bool,
    pub(crate) since_area: usize,
    pub(crate) debug_checks: bool,
    /// Distance within which a vertex is at a corner or on a line (a tiny fraction of the
    /// bounding box diagonal).
    pub(crate) pin_tol: f64,
    /// `lambda` (density, Sec. 4.1) at each working vertex; all 1 without a density map.
    pub(crate) lam: Vec<f64>,
    /// `lambda` at each reference vertex, when a density map is given.
    pub(crate) ref_lambda: Option<Vec<f64>>,
    /// Vertices moved in the current smoothing pass, with their start positions.
    pub(crate) moved_from: Vec<(u32, DVec3)>,
    /// [`Self::smooth_local`]'s work lists (this pass's vertices and the next pass's), kept
    /// between calls so that their memory is reused.
    pub(crate) smooth_bufs: [Vec<u32>; 2],
    /// The working mesh is a renumbered copy of the input (for locality, see
    /// `setup::spatially_ordered`): for each working vertex and face, its id in the input.
    /// Records, [`Self::mesh`] and [`Self::vertex_ids`] speak the input's ids.
    pub(crate) vorig: Vec<u32>,
    pub(crate) forig: Vec<u32>,
    /// Vertices that share (or shared) a face with a feature vertex (on a line, or a corner):
    /// where a collapse places one of them, the placement is also checked for folds (a thin
    /// quad along a line can fold over it and keep its vector area). Never cleared.
    pub(crate) near_feature: Vec<bool>,
}

/// True if the diagonal collapse `p` would leave a pinned interior vertex (a feature corner)
/// with two faces: the quad's two other corners each lose it. Such a doublet cannot be
/// removed (that would move the corner), and its two quads share three corners, so on a
/// feature corner they fold over each other (fandisk at 682 quads: a quad across a crease,
/// turned over against the surface). Doublets at corners that the input has (a pillow's,
/// Fig. 4) are kept; this only stops new ones.
fn leaves_pinned_doublet(m: &WorkMesh, cons: &[Constraint], p: &super::ops::diagonal_collapse::DiagonalPlan) -> bool {
    m.quad(p.face).iter().any(|&v| v != p.keep && v != p.gone && pinned_with(m, cons, v, 3))
}

/// `valence - regular` of `v` (regular: 4 inside, 3 on a border) for an edge rotation's
/// profit, or `None` where the valence is not counted: at a pinned corner (its valence is the
/// shape's) and, with `keep_doublets`, at a doublet (an interior vertex of valence 2: it is
/// there on purpose).
fn valence_offset(m: &WorkMesh, cons: &[Constraint], keep_doublets: bool, v: u32) -> Option<i64> {
    let val = m.valence(v) as i64;
    let border = m.is_border_vertex(v);
    if cons[v as usize] == Constraint::Pinned || (keep_doublets && val == 2 && !border) {
        return None;
    }
    Some(val - if border { 3 } else { 4 })
}

/// How far (in `mu`) a line may be from the edges that follow it after a line vertex is
/// removed (see [`Simplifier::try_line_vertex`]): the tolerance at which `quadlod stats
/// --crease-angle` counts a crease as followed.
const LINE_DEVIATION_REL_MU: f64 = 0.02;

/// True if `v` is a pinned interior vertex (a feature corner) with `faces` faces.
fn pinned_with(m: &WorkMesh, cons: &[Constraint], v: u32, faces: usize) -> bool {
    cons[v as usize] == Constraint::Pinned && !m.is_border_vertex(v) && m.valence(v) == faces
}

/// Forwards records to `sink` with the input's vertex and face ids.
struct ToInput<'a> {
    sink: &'a mut dyn OpSink,
    vorig: &'a [u32],
    forig: &'a [u32],
}

impl OpSink for ToInput<'_> {
    fn record(&mut self, r: &Record) {
        let (v, f) = (|x: u32| self.vorig[x as usize], |x: u32| self.forig[x as usize]);
        let r = match r {
            Record::Move(m) => Record::Move(crate::oplog::Move { vertex: v(m.vertex), ..*m }),
            Record::Collapse(c) => Record::Collapse(crate::oplog::Collapse {
                face: f(c.face),
                corners: c.corners.map(v),
                keep: v(c.keep),
                gone: v(c.gone),
                dangling: c.dangling.map(v),
                renamed: c.renamed.iter().map(|&x| f(x)).collect(),
                ..c.clone()
            }),
            Record::Rewrite(w) => Record::Rewrite(crate::oplog::Rewrite {
                kind: w.kind,
                faces: w
                    .faces
                    .iter()
                    .map(|c| crate::oplog::FaceChange {
                        face: f(c.face),
                        before: c.before.map(v),
                        after: c.after.map(v),
                    })
                    .collect(),
            }),
        };
        self.sink.record(&r);
    }
}

impl Simplifier {
    /// Live quads now.
    #[must_use]
    pub fn quad_count(&self) -> usize {
        self.m.quad_count()
    }

    /// The current mesh, compacted (vertex and face order follow the input ids).
    ///
    /// # Panics
    /// Never on a correct simplifier; the working mesh is checked by construction.
    #[must_use]
    pub fn mesh(&self) -> QuadMesh {
        let by_input = |orig: &[u32]| {
            let mut order: Vec<u32> = (0..orig.len() as u32).collect();
            order.sort_unstable_by_key(|&x| orig[x as usize]);
            order
        };
        self.m
            .to_quad_mesh_in(&by_input(&self.vorig), &by_input(&self.forig))
            .expect("working mesh keeps its invariants")
    }

    /// For each vertex of [`Self::mesh`], its id in the input mesh.
    #[must_use]
    pub fn vertex_ids(&self) -> Vec<u32> {
        let mut ids: Vec<u32> = (0..self.m.vertex_slots() as u32)
            .filter(|&v| self.m.vertex_alive(v))
            .map(|v| self.vorig[v as usize])
            .collect();
        ids.sort_unstable();
        ids
    }

    /// Re-checks every mesh invariant after every operation (O(n) each; for tests).
    ///
    /// # Panics
    /// Later calls to [`Self::run`] panic at the first operation that breaks an invariant.
    #[doc(hidden)]
    pub fn check_every_step(&mut self, on: bool) {
        self.debug_checks = on;
    }

    /// Panics if a debug check is on and the working mesh breaks an invariant.
    #[track_caller]
    fn checkpoint(&self, allow_doublets: bool, what: &str) {
        if self.debug_checks {
            // doublets at pinned corners are kept on purpose (their removal would move the corner)
            let ok = |v: u32| allow_doublets || self.cons[v as usize] == Constraint::Pinned;
            if let Err(e) = self.m.check_with(ok) {
                panic!("after {what}: {e}");
            }
            // (and geometrically: no two corners of a quad, edge or diagonal, at one point)
            for f in (0..self.m.face_slots() as u32).filter(|&f| self.m.face_alive(f)) {
                let c = self.m.quad(f);
                for (i, j) in [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3)] {
                    if self.m.pos[c[i] as usize] == self.m.pos[c[j] as usize] {
                        panic!("after {what}: corners {} and {} of face {f} are at one point", c[i], c[j]);
                    }
                }
            }
        }
    }

    /// What the run did so far.
    #[must_use]
    pub fn report(&self) -> &Report {
        &self.report
    }

    /// Runs steps 1-3 until `target` is met or no legal collapse remains; every change goes
    /// to `sink`. A second call continues from where the first stopped (without repeating
    /// step 1). `progress` is called now and then.
    pub fn run(&mut self, target: Target, sink: &mut dyn OpSink, progress: Option<&mut dyn FnMut(Progress)>) -> Report {
        let (vorig, forig) = (std::mem::take(&mut self.vorig), std::mem::take(&mut self.forig));
        let report = self.run_working(target, &mut ToInput { sink, vorig: &vorig, forig: &forig }, progress);
        (self.vorig, self.forig) = (vorig, forig);
        report
    }

    /// [`Self::run`] in the working mesh's ids.
    fn run_working(
        &mut self,
        target: Target,
        sink: &mut dyn OpSink,
        mut progress: Option<&mut dyn FnMut(Progress)>,
    ) -> Report {
        let goal = match target {
            Target::Quads(n) => n,
            Target::Ratio(r) => (self.quads_in as f64 * r.clamp(0.0, 1.0)).round() as usize,
            Target::Coarsest => 0,
        };
        if !self.started {
            self.started = true;
            let mut cb = |d, t| {
                if let Some(p) = progress.as_deref_mut() {
                    p(Progress { phase: Phase::InitialSmoothing, done: d, total: t });
                }
            };
            if !self.opts.keep_doublets {
                // doublets of the input go first (those that appear later go as they appear)
                for v in 0..self.m.vertex_slots() as u32 {
                    if is_doublet(&self.m, v) {
                        self.remove_doublets_near(v, sink);
                    }
                }
                self.touched.clear();
                self.checkpoint(false, "removing the input's doublets");
            }
            self.smooth_global(sink, Some(&mut cb));
            for v in std::mem::take(&mut self.dirty) {
                self.mark[v as usize] = 0;
            }
            self.fill_queues();
        }
        let start = self.m.quad_count();
        let total = start.saturating_sub(goal) as u64;
        let every = (total / 200).max(1);
        let mut last = 0;
        while self.m.quad_count() > goal {
            let mut did = false;
            for _ in 0..self.opts.collapses_per_smoothing.max(1) {
                if self.opts.rotations {
                    self.rotate_profitable(sink);
                }
                if !self.collapse_shortest(sink) {
                    // nothing left to collapse: feature lines the mesh has outgrown may be
                    // what blocks it
                    self.update_area();
                    if self.retire_features() {
                        did = true; // smooth, refresh the queues and go on
                        break;
                    }
                    self.report.exhausted = true;
                    break;
                }
                self.checkpoint(self.opts.keep_doublets, "a collapse and its cleaning");
                did = true;
                if self.m.quad_count() <= goal {
                    break;
                }
            }
            if !did {
                break;
            }
            if self.update_mu() {
                // mu was just refreshed: lines it has outgrown retire
                self.retire_features();
            }
            let seeds = std::mem::take(&mut self.touched);
            self.smooth_local(&seeds, sink);
            self.touched = seeds;
            self.touched.clear();
            self.refresh_queues();
            let done = (start - self.m.quad_count()) as u64;
            if done - last >= every {
                last = done;
                if let Some(p) = progress.as_deref_mut() {
                    p(Progress { phase: Phase::Simplifying, done, total });
                }
            }
        }
        if self.opts.final_smoothing {
            self.update_area();
            let mut cb = |d, t| {
                if let Some(p) = progress.as_deref_mut() {
                    p(Progress { phase: Phase::FinalSmoothing, done: d, total: t });
                }
            };
            self.smooth_global(sink, Some(&mut cb));
            self.refresh_queues();
        }
        self.report.quads_out = self.m.quad_count();
        self.report.clone()
    }

    fn update_area(&mut self) {
        let mut a = 0.0;
        for f in 0..self.m.face_slots() as u32 {
            if self.m.face_alive(f) {
                let [p0, p1, p2, p3] = self.m.quad(f).map(|v| self.m.pos[v as usize]);
                let t = (p1 - p0).cross(p2 - p0).length() + (p2 - p0).cross(p3 - p0).length();
                let u = (p1 - p0).cross(p3 - p0).length() + (p2 - p1).cross(p3 - p1).length();
                a += 0.25 * (t + u);
            }
        }
        self.area = a;
        // (counts as the first step since the refresh)
        self.since_area = 1;
        self.mu = self.mu_of_area();
    }

    /// `sqrt(area / quads)` with the last refreshed area.
    fn mu_of_area(&self) -> f64 {
        (self.area / self.m.quad_count().max(1) as f64).sqrt()
    }

    /// `mu = sqrt(Area(M_i) / |M_i|)` (Eq. 2), with the area refreshed every 5% of quads
    /// (it changes slowly; an O(n) refresh per collapse would make the run quadratic).
    /// Returns whether the area was refreshed.
    fn update_mu(&mut self) -> bool {
        self.since_area += 1;
        if self.since_area > (self.m.quad_count() / 20).max(64) {
            self.update_area();
            return true;
        }
        self.mu = self.mu_of_area();
        false
    }

    fn fill_queues(&mut self) {
        for f in 0..self.m.face_slots() as u32 {
            if !self.m.face_alive(f) {
                continue;
            }
            for k in 0..2 {
                self.push_collapse(CollapseElem::Diagonal(f, k), true);
            }
            for h in 4 * f..4 * f + 4 {
                let t = self.m.twin(h);
                if t == INVALID {
                    self.push_collapse(CollapseElem::Edge(h), true);
                } else if h < t {
                    self.push_collapse(CollapseElem::Edge(h), true);
                    for s in [Spin::Ccw, Spin::Cw] {
                        self.push_rotate(RotateElem::Edge(h, s), true);
                    }
                }
            }
        }
        for v in 0..self.m.vertex_slots() as u32 {
            self.push_rotate(RotateElem::Vertex(v), true);
        }
    }

    /// Marks `v` as moved by `dist`.
    pub(crate) fn mark_moved(&mut self, v: u32, dist: f64) {
        let big = if dist > ROTATION_MOVE_REL_MU * self.mu { BIG_MOVE } else { 0 };
        self.mark_vertex(v, MOVED | big);
    }

    /// Marks `v` as topologically changed: the collapses and rotations around it are
    /// evaluated again.
    pub(crate) fn mark_topology(&mut self, v: u32) {
        self.mark_vertex(v, TOPO);
    }

    fn mark_vertex(&mut self, v: u32, kind: u8) {
        let m = &mut self.mark[v as usize];
        if *m == 0 {
            self.dirty.push(v);
        }
        *m |= kind;
    }

    /// Marks every vertex of the faces around `v` (and `v`) as topologically changed, and
    /// schedules them for local smoothing.
    fn touch_star(&mut self, v: u32) {
        if !self.m.vertex_alive(v) {
            return;
        }
        let mut fan = std::mem::take(&mut self.fan_buf);
        fan.clear();
        fan.extend(self.m.outgoing(v));
        self.mark_vertex(v, TOPO);
        self.touched.push(v);
        for &h in &fan {
            for i in 1..4 {
                let u = self.m.origin(step(h, i));
                self.mark_vertex(u, TOPO);
                self.touched.push(u);
            }
        }
        self.fan_buf = fan;
    }

    #[inline]
    fn collapse_key(&self, e: CollapseElem) -> Option<f64> {
        // `len / lambda_mid(a, b)`; without a density map `lambda_mid` is 1, and dividing by 1
        // is exact, so the division is skipped
        let per_lambda = |len: f64, a: u32, b: u32| {
            if self.ref_lambda.is_none() {
                len
            } else {
                len / self.lambda_mid(a, b)
            }
        };
        match e {
            CollapseElem::Diagonal(f, k) => self.m.face_alive(f).then(|| {
                let q = self.m.quad(f);
                per_lambda(diagonal_length(&self.m, f, k), q[k as usize], q[k as usize + 2])
            }),
            CollapseElem::Edge(h) => {
                if !self.m.face_alive(face_of(h)) {
                    None
                } else if self.m.twin(h) == INVALID {
                    // a border edge is removed through one endpoint, taking both of its
                    // border edges: rank it by the shorter mean of the two
                    let (a, b) = (self.m.origin(h), self.m.dest(h));
                    Some(self.border_reach(a).min(self.border_reach(b)))
                } else {
                    let (a, b) = (self.m.origin(h), self.m.dest(h));
                    Some(per_lambda(edge_length(&self.m, h), a, b))
                }
            }
        }
    }

    /// Mean length of the two border edges at border vertex `x` (relative to `lambda`).
    fn border_reach(&self, x: u32) -> f64 {
        let (p, n) = self.m.border_neighbors(x);
        let at = |v: u32| self.m.pos[v as usize];
        0.5 * (at(p).distance(at(x)) + at(x).distance(at(n))) / self.lambda_mid(x, x)
    }

    /// `lambda` at the middle of the element from `a` to `b` (Sec. 4.1: selection divides
    /// lengths by it), approximated by the mean of its ends. Without a density map it is 1
    /// everywhere, and not read (two cache misses per candidate otherwise).
    #[inline]
    fn lambda_mid(&self, a: u32, b: u32) -> f64 {
        if self.ref_lambda.is_none() {
            return 1.0;
        }
        0.5 * (self.lam[a as usize] + self.lam[b as usize])
    }

    /// Queues a collapse candidate. An element has at most one current entry (its key is
    /// its slot's `key`); it is pushed again when its priority improves by more than [`SLACK`], or,
    /// if it has no current entry (it was tried and refused), when `force` says its
    /// neighbourhood changed. Entries whose key is not the current one are stale and skipped.
    fn push_collapse(&mut self, e: CollapseElem, force: bool) {
        let Some(k) = self.collapse_key(e) else { return };
        let k = quantize(k);
        let id = self.ids.collapse(e);
        let slot = &mut self.cs[self.ids.collapse_slot_of(e)];
        let push = if slot.queued() { k < slot.key * (1.0 - SLACK) } else { force };
        if push {
            self.cq.push(k, id);
            slot.key = k;
        }
    }

    fn rotate_profit(&self, e: RotateElem) -> f64 {
        match e {
            RotateElem::Edge(h, s) => {
                if self.m.face_alive(face_of(h)) {
                    edge_rotation_profit(&self.m, h, s, self.valence_unit(), &mut |v| self.valence_offset(v))
                } else {
                    0.0
                }
            }
            RotateElem::Vertex(v) => vertex_rotation_profit(&self.m, v),
        }
    }

    /// What one step of valence toward regular is worth in an edge rotation's profit (see
    /// [`edge_rotation_profit`]): [`Options::valence_weight`](super::Options::valence_weight)
    /// edge lengths `mu`.
    #[inline]
    fn valence_unit(&self) -> f64 {
        if self.curves.has_attractors() {
            // with feature lines enforced, rotations for valence made the lines' vertices
            // fold quads over sharp creases (fandisk: flipped faces at 5 of 11 levels
            // between 600 and 2,000 quads, none without); the paper's rule stays there
            return 0.0;
        }
        self.opts.valence_weight * self.mu
    }

    /// `valence - regular` of `v` for an edge rotation's profit (see [`valence_offset`]).
    #[inline]
    fn valence_offset(&self, v: u32) -> Option<i64> {
        valence_offset(&self.m, &self.cons, self.opts.keep_doublets, v)
    }

    /// Queues a profitable rotation (same scheme as [`Self::push_collapse`]).
    fn push_rotate(&mut self, e: RotateElem, force: bool) {
        if !self.opts.rotations {
            return;
        }
        self.push_rotate_with(e, self.rotate_profit(e), force);
    }

    /// [`Self::push_rotate`] with the profit of `e` already known.
    fn push_rotate_with(&mut self, e: RotateElem, profit: f64, force: bool) {
        let p = quantize(profit);
        if p <= 0.0 {
            return;
        }
        let id = self.ids.rotate(e);
        let slot = &mut self.rs[id as usize];
        if force {
            slot.refused = false;
        }
        let push = if slot.queued() { p > slot.key * (1.0 + SLACK) } else { !slot.refused };
        if push {
            self.rq.push(p, id);
            slot.key = p;
        }
    }

    /// Re-prioritizes the candidates around every vertex marked since the last call.
    ///
    /// An element next to several marked vertices (an edge whose two ends both moved, a
    /// diagonal of two moved corners) is evaluated once per call: its key depends only on
    /// the current mesh, so a second evaluation could not change the queues. The vertices
    /// are visited strongest mark first (topology, then a big move, then a move), so the
    /// first visit of an element is made with the strongest `force` and `rotations` of all
    /// its visits, and skipping the later ones gives the same queues as making them.
    fn refresh_queues(&mut self) {
        let mut dirty = std::mem::take(&mut self.dirty);
        self.refresh_epoch = self.refresh_epoch.wrapping_add(1);
        if self.refresh_epoch == 0 {
            // (after 2^32 calls: stamps of the first epoch could read as current)
            self.cs.iter_mut().for_each(|s| s.seen = 0);
            self.rs.iter_mut().for_each(|s| s.seen = 0);
            self.valence_cache.iter_mut().for_each(|s| s.0 = 0);
            self.refresh_epoch = 1;
        }
        let class = |kind: u8| {
            if kind & TOPO != 0 {
                0
            } else if kind & BIG_MOVE != 0 {
                1
            } else {
                2
            }
        };
        // (refreshing marks nothing, so the marks are read in every pass and cleared after)
        for pass in 0..3 {
            for &v in &dirty {
                let kind = self.mark[v as usize];
                if class(kind) != pass || !self.m.vertex_alive(v) {
                    continue;
                }
                self.refresh_around(v, kind & TOPO != 0, kind & (TOPO | BIG_MOVE) != 0);
            }
        }
        for &v in &dirty {
            self.mark[v as usize] = 0;
        }
        dirty.clear();
        self.dirty = dirty;
    }

    /// The candidates of [`Self::refresh_queues`] around `v`, each once per call.
    fn refresh_around(&mut self, v: u32, force: bool, rotations: bool) {
        let epoch = self.refresh_epoch;
        let mut fan = std::mem::take(&mut self.fan_buf);
        fan.clear();
        fan.extend(self.m.outgoing(v));
        for &h in &fan {
            let f = face_of(h);
            self.refresh_collapse(CollapseElem::Diagonal(f, (h & 3) % 2), force, epoch);
            let t = self.m.twin(h);
            if t != INVALID {
                let c = h.min(t);
                self.refresh_collapse(CollapseElem::Edge(c), force, epoch);
                if rotations {
                    self.refresh_rotate_edge(c, force, epoch);
                }
            } else {
                self.refresh_collapse(CollapseElem::Edge(h), force, epoch);
            }
            // the border edge arriving at v (the last fan face's previous half-edge)
            let p = super::work::prev(h);
            if self.m.twin(p) == INVALID {
                self.refresh_collapse(CollapseElem::Edge(p), force, epoch);
            }
        }
        self.fan_buf = fan;
        if rotations {
            self.push_rotate(RotateElem::Vertex(v), force);
        }
    }

    #[inline]
    fn refresh_collapse(&mut self, e: CollapseElem, force: bool, epoch: u32) {
        let slot = &mut self.cs[self.ids.collapse_slot_of(e)];
        if slot.seen != epoch {
            slot.seen = epoch;
            self.push_collapse(e, force);
        }
    }

    /// The two rotations of the edge of `h` (both spins) for [`Self::refresh_queues`], each
    /// once per call, as [`Self::push_rotate`] would queue them one after the other (the
    /// hexagon is read once for both).
    #[inline]
    fn refresh_rotate_edge(&mut self, h: u32, force: bool, epoch: u32) {
        let spins = [Spin::Ccw, Spin::Cw];
        let mut fresh = [false; 2];
        for (k, s) in spins.into_iter().enumerate() {
            let slot = &mut self.rs[self.ids.rotate(RotateElem::Edge(h, s)) as usize];
            fresh[k] = slot.seen != epoch;
            slot.seen = epoch;
        }
        if fresh == [false; 2] || !self.opts.rotations {
            return;
        }
        // (what `rotate_profit` gives for each spin)
        let profits = if self.m.face_alive(face_of(h)) {
            // (valences cached for this refresh: no topology changes during it)
            let unit = self.valence_unit();
            let (m, cons, keep, cache) = (&self.m, &self.cons, self.opts.keep_doublets, &mut self.valence_cache);
            edge_rotation_profits(m, h, unit, &mut |v| {
                let slot = &mut cache[v as usize];
                if slot.0 != epoch {
                    *slot = (epoch, valence_offset(m, cons, keep, v));
                }
                slot.1
            })
        } else {
            [0.0; 2]
        };
        for (k, s) in spins.into_iter().enumerate() {
            if fresh[k] {
                self.push_rotate_with(RotateElem::Edge(h, s), profits[k], force);
            }
        }
    }

    /// Step 2a.i: profitable rotations, most profitable first, until none is left (or the
    /// per-collapse budget is spent).
    fn rotate_profitable(&mut self, sink: &mut dyn OpSink) {
        let mut done = 0;
        while done < self.opts.max_rotations_per_collapse {
            let Some((k, id)) = self.rq.pop() else { return };
            self.report.queue_pops += 1;
            let slot = &mut self.rs[id as usize];
            if k != slot.key {
                continue; // stale (or no longer queued)
            }
            slot.key = UNQUEUED;
            let e = self.ids.rotate_elem(id);
            let cur = quantize(self.rotate_profit(e));
            if cur <= 0.0 {
                continue;
            }
            if cur < k * (1.0 - SLACK) {
                self.rq.push(cur, id);
                self.rs[id as usize].key = cur;
                continue;
            }
            let tears = match e {
                RotateElem::Edge(h, _) => self.is_feature_edge(self.m.origin(h), self.m.dest(h)),
                RotateElem::Vertex(v) => self.has_feature_edge(v, INVALID),
            };
            if tears {
                self.rs[id as usize].refused = true;
                continue;
            }
            let rec = match e {
                RotateElem::Edge(h, _)
                    if [self.m.origin(h), self.m.dest(h)].iter().any(|&v| self.pinned_at_three(v)) =>
                {
                    // (the rotation takes a face from each end of the edge)
                    Err(Reject::Constraint)
                }
                RotateElem::Edge(h, s) => check_rotate_edge(&self.m, h, s).map(|p| {
                    self.report.edge_rotations += 1;
                    rotate_edge(&mut self.m, &p)
                }),
                RotateElem::Vertex(v) => check_rotate_vertex(&self.m, v, false).map(|p| {
                    self.report.vertex_rotations += 1;
                    rotate_vertex(&mut self.m, &p)
                }),
            };
            let Ok(rec) = rec else {
                self.rs[id as usize].refused = true;
                continue;
            };
            for fc in &rec.faces {
                for v in fc.after {
                    self.mark_vertex(v, TOPO);
                    self.touched.push(v);
                }
            }
            sink.record(&Record::Rewrite(rec));
            self.checkpoint(self.opts.keep_doublets, "a rotation");
            self.refresh_queues();
            done += 1;
        }
    }

    /// Step 2a.ii: collapses the shortest element that can be collapsed. Returns false if
    /// none is left.
    fn collapse_shortest(&mut self, sink: &mut dyn OpSink) -> bool {
        if self.cq.len() > 6 * self.m.quad_count() + 4096 {
            // Drops the stale entries and those of dead faces (faces never come back to life,
            // so these would only be popped and skipped). A mesh has 4 to 5 live candidates
            // per quad, so this runs every few thousand collapses and keeps the heap small
            // (bunny to 3K: 18 times, each O(n); a heap of up to 16 entries per quad was 3 to 10 %
            // slower).
            let (cs, ids, m) = (&mut self.cs, self.ids, &self.m);
            self.cq.retain(|k, id| {
                let slot = &mut cs[ids.collapse_slot(id)];
                if !m.face_alive(ids.collapse_face(id)) {
                    slot.key = UNQUEUED;
                }
                slot.key == k
            });
        }
        while let Some((k, id)) = self.cq.pop() {
            self.report.queue_pops += 1;
            let at = self.ids.collapse_slot(id);
            if k != self.cs[at].key {
                continue; // stale (or no longer queued)
            }
            self.cs[at].key = UNQUEUED;
            let e = self.ids.collapse_elem(id);
            let Some(cur) = self.collapse_key(e) else { continue };
            let cur = quantize(cur);
            if cur > k * (1.0 + SLACK) {
                self.cq.push(cur, id);
                self.cs[at].key = cur;
                continue;
            }
            let done = match e {
                CollapseElem::Diagonal(f, k) => self.try_diagonal(f, k, sink),
                CollapseElem::Edge(h) => self.try_edge(h, sink),
            };
            match done {
                Ok(()) => return true,
                Err(_) => self.report.refused += 1,
            }
        }
        false
    }

    /// True if the vertex merging `keep` and `gone` would start at `start` on top of another
    /// corner of their faces (distinct vertices at one point: validation's copies of a
    /// non-manifold vertex). A pinned merged vertex never leaves it, and their shared quad
    /// would have an edge or diagonal of length 0.
    fn lands_on_a_neighbour(&self, keep: u32, gone: u32, start: DVec3) -> bool {
        [keep, gone].iter().any(|&v| {
            self.m.outgoing(v).any(|h| {
                (1..4).any(|k| {
                    let u = self.m.origin(step(h, k));
                    u != keep && u != gone && self.m.pos[u as usize] == start
                })
            })
        })
    }

    /// The constraint and starting position of the vertex that merging `gone` into `keep`
    /// creates (the stronger constraint wins; two curve vertices must share their curve; the
    /// start must not be on another corner, see [`Self::lands_on_a_neighbour`]).
    fn merged_constraint(&self, keep: u32, gone: u32, dangling: Option<u32>) -> Result<(Constraint, DVec3), Reject> {
        if dangling.is_some_and(|d| self.cons[d as usize] == Constraint::Pinned) {
            return Err(Reject::Constraint);
        }
        let (pk, pg) = (self.m.pos[keep as usize], self.m.pos[gone as usize]);
        let mid = (pk + pg) * 0.5;
        let (con, start) = match (self.cons[keep as usize], self.cons[gone as usize]) {
            (Constraint::Pinned, Constraint::Pinned) => return Err(Reject::Constraint),
            (Constraint::Pinned, _) => (Constraint::Pinned, pk),
            (_, Constraint::Pinned) => (Constraint::Pinned, pg),
            (Constraint::Curve(a), Constraint::Curve(b)) => {
                if self.curves.curve_of[a as usize] != self.curves.curve_of[b as usize] {
                    return Err(Reject::Constraint);
                }
                let (q, s) = self.curves.project(mid, a);
                (Constraint::Curve(s), q)
            }
            (Constraint::Curve(a), Constraint::Free(_)) => (Constraint::Curve(a), pk),
            (Constraint::Free(_), Constraint::Curve(b)) => (Constraint::Curve(b), pg),
            (Constraint::Free(a), Constraint::Free(_)) => {
                let (q, t) = self.reference.project(mid, a);
                (Constraint::Free(t), q)
            }
        };
        if self.lands_on_a_neighbour(keep, gone, start) {
            return Err(Reject::WouldJoinCoincident);
        }
        Ok((con, start))
    }

    /// Marks the corners of the faces around `v` as near a feature if `v` is on a line or
    /// pinned.
    pub(crate) fn mark_near_feature(&mut self, v: u32) {
        if matches!(self.cons[v as usize], Constraint::Free(_)) || !self.m.vertex_alive(v) {
            return;
        }
        for h in self.m.outgoing(v) {
            for i in 1..4 {
                self.near_feature[self.m.origin(step(h, i)) as usize] = true;
            }
        }
    }

    /// True if `v` is a pinned interior vertex with three faces: taking one away would leave
    /// a doublet that cannot be removed (see [`leaves_pinned_doublet`]).
    fn pinned_at_three(&self, v: u32) -> bool {
        pinned_with(&self.m, &self.cons, v, 3)
    }

    fn try_diagonal(&mut self, f: u32, k: u32, sink: &mut dyn OpSink) -> Result<(), Reject> {
        let q = self.m.quad(f);
        let (a, c) = (q[k as usize], q[k as usize + 2]);
        let (ra, rc) = (self.cons[a as usize].rank(), self.cons[c as usize].rank());
        let keep = if ra > rc || (ra == rc && a < c) { a } else { c };
        let h = (4 * f..4 * f + 4).find(|&g| self.m.origin(g) == keep).ok_or(Reject::Dead)?;
        let plan = check_collapse_diagonal(&self.m, h)?;
        let (con, start) = self.merged_constraint(plan.keep, plan.gone, plan.dangling)?;
        if self.m.would_flip(&[plan.keep, plan.gone], start, plan.face) {
            return Err(Reject::WouldFlip);
        }
        if leaves_pinned_doublet(&self.m, &self.cons, &plan) {
            return Err(Reject::Constraint);
        }
        let rec = collapse_diagonal(&mut self.m, &plan, start);
        self.report.diagonal_collapses += 1;
        self.finish_collapse(rec, con, sink);
        Ok(())
    }

    /// A border edge cannot be collapsed itself (Sec. 3.2.4); we remove one of its endpoints
    /// instead: an endpoint of valence 2 is a corner whose quad is diagonal-collapsed (which
    /// removes both its border edges); an endpoint of valence 3 first becomes such a corner by
    /// rotating its one interior edge (either direction does it; the shorter resulting
    /// diagonal is tried first). A refused collapse undoes the rotation exactly.
    fn try_border_edge(&mut self, h: u32, sink: &mut dyn OpSink) -> Result<(), Reject> {
        let (a, b) = (self.m.origin(h), self.m.dest(h));
        let mut ends = [(self.border_reach(b), b), (self.border_reach(a), a)];
        ends.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let ends = ends.map(|(_, x)| (self.m.valence(x), x));
        let mut why = Reject::NotApplicable;
        for (val, x) in ends {
            // (ends of valence 4 or more only once those of valence 2 and 3 are refused)
            if self.cons[x as usize] == Constraint::Pinned || val > 3 {
                continue;
            }
            let g0 = self.m.vhe[x as usize]; // x's border half-edge (out)
            if val == 2 {
                let f = face_of(g0);
                let j = g0 & 3;
                match self.try_diagonal(f, (j + 1) % 2, sink) {
                    Ok(()) => return Ok(()),
                    Err(r) => why = r,
                }
                continue;
            }
            // valence 3: the interior edge is the second outgoing half-edge of x's fan
            let g = self.m.twin(super::work::prev(g0));
            if g == INVALID {
                continue;
            }
            // Either spin leaves x in one quad whose collapse merges x's two border neighbours;
            // they differ in the new interior edge: try the shorter one first.
            let mut spins = [Spin::Ccw, Spin::Cw];
            let len = |s: &Self, spin: Spin| {
                let (p, q) = super::ops::edge_rotate::rotated_edge(&s.m, g, spin);
                s.m.pos[p as usize].distance(s.m.pos[q as usize])
            };
            if len(self, Spin::Cw) < len(self, Spin::Ccw) {
                spins.swap(0, 1);
            }
            if self.is_feature_edge(self.m.origin(g), self.m.dest(g)) {
                continue;
            }
            // (the rotation takes a face from both ends of `g`; `x` is meant to lose one)
            let y = if self.m.origin(g) == x { self.m.dest(g) } else { self.m.origin(g) };
            if self.pinned_at_three(y) {
                continue;
            }
            for spin in spins {
                let Ok(plan) = check_rotate_edge(&self.m, g, spin) else { continue };
                let faces = [face_of(g), face_of(self.m.twin(g))];
                let snap = self.m.snapshot(&faces);
                let rec = rotate_edge(&mut self.m, &plan);
                debug_assert_eq!(self.m.valence(x), 2);
                let f = face_of(self.m.vhe[x as usize]);
                let j = self.m.vhe[x as usize] & 3;
                let mut staged = crate::oplog::OpLog::default();
                match self.try_diagonal(f, (j + 1) % 2, &mut staged) {
                    Ok(()) => {
                        sink.record(&Record::Rewrite(rec));
                        for r in &staged.records {
                            sink.record(r);
                        }
                        self.report.edge_rotations += 1;
                        return Ok(());
                    }
                    Err(r) => {
                        snap.restore(&mut self.m);
                        why = r;
                    }
                }
            }
        }
        for (val, x) in ends {
            if self.cons[x as usize] != Constraint::Pinned && val > 3 {
                match self.try_border_vertex(x, sink) {
                    Ok(()) => return Ok(()),
                    Err(r) => why = r,
                }
            }
        }
        Err(why)
    }

    /// Removes border vertex `x` of valence 4 or more, as [`Self::try_border_edge`] does one of
    /// valence 3: its interior edges are rotated away one by one (either spin takes an edge
    /// off `x`; the shorter new edge first), which leaves `x` at the corner of one quad, and
    /// that quad is diagonal-collapsed, merging `x`'s two border neighbours. Without it, a
    /// short border edge between a border corner (pinned) and a vertex with three faces is
    /// never removed: bunny at 3,000 and 5,000 quads, the shortest element of the mesh was
    /// such an edge (with the conversion of `crate::quadrangulate` that avoids folded quads).
    /// [`Self::try_border_edge`] tries it only after the ends of valence 2 and 3 are refused
    /// (woody at 1/7 of its quads: 75.5% regular without it, 66.6% with it tried first, 86.3%
    /// tried last; mean of 5 targets). A refused attempt is undone from a snapshot of `x`'s
    /// faces (linear in the star, not in the mesh).
    fn try_border_vertex(&mut self, x: u32, sink: &mut dyn OpSink) -> Result<(), Reject> {
        let (p, n) = self.m.border_neighbors(x);
        let touched: Vec<u32> = self.m.star_corners(x).collect();
        let refused = self.refused_far_ends(x);
        // (the rotations rewrite only faces of x, and a refused collapse changes nothing:
        // a snapshot of x's faces undoes a refusal exactly, in time linear in the star)
        let faces: Vec<u32> = self.m.outgoing(x).map(face_of).collect();
        let snap = self.m.snapshot(&faces);
        let records = match rotate_off(&mut self.m, x, p, n, &refused) {
            Ok(r) => r,
            Err(e) => {
                snap.restore(&mut self.m);
                return Err(e);
            }
        };
        let g0 = self.m.vhe[x as usize];
        let (f, j) = (face_of(g0), g0 & 3);
        let mut staged = crate::oplog::OpLog::default();
        match self.try_diagonal(f, (j + 1) % 2, &mut staged) {
            Ok(()) => {
                self.report.edge_rotations += records.len();
                self.commit_staged(&records, &staged, &touched, sink);
                Ok(())
            }
            Err(r) => {
                snap.restore(&mut self.m);
                Err(r)
            }
        }
    }

    /// The neighbours `u` of `x` whose edge to `x` [`rotate_off`] must not rotate: a feature
    /// line, or a pinned vertex with three faces that the rotation would leave a doublet.
    /// (Rotations only take edges off `x`, so its later neighbours are among these.)
    fn refused_far_ends(&self, x: u32) -> Vec<u32> {
        self.m
            .outgoing(x)
            .map(|g| self.m.dest(g))
            .filter(|&u| self.is_feature_edge(x, u) || self.pinned_at_three(u))
            .collect()
    }

    /// Sends the records of a multi-step operation that was taken to `sink` (`records`, then
    /// the collapse's `staged` ones) and refreshes the stars of `touched`.
    fn commit_staged(
        &mut self,
        records: &[Record],
        staged: &crate::oplog::OpLog,
        touched: &[u32],
        sink: &mut dyn OpSink,
    ) {
        for r in records.iter().chain(&staged.records) {
            sink.record(r);
        }
        for &u in touched {
            self.touch_star(u);
        }
    }

    /// Diagonal-collapses diagonal `k` of face `f` of `w`, a copy of the mesh that `records`
    /// have changed: if the collapse is taken, `w` becomes the mesh, `records` and the
    /// collapse go to `sink` and the stars of `touched` are refreshed; if not, the mesh is
    /// left as it was.
    fn collapse_on_copy(
        &mut self,
        w: WorkMesh,
        f: u32,
        k: u32,
        records: Vec<Record>,
        touched: &[u32],
        sink: &mut dyn OpSink,
    ) -> Result<(), Reject> {
        let before = std::mem::replace(&mut self.m, w);
        let mut staged = crate::oplog::OpLog::default();
        match self.try_diagonal(f, k, &mut staged) {
            Ok(()) => {
                self.commit_staged(&records, &staged, touched, sink);
                Ok(())
            }
            Err(r) => {
                self.m = before;
                Err(r)
            }
        }
    }

    /// Removes vertex `x` from the feature line it is on, for the short line edge from `x` to
    /// `n` (a line edge is never edge-collapsed: the rotation around its end would turn the
    /// line's next edge into a diagonal, tearing the line). The line's edges stay edges:
    /// every other edge at `x` is rotated away (either spin takes it off `x`; the shorter new
    /// edge first), which leaves `x` a doublet between its two line neighbours `p` and `n`;
    /// the doublet is removed, and the quad it leaves, with `p` and `n` opposite, is
    /// diagonal-collapsed, merging them on the line. Two line vertices and two quads go.
    /// This is what the border does with its vertices (see [`Self::try_border_edge`]).
    /// Without it, a line keeps the vertices it was given, and its edges shrink against
    /// `mu` as the mesh coarsens: fandisk at 1/3, its ten shortest elements were all line
    /// edges (homeometry min 0.34). Not where `p` or `n` is a corner, nor where the line
    /// would end up farther than [`LINE_DEVIATION_REL_MU`] from its new edges (at 0.05 mu,
    /// fandisk's curved creases were followed 6 points less at 1/7; at 0.02, as much as
    /// before within 1.5 points). Tried on a copy of the mesh, which replaces the mesh only
    /// if the final collapse is taken.
    fn try_line_vertex(&mut self, x: u32, n: u32, sink: &mut dyn OpSink) -> Result<(), Reject> {
        let Constraint::Curve(sx) = self.cons[x as usize] else { return Err(Reject::Constraint) };
        if self.m.is_border_vertex(x) {
            return Err(Reject::Constraint);
        }
        let line: Vec<u32> = self.line_ends(x).collect();
        if line.len() != 2 || !line.contains(&n) {
            return Err(Reject::Constraint);
        }
        let p = if line[0] == n { line[1] } else { line[0] };
        // (not into a corner: the line's edge from the corner would then skip a piece of it)
        if [p, n].iter().any(|&u| self.cons[u as usize] == Constraint::Pinned) {
            return Err(Reject::Constraint);
        }
        // The line must stay near its edges: `p`, `x` and `n` within LINE_DEVIATION_REL_MU
        // of `mu` from the line's new edges, from `p`'s other line neighbour to the merged
        // vertex to `n`'s (a stand-in for the merged vertex: the middle of `p` and `n` on
        // the line).
        let beyond = |u: u32| {
            let mut o = self.line_ends(u).filter(|&y| y != x);
            match (o.next(), o.next()) {
                (Some(y), None) => Some(y),
                _ => None,
            }
        };
        let (Some(pb), Some(nb)) = (beyond(p), beyond(n)) else { return Err(Reject::Constraint) };
        let pos = |u: u32| self.m.pos[u as usize];
        let (mid, _) = self.curves.project((pos(p) + pos(n)) * 0.5, sx);
        let off = |y: DVec3, a: DVec3, b: DVec3| y.distance(closest_on_segment(y, a, b).0);
        let (before_mid, after_mid) = ((pos(pb), mid), (mid, pos(nb)));
        let off_x = off(pos(x), before_mid.0, before_mid.1).min(off(pos(x), after_mid.0, after_mid.1));
        let dev = off(pos(p), before_mid.0, before_mid.1).max(off(pos(n), after_mid.0, after_mid.1)).max(off_x);
        if dev.is_nan() || dev > LINE_DEVIATION_REL_MU * self.mu {
            return Err(Reject::Constraint);
        }
        // (every vertex of the faces around x: their candidates change)
        let touched: Vec<u32> = self.m.star_corners(x).collect();
        let refused = self.refused_far_ends(x);
        let mut w = self.m.clone();
        let mut records = rotate_off(&mut w, x, p, n, &refused)?;
        let plan = check_remove_doublet(&w, x)?;
        records.push(Record::Collapse(remove_doublet(&mut w, &plan)));
        let f = face_of(plan.keep_he);
        let q = w.quad(f);
        let k =
            (0..2).find(|&k| [q[k], q[k + 2]] == [p, n] || [q[k], q[k + 2]] == [n, p]).ok_or(Reject::NotApplicable)?;
        self.collapse_on_copy(w, f, k as u32, records, &touched, sink)?;
        self.report.line_vertices_removed += 1;
        Ok(())
    }

    fn try_edge(&mut self, h: u32, sink: &mut dyn OpSink) -> Result<(), Reject> {
        let t = self.m.twin(h);
        if t == INVALID {
            return self.try_border_edge(h, sink);
        }
        // Rotate around the endpoint whose star suffers less from the rotation first.
        let raw = |s: &Self, v: u32| {
            let x = s.m.pos[v as usize];
            s.m.outgoing(v)
                .map(|g| {
                    x.distance(s.m.pos[s.m.dest(g) as usize]) - x.distance(s.m.pos[s.m.origin(step(g, 2)) as usize])
                })
                .sum::<f64>()
        };
        let (a, b) = (self.m.origin(h), self.m.dest(h));
        let order = if raw(self, a) >= raw(self, b) { [h, t] } else { [t, h] };
        let mut why = Reject::NotApplicable;
        for g in order {
            let (keep, gone) = (self.m.origin(g), self.m.dest(g));
            if self.has_feature_edge(keep, gone) {
                // (an edge collapse would tear the line at `keep`; along the line, remove
                // `keep` from it instead)
                why = if self.is_feature_edge(keep, gone) {
                    match self.try_line_vertex(keep, gone, sink) {
                        Ok(()) => return Ok(()),
                        Err(r) => r,
                    }
                } else {
                    Reject::Constraint
                };
                continue;
            }
            let rot = match check_collapse_edge(&self.m, g) {
                Ok(r) => r,
                Err(r) => {
                    why = r;
                    continue;
                }
            };
            let (con, start) = match self.merged_constraint(keep, gone, None) {
                Ok(x) => x,
                Err(r) => {
                    why = r;
                    continue;
                }
            };
            let cons = &self.cons;
            // (the rotation takes an edge from each spoke end: a pinned one must not be left
            // with two faces, see `leaves_pinned_doublet`)
            // (only the pinned ones are kept: in the usual case, none, and no allocation)
            let spokes: Vec<u32> =
                rot.fan.iter().map(|&h| self.m.dest(h)).filter(|&v| cons[v as usize] == Constraint::Pinned).collect();
            let no_flip = |m: &WorkMesh, p: &super::ops::diagonal_collapse::DiagonalPlan| {
                if m.would_flip(&[p.keep, p.gone], start, p.face) {
                    Err(Reject::WouldFlip)
                } else if leaves_pinned_doublet(m, cons, p)
                    || spokes.iter().any(|&v| v != p.gone && pinned_with(m, cons, v, 2))
                {
                    Err(Reject::Constraint)
                } else {
                    Ok(())
                }
            };
            match begin_collapse_edge(&mut self.m, g, &rot, no_flip) {
                Ok((rw, plan)) => {
                    sink.record(&Record::Rewrite(rw));
                    let rec = collapse_diagonal(&mut self.m, &plan, start);
                    self.report.edge_collapses += 1;
                    self.finish_collapse(rec, con, sink);
                    return Ok(());
                }
                Err(r) => why = r,
            }
        }
        Err(why)
    }

    /// Places the merged vertex, records the collapse, removes the doublets it created and
    /// schedules the neighbourhood for smoothing and re-prioritization.
    fn finish_collapse(&mut self, mut rec: crate::oplog::Collapse, con: Constraint, sink: &mut dyn OpSink) {
        let w = rec.keep;
        self.cons[w as usize] = con;
        for _ in 0..PLACE_ITERATIONS {
            if con == Constraint::Pinned {
                break;
            }
            let p = self.relaxed_tangent(w);
            let saved = self.cons[w as usize];
            let q = self.constrain(w, p);
            let old = self.m.pos[w as usize];
            let squeezed = matches!(saved, Constraint::Curve(_)) && self.squeezes_an_edge(w, old, q);
            if squeezed || self.m.would_flip_one(w, q) || (self.near_feature[w as usize] && self.m.would_fold(w, q)) {
                self.cons[w as usize] = saved;
                break;
            }
            self.m.pos[w as usize] = q;
        }
        rec.keep_to = self.m.pos[w as usize];
        self.update_lambda(w);
        sink.record(&Record::Collapse(rec));
        self.checkpoint(true, "a collapse");
        self.touch_star(w);
        self.remove_singlets_near(w, sink);
        if !self.opts.keep_doublets {
            self.remove_doublets_near(w, sink);
        }
    }

    /// Removes any singlet (folded quad, Fig. 3) around `w`. The collapse checks refuse every
    /// collapse that would fold a quad, so this finds nothing in a correct run; it is the
    /// paper's cleaning step kept as a safety net, and it is exercised by the operation tests.
    fn remove_singlets_near(&mut self, w: u32, sink: &mut dyn OpSink) {
        let faces: Vec<u32> = self.m.outgoing(w).map(face_of).collect();
        for f in faces {
            if let Ok(plan) = check_remove_singlet(&self.m, f) {
                let rec = remove_singlet(&mut self.m, &plan);
                self.report.singlets_removed += 1;
                sink.record(&Record::Collapse(rec));
            }
        }
    }

    /// Removes doublets among the corners of the quads around `w` (an edge collapse's
    /// rotation can leave one at any of them), and those that their removal creates.
    fn remove_doublets_near(&mut self, w: u32, sink: &mut dyn OpSink) {
        let mut stack = vec![w];
        stack.extend(self.m.star_corners(w));
        while let Some(v) = stack.pop() {
            if !is_doublet(&self.m, v) || self.cons[v as usize] == Constraint::Pinned {
                continue;
            }
            let Ok(plan) = check_remove_doublet(&self.m, v) else { continue };
            let a = self.m.dest(plan.keep_he);
            let b = self.m.origin(step(plan.keep_he, 3));
            let rec = remove_doublet(&mut self.m, &plan);
            self.report.doublets_removed += 1;
            let y = rec.keep;
            sink.record(&Record::Collapse(rec));
            self.checkpoint(true, "a doublet removal");
            for u in [a, b, y] {
                self.touch_star(u);
                stack.push(u);
            }
        }
    }
}

/// Rotates every edge at `x` except those to `p` and `n` off `x`, in `w` (either spin takes
/// an edge off `x`; the shorter new edge first), leaving `x` with the two edges to `p` and
/// `n`; returns the rotations' records. Refused where the edge's far end is in `refused`
/// (see [`Simplifier::refused_far_ends`]) or no spin is valid.
fn rotate_off(w: &mut WorkMesh, x: u32, p: u32, n: u32, refused: &[u32]) -> Result<Vec<Record>, Reject> {
    let mut records = Vec::new();
    for _ in 2..w.valence(x) {
        let Some(g) = w.outgoing(x).find(|&g| w.dest(g) != p && w.dest(g) != n) else { break };
        if refused.contains(&w.dest(g)) {
            return Err(Reject::Constraint);
        }
        let len = |spin: Spin| {
            let (a, b) = super::ops::edge_rotate::rotated_edge(w, g, spin);
            w.pos[a as usize].distance(w.pos[b as usize])
        };
        let spins = if len(Spin::Cw) < len(Spin::Ccw) { [Spin::Cw, Spin::Ccw] } else { [Spin::Ccw, Spin::Cw] };
        let plan = spins
            .iter()
            .find_map(|&spin| check_rotate_edge_leaving(w, g, spin, x).ok())
            .ok_or(Reject::NotApplicable)?;
        records.push(Record::Rewrite(rotate_edge(w, &plan)));
    }
    if w.valence(x) != 2 {
        return Err(Reject::NotApplicable);
    }
    Ok(records)
}

#[cfg(test)]
mod tests {
    use super::super::ops::testutil::cube_n;
    use super::super::work::step;
    use super::super::*;
    use super::{check_rotate_edge, rotate_edge, Constraint, Spin, WorkMesh, INVALID};
    use crate::oplog::{FaceState, OpLog};

    fn check_run(m0: &QuadMesh, target: Target) -> (Simplifier, OpLog) {
        let mut s = Simplifier::new(m0, None, Options::default()).unwrap();
        let mut log = OpLog::default();
        s.run(target, &mut log, None);
        s.m.check_with(|v| s.cons[v as usize] == super::super::smooth::Constraint::Pinned).unwrap();
        (s, log)
    }

    #[test]
    fn grid_simplifies_and_log_replays_both_ways() {
        let g = doc_grid(16);
        let (s, log) = check_run(&g, Target::Quads(60));
        let out = s.mesh();
        out.assert_invariants();
        assert!(out.quad_count() <= 60 && out.quad_count() >= 50, "{}", out.quad_count());
        assert_eq!(out.border_loops().len(), 1);
        assert_eq!(out.euler_characteristic(), 1);
        // the four grid corners stay where they were
        for c in [glam::DVec3::ZERO, glam::DVec3::new(16.0, 0.0, 0.0), glam::DVec3::new(16.0, 16.0, 0.0)] {
            assert!(out.positions().contains(&c), "corner {c} moved");
        }
        let mut st = FaceState::from_quad_mesh(&g);
        log.replay_forward(&mut st).unwrap();
        assert_eq!(st.quad_count(), out.quad_count());
        log.replay_backward(&mut st).unwrap();
        assert_eq!(st, FaceState::from_quad_mesh(&g));
    }

    #[test]
    fn a_merged_vertex_never_starts_on_another_corner() {
        // the grid's corner 0 (pinned) and a vertex of the quad next to its neighbour at one
        // point: merging into the corner would put both in one quad
        let g = doc_grid(4);
        let s = Simplifier::new(&g, None, Options::default()).unwrap();
        let corner = (0..s.m.pos.len() as u32).find(|&v| s.m.pos[v as usize] == glam::DVec3::ZERO).unwrap();
        assert_eq!(s.cons[corner as usize], super::super::smooth::Constraint::Pinned);
        // the corner's quad, its opposite corner, and a vertex of that one's other quads
        let h = s.m.vhe[corner as usize];
        let far = s.m.origin(step(h, 2));
        let other =
            s.m.outgoing(far)
                .flat_map(|g| (1..4).map(move |k| step(g, k)))
                .map(|g| s.m.origin(g))
                .find(|&u| u != corner && !s.m.outgoing(corner).any(|g| (0..4).any(|k| s.m.origin(step(g, k)) == u)))
                .unwrap();
        let at = s.m.pos[corner as usize];
        assert!(!s.lands_on_a_neighbour(corner, far, at));
        let mut t = s;
        t.m.pos[other as usize] = at;
        assert!(t.lands_on_a_neighbour(corner, far, at));
        assert!(!t.lands_on_a_neighbour(corner, far, at + glam::DVec3::X * 1e-9));
    }

    /// The replay state of a working mesh, in its own ids.
    fn state(m: &WorkMesh) -> FaceState {
        FaceState {
            faces: (0..m.face_slots() as u32).map(|f| m.quad(f)).collect(),
            face_alive: (0..m.face_slots() as u32).map(|f| m.face_alive(f)).collect(),
            positions: m.pos.clone(),
            vertex_alive: (0..m.vertex_slots() as u32).map(|v| m.vertex_alive(v)).collect(),
        }
    }

    #[test]
    fn a_border_vertex_with_three_faces_next_to_a_corner_is_removed() {
        // a 4 x 4 grid whose edge (1,1)-(2,1) is rotated onto (1,0)-(2,2): the border vertex
        // x = (1,0) has three faces, and its border edge to the (pinned) corner (0,0) could
        // only go through x, which needed valence 3 before try_border_vertex
        let g = doc_grid(4);
        let mut s = Simplifier::new(&g, None, Options::default()).unwrap();
        let at = |s: &Simplifier, x: f64, y: f64| {
            (0..s.m.vertex_slots() as u32).find(|&v| s.m.pos[v as usize] == glam::DVec3::new(x, y, 0.0)).unwrap()
        };
        let (c, x, a, b, far) =
            (at(&s, 0.0, 0.0), at(&s, 1.0, 0.0), at(&s, 1.0, 1.0), at(&s, 2.0, 1.0), at(&s, 2.0, 2.0));
        let h = (0..4 * s.m.face_slots() as u32).find(|&h| s.m.origin(h) == a && s.m.dest(h) == b).unwrap();
        let spin = [Spin::Cw, Spin::Ccw]
            .into_iter()
            .find(|&sp| {
                let (p, q) = super::super::ops::edge_rotate::rotated_edge(&s.m, h, sp);
                [p, q] == [x, far] || [p, q] == [far, x]
            })
            .unwrap();
        let plan = check_rotate_edge(&s.m, h, spin).unwrap();
        rotate_edge(&mut s.m, &plan);
        assert_eq!(s.m.valence(x), 4);
        assert_eq!(s.cons[c as usize], Constraint::Pinned);
        let before = s.m.clone();
        let border = (0..4 * s.m.face_slots() as u32)
            .find(|&h| {
                s.m.twin(h) == INVALID
                    && [s.m.origin(h), s.m.dest(h)].contains(&c)
                    && [s.m.origin(h), s.m.dest(h)].contains(&x)
            })
            .unwrap();
        let mut log = OpLog::default();
        s.try_border_edge(border, &mut log).unwrap();
        assert!(!s.m.vertex_alive(x));
        assert_eq!(s.m.quad_count(), 15);
        assert_eq!(s.m.pos[c as usize], glam::DVec3::ZERO);
        s.m.check_with(|v| s.cons[v as usize] == Constraint::Pinned).unwrap();
        // the records take the mesh there and back exactly
        let mut st = state(&before);
        log.replay_forward(&mut st).unwrap();
        let live = |st: &FaceState| -> Vec<[u32; 4]> {
            (0..st.faces.len()).filter(|&f| st.face_alive[f]).map(|f| st.faces[f]).collect()
        };
        assert_eq!(live(&st), live(&state(&s.m)));
        log.replay_backward(&mut st).unwrap();
        assert_eq!(st, state(&before));
    }

    #[test]
    fn a_border_vertex_does_not_slide_onto_a_corner() {
        // (1,0) is next to the grid's corner (0,0); (2,0) is not
        let g = doc_grid(4);
        let mut s = Simplifier::new(&g, None, Options::default()).unwrap();
        s.mu = 1.0;
        let v = |s: &Simplifier, x: f64| {
            (0..s.m.vertex_slots() as u32).find(|&v| s.m.pos[v as usize] == glam::DVec3::new(x, 0.0, 0.0)).unwrap()
        };
        let (x, y) = (v(&s, 1.0), v(&s, 2.0));
        let at = |x: f64| glam::DVec3::new(x, 0.0, 0.0);
        let min = 0.6;
        assert!(!s.squeezes_a_corner_edge(x, at(1.0), at(0.7), min));
        assert!(s.squeezes_a_corner_edge(x, at(1.0), at(0.5), min));
        assert!(s.squeezes_a_corner_edge(x, at(0.5), at(0.45), min));
        assert!(!s.squeezes_a_corner_edge(x, at(0.5), at(0.55), min));
        assert!(!s.squeezes_a_corner_edge(y, at(2.0), at(1.1), min));
    }

    #[test]
    fn closed_cube_goes_coarse_keeping_topology() {
        let m0 = cube_n(6);
        let (s, _) = check_run(&m0, Target::Coarsest);
        let out = s.mesh();
        out.assert_invariants();
        assert_eq!(out.genus(), 0);
        assert!(out.quad_count() <= 12, "{}", out.quad_count());
    }
}

//! The coarsening pass of a bake: an [`OpSink`] that follows the simplifier, keeps the
//! *reader view* (the grid positions a reader will see) and decides, level by level, which
//! vertex moves the file carries.
//!
//! The view follows the simplifier's connectivity exactly. Its positions change only
//!
//! - at a collapse: the merged vertex gets the midpoint of the two merged vertices (or the
//!   kept vertex's old position) plus whole coarse steps;
//! - at a level boundary: a vertex whose true position (after all smoothing of the level)
//!   is farther than `tolerance · mu(n)` from its view moves by whole coarse steps.
//!
//! A bake runs two passes over the same log. The first ([`Pass::surveying`]) only notes each
//! *check*: a vertex, the level and the vertex's true position, at every boundary where the
//! vertex moved (and for the merged vertex of each collapse). The second
//! ([`Pass::ahead_of`]) knows each vertex's coming checks, and places each move and each
//! merged vertex on the grid point, among those within tolerance now, that stays within
//! tolerance for the most checks to come ([`Pass::ahead`]). A vertex drifting steadily under
//! smoothing then moves about half as often as when it goes to the grid point nearest its
//! position of the moment (bunny at tolerance 0.2: 2.6 moves per split instead of 4.3, and
//! its levels no farther from the simplifier's in homeometry or distance at equal file size).
//!
//! The second pass also knows the surface normal at each check (from the reference surface),
//! moves a vertex whose view is off the surface by more than [`NORMAL_TOLERANCE`] of the
//! tolerance, and prefers grid points near the surface: coarse steps are large, and a grid
//! point off the surface costs the level more distance than one along it.
//!
//! Offsets within tolerance can still point at each other across an edge: where an edge or
//! diagonal at a checked vertex has lost more than [`SHRINK_PER_TOLERANCE`]` · tolerance` of
//! its length, its ends move to their true positions ([`Pass::keep_lengths`]; bunny at tolerance 0.2: the
//! levels' smallest homeometry 0.49-0.53 -> 0.56-0.57, the file 0.7 % larger).
//!
//! So at every level each vertex of the view is within `tolerance · mu(n)` of the
//! simplifier's position. Only vertices that moved since the last boundary are checked: the
//! others kept their distance, and `mu(n)` only grows as the mesh coarsens.
//!
//! With more than one thread (`format::bake`), the first pass and the normals of its checks
//! ([`Normals`]) run on a thread of their own while the simplifier writes the log, and the
//! second pass's error samples are measured on another ([`measure_samples`]); every pass
//! sees the same records in the same order and every result is the same, so the file is
//! the same for any thread count (bunny: bake 3.5-4.1 s -> 2.9-3.2 s on 2 cores).

use super::error::BakeError;
use super::mesh::add_steps;
use super::quant::{coarse_step, Quant};
use crate::mesh::QuadMesh;
use crate::oplog::{OpSink, Record, RewriteKind};
use glam::{DVec3, Vec3};

/// How the merged vertex of a collapse is placed in the view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Base {
    /// Midpoint of the two merged vertices, plus coarse steps.
    Mid,
    /// The kept vertex's old position, plus coarse steps.
    Keep,
}

/// A rotation of the log, in input ids.
#[derive(Debug, Clone)]
pub(crate) struct Rot {
    /// Vertex rotation centre, or `u32::MAX` for an edge rotation.
    pub centre: u32,
    /// Changed faces: (face, before, after).
    pub faces: Vec<(u32, [u32; 4], [u32; 4])>,
}

/// One coarsening transition `n + 1 -> n`, in input ids.
#[derive(Debug, Clone)]
pub(crate) struct Trans {
    /// Rotations before the collapse, in log order.
    pub rots: Vec<Rot>,
    /// Removed face and its corners.
    pub face: u32,
    /// Its corners.
    pub corners: [u32; 4],
    /// Kept, merged and dangling vertex.
    pub keep: u32,
    /// See `keep`.
    pub gone: u32,
    /// See `keep`.
    pub dangling: Option<u32>,
    /// View positions at level `n + 1` of keep, gone and dangling.
    pub fine: [[i32; 3]; 3],
    /// Placement of keep at level `n`.
    pub base: Base,
    /// Coarse steps from the base.
    pub r: [i32; 3],
    /// Moves at the boundary of level `n`: (vertex, coarse steps added when coarsening).
    pub moves: Vec<(u32, [i32; 3])>,
    /// Faces whose `gone` corner became `keep`, with their corners before (for the
    /// encoder's check).
    pub renamed: Vec<(u32, [u32; 4])>,
}

/// Statistics of the coarsening pass.
#[derive(Debug, Clone, Default)]
pub(crate) struct PassStats {
    /// Largest distance between view and simplifier seen at any level.
    pub max_dev: f64,
    /// Largest such distance divided by `mu(n)`.
    pub max_dev_rel_mu: f64,
    /// Vertex moves in the log.
    pub log_moves: u64,
}

/// The writer's sink. See the module docs.
pub(crate) struct Pass {
    pub quant: Quant,
    tol: f64,
    area: f64,
    pub quads_full: u32,
    pub step_full: u32,
    pub faces: Vec<[u32; 4]>,
    pub face_alive: Vec<bool>,
    pub vert_alive: Vec<bool>,
    truep: Vec<DVec3>,
    pub view: Vec<[i32; 3]>,
    dirty: Vec<u32>,
    is_dirty: Vec<bool>,
    pub quads: u32,
    pub trans: Vec<Trans>,
    pending: Vec<Rot>,
    cur: Option<Trans>,
    pub error: Option<BakeError>,
    records: u64,
    pub stats: PassStats,
    /// Full-level points the error estimate measures (the view of `M0`, subsampled).
    full_pts: Vec<DVec3>,
    /// Next quad count at or below which the error is sampled.
    next_sample: u32,
    /// Error samples `(quads, max distance)`, coarsening order.
    pub samples: Vec<(u32, f64)>,
    /// [`view_digest`](super::view_digest) of the current view, kept up to date.
    digest: u64,
    /// The digest of every level `(quads, digest)`, coarsening order.
    pub digests: Vec<(u32, u64)>,
    /// First pass: every check, in order.
    pub survey: Option<Survey>,
    /// Second pass: each vertex's checks.
    future: Option<Future>,
    /// Where [`Self::sample`] sends the levels to measure (none: it measures them itself).
    sampler: Option<std::sync::mpsc::SyncSender<SampleJob>>,
    /// Second pass: the live faces at each vertex.
    vfaces: Vec<Vec<u32>>,
}

/// The first pass's checks, in order: vertex, level and true position of each.
#[derive(Debug, Default)]
pub(crate) struct Survey {
    pub vertex: Vec<u32>,
    pub level: Vec<u32>,
    pub pos: Vec<DVec3>,
}

/// The first pass's checks as the second pass reads them: each check's level, true position,
/// the surface normal there, and the next check of the same vertex; and each vertex's next
/// check to be made.
#[derive(Debug)]
pub(crate) struct Future {
    level: Vec<u32>,
    pos: Vec<DVec3>,
    normal: Vec<Vec3>,
    next: Vec<u32>,
    cur: Vec<u32>,
}

/// The surface normals of a first pass's checks, found as the checks come (in order; each
/// vertex's search starts from the triangle of its previous check).
pub(crate) struct Normals {
    normal: Vec<Vec3>,
    hint: Vec<u32>,
}

impl Normals {
    /// None found yet, for a mesh of `vertices` vertices.
    pub fn new(vertices: usize) -> Normals {
        Normals { normal: Vec::new(), hint: vec![0; vertices] }
    }

    /// Finds the normals of the checks of `survey` past those found already, with
    /// `normal_at(point, hint)`, which returns the normal and a hint for the next point of
    /// the same vertex (the normals must not depend on the hints).
    pub fn extend(&mut self, survey: Option<&Survey>, normal_at: &impl Fn(DVec3, u32) -> (Vec3, u32)) {
        let Some(sv) = survey else { return };
        for i in self.normal.len()..sv.pos.len() {
            let v = sv.vertex[i] as usize;
            let hint = self.hint.get(v).copied().unwrap_or(0);
            let (m, h) = normal_at(sv.pos[i], hint);
            self.normal.push(m);
            if let Some(x) = self.hint.get_mut(v) {
                *x = h;
            }
        }
    }
}

impl Future {
    /// Links a first pass's checks vertex by vertex, with the surface normal at each
    /// (`normals`, completed here with `normal_at` as [`Normals::extend`] does).
    pub fn new(survey: Survey, mut normals: Normals, normal_at: &impl Fn(DVec3, u32) -> (Vec3, u32)) -> Future {
        normals.extend(Some(&survey), normal_at);
        let vertices = normals.hint.len();
        let mut cur = vec![NO_CHECK; vertices];
        let mut next = vec![NO_CHECK; survey.vertex.len()];
        for (i, &v) in survey.vertex.iter().enumerate().rev() {
            if let Some(c) = cur.get_mut(v as usize) {
                next[i] = *c;
                *c = i as u32;
            }
        }
        Future { level: survey.level, pos: survey.pos, normal: normals.normal, next, cur }
    }

    /// `v`'s coming checks, the next one first: `(level, true position, normal)`.
    fn coming(&self, v: u32) -> impl Iterator<Item = (u32, DVec3, DVec3)> + '_ {
        let mut i = self.cur[v as usize];
        std::iter::from_fn(move || {
            let j = i as usize;
            (i != NO_CHECK).then(|| {
                i = self.next[j];
                (self.level[j], self.pos[j], self.normal[j].as_dvec3())
            })
        })
    }
}

/// No further check.
const NO_CHECK: u32 = u32::MAX;

/// A level whose error estimate is to be measured: its quad count, view positions in model
/// units and triangles.
pub(crate) struct SampleJob {
    n: u32,
    pts: Vec<DVec3>,
    tris: Vec<[u32; 3]>,
}

impl SampleJob {
    /// The largest distance from `full_pts` to the level's triangles (0 for no point); none
    /// if the level's index cannot be built.
    fn max_distance(&self, full_pts: &[DVec3]) -> Option<f64> {
        let bvh = crate::surface::TriangleBvh::new(&self.pts, &self.tris).ok()?;
        let (mut d, mut hint) = (0.0f64, 0);
        for &p in full_pts {
            let (d2, t) = bvh.distance_sq_hinted(p, hint);
            hint = t;
            d = d.max(d2.sqrt());
        }
        Some(d)
    }
}

/// Measures the levels sent by a pass ([`Pass::sample_to`]) until it stops, in order.
pub(crate) fn measure_samples(full_pts: &[DVec3], rx: std::sync::mpsc::Receiver<SampleJob>) -> Vec<(u32, Option<f64>)> {
    rx.iter().map(|job| (job.n, job.max_distance(full_pts))).collect()
}

#[inline]
fn mix(mut x: u64) -> u64 {
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// The digest term of live face `f` (input id) with corners `q` (input ids).
pub(crate) fn face_hash(f: u32, q: [u32; 4]) -> u64 {
    q.iter().fold(mix(f as u64 ^ 0xf00d_0000_0000_0000), |h, &c| mix(h ^ c as u64))
}

/// The digest term of live vertex `v` (input id) at grid position `p`.
pub(crate) fn vertex_hash(v: u32, p: [i32; 3]) -> u64 {
    p.iter().fold(mix(v as u64 ^ 0x7e57_0000_0000_0000), |h, &c| mix(h ^ c as u32 as u64))
}

/// How much more a grid point's offset along the surface normal counts than one along the
/// surface, when [`Pass::ahead`] chooses between grid points.
const NORMAL_WEIGHT: f64 = 8.0;

/// In the second pass a vertex also moves when its view is farther than this fraction of
/// the tolerance from its true position along the surface normal, and [`Pass::ahead`] keeps
/// to grid points within it. Bunny at tolerance 0.2: the file grows 0.3 % and the mean
/// distance of its levels to the surface shrinks by 7 to 12 %.
const NORMAL_TOLERANCE: f64 = 0.3;

/// An edge or diagonal of a level shorter than `1 - SHRINK_PER_TOLERANCE · tolerance` of its
/// true length (0.7 at the default tolerance 0.2; never at tolerance 2/3 and more) has its
/// ends moved to their true positions (see [`Pass::keep_lengths`]). A larger tolerance asks
/// for a smaller file, and lets elements shrink more.
const SHRINK_PER_TOLERANCE: f64 = 1.5;

/// Adds `delta` to the coarse steps of `v` in transition `t` (its merged vertex's offset, or
/// its move).
fn add_move(t: &mut Trans, v: u32, delta: [i32; 3]) {
    if delta == [0; 3] {
    } else if v == t.keep {
        t.r.iter_mut().zip(delta).for_each(|(r, x)| *r += x);
    } else if let Some(m) = t.moves.iter_mut().find(|m| m.0 == v) {
        m.1.iter_mut().zip(delta).for_each(|(r, x)| *r += x);
    } else {
        t.moves.push((v, delta));
    }
}

/// Whether `q` is within tolerance `r` of the true position `p` with surface normal `m`:
/// within `r`, and within [`NORMAL_TOLERANCE`]` · r` along the normal.
fn within(q: DVec3, p: DVec3, m: DVec3, r: f64) -> bool {
    q.distance(p) <= r && (q - p).dot(m).abs() <= NORMAL_TOLERANCE * r
}

/// A move is placed for at most this many of its vertex's coming checks.
const AHEAD: usize = 64;

/// Error samples are taken every quarter octave of quad count.
const SAMPLE_RATIO: f64 = 0.840_896_415_253_714_6; // 2^(-1/4)
/// At most this many full-level points are measured per sample.
const SAMPLE_POINTS: usize = 16384;

impl Pass {
    /// Starts at `m0` (level `quads_full`, view = `m0` on the grid).
    pub fn new(m0: &QuadMesh, quant: Quant, tol: f64) -> Pass {
        let area: f64 = (0..m0.quad_count() as u32)
            .map(|f| {
                let [p0, p1, p2, p3] = m0.face_positions(f);
                0.25 * ((p1 - p0).cross(p2 - p0).length()
                    + (p2 - p0).cross(p3 - p0).length()
                    + (p1 - p0).cross(p3 - p0).length()
                    + (p2 - p1).cross(p3 - p1).length())
            })
            .sum();
        let quads_full = m0.quad_count() as u32;
        let mu0 = (area / quads_full.max(1) as f64).sqrt();
        // half the tolerance at the full level, in grid steps
        let step_full = ((0.5 * tol * mu0 / quant.cell).floor()).clamp(1.0, (1u32 << 30) as f64) as u32;
        Pass {
            quant,
            tol,
            area,
            quads_full,
            step_full,
            faces: m0.faces().collect(),
            face_alive: vec![true; m0.quad_count()],
            vert_alive: vec![true; m0.vertex_count()],
            truep: m0.positions().to_vec(),
            view: m0.positions().iter().map(|&p| quant.quantize(p)).collect(),
            dirty: Vec::new(),
            is_dirty: vec![false; m0.vertex_count()],
            quads: quads_full,
            trans: Vec::new(),
            pending: Vec::new(),
            cur: None,
            error: None,
            records: 0,
            stats: PassStats::default(),
            full_pts: {
                let stride = m0.vertex_count().div_ceil(SAMPLE_POINTS).max(1);
                m0.positions().iter().step_by(stride).map(|&p| quant.dequantize(quant.quantize(p))).collect()
            },
            next_sample: (quads_full as f64 * SAMPLE_RATIO) as u32,
            samples: Vec::new(),
            digest: 0,
            digests: Vec::new(),
            survey: None,
            future: None,
            sampler: None,
            vfaces: Vec::new(),
        }
        .with_digest()
    }

    /// A first pass, which surveys its checks.
    pub fn surveying(mut self) -> Pass {
        self.survey = Some(Survey::default());
        self
    }

    /// A second pass, which places each move for the coming checks of the first.
    pub fn ahead_of(mut self, f: Future) -> Pass {
        self.future = Some(f);
        self.vfaces = vec![Vec::new(); self.view.len()];
        for (g, q) in self.faces.iter().enumerate() {
            for &c in q {
                self.vfaces[c as usize].push(g as u32);
            }
        }
        self
    }

    fn with_digest(mut self) -> Pass {
        let faces = self.faces.iter().enumerate().map(|(f, &q)| face_hash(f as u32, q));
        let verts = self.view.iter().enumerate().map(|(v, &p)| vertex_hash(v as u32, p));
        self.digest = faces.chain(verts).fold(0u64, u64::wrapping_add);
        self.digests.push((self.quads_full, self.digest));
        self
    }

    /// Sets the corners of live face `f`.
    fn set_face(&mut self, f: u32, q: [u32; 4]) {
        let old = std::mem::replace(&mut self.faces[f as usize], q);
        self.digest = self.digest.wrapping_sub(face_hash(f, old)).wrapping_add(face_hash(f, q));
        if !self.vfaces.is_empty() {
            for &c in old.iter().filter(|c| !q.contains(c)) {
                self.vfaces[c as usize].retain(|&g| g != f);
            }
            for &c in q.iter().filter(|c| !old.contains(c)) {
                self.vfaces[c as usize].push(f);
            }
        }
    }

    /// Moves the view of live vertex `v` by `delta` coarse steps `s` (the caller keeps it on
    /// the grid).
    fn step_view(&mut self, v: u32, delta: [i32; 3], s: i64) {
        self.set_view(v, add_steps(self.view[v as usize], delta, s).map(|x| x as i32));
    }

    /// Sets the view position of live vertex `v`.
    fn set_view(&mut self, v: u32, p: [i32; 3]) {
        let old = std::mem::replace(&mut self.view[v as usize], p);
        self.digest = self.digest.wrapping_sub(vertex_hash(v, old)).wrapping_add(vertex_hash(v, p));
    }

    fn push_digest(&mut self) {
        match self.digests.last_mut() {
            Some(last) if last.0 == self.quads => last.1 = self.digest,
            _ => self.digests.push((self.quads, self.digest)),
        }
    }

    /// `mu(n) = sqrt(Area(M0) / n)`.
    pub fn mu(&self, n: u32) -> f64 {
        (self.area / n.max(1) as f64).sqrt()
    }

    fn mark(&mut self, v: u32) {
        if !self.is_dirty[v as usize] {
            self.is_dirty[v as usize] = true;
            self.dirty.push(v);
        }
    }

    /// `base + r * s` nearest `target` per axis, kept on the grid.
    fn steps_toward(&self, base: [i32; 3], target: [i32; 3], s: i64) -> [i32; 3] {
        std::array::from_fn(|a| {
            let (b, t) = (base[a] as i64, target[a] as i64);
            let mut r = (t - b).div_euclid(s);
            if 2 * ((t - b) - r * s) > s {
                r += 1;
            }
            let x = b + r * s;
            if x > self.quant.max() {
                r -= 1;
            } else if x < 0 {
                r += 1;
            }
            r as i32
        })
    }

    fn dist(&self, v: u32) -> f64 {
        self.quant.dequantize(self.view[v as usize]).distance(self.truep[v as usize])
    }

    /// Closes the level the current transition ends at.
    fn close_level(&mut self) {
        let Some(mut t) = self.cur.take() else { return };
        let n = self.quads;
        let s = coarse_step(self.step_full, self.quads_full, n);
        let k = t.keep;
        let [kf, gf, _] = t.fine;
        let mid: [i32; 3] = std::array::from_fn(|a| ((kf[a] as i64 + gf[a] as i64) >> 1) as i32);
        let (base, bp, r) = self.place(k, n, mid, kf, s);
        t.base = base;
        t.r = r;
        self.set_view(k, add_steps(bp, t.r, s).map(|x| x as i32));
        self.note_dev(k, n);
        let mut dirty = std::mem::take(&mut self.dirty);
        dirty.sort_unstable();
        for &v in &dirty {
            self.is_dirty[v as usize] = false;
            if v == k || !self.vert_alive[v as usize] {
                continue;
            }
            let delta = self.settle(v, n, s);
            add_move(&mut t, v, delta);
        }
        self.keep_lengths(&dirty, n, s, &mut t);
        dirty.clear();
        self.dirty = dirty;
        self.trans.push(t);
        self.push_digest();
        if n <= self.next_sample && self.survey.is_none() {
            self.sample(n);
            self.next_sample = (n as f64 * SAMPLE_RATIO) as u32;
        }
    }

    /// Starts a check of `v` at level `n`. In the first pass its true position is final for
    /// the level; the second pass reads it from the first's survey (its log keeps no
    /// positions).
    fn begin_check(&mut self, v: u32, n: u32) {
        if let Some(f) = self.future.as_ref() {
            let i = f.cur[v as usize] as usize;
            debug_assert_eq!(f.level.get(i), Some(&n), "second pass out of step at {v}");
            if let Some(&p) = f.pos.get(i) {
                self.truep[v as usize] = p;
            }
        }
    }

    /// Ends a check of `v` at level `n`: surveyed in the first pass, used up in the second.
    fn end_check(&mut self, v: u32, n: u32) {
        if let Some(sv) = self.survey.as_mut() {
            sv.vertex.push(v);
            sv.level.push(n);
            sv.pos.push(self.truep[v as usize]);
        }
        if let Some(f) = self.future.as_mut() {
            let i = f.cur[v as usize] as usize;
            f.cur[v as usize] = f.next.get(i).copied().unwrap_or(NO_CHECK);
        }
    }

    /// Places the merged vertex `k` of a collapse at level `n`: returns the base (the
    /// midpoint `mid` of the merged vertices or the kept vertex's old position `kf`), its
    /// position, and the coarse steps from it.
    fn place(&mut self, k: u32, n: u32, mid: [i32; 3], kf: [i32; 3], s: i64) -> (Base, [i32; 3], [i32; 3]) {
        if self.survey.is_some() {
            // the first pass only notes the check (its views are not kept)
            self.end_check(k, n);
            return (Base::Mid, mid, [0; 3]);
        }
        self.begin_check(k, n);
        let target = self.quant.quantize(self.truep[k as usize]);
        let d2 = |p: [i32; 3]| (0..3).map(|a| ((p[a] - target[a]) as f64).powi(2)).sum::<f64>();
        let nearest = if d2(mid) <= d2(kf) { (Base::Mid, mid) } else { (Base::Keep, kf) };
        let choice = match (self.ahead(k, mid, s), self.ahead(k, kf, s)) {
            (Some(a), Some(b)) => {
                if (b.1, -b.2) > (a.1, -a.2) {
                    (Base::Keep, kf, b.0)
                } else {
                    (Base::Mid, mid, a.0)
                }
            }
            _ => (nearest.0, nearest.1, self.steps_toward(nearest.1, target, s)),
        };
        self.end_check(k, n);
        choice
    }

    /// Checks live vertex `v` at level `n` (coarse step `s`): if it is farther than
    /// `tolerance · mu(n)` from its true position, it moves by whole coarse steps. Returns
    /// the steps (zero if it stays).
    fn settle(&mut self, v: u32, n: u32, s: i64) -> [i32; 3] {
        if self.survey.is_some() {
            self.end_check(v, n);
            return [0; 3];
        }
        self.begin_check(v, n);
        let mut delta = [0; 3];
        let q = self.quant.dequantize(self.view[v as usize]);
        if !within(q, self.truep[v as usize], self.normal_now(v), self.tol * self.mu(n)) {
            let p = self.view[v as usize];
            delta = match self.ahead(v, p, s) {
                Some((r, _, _)) => r,
                None => self.steps_toward(p, self.quant.quantize(self.truep[v as usize]), s),
            };
            if delta != [0; 3] {
                self.step_view(v, delta, s);
            }
        }
        self.note_dev(v, n);
        self.end_check(v, n);
        delta
    }

    /// Second pass: the surface normal at `v`'s current check (zero in the first pass).
    fn normal_now(&self, v: u32) -> DVec3 {
        self.future.as_ref().and_then(|f| f.coming(v).next()).map_or(DVec3::ZERO, |(_, _, m)| m)
    }

    /// Second pass, after the checks of level `n` (`checked`, and the transition's merged
    /// vertex): where an edge or a diagonal at a checked vertex is shorter in the view than
    /// `1 - SHRINK_PER_TOLERANCE · tolerance` of its true length (the two ends' offsets,
    /// each within tolerance, point at each other), its ends move to the grid points nearest
    /// their true positions, the checked end first; the elements at a vertex moved so are
    /// looked at too. Afterwards every element at a vertex that changed is long enough, or
    /// both its ends are on the grid points nearest their true positions. Moves go into `t`.
    fn keep_lengths(&mut self, checked: &[u32], n: u32, s: i64, t: &mut Trans) {
        if self.vfaces.is_empty() {
            return;
        }
        let ratio = 1.0 - SHRINK_PER_TOLERANCE * self.tol;
        if ratio <= 0.0 {
            return;
        }
        let k = t.keep;
        let short = |p: &Pass, a: u32, b: u32| {
            let lv = p.quant.dequantize(p.view[a as usize]).distance(p.quant.dequantize(p.view[b as usize]));
            lv < ratio * p.truep[a as usize].distance(p.truep[b as usize])
        };
        // vertices whose elements are looked at: the checked ones, then those moved here
        let mut work: Vec<u32> = checked.iter().copied().chain(std::iter::once(k)).collect();
        let mut i = 0;
        while let Some(&v) = work.get(i) {
            i += 1;
            if !self.vert_alive[v as usize] {
                continue;
            }
            for f in 0..self.vfaces[v as usize].len() {
                let q = self.faces[self.vfaces[v as usize][f] as usize];
                let Some(j) = q.iter().position(|&c| c == v) else { continue };
                for u in [q[(j + 1) % 4], q[(j + 2) % 4], q[(j + 3) % 4]] {
                    // each end in turn, while the element is still short (it stays so
                    // unless the first end moved)
                    if short(self, v, u) && (!self.move_to_true(v, n, s, t, &mut work) || short(self, v, u)) {
                        self.move_to_true(u, n, s, t, &mut work);
                    }
                }
            }
        }
    }

    /// Moves `x` by whole steps `s` to the grid point nearest its true position, as a move
    /// of `t` at level `n` queued on `work`; false if it is there already.
    fn move_to_true(&mut self, x: u32, n: u32, s: i64, t: &mut Trans, work: &mut Vec<u32>) -> bool {
        let p = self.view[x as usize];
        let delta = self.steps_toward(p, self.quant.quantize(self.truep[x as usize]), s);
        if delta == [0; 3] {
            return false;
        }
        self.step_view(x, delta, s);
        self.note_dev(x, n);
        add_move(t, x, delta);
        work.push(x);
        true
    }

    fn note_dev(&mut self, v: u32, n: u32) {
        let d = self.dist(v);
        self.stats.max_dev = self.stats.max_dev.max(d);
        self.stats.max_dev_rel_mu = self.stats.max_dev_rel_mu.max(d / self.mu(n));
    }

    /// Second pass: the grid point `base + r · s` that stays within tolerance of `v`'s true
    /// positions for the most of its coming checks (the current one first), and among those
    /// the one with the least sum of squared distances in radii, the part along the surface
    /// normal counted [`NORMAL_WEIGHT`] times more. "Within tolerance" here is also within
    /// [`NORMAL_TOLERANCE`] of the radius along the normal. Returns `(r, checks covered,
    /// cost)`, or `None` in the first pass or if no grid point is within tolerance of the
    /// current check.
    fn ahead(&self, v: u32, base: [i32; 3], s: i64) -> Option<([i32; 3], usize, f64)> {
        let mut coming = self.future.as_ref()?.coming(v);
        let (n0, p0, m0) = coming.next()?;
        let rad = |n: u32| self.tol * self.mu(n);
        // the grid points within the current check's radius (rounding the box's corners to
        // the nearest step keeps every step inside it)
        let (lo_r, hi_r) = {
            let a = self.quant.quantize(p0 - DVec3::splat(rad(n0)));
            let b = self.quant.quantize(p0 + DVec3::splat(rad(n0)));
            (self.steps_toward(base, a, s), self.steps_toward(base, b, s))
        };
        // squared distance in radii, the part along the surface normal weighted more (a
        // grid point off the surface shows as distance from it; one along it only moves the
        // vertex within the surface)
        let cost = |q: DVec3, p: DVec3, n: DVec3, r: f64| {
            let d = q - p;
            (d.length_squared() + NORMAL_WEIGHT * d.dot(n).powi(2)) / (r * r)
        };
        let mut cands: Vec<([i32; 3], DVec3, f64)> = Vec::new();
        for rx in lo_r[0]..=hi_r[0] {
            for ry in lo_r[1]..=hi_r[1] {
                for rz in lo_r[2]..=hi_r[2] {
                    let r = [rx, ry, rz];
                    let g = add_steps(base, r, s);
                    if g.iter().any(|&x| x < 0 || x > self.quant.max()) {
                        continue;
                    }
                    let q = self.quant.dequantize(g.map(|x| x as i32));
                    if within(q, p0, m0, rad(n0)) {
                        cands.push((r, q, cost(q, p0, m0, rad(n0))));
                    }
                }
            }
        }
        if cands.is_empty() {
            return None;
        }
        let mut covered = 1;
        for (n, p, m) in coming.take(AHEAD) {
            let r = rad(n);
            if !cands.iter().any(|c| within(c.1, p, m, r)) {
                break;
            }
            cands.retain_mut(|c| {
                c.2 += cost(c.1, p, m, r);
                within(c.1, p, m, r)
            });
            covered += 1;
        }
        let best = cands.iter().min_by(|a, b| a.2.total_cmp(&b.2).then(a.0.cmp(&b.0)))?;
        Some((best.0, covered, best.2))
    }

    /// Records the error estimate of the current level `n`: the largest distance from a
    /// full-level point to the level's surface (quads split on their shorter diagonal), and
    /// never less than the estimate of a finer level. With a sampler ([`Self::sample_to`])
    /// the level is sent there to be measured, and [`Self::fold_samples`] records it.
    fn sample(&mut self, n: u32) {
        let pts: Vec<DVec3> = self.view.iter().map(|&q| self.quant.dequantize(q)).collect();
        let mut tris = Vec::with_capacity(2 * n as usize);
        for (f, q) in self.faces.iter().enumerate() {
            if self.face_alive[f] {
                let p = q.map(|v| pts[v as usize]);
                if p[0].distance_squared(p[2]) <= p[1].distance_squared(p[3]) {
                    tris.extend([[q[0], q[1], q[2]], [q[0], q[2], q[3]]]);
                } else {
                    tris.extend([[q[0], q[1], q[3]], [q[1], q[2], q[3]]]);
                }
            }
        }
        let job = SampleJob { n, pts, tris };
        match &self.sampler {
            Some(tx) => {
                if tx.send(job).is_err() {
                    self.fail(BakeError::Internal { quads: n, detail: "the error sampler stopped".into() });
                }
            }
            None => {
                let d = job.max_distance(&self.full_pts);
                self.push_sample(n, d);
            }
        }
    }

    /// Records a level's largest distance `d` (none: the level could not be measured).
    fn push_sample(&mut self, n: u32, d: Option<f64>) {
        let Some(d) = d else { return };
        let e = self.samples.last().map_or(0.0, |s| s.1).max(d);
        match self.samples.last_mut() {
            Some(last) if last.0 == n => last.1 = e,
            _ => self.samples.push((n, e)),
        }
    }

    /// Sends the levels to measure for the error estimates to `tx` (for [`measure_samples`]
    /// on another thread) instead of measuring them in the pass.
    pub fn sample_to(&mut self, tx: std::sync::mpsc::SyncSender<SampleJob>) {
        self.sampler = Some(tx);
    }

    /// Stops sending levels to measure.
    pub fn stop_sampling(&mut self) {
        self.sampler = None;
    }

    /// The full-level points the error estimates measure.
    pub fn full_points(&self) -> &[DVec3] {
        &self.full_pts
    }

    /// Records what [`measure_samples`] measured, in the order the levels were sent: the
    /// same estimates as measuring them in the pass.
    pub fn fold_samples(&mut self, measured: Vec<(u32, Option<f64>)>) {
        for (n, d) in measured {
            self.push_sample(n, d);
        }
    }

    /// Ends the pass: closes the last level. Rotations after the last collapse (the
    /// simplifier found nothing to collapse after them) are not part of any level and are
    /// undone in the view; moves after them still count for the base level.
    pub fn finish(&mut self) {
        self.close_level();
        for rot in std::mem::take(&mut self.pending).iter().rev() {
            for &(f, before, _) in rot.faces.iter().rev() {
                self.set_face(f, before);
            }
        }
        let Some(mut last) = self.trans.pop() else { return };
        let n = self.quads;
        let s = coarse_step(self.step_full, self.quads_full, n);
        let mut dirty = std::mem::take(&mut self.dirty);
        dirty.sort_unstable();
        for &v in &dirty {
            self.is_dirty[v as usize] = false;
            if !self.vert_alive[v as usize] {
                continue;
            }
            let delta = self.settle(v, n, s);
            add_move(&mut last, v, delta);
        }
        self.keep_lengths(&dirty, n, s, &mut last);
        last.moves.retain(|m| m.1 != [0; 3]);
        self.trans.push(last);
        self.push_digest();
        if self.survey.is_none() {
            self.sample(n);
        }
    }

    fn fail(&mut self, e: BakeError) {
        if self.error.is_none() {
            self.error = Some(e);
        }
    }
}

impl OpSink for Pass {
    fn record(&mut self, r: &Record) {
        self.records += 1;
        if self.error.is_some() {
            return;
        }
        match r {
            Record::Move(m) => {
                self.stats.log_moves += 1;
                if self.vert_alive.get(m.vertex as usize) != Some(&true) {
                    return self.fail(BakeError::Internal {
                        quads: self.quads,
                        detail: format!("move of dead vertex {}", m.vertex),
                    });
                }
                self.truep[m.vertex as usize] = m.to;
                self.mark(m.vertex);
            }
            Record::Rewrite(w) => {
                self.close_level();
                let mut faces = Vec::with_capacity(w.faces.len());
                for fc in &w.faces {
                    let f = fc.face as usize;
                    if self.faces.get(f) != Some(&fc.before) || !self.face_alive[f] {
                        return self
                            .fail(BakeError::Internal { quads: self.quads, detail: format!("rewrite of face {f}") });
                    }
                    self.set_face(fc.face, fc.after);
                    faces.push((fc.face, fc.before, fc.after));
                }
                let centre = match w.kind {
                    RewriteKind::VertexRotate => {
                        let first = w.faces.first().map(|fc| fc.before).unwrap_or([u32::MAX; 4]);
                        first
                            .into_iter()
                            .find(|v| w.faces.iter().all(|fc| fc.before.contains(v) && fc.after.contains(v)))
                            .unwrap_or(u32::MAX)
                    }
                    RewriteKind::EdgeRotate(_) => u32::MAX,
                };
                if matches!(w.kind, RewriteKind::VertexRotate) && centre == u32::MAX {
                    return self.fail(BakeError::Internal {
                        quads: self.quads,
                        detail: "vertex rotation without a centre".into(),
                    });
                }
                self.pending.push(Rot { centre, faces });
            }
            Record::Collapse(c) => {
                if c.kind == crate::oplog::CollapseKind::Singlet {
                    return self.fail(BakeError::Unsupported { record: self.records - 1, what: "singlet removal" });
                }
                self.close_level();
                let f = c.face as usize;
                if self.faces.get(f) != Some(&c.corners) || !self.face_alive[f] {
                    return self
                        .fail(BakeError::Internal { quads: self.quads, detail: format!("collapse of face {f}") });
                }
                self.face_alive[f] = false;
                self.digest = self.digest.wrapping_sub(face_hash(c.face, c.corners));
                if !self.vfaces.is_empty() {
                    for &x in &c.corners {
                        self.vfaces[x as usize].retain(|&g| g != c.face);
                    }
                }
                let renamed = c.renamed.iter().map(|&g| (g, self.faces[g as usize])).collect();
                for &g in &c.renamed {
                    let mut q = self.faces[g as usize];
                    if let Some(x) = q.iter_mut().find(|x| **x == c.gone) {
                        *x = c.keep;
                    }
                    self.set_face(g, q);
                }
                if cfg!(debug_assertions) {
                    let left: Vec<usize> = (0..self.faces.len())
                        .filter(|&g| self.face_alive[g] && self.faces[g].contains(&c.gone))
                        .collect();
                    if !left.is_empty() {
                        return self.fail(BakeError::Internal {
                            quads: self.quads,
                            detail: format!(
                                "record {}: collapse of {:?} leaves faces {left:?} on vertex {}",
                                self.records - 1,
                                c.kind,
                                c.gone
                            ),
                        });
                    }
                }
                let vd = c.dangling.map_or([0; 3], |d| self.view[d as usize]);
                self.vert_alive[c.gone as usize] = false;
                self.digest = self.digest.wrapping_sub(vertex_hash(c.gone, self.view[c.gone as usize]));
                if let Some(d) = c.dangling {
                    self.vert_alive[d as usize] = false;
                    self.digest = self.digest.wrapping_sub(vertex_hash(d, self.view[d as usize]));
                }
                self.truep[c.keep as usize] = c.keep_to;
                self.mark(c.keep);
                self.quads -= 1;
                self.cur = Some(Trans {
                    rots: std::mem::take(&mut self.pending),
                    face: c.face,
                    corners: c.corners,
                    keep: c.keep,
                    gone: c.gone,
                    dangling: c.dangling,
                    fine: [self.view[c.keep as usize], self.view[c.gone as usize], vd],
                    base: Base::Mid,
                    r: [0; 3],
                    moves: Vec::new(),
                    renamed,
                });
            }
        }
    }
}

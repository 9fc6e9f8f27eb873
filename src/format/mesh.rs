//! The reader's mesh (spec §7-§8): faces as corner lists, integer positions, and per-vertex
//! lists of corners so the records can find the faces around a vertex. Refining applies a
//! record, coarsening undoes it exactly.
//!
//! Each vertex's corners sit in one small fixed-size slot (spilling to a pooled vector past
//! [`INLINE`] corners), so the corners of a vertex arrive in one cache line rather than a
//! chain of dependent list links. The order of a vertex's corners is the order of a list
//! where each newly attached corner goes first (what every lookup's "first match" means).
//!
//! No half-edge twins are kept: "the face after `c` around its vertex" is the corner of the
//! same vertex whose outgoing edge is `c`'s incoming one, found by scanning that vertex's
//! few corners. That is all the records need, and it keeps the spec's semantics (and an
//! independent reader) free of twin maintenance.

use super::error::RecordFault;
use super::records::{Form, Move, PosMode, Record, Spin, Split};

/// No corner / no vertex.
pub(crate) const NONE: u32 = u32::MAX;

/// Limits a validating pass enforces on every vertex it checks.
pub(crate) const MAX_VALENCE: usize = 512;

/// Corner `i` steps after corner `c` in the same quad.
#[inline]
const fn step(c: u32, i: u32) -> u32 {
    (c & !3) | ((c + i) & 3)
}

/// The corners of one vertex in list order with each one's outgoing and incoming neighbour,
/// gathered once so that the walks around the vertex compare in a few cache lines instead
/// of re-walking the vertex's corner list. Every lookup takes the first match in list order,
/// as a walk of the list does (the answers of [`LevelMesh::pred`] and the other list walks).
struct Fan<'a> {
    /// Corners, list order.
    c: &'a [u32],
    /// `out` of each.
    o: &'a [u32],
    /// `inn` of each.
    i: &'a [u32],
}

impl Fan<'_> {
    /// Index of the next face around the vertex after corner `j` (spec: `next_around`): the
    /// corner whose outgoing edge ends where `j`'s incoming edge starts.
    #[inline]
    fn succ(&self, j: usize) -> Option<usize> {
        let p = self.i[j];
        self.o.iter().position(|&x| x == p)
    }

    /// Index of [`LevelMesh::pred`] of corner `j`.
    #[inline]
    fn pred(&self, j: usize) -> Option<usize> {
        let p = self.o[j];
        self.i.iter().position(|&x| x == p)
    }

    /// [`LevelMesh::out_border_corner`], as an index.
    fn out_border(&self) -> Option<usize> {
        (0..self.c.len()).find(|&j| self.pred(j).is_none())
    }

    /// Index of the corner on the vertex's incoming border edge (no `succ`).
    fn in_border(&self) -> Option<usize> {
        (0..self.c.len()).find(|&j| self.succ(j).is_none())
    }

    /// [`LevelMesh::corner_with_out`].
    fn with_out(&self, w: u32) -> u32 {
        self.o.iter().position(|&x| x == w).map_or(NONE, |j| self.c[j])
    }

    /// The corner whose incoming edge starts at `w`, or `NONE`.
    fn with_inn(&self, w: u32) -> u32 {
        self.i.iter().position(|&x| x == w).map_or(NONE, |j| self.c[j])
    }
}

/// A vertex's corners with their outgoing and incoming neighbours, on the stack (the first
/// `.0` of each array; see [`LevelMesh::gather_inline`]).
type InlineFan = (usize, [u32; INLINE], [u32; INLINE], [u32; INLINE]);

/// Valences [`LevelMesh::check_fan`] checks with its scratch on the stack.
const LANES: usize = 8;

/// Corners a vertex slot holds inline.
const INLINE: usize = 7;

/// The corners of one vertex, oldest attachment first (lookups walk it backwards). With
/// `n > INLINE` the corners are in the spill vector `a[0]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(C, align(32))]
struct Slot {
    n: u32,
    a: [u32; INLINE],
}

/// The journal: the elementary changes a record made to the mesh, in the refining
/// direction, as a stream of `u32` words. It is what a reader records the first (checking)
/// time it applies a transition, so that later passes replay the transition (forward) or
/// undo it (backward) without looking anything up. Each entry starts with a word whose low
/// three bits are its kind (`J_*`) and whose upper bits, for some kinds, hold a count or a
/// coordinate; the record of a file is some 30 words per transition.
pub(crate) mod journal {
    /// `[tag | m << 3, x, c_1 .. c_m]`: corners `c_i` each went from vertex `old` to `new`
    /// with `old ^ new = x` (the same both ways).
    pub const CORNERS: u32 = 0;
    /// `[tag, v, dx, dy, dz]`: vertex `v` moved by `d` (wrapping: exact both ways).
    pub const POS: u32 = 1;
    /// `[tag | dz << 16, v, dx | dy << 16]`: [`POS`] with each offset in an `i16`.
    pub const POS16: u32 = 2;
    /// `[tag, x, y, z]`: a vertex at `p` was appended.
    pub const PUSH_VERTEX: u32 = 3;
    /// `[tag, q_0, q_1, q_2, q_3]`: face `q` was appended.
    pub const PUSH_FACE: u32 = 4;
    /// `[tag | n << 3, c_0 .. c_(n-1)]`: the faces around a vertex were un-rotated (spec
    /// §8.5, refining); the `c_j` are its corners in `next_around` order, from which the
    /// `3n` corner changes follow (see `LevelMesh::replay_rotation`).
    pub const ROTATION: u32 = 5;
    /// The count or coordinate in a tag word.
    pub const SHIFT: u32 = 3;

    /// The vertex and offset of a [`POS16`] entry.
    #[inline(always)]
    pub fn pos16(tag: u32, v: u32, dxy: u32) -> (u32, [i32; 3]) {
        (v, [(dxy as i32) << 16 >> 16, (dxy as i32) >> 16, (tag as i32) >> 16])
    }

    /// The vertex and offset of a [`POS`] entry's words after its tag.
    #[inline(always)]
    pub fn pos(w: &[u32]) -> (u32, [i32; 3]) {
        (w[0], [w[1] as i32, w[2] as i32, w[3] as i32])
    }

    /// Words of the entry starting with `tag`, or 0 for an unknown kind.
    #[inline(always)]
    pub fn len(tag: u32) -> usize {
        // per kind: fixed words, and whether the tag's upper bits count more
        const FIXED: [u8; 8] = [2, 5, 3, 4, 5, 1, 0, 0];
        const COUNTED: [u8; 8] = [1, 0, 0, 0, 0, 1, 0, 0];
        let k = (tag & 7) as usize;
        FIXED[k] as usize + COUNTED[k] as usize * (tag >> SHIFT) as usize
    }

    /// The whole entry that starts at word `at` of `changes` (none if the journal is
    /// malformed there: a zero length, or cut short).
    #[inline(always)]
    pub fn entry(changes: &[u32], at: usize) -> Option<&[u32]> {
        let n = len(changes[at]);
        changes.get(at..at + n).filter(|_| n > 0)
    }
}

/// The mesh of one level.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct LevelMesh {
    /// Four vertex ids per face.
    pub corners: Vec<u32>,
    /// Grid position of every vertex.
    pub pos: Vec<[i32; 3]>,
    /// The corners of each vertex.
    slots: Vec<Slot>,
    /// Corner lists of vertices with more than `INLINE` corners (indexed by `Slot::a[0]`).
    spill: Vec<Vec<u32>>,
    /// Unused entries of `spill` (kept with their capacity).
    spill_free: Vec<u32>,
    /// Largest grid coordinate (`2^bits - 1`).
    pub grid_max: u32,
    /// Lowest and one-past-highest vertex changed since [`Self::take_changes`].
    pub changed_v: (u32, u32),
    /// Same for faces.
    pub changed_f: (u32, u32),
    scratch: Vec<u32>,
    scratch2: Vec<u32>,
    /// Outgoing / incoming neighbour of each corner a validity check looks at.
    check_out: Vec<u32>,
    check_inn: Vec<u32>,
    rot_buf: Vec<[u32; 3]>,
    /// Per corner of a rotation's centre (list order), the index of the next one around.
    rot_next: Vec<u32>,
    /// The vertices a record's check looks at in full (see [`Self::touch_check`]).
    touched: Vec<u32>,
    /// Faces a record rewrote other than in ways that keep their corners distinct.
    touched_faces: Vec<u32>,
    /// Vertices of which a record's check looks at the valence only.
    touched_valence: Vec<u32>,
    /// A split's corners of `k` in list order (see [`Fan`]).
    fan: Vec<u32>,
    /// While `recording`, every change is appended to `journal`.
    pub recording: bool,
    /// See [`journal`].
    pub journal: Vec<u32>,
    /// Entry starts of a transition's journal, for replaying it backwards (reserved for the
    /// largest transition recorded, see [`Self::reserve_undo`]).
    undo: Vec<u32>,
    /// Corners changed by [`Self::replay`] since the corner lists were last in step, each
    /// once, with the vertex whose list holds it (`NONE`: none): a replay leaves the lists
    /// alone and [`Self::sync_lists`] brings them up to date, at a cost proportional to the
    /// corners changed, before anything reads them.
    dirty: Vec<(u32, u32)>,
    /// Per corner id, whether it is in `dirty`.
    dirty_mark: Vec<bool>,
    /// Per vertex, the last [`Self::near`] or batch check that saw it (`near_epoch`).
    near_mark: Vec<u32>,
    near_epoch: u32,
    /// A move batch's vertex ids, resolved.
    move_ids: Vec<u32>,
    /// The vertices near a batch's split.
    near_buf: Vec<u32>,
    near_corners: Vec<u32>,
}

/// The bit of a parsed move's vertex that makes the rest an index into the vertices near
/// its batch's split ([`LevelMesh::near`]) rather than an id.
pub(crate) const NEAR: u32 = 1 << 31;
/// Most vertices near a split that a move batch can name (spec §8.2).
pub(crate) const NEAR_MAX: usize = 256;
/// Most corners ring 2 of [`LevelMesh::near`] scans.
pub(crate) const NEAR_SCAN: usize = 1024;

/// Adds `n` coarse steps `s` to `p`.
#[inline]
pub(super) fn add_steps(p: [i32; 3], n: [i32; 3], s: i64) -> [i64; 3] {
    [p[0] as i64 + n[0] as i64 * s, p[1] as i64 + n[1] as i64 * s, p[2] as i64 + n[2] as i64 * s]
}

impl LevelMesh {
    /// An empty mesh on a grid of `bits` bits per axis.
    pub fn new(bits: u8) -> Self {
        LevelMesh {
            grid_max: ((1u64 << bits) - 1) as u32,
            changed_v: (u32::MAX, 0),
            changed_f: (u32::MAX, 0),
            ..Default::default()
        }
    }

    /// Live faces.
    #[inline]
    pub fn face_count(&self) -> u32 {
        (self.corners.len() / 4) as u32
    }

    /// Live vertices.
    #[inline]
    pub fn vertex_count(&self) -> u32 {
        self.pos.len() as u32
    }

    /// Corners of face `f`.
    #[inline]
    pub fn face(&self, f: u32) -> [u32; 4] {
        let i = 4 * f as usize;
        [self.corners[i], self.corners[i + 1], self.corners[i + 2], self.corners[i + 3]]
    }

    /// Reserves room for `v` vertices and `f` faces in all.
    pub fn reserve(&mut self, v: u32, f: u32) {
        let (v, f) = (v as usize, f as usize);
        self.pos.reserve(v.saturating_sub(self.pos.len()));
        self.slots.reserve(v.saturating_sub(self.slots.len()));
        self.corners.reserve((4 * f).saturating_sub(self.corners.len()));
    }

    /// Reserves the bookkeeping of replays up to `f` faces (see `dirty`), so that moving
    /// between recorded levels allocates nothing.
    pub fn reserve_replay(&mut self, f: u32) {
        let n = 4 * f as usize;
        if self.dirty_mark.len() < n {
            self.dirty_mark.resize(n, false);
        }
        self.dirty.reserve(n.saturating_sub(self.dirty.len()));
    }

    #[inline]
    fn touch_v(&mut self, v: u32) {
        self.changed_v.0 = self.changed_v.0.min(v);
        self.changed_v.1 = self.changed_v.1.max(v + 1);
    }

    #[inline]
    fn touch_f(&mut self, f: u32) {
        self.changed_f.0 = self.changed_f.0.min(f);
        self.changed_f.1 = self.changed_f.1.max(f + 1);
    }

    /// The changed vertex and face ranges since the last call, clipped to the live counts.
    pub fn take_changes(&mut self) -> (std::ops::Range<u32>, std::ops::Range<u32>) {
        let clip = |(lo, hi): (u32, u32), n: u32| {
            let hi = hi.min(n);
            if lo >= hi {
                0..0
            } else {
                lo..hi
            }
        };
        let r = (clip(self.changed_v, self.vertex_count()), clip(self.changed_f, self.face_count()));
        self.changed_v = (u32::MAX, 0);
        self.changed_f = (u32::MAX, 0);
        r
    }

    /// Marks everything changed.
    pub fn touch_all(&mut self) {
        self.changed_v = (0, self.vertex_count());
        self.changed_f = (0, self.face_count());
    }

    /// Appends a vertex.
    pub fn push_vertex(&mut self, p: [i32; 3]) -> u32 {
        if self.recording {
            self.journal.extend_from_slice(&[journal::PUSH_VERTEX, p[0] as u32, p[1] as u32, p[2] as u32]);
        }
        let v = self.pos.len() as u32;
        self.pos.push(p);
        // a replay keeps the slot of a vertex it removes (the lists are behind; see `dirty`),
        // so the vertex's slot may exist already
        if self.slots.len() < self.pos.len() {
            self.slots.push(Slot::default());
        }
        self.touch_v(v);
        v
    }

    /// Appends a face (its vertices must exist).
    pub fn push_face(&mut self, q: [u32; 4]) {
        if self.recording {
            self.journal.extend_from_slice(&[journal::PUSH_FACE, q[0], q[1], q[2], q[3]]);
        }
        let f = self.face_count();
        for (i, &v) in q.iter().enumerate() {
            let c = 4 * f + i as u32;
            self.corners.push(v);
            self.attach(c, v);
        }
        self.touch_f(f);
    }

    fn pop_face(&mut self) {
        let f = self.face_count() - 1;
        for c in (4 * f..4 * f + 4).rev() {
            self.detach(c);
        }
        self.corners.truncate(4 * f as usize);
        self.touch_f(f);
    }

    fn pop_vertex(&mut self) {
        let v = self.vertex_count() - 1;
        self.pos.pop();
        // `slots` may be longer than `pos` after a replay (see `push_vertex`); in step the
        // slots past the vertices are empty
        while self.slots.len() > v as usize {
            if let Some(s) = self.slots.pop() {
                if s.n as usize > INLINE {
                    self.unspill(s.a[0]);
                }
            }
        }
        self.touch_v(v);
    }

    /// The vertices near `k` that a version 2 move batch names by index (spec §8.2), into
    /// `out`: *ring 1* is, for each corner `c` of `k` in increasing corner id order, the
    /// vertices at corners `c + 1`, `c + 2`, `c + 3`; *ring 2* continues in the same way
    /// from each vertex of ring 1 in its order, over at most [`NEAR_SCAN`] corners in all.
    /// Each vertex is listed once, where it first appears, `k` not at all, and the list
    /// stops at [`NEAR_MAX`] vertices. This builds the list only until it is longer than
    /// `need` (a prefix of the whole).
    pub(crate) fn near(&mut self, k: u32, need: usize, out: &mut Vec<u32>) {
        out.clear();
        self.next_epoch();
        self.near_mark[k as usize] = self.near_epoch;
        // (ring 1 may stop early too: then the list is long enough, and ring 2 not begun)
        let mut budget = usize::MAX;
        self.near_ring(k, need, out, &mut budget);
        let r1 = out.len();
        let mut budget = NEAR_SCAN;
        for i in 0..r1 {
            if out.len() > need || out.len() >= NEAR_MAX || budget == 0 {
                break;
            }
            self.near_ring(out[i], need, out, &mut budget);
        }
    }

    /// A fresh `near_epoch`, with a mark for every vertex.
    fn next_epoch(&mut self) {
        if self.near_mark.len() < self.pos.len() {
            self.near_mark.resize(self.pos.len(), 0);
        }
        self.near_epoch = self.near_epoch.wrapping_add(1);
        if self.near_epoch == 0 {
            self.near_mark.iter_mut().for_each(|m| *m = 0);
            self.near_epoch = 1;
        }
    }

    /// Appends the unmarked vertices of `u`'s faces to `out` (see [`Self::near`]), over at
    /// most `budget` of its corners, stopping once `out` is longer than `need`.
    #[inline]
    fn near_ring(&mut self, u: u32, need: usize, out: &mut Vec<u32>, budget: &mut usize) {
        let l = self.list(u);
        if l.len() > 8 {
            self.near_ring_long(u, need, out, budget);
        } else {
            let mut cs = [u32::MAX; 8];
            cs[..l.len()].copy_from_slice(l);
            let n = l.len();
            cs[..n].sort_unstable();
            self.near_corners_in(&cs[..n], need, out, budget);
        }
    }

    #[cold]
    fn near_ring_long(&mut self, u: u32, need: usize, out: &mut Vec<u32>, budget: &mut usize) {
        let mut cs = std::mem::take(&mut self.near_corners);
        cs.clear();
        cs.extend_from_slice(self.list(u));
        cs.sort_unstable();
        self.near_corners_in(&cs, need, out, budget);
        self.near_corners = cs;
    }

    /// [`Self::near_corner`] for each of the sorted corners `cs` while `out` is not longer
    /// than `need` and the budget lasts.
    #[inline(always)]
    fn near_corners_in(&mut self, cs: &[u32], need: usize, out: &mut Vec<u32>, budget: &mut usize) {
        for &c in cs {
            if out.len() > need || !self.near_corner(c, out, budget) {
                break;
            }
        }
    }

    /// [`Self::near_ring`] for one corner; false once the budget is spent.
    #[inline(always)]
    fn near_corner(&mut self, c: u32, out: &mut Vec<u32>, budget: &mut usize) -> bool {
        if *budget == 0 {
            return false;
        }
        *budget -= 1;
        for j in 1..4 {
            let w = self.corners[step(c, j) as usize];
            let m = &mut self.near_mark[w as usize];
            if *m != self.near_epoch && out.len() < NEAR_MAX {
                *m = self.near_epoch;
                out.push(w);
            }
        }
        true
    }

    /// The corners of `v`, oldest first (list order is the reverse).
    #[inline]
    fn list(&self, v: u32) -> &[u32] {
        debug_assert!(self.dirty.is_empty(), "corner lists read before sync_lists");
        let s = &self.slots[v as usize];
        if s.n as usize <= INLINE {
            &s.a[..s.n as usize]
        } else {
            &self.spill[s.a[0] as usize]
        }
    }

    /// The corners of `v` in list order (most recently attached first).
    #[inline]
    fn around(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        self.list(v).iter().rev().copied()
    }

    /// Returns spill entry `i` to the pool.
    fn unspill(&mut self, i: u32) {
        self.spill[i as usize].clear();
        self.spill_free.push(i);
    }

    #[inline]
    fn attach(&mut self, c: u32, v: u32) {
        self.corners[c as usize] = v;
        self.list_push(v, c);
    }

    /// Adds `c` to `v`'s corners (first in list order).
    #[inline]
    fn list_push(&mut self, v: u32, c: u32) {
        let s = &mut self.slots[v as usize];
        let n = s.n as usize;
        if n < INLINE {
            s.a[n] = c;
        } else if n == INLINE {
            self.attach_spill(c, v);
            return;
        } else {
            self.spill[s.a[0] as usize].push(c);
        }
        s.n += 1;
    }

    #[cold]
    fn attach_spill(&mut self, c: u32, v: u32) {
        let i = match self.spill_free.pop() {
            Some(i) => i,
            None => {
                self.spill.push(Vec::new());
                (self.spill.len() - 1) as u32
            }
        };
        let s = &mut self.slots[v as usize];
        let l = &mut self.spill[i as usize];
        l.extend_from_slice(&s.a);
        l.push(c);
        s.a[0] = i;
        s.n += 1;
    }

    #[inline]
    fn detach(&mut self, c: u32) {
        self.list_remove(self.corners[c as usize], c);
    }

    /// Replaces corner `from` of `v` by `to` in place (`to` takes `from`'s place in the list
    /// order); false if `v` has no corner `from`.
    #[inline]
    fn list_rename(&mut self, v: u32, from: u32, to: u32) -> bool {
        let s = &mut self.slots[v as usize];
        let l = if s.n as usize <= INLINE { &mut s.a[..s.n as usize] } else { &mut self.spill[s.a[0] as usize][..] };
        match l.iter_mut().rev().find(|x| **x == from) {
            Some(x) => {
                *x = to;
                true
            }
            None => false,
        }
    }

    /// Sets the corners of face `f` to `new`, moving each changed corner between the
    /// vertices' corner lists; a vertex that keeps a place in the face but at another
    /// corner has its entry renamed in place rather than removed and added again.
    fn reface(&mut self, f: u32, new: [u32; 4]) {
        let b = 4 * f;
        let old = self.face(f);
        let mut done = [false; 4];
        for i in 0..4 {
            let w = new[i];
            if old[i] == w {
                continue;
            }
            let from = (0..4).find(|&j| j != i && !done[j] && old[j] == w && new[j] != w);
            match from {
                Some(j) if self.list_rename(w, b + j as u32, b + i as u32) => done[j] = true,
                _ => self.list_push(w, b + i as u32),
            }
        }
        for j in 0..4 {
            if old[j] != new[j] {
                if !done[j] {
                    self.list_remove(old[j], b + j as u32);
                }
                if self.recording {
                    self.journal.extend_from_slice(&[
                        journal::CORNERS | 1 << journal::SHIFT,
                        old[j] ^ new[j],
                        b + j as u32,
                    ]);
                }
            }
        }
        self.corners[b as usize..b as usize + 4].copy_from_slice(&new);
        self.touch_f(f);
    }

    /// Removes `c` from `v`'s corners (keeping the others' order).
    #[inline]
    fn list_remove(&mut self, v: u32, c: u32) {
        let s = &mut self.slots[v as usize];
        let n = s.n as usize;
        if n <= INLINE {
            // shift the corners after `c` down by one (a plain loop: these are a few words)
            let mut carry = NONE;
            for j in (0..n).rev() {
                let x = s.a[j];
                s.a[j] = carry;
                if x == c {
                    s.n -= 1;
                    return;
                }
                carry = x;
            }
            // not found: undo the shift (cannot happen while every corner is in its list)
            for j in (1..n).rev() {
                s.a[j] = s.a[j - 1];
            }
            s.a[0] = carry;
        } else {
            self.detach_spill(c, v);
        }
    }

    #[cold]
    fn detach_spill(&mut self, c: u32, v: u32) {
        let s = &mut self.slots[v as usize];
        let i = s.a[0];
        let l = &mut self.spill[i as usize];
        if let Some(j) = l.iter().rposition(|&x| x == c) {
            l.remove(j);
            s.n -= 1;
            if s.n as usize == INLINE {
                s.a.copy_from_slice(&l[..INLINE]);
                self.unspill(i);
            }
        }
    }

    #[inline]
    fn set_corner(&mut self, c: u32, v: u32) {
        if self.recording {
            self.journal.extend_from_slice(&[journal::CORNERS | 1 << journal::SHIFT, self.corners[c as usize] ^ v, c]);
        }
        self.set_corner_unrecorded(c, v);
    }

    /// [`Self::set_corner`] without the journal.
    #[inline]
    fn set_corner_unrecorded(&mut self, c: u32, v: u32) {
        self.detach(c);
        self.attach(c, v);
        self.touch_f(c / 4);
    }

    /// Vertex after corner `c` in its face (the end of `c`'s outgoing edge).
    #[inline]
    fn out(&self, c: u32) -> u32 {
        self.corners[step(c, 1) as usize]
    }

    /// Vertex before corner `c` (the start of its incoming edge).
    #[inline]
    fn inn(&self, c: u32) -> u32 {
        self.corners[step(c, 3) as usize]
    }

    /// Corners of `v` into `buf` (list order), at most `MAX_VALENCE + 1`.
    fn corners_of(&self, v: u32, buf: &mut Vec<u32>) {
        buf.clear();
        buf.extend(self.around(v).take(MAX_VALENCE + 1));
    }

    /// Corners of `v` into `cs` as [`Self::corners_of`] does, and their outgoing and incoming
    /// neighbours into `o` and `i`.
    fn gather(&self, v: u32, cs: &mut Vec<u32>, o: &mut Vec<u32>, i: &mut Vec<u32>) {
        self.corners_of(v, cs);
        o.clear();
        i.clear();
        o.extend(cs.iter().map(|&c| self.out(c)));
        i.extend(cs.iter().map(|&c| self.inn(c)));
    }

    /// The corner whose incoming edge starts where `c`'s outgoing edge ends (`prev_around`).
    #[inline]
    fn pred(&self, c: u32) -> u32 {
        let v = self.corners[c as usize];
        let p = self.out(c);
        self.around(v).find(|&x| self.inn(x) == p).unwrap_or(NONE)
    }

    /// Number of corners (faces) of `v`.
    pub fn corners_of_count(&self, v: u32) -> u32 {
        self.slots[v as usize].n
    }

    /// The corner of `v` whose outgoing edge ends at `w`, or `NONE`.
    pub fn corner_with_out(&self, v: u32, w: u32) -> u32 {
        self.around(v).find(|&c| self.out(c) == w).unwrap_or(NONE)
    }

    /// The corner of `v` on its outgoing border edge, or `NONE`.
    pub fn out_border_corner(&self, v: u32) -> u32 {
        self.around(v).find(|&c| self.pred(c) == NONE).unwrap_or(NONE)
    }

    /// How many corners of `v` have a lower index than `c` (its face's rank around `v`).
    pub fn corner_rank(&self, v: u32, c: u32) -> u32 {
        self.list(v).iter().map(|&x| (x < c) as u32).sum()
    }

    /// [`Self::split_fan`] for the encoder.
    pub fn split_fan_pub(&mut self, s: &Split) -> Result<(u32, u32, u32, u32), RecordFault> {
        self.split_fan(s)
    }

    /// [`Self::predict_k`] for the encoder.
    pub fn predict_k_pub(&self, x: u32, z: u32, fallback: [i64; 3]) -> [i64; 3] {
        self.predict_k(x, z, fallback)
    }

    #[inline]
    fn p64(&self, v: u32) -> [i64; 3] {
        let p = self.pos[v as usize];
        [p[0] as i64, p[1] as i64, p[2] as i64]
    }

    fn on_grid(&self, v: u32, p: [i64; 3]) -> Result<[i32; 3], RecordFault> {
        for x in p {
            if x < 0 || x > self.grid_max as i64 {
                return Err(RecordFault::OffGrid { vertex: v, value: x, max: self.grid_max });
            }
        }
        Ok([p[0] as i32, p[1] as i32, p[2] as i32])
    }

    fn check_vertex_id(&self, v: u32) -> Result<(), RecordFault> {
        if v >= self.vertex_count() {
            return Err(RecordFault::NoSuchVertex { vertex: v, count: self.vertex_count() });
        }
        Ok(())
    }

    /// Applies the moves forward (`sign` 1, refining) or backward (-1) with coarse step `s`;
    /// all or nothing.
    pub fn apply_moves(&mut self, moves: &[Move], k: u32, s: i64, sign: i64) -> Result<(), RecordFault> {
        if self.recording {
            // at most five journal words each
            self.journal.reserve(5 * moves.len());
        }
        // version 2 names vertices near `k` first, by index (then `k` is valid: the
        // batch's split follows it, or, coarsening, has just been undone)
        let near = moves.first().is_some_and(|m| m.v & NEAR != 0);
        let mut ids = std::mem::take(&mut self.move_ids);
        if near {
            if let Err(e) = self.resolve(moves, k, &mut ids) {
                self.move_ids = ids;
                return Err(e);
            }
        }
        // one pass; a refused move undoes the ones before it, newest first (exact)
        let id = |ids: &[u32], j: usize| if near { ids[j] } else { moves[j].v };
        let mut result = Ok(());
        for (j, m) in moves.iter().enumerate() {
            let v = id(&ids, j);
            match self.check_vertex_id(v).and_then(|()| self.on_grid(v, self.moved(v, m, s, sign))) {
                Ok(p) => {
                    self.set_pos(v, p);
                    self.touch_v(v);
                }
                Err(e) => {
                    for (i, m) in moves[..j].iter().enumerate().rev() {
                        let v = id(&ids, i);
                        let p = self.moved(v, m, s, -sign);
                        self.pos[v as usize] = [p[0] as i32, p[1] as i32, p[2] as i32];
                    }
                    result = Err(e);
                    break;
                }
            }
        }
        self.move_ids = ids;
        result
    }

    /// The vertex ids of a version 2 batch at split `k` (spec §8.2): near indices looked up
    /// in [`Self::near`] (ring 2 only when an index is past ring 1), and no vertex twice.
    fn resolve(&mut self, moves: &[Move], k: u32, ids: &mut Vec<u32>) -> Result<(), RecordFault> {
        self.check_vertex_id(k)?;
        ids.clear();
        let mut near = std::mem::take(&mut self.near_buf);
        // near indices increase: the last near one is the largest
        let last = moves.iter().take_while(|m| m.v & NEAR != 0).last().map_or(0, |m| m.v & !NEAR);
        self.near(k, last as usize, &mut near);
        let mut fault = None;
        for m in moves {
            if m.v & NEAR == 0 {
                ids.push(m.v);
            } else if let Some(&v) = near.get((m.v & !NEAR) as usize) {
                ids.push(v);
            } else {
                fault = Some(RecordFault::NoSuchNear { vertex: k, index: m.v & !NEAR, count: near.len() as u32 });
                break;
            }
        }
        self.near_buf = near;
        if let Some(f) = fault {
            return Err(f);
        }
        // distinct: the near ones are (increasing indices), the far ones are (increasing
        // ids); a far one must not be a near one
        if moves.last().is_some_and(|m| m.v & NEAR != 0) {
            return Ok(());
        }
        self.next_epoch();
        let e = self.near_epoch;
        for &v in ids.iter() {
            // (an id past the vertices is refused when its move is applied)
            if let Some(m) = self.near_mark.get_mut(v as usize) {
                if *m == e {
                    return Err(RecordFault::RepeatedMove { vertex: v });
                }
                *m = e;
            }
        }
        Ok(())
    }

    #[inline]
    fn moved(&self, v: u32, m: &Move, s: i64, sign: i64) -> [i64; 3] {
        let p = self.p64(v);
        std::array::from_fn(|a| p[a] + m.delta[a] as i64 * sign * s)
    }

    /// The faces of a split: fills `scratch` with the corners of `k` that move to the new
    /// vertex and returns `(b, d, x, z)`: the new face's side corners (`NONE`: a new dangling
    /// vertex) and the corners of `k` across the edges `k-b` and `k-d` (`NONE`: none).
    fn split_fan(&mut self, s: &Split) -> Result<(u32, u32, u32, u32), RecordFault> {
        let k = s.k;
        self.check_vertex_id(k)?;
        let mut cs = std::mem::take(&mut self.scratch);
        if let Some((n, c, o, i)) = self.gather_inline(k) {
            // the usual few corners, on the stack
            let r = self.split_fan_in(s, &Fan { c: &c[..n], o: &o[..n], i: &i[..n] }, &mut cs, n as u32);
            self.scratch = cs;
            return r;
        }
        let mut lst = std::mem::take(&mut self.fan);
        let (mut o, mut i) = (std::mem::take(&mut self.check_out), std::mem::take(&mut self.check_inn));
        self.gather(k, &mut lst, &mut o, &mut i);
        let val = lst.len() as u32;
        let r = self.split_fan_in(s, &Fan { c: &lst, o: &o, i: &i }, &mut cs, val);
        self.scratch = cs;
        self.fan = lst;
        (self.check_out, self.check_inn) = (o, i);
        r
    }

    fn split_fan_in(
        &self,
        s: &Split,
        fan: &Fan,
        cs: &mut Vec<u32>,
        val: u32,
    ) -> Result<(u32, u32, u32, u32), RecordFault> {
        let k = s.k;
        if val as usize > MAX_VALENCE {
            return Err(RecordFault::Valence { vertex: k, valence: val, limit: MAX_VALENCE as u32 });
        }
        let bad_fan = |index, count| RecordFault::BadFan { vertex: k, faces: val, index, count };
        let out_border_i = || fan.out_border();
        let out_border = || fan.out_border().map(|j| fan.c[j]);
        let in_border = || fan.in_border().map(|j| fan.c[j]);
        let (start, count) = match s.form {
            Form::FaceCount => {
                let (j, n) = (s.sel / (val + 1), s.sel % (val + 1));
                if j >= val || n == 0 {
                    return Err(bad_fan(j, n));
                }
                (j, Some(n))
            }
            Form::BorderCount => {
                if (s.sel == 0 && s.side_exists) || s.sel > val {
                    return Err(bad_fan(0, s.sel));
                }
                if s.sel == 0 {
                    // no face moves: the new quad hangs on `k`'s outgoing border edge
                    let co = out_border().ok_or(RecordFault::Border { vertex: k })?;
                    cs.clear();
                    return Ok((NONE, self.out(co), NONE, co));
                }
                (u32::MAX, Some(s.sel))
            }
            Form::FaceBorder => {
                if s.sel > val || (s.sel == val && s.side_exists) {
                    return Err(bad_fan(s.sel, 0));
                }
                if s.sel == val {
                    // no face moves: the new quad hangs on `k`'s incoming border edge
                    let ci = in_border().ok_or(RecordFault::Border { vertex: k })?;
                    cs.clear();
                    return Ok((self.inn(ci), NONE, ci, NONE));
                }
                (s.sel, None)
            }
            Form::Gap => {
                let (Some(ci), Some(co)) = (in_border(), out_border()) else {
                    return Err(RecordFault::Border { vertex: k });
                };
                let (b, d) = (self.inn(ci), self.out(co));
                if b == d {
                    return Err(RecordFault::RepeatedCorner { face: NONE, vertex: b });
                }
                cs.clear();
                return Ok((b, d, ci, co));
            }
        };
        let first_i = if start == u32::MAX {
            out_border_i().ok_or(RecordFault::Border { vertex: k })?
        } else {
            // the `start`-th corner in index order: the one with `start` corners below it
            // (the corners are distinct)
            let rank = |c: u32| fan.c.iter().filter(|&&x| x < c).count();
            fan.c.iter().position(|&c| rank(c) == start as usize).ok_or_else(|| bad_fan(start, 0))?
        };
        let first = fan.c[first_i];
        cs.clear();
        cs.push(first);
        let mut last_i = first_i;
        let mut wrapped = false;
        loop {
            if count.is_some_and(|n| cs.len() as u32 == n) {
                break;
            }
            let mut c_i = fan.succ(last_i);
            if c_i.is_none() {
                if count.is_none() {
                    break;
                }
                // A face-count walk that reaches `k`'s incoming border edge continues at its
                // face on the outgoing border edge, once: the fan of a border vertex that
                // was merged with an interior one is the two ends of the chain (spec §8.3).
                if s.form != Form::FaceCount || wrapped {
                    return Err(RecordFault::BadWalk { vertex: k });
                }
                wrapped = true;
                c_i = Some(out_border_i().ok_or(RecordFault::BadWalk { vertex: k })?);
            }
            let Some(c_i) = c_i else { return Err(RecordFault::BadWalk { vertex: k }) };
            if c_i == first_i || cs.len() as u32 >= val {
                return Err(RecordFault::BadWalk { vertex: k });
            }
            cs.push(fan.c[c_i]);
            last_i = c_i;
        }
        let last = fan.c[last_i];
        let side = |c: Option<u32>| c.ok_or(RecordFault::Border { vertex: k });
        let b = match (s.form, s.side_exists) {
            (Form::BorderCount, false) => NONE,
            (Form::BorderCount, true) => self.inn(side(in_border())?),
            _ => self.out(first),
        };
        let d = match (s.form, s.side_exists) {
            (Form::FaceBorder, false) => NONE,
            (Form::FaceBorder, true) => self.out(side(out_border())?),
            _ => self.inn(last),
        };
        if b == d || b == k || d == k {
            return Err(RecordFault::RepeatedCorner { face: NONE, vertex: b });
        }
        let x = if b == NONE { NONE } else { fan.with_inn(b) };
        let z = if d == NONE { NONE } else { fan.with_out(d) };
        Ok((b, d, x, z))
    }

    /// The parallelogram prediction of `k` from the faces of corners `x` (across `k-b`) and
    /// `z` (across `k-d`), their floor-average when both exist, `fallback` when neither.
    fn predict_k(&self, x: u32, z: u32, fallback: [i64; 3]) -> [i64; 3] {
        let para = |c: u32, i: u32, j: u32, o: u32| {
            let (a, b, m) = (
                self.p64(self.corners[step(c, i) as usize]),
                self.p64(self.corners[step(c, j) as usize]),
                self.p64(self.corners[step(c, o) as usize]),
            );
            [a[0] + b[0] - m[0], a[1] + b[1] - m[1], a[2] + b[2] - m[2]]
        };
        match (x != NONE, z != NONE) {
            (true, true) => {
                let (p, q) = (para(x, 3, 1, 2), para(z, 1, 3, 2));
                [(p[0] + q[0]).div_euclid(2), (p[1] + q[1]).div_euclid(2), (p[2] + q[2]).div_euclid(2)]
            }
            (true, false) => para(x, 3, 1, 2),
            (false, true) => para(z, 1, 3, 2),
            (false, false) => fallback,
        }
    }

    /// Refines by the split `s` at coarse quad count `n` with coarse step `step_n`.
    /// `validate` checks that the result is a valid quad mesh around the split.
    pub fn split(&mut self, s: &Split, step_n: i64, validate: bool) -> Result<(), RecordFault> {
        let (b, d, x, z) = self.split_fan(s)?;
        let k = s.k;
        let kc = self.pos[k as usize];
        let base = add_steps(kc, [-s.r[0], -s.r[1], -s.r[2]], step_n);
        let vnew = self.vertex_count();
        let dang = if s.dangling() { vnew + 1 } else { NONE };
        let (kf, vf) = match s.mode {
            PosMode::Mid => {
                let kf = self.predict_k(x, z, base);
                let kf = [kf[0] + s.res[0] as i64, kf[1] + s.res[1] as i64, kf[2] + s.res[2] as i64];
                let par = |a: usize| ((s.parity >> a) & 1) as i64;
                let vf = [2 * base[0] + par(0) - kf[0], 2 * base[1] + par(1) - kf[1], 2 * base[2] + par(2) - kf[2]];
                (kf, vf)
            }
            PosMode::Keep | PosMode::KeepMid => {
                let kf = base;
                let pred = match (b, d) {
                    (NONE, _) | (_, NONE) => kf,
                    _ => {
                        let (pb, pd) = (self.p64(b), self.p64(d));
                        if s.mode == PosMode::Keep {
                            [pb[0] + pd[0] - kf[0], pb[1] + pd[1] - kf[1], pb[2] + pd[2] - kf[2]]
                        } else {
                            [
                                (pb[0] + pd[0]).div_euclid(2),
                                (pb[1] + pd[1]).div_euclid(2),
                                (pb[2] + pd[2]).div_euclid(2),
                            ]
                        }
                    }
                };
                (kf, [pred[0] + s.res[0] as i64, pred[1] + s.res[1] as i64, pred[2] + s.res[2] as i64])
            }
        };
        let kf = self.on_grid(k, kf)?;
        let vf = self.on_grid(vnew, vf)?;
        let dp = if dang != NONE {
            // the dangling corner completes the parallelogram of the new face
            let other = if b == NONE { self.p64(d) } else { self.p64(b) };
            let (pk, pv) = ([kf[0] as i64, kf[1] as i64, kf[2] as i64], [vf[0] as i64, vf[1] as i64, vf[2] as i64]);
            let p = [
                pk[0] + pv[0] - other[0] + s.dres[0] as i64,
                pk[1] + pv[1] - other[1] + s.dres[1] as i64,
                pk[2] + pv[2] - other[2] + s.dres[2] as i64,
            ];
            Some(self.on_grid(dang, p)?)
        } else {
            None
        };
        // topology
        let moved = std::mem::take(&mut self.scratch);
        self.push_vertex(vf);
        if let Some(p) = dp {
            self.push_vertex(p);
        }
        if self.recording && !moved.is_empty() {
            // one entry: every moved corner goes from `k` to the new vertex
            self.journal.push(journal::CORNERS | (moved.len() as u32) << journal::SHIFT);
            self.journal.push(k ^ vnew);
            self.journal.extend_from_slice(&moved);
            debug_assert!(moved.iter().all(|&c| self.corners[c as usize] == k));
        }
        for &c in &moved {
            self.set_corner_unrecorded(c, vnew);
        }
        let (b, d) = (if b == NONE { dang } else { b }, if d == NONE { dang } else { d });
        let q = [k, b, vnew, d];
        let r = s.rot as usize;
        self.push_face([q[r], q[(r + 1) % 4], q[(r + 2) % 4], q[(r + 3) % 4]]);
        self.set_pos(k, kf);
        self.touch_v(k);
        if validate {
            // Which vertices a split can make invalid (spec §12.3). The mesh before it is
            // valid (the base is checked whole and every record after it checked), and
            // validity (§12.1) is a property of each vertex's corners, their faces, and
            // their faces' neighbour vertices. Let `W` be the walk (the corners renamed
            // from `k` to the new `w`) and `q = (k, b, w, d)` the new face (with the new
            // dangling `g` for a missing side). For a vertex `u` not in `q`:
            //
            // - `u` gains no corner and loses none: only corners of `k` change vertex and
            //   the new face's corners are `q`. Its valence (at most 512, at least 1) and
            //   the set of its faces are as before.
            // - No face of `u` repeats a vertex: its faces are unchanged, or walk faces in
            //   which `k` became `w`, a new vertex only in walk faces and the new face,
            //   and each walk face held `k` once.
            // - What can change is its neighbours: where `u` is `out(c)` or `in(c)` of a
            //   walk corner `c`, one of its outgoing or incoming neighbours goes from `k`
            //   to `w`. Draw each corner of `u` as an arc from its outgoing to its
            //   incoming neighbour: `u` is valid exactly when those arcs have distinct
            //   tails and distinct heads and form one path or one cycle (`next_around`
            //   follows the arcs). Renaming the vertex `k` of the arcs keeps all of that
            //   unless the two arcs through `k` (one ending, one starting there) are
            //   renamed differently: `u` is a neighbour of `k` along an edge `k - u` with
            //   one face in `W` and the other not. `W` is a chain of `k`'s fan
            //   (`next_around` from `first`; a FaceCount walk that wraps does so across
            //   `k`'s border, where no edge has two faces), so that edge is the outgoing
            //   edge of `first` (`u = out(first)`, with `prev_around(first)` outside `W`)
            //   or the incoming edge of `last` (`u = in(last)`, `next_around(last)`
            //   outside `W`). Where such a face exists the form is FaceCount, FaceBorder
            //   (at `first`) or BorderCount (at `last`: BorderCount starts on the border,
            //   FaceBorder ends there), and then `u` is `b = out(first)` or
            //   `d = in(last)` (§8.3): in `q`. An empty walk (Gap, and the dangling forms
            //   with no face moving) renames nothing, a full walk around an interior `k`
            //   has no such edge (and is refused anyway: there `b = d`).
            //
            // So a vertex not in `q` stays valid. Those in `q` change in ways that keep
            // their arcs one path or one cycle (below; the arcs of the new face are, with
            // the rotation `rot` not mattering, `b -> d` at `k`, `w -> k` at `b`,
            // `d -> b` at `w` and `k -> w` at `d`), so all a split needs checked is their
            // corner counts (one more for `b`, `w`, `d`; one more for `k` unless faces
            // move). Write `k`'s fan as the chain or cycle `c_0, c_1, ..` of `next_around`
            // (a border chain from the out-border `co` to the in-border corner `ci`),
            // whose arcs run `out(c_0) -> in(c_0) = out(c_1) -> ..`; the walk is a run of
            // it from `b = out(first)` to `d = in(last)` (for the FaceCount forms; across
            // `k`'s border gap if it wraps), or the chain's end from `co` or to `ci`.
            //
            // - `k`: the walk's run of arcs, from `b` to `d`, is replaced by `b -> d`. For
            //   a border side `b = in(ci)` (`d = out(co)`), or the new `g`, the new arc
            //   instead extends `k`'s path at its end (start); `in(ci)` is no `out` of `k`
            //   (it would give `ci` a `next_around`), nor `out(co)` an `in`. One path or
            //   cycle again, the tails and heads distinct.
            // - `w`: the walk's run (or its two pieces, if it wraps across the gap) plus
            //   `d -> b`: a cycle, or one path when the walk starts at `co` or ends at
            //   `ci` (then `b` or `d` is `g`, or new among the run's vertices as above).
            // - `b = out(first)`: its arc `x -> k` in `first`'s face becomes `x -> w` and
            //   the new `w -> k` follows: an arc subdivided at the new `w`. For a border
            //   side `b = in(ci)` (face not moved), `w -> k` starts its path, which began
            //   at `k` (`b` has no arc into `k`, which would be an edge `k -> b` of `k`).
            //   The new `g` has the one arc `w -> k`.
            // - `d = in(last)`: likewise `k -> z` becomes `k -> w -> z`; for a border
            //   side `d = out(co)` its path, which ended at `k`, gains `k -> w`.
            //
            // (`b` and `d` keep their other arcs: `b` is in no other moved face next to
            // `k`, the outgoing and incoming neighbours of `k` being distinct and the walk
            // not covering `k`'s cycle, as then `b = d`.) No face needs its corners checked
            // either: the new one has distinct corners (`b != d`, neither is `k`:
            // `split_fan`; `w` and `g` are new), and the moved faces only have `k`
            // replaced by the new `w`.
            //
            // With `then_rotate`, the rotation follows a level valid but for these counts,
            // from which `rotate_vertex` argues (and adds `k`'s own check); the counts are
            // checked after it.
            for w in q {
                self.touched_valence.push(w);
            }
        }
        self.scratch = moved;
        if s.then_rotate {
            if let Err(e) = self.rotate_vertex(k, false, validate) {
                let plain = Split { then_rotate: false, ..*s };
                self.collapse(&plain, step_n)?;
                return Err(e);
            }
        }
        Ok(())
    }

    /// Coarsens by undoing the split `s` (the mesh must be the one `s` produced) at coarse
    /// quad count `n` with step `step_n`.
    pub fn collapse(&mut self, s: &Split, step_n: i64) -> Result<(), RecordFault> {
        let k = s.k;
        if s.then_rotate {
            self.rotate_vertex(k, true, false)?;
        }
        let f = self.face_count() - 1;
        let vnew = self.vertex_count() - 1 - s.dangling() as u32;
        let mut cs = std::mem::take(&mut self.scratch);
        self.corners_of(vnew, &mut cs);
        for &c in &cs {
            if c / 4 != f {
                self.set_corner(c, k);
            }
        }
        self.scratch = cs;
        let (kf, vf) = (self.p64(k), self.p64(vnew));
        let base = match s.mode {
            PosMode::Mid => [(kf[0] + vf[0]) >> 1, (kf[1] + vf[1]) >> 1, (kf[2] + vf[2]) >> 1],
            _ => kf,
        };
        let kc = [base[0] + s.r[0] as i64 * step_n, base[1] + s.r[1] as i64 * step_n, base[2] + s.r[2] as i64 * step_n];
        self.pop_face();
        if s.dangling() {
            self.pop_vertex();
        }
        self.pop_vertex();
        self.pos[k as usize] = [kc[0] as i32, kc[1] as i32, kc[2] as i32];
        self.touch_v(k);
        Ok(())
    }

    /// Rotates (`forward`, coarsening) or un-rotates (refining) the faces around interior
    /// vertex `v` (spec §8.5).
    pub fn rotate_vertex(&mut self, v: u32, forward: bool, validate: bool) -> Result<(), RecordFault> {
        self.check_vertex_id(v)?;
        if let Some((n, cs, o, i)) = self.gather_inline(v) {
            // the usual few corners: everything on the stack
            let (mut new, mut next) = ([[NONE; 3]; INLINE], [0u32; INLINE]);
            let fan = Fan { c: &cs[..n], o: &o[..n], i: &i[..n] };
            self.rotation_plan(v, &fan, forward, &mut new[..n], &mut next[..n])?;
            self.rotation_apply(v, &cs[..n], &new[..n], &next[..n], forward, validate);
            return Ok(());
        }
        let mut cs = std::mem::take(&mut self.scratch2);
        let (mut o, mut i) = (std::mem::take(&mut self.check_out), std::mem::take(&mut self.check_inn));
        self.gather(v, &mut cs, &mut o, &mut i);
        if cs.len() > MAX_VALENCE {
            (self.check_out, self.check_inn) = (o, i);
            self.scratch2 = cs;
            return Err(RecordFault::Valence {
                vertex: v,
                valence: cs_len_u32(MAX_VALENCE + 1),
                limit: MAX_VALENCE as u32,
            });
        }
        let (mut new, mut next) = (std::mem::take(&mut self.rot_buf), std::mem::take(&mut self.rot_next));
        new.clear();
        new.resize(cs.len(), [NONE; 3]);
        next.clear();
        next.resize(cs.len(), 0);
        let r = self.rotation_plan(v, &Fan { c: &cs, o: &o, i: &i }, forward, &mut new, &mut next);
        (self.check_out, self.check_inn) = (o, i);
        if r.is_ok() {
            self.rotation_apply(v, &cs, &new, &next, forward, validate);
        }
        self.scratch2 = cs;
        self.rot_buf = new;
        self.rot_next = next;
        r
    }

    /// The corners of `v` in list order with their outgoing and incoming neighbours (as
    /// [`Self::gather`]), on the stack: `None` if `v` has more than `INLINE` corners.
    #[inline]
    fn gather_inline(&self, v: u32) -> Option<InlineFan> {
        debug_assert!(self.dirty.is_empty(), "corner lists read before sync_lists");
        let s = self.slots.get(v as usize)?;
        let n = s.n as usize;
        if n > INLINE {
            return None;
        }
        let (mut c, mut o, mut i) = ([NONE; INLINE], [NONE; INLINE], [NONE; INLINE]);
        for j in 0..n {
            let x = s.a[n - 1 - j];
            c[j] = x;
            o[j] = self.corners[step(x, 1) as usize];
            i[j] = self.corners[step(x, 3) as usize];
        }
        Some((n, c, o, i))
    }

    /// The new corners (+1, +2, +3 from `v`) of each face of a rotation around `v`, from the
    /// old state, and for each corner the index of the face it takes its far corner from
    /// (`next_around` un-rotating, `prev_around` rotating).
    fn rotation_plan(
        &self,
        v: u32,
        fan: &Fan,
        forward: bool,
        new: &mut [[u32; 3]],
        next: &mut [u32],
    ) -> Result<(), RecordFault> {
        for (j, &c) in fan.c.iter().enumerate() {
            let g = if forward { fan.pred(j) } else { fan.succ(j) };
            let Some(gi) = g else {
                return Err(RecordFault::Border { vertex: v });
            };
            next[j] = gi as u32;
            let far = self.corners[step(fan.c[gi], 2) as usize];
            let q = |i| self.corners[step(c, i) as usize];
            new[j] = if forward { [far, q(1), q(2)] } else { [q(2), q(3), far] };
        }
        Ok(())
    }

    /// Rewrites the faces of a rotation planned by [`Self::rotation_plan`] (corners `cs` of
    /// `v`, list order).
    fn rotation_apply(&mut self, v: u32, cs: &[u32], new: &[[u32; 3]], next: &[u32], forward: bool, validate: bool) {
        // Recorded as one `journal::ROTATION` when the `next_around` steps from the first
        // corner visit every corner once and close (as they do around a valid interior
        // vertex; anything else is recorded corner by corner, and refused by the check).
        let was_recording = self.recording;
        if self.recording && !forward && !cs.is_empty() {
            let n = cs.len();
            let (mut j, mut steps) = (0usize, 0usize);
            loop {
                j = next[j] as usize;
                steps += 1;
                if j == 0 || steps > n {
                    break;
                }
            }
            if steps == n {
                self.journal.push(journal::ROTATION | (n as u32) << journal::SHIFT);
                let mut j = 0usize;
                for _ in 0..n {
                    self.journal.push(cs[j]);
                    j = next[j] as usize;
                }
                self.recording = false;
            }
        }
        for (&c, n) in cs.iter().zip(new) {
            let f = c / 4;
            if !forward && !self.recording && self.unrotate_face(c, *n) {
                // the new corners are distinct: no face check needed
                if validate {
                    self.touched_valence.push(n[0]);
                }
                continue;
            }
            let mut q = self.face(f);
            for (i, &w) in n.iter().enumerate() {
                q[step(c, i as u32 + 1) as usize & 3] = w;
            }
            self.reface(f, q);
            if validate {
                // the new neighbour across the face's outgoing edge gained a corner
                self.touched_valence.push(n[0]);
                self.touched_faces.push(f);
            }
        }
        self.recording = was_recording;
        if validate {
            // Which vertices a rotation can make invalid (spec §12.3). Before it the level
            // is valid around `v` and its ring (for a split's rotation, see `split`): `v`'s
            // faces are `F_j = (v, s_j, t_j, s_(j+1))` around it (indices mod the valence,
            // the `s_j` distinct), and un-rotating makes them `(v, t_j, s_(j+1), t_(j+1))`;
            // no other face changes. `v` itself is checked. For another vertex `u`, draw
            // each of its corners as an arc from its outgoing to its incoming neighbour;
            // `u` is valid exactly when the arcs have distinct tails and distinct heads and
            // form one path or one cycle, with 1 to 512 corners. Where `u` is some `s_j`,
            // its arcs `t_j -> v -> t_(j-1)` (faces `F_j`, `F_(j-1)`) become one arc
            // `t_j -> t_(j-1)`; where `u` is some `t_i`, its arc `s_(i+1) -> s_i` becomes
            // `s_(i+1) -> v -> s_i`; its other arcs (faces without `v`, which never hold
            // `v` either) stay. `u` is an `s` at most once, and a `t` at most once when
            // `v`'s outgoing neighbours (now the `t_j`) are distinct, which `v`'s check
            // proves. So the tails and heads stay distinct (`v` is one of them at most
            // once before and after), and shortening or subdividing a path through `v`
            // keeps one path or one cycle; `u` loses no corner below 1 (an `s` had two in
            // `v`'s faces) and gains one per `t`: its valence is the one thing to check.
            self.touch_check(v);
        }
    }

    /// The un-rotation of the face of corner `c` (of the centre `v`), `(v, a, b, e)` from
    /// `c` becoming `new = (b, e, d)` after `v`, when `v, a, b, e, d` are distinct (true
    /// otherwise): then [`Self::reface`] renames `b`'s corner and `e`'s in place, adds
    /// `d`'s and removes `a`'s, which is all this does, without searching for them, and the
    /// new face has four distinct corners. Not recorded (the caller records the rotation).
    #[inline]
    fn unrotate_face(&mut self, c: u32, new: [u32; 3]) -> bool {
        let (p1, p2, p3) = (step(c, 1), step(c, 2), step(c, 3));
        let (v, a, b, e) =
            (self.corners[c as usize], self.corners[p1 as usize], self.corners[p2 as usize], self.corners[p3 as usize]);
        let d = new[2];
        if new[0] != b
            || new[1] != e
            || v == a
            || v == b
            || v == e
            || v == d
            || a == b
            || a == e
            || a == d
            || b == e
            || b == d
            || e == d
        {
            return false;
        }
        debug_assert!(!self.recording);
        // in reface's order: the renames (or, were a corner missing from its list, an
        // addition and a removal), the addition, then the removal of `a`'s corner
        let b_renamed = self.list_rename(b, p2, p1);
        if !b_renamed {
            self.list_push(b, p1);
        }
        let e_renamed = self.list_rename(e, p3, p2);
        if !e_renamed {
            self.list_push(e, p2);
        }
        self.list_push(d, p3);
        self.list_remove(a, p1);
        if !b_renamed {
            self.list_remove(b, p2);
        }
        if !e_renamed {
            self.list_remove(e, p3);
        }
        self.corners[p1 as usize] = b;
        self.corners[p2 as usize] = e;
        self.corners[p3 as usize] = d;
        self.touch_f(c / 4);
        true
    }

    /// Rotates the edge from corner `corner` of `face` (refining direction of the record;
    /// the inverse is [`Self::unrotate_edge`]).
    pub fn rotate_edge(&mut self, face: u32, corner: u8, spin: Spin, validate: bool) -> Result<(), RecordFault> {
        if face >= self.face_count() {
            return Err(RecordFault::NoSuchFace { face, count: self.face_count() });
        }
        let c0 = 4 * face + corner as u32;
        let (a, b) = (self.corners[c0 as usize], self.out(c0));
        // b's corner whose outgoing edge goes to a
        let cb = self.corner_with_out(b, a);
        if cb == NONE {
            return Err(RecordFault::BorderEdge { face, corner });
        }
        let (c, d) = (self.corners[step(c0, 2) as usize], self.corners[step(c0, 3) as usize]);
        let (e, f) = (self.corners[step(cb, 2) as usize], self.corners[step(cb, 3) as usize]);
        match spin {
            Spin::Ccw => {
                self.set_corner(step(c0, 1), e);
                self.set_corner(step(cb, 1), c);
            }
            Spin::Cw => {
                self.set_corner(c0, f);
                self.set_corner(cb, d);
            }
        }
        if validate {
            for w in [a, b, c, d, e, f] {
                self.touch_check(w);
            }
            self.touched_faces.extend_from_slice(&[face, cb / 4]);
        }
        Ok(())
    }

    /// The face across the edge from corner `corner` of `face`, if any.
    pub fn face_across(&self, face: u32, corner: u8) -> Option<u32> {
        let c0 = 4 * face + corner as u32;
        let c = self.corner_with_out(self.out(c0), self.corners[c0 as usize]);
        (c != NONE).then_some(c / 4)
    }

    /// Sets the corners of face `f` (for the encoder's trials).
    pub fn set_face(&mut self, f: u32, q: [u32; 4]) {
        for (i, &v) in q.iter().enumerate() {
            let c = 4 * f + i as u32;
            if self.corners[c as usize] != v {
                self.set_corner(c, v);
            }
        }
    }

    /// Undoes [`Self::rotate_edge`] with the same arguments.
    pub fn unrotate_edge(&mut self, face: u32, corner: u8, spin: Spin) -> Result<(), RecordFault> {
        match spin {
            Spin::Ccw => self.rotate_edge(face, (corner + 1) & 3, Spin::Cw, false),
            Spin::Cw => self.rotate_edge(face, (corner + 3) & 3, Spin::Ccw, false),
        }
    }

    /// Moves vertex `v` to `p` (recorded).
    #[inline(always)]
    fn set_pos(&mut self, v: u32, p: [i32; 3]) {
        if self.recording {
            let o = self.pos[v as usize];
            let d: [i32; 3] = std::array::from_fn(|a| p[a].wrapping_sub(o[a]));
            // each in -2^15 .. 2^15
            let wide = |x: i32| x.wrapping_add(0x8000) as u32;
            if (wide(d[0]) | wide(d[1]) | wide(d[2])) >> 16 == 0 {
                let h = |x: i32| x as u16 as u32;
                self.journal.extend_from_slice(&[journal::POS16 | h(d[2]) << 16, v, h(d[0]) | h(d[1]) << 16]);
            } else {
                self.journal.extend_from_slice(&[journal::POS, v, d[0] as u32, d[1] as u32, d[2] as u32]);
            }
        }
        self.pos[v as usize] = p;
    }

    /// Replays (`forward`) or undoes the [`journal::POS16`] entry that `e` starts with;
    /// returns its length in words.
    #[inline(always)]
    fn replay_pos16(&mut self, e: &[u32], forward: bool) -> usize {
        if let Some(&[tag, v, dxy]) = e.get(..3) {
            let (v, d) = journal::pos16(tag, v, dxy);
            self.replay_pos(v, d, forward);
        }
        3
    }

    /// Replays recorded changes: forward (refining) in order, or backward (coarsening) in
    /// reverse order. They must be the changes recorded from this very level (forward) or to
    /// it (backward), which is what makes the replay exact without any check. The corner
    /// lists are left behind (see `dirty`).
    pub fn replay(&mut self, changes: &[u32], forward: bool) {
        debug_assert!(!self.recording);
        if forward {
            let mut at = 0;
            while at < changes.len() {
                let tag = changes[at];
                // the most frequent entry first
                if tag & 7 == journal::POS16 {
                    at += self.replay_pos16(&changes[at..], true);
                    continue;
                }
                let Some(e) = journal::entry(changes, at) else {
                    debug_assert!(false, "a malformed journal at word {at}");
                    return;
                };
                self.replay_entry::<true>(e);
                at += e.len();
            }
        } else {
            // Backwards, entry by entry from the last. Moves of positions are undone on the
            // way to the last entry instead: they commute with every other change of their
            // transition (a transition's moves come first and, like its split's move of
            // `k`, move vertices that exist before it; nothing else reads positions). The
            // other entries' starts are kept (on the stack for the usual few).
            let mut starts = [0u32; 16];
            let mut undo = std::mem::take(&mut self.undo);
            undo.clear();
            let (mut at, mut n) = (0, 0);
            while at < changes.len() {
                let tag = changes[at];
                if tag & 7 == journal::POS16 {
                    at += self.replay_pos16(&changes[at..], false);
                    continue;
                }
                let Some(e) = journal::entry(changes, at) else {
                    debug_assert!(false, "a malformed journal at word {at}");
                    break;
                };
                let len = e.len();
                if tag & 7 == journal::POS {
                    let (v, d) = journal::pos(&e[1..5]);
                    self.replay_pos(v, d, false);
                } else {
                    if n < starts.len() {
                        starts[n] = at as u32;
                    } else {
                        undo.push(at as u32);
                    }
                    n += 1;
                }
                at += len;
            }
            for &a in undo.iter().rev().chain(starts[..n.min(starts.len())].iter().rev()) {
                // (whole: the walk above checked every entry)
                let a = a as usize;
                self.replay_entry::<false>(&changes[a..a + journal::len(changes[a])]);
            }
            self.undo = undo;
        }
    }

    /// Room to replay backwards, without allocating, any transition of up to `words` words
    /// of journal (each entry has 3 words or more).
    pub fn reserve_undo(&mut self, words: usize) {
        let n = (words / 3 + 1).saturating_sub(16);
        self.undo.reserve(n.saturating_sub(self.undo.len()));
    }

    /// Replays one journal entry `e` (of its kind's length) forward or backward.
    #[inline(always)]
    fn replay_entry<const FORWARD: bool>(&mut self, e: &[u32]) {
        let forward = FORWARD;
        let tag = e[0];
        match (tag & 7, e) {
            (journal::CORNERS, [_, x, cs @ ..]) => {
                for &c in cs {
                    self.replay_corner(c, *x);
                }
            }
            (journal::POS, &[_, ref w @ ..]) if w.len() == 4 => {
                let (v, d) = journal::pos(w);
                self.replay_pos(v, d, forward);
            }
            (journal::POS16, &[_, v, dxy]) => {
                let (v, d) = journal::pos16(tag, v, dxy);
                self.replay_pos(v, d, forward);
            }
            (journal::PUSH_VERTEX, &[_, x, y, z]) => {
                if forward {
                    self.push_vertex([x as i32, y as i32, z as i32]);
                } else {
                    // the slot stays: the lists are behind
                    self.pos.pop();
                    self.touch_v(self.vertex_count());
                }
            }
            (journal::PUSH_FACE, &[_, q0, q1, q2, q3]) => {
                if forward {
                    let f = self.face_count();
                    for c in 4 * f..4 * f + 4 {
                        self.mark_dirty(c);
                    }
                    self.corners.extend_from_slice(&[q0, q1, q2, q3]);
                    self.touch_f(f);
                } else {
                    let f = self.face_count() - 1;
                    for c in 4 * f..4 * f + 4 {
                        self.mark_dirty(c);
                    }
                    self.corners.truncate(4 * f as usize);
                    self.touch_f(f);
                }
            }
            (journal::ROTATION, [_, cs @ ..]) => self.replay_rotation(cs, forward),
            _ => debug_assert!(false, "a journal entry of the wrong length: {e:?}"),
        }
    }

    /// Moves vertex `v` by `d` (forward) or back.
    #[inline]
    fn replay_pos(&mut self, v: u32, d: [i32; 3], forward: bool) {
        if let Some(p) = self.pos.get_mut(v as usize) {
            *p = if forward {
                std::array::from_fn(|a| p[a].wrapping_add(d[a]))
            } else {
                std::array::from_fn(|a| p[a].wrapping_sub(d[a]))
            };
        }
        self.touch_v(v);
    }

    /// Replays a [`journal::ROTATION`] of the corners `cs` forward (the recorded
    /// un-rotation) or backward (its inverse, the rotation).
    ///
    /// The corners `c_0 .. c_(n-1)` of the centre `v`, in `next_around` order, are in
    /// distinct faces `F_j = (v, a_j, b_j, e_j)` (read from `c_j`) with `a_(j+1) = e_j`
    /// (`next_around` of `c_j` is the corner whose outgoing neighbour is `c_j`'s incoming
    /// one; indices mod `n`). The recorded transition passed its check, so the levels
    /// before and after it are valid and no face holds `v` twice. Un-rotating makes `F_j`
    /// `(v, b_j, e_j, b_(j+1))`, which is what [`LevelMesh::rotate_vertex`] computes from
    /// `next_around`; rotating that back takes each face's corners after `v` one step the
    /// other way, with the first from the third corner of `F_(j-1)` (`e_(j-1) = a_j`): the
    /// faces before. Both are done in place, face after face, keeping the one entry the
    /// last face reads of the first (already rewritten) face.
    #[inline]
    fn replay_rotation(&mut self, cs: &[u32], forward: bool) {
        let n = cs.len();
        let corner = |j: usize| cs[j];
        let at = |m: &Self, c: u32| m.corners.get(c as usize).copied().unwrap_or(NONE);
        if n == 0 {
            return;
        }
        if forward {
            let first = at(self, step(corner(0), 2));
            for j in 0..n {
                let c = corner(j);
                let next = if j + 1 < n { at(self, step(corner(j + 1), 2)) } else { first };
                let new = [at(self, step(c, 2)), at(self, step(c, 3)), next];
                self.replay_face_rest(c, new);
            }
        } else {
            let last = at(self, step(corner(n - 1), 2));
            for j in (0..n).rev() {
                let c = corner(j);
                let prev = if j > 0 { at(self, step(corner(j - 1), 2)) } else { last };
                let new = [prev, at(self, step(c, 1)), at(self, step(c, 2))];
                self.replay_face_rest(c, new);
            }
        }
    }

    /// Sets the corners after `c` in its face to `new` (a replay: the lists follow later).
    #[inline(always)]
    fn replay_face_rest(&mut self, c: u32, new: [u32; 3]) {
        let b = (c & !3) as usize;
        let Some(&[q0, q1, q2, q3]) = self.corners.get(b..b + 4) else {
            return;
        };
        let mut q = [q0, q1, q2, q3];
        for (i, &w) in new.iter().enumerate() {
            let x = step(c, i as u32 + 1);
            let k = (x & 3) as usize;
            if q[k] != w {
                // (the corners still hold the old vertex here)
                self.mark_dirty(x);
                q[k] = w;
            }
        }
        self.corners[b..b + 4].copy_from_slice(&q);
        self.touch_f(c / 4);
    }

    /// Flips corner `c` between its two vertices `old` and `new` (`x = old ^ new`).
    #[inline]
    fn replay_corner(&mut self, c: u32, x: u32) {
        self.mark_dirty(c);
        self.corners[c as usize] ^= x;
        self.touch_f(c / 4);
    }

    /// Notes that corner `c` is about to change without its lists following.
    #[inline]
    fn mark_dirty(&mut self, c: u32) {
        let i = c as usize;
        if i >= self.dirty_mark.len() {
            self.dirty_mark.resize((i + 1).max(2 * self.dirty_mark.len()), false);
        }
        if !self.dirty_mark[i] {
            self.dirty_mark[i] = true;
            self.dirty.push((c, self.corners.get(i).copied().unwrap_or(NONE)));
        }
    }

    /// Brings the corner lists up to date after [`Self::replay`]: each changed corner
    /// leaves the list that holds it and joins its vertex's.
    pub fn sync_lists(&mut self) {
        if self.dirty.is_empty() {
            return;
        }
        let mut d = std::mem::take(&mut self.dirty);
        for &(c, held) in &d {
            let now = self.corners.get(c as usize).copied().unwrap_or(NONE);
            if held != now {
                if held != NONE && (held as usize) < self.slots.len() {
                    self.list_remove(held, c);
                }
                if now != NONE {
                    self.list_push(now, c);
                }
            }
            self.dirty_mark[c as usize] = false;
        }
        d.clear();
        self.dirty = d;
    }

    /// Applies one record refining. With `validate`, checks that the result is a valid quad
    /// mesh around the change; if not, the record is undone and the fault returned.
    pub fn refine(&mut self, r: &Record, moves: &[Move], step_n: i64, validate: bool) -> Result<(), RecordFault> {
        self.sync_lists();
        if validate {
            self.touch_reset();
        }
        match *r {
            Record::Moves { start, len, k } => {
                return self.apply_moves(&moves[start as usize..(start + len) as usize], k, step_n, 1)
            }
            Record::Split(s) => self.split(&s, step_n, validate)?,
            Record::VertexRotation { v } => self.rotate_vertex(v, false, validate)?,
            Record::EdgeRotation { face, corner, spin } => self.rotate_edge(face, corner, spin, validate)?,
        }
        if validate {
            if let Err(e) = self.check_touched() {
                self.coarsen(r, moves, step_n)?;
                return Err(e);
            }
            #[cfg(debug_assertions)]
            self.debug_check_all();
        }
        Ok(())
    }

    /// In debug builds (tests, fuzzing), the proof that the vertices a record's check looks
    /// at suffice (see `split` and `rotate_vertex`): on a small mesh, every vertex is valid.
    #[cfg(debug_assertions)]
    fn debug_check_all(&self) {
        if self.vertex_count() <= 1024 {
            for u in 0..self.vertex_count() {
                if let Err(e) = self.check_vertex(u) {
                    panic!("a record passed its check but left vertex {u} invalid: {e:?}");
                }
            }
        }
    }

    /// Undoes one record (coarsening); the mesh must be the one the record produced.
    pub fn coarsen(&mut self, r: &Record, moves: &[Move], step_n: i64) -> Result<(), RecordFault> {
        self.sync_lists();
        match *r {
            Record::Moves { start, len, k } => {
                self.apply_moves(&moves[start as usize..(start + len) as usize], k, step_n, -1)
            }
            Record::Split(s) => self.collapse(&s, step_n),
            Record::VertexRotation { v } => self.rotate_vertex(v, true, false),
            Record::EdgeRotation { face, corner, spin } => self.unrotate_edge(face, corner, spin),
        }
    }

    /// Checks the vertices of `touched` (each once: see [`Self::touch_check`]).
    fn check_touched(&mut self) -> Result<(), RecordFault> {
        self.touched_faces.iter().try_for_each(|&f| self.check_face(f))?;
        self.touched.iter().try_for_each(|&v| self.check_fan(v))?;
        for &v in &self.touched_valence {
            let n = self.slots[v as usize].n as usize;
            if n > MAX_VALENCE {
                return Err(RecordFault::Valence { vertex: v, valence: cs_len_u32(n), limit: MAX_VALENCE as u32 });
            }
        }
        Ok(())
    }

    /// Puts `v` in `touched` unless the current record has put it there already (a
    /// record checks at most seven vertices in full: an edge rotation's six, or a vertex
    /// rotation's centre).
    #[inline]
    fn touch_check(&mut self, v: u32) {
        if !self.touched.contains(&v) {
            self.touched.push(v);
        }
    }

    /// Starts the checks of a new record.
    #[inline]
    fn touch_reset(&mut self) {
        self.touched.clear();
        self.touched_valence.clear();
        self.touched_faces.clear();
    }

    /// Checks that vertex `v` is valid (spec §12.1): it has 1 to `MAX_VALENCE` corners, its
    /// faces do not repeat it or any other corner, its outgoing and incoming edges are all
    /// distinct, and walking from face to face around it visits every corner in one cycle
    /// (interior) or one chain (border).
    pub fn check_vertex(&self, v: u32) -> Result<(), RecordFault> {
        for &c in self.list(v).iter().rev().take(MAX_VALENCE + 1) {
            self.check_face(c / 4)?;
        }
        self.check_fan(v)
    }

    /// Checks that face `f` has four distinct corners (spec §12.1, condition 2).
    #[inline]
    fn check_face(&self, f: u32) -> Result<(), RecordFault> {
        let i = 4 * f as usize;
        let Some(&[q0, q1, q2, q3]) = self.corners.get(i..i + 4) else {
            return Err(RecordFault::NoSuchFace { face: f, count: self.face_count() });
        };
        if q0 == q1 || q0 == q2 || q0 == q3 || q1 == q2 || q1 == q3 || q2 == q3 {
            return Err(repeated_corner(f, [q0, q1, q2, q3]));
        }
        Ok(())
    }

    /// [`Self::check_vertex`] but for its faces' corners being distinct: what a record's
    /// check asks of a vertex whose faces are known distinct (the record checks the faces
    /// it rewrites itself; the others are as in the valid level before it).
    pub fn check_fan(&self, v: u32) -> Result<(), RecordFault> {
        let cs = self.list(v);
        let n = cs.len();
        if n == 0 {
            return Err(RecordFault::NonManifold { vertex: v });
        }
        if n > MAX_VALENCE {
            return Err(RecordFault::Valence { vertex: v, valence: cs_len_u32(n), limit: MAX_VALENCE as u32 });
        }
        let ok = if n <= LANES {
            let (mut o, mut i, mut seen) = ([NONE; LANES], [NONE; LANES], [false; LANES]);
            self.fan_is_one(cs, &mut o[..n], &mut i[..n], &mut seen[..n])
        } else {
            let (mut o, mut i, mut seen) = (vec![NONE; n], vec![NONE; n], vec![false; n]);
            self.fan_is_one(cs, &mut o, &mut i, &mut seen)
        };
        if ok {
            Ok(())
        } else {
            Err(RecordFault::NonManifold { vertex: v })
        }
    }

    /// Conditions 3 and 4 of spec §12.1 for the corners `cs` (in any order); `o`, `i` and
    /// `seen` are scratch as long as `cs`.
    ///
    /// Each corner is an arc from its outgoing neighbour `o` to its incoming one `i`, and
    /// `succ(a)` (next_around) is the corner whose `o` is `a`'s `i`. The conditions hold
    /// exactly when the `i` are distinct and the arcs chain head to tail into one cycle
    /// or one path through all corners: then the `o` are distinct too, being the `i` of
    /// their predecessors on the chain plus, for a path, the first tail, which is no `i`
    /// (and, conversely, a valid fan has unique successors, so the walks below take it).
    /// The walk goes forwards from corner 0 (taking the first match) until it closes
    /// (interior) or ends, then, if it ended, backwards from corner 0 to the path's start.
    #[inline(always)]
    fn fan_is_one(&self, cs: &[u32], o: &mut [u32], i: &mut [u32], seen: &mut [bool]) -> bool {
        let n = cs.len();
        let cn = &self.corners;
        for ((&c, o), i) in cs.iter().zip(o.iter_mut()).zip(i.iter_mut()) {
            match (cn.get(step(c, 1) as usize), cn.get(step(c, 3) as usize)) {
                (Some(&a), Some(&b)) => (*o, *i) = (a, b),
                _ => return false,
            }
        }
        for a in 0..n {
            let ia = i[a];
            if i[a + 1..].contains(&ia) {
                return false;
            }
        }
        seen[0] = true;
        let mut count = 1;
        let mut c = 0;
        loop {
            let head = i[c];
            match o.iter().position(|&x| x == head) {
                Some(0) => return count == n,
                Some(x) if !seen[x] => {
                    seen[x] = true;
                    count += 1;
                    c = x;
                }
                Some(_) => return false,
                None => break,
            }
        }
        // a path: the part before corner 0
        c = 0;
        loop {
            let tail = o[c];
            match i.iter().position(|&x| x == tail) {
                Some(x) if !seen[x] => {
                    seen[x] = true;
                    count += 1;
                    c = x;
                }
                Some(_) => return false,
                None => return count == n,
            }
        }
    }
}

/// The fault of a face `q` (id `f`) with a repeated corner: the first repeated vertex.
#[cold]
fn repeated_corner(f: u32, q: [u32; 4]) -> RecordFault {
    let mut vertex = q[0];
    'found: for i in 0..4 {
        for j in i + 1..4 {
            if q[i] == q[j] {
                vertex = q[i];
                break 'found;
            }
        }
    }
    RecordFault::RepeatedCorner { face: f, vertex }
}

fn cs_len_u32(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn journal_entries_have_their_lengths() {
        use super::journal::*;
        assert_eq!(len(CORNERS | 3 << SHIFT), 5);
        assert_eq!(len(POS16), 3);
        assert_eq!(len(ROTATION | 4 << SHIFT), 5);
        assert_eq!(len(7), 0);
    }

    /// An `n` by `n` grid of quads, every vertex at the same grid point.
    fn grid(n: u32) -> LevelMesh {
        let mut m = LevelMesh::new(16);
        for _ in 0..(n + 1) * (n + 1) {
            m.push_vertex([1000; 3]);
        }
        let v = |i: u32, j: u32| j * (n + 1) + i;
        for j in 0..n {
            for i in 0..n {
                m.push_face([v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)]);
            }
        }
        m
    }

    fn all_valid(m: &LevelMesh) -> bool {
        (0..m.vertex_count()).all(|v| m.check_vertex(v).is_ok())
    }

    fn split(k: u32, form: Form, sel: u32, side_exists: bool, then_rotate: bool, rot: u8) -> Record {
        Record::Split(Split {
            k,
            form,
            sel,
            rot,
            parity: 0,
            then_rotate,
            side_exists,
            mode: PosMode::Keep,
            r: [0; 3],
            res: [0; 3],
            dres: [0; 3],
        })
    }

    /// The reduced checks of a record (spec §12.3: a split's new face, a rotation's centre
    /// and its new neighbours' valences) accept exactly the records after which every
    /// vertex is valid, over random walks through valid meshes made of random records.
    #[test]
    fn reduced_checks_agree_with_checking_every_vertex() {
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        let mut rnd = |n: u32| {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((x >> 33) % n.max(1) as u64) as u32
        };
        let (mut accepted, mut refused) = (0, 0);
        for walk in 0..40 {
            let mut m = grid(1 + walk % 5);
            assert!(all_valid(&m));
            for _ in 0..3000 {
                if m.vertex_count() > 400 {
                    break;
                }
                let (nv, nf) = (m.vertex_count(), m.face_count());
                let r = match rnd(10) {
                    0 => Record::VertexRotation { v: rnd(nv) },
                    1 => Record::EdgeRotation {
                        face: rnd(nf),
                        corner: rnd(4) as u8,
                        spin: if rnd(2) == 0 { Spin::Ccw } else { Spin::Cw },
                    },
                    _ => {
                        let k = rnd(nv);
                        let val = m.corners_of_count(k);
                        let form = [Form::FaceCount, Form::BorderCount, Form::FaceBorder, Form::Gap][rnd(4) as usize];
                        let sel = match form {
                            Form::FaceCount => rnd((val + 1) * (val + 1) + 2),
                            Form::Gap => 0,
                            _ => rnd(val + 2),
                        };
                        let side = form.border_side() && rnd(2) == 0;
                        split(k, form, sel, side, rnd(3) == 0, rnd(4) as u8)
                    }
                };
                let mut checked = m.clone();
                let got = checked.refine(&r, &[], 1, true);
                let mut plain = m.clone();
                match plain.refine(&r, &[], 1, false) {
                    Err(_) => assert!(got.is_err(), "{r:?} applies only when checked"),
                    Ok(()) => {
                        let valid = all_valid(&plain);
                        assert_eq!(got.is_ok(), valid, "{r:?}: checked {got:?}, every vertex valid: {valid}");
                        if valid {
                            assert_eq!((&checked.corners, &checked.pos), (&plain.corners, &plain.pos));
                            m = checked;
                            accepted += 1;
                        } else {
                            refused += 1;
                        }
                    }
                }
            }
        }
        // the walks must exercise both outcomes
        eprintln!("accepted {accepted}, refused after applying {refused}");
        assert!(accepted > 5000 && refused > 500, "accepted {accepted}, refused {refused}");
    }

    /// A split whose new face would give `d` a 513th corner is refused, and undone.
    #[test]
    fn a_split_past_the_valence_limit_at_d_is_refused() {
        // 512 quads around vertex 0, ring vertices 1..=1024
        let mut m = LevelMesh::new(16);
        for _ in 0..=1024 {
            m.push_vertex([1000; 3]);
        }
        let ring = |i: u32| 1 + i % 1024;
        for j in 0..512 {
            m.push_face([0, ring(2 * j), ring(2 * j + 1), ring(2 * j + 2)]);
        }
        assert!(all_valid(&m));
        assert_eq!(m.corners_of_count(0), 512);
        // k = ring(0) has the corners of faces 0 (first by id) and 511; FaceCount j = 0,
        // count 1 moves face 0: b = out(first) = ring(1), d = in(first) = vertex 0
        let before = m.clone();
        let r = split(ring(0), Form::FaceCount, 1, false, false, 0);
        let e = m.refine(&r, &[], 1, true).unwrap_err();
        assert!(matches!(e, RecordFault::Valence { vertex: 0, valence: 513, .. }), "{e:?}");
        assert_eq!((&m.corners, &m.pos), (&before.corners, &before.pos));
        // a split there that leaves vertex 0 alone (a new quad hanging on the border edge
        // ring(2) -> ring(3)) is fine
        let r = split(ring(2), Form::BorderCount, 0, false, false, 0);
        m.refine(&r, &[], 1, true).unwrap();
        assert!(all_valid(&m));
    }

    /// The same for `k` (no face moves) and for the new `w` (all do), at a border vertex
    /// with 512 corners.
    #[test]
    fn a_split_past_the_valence_limit_at_k_or_w_is_refused() {
        // 512 quads around border vertex 0, ring vertices 1..=1025
        let mut m = LevelMesh::new(16);
        for _ in 0..=1025 {
            m.push_vertex([1000; 3]);
        }
        for j in 0..512 {
            m.push_face([0, 1 + 2 * j, 2 + 2 * j, 3 + 2 * j]);
        }
        assert!(all_valid(&m));
        let before = m.clone();
        // a new quad on the border edge 0 -> 1: vertex 0 gets a 513th corner
        let e = m.refine(&split(0, Form::BorderCount, 0, false, false, 0), &[], 1, true).unwrap_err();
        assert!(matches!(e, RecordFault::Valence { vertex: 0, valence: 513, .. }), "{e:?}");
        assert_eq!((&m.corners, &m.pos), (&before.corners, &before.pos));
        // all 512 faces move to the new vertex 1026, which then has 513 corners
        let e = m.refine(&split(0, Form::BorderCount, 512, false, false, 0), &[], 1, true).unwrap_err();
        assert!(matches!(e, RecordFault::Valence { vertex: 1026, valence: 513, .. }), "{e:?}");
        assert_eq!((&m.corners, &m.pos), (&before.corners, &before.pos));
        // 511 of them: fine
        m.refine(&split(0, Form::BorderCount, 511, false, false, 0), &[], 1, true).unwrap();
        assert!(all_valid(&m));
    }
}

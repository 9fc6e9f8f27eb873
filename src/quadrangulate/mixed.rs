//! The working mesh of step 2: quads and the triangles step 1 left, with half-edge
//! adjacency, and the three local operations of the crawl.
//!
//! Face `f` owns half-edge slots `4f .. 4f+arity` (`arity` 3 or 4; 0 for a slot freed by a
//! merge). Every operation rewrites the faces of a small disk in place, reusing their slots,
//! so face ids elsewhere stay valid. Each operation keeps the mesh an oriented manifold with
//! distinct vertices per face and no two edges joining the same pair of vertices, as its
//! precondition checks (see each function) guarantee; [`Mixed::check`] re-verifies all of
//! it in tests.

use super::border::Tris;
use super::pairing::{shared_halfedge, Matching};
use crate::mesh::INVALID;
use glam::DVec3;

/// Marks an inner half-edge while a face is being rewritten.
const INNER: u32 = INVALID - 1;

#[derive(Debug, Clone)]
pub(crate) struct Mixed {
    pub pos: Vec<DVec3>,
    pub verts: Vec<[u32; 4]>,
    pub arity: Vec<u8>,
    pub twin: Vec<u32>,
    /// Component of each face slot (slots never change component).
    pub comp: Vec<u32>,
}

/// The disk formed by a triangle `T` and the quad `Q` across one of its edges.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Pentagon {
    /// Five distinct corners `p` (counter-clockwise); `outer[k]` is the twin (outside the
    /// disk, or `INVALID` on the border) of its boundary edge `p[k] → p[k+1]`.
    /// `T` is the ear at corner 1: `(p0, p1, p2)`.
    Proper { p: [u32; 5], outer: [u32; 5] },
    /// `T` and `Q` share two edges around vertex `x` of valence 2: the disk is the triangle
    /// `u` with `x` inside, `T = (x, u0, u1)`; `outer[k]` is the twin of `u[k] → u[k+1]`.
    Doublet { x: u32, u: [u32; 3], outer: [u32; 3] },
}

impl Mixed {
    /// Builds the working mesh from the triangles and a matching of them: one face slot
    /// per pair (a quad) or unpaired triangle, in order of their lowest triangle.
    pub fn from_matching(tris: &Tris, m: &Matching, comp_of_tri: &[u32]) -> Self {
        let n = tris.count();
        let mut to_mixed = vec![INVALID; tris.corner.len()];
        let mut verts = Vec::with_capacity(n / 2 + 1);
        let mut arity = Vec::with_capacity(n / 2 + 1);
        let mut comp = Vec::with_capacity(n / 2 + 1);
        for t in 0..n as u32 {
            let u = m.mate[t as usize];
            if u != INVALID && u < t {
                continue;
            }
            let f = verts.len() as u32;
            comp.push(comp_of_tri[t as usize]);
            if u == INVALID {
                verts.push([
                    tris.corner[3 * t as usize],
                    tris.corner[3 * t as usize + 1],
                    tris.corner[3 * t as usize + 2],
                    INVALID,
                ]);
                arity.push(3);
                for j in 0..3 {
                    to_mixed[3 * t as usize + j] = 4 * f + j as u32;
                }
            } else {
                let h = shared_halfedge(tris, t, u);
                let o = tris.twin[h as usize];
                let hs = [
                    super::border::next3(h),
                    super::border::prev3(h),
                    super::border::next3(o),
                    super::border::prev3(o),
                ];
                verts.push(hs.map(|x| tris.corner[x as usize]));
                arity.push(4);
                for (j, &x) in hs.iter().enumerate() {
                    to_mixed[x as usize] = 4 * f + j as u32;
                }
            }
        }
        let mut twin = vec![INVALID; 4 * verts.len()];
        for (x, &mh) in to_mixed.iter().enumerate() {
            if mh == INVALID {
                continue; // a dissolved diagonal
            }
            let o = tris.twin[x];
            if o != INVALID {
                twin[mh as usize] = to_mixed[o as usize];
            }
        }
        Mixed { pos: tris.pos.clone(), verts, arity, twin, comp }
    }

    #[inline]
    pub fn face_count(&self) -> usize {
        self.verts.len()
    }

    #[inline]
    pub fn next(&self, h: u32) -> u32 {
        let f = h / 4;
        let k = u32::from(self.arity[f as usize]);
        4 * f + (h % 4 + 1) % k
    }

    #[inline]
    pub fn prev(&self, h: u32) -> u32 {
        let f = h / 4;
        let k = u32::from(self.arity[f as usize]);
        4 * f + (h % 4 + k - 1) % k
    }

    #[inline]
    pub fn origin(&self, h: u32) -> u32 {
        self.verts[(h / 4) as usize][(h % 4) as usize]
    }

    #[inline]
    pub fn dest(&self, h: u32) -> u32 {
        self.origin(self.next(h))
    }

    #[inline]
    pub fn twin(&self, h: u32) -> u32 {
        self.twin[h as usize]
    }

    /// Half-edges of face `f`.
    #[inline]
    pub fn halfedges(&self, f: u32) -> std::ops::Range<u32> {
        4 * f..4 * f + u32::from(self.arity[f as usize])
    }

    /// Positions of the corners of face `f` (the first `arity` entries are meaningful).
    pub fn corner_positions<const K: usize>(&self, v: [u32; K]) -> [DVec3; K] {
        v.map(|x| self.pos[x as usize])
    }

    /// True if some edge joins the origin of `h0` to `w`. Walks the fan of the origin in
    /// both directions (it may be a border fan): O(valence).
    pub fn has_edge(&self, h0: u32, w: u32) -> bool {
        let limit = self.twin.len();
        let mut h = h0;
        for _ in 0..limit {
            if self.dest(h) == w || self.origin(self.prev(h)) == w {
                return true;
            }
            let t = self.twin(self.prev(h));
            if t == INVALID {
                break;
            }
            if t == h0 {
                return false;
            }
            h = t;
        }
        // the fan is open: walk the other way from h0
        let mut h = h0;
        for _ in 0..limit {
            let t = self.twin(h);
            if t == INVALID {
                return false;
            }
            h = self.next(t);
            if self.dest(h) == w || self.origin(self.prev(h)) == w {
                return true;
            }
        }
        false
    }

    /// The disk made by triangle `T` (face of `ht`) and the quad across `ht`.
    ///
    /// With `T = (a, b, c)`, `ht = a→b` and the quad `(b, a, d, e)`: the disk's boundary is
    /// `b→c→a→d→e`, a pentagon, unless `c` is `d` or `e`, which happens exactly when the two
    /// faces also share `c-a` or `b-c` (a vertex of valence 2 inside the disk).
    pub fn pentagon(&self, ht: u32) -> Pentagon {
        let q0 = self.twin(ht);
        debug_assert!(q0 != INVALID && self.arity[(q0 / 4) as usize] == 4);
        let (tn, tp) = (self.next(ht), self.prev(ht));
        let (q1, q2, q3) = (self.next(q0), self.next(self.next(q0)), self.prev(q0));
        let (a, b, c) = (self.origin(ht), self.dest(ht), self.origin(tp));
        let (d, e) = (self.dest(q1), self.dest(q2));
        if c == d {
            return Pentagon::Doublet { x: a, u: [b, c, e], outer: [self.twin(tn), self.twin(q2), self.twin(q3)] };
        }
        if c == e {
            return Pentagon::Doublet { x: b, u: [c, a, d], outer: [self.twin(tp), self.twin(q1), self.twin(q2)] };
        }
        let bnd = [tn, tp, q1, q2, q3];
        Pentagon::Proper { p: [b, c, a, d, e], outer: bnd.map(|h| self.twin(h)) }
    }

    /// Writes face `f` with the given corners; `outer[i]` is the twin of its half-edge `i`
    /// (`INNER` for one to be linked by the caller).
    fn write(&mut self, f: u32, v: &[u32], outer: &[u32]) {
        let mut w = [INVALID; 4];
        w[..v.len()].copy_from_slice(v);
        self.verts[f as usize] = w;
        self.arity[f as usize] = v.len() as u8;
        for i in 0..4 {
            let h = 4 * f + i as u32;
            let o = if i < outer.len() { outer[i] } else { INVALID };
            if o == INNER {
                continue;
            }
            self.twin[h as usize] = o;
            if o != INVALID {
                self.twin[o as usize] = h;
            }
        }
    }

    fn link(&mut self, h: u32, g: u32) {
        self.twin[h as usize] = g;
        self.twin[g as usize] = h;
    }

    /// Re-splits a proper pentagon so that the triangle is the ear at corner `k` (`k != 1`);
    /// the triangle goes to slot `ts`, the quad to slot `qs`. Returns the triangle's slot.
    ///
    /// ```text
    ///          p1                      p1
    ///        /    \                  /    \
    ///      p0  T   p2      k=3     p0      p2      the ear (p2,p3,p4) is the new
    ///      |  ----  |      →       |    / |        triangle; (p4,p0,p1,p2) the quad
    ///      p4   Q  p3              p4 /  p3
    ///       \_____/                 \__T_/
    /// ```
    ///
    /// Precondition: the diagonal `p[k-1] – p[k+1]` is not an edge ([`Self::has_edge`]).
    pub fn resplit(&mut self, p: [u32; 5], outer: [u32; 5], k: usize, ts: u32, qs: u32) -> u32 {
        debug_assert!(k != 1 && k < 5);
        let i = |d: usize| (k + d) % 5; // d = 4 is k-1
        self.write(ts, &[p[i(4)], p[k], p[i(1)]], &[outer[i(4)], outer[k], INNER]);
        self.write(qs, &[p[i(1)], p[i(2)], p[i(3)], p[i(4)]], &[outer[i(1)], outer[i(2)], outer[i(3)], INNER]);
        self.link(4 * ts + 2, 4 * qs + 3);
        ts
    }

    /// Rotates the triangle of a doublet disk to the sector `(x, u[i], u[i+1])` (`i` 1 or 2;
    /// 0 is where it is). Always valid: `x` keeps valence 2 and its only new edge, to the
    /// corner it did not touch, cannot exist already.
    ///
    /// ```text
    ///        u2                       u2
    ///       / | \                    /  \
    ///      / Q|  \        i=1       / T  \        T = (x,u1,u2), Q = (x,u2,u0,u1)
    ///     /   x   \        →       /  x   \
    ///    /  /   \  \              /  / \ Q \
    ///   u0 ── T ── u1            u0 ─────── u1
    /// ```
    pub fn rotate(&mut self, x: u32, u: [u32; 3], outer: [u32; 3], i: usize, ts: u32, qs: u32) -> u32 {
        debug_assert!(i == 1 || i == 2);
        let (a, b, c) = (i, (i + 1) % 3, (i + 2) % 3);
        self.write(ts, &[x, u[a], u[b]], &[INNER, outer[a], INNER]);
        self.write(qs, &[x, u[b], u[c], u[a]], &[INNER, outer[b], outer[c], INNER]);
        self.link(4 * ts, 4 * qs + 3);
        self.link(4 * ts + 2, 4 * qs);
        ts
    }

    /// Merges triangle `T` (face of `ht`) with the triangle across `ht` into one quad in
    /// `T`'s slot; the other slot is freed. Precondition: the two apexes differ (true unless
    /// the two triangles form a closed pillow, which is rejected up front).
    pub fn merge(&mut self, ht: u32) {
        let o = self.twin(ht);
        let (t, u) = (ht / 4, o / 4);
        let (tn, tp, un, up) = (self.next(ht), self.prev(ht), self.next(o), self.prev(o));
        let v = [self.origin(tn), self.origin(tp), self.origin(un), self.origin(up)];
        let outer = [self.twin(tn), self.twin(tp), self.twin(un), self.twin(up)];
        debug_assert!(v[1] != v[3]);
        for h in 4 * u..4 * u + 4 {
            self.twin[h as usize] = INVALID;
        }
        self.arity[u as usize] = 0;
        self.write(t, &v, &outer);
    }

    /// The quads in slot order as a flat corner array with their twins (half-edge ids
    /// renumbered to the compacted faces), and the positions. `None` if a triangle is left.
    pub fn into_quad_parts(self) -> Option<(Vec<DVec3>, Vec<u32>, Vec<u32>)> {
        let mut new_id = vec![INVALID; self.face_count()];
        let mut n = 0u32;
        for (f, &k) in self.arity.iter().enumerate() {
            match k {
                4 => {
                    new_id[f] = n;
                    n += 1;
                }
                3 => return None,
                _ => {}
            }
        }
        let mut corners = Vec::with_capacity(4 * n as usize);
        let mut twin = Vec::with_capacity(4 * n as usize);
        for (f, &k) in self.arity.iter().enumerate() {
            if k != 4 {
                continue;
            }
            corners.extend_from_slice(&self.verts[f]);
            for &t in &self.twin[4 * f..4 * f + 4] {
                twin.push(if t == INVALID { INVALID } else { 4 * new_id[(t / 4) as usize] + t % 4 });
            }
        }
        Some((self.pos, corners, twin))
    }

    /// All quads, in slot order. Returns `None` if a triangle is left.
    #[cfg(test)]
    pub fn quads(&self) -> Option<Vec<[u32; 4]>> {
        let mut out = Vec::with_capacity(self.verts.len());
        for (f, &k) in self.arity.iter().enumerate() {
            match k {
                4 => out.push(self.verts[f]),
                3 => return None,
                _ => {}
            }
        }
        Some(out)
    }

    /// Re-checks twins, distinct corners and unique edges (tests only).
    #[cfg(test)]
    pub fn check(&self) -> Result<(), String> {
        use std::collections::HashMap;
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for f in 0..self.face_count() as u32 {
            let k = self.arity[f as usize] as usize;
            if k == 0 {
                continue;
            }
            let v = &self.verts[f as usize][..k];
            for i in 0..k {
                if v[..i].contains(&v[i]) {
                    return Err(format!("face {f} repeats vertex {}", v[i]));
                }
            }
            for h in self.halfedges(f) {
                let t = self.twin(h);
                if t != INVALID {
                    if self.twin(t) != h || self.origin(t) != self.dest(h) || self.dest(t) != self.origin(h) {
                        return Err(format!("bad twin at half-edge {h}"));
                    }
                }
                let (a, b) = (self.origin(h), self.dest(h));
                let key = (a.min(b), a.max(b));
                let n = edges.entry(key).or_default();
                *n += 1;
                let need = if t == INVALID { 1 } else { 2 };
                if *n > need {
                    return Err(format!("edge {key:?} used more than its faces allow"));
                }
            }
        }
        Ok(())
    }
}

//! The reference surface `M0` that simplified vertices stay on (paper Secs. 3.4, 5), and the
//! curves (borders, later feature lines) that constrained vertices slide along.
//!
//! Projection is warm-started: each working vertex remembers the triangle (or curve segment)
//! it was last projected to, and a projection first walks from there to neighbouring
//! triangles while that brings the point closer. The walk stops at a local minimum of the
//! distance, i.e. on the *nearby* sheet of the surface, which is what smoothing wants: a
//! vertex never jumps through a thin part to the other side (the failure of ray casting along
//! normals noted in DESIGN.md). Only if the walk does not settle within [`MAX_WALK`] steps is
//! the exact nearest point found through the BVH, started from the walk's best triangle.

use crate::mesh::{TriMesh, INVALID};
use crate::surface::{closest_point_on_triangle, TriangleBvh};
use glam::DVec3;

/// Steps a warm-started walk may take before falling back to the BVH.
pub(crate) const MAX_WALK: usize = 12;

/// A barycentric weight at or below this counts as zero (the point is on an edge/vertex).
const BARY_EPS: f64 = 1e-12;

/// Polylines on `M0` that vertices may be constrained to.
#[derive(Debug, Clone, Default)]
pub(crate) struct Curves {
    /// Segment endpoints.
    pub seg: Vec<[DVec3; 2]>,
    /// Previous and next segment along the polyline (`INVALID` at an open end).
    pub link: Vec<[u32; 2]>,
    /// Which polyline each segment belongs to.
    pub curve_of: Vec<u32>,
    /// Pinned points (polyline ends and sharp corners).
    pub corners: Vec<DVec3>,
    bvh: Option<TriangleBvh>,
}

impl Curves {
    /// Builds curves from polylines of points; `closed[i]` joins the last point of polyline
    /// `i` to its first. Points where the polyline turns by more than `corner_deg` degrees,
    /// and the ends of open polylines, become corners.
    pub fn new(polylines: &[Vec<DVec3>], closed: &[bool], corner_deg: f64) -> Curves {
        let mut c = Curves::default();
        let cos_max = corner_deg.to_radians().cos();
        for (i, pl) in polylines.iter().enumerate() {
            let n = pl.len();
            if n < 2 {
                continue;
            }
            let segs = if closed[i] { n } else { n - 1 };
            let base = c.seg.len() as u32;
            for s in 0..segs {
                c.seg.push([pl[s], pl[(s + 1) % n]]);
                let prev = if s > 0 {
                    base + s as u32 - 1
                } else if closed[i] {
                    base + segs as u32 - 1
                } else {
                    INVALID
                };
                let next = if s + 1 < segs {
                    base + s as u32 + 1
                } else if closed[i] {
                    base
                } else {
                    INVALID
                };
                c.link.push([prev, next]);
                c.curve_of.push(i as u32);
            }
            c.corners.extend(corner_points(pl, closed[i], cos_max));
        }
        if !c.seg.is_empty() {
            let pos: Vec<DVec3> = c.seg.iter().flat_map(|s| [s[0], s[1]]).collect();
            let tris: Vec<[u32; 3]> = (0..c.seg.len() as u32).map(|s| [2 * s, 2 * s + 1, 2 * s + 1]).collect();
            c.bvh = TriangleBvh::new(&pos, &tris).ok();
        }
        c
    }

    /// Closest point on segment `s` and its parameter in `[0, 1]`.
    fn on_segment(&self, p: DVec3, s: u32) -> (DVec3, f64) {
        let [a, b] = self.seg[s as usize];
        let d = b - a;
        let l2 = d.length_squared();
        let t = if l2 > 0.0 { ((p - a).dot(d) / l2).clamp(0.0, 1.0) } else { 0.0 };
        (a + d * t, t)
    }

    /// Unit direction of segment `s` (zero if degenerate).
    pub fn direction(&self, s: u32) -> DVec3 {
        let [a, b] = self.seg[s as usize];
        (b - a).normalize_or_zero()
    }

    /// Nearest segment of any curve (exact).
    pub fn nearest(&self, p: DVec3) -> Option<(DVec3, u32)> {
        let h = self.bvh.as_ref()?.closest(p);
        Some((h.point, h.triangle))
    }

    /// Projects `p` onto the curve of segment `hint`, walking along the polyline from it.
    pub fn project(&self, p: DVec3, hint: u32) -> (DVec3, u32) {
        let mut s = hint;
        let (mut q, mut t) = self.on_segment(p, s);
        let mut d = q.distance_squared(p);
        // A polyline can be long: walk as far as it keeps getting closer, bounded by its
        // length (each step strictly decreases the distance, so no segment is visited twice).
        for _ in 0..self.seg.len() {
            let side = if t <= 0.0 {
                0
            } else if t >= 1.0 {
                1
            } else {
                break;
            };
            let n = self.link[s as usize][side];
            if n == INVALID {
                break;
            }
            let (q2, t2) = self.on_segment(p, n);
            let d2 = q2.distance_squared(p);
            if d2 >= d {
                break;
            }
            (s, q, t, d) = (n, q2, t2, d2);
        }
        (q, s)
    }

    /// The corner nearest to `p` within `tol`, if any.
    pub fn corner_near(&self, p: DVec3, tol: f64) -> Option<DVec3> {
        self.corners
            .iter()
            .copied()
            .filter(|c| c.distance_squared(p) <= tol * tol)
            .min_by(|a, b| a.distance_squared(p).total_cmp(&b.distance_squared(p)))
    }
}

/// A triangle prepared for the test "does the orthogonal projection of `p` onto the
/// triangle's plane fall strictly inside it?" (then it is the nearest point of the triangle).
#[derive(Debug, Clone, Copy)]
struct Frame {
    a: DVec3,
    e0: DVec3,
    e1: DVec3,
    /// Inverse Gram matrix of `(e0, e1)`: `[g11, -g01, g00] / det`.
    inv: [f64; 3],
}

impl Frame {
    fn new([a, b, c]: [DVec3; 3]) -> Frame {
        let (e0, e1) = (b - a, c - a);
        let (g00, g01, g11) = (e0.dot(e0), e0.dot(e1), e1.dot(e1));
        let det = g00 * g11 - g01 * g01;
        // A degenerate triangle never passes the test (its `inv` is zero), so it always
        // takes the exact path.
        let inv = if det > f64::EPSILON * g00 * g11 && det.is_finite() {
            [g11 / det, -g01 / det, g00 / det]
        } else {
            [0.0; 3]
        };
        Frame { a, e0, e1, inv }
    }

    #[inline]
    fn inside(&self, p: DVec3) -> Option<DVec3> {
        let d = p - self.a;
        let (r0, r1) = (d.dot(self.e0), d.dot(self.e1));
        let u = self.inv[0] * r0 + self.inv[1] * r1;
        let v = self.inv[1] * r0 + self.inv[2] * r1;
        (u > BARY_EPS && v > BARY_EPS && u + v < 1.0 - BARY_EPS).then(|| self.a + self.e0 * u + self.e1 * v)
    }
}

/// Corners of a polyline: its ends if open, and the points where it turns by more than the
/// angle whose cosine is `cos_max`. The turn at a point is measured between chords reaching
/// [`CORNER_REACH`] points back and forth (so the zig-zag of a scanned border is not a chain
/// of corners), and only the sharpest point within that reach counts.
fn corner_points(pl: &[DVec3], closed: bool, cos_max: f64) -> Vec<DVec3> {
    let n = pl.len();
    let mut out = Vec::new();
    if !closed {
        out.push(pl[0]);
        out.push(pl[n - 1]);
    }
    let r = CORNER_REACH.min((n - 1) / 2).max(1);
    let at = |k: isize| -> Option<DVec3> {
        if closed {
            Some(pl[k.rem_euclid(n as isize) as usize])
        } else if k >= 0 && (k as usize) < n {
            Some(pl[k as usize])
        } else {
            None
        }
    };
    // cosine of the turn at each point (1 = straight), over the widest chords available
    let turn: Vec<f64> = (0..n as isize)
        .map(|k| {
            let reach = (1..=r as isize).rev().find(|&j| at(k - j).is_some() && at(k + j).is_some());
            let Some(j) = reach else { return 1.0 };
            let (a, b, d) = (at(k - j).unwrap_or(pl[0]), pl[k as usize], at(k + j).unwrap_or(pl[0]));
            (b - a).normalize_or_zero().dot((d - b).normalize_or_zero())
        })
        .collect();
    for k in 0..n as isize {
        let t = turn[k as usize];
        if t >= cos_max || (!closed && (k == 0 || k as usize == n - 1)) {
            continue;
        }
        let sharpest = (1..=r as isize).all(|j| {
            let nb = |i: isize| -> f64 {
                if closed {
                    turn[i.rem_euclid(n as isize) as usize]
                } else if i >= 0 && (i as usize) < n {
                    turn[i as usize]
                } else {
                    1.0
                }
            };
            // strictly sharper than the points before, at least as sharp as those after
            nb(k - j) > t && nb(k + j) >= t
        });
        if sharpest {
            out.push(pl[k as usize]);
        }
    }
    out
}

/// Points on each side over which a polyline's turning angle is measured.
const CORNER_REACH: usize = 2;

/// The original surface `M0` as triangles, with its spatial index and border curves.
#[derive(Debug, Clone)]
pub(crate) struct ReferenceSurface {
    pub mesh: TriMesh,
    bvh: TriangleBvh,
    /// Per triangle, what the fast inside test of [`Self::project`] needs.
    frames: Vec<Frame>,
    /// Unit normal of each triangle (zero for a degenerate one).
    pub normal: Vec<DVec3>,
    /// Total area.
    pub area: f64,
}

impl ReferenceSurface {
    /// Indexes a triangle mesh.
    pub fn new(mesh: TriMesh) -> Result<ReferenceSurface, crate::surface::SurfaceError> {
        let tris: Vec<[u32; 3]> = mesh.faces().collect();
        let bvh = TriangleBvh::new(mesh.positions(), &tris)?;
        let cross: Vec<DVec3> = tris
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| mesh.position(v));
                (b - a).cross(c - a)
            })
            .collect();
        let area = cross.iter().map(|c| 0.5 * c.length()).sum();
        let normal = cross.iter().map(|c| c.normalize_or_zero()).collect();
        let frames = tris.iter().map(|t| Frame::new(t.map(|v| mesh.position(v)))).collect();
        Ok(ReferenceSurface { mesh, bvh, frames, normal, area })
    }

    /// Nearest point of the whole surface (exact) and its triangle.
    pub fn nearest(&self, p: DVec3) -> (DVec3, u32) {
        let h = self.bvh.closest(p);
        (h.point, h.triangle)
    }

    #[inline]
    fn on_triangle(&self, p: DVec3, t: u32) -> (DVec3, DVec3) {
        let [a, b, c] = self.mesh.face(t).map(|v| self.mesh.position(v));
        closest_point_on_triangle(p, a, b, c)
    }

    /// Projects `p` onto the surface near triangle `hint` (see the module docs).
    pub fn project(&self, p: DVec3, hint: u32) -> (DVec3, u32) {
        // Most smoothing moves stay over the same triangle: then the nearest point is the
        // projection onto its plane, found with a few dot products.
        if let Some(q) = self.frames[hint as usize].inside(p) {
            return (q, hint);
        }
        let mut t = hint;
        let (mut q, mut bary) = self.on_triangle(p, t);
        let mut d = q.distance_squared(p);
        for _ in 0..MAX_WALK {
            let zero = [bary.x <= BARY_EPS, bary.y <= BARY_EPS, bary.z <= BARY_EPS];
            let nz = zero.iter().filter(|&&z| z).count();
            let mut best = (d, INVALID, q, bary);
            let consider = |m: &Self, g: u32, best: &mut (f64, u32, DVec3, DVec3)| {
                let (q2, b2) = m.on_triangle(p, g);
                let d2 = q2.distance_squared(p);
                if d2 < best.0 {
                    *best = (d2, g, q2, b2);
                }
            };
            match nz {
                0 => return (q, t),
                1 => {
                    // on the edge opposite the zero corner: corner k+1 -> k+2 is half-edge 3t+k+1
                    let k = zero.iter().position(|&z| z).unwrap_or(0) as u32;
                    if let Some(g) = self.mesh.twin(3 * t + (k + 1) % 3) {
                        consider(self, self.mesh.face_of(g), &mut best);
                    }
                }
                _ => {
                    // on a corner: look at every triangle around it
                    let k = zero.iter().position(|&z| !z).unwrap_or(0) as u32;
                    let v = self.mesh.face(t)[k as usize];
                    for g in self.mesh.outgoing(v) {
                        let f = self.mesh.face_of(g);
                        if f != t {
                            consider(self, f, &mut best);
                        }
                    }
                }
            }
            if best.1 == INVALID {
                return (q, t);
            }
            (d, t, q, bary) = best;
        }
        let h = self.bvh.closest_hinted(p, t);
        (h.point, h.triangle)
    }

    /// Border loops of `M0` as polylines (closed).
    pub fn border_polylines(&self) -> Vec<Vec<DVec3>> {
        self.mesh.border_loops().into_iter().map(|l| l.into_iter().map(|v| self.mesh.position(v)).collect()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(n: u32) -> TriMesh {
        // UV sphere: n rings x 2n segments
        let mut p = vec![DVec3::Z];
        for i in 1..n {
            let th = std::f64::consts::PI * i as f64 / n as f64;
            for j in 0..2 * n {
                let ph = std::f64::consts::PI * j as f64 / n as f64;
                p.push(DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()));
            }
        }
        p.push(-DVec3::Z);
        let s = 2 * n;
        let ring = |i: u32, j: u32| 1 + (i - 1) * s + (j % s);
        let mut f = Vec::new();
        for j in 0..s {
            f.push([0, ring(1, j), ring(1, j + 1)]);
            f.push([ring(n - 1, j + 1), ring(n - 1, j), p.len() as u32 - 1]);
        }
        for i in 1..n - 1 {
            for j in 0..s {
                f.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
                f.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
            }
        }
        TriMesh::from_faces(p, &f).unwrap()
    }

    #[test]
    fn warm_walk_matches_exact_nearest_point() {
        let r = ReferenceSurface::new(sphere(16)).unwrap();
        let mut checked = 0;
        let mut hint = 0;
        for i in 0..500 {
            let a = i as f64 * 0.37;
            let p = DVec3::new(a.cos() * (a * 0.3).sin(), a.sin() * (a * 0.3).sin(), (a * 0.3).cos()) * 1.03;
            let (q, t) = r.project(p, hint);
            let (q2, _) = r.nearest(p);
            assert!(
                (q.distance(p) - q2.distance(p)).abs() < 1e-9,
                "{i}: walk {} exact {}",
                q.distance(p),
                q2.distance(p)
            );
            hint = t;
            checked += 1;
        }
        assert_eq!(checked, 500);
    }

    #[test]
    fn curve_projection_walks_along_a_closed_polyline() {
        let pl: Vec<DVec3> = (0..32)
            .map(|i| {
                let t = i as f64 * std::f64::consts::TAU / 32.0;
                DVec3::new(t.cos(), t.sin(), 0.0)
            })
            .collect();
        let c = Curves::new(&[pl], &[true], 60.0);
        assert!(c.corners.is_empty());
        let p = DVec3::new(-1.2, 0.05, 0.1);
        let (q, s) = c.project(p, 0);
        let (q2, s2) = c.nearest(p).unwrap();
        assert!(q.distance(q2) < 1e-12 && s == s2);
    }
}

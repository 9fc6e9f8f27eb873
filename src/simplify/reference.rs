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

use crate::features::{FeatureLine, FeatureSource};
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
    /// Whether each polyline attracts nearby free vertices (feature lines do; borders are
    /// held by topology instead: only border vertices live on them).
    pub attracts: Vec<bool>,
    /// `lambda` at both ends of each segment (1 without a density map).
    pub seg_lambda: Vec<[f64; 2]>,
    /// Length of each polyline.
    pub line_len: Vec<f64>,
    /// Feature lines no longer enforced: shorter than the mesh can follow at its current
    /// edge length (see [`Curves::retire_shorter_than`]). Borders never retire.
    pub retired: Vec<bool>,
    /// Why each corner is one: `(line, shared)`, a turn or open end of `line` (`false`) or a
    /// point where `line` meets other lines (`true`).
    corner_why: Vec<Vec<(u32, bool)>>,
    /// Corners released because another corner is too near (see
    /// [`Curves::release_clusters`]).
    released: Vec<bool>,
    /// The corner at each end of each segment (`INVALID`: none).
    end_corner: Vec<[u32; 2]>,
    bvh: Option<TriangleBvh>,
    /// Index over the attracting segments only, and their segment ids.
    attract_bvh: Option<(TriangleBvh, Vec<u32>)>,
}

impl Curves {
    /// Builds curves from feature lines. Points where a line turns by more than `corner_deg`
    /// degrees, the ends of open lines, and points where lines meet become corners.
    pub fn new(lines: &[FeatureLine], corner_deg: f64) -> Curves {
        let mut c = Curves::default();
        let cos_max = corner_deg.to_radians().cos();
        let closed: Vec<bool> = lines.iter().map(|l| l.closed).collect();
        let key = |p: DVec3| p.to_array().map(f64::to_bits);
        let mut why: Vec<([u64; 3], u32, bool)> = Vec::new();
        for (i, line) in lines.iter().enumerate() {
            c.attracts.push(line.source != FeatureSource::Border);
            let pl = &line.points;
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
            why.extend(corner_points(pl, closed[i], cos_max).into_iter().map(|p| (key(p), i as u32, false)));
        }
        c.line_len = lines.iter().map(FeatureLine::length).collect();
        c.retired = vec![false; lines.len()];
        // where two lines share a point (a crease meeting a border or another crease)
        let mut on: Vec<([u64; 3], u32)> = Vec::new();
        for (i, line) in lines.iter().enumerate().filter(|(_, l)| l.points.len() >= 2) {
            let mut pts: Vec<[u64; 3]> = line.points.iter().map(|&p| key(p)).collect();
            pts.sort_unstable();
            pts.dedup();
            on.extend(pts.into_iter().map(|k| (k, i as u32)));
        }
        on.sort_unstable();
        for run in on.chunk_by(|a, b| a.0 == b.0).filter(|r| r.len() > 1) {
            why.extend(run.iter().map(|&(k, l)| (k, l, true)));
        }
        // one corner per point (ordered by coordinates), with all its reasons
        let coords = |k: &[u64; 3]| k.map(f64::from_bits);
        why.sort_by(|a, b| {
            coords(&a.0)
                .partial_cmp(&coords(&b.0))
                .unwrap_or(std::cmp::Ordering::Equal)
                .then((a.1, a.2).cmp(&(b.1, b.2)))
        });
        why.dedup();
        for run in why.chunk_by(|a, b| a.0 == b.0) {
            c.corners.push(DVec3::from_array(coords(&run[0].0)));
            c.corner_why.push(run.iter().map(|&(_, l, sh)| (l, sh)).collect());
        }
        c.released = vec![false; c.corners.len()];
        let mut at: Vec<([u64; 3], u32)> = c.corners.iter().enumerate().map(|(i, &p)| (key(p), i as u32)).collect();
        at.sort_unstable();
        let corner_at = |p: DVec3| at.binary_search_by(|e| e.0.cmp(&key(p))).map_or(INVALID, |i| at[i].1);
        c.end_corner = c.seg.iter().map(|s| s.map(corner_at)).collect();
        c.seg_lambda = vec![[1.0; 2]; c.seg.len()];
        if !c.seg.is_empty() {
            let pos: Vec<DVec3> = c.seg.iter().flat_map(|s| [s[0], s[1]]).collect();
            let tris: Vec<[u32; 3]> = (0..c.seg.len() as u32).map(|s| [2 * s, 2 * s + 1, 2 * s + 1]).collect();
            c.bvh = TriangleBvh::new(&pos, &tris).ok();
            c.index_attractors();
        }
        c
    }

    /// (Re)builds the index over the segments of the attracting lines.
    fn index_attractors(&mut self) {
        let ids: Vec<u32> =
            (0..self.seg.len() as u32).filter(|&s| self.attracts[self.curve_of[s as usize] as usize]).collect();
        let pos: Vec<DVec3> = ids.iter().flat_map(|&s| self.seg[s as usize]).collect();
        let at: Vec<[u32; 3]> = (0..ids.len() as u32).map(|i| [2 * i, 2 * i + 1, 2 * i + 1]).collect();
        self.attract_bvh = if at.is_empty() { None } else { TriangleBvh::new(&pos, &at).ok().map(|b| (b, ids)) };
    }

    /// Retires the feature lines shorter than `min_len`: they stop attracting vertices, and
    /// their corners stop being corners unless another live line still makes them one. A
    /// line that short is below what the mesh can follow at its edge length: enforcing it
    /// would pin short edges and block collapses for no visible gain. Returns whether any
    /// line retired.
    pub fn retire_shorter_than(&mut self, min_len: f64) -> bool {
        let mut any = false;
        for l in 0..self.line_len.len() {
            if self.attracts[l] && !self.retired[l] && self.line_len[l] < min_len {
                self.retired[l] = true;
                self.attracts[l] = false;
                any = true;
            }
        }
        if any {
            self.index_attractors();
        }
        any
    }

    /// True if `line` is a border or a feature line that is still enforced.
    pub fn live(&self, line: u32) -> bool {
        !self.retired[line as usize]
    }

    /// Whether corner `c` is still a corner: a turn or end of a live line, or a point where
    /// two live lines meet, and not released.
    pub fn corner_alive(&self, c: usize) -> bool {
        let why = &self.corner_why[c];
        !self.released[c]
            && (why.iter().any(|&(l, sh)| !sh && self.live(l))
                || why.iter().filter(|&&(l, sh)| sh && self.live(l)).count() >= 2)
    }

    /// True if a vertex on segment `s` moving from `old` to `q` comes nearer than `min` to
    /// a live corner at an end of `s` or of the segments next to it (nearer than it was).
    /// A corner holds a pinned vertex, which need not be a neighbour of the moving one: a
    /// vertex sliding along its line would otherwise stop exactly on the corner, where the
    /// projection onto the line ends, and once they are joined their edge has length 0
    /// (spot's control cage at 62 quads).
    pub fn squeezes_corner(&self, s: u32, old: DVec3, q: DVec3, min: f64) -> bool {
        let near = |t: u32| {
            t != INVALID
                && self.end_corner[t as usize].iter().any(|&c| {
                    c != INVALID && self.corner_alive(c as usize) && {
                        let p = self.corners[c as usize];
                        let d = p.distance(q);
                        d < min && d < p.distance(old)
                    }
                })
        };
        let [a, b] = self.link[s as usize];
        near(s) || near(a) || near(b)
    }

    /// Releases the corners of feature lines that lie within `min_dist` of another live
    /// corner: the mesh cannot give two pinned vertices that near each other edges of its
    /// length, and a quad holding both has an edge or diagonal far too short (scans have
    /// such clusters where creases meet or turn in noise). Of a cluster, the corner where
    /// the most live lines meet stays (the lowest index among equals); corners on a border
    /// never go. Returns whether any corner was released.
    pub fn release_clusters(&mut self, min_dist: f64) -> bool {
        if min_dist.is_nan() || min_dist <= 0.0 {
            return false;
        }
        let reasons = |c: usize| self.corner_why[c].iter().filter(|&&(l, _)| self.live(l)).count();
        let on_border: Vec<bool> = (0..self.corners.len())
            .map(|c| self.corner_why[c].iter().any(|&(l, _)| self.live(l) && !self.attracts[l as usize]))
            .collect();
        let mut order: Vec<usize> = (0..self.corners.len()).filter(|&c| self.corner_alive(c)).collect();
        order.sort_by_key(|&c| (!on_border[c], std::cmp::Reverse(reasons(c)), c));
        let cell = |p: DVec3| (p / min_dist).floor().as_i64vec3().to_array();
        let mut kept: std::collections::HashMap<[i64; 3], Vec<usize>> = std::collections::HashMap::new();
        let mut any = false;
        for c in order {
            let p = self.corners[c];
            let [x, y, z] = cell(p);
            let near = (-1..=1).any(|i| {
                (-1..=1).any(|j| {
                    (-1..=1).any(|k| {
                        kept.get(&[x + i, y + j, z + k])
                            .is_some_and(|v| v.iter().any(|&o| self.corners[o].distance(p) < min_dist))
                    })
                })
            });
            if near && !on_border[c] {
                self.released[c] = true;
                any = true;
            } else {
                kept.entry([x, y, z]).or_default().push(c);
            }
        }
        any
    }

    /// Index of the corner nearest to `p` within `tol`, if any.
    pub fn corner_index_near(&self, p: DVec3, tol: f64) -> Option<usize> {
        (0..self.corners.len())
            .filter(|&c| self.corners[c].distance_squared(p) <= tol * tol)
            .min_by(|&a, &b| self.corners[a].distance_squared(p).total_cmp(&self.corners[b].distance_squared(p)))
    }

    /// A segment of a live line within `tol` of `p` (the lowest id), if any.
    pub fn live_segment_near(&self, p: DVec3, tol: f64) -> Option<(DVec3, u32)> {
        (0..self.seg.len() as u32).filter(|&s| self.live(self.curve_of[s as usize])).find_map(|s| {
            let (q, _) = self.on_segment(p, s);
            (q.distance(p) <= tol).then_some((q, s))
        })
    }

    /// True if some curve attracts free vertices.
    pub fn has_attractors(&self) -> bool {
        self.attract_bvh.is_some()
    }

    /// The nearest point within `radius` on an attracting curve, and its segment.
    pub fn nearest_attractor(&self, p: DVec3, radius: f64) -> Option<(DVec3, u32)> {
        let (bvh, ids) = self.attract_bvh.as_ref()?;
        let h = bvh.closest_within(p, radius)?;
        Some((h.point, ids[h.triangle as usize]))
    }

    /// `lambda` at `p` on segment `s` (linear along the segment).
    pub fn lambda_at(&self, p: DVec3, s: u32) -> f64 {
        let (_, t) = self.on_segment(p, s);
        let [a, b] = self.seg_lambda[s as usize];
        a + (b - a) * t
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
}

/// A triangle prepared for the test "does the orthogonal projection of `p` onto the
/// triangle's plane fall strictly inside it?" (then it is the nearest point of the triangle),
/// and its unit normal. Two cache lines: a smoothing update reads the normal of its vertex's
/// triangle and then projects onto the triangle, so both come in together.
#[derive(Debug, Clone, Copy)]
#[repr(align(64))]
struct Frame {
    a: DVec3,
    e0: DVec3,
    e1: DVec3,
    /// Inverse Gram matrix of `(e0, e1)`: `[g11, -g01, g00] / det`.
    inv: [f64; 3],
    normal: DVec3,
}

impl Frame {
    fn new([a, b, c]: [DVec3; 3], normal: DVec3) -> Frame {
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
        Frame { a, e0, e1, inv, normal }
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
    /// Per triangle, what the fast inside test of [`Self::project`] needs, and its normal.
    frames: Vec<Frame>,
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
        let frames = tris
            .iter()
            .zip(&cross)
            .map(|(t, c)| Frame::new(t.map(|v| mesh.position(v)), c.normalize_or_zero()))
            .collect();
        Ok(ReferenceSurface { mesh, bvh, frames, area })
    }

    /// Unit normal of triangle `t` (zero for a degenerate one).
    #[inline]
    pub fn normal(&self, t: u32) -> DVec3 {
        self.frames[t as usize].normal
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

    /// Barycentric weights of `p`'s projection onto the plane of triangle `t` (not clamped).
    pub fn bary(&self, p: DVec3, t: u32) -> [f64; 3] {
        let f = &self.frames[t as usize];
        let d = p - f.a;
        let (r0, r1) = (d.dot(f.e0), d.dot(f.e1));
        let u = f.inv[0] * r0 + f.inv[1] * r1;
        let v = f.inv[1] * r0 + f.inv[2] * r1;
        [1.0 - u - v, u, v]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An open polyline through `pts`.
    fn line(pts: &[[f64; 3]], source: FeatureSource) -> FeatureLine {
        FeatureLine { points: pts.iter().map(|&p| DVec3::from_array(p)).collect(), closed: false, source }
    }

    /// Whether the corner at `p` is alive (`None`: no corner there).
    fn alive(c: &Curves, p: [f64; 3]) -> Option<bool> {
        c.corner_index_near(DVec3::from_array(p), 1e-9).map(|i| c.corner_alive(i))
    }

    #[test]
    fn retiring_a_line_releases_only_the_corners_it_alone_made() {
        // a long crease with a right-angle turn, a short spur meeting it at its middle, and a
        // border the spur ends on
        let long = line(&[[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [4.0, 4.0, 0.0]], FeatureSource::Crease);
        let spur = line(&[[2.0, 0.0, 0.0], [2.0, 1.0, 0.0]], FeatureSource::Crease);
        let border = line(&[[0.0, 1.0, 0.0], [2.0, 1.0, 0.0], [3.0, 1.0, 0.0]], FeatureSource::Border);
        let mut c = Curves::new(&[long, spur, border], 50.0);
        assert_eq!(alive(&c, [2.0, 0.0, 0.0]), Some(true)); // spur meets the long line
        assert_eq!(alive(&c, [2.0, 1.0, 0.0]), Some(true)); // spur meets the border
        assert_eq!(alive(&c, [1.0, 0.0, 0.0]), None);
        assert!(!c.retire_shorter_than(1.0)); // nothing shorter than 1
        assert!(c.retire_shorter_than(1.5)); // the spur (length 1); borders never retire
        assert!(c.live(0) && !c.live(1) && c.live(2));
        assert_eq!(alive(&c, [2.0, 0.0, 0.0]), Some(false)); // only the long line is left there
        assert_eq!(alive(&c, [2.0, 1.0, 0.0]), Some(false)); // inside the border now
        assert_eq!(alive(&c, [4.0, 0.0, 0.0]), Some(true)); // the long line's turn
        assert_eq!(alive(&c, [0.0, 0.0, 0.0]), Some(true)); // its end
        assert_eq!(alive(&c, [0.0, 1.0, 0.0]), Some(true)); // the border's end

        // points on the spur now belong to no live line; those on the border still do
        assert!(c.live_segment_near(DVec3::new(2.0, 0.5, 0.0), 1e-9).is_none());
        assert!(c.live_segment_near(DVec3::new(2.5, 1.0, 0.0), 1e-9).is_some());
        assert!(c.retire_shorter_than(100.0));
        assert!(!c.has_attractors());
    }

    #[test]
    fn corners_in_a_cluster_are_released_but_the_busiest() {
        // three creases meeting at the origin; creases ending 0.3 and 0.7 from it; a border
        // ending 0.5 from it
        let a = line(&[[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]], FeatureSource::Crease);
        let b = line(&[[0.0, 0.0, 0.0], [0.0, 5.0, 0.0]], FeatureSource::Crease);
        let c3 = line(&[[0.0, 0.0, 0.0], [-5.0, -5.0, 0.0]], FeatureSource::Crease);
        let d = line(&[[0.3, 0.0, 0.0], [0.3, 0.0, 5.0]], FeatureSource::Crease);
        let e = line(&[[0.7, 0.0, 0.0], [0.7, 5.0, 0.0]], FeatureSource::Crease);
        let f = line(&[[0.0, -0.5, 0.0], [0.0, -5.0, 0.0]], FeatureSource::Border);
        let mut c = Curves::new(&[a, b, c3, d, e, f], 50.0);
        let pts = [[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.7, 0.0, 0.0], [0.0, -0.5, 0.0]];
        assert_eq!(pts.map(|p| alive(&c, p)), [Some(true); 4]);
        assert!(!c.release_clusters(0.0)); // 0 keeps every corner
        assert!(!c.release_clusters(0.25)); // none is that near another
        assert!(c.release_clusters(0.35));
        // the junction of three lines stays and the end 0.3 from it goes; the end 0.7 from
        // it (0.4 from the one that went) stays, and so does the border's
        assert_eq!(pts.map(|p| alive(&c, p).unwrap()), [true, false, true, true]);
        assert!(!c.release_clusters(0.35)); // nothing more at that distance
                                            // a border corner never goes, and takes precedence: the junction, 0.5 from it, goes
        assert!(c.release_clusters(0.6));
        assert_eq!(pts.map(|p| alive(&c, p).unwrap()), [false, false, true, true]);
    }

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
        let line = FeatureLine { points: pl, closed: true, source: FeatureSource::Border };
        let c = Curves::new(&[line], 60.0);
        assert!(c.corners.is_empty());
        let p = DVec3::new(-1.2, 0.05, 0.1);
        let (q, s) = c.project(p, 0);
        let (q2, s2) = c.nearest(p).unwrap();
        assert!(q.distance(q2) < 1e-12 && s == s2);
    }
}

//! Sample buffers and the two primitives: filled triangles and round-capped thick segments.
//!
//! Everything runs on the supersampled grid (sample `(i, j)` has its centre at
//! `(i + 0.5, j + 0.5)`). Triangles are rasterized with integer edge functions on a grid of
//! 1/256 sample and the top-left rule, so adjacent triangles never leave a crack or cover a
//! sample twice, and the result is bit-exact whatever the platform's float rounding. Depth is
//! stored as `1 / view depth`, which is affine in screen space under perspective, so the
//! interpolation is exact.

use super::scene::NO_FACE;

/// Fixed-point sub-sample bits for vertex snapping.
const SUB_BITS: u32 = 8;
const SUB: f64 = (1 << SUB_BITS) as f64;
/// Largest |coordinate| in samples accepted for a triangle vertex; fitted scenes stay well
/// inside the image, so this only rejects garbage and keeps edge functions inside `i64`.
const MAX_COORD: f64 = (1u64 << 22) as f64;

/// The per-sample buffers of one picture.
#[derive(Debug)]
pub(crate) struct Samples {
    pub(crate) w: usize,
    pub(crate) h: usize,
    /// `1 / depth` of the nearest surface (0 = nothing).
    pub(crate) inv_depth: Vec<f32>,
    /// Face id of the nearest surface ([`NO_FACE`] = background).
    pub(crate) face: Vec<u32>,
    /// Coverage of the polygon edges, 0..=255.
    pub(crate) edge: Vec<u8>,
    /// Coverage of the overlay polylines, 0..=255.
    pub(crate) overlay: Vec<u8>,
}

/// A triangle vertex on the sample grid.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Vertex {
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) inv_depth: f32,
}

impl Samples {
    pub(crate) fn new(w: usize, h: usize) -> Samples {
        let n = w * h;
        Samples { w, h, inv_depth: vec![0.0; n], face: vec![NO_FACE; n], edge: vec![0; n], overlay: vec![0; n] }
    }

    /// Depth-tests and writes triangle `v` of face `face` (either orientation). Ties keep
    /// the earlier face, so the result depends only on the face order.
    pub(crate) fn fill_triangle(&mut self, v: [Vertex; 3], face: u32) {
        let ok = v.iter().all(|p| p.x.abs() < MAX_COORD && p.y.abs() < MAX_COORD && p.inv_depth > 0.0);
        if !ok {
            return; // also rejects NaN
        }
        let fx = |p: &Vertex| ((p.x * SUB).round() as i64, (p.y * SUB).round() as i64);
        let (p0, mut p1, mut p2) = (fx(&v[0]), fx(&v[1]), fx(&v[2]));
        let (z0, mut z1, mut z2) = (v[0].inv_depth, v[1].inv_depth, v[2].inv_depth);
        let mut area = orient(p0, p1, p2);
        if area == 0 {
            return;
        }
        if area < 0 {
            std::mem::swap(&mut p1, &mut p2);
            std::mem::swap(&mut z1, &mut z2);
            area = -area;
        }
        let half = 1i64 << (SUB_BITS - 1);
        let s = 1i64 << SUB_BITS;
        // Sample range whose centres (i·s + half) can lie inside the bounding box (the
        // lower bound may include one sample too many; the edge functions reject it).
        let lo_x = (p0.0.min(p1.0).min(p2.0) - half).div_euclid(s).max(0);
        let hi_x = (p0.0.max(p1.0).max(p2.0) - half).div_euclid(s).min(self.w as i64 - 1);
        let lo_y = (p0.1.min(p1.1).min(p2.1) - half).div_euclid(s).max(0);
        let hi_y = (p0.1.max(p1.1).max(p2.1) - half).div_euclid(s).min(self.h as i64 - 1);
        if lo_x > hi_x || lo_y > hi_y {
            return;
        }
        // Edge function of (a, b) at p: (b - a) × (p - a); inside when all three are ≥ 0
        // (after the swap above). Top-left rule: samples exactly on an edge belong to the
        // triangle for which the edge is "owned", so the bias is -1 for the other edges.
        let edge = |a: (i64, i64), b: (i64, i64)| {
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let owned = dy > 0 || (dy == 0 && dx < 0);
            let c = (lo_x * s + half, lo_y * s + half);
            let start = dx * (c.1 - a.1) - dy * (c.0 - a.0) - i64::from(!owned);
            (start, -dy * s, dx * s)
        };
        let (e0, e0x, e0y) = edge(p1, p2);
        let (e1, e1x, e1y) = edge(p2, p0);
        let (e2, e2x, e2y) = edge(p0, p1);
        let inv_area = 1.0 / area as f32;
        let (mut r0, mut r1, mut r2) = (e0, e1, e2);
        for y in lo_y..=hi_y {
            let row = y as usize * self.w;
            let (mut w0, mut w1, mut w2) = (r0, r1, r2);
            for x in lo_x..=hi_x {
                if (w0 | w1 | w2) >= 0 {
                    let iz = (w0 as f32 * z0 + w1 as f32 * z1 + w2 as f32 * z2) * inv_area;
                    let i = row + x as usize;
                    if iz > self.inv_depth[i] {
                        self.inv_depth[i] = iz;
                        self.face[i] = face;
                    }
                }
                w0 += e0x;
                w1 += e1x;
                w2 += e2x;
            }
            r0 += e0y;
            r1 += e1y;
            r2 += e2y;
        }
    }
}

/// Twice the signed area of (a, b, c) in fixed point (positive: clockwise on screen, as y
/// points down).
fn orient(a: (i64, i64), b: (i64, i64), c: (i64, i64)) -> i64 {
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
}

/// Visits the samples near the segment `a → b` drawn with round caps and half width
/// `half_width` (in samples): `visit(index, coverage, t)` with `coverage` in (0, 1] (a one
/// sample wide linear ramp at the border, on top of supersampling) and `t` the parameter of
/// the closest point on the segment.
///
/// Walks the major axis and visits only the band around the line, so cost is
/// O(length · width), not O(bounding box).
pub(crate) fn stroke_segment(
    w: usize,
    h: usize,
    a: (f64, f64),
    b: (f64, f64),
    half_width: f64,
    mut visit: impl FnMut(usize, f32, f64),
) {
    let finite = a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite();
    if !finite || !(half_width > 0.0) {
        return;
    }
    let reach = half_width + 0.5; // coverage reaches 0 at this distance
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    // Iterate over columns when the segment is mostly horizontal, over rows otherwise; the
    // band in the minor axis around the line has half height reach / cos(angle).
    let horizontal = dx.abs() >= dy.abs();
    let (a_major, b_major, a_minor, slope) =
        if horizontal { (a.0, b.0, a.1, if dx != 0.0 { dy / dx } else { 0.0 }) } else { (a.1, b.1, a.0, dx / dy) };
    let band = reach * (1.0 + slope * slope).sqrt() + 1.0;
    let (m_lo, m_hi) = (a_major.min(b_major), a_major.max(b_major));
    let (n_major, n_minor) = if horizontal { (w, h) } else { (h, w) };
    let first = ((m_lo - reach - 0.5).floor().max(0.0)) as usize;
    let last = ((m_hi + reach - 0.5).ceil()).min(n_major as f64 - 1.0);
    if last < 0.0 || first as f64 > last {
        return;
    }
    for i in first..=last as usize {
        let m = i as f64 + 0.5;
        let mc = m.clamp(m_lo, m_hi);
        let centre = a_minor + (mc - a_major) * slope;
        let j_lo = ((centre - band - 0.5).floor().max(0.0)) as usize;
        let j_hi = (centre + band - 0.5).ceil().min(n_minor as f64 - 1.0);
        if j_hi < 0.0 {
            continue;
        }
        for j in j_lo..=j_hi as usize {
            let (px, py) = if horizontal { (m, j as f64 + 0.5) } else { (j as f64 + 0.5, m) };
            let t = if len2 > 0.0 { (((px - a.0) * dx + (py - a.1) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
            let (qx, qy) = (a.0 + t * dx - px, a.1 + t * dy - py);
            let d = (qx * qx + qy * qy).sqrt();
            let cov = (reach - d).min(1.0);
            if cov > 0.0 {
                let idx = if horizontal { j * w + i } else { i * w + j };
                visit(idx, cov as f32, t);
            }
        }
    }
}

/// Coverage as a byte.
#[inline]
pub(crate) fn coverage_u8(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vtx(x: f64, y: f64) -> Vertex {
        Vertex { x, y, inv_depth: 1.0 }
    }

    #[test]
    fn two_triangles_of_a_square_cover_each_sample_once() {
        // Count coverage by drawing each triangle in its own buffer.
        let (a, b, c, d) = (vtx(1.3, 2.0), vtx(9.7, 1.1), vtx(10.2, 8.9), vtx(0.6, 9.0));
        let mut s1 = Samples::new(12, 12);
        s1.fill_triangle([a, b, c], 0);
        let mut s2 = Samples::new(12, 12);
        s2.fill_triangle([c, d, a], 1);
        let mut both = 0;
        let mut any = 0;
        for i in 0..144 {
            let (x, y) = (s1.face[i] != NO_FACE, s2.face[i] != NO_FACE);
            both += usize::from(x && y);
            any += usize::from(x || y);
        }
        assert_eq!(both, 0);
        assert!(any > 60, "covered {any}");
    }

    #[test]
    fn samples_exactly_on_a_shared_edge_go_to_one_triangle() {
        // The diagonal passes exactly through sample centres (k + 0.5, k + 0.5).
        let (a, b, c, d) = (vtx(0.5, 0.5), vtx(8.5, 0.5), vtx(8.5, 8.5), vtx(0.5, 8.5));
        for order in [[a, b, c], [c, b, a]] {
            let mut s1 = Samples::new(10, 10);
            s1.fill_triangle(order, 0);
            let mut s2 = Samples::new(10, 10);
            s2.fill_triangle([a, c, d], 1);
            for k in 1..8 {
                let i = k * 10 + k;
                assert!((s1.face[i] != NO_FACE) ^ (s2.face[i] != NO_FACE), "diagonal sample {k}");
            }
        }
    }

    #[test]
    fn nearer_triangle_wins() {
        let mut s = Samples::new(8, 8);
        let far = [0.25f32; 3];
        let near = [0.5f32; 3];
        let tri = |z: [f32; 3]| {
            [
                Vertex { x: 0.0, y: 0.0, inv_depth: z[0] },
                Vertex { x: 8.0, y: 0.0, inv_depth: z[1] },
                Vertex { x: 0.0, y: 8.0, inv_depth: z[2] },
            ]
        };
        s.fill_triangle(tri(near), 1);
        s.fill_triangle(tri(far), 2);
        assert_eq!(s.face[9], 1);
        assert!((s.inv_depth[9] - 0.5).abs() < 1e-6);
    }

    #[test]
    fn stroke_covers_a_band_of_the_right_width() {
        let (w, h) = (40, 20);
        let mut cov = vec![0f32; w * h];
        stroke_segment(w, h, (5.0, 10.0), (35.0, 10.0), 1.5, |i, c, _| cov[i] = cov[i].max(c));
        // Column 20: rows whose centres are within 1.5 of y = 10 are fully covered.
        let col: Vec<f32> = (0..h).map(|y| cov[y * w + 20]).collect();
        assert_eq!(col[9], 1.0);
        assert_eq!(col[10], 1.0);
        assert!(col[8] > 0.0 && col[8] < 1.0);
        assert_eq!(col[6], 0.0);
        assert_eq!(col[13], 0.0);
        // Nothing beyond the round caps.
        assert_eq!(cov[10 * w + 2], 0.0);
        assert_eq!(cov[10 * w + 38], 0.0);
    }

    #[test]
    fn steep_and_degenerate_strokes() {
        let (w, h) = (20, 40);
        let mut n = 0;
        stroke_segment(w, h, (10.0, 35.0), (10.0, 5.0), 1.0, |_, _, _| n += 1);
        assert!(n >= 2 * 30, "{n}");
        let mut dot = 0;
        stroke_segment(w, h, (10.0, 10.0), (10.0, 10.0), 2.0, |_, _, t| {
            assert_eq!(t, 0.0);
            dot += 1;
        });
        assert!(dot >= 12, "{dot}");
        stroke_segment(w, h, (f64::NAN, 1.0), (3.0, 3.0), 1.0, |_, _, _| panic!("NaN drawn"));
        stroke_segment(w, h, (-50.0, -50.0), (-40.0, -45.0), 1.0, |_, _, _| panic!("off-screen drawn"));
    }
}

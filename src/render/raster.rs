//! Tiles of samples, binning, and the two primitives: filled triangles and round-capped
//! thick segments.
//!
//! Everything runs on the supersampled grid (sample `(i, j)` has its centre at
//! `(i + 0.5, j + 0.5)`). The grid is cut into square tiles; primitives are binned to the
//! tiles their bounding boxes touch (in their original order), and each tile is drawn start
//! to finish in buffers small enough to stay in cache. A sample's value depends only on the
//! primitives covering it, in order, so tiling changes nothing in the result: tiles can be
//! drawn in any order or in parallel.
//!
//! Triangles are rasterized with integer edge functions on a grid of 1/256 sample and the
//! top-left rule, so adjacent triangles never leave a crack or cover a sample twice, and
//! coverage is exact whatever the platform's float rounding. Depth is stored as
//! `1 / view depth`, which is affine in screen space under perspective, so its interpolation
//! is exact too.

use super::scene::NO_FACE;

/// Fixed-point sub-sample bits for vertex snapping.
const SUB_BITS: u32 = 8;
const SUB: f64 = (1 << SUB_BITS) as f64;
/// Largest |coordinate| in samples accepted for a triangle vertex; fitted scenes stay well
/// inside the image, so this only rejects garbage and keeps edge functions inside `i64`.
const MAX_COORD: f64 = (1u64 << 22) as f64;

/// A rectangle of samples: `x0..x0 + w`, `y0..y0 + h`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Rect {
    pub(crate) x0: usize,
    pub(crate) y0: usize,
    pub(crate) w: usize,
    pub(crate) h: usize,
}

/// The sample grid of one picture cut into `size × size` tiles (the last row and column
/// may be smaller).
#[derive(Debug, Clone, Copy)]
pub(crate) struct TileGrid {
    pub(crate) w: usize,
    pub(crate) h: usize,
    pub(crate) size: usize,
    pub(crate) nx: usize,
    pub(crate) ny: usize,
}

impl TileGrid {
    pub(crate) fn new(w: usize, h: usize, size: usize) -> TileGrid {
        TileGrid { w, h, size, nx: w.div_ceil(size), ny: h.div_ceil(size) }
    }

    /// The samples of tile `(tx, ty)`.
    pub(crate) fn rect(&self, tx: usize, ty: usize) -> Rect {
        let (x0, y0) = (tx * self.size, ty * self.size);
        Rect { x0, y0, w: self.size.min(self.w - x0), h: self.size.min(self.h - y0) }
    }

    /// Tiles `(tx_lo, ty_lo, tx_hi, ty_hi)` (inclusive) whose samples may have their centre
    /// in the box `[x_lo, x_hi] × [y_lo, y_hi]` (sample coordinates); `None` if none or the
    /// box is not finite.
    fn tiles_of(&self, b: [f64; 4]) -> Option<[usize; 4]> {
        let [x_lo, y_lo, x_hi, y_hi] = b;
        let finite = x_lo.is_finite() && y_lo.is_finite() && x_hi.is_finite() && y_hi.is_finite();
        if !(finite && x_lo <= x_hi && y_lo <= y_hi) {
            return None;
        }
        if x_hi < 0.0 || y_hi < 0.0 || x_lo >= self.w as f64 || y_lo >= self.h as f64 {
            return None;
        }
        let cell = |v: f64, n: usize| ((v.max(0.0) as usize) / self.size).min(n - 1);
        Some([cell(x_lo, self.nx), cell(y_lo, self.ny), cell(x_hi, self.nx), cell(y_hi, self.ny)])
    }
}

/// Item indices per tile (CSR), each tile's list in increasing item order.
#[derive(Debug, Default)]
pub(crate) struct Bins {
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl Bins {
    /// Bins items `0..n` by their sample-space bounding box `bbox(i)` (`None`: not drawn).
    pub(crate) fn new(grid: &TileGrid, n: usize, bbox: impl Fn(usize) -> Option<[f64; 4]>) -> Bins {
        let ranges: Vec<Option<[usize; 4]>> = (0..n).map(|i| bbox(i).and_then(|b| grid.tiles_of(b))).collect();
        let mut count = vec![0u32; grid.nx * grid.ny + 1];
        for r in ranges.iter().flatten() {
            for ty in r[1]..=r[3] {
                for tx in r[0]..=r[2] {
                    count[ty * grid.nx + tx + 1] += 1;
                }
            }
        }
        for t in 1..count.len() {
            count[t] += count[t - 1];
        }
        let mut items = vec![0u32; count[count.len() - 1] as usize];
        let mut next = count.clone();
        for (i, r) in ranges.iter().enumerate() {
            let Some(r) = r else { continue };
            for ty in r[1]..=r[3] {
                for tx in r[0]..=r[2] {
                    let slot = &mut next[ty * grid.nx + tx];
                    items[*slot as usize] = i as u32;
                    *slot += 1;
                }
            }
        }
        Bins { starts: count, items }
    }

    /// Items of tile number `t` (`ty · nx + tx`).
    pub(crate) fn tile(&self, t: usize) -> &[u32] {
        match (self.starts.get(t), self.starts.get(t + 1)) {
            (Some(&s), Some(&e)) => &self.items[s as usize..e as usize],
            _ => &[],
        }
    }
}

/// The per-sample buffers of one tile.
#[derive(Debug)]
pub(crate) struct Samples {
    pub(crate) rect: Rect,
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
    pub(crate) fn new(rect: Rect) -> Samples {
        let n = rect.w * rect.h;
        Samples { rect, inv_depth: vec![0.0; n], face: vec![NO_FACE; n], edge: vec![0; n], overlay: vec![0; n] }
    }

    /// Clears the buffers for another tile of at most the same size.
    pub(crate) fn reset(&mut self, rect: Rect) {
        let n = rect.w * rect.h;
        self.rect = rect;
        for v in [&mut self.edge, &mut self.overlay] {
            v.clear();
            v.resize(n, 0);
        }
        self.inv_depth.clear();
        self.inv_depth.resize(n, 0.0);
        self.face.clear();
        self.face.resize(n, NO_FACE);
    }

    /// Depth-tests and writes the part inside this tile of triangle `v` of face `face`
    /// (either orientation). Ties keep the earlier face, so the result depends only on the
    /// face order.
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
        let r = self.rect;
        // Sample range whose centres (i·s + half) can lie inside the bounding box (the
        // lower bound may include one sample too many; the edge functions reject it),
        // clipped to the tile.
        let lo_x = (p0.0.min(p1.0).min(p2.0) - half).div_euclid(s).max(r.x0 as i64);
        let hi_x = (p0.0.max(p1.0).max(p2.0) - half).div_euclid(s).min((r.x0 + r.w) as i64 - 1);
        let lo_y = (p0.1.min(p1.1).min(p2.1) - half).div_euclid(s).max(r.y0 as i64);
        let hi_y = (p0.1.max(p1.1).max(p2.1) - half).div_euclid(s).min((r.y0 + r.h) as i64 - 1);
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
        let cols = (hi_x - lo_x + 1) as usize;
        for y in lo_y..=hi_y {
            let row = (y as usize - r.y0) * r.w + (lo_x as usize - r.x0);
            let depth = &mut self.inv_depth[row..row + cols];
            let faces = &mut self.face[row..row + cols];
            let (mut w0, mut w1, mut w2) = (r0, r1, r2);
            for (d, f) in depth.iter_mut().zip(faces.iter_mut()) {
                if (w0 | w1 | w2) >= 0 {
                    let iz = (w0 as f32 * z0 + w1 as f32 * z1 + w2 as f32 * z2) * inv_area;
                    if iz > *d {
                        *d = iz;
                        *f = face;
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

/// Visits the samples of `clip` near the segment `a → b` drawn with round caps and half
/// width `half_width` (in samples): `visit(index in clip, coverage, t)` with `coverage` in
/// (0, 1] (a one sample wide linear ramp at the border, on top of supersampling) and `t` the
/// parameter of the closest point on the segment.
///
/// Walks the major axis and visits only the band around the line, so cost is
/// O(length · width), not O(bounding box).
pub(crate) fn stroke_segment(
    clip: Rect,
    a: (f64, f64),
    b: (f64, f64),
    half_width: f64,
    mut visit: impl FnMut(usize, f32, f64),
) {
    let finite = a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite();
    if !finite || half_width.is_nan() || half_width <= 0.0 {
        return;
    }
    let reach = half_width + 0.5; // coverage reaches 0 at this distance
    let (reach2, solid2) = (reach * reach, (reach - 1.0).max(0.0).powi(2));
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let inv_len2 = if len2 > 0.0 { 1.0 / len2 } else { 0.0 };
    let inv_len = inv_len2.sqrt();
    // Per step along the minor axis: change of the segment parameter and of the signed
    // distance to the line.
    let horizontal = dx.abs() >= dy.abs();
    let (dt, ds) = if horizontal { (dy * inv_len2, -dx * inv_len) } else { (dx * inv_len2, dy * inv_len) };
    // Iterate over columns when the segment is mostly horizontal, over rows otherwise. A
    // sample within `reach` of the segment is within `reach / cos(angle)` of the line along
    // the minor axis, and beyond the ends within `reach` of the endpoint, so the band below
    // is exact; sample centres are at k + 0.5, hence the rounding inwards.
    let (a_major, b_major, a_minor, slope) =
        if horizontal { (a.0, b.0, a.1, if dx != 0.0 { dy / dx } else { 0.0 }) } else { (a.1, b.1, a.0, dx / dy) };
    let band = reach * (1.0 + slope * slope).sqrt();
    let (m_lo, m_hi) = (a_major.min(b_major), a_major.max(b_major));
    let (major0, n_major, minor0, n_minor) =
        if horizontal { (clip.x0, clip.w, clip.y0, clip.h) } else { (clip.y0, clip.h, clip.x0, clip.w) };
    let first = ((m_lo - reach - 0.5).ceil().max(major0 as f64)) as usize;
    let last = ((m_hi + reach - 0.5).floor()).min((major0 + n_major) as f64 - 1.0);
    if last < first as f64 {
        return;
    }
    for i in first..=last as usize {
        let m = i as f64 + 0.5;
        let mc = m.clamp(m_lo, m_hi);
        let centre = a_minor + (mc - a_major) * slope;
        let j_lo = ((centre - band - 0.5).ceil().max(minor0 as f64)) as usize;
        let j_hi = (centre + band - 0.5).floor().min((minor0 + n_minor) as f64 - 1.0);
        if j_hi < j_lo as f64 {
            continue;
        }
        // Along the minor axis the segment parameter and the signed distance to the line
        // are affine in j; only the caps need the distance to an endpoint.
        let (px0, py0) = if horizontal { (m, j_lo as f64 + 0.5) } else { (j_lo as f64 + 0.5, m) };
        let t0 = ((px0 - a.0) * dx + (py0 - a.1) * dy) * inv_len2;
        let s0 = ((px0 - a.0) * dy - (py0 - a.1) * dx) * inv_len;
        for (k, j) in (j_lo..=j_hi as usize).enumerate() {
            let k = k as f64;
            let t = t0 + k * dt;
            let d2 = if (0.0..=1.0).contains(&t) && len2 > 0.0 {
                let sd = s0 + k * ds;
                sd * sd
            } else {
                let e = if t > 0.5 { b } else { a };
                let (px, py) = if horizontal { (m, j as f64 + 0.5) } else { (j as f64 + 0.5, m) };
                (px - e.0) * (px - e.0) + (py - e.1) * (py - e.1)
            };
            if d2 >= reach2 {
                continue;
            }
            let cov = if d2 <= solid2 { 1.0 } else { (reach - d2.sqrt()).min(1.0) };
            let (x, y) = if horizontal { (i, j) } else { (j, i) };
            visit((y - clip.y0) * clip.w + (x - clip.x0), cov as f32, t.clamp(0.0, 1.0));
        }
    }
}

/// Sample-space bounding box `[x_lo, y_lo, x_hi, y_hi]` of everything
/// [`stroke_segment`] may visit.
pub(crate) fn stroke_bbox(a: (f64, f64), b: (f64, f64), half_width: f64) -> [f64; 4] {
    let r = half_width + 1.0;
    [a.0.min(b.0) - r, a.1.min(b.1) - r, a.0.max(b.0) + r, a.1.max(b.1) + r]
}

/// Sample-space bounding box of a triangle.
pub(crate) fn triangle_bbox(v: &[Vertex; 3]) -> [f64; 4] {
    let xs = [v[0].x, v[1].x, v[2].x];
    let ys = [v[0].y, v[1].y, v[2].y];
    let lo = |a: [f64; 3]| a[0].min(a[1]).min(a[2]) - 1.0;
    let hi = |a: [f64; 3]| a[0].max(a[1]).max(a[2]) + 1.0;
    [lo(xs), lo(ys), hi(xs), hi(ys)]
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

    fn full(w: usize, h: usize) -> Rect {
        Rect { x0: 0, y0: 0, w, h }
    }

    #[test]
    fn tiled_triangles_and_strokes_equal_untiled() {
        let tri = [vtx(3.2, 1.7), vtx(45.9, 20.3), vtx(11.1, 38.8)];
        let (a, b) = ((2.0, 30.0), (44.0, 5.5));
        let mut whole = Samples::new(full(48, 40));
        whole.fill_triangle(tri, 7);
        stroke_segment(whole.rect, a, b, 1.3, |i, c, _| whole.edge[i] = coverage_u8(c));
        let grid = TileGrid::new(48, 40, 16);
        assert_eq!((grid.nx, grid.ny), (3, 3));
        let bins = Bins::new(&grid, 1, |_| Some(triangle_bbox(&tri)));
        let mut tiled = Samples::new(full(48, 40));
        for ty in 0..grid.ny {
            for tx in 0..grid.nx {
                let rect = grid.rect(tx, ty);
                let mut s = Samples::new(rect);
                for _ in bins.tile(ty * grid.nx + tx) {
                    s.fill_triangle(tri, 7);
                }
                stroke_segment(rect, a, b, 1.3, |i, c, _| s.edge[i] = coverage_u8(c));
                for y in 0..rect.h {
                    for x in 0..rect.w {
                        let (g, l) = ((rect.y0 + y) * 48 + rect.x0 + x, y * rect.w + x);
                        tiled.face[g] = s.face[l];
                        tiled.inv_depth[g] = s.inv_depth[l];
                        tiled.edge[g] = s.edge[l];
                    }
                }
            }
        }
        assert_eq!(tiled.face, whole.face);
        assert_eq!(tiled.inv_depth, whole.inv_depth);
        assert_eq!(tiled.edge, whole.edge);
        assert!(whole.face.iter().filter(|&&f| f == 7).count() > 300);
    }

    #[test]
    fn bins_keep_item_order_and_skip_off_grid_items() {
        let grid = TileGrid::new(32, 32, 16);
        let boxes = [[1.0, 1.0, 20.0, 3.0], [40.0, 40.0, 50.0, 50.0], [f64::NAN, 0.0, 1.0, 1.0], [0.0, 0.0, 2.0, 2.0]];
        let bins = Bins::new(&grid, boxes.len(), |i| Some(boxes[i]));
        assert_eq!(bins.tile(0), &[0, 3]);
        assert_eq!(bins.tile(1), &[0]);
        assert!(bins.tile(2).is_empty() && bins.tile(3).is_empty() && bins.tile(99).is_empty());
    }

    #[test]
    fn two_triangles_of_a_square_cover_each_sample_once() {
        // Count coverage by drawing each triangle in its own buffer.
        let (a, b, c, d) = (vtx(1.3, 2.0), vtx(9.7, 1.1), vtx(10.2, 8.9), vtx(0.6, 9.0));
        let mut s1 = Samples::new(full(12, 12));
        s1.fill_triangle([a, b, c], 0);
        let mut s2 = Samples::new(full(12, 12));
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
            let mut s1 = Samples::new(full(10, 10));
            s1.fill_triangle(order, 0);
            let mut s2 = Samples::new(full(10, 10));
            s2.fill_triangle([a, c, d], 1);
            for k in 1..8 {
                let i = k * 10 + k;
                assert!((s1.face[i] != NO_FACE) ^ (s2.face[i] != NO_FACE), "diagonal sample {k}");
            }
        }
    }

    #[test]
    fn nearer_triangle_wins() {
        let mut s = Samples::new(full(8, 8));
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
        stroke_segment(full(w, h), (5.0, 10.0), (35.0, 10.0), 1.5, |i, c, _| cov[i] = cov[i].max(c));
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
        stroke_segment(full(w, h), (10.0, 35.0), (10.0, 5.0), 1.0, |_, _, _| n += 1);
        assert!(n >= 2 * 30, "{n}");
        let mut dot = 0;
        stroke_segment(full(w, h), (10.0, 10.0), (10.0, 10.0), 2.0, |_, _, t| {
            assert_eq!(t, 0.0);
            dot += 1;
        });
        assert!(dot >= 12, "{dot}");
        stroke_segment(full(w, h), (f64::NAN, 1.0), (3.0, 3.0), 1.0, |_, _, _| panic!("NaN drawn"));
        stroke_segment(full(w, h), (-50.0, -50.0), (-40.0, -45.0), 1.0, |_, _, _| panic!("off-screen drawn"));
    }
}

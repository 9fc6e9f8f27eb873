//! Feature and density fidelity (issue 6's measures of the paper's Sec. 4 extensions).
//!
//! **Feature fidelity**: how much of a set of feature lines (creases, borders, user lines of
//! the original mesh) lies along edges of the result. Each line segment is sampled at steps of
//! at most `tol`, the distance of each sample to the nearest edge of the result is measured
//! exactly (point-segment distance through a uniform grid over the result's edges), and the
//! sample's share of the line length counts as *covered* when that distance is at most
//! `tol = tol_rel_mu * mu`, `mu = sqrt(area / faces)` of the result. This is the definition
//! of the project's evaluator (`creases.py`): same sampling, same `mu`, same tolerance.
//!
//! **Density fidelity**: given the importance `lambda` prescribed at the vertices of the
//! original mesh (the relative edge length asked for, as `--sizing` takes it), each edge of
//! the result has an *achieved* length and a *prescribed* relative length, `lambda` at the
//! closest point of the original to the edge's midpoint (interpolated in its triangle).
//! Reported: the Pearson correlation of log achieved and log prescribed length over the edges,
//! and, with the edges split into a finer and a coarser part at the middle of the range of
//! prescribed values (5th to 95th percentile), the ratio of the mean achieved lengths of the
//! coarser and the finer part next to the same ratio of the prescribed values (a map asking
//! for 2x finer edges in one half should give about 2).

use crate::mesh::PolyMesh;
use crate::surface::TriangleBvh;
use glam::DVec3;
use serde::Serialize;

/// Feature fidelity of a mesh against feature lines (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FeatureFidelity {
    /// Total length of the feature lines.
    pub length: f64,
    /// Fraction of that length within `tol` of an edge of the mesh (1 without lines).
    pub covered: f64,
    /// Largest distance of a feature-line sample from the nearest mesh edge, as a fraction of
    /// the bounding-box diagonal of the feature lines' mesh.
    pub max_distance_rel_diag: f64,
    /// Mean distance (length-weighted), as a fraction of `mu`.
    pub mean_distance_rel_mu: f64,
    /// The tolerance used, in model units.
    pub tol: f64,
    /// `mu` of the mesh.
    pub mu: f64,
}

/// `sqrt(area / faces)` of a polygon mesh (faces fan-triangulated).
pub fn mu_of(mesh: &PolyMesh) -> f64 {
    let mut area = 0.0;
    let mut n = 0usize;
    for f in mesh.faces() {
        n += 1;
        let p0 = mesh.positions[f[0] as usize];
        for k in 1..f.len().saturating_sub(1) {
            let (a, b) = (mesh.positions[f[k] as usize], mesh.positions[f[k + 1] as usize]);
            area += 0.5 * (a - p0).cross(b - p0).length();
        }
    }
    (area / n.max(1) as f64).sqrt()
}

/// The undirected edges of a polygon mesh, each once, sorted.
pub(crate) fn edges_of(mesh: &PolyMesh) -> Vec<[u32; 2]> {
    let mut e: Vec<[u32; 2]> = Vec::new();
    for f in mesh.faces() {
        for k in 0..f.len() {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            e.push([a.min(b), a.max(b)]);
        }
    }
    e.sort_unstable();
    e.dedup();
    e
}

/// A uniform grid over segments for exact nearest-segment queries.
struct SegmentGrid {
    segs: Vec<(DVec3, DVec3)>,
    origin: DVec3,
    cell: f64,
    dims: [i64; 3],
    /// CSR: `start[c]..start[c + 1]` indexes `items` for cell `c`.
    start: Vec<u32>,
    items: Vec<u32>,
}

fn point_segment_distance(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    p.distance(crate::surface::triangle::closest_on_segment(p, a, b).0)
}

impl SegmentGrid {
    fn new(segs: Vec<(DVec3, DVec3)>) -> SegmentGrid {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        let mut total = 0.0;
        for &(a, b) in &segs {
            lo = lo.min(a.min(b));
            hi = hi.max(a.max(b));
            total += a.distance(b);
        }
        let mean = total / segs.len().max(1) as f64;
        let ext = (hi - lo).max(DVec3::splat(1e-12));
        // about one segment per cell, and at most ~2^21 cells
        let mut cell = mean.max(ext.max_element() / 128.0).max(1e-12);
        while (ext / cell).ceil().element_product() > 2_097_152.0 {
            cell *= 1.5;
        }
        let dims = [0, 1, 2].map(|i| ((ext[i] / cell).ceil() as i64).max(1));
        let ncell = (dims[0] * dims[1] * dims[2]) as usize;
        let cell_of = |p: DVec3| {
            let c = ((p - lo) / cell).floor();
            [0, 1, 2].map(|i| (c[i] as i64).clamp(0, dims[i] - 1))
        };
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        for (s, &(a, b)) in segs.iter().enumerate() {
            let (c0, c1) = (cell_of(a.min(b)), cell_of(a.max(b)));
            for z in c0[2]..=c1[2] {
                for y in c0[1]..=c1[1] {
                    for x in c0[0]..=c1[0] {
                        pairs.push((((z * dims[1] + y) * dims[0] + x) as u32, s as u32));
                    }
                }
            }
        }
        pairs.sort_unstable();
        let mut start = vec![0u32; ncell + 1];
        for &(c, _) in &pairs {
            start[c as usize + 1] += 1;
        }
        for i in 0..ncell {
            start[i + 1] += start[i];
        }
        SegmentGrid { segs, origin: lo, cell, dims, start, items: pairs.into_iter().map(|(_, s)| s).collect() }
    }

    /// Distance from `p` to the nearest segment (infinite without segments).
    fn distance(&self, p: DVec3) -> f64 {
        if self.segs.is_empty() {
            return f64::INFINITY;
        }
        let c = ((p - self.origin) / self.cell).floor();
        let c = [0, 1, 2].map(|i| (c[i] as i64).clamp(0, self.dims[i] - 1));
        // distance from p to the grid box (p may be outside it)
        let hi = self.origin + DVec3::new(self.dims[0] as f64, self.dims[1] as f64, self.dims[2] as f64) * self.cell;
        let outside = (self.origin - p).max(p - hi).max(DVec3::ZERO).length();
        let mut best = f64::INFINITY;
        let max_r = self.dims.iter().copied().max().unwrap_or(1);
        for r in 0..=max_r {
            for z in (c[2] - r).max(0)..=(c[2] + r).min(self.dims[2] - 1) {
                for y in (c[1] - r).max(0)..=(c[1] + r).min(self.dims[1] - 1) {
                    let on_shell_zy = (z - c[2]).abs() == r || (y - c[1]).abs() == r;
                    // off the shell in z and y, only the two ends of the row are new cells
                    let step = if on_shell_zy || r == 0 { 1 } else { 2 * r as usize };
                    for x in (c[0] - r..=c[0] + r).step_by(step) {
                        if x < 0 || x >= self.dims[0] {
                            continue;
                        }
                        let id = ((z * self.dims[1] + y) * self.dims[0] + x) as usize;
                        for &s in &self.items[self.start[id] as usize..self.start[id + 1] as usize] {
                            let (a, b) = self.segs[s as usize];
                            best = best.min(point_segment_distance(p, a, b));
                        }
                    }
                }
            }
            // every unvisited cell is farther than r cells from p's cell
            if best <= outside + r as f64 * self.cell {
                break;
            }
        }
        best
    }
}

/// Feature fidelity of `mesh` against the segments `lines` (see the module docs);
/// `diag` is the bounding-box diagonal the max distance is reported against (the original's).
pub fn feature_fidelity(mesh: &PolyMesh, lines: &[(DVec3, DVec3)], tol_rel_mu: f64, diag: f64) -> FeatureFidelity {
    let mu = mu_of(mesh);
    let tol = tol_rel_mu * mu;
    let p = &mesh.positions;
    let grid = SegmentGrid::new(edges_of(mesh).iter().map(|&[a, b]| (p[a as usize], p[b as usize])).collect());
    let (mut length, mut covered, mut max_d, mut sum_d) = (0.0, 0.0, 0.0f64, 0.0);
    for &(a, b) in lines {
        let l = a.distance(b);
        let k = ((l / tol.max(1e-300)).ceil() as usize).clamp(1, 1 << 20);
        let w = l / k as f64;
        for i in 0..k {
            let d = grid.distance(a.lerp(b, (i as f64 + 0.5) / k as f64));
            length += w;
            sum_d += d * w;
            max_d = max_d.max(d);
            if d <= tol {
                covered += w;
            }
        }
    }
    FeatureFidelity {
        length,
        covered: if length > 0.0 { covered / length } else { 1.0 },
        max_distance_rel_diag: if length > 0.0 { max_d / diag.max(1e-300) } else { 0.0 },
        mean_distance_rel_mu: if length > 0.0 { sum_d / length / mu.max(1e-300) } else { 0.0 },
        tol,
        mu,
    }
}

/// The feature segments of an original mesh by the evaluator's rule: every border edge, and
/// every edge between two triangles whose normals differ by more than `angle_deg` (polygons
/// are fan-triangulated first, so a non-planar quad's own diagonal can count).
pub fn crease_segments(orig: &PolyMesh, angle_deg: f64) -> Vec<(DVec3, DVec3)> {
    let p = &orig.positions;
    let mut tris: Vec<[u32; 3]> = Vec::new();
    for f in orig.faces() {
        for k in 1..f.len().saturating_sub(1) {
            tris.push([f[0], f[k], f[k + 1]]);
        }
    }
    let normal = |t: &[u32; 3]| {
        let [a, b, c] = t.map(|i| p[i as usize]);
        (b - a).cross(c - a).normalize_or_zero()
    };
    let mut half: Vec<([u32; 2], u32)> = Vec::new();
    for (i, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            half.push(([a.min(b), a.max(b)], i as u32));
        }
    }
    half.sort_unstable();
    let cos_t = angle_deg.to_radians().cos();
    let mut out = Vec::new();
    let mut i = 0;
    while i < half.len() {
        let mut j = i + 1;
        while j < half.len() && half[j].0 == half[i].0 {
            j += 1;
        }
        let e = half[i].0;
        let feature = match j - i {
            1 => true,
            2 => normal(&tris[half[i].1 as usize]).dot(normal(&tris[half[i + 1].1 as usize])) < cos_t,
            _ => false,
        };
        if feature {
            out.push((p[e[0] as usize], p[e[1] as usize]));
        }
        i = j;
    }
    out
}

/// Density fidelity of a result (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DensityFidelity {
    /// Pearson correlation of log achieved and log prescribed edge length over the edges.
    pub correlation: f64,
    /// Mean prescribed value of the edges in the coarser part over that of the finer part
    /// (split at the middle of the range of prescribed values; 1 if one part is empty).
    pub prescribed_ratio: f64,
    /// The same ratio of the achieved mean edge lengths.
    pub achieved_ratio: f64,
    /// Edges measured.
    pub edges: usize,
}

/// Density fidelity of `mesh` against `lambda` given per vertex of the triangle mesh
/// (`positions`, `triangles`), interpolated barycentrically at the closest point.
///
/// # Errors
/// When the original cannot be indexed or `lambda` does not match its vertices.
pub fn density_fidelity(
    mesh: &PolyMesh,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    lambda: &[f64],
) -> Result<DensityFidelity, String> {
    if lambda.len() != positions.len() {
        return Err(format!("{} density values for {} vertices", lambda.len(), positions.len()));
    }
    let bvh = TriangleBvh::new(positions, triangles).map_err(|e| e.to_string())?;
    let p = &mesh.positions;
    let mut pairs: Vec<(f64, f64)> = Vec::new();
    for [a, b] in edges_of(mesh) {
        let (pa, pb) = (p[a as usize], p[b as usize]);
        let m = (pa + pb) * 0.5;
        let hit = bvh.closest(m);
        let t = triangles[hit.triangle as usize];
        let w = hit.bary;
        let lam = w.x * lambda[t[0] as usize] + w.y * lambda[t[1] as usize] + w.z * lambda[t[2] as usize];
        let l = pa.distance(pb);
        if lam > 0.0 && l > 0.0 {
            pairs.push((lam, l));
        }
    }
    if pairs.len() < 2 {
        return Err("fewer than two measurable edges".into());
    }
    let n = pairs.len() as f64;
    let (mx, my) = pairs.iter().fold((0.0, 0.0), |s, &(x, y)| (s.0 + x.ln(), s.1 + y.ln()));
    let (mx, my) = (mx / n, my / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for &(x, y) in &pairs {
        let (dx, dy) = (x.ln() - mx, y.ln() - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    let correlation = if sxx > 0.0 && syy > 0.0 { sxy / (sxx * syy).sqrt() } else { 0.0 };
    // the finer and the coarser part: prescribed values below and above the middle of their
    // range (5th to 95th percentile, so that a few outliers do not move the split); unlike a
    // split by edge count, this does not depend on how many edges the result put where
    let mut vals: Vec<f64> = pairs.iter().map(|p| p.0).collect();
    vals.sort_by(f64::total_cmp);
    let pct = |q: f64| vals[((vals.len() - 1) as f64 * q).round() as usize];
    let split = 0.5 * (pct(0.05) + pct(0.95));
    let fine: Vec<(f64, f64)> = pairs.iter().copied().filter(|p| p.0 < split).collect();
    let coarse: Vec<(f64, f64)> = pairs.iter().copied().filter(|p| p.0 >= split).collect();
    let mean = |s: &[(f64, f64)], pick: fn(&(f64, f64)) -> f64| s.iter().map(pick).sum::<f64>() / s.len() as f64;
    let ratio = |pick: fn(&(f64, f64)) -> f64| {
        if fine.is_empty() || coarse.is_empty() {
            1.0
        } else {
            mean(&coarse, pick) / mean(&fine, pick)
        }
    };
    Ok(DensityFidelity {
        correlation,
        prescribed_ratio: ratio(|p| p.0),
        achieved_ratio: ratio(|p| p.1),
        edges: pairs.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: u32) -> PolyMesh {
        crate::simplify::doc_grid(n).to_poly()
    }

    #[test]
    fn a_line_along_grid_edges_is_covered_and_one_across_is_not() {
        let g = grid(8);
        let along = [(DVec3::new(0.0, 3.0, 0.0), DVec3::new(8.0, 3.0, 0.0))];
        let f = feature_fidelity(&g, &along, 0.02, 1.0);
        assert_eq!(f.covered, 1.0);
        assert!(f.max_distance_rel_diag < 1e-12);
        assert!((f.length - 8.0).abs() < 1e-9 && (f.mu - 1.0).abs() < 1e-12);
        // y = 3.5 is half a cell from the nearest edges except where it crosses x = i
        let mid = [(DVec3::new(0.0, 3.5, 0.0), DVec3::new(8.0, 3.5, 0.0))];
        let f = feature_fidelity(&g, &mid, 0.02, 1.0);
        assert!(f.covered < 0.05, "{f:?}");
        // (samples sit in the middle of steps of at most tol: the worst is within tol of 0.5)
        assert!((f.max_distance_rel_diag - 0.5).abs() <= 0.02, "{f:?}");
        // a point above the grid: the distance is exact outside the grid box as well
        let up = [(DVec3::new(4.0, 4.0, 2.0), DVec3::new(4.0, 4.0, 2.0 + 1e-9))];
        assert!((feature_fidelity(&g, &up, 0.02, 1.0).max_distance_rel_diag - 2.0).abs() < 1e-6);
    }

    #[test]
    fn creases_of_a_cube_are_its_twelve_edges() {
        let p: Vec<DVec3> =
            (0..8).map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64)).collect();
        let f = vec![
            vec![0, 2, 3, 1],
            vec![4, 5, 7, 6],
            vec![0, 1, 5, 4],
            vec![2, 6, 7, 3],
            vec![0, 4, 6, 2],
            vec![1, 3, 7, 5],
        ];
        let cube = PolyMesh::from_faces(p, &f);
        let s = crease_segments(&cube, 40.0);
        assert_eq!(s.len(), 12);
        let total: f64 = s.iter().map(|(a, b)| a.distance(*b)).sum();
        assert!((total - 12.0).abs() < 1e-12);
        assert_eq!(feature_fidelity(&cube, &s, 0.02, 3f64.sqrt()).covered, 1.0);
    }

    #[test]
    fn density_of_a_graded_grid_is_measured() {
        // columns of width 1 for x < 8 and 2 for x >= 8: lambda asks for exactly that
        let xs: Vec<f64> = (0..=8).map(|i| i as f64).chain((1..=4).map(|i| 8.0 + 2.0 * i as f64)).collect();
        let n = xs.len() as u32 - 1;
        let mut p = Vec::new();
        for j in 0..=8 {
            for &x in &xs {
                p.push(DVec3::new(x, j as f64 * 1.5, 0.0));
            }
        }
        let mut f = Vec::new();
        let mut t = Vec::new();
        for j in 0..8 {
            for i in 0..n {
                let a = j * (n + 1) + i;
                f.push(vec![a, a + 1, a + n + 2, a + n + 1]);
                t.push([a, a + 1, a + n + 2]);
                t.push([a, a + n + 2, a + n + 1]);
            }
        }
        let mesh = PolyMesh::from_faces(p.clone(), &f);
        let lambda: Vec<f64> = p.iter().map(|q| if q.x < 8.0 { 1.0 } else { 2.0 }).collect();
        let d = density_fidelity(&mesh, &p, &t, &lambda).unwrap();
        assert!(d.correlation > 0.5, "{d:?}");
        assert!(d.prescribed_ratio > 1.3 && d.achieved_ratio > 1.2, "{d:?}");
    }
}

//! Sampled two-sided Hausdorff distance between two triangulated surfaces.
//!
//! Sampling of a surface S (triangles T with positions P), with budget `N`:
//! - **vertices**: every vertex used by a triangle, once;
//! - **edges**: every unique undirected edge of T (for a triangulated quad mesh this
//!   includes the split diagonals, as MeshLab sees them). `N` samples are shared out by
//!   length with a systematic (cumulative, floor) allocation in edge order, each edge
//!   getting at least one; an edge with `k` samples gets them at `t = i / (k + 1)`,
//!   `i = 1..=k`, as MeshLab's `EdgeUniform` (the endpoints are vertex samples already), so
//!   a single sample is the midpoint;
//! - **faces**: `N` samples shared out by area the same way, each triangle getting at
//!   least `min_face_samples`; a triangle with `k` samples gets the first `k` points of
//!   the R2 low-discrepancy sequence (Roberts 2018) shifted by a per-triangle offset from
//!   a fixed hash of `(seed, triangle)`, folded into the triangle (`u + v > 1` →
//!   `(1 - u, 1 - v)`). This is a stratified, area-uniform and fully deterministic pattern.
//!
//! Each sample's distance to the other surface is exact (a [`TriangleBvh`] query,
//! warm-started from the previous sample's triangle).
//!
//! **Weights.** The per-element minimums oversample small elements, which would bias
//! means towards them. So every sample carries a weight: 1 for a vertex,
//! `length · N / (k · total length)` for one of the `k` samples of an edge, and
//! `area · N / (k · total area)` for one of the `k` samples of a triangle. The vertex,
//! edge and face sets thus weigh `V`, `N` and `N` in total, exactly as the `V + N + N`
//! uniformly distributed samples of MeshLab's filter (vertices, `EdgeUniform`,
//! `Montecarlo`), and the face-only mean is the area-weighted mean distance. Means and
//! RMS are weighted; the max is over all samples.
//!
//! **Determinism.** Work is cut into fixed chunks of primitives that depend only on the meshes, each chunk
//! reduced in order and the chunk results reduced in order, so results are bit-identical
//! for any number of threads.

use super::geometry::triangulate;
use super::{MetricsError, Role};
use crate::surface::TriangleBvh;
use crate::PolyMesh;
use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicU64, Ordering};

/// How to sample for [`super::hausdorff()`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HausdorffOptions {
    /// Edge and face sample budget `N` per direction (each of the two sets gets about `N`,
    /// plus the per-element minimums). `None` (the default) is the evaluator's
    /// `10 · max(#triangles)` clamped to `[1e5, 2e6]`.
    pub samples: Option<u64>,
    /// Minimum face samples per triangle (default 10).
    pub min_face_samples: u32,
    /// Seed of the per-triangle offsets (default 0; any fixed value is deterministic).
    pub seed: u64,
}

impl Default for HausdorffOptions {
    fn default() -> Self {
        HausdorffOptions { samples: None, min_face_samples: 10, seed: 0 }
    }
}

impl HausdorffOptions {
    /// Options with an explicit sample budget `N`.
    #[must_use]
    pub fn with_samples(samples: u64) -> Self {
        HausdorffOptions { samples: Some(samples), ..Default::default() }
    }
}

/// Distances from the samples of one surface to the other.
///
/// Relative values are fractions of the reference's bounding-box diagonal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DirectedDistance {
    /// All samples.
    pub samples: u64,
    /// Vertex samples.
    pub vertex_samples: u64,
    /// Edge samples.
    pub edge_samples: u64,
    /// Face samples.
    pub face_samples: u64,
    /// Largest distance (relative).
    pub max: f64,
    /// Weighted mean over all samples (relative): vertices, edges and faces weigh `V`, `N`
    /// and `N` (see the module docs), like the samples of MeshLab's filter.
    pub mean: f64,
    /// Weighted root mean square over all samples (relative).
    pub rms: f64,
    /// Mean over the vertex samples (relative).
    pub mean_vertices: f64,
    /// Length-weighted mean over the edge samples (relative).
    pub mean_edges: f64,
    /// Area-weighted mean over the face samples only (relative): the mean distance of the
    /// surface, without the extra weight MeshLab's vertex and edge samples give to edges.
    pub mean_faces: f64,
    /// Largest distance in model units.
    pub max_abs: f64,
    /// The sample where the largest distance occurs.
    pub max_at: [f64; 3],
}

/// Two-sided sampled Hausdorff distance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Hausdorff {
    /// The normaliser: the reference's bounding-box diagonal (of vertices used by its
    /// triangles).
    pub reference_bbox_diagonal: f64,
    /// The budget `N` used.
    pub samples_param: u64,
    /// Samples of the mesh, measured against the reference.
    pub mesh_to_reference: DirectedDistance,
    /// Samples of the reference, measured against the mesh.
    pub reference_to_mesh: DirectedDistance,
    /// Symmetric Hausdorff distance: the larger of the two maxima (relative).
    pub max: f64,
    /// Weighted mean over the samples of both directions (relative).
    pub mean: f64,
    /// Weighted RMS over the samples of both directions (relative).
    pub rms: f64,
}

/// A triangulated surface ready for sampling and queries.
pub(super) struct Surface<'a> {
    pub positions: &'a [DVec3],
    pub tris: Vec<[u32; 3]>,
    pub bvh: TriangleBvh,
}

impl<'a> Surface<'a> {
    pub fn new(positions: &'a [DVec3], tris: Vec<[u32; 3]>, role: Role) -> Result<Self, MetricsError> {
        let bvh = TriangleBvh::new(positions, &tris).map_err(|cause| MetricsError::Surface { role, cause })?;
        Ok(Surface { positions, tris, bvh })
    }

    /// The triangulated surfaces of a mesh and its reference, built in parallel (the
    /// result does not depend on it). On failure the mesh's error wins.
    pub fn pair<'m>(mesh: &'m PolyMesh, reference: &'m PolyMesh) -> Result<(Surface<'m>, Surface<'m>), MetricsError> {
        let (m, r) = rayon::join(
            || Surface::new(&mesh.positions, triangulate(mesh), Role::Mesh),
            || Surface::new(&reference.positions, triangulate(reference), Role::Reference),
        );
        Ok((m?, r?))
    }

    /// Bounding-box diagonal of the vertices used by triangles.
    pub fn bbox_diagonal(&self) -> f64 {
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for &v in self.tris.iter().flatten() {
            lo = lo.min(self.positions[v as usize]);
            hi = hi.max(self.positions[v as usize]);
        }
        (hi - lo).length()
    }
}

/// Where the samples of a surface are.
struct Plan {
    vertices: Vec<u32>,
    edges: Vec<[u32; 2]>,
    edge_k: Vec<u32>,
    /// Weight of each sample of an edge: `length · N / (k · total length)`.
    edge_w: Vec<f64>,
    face_k: Vec<u32>,
    /// Weight of each sample of a triangle: `area · N / (k · total area)`.
    face_w: Vec<f64>,
    totals: [u64; 3],
}

/// Per-sample weights that make `k` samples of each element stand for its share
/// `weight / total` of a budget of `budget` samples (1 each if the total is not positive).
fn sample_weights(weights: &[f64], k: &[u32], budget: u64) -> Vec<f64> {
    let total: f64 = weights.iter().sum();
    if !(total > 0.0 && total.is_finite()) {
        return vec![1.0; weights.len()];
    }
    weights.iter().zip(k).map(|(&w, &k)| w * budget as f64 / (total * f64::from(k.max(1)))).collect()
}

/// Systematic allocation of `budget` by `weights`, at least `min` each.
fn allocate(weights: &[f64], budget: u64, min: u32) -> Vec<u32> {
    let total: f64 = weights.iter().sum();
    if !(total > 0.0 && total.is_finite()) {
        return vec![min.max(1); weights.len()];
    }
    let (mut acc, mut prev) = (0.0f64, 0u64);
    weights
        .iter()
        .map(|&w| {
            acc += w;
            let cur = ((budget as f64 * acc / total).floor() as u64).min(budget);
            let k = cur.saturating_sub(prev);
            prev = prev.max(cur);
            (k.min(u32::MAX as u64) as u32).max(min)
        })
        .collect()
}

impl Plan {
    fn new(s: &Surface, budget: u64, min_face: u32) -> Plan {
        let p = s.positions;
        let mut vertices: Vec<u32> = s.tris.iter().flatten().copied().collect();
        vertices.sort_unstable();
        vertices.dedup();
        let mut edges: Vec<[u32; 2]> = s
            .tris
            .iter()
            .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
            .filter(|[a, b]| a != b)
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect();
        edges.sort_unstable();
        edges.dedup();
        let lengths: Vec<f64> = edges.iter().map(|&[a, b]| p[a as usize].distance(p[b as usize])).collect();
        let areas: Vec<f64> = s
            .tris
            .iter()
            .map(|t| super::geometry::tri_area(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]))
            .collect();
        let edge_k = allocate(&lengths, budget, 1);
        let face_k = allocate(&areas, budget, min_face);
        let edge_w = sample_weights(&lengths, &edge_k, budget);
        let face_w = sample_weights(&areas, &face_k, budget);
        let totals = [
            vertices.len() as u64,
            edge_k.iter().map(|&k| u64::from(k)).sum(),
            face_k.iter().map(|&k| u64::from(k)).sum(),
        ];
        Plan { vertices, edges, edge_k, edge_w, face_k, face_w, totals }
    }
}

/// Partial sums of one chunk (or of everything). Sums are weighted (see the module docs).
#[derive(Clone, Copy)]
struct Acc {
    n: u64,
    w: f64,
    wd: f64,
    wd2: f64,
    max: f64,
    max_at: DVec3,
    /// Weight and weighted distance sums per sample kind (vertex, edge, face).
    kind_w: [f64; 3],
    kind_wd: [f64; 3],
}

impl Acc {
    const ZERO: Acc =
        Acc { n: 0, w: 0.0, wd: 0.0, wd2: 0.0, max: -1.0, max_at: DVec3::ZERO, kind_w: [0.0; 3], kind_wd: [0.0; 3] };

    /// Adds a sample at `x` with squared distance `d_sq` and weight `w`; returns the distance.
    #[inline]
    fn add(&mut self, x: DVec3, d_sq: f64, w: f64, kind: usize) -> f64 {
        let d = d_sq.sqrt();
        self.kind_w[kind] += w;
        self.kind_wd[kind] += w * d;
        self.n += 1;
        self.w += w;
        self.wd += w * d;
        self.wd2 += w * d_sq;
        if d > self.max {
            self.max = d;
            self.max_at = x;
        }
        d
    }

    fn merge(&mut self, o: &Acc) {
        self.n += o.n;
        self.w += o.w;
        self.wd += o.wd;
        self.wd2 += o.wd2;
        for k in 0..3 {
            self.kind_w[k] += o.kind_w[k];
            self.kind_wd[k] += o.kind_wd[k];
        }
        if o.max > self.max {
            self.max = o.max;
            self.max_at = o.max_at;
        }
    }

    fn mean(&self) -> f64 {
        if self.w > 0.0 {
            self.wd / self.w
        } else {
            0.0
        }
    }

    fn kind_mean(&self, kind: usize) -> f64 {
        if self.kind_w[kind] > 0.0 {
            self.kind_wd[kind] / self.kind_w[kind]
        } else {
            0.0
        }
    }

    fn rms(&self) -> f64 {
        if self.w > 0.0 {
            (self.wd2 / self.w).sqrt()
        } else {
            0.0
        }
    }
}

/// Primitives per work item (fixed, so the reduction order never depends on threads).
const VERTEX_CHUNK: usize = 8192;
const EDGE_CHUNK: usize = 2048;
const FACE_CHUNK: usize = 1024;

/// The R2 sequence's generators: 1/g and 1/g² for the plastic number g.
const R2: (f64, f64) = (0.754_877_666_246_692_8, 0.569_840_290_998_053_3);

/// A fixed 64-bit mix (splitmix64's finaliser).
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn unit(z: u64) -> f64 {
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// Barycentric `(v, w)` of face sample `i` of triangle `t`.
#[inline]
pub(super) fn face_sample(seed: u64, t: u32, i: u32) -> (f64, f64) {
    let h = mix(seed ^ mix(u64::from(t).wrapping_add(0x9e37_79b9_7f4a_7c15)));
    let (ox, oy) = (unit(h), unit(mix(h)));
    let k = f64::from(i) + 1.0;
    let (u, v) = ((ox + k * R2.0).fract(), (oy + k * R2.1).fract());
    if u + v > 1.0 {
        (1.0 - u, 1.0 - v)
    } else {
        (u, v)
    }
}

enum Item {
    Vertices(usize, usize),
    Edges(usize, usize),
    Faces(usize, usize),
}

/// Samples `from` as planned and measures against `to`.
fn directed(from: &Surface, to: &Surface, plan: &Plan, seed: u64, progress: &Progress) -> Acc {
    let p = from.positions;
    let mut items = Vec::new();
    for s in (0..plan.vertices.len()).step_by(VERTEX_CHUNK) {
        items.push(Item::Vertices(s, (s + VERTEX_CHUNK).min(plan.vertices.len())));
    }
    for s in (0..plan.edges.len()).step_by(EDGE_CHUNK) {
        items.push(Item::Edges(s, (s + EDGE_CHUNK).min(plan.edges.len())));
    }
    for s in (0..from.tris.len()).step_by(FACE_CHUNK) {
        items.push(Item::Faces(s, (s + FACE_CHUNK).min(from.tris.len())));
    }
    let parts: Vec<Acc> = items
        .par_iter()
        .map(|item| {
            let mut acc = Acc::ZERO;
            let mut hint = u32::MAX;
            let mut query = |x: DVec3, w: f64, kind: usize, acc: &mut Acc| {
                let (d, t) = to.bvh.distance_sq_hinted(x, hint);
                hint = t;
                acc.add(x, d, w, kind)
            };
            match *item {
                Item::Vertices(s, e) => {
                    for &v in &plan.vertices[s..e] {
                        query(p[v as usize], 1.0, 0, &mut acc);
                    }
                }
                Item::Edges(s, e) => {
                    for j in s..e {
                        let [a, b] = plan.edges[j];
                        let (pa, pb, k, w) = (p[a as usize], p[b as usize], plan.edge_k[j], plan.edge_w[j]);
                        for i in 0..k {
                            let t = (f64::from(i) + 1.0) / (f64::from(k) + 1.0);
                            query(pa + (pb - pa) * t, w, 1, &mut acc);
                        }
                    }
                }
                Item::Faces(s, e) => {
                    for t in s..e {
                        let [a, b, c] = from.tris[t].map(|v| p[v as usize]);
                        let wt = plan.face_w[t];
                        for i in 0..plan.face_k[t] {
                            let (v, w) = face_sample(seed, t as u32, i);
                            query(a + (b - a) * v + (c - a) * w, wt, 2, &mut acc);
                        }
                    }
                }
            }
            progress.add(acc.n);
            acc
        })
        .collect();
    let mut total = Acc::ZERO;
    for part in &parts {
        total.merge(part);
    }
    total
}

/// Progress reporting shared by the worker threads.
pub(super) struct Progress<'a> {
    pub callback: Option<&'a (dyn Fn(u64, u64) + Sync)>,
    pub done: AtomicU64,
    pub total: u64,
}

impl Progress<'_> {
    fn add(&self, n: u64) {
        let done = self.done.fetch_add(n, Ordering::Relaxed) + n;
        if let Some(cb) = self.callback {
            cb(done.min(self.total), self.total);
        }
    }
}

fn finish(acc: &Acc, totals: [u64; 3], diag: f64) -> DirectedDistance {
    DirectedDistance {
        samples: acc.n,
        vertex_samples: totals[0],
        edge_samples: totals[1],
        face_samples: totals[2],
        max: acc.max.max(0.0) / diag,
        mean: acc.mean() / diag,
        rms: acc.rms() / diag,
        mean_vertices: acc.kind_mean(0) / diag,
        mean_edges: acc.kind_mean(1) / diag,
        mean_faces: acc.kind_mean(2) / diag,
        max_abs: acc.max.max(0.0),
        max_at: acc.max_at.to_array(),
    }
}

/// The default budget: `10 · max(#triangles)` clamped to `[1e5, 2e6]`.
pub(super) fn default_budget(a: usize, b: usize) -> u64 {
    (10 * a.max(b) as u64).clamp(100_000, 2_000_000)
}

/// Two-sided distance between `mesh` and `reference`, normalised by the reference's
/// bounding-box diagonal.
pub(super) fn two_sided(
    mesh: &Surface,
    reference: &Surface,
    opts: &super::HausdorffOptions,
    callback: Option<&(dyn Fn(u64, u64) + Sync)>,
) -> Hausdorff {
    let budget = opts.samples.unwrap_or_else(|| default_budget(mesh.tris.len(), reference.tris.len()));
    let plan_m = Plan::new(mesh, budget, opts.min_face_samples);
    let plan_r = Plan::new(reference, budget, opts.min_face_samples);
    let total = plan_m.totals.iter().sum::<u64>() + plan_r.totals.iter().sum::<u64>();
    let progress = Progress { callback, done: AtomicU64::new(0), total };
    let m2r = directed(mesh, reference, &plan_m, opts.seed, &progress);
    let r2m = directed(reference, mesh, &plan_r, opts.seed, &progress);
    let diag = reference.bbox_diagonal();
    // a reference that is a single point: report absolute distances
    let diag = if diag > 0.0 { diag } else { 1.0 };
    let mut both = m2r;
    both.merge(&r2m);
    Hausdorff {
        reference_bbox_diagonal: diag,
        samples_param: budget,
        mesh_to_reference: finish(&m2r, plan_m.totals, diag),
        reference_to_mesh: finish(&r2m, plan_r.totals, diag),
        max: both.max.max(0.0) / diag,
        mean: both.mean() / diag,
        rms: both.rms() / diag,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allocation_is_exact_and_respects_minimums() {
        let w = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(allocate(&w, 10, 0), vec![1, 2, 3, 4]);
        assert_eq!(allocate(&w, 10, 2), vec![2, 2, 3, 4]);
        assert_eq!(allocate(&w, 1000, 0).iter().sum::<u32>(), 1000);
        assert_eq!(allocate(&[0.0, 0.0], 10, 3), vec![3, 3]);
        assert_eq!(allocate(&[f64::NAN, 1.0], 10, 1), vec![1, 1]);
    }

    #[test]
    fn face_samples_are_inside_and_stratified() {
        let mut grid = [[0usize; 4]; 4];
        for i in 0..1600 {
            let (v, w) = face_sample(0, 17, i);
            assert!(v >= 0.0 && w >= 0.0 && v + w <= 1.0);
            // map the triangle (v, w) to the unit square cell grid of its lower half
            grid[(v * 4.0) as usize][(w * 4.0) as usize] += 1;
        }
        // cells fully inside the triangle (v + w <= 1 for the whole cell) get area 1/16 / (1/2)
        for (i, row) in grid.iter().enumerate() {
            for (j, &c) in row.iter().enumerate() {
                if i + j + 2 <= 4 {
                    assert!((c as f64 - 200.0).abs() < 10.0, "cell {i},{j}: {c}");
                }
            }
        }
        assert_ne!(face_sample(0, 17, 0), face_sample(0, 18, 0));
        assert_eq!(face_sample(3, 17, 5), face_sample(3, 17, 5));
    }
}

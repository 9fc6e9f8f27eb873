//! Quality metrics of polygon meshes: the paper's Table 1 (quads, valence, regularity,
//! homeometry, Hausdorff distance) and the topology and degeneracy checks around it.
//!
//! Everything works on a [`PolyMesh`] as read, so triangle, quad, mixed and non-manifold
//! meshes can all be measured; nothing is repaired first. The definitions follow the
//! independent evaluator (`../shared/eval/qmetrics.py`, "Conventions"); where they differ it
//! is said below.
//!
//! # Definitions
//!
//! **Elements.** Half-edge `h` runs from corner `h` of a face to the next corner (cyclic).
//! A half-edge whose ends are equal is a *self-loop* and not an edge. **Edges** are the
//! unique undirected vertex pairs of the other half-edges; the *face count of an edge* is
//! the number of half-edges on it (a face using an edge twice counts twice). A vertex is
//! *referenced* if a face corner uses it; *isolated* vertices are counted but take part
//! in no percentage.
//!
//! **Valence** of a vertex: its number of distinct edges. **Boundary edge**: face count
//! 1; **boundary vertex**: on a boundary edge; **interior vertex**: referenced and not on
//! the boundary.
//!
//! **Regularity.**
//! - `regular_interior_pct` = interior vertices of valence 4 / interior vertices (the
//!   paper's "% regular"; Table 1 is reported on this one);
//! - `regular_all_pct` = (interior of valence 4 + boundary of valence 3 + boundary of
//!   valence 2) / referenced vertices: a valence-2 boundary vertex is a corner of a grid
//!   (one face), which is regular there;
//! - `regular_all_strict_pct` = the same without the valence-2 boundary vertices.
//!
//! **Doublet**: an interior vertex of valence 2. **Singlet**: a referenced vertex of
//! valence 1 (a face folding back over an edge, e.g. quad `a, b, c, b`).
//!
//! **Areas.** A triangle's own; a quad's is the *average* of its two diagonal splits
//! (`(A(012) + A(023) + A(013) + A(123)) / 2`), which does not depend on a diagonal choice;
//! an n-gon (n > 4) is fanned around its vertex centroid; faces with fewer than 3 corners
//! have area 0 (and still count as faces).
//!
//! **Homeometry** (paper Sec. 5, Eq. 2): `mu = sqrt(Area / |F|)` with `|F|` all faces. The
//! set is every edge length / `mu` and both diagonals of every 4-corner face /
//! `(sqrt 2 · mu)`, pooled (`all`) and per set (`edges`, `diagonals`). Each [`Summary`]
//! gives min, max, mean, population variance (`var`, divisor n), standard deviation
//! (`std = sqrt(var)`) and the 1st/99th percentiles (numpy's linear interpolation).
//! Table 1's column "variance" behaves as a standard deviation (`../shared/paper/table1.md`):
//! compare `std` with it. `msd_from_ideal` is mean((x − 1)²). An ideal grid of squares
//! has min = max = 1 and var = 0. Non-finite lengths (from NaN positions) are left out and
//! counted in `non_finite`.
//!
//! **Quad angles**: |corner angle − 90°| in degrees over the four corners of every
//! 4-corner face (corners with a zero-length side skipped): mean, max, RMS.
//!
//! **Topology.** Components: connected components of referenced vertices over edges.
//! Euler characteristic `chi = V_referenced − E + F`. Boundary loops: connected
//! components of the boundary-edge graph (a vertex where the border touches itself
//! joins its loops, as in the evaluator). Genus `(2C − chi − B) / 2` (total over
//! components; `None` when non-manifold; `genus_formula_value` always). Non-manifold
//! edge: face count > 2. Non-manifold vertex: its corners form more than one fan, where
//! two corners of a vertex are in the same fan when their faces share an edge at that
//! vertex (union-find over corners). Inconsistently oriented edge: face count 2, both
//! half-edges in the same direction. Boundary pinch vertex: more than 2 boundary edges.
//!
//! **Degeneracies.** Faces with fewer than 3 corners; faces with a repeated vertex; faces
//! with area ≤ (1e-12 · bbox diagonal)²; duplicate faces (same arity and the same sorted
//! vertex list; each copy after the first counts); edges of length ≤ 1e-12 · bbox diagonal;
//! self-loop half-edges; (face, edge) pairs where a face uses an edge more than once;
//! vertices with a NaN/infinite coordinate (of all vertices). The bbox diagonal is that
//! of the referenced vertices with finite coordinates (the evaluator uses all referenced
//! vertices, so it is NaN when one is NaN).
//!
//! **Hausdorff distance** ([`hausdorff()`]) between a mesh and a reference: both are
//! triangulated (triangles as they are, quads split on the **shorter diagonal**, ties on
//! `0-2`, n-gons fanned from the first corner, faces with fewer than 3 corners dropped),
//! each is sampled densely and deterministically (every used vertex; every unique edge of
//! the triangulation at least at its midpoint, ~`N` edge samples by length; ≥ 10 samples
//! per triangle, ~`N` face samples by area, in a stratified low-discrepancy pattern; `N`
//! defaults to `10 · max(#triangles)` clamped to `[1e5, 2e6]` like the evaluator's
//! `samplenum`; details in [`HausdorffOptions`]), and every sample's exact distance to the
//! other surface is found with a [`crate::surface::TriangleBvh`]. Per direction: max, mean
//! and RMS over all samples, weighted so that vertices, edges and faces count `V`, `N` and
//! `N` like the samples of MeshLab's filter (which is what the evaluator reports), and the
//! area-weighted mean over face samples only (MeshLab's mean gives edges extra weight);
//! symmetric: the max of both maxima, mean and RMS over the samples of both directions. All are fractions of
//! the **reference's** bounding-box diagonal (of the vertices its triangles use). Table 1's
//! "Dist 10⁻³" behaves as the symmetric mean. The evaluator uses MeshLab, which samples
//! faces by Monte Carlo and computes in `f32`; expect agreement to a few percent on means
//! and maxima that are not dominated by a single spot, and "zero" as ~1e-7 there.
//!
//! **Flipped faces** ([`Flipped`]): a face's Newell normal against the normal of the
//! reference triangle nearest to the face's vertex centroid; negative dot product = flipped.
//! This is relative to the reference's orientation. The first few flipped faces are named
//! ([`Flipped::examples`], in face order whatever the number of threads), so that they can
//! be found.
//!
//! # Determinism and speed
//! Results are bit-identical for any number of rayon threads: work is split into fixed
//! chunks that depend only on the mesh, and partial sums are combined in chunk order.
//! Connectivity metrics are O(c log c) in the corner count; the Hausdorff distance costs one
//! BVH query per sample (a few million for a 180K-triangle mesh).
//!
//! ```
//! use glam::DVec3;
//! use quadlod::{metrics, PolyMesh};
//!
//! // two unit squares side by side
//! let p = (0..6).map(|i| DVec3::new((i % 3) as f64, (i / 3) as f64, 0.0)).collect();
//! let m = PolyMesh::from_faces(p, &[[0u32, 1, 4, 3], [1, 2, 5, 4]]);
//! let s = metrics::mesh_stats(&m).unwrap();
//! assert_eq!((s.counts.quads, s.counts.edges, s.topology.boundary_loops), (2, 7, 1));
//! let h = s.homeometry.all.unwrap();
//! assert!((h.min - 1.0).abs() < 1e-12 && (h.max - 1.0).abs() < 1e-12);
//! assert_eq!(s.valence.regular_all_pct, Some(100.0)); // 4 corners (valence 2) + 2 of valence 3
//!
//! let d = metrics::hausdorff(&m, &m, &metrics::HausdorffOptions::default(), None).unwrap();
//! assert!(d.max < 1e-12);
//! ```

mod connectivity;
pub mod fidelity;
mod geometry;
mod hausdorff;
mod reference;
mod summary;

pub use hausdorff::{DirectedDistance, Hausdorff, HausdorffOptions};
pub use reference::{Flipped, ReferenceComparison, ReferenceSummary, FLIPPED_EXAMPLES};
pub use summary::Summary;

use crate::surface::SurfaceError;
use crate::PolyMesh;
use serde::Serialize;
use std::collections::BTreeMap;

/// Which of the two meshes an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// The mesh being measured.
    Mesh,
    /// The reference it is compared with.
    Reference,
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Role::Mesh => "mesh",
            Role::Reference => "reference",
        })
    }
}

/// Why a mesh could not be measured.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MetricsError {
    /// The face offsets (`starts`) are not a valid CSR index of `corners`.
    #[error("{role}: face offsets are inconsistent at face {face}")]
    BadFaceOffsets {
        /// Which mesh.
        role: Role,
        /// First face found wrong.
        face: usize,
    },
    /// A face refers to a vertex that does not exist.
    #[error("{role}: face {face} refers to vertex {index}, but there are only {vertex_count} vertices")]
    IndexOutOfRange {
        /// Which mesh.
        role: Role,
        /// The face.
        face: usize,
        /// The index found.
        index: u32,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// More elements than 32-bit indices can address.
    #[error("{role}: {what} count {count} exceeds {max}")]
    TooLarge {
        /// Which mesh.
        role: Role,
        /// What overflowed.
        what: &'static str,
        /// The count.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// A surface for distance queries could not be built (no triangles, or a used vertex
    /// with a non-finite coordinate).
    #[error("{role}: cannot measure distances: {cause}")]
    Surface {
        /// Which mesh.
        role: Role,
        /// The cause.
        cause: SurfaceError,
    },
}

/// Element counts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Counts {
    /// All faces, whatever their arity.
    pub faces: usize,
    /// Faces with 4 corners.
    pub quads: usize,
    /// Faces with 3 corners.
    pub triangles: usize,
    /// Faces with more than 4 corners.
    pub polygons_gt4: usize,
    /// Faces with fewer than 3 corners.
    pub faces_lt3: usize,
    /// Faces per arity.
    pub arity_histogram: BTreeMap<usize, usize>,
    /// At least one face and all are quads.
    pub pure_quad: bool,
    /// Quads / faces in percent.
    pub quad_pct: Option<f64>,
    /// All vertices (positions).
    pub vertices: usize,
    /// Vertices used by a face.
    pub vertices_referenced: usize,
    /// Vertices used by no face.
    pub isolated_vertices: usize,
    /// Unique undirected edges.
    pub edges: usize,
}

/// Valences and regularity (referenced vertices only).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Valence {
    /// Largest valence.
    pub max: Option<usize>,
    /// Smallest valence.
    pub min: Option<usize>,
    /// Vertices per valence.
    pub histogram: BTreeMap<usize, usize>,
    /// Interior vertices per valence.
    pub interior_histogram: BTreeMap<usize, usize>,
    /// Boundary vertices per valence.
    pub boundary_histogram: BTreeMap<usize, usize>,
    /// Interior vertices.
    pub interior_vertices: usize,
    /// Boundary vertices.
    pub boundary_vertices: usize,
    /// Interior vertices of valence 4, percent of interior vertices (Table 1).
    pub regular_interior_pct: Option<f64>,
    /// Interior valence 4 or boundary valence 3 or 2, percent of referenced vertices.
    pub regular_all_pct: Option<f64>,
    /// Interior valence 4 or boundary valence 3, percent of referenced vertices.
    pub regular_all_strict_pct: Option<f64>,
    /// Interior vertices of valence other than 4.
    pub irregular_interior: usize,
    /// Interior vertices of valence 2.
    pub doublets: usize,
    /// Vertices of valence 1.
    pub singlets: usize,
    /// Boundary vertices of valence 2.
    pub boundary_corners_valence2: usize,
    /// For triangle-dominant meshes (more triangles than quads): interior vertices of
    /// valence 6, percent of interior vertices.
    pub interior_valence6_pct: Option<f64>,
}

/// Edge-length uniformity (paper Sec. 5).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Homeometry {
    /// Total area.
    pub area: f64,
    /// `sqrt(area / faces)`; `None` without faces or area.
    pub mu: Option<f64>,
    /// Edges / mu and diagonals / (sqrt 2 mu), pooled.
    pub all: Option<Summary>,
    /// Edges / mu.
    pub edges: Option<Summary>,
    /// Quad diagonals / (sqrt 2 mu).
    pub diagonals: Option<Summary>,
    /// Mean of (x − 1)² over the pooled set.
    pub msd_from_ideal: Option<f64>,
    /// Lengths left out because they were not finite.
    pub non_finite: usize,
}

/// Deviation of quad corner angles from 90 degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QuadAngles {
    /// Corners measured.
    pub corners: usize,
    /// Mean |angle − 90°|.
    pub mean_abs_dev_deg: f64,
    /// Max |angle − 90°|.
    pub max_abs_dev_deg: f64,
    /// RMS of (angle − 90°).
    pub rms_dev_deg: f64,
}

/// Topological facts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Topology {
    /// Connected components over edges.
    pub components: usize,
    /// `V_referenced − E + F`.
    pub euler_characteristic: i64,
    /// `(2C − chi − B) / 2`; `None` when non-manifold.
    pub genus: Option<f64>,
    /// The genus formula's value even when non-manifold.
    pub genus_formula_value: f64,
    /// Edges with one face.
    pub boundary_edges: usize,
    /// Components of the boundary-edge graph.
    pub boundary_loops: usize,
    /// No boundary edges.
    pub closed: bool,
    /// Edges with more than two faces.
    pub nonmanifold_edges: usize,
    /// Vertices whose corners form more than one fan.
    pub nonmanifold_vertices: usize,
    /// Vertices with more than two boundary edges.
    pub boundary_pinch_vertices: usize,
    /// Two-face edges traversed in the same direction by both.
    pub inconsistently_oriented_edges: usize,
    /// No non-manifold edges or vertices.
    pub manifold: bool,
    /// Bounding-box diagonal of the referenced finite vertices.
    pub bbox_diagonal: Option<f64>,
}

/// Degenerate elements.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Degenerate {
    /// Faces with fewer than 3 corners.
    pub faces_lt3_vertices: usize,
    /// Faces that use a vertex twice.
    pub repeated_vertex_faces: usize,
    /// Faces with area ≤ (1e-12 · bbox diagonal)².
    pub zero_area_faces: usize,
    /// Extra copies of faces with the same arity and vertex set.
    pub duplicate_faces: usize,
    /// Edges of length ≤ 1e-12 · bbox diagonal.
    pub zero_length_edges: usize,
    /// Half-edges from a vertex to itself.
    pub self_loop_halfedges: usize,
    /// (face, edge) pairs where the face uses the edge more than once.
    pub edges_used_twice_by_one_face: usize,
    /// Vertices with a NaN or infinite coordinate.
    pub non_finite_vertices: usize,
}

/// All metrics of a mesh (see the [module docs](self) for definitions). Serialises to JSON
/// with the evaluator's section names.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// Element counts.
    pub counts: Counts,
    /// Valence and regularity.
    pub valence: Valence,
    /// Homeometry.
    pub homeometry: Homeometry,
    /// Quad corner angles (`None` without quads).
    pub quad_angles: Option<QuadAngles>,
    /// Topology.
    pub topology: Topology,
    /// Degenerate elements.
    pub degenerate: Degenerate,
    /// Comparison with a reference, if one was given.
    pub reference_comparison: Option<ReferenceComparison>,
}

/// The columns of the paper's Table 1 for one mesh (see [`Stats::table1`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Table1 {
    /// Number of quads.
    pub quads: usize,
    /// Largest vertex valence.
    pub max_valence: Option<usize>,
    /// Interior vertices of valence 4, percent of interior vertices.
    pub regular_pct: Option<f64>,
    /// Homeometry minimum.
    pub homeometry_min: Option<f64>,
    /// Homeometry maximum.
    pub homeometry_max: Option<f64>,
    /// Homeometry standard deviation: compare with Table 1's "variance" column.
    pub homeometry_std: Option<f64>,
    /// Homeometry population variance.
    pub homeometry_var: Option<f64>,
    /// Symmetric mean distance to the reference in 1e-3 of its bbox diagonal: compare with
    /// Table 1's "Dist 10⁻³" column.
    pub dist_mean_permille: Option<f64>,
    /// Symmetric (Hausdorff) max distance in 1e-3 of the reference's bbox diagonal.
    pub dist_max_permille: Option<f64>,
}

impl Stats {
    /// The Table 1 columns, in the paper's order.
    #[must_use]
    pub fn table1(&self) -> Table1 {
        let h = self.homeometry.all.as_ref();
        let d = self.reference_comparison.as_ref().map(|r| &r.hausdorff);
        Table1 {
            quads: self.counts.quads,
            max_valence: self.valence.max,
            regular_pct: self.valence.regular_interior_pct,
            homeometry_min: h.map(|h| h.min),
            homeometry_max: h.map(|h| h.max),
            homeometry_std: h.map(|h| h.std),
            homeometry_var: h.map(|h| h.var),
            dist_mean_permille: d.map(|d| 1e3 * d.mean),
            dist_max_permille: d.map(|d| 1e3 * d.max),
        }
    }
}

/// Options of [`stats`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StatsOptions {
    /// Sampling for the Hausdorff distance.
    pub hausdorff: HausdorffOptions,
    /// Run the flipped-face test against the reference (default true).
    pub flipped: bool,
}

impl Default for StatsOptions {
    fn default() -> Self {
        StatsOptions { hausdorff: HausdorffOptions::default(), flipped: true }
    }
}

/// All metrics of `mesh` that need no reference. O(c log c) for c corners.
///
/// # Errors
/// [`MetricsError::BadFaceOffsets`], [`MetricsError::IndexOutOfRange`] or
/// [`MetricsError::TooLarge`] for a structurally broken `PolyMesh`. Empty, degenerate,
/// non-manifold and NaN-containing meshes are measured, not rejected.
pub fn mesh_stats(mesh: &PolyMesh) -> Result<Stats, MetricsError> {
    connectivity::check_structure(mesh, Role::Mesh)?;
    let a = connectivity::analyze(mesh);
    let areas = geometry::face_areas(mesh);
    let diag = geometry::bbox_diagonal(mesh, &a.referenced);
    let eps = diag.unwrap_or(0.0) * 1e-12;
    let p = &mesh.positions;
    let degenerate = Degenerate {
        faces_lt3_vertices: a.counts.faces_lt3,
        repeated_vertex_faces: a.repeated_vertex_faces,
        zero_area_faces: areas.iter().filter(|&&x| x <= eps * eps).count(),
        duplicate_faces: a.duplicate_faces,
        zero_length_edges: a.edges.iter().filter(|&&[u, v]| p[u as usize].distance(p[v as usize]) <= eps).count(),
        self_loop_halfedges: a.self_loop_halfedges,
        edges_used_twice_by_one_face: a.edges_used_twice_by_one_face,
        non_finite_vertices: p.iter().filter(|q| !q.is_finite()).count(),
    };
    let homeometry = geometry::homeometry(mesh, &a.edges, &areas);
    let mut topology = a.topology;
    topology.bbox_diagonal = diag;
    Ok(Stats {
        counts: a.counts,
        valence: a.valence,
        homeometry,
        quad_angles: geometry::quad_angles(mesh),
        topology,
        degenerate,
        reference_comparison: None,
    })
}

/// All metrics of `mesh`, and with `Some(reference)` also its comparison with the reference
/// (Hausdorff distance, flipped faces, topology match).
///
/// `progress`, if given, is called from worker threads with `(samples done, samples
/// total)` while the Hausdorff distance runs.
///
/// # Errors
/// As [`mesh_stats`] for either mesh, and [`MetricsError::Surface`] if a mesh has no
/// triangles to measure distances on or a used vertex is not finite.
pub fn stats(
    mesh: &PolyMesh,
    reference: Option<&PolyMesh>,
    opts: &StatsOptions,
    progress: Option<&(dyn Fn(u64, u64) + Sync)>,
) -> Result<Stats, MetricsError> {
    let mut s = mesh_stats(mesh)?;
    if let Some(r) = reference {
        s.reference_comparison = Some(compare(mesh, &s, r, opts, progress)?);
    }
    Ok(s)
}

/// The comparison part of [`stats`], for a mesh already measured by [`mesh_stats`]
/// (`mesh_stats` is the result of `mesh_stats(mesh)`; it supplies the mesh's topology and
/// area).
///
/// # Errors
/// As [`stats`].
pub fn compare(
    mesh: &PolyMesh,
    mesh_stats: &Stats,
    reference: &PolyMesh,
    opts: &StatsOptions,
    progress: Option<&(dyn Fn(u64, u64) + Sync)>,
) -> Result<ReferenceComparison, MetricsError> {
    connectivity::check_structure(mesh, Role::Mesh)?;
    reference::compare(mesh, mesh_stats, reference, &opts.hausdorff, opts.flipped, progress)
}

/// Two-sided sampled Hausdorff distance between `mesh` and `reference`, as fractions of
/// the reference's bounding-box diagonal (see the [module docs](self) and
/// [`HausdorffOptions`]). Costs one closest-point query per sample; parallel and
/// deterministic. If the reference's diagonal is 0 (a single point), distances are
/// absolute and `reference_bbox_diagonal` is reported as 1.
///
/// # Errors
/// As [`stats`].
pub fn hausdorff(
    mesh: &PolyMesh,
    reference: &PolyMesh,
    opts: &HausdorffOptions,
    progress: Option<&(dyn Fn(u64, u64) + Sync)>,
) -> Result<Hausdorff, MetricsError> {
    connectivity::check_structure(mesh, Role::Mesh)?;
    connectivity::check_structure(reference, Role::Reference)?;
    let (m, r) = hausdorff::Surface::pair(mesh, reference)?;
    Ok(hausdorff::two_sided(&m, &r, opts, progress))
}

#[cfg(test)]
mod tests;

//! Comparison of a mesh with its reference: Hausdorff distance, flipped faces, topology.

use super::geometry::{face_areas, newell_normal};
use super::hausdorff::{two_sided, Surface};
use super::{connectivity, Hausdorff, HausdorffOptions, MetricsError, Role, Stats};
use crate::PolyMesh;
use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;

/// Faces whose normal disagrees with the reference (see the [module docs](super)).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Flipped {
    /// Faces with a non-zero Newell normal (the others are not tested).
    pub faces_tested: usize,
    /// Tested faces whose unit normal has a negative dot product with the normal of the
    /// reference triangle nearest to the face's vertex centroid.
    pub flipped_faces: usize,
    /// `flipped_faces / faces_tested`.
    pub flipped_share: Option<f64>,
    /// Area of the flipped faces over the area of the tested faces.
    pub flipped_area_share: Option<f64>,
    /// Mean of the dot products (1 when every face agrees with the reference).
    pub mean_normal_dot: Option<f64>,
    /// The first [`FLIPPED_EXAMPLES`] flipped faces, by index: where to look.
    pub examples: Vec<usize>,
}

/// How many flipped faces [`Flipped::examples`] names.
pub const FLIPPED_EXAMPLES: usize = 8;

/// A few facts about the reference mesh.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReferenceSummary {
    /// Face count.
    pub faces: usize,
    /// Vertices used by faces.
    pub vertices_referenced: usize,
    /// Faces per arity.
    pub arity_histogram: BTreeMap<usize, usize>,
    /// Components over edges.
    pub components: usize,
    /// Genus (`None` when non-manifold).
    pub genus: Option<f64>,
    /// Euler characteristic.
    pub euler_characteristic: i64,
    /// Border loops.
    pub boundary_loops: usize,
    /// Total area.
    pub area: f64,
    /// Bounding-box diagonal of the vertices used by its triangles (the Hausdorff
    /// normaliser).
    pub bbox_diagonal: f64,
}

/// Everything measured against a reference.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReferenceComparison {
    /// The reference.
    pub reference: ReferenceSummary,
    /// Two-sided Hausdorff distance.
    pub hausdorff: Hausdorff,
    /// Flipped faces (`None` when not requested).
    pub flipped: Option<Flipped>,
    /// Area of the mesh over the area of the reference.
    pub area_ratio: Option<f64>,
    /// Genus, border loops and components all equal the reference's.
    pub topology_matches_reference: bool,
}

/// Flipped-face test of `mesh` against the reference surface.
fn flipped(mesh: &PolyMesh, areas: &[f64], reference: &Surface) -> Flipped {
    const CHUNK: usize = 4096;
    let p = &mesh.positions;
    let faces: Vec<usize> = (0..mesh.face_count()).collect();
    // per chunk: (tested, flipped, tested area, flipped area, sum of dots, first flipped faces)
    let parts: Vec<(usize, usize, f64, f64, f64, Vec<usize>)> = faces
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut acc = (0, 0, 0.0, 0.0, 0.0, Vec::new());
            let mut hint = u32::MAX;
            for &f in chunk {
                let face = mesh.face(f);
                let n = newell_normal(p, face);
                let len = n.length();
                if !(len > 0.0 && len.is_finite()) {
                    continue;
                }
                let c = face.iter().map(|&v| p[v as usize]).sum::<DVec3>() / face.len() as f64;
                let hit = reference.bvh.closest_hinted(c, hint);
                hint = hit.triangle;
                let [a, b, cc] = reference.bvh.triangle(hit.triangle);
                let rn = (b - a).cross(cc - a).normalize_or_zero();
                let dot = (n / len).dot(rn);
                acc.0 += 1;
                acc.2 += areas[f];
                acc.4 += dot;
                if dot < 0.0 {
                    acc.1 += 1;
                    acc.3 += areas[f];
                    if acc.5.len() < FLIPPED_EXAMPLES {
                        acc.5.push(f);
                    }
                }
            }
            acc
        })
        .collect();
    let (mut tested, mut flipped, mut area, mut farea, mut dots) = (0, 0, 0.0, 0.0, 0.0);
    let mut examples = Vec::new();
    // (chunks in face order, so the examples are the first flipped faces whatever the threads)
    for (t, fl, a, fa, d, ex) in parts {
        tested += t;
        flipped += fl;
        area += a;
        farea += fa;
        dots += d;
        examples.extend(ex.into_iter().take(FLIPPED_EXAMPLES - examples.len()));
    }
    Flipped {
        faces_tested: tested,
        flipped_faces: flipped,
        flipped_share: (tested > 0).then(|| flipped as f64 / tested as f64),
        flipped_area_share: (area > 0.0).then(|| farea / area),
        mean_normal_dot: (tested > 0).then(|| dots / tested as f64),
        examples,
    }
}

/// Compares `mesh` (already measured in `stats`) with `reference`.
pub(super) fn compare(
    mesh: &PolyMesh,
    stats: &Stats,
    reference: &PolyMesh,
    opts: &HausdorffOptions,
    with_flipped: bool,
    progress: Option<&(dyn Fn(u64, u64) + Sync)>,
) -> Result<ReferenceComparison, MetricsError> {
    connectivity::check_structure(reference, Role::Reference)?;
    let ((ra, rarea), surfaces) = rayon::join(
        || (connectivity::analyze(reference), face_areas(reference).iter().sum::<f64>()),
        || Surface::pair(mesh, reference),
    );
    let (surf_m, surf_r) = surfaces?;
    let hausdorff = two_sided(&surf_m, &surf_r, opts, progress);
    let flipped = with_flipped.then(|| flipped(mesh, &face_areas(mesh), &surf_r));
    let summary = ReferenceSummary {
        faces: ra.counts.faces,
        vertices_referenced: ra.counts.vertices_referenced,
        arity_histogram: ra.counts.arity_histogram.clone(),
        components: ra.topology.components,
        genus: ra.topology.genus,
        euler_characteristic: ra.topology.euler_characteristic,
        boundary_loops: ra.topology.boundary_loops,
        area: rarea,
        bbox_diagonal: hausdorff.reference_bbox_diagonal,
    };
    let t = &stats.topology;
    Ok(ReferenceComparison {
        topology_matches_reference: t.genus == summary.genus
            && t.boundary_loops == summary.boundary_loops
            && t.components == summary.components,
        area_ratio: (rarea > 0.0).then(|| stats.homeometry.area / rarea),
        reference: summary,
        hausdorff,
        flipped,
    })
}

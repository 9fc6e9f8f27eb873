//! Quad mesh simplification ("Practical quad mesh simplification", Tarini et al. 2010,
//! Secs. 3 and 5).
//!
//! The driver follows Sec. 3.1:
//!
//! 1. global tangent-space smoothing of `M0` until it settles;
//! 2. until the target is met: (a.i) every profitable rotation, most profitable first;
//!    (a.ii) the collapse of the shortest element that is legal, with cleaning (doublet
//!    removal) right after; (b) local smoothing around what changed;
//! 3. final global smoothing.
//!
//! Vertices stay on the reference surface (the original triangle mesh, or `M0`
//! triangulated): smoothing moves them in 3D and projects them back by a warm-started local
//! walk. Border vertices slide along the border; border corners (sharp turns) stay put.
//! Feature lines (Sec. 4.2, [`crate::features`]) are enforced the same way, and attract the
//! free vertices near them; a vertex on a line never slides onto its neighbour nor folds a
//! quad over the line.
//! Every change is reported to an [`OpSink`](crate::oplog::OpSink), from which the
//! whole history can be replayed in both directions.
//!
//! ```
//! use quadlod::simplify::{simplify, Options, Target};
//! # let grid = quadlod::simplify::doc_grid(12);
//! let coarse = simplify(&grid, None, Target::Quads(40), &Options::default()).unwrap();
//! assert!(coarse.quad_count() <= 40);
//! coarse.assert_invariants();
//! ```

mod driver;
mod features;
pub(crate) mod ops;
mod queue;
pub(crate) mod reference;
mod setup;
mod smooth;
pub(crate) mod work;

pub use driver::Simplifier;
pub use setup::{DensitySpec, Guides};

use crate::mesh::{MeshError, QuadMesh};
use crate::oplog::NullSink;

/// When to stop simplifying.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// Stop at this many quads, or a few fewer: the doublet removals that follow the last
    /// collapse can take several quads at once where a thin part folds up (the knight at
    /// 1/7: 64 for 71).
    Quads(usize),
    /// Stop at this fraction of the input quad count (0 < ratio <= 1).
    Ratio(f64),
    /// Go as far as any legal collapse remains.
    Coarsest,
}

/// Simplifier settings. `Options::default()` is a safe choice for any mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Keep doublets (interior valence-2 vertices) instead of removing them as they appear
    /// (Sec. 3.3: they can be a good configuration at extreme positive curvature). Default
    /// `false`.
    pub keep_doublets: bool,
    /// Perform profitable rotations (Sec. 3.2.1). Default `true`.
    pub rotations: bool,
    /// What making a vertex one step more regular (valence 4 inside, 3 on a border) is worth
    /// in an edge rotation's profit, in current edge lengths `mu`: a rotation that brings
    /// vertices to regular valence may lengthen its elements by up to that much per step
    /// (see `edge_rotation_profit` in the source). 0 gives the paper's rule (lengths only).
    /// Default 0.3: on the shared meshes without feature lines, at 1/3 and 1/7 of their
    /// quads, it raises the share of regular vertices by 2.5 to 13 points (bunny at 3K: 80%
    /// against 67%) and lowers the homeometry deviation, at the same distance to the
    /// original surface, for 15-25% more simplification time (bunny to 3K: CPU +14%,
    /// instructions +26%). Not used while feature lines (creases, given lines) are enforced:
    /// there, rotations made for valence let quads fold over sharp creases (fandisk). 0 to 10.
    pub valence_weight: f64,
    /// Most rotations performed before each collapse (bounds rare cycles). Default 16.
    pub max_rotations_per_collapse: usize,
    /// Collapses between two local smoothing passes (the "fixed number of times" of step
    /// 2a). Default 1.
    pub collapses_per_smoothing: usize,
    /// Iterations of local smoothing after each step (Sec. 5 uses 20). Default 20.
    pub local_iterations: usize,
    /// A vertex that moves more than this fraction of `mu` during local smoothing schedules
    /// its neighbours. Default 0.03 (with the default [`Self::relaxation`] of 1.6; with a
    /// relaxation of 1, 0.015 gives the same quality).
    pub spread_threshold_rel_mu: f64,
    /// Iteration cap of the global smoothing passes. Default 15.
    pub global_iterations: usize,
    /// Global smoothing stops once no vertex moves more than this fraction of `mu`.
    /// Default 0.002.
    pub global_tolerance_rel_mu: f64,
    /// Relaxation factor of the mass-spring smoothing, in (0, 2): each update moves a vertex
    /// this many times the step to the rest point of its springs. Default 1.6: successive
    /// over-relaxation of the Gauss-Seidel passes, which converge in fewer updates than
    /// with the full step (1). Measured over 40 runs (8 shared meshes at 1/2 to 1/10 of
    /// their quads, with `examples/simplify_profile --stats`), 1.6 with the default
    /// spread threshold of 0.03 gives the quality of 1 with 0.015 (65.0 % against 65.0 %
    /// regular, homeometry std 0.138 both) with 39 % fewer vertex updates; 1.6 with 0.015
    /// is 3 points more regular for 14 % more updates. Vertices on a border or feature
    /// line, steps long against the distance to the nearest neighbour, and steps that pull
    /// mostly off the tangent plane take the full step, and a refused over-relaxed step is
    /// retried as the full step; free vertices are then also checked for folds and
    /// squeezed edges.
    pub relaxation: f64,
    /// Smooth globally once the target is met (step 3). Default `true`.
    pub final_smoothing: bool,
    /// Points where a border or feature line turns by more than this many degrees are
    /// corners: they stay fixed. Default 50.
    pub corner_angle_deg: f64,
    /// Sharp creases: edges of the reference whose two triangles' normals differ by more
    /// than this many degrees become feature lines (paper Sec. 4.2). `None`: no creases.
    /// Default `Some(60.0)`: real creases of CAD parts are far sharper, scan noise mostly not.
    pub crease_angle_deg: Option<f64>,
    /// Crease networks (connected chains) shorter in total than this many mean edge lengths
    /// of the reference are dropped as noise. Default 20.
    pub min_crease_length_rel: f64,
    /// Feature lines attract free vertices within this many (local) edge lengths; the pull
    /// is 1 on the line and falls linearly to 0 there (the paper's `k`). Default 0.75.
    pub feature_radius: f64,
    /// A feature line shorter than this many current edge lengths `mu` is retired: no
    /// longer enforced, and its corners released, as the mesh coarsens past what it can
    /// follow. 0 keeps every line. Default 2.
    pub feature_min_length_rel_mu: f64,
    /// Feature corners nearer each other than this many current edge lengths `mu` are
    /// released but one (the one where the most lines meet) as the mesh coarsens: two
    /// pinned vertices that near each other force an edge or diagonal that short (scans
    /// have such clusters where creases meet or turn in noise). Corners on a border stay.
    /// 0 keeps every corner. Default 0.75.
    pub corner_cluster_rel_mu: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            keep_doublets: false,
            rotations: true,
            valence_weight: 0.3,
            max_rotations_per_collapse: 16,
            collapses_per_smoothing: 1,
            local_iterations: 20,
            spread_threshold_rel_mu: 0.03,
            global_iterations: 15,
            global_tolerance_rel_mu: 0.002,
            relaxation: 1.6,
            final_smoothing: true,
            corner_angle_deg: 50.0,
            crease_angle_deg: Some(60.0),
            min_crease_length_rel: 20.0,
            feature_radius: 0.75,
            feature_min_length_rel_mu: 2.0,
            corner_cluster_rel_mu: 0.75,
        }
    }
}

/// Which part of the run a [`Progress`] report is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Step 1.
    InitialSmoothing,
    /// Step 2.
    Simplifying,
    /// Step 3.
    FinalSmoothing,
}

/// A progress report: `done` of `total` units of `phase`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// The phase.
    pub phase: Phase,
    /// Units done.
    pub done: u64,
    /// Units in all.
    pub total: u64,
}

/// What a run did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Report {
    /// Quads at the start.
    pub quads_in: usize,
    /// Quads at the end.
    pub quads_out: usize,
    /// Diagonal collapses (not counting those ending edge collapses).
    pub diagonal_collapses: usize,
    /// Edge collapses.
    pub edge_collapses: usize,
    /// Edge rotations.
    pub edge_rotations: usize,
    /// Vertex rotations (not counting those starting edge collapses).
    pub vertex_rotations: usize,
    /// Doublets removed.
    pub doublets_removed: usize,
    /// Vertices removed from feature lines, each with its two line neighbours merged (the
    /// rotations and the doublet removal inside are not counted apart; the final diagonal
    /// collapse is, in `diagonal_collapses`).
    pub line_vertices_removed: usize,
    /// Singlets removed.
    pub singlets_removed: usize,
    /// Collapse candidates refused by the consistency checks.
    pub refused: usize,
    /// Vertex moves reported (one per vertex per smoothing pass).
    pub moves: usize,
    /// True if the run stopped because no legal collapse remained.
    pub exhausted: bool,
    /// Single-vertex smoothing updates performed (a measure of smoothing work).
    pub smoothing_updates: u64,
    /// Entries popped from the candidate queues (a measure of queue work).
    pub queue_pops: u64,
}

/// Why simplification could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimplifyError {
    /// The reference surface could not be indexed.
    #[error("reference surface: {0}")]
    Reference(#[from] crate::surface::SurfaceError),
    /// The reference mesh is not a valid triangle mesh.
    #[error("reference mesh: {0}")]
    Mesh(#[from] MeshError),
    /// The density map is unusable.
    #[error("density map: {0}")]
    Density(#[from] crate::features::DensityError),
    /// An option is out of range.
    #[error("option {name} = {value} is out of range ({range})")]
    BadOption {
        /// Option name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        range: &'static str,
    },
}

/// Simplifies `m0` to `target` with default logging (none) and returns the result.
///
/// `reference` is the surface vertices stay on; `None` uses `m0` itself (triangulated on the
/// shorter diagonals). When `m0` came from a triangle mesh, pass that mesh: it is the exact
/// original surface.
///
/// # Errors
/// See [`SimplifyError`].
pub fn simplify(
    m0: &QuadMesh,
    reference: Option<&crate::TriMesh>,
    target: Target,
    opts: &Options,
) -> Result<QuadMesh, SimplifyError> {
    let mut s = Simplifier::new(m0, reference, opts.clone())?;
    s.run(target, &mut NullSink, None);
    Ok(s.mesh())
}

/// A flat `n` x `n` grid of unit quads (for documentation examples).
#[doc(hidden)]
pub fn doc_grid(n: u32) -> QuadMesh {
    let mut p = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            p.push(glam::DVec3::new(i as f64, j as f64, 0.0));
        }
    }
    let mut f = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            f.push([a, a + 1, a + n + 2, a + n + 1]);
        }
    }
    QuadMesh::from_faces(p, &f).expect("grid is valid")
}

//! Triangle mesh to pure quad mesh with no complexity increase (paper Sec. 6.1):
//! `n` triangles become exactly `n / 2` quads on the same vertices.
//!
//! ```
//! use glam::DVec3;
//! use quadlod::quadrangulate::{quadrangulate, Options};
//! use quadlod::TriMesh;
//!
//! // an octahedron: 8 triangles
//! let p = vec![DVec3::X, DVec3::Y, -DVec3::X, -DVec3::Y, DVec3::Z, -DVec3::Z];
//! let f = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4], [1, 0, 5], [2, 1, 5], [3, 2, 5], [0, 3, 5]];
//! let tri = TriMesh::from_faces(p, &f)?;
//! let q = quadrangulate(&tri, &Options::default(), None)?;
//! assert_eq!(q.mesh.quad_count(), 4);
//! assert_eq!(q.mesh.euler_characteristic(), tri.euler_characteristic());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # The pipeline
//!
//! 0. **Border splits** ([`border`](self)): a connected component with an odd number of
//!    triangles has a border (a closed one has `3F = 2E`); its longest border edge is cut
//!    at its midpoint, which adds one triangle. The midpoint is the only kind of new vertex.
//! 1. **Pairing** (`pairing.rs`): a greedy matching of the dual graph by the squareness of
//!    the candidate quads (the score is defined in `score.rs`), then Edmonds augmenting
//!    paths from each unpaired triangle, each search limited to
//!    [`Options::augment_budget`] visited triangles. Paired triangles become quads by
//!    dissolving their shared edge; no edge is created.
//! 2. **Crawling** (`crawl.rs`): every triangle still unpaired walks toward the nearest
//!    other one by re-splitting the pentagon it forms with a quad next to it, then the two
//!    merge. This is the paper's step 2; the doc of `crawl.rs` lists the degenerate cases
//!    and proves termination.
//!
//! # Guarantees
//!
//! For every valid [`TriMesh`] (except one made only of closed two-triangle "pillows",
//! which no quad can replace) the result has exactly `n / 2` quads after the border
//! splits, passes [`QuadMesh::from_faces`], has the input's orientation, Euler
//! characteristic and border loops (each border split adds one border edge to one loop), and
//! keeps every input vertex with its index; the border midpoints come after them.
//!
//! Termination is unconditional. Success is proven for closed meshes of any genus and for
//! open meshes of genus 0: on a closed mesh the dual graph has a perfect matching
//! (Petersen), so if the crawl ever gets stuck there the conversion is redone with
//! unlimited augmenting paths, which find it; on genus 0 the crawl never gets stuck (see
//! `crawl.rs`). For an open component with handles the same redo is tried, and
//! [`QuadrangulateError::Stuck`] is returned if its crawl still cannot finish; no test
//! mesh has needed the redo.
//!
//! # Cost
//!
//! O(n) time and memory for the pairing (a counting sort and budget-limited searches);
//! the crawl costs the area it searches, small because step 1 leaves few triangles.
//! Deterministic: the same input gives the same output, bit for bit.

mod border;
mod crawl;
mod mixed;
mod pairing;
mod score;

pub use border::BorderSplit;

use crate::mesh::{MeshError, QuadMesh, TriMesh};
use border::Tris;
use mixed::Mixed;

/// Settings of [`quadrangulate`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Options {
    /// How many triangles one augmenting-path search of step 1 may visit before it gives
    /// up and leaves its triangle to the crawl. `0` disables augmenting paths, which is the
    /// paper's method (greedy pairing, then crawling). The default, 256, pairs nearly every
    /// triangle in step 1 at a few percent of the run time.
    pub augment_budget: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options { augment_budget: 256 }
    }
}

/// What [`quadrangulate`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Report {
    /// Triangles of the input.
    pub triangles_in: usize,
    /// Quads of the output (`(triangles_in + border_splits) / 2`).
    pub quads_out: usize,
    /// Connected components of the input.
    pub components: usize,
    /// Border edges split (one per component with an odd triangle count).
    pub border_splits: usize,
    /// Quads formed by the greedy pairing.
    pub greedy_pairs: usize,
    /// Augmenting paths applied (each adds one quad).
    pub augmenting_paths: usize,
    /// Quads re-formed along those paths (including the added ones).
    pub augmented_pairs: usize,
    /// Triangles left for step 2 (the crawl).
    pub crawled_triangles: usize,
    /// Pentagon re-splits and doublet rotations made by the crawl.
    pub crawl_steps: usize,
    /// Of those, rotations around a vertex of valence 2.
    pub crawl_rotations: usize,
    /// Largest breadth-first distance (in faces) between two triangles the crawl joined.
    pub max_crawl_distance: usize,
    /// Quads the crawl had to route around (no progressing split existed).
    pub crawl_detours: usize,
    /// True if the conversion was redone with unlimited augmenting paths because the crawl
    /// got stuck on a surface with handles.
    pub redone: bool,
}

/// Where an output vertex comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VertexOrigin {
    /// It is this input vertex (always the same index).
    Input(u32),
    /// It is the midpoint of the input border edge `(a, b)`.
    BorderMidpoint {
        /// One endpoint (the edge's origin in the input orientation).
        a: u32,
        /// The other endpoint.
        b: u32,
    },
}

/// The result of [`quadrangulate`].
#[derive(Debug, Clone)]
pub struct Quadrangulation {
    /// The pure quad mesh. Vertices `0..input_vertex_count` are the input's, in order;
    /// border midpoints follow, in the order of [`Self::border_splits`].
    pub mesh: QuadMesh,
    /// Counts and statistics.
    pub report: Report,
    /// The border edges that were split.
    pub border_splits: Vec<BorderSplit>,
    /// Number of input vertices.
    pub input_vertex_count: usize,
}

impl Quadrangulation {
    /// Where output vertex `v` comes from, or `None` if `v` is out of range.
    #[must_use]
    pub fn vertex_origin(&self, v: u32) -> Option<VertexOrigin> {
        let n = self.input_vertex_count;
        if (v as usize) < n {
            return Some(VertexOrigin::Input(v));
        }
        let s = self.border_splits.get(v as usize - n)?;
        Some(VertexOrigin::BorderMidpoint { a: s.a, b: s.b })
    }
}

/// A stage of [`quadrangulate`], for progress reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Stage {
    /// Scoring edges and greedy pairing.
    Pairing,
    /// Augmenting paths (`done`/`total` count unpaired triangles).
    Augmenting,
    /// Crawling (`done`/`total` count triangles left after step 1).
    Crawling,
    /// Building and checking the output mesh.
    Output,
}

/// A progress report: `done` of `total` units of `stage`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// The stage.
    pub stage: Stage,
    /// Units done.
    pub done: usize,
    /// Units in the stage.
    pub total: usize,
}

/// Why [`quadrangulate`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum QuadrangulateError {
    /// A closed component of two triangles sharing all three edges: its only quad would use
    /// a vertex twice.
    #[error("triangles {} and {} form a closed two-triangle pillow, which no quad can replace", triangles[0], triangles[1])]
    ClosedPillow {
        /// The two triangles.
        triangles: [u32; 2],
    },
    /// The crawl could not pair a triangle (only possible on an open surface with handles).
    #[error(
        "the crawl could not pair {triangles_left} triangles of component {component} (an open surface with handles)"
    )]
    Stuck {
        /// The component (in order of its lowest triangle).
        component: u32,
        /// Triangles left unpaired.
        triangles_left: usize,
    },
    /// Border splits would overflow `u32` indices.
    #[error("mesh too large: {vertices} vertices or {triangles} triangles overflow 32-bit indices")]
    TooLarge {
        /// Vertices needed.
        vertices: usize,
        /// Triangles needed.
        triangles: usize,
    },
    /// The output failed the quad mesh check (a bug in this module).
    #[error("internal error: the output is not a valid quad mesh: {0}")]
    Internal(#[source] MeshError),
}

/// Converts a triangle mesh into a pure quad mesh with half as many faces (paper Sec. 6.1).
///
/// See the [module docs](self) for the method and its guarantees. `progress`, if given, is
/// called a few hundred times at most. O(n) for the pairing; deterministic.
///
/// # Errors
/// [`QuadrangulateError::ClosedPillow`] for a closed two-triangle component;
/// [`QuadrangulateError::Stuck`] if the crawl fails on an open component with handles (never
/// seen); [`QuadrangulateError::TooLarge`] on index overflow.
pub fn quadrangulate(
    mesh: &TriMesh,
    options: &Options,
    mut progress: Option<&mut dyn FnMut(Progress)>,
) -> Result<Quadrangulation, QuadrangulateError> {
    let mut report = |stage: Stage, done: usize, total: usize| {
        if let Some(p) = progress.as_mut() {
            p(Progress { stage, done, total });
        }
    };
    let mut tris = Tris::from_mesh(mesh);
    let mut comps = tris.components();
    let splits = tris.split_odd_components(&mut comps)?;
    let comp_of = comps.of;
    let mut rep = Report {
        triangles_in: mesh.triangle_count(),
        components: comps.closed.len(),
        border_splits: splits.len(),
        ..Report::default()
    };

    let mut redo = false;
    let (mx, _) = loop {
        report(Stage::Pairing, 0, 1);
        let (mut m, greedy_pairs) = pairing::greedy(&tris);
        report(Stage::Pairing, 1, 1);
        let unlimited = redo;
        let budget = options.augment_budget;
        let aug = pairing::augment(
            &tris,
            &mut m,
            |_| if unlimited { usize::MAX } else { budget },
            |d, t| report(Stage::Augmenting, d, t),
        );
        let mut mx = Mixed::from_matching(&tris, &m, &comp_of);
        let left = mx.arity.iter().filter(|&&k| k == 3).count();
        rep.greedy_pairs = greedy_pairs;
        rep.augmenting_paths = aug.paths;
        rep.augmented_pairs = aug.pairs_changed;
        rep.crawled_triangles = left;
        match crawl::crawl(&mut mx, |d, t| report(Stage::Crawling, d, t)) {
            Ok(st) => {
                rep.crawl_steps = st.steps;
                rep.crawl_rotations = st.rotations;
                rep.max_crawl_distance = st.max_distance;
                rep.crawl_detours = st.forbidden;
                break (mx, st);
            }
            Err(b) if redo => {
                let component = mx.comp[b.face as usize];
                let triangles_left =
                    (0..mx.face_count()).filter(|&f| mx.arity[f] == 3 && mx.comp[f] == component).count();
                return Err(QuadrangulateError::Stuck { component, triangles_left });
            }
            Err(_) => {
                redo = true;
                rep.redone = true;
            }
        }
    };
    report(Stage::Output, 0, 1);
    let quads =
        mx.quads().ok_or(QuadrangulateError::Internal(MeshError::WrongArity { face: 0, arity: 3, expected: 4 }))?;
    rep.quads_out = quads.len();
    let out = QuadMesh::from_faces(mx.pos, &quads).map_err(QuadrangulateError::Internal)?;
    report(Stage::Output, 1, 1);
    Ok(Quadrangulation { mesh: out, report: rep, border_splits: splits, input_vertex_count: mesh.vertex_count() })
}

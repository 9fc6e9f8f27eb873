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
//! 0. **Border splits** (`border.rs`): a connected component with an odd number of triangles
//!    has a border (a closed one has `3F = 2E`); its longest border edge is cut at its
//!    midpoint, which adds one triangle. The midpoint is the only kind of new vertex.
//! 1. **Pairing** (`pairing.rs`): a greedy matching of the dual graph by the squareness of
//!    the candidate quads (defined in `score.rs`: the mean |cos| of the four corners plus a
//!    fold term), then Edmonds augmenting paths from each unpaired triangle, each search
//!    limited to [`Options::augment_budget`] visited triangles. Paired triangles become
//!    quads by dissolving their shared edge; no edge is created. The paper's step 1 is the
//!    greedy pass alone (`augment_budget: 0`); augmenting paths leave the crawl far less to
//!    do (on the bunny 134 triangles instead of 1,876) and improve the isotropic meshes
//!    most (moai 74.1 → 80.5% regular, homeometry std 0.226 → 0.198).
//!    [`quadrangulate_polygons`] also takes the polygon each triangle was cut from and pairs
//!    two triangles of one polygon first: a mixed (quad-dominant) mesh keeps its quads
//!    (Spot's control cage: 153 of its 160, against 135 by squareness alone).
//! 2. **Crawling** (`crawl.rs`): every triangle still unpaired walks toward the nearest
//!    other one by re-splitting the pentagon it forms with a quad next to it (the split that
//!    gets closest, ties by squareness), then the two merge. This is the paper's step 2;
//!    `crawl.rs` lists the degenerate cases and proves termination.
//!
//! # Guarantees
//!
//! For every valid [`TriMesh`] the result has exactly `n / 2` quads after the border splits,
//! is a valid [`QuadMesh`] (distinct corners, manifold, no two edges joining the same two
//! vertices; checked on output in O(n)), has the input's orientation, Euler characteristic,
//! components and border loops (a border split adds one border edge to one loop), and keeps
//! every input vertex with its index and position; the border midpoints come after them.
//! The one exception is a closed component of two triangles sharing all three edges (a
//! "pillow"), whose only quad would repeat a vertex: [`QuadrangulateError::ClosedPillow`].
//!
//! Termination is unconditional: every loop is bounded (`crawl.rs`). Success is proven for
//! closed meshes of any genus and for open meshes of genus 0. On genus 0 the crawl always
//! has a progressing move. On a closed mesh of any genus the dual graph is cubic and
//! bridgeless, so it has a perfect matching (Petersen): if the crawl ever gets stuck, the
//! conversion is redone with unlimited augmenting paths, which find one. On an open surface
//! with handles a stuck crawl first makes non-progressing "escape" moves; if those run out,
//! the same redo is tried and [`QuadrangulateError::Stuck`] is returned only if it fails
//! too. In 1,276,812 conversions of coarse random tori (closed, and open patches of
//! them, `examples/quadrangulate_stress.rs`) escapes were needed 30 times and the redo and
//! the error never; `tests` keeps two of those meshes.
//!
//! # Quality and speed
//!
//! On the Stanford bunny (69,451 triangles, one split): 34,726 quads, 88.2% regular
//! (interior valence 4), max valence 9, homeometry std 0.241 — the paper reports ~35K quads,
//! 88%, 12 and 0.34; MeshLab's smart pairing gives 56.6%, 9 and 0.370 (and leaves no
//! triangle on the bunny only). `tools/tri2quad_compare.py` prints the whole shared mesh set
//! against MeshLab's pairing and one Catmull-Clark step.
//!
//! Time and memory are O(n) for the pairing (a counting sort on quantized scores and
//! budget-limited searches) and the output check; the crawl costs the area it searches,
//! which is small because step 1 leaves few triangles (and, adversarially, O(n) per pair:
//! `tests` crawls one triangle across a 2,000-triangle strip). About 2,000 instructions per
//! triangle: 2.1–3.0 million triangles per second of CPU time on one core of the shared
//! build machine (`benches/quadrangulate.rs`, `examples/quadrangulate_profile.rs`).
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
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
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
    /// Non-progressing moves the crawl made when every route was blocked.
    pub crawl_escapes: usize,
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
    /// [`quadrangulate_polygons`] was given a polygon list of the wrong length.
    #[error("{entries} polygon entries for {triangles} triangles (one per triangle needed)")]
    PolygonCount {
        /// Entries given.
        entries: usize,
        /// Triangles of the mesh.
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
    progress: Option<&mut dyn FnMut(Progress)>,
) -> Result<Quadrangulation, QuadrangulateError> {
    run(mesh, &[], options, crawl::ESCAPE_LIMIT, progress)
}

/// [`quadrangulate`] for triangles cut from polygons: `polygon[t]` is the input polygon
/// triangle `t` was cut from (such as [`Validated::face_origin`](crate::Validated::face_origin)),
/// or [`INVALID`](crate::mesh::INVALID) for none.
///
/// Two triangles of one polygon are paired first, so the quads of a quad-dominant mesh come
/// back as themselves. Only around the triangles and the larger polygons are some of them
/// paired differently: where the augmenting paths and the crawl need them to pair every
/// triangle (a lone triangle among quads must borrow a quad's triangle). The guarantees of
/// [`quadrangulate`] hold as they are; with every triangle its own polygon (a pure triangle
/// mesh) the result is exactly that of [`quadrangulate`].
///
/// # Errors
/// As [`quadrangulate`], and [`QuadrangulateError::PolygonCount`] if `polygon` does not
/// have one entry per triangle.
///
/// # Example
/// ```
/// use quadlod::{validate, PolyMesh, RepairOptions, ValidMesh};
/// use quadlod::quadrangulate::{quadrangulate_polygons, Options};
/// use glam::DVec3;
/// // a strip of four squares, the last one given as two triangles: mixed arity, so validation
/// // triangulates the other three
/// let p: Vec<DVec3> = (0..5).flat_map(|i| [DVec3::new(i as f64, 0.0, 0.0), DVec3::new(i as f64, 1.0, 0.0)]).collect();
/// let squares = [[0, 2, 3, 1], [2, 4, 5, 3], [4, 6, 7, 5]];
/// let mut f: Vec<Vec<u32>> = squares.iter().map(|q| q.to_vec()).collect();
/// f.extend([vec![6, 8, 9], vec![6, 9, 7]]);
/// let v = validate(&PolyMesh::from_faces(p, &f), &RepairOptions::default())?;
/// let ValidMesh::Tri(t) = &v.mesh else { unreachable!() };
/// let q = quadrangulate_polygons(t, &v.face_origin, &Options::default(), None)?;
/// assert_eq!(q.mesh.quad_count(), 4);
/// // the three squares come back as they were (the two triangles make the fourth)
/// let faces: Vec<[u32; 4]> = q.mesh.faces().collect();
/// for s in squares {
///     assert!(faces.iter().any(|f| (0..4).any(|k| (0..4).all(|i| f[(i + k) % 4] == s[i]))));
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn quadrangulate_polygons(
    mesh: &TriMesh,
    polygon: &[u32],
    options: &Options,
    progress: Option<&mut dyn FnMut(Progress)>,
) -> Result<Quadrangulation, QuadrangulateError> {
    if polygon.len() != mesh.triangle_count() {
        return Err(QuadrangulateError::PolygonCount { entries: polygon.len(), triangles: mesh.triangle_count() });
    }
    run(mesh, polygon, options, crawl::ESCAPE_LIMIT, progress)
}

/// [`quadrangulate`] (with polygons, see [`quadrangulate_polygons`]; `polygon` empty for
/// none) with a given limit on the crawl's escape moves (tests use 0 to reach the
/// fallbacks).
fn run(
    mesh: &TriMesh,
    polygon: &[u32],
    options: &Options,
    escape_limit: usize,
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
    // (the border splits' new triangles are cut from no polygon)
    let mut polygon = polygon.to_vec();
    if !polygon.is_empty() {
        polygon.resize(tris.count(), crate::mesh::INVALID);
    }
    let mut rep = Report {
        triangles_in: mesh.triangle_count(),
        components: comps.closed.len(),
        border_splits: splits.len(),
        ..Report::default()
    };

    let mut redo = false;
    let (mx, _) = loop {
        report(Stage::Pairing, 0, 1);
        let (mut m, greedy_pairs, nb) = pairing::greedy(&tris, &polygon);
        report(Stage::Pairing, 1, 1);
        let unlimited = redo;
        let budget = options.augment_budget;
        let aug = pairing::augment(
            &nb,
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
        match crawl::crawl(&mut mx, escape_limit, |d, t| report(Stage::Crawling, d, t)) {
            Ok(st) => {
                rep.crawl_steps = st.steps;
                rep.crawl_rotations = st.rotations;
                rep.max_crawl_distance = st.max_distance;
                rep.crawl_detours = st.forbidden;
                rep.crawl_escapes = st.escapes;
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
    let (pos, corners, twin) = mx.into_quad_parts().ok_or(QuadrangulateError::Internal(MeshError::WrongArity {
        face: 0,
        arity: 3,
        expected: 4,
    }))?;
    rep.quads_out = corners.len() / 4;
    // the adjacency is known: verify it in O(n) instead of rebuilding it by sorting
    let out = QuadMesh::from_corners_and_twins(pos, corners, twin).map_err(QuadrangulateError::Internal)?;
    report(Stage::Output, 1, 1);
    Ok(Quadrangulation { mesh: out, report: rep, border_splits: splits, input_vertex_count: mesh.vertex_count() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// Two open tori of 16 triangles (genus 1, one border loop) on which the crawl gets
    /// blocked: found by a random search over flipped coarse tori (`examples/probe_blocked`).
    fn blocked_open_torus(which: usize) -> TriMesh {
        let (p, f): (&[[f64; 3]], &[[u32; 3]]) = match which {
            0 => (
                &[
                    [-1.4822245766113225, -2.6185429563979694, 0.008922589837152035],
                    [-1.4989192074492068, 2.616396949377562, 0.0020683596334853615],
                    [2.010354280572988, 0.02457981765213545, -1.005896531823245],
                    [1.999657103211653, 0.007350510629482582, 0.9955250730531628],
                    [-1.0247387363716156, -1.7387813789708175, -1.0108441917012962],
                    [0.9784949012129799, -0.016660089818698025, -0.014690078397166644],
                    [-1.0045727450509225, 1.7105645132018865, 1.0242920119992864],
                    [-0.4857579252499407, 0.8553511425149504, 0.01464567028634938],
                    [-0.9792932507456943, 1.7413369785409332, -1.002596709375341],
                    [-1.0031572882190465, -1.712159534922737, 1.0084921459138887],
                    [-0.48752826575976216, -0.8492150623556092, 0.018505453465734345],
                    [3.000110965583485, -0.00414573364366676, -0.013157786666128962],
                ],
                &[
                    [0, 1, 2],
                    [3, 0, 4],
                    [0, 3, 5],
                    [3, 6, 7],
                    [3, 7, 8],
                    [6, 9, 10],
                    [6, 10, 4],
                    [8, 5, 3],
                    [5, 8, 2],
                    [6, 4, 0],
                    [0, 7, 6],
                    [5, 2, 4],
                    [4, 10, 5],
                    [2, 8, 0],
                    [0, 8, 7],
                    [4, 11, 3],
                ],
            ),
            _ => (
                &[
                    [0.005308409765959647, -2.9849703226392195, -0.01174215524038002],
                    [0.017149368400283378, 1.5201047231538214, 0.846426804324429],
                    [-0.01497876915157129, 1.483786465816789, -0.8889868879186188],
                    [-1.5011252776847488, -0.020379340144499297, 0.8559634318611253],
                    [-0.020234006526487016, -1.5178008655008968, -0.8849704166778908],
                    [-1.5078746029981263, -0.005315782731100727, -0.8421701725387851],
                    [-0.019595851901991417, -1.4936627569134677, 0.8702920412026643],
                    [-0.004110650516440822, 3.0156033957138813, 0.016340684498686416],
                    [3.005339995514728, -0.00859469156517445, -0.006417184047254183],
                    [1.4868256632357302, 0.0016212659258178332, -0.8446270386006304],
                    [1.5109551478037588, -0.0025420589243080162, 0.8480221341272495],
                    [-3.016979406742625, -0.008869795373103338, -0.005483840170503768],
                ],
                &[
                    [0, 1, 2],
                    [3, 4, 5],
                    [6, 3, 7],
                    [0, 8, 1],
                    [0, 2, 9],
                    [1, 7, 3],
                    [1, 5, 2],
                    [3, 6, 4],
                    [5, 1, 3],
                    [9, 10, 0],
                    [9, 7, 1],
                    [9, 2, 5],
                    [5, 11, 7],
                    [5, 7, 9],
                    [5, 4, 8],
                    [8, 0, 5],
                ],
            ),
        };
        TriMesh::from_faces(p.iter().map(|&a| DVec3::from_array(a)).collect(), f).unwrap()
    }

    #[test]
    fn blocked_crawl_escapes() {
        for which in 0..2 {
            let m = blocked_open_torus(which);
            assert_eq!((m.genus(), m.border_loops().len()), (1, 1));
            let q = quadrangulate(&m, &Options { augment_budget: 0 }, None).unwrap();
            assert_eq!(q.mesh.quad_count(), 8);
            assert!(q.report.crawl_escapes > 0 && q.report.crawl_detours > 0, "{:?}", q.report);
            assert!(!q.report.redone);
        }
    }

    #[test]
    fn without_escapes_the_redo_or_the_error_is_reached() {
        // the second torus is finished by the redo's maximum matching
        let q = run(&blocked_open_torus(1), &[], &Options { augment_budget: 0 }, 0, None).unwrap();
        assert!(q.report.redone);
        assert_eq!(q.mesh.quad_count(), 8);
        // the first one is not: its maximum matching leaves two triangles the crawl cannot join
        let e = run(&blocked_open_torus(0), &[], &Options { augment_budget: 0 }, 0, None).unwrap_err();
        assert_eq!(e, QuadrangulateError::Stuck { component: 0, triangles_left: 2 });
        assert!(e.to_string().contains("could not pair 2 triangles"), "{e}");
    }
}

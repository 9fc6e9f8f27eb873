//! The progressive `.qlod` format: one file holding a quad mesh at every level of detail.
//!
//! [`bake`] runs the simplifier on a quad mesh `M0` and records every level from `M0` (the
//! *full* level) down to the coarsest (the *base*); [`Lod`](crate::lod::Lod) and
//! [`LodStream`](crate::lod::LodStream) read it back at any quad count. The normative
//! description is `format-spec/qlod.md`; this module follows its section numbers.
//!
//! ```
//! use quadlod::format::{bake, BakeOptions};
//! use quadlod::lod::Lod;
//! # let grid = quadlod::simplify::doc_grid(8);
//! let baked = bake(&grid, None, &BakeOptions::default(), None)?;
//! let mut lod = Lod::from_bytes(baked.bytes)?;
//! assert_eq!(lod.quad_count(), lod.base_quads());
//! lod.set_quad_count(40)?;
//! assert_eq!(lod.quad_count(), 40);
//! lod.set_quad_count(lod.full_quads())?;
//! assert_eq!(lod.quads().len(), 64);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Design in short (spec §2 says why):
//! - elements are numbered in progressive order, so a level with `n` quads and `v` vertices
//!   is faces `0..n` and vertices `0..v`, and a split always adds face `n` and vertex `v`;
//! - a split names the vertex that splits and picks its faces by a small index into that
//!   vertex's fan, so it costs about 2 bytes of topology, not a list of faces;
//! - positions are integers on a grid; the merged vertex of a collapse is the midpoint of
//!   the two it merges plus whole *coarse steps* (a step grows with `mu(n)`), so a split
//!   stores one fine residual against a parallelogram prediction and a few small integers;
//! - smoothing moves are carried only when a vertex drifts from what a reader shows by more
//!   than a tolerance, so every level stays within `tolerance · mu(n)` of the simplifier;
//!   the writer makes two passes over the simplifier's log, so that each move can go where
//!   the vertex stays within tolerance for longest (see `writer`);
//! - records are grouped in independently zstd-compressed chunks with a CRC-32 each and an
//!   index up front, so a stream can refine chunk by chunk and a reader can seek.

pub(crate) mod base;
pub(crate) mod bytes;
mod encode;
mod error;
pub(crate) mod header;
pub(crate) mod mesh;
mod quant;
pub(crate) mod records;
pub(crate) mod streams;
pub use streams::NAMES as STREAM_NAMES;
mod writer;

pub use bytes::crc32;
pub use error::{BakeError, DecodeError, DecodeErrorKind, RecordFault};
pub use header::{
    reseal_checksums, ChunkEntry, DecodeLimits, Header, MAGIC, VERSION_MAJOR, VERSION_MAJOR_OLDEST, VERSION_MINOR,
};
pub use quant::{coarse_step, Quant};

use crate::mesh::{QuadMesh, TriMesh};
use crate::oplog::{OpSink, Record};
use crate::simplify::{Options, Progress, Simplifier, Target};
use glam::DVec3;
use std::path::Path;

/// Bake settings. `BakeOptions::default()` suits any mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct BakeOptions {
    /// Stop simplifying at this many quads (the base level). `None` (the default): as coarse
    /// as the simplifier goes while every level stays a valid quad mesh; for a closed genus-0
    /// surface that can be a handful of quads. Every level in between is in the file, so a
    /// coarse base costs a few bytes, not quality: a viewer picks its level with
    /// [`Lod::level_for_error`](crate::lod::Lod::level_for_error).
    pub base_quads: Option<usize>,
    /// How far a vertex of level `n` may be from the simplifier's own position, as a fraction
    /// of `mu(n) = sqrt(Area(M0) / n)` (the side of an ideal square quad at that level).
    /// Larger values give smaller files. Default 0.2.
    pub tolerance_rel_mu: f64,
    /// Quantization bits per axis, 8 to 24. Default 16.
    pub bits_per_axis: u8,
    /// Records per chunk (a chunk ends at the first level boundary after this many).
    /// Default 4096.
    pub chunk_records: u32,
    /// zstd compression level (1 to 22). Default 19.
    pub zstd_level: i32,
    /// The simplifier's settings. Default: [`Options::default`] with `valence_weight` 0 (the
    /// paper's length-only rotation rule): a file stores every rotation and the moves that
    /// follow it, and the rotations made for regular valences cost the bunny 24% more bytes
    /// (472 KB against 587 KB) for levels 13 points more regular.
    pub simplify: Options,
}

impl Default for BakeOptions {
    fn default() -> Self {
        BakeOptions {
            base_quads: None,
            tolerance_rel_mu: 0.2,
            bits_per_axis: 16,
            chunk_records: 4096,
            zstd_level: 19,
            simplify: Options { valence_weight: 0.0, ..Options::default() },
        }
    }
}

/// Uncompressed record bytes by kind (spec §8), and counts.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecordBytes {
    /// All records, uncompressed.
    pub raw: u64,
    /// The same records had they used bincode 2's standard varints instead of LEB128.
    pub bincode: u64,
    /// Split records: bytes and count.
    pub splits: u64,
    /// See `splits`.
    pub split_count: u64,
    /// Move batches: bytes, batches and moves.
    pub moves: u64,
    /// See `moves`.
    pub move_batches: u64,
    /// See `moves`.
    pub move_count: u64,
    /// Vertex rotations: bytes and count.
    pub vertex_rotations: u64,
    /// See `vertex_rotations`.
    pub vertex_rotation_count: u64,
    /// Edge rotations: bytes and count.
    pub edge_rotations: u64,
    /// See `edge_rotations`.
    pub edge_rotation_count: u64,
}

/// What a bake produced.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BakeReport {
    /// Quads and vertices of the full level (`M0`).
    pub quads_full: usize,
    /// See `quads_full`.
    pub vertices_full: usize,
    /// Quads and vertices of the base level.
    pub quads_base: usize,
    /// See `quads_base`.
    pub vertices_base: usize,
    /// File size.
    pub file_bytes: usize,
    /// Bytes of the header, and of each section including its 24-byte section header.
    pub header_bytes: usize,
    /// See `header_bytes`.
    pub index_bytes: usize,
    /// See `header_bytes`.
    pub levels_bytes: usize,
    /// See `header_bytes`.
    pub base_bytes: usize,
    /// See `header_bytes` (all chunks, compressed).
    pub chunk_bytes: usize,
    /// Number of chunks.
    pub chunk_count: usize,
    /// Records by kind.
    pub records: RecordBytes,
    /// Largest distance between a vertex of some level and the simplifier's position of it
    /// at that level (model units).
    pub max_deviation: f64,
    /// The same, divided by `mu(n)`; at most the tolerance (or half a coarse step per axis
    /// right after a move).
    pub max_deviation_rel_mu: f64,
    /// Vertex moves the simplifier reported (before filtering).
    pub log_moves: u64,
    /// The tolerance used.
    pub tolerance_rel_mu: f64,
    /// Coarse step at the full level, in grid steps.
    pub step_full: u32,
    /// Error estimate of the base level (model units).
    pub max_error: f64,
    /// The simplifier's report.
    pub simplifier: crate::simplify::Report,
}

/// A baked file and how its elements relate to the input.
#[derive(Debug, Clone, PartialEq)]
pub struct Baked {
    /// The file.
    pub bytes: Vec<u8>,
    /// Sizes and counts.
    pub report: BakeReport,
    /// For each vertex id of the file, the input mesh's vertex.
    pub vertex_origin: Vec<u32>,
    /// For each face id of the file, the input mesh's face.
    pub face_origin: Vec<u32>,
    /// The writer's own view of every level as a [`view_digest`]: entry `n - quads_base`
    /// is level `n` (for tests: a reader's level must hash the same).
    pub view_digests: Vec<u64>,
}

/// An order-independent digest of a level (its live faces with their corners in order and
/// its vertices with their grid positions), in the input mesh's ids: `quads` and
/// `positions` in file ids, mapped through `vertex_origin` and `face_origin` of [`Baked`].
/// Two levels with the same digest are, up to a 64-bit hash collision, the same mesh.
#[doc(hidden)]
pub fn view_digest(quads: &[[u32; 4]], positions: &[[i32; 3]], vertex_origin: &[u32], face_origin: &[u32]) -> u64 {
    let faces =
        quads.iter().enumerate().map(|(f, q)| writer::face_hash(face_origin[f], q.map(|v| vertex_origin[v as usize])));
    let verts = positions.iter().enumerate().map(|(v, &p)| writer::vertex_hash(vertex_origin[v], p));
    faces.chain(verts).fold(0u64, u64::wrapping_add)
}

/// The simplifier's sink during a bake: the writer's first pass (or a [`Forward`] to it),
/// the observer, and a copy of the log for the second pass.
struct Tee<'a, 'b> {
    a: &'a mut dyn OpSink,
    b: Option<&'b mut dyn OpSink>,
    replay: &'a mut Replay,
}

impl OpSink for Tee<'_, '_> {
    fn record(&mut self, r: &Record) {
        self.a.record(r);
        self.replay.record(r);
        if let Some(b) = self.b.as_deref_mut() {
            b.record(r);
        }
    }
}

/// Stops a pass's error sampler when dropped (see `bake_observed`).
struct Sampling<'a>(&'a mut writer::Pass);

impl Drop for Sampling<'_> {
    fn drop(&mut self) {
        self.0.stop_sampling();
    }
}

/// Records a [`Forward`] sends at once.
const BATCH: usize = 8192;

/// The first pass's side of a [`Tee`] when that pass runs on another thread: the records
/// go there in batches.
struct Forward {
    tx: std::sync::mpsc::SyncSender<Vec<Record>>,
    batch: Vec<Record>,
}

impl Forward {
    /// Sends the records kept so far (a stopped first pass has its error, kept there).
    fn flush(&mut self) {
        if !self.batch.is_empty() {
            let _ = self.tx.send(std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH)));
        }
    }
}

impl OpSink for Forward {
    fn record(&mut self, r: &Record) {
        self.batch.push(r.clone());
        if self.batch.len() == BATCH {
            self.flush();
        }
    }
}

/// The simplifier's log as the second pass of the writer reads it: the operations, and
/// between two of them which vertices moved (each once; the second pass takes the true
/// positions at its checks from the first pass's survey).
#[derive(Default)]
struct Replay {
    /// Operations, each with the number of moves before it.
    ops: Vec<(usize, Record)>,
    /// Moved vertices.
    moves: Vec<u32>,
    /// Where in `moves` each vertex's last move since the last operation is, or `usize::MAX`.
    at: Vec<usize>,
    /// Start of the moves since the last operation.
    since: usize,
}

impl OpSink for Replay {
    fn record(&mut self, r: &Record) {
        match r {
            Record::Move(m) => {
                let v = m.vertex as usize;
                if v >= self.at.len() {
                    self.at.resize(v + 1, usize::MAX);
                }
                if self.at[v] == usize::MAX || self.at[v] < self.since {
                    self.at[v] = self.moves.len();
                    self.moves.push(m.vertex);
                }
            }
            _ => {
                self.since = self.moves.len();
                self.ops.push((self.moves.len(), r.clone()));
            }
        }
    }
}

impl Replay {
    /// Sends the kept log to `sink` (moves without positions).
    fn send(&self, sink: &mut dyn OpSink) {
        let mut next = 0;
        let mut moves_to = |sink: &mut dyn OpSink, end: usize| {
            for &vertex in &self.moves[next..end] {
                sink.record(&Record::Move(crate::oplog::Move {
                    vertex,
                    from: glam::DVec3::ZERO,
                    to: glam::DVec3::ZERO,
                }));
            }
            next = end;
        };
        for (before, r) in &self.ops {
            moves_to(sink, *before);
            sink.record(r);
        }
        moves_to(sink, self.moves.len());
    }
}

/// Bakes `m0` into a `.qlod` file: runs the simplifier (vertices stay on `reference`, or on
/// `m0` itself) from `m0` down to the base and encodes every level.
///
/// Deterministic: the same input and options give the same bytes for any thread count.
/// O(simplification) time; memory O(|M0|) plus the records kept.
///
/// # Errors
/// A bad option, a simplifier that cannot start, or (a bug) an encoder self-check failure.
pub fn bake(
    m0: &QuadMesh,
    reference: Option<&TriMesh>,
    opts: &BakeOptions,
    progress: Option<&mut dyn FnMut(Progress)>,
) -> Result<Baked, BakeError> {
    bake_observed(m0, reference, opts, None, progress)
}

/// [`bake`], also sending every simplifier record to `observer` (for tests that rebuild the
/// simplifier's levels).
#[doc(hidden)]
pub fn bake_observed(
    m0: &QuadMesh,
    reference: Option<&TriMesh>,
    opts: &BakeOptions,
    observer: Option<&mut dyn OpSink>,
    progress: Option<&mut dyn FnMut(Progress)>,
) -> Result<Baked, BakeError> {
    check_options(opts)?;
    if m0.quad_count() == 0 || m0.quad_count() >= 1 << 25 || m0.vertex_count() >= 1 << 25 {
        return Err(BakeError::Input(format!(
            "{} quads, {} vertices (1 to 2^25 - 1 each)",
            m0.quad_count(),
            m0.vertex_count()
        )));
    }
    if m0.positions().iter().any(|p| !p.is_finite()) {
        return Err(BakeError::Input("a coordinate is not finite".into()));
    }
    let quant = Quant::over(m0.positions(), opts.bits_per_axis);
    check_grid(&quant)?;
    // First pass: the log's true positions at every check. Second pass, over the same log:
    // each move goes where it stays within tolerance for the most checks to come.
    let mut first = writer::Pass::new(m0, quant, opts.tolerance_rel_mu).surveying();
    let mut s = Simplifier::new(m0, reference, opts.simplify.clone())?;
    let target = match opts.base_quads {
        Some(n) => Target::Quads(n.max(1)),
        None => Target::Coarsest,
    };
    let mut replay = Replay::default();
    // the surface normal at each check of the first pass, for the second (the nearest
    // reference triangle's; the hint only speeds the search up)
    let surface = reference_bvh(m0, reference)?;
    let normal_at = |p: DVec3, hint: u32| {
        let h = surface.closest_hinted(p, hint);
        let [a, b, c] = surface.triangle(h.triangle);
        ((b - a).cross(c - a).normalize_or_zero().as_vec3(), h.triangle)
    };
    let mut normals = writer::Normals::new(m0.vertex_count());
    let report = if rayon::current_num_threads() > 1 {
        // the first pass reads the log on a thread of its own while the simplifier writes
        // it, and finds the normals of its checks as they come (the same records in the
        // same order, the same normals)
        std::thread::scope(|sc| {
            let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<Record>>(4);
            let (first, normals, normal_at) = (&mut first, &mut normals, &normal_at);
            let worker = sc.spawn(move || {
                for batch in rx {
                    batch.iter().for_each(|r| first.record(r));
                    normals.extend(first.survey.as_ref(), normal_at);
                }
            });
            let mut forward = Forward { tx, batch: Vec::with_capacity(BATCH) };
            let mut tee = Tee { a: &mut forward, b: observer, replay: &mut replay };
            let report = s.run(target, &mut tee, progress);
            forward.flush();
            drop(forward);
            worker.join().map(|()| report)
        })
        .map_err(|_| BakeError::Internal { quads: 0, detail: "the first pass panicked".into() })?
    } else {
        let mut tee = Tee { a: &mut first, b: observer, replay: &mut replay };
        s.run(target, &mut tee, progress)
    };
    drop(s);
    first.finish();
    if let Some(e) = first.error.take() {
        return Err(e);
    }
    let survey = first.survey.take().unwrap_or_default();
    let future = writer::Future::new(survey, normals, &normal_at);
    drop(surface);
    let log_moves = first.stats.log_moves;
    drop(first);
    let mut pass = writer::Pass::new(m0, quant, opts.tolerance_rel_mu).ahead_of(future);
    if rayon::current_num_threads() > 1 {
        // the error estimates' levels are measured on a thread of their own while the pass
        // goes on (the same numbers, in the same order)
        let full_pts = pass.full_points().to_vec();
        let measured = std::thread::scope(|sc| {
            let (tx, rx) = std::sync::mpsc::sync_channel(1);
            let worker = sc.spawn(move || writer::measure_samples(&full_pts, rx));
            // (the guard stops the sampler also if the pass panics, so that the worker ends
            // and the scope can join it)
            let sampling = Sampling(&mut pass);
            sampling.0.sample_to(tx);
            replay.send(sampling.0);
            sampling.0.finish();
            drop(sampling);
            worker.join()
        })
        .map_err(|_| BakeError::Internal { quads: 0, detail: "the error sampler panicked".into() })?;
        pass.fold_samples(measured);
    } else {
        replay.send(&mut pass);
        pass.finish();
    }
    drop(replay);
    if let Some(e) = pass.error.take() {
        return Err(e);
    }
    pass.stats.log_moves = log_moves;
    let mut baked = encode::encode_pass(&pass, m0, opts)?;
    baked.report.simplifier = report;
    Ok(baked)
}

/// A closest-point index over `reference`, or over `m0` with each quad split on one
/// diagonal (for quad input the simplifier itself keeps to a split around each quad's
/// centroid; the two agree where quads are planar), for the surface normals of the writer's
/// second pass.
fn reference_bvh(m0: &QuadMesh, reference: Option<&TriMesh>) -> Result<crate::surface::TriangleBvh, BakeError> {
    match reference {
        Some(t) => crate::surface::TriangleBvh::new(t.positions(), &t.faces().collect::<Vec<_>>()),
        None => {
            let tris: Vec<[u32; 3]> = m0.faces().flat_map(|[a, b, c, d]| [[a, b, c], [a, c, d]]).collect();
            crate::surface::TriangleBvh::new(m0.positions(), &tris)
        }
    }
    .map_err(|e| BakeError::Input(format!("reference surface: {e}")))
}

/// [`bake`] and write the file atomically to `path`.
///
/// # Errors
/// As [`bake`], or an I/O error.
pub fn bake_to_file(
    path: impl AsRef<Path>,
    m0: &QuadMesh,
    reference: Option<&TriMesh>,
    opts: &BakeOptions,
    progress: Option<&mut dyn FnMut(Progress)>,
) -> Result<BakeReport, BakeError> {
    let baked = bake(m0, reference, opts, progress)?;
    crate::io::write_atomic(path, |w| w.write_all(&baked.bytes).map_err(BakeError::Io))?;
    Ok(baked.report)
}

/// The size baseline: `m0` as a `.qlod` file whose base is the full mesh and that has no
/// records (the same quantization, base encoding and zstd).
///
/// # Errors
/// As [`bake`] for the input checks.
pub fn encode_full(m0: &QuadMesh, opts: &BakeOptions) -> Result<Vec<u8>, BakeError> {
    check_options(opts)?;
    let quant = Quant::over(m0.positions(), opts.bits_per_axis);
    check_grid(&quant)?;
    let mut pass = writer::Pass::new(m0, quant, opts.tolerance_rel_mu);
    pass.finish();
    Ok(encode::encode_pass(&pass, m0, opts)?.bytes)
}

/// The reader's rule for the grid (spec §6, [`Quant::non_finite_axis`]).
fn check_grid(q: &Quant) -> Result<(), BakeError> {
    match q.non_finite_axis() {
        Some((_, lo, hi)) => Err(BakeError::Input(format!(
            "coordinates reach {:e}, beyond the format's f32 positions (|x| < 3.4e38)",
            if (lo as f32).is_finite() { hi } else { lo }
        ))),
        None => Ok(()),
    }
}

fn check_options(o: &BakeOptions) -> Result<(), BakeError> {
    let bad = |name, value: f64, range| Err(BakeError::BadOption { name, value, range });
    if !(o.tolerance_rel_mu > 0.0 && o.tolerance_rel_mu <= 10.0) {
        return bad("tolerance_rel_mu", o.tolerance_rel_mu, "(0, 10]");
    }
    if !(8..=24).contains(&o.bits_per_axis) {
        return bad("bits_per_axis", o.bits_per_axis as f64, "8 to 24");
    }
    if !(1..=22).contains(&o.zstd_level) {
        return bad("zstd_level", o.zstd_level as f64, "1 to 22");
    }
    if o.chunk_records == 0 {
        return bad("chunk_records", 0.0, ">= 1");
    }
    Ok(())
}

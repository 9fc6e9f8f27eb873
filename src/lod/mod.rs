//! Reading `.qlod` files: [`Lod`] over a whole file (in memory or memory-mapped) and
//! [`LodStream`] over bytes as they arrive. Both move to any level with
//! [`Lod::set_quad_count`], refining (replaying records forward) or coarsening (undoing
//! them) with cost proportional to the records crossed.
//!
//! Every file is untrusted input: counts, offsets and ids are checked before use, and the
//! first time a chunk is applied every record is checked to leave a valid quad mesh
//! (spec §12.3). That first pass also records each transition's elementary changes to the
//! mesh (corners reassigned, vertices moved, vertices and faces appended); afterwards the
//! transition is replayed or undone from that record alone, without parsing, looking up
//! fans or checking, because undoing and redoing validated records reproduces validated
//! meshes exactly. The recorded changes are linear in the full mesh and replace the parsed
//! records of a chunk once all its transitions are recorded.

mod mmap;
mod scan;
mod stream;

pub use stream::LodStream;

use crate::format::bytes::Cursor;
use crate::format::header::{ChunkEntry, DecodeLimits, Header};
use crate::format::mesh::LevelMesh;
use crate::format::records::{parse, Parsed, V1Fields};
use crate::format::streams::{self, V2Fields};
use crate::format::{coarse_step, DecodeError, DecodeErrorKind, Quant};
use crate::QuadMesh;
use std::ops::Range;
use std::path::Path;

/// The bytes behind a [`Lod`].
#[derive(Debug)]
enum Source {
    Owned(Vec<u8>),
    Mapped(mmap::Mapped),
}

impl std::ops::Deref for Source {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            Source::Owned(v) => v,
            Source::Mapped(m) => m,
        }
    }
}

/// What changed since the last call to [`Lod::take_changes`]: vertex and face id ranges
/// (within the current counts) whose positions or corners a renderer must re-upload.
/// Elements past the old counts are new; elements past the new counts are gone.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Changes {
    /// Vertex ids whose position changed (or that are new).
    pub vertices: Range<u32>,
    /// Face ids whose corners changed (or that are new).
    pub faces: Range<u32>,
}

/// A `.qlod` file at one level of detail at a time.
///
/// ```
/// # let grid = quadlod::simplify::doc_grid(8);
/// # let bytes = quadlod::format::bake(&grid, None, &Default::default(), None)?.bytes;
/// let mut lod = quadlod::lod::Lod::from_bytes(bytes)?;
/// lod.set_quad_count(lod.full_quads())?;
/// let tris = lod.triangles(); // two per quad, on the shorter diagonal
/// assert_eq!(tris.len(), 2 * lod.quad_count());
/// let pos = lod.positions_f32();
/// assert_eq!(pos.len(), lod.vertex_count());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct Lod {
    data: Source,
    header: Header,
    index: Vec<ChunkEntry>,
    levels: Vec<(u32, f32)>,
    chunks_at: u64,
    /// Chunks whose bytes are present (all, except in a stream).
    available: usize,
    mesh: LevelMesh,
    /// The base level, to rebuild the current level after a refused record.
    base_mesh: LevelMesh,
    /// Chunks' records, parsed the first time the chunk is entered and kept until all its
    /// transitions are recorded in `replay`.
    parsed: Vec<Parsed>,
    /// Per chunk, the recorded changes of its transitions checked so far.
    replay: Vec<Replay>,
    /// Changes recorded in all chunks.
    recorded: usize,
    /// Per chunk, whether `parsed` holds it.
    loaded: Vec<bool>,
    /// Per chunk, how many of its transitions have been applied (and checked) once.
    validated: Vec<u32>,
    zbuf: Vec<u8>,
    zstd: Option<Zstd>,
    /// The buffers of the last chunk whose records were dropped, for the next one to parse
    /// into (cleared; the capacity of one chunk).
    spare: Parsed,
}

/// The changes of a chunk's first transitions, in the refining direction.
#[derive(Debug, Default)]
struct Replay {
    /// The journal words (see `format::mesh::journal`).
    changes: Vec<u32>,
    /// End of each recorded transition's changes (transition `t` is
    /// `ends[t - 1]..ends[t]`, from 0 for the first).
    ends: Vec<u32>,
}

/// A reusable zstd context (one allocation per reader, not per chunk).
struct Zstd(zstd::bulk::Decompressor<'static>);

impl std::fmt::Debug for Zstd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Zstd")
    }
}

impl Lod {
    /// Reads a complete file from memory, at its base level. Checks the header, the
    /// sections, the index and the base mesh; chunks are checked when first applied.
    ///
    /// # Errors
    /// The first problem found, with its offset.
    pub fn from_bytes(bytes: impl Into<Vec<u8>>) -> Result<Lod, DecodeError> {
        Self::with_source(Source::Owned(bytes.into()), &DecodeLimits::default())
    }

    /// [`Self::from_bytes`] with explicit limits.
    ///
    /// # Errors
    /// As [`Self::from_bytes`], and counts over `limits`.
    pub fn from_bytes_with_limits(bytes: impl Into<Vec<u8>>, limits: &DecodeLimits) -> Result<Lod, DecodeError> {
        Self::with_source(Source::Owned(bytes.into()), limits)
    }

    /// Memory-maps the file at `path` and reads it as [`Self::from_bytes`] does.
    ///
    /// The file **must not be modified while the `Lod` exists**: changing a mapped file is
    /// undefined behaviour (the same caveat as ripgrep's memory maps). When that cannot be
    /// promised, use `Lod::from_bytes(std::fs::read(path)?)`.
    ///
    /// # Errors
    /// An I/O error (as [`DecodeErrorKind::Truncated`] at offset 0 when the file cannot be
    /// mapped is not used: I/O errors are returned as `std::io::Error` inside
    /// [`OpenError`]), or a decode error.
    pub fn open(path: impl AsRef<Path>) -> Result<Lod, OpenError> {
        let f = std::fs::File::open(path.as_ref()).map_err(OpenError::Io)?;
        let m = mmap::Mapped::new(&f).map_err(OpenError::Io)?;
        Self::with_source(Source::Mapped(m), &DecodeLimits::default()).map_err(OpenError::Decode)
    }

    fn with_source(data: Source, limits: &DecodeLimits) -> Result<Lod, DecodeError> {
        let mut sc = scan::Scan::default();
        sc.advance(&data, true, limits)?;
        Self::from_scan(data, sc)
    }

    fn from_scan(data: Source, sc: scan::Scan) -> Result<Lod, DecodeError> {
        let (Some(header), Some(mut mesh)) = (sc.header, sc.base) else {
            return Err(DecodeError {
                offset: 0,
                kind: DecodeErrorKind::Truncated { what: "base mesh", needed: 1, left: 0 },
            });
        };
        mesh.touch_all();
        let base_mesh = mesh.clone();
        mesh.reserve_replay(header.quads_full);
        let n = sc.index.len();
        Ok(Lod {
            available: if sc.complete { n } else { 0 },
            data,
            header,
            validated: vec![0; n],
            index: sc.index,
            levels: sc.levels,
            chunks_at: sc.chunks_at,
            mesh,
            base_mesh,
            parsed: (0..n).map(|_| Parsed::default()).collect(),
            loaded: vec![false; n],
            replay: (0..n).map(|_| Replay::default()).collect(),
            recorded: 0,
            zbuf: Vec::new(),
            zstd: None,
            spare: Parsed::default(),
        })
    }

    /// The header.
    #[must_use]
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// The chunk index.
    #[must_use]
    pub fn chunks(&self) -> &[ChunkEntry] {
        &self.index
    }

    /// For a version 2 file, each record stream's name (spec §8.7), bytes and bytes stored,
    /// summed over the chunks whose bytes are present (read from their stream tables; none
    /// is decompressed); `None` for version 1, or where a table does not parse (the chunk is
    /// then refused when it is entered).
    #[must_use]
    pub fn stream_sizes(&self) -> Option<Vec<(&'static str, u64, u64)>> {
        if self.header.version_major < 2 {
            return None;
        }
        let mut out: Vec<(&'static str, u64, u64)> = streams::NAMES.iter().map(|&n| (n, 0, 0)).collect();
        for e in &self.index[..self.available] {
            let at = self.chunks_at + e.offset;
            let src = &self.data[at as usize..(at + e.compressed_len as u64) as usize];
            let frames = streams::frames(src, e.decompressed_len, at).ok()?;
            for (o, (a, b, n)) in out.iter_mut().zip(frames) {
                o.1 += n as u64;
                o.2 += (b - a) as u64;
            }
        }
        Some(out)
    }

    /// The level table: `(quads, error estimate)` from the base to the full level.
    #[must_use]
    pub fn levels(&self) -> &[(u32, f32)] {
        &self.levels
    }

    /// The quantization grid.
    #[must_use]
    pub fn quant(&self) -> &Quant {
        &self.header.quant
    }

    /// Quads of the current level.
    #[must_use]
    pub fn quad_count(&self) -> usize {
        self.mesh.face_count() as usize
    }

    /// Vertices of the current level.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.mesh.vertex_count() as usize
    }

    /// Quads of the coarsest level.
    #[must_use]
    pub fn base_quads(&self) -> usize {
        self.header.quads_base as usize
    }

    /// Quads of the full level.
    #[must_use]
    pub fn full_quads(&self) -> usize {
        self.header.quads_full as usize
    }

    /// The finest level whose records are all present (the full level, except in a stream).
    #[must_use]
    pub fn available_quads(&self) -> usize {
        if self.available == 0 {
            self.base_quads()
        } else {
            self.index[self.available - 1].quads_end as usize
        }
    }

    /// The error estimate of level `n` (spec §11): the estimate of the finest table entry at
    /// or below `n`, in model units. 0 at the full level.
    #[must_use]
    pub fn error_at(&self, n: usize) -> f32 {
        self.levels.iter().rev().find(|l| l.0 as usize <= n).map_or(self.levels.first().map_or(0.0, |l| l.1), |l| l.1)
    }

    /// The coarsest quad count whose error estimate is at most `e` (model units; divide a
    /// pixel tolerance by the projection scale at the object's distance). `e < 0` gives the
    /// full level.
    #[must_use]
    pub fn level_for_error(&self, e: f32) -> usize {
        self.levels.iter().find(|l| l.1 <= e).map_or(self.full_quads(), |l| l.0 as usize)
    }

    /// Grid positions of the current level's vertices.
    #[must_use]
    pub fn positions_raw(&self) -> &[[i32; 3]] {
        &self.mesh.pos
    }

    /// Position of vertex `v` in model units (spec §6).
    ///
    /// # Panics
    /// If `v` is not a vertex of the current level.
    #[must_use]
    pub fn position_f32(&self, v: u32) -> [f32; 3] {
        self.header.quant.dequantize_f32(self.mesh.pos[v as usize])
    }

    /// Positions of the current level in model units.
    #[must_use]
    pub fn positions_f32(&self) -> Vec<[f32; 3]> {
        self.mesh.pos.iter().map(|&q| self.header.quant.dequantize_f32(q)).collect()
    }

    /// Quads of the current level (four vertex ids each, counter-clockwise).
    #[must_use]
    pub fn quads(&self) -> &[[u32; 4]] {
        self.mesh.corners.as_chunks::<4>().0
    }

    /// The level of `n` quads (clamped into `[base, full]`) as a level of a GLB file
    /// ([`crate::io::glb`]): its `f32` positions, triangles, quad count and error estimate.
    /// Moves the reader to that level. The triangles are [`Self::triangles`]' except where
    /// those fold: each quad at an interior doublet (as the full level of a converted
    /// triangle mesh can have) is split through it, and no quad on a diagonal that is an
    /// edge already or an earlier quad's diagonal when the other is free.
    ///
    /// # Errors
    /// As [`Self::set_quad_count`].
    pub fn glb_level(&mut self, n: usize, name: impl Into<String>) -> Result<crate::io::glb::GlbLevel, DecodeError> {
        let n = n.clamp(self.base_quads(), self.full_quads());
        self.set_quad_count(n)?;
        Ok(crate::io::glb::GlbLevel {
            name: name.into(),
            positions: self.positions_f32(),
            triangles: self.triangles_unfolded(),
            quads: n,
            error: self.error_at(n),
        })
    }

    /// A triangle index buffer of the current level that does not fold: quad `f` gives
    /// triangles `2f` and `2f + 1` as in [`Self::triangles`], but a quad at an interior
    /// doublet is split through it, and no quad on a diagonal that is an edge already or an
    /// earlier quad's diagonal when the other is free (where the shorter diagonals would put
    /// one triangle twice, or three on an edge). A quad's split here depends on its
    /// neighbours, so the buffer must be rebuilt whole after a change, not patched with
    /// [`Self::write_triangles`] over [`Self::take_changes`]' ranges. O(n log n).
    #[must_use]
    pub fn triangles_unfolded(&self) -> Vec<[u32; 3]> {
        let splitter = crate::io::glb::QuadSplitter::new(self.vertex_count(), || self.quads().iter().map(|q| &q[..]));
        let plain = self.triangles();
        splitter.split_all(plain.chunks_exact(2).zip(self.quads()).map(|(t, &q)| (q, t[0] == [q[0], q[1], q[2]])))
    }

    /// Quad counts of a chain of `lods` levels from the full level down, each about `ratio`
    /// times the quads of the one before (0.25: half the edge length), stopping at the base;
    /// distinct and decreasing.
    #[must_use]
    pub fn chain_quads(&self, lods: usize, ratio: f64) -> Vec<usize> {
        let (full, base) = (self.full_quads(), self.base_quads());
        let mut out: Vec<usize> = Vec::new();
        let mut q = full as f64;
        for _ in 0..lods {
            let n = (q.round() as usize).clamp(base, full);
            if out.last() != Some(&n) {
                out.push(n);
            }
            if n == base {
                break;
            }
            q *= ratio.clamp(0.0, 1.0);
        }
        out
    }

    /// A triangle index buffer of the current level: quad `f` gives triangles `2f` and
    /// `2f + 1`, split on its shorter diagonal (ties: the `0-2` diagonal), measured on the
    /// grid positions exactly.
    #[must_use]
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        let mut out = Vec::with_capacity(2 * self.quad_count());
        self.write_triangles(0..self.quad_count() as u32, &mut out);
        out
    }

    /// Appends the triangles of faces `faces` (see [`Self::triangles`]) to `out`: with
    /// [`Self::take_changes`] a renderer rewrites only the changed part of its buffer.
    ///
    /// # Panics
    /// If `faces` is past the current quad count.
    pub fn write_triangles(&self, faces: Range<u32>, out: &mut Vec<[u32; 3]>) {
        let d2 = |a: u32, b: u32| {
            let (p, q) = (self.mesh.pos[a as usize], self.mesh.pos[b as usize]);
            (0..3).map(|i| (p[i] as i64 - q[i] as i64).pow(2)).sum::<i64>()
        };
        for q in &self.quads()[faces.start as usize..faces.end as usize] {
            if d2(q[0], q[2]) <= d2(q[1], q[3]) {
                out.extend([[q[0], q[1], q[2]], [q[0], q[2], q[3]]]);
            } else {
                out.extend([[q[0], q[1], q[3]], [q[1], q[2], q[3]]]);
            }
        }
    }

    /// Vertex and face ranges changed since the last call (or since opening).
    pub fn take_changes(&mut self) -> Changes {
        let (vertices, faces) = self.mesh.take_changes();
        Changes { vertices, faces }
    }

    /// The current level as a [`QuadMesh`] with dequantized positions.
    ///
    /// # Errors
    /// Never for a level this reader produced (every level is checked); the `Result` is the
    /// mesh constructor's.
    pub fn to_quad_mesh(&self) -> Result<QuadMesh, crate::MeshError> {
        let p = self.mesh.pos.iter().map(|&q| self.header.quant.dequantize(q)).collect();
        QuadMesh::from_faces(p, self.quads())
    }

    /// Moves to the level with `n` quads, refining or coarsening through the records in
    /// between. O(records crossed) plus, per chunk entered, its decompression.
    ///
    /// # Errors
    /// `n` outside `[base, available]` (as [`DecodeErrorKind::OutOfRange`] at offset 0), or a
    /// record that is malformed or would leave an invalid mesh; the reader then stays at the
    /// last valid level before it.
    pub fn set_quad_count(&mut self, n: usize) -> Result<(), DecodeError> {
        if n < self.base_quads() || n > self.available_quads() {
            return Err(DecodeError {
                offset: 0,
                kind: DecodeErrorKind::OutOfRange {
                    what: "quad count",
                    value: n as u64,
                    max: self.available_quads() as u64,
                },
            });
        }
        let n = n as u32;
        while self.mesh.face_count() < n {
            self.step(true)?;
        }
        while self.mesh.face_count() > n {
            self.step(false)?;
        }
        Ok(())
    }

    /// Quad count at the start of chunk `c`.
    fn chunk_start(&self, c: usize) -> u32 {
        if c == 0 {
            self.header.quads_base
        } else {
            self.index[c - 1].quads_end
        }
    }

    fn chunk_vertices_start(&self, c: usize) -> u32 {
        if c == 0 {
            self.header.vertices_base
        } else {
            self.index[c - 1].vertices_end
        }
    }

    /// Makes `parsed[c]` hold chunk `c` (decompressed and parsed once, then kept).
    #[inline]
    fn load(&mut self, c: usize) -> Result<(), DecodeError> {
        if self.loaded[c] {
            return Ok(());
        }
        self.load_cold(c)
    }

    #[cold]
    fn load_cold(&mut self, c: usize) -> Result<(), DecodeError> {
        let e = self.index[c];
        let at = self.chunks_at + e.offset;
        let src = &self.data[at as usize..(at + e.compressed_len as u64) as usize];
        if self.validated[c] == 0 {
            let found = crate::format::crc32(src);
            if found != e.crc {
                return Err(DecodeError {
                    offset: at,
                    kind: DecodeErrorKind::ChecksumMismatch { what: format!("chunk {c}"), found, expected: e.crc },
                });
            }
        }
        let start = (self.chunk_vertices_start(c), self.chunk_start(c));
        if self.zstd.is_none() {
            let d = zstd::bulk::Decompressor::new().map_err(|x| DecodeError {
                offset: at,
                kind: DecodeErrorKind::Decompress {
                    what: format!("chunk {c}"),
                    expected: e.decompressed_len as u64,
                    detail: x.to_string(),
                },
            })?;
            self.zstd = Some(Zstd(d));
        }
        let Some(Zstd(d)) = self.zstd.as_mut() else { unreachable!("set above") };
        if self.parsed[c].records.capacity() == 0 {
            self.parsed[c] = std::mem::take(&mut self.spare);
        }
        let parsed = &mut self.parsed[c];
        let ends = (e.vertices_end, e.quads_end);
        if self.header.version_major == 1 {
            scan::decompress(d, src, e.decompressed_len, &mut self.zbuf, &format_args!("chunk {c}"), at)?;
            // as many records as the index says, if the bytes can hold them (two bytes or more each)
            parsed.records.reserve((e.records as usize).min(self.zbuf.len() / 2));
            parse(&mut V1Fields(Cursor::new(&self.zbuf, at)), c as u32, at, start, ends, parsed)?;
        } else {
            let frames = streams::frames(src, e.decompressed_len, at)?;
            self.zbuf.clear();
            self.zbuf.resize(e.decompressed_len as usize, 0);
            let mut pos = 0;
            for (i, &(a, b, n)) in frames.iter().enumerate() {
                let out = &mut self.zbuf[pos..pos + n as usize];
                if b - a == n as usize {
                    out.copy_from_slice(&src[a..b]);
                } else {
                    let what = format_args!("chunk {c} stream {}", streams::NAMES[i]);
                    scan::decompress_into(d, &src[a..b], out, &what, at + a as u64)?;
                }
                pos += n as usize;
            }
            // as many records as the index says, if the ops can hold them (one byte each)
            parsed.records.reserve((e.records as usize).min(frames[0].2 as usize));
            parse(&mut V2Fields::new(&self.zbuf, &frames, at), c as u32, at, start, ends, parsed)?;
        }
        if parsed.records.len() != e.records as usize {
            return Err(DecodeError {
                offset: at,
                kind: DecodeErrorKind::Mismatch {
                    what: "chunk records",
                    found: parsed.records.len() as u64,
                    expected: e.records as u64,
                },
            });
        }
        parsed.records.shrink_to_fit();
        parsed.moves.shrink_to_fit();
        parsed.transitions.shrink_to_fit();
        // The chunk's records are parsed whole: its end counts are what they add up to, and
        // so within a constant factor of its bytes. Room for its level, and for its recorded
        // changes (at most four words per byte of the chunk in advance), is made once rather
        // than by repeated growth. When the full level's mesh (some 44 bytes per vertex and
        // 16 per quad) takes at most 64 bytes per byte of the file, room for it is made at
        // once instead: growing chunk by chunk copies the mesh's arrays over and over, and
        // the full level of a valid file is well within that (this crate's writer spends
        // some 25 bytes per quad).
        let h = &self.header;
        let full = 44 * h.vertices_full as u64 + 16 * h.quads_full as u64;
        if full <= 64 * self.data.len() as u64 {
            self.mesh.reserve(h.vertices_full.max(e.vertices_end), h.quads_full.max(e.quads_end));
        } else {
            self.mesh.reserve(e.vertices_end, e.quads_end);
        }
        if self.replay[c].ends.is_empty() {
            // journal words: some 16 per record and 3 per move (at most 4 per byte of the
            // chunk in advance)
            let guess = 16 * parsed.records.len() + 3 * parsed.moves.len();
            self.replay[c].changes.reserve(guess.min(4 * self.zbuf.len()));
            self.replay[c].ends.reserve(parsed.transitions.len());
        }
        self.loaded[c] = true;
        Ok(())
    }

    /// Rebuilds level `q` from the base; every transition below `q` has been checked.
    fn rebuild(&mut self, q: u32) -> Result<(), DecodeError> {
        self.mesh.clone_from(&self.base_mesh);
        self.mesh.touch_all();
        while self.mesh.face_count() < q {
            self.step(true)?;
        }
        Ok(())
    }

    /// One level up (`refine`) or down.
    fn step(&mut self, refine: bool) -> Result<(), DecodeError> {
        let q = self.mesh.face_count();
        // the chunk holding the transition q -> q + 1 (refining) or q - 1 -> q
        let key = if refine { q } else { q - 1 };
        let c = self.index.partition_point(|e| e.quads_end <= key);
        let t = (key - self.chunk_start(c)) as usize;
        let rp = &self.replay[c];
        if t < rp.ends.len() {
            let a = if t == 0 { 0 } else { rp.ends[t - 1] as usize };
            self.mesh.replay(&rp.changes[a..rp.ends[t] as usize], refine);
            return Ok(());
        }
        self.load(c)?;
        let (a, b) = (self.parsed[c].transitions[t] as usize, self.parsed[c].transitions[t + 1] as usize);
        let s = coarse_step(self.header.step_full, self.header.quads_full, key);
        let at = self.chunks_at + self.index[c].offset;
        let fault = |i: usize, fault| DecodeError {
            offset: at,
            kind: DecodeErrorKind::BadRecord { chunk: c as u32, record: i as u32, fault },
        };
        if refine {
            let validate = t as u32 >= self.validated[c];
            // record the transition when it is the next one of the chunk (always, as levels
            // are reached in order; otherwise it is checked again next time)
            let swapped = validate && t == self.replay[c].ends.len();
            let start = self.replay[c].changes.len();
            if swapped {
                std::mem::swap(&mut self.mesh.journal, &mut self.replay[c].changes);
                self.mesh.recording = true;
            }
            // The record of the whole file stays within a budget linear in the full mesh (a
            // valid file needs a few changes per corner); a file past it (say, a hostile run
            // of rotations around a vertex of high valence) keeps its remaining transitions
            // unrecorded, checked and looked up on every pass instead.
            let header = &self.header;
            // (in journal words: 80 per corner or vertex, the bytes of 16 elementary changes
            // of 20 bytes each)
            let budget = 80 * (4 * header.quads_full as usize + header.vertices_full as usize) + 20480;
            let mut record = swapped;
            let mut failed = None;
            for i in a..b {
                let p = &self.parsed[c];
                if let Err(f) = self.mesh.refine(&p.records[i], &p.moves, s, validate) {
                    failed = Some(fault(i, f));
                    break;
                }
                if record && self.recorded + (self.mesh.journal.len() - start) > budget {
                    record = false;
                    self.mesh.recording = false;
                    self.mesh.journal.truncate(start);
                }
            }
            if swapped {
                self.mesh.recording = false;
                std::mem::swap(&mut self.mesh.journal, &mut self.replay[c].changes);
            }
            if let Some(e) = failed {
                // A refused record may have left a mesh its inverse cannot undo exactly
                // (the inverse assumes a valid mesh), so the level is rebuilt from the
                // base through the transitions already checked.
                self.replay[c].changes.truncate(start);
                self.rebuild(q)?;
                return Err(e);
            }
            if record {
                let rp = &mut self.replay[c];
                self.recorded += rp.changes.len() - start;
                self.mesh.reserve_undo(rp.changes.len() - start);
                rp.ends.push(rp.changes.len() as u32);
                self.validated[c] = t as u32 + 1;
                if rp.ends.len() + 1 == self.parsed[c].transitions.len() {
                    // every transition of the chunk is recorded: its records are not needed
                    rp.changes.shrink_to_fit();
                    rp.ends.shrink_to_fit();
                    self.spare = std::mem::take(&mut self.parsed[c]);
                    self.loaded[c] = false;
                }
            }
        } else {
            for i in (a..b).rev() {
                let p = &self.parsed[c];
                self.mesh.coarsen(&p.records[i], &p.moves, s).map_err(|f| fault(i, f))?;
            }
        }
        Ok(())
    }
}

/// Why [`Lod::open`] failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OpenError {
    /// The file could not be opened or mapped.
    #[error(transparent)]
    Io(std::io::Error),
    /// The file is not a valid `.qlod` file.
    #[error(transparent)]
    Decode(DecodeError),
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file past its recording budget (spec §12.3; a hostile run of rotations, say) keeps
    /// its transitions unrecorded: every pass applies and undoes them from their records,
    /// resolving version 2's near moves on the mesh each time, refining and coarsening. The
    /// levels are those a reader that recorded everything shows.
    #[test]
    fn unrecorded_transitions_give_the_same_levels() {
        let bytes = crate::format::bake(&crate::simplify::doc_grid(14), None, &Default::default(), None).unwrap().bytes;
        let mut recorded = Lod::from_bytes(bytes.clone()).unwrap();
        let mut unrecorded = Lod::from_bytes(bytes).unwrap();
        unrecorded.recorded = usize::MAX / 2;
        let sizes = recorded.stream_sizes().unwrap();
        assert!(sizes[10].1 > 0 && sizes[11].1 > 0, "near and far moves: {sizes:?}");
        let (base, full) = (recorded.base_quads(), recorded.full_quads());
        for n in [full, base, (base + full) / 2, full, base + 1, full / 3, full - 1, base] {
            recorded.set_quad_count(n).unwrap();
            unrecorded.set_quad_count(n).unwrap();
            assert_eq!(recorded.quads(), unrecorded.quads(), "{n}");
            assert_eq!(recorded.positions_raw(), unrecorded.positions_raw(), "{n}");
        }
        assert!(recorded.replay.iter().all(|r| !r.ends.is_empty()));
        assert!(unrecorded.replay.iter().all(|r| r.ends.is_empty()));
    }
}

//! The records of a chunk (spec §8): their in-memory form, and the parser of a chunk's
//! fields, read from a version 1 chunk's bytes ([`V1Fields`]) or from the streams of a
//! version 2 chunk (`streams::V2Fields`, where the writer's encoder is too).
//!
//! A chunk holds whole *transitions* in refinement order. A transition takes level `n` to
//! level `n + 1`: an optional move batch, one split, then zero or more rotations.

use super::bytes::{id_width, unzigzag, Cursor};
use super::error::{DecodeError, DecodeErrorKind, RecordFault};

/// Record kind in the low two bits of the opcode byte.
pub(crate) const KIND_MOVES: u8 = 0;
/// See [`KIND_MOVES`].
pub(crate) const KIND_SPLIT: u8 = 1;
/// See [`KIND_MOVES`].
pub(crate) const KIND_VERTEX_ROTATION: u8 = 2;
/// See [`KIND_MOVES`].
pub(crate) const KIND_EDGE_ROTATION: u8 = 3;

/// How a split chooses the faces that move to the new vertex (spec §8.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Form {
    /// Start at the `j`-th face of `k`, walk `count` faces. A walk that reaches `k`'s
    /// incoming border edge continues, once, at `k`'s face on its outgoing border edge (the
    /// faces of a border vertex merged into an interior one are the two ends of the chain).
    FaceCount = 0,
    /// Start at `k`'s face on its outgoing border edge, walk `count` faces; corner `b` is a
    /// new border corner vertex. `count` 0 (dangling only): no face moves and `d` is the
    /// end of `k`'s outgoing border edge.
    BorderCount = 1,
    /// Start at the `j`-th face, walk to `k`'s face on its incoming border edge; corner `d`
    /// is a new border corner vertex. `j` equal to `k`'s valence (dangling only): no face
    /// moves and `b` is the start of `k`'s incoming border edge.
    FaceBorder = 2,
    /// No face moves: the new quad fills `k`'s border gap.
    Gap = 3,
}

impl Form {
    /// True for the forms with one side on the border.
    pub fn border_side(self) -> bool {
        matches!(self, Form::BorderCount | Form::FaceBorder)
    }
}

/// How a split places its two vertices (spec §8.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum PosMode {
    /// The coarse vertex is the midpoint of the two fine ones (plus `r` coarse steps);
    /// the residual is `k`'s fine position against its parallelogram prediction.
    Mid = 0,
    /// `k` keeps its position (plus `r` coarse steps); the residual is the new vertex against
    /// the parallelogram `b + d - k`.
    Keep = 1,
    /// As `Keep`, predicting the new vertex at the midpoint of `b` and `d`.
    KeepMid = 2,
}

/// A split: level `n` to `n + 1` (refining), or its inverse, a collapse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Split {
    /// The vertex that splits.
    pub k: u32,
    /// Face selection.
    pub form: Form,
    /// The face selector (`j * (valence + 1) + count`, `count`, `j`, or 0 by form).
    pub sel: u32,
    /// Rotation of the new face's corners.
    pub rot: u8,
    /// Parity bits of the midpoint (Mid mode).
    pub parity: u8,
    /// Un-rotate around `k` after the split (an edge collapse).
    pub then_rotate: bool,
    /// Border-side forms: the border-side corner is an existing vertex (`k`'s border
    /// neighbour) rather than a new dangling one.
    pub side_exists: bool,
    /// Placement.
    pub mode: PosMode,
    /// Coarse offset of `k`, in coarse steps.
    pub r: [i32; 3],
    /// Fine residual, in grid steps.
    pub res: [i32; 3],
    /// Residual of the dangling corner (dangling forms only).
    pub dres: [i32; 3],
}

impl Split {
    /// True if the split adds a dangling border corner (vertex `v + 1`).
    pub fn dangling(&self) -> bool {
        self.form.border_side() && !self.side_exists
    }
}

/// Edge rotation direction on disk.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Spin {
    /// Counter-clockwise: in face `f` corner `i+1` takes the far corner.
    Ccw,
    /// Clockwise: corner `i` does.
    Cw,
}

/// One record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Record {
    /// Vertex moves `moves[start..start + len]` of the chunk.
    Moves {
        /// First move.
        start: u32,
        /// Number of moves.
        len: u32,
        /// The vertex of the transition's split, near which version 2 names vertices
        /// (spec §8.2).
        k: u32,
    },
    /// A split.
    Split(Split),
    /// Un-rotate (refining) around a vertex.
    VertexRotation {
        /// The centre.
        v: u32,
    },
    /// Rotate (refining) the edge from corner `corner` of `face` to the next corner.
    EdgeRotation {
        /// The face.
        face: u32,
        /// The corner.
        corner: u8,
        /// Direction.
        spin: Spin,
    },
}

/// One vertex move: refining adds `delta` coarse steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Move {
    /// The vertex.
    pub v: u32,
    /// Offset in coarse steps.
    pub delta: [i32; 3],
}

/// A parsed chunk: its records and move entries, reusable across chunks.
#[derive(Clone, Debug, Default)]
pub(crate) struct Parsed {
    /// Records in file (refinement) order.
    pub records: Vec<Record>,
    /// Move entries of all batches.
    pub moves: Vec<Move>,
    /// Index of the first record of each transition, plus the record count at the end.
    pub transitions: Vec<u32>,
}

/// Where [`parse`] reads a chunk's fields: one byte string in record order (version 1,
/// [`V1Fields`]) or one per kind of field (version 2, `streams::V2Fields`).
pub(crate) trait Fields {
    /// The next opcode, or none at the end of the records.
    fn op(&mut self) -> Result<Option<u8>, DecodeError>;
    /// A split's flags byte.
    fn split_flags(&mut self) -> Result<u8, DecodeError>;
    /// A fixed-width id below `count`.
    fn id(&mut self, what: &'static str, width: usize, count: u32) -> Result<u32, DecodeError>;
    /// A split's face selector.
    fn sel(&mut self) -> Result<u32, DecodeError>;
    /// A split's coarse offset `r` and residual `res`.
    fn positions(&mut self, s: &mut Split) -> Result<(), DecodeError>;
    /// A dangling split's second residual.
    fn dres(&mut self) -> Result<[i32; 3], DecodeError>;
    /// A move batch at `v` vertices, appended to `out`; returns its count. `bad` makes the
    /// error of a fault of the batch.
    fn batch(
        &mut self,
        v: u32,
        out: &mut Vec<Move>,
        bad: &dyn Fn(RecordFault) -> DecodeError,
    ) -> Result<u32, DecodeError>;
    /// After the last record: nothing may be left.
    fn finish(&self) -> Result<(), DecodeError>;
    /// An error at the current place.
    fn err(&self, kind: DecodeErrorKind) -> DecodeError;
}

/// A version 1 chunk: its records' bytes one after the other (spec §8.1).
pub(crate) struct V1Fields<'a>(pub Cursor<'a>);

impl Fields for V1Fields<'_> {
    #[inline]
    fn op(&mut self) -> Result<Option<u8>, DecodeError> {
        if self.0.remaining() == 0 {
            return Ok(None);
        }
        self.0.u8("opcode").map(Some)
    }

    fn split_flags(&mut self) -> Result<u8, DecodeError> {
        self.0.u8("split flags")
    }

    #[inline]
    fn id(&mut self, what: &'static str, width: usize, count: u32) -> Result<u32, DecodeError> {
        self.0.id(what, width, count)
    }

    fn sel(&mut self) -> Result<u32, DecodeError> {
        Ok(self.0.varint_max("split selector", u32::MAX as u64)? as u32)
    }

    #[inline]
    fn positions(&mut self, s: &mut Split) -> Result<(), DecodeError> {
        let c = &mut self.0;
        if let Some((x, len)) = c.peek_short_varints::<6>() {
            // below 2^14: exact in i32
            c.skip(len);
            s.r = [unzigzag(x[0]) as i32, unzigzag(x[1]) as i32, unzigzag(x[2]) as i32];
            s.res = [unzigzag(x[3]) as i32, unzigzag(x[4]) as i32, unzigzag(x[5]) as i32];
        } else {
            s.r = c.svarints(["split coarse offset"; 3])?;
            s.res = c.svarints(["split residual"; 3])?;
        }
        Ok(())
    }

    fn dres(&mut self) -> Result<[i32; 3], DecodeError> {
        self.0.svarints(["dangling residual"; 3])
    }

    fn batch(
        &mut self,
        v: u32,
        out: &mut Vec<Move>,
        bad: &dyn Fn(RecordFault) -> DecodeError,
    ) -> Result<u32, DecodeError> {
        let c = &mut self.0;
        let n = c.varint_max("move count", v as u64)? as usize;
        if n == 0 {
            return Err(c.err(DecodeErrorKind::OutOfRange { what: "move count", value: 0, max: v as u64 }));
        }
        // four bytes or more each
        out.reserve(n.min(c.remaining() / 4));
        far_moves(c, None, n, v, out, bad)?;
        Ok(n as u32)
    }

    fn finish(&self) -> Result<(), DecodeError> {
        Ok(())
    }

    fn err(&self, kind: DecodeErrorKind) -> DecodeError {
        self.0.err(kind)
    }
}

/// The names of a move's offset, axis by axis, for errors.
pub(crate) const MOVE_OFFSET: [&str; 3] = ["move dx", "move dy", "move dz"];

/// `n` moves named by id (gaps in `ids`; offsets in `deltas`, or after each gap when
/// `None`), appended to `out`.
#[inline]
pub(crate) fn far_moves<'a>(
    ids: &mut Cursor<'a>,
    mut deltas: Option<&mut Cursor<'a>>,
    n: usize,
    v: u32,
    out: &mut Vec<Move>,
    bad: &dyn Fn(RecordFault) -> DecodeError,
) -> Result<(), DecodeError> {
    let mut prev: i64 = -1;
    for _ in 0..n {
        if deltas.is_none() {
            // the usual move (four short varints, a gap within the count) at once
            if let Some(([gap, x, y, z], len)) = ids.peek_short_varints::<4>() {
                let id = prev + 1 + gap as i64;
                if id < v as i64 {
                    ids.skip(len);
                    prev = id;
                    // below 2^14: exact in i32
                    let delta = [unzigzag(x) as i32, unzigzag(y) as i32, unzigzag(z) as i32];
                    out.push(Move { v: id as u32, delta });
                    continue;
                }
            }
        }
        let gap = ids.varint_max("move vertex gap", v as u64)? as i64;
        let id = prev + 1 + gap;
        if id >= v as i64 {
            return Err(bad(RecordFault::NoSuchVertex { vertex: id.min(u32::MAX as i64) as u32, count: v }));
        }
        prev = id;
        let d: &mut Cursor<'a> = match deltas.as_deref_mut() {
            Some(d) => d,
            None => &mut *ids,
        };
        let delta = d.svarints(MOVE_OFFSET)?;
        out.push(Move { v: id as u32, delta });
    }
    Ok(())
}

/// Parses a decompressed chunk that starts at `v` vertices and `f` faces and must end at
/// `v_end`, `f_end`; `chunk` and `offset` locate errors. No mesh is needed: ids are checked
/// against the counts only (the mesh checks the rest when the records are applied).
///
/// # Errors
/// Malformed bytes, ids out of range, a transition that does not start with moves or a
/// split, or counts that end elsewhere than declared.
pub(crate) fn parse(
    c: &mut impl Fields,
    chunk: u32,
    offset: u64,
    (mut v, mut f): (u32, u32),
    (v_end, f_end): (u32, u32),
    out: &mut Parsed,
) -> Result<(), DecodeError> {
    out.records.clear();
    out.moves.clear();
    out.transitions.clear();
    let bad = |record: usize, fault| DecodeError {
        offset,
        kind: DecodeErrorKind::BadRecord { chunk, record: record as u32, fault },
    };
    // true once the current transition has its split
    let mut have_split = true;
    while let Some(op) = c.op()? {
        let i = out.records.len();
        let kind = op & 3;
        let rec = match kind {
            KIND_MOVES => {
                if op != KIND_MOVES || !have_split {
                    return Err(bad(i, RecordFault::UnknownOpcode(op)));
                }
                out.transitions.push(i as u32);
                have_split = false;
                let start = out.moves.len() as u32;
                let n = c.batch(v, &mut out.moves, &|fault| bad(i, fault))?;
                // (`k` is the split's, which follows)
                Record::Moves { start, len: n, k: 0 }
            }
            KIND_SPLIT => {
                let mode = match (op >> 2) & 3 {
                    0 => PosMode::Mid,
                    1 => PosMode::Keep,
                    2 => PosMode::KeepMid,
                    _ => return Err(bad(i, RecordFault::UnknownOpcode(op))),
                };
                let form = match (op >> 4) & 3 {
                    0 => Form::FaceCount,
                    1 => Form::BorderCount,
                    2 => Form::FaceBorder,
                    _ => Form::Gap,
                };
                if op & 0x80 != 0 && !form.border_side() {
                    return Err(bad(i, RecordFault::UnknownOpcode(op)));
                }
                if have_split {
                    out.transitions.push(i as u32);
                }
                have_split = true;
                let b = c.split_flags()?;
                if b >> 5 != 0 || (mode != PosMode::Mid && b >> 2 != 0) {
                    return Err(c.err(DecodeErrorKind::Reserved { what: "split flags", value: b as u64 }));
                }
                let k = c.id("split vertex", id_width(v), v)?;
                let sel = if form == Form::Gap { 0 } else { c.sel()? };
                let mut s = Split {
                    k,
                    form,
                    sel,
                    rot: b & 3,
                    parity: (b >> 2) & 7,
                    then_rotate: op & 0x40 != 0,
                    side_exists: op & 0x80 != 0,
                    mode,
                    r: [0; 3],
                    res: [0; 3],
                    dres: [0; 3],
                };
                c.positions(&mut s)?;
                if s.dangling() {
                    s.dres = c.dres()?;
                }
                let add = 1 + s.dangling() as u32;
                if v.checked_add(add).is_none_or(|x| x > v_end) || f >= f_end {
                    return Err(bad(i, RecordFault::CountMismatch { quads: f + 1, vertices: v.saturating_add(add) }));
                }
                if let Some(Record::Moves { k: mk, .. }) = out.records.last_mut() {
                    *mk = k;
                }
                v += add;
                f += 1;
                Record::Split(s)
            }
            KIND_VERTEX_ROTATION => {
                if op != KIND_VERTEX_ROTATION || !have_split || i == 0 {
                    return Err(bad(i, RecordFault::UnknownOpcode(op)));
                }
                Record::VertexRotation { v: c.id("rotation vertex", id_width(v), v)? }
            }
            _ => {
                if op >> 5 != 0 || !have_split || i == 0 {
                    return Err(bad(i, RecordFault::UnknownOpcode(op)));
                }
                let corner = (op >> 2) & 3;
                let spin = if op & 0x10 != 0 { Spin::Cw } else { Spin::Ccw };
                Record::EdgeRotation { face: c.id("rotation face", id_width(f), f)?, corner, spin }
            }
        };
        out.records.push(rec);
    }
    if !have_split || v != v_end || f != f_end {
        return Err(bad(out.records.len(), RecordFault::CountMismatch { quads: f, vertices: v }));
    }
    c.finish()?;
    out.transitions.push(out.records.len() as u32);
    Ok(())
}

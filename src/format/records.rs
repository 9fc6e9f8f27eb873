//! The records of a chunk (spec §8): their in-memory form and their bytes.
//!
//! A chunk holds whole *transitions* in refinement order. A transition takes level `n` to
//! level `n + 1`: an optional move batch, one split, then zero or more rotations.

use super::bytes::{id_width, put_id, put_svarint, put_varint, unzigzag, Cursor};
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

/// Appends the bytes of `r` (spec §8.1), with `v` vertices and `f` faces before it.
pub(crate) fn encode(out: &mut Vec<u8>, r: &Record, moves: &[Move], v: u32, f: u32) {
    match *r {
        Record::Moves { start, len } => {
            out.push(KIND_MOVES);
            let ms = &moves[start as usize..(start + len) as usize];
            put_varint(out, ms.len() as u64);
            let mut prev: i64 = -1;
            for m in ms {
                put_varint(out, (m.v as i64 - prev - 1) as u64);
                prev = m.v as i64;
                for a in m.delta {
                    put_svarint(out, a as i64);
                }
            }
        }
        Record::Split(s) => {
            out.push(
                KIND_SPLIT
                    | (s.mode as u8) << 2
                    | (s.form as u8) << 4
                    | (s.then_rotate as u8) << 6
                    | (s.side_exists as u8) << 7,
            );
            out.push(s.rot | s.parity << 2);
            put_id(out, s.k, id_width(v));
            if s.form != Form::Gap {
                put_varint(out, s.sel as u64);
            }
            for a in s.r.into_iter().chain(s.res) {
                put_svarint(out, a as i64);
            }
            if s.dangling() {
                for a in s.dres {
                    put_svarint(out, a as i64);
                }
            }
        }
        Record::VertexRotation { v: c } => {
            out.push(KIND_VERTEX_ROTATION);
            put_id(out, c, id_width(v));
        }
        Record::EdgeRotation { face, corner, spin } => {
            out.push(KIND_EDGE_ROTATION | corner << 2 | ((spin == Spin::Cw) as u8) << 4);
            put_id(out, face, id_width(f));
        }
    }
}

/// Parses a decompressed chunk that starts at `v` vertices and `f` faces and must end at
/// `v_end`, `f_end`; `chunk` and `offset` locate errors. No mesh is needed: ids are checked
/// against the counts only (the mesh checks the rest when the records are applied).
///
/// # Errors
/// Malformed bytes, ids out of range, a transition that does not start with moves or a
/// split, or counts that end elsewhere than declared.
pub(crate) fn parse(
    data: &[u8],
    chunk: u32,
    offset: u64,
    (mut v, mut f): (u32, u32),
    (v_end, f_end): (u32, u32),
    out: &mut Parsed,
) -> Result<(), DecodeError> {
    out.records.clear();
    out.moves.clear();
    out.transitions.clear();
    let mut c = Cursor::new(data, offset);
    let bad = |record: usize, fault| DecodeError {
        offset,
        kind: DecodeErrorKind::BadRecord { chunk, record: record as u32, fault },
    };
    // true once the current transition has its split
    let mut have_split = true;
    while c.remaining() > 0 {
        let i = out.records.len();
        let op = c.u8("opcode")?;
        let kind = op & 3;
        let rec = match kind {
            KIND_MOVES => {
                if op != KIND_MOVES || !have_split {
                    return Err(bad(i, RecordFault::UnknownOpcode(op)));
                }
                out.transitions.push(i as u32);
                have_split = false;
                let n = c.varint_max("move count", v as u64)? as usize;
                if n == 0 {
                    return Err(c.err(DecodeErrorKind::OutOfRange { what: "move count", value: 0, max: v as u64 }));
                }
                let start = out.moves.len() as u32;
                // four bytes or more each
                out.moves.reserve(n.min(c.remaining() / 4));
                let mut prev: i64 = -1;
                for _ in 0..n {
                    // the usual move (four short varints, a gap within the count) at once
                    if let Some(([gap, x, y, z], len)) = c.peek_short_varints::<4>() {
                        let id = prev + 1 + gap as i64;
                        if id < v as i64 {
                            c.skip(len);
                            prev = id;
                            // below 2^14: exact in i32
                            let delta = [unzigzag(x) as i32, unzigzag(y) as i32, unzigzag(z) as i32];
                            out.moves.push(Move { v: id as u32, delta });
                            continue;
                        }
                    }
                    let gap = c.varint_max("move vertex gap", v as u64)? as i64;
                    let id = prev + 1 + gap;
                    if id >= v as i64 {
                        return Err(bad(
                            i,
                            RecordFault::NoSuchVertex { vertex: id.min(u32::MAX as i64) as u32, count: v },
                        ));
                    }
                    prev = id;
                    let delta = [c.svarint("move dx")?, c.svarint("move dy")?, c.svarint("move dz")?];
                    out.moves.push(Move { v: id as u32, delta });
                }
                Record::Moves { start, len: n as u32 }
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
                let b = c.u8("split flags")?;
                if b >> 5 != 0 || (mode != PosMode::Mid && b >> 2 != 0) {
                    return Err(c.err(DecodeErrorKind::Reserved { what: "split flags", value: b as u64 }));
                }
                let k = c.id("split vertex", id_width(v), v)?;
                let sel = if form == Form::Gap { 0 } else { c.varint_max("split selector", u32::MAX as u64)? as u32 };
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
                if let Some((x, len)) = c.peek_short_varints::<6>() {
                    // below 2^14: exact in i32
                    c.skip(len);
                    s.r = [unzigzag(x[0]) as i32, unzigzag(x[1]) as i32, unzigzag(x[2]) as i32];
                    s.res = [unzigzag(x[3]) as i32, unzigzag(x[4]) as i32, unzigzag(x[5]) as i32];
                } else {
                    for a in 0..3 {
                        s.r[a] = c.svarint("split coarse offset")?;
                    }
                    for a in 0..3 {
                        s.res[a] = c.svarint("split residual")?;
                    }
                }
                if s.dangling() {
                    for a in 0..3 {
                        s.dres[a] = c.svarint("dangling residual")?;
                    }
                }
                let add = 1 + s.dangling() as u32;
                if v.checked_add(add).is_none_or(|x| x > v_end) || f >= f_end {
                    return Err(bad(i, RecordFault::CountMismatch { quads: f + 1, vertices: v.saturating_add(add) }));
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
    out.transitions.push(out.records.len() as u32);
    Ok(())
}

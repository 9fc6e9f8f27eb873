//! Version 2 chunks (spec §8.7, §10): the fields of a chunk's records in separate
//! *streams*, one per kind of field, each its own zstd frame or stored as it is.
//!
//! Version 1 wrote each record's bytes one after the other, so zstd saw vertex ids,
//! residuals, offsets and counts interleaved and coded them with one set of statistics.
//! Grouped by kind, each stream gets its own: bunny at tolerance 0.2, 583 KB as one
//! interleaved frame per chunk against 472 KB in streams, both with the near-vertex move
//! ids of spec §8.2 (681 KB in version 1, without them).

use super::bytes::{id_below, id_width, put_svarint, put_varint, zigzag, Cursor};
use super::error::{DecodeError, DecodeErrorKind, RecordFault};
use super::mesh::{NEAR, NEAR_MAX};
use super::records::{far_moves, Fields, Form, Move, Record, Spin, Split, MOVE_OFFSET};
use super::records::{KIND_EDGE_ROTATION, KIND_MOVES, KIND_SPLIT, KIND_VERTEX_ROTATION};

/// The streams of a version 2 chunk, in their order in the chunk (spec §8.7).
pub(crate) const STREAMS: usize = 14;
const OPS: usize = 0;
const FLAGS: usize = 1;
const ID_LO: usize = 2;
const ID_HI: usize = 3;
const SEL: usize = 4;
const COARSE: usize = 5;
const RES_LO: usize = 6;
const RES_HI: usize = 7;
const DANGLING: usize = 8;
const COUNTS: usize = 9;
const NEAR_GAPS: usize = 10;
const FAR_GAPS: usize = 11;
const NEAR_DELTAS: usize = 12;
const FAR_DELTAS: usize = 13;

/// The names of a version 2 chunk's streams, in their order (spec §8.7), for errors and
/// size reports (`Lod::stream_sizes`, `quadlod info`).
pub const NAMES: [&str; STREAMS] = [
    "ops",
    "split flags",
    "id low bytes",
    "id high bytes",
    "selectors",
    "coarse offsets",
    "residual low bytes",
    "residual high parts",
    "dangling residuals",
    "move counts",
    "near move gaps",
    "far move gaps",
    "near move offsets",
    "far move offsets",
];

/// A chunk's streams as the writer fills them.
#[derive(Debug, Default)]
pub(crate) struct Streams {
    s: [Vec<u8>; STREAMS],
}

impl Streams {
    /// Appends record `r` with `v` vertices and `f` faces before it. A move batch's
    /// `moves` carry vertex ids; those in `near` (the list of `LevelMesh::near` at the
    /// batch's split) are written as their index there.
    pub fn encode(&mut self, r: &Record, moves: &[Move], near: &[u32], v: u32, f: u32) {
        let s = &mut self.s;
        match *r {
            Record::Moves { start, len, .. } => {
                s[OPS].push(KIND_MOVES);
                let ms = &moves[start as usize..(start + len) as usize];
                // near ones by index, the others (ids ascending: the caller's order) by id
                let (mut nears, mut fars) = (Vec::new(), Vec::new());
                for m in ms {
                    match near.iter().position(|&x| x == m.v) {
                        Some(i) => nears.push((i, m)),
                        None => fars.push(m),
                    }
                }
                nears.sort_unstable_by_key(|x| x.0);
                put_varint(&mut s[COUNTS], ms.len() as u64);
                put_varint(&mut s[COUNTS], nears.len() as u64);
                let mut prev: i64 = -1;
                for (i, m) in nears {
                    put_varint(&mut s[NEAR_GAPS], (i as i64 - prev - 1) as u64);
                    prev = i as i64;
                    m.delta.iter().for_each(|&a| put_svarint(&mut s[NEAR_DELTAS], a as i64));
                }
                let mut prev: i64 = -1;
                for m in fars {
                    put_varint(&mut s[FAR_GAPS], (m.v as i64 - prev - 1) as u64);
                    prev = m.v as i64;
                    m.delta.iter().for_each(|&a| put_svarint(&mut s[FAR_DELTAS], a as i64));
                }
            }
            Record::Split(sp) => {
                s[OPS].push(
                    KIND_SPLIT
                        | (sp.mode as u8) << 2
                        | (sp.form as u8) << 4
                        | (sp.then_rotate as u8) << 6
                        | (sp.side_exists as u8) << 7,
                );
                s[FLAGS].push(sp.rot | sp.parity << 2);
                self.id(sp.k, v);
                let s = &mut self.s;
                if sp.form != Form::Gap {
                    put_varint(&mut s[SEL], sp.sel as u64);
                }
                sp.r.iter().for_each(|&a| put_svarint(&mut s[COARSE], a as i64));
                for a in sp.res {
                    let z = zigzag(a as i64);
                    s[RES_LO].push(z as u8);
                    put_varint(&mut s[RES_HI], z >> 8);
                }
                if sp.dangling() {
                    sp.dres.iter().for_each(|&a| put_svarint(&mut s[DANGLING], a as i64));
                }
            }
            Record::VertexRotation { v: c } => {
                s[OPS].push(KIND_VERTEX_ROTATION);
                self.id(c, v);
            }
            Record::EdgeRotation { face, corner, spin } => {
                s[OPS].push(KIND_EDGE_ROTATION | corner << 2 | ((spin == Spin::Cw) as u8) << 4);
                self.id(face, f);
            }
        }
    }

    /// An id below `count`: its low byte, then its other `id_width(count) - 1` bytes.
    fn id(&mut self, id: u32, count: u32) {
        let b = id.to_le_bytes();
        self.s[ID_LO].push(b[0]);
        self.s[ID_HI].extend_from_slice(&b[1..id_width(count)]);
    }

    /// Bytes of all streams.
    pub fn raw_len(&self) -> usize {
        self.s.iter().map(Vec::len).sum()
    }

    /// The chunk's bytes (spec §10): the table of stream lengths, then each non-empty
    /// stream, as a zstd frame where that is shorter; the streams are left empty.
    pub fn take_chunk(&mut self, level: i32) -> std::io::Result<Vec<u8>> {
        // a stream that zstd does not make smaller is stored as it is (the streams are
        // compressed in parallel, each alone: the same bytes for any thread count)
        use rayon::prelude::*;
        let frames: Vec<Vec<u8>> = self
            .s
            .par_iter()
            .map(|s| zstd::bulk::compress(s, level).map(|z| if z.len() < s.len() { z } else { s.clone() }))
            .collect::<std::io::Result<_>>()?;
        let mut out = Vec::new();
        for (s, z) in self.s.iter().zip(&frames) {
            put_varint(&mut out, s.len() as u64);
            put_varint(&mut out, z.len() as u64);
        }
        frames.iter().for_each(|z| out.extend_from_slice(z));
        self.s.iter_mut().for_each(Vec::clear);
        Ok(out)
    }
}

/// Where each stream's frame lies in a version 2 chunk's bytes `src` (at file offset
/// `at`), and its decompressed length (equal to the frame's: stored as it is); checks
/// that the lengths add up to the chunk's (`decompressed_len` of its index entry).
pub(crate) fn frames(
    src: &[u8],
    decompressed_len: u32,
    at: u64,
) -> Result<[(usize, usize, u32); STREAMS], DecodeError> {
    let mut c = Cursor::new(src, at);
    let mut lens = [(0u64, 0u64); STREAMS];
    for l in &mut lens {
        l.0 = c.varint_max("stream length", decompressed_len as u64)?;
        // a frame is shorter than its stream; one as long is the stream stored as it is
        l.1 = c.varint_max("stream frame length", l.0)?;
    }
    let raw: u64 = lens.iter().map(|l| l.0).sum();
    if raw != decompressed_len as u64 {
        return Err(c.err(DecodeErrorKind::Mismatch {
            what: "chunk stream lengths",
            found: raw,
            expected: decompressed_len as u64,
        }));
    }
    let mut pos = src.len() - c.remaining();
    let mut out = [(0usize, 0usize, 0u32); STREAMS];
    for (o, &(n, z)) in out.iter_mut().zip(&lens) {
        // each frame length is at most the chunk's, so the sum cannot overflow
        let end = pos + z as usize;
        if end > src.len() {
            return Err(c.err(DecodeErrorKind::Truncated {
                what: "chunk stream frames",
                needed: end as u64,
                left: src.len() as u64,
            }));
        }
        *o = (pos, end, n as u32);
        pos = end;
    }
    if pos != src.len() {
        return Err(c.err(DecodeErrorKind::TrailingBytes { what: "chunk", count: (src.len() - pos) as u64 }));
    }
    Ok(out)
}

/// A version 2 chunk's fields: a cursor per stream over the decompressed streams.
pub(crate) struct V2Fields<'a> {
    c: [Cursor<'a>; STREAMS],
}

impl<'a> V2Fields<'a> {
    /// The streams of `data` (the decompressed streams one after the other, of the
    /// `lens` of [`frames`]); errors are reported at file offset `at`.
    pub fn new(data: &'a [u8], lens: &[(usize, usize, u32); STREAMS], at: u64) -> Self {
        let mut pos = 0usize;
        V2Fields {
            c: std::array::from_fn(|i| {
                let n = lens[i].2 as usize;
                let c = Cursor::new(&data[pos..pos + n], at);
                pos += n;
                c
            }),
        }
    }
}

impl Fields for V2Fields<'_> {
    #[inline]
    fn op(&mut self) -> Result<Option<u8>, DecodeError> {
        if self.c[OPS].remaining() == 0 {
            return Ok(None);
        }
        self.c[OPS].u8("opcode").map(Some)
    }

    fn split_flags(&mut self) -> Result<u8, DecodeError> {
        self.c[FLAGS].u8("split flags")
    }

    #[inline]
    fn id(&mut self, what: &'static str, width: usize, count: u32) -> Result<u32, DecodeError> {
        let lo = self.c[ID_LO].u8(what)?;
        let hi = &mut self.c[ID_HI];
        let at = hi.offset();
        let mut b = [lo, 0, 0, 0];
        b[1..width].copy_from_slice(hi.bytes(width - 1, what)?);
        id_below(u32::from_le_bytes(b), count, what, at)
    }

    fn sel(&mut self) -> Result<u32, DecodeError> {
        Ok(self.c[SEL].varint_max("split selector", u32::MAX as u64)? as u32)
    }

    #[inline]
    fn positions(&mut self, s: &mut Split) -> Result<(), DecodeError> {
        s.r = self.c[COARSE].svarints(["split coarse offset"; 3])?;
        for a in 0..3 {
            let lo = self.c[RES_LO].u8("split residual")? as u64;
            let hi = self.c[RES_HI].varint_max("split residual", u32::MAX as u64 >> 8)?;
            // a zig-zag code below 2^32: in i32
            s.res[a] = super::bytes::unzigzag(hi << 8 | lo) as i32;
        }
        Ok(())
    }

    fn dres(&mut self) -> Result<[i32; 3], DecodeError> {
        self.c[DANGLING].svarints(["dangling residual"; 3])
    }

    fn batch(
        &mut self,
        v: u32,
        out: &mut Vec<Move>,
        bad: &dyn Fn(RecordFault) -> DecodeError,
    ) -> Result<u32, DecodeError> {
        let [.., counts, near, far, near_d, far_d] = &mut self.c;
        let n = counts.varint_max("move count", v as u64)?;
        if n == 0 {
            return Err(counts.err(DecodeErrorKind::OutOfRange { what: "move count", value: 0, max: v as u64 }));
        }
        let m = counts.varint_max("near move count", n)? as usize;
        // one byte or more each in its gap stream
        out.reserve((n as usize).min(near.remaining() + far.remaining()));
        let mut prev: i64 = -1;
        for _ in 0..m {
            let at = near.offset();
            let idx = prev + 1 + near.varint_max("near move gap", NEAR_MAX as u64)? as i64;
            if idx >= NEAR_MAX as i64 {
                let kind = DecodeErrorKind::OutOfRange {
                    what: "near move index",
                    value: idx as u64,
                    max: NEAR_MAX as u64 - 1,
                };
                return Err(DecodeError { offset: at, kind });
            }
            prev = idx;
            let delta = near_d.svarints(MOVE_OFFSET)?;
            out.push(Move { v: NEAR | idx as u32, delta });
        }
        far_moves(far, Some(far_d), n as usize - m, v, out, bad)?;
        Ok(n as u32)
    }

    fn finish(&self) -> Result<(), DecodeError> {
        for (c, name) in self.c.iter().zip(NAMES) {
            if c.remaining() > 0 {
                return Err(c.err(DecodeErrorKind::TrailingBytes { what: name, count: c.remaining() as u64 }));
            }
        }
        Ok(())
    }

    fn err(&self, kind: DecodeErrorKind) -> DecodeError {
        self.c[OPS].err(kind)
    }
}

//! Reading the container of a `.qlod` file (spec §4-§7, §10-§12) from a complete file or
//! from a growing prefix of one.

use crate::format::header::{
    chunks_len, parse_index, parse_levels, ChunkEntry, DecodeLimits, Header, SectionHeader, SECTION_CHUNKS,
    SECTION_HEADER_LEN, SECTION_INDEX, SECTION_LEVELS, SECTION_OPTIONAL,
};
use crate::format::mesh::LevelMesh;
use crate::format::{crc32, DecodeError, DecodeErrorKind};

/// How far a scan got.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scan {
    /// The header, once read.
    pub header: Option<Header>,
    /// Offset of the next unread section header.
    pub pos: u64,
    /// Known sections seen so far (1 = index ... 4 = chunks).
    pub seen: u32,
    /// The chunk index.
    pub index: Vec<ChunkEntry>,
    /// The level table.
    pub levels: Vec<(u32, f32)>,
    /// The base mesh, once decoded.
    pub base: Option<LevelMesh>,
    /// File offset of the chunk payload.
    pub chunks_at: u64,
    /// End of the chunk payload.
    pub chunks_end: u64,
    /// True once every section has been read and the data ends right after the last one.
    pub complete: bool,
}

fn err(offset: u64, kind: DecodeErrorKind) -> DecodeError {
    DecodeError { offset, kind }
}

impl Scan {
    /// Advances over `data` (a prefix of the file, or all of it when `whole`). Waits (returns
    /// `Ok`) when a section is incomplete and `!whole`.
    ///
    /// # Errors
    /// Anything wrong in the bytes seen; with `whole`, also truncation and trailing bytes.
    pub fn advance(&mut self, data: &[u8], whole: bool, limits: &DecodeLimits) -> Result<(), DecodeError> {
        let len = data.len() as u64;
        let h = match self.header {
            Some(h) => h,
            None => {
                if !whole
                    && (data.len() < 12
                        || data.len() < u32::from_le_bytes([data[8], data[9], data[10], data[11]]) as usize)
                {
                    // a short prefix: still check what is there
                    if data.len() >= 4 && data[..4] != crate::format::MAGIC {
                        return Header::parse(data, limits).map(|_| ());
                    }
                    return Ok(());
                }
                let (h, hl) = Header::parse(data, limits)?;
                self.header = Some(h);
                self.pos = hl as u64;
                h
            }
        };
        loop {
            if self.pos > len {
                // a stream saw the chunk section's header and waits for its payload
                if whole {
                    return Err(err(
                        len,
                        DecodeErrorKind::Truncated {
                            what: "chunks",
                            needed: self.chunks_end - self.chunks_at,
                            left: len.saturating_sub(self.chunks_at),
                        },
                    ));
                }
                return Ok(());
            }
            if self.seen == 4 && self.pos == len && whole {
                self.complete = true;
                return Ok(());
            }
            if self.pos + SECTION_HEADER_LEN as u64 > len {
                if whole {
                    if self.seen == 4 {
                        return Err(err(
                            self.pos,
                            DecodeErrorKind::TrailingBytes { what: "after the last section", count: len - self.pos },
                        ));
                    }
                    return Err(err(
                        self.pos,
                        DecodeErrorKind::Truncated {
                            what: "section header",
                            needed: SECTION_HEADER_LEN as u64,
                            left: len - self.pos,
                        },
                    ));
                }
                return Ok(());
            }
            let at = self.pos;
            let sh = SectionHeader::parse(&data[at as usize..], at)?;
            let body = at + SECTION_HEADER_LEN as u64;
            let end = body.checked_add(sh.len).ok_or_else(|| {
                err(at + 8, DecodeErrorKind::OutOfRange { what: "section length", value: sh.len, max: u64::MAX - body })
            })?;
            let known = (SECTION_INDEX..=SECTION_CHUNKS).contains(&sh.kind);
            if !known {
                if sh.flags & SECTION_OPTIONAL == 0 {
                    return Err(err(
                        at,
                        DecodeErrorKind::BadSection { kind: sh.kind, problem: "unknown and not optional" },
                    ));
                }
                if end > len {
                    if whole {
                        return Err(err(
                            body,
                            DecodeErrorKind::Truncated { what: "optional section", needed: sh.len, left: len - body },
                        ));
                    }
                    return Ok(());
                }
                self.pos = end;
                continue;
            }
            if sh.kind != self.seen + 1 {
                return Err(err(
                    at,
                    DecodeErrorKind::BadSection { kind: sh.kind, problem: "repeated or out of order" },
                ));
            }
            if sh.flags != 0 {
                return Err(err(
                    at + 4,
                    DecodeErrorKind::Reserved { what: "required section flags", value: sh.flags as u64 },
                ));
            }
            if sh.kind == SECTION_CHUNKS {
                let want = chunks_len(&self.index);
                if sh.len != want || sh.crc != 0 {
                    return Err(err(
                        at + 8,
                        DecodeErrorKind::Mismatch { what: "chunk section length", found: sh.len, expected: want },
                    ));
                }
                self.chunks_at = body;
                self.chunks_end = end;
                self.seen = 4;
                if end > len {
                    if whole {
                        return Err(err(
                            len,
                            DecodeErrorKind::Truncated { what: "chunks", needed: sh.len, left: len - body },
                        ));
                    }
                    // chunks arrive as they come; the stream checks them one by one
                    self.pos = end;
                    return Ok(());
                }
                self.pos = end;
                continue;
            }
            // index, levels and base must be read whole; bound them before waiting for them
            let cap = match sh.kind {
                SECTION_INDEX => (h.chunk_count as u64) * crate::format::header::INDEX_ENTRY_LEN as u64,
                SECTION_LEVELS => 4 + 8 * (h.quads_full as u64 - h.quads_base as u64 + 1),
                _ => 4 + limits.max_chunk_bytes as u64 + 64,
            };
            if sh.len > cap {
                return Err(err(
                    at + 8,
                    DecodeErrorKind::OutOfRange { what: "section length", value: sh.len, max: cap },
                ));
            }
            if end > len {
                if whole {
                    return Err(err(
                        len,
                        DecodeErrorKind::Truncated { what: "section", needed: sh.len, left: len - body },
                    ));
                }
                return Ok(());
            }
            let payload = &data[body as usize..end as usize];
            let found = crc32(payload);
            if found != sh.crc {
                return Err(err(
                    at + 16,
                    DecodeErrorKind::ChecksumMismatch { what: format!("section {}", sh.kind), found, expected: sh.crc },
                ));
            }
            match sh.kind {
                SECTION_INDEX => self.index = parse_index(payload, body, &h, limits)?,
                SECTION_LEVELS => self.levels = parse_levels(payload, body, &h)?,
                _ => self.base = Some(decode_base(payload, body, &h, limits)?),
            }
            self.seen = sh.kind;
            self.pos = end;
        }
    }
}

/// Decompresses and decodes the base section.
fn decode_base(payload: &[u8], at: u64, h: &Header, limits: &DecodeLimits) -> Result<LevelMesh, DecodeError> {
    if payload.len() < 4 {
        return Err(err(at, DecodeErrorKind::Truncated { what: "base length", needed: 4, left: payload.len() as u64 }));
    }
    let n = u32::from_le_bytes([payload[0], payload[1], payload[2], payload[3]]);
    // a corner takes at most 5 bytes and a new vertex 15 more
    let cap = (4 * h.quads_base as u64 * 5 + 15 * h.vertices_base as u64).min(limits.max_chunk_bytes as u64);
    if n as u64 > cap {
        return Err(err(
            at,
            DecodeErrorKind::OutOfRange { what: "base decompressed length", value: n as u64, max: cap },
        ));
    }
    // and at least 1 byte, so the mesh reserved for the counts is bounded by the bytes
    // that really describe it (spec §7.2)
    let least = 4 * h.quads_base as u64 + 3 * h.vertices_base as u64;
    if (n as u64) < least {
        return Err(err(
            at,
            DecodeErrorKind::Mismatch { what: "base decompressed length (minimum)", found: n as u64, expected: least },
        ));
    }
    let mut raw = Vec::new();
    let mut d = zstd::bulk::Decompressor::new().map_err(|e| {
        err(at, DecodeErrorKind::Decompress { what: "base mesh".into(), expected: n as u64, detail: e.to_string() })
    })?;
    decompress(&mut d, &payload[4..], n, &mut raw, &"base mesh", at + 4)?;
    let mut m = LevelMesh::new(h.quant.bits);
    crate::format::base::decode_pub(&raw, at + 4, h.quads_base, h.vertices_base, &mut m)?;
    Ok(m)
}

/// Decompresses one zstd frame of exactly `n` bytes into `out`.
pub(crate) fn decompress(
    d: &mut zstd::bulk::Decompressor<'static>,
    src: &[u8],
    n: u32,
    out: &mut Vec<u8>,
    what: &dyn std::fmt::Display,
    at: u64,
) -> Result<(), DecodeError> {
    check_frame(src, n, what, at)?;
    out.clear();
    out.reserve_exact(n as usize);
    let got = d.decompress_to_buffer(src, out).map_err(|e| frame_error(n, what, at, e.to_string()))?;
    if got != n as usize {
        return Err(frame_error(n, what, at, format!("got {got} bytes")));
    }
    Ok(())
}

/// [`decompress`] into `out`, whose length is the frame's expected size.
pub(crate) fn decompress_into(
    d: &mut zstd::bulk::Decompressor<'static>,
    src: &[u8],
    out: &mut [u8],
    what: &dyn std::fmt::Display,
    at: u64,
) -> Result<(), DecodeError> {
    let n = out.len() as u32;
    check_frame(src, n, what, at)?;
    let got = d.decompress_to_buffer(src, out).map_err(|e| frame_error(n, what, at, e.to_string()))?;
    if got != n as usize {
        return Err(frame_error(n, what, at, format!("got {got} bytes")));
    }
    Ok(())
}

fn frame_error(n: u32, what: &dyn std::fmt::Display, at: u64, detail: String) -> DecodeError {
    err(at, DecodeErrorKind::Decompress { what: what.to_string(), expected: n as u64, detail })
}

/// `src` is exactly one zstd frame, and declares no other size than `n` (spec §3.7).
fn check_frame(src: &[u8], n: u32, what: &dyn std::fmt::Display, at: u64) -> Result<(), DecodeError> {
    let bad = |detail: String| frame_error(n, what, at, detail);
    match zstd::zstd_safe::find_frame_compressed_size(src) {
        Ok(len) if len == src.len() => {}
        Ok(len) => return Err(bad(format!("frame is {len} of {} bytes", src.len()))),
        Err(code) => return Err(bad(zstd::zstd_safe::get_error_name(code).to_string())),
    }
    // a frame that declares its size must declare the expected one: refused before a
    // buffer of the size the index claims is reserved (spec §3.7)
    match zstd::zstd_safe::get_frame_content_size(src) {
        Ok(Some(size)) if size != n as u64 => Err(bad(format!("the frame declares {size} bytes"))),
        Ok(_) => Ok(()),
        Err(_) => Err(bad("no valid frame header".into())),
    }
}

//! The file header, the section framing, the chunk index and the level table
//! (spec §4, §5, §10, §11).

use super::bytes::{crc32, Cursor};
use super::error::{DecodeError, DecodeErrorKind};
use super::quant::Quant;

/// The first four bytes of every `.qlod` file.
pub const MAGIC: [u8; 4] = *b"QLOD";
/// The format's major version this crate writes; it reads this one and version 1 (whose
/// chunks hold their records' bytes one after the other, spec §10).
pub const VERSION_MAJOR: u16 = 2;
/// The oldest major version this crate reads.
pub const VERSION_MAJOR_OLDEST: u16 = 1;
/// The minor version this crate writes.
pub const VERSION_MINOR: u16 = 0;
/// Header bytes in version 1.0 (a later minor version may append fields; readers skip them).
pub const HEADER_LEN: u32 = 84;
/// Bytes of a section header.
pub const SECTION_HEADER_LEN: usize = 24;
/// Bytes of a chunk index entry.
pub const INDEX_ENTRY_LEN: usize = 36;

/// Section kinds (spec §4).
pub const SECTION_INDEX: u32 = 1;
/// See [`SECTION_INDEX`].
pub const SECTION_LEVELS: u32 = 2;
/// See [`SECTION_INDEX`].
pub const SECTION_BASE: u32 = 3;
/// See [`SECTION_INDEX`].
pub const SECTION_CHUNKS: u32 = 4;
/// Section flag: a reader that does not know the kind skips the section.
pub const SECTION_OPTIONAL: u32 = 1;

/// Recomputes every checksum of a possibly damaged file `b` as far as its structure
/// allows: the header's, each chunk's in the index, and each section's (the chunks section
/// has none of its own). For tests and fuzzing, so that mutations get past the checksums to
/// the code behind them; a valid file is left as it is.
#[doc(hidden)]
pub fn reseal_checksums(b: &mut [u8]) {
    let le32 = |b: &[u8], at: usize| u32::from_le_bytes(b[at..at + 4].try_into().unwrap());
    let put32 = |b: &mut [u8], at: usize, v: u32| b[at..at + 4].copy_from_slice(&v.to_le_bytes());
    let crc_at = HEADER_LEN as usize - 4;
    if b.len() >= HEADER_LEN as usize {
        let c = crc32(&b[..crc_at]);
        put32(b, crc_at, c);
    }
    if b.len() < 12 {
        return;
    }
    // (section header offset, kind, payload start, payload end)
    let mut at = (le32(b, 8) as usize).max(HEADER_LEN as usize);
    let mut secs = Vec::new();
    while at.checked_add(SECTION_HEADER_LEN).is_some_and(|e| e <= b.len()) {
        let kind = le32(b, at);
        let len = u64::from_le_bytes(b[at + 8..at + 16].try_into().unwrap());
        let start = at + SECTION_HEADER_LEN;
        let Some(end) = (start as u64).checked_add(len).filter(|&e| e <= b.len() as u64) else { break };
        secs.push((at, kind, start, end as usize));
        at = end as usize;
    }
    let chunks = secs.iter().find(|s| s.1 == SECTION_CHUNKS).map(|s| (s.2, s.3));
    if let (Some(&(_, _, ia, ie)), Some((ca, ce))) = (secs.iter().find(|s| s.1 == SECTION_INDEX), chunks) {
        for e in (ia..ie).step_by(INDEX_ENTRY_LEN).filter(|e| e + INDEX_ENTRY_LEN <= ie) {
            let off = u64::from_le_bytes(b[e..e + 8].try_into().unwrap());
            let len = le32(b, e + 8) as u64;
            if let Some(end) = off.checked_add(len).filter(|&x| x <= (ce - ca) as u64) {
                let c = crc32(&b[ca + off as usize..ca + end as usize]);
                put32(b, e + INDEX_ENTRY_LEN - 4, c);
            }
        }
    }
    for &(sh, kind, a, e) in &secs {
        if kind != SECTION_CHUNKS {
            let c = crc32(&b[a..e]);
            put32(b, sh + 16, c);
        }
    }
}

/// Bounds a reader enforces before it allocates or works (spec §12.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DecodeLimits {
    /// Most vertices at the full level. Default 2^25.
    pub max_vertices: u32,
    /// Most quads at the full level. Default 2^25.
    pub max_quads: u32,
    /// Most decompressed bytes of one chunk or of the base mesh. Default 2^28.
    pub max_chunk_bytes: u32,
    /// Most chunks. Default 2^20.
    pub max_chunks: u32,
}

impl Default for DecodeLimits {
    fn default() -> Self {
        DecodeLimits { max_vertices: 1 << 25, max_quads: 1 << 25, max_chunk_bytes: 1 << 28, max_chunks: 1 << 20 }
    }
}

/// The fixed header (spec §5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// Major version of the file (1 or 2).
    pub version_major: u16,
    /// Minor version of the file.
    pub version_minor: u16,
    /// Quantization grid.
    pub quant: Quant,
    /// Quads of the base (coarsest) level.
    pub quads_base: u32,
    /// Vertices of the base level.
    pub vertices_base: u32,
    /// Quads of the full level.
    pub quads_full: u32,
    /// Vertices of the full level.
    pub vertices_full: u32,
    /// Number of record chunks.
    pub chunk_count: u32,
    /// Coarse step at the full level, in grid steps (spec §8.4).
    pub step_full: u32,
    /// Tolerance the file was baked with, as a fraction of `mu(n)` (informative).
    pub tolerance_rel_mu: f32,
}

impl Header {
    /// The 84 header bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(HEADER_LEN as usize);
        b.extend_from_slice(&MAGIC);
        b.extend_from_slice(&self.version_major.to_le_bytes());
        b.extend_from_slice(&self.version_minor.to_le_bytes());
        b.extend_from_slice(&HEADER_LEN.to_le_bytes());
        b.extend_from_slice(&0u32.to_le_bytes()); // flags
        b.extend_from_slice(&[self.quant.bits, 0, 0, 0]);
        for v in
            [self.quads_base, self.vertices_base, self.quads_full, self.vertices_full, self.chunk_count, self.step_full]
        {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&self.tolerance_rel_mu.to_le_bytes());
        for o in self.quant.origin {
            b.extend_from_slice(&o.to_le_bytes());
        }
        b.extend_from_slice(&self.quant.cell.to_le_bytes());
        let c = crc32(&b);
        b.extend_from_slice(&c.to_le_bytes());
        b
    }

    /// Parses and checks a header; returns it and its length.
    ///
    /// # Errors
    /// Truncation, bad magic, unsupported version, reserved bits, bad checksum, counts that
    /// are inconsistent or exceed `limits`.
    pub fn parse(data: &[u8], limits: &DecodeLimits) -> Result<(Header, usize), DecodeError> {
        let mut c = Cursor::new(data, 0);
        let magic = c.bytes(4, "magic")?;
        if magic != MAGIC {
            let mut found = [0; 4];
            found.copy_from_slice(magic);
            return Err(DecodeError { offset: 0, kind: DecodeErrorKind::BadMagic { found } });
        }
        let major = c.u16("version_major")?;
        let minor = c.u16("version_minor")?;
        if !(VERSION_MAJOR_OLDEST..=VERSION_MAJOR).contains(&major) {
            return Err(DecodeError {
                offset: 4,
                kind: DecodeErrorKind::UnsupportedVersion { major, minor, supported: VERSION_MAJOR },
            });
        }
        let header_len = c.u32("header_len")?;
        if !(HEADER_LEN..=1 << 16).contains(&header_len) {
            return Err(DecodeError {
                offset: 8,
                kind: DecodeErrorKind::OutOfRange { what: "header_len", value: header_len as u64, max: 1 << 16 },
            });
        }
        if data.len() < header_len as usize {
            return Err(DecodeError {
                offset: data.len() as u64,
                kind: DecodeErrorKind::Truncated { what: "header", needed: header_len as u64, left: data.len() as u64 },
            });
        }
        let flags = c.u32("flags")?;
        if flags != 0 {
            return Err(DecodeError {
                offset: 12,
                kind: DecodeErrorKind::Reserved { what: "flags", value: flags as u64 },
            });
        }
        let bits = c.u8("bits_per_axis")?;
        if !(1..=24).contains(&bits) {
            return Err(DecodeError {
                offset: 16,
                kind: DecodeErrorKind::OutOfRange { what: "bits_per_axis", value: bits as u64, max: 24 },
            });
        }
        let reserved = c.bytes(3, "reserved")?;
        if reserved != [0, 0, 0] {
            return Err(DecodeError {
                offset: 17,
                kind: DecodeErrorKind::Reserved { what: "header reserved", value: 1 },
            });
        }
        let mut u = [0u32; 6];
        for (x, what) in
            u.iter_mut().zip(["quads_base", "vertices_base", "quads_full", "vertices_full", "chunk_count", "step_full"])
        {
            *x = c.u32(what)?;
        }
        let [quads_base, vertices_base, quads_full, vertices_full, chunk_count, step_full] = u;
        let tolerance_rel_mu = c.f32("tolerance_rel_mu")?;
        let origin = [c.f64("origin_x")?, c.f64("origin_y")?, c.f64("origin_z")?];
        let cell = c.f64("cell")?;
        let crc_at = c.offset();
        let crc = c.u32("header_crc32")?;
        let found = crc32(&data[..crc_at as usize]);
        if found != crc {
            return Err(DecodeError {
                offset: crc_at,
                kind: DecodeErrorKind::ChecksumMismatch { what: "header".into(), found, expected: crc },
            });
        }
        let lim = |offset, what, value: u32, limit: u32| {
            if value > limit {
                Err(DecodeError {
                    offset,
                    kind: DecodeErrorKind::LimitExceeded { what, value: value as u64, limit: limit as u64 },
                })
            } else {
                Ok(())
            }
        };
        lim(28, "quads_full", quads_full, limits.max_quads)?;
        lim(32, "vertices_full", vertices_full, limits.max_vertices)?;
        lim(36, "chunk_count", chunk_count, limits.max_chunks)?;
        let invalid = |offset, what, value: String, rule: String| {
            Err(DecodeError { offset, kind: DecodeErrorKind::Invalid { what, value, rule } })
        };
        if quads_base == 0 || quads_base > quads_full {
            return invalid(20, "quads_base", quads_base.to_string(), format!("in 1..={quads_full} (quads_full)"));
        }
        if vertices_full < 4 {
            return invalid(
                32,
                "vertices_full",
                vertices_full.to_string(),
                ">= 4 (a base mesh has at least 4 vertices)".into(),
            );
        }
        if vertices_base < 4 || vertices_base > vertices_full || vertices_base > 4 * quads_base {
            let max = vertices_full.min(quads_base.saturating_mul(4));
            return invalid(
                24,
                "vertices_base",
                vertices_base.to_string(),
                format!("in 4..={max} (at most vertices_full and 4 * quads_base)"),
            );
        }
        // each level adds one quad and one or two vertices
        let steps = quads_full - quads_base;
        let added = vertices_full - vertices_base;
        if added < steps || added as u64 > 2 * steps as u64 {
            let (lo, hi) = (vertices_base as u64 + steps as u64, vertices_base as u64 + 2 * steps as u64);
            return invalid(
                32,
                "vertices_full",
                vertices_full.to_string(),
                format!("in {lo}..={hi} (one or two vertices per level past the base)"),
            );
        }
        if chunk_count > steps || (steps > 0 && chunk_count == 0) {
            let lo = (steps > 0) as u32;
            return invalid(
                36,
                "chunk_count",
                chunk_count.to_string(),
                format!("in {lo}..={steps} (at most one chunk per level past the base)"),
            );
        }
        if step_full == 0 || step_full > 1 << 30 {
            return invalid(40, "step_full", step_full.to_string(), "in 1..=2^30".into());
        }
        if tolerance_rel_mu < 0.0 {
            return invalid(44, "tolerance_rel_mu", tolerance_rel_mu.to_string(), ">= 0".into());
        }
        if cell.is_nan() || cell <= 0.0 {
            return invalid(72, "cell", cell.to_string(), "> 0".into());
        }
        // every grid point must have a finite position in f64 and in f32 (spec §6)
        let quant = Quant { origin, cell, bits };
        if let Some((a, ..)) = quant.non_finite_axis() {
            return Err(DecodeError {
                offset: 48 + 8 * a as u64,
                kind: DecodeErrorKind::NotFinite { what: "grid extent (origin + (2^bits - 1) * cell, as f32)" },
            });
        }
        let h = Header {
            version_major: major,
            version_minor: minor,
            quant,
            quads_base,
            vertices_base,
            quads_full,
            vertices_full,
            chunk_count,
            step_full,
            tolerance_rel_mu,
        };
        Ok((h, header_len as usize))
    }
}

/// A section header (spec §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SectionHeader {
    /// Kind.
    pub kind: u32,
    /// Flags ([`SECTION_OPTIONAL`]).
    pub flags: u32,
    /// Payload bytes.
    pub len: u64,
    /// CRC-32 of the payload (0 for the chunk section).
    pub crc: u32,
}

impl SectionHeader {
    /// Appends the 24 header bytes.
    pub fn write(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.kind.to_le_bytes());
        out.extend_from_slice(&self.flags.to_le_bytes());
        out.extend_from_slice(&self.len.to_le_bytes());
        out.extend_from_slice(&self.crc.to_le_bytes());
        out.extend_from_slice(&0u32.to_le_bytes());
    }

    /// Parses a section header at file offset `at`.
    ///
    /// # Errors
    /// Truncation or reserved bits.
    pub fn parse(data: &[u8], at: u64) -> Result<SectionHeader, DecodeError> {
        let mut c = Cursor::new(data, at);
        let kind = c.u32("section kind")?;
        let flags = c.u32("section flags")?;
        let len = c.u64("section length")?;
        let crc = c.u32("section crc32")?;
        let reserved = c.u32("section reserved")?;
        if flags & !SECTION_OPTIONAL != 0 || reserved != 0 {
            return Err(DecodeError {
                offset: at + 4,
                kind: DecodeErrorKind::Reserved {
                    what: "section flags",
                    value: flags as u64 | (reserved as u64) << 32,
                },
            });
        }
        Ok(SectionHeader { kind, flags, len, crc })
    }
}

/// One chunk index entry (spec §10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChunkEntry {
    /// Offset of the chunk from the start of the chunk section's payload.
    pub offset: u64,
    /// Compressed bytes.
    pub compressed_len: u32,
    /// Decompressed bytes.
    pub decompressed_len: u32,
    /// Records in the chunk.
    pub records: u32,
    /// Quads after the chunk (refining).
    pub quads_end: u32,
    /// Vertices after the chunk.
    pub vertices_end: u32,
    /// Error estimate of level `quads_end`.
    pub error_end: f32,
    /// CRC-32 of the compressed bytes.
    pub crc: u32,
}

impl ChunkEntry {
    /// Appends the 36 entry bytes.
    pub fn write(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.offset.to_le_bytes());
        for v in [self.compressed_len, self.decompressed_len, self.records, self.quads_end, self.vertices_end] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&self.error_end.to_le_bytes());
        out.extend_from_slice(&self.crc.to_le_bytes());
    }
}

/// Parses and checks the chunk index payload against the header.
///
/// # Errors
/// Wrong length, entries that are not contiguous, counts that do not increase by whole
/// levels or do not end at the full level, limits.
pub fn parse_index(data: &[u8], at: u64, h: &Header, limits: &DecodeLimits) -> Result<Vec<ChunkEntry>, DecodeError> {
    let n = h.chunk_count as usize;
    if data.len() != n * INDEX_ENTRY_LEN {
        return Err(DecodeError {
            offset: at,
            kind: DecodeErrorKind::Mismatch {
                what: "index length",
                found: data.len() as u64,
                expected: (n * INDEX_ENTRY_LEN) as u64,
            },
        });
    }
    let mut c = Cursor::new(data, at);
    let mut out = Vec::with_capacity(n);
    let (mut off, mut q, mut v) = (0u64, h.quads_base, h.vertices_base);
    let mut err_prev = f32::INFINITY;
    for i in 0..n {
        let e_at = c.offset();
        let e = ChunkEntry {
            offset: c.u64("chunk offset")?,
            compressed_len: c.u32("chunk compressed_len")?,
            decompressed_len: c.u32("chunk decompressed_len")?,
            records: c.u32("chunk records")?,
            quads_end: c.u32("chunk quads_end")?,
            vertices_end: c.u32("chunk vertices_end")?,
            error_end: c.f32("chunk error_end")?,
            crc: c.u32("chunk crc32")?,
        };
        let bad = |what, found: u64, expected: u64| DecodeError {
            offset: e_at,
            kind: DecodeErrorKind::Mismatch { what, found, expected },
        };
        if e.offset != off {
            return Err(bad("chunk offset", e.offset, off));
        }
        if e.decompressed_len > limits.max_chunk_bytes {
            return Err(DecodeError {
                offset: e_at,
                kind: DecodeErrorKind::LimitExceeded {
                    what: "chunk decompressed_len",
                    value: e.decompressed_len as u64,
                    limit: limit_u64(limits.max_chunk_bytes),
                },
            });
        }
        let levels = e
            .quads_end
            .checked_sub(q)
            .filter(|&d| d > 0)
            .ok_or_else(|| bad("chunk quads_end", e.quads_end as u64, q as u64 + 1))?;
        let added =
            e.vertices_end.checked_sub(v).ok_or_else(|| bad("chunk vertices_end", e.vertices_end as u64, v as u64))?;
        if added < levels || added as u64 > 2 * levels as u64 {
            return Err(bad("chunk vertices_end", e.vertices_end as u64, v as u64 + levels as u64));
        }
        // a transition takes one split and at most a move batch and rotations; a record
        // takes at least one byte
        if e.records < levels || e.records > e.decompressed_len || e.compressed_len == 0 {
            return Err(bad("chunk records", e.records as u64, levels as u64));
        }
        if e.error_end.is_nan() || e.error_end < 0.0 || e.error_end > err_prev {
            return Err(DecodeError {
                offset: e_at + 28,
                kind: DecodeErrorKind::OutOfRange {
                    what: "chunk error_end",
                    value: e.error_end.to_bits() as u64,
                    max: err_prev.to_bits() as u64,
                },
            });
        }
        err_prev = e.error_end;
        off += e.compressed_len as u64;
        q = e.quads_end;
        v = e.vertices_end;
        let _ = i;
        out.push(e);
    }
    if q != h.quads_full || v != h.vertices_full {
        return Err(DecodeError {
            offset: at,
            kind: DecodeErrorKind::Mismatch { what: "index end quads", found: q as u64, expected: h.quads_full as u64 },
        });
    }
    Ok(out)
}

fn limit_u64(x: u32) -> u64 {
    x as u64
}

/// Total compressed bytes the index declares.
pub fn chunks_len(index: &[ChunkEntry]) -> u64 {
    index.last().map_or(0, |e| e.offset + e.compressed_len as u64)
}

/// Parses the level table (spec §11): `(quads, error)` pairs, quads strictly increasing from
/// the base to the full level, errors non-increasing, the full level's error 0.
///
/// # Errors
/// Malformed or inconsistent tables.
pub fn parse_levels(data: &[u8], at: u64, h: &Header) -> Result<Vec<(u32, f32)>, DecodeError> {
    let mut c = Cursor::new(data, at);
    let n = c.u32("level count")? as usize;
    if n < 1 || data.len() != 4 + 8 * n {
        return Err(DecodeError {
            offset: at,
            kind: DecodeErrorKind::Mismatch {
                what: "level table length",
                found: data.len() as u64,
                expected: 4 + 8 * n as u64,
            },
        });
    }
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let e_at = c.offset();
        let q = c.u32("level quads")?;
        let e = c.f32("level error")?;
        let (pq, pe) = out.last().copied().unwrap_or((0, f32::INFINITY));
        let ok_q = if i == 0 { q == h.quads_base } else { q > pq && q <= h.quads_full };
        if !ok_q || e.is_nan() || e < 0.0 || e > pe {
            return Err(DecodeError {
                offset: e_at,
                kind: DecodeErrorKind::OutOfRange { what: "level entry", value: q as u64, max: h.quads_full as u64 },
            });
        }
        out.push((q, e));
    }
    if out.last().is_some_and(|&(q, e)| q != h.quads_full || e != 0.0) {
        return Err(DecodeError {
            offset: at,
            kind: DecodeErrorKind::Mismatch {
                what: "last level",
                found: out[n - 1].0 as u64,
                expected: h.quads_full as u64,
            },
        });
    }
    Ok(out)
}

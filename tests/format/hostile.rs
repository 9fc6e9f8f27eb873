//! Hostile files: truncations, bit flips, wrong versions, huge counts, broken chunk tables,
//! checksum mismatches, and records that are out of range or would break the mesh, crafted
//! with valid checksums so they reach the record decoder. Every one must give an `Err` of
//! the right kind, never a panic, a hang or a huge allocation; and a reader that refused a
//! record stays at a valid level.
//!
//! The files are the committed test vectors (`format-spec/vectors/`); [`File`] takes one
//! apart and puts it back together following the spec alone (`format-spec/qlod.md`), which
//! is itself checked: rebuilding an unmodified vector gives its exact bytes.

use super::vectors::vectors_gen::DIR;
use proptest::prelude::*;
use quadlod::format::{crc32, reseal_checksums, DecodeError, DecodeErrorKind, DecodeLimits, RecordFault};
use quadlod::lod::{Lod, LodStream};

fn vector(name: &str) -> Vec<u8> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(DIR).join(format!("{name}.qlod"));
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn le32(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

fn put32(b: &mut [u8], at: usize, v: u32) {
    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

// ---------------------------------------------------------------------------------------
// The container, taken apart and rebuilt (spec §4, §5, §7.2, §10)

/// One chunk index entry (spec §10), without the fields the rebuild computes.
#[derive(Clone, Debug)]
struct Entry {
    records: u32,
    quads_end: u32,
    vertices_end: u32,
    error_end: f32,
}

/// A valid file, decompressed.
#[derive(Clone, Debug)]
struct File {
    header: Vec<u8>,
    entries: Vec<Entry>,
    levels: Vec<u8>,
    base: Vec<u8>,
    /// Version 1: each chunk's records. Version 2: each chunk's streams, one after the
    /// other, of the lengths in `streams`.
    chunks: Vec<Vec<u8>>,
    /// Version 2: each chunk's stream lengths (spec §10).
    streams: Vec<[usize; STREAMS]>,
}

/// Streams of a version 2 chunk (spec §8.7).
const STREAMS: usize = 14;

fn major(b: &[u8]) -> u16 {
    u16::from_le_bytes([b[4], b[5]])
}

/// Section payloads `(kind, payload offset, length)`, in file order.
fn sections(b: &[u8]) -> Vec<(u32, usize, usize)> {
    let mut out = Vec::new();
    let mut at = le32(b, 8) as usize;
    while at + 24 <= b.len() {
        let kind = le32(b, at);
        let len = u64::from_le_bytes(b[at + 8..at + 16].try_into().unwrap()) as usize;
        out.push((kind, at + 24, len));
        at += 24 + len;
    }
    out
}

impl File {
    fn parse(b: &[u8]) -> File {
        let s = sections(b);
        let payload = |k: u32| {
            let &(_, at, len) = s.iter().find(|x| x.0 == k).unwrap();
            &b[at..at + len]
        };
        let index = payload(1);
        let chunks = payload(4);
        let mut entries = Vec::new();
        let mut raw = Vec::new();
        let mut streams = Vec::new();
        for e in index.chunks(36) {
            let off = u64::from_le_bytes(e[0..8].try_into().unwrap()) as usize;
            let clen = le32(e, 8) as usize;
            let z = &chunks[off..off + clen];
            if major(b) == 1 {
                raw.push(zstd::bulk::decompress(z, le32(e, 12) as usize).unwrap());
            } else {
                // the table of (stream length, frame length), then the frames; a frame as
                // long as its stream is the stream as it is
                let mut at = 0;
                let lens: Vec<(usize, usize)> =
                    (0..STREAMS).map(|_| (varint(z, &mut at) as usize, varint(z, &mut at) as usize)).collect();
                let mut data = Vec::new();
                for &(n, zl) in &lens {
                    let frame = &z[at..at + zl];
                    data.extend(if zl == n { frame.to_vec() } else { zstd::bulk::decompress(frame, n).unwrap() });
                    at += zl;
                }
                assert_eq!(at, z.len());
                raw.push(data);
                streams.push(std::array::from_fn(|i| lens[i].0));
            }
            entries.push(Entry {
                records: le32(e, 16),
                quads_end: le32(e, 20),
                vertices_end: le32(e, 24),
                error_end: f32::from_bits(le32(e, 28)),
            });
        }
        let base = payload(3);
        File {
            header: b[..le32(b, 8) as usize].to_vec(),
            entries,
            levels: payload(2).to_vec(),
            base: zstd::bulk::decompress(&base[4..], le32(base, 0) as usize).unwrap(),
            chunks: raw,
            streams,
        }
    }

    /// The compressed bytes of chunk `c` (what the crate writes: zstd level 19; in
    /// version 2 each stream stored as it is where zstd does not make it shorter).
    fn compress(&self, c: usize) -> Vec<u8> {
        let raw = &self.chunks[c];
        if major(&self.header) == 1 {
            return zstd::bulk::compress(raw, 19).unwrap();
        }
        let (mut table, mut frames, mut at) = (Vec::new(), Vec::new(), 0);
        for &n in &self.streams[c] {
            let s = &raw[at..at + n];
            at += n;
            let z = zstd::bulk::compress(s, 19).unwrap();
            let z = if z.len() < s.len() { z } else { s.to_vec() };
            put_varint(&mut table, n as u64);
            put_varint(&mut table, z.len() as u64);
            frames.extend(z);
        }
        table.extend(frames);
        table
    }

    /// Stream `i` of chunk `c` (version 2).
    fn stream(&mut self, c: usize, i: usize) -> std::ops::Range<usize> {
        let at: usize = self.streams[c][..i].iter().sum();
        at..at + self.streams[c][i]
    }

    /// The file's bytes: compressed with zstd level 19 (what the crate writes), every
    /// length, offset and checksum computed.
    fn build(&self) -> Vec<u8> {
        let mut index = Vec::new();
        let mut data = Vec::new();
        for (c, (e, raw)) in self.entries.iter().zip(&self.chunks).enumerate() {
            let z = self.compress(c);
            index.extend_from_slice(&(data.len() as u64).to_le_bytes());
            for v in [z.len() as u32, raw.len() as u32, e.records, e.quads_end, e.vertices_end] {
                index.extend_from_slice(&v.to_le_bytes());
            }
            index.extend_from_slice(&e.error_end.to_le_bytes());
            index.extend_from_slice(&crc32(&z).to_le_bytes());
            data.extend_from_slice(&z);
        }
        let mut base = (self.base.len() as u32).to_le_bytes().to_vec();
        base.extend_from_slice(&zstd::bulk::compress(&self.base, 19).unwrap());
        let mut out = self.header.clone();
        fix_header_crc(&mut out);
        for (kind, p, crc) in [
            (1, &index, crc32(&index)),
            (2, &self.levels, crc32(&self.levels)),
            (3, &base, crc32(&base)),
            (4, &data, 0),
        ] {
            section(&mut out, kind, 0, p, crc);
        }
        out
    }
}

fn section(out: &mut Vec<u8>, kind: u32, flags: u32, payload: &[u8], crc: u32) {
    out.extend_from_slice(&kind.to_le_bytes());
    out.extend_from_slice(&flags.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(payload);
}

fn fix_header_crc(b: &mut [u8]) {
    if b.len() >= 84 {
        let c = crc32(&b[..80]);
        put32(b, 80, c);
    }
}

// ---------------------------------------------------------------------------------------
// Record framing (spec §8.1), enough to find and rewrite records

fn id_width(count: u32) -> usize {
    match count {
        0..=0x100 => 1,
        0x101..=0x1_0000 => 2,
        0x1_0001..=0x100_0000 => 3,
        _ => 4,
    }
}

fn varint(b: &[u8], at: &mut usize) -> u64 {
    try_varint(b, at).unwrap()
}

fn try_varint(b: &[u8], at: &mut usize) -> Option<u64> {
    let mut v = 0u64;
    for i in 0..10 {
        let x = *b.get(*at)?;
        *at += 1;
        v |= ((x & 0x7f) as u64) << (7 * i);
        if x & 0x80 == 0 {
            return Some(v);
        }
    }
    None
}

fn put_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push(v as u8 | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// A record of a decompressed chunk: its kind, where it is, and for the ids the offset and
/// width of the id (split vertex, rotation vertex or face).
#[derive(Clone, Debug)]
struct Rec {
    op: u8,
    at: usize,
    end: usize,
    id_at: usize,
    id_width: usize,
    /// Splits: offset of the first coarse offset varint.
    r_at: usize,
    /// Vertex and face counts before the record.
    counts: (u32, u32),
}

/// Splits a chunk into records, following §8.1; `(v, f)` are the counts at its start.
fn records(b: &[u8], counts: (u32, u32)) -> Vec<Rec> {
    try_records(b, counts).expect("chunk framing")
}

/// [`records`], or `None` if the bytes do not frame.
fn try_records(b: &[u8], (mut v, mut f): (u32, u32)) -> Option<Vec<Rec>> {
    let mut out = Vec::new();
    let mut at = 0;
    while at < b.len() {
        let (op, start) = (b[at], at);
        at += 1;
        let counts = (v, f);
        let (mut id_at, mut w, mut r_at) = (0, 0, 0);
        match op & 3 {
            0 => {
                let n = try_varint(b, &mut at)?;
                if n > b.len() as u64 {
                    return None;
                }
                for _ in 0..4 * n {
                    try_varint(b, &mut at)?;
                }
            }
            1 => {
                at += 1;
                (id_at, w) = (at, id_width(v));
                at += w;
                let form = (op >> 4) & 3;
                if form != 3 {
                    try_varint(b, &mut at)?;
                }
                r_at = at;
                let dangling = (form == 1 || form == 2) && op & 0x80 == 0;
                for _ in 0..if dangling { 9 } else { 6 } {
                    try_varint(b, &mut at)?;
                }
                v = v.checked_add(1 + dangling as u32)?;
                f = f.checked_add(1)?;
            }
            2 => {
                (id_at, w) = (at, id_width(v));
                at += w;
            }
            _ => {
                (id_at, w) = (at, id_width(f));
                at += w;
            }
        }
        if at > b.len() {
            return None;
        }
        out.push(Rec { op, at: start, end: at, id_at, id_width: w, r_at, counts });
    }
    Some(out)
}

/// Chunk `c`'s counts at its start.
fn chunk_start(file: &File, c: usize) -> (u32, u32) {
    if c == 0 {
        (le32(&file.header, 24), le32(&file.header, 20))
    } else {
        (file.entries[c - 1].vertices_end, file.entries[c - 1].quads_end)
    }
}

// ---------------------------------------------------------------------------------------
// Running a (hostile) file through every reader

/// Opens `bytes` and moves through levels (full, base, a few others); returns the first
/// error. After an error the reader must still be at a valid level.
fn run(bytes: &[u8], seed: u64) -> Result<(), DecodeError> {
    let mut lod = Lod::from_bytes(bytes)?;
    let (base, full) = (lod.base_quads(), lod.full_quads());
    let mut x = seed | 1;
    for i in 0..5 {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let n = match i {
            0 => full,
            1 => base,
            _ => base + (x >> 33) as usize % (full - base + 1),
        };
        if let Err(e) = lod.set_quad_count(n) {
            check_level(&lod);
            return Err(e);
        }
        assert_eq!(lod.quad_count(), n);
        check_level(&lod);
    }
    Ok(())
}

/// What any level a reader shows must satisfy.
fn check_level(lod: &Lod) {
    assert!(lod.quad_count() >= lod.base_quads() && lod.quad_count() <= lod.full_quads());
    assert_eq!(lod.quads().len(), lod.quad_count());
    lod.to_quad_mesh().expect("a level the reader shows is a valid quad mesh");
    let max = (1i64 << lod.quant().bits) - 1;
    assert!(lod.positions_raw().iter().flatten().all(|&c| (0..=max).contains(&(c as i64))));
}

/// Streams `bytes` in pieces of sizes drawn from `seed` (1 to `max_piece`); returns the
/// first error, or the finished reader.
fn stream(bytes: &[u8], seed: u64, max_piece: usize) -> Result<Lod, DecodeError> {
    let mut s = LodStream::new();
    let mut x = seed | 1;
    let mut at = 0;
    while at < bytes.len() {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let end = (at + 1 + (x >> 33) as usize % max_piece).min(bytes.len());
        s.push(&bytes[at..end])?;
        if let Some(lod) = s.lod() {
            check_level(lod);
        }
        at = end;
    }
    s.finish()
}

/// `run` and `stream` agree: a file is good for one exactly when it is for the other.
fn both(bytes: &[u8], seed: u64) -> Result<(), DecodeError> {
    let a = run(bytes, seed);
    let b = stream(bytes, seed, 1 + seed as usize % 97);
    assert_eq!(a.is_ok(), b.is_ok(), "from_bytes: {a:?}, stream: {:?}", b.as_ref().err());
    if let Ok(mut l) = b {
        check_level(&l);
        let full = l.full_quads();
        l.set_quad_count(full).unwrap();
        let mut w = Lod::from_bytes(bytes).unwrap();
        w.set_quad_count(full).unwrap();
        assert_eq!((l.quads(), l.positions_raw()), (w.quads(), w.positions_raw()));
    }
    a
}

fn kind(r: Result<(), DecodeError>) -> DecodeErrorKind {
    r.expect_err("a hostile file must be refused").kind
}

// ---------------------------------------------------------------------------------------

#[test]
fn rebuilding_a_vector_from_the_spec_gives_its_bytes() {
    for name in ["grid4", "sphere3", "hole12", "grid17"].into_iter().flat_map(|n| [n.to_string(), format!("v1/{n}")]) {
        let b = vector(&name);
        let f = File::parse(&b);
        assert!(f.build() == b, "{name}: rebuilt bytes differ");
        for (c, raw) in f.chunks.iter().enumerate() {
            // version 2: one op byte per record
            let n = if major(&b) == 2 { f.streams[c][0] } else { records(raw, chunk_start(&f, c)).len() };
            assert_eq!(n as u32, f.entries[c].records, "{name} chunk {c}");
            if major(&b) == 1 {
                assert_eq!(records(raw, chunk_start(&f, c)).last().unwrap().end, raw.len());
            }
        }
        let mut g = b.clone();
        reseal_checksums(&mut g);
        assert!(g == b, "{name}: reseal_checksums changed a valid file");
        both(&b, 7).unwrap();
    }
}

#[test]
fn every_truncation_is_refused() {
    for name in ["grid4", "hole12"] {
        let b = vector(name);
        for n in 0..b.len() {
            let k = kind(Lod::from_bytes(&b[..n]).map(|_| ()));
            assert!(matches!(k, DecodeErrorKind::Truncated { .. }), "{name} prefix {n}: {k:?}");
            // a stream accepts every prefix and refuses to finish it
            let mut s = LodStream::new();
            s.push(&b[..n]).unwrap_or_else(|e| panic!("{name} prefix {n}: {e}"));
            if let Some(lod) = s.lod_mut() {
                check_level(lod);
                let avail = lod.available_quads();
                for q in [lod.base_quads(), avail, (lod.base_quads() + avail) / 2] {
                    lod.set_quad_count(q).unwrap();
                }
                assert!(lod.set_quad_count(avail + 1).is_err() || avail == lod.full_quads());
            }
            let k = s.finish().expect_err("a prefix is not a file").kind;
            assert!(matches!(k, DecodeErrorKind::Truncated { .. }), "{name} prefix {n}: {k:?}");
        }
    }
}

#[test]
fn every_bit_flip_is_detected() {
    let b = vector("grid4");
    for i in 0..b.len() * 8 {
        let mut m = b.clone();
        m[i / 8] ^= 1 << (i % 8);
        let r = run(&m, i as u64);
        let k = kind(r);
        use DecodeErrorKind as K;
        let expected = match i / 8 {
            0..4 => matches!(k, K::BadMagic { .. }),
            4..6 => matches!(k, K::UnsupportedVersion { .. }),
            _ => matches!(
                k,
                K::ChecksumMismatch { .. }
                    | K::Reserved { .. }
                    | K::BadSection { .. }
                    | K::Mismatch { .. }
                    | K::OutOfRange { .. }
                    | K::Invalid { .. }
                    | K::Truncated { .. }
                    | K::TrailingBytes { .. }
            ),
        };
        assert!(expected, "bit {i} (byte {}): {k:?}", i / 8);
        // a sample through the stream, which must agree
        if i % 7 == 0 {
            assert!(stream(&m, i as u64, 1 + i % 50).is_err(), "bit {i}: the stream accepted it");
        }
    }
}

/// `bytes` with the header field at `at` set to `v` and the header checksum fixed.
fn with_header_u32(bytes: &[u8], at: usize, v: u32) -> Vec<u8> {
    let mut m = bytes.to_vec();
    put32(&mut m, at, v);
    fix_header_crc(&mut m);
    m
}

#[test]
fn header_magic_versions_flags_and_extensions() {
    use DecodeErrorKind as K;
    let b = vector("grid4");
    let mut m = b.clone();
    m[..4].copy_from_slice(b"QLOF");
    assert!(matches!(kind(run(&m, 1)), K::BadMagic { found } if &found == b"QLOF"));
    assert!(matches!(kind(run(b"PK\x03\x04 not a qlod file", 1)), K::BadMagic { .. }));
    for major in [0u16, 3, 0xffff] {
        let mut m = b.clone();
        m[4..6].copy_from_slice(&major.to_le_bytes());
        fix_header_crc(&mut m);
        let k = kind(run(&m, 1));
        assert!(matches!(k, K::UnsupportedVersion { major: x, supported: 2, .. } if x == major), "{k:?}");
    }
    // a version 2 file read as version 1 (or the other way round) is refused, not misread
    for (file, major) in [(b.clone(), 1u16), (vector("v1/grid4"), 2)] {
        let mut m = file;
        m[4..6].copy_from_slice(&major.to_le_bytes());
        fix_header_crc(&mut m);
        assert!(Lod::from_bytes(m.clone()).and_then(|mut l| l.set_quad_count(l.full_quads())).is_err());
    }
    // a later minor version is read (the header is unchanged for this reader)
    let mut m = b.clone();
    m[6..8].copy_from_slice(&7u16.to_le_bytes());
    fix_header_crc(&mut m);
    both(&m, 1).unwrap();
    assert_eq!(Lod::from_bytes(m).unwrap().header().version_minor, 7);
    // ... and so are header fields appended by a later minor version
    let mut m = b[..84].to_vec();
    m.extend_from_slice(&[0xAB; 12]);
    m.extend_from_slice(&b[84..]);
    put32(&mut m, 8, 96);
    fix_header_crc(&mut m);
    both(&m, 2).unwrap();
    // a must-understand flag is refused
    for bit in 0..32 {
        let k = kind(run(&with_header_u32(&b, 12, 1 << bit), 1));
        assert!(matches!(k, K::Reserved { what: "flags", .. }), "{k:?}");
    }
    for (len, ok) in [(0u32, false), (83, false), (1 << 20, false), (u32::MAX, false)] {
        let k = kind(run(&with_header_u32(&b, 8, len), 1));
        assert!(ok || matches!(k, K::OutOfRange { what: "header_len", .. }), "{len}: {k:?}");
    }
    // header_len past the end of the file
    let k = kind(run(&with_header_u32(&b[..200], 8, 1000), 1));
    assert!(matches!(k, K::Truncated { what: "header", .. }), "{k:?}");
    // reserved bytes and bits_per_axis
    let mut m = b.clone();
    m[18] = 1;
    fix_header_crc(&mut m);
    assert!(matches!(kind(run(&m, 1)), K::Reserved { .. }));
    for bits in [0u8, 25, 255] {
        let mut m = b.clone();
        m[16] = bits;
        fix_header_crc(&mut m);
        assert!(matches!(kind(run(&m, 1)), K::OutOfRange { what: "bits_per_axis", .. }));
    }
    // non-finite floats
    for at in [44usize, 48, 56, 64, 72] {
        let mut m = b.clone();
        if at == 44 {
            put32(&mut m, at, f32::NAN.to_bits());
        } else {
            m[at..at + 8].copy_from_slice(&f64::INFINITY.to_le_bytes());
        }
        fix_header_crc(&mut m);
        assert!(matches!(kind(run(&m, 1)), K::NotFinite { .. }), "field at {at}");
    }
    let mut m = b.clone();
    m[72..80].copy_from_slice(&0f64.to_le_bytes());
    fix_header_crc(&mut m);
    assert!(matches!(kind(run(&m, 1)), K::Invalid { what: "cell", .. }));
    // a negative tolerance is blamed on the tolerance (byte 44), not on the cell
    let mut m = b.clone();
    put32(&mut m, 44, (-0.5f32).to_bits());
    fix_header_crc(&mut m);
    let e = Lod::from_bytes(m).unwrap_err();
    assert_eq!((e.offset, e.to_string().as_str()), (44, "byte 44: tolerance_rel_mu = -0.5: must be >= 0"));
    // a grid whose far end (origin + (2^bits - 1) * cell) is not finite in f64 or in f32
    // (found by the fuzzer: positions came out infinite)
    for (origin, cell) in [(0.0f64, 1e308f64), (0.0, 1.4e36), (3.403e38, 1.0), (-1e300, 1.0), (-3.5e38, 1.0)] {
        let mut m = b.clone();
        m[48..56].copy_from_slice(&origin.to_le_bytes());
        m[72..80].copy_from_slice(&cell.to_le_bytes());
        fix_header_crc(&mut m);
        let k = kind(run(&m, 1));
        assert!(matches!(k, K::NotFinite { what, .. } if what.starts_with("grid extent")), "{origin} {cell}: {k:?}");
    }
    let mut m = b.clone();
    m[72..80].copy_from_slice(&1e30f64.to_le_bytes());
    fix_header_crc(&mut m);
    let lod = Lod::from_bytes(m).unwrap();
    assert!(lod.positions_f32().iter().flatten().all(|x| x.is_finite()));
    // a wrong header checksum
    let mut m = b.clone();
    m[30] ^= 4;
    assert!(matches!(kind(run(&m, 1)), K::ChecksumMismatch { ref what, .. } if what == "header"));
}

#[test]
fn huge_and_inconsistent_counts_are_refused_before_allocating() {
    use DecodeErrorKind as K;
    let b = vector("grid4");
    for (at, what) in [(28, "quads_full"), (32, "vertices_full"), (36, "chunk_count")] {
        for v in [u32::MAX, (1 << 25) + 1, (1 << 20) + 1] {
            let k = kind(run(&with_header_u32(&b, at, v), 1));
            let limit = matches!(k, K::LimitExceeded { what: w, .. } if w == what);
            // a count within the limit is refused for not matching the others
            assert!(
                limit || matches!(k, K::Invalid { .. } | K::OutOfRange { .. } | K::Mismatch { .. }),
                "{what} = {v}: {k:?}"
            );
        }
    }
    for (at, v) in [(20, 0u32), (20, 17), (24, 3), (24, 13), (24, 26), (32, 24), (32, 52), (36, 0), (36, 14), (40, 0)] {
        let k = kind(run(&with_header_u32(&b, at, v), 1));
        assert!(matches!(k, K::Invalid { .. } | K::OutOfRange { .. } | K::Mismatch { .. }), "field {at} = {v}: {k:?}");
    }
    // fewer than 4 vertices in all is blamed on vertices_full, not on the base
    let e = Lod::from_bytes(with_header_u32(&b, 32, 3)).unwrap_err();
    assert!(matches!(e.kind, K::Invalid { what: "vertices_full", .. }) && e.offset == 32, "{e}");
    // the message names the field and its allowed range
    let e = Lod::from_bytes(with_header_u32(&b, 20, 0)).unwrap_err();
    assert_eq!(e.to_string(), format!("byte 20: quads_base = 0: must be in 1..={} (quads_full)", le32(&b, 28)));
    // a reader's own limits
    let small = DecodeLimits { max_quads: 15, ..DecodeLimits::default() };
    let k = Lod::from_bytes_with_limits(b.clone(), &small).unwrap_err().kind;
    assert!(matches!(k, K::LimitExceeded { what: "quads_full", value: 16, limit: 15 }), "{k:?}");
    let small = DecodeLimits { max_chunk_bytes: 40, ..DecodeLimits::default() };
    let k = Lod::from_bytes_with_limits(b.clone(), &small).unwrap_err().kind;
    assert!(matches!(k, K::LimitExceeded { what: "chunk decompressed_len", .. }), "{k:?}");
    let k = LodStream::with_limits(small).push(&b).unwrap_err().kind;
    assert!(matches!(k, K::LimitExceeded { .. }), "{k:?}");
    // huge section lengths: refused before the stream waits for (or buffers) them
    let secs = sections(&b);
    for (i, &(kind_, at, _)) in secs.iter().enumerate() {
        for len in [u64::MAX, u64::MAX - 30, 1 << 40] {
            let mut m = b.clone();
            m[at - 16..at - 8].copy_from_slice(&len.to_le_bytes());
            let k = kind(run(&m, 1));
            assert!(
                matches!(k, K::OutOfRange { what: "section length", .. } | K::Mismatch { .. } | K::Truncated { .. }),
                "section {i} (kind {kind_}) length {len}: {k:?}"
            );
            let mut s = LodStream::new();
            let r = s.push(&m[..at]);
            if kind_ != 4 {
                assert!(r.is_err(), "a stream must refuse section {kind_} of length {len} before it arrives");
            }
        }
    }
    // a huge declared base size
    let (_, base_at, _) = secs[2];
    for n in [u32::MAX, 1 << 28, 46] {
        let mut m = b.clone();
        put32(&mut m, base_at, n);
        reseal_checksums(&mut m);
        let k = kind(run(&m, 1));
        assert!(
            matches!(k, K::OutOfRange { what: "base decompressed length", .. } | K::Decompress { .. }),
            "{n}: {k:?}"
        );
    }
    let mut m = b.clone();
    put32(&mut m, base_at, 20);
    reseal_checksums(&mut m);
    assert!(matches!(kind(run(&m, 1)), K::Mismatch { what: "base decompressed length (minimum)", .. }));
    // a tiny file claiming a base of 2^24 quads is refused before the mesh is reserved
    let mut f = File::parse(&b);
    for (at, v) in [(20, 1u32 << 24), (24, 1 << 24), (28, 1 << 24), (32, 1 << 24), (36, 0)] {
        put32(&mut f.header, at, v);
    }
    f.entries.clear();
    f.chunks.clear();
    f.levels = [1u32.to_le_bytes(), (1u32 << 24).to_le_bytes(), 0u32.to_le_bytes()].concat();
    let k = kind(both(&f.build(), 1));
    assert!(matches!(k, K::Mismatch { what: "base decompressed length (minimum)", .. }), "{k:?}");
    // a chunk that declares far more bytes than its frame holds is refused from the frame
    // header, before a buffer of the declared size is reserved
    // (version 2: the stream table does not add up to it)
    for b in [b.clone(), vector("v1/grid4")] {
        let (_, index_at, _) = sections(&b)[0];
        let mut m = b.clone();
        put32(&mut m, index_at + 12, 1 << 28);
        reseal_checksums(&mut m);
        let k = kind(run(&m, 1));
        if major(&b) == 1 {
            assert!(matches!(k, K::Decompress { ref detail, .. } if detail.contains("declares")), "{k:?}");
        } else {
            assert!(matches!(k, K::Mismatch { what: "chunk stream lengths", .. }), "{k:?}");
        }
    }
}

#[test]
fn chunk_tables_out_of_order_or_past_the_end_are_refused() {
    use DecodeErrorKind as K;
    let b = vector("grid4");
    let (_, ia, ilen) = sections(&b)[0];
    let n = ilen / 36;
    let entry = |m: &mut Vec<u8>, e: usize, field: usize, v: u32| put32(m, ia + 36 * e + field, v);
    type Damage<'a> = Box<dyn Fn(&mut Vec<u8>) + 'a>;
    let cases: Vec<(&str, Damage)> = vec![
        ("offset past the end", Box::new(|m| m[ia..ia + 8].copy_from_slice(&(1u64 << 40).to_le_bytes()))),
        ("offset of the last chunk past the end", Box::new(move |m| entry(m, n - 1, 0, 100_000))),
        ("compressed_len past the end", Box::new(move |m| entry(m, n - 1, 8, 100_000))),
        ("compressed_len 0", Box::new(move |m| entry(m, 0, 8, 0))),
        (
            "entries swapped",
            Box::new(move |m| {
                let (a, c) = (ia, ia + 36);
                let e0: Vec<u8> = m[a..a + 36].to_vec();
                m.copy_within(c..c + 36, a);
                m[c..c + 36].copy_from_slice(&e0);
            }),
        ),
        ("quads_end not increasing", Box::new(move |m| entry(m, 1, 20, le32(m, ia + 20)))),
        ("quads_end past the full level", Box::new(move |m| entry(m, n - 1, 20, 17))),
        ("vertices_end too small", Box::new(move |m| entry(m, 0, 24, 8))),
        ("vertices_end too large", Box::new(move |m| entry(m, 0, 24, 8 + 2 * 3 + 1))),
        ("records fewer than levels", Box::new(move |m| entry(m, 0, 16, 2))),
        ("records more than bytes", Box::new(move |m| entry(m, 0, 16, 1000))),
        ("records count wrong", Box::new(move |m| entry(m, 0, 16, le32(m, ia + 16) + 1))),
        ("error increasing", Box::new(move |m| entry(m, 1, 28, 1.0f32.to_bits()))),
        ("error negative", Box::new(move |m| entry(m, 0, 28, (-1.0f32).to_bits()))),
        ("error NaN", Box::new(move |m| entry(m, 0, 28, f32::NAN.to_bits()))),
        ("decompressed_len wrong", Box::new(move |m| entry(m, 0, 12, le32(m, ia + 12) + 1))),
    ];
    for (what, f) in cases {
        let mut m = b.clone();
        f(&mut m);
        reseal_checksums(&mut m);
        let k = kind(both(&m, 3));
        assert!(
            matches!(
                k,
                K::Mismatch { .. }
                    | K::OutOfRange { .. }
                    | K::Invalid { .. }
                    | K::NotFinite { .. }
                    | K::Truncated { .. }
                    | K::Decompress { .. }
            ),
            "{what}: {k:?}"
        );
    }
    // the chunk section's length must be the index's total, and its checksum field 0
    let (_, ca, clen) = sections(&b)[3];
    let mut m = b.clone();
    m[ca - 16..ca - 8].copy_from_slice(&(clen as u64 - 1).to_le_bytes());
    assert!(matches!(kind(run(&m, 1)), K::Mismatch { what: "chunk section length", .. }));
    let mut m = b.clone();
    put32(&mut m, ca - 8, 1);
    assert!(matches!(kind(run(&m, 1)), K::Mismatch { what: "chunk section length", .. }));
}

#[test]
fn sections_missing_repeated_reordered_or_unknown() {
    use DecodeErrorKind as K;
    let b = vector("grid4");
    let secs = sections(&b);
    let raw = |i: usize| b[secs[i].1 - 24..secs[i].1 + secs[i].2].to_vec();
    let assemble = |order: &[usize]| {
        let mut m = b[..84].to_vec();
        for &i in order {
            m.extend_from_slice(&raw(i));
        }
        m
    };
    for order in [&[1usize, 0, 2, 3][..], &[0, 2, 1, 3], &[0, 1, 3, 2], &[0, 1, 2], &[0, 0, 1, 2, 3], &[0, 1, 2, 3, 3]]
    {
        let k = kind(both(&assemble(order), 1));
        assert!(matches!(k, K::BadSection { .. } | K::Truncated { .. }), "{order:?}: {k:?}");
    }
    // an unknown optional section is skipped anywhere, an unknown required one refused
    for pos in 0..=4 {
        for (flags, ok) in [(1u32, true), (0, false)] {
            let mut order: Vec<Vec<u8>> = (0..4).map(raw).collect();
            let mut extra = Vec::new();
            section(&mut extra, 0x1234, flags, b"future attribute stream", crc32(b"future attribute stream"));
            order.insert(pos, extra);
            let mut m = b[..84].to_vec();
            m.extend(order.concat());
            let r = both(&m, 1);
            if ok {
                r.unwrap();
            } else {
                assert!(matches!(kind(r), K::BadSection { kind: 0x1234, .. }));
            }
        }
    }
    // flags and reserved fields of sections
    for (i, at, v) in [(0usize, 4usize, 1u32), (1, 4, 2), (2, 20, 1), (3, 4, 1)] {
        let mut m = b.clone();
        put32(&mut m, secs[i].1 - 24 + at, v);
        assert!(matches!(kind(run(&m, 1)), K::Reserved { .. }), "section {i} field {at}");
    }
    // trailing bytes
    let mut m = b.clone();
    m.push(0);
    assert!(matches!(kind(both(&m, 1)), K::Truncated { .. } | K::TrailingBytes { .. }));
    let mut m = b.clone();
    m.extend_from_slice(&[0; 24]);
    assert!(matches!(kind(both(&m, 1)), K::BadSection { .. }));
}

#[test]
fn checksum_mismatches_name_their_section_or_chunk() {
    let b = vector("grid4");
    let secs = sections(&b);
    let (_, ia, ilen) = secs[0];
    let mut targets: Vec<(usize, String)> =
        vec![(ia + 3, "section 1".into()), (secs[1].1 + 5, "section 2".into()), (secs[2].1 + 9, "section 3".into())];
    for e in 0..ilen / 36 {
        let off = u64::from_le_bytes(b[ia + 36 * e..ia + 36 * e + 8].try_into().unwrap()) as usize;
        targets.push((secs[3].1 + off + 2, format!("chunk {e}")));
    }
    for (at, name) in targets {
        let mut m = b.clone();
        m[at] ^= 0x10;
        match kind(run(&m, 1)) {
            DecodeErrorKind::ChecksumMismatch { what, found, expected } => {
                assert_eq!(what, name);
                assert_ne!(found, expected);
            }
            k => panic!("{name}: {k:?}"),
        }
    }
}

/// Replaces the bytes of record `r` of chunk `c` by `new` and rebuilds the file.
fn with_record(file: &File, c: usize, r: &Rec, new: &[u8]) -> Vec<u8> {
    let mut f = file.clone();
    f.chunks[c].splice(r.at..r.end, new.iter().copied());
    f.build()
}

/// Record `r` with its id replaced by `id`.
fn with_id(raw: &[u8], r: &Rec, id: u32) -> Vec<u8> {
    let mut b = raw[r.at..r.end].to_vec();
    let o = r.id_at - r.at;
    b[o..o + r.id_width].copy_from_slice(&id.to_le_bytes()[..r.id_width]);
    b
}

#[test]
fn records_with_out_of_range_ids_are_refused() {
    use DecodeErrorKind as K;
    for name in ["grid4", "hole12", "grid17"] {
        let file = File::parse(&vector(&format!("v1/{name}")));
        let mut kinds_seen = [false; 3];
        for (c, raw) in file.chunks.iter().enumerate() {
            for r in records(raw, chunk_start(&file, c)) {
                let (v, f) = r.counts;
                let (id, what) = match r.op & 3 {
                    1 => (v, "split vertex"),
                    2 => (v, "rotation vertex"),
                    3 => (f, "rotation face"),
                    _ => continue,
                };
                kinds_seen[(r.op & 3) as usize - 1] = true;
                let top = ((1u64 << (8 * r.id_width)) - 1) as u32;
                for bad in [id, top].into_iter().filter(|&x| x >= id && x <= top) {
                    let m = with_record(&file, c, &r, &with_id(raw, &r, bad));
                    let k = kind(both(&m, c as u64));
                    assert!(
                        matches!(k, K::OutOfRange { what: w, value, .. } if w == what && value == bad as u64),
                        "{name} chunk {c} record at {}: {k:?}",
                        r.at
                    );
                }
            }
            // move batches: a vertex past the count
            if let Some(r) = records(raw, chunk_start(&file, c)).into_iter().find(|r| r.op == 0) {
                let mut b = vec![0u8];
                put_varint(&mut b, 1);
                put_varint(&mut b, r.counts.0 as u64);
                b.extend_from_slice(&[2, 0, 0]);
                let m = with_record(&file, c, &r, &b);
                let k = kind(both(&m, 5));
                assert!(
                    matches!(
                        k,
                        K::OutOfRange { what: "move vertex gap", .. }
                            | K::BadRecord { fault: RecordFault::NoSuchVertex { .. }, .. }
                    ),
                    "{name} chunk {c}: {k:?}"
                );
            }
        }
        assert!(kinds_seen[0], "{name}: no split found");
        if name == "hole12" {
            assert!(kinds_seen[2], "{name}: no edge rotation found");
        }
    }
}

#[test]
fn records_that_would_break_the_mesh_are_refused() {
    use DecodeErrorKind as K;
    let mut faults = std::collections::BTreeSet::new();
    for name in ["grid4", "sphere3", "hole12"] {
        let file = File::parse(&vector(&format!("v1/{name}")));
        // the first three records but moves of each of the first three chunks, and the first
        // three vertex and edge rotations wherever they are in the file
        let mut rotations = [0usize; 4];
        for (c, raw) in file.chunks.iter().enumerate() {
            let recs = records(raw, chunk_start(&file, c));
            let picked: Vec<_> = recs
                .iter()
                .filter(|r| r.op & 3 != 0)
                .enumerate()
                .filter(|(i, r)| {
                    let kind = (r.op & 3) as usize;
                    let early = c < 3 && *i < 3;
                    let rotation = kind >= 2 && rotations[kind] < 3;
                    if kind >= 2 && (early || rotation) {
                        rotations[kind] += 1;
                    }
                    early || rotation
                })
                .map(|(_, r)| r)
                .collect();
            for r in picked {
                let mut variants: Vec<Vec<u8>> = Vec::new();
                let rb = &raw[r.at..r.end];
                match r.op & 3 {
                    1 => {
                        // another vertex splits; another opcode (form, mode, flags); another
                        // face selector; a far-off coarse offset
                        for k in 0..r.counts.0.min(40) {
                            variants.push(with_id(raw, r, k));
                        }
                        for op in 0..=255u8 {
                            if op & 3 == 1 && (op >> 4) & 3 == (r.op >> 4) & 3 {
                                let mut b = rb.to_vec();
                                b[0] = op;
                                variants.push(b);
                            }
                        }
                        if (r.op >> 4) & 3 != 3 {
                            let sel_at = r.id_at + r.id_width - r.at;
                            let mut t = sel_at;
                            varint(rb, &mut t);
                            for sel in 0..40u64 {
                                let mut b = rb[..sel_at].to_vec();
                                put_varint(&mut b, sel);
                                b.extend_from_slice(&rb[t..]);
                                variants.push(b);
                            }
                        }
                        // a coarse offset far off the grid
                        let ra = r.r_at - r.at;
                        let mut t = ra;
                        varint(rb, &mut t);
                        for big in [1u64 << 30, (1 << 30) + 1, 40_000] {
                            let mut b = rb[..ra].to_vec();
                            put_varint(&mut b, big);
                            b.extend_from_slice(&rb[t..]);
                            variants.push(b);
                        }
                    }
                    _ => {
                        let count = if r.op & 3 == 2 { r.counts.0 + 1 } else { r.counts.1 + 1 };
                        for id in 0..count.min(60) {
                            variants.push(with_id(raw, r, id));
                        }
                        if r.op & 3 == 3 {
                            for op in [3u8, 7, 11, 15, 19, 23, 27, 31] {
                                let mut b = rb.to_vec();
                                b[0] = op;
                                variants.push(b);
                            }
                        }
                    }
                }
                for (i, v) in variants.iter().enumerate() {
                    let m = with_record(&file, c, r, v);
                    match both(&m, i as u64) {
                        Ok(()) => {}
                        Err(e) => match e.kind {
                            K::BadRecord { fault, .. } => {
                                faults.insert(format!("{fault:?}").split([' ', '(', '{']).next().unwrap().to_string());
                            }
                            K::OutOfRange { .. }
                            | K::Reserved { .. }
                            | K::Truncated { .. }
                            | K::Mismatch { .. }
                            | K::BadVarint { .. } => {}
                            k => panic!("{name} chunk {c} record at {} variant {i}: {k:?}", r.at),
                        },
                    }
                }
            }
        }
    }
    for f in ["RepeatedCorner", "BadFan", "BadWalk", "Border", "OffGrid", "UnknownOpcode", "BorderEdge"] {
        assert!(faults.contains(f), "no crafted record was refused as {f} (seen: {faults:?})");
    }
}

/// Regression: a split whose then-rotate flag was set on a record that does not end an
/// edge collapse leaves a face with a repeated corner; the reader refused it but its undo
/// (the inverse rotation, which assumes a valid mesh) did not restore the level before it.
/// The reader must stay at exactly that level.
#[test]
fn a_refused_record_leaves_the_level_before_it_exactly() {
    let b = vector("v1/sphere3");
    let file = File::parse(&b);
    let raw = &file.chunks[0];
    let recs = records(raw, chunk_start(&file, 0));
    let r = recs.iter().find(|r| r.op == 0x05 && r.counts == (5, 3)).expect("the vector's third split");
    let mut v = raw[r.at..r.end].to_vec();
    v[0] |= 0x40;
    let mut bad = Lod::from_bytes(with_record(&file, 0, r, &v)).unwrap();
    let mut good = Lod::from_bytes(b).unwrap();
    bad.set_quad_count(3).unwrap();
    good.set_quad_count(3).unwrap();
    let k = bad.set_quad_count(4).unwrap_err().kind;
    assert!(matches!(k, DecodeErrorKind::BadRecord { fault: RecordFault::RepeatedCorner { .. }, .. }), "{k:?}");
    assert_eq!(bad.quad_count(), 3);
    assert_eq!((bad.quads(), bad.positions_raw()), (good.quads(), good.positions_raw()));
    check_level(&bad);
    // and it can still move among the levels it has
    bad.set_quad_count(2).unwrap();
    bad.set_quad_count(3).unwrap();
    assert_eq!(bad.quads(), good.quads());
    assert!(bad.set_quad_count(4).is_err());
}

#[test]
fn damaged_base_meshes_are_refused() {
    use DecodeErrorKind as K;
    let file = File::parse(&vector("hole12"));
    let mut seen = std::collections::BTreeSet::new();
    for i in 0..file.base.len() {
        for x in [0u8, 1, 2, 0x7f, 0x80, 0xff] {
            let mut f = file.clone();
            if f.base[i] == x {
                continue;
            }
            f.base[i] = x;
            match both(&f.build(), i as u64) {
                Ok(()) => {}
                Err(e) => {
                    assert!(
                        matches!(
                            e.kind,
                            K::BadBase(_)
                                | K::OutOfRange { .. }
                                | K::Truncated { .. }
                                | K::TrailingBytes { .. }
                                | K::Mismatch { .. }
                                | K::BadVarint { .. }
                                // a different valid base: the records no longer apply
                                | K::BadRecord { .. }
                        ),
                        "base byte {i} = {x}: {e}"
                    );
                    seen.insert(format!("{:?}", e.kind).split([' ', '(', '{']).next().unwrap().to_string());
                }
            }
        }
    }
    assert!(seen.len() >= 4, "too few kinds of base errors seen: {seen:?}");
}

// ---------------------------------------------------------------------------------------
// Random mutations

#[derive(Debug, Clone)]
enum Mutation {
    Overwrite(usize, Vec<u8>),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
    Splice(usize, usize, usize),
    Flip(usize, u8),
}

fn apply(b: &mut Vec<u8>, m: &Mutation) {
    if b.is_empty() {
        return;
    }
    let at = |x: usize, b: &Vec<u8>| x % (b.len() + 1);
    match m {
        Mutation::Overwrite(i, bytes) => {
            let i = at(*i, b);
            for (k, &x) in bytes.iter().enumerate() {
                if let Some(y) = b.get_mut(i + k) {
                    *y = x;
                }
            }
        }
        Mutation::Insert(i, bytes) => {
            let i = at(*i, b);
            b.splice(i..i, bytes.iter().copied());
        }
        Mutation::Delete(i, n) => {
            let i = at(*i, b);
            let e = (i + n).min(b.len());
            b.drain(i..e);
        }
        Mutation::Splice(from, len, to) => {
            let from = at(*from, b);
            let piece: Vec<u8> = b[from..(from + len).min(b.len())].to_vec();
            let to = at(*to, b);
            b.splice(to..to, piece);
        }
        Mutation::Flip(i, bit) => {
            let i = *i % b.len();
            b[i] ^= 1 << (bit % 8);
        }
    }
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..6)).prop_map(|(i, b)| Mutation::Overwrite(i, b)),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..6)).prop_map(|(i, b)| Mutation::Insert(i, b)),
        (any::<usize>(), 1..8usize).prop_map(|(i, n)| Mutation::Delete(i, n)),
        (any::<usize>(), 1..40usize, any::<usize>()).prop_map(|(a, n, b)| Mutation::Splice(a, n, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// Mutations of the file bytes, of the decompressed records of one chunk, or of the
    /// decompressed base mesh; checksums recomputed or not. Whatever the result, the
    /// readers agree, never panic, and every level they show is valid.
    #[test]
    fn random_mutations_never_panic(
        vec in 0..8usize,
        target in 0..4u8,
        chunk in any::<usize>(),
        muts in prop::collection::vec(mutation(), 1..4),
        seed in any::<u64>(),
    ) {
        let name = ["grid4", "sphere3", "hole12", "grid17", "v1/grid4", "v1/sphere3", "v1/hole12", "v1/grid17"][vec];
        let b = vector(name);
        let m = match target {
            // raw bytes, checksums stale (caught by the checksums) or recomputed
            0 | 1 => {
                let mut m = b.clone();
                for x in &muts {
                    apply(&mut m, x);
                }
                if target == 1 {
                    reseal_checksums(&mut m);
                }
                m
            }
            // inside one chunk's records, or inside the base mesh: a valid container
            _ => {
                let mut f = File::parse(&b);
                let c = chunk % f.chunks.len();
                if target == 2 && major(&b) == 2 {
                    // inside one stream of a version 2 chunk, the stream table kept in step
                    let i = (chunk / f.chunks.len()) % STREAMS;
                    let r = f.stream(c, i);
                    let mut data = f.chunks[c][r.clone()].to_vec();
                    for x in &muts {
                        apply(&mut data, x);
                    }
                    f.streams[c][i] = data.len();
                    f.chunks[c].splice(r, data);
                    f.entries[c].records = f.streams[c][0] as u32;
                    let _ = both(&f.build(), seed);
                    return Ok(());
                }
                let data = if target == 2 { &mut f.chunks[c] } else { &mut f.base };
                for x in &muts {
                    apply(data, x);
                }
                if target == 2 {
                    // keep the declared record count when the framing still parses
                    let raw = f.chunks[c].clone();
                    let start = chunk_start(&f, c);
                    if let Some(r) = try_records(&raw, start) {
                        f.entries[c].records = r.len() as u32;
                    }
                }
                f.build()
            }
        };
        let _ = both(&m, seed);
    }
}

/// The vectors use every record feature of §8.1 (so a decoder that passes them has met
/// each), and some ids of two bytes.
#[test]
fn the_vectors_cover_every_record_feature() {
    let mut seen = std::collections::BTreeSet::new();
    for name in ["grid4", "sphere3", "hole12", "grid17"] {
        let f = File::parse(&vector(&format!("v1/{name}")));
        for (c, raw) in f.chunks.iter().enumerate() {
            for r in records(raw, chunk_start(&f, c)) {
                let op = r.op;
                match op & 3 {
                    0 => {
                        seen.insert("move batch".to_string());
                    }
                    1 => {
                        let form = (op >> 4) & 3;
                        seen.insert(format!("split form {form}"));
                        seen.insert(format!("split mode {}", (op >> 2) & 3));
                        seen.insert(format!("split rot {}", raw[r.at + 1] & 3));
                        if op & 0x40 != 0 {
                            seen.insert("split then_rotate".into());
                        }
                        if (form == 1 || form == 2) && op & 0x80 == 0 {
                            seen.insert("dangling split".into());
                        }
                        if op & 0x80 != 0 {
                            seen.insert("split side_exists".into());
                        }
                    }
                    2 => {
                        seen.insert("vertex rotation".into());
                    }
                    _ => {
                        seen.insert(format!("edge rotation spin {}", (op >> 4) & 1));
                    }
                }
                if r.id_width == 2 {
                    seen.insert("2-byte id".into());
                }
            }
        }
    }
    let mut want: Vec<String> =
        ["move batch", "split then_rotate", "dangling split", "split side_exists", "vertex rotation", "2-byte id"]
            .map(String::from)
            .to_vec();
    want.extend((0..4).map(|f| format!("split form {f}")));
    want.extend((0..3).map(|m| format!("split mode {m}")));
    want.extend((0..2).map(|s| format!("edge rotation spin {s}")));
    for w in want {
        assert!(seen.contains(&w), "no vector has a {w} (seen: {seen:?})");
    }
}

// ---------------------------------------------------------------------------------------
// Version 2 (spec §8.2, §8.7, §10): streams and near-vertex move ids

/// Streams of a version 2 chunk, by their place in the chunk (spec §8.7).
const COUNTS: usize = 9;
const NEAR_GAPS: usize = 10;
const FAR_GAPS: usize = 11;

/// A move batch of a version 2 chunk: `(count, near_count, near gaps, far gaps)`, each gap
/// as the byte range of its varint within its stream.
type Batch = (u64, u64, Vec<std::ops::Range<usize>>, Vec<std::ops::Range<usize>>);

/// The move batches of chunk `c`.
fn batches(f: &File, c: usize) -> Vec<Batch> {
    let mut f = f.clone();
    let (counts, near, far) = (f.stream(c, COUNTS), f.stream(c, NEAR_GAPS), f.stream(c, FAR_GAPS));
    let raw = &f.chunks[c];
    let (counts, near, far) = (&raw[counts], &raw[near], &raw[far]);
    let (mut ac, mut an, mut af) = (0, 0, 0);
    let mut out = Vec::new();
    while ac < counts.len() {
        let (n, m) = (varint(counts, &mut ac), varint(counts, &mut ac));
        let gaps = |s: &[u8], at: &mut usize, k: u64| {
            (0..k)
                .map(|_| {
                    let a = *at;
                    varint(s, at);
                    a..*at
                })
                .collect::<Vec<_>>()
        };
        let ng = gaps(near, &mut an, m);
        let fg = gaps(far, &mut af, n - m);
        out.push((n, m, ng, fg));
    }
    out
}

/// `f` with the bytes `r` of stream `i` of chunk `c` replaced by `with`.
fn with_stream_bytes(f: &File, c: usize, i: usize, r: std::ops::Range<usize>, with: &[u8]) -> Vec<u8> {
    let mut g = f.clone();
    let s = g.stream(c, i);
    g.chunks[c].splice(s.start + r.start..s.start + r.end, with.iter().copied());
    g.streams[c][i] = g.streams[c][i] + with.len() - r.len();
    g.build()
}

fn fault_of(bytes: &[u8]) -> Option<RecordFault> {
    match run(bytes, 1) {
        Err(DecodeError { kind: DecodeErrorKind::BadRecord { fault, .. }, .. }) => Some(fault),
        _ => None,
    }
}

#[test]
fn version2_batches_naming_no_near_vertex_or_a_vertex_twice_are_refused() {
    let (mut past, mut twice) = (0, 0);
    for name in ["grid4", "sphere3", "hole12", "grid17"] {
        let f = File::parse(&vector(name));
        for c in 0..f.chunks.len() {
            for (n, m, ng, fg) in batches(&f, c) {
                if m >= 1 && past < 3 {
                    // the last near index of the batch becomes 200: within the format's
                    // 256, past the few vertices near a split of these meshes
                    let raw = &f.chunks[c][f.clone().stream(c, NEAR_GAPS)];
                    let prev: u64 = ng[..ng.len() - 1].iter().map(|r| varint(raw, &mut r.start.clone()) + 1).sum();
                    let mut v = Vec::new();
                    put_varint(&mut v, 200 - prev);
                    let b = with_stream_bytes(&f, c, NEAR_GAPS, ng[ng.len() - 1].clone(), &v);
                    let fault = fault_of(&b);
                    assert!(matches!(fault, Some(RecordFault::NoSuchNear { index: 200, .. })), "{name}: {fault:?}");
                    past += 1;
                }
                if m >= 1 && n > m && twice < 3 {
                    // the first far id made each vertex in turn: one of them is a near one
                    let vertices = le32(&f.header, 36);
                    let found = (0..vertices as u64).any(|g| {
                        let mut v = Vec::new();
                        put_varint(&mut v, g);
                        let b = with_stream_bytes(&f, c, FAR_GAPS, fg[0].clone(), &v);
                        matches!(fault_of(&b), Some(RecordFault::RepeatedMove { .. }))
                    });
                    assert!(found, "{name} chunk {c}: no far id repeats a near vertex");
                    twice += 1;
                }
            }
        }
    }
    assert!(past >= 3 && twice >= 3, "the vectors have too few batches with near and far moves ({past}, {twice})");
}

#[test]
fn version2_stream_tables_that_do_not_add_up_are_refused() {
    use DecodeErrorKind as K;
    let b = vector("grid17");
    let f = File::parse(&b);
    let (_, chunks_at, _) = sections(&b).into_iter().find(|s| s.0 == 4).unwrap();
    // a frame longer than its stream
    let mut m = b.clone();
    let at = chunks_at + 1; // the first stream's frame length (its stream is under 128 bytes)
    assert!(f.streams[0][0] < 128 && m[chunks_at] as usize == f.streams[0][0]);
    m[at] = m[chunks_at] + 1;
    reseal_checksums(&mut m);
    let k = kind(run(&m, 1));
    assert!(matches!(k, K::OutOfRange { what: "stream frame length", .. }), "{k:?}");
    // a stream with bytes no record reads
    let sel = f.clone().stream(0, 4);
    let mut g = f.clone();
    g.chunks[0].insert(sel.end, 0);
    g.streams[0][4] += 1;
    let k = kind(run(&g.build(), 1));
    assert!(matches!(k, K::TrailingBytes { what: "selectors", count: 1 }), "{k:?}");
    // every stream cut short by a byte (where it has one)
    for i in 0..STREAMS {
        let mut g = f.clone();
        let r = g.stream(0, i);
        if r.is_empty() {
            continue;
        }
        g.chunks[0].remove(r.end - 1);
        g.streams[0][i] -= 1;
        if i == 0 {
            g.entries[0].records -= 1;
        }
        assert!(run(&g.build(), 1).is_err(), "stream {i} cut short was read");
    }
}

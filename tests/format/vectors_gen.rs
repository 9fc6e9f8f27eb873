//! The `.qlod` test vectors of `format-spec/vectors/`: which meshes, which bake options,
//! and how the expected files are written. Shared (through `#[path]`) by the generator
//! `examples/gen_qlod_vectors.rs` and the test `tests/format/vectors.rs`, so the committed
//! files and the test's expectations come from one definition.
//!
//! Every function here needs `crate::common` (the fixtures of `tests/common`).
#![allow(dead_code)]

use crate::common;
use quadlod::format::{bake, BakeOptions, Baked};
use quadlod::lod::Lod;
use quadlod::simplify::Options;
use quadlod::QuadMesh;
use std::fmt::Write as _;

/// Directory of the vectors, relative to the crate root.
pub const DIR: &str = "format-spec/vectors";

/// One vector: its name, the mesh and the options it is baked with.
pub struct Vector {
    /// File stem.
    pub name: &'static str,
    /// What it exercises.
    pub what: &'static str,
    /// The input mesh (the full level).
    pub mesh: QuadMesh,
    /// Bake options.
    pub opts: BakeOptions,
}

/// The vectors' smoothing and rotation priorities are pinned (the full relaxation step,
/// spread threshold 0.015, the paper's length-only rotation rule) so that tuning the
/// simplifier's defaults does not change the committed files; any change to the
/// simplifier's operations or to the encoder still does.
fn opts(chunk_records: u32, bits: u8) -> BakeOptions {
    let simplify =
        Options { relaxation: 1.0, spread_threshold_rel_mu: 0.015, valence_weight: 0.0, ..Options::default() };
    BakeOptions { chunk_records, bits_per_axis: bits, simplify, ..BakeOptions::default() }
}

/// The vectors.
pub fn vectors() -> Vec<Vector> {
    vec![
        Vector {
            name: "grid4",
            what: "4 x 4 planar grid, 8-bit grid, chunks of 4 records",
            mesh: common::grid(4, 4),
            opts: opts(4, 8),
        },
        Vector {
            name: "sphere3",
            what: "cube-sphere (closed, genus 0), 3 x 3 quads per cube side, 16-bit grid, chunks of 16 records",
            mesh: common::cube(3, true),
            opts: opts(16, 16),
        },
        Vector {
            name: "hole12",
            what: "12 x 12 grid with a 3 x 3 hole (two border loops; vertex and edge rotations, border-side splits), 12-bit grid, chunks of 8 records",
            mesh: common::grid_with_hole(12, 3),
            opts: opts(8, 12),
        },
        Vector {
            name: "cyl14",
            what: "open cylinder, 14 around x 3 along (two borders; a dangling split that moves no face: BorderCount with sel 0), 12-bit grid, chunks of 8 records",
            mesh: common::cylinder(14, 3),
            opts: opts(8, 12),
        },
        Vector {
            name: "cyl11",
            what: "open cylinder, 11 around x 3 along (two borders; a dangling split that moves no face: FaceBorder with sel equal to the valence), 12-bit grid, chunks of 8 records",
            mesh: common::cylinder(11, 3),
            opts: opts(8, 12),
        },
        Vector {
            name: "grid17",
            what: "17 x 17 grid: more than 256 vertices (2-byte ids), 24-bit grid, chunks of 100 records",
            mesh: common::grid(17, 17),
            opts: opts(100, 24),
        },
    ]
}

/// The vectors also committed in format version 1 (`v1/NAME.qlod`, written before
/// version 2; `cyl14` and `cyl11` came after).
pub const V1: [&str; 4] = ["grid4", "sphere3", "hole12", "grid17"];

/// Bakes a vector.
pub fn bake_vector(v: &Vector) -> Baked {
    bake(&v.mesh, None, &v.opts, None).unwrap_or_else(|e| panic!("{}: {e}", v.name))
}

/// The quad counts whose meshes are committed: base, the middle level, full.
pub fn levels_of(lod: &Lod) -> Vec<usize> {
    let (b, f) = (lod.base_quads(), lod.full_quads());
    let mut l = vec![b, (b + f) / 2, f];
    l.dedup();
    l
}

/// The current level as OBJ: dequantized `f32` positions (Rust's shortest round-trip
/// decimal form), faces 1-based, corners in file order.
pub fn obj(lod: &Lod, name: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {name}.qlod at {} quads, {} vertices", lod.quad_count(), lod.vertex_count());
    for p in lod.positions_f32() {
        let _ = writeln!(s, "v {} {} {}", p[0], p[1], p[2]);
    }
    for q in lod.quads() {
        let _ = writeln!(s, "f {} {} {} {}", q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1);
    }
    s
}

/// The current level's grid positions, one vertex per line, then its faces (0-based).
pub fn raw(lod: &Lod) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "quads {} vertices {}", lod.quad_count(), lod.vertex_count());
    for p in lod.positions_raw() {
        let _ = writeln!(s, "v {} {} {}", p[0], p[1], p[2]);
    }
    for q in lod.quads() {
        let _ = writeln!(s, "f {} {} {} {}", q[0], q[1], q[2], q[3]);
    }
    s
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

/// A readable dump of the file's container: header fields, sections, chunk index, level
/// table (everything but the compressed payloads), for writers of other decoders.
pub fn info(bytes: &[u8], lod: &Lod, name: &str) -> String {
    let h = lod.header();
    let mut s = String::new();
    let _ = writeln!(s, "{name}.qlod: {} bytes", bytes.len());
    let _ = writeln!(s, "header (bytes 0..{}):", u32_at(bytes, 8));
    let _ = writeln!(s, "  magic {:?}", std::str::from_utf8(&bytes[0..4]).unwrap());
    let _ = writeln!(s, "  version {}.{}", h.version_major, h.version_minor);
    let _ = writeln!(s, "  header_len {}", u32_at(bytes, 8));
    let _ = writeln!(s, "  flags {:#x}", u32_at(bytes, 12));
    let _ = writeln!(s, "  bits_per_axis {}", h.quant.bits);
    let _ = writeln!(s, "  quads_base {} vertices_base {}", h.quads_base, h.vertices_base);
    let _ = writeln!(s, "  quads_full {} vertices_full {}", h.quads_full, h.vertices_full);
    let _ = writeln!(s, "  chunk_count {} step_full {}", h.chunk_count, h.step_full);
    let _ = writeln!(s, "  tolerance_rel_mu {} ({:#010x})", h.tolerance_rel_mu, h.tolerance_rel_mu.to_bits());
    for (a, o) in ["x", "y", "z"].iter().zip(h.quant.origin) {
        let _ = writeln!(s, "  origin_{a} {o:?} ({:#018x})", o.to_bits());
    }
    let _ = writeln!(s, "  cell {:?} ({:#018x})", h.quant.cell, h.quant.cell.to_bits());
    let _ = writeln!(s, "  header_crc32 {:#010x}", u32_at(bytes, 80));
    let _ = writeln!(s, "sections:");
    let mut at = u32_at(bytes, 8) as usize;
    while at + 24 <= bytes.len() {
        let kind = u32_at(bytes, at);
        let len = u64::from_le_bytes(bytes[at + 8..at + 16].try_into().unwrap()) as usize;
        let kname = match kind {
            1 => "chunk index",
            2 => "level table",
            3 => "base mesh",
            4 => "chunks",
            _ => "unknown",
        };
        let _ = write!(
            s,
            "  at {at}: kind {kind} ({kname}) flags {} length {len} crc32 {:#010x}, payload {}..{}",
            u32_at(bytes, at + 4),
            u32_at(bytes, at + 16),
            at + 24,
            at + 24 + len
        );
        if kind == 3 {
            let _ = write!(s, ", base mesh {} bytes uncompressed", u32_at(bytes, at + 24));
        }
        let _ = writeln!(s);
        at += 24 + len;
    }
    let _ = writeln!(
        s,
        "chunk index: offset compressed_len decompressed_len records quads_end vertices_end error_end crc32"
    );
    for (i, e) in lod.chunks().iter().enumerate() {
        let _ = writeln!(
            s,
            "  {i}: {} {} {} {} {} {} {} {:#010x}",
            e.offset, e.compressed_len, e.decompressed_len, e.records, e.quads_end, e.vertices_end, e.error_end, e.crc
        );
    }
    let _ = writeln!(s, "level table: quads error");
    for (q, e) in lod.levels() {
        let _ = writeln!(s, "  {q} {e} ({:#010x})", e.to_bits());
    }
    // the decompressed payloads of the small vectors, for decoders tested without zstd
    if bytes.len() > 2048 {
        return s;
    }
    let secs = sections_of(bytes);
    let payload = |k: u32| secs.iter().find(|x| x.0 == k).map(|&(_, a, l)| &bytes[a..a + l]).unwrap();
    let base = payload(3);
    let raw = zstd::bulk::decompress(&base[4..], u32_at(base, 0) as usize).unwrap();
    let _ = writeln!(s, "base mesh, decompressed ({} bytes):", raw.len());
    hex(&mut s, &raw);
    let chunks = payload(4);
    for (i, e) in lod.chunks().iter().enumerate() {
        let z = &chunks[e.offset as usize..e.offset as usize + e.compressed_len as usize];
        if h.version_major == 1 {
            let raw = zstd::bulk::decompress(z, e.decompressed_len as usize).unwrap();
            let _ = writeln!(s, "chunk {i}, decompressed ({} bytes, {} records):", raw.len(), e.records);
            hex(&mut s, &raw);
            continue;
        }
        // version 2: the stream table, then one frame per non-empty stream (spec §10)
        let _ = writeln!(s, "chunk {i} ({} records), streams decompressed:", e.records);
        let mut at = 0;
        let mut varint = || {
            let (mut v, mut sh) = (0u64, 0);
            loop {
                let b = z[at];
                at += 1;
                v |= ((b & 0x7f) as u64) << sh;
                sh += 7;
                if b < 0x80 {
                    return v as usize;
                }
            }
        };
        let lens: Vec<(usize, usize)> = quadlod::format::STREAM_NAMES.iter().map(|_| (varint(), varint())).collect();
        let mut pos = at;
        for (name, (n, zl)) in quadlod::format::STREAM_NAMES.iter().zip(lens) {
            // (a frame as long as its stream is the stream stored as it is)
            let raw =
                if zl == n { z[pos..pos + n].to_vec() } else { zstd::bulk::decompress(&z[pos..pos + zl], n).unwrap() };
            pos += zl;
            let _ = writeln!(s, "  stream {name} ({n} bytes, frame {zl} bytes):");
            hex(&mut s, &raw);
        }
    }
    s
}

/// `(kind, payload offset, length)` of each section.
fn sections_of(bytes: &[u8]) -> Vec<(u32, usize, usize)> {
    let mut out = Vec::new();
    let mut at = u32_at(bytes, 8) as usize;
    while at + 24 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at + 8..at + 16].try_into().unwrap()) as usize;
        out.push((u32_at(bytes, at), at + 24, len));
        at += 24 + len;
    }
    out
}

fn hex(s: &mut String, b: &[u8]) {
    for line in b.chunks(32) {
        let _ = write!(s, " ");
        for x in line {
            let _ = write!(s, " {x:02x}");
        }
        let _ = writeln!(s);
    }
}

/// Every expected file of one vector, decoded from `bytes`: `(file name, contents)`. Each
/// level is reached by refining from the base; the caller checks coarsening separately.
pub fn expected_files(name: &str, bytes: &[u8]) -> Vec<(String, Vec<u8>)> {
    let mut lod = Lod::from_bytes(bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut out = vec![(format!("{name}.info.txt"), info(bytes, &lod, name).into_bytes())];
    for n in levels_of(&lod) {
        lod.set_quad_count(n).unwrap_or_else(|e| panic!("{name} at {n}: {e}"));
        out.push((format!("{name}.q{n}.obj"), obj(&lod, name).into_bytes()));
        out.push((format!("{name}.q{n}.raw.txt"), raw(&lod).into_bytes()));
    }
    out
}

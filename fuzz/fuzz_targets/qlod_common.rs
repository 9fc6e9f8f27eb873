#![allow(dead_code)]
//! Shared checks of the `.qlod` targets (included by `qlod.rs` and `qlod_stream.rs`
//! through `#[path]`).

use quadlod::lod::Lod;

/// A mesh state: quads and raw positions.
pub type State = (Vec<[u32; 4]>, Vec<[i32; 3]>);

pub fn state(lod: &Lod) -> State {
    (lod.quads().to_vec(), lod.positions_raw().to_vec())
}

/// Reads every accessor of the current level and checks what must hold of any level a
/// reader produced.
pub fn read_all(lod: &mut Lod) {
    let h = *lod.header();
    let (q, v) = (lod.quad_count(), lod.vertex_count());
    assert!(q >= lod.base_quads() && q <= lod.available_quads() && lod.available_quads() <= lod.full_quads());
    assert_eq!(lod.quads().len(), q);
    assert_eq!(lod.positions_raw().len(), v);
    let max = (1i64 << h.quant.bits) - 1;
    for p in lod.positions_raw() {
        assert!(p.iter().all(|&x| x >= 0 && x as i64 <= max), "position off the grid");
    }
    for quad in lod.quads() {
        assert!(quad.iter().all(|&c| (c as usize) < v), "corner out of range");
    }
    let tris = lod.triangles();
    assert_eq!(tris.len(), 2 * q);
    assert_eq!(lod.positions_f32().len(), v);
    if v > 0 {
        let _ = lod.position_f32(v as u32 - 1);
    }
    let ch = lod.take_changes();
    assert!(ch.vertices.end as usize <= v && ch.faces.end as usize <= q);
    let _ = lod.chunks().len();
    let levels = lod.levels().to_vec();
    for &(n, e) in &levels {
        let _ = lod.error_at(n as usize);
        let l = lod.level_for_error(e);
        assert!(l <= n as usize, "level_for_error({e}) = {l} > {n}");
    }
    let _ = lod.level_for_error(-1.0);
    let _ = lod.level_for_error(f32::INFINITY);
    // every level a reader shows is a valid quad mesh
    lod.to_quad_mesh().expect("a level the reader produced must be a valid quad mesh");
}

/// Visits a few levels derived from `seed`, checking that a level is the same however it
/// is reached.
pub fn walk(lod: &mut Lod, seed: u64) {
    read_all(lod);
    let (base, avail) = (lod.base_quads(), lod.available_quads());
    let span = (avail - base) as u64 + 1;
    let mut x = seed | 1;
    let mut seen: Vec<(usize, State)> = Vec::new();
    for i in 0..6 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let n = match i {
            0 => avail,
            1 => base,
            _ => base + (x % span) as usize,
        };
        if lod.set_quad_count(n).is_err() {
            // the reader stays at a valid level
            read_all(lod);
            assert!(lod.set_quad_count(avail + 1).is_err());
            return;
        }
        assert_eq!(lod.quad_count(), n);
        read_all(lod);
        let s = state(lod);
        if let Some((_, old)) = seen.iter().find(|(m, _)| *m == n) {
            assert!(*old == s, "level {n} differs depending on the path");
        } else {
            seen.push((n, s));
        }
    }
    assert!(lod.set_quad_count(base.wrapping_sub(1)).is_err());
}

/// `bytes` with every checksum recomputed as far as its structure allows (the header's, each
/// chunk's in the index, each section's), so that mutations reach the code behind the
/// checksums: the index, the level table, the base mesh, zstd and the records (small chunks
/// are mostly stored as zstd literals, so a mutated literal is a mutated record).
pub fn fix_crcs(bytes: &[u8]) -> Option<Vec<u8>> {
    if bytes.len() < 84 || bytes[..4] != *b"QLOD" {
        return None;
    }
    let mut b = bytes.to_vec();
    quadlod::format::reseal_checksums(&mut b);
    (b != bytes).then_some(b)
}

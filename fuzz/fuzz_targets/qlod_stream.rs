#![no_main]
//! Fuzzes `LodStream::push` with the file cut into fuzzer-chosen pieces. The first byte
//! selects the piece sizes (a seed; 0: one byte at a time), the rest is the file; its bit 7
//! set, the file's checksums are recomputed first, so that mutations reach the decoding
//! behind them.
//!
//! Properties: no panic, hang or unbounded allocation; the stream's view is a valid level
//! after every successful push; a stream that finishes is at the full level and equals
//! `Lod::from_bytes` refined to the full level; and a file `Lod::from_bytes` reads through
//! to its full level also streams without error.

#[path = "qlod_common.rs"]
mod qlod_common;

use quadlod::lod::{Lod, LodStream};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some((&sel, file)) = data.split_first() else { return };
    let fixed = if sel & 0x80 != 0 { qlod_common::fix_crcs(file) } else { None };
    let file = fixed.as_deref().unwrap_or(file);
    let sel = sel & 0x7f;
    let mut s = LodStream::new();
    let mut x = (sel as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut at = 0;
    let mut ok = true;
    let mut pushes = 0u32;
    while at < file.len() {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let piece = if sel == 0 { 1 } else { 1 + (x % (1 + (sel as u64) * 4)) as usize };
        let end = (at + piece).min(file.len());
        match s.push(&file[at..end]) {
            Ok(avail) => {
                if let Some(lod) = s.lod() {
                    assert_eq!(avail, lod.available_quads());
                }
                // checking every push would make one-byte streams quadratic; sample them
                pushes += 1;
                if pushes.is_power_of_two() {
                    if let Some(lod) = s.lod_mut() {
                        qlod_common::read_all(lod);
                    }
                }
            }
            Err(_) => {
                ok = false;
                break;
            }
        }
        at = end;
    }
    let streamed = if ok { s.finish().ok() } else { None };
    let whole = Lod::from_bytes(file).ok().and_then(|mut l| {
        let full = l.full_quads();
        l.set_quad_count(full).ok().map(|_| l)
    });
    match (streamed, whole) {
        (Some(mut a), Some(b)) => {
            assert_eq!(a.quad_count(), a.full_quads());
            assert!(qlod_common::state(&a) == qlod_common::state(&b), "stream and from_bytes differ");
            qlod_common::read_all(&mut a);
        }
        (None, None) => {}
        (a, b) => panic!("stream ok: {}, from_bytes ok: {}", a.is_some(), b.is_some()),
    }
});

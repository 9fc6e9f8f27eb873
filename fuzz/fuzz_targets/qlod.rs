#![no_main]
//! Fuzzes `Lod::from_bytes`: arbitrary bytes never panic, hang or allocate without bound;
//! if a file opens, moving to several levels (refining and coarsening) either works or
//! fails cleanly leaving a valid level, every accessor works, and a level is the same mesh
//! however it was reached. Each input is read as it is and, with every checksum recomputed,
//! again, so that mutations reach the decoding behind the checksums.

#[path = "qlod_common.rs"]
mod qlod_common;

use quadlod::lod::Lod;

fn check(data: &[u8]) {
    let Ok(mut lod) = Lod::from_bytes(data) else { return };
    let seed = data.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3));
    qlod_common::walk(&mut lod, seed);
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    check(data);
    if let Some(fixed) = qlod_common::fix_crcs(data) {
        check(&fixed);
    }
});

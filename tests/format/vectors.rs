//! The test vectors of `format-spec/vectors/` (see its README):
//! - each committed `.qlod` file decodes to the committed meshes, byte for byte, both by
//!   refining from the base and by coarsening from the full level, and when streamed one
//!   byte at a time;
//! - baking the vector's mesh again gives the committed `.qlod` bytes exactly (this pins
//!   the encoding: a change to the encoder must regenerate the vectors on purpose).

#[path = "vectors_gen.rs"]
pub mod vectors_gen;

use quadlod::lod::{Lod, LodStream};
use std::path::PathBuf;
use vectors_gen::{expected_files, levels_of, obj, raw, vectors, DIR, V1};

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(DIR)
}

const REGENERATE: &str = "cargo run --release --example gen_qlod_vectors";

fn read(file: &str) -> Vec<u8> {
    std::fs::read(dir().join(file)).unwrap_or_else(|e| panic!("{file}: {e} (regenerate with `{REGENERATE}`)"))
}

/// Asserts equal bytes, naming the first differing line.
fn same(file: &str, found: &[u8], expected: &[u8]) {
    if found == expected {
        return;
    }
    let (f, e) = (String::from_utf8_lossy(found), String::from_utf8_lossy(expected));
    let line = f.lines().zip(e.lines()).position(|(a, b)| a != b).unwrap_or(f.lines().count().min(e.lines().count()));
    panic!(
        "{file}: decoded output differs from the committed file at line {}:\n  decoded:   {:?}\n  committed: {:?}",
        line + 1,
        f.lines().nth(line),
        e.lines().nth(line)
    );
}

#[test]
fn vectors_decode_to_the_committed_meshes() {
    // the files of format version 2, and those of version 1 in `v1/`: the same levels
    let v1 = |v: &vectors_gen::Vector| V1.contains(&v.name).then(|| format!("v1/{}.qlod", v.name));
    for (v, file) in vectors()
        .iter()
        .flat_map(|v| [Some(format!("{}.qlod", v.name)), v1(v)].into_iter().flatten().map(move |f| (v, f)))
    {
        let bytes = read(&file);
        let major = u16::from_le_bytes([bytes[4], bytes[5]]);
        assert_eq!(major, if file.starts_with("v1/") { 1 } else { 2 }, "{file}");
        // refining from the base
        let expected = expected_files(v.name, &bytes);
        // (the container dump is of the version 2 file)
        for (file, contents) in expected.iter().filter(|e| major == 2 || !e.0.ends_with(".info.txt")) {
            same(file, contents, &read(file));
        }
        // coarsening from the full level gives the same meshes
        let mut lod = Lod::from_bytes(bytes.clone()).unwrap();
        lod.set_quad_count(lod.full_quads()).unwrap();
        for &n in levels_of(&lod).iter().rev() {
            lod.set_quad_count(n).unwrap();
            same(
                &format!("{}.q{n}.obj (coarsened)", v.name),
                obj(&lod, v.name).as_bytes(),
                &read(&format!("{}.q{n}.obj", v.name)),
            );
            same(
                &format!("{}.q{n}.raw.txt (coarsened)", v.name),
                raw(&lod).as_bytes(),
                &read(&format!("{}.q{n}.raw.txt", v.name)),
            );
        }
        // streamed one byte at a time
        let mut s = LodStream::new();
        for b in &bytes {
            s.push(std::slice::from_ref(b)).unwrap();
        }
        let lod = s.finish().unwrap();
        let full = lod.full_quads();
        same(
            &format!("{}.q{full}.raw.txt (streamed)", v.name),
            raw(&lod).as_bytes(),
            &read(&format!("{}.q{full}.raw.txt", v.name)),
        );
    }
}

#[test]
fn vectors_are_regenerated_byte_for_byte() {
    for v in vectors() {
        let file = format!("{}.qlod", v.name);
        let baked = vectors_gen::bake_vector(&v);
        let committed = read(&file);
        if baked.bytes != committed {
            let at = baked
                .bytes
                .iter()
                .zip(&committed)
                .position(|(a, b)| a != b)
                .unwrap_or(baked.bytes.len().min(committed.len()));
            panic!(
                "{file}: baking {} gives {} bytes that differ from the committed {} bytes first at offset {at}; \
                 if the encoder changed on purpose, regenerate with `{REGENERATE}` and review the diff",
                v.what,
                baked.bytes.len(),
                committed.len()
            );
        }
    }
}

/// The independent decoder of `format-spec/reference/` (Python, written from the spec
/// alone) decodes every vector, of both format versions, to the committed meshes, both ways. Skipped with a message
/// when `python3` or the `zstd` tool is missing.
#[test]
fn the_reference_decoder_written_from_the_spec_agrees() {
    let have = |cmd: &str| std::process::Command::new(cmd).arg("--version").output().is_ok_and(|o| o.status.success());
    if !have("python3") || !have("zstd") {
        eprintln!("skipped: python3 or zstd not found");
        return;
    }
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("format-spec/reference/qlod_decode.py");
    let out = std::process::Command::new("python3").arg(&script).output().unwrap();
    assert!(out.status.success(), "{}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    // each vector in version 2 and in version 1
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(stdout.lines().filter(|l| l.ends_with(": ok")).count(), vectors().len() + V1.len(), "{stdout}");
    // the version 2 vectors name moved vertices in each of the three ways of spec §8.2
    let mut kinds = [0u64; 3];
    for l in stdout.lines().filter_map(|l| l.split("ring 1 / ring 2 / far: ").nth(1)) {
        for (k, x) in kinds.iter_mut().zip(l.trim_end_matches(": ok").split(" / ")) {
            *k += x.parse::<u64>().unwrap();
        }
    }
    assert!(kinds.iter().all(|&k| k > 0), "moves near ring 1 / ring 2 / far: {kinds:?}\n{stdout}");
    // and some dangling splits move no face (spec §8.3)
    let empty: u64 = stdout
        .lines()
        .filter_map(|l| l.split("splits moving no face: ").nth(1)?.split(';').next()?.parse::<u64>().ok())
        .sum();
    assert!(empty >= 2, "{stdout}");
}

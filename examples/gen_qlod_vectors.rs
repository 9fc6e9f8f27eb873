//! Writes the `.qlod` test vectors of `format-spec/vectors/` (see its README): for each
//! vector the baked file and the meshes it must decode to.
//!
//! ```text
//! cargo run --release --example gen_qlod_vectors
//! ```
//!
//! `tests/format/vectors.rs` checks that the committed files are exactly what this writes.

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "../tests/format/vectors_gen.rs"]
mod vectors_gen;

use std::path::Path;

fn main() -> std::io::Result<()> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(vectors_gen::DIR);
    std::fs::create_dir_all(&dir)?;
    for v in vectors_gen::vectors() {
        let baked = vectors_gen::bake_vector(&v);
        std::fs::write(dir.join(format!("{}.qlod", v.name)), &baked.bytes)?;
        for (file, contents) in vectors_gen::expected_files(v.name, &baked.bytes) {
            std::fs::write(dir.join(file), contents)?;
        }
        let r = &baked.report;
        println!(
            "{}: {} bytes, quads {} -> {}, {} chunks; records: {} splits, {} move batches ({} moves), {} vertex rotations, {} edge rotations",
            v.name,
            r.file_bytes,
            r.quads_base,
            r.quads_full,
            r.chunk_count,
            r.records.split_count,
            r.records.move_batches,
            r.records.move_count,
            r.records.vertex_rotation_count,
            r.records.edge_rotation_count
        );
    }
    Ok(())
}

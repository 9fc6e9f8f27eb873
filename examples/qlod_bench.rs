//! Size and speed of the `.qlod` format on the shared meshes (issue 5's table).
//!
//! `cargo run --release --example qlod_bench -- [--tolerance R]... [MESH...]`
//! Prints one row per mesh: quads full/base, file size against three baselines (the same
//! format with the full mesh as base and no records; quantized positions + u32 indices +
//! zstd; GLB; OBJ), bytes per record kind, throughput of refine and coarsen (single core,
//! decompression included; the first, validating pass separately), and the largest
//! deviation from the simplifier. Ratios and timings only; nothing is asserted.

use quadlod::format::{bake, encode_full, BakeOptions};
use quadlod::lod::Lod;
use quadlod::{io, validate, RepairOptions, ValidMesh};
use std::time::Instant;

fn main() {
    let mut tols = Vec::new();
    let mut names = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--tolerance" {
            tols.push(args.next().and_then(|t| t.parse::<f64>().ok()).expect("--tolerance R"));
        } else {
            names.push(a);
        }
    }
    if tols.is_empty() {
        tols.push(BakeOptions::default().tolerance_rel_mu);
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/meshes");
    if names.is_empty() {
        names = [
            "knight.off",
            "fandisk_quad.off",
            "spot_quad.obj",
            "woody.obj",
            "fertility.off",
            "fandisk.obj",
            "demosthenes.obj",
            "moai.obj",
            "bunny.obj",
            "amo.ply",
            "spot_control.obj",
            "beetle.obj",
        ]
        .map(String::from)
        .to_vec();
    }
    println!("| mesh | tol | quads full/base | qlod B | B/quad | vs qlod-base | vs raw+zstd | vs GLB | vs OBJ | B/split | B/move | moves/split | B/rot | refine Mrec/s | coarsen Mrec/s | first pass Mrec/s | full refine ms | max dev (mu) | bake s |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for name in &names {
        let path = dir.join(name);
        let Ok(poly) = io::read_mesh(&path) else {
            println!("| {name} | skipped: cannot read |");
            continue;
        };
        let Ok(v) = validate(&poly, &RepairOptions::default()) else {
            println!("| {name} | skipped: invalid |");
            continue;
        };
        let (m0, reference) = match v.mesh {
            ValidMesh::Quad(q) => (q, None),
            ValidMesh::Tri(t) => match quadlod::quadrangulate::quadrangulate(&t, &Default::default(), None) {
                Ok(q) => (q.mesh, Some(t)),
                Err(e) => {
                    println!("| {name} | skipped: {e} |");
                    continue;
                }
            },
        };
        for &tol in &tols {
            let opts = BakeOptions { tolerance_rel_mu: tol, ..BakeOptions::default() };
            let t = Instant::now();
            let baked = match bake(&m0, reference.as_ref(), &opts, None) {
                Ok(b) => b,
                Err(e) => {
                    println!("| {name} | bake failed: {e} |");
                    continue;
                }
            };
            let bake_s = t.elapsed().as_secs_f64();
            let r = &baked.report;
            let full = encode_full(&m0, &opts).unwrap().len();
            // quantized positions (3 x u16 or u32) + 4 x u32 per quad, zstd -19
            let q = quadlod::format::Quant::over(m0.positions(), opts.bits_per_axis);
            let mut raw = Vec::new();
            for &p in m0.positions() {
                for c in q.quantize(p) {
                    raw.extend_from_slice(&(c as u16).to_le_bytes());
                }
            }
            for f in m0.faces() {
                for v in f {
                    raw.extend_from_slice(&v.to_le_bytes());
                }
            }
            let rawz = zstd::bulk::compress(&raw, 19).unwrap().len();
            // GLB: f32 positions, u32 triangle indices, ~1 KB of JSON and headers
            let glb = 12 * m0.vertex_count() + 24 * m0.quad_count() + 1024;
            let mut obj = Vec::new();
            io::write_mesh_to(&mut obj, &m0.to_poly(), io::Format::Obj, &Default::default()).unwrap();
            let rb = &r.records;
            let records = rb.split_count + rb.move_count + rb.vertex_rotation_count + rb.edge_rotation_count;
            let mut lod = Lod::from_bytes(baked.bytes.clone()).unwrap();
            let t = Instant::now();
            lod.set_quad_count(lod.full_quads()).unwrap();
            let first = t.elapsed().as_secs_f64();
            let (mut up, mut down) = (f64::MAX, f64::MAX);
            for _ in 0..5 {
                let mut fresh = Lod::from_bytes(baked.bytes.clone()).unwrap();
                fresh.set_quad_count(fresh.full_quads()).unwrap();
                fresh.set_quad_count(fresh.base_quads()).unwrap();
                // a reader that saw every chunk once: now measure with decompression
                let t = Instant::now();
                fresh.set_quad_count(fresh.full_quads()).unwrap();
                up = up.min(t.elapsed().as_secs_f64());
                let t = Instant::now();
                fresh.set_quad_count(fresh.base_quads()).unwrap();
                down = down.min(t.elapsed().as_secs_f64());
            }
            let rots = rb.vertex_rotation_count + rb.edge_rotation_count;
            println!(
                "| {name} | {tol} | {}/{} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {:.1} | {:.1} | {:.2} | {:.3} | {:.1} |",
                r.quads_full,
                r.quads_base,
                r.file_bytes,
                r.file_bytes as f64 / r.quads_full as f64,
                r.file_bytes as f64 / full as f64,
                r.file_bytes as f64 / rawz as f64,
                r.file_bytes as f64 / glb as f64,
                r.file_bytes as f64 / obj.len() as f64,
                rb.splits as f64 / rb.split_count.max(1) as f64,
                rb.moves as f64 / rb.move_count.max(1) as f64,
                rb.move_count as f64 / rb.split_count.max(1) as f64,
                (rb.vertex_rotations + rb.edge_rotations) as f64 / rots.max(1) as f64,
                records as f64 / up / 1e6,
                records as f64 / down / 1e6,
                records as f64 / first / 1e6,
                up * 1e3,
                r.max_deviation_rel_mu,
                bake_s,
            );
            eprintln!("{name} tol {tol}: qlod-base {full} B, raw+zstd {rawz} B, GLB ~{glb} B, OBJ {} B; raw records {} B (bincode varints would be {} B); file {} B = header {} + index {} + levels {} + base {} + chunks {}", obj.len(), rb.raw, rb.bincode, r.file_bytes, r.header_bytes, r.index_bytes, r.levels_bytes, r.base_bytes, r.chunk_bytes);
        }
    }
}

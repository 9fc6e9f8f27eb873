//! Size, speed and memory of the `.qlod` format on the shared meshes (issue 5's table).
//!
//! `cargo run --release --example qlod_bench -- [--tolerance R]... [MESH...]`
//!
//! One row per mesh and tolerance: quads full/base; file size against (a) the same format
//! with the full mesh as base and no records ([`encode_full`]), (b) the full mesh as GLB
//! (f32 positions, u32 triangle indices, each quad split on its shorter diagonal; written
//! here and read back with the `gltf` crate) and (c) OBJ (`io::write_mesh_to`); bytes per
//! quad; uncompressed bytes per record by kind; refine (base -> full) and coarsen
//! (full -> base) throughput on this thread, decompression included, in file records per
//! second (a move batch is one record) and in operations per second (each move counted);
//! the first, validating refine separately; the reader's peak heap against the full mesh's
//! size and the allocations made while moving between levels (a counting global
//! allocator); and the largest deviation from the simplifier's levels in mu(n).
//! Timings are the best of 5 runs; nothing is asserted.

use quadlod::format::{bake, encode_full, BakeOptions};
use quadlod::lod::Lod;
use quadlod::{io, validate, QuadMesh, RepairOptions, ValidMesh};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::Instant;

/// Counts allocations and live / peak heap bytes.
struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Relaxed);
        let live = LIVE.fetch_add(l.size(), Relaxed) + l.size();
        PEAK.fetch_max(live, Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.fetch_sub(l.size(), Relaxed);
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Relaxed);
        if new > l.size() {
            let live = LIVE.fetch_add(new - l.size(), Relaxed) + new - l.size();
            PEAK.fetch_max(live, Relaxed);
        } else {
            LIVE.fetch_sub(l.size() - new, Relaxed);
        }
        unsafe { System.realloc(p, l, new) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Starts a measurement: returns (allocations so far, live bytes), resets the peak.
fn mark() -> (usize, usize) {
    let live = LIVE.load(Relaxed);
    PEAK.store(live, Relaxed);
    (ALLOCS.load(Relaxed), live)
}

/// `m0` as a GLB file: f32 positions, u32 triangle indices (each quad on its shorter
/// diagonal), one mesh, one node.
fn glb(m0: &QuadMesh) -> Vec<u8> {
    let mut bin = Vec::new();
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for p in m0.positions() {
        for (a, x) in [p.x as f32, p.y as f32, p.z as f32].into_iter().enumerate() {
            lo[a] = lo[a].min(x);
            hi[a] = hi[a].max(x);
            bin.extend_from_slice(&x.to_le_bytes());
        }
    }
    let pos_len = bin.len();
    let tris = m0.triangulate_shorter_diagonal();
    for t in &tris {
        for v in t {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    let idx_len = bin.len() - pos_len;
    let json = format!(
        concat!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],"#,
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],"#,
            r#""buffers":[{{"byteLength":{bl}}}],"#,
            r#""bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{pl},"target":34962}},"#,
            r#"{{"buffer":0,"byteOffset":{pl},"byteLength":{il},"target":34963}}],"#,
            r#""accessors":[{{"bufferView":0,"componentType":5126,"count":{nv},"type":"VEC3","min":[{l0},{l1},{l2}],"max":[{h0},{h1},{h2}]}},"#,
            r#"{{"bufferView":1,"componentType":5125,"count":{ni},"type":"SCALAR"}}]}}"#
        ),
        bl = bin.len(),
        pl = pos_len,
        il = idx_len,
        nv = m0.vertex_count(),
        ni = 3 * tris.len(),
        l0 = lo[0],
        l1 = lo[1],
        l2 = lo[2],
        h0 = hi[0],
        h1 = hi[1],
        h2 = hi[2],
    );
    let mut json = json.into_bytes();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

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
        let Ok(rd) = std::fs::read_dir(&dir) else {
            println!("skipped: {} not found", dir.display());
            return;
        };
        names = rd
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| [".obj", ".ply", ".off"].iter().any(|x| n.ends_with(x)))
            .collect();
        names.sort();
    }
    println!(
        "| mesh | tol | quads full/base | qlod B | B/quad | vs (a) full-as-base | vs GLB | vs OBJ | B/split | B/move | \
         moves/split | B/rot | refine Mrec/s | coarsen Mrec/s | refine Mops/s | first refine Mrec/s | \
         full refine ms | reader peak / full mesh | allocs in 10 passes | max dev (mu) | bake s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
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
            // (as the command line converts: the quads of a mixed input stay)
            ValidMesh::Tri(t) => {
                match quadlod::quadrangulate::quadrangulate_polygons(&t, &v.face_origin, &Default::default(), None) {
                    Ok(q) => (q.mesh, Some(t)),
                    Err(e) => {
                        println!("| {name} | skipped: {e} |");
                        continue;
                    }
                }
            }
        };
        let glb = glb(&m0);
        if let Err(e) = gltf::Gltf::from_slice(&glb) {
            println!("| {name} | GLB does not read back: {e} |");
            continue;
        }
        let mut obj = Vec::new();
        io::write_mesh_to(&mut obj, &m0.to_poly(), io::Format::Obj, &Default::default()).unwrap();
        // the full mesh's own size in memory: f32 positions and u32 quads
        let mesh_bytes = 12 * m0.vertex_count() + 16 * m0.quad_count();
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
            let rb = &r.records;
            let ops = rb.split_count + rb.move_count + rb.vertex_rotation_count + rb.edge_rotation_count;
            let bytes = baked.bytes.clone();
            let (_, live0) = mark();
            let mut lod = Lod::from_bytes(baked.bytes.clone()).unwrap();
            let records: u64 = lod.chunks().iter().map(|c| c.records as u64).sum();
            let t = Instant::now();
            lod.set_quad_count(lod.full_quads()).unwrap();
            let first = t.elapsed().as_secs_f64();
            // the reader's heap, without the file bytes it owns
            let peak = PEAK.load(Relaxed) - live0 - bytes.len();
            let (a0, _) = mark();
            let (mut up, mut down) = (f64::MAX, f64::MAX);
            for _ in 0..5 {
                let t = Instant::now();
                lod.set_quad_count(lod.base_quads()).unwrap();
                down = down.min(t.elapsed().as_secs_f64());
                let t = Instant::now();
                lod.set_quad_count(lod.full_quads()).unwrap();
                up = up.min(t.elapsed().as_secs_f64());
            }
            let allocs = ALLOCS.load(Relaxed) - a0;
            drop(lod);
            let rots = rb.vertex_rotation_count + rb.edge_rotation_count;
            println!(
                "| {name} | {tol} | {}/{} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | \
                 {:.1} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | {allocs} | {:.3} | {:.1} |",
                r.quads_full,
                r.quads_base,
                r.file_bytes,
                r.file_bytes as f64 / r.quads_full as f64,
                r.file_bytes as f64 / full as f64,
                r.file_bytes as f64 / glb.len() as f64,
                r.file_bytes as f64 / obj.len() as f64,
                rb.splits as f64 / rb.split_count.max(1) as f64,
                rb.moves as f64 / rb.move_count.max(1) as f64,
                rb.move_count as f64 / rb.split_count.max(1) as f64,
                (rb.vertex_rotations + rb.edge_rotations) as f64 / rots.max(1) as f64,
                records as f64 / up / 1e6,
                records as f64 / down / 1e6,
                ops as f64 / up / 1e6,
                records as f64 / first / 1e6,
                up * 1e3,
                peak as f64 / mesh_bytes as f64,
                r.max_deviation_rel_mu,
                bake_s,
            );
            eprintln!(
                "{name} tol {tol}: (a) {full} B, GLB {} B, OBJ {} B; {records} file records ({ops} ops); raw records {} B \
                 (bincode varints would be {} B); file {} B = header {} + index {} + levels {} + base {} + chunks {}; \
                 move batches {} ({:.2} B/batch incl. moves)",
                glb.len(),
                obj.len(),
                rb.raw,
                rb.bincode,
                r.file_bytes,
                r.header_bytes,
                r.index_bytes,
                r.levels_bytes,
                r.base_bytes,
                r.chunk_bytes,
                rb.move_batches,
                rb.moves as f64 / rb.move_batches.max(1) as f64,
            );
        }
    }
}

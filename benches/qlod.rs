//! The `.qlod` reader: refine (base -> full) and coarsen (full -> base) on one thread,
//! decompression included, with throughput in file records (a move batch is one record).
//! Uses fertility.off and bunny.obj from `../shared/data/meshes` when present (baked once at
//! start-up), otherwise a generated 64 x 64 wavy grid. Nothing is asserted; the issue-5
//! table with sizes and memory is `cargo run --release --example qlod_bench`.
//!
//! `cargo bench --bench qlod`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use quadlod::format::{bake, BakeOptions};
use quadlod::lod::Lod;
use quadlod::{io, validate, QuadMesh, RepairOptions, TriMesh, ValidMesh};
use std::path::Path;

fn wavy(n: u32) -> QuadMesh {
    let mut p = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
            p.push(glam::DVec3::new(x, y, 0.2 * (7.0 * x).sin() * (5.0 * y).cos()));
        }
    }
    let f: Vec<[u32; 4]> = (0..n)
        .flat_map(|j| (0..n).map(move |i| (j, i)))
        .map(|(j, i)| {
            let a = j * (n + 1) + i;
            [a, a + 1, a + n + 2, a + n + 1]
        })
        .collect();
    QuadMesh::from_faces(p, &f).unwrap()
}

fn load(path: &Path) -> Option<(QuadMesh, Option<TriMesh>)> {
    let v = validate(&io::read_mesh(path).ok()?, &RepairOptions::default()).ok()?;
    match v.mesh {
        ValidMesh::Quad(q) => Some((q, None)),
        ValidMesh::Tri(t) => {
            let q = quadlod::quadrangulate::quadrangulate(&t, &Default::default(), None).ok()?;
            Some((q.mesh, Some(t)))
        }
    }
}

fn inputs() -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/meshes"));
    let mut out = Vec::new();
    for name in ["fertility.off", "bunny.obj"] {
        if let Some((m0, r)) = load(&dir.join(name)) {
            out.push((name.to_string(), bake(&m0, r.as_ref(), &BakeOptions::default(), None).unwrap().bytes));
        }
    }
    if out.is_empty() {
        out.push(("wavy64".into(), bake(&wavy(64), None, &BakeOptions::default(), None).unwrap().bytes));
    }
    out
}

fn reader(c: &mut Criterion) {
    let mut g = c.benchmark_group("qlod");
    g.sample_size(20);
    for (name, bytes) in inputs() {
        let mut lod = Lod::from_bytes(bytes.clone()).unwrap();
        let records: u64 = lod.chunks().iter().map(|c| c.records as u64).sum();
        g.throughput(Throughput::Elements(records));
        // first pass validates every record: a fresh reader each time
        g.bench_with_input(BenchmarkId::new("open_and_validating_refine", &name), &bytes, |b, bytes| {
            b.iter(|| {
                let mut l = Lod::from_bytes(bytes.clone()).unwrap();
                l.set_quad_count(l.full_quads()).unwrap();
                l.quad_count()
            })
        });
        lod.set_quad_count(lod.full_quads()).unwrap();
        g.bench_function(BenchmarkId::new("refine_and_coarsen", &name), |b| {
            b.iter(|| {
                lod.set_quad_count(lod.base_quads()).unwrap();
                lod.set_quad_count(lod.full_quads()).unwrap();
            })
        });
    }
    g.finish();
}

criterion_group!(benches, reader);
criterion_main!(benches);

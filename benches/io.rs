//! Reading, validating and writing meshes. Uses `../shared/data/meshes` when it exists
//! (amo.ply, bunny.obj), otherwise a generated grid written in each format. Throughput is
//! reported per input byte so formats compare directly; nothing is asserted.
//!
//! `cargo bench --bench io`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use quadlod::io::{self, Format, WriteOptions};
use quadlod::{validate, PolyMesh, RepairOptions};
use std::hint::black_box;
use std::path::Path;

/// A 300 x 300 quad grid (90,000 quads) with a little relief.
fn grid() -> PolyMesh {
    let n = 300u32;
    let mut pos = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
            pos.push(glam::DVec3::new(x, y, 0.1 * (7.0 * x).sin() * (5.0 * y).cos()));
        }
    }
    let faces: Vec<[u32; 4]> = (0..n)
        .flat_map(|j| (0..n).map(move |i| (j, i)))
        .map(|(j, i)| {
            let a = j * (n + 1) + i;
            [a, a + 1, a + n + 2, a + n + 1]
        })
        .collect();
    PolyMesh::from_faces(pos, &faces)
}

fn inputs() -> Vec<(String, Vec<u8>, Format)> {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/meshes"));
    let mut out = Vec::new();
    for name in ["amo.ply", "bunny.obj", "fertility.off"] {
        if let Ok(bytes) = std::fs::read(dir.join(name)) {
            out.push((name.to_string(), bytes, Format::from_path(Path::new(name)).unwrap()));
        }
    }
    let g = grid();
    for (format, opts, label) in [
        (Format::Obj, WriteOptions::default(), "grid.obj"),
        (Format::Off, WriteOptions::default(), "grid.off"),
        (Format::Ply, WriteOptions::default(), "grid-binary.ply"),
        (Format::Ply, WriteOptions::ascii(), "grid-ascii.ply"),
    ] {
        let mut bytes = Vec::new();
        io::write_mesh_to(&mut bytes, &g, format, &opts).unwrap();
        out.push((label.to_string(), bytes, format));
    }
    out
}

fn bench(c: &mut Criterion) {
    let inputs = inputs();
    let mut read = c.benchmark_group("read");
    for (name, bytes, format) in &inputs {
        read.throughput(Throughput::Bytes(bytes.len() as u64));
        read.bench_with_input(BenchmarkId::from_parameter(name), bytes, |b, bytes| {
            b.iter(|| io::read_mesh_bytes(black_box(bytes), *format, "bench").unwrap())
        });
    }
    read.finish();

    let mut val = c.benchmark_group("validate");
    val.sample_size(20);
    for (name, bytes, format) in &inputs {
        let m = io::read_mesh_bytes(bytes, *format, "bench").unwrap();
        val.throughput(Throughput::Elements(m.corners.len() as u64));
        val.bench_with_input(BenchmarkId::from_parameter(name), &m, |b, m| {
            b.iter(|| validate(black_box(m), &RepairOptions::default()).unwrap())
        });
    }
    val.finish();

    // The half-edge constructor alone, on validate's output: the share of validate spent
    // re-checking invariants in `NGonMesh::from_corners`.
    let mut build = c.benchmark_group("from_corners");
    build.sample_size(20);
    for (name, bytes, format) in &inputs {
        let m = io::read_mesh_bytes(bytes, *format, "bench").unwrap();
        let poly = validate(&m, &RepairOptions::default()).unwrap().mesh.to_poly();
        build.throughput(Throughput::Elements(poly.corners.len() as u64));
        build.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| {
                if poly.all_faces_have_arity(4) {
                    quadlod::QuadMesh::from_corners(poly.positions.clone(), poly.corners.clone()).map(|_| ()).unwrap()
                } else {
                    quadlod::TriMesh::from_corners(poly.positions.clone(), poly.corners.clone()).map(|_| ()).unwrap()
                }
            })
        });
    }
    build.finish();

    let mut write = c.benchmark_group("write");
    let m = io::read_mesh_bytes(&inputs[0].1, inputs[0].2, "bench").unwrap();
    for (format, opts, label) in [
        (Format::Obj, WriteOptions::default(), "obj"),
        (Format::Ply, WriteOptions::default(), "ply-binary"),
        (Format::Ply, WriteOptions::ascii(), "ply-ascii"),
    ] {
        write.bench_function(BenchmarkId::new(label, &inputs[0].0), |b| {
            b.iter(|| {
                let mut out = Vec::with_capacity(1 << 20);
                io::write_mesh_to(&mut out, black_box(&m), format, &opts).unwrap();
                out
            })
        });
    }
    write.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Throughput of the tri-to-quad conversion on ~1M-triangle meshes, in triangles per
//! second (criterion's "elements"). `TriMesh::from_faces` on the same triangles is the
//! baseline of the same run: the conversion should cost about as much as building and
//! checking its input.
//!
//! `cargo bench --bench quadrangulate`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use quadlod::quadrangulate::{quadrangulate, Options};
use quadlod::TriMesh;
use std::hint::black_box;

#[path = "../tests/quadrangulate/read.rs"]
#[allow(dead_code)]
mod read;
#[path = "../tests/quadrangulate/shapes.rs"]
#[allow(dead_code)]
mod shapes;

fn meshes() -> Vec<(String, TriMesh)> {
    // 20 · 4^8 = 1,310,720 triangles
    let mut out = vec![("bumpy_sphere_1.3M".to_string(), shapes::bumpy_sphere(8))];
    // the Stanford bunny subdivided twice: 69,451 · 16 = 1,111,216 triangles
    let bunny = std::path::Path::new("../shared/data/meshes/bunny.obj");
    match read::read_tri(bunny) {
        Ok(t) => out.push(("bunny_x16_1.1M".to_string(), shapes::subdivide(&t, 2))),
        Err(e) => println!("bunny skipped: {e}"),
    }
    out
}

fn bench(c: &mut Criterion) {
    for (name, tri) in meshes() {
        let mut g = c.benchmark_group(name);
        g.throughput(Throughput::Elements(tri.triangle_count() as u64));
        g.sample_size(10);
        g.bench_function("quadrangulate", |b| {
            b.iter(|| quadrangulate(black_box(&tri), &Options::default(), None).unwrap())
        });
        g.bench_function("quadrangulate_paper_step1", |b| {
            b.iter(|| quadrangulate(black_box(&tri), &Options { augment_budget: 0 }, None).unwrap())
        });
        let faces: Vec<[u32; 3]> = tri.faces().collect();
        g.bench_function("baseline_trimesh_from_faces", |b| {
            b.iter(|| TriMesh::from_faces(black_box(tri.positions().to_vec()), black_box(&faces)).unwrap())
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Speed of the quad simplifier (issue 4), in quads removed per second (criterion's
//! "elements"), smoothing and the reference index included, on one core.
//!
//! The paper's Table 1 reference point is the Stanford bunny, 35K -> 3K quads in 85 s on a
//! 2.4 GHz Core2; the target is 100x that (0.85 s). The same run measures the tri-to-quad
//! conversion of the same bunny as a baseline, so that the ratio `simplify / quadrangulate`
//! can be compared across machines and loads.
//!
//! `cargo bench --bench simplify` (the shared meshes are needed; without them a generated
//! 16K-quad torus is used).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use quadlod::oplog::NullSink;
use quadlod::quadrangulate::quadrangulate;
use quadlod::simplify::{Options, Simplifier, Target};
use quadlod::{QuadMesh, TriMesh, ValidMesh};
use std::hint::black_box;

fn load(name: &str) -> Option<(QuadMesh, Option<TriMesh>)> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/meshes").join(name);
    let poly = quadlod::io::read_mesh(&path).ok()?;
    match quadlod::validate(&poly, &Default::default()).ok()?.mesh {
        ValidMesh::Tri(t) => Some((quadrangulate(&t, &Default::default(), None).ok()?.mesh, Some(t))),
        ValidMesh::Quad(q) => Some((q, None)),
    }
}

fn torus(nu: u32, nv: u32) -> QuadMesh {
    let mut p = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            let (u, v) = (i as f64 / nu as f64 * std::f64::consts::TAU, j as f64 / nv as f64 * std::f64::consts::TAU);
            let r = 1.0 + 0.35 * v.cos();
            p.push(glam::DVec3::new(r * u.cos(), r * u.sin(), 0.35 * v.sin()));
        }
    }
    let id = |i: u32, j: u32| (i % nu) * nv + j % nv;
    let faces: Vec<[u32; 4]> =
        (0..nu).flat_map(|i| (0..nv).map(move |j| [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)])).collect();
    QuadMesh::from_faces(p, &faces).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut cases: Vec<(String, QuadMesh, Option<TriMesh>, Vec<usize>)> = Vec::new();
    match load("bunny.obj") {
        Some((q, t)) => cases.push(("bunny".into(), q, t, vec![11_000, 5_000, 3_000])),
        None => println!("../shared/data/meshes/bunny.obj not found: bunny skipped"),
    }
    if let Some((q, t)) = load("amo.ply") {
        let n = q.quad_count();
        cases.push(("amo".into(), q, t, vec![n / 7]));
    }
    if cases.is_empty() {
        cases.push(("torus_16k".into(), torus(256, 64), None, vec![16_384 / 7]));
    }
    for (name, m0, reference, targets) in &cases {
        let mut g = c.benchmark_group(format!("simplify_{name}_{}", m0.quad_count()));
        g.sample_size(10);
        for &n in targets {
            g.throughput(Throughput::Elements((m0.quad_count() - n) as u64));
            g.bench_function(format!("to_{n}"), |b| {
                b.iter(|| {
                    let mut s = Simplifier::new(black_box(m0), reference.as_ref(), Options::default()).unwrap();
                    s.run(Target::Quads(n), &mut NullSink, None)
                })
            });
        }
        if let Some(t) = reference {
            g.throughput(Throughput::Elements(t.triangle_count() as u64));
            g.bench_function("baseline_quadrangulate", |b| {
                b.iter(|| quadrangulate(black_box(t), &Default::default(), None).unwrap())
            });
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

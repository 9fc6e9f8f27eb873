//! Closest-point queries on `TriangleBvh`: throughput on a generated 1M-triangle mesh, and
//! the speed-up over brute force on a small mesh. Reports only; nothing is asserted.
//!
//! `cargo bench --bench surface` (criterion prints queries/s as "elements/s"; the last
//! lines give the build time and the BVH / brute-force ratio measured in the same run).

use criterion::{criterion_group, BatchSize, Criterion, Throughput};
use glam::DVec3;
use quadlod::surface::{closest_point_on_triangle, TriangleBvh};
use std::hint::black_box;
use std::time::Instant;

/// A bumpy torus with `2 * nu * nv` triangles.
fn torus(nu: u32, nv: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut p = Vec::with_capacity((nu * nv) as usize);
    for j in 0..nv {
        for i in 0..nu {
            let u = i as f64 / nu as f64 * std::f64::consts::TAU;
            let v = j as f64 / nv as f64 * std::f64::consts::TAU;
            let r = 0.35 + 0.03 * (13.0 * u).sin() * (17.0 * v).sin();
            p.push(DVec3::new((1.0 + r * v.cos()) * u.cos(), (1.0 + r * v.cos()) * u.sin(), r * v.sin()));
        }
    }
    let mut t = Vec::with_capacity((2 * nu * nv) as usize);
    for j in 0..nv {
        for i in 0..nu {
            let a = j * nu + i;
            let b = j * nu + (i + 1) % nu;
            let c = ((j + 1) % nv) * nu + (i + 1) % nu;
            let d = ((j + 1) % nv) * nu + i;
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    (p, t)
}

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `n` jittered surface samples in random order, with the triangle each was taken from.
fn samples(p: &[DVec3], t: &[[u32; 3]], n: usize, jitter: f64) -> Vec<(DVec3, u32)> {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    (0..n)
        .map(|_| {
            let k = ((rng.next() * t.len() as f64) as usize).min(t.len() - 1);
            let [a, b, c] = t[k].map(|v| p[v as usize]);
            let (mut x, mut y) = (rng.next(), rng.next());
            if x + y > 1.0 {
                (x, y) = (1.0 - x, 1.0 - y);
            }
            let j = DVec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5) * (2.0 * jitter);
            (a + (b - a) * x + (c - a) * y + j, k as u32)
        })
        .collect()
}

fn brute(p: &[DVec3], t: &[[u32; 3]], q: DVec3) -> f64 {
    t.iter()
        .map(|tri| {
            let [a, b, c] = tri.map(|v| p[v as usize]);
            (closest_point_on_triangle(q, a, b, c).0 - q).length_squared()
        })
        .fold(f64::INFINITY, f64::min)
}

const BATCH: usize = 100_000;

/// CPU time of this thread in seconds (Linux `/proc`, 10 ms ticks; 0 elsewhere). The
/// machine may be shared, so wall time alone overstates the cost.
fn cpu_time() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/thread-self/stat") else { return 0.0 };
    let Some(rest) = s.rsplit_once(')').map(|(_, r)| r) else { return 0.0 };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    // fields after the command name start at "state" (field 3); utime = 14, stime = 15
    (tick(11) + tick(12)) / 100.0
}

fn big(c: &mut Criterion) {
    let (p, t) = torus(1000, 500);
    assert_eq!(t.len(), 1_000_000);
    let t0 = Instant::now();
    let bvh = TriangleBvh::new(&p, &t).unwrap();
    let build = t0.elapsed();
    // edge length is about 2*pi/1000 = 0.0063; jitter by about one edge
    let qs = samples(&p, &t, 1_000_000, 0.006);
    let mut g = c.benchmark_group("bvh_1M_triangles");
    g.sample_size(10).throughput(Throughput::Elements(BATCH as u64));
    let mut off = 0usize;
    g.bench_function("closest", |b| {
        b.iter_batched(
            || {
                off = (off + BATCH) % qs.len();
                off
            },
            |o| {
                for &(q, _) in &qs[o..o + BATCH] {
                    black_box(bvh.closest(q));
                }
            },
            BatchSize::SmallInput,
        )
    });
    g.bench_function("closest_hinted_source_triangle", |b| {
        b.iter(|| {
            for &(q, k) in &qs[..BATCH] {
                black_box(bvh.closest_hinted(q, k));
            }
        })
    });
    g.bench_function("distance_sq_hinted_source_triangle", |b| {
        b.iter(|| {
            for &(q, k) in &qs[..BATCH] {
                black_box(bvh.distance_sq_hinted(q, k));
            }
        })
    });
    g.finish();
    // one plain pass over all 1M queries, timed directly
    let (t1, c1) = (Instant::now(), cpu_time());
    let mut s = 0.0;
    for &(q, _) in &qs {
        s += bvh.closest(q).dist_sq;
    }
    let (all, cpu) = (t1.elapsed().as_secs_f64(), cpu_time() - c1);
    black_box(s);
    // the same queries in surface order, each warm-started from the previous answer (how
    // the Hausdorff sampler and the simplifier query)
    let mut sorted = qs.clone();
    sorted.sort_by_key(|&(_, k)| k);
    let (t2, c2) = (Instant::now(), cpu_time());
    let mut hint = 0;
    for &(q, _) in &sorted {
        let h = bvh.closest_hinted(q, hint);
        hint = h.triangle;
        s += h.dist_sq;
    }
    let (coh, coh_cpu) = (t2.elapsed().as_secs_f64(), cpu_time() - c2);
    black_box(s);
    println!(
        "1M-triangle torus: build {:.2} s, depth {}; 1M jittered queries in random order (unhinted): \
         wall {all:.2} s = {:.2} M queries/s, thread CPU {cpu:.2} s = {:.2} M queries/s",
        build.as_secs_f64(),
        bvh.depth(),
        1.0 / all,
        1.0 / cpu.max(1e-9)
    );
    println!(
        "  same queries in surface order, hinted with the previous answer: wall {coh:.2} s = {:.2} M queries/s, \
         thread CPU {coh_cpu:.2} s = {:.2} M queries/s",
        1.0 / coh,
        1.0 / coh_cpu.max(1e-9)
    );
}

fn small(c: &mut Criterion) {
    let (p, t) = torus(50, 20);
    let bvh = TriangleBvh::new(&p, &t).unwrap();
    let qs = samples(&p, &t, 1000, 0.1);
    let mut g = c.benchmark_group("small_2000_triangles");
    g.sample_size(10).throughput(Throughput::Elements(qs.len() as u64));
    g.bench_function("bvh", |b| b.iter(|| qs.iter().map(|&(q, _)| bvh.closest(q).dist_sq).sum::<f64>()));
    g.bench_function("brute_force", |b| b.iter(|| qs.iter().map(|&(q, _)| brute(&p, &t, q)).sum::<f64>()));
    g.finish();
    let t0 = Instant::now();
    let a: f64 = (0..20).map(|_| qs.iter().map(|&(q, _)| bvh.closest(q).dist_sq).sum::<f64>()).sum();
    let tb = t0.elapsed();
    let t1 = Instant::now();
    let b: f64 = (0..20).map(|_| qs.iter().map(|&(q, _)| brute(&p, &t, q)).sum::<f64>()).sum();
    let tf = t1.elapsed();
    assert_eq!(black_box(a), black_box(b), "BVH and brute force disagree");
    println!(
        "2000-triangle torus, 20000 queries: BVH {:.3} s, brute force {:.3} s, speed-up {:.1}x",
        tb.as_secs_f64(),
        tf.as_secs_f64(),
        tf.as_secs_f64() / tb.as_secs_f64()
    );
}

criterion_group!(benches, big, small);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
}

//! Profiling driver: `valgrind --tool=callgrind target/release/examples/quadrangulate_profile [LEVEL]`
//! converts a bumpy icosphere (20·4^LEVEL triangles) once.
#[path = "../tests/quadrangulate/shapes.rs"]
#[allow(dead_code)]
mod shapes;
use quadlod::quadrangulate::{quadrangulate, Options};

fn main() {
    let level: u32 = std::env::args().nth(1).and_then(|x| x.parse().ok()).unwrap_or(7);
    let tri = shapes::bumpy_sphere(level);
    let budget: usize =
        std::env::args().nth(2).and_then(|x| x.parse().ok()).unwrap_or(Options::default().augment_budget);
    let (t, c) = (std::time::Instant::now(), cpu_ns());
    let q = quadrangulate(&tri, &Options { augment_budget: budget }, None).expect("quadrangulate");
    let (wall, cpu) = (t.elapsed().as_secs_f64() * 1e3, (cpu_ns() - c) as f64 * 1e-6);
    println!(
        "{} triangles: wall {wall:.1} ms, cpu {cpu:.1} ms ({:.2} M triangles/s of cpu): {:?}",
        tri.triangle_count(),
        tri.triangle_count() as f64 / cpu / 1e3,
        q.report
    );
}

/// CPU time of this thread in ns (Linux), so that timings on a shared machine mean something.
fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse().ok()))
        .unwrap_or(0)
}

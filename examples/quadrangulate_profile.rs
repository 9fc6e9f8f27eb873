//! Profiling driver: converts one mesh once and prints wall and CPU time.
//!
//! `target/release/examples/quadrangulate_profile [LEVEL | MESH [SUBDIV]] [BUDGET]`: a bumpy
//! icosphere of 20·4^LEVEL triangles (default 7), or MESH subdivided 1→4 SUBDIV times. Under
//! `valgrind --tool=callgrind` it shows where the conversion spends its instructions.
#[path = "../tests/quadrangulate/shapes.rs"]
#[allow(dead_code)]
mod shapes;
use quadlod::quadrangulate::{quadrangulate, Options};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let first = args.first().cloned().unwrap_or_else(|| "7".into());
    let (tri, rest) = match first.parse::<u32>() {
        Ok(level) => (shapes::bumpy_sphere(level), &args[1.min(args.len())..]),
        Err(_) => {
            let poly = quadlod::io::read_mesh(&first).expect("read");
            let t = match quadlod::validate(&poly, &Default::default()).expect("validate").mesh {
                quadlod::ValidMesh::Tri(t) => t,
                quadlod::ValidMesh::Quad(_) => panic!("a quad mesh"),
            };
            let times = args.get(1).and_then(|x| x.parse().ok()).unwrap_or(0);
            (shapes::subdivide(&t, times), &args[2.min(args.len())..])
        }
    };
    let budget = rest.first().and_then(|x| x.parse().ok()).unwrap_or(Options::default().augment_budget);
    let (t, c) = (std::time::Instant::now(), cpu_ns());
    let q = quadrangulate(&tri, &Options { augment_budget: budget }, None).expect("quadrangulate");
    let (wall, cpu) = (t.elapsed().as_secs_f64() * 1e3, (cpu_ns() - c) as f64 * 1e-6);
    println!(
        "{} triangles: wall {wall:.1} ms, cpu {cpu:.1} ms ({:.2} M triangles per cpu second) {:?}",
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

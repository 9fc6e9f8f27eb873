//! Profiling driver: simplifies one mesh once and prints wall and CPU time and the report.
//!
//! `target/release/examples/simplify_profile [MESH] [QUADS] [--stats] [-o OUT]` (default: the shared
//! bunny to 3000 quads). A triangle mesh is quadrangulated first (not timed). Under
//! `valgrind --tool=callgrind` it shows where the simplifier spends its instructions.
//! Environment variables `QUADLOD_SPREAD`, `QUADLOD_LOCAL_ITERATIONS` and
//! `QUADLOD_GLOBAL_ITERATIONS`, `QUADLOD_RELAXATION`, `QUADLOD_VALENCE_WEIGHT`, `QUADLOD_COLLAPSES_PER_SMOOTHING` override those options (for tuning), and
//! `QUADLOD_NO_FINAL_SMOOTHING` turns step 3 off; `--stats` also prints
//! the Table 1 metrics of the result, `-o` writes it.
use quadlod::oplog::NullSink;
use quadlod::simplify::{Options, Simplifier, Target};
use quadlod::ValidMesh;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .cloned()
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/meshes/bunny.obj").into());
    let quads: usize = args.get(1).and_then(|x| x.parse().ok()).unwrap_or(3000);
    let poly = quadlod::io::read_mesh(&path).expect("read");
    let v = quadlod::validate(&poly, &Default::default()).expect("validate");
    let (m0, reference) = match v.mesh {
        // (as the command line converts: the quads of a mixed input stay)
        ValidMesh::Tri(t) => (
            quadlod::quadrangulate::quadrangulate_polygons(&t, &v.face_origin, &Default::default(), None)
                .expect("quadrangulate")
                .mesh,
            Some(t),
        ),
        ValidMesh::Quad(q) => (q, None),
    };
    let (t, c) = (std::time::Instant::now(), cpu_ns());
    let mut opts = Options::default();
    let env = |k: &str| std::env::var(k).ok().and_then(|x| x.parse::<f64>().ok());
    if let Some(x) = env("QUADLOD_SPREAD") {
        opts.spread_threshold_rel_mu = x;
    }
    if let Some(x) = env("QUADLOD_LOCAL_ITERATIONS") {
        opts.local_iterations = x as usize;
    }
    if let Some(x) = env("QUADLOD_GLOBAL_ITERATIONS") {
        opts.global_iterations = x as usize;
    }
    if let Some(x) = env("QUADLOD_VALENCE_WEIGHT") {
        opts.valence_weight = x;
    }
    if let Some(x) = env("QUADLOD_RELAXATION") {
        opts.relaxation = x;
    }
    if std::env::var("QUADLOD_NO_FINAL_SMOOTHING").is_ok() {
        opts.final_smoothing = false;
    }
    if let Some(x) = env("QUADLOD_COLLAPSES_PER_SMOOTHING") {
        opts.collapses_per_smoothing = x as usize;
    }
    let mut s = Simplifier::new(&m0, reference.as_ref(), opts).expect("simplifier");
    let setup = (cpu_ns() - c) as f64 * 1e-6;
    let report = s.run(Target::Quads(quads), &mut NullSink, None);
    let (wall, cpu) = (t.elapsed().as_secs_f64() * 1e3, (cpu_ns() - c) as f64 * 1e-6);
    println!(
        "{} -> {} quads: wall {wall:.0} ms, cpu {cpu:.0} ms (setup {setup:.0} ms), {:.0} quads removed per cpu second\n{report:?}",
        m0.quad_count(),
        report.quads_out,
        (m0.quad_count() - report.quads_out) as f64 / cpu * 1e3,
    );
    if let Some(out) = args.iter().position(|a| a == "-o").and_then(|i| args.get(i + 1)) {
        quadlod::io::write_mesh(out, &s.mesh().to_poly(), &Default::default()).expect("write");
    }
    if args.iter().any(|a| a == "--stats") {
        let st = quadlod::metrics::stats(&s.mesh().to_poly(), None, &Default::default(), None).expect("stats");
        let h = st.homeometry.all.expect("homeometry");
        println!(
            "reg {:.1}% min {:.3} max {:.3} std {:.3}",
            st.valence.regular_interior_pct.unwrap_or(0.0),
            h.min,
            h.max,
            h.std
        );
    }
}

/// CPU time of this thread in ns (Linux), so that timings on a shared machine mean something.
fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse().ok()))
        .unwrap_or(0)
}

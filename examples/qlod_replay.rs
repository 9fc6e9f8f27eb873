//! Replays a pre-baked `.qlod` (a driver for profilers such as callgrind):
//! `qlod_replay FILE.qlod [ROUNDS]` opens the file, refines to the full level once (the
//! validating pass), then `ROUNDS` times coarsens to the base and refines to the full level
//! again, printing records per second for each direction.

use quadlod::lod::Lod;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("qlod_replay FILE.qlod [ROUNDS]");
    let rounds: usize = args.next().map_or(3, |r| r.parse().expect("ROUNDS"));
    let mut lod = Lod::open(&path).expect("open");
    let records: u64 = lod.chunks().iter().map(|c| c.records as u64).sum();
    let (base, full) = (lod.base_quads(), lod.full_quads());
    let t = Instant::now();
    lod.set_quad_count(full).expect("refine");
    let first = t.elapsed().as_secs_f64();
    let (mut refine, mut coarsen) = (f64::MAX, f64::MAX);
    for _ in 0..rounds {
        let t = Instant::now();
        lod.set_quad_count(base).expect("coarsen");
        coarsen = coarsen.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        lod.set_quad_count(full).expect("refine");
        refine = refine.min(t.elapsed().as_secs_f64());
    }
    let m = |s: f64| records as f64 / s / 1e6;
    println!(
        "{path}: {base}->{full} quads, {records} records; first refine {:.2} ms ({:.2} M rec/s); refine {:.2} ms ({:.2} M rec/s); coarsen {:.2} ms ({:.2} M rec/s); checksum {}",
        first * 1e3,
        m(first),
        refine * 1e3,
        m(refine),
        coarsen * 1e3,
        m(coarsen),
        lod.positions_raw().iter().map(|p| p[0] as i64 + p[1] as i64 + p[2] as i64).sum::<i64>()
    );
}

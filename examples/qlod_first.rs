//! Times the first, validating refine of a `.qlod` (a freshly opened reader each time):
//! `qlod_first FILE.qlod [RUNS]` reads the file into memory, then `RUNS` times opens it
//! with [`Lod::from_bytes`] and refines from the base to the full level, printing the best
//! and median time in file records per second. A driver for profilers (callgrind, perf)
//! of the first pass, which `qlod_replay` runs only once per process.

use quadlod::lod::Lod;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("qlod_first FILE.qlod [RUNS]");
    let runs: usize = args.next().map_or(5, |r| r.parse().expect("RUNS"));
    let bytes = std::fs::read(&path).expect("read");
    let mut times = Vec::with_capacity(runs);
    let mut records = 0u64;
    let mut checksum = 0i64;
    let mut faults = 0;
    for _ in 0..runs.max(1) {
        let mut lod = Lod::from_bytes(bytes.clone()).expect("open");
        records = lod.chunks().iter().map(|c| c.records as u64).sum();
        let f0 = minor_faults();
        let t = Instant::now();
        lod.set_quad_count(lod.full_quads()).expect("refine");
        times.push(t.elapsed().as_secs_f64());
        faults = minor_faults() - f0;
        checksum = lod.positions_raw().iter().map(|p| p[0] as i64 + p[1] as i64 + p[2] as i64).sum::<i64>()
            + lod.quads().iter().map(|q| q.iter().map(|&v| v as i64).sum::<i64>()).sum::<i64>();
    }
    times.sort_by(f64::total_cmp);
    let (best, median) = (times[0], times[times.len() / 2]);
    let m = |s: f64| records as f64 / s / 1e6;
    println!(
        "{path}: {records} records; first refine best {:.2} ms ({:.2} M rec/s), median {:.2} ms ({:.2} M rec/s); {faults} page faults; checksum {checksum}",
        best * 1e3,
        m(best),
        median * 1e3,
        m(median),
    );
}

/// Minor page faults of this process so far (Linux; 0 elsewhere).
fn minor_faults() -> u64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| s.rsplit(')').next().and_then(|r| r.split_whitespace().nth(7)).and_then(|x| x.parse().ok()))
        .unwrap_or(0)
}

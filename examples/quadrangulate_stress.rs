//! Stress search for the crawl's hard cases: coarse tori (closed, and open patches of them)
//! with random edge flips, converted with tiny augmenting budgets so that step 2 does most of
//! the work. Prints how often the crawl needed detours, escapes, the redo, or failed.
//!
//! `cargo run --release --example quadrangulate_stress -- [SEEDS] [SIZES]`
#[path = "../tests/quadrangulate/shapes.rs"]
#[allow(dead_code)]
mod shapes;
use quadlod::quadrangulate::{quadrangulate, Options};

fn main() {
    let mut args = std::env::args().skip(1);
    let seeds: u64 = args.next().and_then(|x| x.parse().ok()).unwrap_or(200_000);
    let sizes: u64 = args.next().and_then(|x| x.parse().ok()).unwrap_or(3);
    let (mut runs, mut detours, mut escapes, mut redone, mut failed) = (0, 0, 0, 0, 0);
    for seed in 0..seeds {
        let mut rng = shapes::Rng::new(seed);
        let n = 3 + (seed % sizes) as u32;
        let m = 3 + ((seed / sizes) % sizes) as u32;
        let base = shapes::flipped(&shapes::torus(n, m), (seed % 40) as usize, 0.05, &mut rng);
        let tri = if seed % 2 == 0 { Some(base) } else { shapes::patch(&base, 1 + (seed % 7) as usize, &mut rng) };
        let Some(tri) = tri else { continue };
        for budget in [0usize, 1, 2] {
            runs += 1;
            match quadrangulate(&tri, &Options { augment_budget: budget }, None) {
                Ok(q) => {
                    detours += usize::from(q.report.crawl_detours > 0);
                    escapes += usize::from(q.report.crawl_escapes > 0);
                    redone += usize::from(q.report.redone);
                }
                Err(e) => {
                    failed += 1;
                    println!("seed {seed} torus {n}x{m} budget {budget}: {e}");
                }
            }
        }
    }
    println!("runs {runs}: with detours {detours}, with escapes {escapes}, redone {redone}, failed {failed}");
}

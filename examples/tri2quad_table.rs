//! Development driver: quadrangulates meshes and prints Table 1 measures.
//! `cargo run --release --example tri2quad_table -- FILE... [--budget N] [--out DIR]`
#[path = "../tests/quadrangulate/measure.rs"]
mod measure;
#[path = "../tests/quadrangulate/read.rs"]
mod read;

use quadlod::quadrangulate::{quadrangulate, Options};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let mut files = Vec::new();
    let mut opt = Options::default();
    let mut out: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--budget" => opt.augment_budget = args.next().and_then(|x| x.parse().ok()).unwrap_or(0),
            "--out" => out = args.next().map(PathBuf::from),
            _ => files.push(PathBuf::from(a)),
        }
    }
    println!(
        "{:<18} {:>7} {:>7} {:>6} {:>6} {:>5} {:>6} {:>6} {:>6} {:>6} {:>8} {:>6} {:>6} {:>6}",
        "mesh",
        "tris",
        "quads",
        "reg%i",
        "reg%a",
        "maxv",
        "hmin",
        "hmax",
        "hstd",
        "hvar",
        "ms",
        "left",
        "paths",
        "steps"
    );
    for f in files {
        let t = match read::read_tri(&f) {
            Ok(t) => t,
            Err(e) => {
                println!("{:<18} skipped: {e}", f.file_name().unwrap().to_string_lossy());
                continue;
            }
        };
        let t0 = Instant::now();
        let q = quadrangulate(&t, &opt, None).expect("quadrangulate");
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let m = measure::quality(&q.mesh);
        let r = &q.report;
        println!(
            "{:<18} {:>7} {:>7} {:>6.2} {:>6.2} {:>5} {:>6.3} {:>6.2} {:>6.3} {:>6.3} {:>8.1} {:>6} {:>6} {:>6}",
            f.file_name().unwrap().to_string_lossy(),
            r.triangles_in,
            r.quads_out,
            m.regular_interior_pct,
            m.regular_all_pct,
            m.max_valence,
            m.h_min,
            m.h_max,
            m.h_std,
            m.h_var,
            ms,
            r.crawled_triangles,
            r.augmenting_paths,
            r.crawl_steps
        );
        if let Some(dir) = &out {
            std::fs::create_dir_all(dir).unwrap();
            let path = dir.join(format!("{}.quad.obj", f.file_stem().unwrap().to_string_lossy()));
            let mut w = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
            for p in q.mesh.positions() {
                writeln!(w, "v {} {} {}", p.x, p.y, p.z).unwrap();
            }
            for fc in q.mesh.faces() {
                writeln!(w, "f {} {} {} {}", fc[0] + 1, fc[1] + 1, fc[2] + 1, fc[3] + 1).unwrap();
            }
        }
    }
}

//! `quadlod quadrangulate IN OUT`: the paper's tri-to-quad conversion (Sec. 6), n triangles
//! to exactly n/2 quads on the same vertices.

use crate::load::{convert_to_quads, load_mesh_and_input, Polygons};
use crate::output::{check_output, thousands};
use crate::progress::Ctx;
use anyhow::bail;
use quadlod::io::{self, WriteOptions};
use quadlod::quadrangulate::{Options, Progress, Report, Stage};
use quadlod::{RepairOptions, ValidMesh};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `quadlod quadrangulate`; the long help is on `Command::Quadrangulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input triangle mesh (.obj, .ply, .off, .gltf, .glb); polygons are triangulated first,
    /// and the two triangles of an input quad pair first, so a mixed input keeps its quads
    /// except where a triangle must borrow one (a line says how many were kept).
    pub input: PathBuf,
    /// Output quad mesh (.obj, .ply or .off; .glb stores it as triangles; written atomically,
    /// never over the input).
    pub output: PathBuf,
    /// Triangles one augmenting-path search of step 1 may visit; 0 gives the paper's
    /// method exactly (greedy pairing, then everything left crawls).
    #[arg(long, default_value_t = Options::default().augment_budget, value_name = "N")]
    pub augment_budget: usize,
    /// Accept a pure quad input: split each quad on its shorter diagonal and pair again
    /// (by default a quad mesh is refused: it needs no conversion).
    #[arg(long)]
    pub triangulate_quads: bool,
    /// Apply no input repairs: any defect (duplicate vertices, degenerate or duplicate
    /// faces, unreferenced vertices, inconsistent orientation, non-manifold elements) is an
    /// error.
    #[arg(long)]
    pub no_repair: bool,
    /// Write PLY as ASCII instead of binary little-endian.
    #[arg(long)]
    pub ascii: bool,
    /// Print the report and the quality of the result as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct JsonOut<'a> {
    input: String,
    output: String,
    seconds: f64,
    report: &'a Report,
    border_splits: usize,
    /// Quads of a mixed input (0 for triangles, or with `--triangulate-quads`).
    input_quads: usize,
    /// Of those, how many the output has as they were.
    input_quads_kept: usize,
    quality: quadlod::metrics::Table1,
}

/// Runs the command.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    check_output(&args.input, &args.output)?;
    let mut repairs = if args.no_repair { RepairOptions::none() } else { RepairOptions::default() };
    repairs.triangulate_quads = args.triangulate_quads;
    let (input, checked) = load_mesh_and_input(&args.input, &repairs)?;
    let tri = match &checked.mesh {
        ValidMesh::Tri(t) => t,
        ValidMesh::Quad(q) => bail!(
            "{} is already a pure quad mesh ({} quads): nothing to convert (use `quadlod convert` to change \
             its format, or --triangulate-quads to pair its triangles again)",
            args.input.display(),
            thousands(q.quad_count())
        ),
    };
    let bar = ctx.bar(tri.triangle_count() as u64, "pairing");
    let mut stage = None;
    let mut on_progress = |p: Progress| {
        if stage != Some(p.stage) {
            stage = Some(p.stage);
            bar.set_message(match p.stage {
                Stage::Pairing => "pairing",
                Stage::Augmenting => "augmenting",
                Stage::Crawling => "crawling",
                _ => "output",
            });
        }
        bar.set_length(p.total.max(1) as u64);
        bar.set_position(p.done as u64);
    };
    let t0 = Instant::now();
    let options = Options { augment_budget: args.augment_budget };
    let polygons = (!args.triangulate_quads).then_some(Polygons {
        input: &input,
        face_origin: &checked.face_origin,
        vertex_map: &checked.vertex_map,
    });
    let (q, kept) = convert_to_quads(&args.input, tri, polygons, &options, Some(&mut on_progress))?;
    let seconds = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let poly = q.mesh.to_poly();
    let mut wopts = WriteOptions::default();
    wopts.ply_encoding = crate::output::ply_encoding(args.ascii);
    io::write_mesh(&args.output, &poly, &wopts)?;
    let quality = quadlod::metrics::mesh_stats(&poly)?.table1();
    let r = &q.report;
    if args.json {
        let out = JsonOut {
            input: args.input.display().to_string(),
            output: args.output.display().to_string(),
            seconds,
            report: r,
            border_splits: q.border_splits.len(),
            input_quads: kept.map_or(0, |k| k.1),
            input_quads_kept: kept.map_or(0, |k| k.0),
            quality,
        };
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{}: {} triangles -> {} quads in {:.3} s",
        args.output.display(),
        thousands(r.triangles_in),
        thousands(r.quads_out),
        seconds
    );
    println!(
        "  {} component{}, {} border split{} (odd components)",
        thousands(r.components),
        if r.components == 1 { "" } else { "s" },
        r.border_splits,
        if r.border_splits == 1 { "" } else { "s" }
    );
    println!(
        "  step 1: {} greedy pairs, {} augmenting paths ({} pairs re-formed)",
        thousands(r.greedy_pairs),
        thousands(r.augmenting_paths),
        thousands(r.augmented_pairs)
    );
    println!(
        "  step 2: {} triangles crawled in {} steps ({} doublet rotations), max distance {} faces{}{}",
        thousands(r.crawled_triangles),
        thousands(r.crawl_steps),
        thousands(r.crawl_rotations),
        r.max_crawl_distance,
        if r.crawl_detours > 0 { format!(", {} detours", r.crawl_detours) } else { String::new() },
        if r.redone { ", redone with unlimited augmenting paths" } else { "" }
    );
    let f = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
    println!(
        "  regular {:.1}% (interior), max valence {}, homeometry min {} max {} std {} (var {})",
        quality.regular_pct.unwrap_or(0.0),
        quality.max_valence.unwrap_or(0),
        f(quality.homeometry_min),
        f(quality.homeometry_max),
        f(quality.homeometry_std),
        f(quality.homeometry_var)
    );
    Ok(())
}

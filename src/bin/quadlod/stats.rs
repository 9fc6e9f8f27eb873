//! `quadlod stats`: the paper's Table 1 metrics of a mesh, optionally against a reference.

use crate::progress::Ctx;
use anyhow::Context;
use clap::Args;
use quadlod::metrics::{self, HausdorffOptions, Stats, StatsOptions, Summary};
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

// Arguments of `quadlod stats`; the help text is on `Command::Stats` in main.rs.
#[derive(Args, Debug)]
pub struct StatsArgs {
    /// The mesh to measure (OBJ, PLY, OFF, glTF/GLB).
    #[arg(value_name = "MESH")]
    mesh: PathBuf,
    /// The original surface to compare with: adds the Hausdorff distance (both directions,
    /// max / mean / RMS), flipped faces and whether genus, border loops and components
    /// match.
    #[arg(short, long, value_name = "ORIG")]
    reference: Option<PathBuf>,
    /// Print one JSON object (the library's `Stats`, plus file names and timings) instead
    /// of the table.
    #[arg(long)]
    json: bool,
    /// Hausdorff sample budget per set (edges, faces) and direction. Default:
    /// 10 x max(#triangles) clamped to [100000, 2000000], like the evaluator's samplenum;
    /// every triangle gets at least 10 face samples and every edge at least one. At most
    /// 100,000,000.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=100_000_000))]
    samples: Option<u64>,
    /// Skip the flipped-face test (one closest-point query per face).
    #[arg(long)]
    no_flip: bool,
    /// Feature fidelity against the sharp creases of ORIG (edges whose dihedral angle exceeds
    /// DEG, fan-triangulated) and its borders: the fraction of their length within
    /// --feature-tol of an edge of MESH, and the largest distance (as in the evaluator's
    /// creases.py). Needs --reference.
    #[arg(long, value_name = "DEG", requires = "reference")]
    crease_angle: Option<f64>,
    /// Feature fidelity against user polylines (a text file of vertex indices of ORIG, one
    /// line per polyline, the format `quadlod simplify --features` reads). Needs --reference.
    #[arg(long, value_name = "FILE", requires = "reference")]
    features: Option<PathBuf>,
    /// Tolerance of feature fidelity as a fraction of mu = sqrt(area / faces) of MESH.
    #[arg(long, value_name = "R", default_value_t = 0.02)]
    feature_tol: f64,
    /// Density fidelity: how well edge lengths of MESH follow the relative edge length lambda
    /// prescribed at the vertices of ORIG (a PLY vertex property of ORIG with that name, or a
    /// text file with one number per vertex of ORIG, as `quadlod simplify --sizing`). Needs
    /// --reference.
    #[arg(long, value_name = "PROPERTY|FILE", requires = "reference")]
    sizing: Option<String>,
}

/// Issue 6's measures, when asked for.
#[derive(Serialize, Default)]
struct Fidelity {
    #[serde(skip_serializing_if = "Option::is_none")]
    creases: Option<metrics::fidelity::FeatureFidelity>,
    #[serde(skip_serializing_if = "Option::is_none")]
    features: Option<metrics::fidelity::FeatureFidelity>,
    #[serde(skip_serializing_if = "Option::is_none")]
    density: Option<metrics::fidelity::DensityFidelity>,
}

#[derive(Serialize)]
struct Timing {
    read: f64,
    metrics: f64,
    reference: Option<f64>,
    total: f64,
}

#[derive(Serialize)]
struct Report<'a> {
    file: String,
    reference: Option<String>,
    #[serde(flatten)]
    stats: &'a Stats,
    fidelity: &'a Fidelity,
    timing_s: Timing,
}

/// Runs the command.
pub fn run(ctx: &Ctx, args: &StatsArgs) -> anyhow::Result<()> {
    let t0 = Instant::now();
    // read errors name the file already
    let mesh = quadlod::io::read_mesh(&args.mesh)?;
    let reference = match &args.reference {
        Some(p) => Some(quadlod::io::read_mesh(p)?),
        None => None,
    };
    let read = t0.elapsed().as_secs_f64();
    for (path, m) in std::iter::once((&args.mesh, &mesh)).chain(args.reference.iter().zip(&reference)) {
        crate::load::require_faces(path, m, "measure")?;
    }
    let t1 = Instant::now();
    let mut stats = metrics::mesh_stats(&mesh).with_context(|| format!("measuring {}", args.mesh.display()))?;
    let metrics_s = t1.elapsed().as_secs_f64();
    let mut reference_s = None;
    if let (Some(r), Some(r_path)) = (&reference, &args.reference) {
        let t2 = Instant::now();
        let opts = StatsOptions {
            hausdorff: HausdorffOptions { samples: args.samples, ..HausdorffOptions::default() },
            flipped: !args.no_flip,
        };
        let bar = ctx.bar(0, "Hausdorff");
        let progress = |done: u64, total: u64| {
            if bar.length() != Some(total) {
                bar.set_length(total);
            }
            bar.set_position(done);
        };
        let rc = metrics::compare(&mesh, &stats, r, &opts, Some(&progress))
            .with_context(|| format!("comparing with the reference {}", r_path.display()))?;
        bar.finish_and_clear();
        stats.reference_comparison = Some(rc);
        reference_s = Some(t2.elapsed().as_secs_f64());
    }
    let fidelity = fidelity(args, &mesh, reference.as_ref())?;
    let timing = Timing { read, metrics: metrics_s, reference: reference_s, total: t0.elapsed().as_secs_f64() };
    let mut out = std::io::stdout().lock();
    if args.json {
        let report = Report {
            file: args.mesh.display().to_string(),
            reference: args.reference.as_ref().map(|p| p.display().to_string()),
            stats: &stats,
            fidelity: &fidelity,
            timing_s: timing,
        };
        // serialise first: write errors (a closed pipe) must reach main as io::Error
        let text = serde_json::to_string_pretty(&report)?;
        writeln!(out, "{text}")?;
    } else {
        print_table(&mut out, args, &stats, &timing)?;
        print_fidelity(&mut out, &fidelity)?;
    }
    out.flush()?;
    Ok(())
}

fn fidelity(args: &StatsArgs, mesh: &quadlod::PolyMesh, orig: Option<&quadlod::PolyMesh>) -> anyhow::Result<Fidelity> {
    use metrics::fidelity::{crease_segments, density_fidelity, feature_fidelity};
    let mut f = Fidelity::default();
    let Some(orig) = orig else { return Ok(f) };
    let reference = args.reference.as_deref().unwrap_or(std::path::Path::new("reference"));
    if !(args.feature_tol > 0.0 && args.feature_tol.is_finite()) {
        anyhow::bail!("--feature-tol must be a positive number, got {}", args.feature_tol);
    }
    let (lo, hi) = orig
        .positions
        .iter()
        .fold((glam::DVec3::INFINITY, glam::DVec3::NEG_INFINITY), |(l, h), p| (l.min(*p), h.max(*p)));
    let diag = if orig.positions.is_empty() { 1.0 } else { lo.distance(hi) };
    if let Some(angle) = args.crease_angle {
        if !(0.0..=180.0).contains(&angle) {
            anyhow::bail!("--crease-angle must be in [0, 180], got {angle}");
        }
        f.creases = Some(feature_fidelity(mesh, &crease_segments(orig, angle), args.feature_tol, diag));
    }
    if let Some(path) = &args.features {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
        let lines = quadlod::features::parse_polylines(&text, &orig.positions)
            .with_context(|| format!("{}", path.display()))?;
        let mut segs = Vec::new();
        for l in &lines {
            segs.extend(l.points.windows(2).map(|w| (w[0], w[1])));
            if l.closed && l.points.len() > 2 {
                segs.push((l.points[l.points.len() - 1], l.points[0]));
            }
        }
        f.features = Some(feature_fidelity(mesh, &segs, args.feature_tol, diag));
    }
    if let Some(src) = &args.sizing {
        let lambda = crate::guides::read_sizing(src, orig, reference)?;
        let tris: Vec<[u32; 3]> =
            orig.faces().flat_map(|f| (1..f.len().saturating_sub(1)).map(move |k| [f[0], f[k], f[k + 1]])).collect();
        f.density = Some(
            density_fidelity(mesh, &orig.positions, &tris, &lambda)
                .map_err(|e| anyhow::anyhow!("{}: density fidelity: {e}", reference.display()))?,
        );
    }
    Ok(f)
}

fn print_fidelity(out: &mut impl Write, f: &Fidelity) -> std::io::Result<()> {
    if f.creases.is_none() && f.features.is_none() && f.density.is_none() {
        return Ok(());
    }
    writeln!(out, "-- Feature and density fidelity --")?;
    for (name, x) in [("creases and borders", &f.creases), ("feature lines", &f.features)] {
        if let Some(x) = x {
            writeln!(
                out,
                "  {name:<34} {:.1}% of {:.4} covered (tol {:.3e}), max distance {:.3e} of the diagonal, mean {:.3} mu",
                100.0 * x.covered,
                x.length,
                x.tol,
                x.max_distance_rel_diag,
                x.mean_distance_rel_mu
            )?;
        }
    }
    if let Some(d) = &f.density {
        writeln!(
            out,
            "  {:<34} correlation {:.3} over {} edges; coarse/fine part: prescribed {:.3}, achieved {:.3}",
            "density", d.correlation, d.edges, d.prescribed_ratio, d.achieved_ratio
        )?;
    }
    Ok(())
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or_else(|| "-".to_string(), |x| x.to_string())
}

fn num(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{x:.6}").trim_end_matches('0').trim_end_matches('.').to_string())
}

/// `"; faces 3, 17, ..."` for the first flipped faces (0-based, in the file's order), or
/// nothing when there are none.
fn face_examples(examples: &[usize], total: usize) -> String {
    if examples.is_empty() {
        return String::new();
    }
    let list: Vec<String> = examples.iter().map(|f| f.to_string()).collect();
    let more = if total > examples.len() { ", ..." } else { "" };
    format!("; faces {}{more}", list.join(", "))
}

fn hist(h: &std::collections::BTreeMap<usize, usize>) -> String {
    if h.is_empty() {
        return "-".into();
    }
    h.iter().map(|(k, v)| format!("{k}:{v}")).collect::<Vec<_>>().join(" ")
}

fn summary(s: &Option<Summary>) -> String {
    match s {
        None => "-".into(),
        Some(s) => format!(
            "n {} min {:.4} max {:.4} mean {:.4} std {:.4} var {:.4} p01 {:.4} p99 {:.4}",
            s.n, s.min, s.max, s.mean, s.std, s.var, s.p01, s.p99
        ),
    }
}

fn print_table(out: &mut impl Write, args: &StatsArgs, s: &Stats, t: &Timing) -> std::io::Result<()> {
    let row = |out: &mut dyn Write, k: &str, v: String| writeln!(out, "  {k:<34} {v}");
    writeln!(out, "mesh: {}", args.mesh.display())?;
    if let Some(r) = &args.reference {
        writeln!(out, "reference: {}", r.display())?;
    }
    let c = &s.counts;
    let t1 = s.table1();
    let rc = s.reference_comparison.as_ref();
    writeln!(out, "-- Table 1 --")?;
    row(
        out,
        "#quads",
        format!("{} of {} faces ({}% quads)", t1.quads, c.faces, c.quad_pct.map_or("-".into(), |p| format!("{p:.2}"))),
    )?;
    row(out, "max valence", opt(t1.max_valence))?;
    row(out, "% regular (interior, valence 4)", num(t1.regular_pct))?;
    row(out, "homeometry min", num(t1.homeometry_min))?;
    row(out, "homeometry max", num(t1.homeometry_max))?;
    row(out, "homeometry std (Table 1 \"var\")", num(t1.homeometry_std))?;
    row(out, "homeometry variance", num(t1.homeometry_var))?;
    row(out, "Hausdorff mean (1e-3 diag)", num(t1.dist_mean_permille))?;
    row(out, "Hausdorff max (1e-3 diag)", num(t1.dist_max_permille))?;
    writeln!(out, "-- counts --")?;
    row(
        out,
        "faces (triangles / quads / >4 / <3)",
        format!("{} ({} / {} / {} / {})", c.faces, c.triangles, c.quads, c.polygons_gt4, c.faces_lt3),
    )?;
    row(out, "arity histogram", hist(&c.arity_histogram))?;
    row(
        out,
        "vertices (referenced / isolated)",
        format!("{} ({} / {})", c.vertices, c.vertices_referenced, c.isolated_vertices),
    )?;
    row(out, "edges", c.edges.to_string())?;
    let v = &s.valence;
    writeln!(out, "-- valence --")?;
    row(out, "histogram", hist(&v.histogram))?;
    row(out, "interior histogram", hist(&v.interior_histogram))?;
    row(out, "boundary histogram", hist(&v.boundary_histogram))?;
    row(out, "min / max", format!("{} / {}", opt(v.min), opt(v.max)))?;
    row(out, "interior / boundary vertices", format!("{} / {}", v.interior_vertices, v.boundary_vertices))?;
    row(out, "% regular, all (border 3 or 2)", num(v.regular_all_pct))?;
    row(out, "% regular, all strict (border 3)", num(v.regular_all_strict_pct))?;
    if let Some(p) = v.interior_valence6_pct {
        row(out, "% interior valence 6 (triangles)", num(Some(p)))?;
    }
    row(out, "doublets / singlets", format!("{} / {}", v.doublets, v.singlets))?;
    let hm = &s.homeometry;
    writeln!(out, "-- homeometry --")?;
    row(out, "area / mu", format!("{} / {}", num(Some(hm.area)), num(hm.mu)))?;
    row(out, "all", summary(&hm.all))?;
    row(out, "edges", summary(&hm.edges))?;
    row(out, "diagonals", summary(&hm.diagonals))?;
    row(out, "mean (x-1)^2", num(hm.msd_from_ideal))?;
    if let Some(a) = &s.quad_angles {
        writeln!(out, "-- quad angles (|angle - 90| deg) --")?;
        row(
            out,
            "mean / max / rms",
            format!("{:.3} / {:.3} / {:.3}", a.mean_abs_dev_deg, a.max_abs_dev_deg, a.rms_dev_deg),
        )?;
    }
    let tp = &s.topology;
    writeln!(out, "-- topology --")?;
    row(
        out,
        "components / euler / genus",
        format!("{} / {} / {}", tp.components, tp.euler_characteristic, num(tp.genus)),
    )?;
    row(out, "boundary edges / loops", format!("{} / {}", tp.boundary_edges, tp.boundary_loops))?;
    row(
        out,
        "manifold",
        format!("{} (non-manifold edges {}, vertices {})", tp.manifold, tp.nonmanifold_edges, tp.nonmanifold_vertices),
    )?;
    row(out, "inconsistently oriented edges", tp.inconsistently_oriented_edges.to_string())?;
    row(out, "boundary pinch vertices", tp.boundary_pinch_vertices.to_string())?;
    row(out, "bbox diagonal", num(tp.bbox_diagonal))?;
    let d = &s.degenerate;
    writeln!(out, "-- degenerate --")?;
    row(out, "faces <3 / repeated vertex", format!("{} / {}", d.faces_lt3_vertices, d.repeated_vertex_faces))?;
    row(out, "zero-area / duplicate faces", format!("{} / {}", d.zero_area_faces, d.duplicate_faces))?;
    row(out, "zero-length edges / self-loops", format!("{} / {}", d.zero_length_edges, d.self_loop_halfedges))?;
    row(out, "edges used twice by a face", d.edges_used_twice_by_one_face.to_string())?;
    row(out, "non-finite vertices", d.non_finite_vertices.to_string())?;
    if let Some(r) = rc {
        let hd = &r.hausdorff;
        writeln!(out, "-- reference comparison (distances in 1e-3 of the reference bbox diagonal) --")?;
        row(out, "reference faces / vertices", format!("{} / {}", r.reference.faces, r.reference.vertices_referenced))?;
        row(
            out,
            "bbox diagonal / sample budget",
            format!("{} / {}", num(Some(hd.reference_bbox_diagonal)), hd.samples_param),
        )?;
        for (name, dd) in [("mesh -> reference", &hd.mesh_to_reference), ("reference -> mesh", &hd.reference_to_mesh)] {
            row(
                out,
                name,
                format!(
                    "max {:.4} mean {:.4} rms {:.4}; means of vertex/edge/face samples {:.4}/{:.4}/{:.4} ({} samples)",
                    1e3 * dd.max,
                    1e3 * dd.mean,
                    1e3 * dd.rms,
                    1e3 * dd.mean_vertices,
                    1e3 * dd.mean_edges,
                    1e3 * dd.mean_faces,
                    dd.samples
                ),
            )?;
        }
        row(out, "symmetric", format!("max {:.4} mean {:.4} rms {:.4}", 1e3 * hd.max, 1e3 * hd.mean, 1e3 * hd.rms))?;
        if let Some(f) = &r.flipped {
            row(
                out,
                "flipped faces",
                format!(
                    "{} of {} (area share {}, mean normal dot {}){}",
                    f.flipped_faces,
                    f.faces_tested,
                    num(f.flipped_area_share),
                    num(f.mean_normal_dot),
                    face_examples(&f.examples, f.flipped_faces)
                ),
            )?;
        }
        row(out, "area ratio mesh / reference", num(r.area_ratio))?;
        row(out, "topology matches reference", r.topology_matches_reference.to_string())?;
    }
    writeln!(out, "-- timing (s) --")?;
    row(
        out,
        "read / metrics / reference / total",
        format!(
            "{:.3} / {:.3} / {} / {:.3}",
            t.read,
            t.metrics,
            t.reference.map_or("-".into(), |x| format!("{x:.3}")),
            t.total
        ),
    )
}

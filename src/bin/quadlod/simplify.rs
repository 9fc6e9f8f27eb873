//! `quadlod simplify IN -o OUT (--quads N | --ratio R)`: the paper's quad simplification, with
//! the tri-to-quad conversion first when IN is a triangle mesh (step 0).

use crate::load::load_quads;
use crate::output::check_output;
use crate::progress::Ctx;
use anyhow::{bail, Context};
use quadlod::io::{self, WriteOptions};
use quadlod::oplog::NullSink;
use quadlod::simplify::{Options, Simplifier, Target};
use quadlod::RepairOptions;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `quadlod simplify`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input mesh (.obj, .ply, .off, .gltf, .glb): a pure quad mesh, or a triangle mesh (or
    /// mixed polygons, triangulated) that is converted to quads first (paper Sec. 6); the
    /// quads of a mixed input are kept as they are where the conversion allows.
    pub input: PathBuf,
    /// Output quad mesh (.obj, .ply or .off; .glb stores it as triangles; written atomically,
    /// never over the input).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Stop at this many quads.
    #[arg(long, conflicts_with = "ratio", required_unless_present_any = ["ratio", "coarsest"])]
    pub quads: Option<usize>,
    /// Stop at this fraction of the input's quads (e.g. 0.1).
    #[arg(long, conflicts_with = "coarsest")]
    pub ratio: Option<f64>,
    /// Go as far as any legal collapse remains.
    #[arg(long, conflicts_with = "quads")]
    pub coarsest: bool,
    /// Keep doublets (interior valence-2 vertices) instead of removing them as they appear;
    /// they can be a good configuration at sharp convex tips (paper Fig. 4).
    #[arg(long)]
    pub keep_doublets: bool,
    /// No edge or vertex rotations (paper Sec. 3.2.1).
    #[arg(long)]
    pub no_rotations: bool,
    /// What making a vertex one step more regular is worth in an edge rotation's profit, in
    /// edge lengths (0 to 10; 0: the paper's rule, lengths only). More regular meshes for
    /// 15-25% more time; not used while feature lines are enforced.
    #[arg(long, default_value_t = Options::default().valence_weight, value_name = "W")]
    pub valence_weight: f64,
    /// Skip the final global smoothing (step 3).
    #[arg(long)]
    pub no_final_smoothing: bool,
    /// Local smoothing iterations after each collapse (paper: 20), 0 to 1000.
    #[arg(long, default_value_t = Options::default().local_iterations as u64, value_name = "N",
          value_parser = clap::value_parser!(u64).range(0..=1000))]
    pub local_iterations: u64,
    /// Relaxation factor of the smoothing, in (0, 2): 1 moves each vertex to the rest point
    /// of its springs, more over-relaxes (faster convergence, more regular quads).
    #[arg(long, default_value_t = Options::default().relaxation, value_name = "R")]
    pub relaxation: f64,
    /// Local smoothing spreads from a vertex to its neighbours while it moves more than
    /// this fraction of the target edge length.
    #[arg(long, default_value_t = Options::default().spread_threshold_rel_mu, value_name = "F")]
    pub spread_threshold: f64,
    /// Points where a border or feature line turns by more than this many degrees are
    /// corners that stay fixed.
    #[arg(long, default_value_t = Options::default().corner_angle_deg, value_name = "DEG")]
    pub border_corner_angle: f64,
    #[command(flatten)]
    pub guides: crate::guides::GuideArgs,
    /// Apply no input repairs (any defect is an error).
    #[arg(long)]
    pub no_repair: bool,
    /// Write PLY as ASCII.
    #[arg(long)]
    pub ascii: bool,
}

/// The range of `--valence-weight` (`simplify` and `bake`), checked before any file is read.
pub fn check_valence_weight(w: f64) -> anyhow::Result<()> {
    if !(0.0..=10.0).contains(&w) {
        bail!("--valence-weight must be in [0, 10], got {w}");
    }
    Ok(())
}

/// Runs the command.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    check_output(&args.input, &args.output)?;
    if let Some(r) = args.ratio {
        if !(r > 0.0 && r <= 1.0) {
            bail!("--ratio must be in (0, 1], got {r}");
        }
    }
    check_valence_weight(args.valence_weight)?;
    if !(0.0..=180.0).contains(&args.border_corner_angle) {
        bail!("--border-corner-angle must be in [0, 180] degrees, got {}", args.border_corner_angle);
    }
    args.guides.check()?;
    let repairs = if args.no_repair { RepairOptions::none() } else { RepairOptions::default() };
    let loaded = load_quads(&args.input, &repairs, ctx)?;
    let m0 = &loaded.quads;
    let target = match (args.quads, args.ratio) {
        (Some(n), _) => Target::Quads(n),
        (None, Some(r)) => Target::Ratio(r),
        _ => Target::Coarsest,
    };
    let mut opts = Options {
        keep_doublets: args.keep_doublets,
        rotations: !args.no_rotations,
        valence_weight: args.valence_weight,
        final_smoothing: !args.no_final_smoothing,
        local_iterations: args.local_iterations as usize,
        relaxation: args.relaxation,
        spread_threshold_rel_mu: args.spread_threshold,
        corner_angle_deg: args.border_corner_angle,
        ..Options::default()
    };
    let guides = args.guides.resolve(&args.input, &loaded, &mut opts)?;
    let t0 = Instant::now();
    let mut s = Simplifier::with_guides(m0, loaded.reference.as_ref(), opts, &guides)
        .with_context(|| format!("{}: cannot simplify", args.input.display()))?;
    let bar = ctx.bar(1, "smoothing");
    let mut on_progress = crate::progress::simplify_phases(&bar);
    let report = s.run(target, &mut NullSink, Some(&mut on_progress));
    bar.finish_and_clear();
    let elapsed = t0.elapsed();
    let out = s.mesh();
    let mut wopts = WriteOptions::default();
    wopts.ply_encoding = crate::output::ply_encoding(args.ascii);
    io::write_mesh(&args.output, &out.to_poly(), &wopts)?;
    let st = quadlod::metrics::mesh_stats(&out.to_poly())?;
    let h = st.homeometry.all.as_ref();
    eprintln!(
        "{}: {} -> {} quads in {:.2} s ({} diagonal and {} edge collapses, {} rotations, {} doublets removed{}{})",
        args.output.display(),
        report.quads_in,
        report.quads_out,
        elapsed.as_secs_f64(),
        report.diagonal_collapses,
        report.edge_collapses,
        report.edge_rotations + report.vertex_rotations,
        report.doublets_removed,
        if report.line_vertices_removed > 0 {
            format!(", {} vertices taken off feature lines", report.line_vertices_removed)
        } else {
            String::new()
        },
        if report.exhausted { "; no legal collapse left" } else { "" }
    );
    eprintln!(
        "  regular {:.1}% (interior), max valence {}, homeometry min {:.3} max {:.3} std {:.3}",
        st.valence.regular_interior_pct.unwrap_or(0.0),
        st.valence.max.unwrap_or(0),
        h.map_or(0.0, |h| h.min),
        h.map_or(0.0, |h| h.max),
        h.map_or(0.0, |h| h.std),
    );
    Ok(())
}

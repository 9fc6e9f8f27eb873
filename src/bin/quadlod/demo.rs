//! `quadlod demo` (also what `quadlod` does without a subcommand): the main job on the
//! embedded default mesh, Keenan Crane's Spot (public domain, see data/README.md): bake it
//! into a progressive `.qlod` file, print the file's `info`, read a few levels back out of
//! the file and print their Table 1 metrics, and write those levels, a picture and a GLB
//! LOD chain.

use crate::progress::Ctx;
use anyhow::Context;
use quadlod::format::{bake_to_file, BakeOptions};
use quadlod::io::{self, Format};
use quadlod::lod::Lod;
use std::path::PathBuf;

/// The embedded mesh (binary PLY, 2,928 quads).
const SPOT: &[u8] = include_bytes!("../../../data/spot.ply");

/// Arguments of `quadlod demo`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Directory for the outputs (created if missing).
    #[arg(long, default_value = DEFAULT_OUT)]
    pub out: PathBuf,
}

/// Where the demo writes by default.
const DEFAULT_OUT: &str = "out/demo";

impl Args {
    /// The arguments `quadlod demo` gets without options.
    pub fn default_out() -> Args {
        Args { out: PathBuf::from(DEFAULT_OUT) }
    }
}

/// Quad counts shown besides the full and the base level.
const LEVELS: [usize; 4] = [1000, 300, 100, 40];

/// Runs the demo.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let poly = io::read_mesh_bytes(SPOT, Format::Ply, "spot.ply (embedded)")?;
    let checked = quadlod::validate(&poly, &quadlod::RepairOptions::default())?;
    let quadlod::ValidMesh::Quad(m0) = checked.mesh else { anyhow::bail!("embedded mesh is not a quad mesh") };
    println!(
        "quadlod demo: Spot (Keenan Crane, public domain), {} quads, {} vertices",
        m0.quad_count(),
        m0.vertex_count()
    );
    let qlod = args.out.join("spot.qlod");
    let bar = ctx.bar(1, "baking");
    let mut on_progress = |p: quadlod::simplify::Progress| {
        bar.set_length(p.total.max(1));
        bar.set_position(p.done);
    };
    let t = std::time::Instant::now();
    let r = bake_to_file(&qlod, &m0, None, &BakeOptions::default(), Some(&mut on_progress))?;
    bar.finish_and_clear();
    println!(
        "baked {} -> {} quads into {} ({} bytes) in {:.2} s",
        r.quads_full,
        r.quads_base,
        qlod.display(),
        r.file_bytes,
        t.elapsed().as_secs_f64()
    );
    println!();
    crate::qlod::info(&crate::qlod::InfoArgs { input: qlod.clone(), check: true })?;
    println!();
    println!("levels read back from {} (Table 1 metrics; distances to the full mesh):", qlod.display());
    let mut lod = Lod::open(&qlod).with_context(|| format!("{}", qlod.display()))?;
    let mut counts = vec![lod.full_quads()];
    counts.extend(LEVELS.iter().copied().filter(|&n| n > lod.base_quads() && n < lod.full_quads()));
    counts.push(lod.base_quads());
    let mut levels = Vec::new();
    for n in counts {
        lod.set_quad_count(n)?;
        levels
            .push((if n == lod.full_quads() { "spot".to_string() } else { format!("spot {n}") }, lod.to_quad_mesh()?));
    }
    let reference = m0.to_poly();
    println!(
        "{:>7} {:>8} {:>7} {:>7} {:>7} {:>7} {:>11} {:>11}",
        "quads", "val max", "reg %", "h min", "h max", "h std", "dist mean", "dist max"
    );
    for (name, m) in &levels {
        let poly = m.to_poly();
        let st = quadlod::metrics::stats(&poly, Some(&reference), &Default::default(), None)?;
        let h = st.homeometry.all.as_ref();
        let d = st.reference_comparison.as_ref().map(|r| (r.hausdorff.mean, r.hausdorff.max)).unwrap_or_default();
        println!(
            "{:>7} {:>8} {:>7.1} {:>7.3} {:>7.3} {:>7.3} {:>9.3}e-3 {:>9.3}e-3",
            m.quad_count(),
            st.valence.max.unwrap_or(0),
            st.valence.regular_interior_pct.unwrap_or(0.0),
            h.map_or(0.0, |h| h.min),
            h.map_or(0.0, |h| h.max),
            h.map_or(0.0, |h| h.std),
            d.0 * 1e3,
            d.1 * 1e3
        );
        let path = args.out.join(format!("{}.obj", name.replace(' ', "_")));
        io::write_mesh(&path, &poly, &Default::default())?;
    }
    let polys: Vec<(String, quadlod::PolyMesh)> = levels
        .iter()
        .filter(|(_, m)| m.quad_count() >= 10)
        .map(|(_, m)| (format!("{} quads", m.quad_count()), m.to_poly()))
        .collect();
    let sheet: Vec<(String, &quadlod::PolyMesh)> = polys.iter().map(|(n, p)| (n.clone(), p)).collect();
    let opts = quadlod::render::RenderOptions {
        width: 480,
        height: 480,
        view: quadlod::render::View { azimuth_deg: 120.0, elevation_deg: 15.0 },
        ..Default::default()
    };
    let img = quadlod::render::render_sheet(&sheet, &opts, sheet.len())?;
    let png = args.out.join("spot_levels.png");
    img.write_png(&png)?;
    println!("wrote the levels as OBJ and a picture of them to {} ({})", args.out.display(), png.display());
    // the LOD chain a game engine loads: one GLB, its levels linked by MSFT_lod
    crate::qlod::export(
        &crate::qlod::ExportArgs {
            input: qlod.clone(),
            output: args.out.join("spot_lods.glb"),
            lods: 4,
            ratio: 0.25,
            quads: None,
            pixel_error: 1.0,
            viewport_height: 1080.0,
            aspect: 16.0 / 9.0,
            coverage: None,
        },
        ctx,
    )?;
    Ok(())
}

//! `quadlod bake | extract | export | info`: the progressive `.qlod` format.

use crate::load::load_quads;
use crate::output::{check_distinct, check_output, thousands};
use crate::progress::Ctx;
use anyhow::{bail, Context};
use quadlod::format::{bake_to_file, BakeOptions};
use quadlod::io::{self, WriteOptions};
use quadlod::lod::Lod;
use quadlod::RepairOptions;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `quadlod bake`.
#[derive(clap::Args, Debug)]
pub struct BakeArgs {
    /// Input mesh (.obj, .ply, .off, .gltf, .glb): quads, or triangles (or mixed polygons)
    /// converted to quads first (paper Sec. 6), keeping a mixed input's quads where the
    /// conversion allows.
    pub input: PathBuf,
    /// Output .qlod file (written atomically, never over the input).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Quads of the base (coarsest) level. Default: as coarse as the simplifier goes while
    /// every level stays a valid quad mesh (a closed genus-0 mesh can end at a few quads).
    #[arg(long, value_name = "N")]
    pub base_quads: Option<usize>,
    /// How far a vertex of level n may be from the simplifier's position, as a fraction of
    /// mu(n) = sqrt(area / n). Larger: smaller file.
    #[arg(long, default_value_t = BakeOptions::default().tolerance_rel_mu, value_name = "R")]
    pub tolerance: f64,
    /// Quantization bits per axis (8 to 24).
    #[arg(long, default_value_t = BakeOptions::default().bits_per_axis, value_name = "B")]
    pub bits: u8,
    /// Records per chunk (chunks are compressed and checksummed independently).
    #[arg(long, default_value_t = BakeOptions::default().chunk_records, value_name = "K")]
    pub chunk_records: u32,
    /// zstd level (1 to 22).
    #[arg(long, default_value_t = BakeOptions::default().zstd_level, value_name = "L")]
    pub zstd_level: i32,
    /// The simplifier's weight of regular valences in edge rotations (see `quadlod simplify
    /// --help`), 0 to 10. Default 0 here (the paper's rule): the rotations made for valence
    /// make levels more regular (bunny at 3K quads: 80% against 67%) and the file larger
    /// (bunny: 587 KB against 472 KB).
    #[arg(long, default_value_t = BakeOptions::default().simplify.valence_weight, value_name = "W")]
    pub valence_weight: f64,
    /// Apply no input repairs (any defect is an error).
    #[arg(long)]
    pub no_repair: bool,
}

/// Arguments of `quadlod extract`.
#[derive(clap::Args, Debug)]
pub struct ExtractArgs {
    /// The .qlod file.
    pub input: PathBuf,
    /// Quad count of the level (from the base to the full level; clamped into that range).
    #[arg(long, value_name = "N", conflicts_with = "error")]
    pub quads: Option<usize>,
    /// Instead of --quads: the coarsest level whose error estimate is at most E (model
    /// units).
    #[arg(long, value_name = "E")]
    pub error: Option<f32>,
    /// Output mesh (.obj, .ply or .off; .glb stores it as triangles, see also `quadlod export`).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Arguments of `quadlod export`.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// The .qlod file, or a mesh (.obj, .ply, .off, .gltf, .glb), baked first with the
    /// default options of `quadlod bake` (in memory).
    pub input: PathBuf,
    /// Output .glb file (written atomically, never over the input).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Levels of the chain, from the full level down, each about --ratio times the quads of
    /// the one before (fewer if the base is reached first).
    #[arg(long, default_value_t = 4, value_name = "K", conflicts_with = "quads")]
    pub lods: usize,
    /// Quads of each level against the one before (0.25 halves the edge length).
    #[arg(long, default_value_t = 0.25, value_name = "R", conflicts_with = "quads")]
    pub ratio: f64,
    /// Instead of --lods: the quad counts of the levels (any order; clamped into the file's
    /// range; one level writes a plain mesh).
    #[arg(long, value_name = "N,N,..", value_delimiter = ',')]
    pub quads: Option<Vec<usize>>,
    /// Screen coverage model: the error a level may show, in pixels ...
    #[arg(long, default_value_t = 1.0, value_name = "PX")]
    pub pixel_error: f64,
    /// ... on a viewport this many pixels high ...
    #[arg(long, default_value_t = 1080.0, value_name = "H")]
    pub viewport_height: f64,
    /// ... with this width / height ratio (a number, or W:H).
    #[arg(long, default_value = "16:9", value_parser = parse_aspect, value_name = "A")]
    pub aspect: f64,
    /// Instead of the model: the screen coverage of each level, decreasing, the last 0.
    #[arg(long, value_name = "C,C,..", value_delimiter = ',', conflicts_with_all = ["pixel_error", "viewport_height", "aspect"])]
    pub coverage: Option<Vec<f32>>,
}

/// Arguments of `quadlod info`.
#[derive(clap::Args, Debug)]
pub struct InfoArgs {
    /// The .qlod file.
    pub input: PathBuf,
    /// Also refine base -> full and coarsen back, and print the time.
    #[arg(long)]
    pub check: bool,
}

/// `quadlod bake`.
pub fn bake(args: &BakeArgs, ctx: &Ctx) -> anyhow::Result<()> {
    if args.output.extension().and_then(|e| e.to_str()) != Some("qlod") {
        bail!("{}: the output extension must be .qlod", args.output.display());
    }
    check_distinct(&args.input, &args.output)?;
    let repairs = if args.no_repair { RepairOptions::none() } else { RepairOptions::default() };
    crate::simplify::check_valence_weight(args.valence_weight)?;
    let loaded = load_quads(&args.input, &repairs, ctx)?;
    let opts = BakeOptions {
        base_quads: args.base_quads,
        tolerance_rel_mu: args.tolerance,
        bits_per_axis: args.bits,
        chunk_records: args.chunk_records,
        zstd_level: args.zstd_level,
        simplify: quadlod::simplify::Options { valence_weight: args.valence_weight, ..BakeOptions::default().simplify },
    };
    let t0 = Instant::now();
    let bar = ctx.bar(1, "smoothing");
    let mut on_progress = crate::progress::simplify_phases(&bar);
    let r = bake_to_file(&args.output, &loaded.quads, loaded.reference.as_ref(), &opts, Some(&mut on_progress))
        .map_err(|e| match e {
            quadlod::format::BakeError::Io(e) => {
                anyhow::Error::new(e).context(format!("cannot write {}", args.output.display()))
            }
            e => anyhow::Error::new(e).context(format!("{}: cannot bake", args.input.display())),
        })?;
    bar.finish_and_clear();
    eprintln!(
        "{}: {} -> {} quads, {} bytes ({:.2} bytes/quad) in {:.2} s",
        args.output.display(),
        thousands(r.quads_full),
        thousands(r.quads_base),
        thousands(r.file_bytes),
        r.file_bytes as f64 / r.quads_full as f64,
        t0.elapsed().as_secs_f64()
    );
    let rb = &r.records;
    eprintln!(
        "  records: {} splits ({:.1} B), {} moves in {} batches ({:.1} B/move), {} rotations; raw {} B -> {} B compressed",
        thousands(rb.split_count as usize),
        rb.splits as f64 / rb.split_count.max(1) as f64,
        thousands(rb.move_count as usize),
        thousands(rb.move_batches as usize),
        rb.moves as f64 / rb.move_count.max(1) as f64,
        thousands((rb.vertex_rotation_count + rb.edge_rotation_count) as usize),
        thousands(rb.raw as usize),
        thousands(r.chunk_bytes)
    );
    eprintln!(
        "  max deviation from the simplifier {:.3} mu(n) (tolerance {}), {} of {} log moves kept",
        r.max_deviation_rel_mu,
        r.tolerance_rel_mu,
        thousands(rb.move_count as usize),
        thousands(r.log_moves as usize)
    );
    Ok(())
}

/// `quadlod extract`.
pub fn extract(args: &ExtractArgs) -> anyhow::Result<()> {
    check_output(&args.input, &args.output)?;
    if let Some(e) = args.error.filter(|e| !(*e >= 0.0 && e.is_finite())) {
        bail!("--error must be a non-negative number (model units), got {e}");
    }
    let mut lod = Lod::open(&args.input).with_context(|| format!("{}", args.input.display()))?;
    let n = match (args.quads, args.error) {
        (Some(n), _) => n.clamp(lod.base_quads(), lod.full_quads()),
        (None, Some(e)) => lod.level_for_error(e),
        (None, None) => lod.full_quads(),
    };
    lod.set_quad_count(n).with_context(|| format!("{}", args.input.display()))?;
    let m = lod.to_quad_mesh()?;
    io::write_mesh(&args.output, &m.to_poly(), &WriteOptions::default())?;
    eprintln!(
        "{}: level {} ({} vertices, error estimate {:.4e})",
        args.output.display(),
        thousands(n),
        thousands(m.vertex_count()),
        lod.error_at(n)
    );
    Ok(())
}

/// An aspect ratio given as a number or as `W:H`.
fn parse_aspect(s: &str) -> Result<f64, String> {
    let bad = || format!("{s:?} is not an aspect ratio (a number, or W:H such as 16:9)");
    let x = match s.split_once(':') {
        Some((w, h)) => w.trim().parse::<f64>().map_err(|_| bad())? / h.trim().parse::<f64>().map_err(|_| bad())?,
        None => s.trim().parse::<f64>().map_err(|_| bad())?,
    };
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(bad())
    }
}

/// `quadlod export`.
pub fn export(args: &ExportArgs, ctx: &Ctx) -> anyhow::Result<()> {
    if io::Format::from_path(&args.output) != Some(io::Format::Glb) {
        bail!("{}: the output extension must be .glb", args.output.display());
    }
    check_distinct(&args.input, &args.output)?;
    for (name, x) in
        [("--pixel-error", args.pixel_error), ("--viewport-height", args.viewport_height), ("--aspect", args.aspect)]
    {
        if !(x.is_finite() && x > 0.0) {
            bail!("{name} must be a positive number (got {x})");
        }
    }
    if !(args.ratio > 0.0 && args.ratio < 1.0) {
        bail!("--ratio must be between 0 and 1 (got {})", args.ratio);
    }
    if args.lods == 0 {
        bail!("--lods must be at least 1");
    }
    let mut lod = if args.input.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("qlod")) {
        Lod::open(&args.input).with_context(|| format!("{}", args.input.display()))?
    } else {
        let loaded = load_quads(&args.input, &RepairOptions::default(), ctx)?;
        let bar = ctx.bar(1, "smoothing");
        let mut on_progress = crate::progress::simplify_phases(&bar);
        let baked = quadlod::format::bake(
            &loaded.quads,
            loaded.reference.as_ref(),
            &BakeOptions::default(),
            Some(&mut on_progress),
        )
        .with_context(|| format!("{}: cannot bake", args.input.display()))?;
        bar.finish_and_clear();
        Lod::from_bytes(baked.bytes)
            .with_context(|| format!("{}: the bake does not read back", args.input.display()))?
    };
    let mut quads = match &args.quads {
        Some(q) => q.iter().map(|&n| n.clamp(lod.base_quads(), lod.full_quads())).collect(),
        None => lod.chain_quads(args.lods, args.ratio),
    };
    quads.sort_unstable_by(|a, b| b.cmp(a));
    quads.dedup();
    if quads.is_empty() {
        bail!("no level to export (--quads is empty)");
    }
    let stem = args.input.file_stem().map_or("mesh".into(), |s| s.to_string_lossy().into_owned());
    let mut levels = Vec::with_capacity(quads.len());
    for (i, &n) in quads.iter().enumerate() {
        let l = lod.glb_level(n, format!("{stem}_LOD{i}")).with_context(|| format!("{}", args.input.display()))?;
        levels.push(l);
    }
    let coverage = match &args.coverage {
        Some(c) if c.len() != levels.len() => {
            let q: Vec<String> = levels.iter().map(|l| thousands(l.quads)).collect();
            bail!(
                "{} screen coverages for {} levels ({} quads, after clamping into the file's range and removing repeats): one per level is needed",
                c.len(),
                levels.len(),
                q.join(", ")
            )
        }
        Some(c) => c.clone(),
        None => {
            let (c, dropped) =
                io::glb::chain_coverage(&mut levels, args.pixel_error, args.viewport_height, args.aspect);
            for n in dropped {
                eprintln!("  (level {} quads dropped: it would never show)", thousands(n));
            }
            c
        }
    };
    io::glb::write(&args.output, &levels, &coverage)?;
    let size = std::fs::metadata(&args.output).map_or(0, |m| m.len() as usize);
    let kind =
        if levels.len() > 1 { format!("{} levels linked by MSFT_lod", levels.len()) } else { "one level".into() };
    eprintln!("{}: {kind}, {} bytes", args.output.display(), thousands(size));
    eprintln!("  level  quads    triangles  vertices  error       screen coverage");
    for (i, l) in levels.iter().enumerate() {
        eprintln!(
            "  {i:5}  {:>7}  {:>9}  {:>8}  {:.3e}  {}",
            thousands(l.quads),
            thousands(l.triangles.len()),
            thousands(l.positions.len()),
            l.error,
            coverage.get(i).map_or("-".into(), |c| format!("{c:.3e}"))
        );
    }
    Ok(())
}

/// `quadlod info`.
pub fn info(args: &InfoArgs) -> anyhow::Result<()> {
    let bytes = std::fs::read(&args.input).with_context(|| format!("{}", args.input.display()))?;
    let size = bytes.len();
    let mut lod = Lod::from_bytes(bytes).with_context(|| format!("{}", args.input.display()))?;
    let h = *lod.header();
    println!("{}: qlod {}.{}, {} bytes", args.input.display(), h.version_major, h.version_minor, thousands(size));
    println!("  quads     {} (full) .. {} (base)", thousands(h.quads_full as usize), thousands(h.quads_base as usize));
    println!("  vertices  {} .. {}", thousands(h.vertices_full as usize), thousands(h.vertices_base as usize));
    println!(
        "  grid      {} bits per axis, cell {:.4e}, origin ({:.4}, {:.4}, {:.4})",
        h.quant.bits, h.quant.cell, h.quant.origin[0], h.quant.origin[1], h.quant.origin[2]
    );
    println!("  baked     tolerance {} mu(n), coarse step {} cells at the full level", h.tolerance_rel_mu, h.step_full);
    let chunks = lod.chunks().to_vec();
    let cbytes: u64 = chunks.iter().map(|c| c.compressed_len as u64).sum();
    let records: u64 = chunks.iter().map(|c| c.records as u64).sum();
    println!(
        "  sizes     chunks {} B ({:.1}%), {} records, {:.2} B/level",
        thousands(cbytes as usize),
        100.0 * cbytes as f64 / size as f64,
        thousands(records as usize),
        cbytes as f64 / (h.quads_full - h.quads_base).max(1) as f64
    );
    if let Some(st) = lod.stream_sizes() {
        println!("  streams   (version 2: stored bytes / bytes, over all chunks)");
        for (name, raw, stored) in st {
            println!(
                "    {name:20} {:>10} / {:>10} B ({:.1}% of the chunks)",
                thousands(stored as usize),
                thousands(raw as usize),
                100.0 * stored as f64 / cbytes.max(1) as f64
            );
        }
    }
    println!("  chunk   offset  compressed  raw      records  quads_end  error_end    crc32");
    for (i, c) in chunks.iter().enumerate() {
        println!(
            "  {i:5}  {:7}  {:10}  {:7}  {:7}  {:9}  {:.3e}  {:08x}",
            c.offset, c.compressed_len, c.decompressed_len, c.records, c.quads_end, c.error_end, c.crc
        );
    }
    let levels = lod.levels();
    println!(
        "  error estimates ({} levels): {}",
        levels.len(),
        levels
            .iter()
            .step_by((levels.len() / 8).max(1))
            .map(|(q, e)| format!("{q}: {e:.2e}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if args.check {
        let name = || format!("{}: check failed", args.input.display());
        let t = Instant::now();
        lod.set_quad_count(lod.full_quads()).with_context(name)?;
        let first = t.elapsed();
        let t = Instant::now();
        lod.set_quad_count(lod.base_quads()).with_context(name)?;
        let down = t.elapsed();
        let t = Instant::now();
        lod.set_quad_count(lod.full_quads()).with_context(name)?;
        let up = t.elapsed();
        println!(
            "  check     first refine (validating) {:.2} ms, coarsen {:.2} ms, refine {:.2} ms ({:.1}M records/s)",
            first.as_secs_f64() * 1e3,
            down.as_secs_f64() * 1e3,
            up.as_secs_f64() * 1e3,
            records as f64 / up.as_secs_f64() / 1e6
        );
    }
    Ok(())
}

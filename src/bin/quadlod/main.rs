//! The `quadlod` command-line tool: a thin layer over the library.
//!
//! Exit codes: 0 success, 1 bad input or failed run, 2 usage error. A broken pipe exits 0.

mod convert;
mod demo;
mod guides;
mod load;
mod output;
mod progress;
mod qlod;
mod quadrangulate;
mod render;
mod simplify;
mod stats;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Quad meshes at any level of detail.
#[derive(Parser, Debug)]
#[command(name = "quadlod", version, about, long_about = None, propagate_version = true)]
struct Cli {
    /// Hide progress bars (they are also hidden when stderr is not a terminal) and some
    /// informational lines; repairs of the input, warnings and errors are always reported.
    #[arg(short, long, global = true)]
    quiet: bool,
    /// Worker threads for parallel batch work (default: all cores). Results are identical
    /// for every thread count. 1 to 256.
    #[arg(long, global = true, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=256))]
    threads: Option<u16>,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Draw meshes to a PNG picture (several meshes: a labelled sheet, by default with one shared camera).
    #[command(allow_negative_numbers = true)]
    Render(render::RenderArgs),
    /// Table 1 metrics of a mesh, its distance to a reference, feature and density fidelity.
    ///
    /// Quads, valence, regularity, homeometry and topology; with --reference also the
    /// Hausdorff distance to the original, and (--crease-angle, --features, --sizing) how
    /// well its edges follow the original's feature lines and a prescribed density.
    ///
    /// Works on any polygon mesh as read (triangles, quads, mixed, even non-manifold);
    /// nothing is repaired first. The table starts with the columns of the paper's Table 1:
    /// #quads, max valence, % regular vertices (interior vertices of valence 4), homeometry
    /// min / max / standard deviation (the paper's "variance" column behaves as a standard
    /// deviation; the population variance is printed too) and the Hausdorff mean and max in
    /// 1e-3 of the reference's bounding-box diagonal (Table 1's "Dist" behaves as the mean).
    /// Then counts, valences, homeometry per set, quad angles, topology, degenerate
    /// elements and the comparison with the reference.
    ///
    /// Definitions: edges are unique undirected vertex pairs; mu = sqrt(area / #faces), a
    /// quad's area is the average of its two diagonal splits; homeometry pools every edge /
    /// mu and both diagonals of every quad / (sqrt2 mu). "% regular, all" also counts border
    /// vertices of valence 3, and of valence 2 (grid corners) unless "strict". For distances
    /// quads are split on the shorter diagonal and both meshes are sampled at every vertex,
    /// along every edge and at >= 10 points per triangle. The quadlod::metrics docs define
    /// every number.
    ///
    /// Examples:
    ///   quadlod stats out.obj
    ///   quadlod stats out.obj --reference bunny.obj
    ///   quadlod stats out.obj -r bunny.obj --json > stats.json
    #[command(verbatim_doc_comment, allow_negative_numbers = true)]
    Stats(stats::StatsArgs),
    /// Convert a mesh to OBJ, PLY, OFF or GLB, validating and repairing it on the way.
    ///
    /// Reads OBJ, PLY, OFF, glTF or GLB; merges duplicate vertices, drops degenerate,
    /// duplicate and unused elements, fixes orientation and splits non-manifold elements
    /// (each repair is reported on stderr), and writes the result atomically. Pure quad
    /// meshes stay quads; mixed polygons are triangulated.
    #[command(allow_negative_numbers = true)]
    Convert(convert::Args),
    /// Simplify a quad mesh (or a triangle mesh, converted to quads first) to a quad count.
    ///
    /// The paper's method (Tarini et al. 2010): the shortest edge or diagonal is collapsed
    /// first, profitable edge and vertex rotations in between, doublets removed as they
    /// appear, and tangent-space smoothing that keeps every vertex on the original surface.
    /// Border vertices slide along the border; sharp border corners stay.
    ///
    /// Examples:
    ///   quadlod simplify bunny.obj --quads 5000 -o bunny5k.obj
    ///   quadlod simplify spot_quad.obj --ratio 0.1 -o spot.ply
    #[command(verbatim_doc_comment, allow_negative_numbers = true)]
    Simplify(simplify::Args),
    /// The main job on the embedded default mesh (Keenan Crane's Spot, public domain).
    ///
    /// Bakes Spot into a progressive .qlod file in --out, prints the file's info, reads levels
    /// of several quad counts back out of the file, prints their Table 1 metrics and writes
    /// them, with a picture, to --out. This is also what `quadlod` without a subcommand does.
    Demo(demo::Args),
    /// Convert a triangle mesh into a pure quad mesh with exactly half as many faces
    /// (paper Sec. 6, "no complexity increase").
    ///
    /// Every input vertex is kept with its index; each connected component with an odd
    /// number of triangles gets its longest border edge split at the midpoint first (the only
    /// new vertices). Step 1 pairs triangles into quads: greedily by squareness (the mean
    /// |cos| of the quad's corners plus a term against folding across creases), then by augmenting
    /// paths. Step 2 makes the few triangles left crawl toward each other by re-splitting the
    /// pentagon each forms with a neighbouring quad, until two meet and merge. The result is
    /// a valid quad mesh with the input's orientation and topology (same Euler
    /// characteristic and border loops), written atomically.
    ///
    /// The input is validated first (duplicate vertices merged, degenerate, duplicate and
    /// unused elements dropped, orientation fixed, non-manifold elements split; each repair
    /// is reported on stderr). The report and the quality of the result (Table 1: % regular
    /// vertices, max valence, homeometry) go to stdout.
    ///
    /// Examples:
    ///   quadlod quadrangulate bunny.obj bunny_quads.obj
    ///   quadlod quadrangulate scan.ply quads.ply --json
    ///   quadlod quadrangulate bunny.obj paper.obj --augment-budget 0
    #[command(verbatim_doc_comment, allow_negative_numbers = true)]
    Quadrangulate(quadrangulate::Args),
    /// Bake a mesh into a progressive .qlod file holding every level of detail.
    ///
    /// Runs the tri-to-quad conversion if needed and the full simplification down to the
    /// base level; every level in between is recorded so readers can pick any quad count.
    /// Vertices of level n stay within TOLERANCE x mu(n) of the simplifier's positions
    /// (mu(n) = sqrt(area / n)).
    ///
    /// Examples:
    ///   quadlod bake bunny.obj -o bunny.qlod
    ///   quadlod bake spot_quad.obj -o spot.qlod --base-quads 100 --tolerance 0.1
    #[command(verbatim_doc_comment, allow_negative_numbers = true)]
    Bake(qlod::BakeArgs),
    /// Write one level of a .qlod file as a mesh.
    ///
    /// Examples:
    ///   quadlod extract bunny.qlod --quads 5000 -o bunny5k.obj
    ///   quadlod extract bunny.qlod --error 0.001 -o bunny.ply
    #[command(verbatim_doc_comment, allow_negative_numbers = true)]
    Extract(qlod::ExtractArgs),
    /// Write a chain of levels of a .qlod file as one GLB (glTF 2.0), linked by the MSFT_lod
    /// extension with screen coverages from the levels' error estimates.
    ///
    /// Level i gives way to level i + 1 once level i + 1's error estimate shows as at most
    /// --pixel-error pixels; viewers without MSFT_lod show the finest level.
    ///
    /// Examples:
    ///   quadlod export bunny.qlod -o bunny.glb
    ///   quadlod export bunny.qlod -o bunny.glb --quads 20000,5000,1000,250
    ///   quadlod export bunny.qlod -o bunny3k.glb --quads 3000
    ///   quadlod export bunny.obj -o bunny.glb      # bakes first (in memory)
    #[command(verbatim_doc_comment, allow_negative_numbers = true)]
    Export(qlod::ExportArgs),
    /// Print a .qlod file's header, counts, chunk table and size breakdown.
    Info(qlod::InfoArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(n) = cli.threads {
        // Only fails if a pool already exists, which cannot happen this early.
        rayon::ThreadPoolBuilder::new().num_threads(n as usize).build_global().ok();
    }
    let ctx = progress::Ctx { quiet: cli.quiet };
    // `println!` panics when stdout is a closed pipe (`quadlod info F | head`): that panic
    // is not a failure of the command, so it unwinds quietly (dropping, and so removing,
    // any temporary output file) and the command ends with success, as the `BrokenPipe`
    // errors below do
    // A closed stderr (`quadlod convert A B 2>&1 | head -1`) makes `eprintln!` panic the same
    // way; the command is cut short (its temporary output removed), so it fails, with exit
    // code 1 and no message (there is nowhere to print one), as a Unix tool dies on SIGPIPE.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if broken_pipe(info.payload()).is_none() {
            default_hook(info);
        }
    }));
    match std::panic::catch_unwind(move || run(cli, ctx)) {
        Ok(code) => code,
        Err(payload) => match broken_pipe(payload.as_ref()) {
            Some(Stream::Stdout) => ExitCode::SUCCESS,
            Some(Stream::Stderr) => ExitCode::from(1),
            None => std::panic::resume_unwind(payload),
        },
    }
}

/// An output stream of the process.
enum Stream {
    Stdout,
    Stderr,
}

/// Which stream, if a panic is `println!`'s or `eprintln!`'s on a closed pipe.
fn broken_pipe(payload: &(dyn std::any::Any + Send)) -> Option<Stream> {
    let msg = payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())
        .unwrap_or("");
    if !msg.contains("Broken pipe") {
        None
    } else if msg.starts_with("failed printing to stdout") {
        Some(Stream::Stdout)
    } else if msg.starts_with("failed printing to stderr") {
        Some(Stream::Stderr)
    } else {
        None
    }
}

fn run(cli: Cli, ctx: progress::Ctx) -> ExitCode {
    let result: anyhow::Result<()> = match cli.command {
        Some(Command::Stats(args)) => stats::run(&ctx, &args),
        None => {
            eprintln!("(no subcommand: running `quadlod demo`; see `quadlod --help` for the others)");
            demo::run(&demo::Args::default_out(), &ctx)
        }
        Some(Command::Render(args)) => render::run(args, ctx.quiet),
        Some(Command::Convert(args)) => convert::run(&args, &ctx),
        Some(Command::Simplify(args)) => simplify::run(&args, &ctx),
        Some(Command::Demo(args)) => demo::run(&args, &ctx),
        Some(Command::Quadrangulate(args)) => quadrangulate::run(&args, &ctx),
        Some(Command::Bake(args)) => qlod::bake(&args, &ctx),
        Some(Command::Extract(args)) => qlod::extract(&args),
        Some(Command::Export(args)) => qlod::export(&args, &ctx),
        Some(Command::Info(args)) => qlod::info(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) {
                return ExitCode::SUCCESS;
            }
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

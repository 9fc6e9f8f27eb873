//! The `quadlod` command-line tool: a thin layer over the library.
//!
//! Exit codes: 0 success, 1 bad input or failed run, 2 usage error. A broken pipe exits 0.

mod convert;
mod load;
mod progress;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Quad meshes at any level of detail.
#[derive(Parser, Debug)]
#[command(name = "quadlod", version, about, long_about = None, propagate_version = true)]
struct Cli {
    /// Hide progress bars (they are also hidden when stderr is not a terminal).
    #[arg(short, long, global = true)]
    quiet: bool,
    /// Worker threads for parallel batch work (default: all cores). Results are identical
    /// for every thread count.
    #[arg(long, global = true, value_name = "N")]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Convert a mesh to OBJ, PLY or OFF, validating and repairing it on the way.
    ///
    /// Reads OBJ, PLY, OFF, glTF or GLB; merges duplicate vertices, drops degenerate,
    /// duplicate and unused elements, fixes orientation and splits non-manifold elements
    /// (each repair is reported on stderr), and writes the result atomically. Pure quad
    /// meshes stay quads; mixed polygons are triangulated.
    Convert(convert::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(n) = cli.threads {
        // Only fails if a pool already exists, which cannot happen this early.
        rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build_global().ok();
    }
    let ctx = progress::Ctx { quiet: cli.quiet };
    let result: anyhow::Result<()> = match cli.command {
        None => {
            let _ = &ctx;
            Ok(())
        }
        Some(Command::Convert(args)) => convert::run(&args, &ctx),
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

//! `quadlod convert IN OUT`: read any supported mesh, validate and repair it, write it in the
//! format of OUT's extension.

use crate::load::load_mesh;
use crate::output::{check_output, ply_encoding, thousands};
use crate::progress::Ctx;
use anyhow::Context;
use quadlod::io::{self, WriteOptions};
use quadlod::{PolyMesh, RepairOptions};
use std::path::PathBuf;

/// Arguments of `quadlod convert`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input mesh: .obj, .ply, .off, .gltf or .glb.
    pub input: PathBuf,
    /// Output mesh: .obj, .ply, .off or .glb (triangles; written atomically; never the input
    /// file).
    pub output: PathBuf,
    /// Write PLY as ASCII instead of binary little-endian.
    #[arg(long)]
    pub ascii: bool,
    /// Apply no repairs: any defect (duplicate vertices, degenerate or duplicate faces,
    /// unreferenced vertices, inconsistent orientation, non-manifold elements) is an error.
    /// Mixed polygons are still triangulated.
    #[arg(long)]
    pub no_repair: bool,
}

/// Runs the command.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    check_output(&args.input, &args.output)?;
    let repairs = if args.no_repair { RepairOptions::none() } else { RepairOptions::default() };
    let checked = load_mesh(&args.input, &repairs)?;
    let mut mesh: PolyMesh = checked.mesh.to_poly();
    mesh.edges = checked.edges;
    mesh.vertex_scalars = checked.vertex_scalars;
    let options = WriteOptions::default().with_ply_encoding(ply_encoding(args.ascii));
    io::write_mesh(&args.output, &mesh, &options).context("conversion failed")?;
    if !ctx.quiet {
        let kind = if checked.mesh.arity() == 4 { "quads" } else { "triangles" };
        // glTF has no quads: a GLB holds each split in two
        let glb = io::Format::from_path(&args.output) == Some(io::Format::Glb) && checked.mesh.arity() == 4;
        eprintln!(
            "wrote {}: {} vertices, {} {kind}{}",
            args.output.display(),
            thousands(mesh.vertex_count()),
            thousands(mesh.face_count()),
            if glb { format!(" (as {} triangles)", thousands(2 * mesh.face_count())) } else { String::new() }
        );
    }
    Ok(())
}

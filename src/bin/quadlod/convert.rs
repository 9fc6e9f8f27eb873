//! `quadlod convert IN OUT`: read any supported mesh, validate and repair it, write it in the
//! format of OUT's extension.

use crate::load::load_mesh;
use crate::progress::Ctx;
use anyhow::{bail, Context};
use quadlod::io::{self, Format, PlyEncoding, WriteOptions};
use quadlod::{PolyMesh, RepairOptions};
use std::path::{Path, PathBuf};

/// Arguments of `quadlod convert`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input mesh: .obj, .ply, .off, .gltf or .glb.
    pub input: PathBuf,
    /// Output mesh: .obj, .ply or .off (written atomically; never the input file).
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

/// `34834` as `"34,834"`.
fn thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// The file `p` names, resolved as far as it exists (the file itself may not).
fn resolved(p: &Path) -> Option<PathBuf> {
    if let Ok(c) = p.canonicalize() {
        return Some(c);
    }
    let parent = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    Some(parent.canonicalize().ok()?.join(p.file_name()?))
}

/// Runs the command.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    if Format::from_path(&args.output).is_none_or(|f| !f.is_writable()) {
        bail!("cannot write {}: the output extension must be obj, ply or off", args.output.display());
    }
    if resolved(&args.input).is_some_and(|i| Some(i) == resolved(&args.output)) {
        bail!("refusing to overwrite the input file {} (choose another output)", args.input.display());
    }
    let repairs = if args.no_repair { RepairOptions::none() } else { RepairOptions::default() };
    let checked = load_mesh(&args.input, &repairs, ctx.quiet)?;
    let mut mesh: PolyMesh = checked.mesh.to_poly();
    mesh.edges = checked.edges;
    mesh.vertex_scalars = checked.vertex_scalars;
    let mut options = WriteOptions::default();
    if args.ascii {
        options = options.with_ply_encoding(PlyEncoding::Ascii);
    }
    io::write_mesh(&args.output, &mesh, &options).context("conversion failed")?;
    if !ctx.quiet {
        let kind = if checked.mesh.arity() == 4 { "quads" } else { "triangles" };
        eprintln!(
            "wrote {}: {} vertices, {} {kind}",
            args.output.display(),
            thousands(mesh.vertex_count()),
            thousands(mesh.face_count())
        );
    }
    Ok(())
}

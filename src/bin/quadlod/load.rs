//! Loading a mesh for any command: read, validate with the chosen repairs, and tell the user
//! what was repaired.

use anyhow::Context;
use quadlod::{io, validate, RepairOptions, Validated};
use std::path::Path;

/// Reads `path` (format from the extension), validates it with `repairs` and prints one
/// line per repair to stderr (`"bunny.obj: dropped 1,113 unreferenced vertices (...)"`),
/// even when quiet: a repair changes the data, so it is never silent.
///
/// # Errors
/// A read error (it names the file and the line or byte offset) or a validation error,
/// with the file name as context.
pub fn load_mesh(path: &Path, repairs: &RepairOptions) -> anyhow::Result<Validated> {
    let poly = io::read_mesh(path)?;
    checked(path, &poly, repairs)
}

/// Validates `poly` (read from `path`) and reports its repairs (see [`load_mesh`]).
fn checked(path: &Path, poly: &quadlod::PolyMesh, repairs: &RepairOptions) -> anyhow::Result<Validated> {
    let checked = validate(poly, repairs).with_context(|| format!("{}: invalid mesh", path.display()))?;
    for line in checked.report.lines() {
        eprintln!("{}: {line}", path.display());
    }
    Ok(checked)
}

/// Fails unless `m` (read from `path`) has a face: an empty file, or one that is not a mesh
/// of its extension's format, has nothing to `what` ("draw", "measure").
///
/// # Errors
/// No face, naming the file.
pub fn require_faces(path: &Path, m: &quadlod::PolyMesh, what: &str) -> anyhow::Result<()> {
    if m.face_count() == 0 {
        anyhow::bail!(
            "{}: no faces to {what} ({} vertices; is it a mesh file of its extension's format?)",
            path.display(),
            m.positions.len()
        );
    }
    Ok(())
}

/// A quad mesh ready for simplification, and the surface it must stay on.
pub struct LoadedQuads {
    /// The quad mesh `M0` (the input, or its tri-to-quad conversion).
    pub quads: quadlod::QuadMesh,
    /// The original triangles when the input was a triangle mesh (the exact reference).
    pub reference: Option<quadlod::TriMesh>,
    /// The input as read (before repairs): its vertex ids and properties are what user
    /// feature lines and sizing maps refer to.
    pub input: quadlod::PolyMesh,
    /// For each input vertex its vertex in `quads` (`quadlod::mesh::INVALID` if dropped).
    pub vertex_map: Vec<u32>,
}

/// Loads `path` as a quad mesh: a quad input as it is, a triangle (or mixed) input through
/// the paper's tri-to-quad conversion (with a progress bar), reporting what was done.
///
/// # Errors
/// As [`load_mesh`], or a failed conversion.
pub fn load_quads(path: &Path, repairs: &RepairOptions, ctx: &crate::progress::Ctx) -> anyhow::Result<LoadedQuads> {
    let input = io::read_mesh(path)?;
    let checked = checked(path, &input, repairs)?;
    let vertex_map = checked.vertex_map.clone();
    match checked.mesh {
        quadlod::ValidMesh::Quad(q) => Ok(LoadedQuads { quads: q, reference: None, input, vertex_map }),
        quadlod::ValidMesh::Tri(t) => {
            let bar = ctx.bar(t.triangle_count() as u64, "tri to quad");
            let mut cb = |p: quadlod::quadrangulate::Progress| {
                bar.set_length(p.total.max(1) as u64);
                bar.set_position(p.done as u64);
            };
            let q = quadlod::quadrangulate::quadrangulate(&t, &Default::default(), Some(&mut cb))
                .with_context(|| format!("{}: tri-to-quad conversion failed", path.display()))?;
            bar.finish_and_clear();
            if !ctx.quiet {
                eprintln!(
                    "{}: {} triangles -> {} quads (tri-to-quad, paper Sec. 6)",
                    path.display(),
                    crate::output::thousands(t.triangle_count()),
                    crate::output::thousands(q.mesh.quad_count())
                );
            }
            Ok(LoadedQuads { quads: q.mesh, reference: Some(t), input, vertex_map })
        }
    }
}

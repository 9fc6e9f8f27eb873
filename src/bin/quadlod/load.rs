//! Loading a mesh for any command: read, validate with the chosen repairs, and tell the user
//! what was repaired.

use crate::output::thousands;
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
    load_mesh_and_input(path, repairs).map(|(_, checked)| checked)
}

/// [`load_mesh`], also returning the mesh as read.
///
/// # Errors
/// As [`load_mesh`].
pub fn load_mesh_and_input(path: &Path, repairs: &RepairOptions) -> anyhow::Result<(quadlod::PolyMesh, Validated)> {
    let poly = io::read_mesh(path)?;
    let checked = checked(path, &poly, repairs)?;
    Ok((poly, checked))
}

/// The polygons a checked triangle mesh was cut from: the mesh as read, and the
/// [`Validated::face_origin`] and [`Validated::vertex_map`] of its validation.
pub struct Polygons<'a> {
    /// The mesh as read.
    pub input: &'a quadlod::PolyMesh,
    /// For each triangle, its input face.
    pub face_origin: &'a [u32],
    /// For each input vertex, its checked vertex.
    pub vertex_map: &'a [u32],
}

/// The tri-to-quad conversion of a checked triangle mesh `tri` read from `path`. With its
/// `polygons`, triangles cut from one input polygon pair first, so the quads of a mixed
/// (quad-dominant) input come back as themselves, and a line tells how many were kept;
/// without (`--triangulate-quads`: the user asked for quads to be paired again), squareness
/// alone decides.
///
/// Also returns, with polygons, how many input quads were kept and how many there were.
///
/// # Errors
/// A failed conversion, naming the file.
pub fn convert_to_quads(
    path: &Path,
    tri: &quadlod::TriMesh,
    polygons: Option<Polygons<'_>>,
    options: &quadlod::quadrangulate::Options,
    progress: Option<&mut dyn FnMut(quadlod::quadrangulate::Progress)>,
) -> anyhow::Result<(quadlod::quadrangulate::Quadrangulation, Option<(usize, usize)>)> {
    use quadlod::quadrangulate::{quadrangulate, quadrangulate_polygons};
    let q = match &polygons {
        None => quadrangulate(tri, options, progress),
        Some(p) => quadrangulate_polygons(tri, p.face_origin, options, progress),
    }
    .with_context(|| format!("{}: tri-to-quad conversion failed", path.display()))?;
    let kept = polygons.map(|p| kept_quads(p.input, p.vertex_map, &q.mesh));
    if let Some((kept, of)) = kept.filter(|&(_, of)| of > 0) {
        eprintln!("{}: kept {} of its {} quads as they were", path.display(), thousands(kept), thousands(of));
    }
    Ok((q, kept))
}

/// How many of `input`'s quads (in its numbering; `vertex_map` gives each input vertex's id
/// in `out`) are faces of `out`, and how many quads `input` has.
fn kept_quads(input: &quadlod::PolyMesh, vertex_map: &[u32], out: &quadlod::QuadMesh) -> (usize, usize) {
    let key = |q: [u32; 4]| {
        let mut k = q;
        k.sort_unstable();
        k
    };
    let mut want: Vec<[u32; 4]> = input
        .faces()
        .filter(|f| f.len() == 4)
        .map(|f| key([0, 1, 2, 3].map(|i| vertex_map.get(f[i] as usize).copied().unwrap_or(quadlod::mesh::INVALID))))
        .collect();
    let of = want.len();
    want.sort_unstable();
    let kept =
        out.corners().chunks_exact(4).filter(|c| want.binary_search(&key([c[0], c[1], c[2], c[3]])).is_ok()).count();
    (kept, of)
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
    let (input, Validated { mesh, vertex_map, face_origin, .. }) = load_mesh_and_input(path, repairs)?;
    match mesh {
        quadlod::ValidMesh::Quad(q) => Ok(LoadedQuads { quads: q, reference: None, input, vertex_map }),
        quadlod::ValidMesh::Tri(t) => {
            let bar = ctx.bar(t.triangle_count() as u64, "tri to quad");
            let mut cb = |p: quadlod::quadrangulate::Progress| {
                bar.set_length(p.total.max(1) as u64);
                bar.set_position(p.done as u64);
            };
            let polygons = (!repairs.triangulate_quads).then_some(Polygons {
                input: &input,
                face_origin: &face_origin,
                vertex_map: &vertex_map,
            });
            let (q, _) = convert_to_quads(path, &t, polygons, &Default::default(), Some(&mut cb))?;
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

//! Turning a [`PolyMesh`] as read into a checked [`TriMesh`] or [`QuadMesh`], with the repairs
//! users expect, each reported.
//!
//! [`validate`] runs these steps; every repair can be switched off in [`RepairOptions`], and
//! with a repair off the problem it would fix is a typed [`MeshError`] naming the input face,
//! vertex or edge:
//!
//! 1. **Always errors:** no vertices or faces, inconsistent face offsets, an index out of
//!    range, a NaN/infinite coordinate, a scalar array of the wrong length,
//!    an explicit edge out of range, a non-orientable component.
//! 2. **Merge duplicate vertices** (exactly equal positions; the lowest index survives).
//! 3. **Drop degenerate faces:** fewer than 3 corners, a vertex repeated non-consecutively,
//!    or zero area ([`ZERO_AREA_REL`]); consecutive repeated corners (zero-length edges) are
//!    removed and the face kept if it is still a polygon.
//! 4. **Drop duplicate faces** (same vertex set as an earlier face, whatever the order),
//!    except that a pair of faces in reverse order that no other face touches along an edge
//!    is a closed two-face *pillow*, a valid mesh (the coarsest level of a simplified closed
//!    quad mesh), and stays.
//! 5. **Arity:** all quads give a [`QuadMesh`] (unless
//!    [`RepairOptions::triangulate_quads`]), all triangles a [`TriMesh`]; mixed arities or
//!    larger polygons are triangulated (quads on a diagonal, polygons by ear clipping) into a
//!    [`TriMesh`]. This is a conversion, not a repair: it happens with repairs off too, and is
//!    reported.
//! 6. **Split non-manifold edges and vertices** by cutting and duplicating vertices, so no
//!    face is lost; **make orientation consistent** per component (see `topology`).
//! 7. **Drop unreferenced vertices.**
//!
//! Orientation is made *consistent*, not *outward*: a closed mesh whose faces all point
//! inward stays that way.
//!
//! Complexity: O(n log n) time and O(n) memory in the corner count n (sorting for vertex
//! welding, duplicate faces and edge grouping; union-find for fans), plus ear clipping of
//! polygons with more than four corners (quadratic in each polygon's size, which is small).
//! Deterministic: the result depends only on the input.

mod clean;
mod report;
mod topology;
mod triangulate;

pub use clean::ZERO_AREA_REL;
pub use report::{Repair, RepairReport, MAX_EXAMPLES};
pub use triangulate::EAR_CLIP_MAX_CORNERS;

use crate::mesh::INVALID;
use crate::{MeshError, PolyMesh, QuadMesh, TriMesh};
use glam::DVec3;
use std::collections::BTreeMap;

/// Which repairs [`validate`] may apply. `RepairOptions::default()` enables every repair;
/// [`RepairOptions::none`] turns them all off (then any problem is an error).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct RepairOptions {
    /// Weld vertices with exactly equal positions.
    pub merge_duplicate_vertices: bool,
    /// Drop faces with fewer than 3 distinct vertices or zero area; remove consecutive
    /// repeated corners.
    pub drop_degenerate_faces: bool,
    /// Drop faces with the same vertex set as an earlier face (except the second face of a
    /// closed two-face pillow, see the [module docs](self)).
    pub drop_duplicate_faces: bool,
    /// Drop vertices no face uses.
    pub drop_unreferenced_vertices: bool,
    /// Flip faces so that neighbours traverse shared edges in opposite directions.
    pub fix_orientation: bool,
    /// Cut along edges with more than two faces and duplicate vertices with several fans.
    pub split_non_manifold: bool,
    /// Produce a [`TriMesh`] even from a pure quad mesh (off by default).
    pub triangulate_quads: bool,
}

impl Default for RepairOptions {
    fn default() -> Self {
        RepairOptions {
            merge_duplicate_vertices: true,
            drop_degenerate_faces: true,
            drop_duplicate_faces: true,
            drop_unreferenced_vertices: true,
            fix_orientation: true,
            split_non_manifold: true,
            triangulate_quads: false,
        }
    }
}

impl RepairOptions {
    /// No repairs: every problem is an error.
    #[must_use]
    pub fn none() -> Self {
        RepairOptions {
            merge_duplicate_vertices: false,
            drop_degenerate_faces: false,
            drop_duplicate_faces: false,
            drop_unreferenced_vertices: false,
            fix_orientation: false,
            split_non_manifold: false,
            triangulate_quads: false,
        }
    }
}

/// A checked mesh: triangles or pure quads.
#[derive(Debug, Clone, PartialEq)]
pub enum ValidMesh {
    /// A triangle mesh (the input had triangles, mixed arity or larger polygons).
    Tri(TriMesh),
    /// A pure quad mesh.
    Quad(QuadMesh),
}

impl ValidMesh {
    /// Number of faces.
    #[must_use]
    pub fn face_count(&self) -> usize {
        match self {
            ValidMesh::Tri(m) => m.face_count(),
            ValidMesh::Quad(m) => m.face_count(),
        }
    }

    /// Number of vertices.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        match self {
            ValidMesh::Tri(m) => m.vertex_count(),
            ValidMesh::Quad(m) => m.vertex_count(),
        }
    }

    /// Vertex positions.
    #[must_use]
    pub fn positions(&self) -> &[DVec3] {
        match self {
            ValidMesh::Tri(m) => m.positions(),
            ValidMesh::Quad(m) => m.positions(),
        }
    }

    /// Corners per face: 3 or 4.
    #[must_use]
    pub fn arity(&self) -> usize {
        match self {
            ValidMesh::Tri(_) => 3,
            ValidMesh::Quad(_) => 4,
        }
    }

    /// The triangle mesh, if it is one.
    #[must_use]
    pub fn as_tri(&self) -> Option<&TriMesh> {
        match self {
            ValidMesh::Tri(m) => Some(m),
            ValidMesh::Quad(_) => None,
        }
    }

    /// The quad mesh, if it is one.
    #[must_use]
    pub fn as_quad(&self) -> Option<&QuadMesh> {
        match self {
            ValidMesh::Quad(m) => Some(m),
            ValidMesh::Tri(_) => None,
        }
    }

    /// Converts to a [`PolyMesh`] (same vertex and face order, no scalars or edges).
    #[must_use]
    pub fn to_poly(&self) -> PolyMesh {
        match self {
            ValidMesh::Tri(m) => m.to_poly(),
            ValidMesh::Quad(m) => m.to_poly(),
        }
    }
}

/// The result of [`validate`]: the checked mesh, what was changed, and how its elements
/// relate to the input's.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Validated {
    /// The checked mesh.
    pub mesh: ValidMesh,
    /// The repairs applied.
    pub report: RepairReport,
    /// For each output vertex, the input vertex it comes from (for a split vertex, the
    /// vertex it copies; for a merged one, the lowest-numbered input vertex at its position).
    pub vertex_origin: Vec<u32>,
    /// For each input vertex, its output vertex, or [`INVALID`] if it was dropped. A merged
    /// vertex maps to the survivor; a split vertex maps to its first copy.
    pub vertex_map: Vec<u32>,
    /// For each output face, the input face it comes from (several triangles share the
    /// polygon they were cut from).
    pub face_origin: Vec<u32>,
    /// The input's explicit edges in output vertex numbering (edges whose ends were dropped
    /// or merged into one vertex are left out and reported).
    pub edges: Vec<[u32; 2]>,
    /// The input's vertex scalars, one value per output vertex (through `vertex_origin`).
    pub vertex_scalars: BTreeMap<String, Vec<f64>>,
}

/// Checks the CSR face offsets of `mesh`.
pub(crate) fn check_offsets(mesh: &PolyMesh) -> Result<(), MeshError> {
    let s = &mesh.starts;
    if s.is_empty() && mesh.corners.is_empty() {
        return Ok(());
    }
    if s.first() != Some(&0) {
        return Err(MeshError::BadFaceOffsets { face: 0 });
    }
    if let Some(f) = s.windows(2).position(|w| w[1] < w[0]) {
        return Err(MeshError::BadFaceOffsets { face: f as u32 });
    }
    if s.last().map(|&e| e as usize) != Some(mesh.corners.len()) {
        return Err(MeshError::BadFaceOffsets { face: mesh.face_count().saturating_sub(1) as u32 });
    }
    Ok(())
}

/// Checks values that no repair can fix: finite positions, explicit edges in range, vertex
/// scalars of the right length. Scalars are data and pass as they are, NaN included (a
/// command that uses one, such as `--sizing`, checks its values).
pub(crate) fn check_values(mesh: &PolyMesh) -> Result<(), MeshError> {
    let nv = mesh.positions.len();
    for (v, p) in mesh.positions.iter().enumerate() {
        if let Some(&value) = p.to_array().iter().find(|c| !c.is_finite()) {
            return Err(MeshError::NonFiniteCoordinate { vertex: v as u32, value });
        }
    }
    for (e, edge) in mesh.edges.iter().enumerate() {
        if let Some(&index) = edge.iter().find(|&&v| v as usize >= nv) {
            return Err(MeshError::EdgeIndexOutOfRange { edge: e as u32, index, vertex_count: nv });
        }
    }
    for (name, values) in &mesh.vertex_scalars {
        if values.len() != nv {
            return Err(MeshError::ScalarLengthMismatch { name: name.clone(), len: values.len(), vertex_count: nv });
        }
    }
    Ok(())
}

/// Checks `mesh` and turns it into a [`TriMesh`] or [`QuadMesh`], applying the repairs
/// `options` allows (see the [module docs](self) for the steps).
///
/// O(n log n) in the corner count; deterministic.
///
/// # Errors
/// A [`MeshError`] naming the input face, vertex or edge: always for an empty mesh, bad face
/// offsets, an out-of-range index, a non-finite coordinate, or a non-orientable
/// component; and, for each repair switched off, for the problem it would have fixed
/// (e.g. [`MeshError::NonManifoldEdge`] with `split_non_manifold` off). Also
/// [`MeshError::Empty`] if repairs leave no face.
///
/// # Example
/// ```
/// use quadlod::{validate, PolyMesh, RepairOptions, ValidMesh};
/// use glam::DVec3;
/// // a square given twice over: vertex 4 duplicates vertex 0
/// let p = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y, DVec3::ZERO];
/// let mesh = PolyMesh::from_faces(p, &[[4, 1, 2, 3]]);
/// let v = validate(&mesh, &RepairOptions::default())?;
/// assert!(matches!(v.mesh, ValidMesh::Quad(_)));
/// assert_eq!(v.report.lines(), ["merged 1 duplicate vertex (e.g. vertex 4)"]);
/// assert!(validate(&mesh, &RepairOptions::none()).is_err()); // vertex 0 is unused
/// # Ok::<(), quadlod::MeshError>(())
/// ```
pub fn validate(mesh: &PolyMesh, options: &RepairOptions) -> Result<Validated, MeshError> {
    let nv = mesh.positions.len();
    let nf = mesh.face_count();
    if nv == 0 || nf == 0 {
        return Err(MeshError::Empty { vertices: nv, faces: nf });
    }
    let limit = INVALID as usize - 1;
    if nv > limit || mesh.corners.len() > limit {
        return Err(MeshError::TooLarge { what: "vertex or corner", count: nv.max(mesh.corners.len()), max: limit });
    }
    check_offsets(mesh)?;
    for (f, face) in mesh.faces().enumerate() {
        if let Some(&index) = face.iter().find(|&&v| v as usize >= nv) {
            return Err(MeshError::IndexOutOfRange { face: f as u32, index, vertex_count: nv });
        }
    }
    check_values(mesh)?;

    let mut report = RepairReport::default();
    let rep: Vec<u32> = if options.merge_duplicate_vertices {
        clean::merge_duplicates(&mesh.positions, &mut report)
    } else {
        (0..nv as u32).collect()
    };
    let faces = clean::clean_faces(mesh, &rep, options, &mut report)?;
    let faces = clean::drop_duplicates(faces, options, &mut report)?;
    if faces.is_empty() {
        return Err(MeshError::Empty { vertices: nv, faces: 0 });
    }
    let all = |k: usize| (0..faces.len()).all(|f| faces.face(f).len() == k);
    let quads = all(4) && !options.triangulate_quads;
    let faces = if quads || all(3) {
        faces
    } else {
        // Triangles cut from a polygon can be slivers or coincide with another polygon's;
        // the same rules apply to them, so the output never has such faces.
        let tris = triangulate::triangulate(faces, &mesh.positions, &mut report);
        let tris = clean::drop_zero_area(tris, &mesh.positions, options, &mut report)?;
        clean::drop_duplicates(tris, options, &mut report)?
    };
    if faces.is_empty() {
        return Err(MeshError::Empty { vertices: nv, faces: 0 });
    }
    let n = if quads { 4 } else { 3 };

    let fixed = topology::orient_and_split(faces.corners, n, nv, &faces.origin, options, &mut report)?;

    // Compact: keep referenced ids (input order, then copies), drop the rest.
    let ext = nv + fixed.copy_origin.len();
    let mut new_id = vec![INVALID; ext];
    for &v in &fixed.corners {
        new_id[v as usize] = 0;
    }
    let mut vertex_origin = Vec::with_capacity(ext);
    for v in 0..ext {
        if new_id[v] == INVALID {
            if v < nv && rep[v] == v as u32 {
                if !options.drop_unreferenced_vertices {
                    return Err(MeshError::IsolatedVertex { vertex: v as u32 });
                }
                report.unreferenced_vertices.add(v as u32);
            }
            continue;
        }
        new_id[v] = vertex_origin.len() as u32;
        vertex_origin.push(if v < nv { v as u32 } else { fixed.copy_origin[v - nv] });
    }
    let vertex_map: Vec<u32> = rep.iter().map(|&r| new_id[r as usize]).collect();
    let corners: Vec<u32> = fixed.corners.iter().map(|&v| new_id[v as usize]).collect();
    let positions: Vec<DVec3> = vertex_origin.iter().map(|&v| mesh.positions[v as usize]).collect();

    let remap = |e: MeshError| remap_error(e, &faces.origin, &vertex_origin);
    // Renaming vertices keeps the twins; the constructor verifies them (and every other
    // invariant) in O(n) instead of rebuilding the adjacency.
    let out = if quads {
        ValidMesh::Quad(QuadMesh::from_corners_and_twins(positions, corners, fixed.twin).map_err(remap)?)
    } else {
        ValidMesh::Tri(TriMesh::from_corners_and_twins(positions, corners, fixed.twin).map_err(remap)?)
    };

    let mut edges = Vec::with_capacity(mesh.edges.len());
    for (e, &[a, b]) in mesh.edges.iter().enumerate() {
        let (a, b) = (vertex_map[a as usize], vertex_map[b as usize]);
        if a == INVALID || b == INVALID || a == b {
            report.dropped_edges.add(e as u32);
        } else {
            edges.push([a, b]);
        }
    }
    let vertex_scalars = mesh
        .vertex_scalars
        .iter()
        .map(|(name, vals)| (name.clone(), vertex_origin.iter().map(|&v| vals[v as usize]).collect()))
        .collect();
    Ok(Validated { mesh: out, report, vertex_origin, vertex_map, face_origin: faces.origin, edges, vertex_scalars })
}

/// Renames output faces and vertices in an error to input ones. The steps above establish
/// every invariant the mesh constructors check, so this is a safety net, not a normal path.
fn remap_error(e: MeshError, face_origin: &[u32], vertex_origin: &[u32]) -> MeshError {
    let f = |x: u32| face_origin.get(x as usize).copied().unwrap_or(x);
    let v = |x: u32| vertex_origin.get(x as usize).copied().unwrap_or(x);
    match e {
        MeshError::NonManifoldEdge { a, b, count, first_face } => {
            MeshError::NonManifoldEdge { a: v(a), b: v(b), count, first_face: f(first_face) }
        }
        MeshError::InconsistentOrientation { a, b, face_a, face_b } => {
            MeshError::InconsistentOrientation { a: v(a), b: v(b), face_a: f(face_a), face_b: f(face_b) }
        }
        MeshError::NonManifoldVertex { vertex, corners } => MeshError::NonManifoldVertex { vertex: v(vertex), corners },
        MeshError::RepeatedVertex { face, vertex } => MeshError::RepeatedVertex { face: f(face), vertex: v(vertex) },
        MeshError::IsolatedVertex { vertex } => MeshError::IsolatedVertex { vertex: v(vertex) },
        other => other,
    }
}

#[cfg(test)]
mod tests;

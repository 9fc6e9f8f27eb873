//! glTF 2.0 binary (GLB) output: one triangle mesh, or a chain of levels of detail in one
//! file through the `MSFT_lod` extension.
//!
//! The file holds, per level, one mesh of one indexed triangle primitive (`POSITION` as
//! `f32` with its bounds, `NORMAL` as area-weighted unit vertex normals, indices as `u16`
//! when the level has fewer than 65,535 vertices, else `u32`) and one node. In a chain the
//! finest level's node is the scene's root and lists the others, finest first, in its
//! `MSFT_lod` extension; its `extras.MSFT_screencoverage` holds one screen coverage per
//! level, decreasing, the last 0: level `i` is shown while the object covers at least
//! `coverage[i]` of the screen, and the coarsest is never hidden (as the `MSFT_lod`
//! extension's README defines them; Babylon.js, for one, reads `MSFT_lod` to load the
//! levels progressively, coarsest first, and does not select by coverage). The extension is
//! used, not required, so a viewer without it shows the finest level. Each level's node also carries
//! `extras` `{"quads", "vertices", "error"}`.
//!
//! A chain from a `.qlod` file, as `quadlod export` writes it:
//! ```
//! use quadlod::{format::{bake, BakeOptions}, io::glb, lod::Lod, QuadMesh};
//! # let p: Vec<glam::DVec3> = (0..=8).flat_map(|j| (0..=8).map(move |i| glam::DVec3::new(i as f64, j as f64, ((i * j) % 3) as f64 * 0.1))).collect();
//! # let f: Vec<[u32; 4]> = (0..8).flat_map(|j| (0..8).map(move |i| [j * 9 + i, j * 9 + i + 1, (j + 1) * 9 + i + 1, (j + 1) * 9 + i])).collect();
//! # let mesh = QuadMesh::from_faces(p, &f)?;
//! let file = bake(&mesh, None, &BakeOptions::default(), None)?.bytes; // or Lod::open(path)
//! let mut lod = Lod::from_bytes(file)?;
//! let mut levels = Vec::new();
//! for (i, n) in lod.chain_quads(3, 0.25).into_iter().enumerate() {
//!     levels.push(lod.glb_level(n, format!("LOD{i}"))?);
//! }
//! // coverages for a 1-pixel error on a 1080-pixel-high 16:9 viewport
//! let (coverage, _dropped) = glb::chain_coverage(&mut levels, 1.0, 1080.0, 16.0 / 9.0);
//! let bytes = glb::encode(&levels, &coverage)?; // or glb::write(path, ..)
//! assert_eq!(&bytes[..4], b"glTF");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Why hand-written
//! The `gltf` crate's JSON types do not model `MSFT_lod` or extras without pulling in its
//! whole serialization feature set; the document here is small, and is built with
//! `serde_json` and checked by reading it back with the `gltf` crate in the tests (and
//! with the Khronos validator, see the closing notes).

use super::error::WriteErrorKind;
use crate::mesh::diagonals::Diagonals;
use crate::MeshError;
use serde_json::{json, Value};

/// One level of a GLB file: a triangle mesh and what it stands for.
#[derive(Debug, Clone, PartialEq)]
pub struct GlbLevel {
    /// Name of the level's mesh and node.
    pub name: String,
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Quads of the level (informative, in the node's `extras`).
    pub quads: usize,
    /// The level's geometric error estimate in model units (informative, in the node's
    /// `extras`).
    pub error: f32,
}

/// A polygon mesh as one GLB level (what [`super::write_mesh`] writes for `.glb`):
/// positions rounded to `f32`, triangles kept, quads split as [`QuadSplitter`] says (on the
/// shorter diagonal unless that folds), larger polygons fanned from their first corner.
/// Explicit edges and vertex scalars are not kept.
pub(crate) fn poly_level(mesh: &crate::PolyMesh, name: &str) -> Result<GlbLevel, WriteErrorKind> {
    let big = mesh
        .positions
        .iter()
        .enumerate()
        .find_map(|(v, p)| p.to_array().into_iter().find(|x| x.abs() > f32::MAX as f64).map(|x| (v as u32, x)));
    if let Some((vertex, value)) = big {
        return Err(WriteErrorKind::F32Range { vertex, value });
    }
    let splitter = QuadSplitter::new(mesh.positions.len(), || mesh.faces());
    let p = |v: u32| mesh.positions[v as usize];
    let quads = mesh.faces().filter_map(|c| match *c {
        [a, b, d, e] => Some(([a, b, d, e], p(a).distance_squared(p(d)) <= p(b).distance_squared(p(e)))),
        _ => None,
    });
    let mut split = splitter.split_all(quads).into_iter();
    let mut triangles = Vec::with_capacity(mesh.corners.len());
    for c in mesh.faces() {
        match *c {
            [a, b, d] => triangles.push([a, b, d]),
            [_, _, _, _] => triangles.extend(split.by_ref().take(2)),
            _ => triangles.extend((1..c.len().saturating_sub(1)).map(|i| [c[0], c[i], c[i + 1]])),
        }
    }
    Ok(GlbLevel {
        name: name.into(),
        positions: mesh.positions.iter().map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect(),
        triangles,
        quads: mesh.faces().filter(|f| f.len() == 4).count(),
        error: 0.0,
    })
}

/// Chooses the diagonal each quad of a mesh is split on so that the triangles do not fold:
/// the shorter one, except
/// - through an interior doublet (a vertex of two faces and two neighbours, which the full
///   level of a converted triangle mesh can have): its two quads share two edges, and
///   their shorter diagonals can be one edge, giving one triangle twice, facing opposite
///   ways;
/// - not on a diagonal that is an edge of the mesh already, or the diagonal of an earlier
///   quad (a third triangle on it), when the other is free;
/// - a quad with doublets on both diagonals (the two-quad "pillow" a closed mesh can end
///   at) on `0-2` if its index is even, else `1-3`: the pillow's two quads then make a
///   tetrahedron.
#[derive(Debug)]
pub(crate) struct QuadSplitter {
    doublet: Vec<bool>,
    /// The mesh's edges (no diagonal taken yet).
    edges: Diagonals,
}

impl QuadSplitter {
    /// The doublets and edges of the mesh of `vertices` vertices and faces `faces`.
    pub(crate) fn new<'a, I: Iterator<Item = &'a [u32]>>(vertices: usize, faces: impl Fn() -> I) -> QuadSplitter {
        let mut count = vec![0u8; vertices];
        for f in faces() {
            for &v in f {
                if let Some(x) = count.get_mut(v as usize) {
                    *x = x.saturating_add(1);
                }
            }
        }
        let edges = Diagonals::new(faces());
        // the neighbours of each vertex of two faces: four entries, two distinct for a doublet
        const NONE: u32 = u32::MAX;
        let mut nb: Vec<[u32; 4]> = count.iter().map(|_| [NONE; 4]).collect();
        for f in faces() {
            let n = f.len();
            for (i, &v) in f.iter().enumerate() {
                if count.get(v as usize) == Some(&2) {
                    let slot = &mut nb[v as usize];
                    for u in [f[(i + n - 1) % n], f[(i + 1) % n]] {
                        if let Some(x) = slot.iter_mut().find(|x| **x == NONE) {
                            *x = u;
                        }
                    }
                }
            }
        }
        let doublet = count
            .iter()
            .zip(&nb)
            .map(|(&c, l)| {
                let mut d = *l;
                d.sort_unstable();
                c == 2 && d[3] != NONE && d[0] == d[1] && d[2] == d[3] && d[1] != d[2]
            })
            .collect();
        QuadSplitter { doublet, edges }
    }

    /// The two triangles of each quad `(q, shorter02)` in order (`shorter02`: whether `0-2`
    /// is its shorter diagonal). A diagonal that is an edge of the mesh, or the diagonal of
    /// an earlier quad, would put a third triangle on it: the other one is taken instead
    /// when it is free ([`Diagonals`]).
    pub(crate) fn split_all(mut self, quads: impl Iterator<Item = ([u32; 4], bool)>) -> Vec<[u32; 3]> {
        let mut out = Vec::new();
        for (f, (q, shorter02)) in quads.enumerate() {
            let d = |i: usize| self.doublet.get(q[i] as usize).copied().unwrap_or(false);
            let on02 = match (d(0) || d(2), d(1) || d(3)) {
                (true, false) => true,
                (false, true) => false,
                (true, true) => f % 2 == 0,
                (false, false) => shorter02,
            };
            if self.edges.choose(q, on02) {
                out.extend([[q[0], q[1], q[2]], [q[0], q[2], q[3]]]);
            } else {
                out.extend([[q[0], q[1], q[3]], [q[1], q[2], q[3]]]);
            }
        }
        out
    }
}

/// `ARRAY_BUFFER` and `ELEMENT_ARRAY_BUFFER`.
const TARGET_VERTICES: u32 = 34962;
const TARGET_INDICES: u32 = 34963;
/// `FLOAT`, `UNSIGNED_SHORT`, `UNSIGNED_INT`.
const FLOAT: u32 = 5126;
const U16: u32 = 5123;
const U32: u32 = 5125;

/// Encodes `levels` as a GLB file. With one level it is a plain mesh (`coverage` must then
/// be empty); with more, an `MSFT_lod` chain, finest first, with one screen coverage per
/// level in `coverage`, each in `[0, 1]`, strictly decreasing, the last 0 (see the module
/// docs). O(total size).
///
/// # Errors
/// [`WriteErrorKind::InvalidMesh`] if a level has no triangle, a non-finite position or an
/// index past its vertices; [`WriteErrorKind::BadLodChain`] for no level, a coverage list
/// of the wrong length or shape, or a file past the GLB limit of 4 GiB.
pub fn encode(levels: &[GlbLevel], coverage: &[f32]) -> Result<Vec<u8>, WriteErrorKind> {
    let bad = |detail: String| WriteErrorKind::BadLodChain { detail };
    if levels.is_empty() {
        return Err(bad("no level".into()));
    }
    check_coverage(levels.len(), coverage).map_err(bad)?;
    let mut bin: Vec<u8> = Vec::new();
    let (mut views, mut accessors, mut meshes, mut nodes) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (i, l) in levels.iter().enumerate() {
        check_level(l)?;
        let mut view = |bin: &mut Vec<u8>, bytes: &[u8], target: u32| {
            // every view starts 4-aligned (the largest component here is 4 bytes)
            while !bin.len().is_multiple_of(4) {
                bin.push(0);
            }
            views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len(), "target": target}));
            bin.extend_from_slice(bytes);
            views.len() - 1
        };
        let (lo, hi) = bounds(&l.positions);
        let pos: Vec<u8> = l.positions.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let pv = view(&mut bin, &pos, TARGET_VERTICES);
        let nrm: Vec<u8> = normals(l).iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let nv = view(&mut bin, &nrm, TARGET_VERTICES);
        // (u16 indices stop below 65,535, which some APIs read as a primitive restart)
        let (idx, kind): (Vec<u8>, u32) = if l.positions.len() < 65_535 {
            (l.triangles.iter().flatten().flat_map(|&v| (v as u16).to_le_bytes()).collect(), U16)
        } else {
            (l.triangles.iter().flatten().flat_map(|&v| v.to_le_bytes()).collect(), U32)
        };
        let iv = view(&mut bin, &idx, TARGET_INDICES);
        let a = accessors.len();
        let count = l.positions.len();
        accessors.push(json!({"bufferView": pv, "componentType": FLOAT, "count": count, "type": "VEC3",
            "min": lo, "max": hi}));
        accessors.push(json!({"bufferView": nv, "componentType": FLOAT, "count": count, "type": "VEC3"}));
        accessors.push(json!({"bufferView": iv, "componentType": kind, "count": 3 * l.triangles.len(),
            "type": "SCALAR"}));
        meshes.push(json!({"name": l.name, "primitives": [{
            "attributes": {"POSITION": a, "NORMAL": a + 1}, "indices": a + 2, "material": 0, "mode": 4}]}));
        nodes.push(json!({"name": l.name, "mesh": i,
            "extras": {"quads": l.quads, "vertices": count, "error": l.error}}));
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": concat!("quadlod ", env!("CARGO_PKG_VERSION"))},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": [{"name": "quadlod", "pbrMetallicRoughness": {
            "baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.7}}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
    });
    if levels.len() > 1 {
        let root = &mut doc["nodes"][0];
        root["extensions"] = json!({"MSFT_lod": {"ids": (1..levels.len()).collect::<Vec<_>>()}});
        root["extras"]["MSFT_screencoverage"] = json!(coverage);
        doc["extensionsUsed"] = json!(["MSFT_lod"]);
    }
    container(&doc, &bin).ok_or_else(|| bad("the file would pass the GLB limit of 4 GiB".into()))
}

/// Writes `levels` as a GLB file at `path` atomically (see [`encode`] and
/// [`super::write_atomic`]).
///
/// # Errors
/// Those of [`encode`], with the path; [`WriteErrorKind::Io`] if the file cannot be
/// written (the target is then unchanged).
pub fn write(
    path: impl AsRef<std::path::Path>,
    levels: &[GlbLevel],
    coverage: &[f32],
) -> Result<(), super::WriteError> {
    let path = path.as_ref();
    let err = |kind| super::WriteError { path: path.to_path_buf(), kind };
    let bytes = encode(levels, coverage).map_err(err)?;
    super::write_atomic(path, |w: &mut dyn std::io::Write| w.write_all(&bytes))
        .map_err(|source| err(WriteErrorKind::Io { source }))
}

/// Screen coverages for a chain of levels with error estimates `errors` (finest first, in
/// model units), for an object whose bounding sphere has radius `radius`: level `i` gives
/// way to level `i + 1` once level `i + 1`'s error shows as at most `pixel_error` pixels on
/// a viewport `viewport_height` pixels high with aspect ratio `aspect` (width / height).
///
/// The model: a sphere of radius `R` spanning `d` pixels shows a length `e` as `e d / (2R)`
/// pixels, and covers `c = pi d^2 / (4 aspect H^2)` of the viewport's area. So an error `e`
/// stays under `p` pixels while `c <= pi R^2 p^2 / (aspect H^2 e^2)`; that bound for level
/// `i + 1` is `coverage[i]`, clamped to 1, and the last coverage is 0. So where level `i + 1`
/// has error 0, level `i` gives way at once (coverage 1).
#[must_use]
pub fn screen_coverage(errors: &[f32], radius: f64, pixel_error: f64, viewport_height: f64, aspect: f64) -> Vec<f32> {
    let mut out: Vec<f32> = errors
        .iter()
        .skip(1)
        .map(|&e| {
            let e = e as f64;
            if e <= 0.0 {
                return 1.0;
            }
            // (in this order, so that large inputs do not overflow to inf / inf)
            let c = ((radius / e) * (pixel_error / viewport_height)).powi(2) * std::f64::consts::PI / aspect;
            if c.is_nan() {
                0.0
            } else {
                c.clamp(0.0, 1.0) as f32
            }
        })
        .collect();
    if !errors.is_empty() {
        out.push(0.0);
    }
    out
}

/// The screen coverages of a chain by [`screen_coverage`]'s model, with the bounding sphere
/// of the finest level (`levels[0]`, finest first): levels that would never show (a coverage
/// not below the one before) are removed from `levels`, and returned with the quads of
/// each. The coverages are then what [`encode`] takes (none for a single level).
pub fn chain_coverage(
    levels: &mut Vec<GlbLevel>,
    pixel_error: f64,
    viewport_height: f64,
    aspect: f64,
) -> (Vec<f32>, Vec<usize>) {
    let Some(first) = levels.first() else { return (Vec::new(), Vec::new()) };
    let (lo, hi) = bounds(&first.positions);
    let radius = 0.5 * (0..3).map(|a| (hi[a] as f64 - lo[a] as f64).powi(2)).sum::<f64>().sqrt();
    let errors: Vec<f32> = levels.iter().map(|l| l.error).collect();
    let mut coverage = screen_coverage(&errors, radius, pixel_error, viewport_height, aspect);
    let mut dropped = Vec::new();
    let mut i = 1;
    while i < levels.len() {
        if coverage[i] >= coverage[i - 1] {
            dropped.push(levels.remove(i).quads);
            coverage.remove(i - 1);
        } else {
            i += 1;
        }
    }
    if levels.len() == 1 {
        coverage.clear();
    }
    (coverage, dropped)
}

fn check_coverage(levels: usize, coverage: &[f32]) -> Result<(), String> {
    if levels == 1 {
        return if coverage.is_empty() { Ok(()) } else { Err("a single level takes no screen coverage".into()) };
    }
    if coverage.len() != levels {
        return Err(format!("{} screen coverages for {levels} levels (one per level is needed)", coverage.len()));
    }
    if let Some(c) = coverage.iter().find(|c| !(0.0..=1.0).contains(*c)) {
        return Err(format!("screen coverage {c} is not in [0, 1]"));
    }
    if let Some(w) = coverage.windows(2).position(|w| w[1] >= w[0]) {
        return Err(format!(
            "screen coverages must decrease: {} is followed by {} (level {})",
            coverage[w],
            coverage[w + 1],
            w + 1
        ));
    }
    if coverage[levels - 1] != 0.0 {
        return Err("the last screen coverage must be 0 (the coarsest level is never hidden)".into());
    }
    Ok(())
}

fn check_level(l: &GlbLevel) -> Result<(), WriteErrorKind> {
    let invalid = |source| WriteErrorKind::InvalidMesh { source };
    let nv = l.positions.len();
    if l.triangles.is_empty() {
        return Err(invalid(MeshError::Empty { vertices: nv, faces: 0 }));
    }
    if !(l.error.is_finite() && l.error >= 0.0) {
        return Err(WriteErrorKind::BadLodChain { detail: format!("level {:?} has error {}", l.name, l.error) });
    }
    if let Some((vertex, p)) = l.positions.iter().enumerate().find(|(_, p)| p.iter().any(|x| !x.is_finite())) {
        let value = *p.iter().find(|x| !x.is_finite()).unwrap_or(&f32::NAN) as f64;
        return Err(invalid(MeshError::NonFiniteCoordinate { vertex: vertex as u32, value }));
    }
    for (f, t) in l.triangles.iter().enumerate() {
        if let Some(&index) = t.iter().find(|&&v| v as usize >= nv) {
            return Err(invalid(MeshError::IndexOutOfRange { face: f as u32, index, vertex_count: nv }));
        }
    }
    Ok(())
}

fn bounds(p: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for q in p {
        for a in 0..3 {
            lo[a] = lo[a].min(q[a]);
            hi[a] = hi[a].max(q[a]);
        }
    }
    (lo, hi)
}

/// Area-weighted unit vertex normals (the sum of the cross products of a vertex's
/// triangles; for a quad split on a diagonal, the two add up to the cross product of the
/// quad's diagonals whichever way it is split). A vertex whose sum vanishes gets +Z.
fn normals(l: &GlbLevel) -> Vec<[f32; 3]> {
    let p = |v: u32| {
        let q = l.positions[v as usize];
        glam::DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64)
    };
    let mut n = vec![glam::DVec3::ZERO; l.positions.len()];
    for t in &l.triangles {
        let c = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
        for &v in t {
            n[v as usize] += c;
        }
    }
    n.iter()
        .map(|v| {
            let u = v.normalize_or_zero();
            if u == glam::DVec3::ZERO {
                [0.0, 0.0, 1.0]
            } else {
                [u.x as f32, u.y as f32, u.z as f32]
            }
        })
        .collect()
}

/// The GLB container: header, JSON chunk (space-padded), BIN chunk (zero-padded); `None`
/// past 4 GiB.
fn container(doc: &Value, bin: &[u8]) -> Option<Vec<u8>> {
    let mut json = serde_json::to_vec(doc).ok()?;
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let total32 = u32::try_from(total).ok()?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(bin);
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(name: &str) -> GlbLevel {
        GlbLevel {
            name: name.into(),
            positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            quads: 1,
            error: 0.0,
        }
    }

    #[test]
    fn coverage_lists_are_checked() {
        let two = [square("a"), square("b")];
        assert!(encode(&two, &[0.5, 0.0]).is_ok());
        for bad in [&[0.5][..], &[0.5, 0.1], &[0.0, 0.0], &[0.2, 0.5, 0.0], &[1.5, 0.0], &[f32::NAN, 0.0]] {
            assert!(matches!(encode(&two, bad), Err(WriteErrorKind::BadLodChain { .. })), "{bad:?}");
        }
        assert!(matches!(encode(&[square("a")], &[0.0]), Err(WriteErrorKind::BadLodChain { .. })));
        assert!(matches!(encode(&[], &[]), Err(WriteErrorKind::BadLodChain { .. })));
    }

    #[test]
    fn bad_levels_are_refused() {
        let mut l = square("a");
        l.error = f32::NAN;
        assert!(matches!(encode(&[l], &[]), Err(WriteErrorKind::BadLodChain { .. })));
        let mut l = square("a");
        l.triangles[1][2] = 4;
        assert!(matches!(
            encode(&[l], &[]),
            Err(WriteErrorKind::InvalidMesh { source: MeshError::IndexOutOfRange { face: 1, index: 4, .. } })
        ));
        let mut l = square("a");
        l.positions[2][1] = f32::NAN;
        assert!(matches!(
            encode(&[l], &[]),
            Err(WriteErrorKind::InvalidMesh { source: MeshError::NonFiniteCoordinate { vertex: 2, .. } })
        ));
        let mut l = square("a");
        l.triangles.clear();
        assert!(matches!(encode(&[l], &[]), Err(WriteErrorKind::InvalidMesh { .. })));
    }

    #[test]
    fn coverage_follows_the_pixel_model() {
        // R = 1, 1 px on a square 100 px viewport: an error of 0.01 shows as 1 px when the
        // sphere spans 200 px, covering pi * 200^2 / 4 / 100^2 = pi of the screen (clamped)
        let c = screen_coverage(&[0.0, 0.01, 0.1], 1.0, 1.0, 100.0, 1.0);
        assert_eq!(c.len(), 3);
        assert_eq!(c[0], 1.0);
        // an error of 0.1 shows as 1 px at 20 px: pi * 20^2 / 4 / 100^2
        assert!((c[1] as f64 - std::f64::consts::PI * 0.01).abs() < 1e-6, "{c:?}");
        assert_eq!(c[2], 0.0);
        assert!(screen_coverage(&[], 1.0, 1.0, 100.0, 1.0).is_empty());
    }

    /// Indices are `u16` below 65,535 vertices, else `u32`, and read back the same.
    #[test]
    fn index_width_follows_the_vertex_count() {
        use gltf::accessor::DataType;
        for (nv, want) in [(65_534u32, DataType::U16), (65_535, DataType::U32)] {
            let l = GlbLevel {
                name: "fan".into(),
                positions: (0..nv).map(|i| [i as f32, (i % 7) as f32, (i % 3) as f32]).collect(),
                triangles: (1..nv - 1).map(|i| [0, i, i + 1]).collect(),
                quads: 0,
                error: 0.0,
            };
            let bytes = encode(std::slice::from_ref(&l), &[]).unwrap();
            let g = gltf::Gltf::from_slice(&bytes).unwrap();
            let blob = g.blob.as_deref().unwrap();
            let prim = g.meshes().next().unwrap().primitives().next().unwrap();
            let acc = prim.indices().unwrap();
            assert_eq!(acc.data_type(), want, "{nv} vertices");
            assert_eq!(acc.view().unwrap().offset() % 4, 0);
            let r = prim.reader(|_| Some(blob));
            let idx: Vec<u32> = r.read_indices().unwrap().into_u32().collect();
            assert_eq!(idx, l.triangles.iter().flatten().copied().collect::<Vec<_>>());
            let pos: Vec<[f32; 3]> = r.read_positions().unwrap().collect();
            assert_eq!(pos, l.positions);
            assert_eq!((acc.count(), bytes.len() % 4), (3 * (nv as usize - 2), 0));
        }
    }

    /// Triangles with the same three corners (a fold).
    fn folds(t: &[[u32; 3]]) -> usize {
        let mut sets: Vec<[u32; 3]> = t
            .iter()
            .map(|t| {
                let mut s = *t;
                s.sort_unstable();
                s
            })
            .collect();
        sets.sort_unstable();
        sets.windows(2).filter(|w| w[0] == w[1]).count()
    }

    /// A 3 x 3 grid whose cell `(ci, cj)` holds an interior doublet lifted off the grid, so
    /// that both of its quads' shorter diagonals are the cell's diagonal.
    fn doublet_grid(ci: u32, cj: u32) -> (Vec<[f64; 3]>, Vec<[u32; 4]>) {
        let n = 3u32;
        let mut p: Vec<[f64; 3]> = (0..=n).flat_map(|j| (0..=n).map(move |i| [i as f64, j as f64, 0.0])).collect();
        let id = |i: u32, j: u32| j * (n + 1) + i;
        let mut f = Vec::new();
        for j in 0..n {
            for i in 0..n {
                if (i, j) != (ci, cj) {
                    f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
                }
            }
        }
        p.push([ci as f64 + 0.5, cj as f64 + 0.5, 2.0]);
        let v = (p.len() - 1) as u32;
        let (a, b, c, d) = (id(ci, cj), id(ci + 1, cj), id(ci + 1, cj + 1), id(ci, cj + 1));
        f.push([a, b, c, v]);
        f.push([a, v, c, d]);
        (p, f)
    }

    fn split_all(p: &[[f64; 3]], f: &[[u32; 4]]) -> Vec<[u32; 3]> {
        let s = QuadSplitter::new(p.len(), || f.iter().map(|q| &q[..]));
        let d2 = |a: u32, b: u32| (0..3).map(|i| (p[a as usize][i] - p[b as usize][i]).powi(2)).sum::<f64>();
        s.split_all(f.iter().map(|q| (*q, d2(q[0], q[2]) <= d2(q[1], q[3]))))
    }

    #[test]
    fn quads_are_split_without_folds() {
        // a doublet inside the grid, and one in its corner cell (its quads' other corners
        // are border vertices of two faces: not doublets)
        for (ci, cj) in [(1, 1), (0, 0), (2, 1)] {
            let (p, f) = doublet_grid(ci, cj);
            let plain: Vec<[u32; 3]> = f
                .iter()
                .flat_map(|q| {
                    let d2 =
                        |a: u32, b: u32| (0..3).map(|i| (p[a as usize][i] - p[b as usize][i]).powi(2)).sum::<f64>();
                    if d2(q[0], q[2]) <= d2(q[1], q[3]) {
                        [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
                    } else {
                        [[q[0], q[1], q[3]], [q[1], q[2], q[3]]]
                    }
                })
                .collect();
            assert_eq!(folds(&plain), 1, "cell {ci},{cj}: the fixture folds on the shorter diagonals");
            assert_eq!(folds(&split_all(&p, &f)), 0, "cell {ci},{cj}");
        }
        // the two-quad pillow: a tetrahedron
        let p = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.1], [0.0, 1.0, 0.0]];
        let f = vec![[0, 1, 2, 3], [0, 3, 2, 1]];
        let t = split_all(&p, &f);
        assert_eq!(folds(&t), 0, "{t:?}");
        let mut edges: Vec<(u32, u32)> =
            t.iter().flat_map(|t| (0..3).map(move |i| (t[i].min(t[(i + 1) % 3]), t[i].max(t[(i + 1) % 3])))).collect();
        edges.sort_unstable();
        edges.dedup();
        assert_eq!(edges.len(), 6, "a tetrahedron has six edges: {t:?}");
        // a shorter diagonal that is an edge already, or an earlier quad's, is not taken
        let s = QuadSplitter::new(8, || [&[0u32, 1, 2, 3][..], &[0, 2, 4, 5][..], &[1, 6, 3, 7][..]].into_iter());
        let t = s.split_all([([0, 1, 2, 3], true), ([0, 2, 4, 5], true), ([1, 6, 3, 7], true)].into_iter());
        assert_eq!(t[..2], [[0, 1, 3], [1, 2, 3]], "0-2 is an edge");
        assert_eq!(t[2..4], [[0, 2, 4], [0, 4, 5]]);
        assert_eq!(t[4..], [[1, 6, 7], [6, 3, 7]], "1-3 is the first quad's diagonal");
    }

    proptest::proptest! {
        /// Any level data: an error or a file the `gltf` crate reads back, never a panic.
        #[test]
        fn any_levels_encode_or_fail_cleanly(
            raw in proptest::collection::vec(
                (proptest::collection::vec(proptest::prop_oneof![
                    4 => [-10f32..10.0, -10f32..10.0, -10f32..10.0],
                    1 => proptest::prelude::any::<[f32; 3]>(),
                ], 0..12),
                 proptest::collection::vec([0u32..14, 0u32..14, 0u32..14], 0..12),
                 proptest::prelude::any::<f32>()),
                0..4),
            coverage in proptest::collection::vec(proptest::prelude::any::<f32>(), 0..5),
            wrap in proptest::bool::weighted(0.8),
        ) {
            let levels: Vec<GlbLevel> = raw
                .into_iter()
                .enumerate()
                .map(|(i, (positions, mut triangles, error))| {
                    if wrap {
                        // mostly indices in range, so that some levels are written
                        let n = positions.len().max(1) as u32;
                        triangles.iter_mut().flatten().for_each(|v| *v %= n);
                    }
                    GlbLevel { name: format!("L{i}"), positions, triangles, quads: 0, error }
                })
                .collect();
            // a single level takes no coverage: mostly give it none
            let coverage = if levels.len() == 1 && wrap { Vec::new() } else { coverage };
            if let Ok(bytes) = encode(&levels, &coverage) {
                let g = gltf::Gltf::from_slice(&bytes).unwrap();
                proptest::prop_assert_eq!(g.nodes().count(), levels.len());
                let blob = g.blob.as_deref().unwrap();
                for (m, l) in g.meshes().zip(&levels) {
                    let prim = m.primitives().next().unwrap();
                    let r = prim.reader(|_| Some(blob));
                    proptest::prop_assert_eq!(r.read_positions().unwrap().collect::<Vec<_>>(), l.positions.clone());
                }
            }
        }
    }

    #[test]
    fn normals_are_unit_and_face_out() {
        let n = normals(&square("a"));
        assert!(n.iter().all(|v| *v == [0.0, 0.0, 1.0]), "{n:?}");
    }
}

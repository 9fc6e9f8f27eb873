//! Vertex welding and per-face cleaning: duplicate vertices, degenerate and duplicate faces.

use super::report::RepairReport;
use super::RepairOptions;
use crate::{MeshError, PolyMesh};
use glam::DVec3;

/// A face is "zero area" when twice its area (the length of its Newell normal) is at most
/// this fraction of its longest edge squared: a sliver with an aspect ratio beyond 1e12.
/// That is far above the rounding noise of the cross products (about 1e-16 relative, times
/// the ratio of coordinate magnitude to edge length), so collinear and coincident corners
/// are caught while that ratio stays below about 1e3-1e4, and far below any face a modeller
/// or scanner produces on purpose. (Collinear corners of tiny faces far from the origin may
/// pass as slivers; they do not harm the topology.)
pub const ZERO_AREA_REL: f64 = 1e-12;

/// Faces under construction, with the input face each came from.
#[derive(Debug, Clone, Default)]
pub(crate) struct Faces {
    pub(crate) starts: Vec<u32>,
    pub(crate) corners: Vec<u32>,
    pub(crate) origin: Vec<u32>,
}

impl Faces {
    pub(crate) fn new() -> Self {
        Faces { starts: vec![0], corners: Vec::new(), origin: Vec::new() }
    }
    pub(crate) fn len(&self) -> usize {
        self.origin.len()
    }
    pub(crate) fn is_empty(&self) -> bool {
        self.origin.is_empty()
    }
    pub(crate) fn face(&self, f: usize) -> &[u32] {
        &self.corners[self.starts[f] as usize..self.starts[f + 1] as usize]
    }
    pub(crate) fn push(&mut self, corners: &[u32], origin: u32) {
        self.corners.extend_from_slice(corners);
        // corner counts never exceed the input's, which is below u32::MAX (checked)
        self.starts.push(self.corners.len() as u32);
        self.origin.push(origin);
    }
}

/// For each vertex, the lowest-numbered vertex at exactly the same position (itself if
/// none). `-0.0` and `0.0` are the same position. O(V log V).
pub(crate) fn merge_duplicates(positions: &[DVec3], report: &mut RepairReport) -> Vec<u32> {
    let mut keyed: Vec<([u64; 3], u32)> = positions
        .iter()
        .enumerate()
        .map(|(v, p)| (p.to_array().map(|c| if c == 0.0 { 0 } else { c.to_bits() }), v as u32))
        .collect();
    keyed.sort_unstable();
    let mut rep: Vec<u32> = (0..positions.len() as u32).collect();
    for w in keyed.windows(2) {
        if w[0].0 == w[1].0 {
            rep[w[1].1 as usize] = rep[w[0].1 as usize];
        }
    }
    for (v, &r) in rep.iter().enumerate() {
        if r != v as u32 {
            report.merged_vertices.add(v as u32);
        }
    }
    rep
}

/// True if the polygon through `pts` has zero area in the sense of [`ZERO_AREA_REL`].
pub(crate) fn is_zero_area(pts: &[DVec3]) -> bool {
    let Some(&p0) = pts.first() else { return true };
    let mut normal = DVec3::ZERO;
    let mut longest2 = 0.0f64;
    for (i, &p) in pts.iter().enumerate() {
        let q = pts[(i + 1) % pts.len()];
        normal += (p - p0).cross(q - p0);
        longest2 = longest2.max(p.distance_squared(q));
    }
    normal.length() <= ZERO_AREA_REL * longest2
}

/// True if `face` uses a vertex twice.
fn has_repeat(face: &[u32], scratch: &mut Vec<u32>) -> bool {
    if face.len() <= 8 {
        return face.iter().enumerate().any(|(i, v)| face[..i].contains(v));
    }
    scratch.clear();
    scratch.extend_from_slice(face);
    scratch.sort_unstable();
    scratch.windows(2).any(|w| w[0] == w[1])
}

/// Maps corners through `rep`, removes consecutive repeated corners, and drops (or, with
/// the repair off, reports as errors) faces that are degenerate. O(corners).
pub(crate) fn clean_faces(
    mesh: &PolyMesh,
    rep: &[u32],
    opts: &RepairOptions,
    report: &mut RepairReport,
) -> Result<Faces, MeshError> {
    let mut out = Faces::new();
    out.corners.reserve(mesh.corners.len());
    out.origin.reserve(mesh.face_count());
    let mut buf = Vec::new();
    let mut scratch = Vec::new();
    let mut pts = Vec::new();
    for (f, raw) in mesh.faces().enumerate() {
        let face = f as u32;
        let degenerate = |report: &mut RepairReport, err: MeshError| {
            if opts.drop_degenerate_faces {
                report.degenerate_faces.add(face);
                Ok(())
            } else {
                Err(err)
            }
        };
        if raw.len() < 3 {
            degenerate(report, MeshError::TooFewCorners { face, arity: raw.len() })?;
            continue;
        }
        buf.clear();
        for &v in raw {
            let r = rep[v as usize];
            if buf.last() != Some(&r) {
                buf.push(r);
            }
        }
        while buf.len() > 1 && buf.first() == buf.last() {
            buf.pop();
        }
        let shortened = buf.len() != raw.len();
        if shortened && !opts.drop_degenerate_faces {
            let i =
                (0..raw.len()).find(|&i| rep[raw[i] as usize] == rep[raw[(i + 1) % raw.len()] as usize]).unwrap_or(0);
            return Err(MeshError::RepeatedVertex { face, vertex: rep[raw[i] as usize] });
        }
        if has_repeat(&buf, &mut scratch) {
            let vertex = buf.iter().enumerate().find(|(i, v)| buf[..*i].contains(v)).map_or(0, |(_, &v)| v);
            degenerate(report, MeshError::RepeatedVertex { face, vertex })?;
            continue;
        }
        if buf.len() < 3 {
            degenerate(report, MeshError::TooFewCorners { face, arity: buf.len() })?;
            continue;
        }
        pts.clear();
        pts.extend(buf.iter().map(|&v| mesh.positions[v as usize]));
        if is_zero_area(&pts) {
            degenerate(report, MeshError::ZeroAreaFace { face })?;
            continue;
        }
        if shortened {
            report.shortened_faces.add(face);
        }
        out.push(&buf, face);
    }
    Ok(out)
}

/// Drops faces of zero area (or reports the first as an error with the repair off), naming
/// their input faces. O(corners).
pub(crate) fn drop_zero_area(
    faces: Faces,
    positions: &[DVec3],
    opts: &RepairOptions,
    report: &mut RepairReport,
) -> Result<Faces, MeshError> {
    let mut out = Faces::new();
    let mut pts = Vec::new();
    for f in 0..faces.len() {
        pts.clear();
        pts.extend(faces.face(f).iter().map(|&v| positions[v as usize]));
        if is_zero_area(&pts) {
            if !opts.drop_degenerate_faces {
                return Err(MeshError::ZeroAreaFace { face: faces.origin[f] });
            }
            report.degenerate_faces.add(faces.origin[f]);
        } else {
            out.push(faces.face(f), faces.origin[f]);
        }
    }
    Ok(out)
}

/// Drops every face whose vertex set equals that of an earlier face (the earliest is kept),
/// or reports the first such face as an error with the repair off; the two faces of a closed
/// pillow are not duplicates ([`keep_pillows`]). O(n log n).
pub(crate) fn drop_duplicates(
    faces: Faces,
    opts: &RepairOptions,
    report: &mut RepairReport,
) -> Result<Faces, MeshError> {
    let mut sorted = faces.corners.clone();
    for f in 0..faces.len() {
        sorted[faces.starts[f] as usize..faces.starts[f + 1] as usize].sort_unstable();
    }
    let key = |f: u32| &sorted[faces.starts[f as usize] as usize..faces.starts[f as usize + 1] as usize];
    // Sort by a hash of the sorted corners first (cache-friendly); equal hashes fall back
    // to comparing the corner lists, so collisions cannot merge different faces.
    let hash = |c: &[u32]| {
        c.iter().fold(c.len() as u64, |h, &v| (h.rotate_left(23) ^ u64::from(v)).wrapping_mul(0x9E37_79B9_7F4A_7C15))
    };
    let mut order: Vec<(u64, u32)> = (0..faces.len() as u32).map(|f| (hash(key(f)), f)).collect();
    order.sort_unstable_by(|a, b| a.0.cmp(&b.0).then_with(|| key(a.1).cmp(key(b.1))).then(a.1.cmp(&b.1)));
    let mut first_of = vec![u32::MAX; faces.len()];
    for w in order.windows(2) {
        let ((h0, f0), (h1, f1)) = (w[0], w[1]);
        if h0 == h1 && key(f0) == key(f1) {
            let first = if first_of[f0 as usize] == u32::MAX { f0 } else { first_of[f0 as usize] };
            first_of[f1 as usize] = first;
        }
    }
    keep_pillows(&faces, &mut first_of);
    if first_of.iter().all(|&x| x == u32::MAX) {
        return Ok(faces);
    }
    let mut out = Faces::new();
    for (f, &first) in first_of.iter().enumerate() {
        if first == u32::MAX {
            out.push(faces.face(f), faces.origin[f]);
            continue;
        }
        let (face, first) = (faces.origin[f], faces.origin[first as usize]);
        if !opts.drop_duplicate_faces {
            return Err(MeshError::DuplicateFace { face, first });
        }
        report.duplicate_faces.add(face);
    }
    Ok(out)
}

/// A face with the vertices of an earlier one in the reverse cyclic order is no duplicate
/// when no other face uses any of their edges: the two are a closed pillow (a sphere of two
/// faces, the coarsest level a quad simplifier can reach) and both stay. Clears their marks
/// in `first_of`. (Attached to other faces, such a pair is a double-sided face: its edges
/// have more than two faces, and the second one is dropped.)
fn keep_pillows(faces: &Faces, first_of: &mut [u32]) {
    let reversed = |a: &[u32], b: &[u32]| {
        let n = a.len();
        n == b.len() && b.iter().position(|&v| v == a[0]).is_some_and(|j| (0..n).all(|k| b[(j + n - k) % n] == a[k]))
    };
    let mut group_size = vec![0u32; faces.len()];
    for &first in first_of.iter().filter(|&&x| x != u32::MAX) {
        group_size[first as usize] += 1;
    }
    // (pairs, not larger groups: a third copy is a duplicate whatever its order)
    let pairs: Vec<(usize, usize)> = (0..faces.len())
        .filter_map(|f| {
            let first = first_of[f];
            (first != u32::MAX
                && group_size[first as usize] == 1
                && reversed(faces.face(first as usize), faces.face(f)))
            .then_some((first as usize, f))
        })
        .collect();
    if pairs.is_empty() {
        return;
    }
    let key = crate::mesh::diagonals::edge_key;
    let mut uses: std::collections::HashMap<u64, u32> = std::collections::HashMap::new();
    for &(a, _) in &pairs {
        let c = faces.face(a);
        for i in 0..c.len() {
            uses.insert(key(c[i], c[(i + 1) % c.len()]), 0);
        }
    }
    for f in 0..faces.len() {
        let c = faces.face(f);
        for i in 0..c.len() {
            if let Some(n) = uses.get_mut(&key(c[i], c[(i + 1) % c.len()])) {
                *n += 1;
            }
        }
    }
    for (a, b) in pairs {
        let c = faces.face(a);
        if (0..c.len()).all(|i| uses[&key(c[i], c[(i + 1) % c.len()])] == 2) {
            first_of[b] = u32::MAX;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_area_catches_collinear_and_coincident_corners_only() {
        let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        assert!(is_zero_area(&[p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0)]));
        assert!(is_zero_area(&[p(1.0, 1.0), p(1.0, 1.0), p(1.0, 1.0)]));
        assert!(!is_zero_area(&[p(0.0, 0.0), p(1.0, 0.0), p(0.0, 1.0)]));
        // a thin but real sliver (aspect 1e9) survives
        assert!(!is_zero_area(&[p(0.0, 0.0), p(1.0, 0.0), p(0.5, 1e-9)]));
        // away from the origin (coordinates 1000x the edge length), collinear points are
        // still caught despite rounding
        let o = DVec3::splat(1.0);
        assert!(is_zero_area(&[o, o + DVec3::new(1e-3, 1e-3, 0.0), o + DVec3::new(2e-3, 2e-3, 0.0)]));
    }

    #[test]
    fn merge_maps_to_lowest_index_and_treats_signed_zero_as_equal() {
        let pos = vec![DVec3::X, DVec3::ZERO, DVec3::X, DVec3::new(-0.0, 0.0, 0.0), DVec3::Y];
        let mut r = RepairReport::default();
        assert_eq!(merge_duplicates(&pos, &mut r), vec![0, 1, 0, 1, 4]);
        assert_eq!(r.merged_vertices.count, 2);
        assert_eq!(r.merged_vertices.examples, vec![2, 3]);
    }
}

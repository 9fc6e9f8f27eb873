//! Splitting polygons into triangles: quads on a diagonal, larger polygons by ear clipping
//! in their best-fit plane.

use super::clean::Faces;
use super::report::RepairReport;
use crate::mesh::diagonals::Diagonals;
use crate::mesh::newell;
use glam::{DVec2, DVec3};

/// Polygons with more corners than this are fanned instead of ear-clipped (the clipper is
/// O(k^2)-O(k^3) in the corner count k; real files have small polygons, and a fan is still a
/// valid, manifold triangulation).
pub const EAR_CLIP_MAX_CORNERS: usize = 256;

/// Splits every non-triangle face into triangles that keep its orientation.
///
/// A quad is split on its shorter diagonal, unless that diagonal is already an edge of the
/// mesh or the diagonal of a quad split before (the split would put three faces on it, see
/// [`Diagonals`]) or gives two triangles facing opposite ways (a concave quad) while the
/// other diagonal does not. Polygons with 5 or more corners are
/// ear-clipped in the plane of their Newell normal; if no ear is found (self-intersecting
/// outlines) the rest is fanned. O(n log n) plus the ear clipping.
pub(crate) fn triangulate(faces: Faces, positions: &[DVec3], report: &mut RepairReport) -> Faces {
    let mut diagonals = Diagonals::new((0..faces.len()).map(|f| faces.face(f)));
    let mut out = Faces::new();
    let mut pts = Vec::new();
    let mut tris: Vec<[usize; 3]> = Vec::new();
    for f in 0..faces.len() {
        let c = faces.face(f);
        let origin = faces.origin[f];
        if c.len() == 3 {
            out.push(c, origin);
            continue;
        }
        pts.clear();
        pts.extend(c.iter().map(|&v| positions[v as usize]));
        tris.clear();
        if c.len() == 4 {
            let n = newell(&pts);
            let facing = |t: [usize; 3]| (pts[t[1]] - pts[t[0]]).cross(pts[t[2]] - pts[t[0]]).dot(n) > 0.0;
            let splits = [[[0, 1, 2], [0, 2, 3]], [[0, 1, 3], [1, 2, 3]]];
            let len2 = [pts[0].distance_squared(pts[2]), pts[1].distance_squared(pts[3])];
            // lexicographic: avoid an existing or taken diagonal (`Diagonals`), then folded
            // triangles, then length
            let score = |s: usize| (!(facing(splits[s][0]) && facing(splits[s][1])), len2[s]);
            let prefer02 = score(1).partial_cmp(&score(0)) != Some(std::cmp::Ordering::Less);
            let on02 = diagonals.choose([c[0], c[1], c[2], c[3]], prefer02);
            tris.extend_from_slice(&splits[usize::from(!on02)]);
        } else {
            ear_clip(&pts, &mut tris);
        }
        report.triangulated_faces.add(origin);
        report.triangles_from_polygons += tris.len();
        for t in &tris {
            out.push(&t.map(|i| c[i]), origin);
        }
    }
    out
}

fn cross2(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// Triangulates a simple polygon (given in order) into `out` as corner-index triples with the
/// polygon's orientation.
pub(crate) fn ear_clip(pts: &[DVec3], out: &mut Vec<[usize; 3]>) {
    let k = pts.len();
    let fan = |rem: &[usize], out: &mut Vec<[usize; 3]>| {
        for i in 1..rem.len().saturating_sub(1) {
            out.push([rem[0], rem[i], rem[i + 1]]);
        }
    };
    let n = newell(pts);
    if k > EAR_CLIP_MAX_CORNERS || n.length_squared() == 0.0 || !n.is_finite() {
        let all: Vec<usize> = (0..k).collect();
        fan(&all, out);
        return;
    }
    let n = n.normalize();
    let u = n.any_orthonormal_vector();
    let v = n.cross(u); // u x v = n, so the polygon is counter-clockwise in (u, v)
    let p: Vec<DVec2> = pts.iter().map(|&q| DVec2::new(q.dot(u), q.dot(v))).collect();
    let mut rem: Vec<usize> = (0..k).collect();
    let mut start = 0usize;
    while rem.len() > 3 {
        let m = rem.len();
        let ear = (0..m).map(|s| (start + s) % m).find(|&j| {
            let (a, b, c) = (rem[(j + m - 1) % m], rem[j], rem[(j + 1) % m]);
            if cross2(p[a], p[b], p[c]) <= 0.0 {
                return false; // reflex or flat corner
            }
            !rem.iter().any(|&w| {
                w != a
                    && w != b
                    && w != c
                    && cross2(p[a], p[b], p[w]) >= 0.0
                    && cross2(p[b], p[c], p[w]) >= 0.0
                    && cross2(p[c], p[a], p[w]) >= 0.0
            })
        });
        let Some(j) = ear else {
            fan(&rem, out);
            return;
        };
        out.push([rem[(j + m - 1) % m], rem[j], rem[(j + 1) % m]]);
        rem.remove(j);
        start = j % rem.len();
    }
    out.push([rem[0], rem[1], rem[2]]);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area_sum(pts: &[DVec3], tris: &[[usize; 3]]) -> f64 {
        tris.iter().map(|t| (pts[t[1]] - pts[t[0]]).cross(pts[t[2]] - pts[t[0]]).z / 2.0).sum()
    }

    #[test]
    fn ear_clipping_covers_a_concave_polygon_without_flips() {
        // an "L" hexagon, counter-clockwise, area 3
        let pts: Vec<DVec3> = [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 2.0), (0.0, 2.0)]
            .iter()
            .map(|&(x, y)| DVec3::new(x, y, 0.0))
            .collect();
        let mut tris = Vec::new();
        ear_clip(&pts, &mut tris);
        assert_eq!(tris.len(), 4);
        assert!((area_sum(&pts, &tris) - 3.0).abs() < 1e-12);
        for t in &tris {
            let z = (pts[t[1]] - pts[t[0]]).cross(pts[t[2]] - pts[t[0]]).z;
            assert!(z > 0.0, "flipped or flat triangle {t:?}");
        }
    }

    #[test]
    fn concave_quad_uses_the_diagonal_through_the_reflex_corner() {
        // counter-clockwise dart; corner 2 is reflex, so 0-2 (length 3) is the only
        // diagonal inside it, although 1-3 (length 2) is shorter
        let pos = vec![DVec3::new(-3.0, 0.0, 0.0), DVec3::new(1.0, -1.0, 0.0), DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0)];
        let mut faces = Faces::new();
        faces.push(&[0, 1, 2, 3], 7);
        let mut r = RepairReport::default();
        let out = triangulate(faces, &pos, &mut r);
        assert_eq!(out.len(), 2);
        for f in 0..2 {
            let t = out.face(f);
            let z = (pos[t[1] as usize] - pos[t[0] as usize]).cross(pos[t[2] as usize] - pos[t[0] as usize]).z;
            assert!(z > 0.0, "folded split: {t:?}");
            assert_eq!(out.origin[f], 7);
        }
        assert_eq!(r.triangulated_faces.count, 1);
        assert_eq!(r.triangles_from_polygons, 2);
    }
}

//! Geometric metrics of a [`PolyMesh`]: face areas, homeometry, quad corner angles,
//! geometric degeneracies, and the triangulation used for distance queries.

use super::{Homeometry, QuadAngles, Summary};
use crate::PolyMesh;
use glam::DVec3;

/// Area of a triangle.
#[inline]
pub(super) fn tri_area(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    0.5 * (b - a).cross(c - a).length()
}

/// Area of every face: triangles their own; quads the average of the two diagonal splits;
/// n-gons (n > 4) a fan around the vertex centroid; faces with fewer than 3 corners 0.
pub(super) fn face_areas(m: &PolyMesh) -> Vec<f64> {
    let p = &m.positions;
    m.faces()
        .map(|f| {
            let q = |i: usize| p[f[i] as usize];
            match f.len() {
                0..=2 => 0.0,
                3 => tri_area(q(0), q(1), q(2)),
                4 => {
                    let s02 = tri_area(q(0), q(1), q(2)) + tri_area(q(0), q(2), q(3));
                    let s13 = tri_area(q(0), q(1), q(3)) + tri_area(q(1), q(2), q(3));
                    0.5 * (s02 + s13)
                }
                k => {
                    let c = (0..k).map(q).sum::<DVec3>() / k as f64;
                    (0..k).map(|i| tri_area(c, q(i), q((i + 1) % k))).sum()
                }
            }
        })
        .collect()
}

/// Bounding-box diagonal of the referenced vertices with finite coordinates (`None` if
/// there are none).
pub(super) fn bbox_diagonal(m: &PolyMesh, referenced: &[bool]) -> Option<f64> {
    let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for (p, _) in m.positions.iter().zip(referenced).filter(|(p, &r)| r && p.is_finite()) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (lo.x <= hi.x).then(|| (hi - lo).length())
}

/// Homeometry over `edges` (unique undirected edges) and the quads' diagonals.
pub(super) fn homeometry(m: &PolyMesh, edges: &[[u32; 2]], areas: &[f64]) -> Homeometry {
    let p = &m.positions;
    let area: f64 = areas.iter().sum();
    let nf = m.face_count();
    let mu = (nf > 0 && area > 0.0 && area.is_finite()).then(|| (area / nf as f64).sqrt());
    let mut non_finite = 0usize;
    let mut keep = |x: f64, out: &mut Vec<f64>| {
        if x.is_finite() {
            out.push(x);
        } else {
            non_finite += 1;
        }
    };
    let (mut e, mut d) = (Vec::new(), Vec::new());
    if let Some(mu) = mu {
        e.reserve(edges.len());
        for &[a, b] in edges {
            keep(p[a as usize].distance(p[b as usize]) / mu, &mut e);
        }
        let dmu = std::f64::consts::SQRT_2 * mu;
        for f in m.faces().filter(|f| f.len() == 4) {
            keep(p[f[0] as usize].distance(p[f[2] as usize]) / dmu, &mut d);
            keep(p[f[1] as usize].distance(p[f[3] as usize]) / dmu, &mut d);
        }
    }
    let mut all: Vec<f64> = e.iter().chain(&d).copied().collect();
    let msd_from_ideal =
        (!all.is_empty()).then(|| all.iter().map(|x| (x - 1.0) * (x - 1.0)).sum::<f64>() / all.len() as f64);
    Homeometry {
        area,
        mu,
        all: Summary::of(&mut all),
        edges: Summary::of(&mut e),
        diagonals: Summary::of(&mut d),
        msd_from_ideal,
        non_finite,
    }
}

/// |corner angle - 90°| over all corners of all quads; corners with a zero-length side or
/// a non-finite angle are skipped.
pub(super) fn quad_angles(m: &PolyMesh) -> Option<QuadAngles> {
    let p = &m.positions;
    let mut devs = Vec::new();
    for f in m.faces().filter(|f| f.len() == 4) {
        for i in 0..4 {
            let o = p[f[i] as usize];
            let a = p[f[(i + 3) % 4] as usize] - o;
            let b = p[f[(i + 1) % 4] as usize] - o;
            if a.length_squared() > 0.0 && b.length_squared() > 0.0 {
                let angle = a.cross(b).length().atan2(a.dot(b)).to_degrees();
                let dev = (angle - 90.0).abs();
                if dev.is_finite() {
                    devs.push(dev);
                }
            }
        }
    }
    if devs.is_empty() {
        return None;
    }
    let n = devs.len() as f64;
    Some(QuadAngles {
        corners: devs.len(),
        mean_abs_dev_deg: devs.iter().sum::<f64>() / n,
        max_abs_dev_deg: devs.iter().copied().fold(0.0, f64::max),
        rms_dev_deg: (devs.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
    })
}

/// Triangles for geometric queries: triangles as they are; quads split on the shorter
/// diagonal (ties: `0-2`), like [`crate::QuadMesh::triangulate_shorter_diagonal`]; n-gons
/// fanned from their first corner; faces with fewer than 3 corners dropped.
pub(super) fn triangulate(m: &PolyMesh) -> Vec<[u32; 3]> {
    let p = &m.positions;
    let mut out = Vec::with_capacity(m.corners.len());
    for f in m.faces() {
        match f.len() {
            0..=2 => {}
            4 => {
                let d02 = p[f[0] as usize].distance_squared(p[f[2] as usize]);
                let d13 = p[f[1] as usize].distance_squared(p[f[3] as usize]);
                if d02 <= d13 {
                    out.extend([[f[0], f[1], f[2]], [f[0], f[2], f[3]]]);
                } else {
                    out.extend([[f[0], f[1], f[3]], [f[1], f[2], f[3]]]);
                }
            }
            k => out.extend((1..k - 1).map(|i| [f[0], f[i], f[i + 1]])),
        }
    }
    out
}

/// Newell normal (twice the vector area) of face `f`; zero for fewer than 3 corners.
pub(super) fn newell_normal(p: &[DVec3], f: &[u32]) -> DVec3 {
    if f.len() < 3 {
        return DVec3::ZERO;
    }
    let o = p[f[0] as usize];
    (1..f.len() - 1).map(|i| (p[f[i] as usize] - o).cross(p[f[i + 1] as usize] - o)).sum()
}

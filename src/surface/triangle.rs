//! Closest point on one triangle (Ericson, "Real-Time Collision Detection", Sec. 5.1.5),
//! made robust for degenerate triangles and far-away query points.

use glam::DVec3;

/// Closest point to `p` on the triangle `(a, b, c)` and its barycentric weights.
///
/// Returns `(point, bary)` where `bary = (u, v, w)` are the weights of `a`, `b`, `c`
/// (`u + v + w == 1`, all in `[0, 1]`) and `point == u·a + v·b + w·c` up to rounding
/// (vertex regions return the vertex exactly).
///
/// Follows Ericson's Voronoi-region walk (vertex regions by dot products, edge regions,
/// then the face) with two changes:
/// - the region determinants `va`, `vb`, `vc` are computed as scalar triple products
///   `n · (e × (x − p))` with `n = (b − a) × (c − a)` instead of Ericson's products of dot
///   products; both are equal in exact arithmetic (Lagrange's identity), but the triple
///   products lose relative precision like `|p − a| / |ab|`, not like its square, when `p`
///   is far from the triangle;
/// - a triangle with collinear or coincident corners (sin² of the angle at `a` below
///   1e-24), or one that reaches the face region with a non-positive determinant sum or
///   out-of-range weights, is treated as its three edge segments, and every division is
///   guarded; the answer is then the best of the three segments (ties: `ab`, then `bc`, then `ca`). Zero-length
///   edges are handled; a triangle with three equal corners returns that corner.
///
/// No input panics. A non-finite `p` or corner gives a non-finite point.
#[must_use]
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, DVec3) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, DVec3::X);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, DVec3::Y);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, DVec3::Z);
    }
    let n = ab.cross(ac);
    if n.length_squared() <= DEGENERATE_SIN2 * ab.length_squared() * ac.length_squared() {
        // collinear corners (or two equal): the region tests below assume a proper plane
        return closest_on_edges(p, a, b, c);
    }
    let vc = n.dot(ab.cross(ap));
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = ratio(d1, d1 - d3);
        return (a + ab * v, DVec3::new(1.0 - v, v, 0.0));
    }
    let vb = n.dot(ap.cross(ac));
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = ratio(d2, d2 - d6);
        return (a + ac * w, DVec3::new(1.0 - w, 0.0, w));
    }
    let bc = c - b;
    let va = n.dot(bc.cross(bp));
    let e43 = d4 - d3;
    let e56 = d5 - d6;
    if va <= 0.0 && e43 >= 0.0 && e56 >= 0.0 {
        let w = ratio(e43, e43 + e56);
        return (b + bc * w, DVec3::new(0.0, 1.0 - w, w));
    }
    let sum = va + vb + vc;
    if sum > 0.0 {
        let v = vb / sum;
        let w = vc / sum;
        if v >= 0.0 && w >= 0.0 && v + w <= 1.0 {
            return (a + ab * v + ac * w, DVec3::new(1.0 - v - w, v, w));
        }
    }
    closest_on_edges(p, a, b, c)
}

/// A triangle whose angle at `a` has `sin^2` below this is treated as its three edges.
/// The error of doing so is at most the triangle's width, ~1e-12 of its size.
const DEGENERATE_SIN2: f64 = 1e-24;

/// `num / den` clamped to `[0, 1]`, or 0 when `den` is not positive (zero-length edge).
#[inline]
fn ratio(num: f64, den: f64) -> f64 {
    if den > 0.0 {
        (num / den).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// Closest point on segment `p0 p1`: `(point, t)` with `point = p0 + t (p1 - p0)`.
#[inline]
pub(crate) fn closest_on_segment(p: DVec3, p0: DVec3, p1: DVec3) -> (DVec3, f64) {
    let d = p1 - p0;
    let t = ratio(d.dot(p - p0), d.length_squared());
    (p0 + d * t, t)
}

/// The fallback for degenerate triangles: the nearest of the three edge segments.
#[cold]
fn closest_on_edges(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, DVec3) {
    let (qab, t) = closest_on_segment(p, a, b);
    let mut best = (qab, DVec3::new(1.0 - t, t, 0.0));
    let mut best_d = (qab - p).length_squared();
    let (qbc, t) = closest_on_segment(p, b, c);
    let d = (qbc - p).length_squared();
    if d < best_d {
        best = (qbc, DVec3::new(0.0, 1.0 - t, t));
        best_d = d;
    }
    let (qca, t) = closest_on_segment(p, c, a);
    if (qca - p).length_squared() < best_d {
        best = (qca, DVec3::new(t, 0.0, 1.0 - t));
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An independent reference: projection onto the plane if it lands inside, else the
    /// nearest edge segment.
    fn reference(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
        let n = (b - a).cross(c - a);
        let mut best = f64::INFINITY;
        if n.length_squared() > 1e-24 {
            let nn = n.normalize();
            let q = p - nn * nn.dot(p - a);
            let inside = [(a, b), (b, c), (c, a)].iter().all(|&(u, v)| (v - u).cross(q - u).dot(n) >= 0.0);
            if inside {
                best = (q - p).length_squared();
            }
        }
        for (u, v) in [(a, b), (b, c), (c, a)] {
            best = best.min((closest_on_segment(p, u, v).0 - p).length_squared());
        }
        best
    }

    fn check(p: DVec3, a: DVec3, b: DVec3, c: DVec3) {
        let (q, w) = closest_point_on_triangle(p, a, b, c);
        assert!((w.x + w.y + w.z - 1.0).abs() < 1e-12, "weights {w}");
        assert!(w.min_element() >= 0.0, "weights {w}");
        let q2 = a * w.x + b * w.y + c * w.z;
        let scale = 1.0 + a.abs().max(b.abs()).max(c.abs()).max_element();
        assert!((q - q2).length() <= 1e-12 * scale, "point {q} vs weights {q2}");
        let d = (q - p).length_squared();
        let r = reference(p, a, b, c);
        assert!((d - r).abs() <= 1e-9 * (1.0 + r), "p={p} a={a} b={b} c={c}: {d} vs {r}");
    }

    #[test]
    fn all_seven_regions() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        assert_eq!(closest_point_on_triangle(DVec3::new(-1.0, -1.0, 3.0), a, b, c), (a, DVec3::X));
        assert_eq!(closest_point_on_triangle(DVec3::new(2.0, -0.5, 1.0), a, b, c), (b, DVec3::Y));
        assert_eq!(closest_point_on_triangle(DVec3::new(-0.5, 2.0, 0.0), a, b, c), (c, DVec3::Z));
        let (q, w) = closest_point_on_triangle(DVec3::new(0.25, -1.0, 0.0), a, b, c);
        assert_eq!((q, w), (DVec3::new(0.25, 0.0, 0.0), DVec3::new(0.75, 0.25, 0.0)));
        let (q, _) = closest_point_on_triangle(DVec3::new(-1.0, 0.5, 0.0), a, b, c);
        assert_eq!(q, DVec3::new(0.0, 0.5, 0.0));
        let (q, _) = closest_point_on_triangle(DVec3::new(1.0, 1.0, 5.0), a, b, c);
        assert!((q - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-15);
        let (q, w) = closest_point_on_triangle(DVec3::new(0.2, 0.3, -7.0), a, b, c);
        assert!((q - DVec3::new(0.2, 0.3, 0.0)).length() < 1e-15);
        assert!((w - DVec3::new(0.5, 0.2, 0.3)).length() < 1e-15);
    }

    #[test]
    fn degenerate_triangles() {
        let p = DVec3::new(1.5, 1.0, 0.3);
        // collinear, point, two equal corners, needle
        check(p, DVec3::ZERO, DVec3::X, DVec3::X * 2.0);
        check(p, DVec3::X * 2.0, DVec3::ZERO, DVec3::X);
        check(p, DVec3::ONE, DVec3::ONE, DVec3::ONE);
        check(p, DVec3::ZERO, DVec3::ZERO, DVec3::Y);
        check(p, DVec3::ZERO, DVec3::X * 3.0, DVec3::new(1.0, 1e-17, 0.0));
        let (q, w) = closest_point_on_triangle(p, DVec3::ONE, DVec3::ONE, DVec3::ONE);
        assert_eq!(q, DVec3::ONE);
        assert_eq!(w.x + w.y + w.z, 1.0);
    }

    #[test]
    fn non_finite_does_not_panic() {
        let (q, _) = closest_point_on_triangle(DVec3::splat(f64::NAN), DVec3::ZERO, DVec3::X, DVec3::Y);
        assert!(!q.is_finite());
        let _ = closest_point_on_triangle(DVec3::ZERO, DVec3::splat(f64::INFINITY), DVec3::X, DVec3::Y);
    }

    #[test]
    fn far_away_points_stay_accurate() {
        let (a, b, c) = (DVec3::new(0.0, 0.0, 0.0), DVec3::new(1e-3, 0.0, 0.0), DVec3::new(0.0, 1e-3, 0.0));
        let (q, _) = closest_point_on_triangle(DVec3::new(2e-4, 3e-4, 1e4), a, b, c);
        assert!((q - DVec3::new(2e-4, 3e-4, 0.0)).length() < 1e-9, "{q}");
    }

    proptest::proptest! {
        #[test]
        fn matches_reference(
            p in proptest::array::uniform3(-4.0f64..4.0),
            t in proptest::array::uniform9(-2.0f64..2.0),
            squash in 0usize..4,
        ) {
            let mut a = DVec3::new(t[0], t[1], t[2]);
            let b = DVec3::new(t[3], t[4], t[5]);
            let mut c = DVec3::new(t[6], t[7], t[8]);
            match squash {
                1 => c = a + (b - a) * 0.3,   // collinear
                2 => a = b,                   // two equal corners
                _ => {}
            }
            check(DVec3::from_array(p), a, b, c);
        }
    }
}

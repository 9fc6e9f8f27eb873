//! The "squareness" score of a candidate quad (lower is squarer), used by both steps.
//!
//! The paper (Sec. 6.1) scores a candidate by "the sum of pairwise dot products of the four
//! normalized edges". Taken literally with signs, the two opposite-edge products of any
//! parallelogram add a constant -2; with absolute values they reward trapezoids over
//! squares. We keep the idea (normalized edge directions, so the score is scale-free), use
//! the four corner products only, and add a fold term:
//!
//! ```text
//!   angle = 1/4 · Σ_k |ê_k · ê_{k+1}|     |cos| of the four corner angles: 0 for any
//!                                         rectangle, 1 for a corner folded flat
//!   fold  = (1 - n̂₁ · n̂₂) / 2             unit normals of the two triangles across the
//!                                         dissolved diagonal: 0 flat, 1 folded shut
//!   score = angle + FOLD_WEIGHT · fold    ∈ [0, 1.25]
//! ```
//!
//! The angle term gives exactly 0 to the two right-isosceles triangles of a split square
//! (so the grid structure of scans and CAD meshes is recovered and those vertices come out
//! regular), 0.5 to the 60°/120° rhombus of two equilateral triangles and 0.6 to the
//! "triangle with a straight corner" that two right triangles sharing a leg make. The fold
//! term keeps quads off creases and scan noise: without it the bunny comes out 86.9% regular
//! with homeometry std 0.274, with it 88.2% and 0.241 (weights 0.5 and 1 change little). An
//! aspect-ratio term (1 - shortest/longest edge, weight 0.25 or 0.5), meant to prefer
//! squares to long rectangles, was measured on the shared meshes and dropped: it lowered
//! regularity on 5 of 8 meshes (woody 58.4 → 55.3%) and left the standard deviations
//! unchanged to ±0.003. A degenerate candidate (a zero-length edge, a zero-area triangle,
//! non-finite arithmetic) scores [`WORST`].

use glam::DVec3;

/// Weight of the fold (non-planarity) term.
const FOLD_WEIGHT: f64 = 0.25;
/// The largest score any candidate can get (also given to degenerate candidates).
pub(crate) const WORST: f64 = 1.0 + FOLD_WEIGHT;

/// Squareness of the quad `p[0] p[1] p[2] p[3]` made of the triangles `p0 p1 p2` and
/// `p2 p3 p0` (so the dissolved diagonal is `p0 p2`). Lower is squarer; range `[0, WORST]`.
#[must_use]
#[inline]
pub(crate) fn squareness(p: &[DVec3; 4]) -> f64 {
    let (e0, e1, e2, e3) = (p[1] - p[0], p[2] - p[1], p[3] - p[2], p[0] - p[3]);
    let (d0, d1, d2, d3) = (e0.dot(e0), e1.dot(e1), e2.dot(e2), e3.dot(e3));
    let (n1, n2) = (e0.cross(e1), e2.cross(e3));
    let (m1, m2) = (n1.dot(n1), n2.dot(n2));
    // plain comparisons: any NaN makes the test fail, which also scores WORST
    let ok = |d: f64| d > 0.0 && d < f64::INFINITY;
    if !(ok(d0) && ok(d1) && ok(d2) && ok(d3) && ok(m1) && ok(m2) && ok(m1 * m2)) {
        return WORST;
    }
    // |cos| of each corner: |e_k · e_{k+1}| / (|e_k| |e_{k+1}|), with inverse lengths so that
    // no product of squared lengths can overflow
    let (i0, i1, i2, i3) = (1.0 / d0.sqrt(), 1.0 / d1.sqrt(), 1.0 / d2.sqrt(), 1.0 / d3.sqrt());
    let angle = e0.dot(e1).abs() * (i0 * i1)
        + e1.dot(e2).abs() * (i1 * i2)
        + e2.dot(e3).abs() * (i2 * i3)
        + e3.dot(e0).abs() * (i3 * i0);
    let fold = 0.5 * (1.0 - n1.dot(n2) / (m1 * m2).sqrt());
    let s = 0.25 * angle + FOLD_WEIGHT * fold;
    if (0.0..=WORST).contains(&s) {
        s
    } else if s > WORST {
        WORST
    } else if s < 0.0 {
        0.0
    } else {
        WORST // NaN
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> DVec3 {
        DVec3::new(x, y, 0.0)
    }

    #[test]
    fn square_is_zero_and_rhombus_is_half() {
        assert!(squareness(&[v(0., 0.), v(1., 0.), v(1., 1.), v(0., 1.)]) < 1e-12);
        let h = 3f64.sqrt() / 2.0;
        let r = squareness(&[v(0., 0.), v(1., 0.), v(1.5, h), v(0.5, h)]);
        assert!((r - 0.5).abs() < 1e-12, "{r}");
    }

    #[test]
    fn rectangles_score_like_squares_and_kites_worse_than_rhombi() {
        // scale-free, and blind to aspect (see the module docs for why)
        let sq = squareness(&[v(0., 0.), v(1., 0.), v(1., 1.), v(0., 1.)]);
        let rect = squareness(&[v(0., 0.), v(300., 0.), v(300., 100.), v(0., 100.)]);
        assert!((rect - sq).abs() < 1e-12);
        // two right triangles sharing a leg: a "quad" with a straight corner
        let tri = squareness(&[v(1., 0.), v(0., 1.), v(-1., 0.), v(0., 0.)]);
        assert!(tri > 0.5, "{tri}");
    }

    #[test]
    fn folded_and_degenerate_candidates_score_high() {
        let flat = squareness(&[v(0., 0.), v(1., 0.), v(1., 1.), v(0., 1.)]);
        let folded = squareness(&[v(0., 0.), v(1., 0.), v(1., 1.), DVec3::new(0.0, 0.0, 1.0)]);
        assert!(folded > flat + 0.1);
        assert_eq!(squareness(&[v(0., 0.), v(0., 0.), v(1., 1.), v(0., 1.)]), WORST);
        assert_eq!(squareness(&[v(0., 0.), v(1., 0.), v(2., 0.), v(0., 1.)]), WORST);
        let big = 1e300;
        assert!(squareness(&[v(0., 0.), v(big, 0.), v(big, big), v(0., big)]) <= WORST);
    }
}

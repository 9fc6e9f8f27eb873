//! The "squareness" score of a candidate quad (lower is squarer), used by both steps.
//!
//! The paper (Sec. 6.1) scores a candidate by "the sum of pairwise dot products of the four
//! normalized edges". Taken literally with signs, a rectangle and a long thin kite can score
//! the same, and with absolute values the two opposite-edge products reward trapezoids over
//! squares. We keep the idea (normalized edge directions, so the score is scale-free) and
//! make it precise:
//!
//! ```text
//!   angle    = 1/4 · Σ_k |ê_k · ê_{k+1}|        (|cos| of the four corner angles; 0 for
//!                                               any rectangle, 1 for a folded corner)
//!   fold     = (1 - n̂_1 · n̂_2) / 2             (the two triangles' unit normals across the
//!                                               dissolved diagonal: 0 flat, 1 folded shut)
//!   aspect   = 1 - ℓ_min / ℓ_max                (shortest over longest edge; 0 for a rhombus)
//!   score    = angle + FOLD_WEIGHT · fold + ASPECT_WEIGHT · aspect      ∈ [0, 1.5]
//! ```
//!
//! The angle term decides nearly everything: it gives exactly 0 to the two right-isosceles
//! triangles of a split square (so the grid structure of scans and CAD meshes is recovered
//! and those vertices come out regular), 0.5 to the 60°/120° rhombus of two equilateral
//! triangles and 0.6 to the "triangle with a 180° corner" that two right triangles sharing
//! a leg make. The fold term keeps quads off sharp creases; the aspect term breaks the tie
//! between a square and a long rectangle in favour of the square (homeometry). A degenerate
//! candidate (a zero-length edge, a zero-area triangle or non-finite arithmetic) scores
//! [`WORST`]. The weights were chosen on the shared mesh set (see the module docs of
//! [`crate::quadrangulate`] for the measurements).

use glam::DVec3;

/// Weight of the fold (non-planarity) term.
const FOLD_WEIGHT: f64 = 0.25;
/// Weight of the aspect-ratio term.
const ASPECT_WEIGHT: f64 = 0.25;
/// The largest score any candidate can get (also given to degenerate candidates).
pub(crate) const WORST: f64 = 1.0 + FOLD_WEIGHT + ASPECT_WEIGHT;

/// Squareness of the quad `p[0] p[1] p[2] p[3]` made of the triangles `p0 p1 p2` and
/// `p2 p3 p0` (so the dissolved diagonal is `p0 p2`). Lower is squarer; range `[0, WORST]`.
#[must_use]
pub(crate) fn squareness(p: &[DVec3; 4]) -> f64 {
    let e = [p[1] - p[0], p[2] - p[1], p[3] - p[2], p[0] - p[3]];
    let d = e.map(|x| x.length_squared());
    let dmin = d[0].min(d[1]).min(d[2].min(d[3]));
    let dmax = d[0].max(d[1]).max(d[2].max(d[3]));
    let n1 = e[0].cross(e[1]);
    let n2 = e[2].cross(e[3]);
    let (m1, m2) = (n1.length_squared(), n2.length_squared());
    if !(dmin > 0.0 && dmax.is_finite() && m1 > 0.0 && m2 > 0.0) {
        return WORST;
    }
    // |cos| of each corner: |e_k · e_{k+1}| / (|e_k| |e_{k+1}|)
    let il = d.map(|x| 1.0 / x.sqrt());
    let mut angle = 0.0;
    for k in 0..4 {
        angle += e[k].dot(e[(k + 1) % 4]).abs() * il[k] * il[(k + 1) % 4];
    }
    let fold = 0.5 * (1.0 - n1.dot(n2) / (m1 * m2).sqrt());
    let s = 0.25 * angle + FOLD_WEIGHT * fold + ASPECT_WEIGHT * (1.0 - (dmin / dmax).sqrt());
    if s.is_finite() {
        s.clamp(0.0, WORST)
    } else {
        WORST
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
    fn rectangle_is_worse_than_square_and_kite_is_worse_than_rhombus() {
        let sq = squareness(&[v(0., 0.), v(1., 0.), v(1., 1.), v(0., 1.)]);
        let rect = squareness(&[v(0., 0.), v(3., 0.), v(3., 1.), v(0., 1.)]);
        assert!(rect > sq);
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

use super::*;
use proptest::prelude::*;

/// Brute force with the same tie rule: lexicographic min of (dist_sq, index).
fn brute(positions: &[DVec3], tris: &[[u32; 3]], p: DVec3) -> Hit {
    let mut best: Option<Hit> = None;
    for (t, tri) in tris.iter().enumerate() {
        let [a, b, c] = tri.map(|v| positions[v as usize]);
        let (point, bary) = closest_point_on_triangle(p, a, b, c);
        let d = (point - p).length_squared();
        if best.is_none_or(|h| d < h.dist_sq) {
            best = Some(Hit { triangle: t as u32, point, bary, dist_sq: d });
        }
    }
    best.unwrap()
}

/// A small xorshift generator so tests need no RNG crate.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn point(&mut self, s: f64) -> DVec3 {
        DVec3::new(self.next() - 0.5, self.next() - 0.5, self.next() - 0.5) * s
    }
}

/// A regular grid in the plane z = 0 (many exact ties at shared edges and vertices).
fn grid(n: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            p.push(DVec3::new(i as f64, j as f64, 0.0));
        }
    }
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            t.push([a, a + 1, a + n + 2]);
            t.push([a, a + n + 2, a + n + 1]);
        }
    }
    (p, t)
}

#[test]
fn grid_ties_go_to_lowest_index() {
    let (p, t) = grid(16);
    let bvh = TriangleBvh::new(&p, &t).unwrap();
    let mut checked = 0;
    for j in 0..=32 {
        for i in 0..=32 {
            // every half-integer and integer point: on vertices and edges shared by up to
            // six triangles, then lifted off the plane
            for z in [0.0, 0.25, -3.0] {
                let q = DVec3::new(i as f64 * 0.5, j as f64 * 0.5, z);
                let want = brute(&p, &t, q);
                assert_eq!(bvh.closest(q), want, "at {q}");
                assert_eq!(bvh.closest_hinted(q, (i * 7 + j) as u32 % t.len() as u32), want);
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 33 * 33 * 3);
}

#[test]
fn tree_is_balanced_enough_and_covers_all() {
    let (p, t) = grid(64);
    let bvh = TriangleBvh::new(&p, &t).unwrap();
    assert_eq!(bvh.triangle_count(), t.len());
    assert!(bvh.depth() <= 20, "depth {}", bvh.depth());
    let mut seen = vec![false; t.len()];
    for &id in &bvh.ids {
        seen[id as usize] = true;
    }
    assert!(seen.iter().all(|&s| s));
    for (i, tri) in t.iter().enumerate() {
        assert_eq!(bvh.triangle(i as u32), tri.map(|v| p[v as usize]));
    }
}

#[test]
fn all_triangles_on_one_point_and_one_line() {
    // no SAH split is possible: median splits must still terminate and answer correctly
    let p = vec![DVec3::ONE; 3];
    let t = vec![[0u32, 1, 2]; 1000];
    let bvh = TriangleBvh::new(&p, &t).unwrap();
    let h = bvh.closest(DVec3::ZERO);
    assert_eq!(h.triangle, 0);
    assert!((h.dist_sq - 3.0).abs() < 1e-12);
    let p: Vec<DVec3> = (0..300).map(|i| DVec3::X * i as f64).collect();
    let t: Vec<[u32; 3]> = (0..298).map(|i| [i, i + 1, i + 2]).collect();
    let bvh = TriangleBvh::new(&p, &t).unwrap();
    let q = DVec3::new(150.2, 1.0, 0.0);
    assert_eq!(bvh.closest(q), brute(&p, &t, q));
}

#[test]
fn pathological_spacing_keeps_depth_bounded() {
    // exponentially spaced triangles defeat SAH balancing
    let mut p = Vec::new();
    let mut t = Vec::new();
    for i in 0..600u32 {
        let x = 1.05f64.powi(i as i32);
        p.extend([DVec3::new(x, 0.0, 0.0), DVec3::new(x, 1.0, 0.0), DVec3::new(x, 0.0, 1.0)]);
        t.push([3 * i, 3 * i + 1, 3 * i + 2]);
    }
    let bvh = TriangleBvh::new(&p, &t).unwrap();
    assert!(bvh.depth() <= MAX_DEPTH);
    let mut rng = Rng(7);
    for _ in 0..200 {
        let q = DVec3::new(rng.next() * 2e12, rng.next(), rng.next());
        assert_eq!(bvh.closest(q), brute(&p, &t, q));
    }
}

#[test]
fn errors_and_non_finite_queries() {
    let p = [DVec3::ZERO, DVec3::X, DVec3::Y];
    assert_eq!(TriangleBvh::new(&p, &[]).unwrap_err(), SurfaceError::Empty);
    assert!(matches!(TriangleBvh::new(&p, &[[0, 1, 3]]), Err(SurfaceError::IndexOutOfRange { index: 3, .. })));
    let bad = [DVec3::ZERO, DVec3::X, DVec3::new(0.0, f64::NAN, 0.0)];
    assert!(matches!(TriangleBvh::new(&bad, &[[0, 1, 2]]), Err(SurfaceError::NonFiniteCoordinate { vertex: 2, .. })));
    let bvh = TriangleBvh::new(&p, &[[0, 1, 2]]).unwrap();
    let h = bvh.closest(DVec3::splat(f64::NAN));
    assert!(h.dist_sq.is_nan());
    assert!(bvh.closest_hinted(DVec3::splat(f64::INFINITY), 0).dist_sq.is_nan());
    assert_eq!(bvh.closest_within(DVec3::splat(f64::NAN), 1.0), None);
    assert_eq!(bvh.closest_within(DVec3::ZERO, f64::NAN), None);
    assert!(bvh.distance_sq_hinted(DVec3::splat(f64::NAN), 0).0.is_nan());
    // out-of-range hints are ignored
    assert_eq!(bvh.closest_hinted(DVec3::Z, 99), bvh.closest(DVec3::Z));
}

#[test]
fn closest_within_is_inclusive() {
    let p = [DVec3::ZERO, DVec3::X, DVec3::Y];
    let bvh = TriangleBvh::new(&p, &[[0, 1, 2]]).unwrap();
    let q = DVec3::new(0.25, 0.25, 2.0);
    assert_eq!(bvh.closest_within(q, 2.0).map(|h| h.triangle), Some(0));
    assert_eq!(bvh.closest_within(q, 1.999), None);
}

fn soup() -> impl Strategy<Value = (Vec<DVec3>, Vec<[u32; 3]>)> {
    (3usize..60, 1usize..120, any::<u64>()).prop_map(|(nv, nt, seed)| {
        let mut rng = Rng(seed | 1);
        let mut p: Vec<DVec3> = (0..nv).map(|_| rng.point(2.0)).collect();
        // a few exact duplicates so that degenerate triangles and ties appear
        for k in 0..nv / 8 {
            p[nv - 1 - k] = p[k];
        }
        let t = (0..nt)
            .map(|_| {
                let mut tri = [0u32; 3];
                for v in &mut tri {
                    *v = (rng.next() * nv as f64) as u32 % nv as u32;
                }
                tri
            })
            .collect();
        (p, t)
    })
}

proptest! {
    #[test]
    fn bvh_matches_brute_force((p, t) in soup(), seed in any::<u64>()) {
        let bvh = TriangleBvh::new(&p, &t).unwrap();
        let mut rng = Rng(seed | 1);
        for k in 0..40 {
            // near, inside and far away (up to 1e6 times the mesh size)
            let scale = [1.0, 3.0, 1e3, 1e6][k % 4];
            let q = rng.point(scale);
            let want = brute(&p, &t, q);
            prop_assert_eq!(bvh.closest(q), want);
            let hint = (rng.next() * t.len() as f64) as u32;
            prop_assert_eq!(bvh.closest_hinted(q, hint), want);
            let (d, tri) = bvh.distance_sq_hinted(q, hint);
            // exact, or below the rounding level where the search may stop early
            prop_assert!(d == want.dist_sq || (d <= bvh.slack_abs && want.dist_sq <= d));
            prop_assert!(bvh.closest_on_triangle(q, tri).dist_sq == d);
            let r = want.dist_sq.sqrt();
            prop_assert_eq!(bvh.closest_within(q, r * 1.000001), Some(want));
            prop_assert_eq!(bvh.closest_within(q, r * 0.999), None);
        }
    }
}

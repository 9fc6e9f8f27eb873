//! Hausdorff distances against analytic values, and flipped faces.

use super::shapes::*;
use glam::DVec3;
use quadlod::metrics::{hausdorff, stats, Hausdorff, HausdorffOptions, StatsOptions};
use quadlod::PolyMesh;
use std::f64::consts::PI;

fn h(m: &PolyMesh, r: &PolyMesh) -> Hausdorff {
    hausdorff(m, r, &HausdorffOptions::default(), None).unwrap()
}

/// Simpson's rule with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let dx = (b - a) / n as f64;
    let s: f64 = (0..=n)
        .map(|i| {
            f(a + i as f64 * dx)
                * if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                }
        })
        .sum();
    s * dx / 3.0
}

fn within(got: f64, want: f64, rel: f64) -> bool {
    (got - want).abs() <= rel * want.abs()
}

#[test]
fn distance_of_a_mesh_to_itself_is_zero() {
    let mut cases = 0;
    for m in [cube(4), torus(24, 12, 1.0, 0.3), uv_sphere(16, 9), grid(5, 3, 2.0, 1.0), icosphere(2)] {
        let d = h(&m, &m);
        assert!(d.max < 1e-12 && d.mean < 1e-14, "{d:?}");
        assert_eq!(d.samples_param, 100_000, "default budget clamps to 1e5 for small meshes");
        cases += 1;
    }
    assert_eq!(cases, 5);
}

#[test]
fn default_sampling_covers_every_element() {
    let m = torus(100, 60, 1.0, 0.3); // 6000 quads = 12000 triangles
    let d = h(&m, &triangulated(&m));
    assert_eq!(d.samples_param, 120_000);
    let s = d.mesh_to_reference;
    assert_eq!(s.vertex_samples, 6_000);
    assert!(s.edge_samples >= 3 * 6_000, "at least one sample per edge and diagonal");
    assert!(s.face_samples >= 10 * 12_000);
    assert_eq!(s.samples, s.vertex_samples + s.edge_samples + s.face_samples);
    assert!(d.max < 1e-12, "the same surface");
    let small = hausdorff(&m, &m, &HausdorffOptions::with_samples(10), None).unwrap();
    assert_eq!(small.mesh_to_reference.face_samples, 10 * 12_000, "the per-face minimum wins");
}

/// Open prisms inscribed in the unit cylinder: n = 8 sides against a 1024-sided (nearly
/// exact) cylinder. In a cross-section the 8-gon's side is at distance d = cos(π/8) from
/// the axis and has half-width L = sin(π/8):
/// - coarse → fine: a side point at offset s is `1 − sqrt(d² + s²)` from the circle: max
///   `1 − d`, area mean `1/2 − d² atanh(L) / (2L)`;
/// - fine → coarse: a circle point at angle θ from the side's normal is `cos θ − d` from
///   the side: max `1 − d`, mean `L / (π/8) − d`.
#[test]
fn prism_against_cylinder_matches_analytic_gap() {
    let n = 8.0;
    let (d, l) = ((PI / n).cos(), (PI / n).sin());
    let coarse = prism(8, 2.0, 4);
    let fine = prism(1024, 2.0, 8);
    let r = h(&coarse, &fine);
    let diag = r.reference_bbox_diagonal;
    assert!(within(diag, 12f64.sqrt(), 1e-12));
    let max = 1.0 - d;
    let mean_c2f = 0.5 - d * d * l.atanh() / (2.0 * l);
    let mean_f2c = l / (PI / n) - d;
    let (c2f, f2c) = (r.mesh_to_reference, r.reference_to_mesh);
    eprintln!(
        "prism: max {} {} / {max}, mean c2f {} / {mean_c2f}, f2c {} {} / {mean_f2c}",
        c2f.max * diag,
        f2c.max * diag,
        c2f.mean_faces * diag,
        f2c.mean * diag,
        f2c.mean_faces * diag
    );
    assert!(within(c2f.max * diag, max, 0.01), "{} vs {max}", c2f.max * diag);
    assert!(within(c2f.mean_faces * diag, mean_c2f, 0.01), "{} vs {mean_c2f}", c2f.mean_faces * diag);
    assert!(within(f2c.max * diag, max, 0.01), "{} vs {max}", f2c.max * diag);
    assert!(within(f2c.mean * diag, mean_f2c, 0.01), "{} vs {mean_f2c}", f2c.mean * diag);
    assert!(within(f2c.mean_faces * diag, mean_f2c, 0.01));
    assert!(within(r.max * diag, max, 0.01));
    // the symmetric mean lies between the two directed means
    assert!(r.mean >= c2f.mean.min(f2c.mean) && r.mean <= c2f.mean.max(f2c.mean));
}

/// The octahedron (vertices ±e_i) against a level-5 icosphere (20480 triangles, within
/// 5e-4 of the unit sphere). A face lies in a plane at distance d = 1/√3 from the origin;
/// its points are `1 − sqrt(d² + r²)` from the sphere, r measured from the face centre.
/// - max (both directions): `1 − 1/√3`, at the face centres / along the face normals;
/// - area mean over a face: `1 − 6 I / A`, A = √3/2 the face area and
///   `I = ∫₀^{π/3} ((d² + a² sec² φ)^{3/2} − d³) / 3 dφ` over one of the six right
///   triangles around the centre (a = 1/√6 the face's inradius);
/// - mean over an edge (from e_x to e_y): `1 − ∫₀¹ sqrt(1 − 2t + 2t²) dt`; vertices: 0.
///   MeshLab-style all-sample mean = (N · edge mean + N · face mean) / (6 + 2N): the
///   vertex, edge and face samples weigh 6, N and N.
#[test]
fn octahedron_against_sphere_matches_analytic_gap() {
    let (d, a) = (1.0 / 3f64.sqrt(), 1.0 / 6f64.sqrt());
    let i = simpson(|phi| ((d * d + a * a / phi.cos().powi(2)).powf(1.5) - d.powi(3)) / 3.0, 0.0, PI / 3.0, 2000);
    let face_mean = 1.0 - 6.0 * i / (3f64.sqrt() / 2.0);
    let edge_mean = 1.0 - simpson(|t| (1.0 - 2.0 * t + 2.0 * t * t).sqrt(), 0.0, 1.0, 2000);
    let max = 1.0 - d;
    // the fine side needs no 10 samples per triangle here; 5e4 per set is plenty
    let opts = HausdorffOptions { samples: Some(50_000), min_face_samples: 1, seed: 0 };
    let r = hausdorff(&octahedron(), &icosphere(5), &opts, None).unwrap();
    let diag = r.reference_bbox_diagonal;
    let c2f = r.mesh_to_reference;
    eprintln!(
        "octahedron: max {} / {max}, face mean {} / {face_mean}, all mean {} (edge mean {edge_mean}), back max {}",
        c2f.max * diag,
        c2f.mean_faces * diag,
        c2f.mean * diag,
        r.reference_to_mesh.max * diag
    );
    assert!(within(c2f.max * diag, max, 0.05), "{} vs {max}", c2f.max * diag);
    assert!(within(c2f.mean_faces * diag, face_mean, 0.05), "{} vs {face_mean}", c2f.mean_faces * diag);
    let n = r.samples_param as f64;
    let all_mean = (n * edge_mean + n * face_mean) / (6.0 + 2.0 * n);
    assert!(within(c2f.mean * diag, all_mean, 0.05), "{} vs {all_mean}", c2f.mean * diag);
    assert!(within(r.reference_to_mesh.max * diag, max, 0.05));
    assert!(within(r.max * diag, max, 0.05));
    // and the answers are tighter than the 5% asked
    assert!(within(c2f.mean_faces * diag, face_mean, 0.005));
}

/// A unit square grid against the 2 × 1 rectangle it covers half of.
#[test]
fn half_covering_mesh_is_one_directional() {
    let half = grid(10, 10, 0.1, 0.1);
    let full = grid(20, 10, 0.1, 0.1);
    let r = h(&half, &full);
    let diag = r.reference_bbox_diagonal;
    assert!(within(diag, 5f64.sqrt(), 1e-12));
    assert!(r.mesh_to_reference.max < 1e-12, "the half lies on the full rectangle");
    let back = r.reference_to_mesh;
    assert!(within(back.max * diag, 1.0, 1e-12), "the far edge x = 2 is 1 from the half");
    // the area mean of max(0, x - 1) over [0, 2] x [0, 1]
    assert!(within(back.mean_faces * diag, 0.25, 0.01), "{}", back.mean_faces * diag);
    assert!(within(r.max, back.max, 0.0));
    // swapping the roles swaps the directions (the normaliser changes to the half's diagonal)
    let s = h(&full, &half);
    assert!(within(s.mesh_to_reference.max * s.reference_bbox_diagonal, 1.0, 1e-12));
    assert!(s.reference_to_mesh.max < 1e-12);
}

/// Moving every vertex by at most δ moves every surface point by at most δ, so both
/// directed maxima are at most δ.
#[test]
fn perturbation_bounds_the_distance() {
    let base = triangulated(&torus(40, 16, 1.0, 0.35));
    let mut cases = 0;
    for (seed, delta) in [(1u64, 1e-3), (2, 1e-2), (3, 5e-2), (4, 1e-4)] {
        let mut s = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut moved = base.clone();
        for p in &mut moved.positions {
            let v = DVec3::new(next(), next(), next());
            *p += v.normalize_or_zero() * delta * next().abs();
        }
        let r = h(&moved, &base);
        let diag = r.reference_bbox_diagonal;
        assert!(r.mesh_to_reference.max * diag <= delta * (1.0 + 1e-9), "seed {seed}");
        assert!(r.reference_to_mesh.max * diag <= delta * (1.0 + 1e-9), "seed {seed}");
        assert!(r.max * diag > 0.2 * delta, "seed {seed}: the perturbation is seen");
        cases += 1;
    }
    assert_eq!(cases, 4);
}

#[test]
fn flipped_faces_are_named_in_face_order() {
    // 80 x 60 = 4,800 faces: more than one chunk of the parallel test (4,096)
    let m = uv_sphere(80, 60);
    let some = [4_700usize, 17, 4_100, 300];
    let faces: Vec<Vec<u32>> = m
        .faces()
        .enumerate()
        .map(|(i, f)| if some.contains(&i) { f.iter().rev().copied().collect() } else { f.to_vec() })
        .collect();
    let flipped = PolyMesh::from_faces(m.positions.clone(), &faces);
    let f = stats(&flipped, Some(&m), &StatsOptions::default(), None)
        .unwrap()
        .reference_comparison
        .unwrap()
        .flipped
        .unwrap();
    assert_eq!((f.faces_tested, f.flipped_faces), (4_800, 4));
    assert_eq!(f.examples, vec![17, 300, 4_100, 4_700]);
}

#[test]
fn flipped_faces_and_topology_match() {
    let m = uv_sphere(16, 9);
    let opts = StatsOptions::default();
    let same = stats(&m, Some(&m), &opts, None).unwrap().reference_comparison.unwrap();
    let f = same.flipped.unwrap();
    assert_eq!((f.faces_tested, f.flipped_faces, f.flipped_share), (144, 0, Some(0.0)));
    assert!(f.examples.is_empty());
    assert!((f.mean_normal_dot.unwrap() - 1.0).abs() < 1e-9);
    assert!(same.topology_matches_reference);
    assert!((same.area_ratio.unwrap() - 1.0).abs() < 1e-15);
    let inv = stats(&reversed(&m), Some(&m), &opts, None).unwrap().reference_comparison.unwrap();
    let f = inv.flipped.unwrap();
    assert_eq!((f.flipped_faces, f.flipped_share, f.flipped_area_share), (144, Some(1.0), Some(1.0)));
    assert_eq!(f.examples, (0..quadlod::metrics::FLIPPED_EXAMPLES).collect::<Vec<_>>(), "the first flipped faces");
    assert!(inv.hausdorff.max < 1e-12, "same surface, other orientation");
    let torus = stats(&torus(16, 8, 1.0, 0.3), Some(&m), &opts, None).unwrap().reference_comparison.unwrap();
    assert!(!torus.topology_matches_reference);
    assert_eq!(torus.reference.genus, Some(0.0));
    let no_flip = StatsOptions { flipped: false, ..StatsOptions::default() };
    assert_eq!(stats(&m, Some(&m), &no_flip, None).unwrap().reference_comparison.unwrap().flipped, None);
}

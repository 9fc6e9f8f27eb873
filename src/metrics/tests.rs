//! Edge cases of the metrics on tiny hand-made meshes (known shapes are in
//! `tests/metrics/`).

use super::*;
use glam::DVec3;

fn poly(p: &[[f64; 3]], faces: &[&[u32]]) -> PolyMesh {
    PolyMesh::from_faces(p.iter().map(|&q| DVec3::from_array(q)).collect(), faces)
}

const SQUARE: [[f64; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];

#[test]
fn empty_and_vertex_only_meshes() {
    let s = mesh_stats(&PolyMesh::new()).unwrap();
    assert_eq!((s.counts.faces, s.counts.vertices, s.counts.edges), (0, 0, 0));
    assert_eq!((s.valence.max, s.valence.regular_interior_pct), (None, None));
    assert_eq!((s.homeometry.mu, s.homeometry.all), (None, None));
    assert_eq!(s.topology.genus, Some(0.0));
    assert_eq!(s.topology.bbox_diagonal, None);
    let s = mesh_stats(&PolyMesh::default()).unwrap(); // `starts` empty
    assert_eq!(s.counts.faces, 0);
    let m = poly(&SQUARE, &[]);
    let s = mesh_stats(&m).unwrap();
    assert_eq!((s.counts.vertices, s.counts.isolated_vertices, s.topology.components), (4, 4, 0));
    let e = hausdorff(&m, &m, &HausdorffOptions::default(), None).unwrap_err();
    assert!(matches!(e, MetricsError::Surface { role: Role::Mesh, cause: SurfaceError::Empty }), "{e}");
}

#[test]
fn broken_structure_is_an_error() {
    let mut m = poly(&SQUARE, &[&[0, 1, 2, 3]]);
    m.corners[2] = 9;
    let e = mesh_stats(&m).unwrap_err();
    assert_eq!(e, MetricsError::IndexOutOfRange { role: Role::Mesh, face: 0, index: 9, vertex_count: 4 });
    assert!(e.to_string().contains("vertex 9"), "{e}");
    let mut m = poly(&SQUARE, &[&[0, 1, 2], &[0, 2, 3]]);
    m.starts[1] = 7;
    assert!(matches!(mesh_stats(&m), Err(MetricsError::BadFaceOffsets { .. })));
    m.starts = vec![0, 3];
    assert!(matches!(mesh_stats(&m), Err(MetricsError::BadFaceOffsets { face: 0, .. })));
    let good = poly(&SQUARE, &[&[0, 1, 2]]);
    assert!(matches!(
        hausdorff(&good, &m, &HausdorffOptions::default(), None),
        Err(MetricsError::BadFaceOffsets { role: Role::Reference, .. })
    ));
}

#[test]
fn nan_positions_are_measured_and_counted() {
    let mut p = SQUARE.to_vec();
    p.push([f64::NAN, 0.0, 0.0]);
    let m = poly(&p, &[&[0, 1, 2, 3], &[1, 4, 2]]);
    let s = mesh_stats(&m).unwrap();
    assert_eq!(s.degenerate.non_finite_vertices, 1);
    assert_eq!(s.topology.bbox_diagonal, Some(2f64.sqrt()));
    assert_eq!(s.homeometry.mu, None, "area is NaN");
    let e = hausdorff(&m, &m, &HausdorffOptions::default(), None).unwrap_err();
    assert!(matches!(e, MetricsError::Surface { cause: SurfaceError::NonFiniteCoordinate { vertex: 4, .. }, .. }));
    // a finite mesh with an unused NaN vertex is fine
    let m = poly(&p, &[&[0, 1, 2, 3]]);
    assert!(hausdorff(&m, &m, &HausdorffOptions::with_samples(1000), None).unwrap().max < 1e-12);
}

#[test]
fn degenerate_faces() {
    let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let m = poly(
        &p,
        &[
            &[0, 1, 3],    // fine
            &[3, 1, 0],    // duplicate (reversed)
            &[0, 1, 2],    // collinear: zero area
            &[0, 1, 1, 3], // repeated vertex, self-loop
            &[0, 1],       // two corners
            &[2],          // one corner, self-loop
            &[],           // no corners
        ],
    );
    let s = mesh_stats(&m).unwrap();
    let d = &s.degenerate;
    assert_eq!(d.faces_lt3_vertices, 3);
    assert_eq!(d.repeated_vertex_faces, 1);
    assert_eq!(d.duplicate_faces, 1);
    assert_eq!(d.zero_area_faces, 3 + 1, "collinear + the three small faces");
    assert_eq!(d.self_loop_halfedges, 2);
    assert_eq!(d.edges_used_twice_by_one_face, 1, "face [0, 1] uses 0-1 twice");
    assert_eq!(d.zero_length_edges, 0);
    assert_eq!(s.counts.arity_histogram, BTreeMap::from([(0, 1), (1, 1), (2, 1), (3, 3), (4, 1)]));
    assert!(s.topology.nonmanifold_edges >= 1, "edge 0-1 has 6 half-edges");
    assert_eq!(s.topology.genus, None);
}

#[test]
fn doublet_singlet_and_orientation() {
    // a doublet: v = 4 has the two edges 4-1 and 4-3, both shared by the two faces
    let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.6, 0.6, 0.0]];
    let m = poly(&p, &[&[0, 1, 4, 3], &[4, 1, 2, 3]]);
    let s = mesh_stats(&m).unwrap();
    assert_eq!((s.valence.doublets, s.valence.singlets, s.valence.interior_vertices), (1, 0, 1));
    assert_eq!((s.topology.boundary_loops, s.topology.inconsistently_oriented_edges), (1, 0));
    assert_eq!(s.topology.genus, Some(0.0));
    // a singlet: the quad folds back over edge 1-2
    let m = poly(&SQUARE, &[&[0, 1, 2, 1], &[0, 1, 3]]);
    let s = mesh_stats(&m).unwrap();
    assert_eq!(s.valence.singlets, 1, "vertex 2 has the single edge 1-2");
    assert_eq!(s.degenerate.edges_used_twice_by_one_face, 2, "the fold uses 0-1 and 1-2 twice");
    // two triangles traversing their shared edge 0-2 in opposite / the same direction
    let s = mesh_stats(&poly(&SQUARE, &[&[0, 1, 2], &[0, 2, 3]])).unwrap();
    assert_eq!(s.topology.inconsistently_oriented_edges, 0);
    let s = mesh_stats(&poly(&SQUARE, &[&[0, 1, 2], &[0, 3, 2]])).unwrap();
    assert_eq!(s.topology.inconsistently_oriented_edges, 1);
    assert!(s.topology.manifold, "misorientation is not non-manifoldness");
}

#[test]
fn bowtie_and_fin() {
    let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]];
    let s = mesh_stats(&poly(&p, &[&[0, 1, 2], &[0, 3, 4]])).unwrap();
    assert_eq!((s.topology.nonmanifold_vertices, s.topology.nonmanifold_edges), (1, 0));
    assert_eq!((s.topology.boundary_loops, s.topology.boundary_pinch_vertices, s.topology.components), (1, 1, 1));
    assert_eq!(s.topology.genus, None);
    let s = mesh_stats(&poly(&p, &[&[0, 1, 2], &[1, 0, 4], &[0, 1, 5]])).unwrap();
    assert_eq!((s.topology.nonmanifold_edges, s.topology.nonmanifold_vertices), (1, 0));
    assert!(!s.topology.manifold);
}

#[test]
fn quad_angles_of_a_rhombus() {
    let h = 3f64.sqrt() / 2.0;
    let m = poly(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.5, h, 0.0], [0.5, h, 0.0]], &[&[0, 1, 2, 3]]);
    let a = mesh_stats(&m).unwrap().quad_angles.unwrap();
    assert_eq!(a.corners, 4);
    assert!((a.mean_abs_dev_deg - 30.0).abs() < 1e-9 && (a.max_abs_dev_deg - 30.0).abs() < 1e-9);
    assert!((a.rms_dev_deg - 30.0).abs() < 1e-9);
    assert_eq!(mesh_stats(&poly(&SQUARE, &[&[0, 1, 2]])).unwrap().quad_angles, None);
}

#[test]
fn polygon_area_and_quad_area_average() {
    // a non-planar quad: the two splits differ, the area is their average
    let m = poly(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.0, 1.0, 0.0]], &[&[0, 1, 2, 3]]);
    let p = &m.positions;
    let s02 = geometry::tri_area(p[0], p[1], p[2]) + geometry::tri_area(p[0], p[2], p[3]);
    let s13 = geometry::tri_area(p[0], p[1], p[3]) + geometry::tri_area(p[1], p[2], p[3]);
    assert!(s02 != s13);
    assert!((mesh_stats(&m).unwrap().homeometry.area - 0.5 * (s02 + s13)).abs() < 1e-15);
    // a regular hexagon of side 1
    let hex: Vec<[f64; 3]> =
        (0..6).map(|i| (i as f64 * std::f64::consts::FRAC_PI_3).sin_cos()).map(|(s, c)| [c, s, 0.0]).collect();
    let s = mesh_stats(&poly(&hex, &[&[0, 1, 2, 3, 4, 5]])).unwrap();
    assert!((s.homeometry.area - 1.5 * 3f64.sqrt()).abs() < 1e-12);
    assert_eq!(s.counts.polygons_gt4, 1);
}

#[test]
fn results_do_not_depend_on_thread_count() {
    // a wavy 30 x 20 quad grid against a triangulated, shifted copy
    let (nx, ny) = (30u32, 20u32);
    let mut p = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let (x, y) = (i as f64 / 10.0, j as f64 / 10.0);
            p.push(DVec3::new(x, y, 0.1 * (3.0 * x).sin() * (2.0 * y).cos()));
        }
    }
    let mut quads = Vec::new();
    let mut tris = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let a = j * (nx + 1) + i;
            quads.push(vec![a, a + 1, a + nx + 2, a + nx + 1]);
            tris.push(vec![a, a + 1, a + nx + 2]);
            tris.push(vec![a, a + nx + 2, a + nx + 1]);
        }
    }
    let m = PolyMesh::from_faces(p.clone(), &quads);
    let r = PolyMesh::from_faces(p.iter().map(|q| *q + DVec3::new(0.013, 0.0, 0.02)).collect(), &tris);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| stats(&m, Some(&r), &StatsOptions::default(), None).unwrap())
    };
    let one = run(1);
    let h = &one.reference_comparison.as_ref().unwrap().hausdorff;
    assert!(h.max > 0.0 && h.mesh_to_reference.samples > 100_000);
    for threads in [2, 3, 5] {
        assert_eq!(run(threads), one, "{threads} threads");
    }
}

#[test]
fn progress_reaches_the_total() {
    let m = poly(&SQUARE, &[&[0, 1, 2, 3]]);
    let last = std::sync::Mutex::new((0u64, 0u64));
    let cb = |done: u64, total: u64| {
        let mut l = last.lock().unwrap();
        *l = (l.0.max(done), total);
    };
    let h = hausdorff(&m, &m, &HausdorffOptions::with_samples(5000), Some(&cb)).unwrap();
    let (done, total) = *last.lock().unwrap();
    assert_eq!(done, total);
    assert_eq!(total, h.mesh_to_reference.samples + h.reference_to_mesh.samples);
}

#[test]
fn table1_columns_come_from_the_stats() {
    let m = poly(&[[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 1.0, 0.0], [0.0, 1.0, 0.0]], &[&[0, 1, 2, 3]]);
    let s = stats(&m, Some(&m), &StatsOptions::default(), None).unwrap();
    let t = s.table1();
    assert_eq!((t.quads, t.max_valence, t.regular_pct), (1, Some(2), None));
    let h = s.homeometry.all.unwrap();
    assert_eq!(
        (t.homeometry_min, t.homeometry_max, t.homeometry_std, t.homeometry_var),
        (Some(h.min), Some(h.max), Some(h.std), Some(h.var))
    );
    let d = s.reference_comparison.as_ref().unwrap().hausdorff;
    assert_eq!((t.dist_mean_permille, t.dist_max_permille), (Some(1e3 * d.mean), Some(1e3 * d.max)));
    assert_eq!(mesh_stats(&m).unwrap().table1().dist_mean_permille, None);
}

use super::*;

fn p(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// An n x n grid of quads in the plane z = 0.
fn grid(n: u32) -> PolyMesh {
    let mut pos = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            pos.push(p(f64::from(i), f64::from(j), 0.0));
        }
    }
    let mut faces = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            faces.push(vec![a, a + 1, a + n + 2, a + n + 1]);
        }
    }
    PolyMesh::from_faces(pos, &faces)
}

/// The grid triangulated (two triangles per cell).
fn tri_grid(n: u32) -> PolyMesh {
    let q = grid(n);
    let mut faces = Vec::new();
    for f in q.faces() {
        faces.push(vec![f[0], f[1], f[2]]);
        faces.push(vec![f[0], f[2], f[3]]);
    }
    PolyMesh::from_faces(q.positions.clone(), &faces)
}

fn ok(m: &PolyMesh) -> Validated {
    let v = validate(m, &RepairOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    match &v.mesh {
        ValidMesh::Tri(t) => t.assert_invariants(),
        ValidMesh::Quad(q) => q.assert_invariants(),
    }
    v
}

fn strict(m: &PolyMesh) -> Result<Validated, MeshError> {
    validate(m, &RepairOptions::none())
}

#[test]
fn a_clean_quad_grid_passes_unchanged() {
    let m = grid(3);
    let v = ok(&m);
    assert!(v.report.is_empty(), "{}", v.report);
    let q = v.mesh.as_quad().unwrap();
    assert_eq!(q.quad_count(), 9);
    assert_eq!(v.vertex_map, (0..16).collect::<Vec<u32>>());
    assert_eq!(v.vertex_origin, (0..16).collect::<Vec<u32>>());
    assert_eq!(v.face_origin, (0..9).collect::<Vec<u32>>());
    assert_eq!(v.mesh.to_poly().corners, m.corners);
    assert!(strict(&m).is_ok());
}

#[test]
fn always_errors_no_repair_fixes() {
    assert!(matches!(validate(&PolyMesh::new(), &RepairOptions::default()), Err(MeshError::Empty { .. })));
    let mut m = grid(1);
    m.positions[2].y = f64::NAN;
    assert!(matches!(ok_err(&m), MeshError::NonFiniteCoordinate { vertex: 2, .. }));
    let mut m = grid(1);
    m.corners[3] = 4;
    assert!(matches!(ok_err(&m), MeshError::IndexOutOfRange { face: 0, index: 4, vertex_count: 4 }));
    let mut m = grid(1);
    m.starts = vec![0, 5];
    assert!(matches!(ok_err(&m), MeshError::BadFaceOffsets { .. }));
    let mut m = grid(1);
    m.edges.push([0, 9]);
    assert!(matches!(ok_err(&m), MeshError::EdgeIndexOutOfRange { edge: 0, index: 9, .. }));
    let mut m = grid(1);
    m.vertex_scalars.insert("q".into(), vec![1.0]);
    assert!(matches!(ok_err(&m), MeshError::ScalarLengthMismatch { .. }));
    // every face degenerate: nothing left
    let m = PolyMesh::from_faces(vec![DVec3::ZERO, DVec3::X], &[[0, 1]]);
    assert!(matches!(ok_err(&m), MeshError::Empty { faces: 0, .. }));
}

fn ok_err(m: &PolyMesh) -> MeshError {
    validate(m, &RepairOptions::default()).unwrap_err()
}

#[test]
fn duplicate_vertices_are_merged_and_reconnect_the_mesh() {
    // two quads, each with its own copy of the shared edge's vertices
    let pos = vec![
        p(0., 0., 0.),
        p(1., 0., 0.),
        p(1., 1., 0.),
        p(0., 1., 0.),
        p(1., 0., 0.),
        p(2., 0., 0.),
        p(2., 1., 0.),
        p(1., 1., 0.),
    ];
    let m = PolyMesh::from_faces(pos, &[[0, 1, 2, 3], [4, 5, 6, 7]]);
    let v = ok(&m);
    let q = v.mesh.as_quad().unwrap();
    assert_eq!(q.vertex_count(), 6);
    assert_eq!(q.edge_count(), 7);
    assert_eq!(v.report.merged_vertices.count, 2);
    assert_eq!(v.report.merged_vertices.examples, vec![4, 7]);
    assert_eq!(v.vertex_map[4], v.vertex_map[1]);
    assert_eq!(v.vertex_map[7], v.vertex_map[2]);
    // without merging it is still a valid mesh, just with a seam
    let s = strict(&m).unwrap();
    assert_eq!(s.mesh.vertex_count(), 8);
}

#[test]
fn degenerate_faces_are_dropped_or_named() {
    let mut m = grid(2);
    let n = m.face_count() as u32;
    m.push_face(&[0, 1]); // too few corners
    m.push_face(&[0, 1, 0]); // repeated vertex
    m.positions.push(p(0.5, 0.0, 0.0));
    m.push_face(&[0, 9, 1]); // zero area (collinear)
    let v = ok(&m);
    assert_eq!(v.report.degenerate_faces.examples, vec![n, n + 1, n + 2]);
    assert_eq!(v.mesh.face_count(), 4);
    assert_eq!(v.report.unreferenced_vertices.examples, vec![9]);
    assert!(matches!(strict(&m), Err(MeshError::TooFewCorners { face, arity: 2 }) if face == n));
    let mut m2 = grid(2);
    m2.push_face(&[0, 1, 0]);
    assert!(matches!(strict(&m2), Err(MeshError::RepeatedVertex { vertex: 0, .. })));
    let mut m3 = grid(2);
    m3.positions.push(p(0.5, 0.0, 0.0));
    m3.push_face(&[0, 9, 1]);
    assert!(matches!(strict(&m3), Err(MeshError::ZeroAreaFace { face }) if face == n));
}

#[test]
fn consecutive_repeats_are_removed_and_the_mesh_triangulated() {
    // a quad a b b c is the triangle a b c; with a real quad next to it the arity is mixed
    let pos = vec![p(0., 0., 0.), p(1., 0., 0.), p(1., 1., 0.), p(2., 0., 0.), p(2., 1., 0.)];
    let m = PolyMesh::from_faces(pos, &[vec![0, 1, 1, 2], vec![1, 3, 4, 2]]);
    let v = ok(&m);
    assert_eq!(v.report.shortened_faces.examples, vec![0]);
    assert_eq!(v.report.triangulated_faces.examples, vec![1]);
    assert_eq!(v.report.triangles_from_polygons, 2);
    let t = v.mesh.as_tri().unwrap();
    assert_eq!(t.triangle_count(), 3);
    assert_eq!(v.face_origin, vec![0, 1, 1]);
}

#[test]
fn duplicate_faces_are_dropped_whatever_their_order() {
    let mut m = grid(2);
    m.push_face(&[4, 3, 0, 1]); // face 0 reversed
    m.push_face(&[1, 2, 5, 4]); // face 1 again
    let v = ok(&m);
    assert_eq!(v.report.duplicate_faces.examples, vec![4, 5]);
    assert_eq!(v.mesh.face_count(), 4);
    assert!(matches!(strict(&m), Err(MeshError::DuplicateFace { face: 4, first: 0 })));
}

#[test]
fn a_closed_two_face_pillow_is_no_duplicate() {
    // the coarsest level of a simplified closed mesh: two quads on the same four vertices
    let pos = vec![p(0., 0., 0.), p(1., 0., 0.), p(1., 1., 0.2), p(0., 1., 0.)];
    let m = PolyMesh::from_faces(pos.clone(), &[vec![0, 1, 2, 3], vec![3, 2, 1, 0]]);
    for v in [ok(&m), strict(&m).unwrap()] {
        assert!(v.report.is_empty(), "{}", v.report);
        assert_eq!(v.mesh.face_count(), 2);
    }
    // and the triangle pillow
    let t = PolyMesh::from_faces(pos[..3].to_vec(), &[vec![0, 1, 2], vec![2, 1, 0]]);
    assert_eq!(strict(&t).unwrap().mesh.face_count(), 2);
    // triangulated (mixed arity, or on request), the pillow becomes a closed tetrahedron
    // whichever diagonal is shorter: the second quad is split on the other one
    let mut mixed = m.clone();
    mixed.positions.extend([p(5., 0., 0.), p(6., 0., 0.), p(5., 1., 0.)]);
    mixed.push_face(&[4, 5, 6]);
    let opts = RepairOptions { triangulate_quads: true, ..RepairOptions::default() };
    for (mesh, o) in [(&mixed, RepairOptions::default()), (&m, opts)] {
        let v = validate(mesh, &o).unwrap();
        assert!(v.report.duplicate_faces.count == 0, "{}", v.report);
        let ValidMesh::Tri(t) = &v.mesh else { panic!("not triangles") };
        t.assert_invariants();
        assert_eq!(t.triangle_count(), 4 + mesh.face_count() - 2);
        assert_eq!(t.border_loops().len(), mesh.face_count() - 2);
    }
    // a third copy, or the same order, is a duplicate
    let three = PolyMesh::from_faces(pos.clone(), &[vec![0, 1, 2, 3], vec![3, 2, 1, 0], vec![1, 0, 3, 2]]);
    assert!(matches!(strict(&three), Err(MeshError::DuplicateFace { .. })));
    let same = PolyMesh::from_faces(pos, &[vec![0, 1, 2, 3], vec![2, 3, 0, 1]]);
    assert!(matches!(strict(&same), Err(MeshError::DuplicateFace { face: 1, first: 0 })));
}

#[test]
fn unreferenced_vertices_are_dropped_and_maps_say_so() {
    let mut m = grid(1);
    m.positions.insert(0, p(9., 9., 9.));
    for c in &mut m.corners {
        *c += 1;
    }
    let v = ok(&m);
    assert_eq!(v.report.unreferenced_vertices.examples, vec![0]);
    assert_eq!(v.vertex_map, vec![INVALID, 0, 1, 2, 3]);
    assert_eq!(v.vertex_origin, vec![1, 2, 3, 4]);
    assert!(matches!(strict(&m), Err(MeshError::IsolatedVertex { vertex: 0 })));
}

#[test]
fn orientation_flips_the_minority_per_component() {
    for odd in [0usize, 3, 17] {
        let mut m = tri_grid(3);
        let s = m.starts[odd] as usize;
        m.corners[s..s + 3].reverse();
        let v = ok(&m);
        assert_eq!(v.report.flipped_faces.examples, vec![odd as u32], "odd face {odd}");
        let e = strict(&m).unwrap_err();
        assert!(
            matches!(e, MeshError::InconsistentOrientation { face_a, face_b, .. } if face_a == odd as u32 || face_b == odd as u32),
            "{e}"
        );
    }
}

#[test]
fn a_moebius_strip_is_not_orientable() {
    let n = 8;
    let mut pos = Vec::new();
    for i in 0..n {
        let u = std::f64::consts::TAU * f64::from(i) / f64::from(n);
        for w in [1.0, -1.0] {
            let r = 1.0 + 0.5 * w * (u / 2.0).cos();
            pos.push(p(r * u.cos(), r * u.sin(), 0.5 * w * (u / 2.0).sin()));
        }
    }
    let (top, bot) = (|i: u32| 2 * i, |i: u32| 2 * i + 1);
    let mut faces: Vec<[u32; 4]> = (0..n - 1).map(|i| [top(i), bot(i), bot(i + 1), top(i + 1)]).collect();
    faces.push([top(n - 1), bot(n - 1), top(0), bot(0)]);
    let m = PolyMesh::from_faces(pos, &faces);
    assert!(matches!(ok_err(&m), MeshError::NonOrientable { .. }));
}

#[test]
fn a_fin_on_an_edge_is_cut_off_without_losing_faces() {
    // three triangles on the edge 0-1
    let pos = vec![p(0., 0., 0.), p(1., 0., 0.), p(0.5, 1., 0.), p(0.5, -1., 0.), p(0.5, 0., 1.)];
    let m = PolyMesh::from_faces(pos, &[[0, 1, 2], [1, 0, 3], [0, 1, 4]]);
    let v = ok(&m);
    assert_eq!(v.report.non_manifold_edges.examples, vec![[0, 1]]);
    assert_eq!(v.mesh.face_count(), 3);
    // each face now has its own copy of the edge
    assert_eq!(v.mesh.vertex_count(), 9);
    assert_eq!(v.report.split_vertices.count, 4);
    assert_eq!(v.vertex_origin.iter().filter(|&&o| o == 0).count(), 3);
    assert!(matches!(strict(&m), Err(MeshError::NonManifoldEdge { a: 0, b: 1, count: 3, first_face: 0 })));
}

#[test]
fn two_sheets_crossing_on_an_edge_come_apart_as_two_manifold_sheets() {
    // Sheet A (plane z = 0) and sheet B (around the x axis, tilted) both contain the edge
    // 0-1 in their interior, so four faces meet there. Cutting the edge and splitting the
    // vertex fans must give two disks, each whole again across its copy of the edge.
    let pos = vec![
        p(0., 0., 0.),
        p(1., 0., 0.),
        p(0.5, 1., 0.),
        p(0.5, -1., 0.),
        p(0.5, 0., 1.),
        p(0.5, 0., -1.),
        p(-1., 0., 0.),
        p(2., 0., 0.),
        p(-1., 0., 0.5),
        p(2., 0., -0.5),
    ];
    let sheet = |a: u32, b: u32, c: u32, d: u32| [[0, 1, a], [1, 0, b], [0, a, c], [0, c, b], [1, d, a], [1, b, d]];
    let mut faces = sheet(2, 3, 6, 7).to_vec();
    faces.extend(sheet(4, 5, 8, 9));
    let m = PolyMesh::from_faces(pos, &faces);
    let v = ok(&m);
    let t = v.mesh.as_tri().unwrap();
    assert_eq!(t.face_count(), 12);
    assert_eq!(v.report.non_manifold_edges.examples, vec![[0, 1]]);
    assert_eq!(v.report.split_vertices.examples, vec![0, 1]);
    assert_eq!(t.vertex_count(), 12);
    assert_eq!(t.face_components().1, 2);
    assert_eq!(t.border_loops().len(), 2, "each sheet is a disk with one border");
    assert!(v.report.flipped_faces.is_empty());
}

#[test]
fn a_bowtie_vertex_is_split() {
    let pos = vec![p(0., 0., 0.), p(1., 0., 0.), p(1., 1., 0.), p(-1., 0., 0.), p(-1., -1., 0.)];
    let m = PolyMesh::from_faces(pos, &[[0, 1, 2], [0, 3, 4]]);
    let v = ok(&m);
    assert_eq!(v.report.split_vertices.examples, vec![0]);
    assert_eq!(v.mesh.vertex_count(), 6);
    assert_eq!(v.vertex_origin, vec![0, 1, 2, 3, 4, 0]);
    assert_eq!(v.vertex_map[0], 0);
    assert!(matches!(strict(&m), Err(MeshError::NonManifoldVertex { vertex: 0, corners: 2 })));
}

#[test]
fn mixed_arity_is_triangulated_and_quads_can_be_forced_to_triangles() {
    // a pentagon, a quad and a triangle sharing edges
    let pos = vec![
        p(0., 0., 0.),
        p(2., 0., 0.),
        p(2., 1., 0.),
        p(1., 1.5, 0.),
        p(0., 1., 0.),
        p(3., 0., 0.),
        p(3., 1., 0.),
        p(2.5, 2., 0.),
    ];
    let m = PolyMesh::from_faces(pos, &[vec![0, 1, 2, 3, 4], vec![1, 5, 6, 2], vec![2, 6, 7]]);
    let v = ok(&m);
    let t = v.mesh.as_tri().unwrap();
    assert_eq!(t.triangle_count(), 3 + 2 + 1);
    assert_eq!(v.report.triangulated_faces.examples, vec![0, 1]);
    assert_eq!(v.face_origin, vec![0, 0, 0, 1, 1, 2]);
    let opts = RepairOptions { triangulate_quads: true, ..RepairOptions::default() };
    let g = validate(&grid(2), &opts).unwrap();
    assert_eq!(g.mesh.as_tri().unwrap().triangle_count(), 8);
    assert_eq!(g.report.triangulated_faces.count, 4);
}

#[test]
fn explicit_edges_and_scalars_follow_the_vertices() {
    let mut m = grid(1);
    m.positions.push(m.positions[0]); // vertex 4 duplicates vertex 0
    m.edges = vec![[4, 2], [0, 4], [1, 3]];
    m.vertex_scalars.insert("q".into(), vec![0.0, 1.0, 2.0, 3.0, 4.0]);
    let v = ok(&m);
    assert_eq!(v.edges, vec![[0, 2], [1, 3]]);
    assert_eq!(v.report.dropped_edges.examples, vec![1]);
    assert_eq!(v.vertex_scalars["q"], vec![0.0, 1.0, 2.0, 3.0]);
}

#[test]
fn results_are_deterministic() {
    let mut m = tri_grid(4);
    m.corners[0..3].reverse();
    m.positions.push(m.positions[3]);
    m.push_face(&[25, 0, 6]);
    let a = validate(&m, &RepairOptions::default());
    let b = validate(&m, &RepairOptions::default());
    assert_eq!(a, b);
}

//! `validate` on fixtures, real meshes and randomly damaged grids.

use crate::common::shared_meshes;
use crate::io::data;
use proptest::prelude::*;
use quadlod::mesh::INVALID;
use quadlod::{io as qio, validate, PolyMesh, RepairOptions, ValidMesh, Validated};

fn checked(v: &Validated) {
    match &v.mesh {
        ValidMesh::Tri(t) => t.assert_invariants(),
        ValidMesh::Quad(q) => q.assert_invariants(),
    }
}

/// Output vertices sit where their input vertices were, and the maps agree.
fn maps_are_consistent(input: &PolyMesh, v: &Validated) {
    let out = v.mesh.positions();
    assert_eq!(v.vertex_origin.len(), out.len());
    for (o, &i) in v.vertex_origin.iter().enumerate() {
        assert_eq!(out[o], input.positions[i as usize], "output vertex {o}");
    }
    assert_eq!(v.vertex_map.len(), input.vertex_count());
    for (i, &o) in v.vertex_map.iter().enumerate() {
        if o != INVALID {
            assert_eq!(out[o as usize], input.positions[i], "input vertex {i}");
        }
    }
    assert_eq!(v.face_origin.len(), v.mesh.face_count());
}

/// Validating the output again changes nothing.
fn idempotent(v: &Validated) {
    let again = validate(&v.mesh.to_poly(), &RepairOptions::none()).unwrap_or_else(|e| panic!("second pass: {e}"));
    assert!(again.report.is_empty(), "{}", again.report);
    assert_eq!(again.mesh, v.mesh);
}

#[test]
fn fixtures_validate_to_the_expected_meshes() {
    let cases: &[(&str, usize, usize, usize, i64)] = &[
        // (file, arity, vertices, faces, genus)
        ("cube.obj", 4, 8, 6, 0),
        ("cube_le.ply", 4, 8, 6, 0),
        ("torus.obj", 4, 48, 48, 1),
        ("mixed.obj", 3, 8, 6, 0),
        ("scene.gltf", 3, 18, 8, 0),
        ("fin.obj", 3, 9, 3, 0),
        ("bowtie.off", 3, 6, 2, 0),
    ];
    for &(name, arity, nv, nf, genus) in cases {
        let m = qio::read_mesh(data(name)).unwrap();
        let v = validate(&m, &RepairOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        checked(&v);
        maps_are_consistent(&m, &v);
        idempotent(&v);
        assert_eq!((v.mesh.arity(), v.mesh.vertex_count(), v.mesh.face_count()), (arity, nv, nf), "{name}");
        let g = match &v.mesh {
            ValidMesh::Tri(t) => t.genus(),
            ValidMesh::Quad(q) => q.genus(),
        };
        assert_eq!(g, genus, "{name}");
    }
    let cube = validate(&qio::read_mesh(data("cube_ascii.ply")).unwrap(), &RepairOptions::none()).unwrap();
    assert_eq!(cube.edges, vec![[0, 1], [1, 2], [2, 6]]);
    assert_eq!(cube.vertex_scalars.len(), 4);
}

#[test]
fn shared_meshes_validate_consistently_and_idempotently() {
    let Some(dir) = shared_meshes() else {
        println!("skipped: ../shared/data/meshes not found");
        return;
    };
    let mut n = 0;
    for name in ["beetle.obj", "spot_control.obj", "knight.off", "fandisk_quad.off", "woody.obj"] {
        let m = qio::read_mesh(dir.join(name)).unwrap();
        let v = validate(&m, &RepairOptions::default()).unwrap();
        checked(&v);
        maps_are_consistent(&m, &v);
        idempotent(&v);
        n += 1;
    }
    assert_eq!(n, 5);
    let beetle = qio::read_mesh(dir.join("beetle.obj")).unwrap();
    let e = validate(&beetle, &RepairOptions::none()).unwrap_err();
    assert!(matches!(e, quadlod::MeshError::NonManifoldEdge { count, .. } if count > 2), "{e}");
    println!("beetle.obj: {}", validate(&beetle, &RepairOptions::default()).unwrap().report);
}

/// An n x m triangulated grid.
fn tri_grid(n: u32, m: u32) -> PolyMesh {
    let mut pos = Vec::new();
    for j in 0..=m {
        for i in 0..=n {
            pos.push(glam::DVec3::new(f64::from(i), f64::from(j), f64::from((i * 7 + j * 3) % 5) * 0.1));
        }
    }
    let mut faces = Vec::new();
    for j in 0..m {
        for i in 0..n {
            let a = j * (n + 1) + i;
            faces.push(vec![a, a + 1, a + n + 2]);
            faces.push(vec![a, a + n + 2, a + n + 1]);
        }
    }
    PolyMesh::from_faces(pos, &faces)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// Damage a grid in every way the repairs know; the repairs restore exactly the grid's
    /// faces and report exactly the damage.
    #[test]
    fn repairs_undo_random_damage_and_report_it(
        n in 2u32..7,
        m in 2u32..7,
        flips in prop::collection::vec(any::<prop::sample::Index>(), 0..6),
        splits in prop::collection::vec(any::<prop::sample::Index>(), 0..6),
        dups in prop::collection::vec((any::<prop::sample::Index>(), any::<bool>()), 0..4),
        degenerate in 0usize..3,
        unused in 0usize..3,
    ) {
        let mut g = tri_grid(n, m);
        let nf = g.face_count();
        let clean = validate(&g, &RepairOptions::none()).unwrap();
        // flip distinct faces
        let mut flipped: Vec<usize> = flips.iter().map(|i| i.index(nf)).collect();
        flipped.sort_unstable();
        flipped.dedup();
        for &f in &flipped {
            let s = g.starts[f] as usize;
            g.corners[s..s + 3].reverse();
        }
        // split corners off to fresh copies of their vertex (welded back by merging)
        let mut copies = 0;
        for i in &splits {
            let c = i.index(g.corners.len());
            let v = g.corners[c] as usize;
            g.positions.push(g.positions[v]);
            g.corners[c] = (g.positions.len() - 1) as u32;
            copies += 1;
        }
        // duplicate faces, possibly reversed
        let mut dup_faces = std::collections::BTreeSet::new();
        for (i, rev) in &dups {
            let f = i.index(nf);
            let mut c = g.face(f).to_vec();
            if *rev { c.reverse(); }
            if dup_faces.insert(f) { g.push_face(&c); }
        }
        for _ in 0..degenerate { g.push_face(&[0, 1, 0]); }
        for _ in 0..unused { g.positions.push(glam::DVec3::splat(-9.0 - g.positions.len() as f64)); }

        let v = validate(&g, &RepairOptions::default()).unwrap();
        checked(&v);
        maps_are_consistent(&g, &v);
        let r = &v.report;
        prop_assert_eq!(v.mesh.face_count(), nf);
        prop_assert_eq!(v.mesh.vertex_count(), clean.mesh.vertex_count());
        prop_assert_eq!(r.merged_vertices.count, copies);
        prop_assert_eq!(r.duplicate_faces.count, dup_faces.len());
        prop_assert_eq!(r.degenerate_faces.count, degenerate);
        prop_assert_eq!(r.unreferenced_vertices.count, unused);
        prop_assert_eq!(r.flipped_faces.count, flipped.len().min(nf - flipped.len()));
        prop_assert!(r.non_manifold_edges.is_empty() && r.split_vertices.is_empty());
        let t = v.mesh.as_tri().unwrap();
        prop_assert_eq!(t.border_loops().len(), 1);
        prop_assert_eq!(t.genus(), 0);
        // with repairs off, damage is an error, never a panic
        let strict = validate(&g, &RepairOptions::none());
        let damaged = !flipped.is_empty() || !dup_faces.is_empty() || degenerate > 0 || unused > 0;
        prop_assert!(strict.is_err() || !damaged);
    }
}

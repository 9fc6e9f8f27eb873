//! Combinatorial and homeometry metrics of generated shapes, against closed forms.

use super::shapes::*;
use quadlod::metrics::{mesh_stats, Stats};
use quadlod::PolyMesh;
use std::collections::BTreeMap;

fn stats(m: &PolyMesh) -> Stats {
    mesh_stats(m).unwrap()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn flat_regular_grid() {
    let mut cases = 0;
    for (nx, ny) in [(1, 1), (2, 2), (3, 5), (10, 10), (17, 4)] {
        let s = stats(&grid(nx, ny, 1.0, 1.0));
        let (nx, ny) = (nx as usize, ny as usize);
        let v = (nx + 1) * (ny + 1);
        assert_eq!(s.counts.faces, nx * ny);
        assert!(s.counts.pure_quad);
        assert_eq!(s.counts.edges, nx * (ny + 1) + ny * (nx + 1));
        assert_eq!(s.counts.vertices_referenced, v);
        let interior = (nx - 1) * (ny - 1);
        assert_eq!(s.valence.interior_vertices, interior);
        assert_eq!(s.valence.regular_interior_pct, (interior > 0).then_some(100.0));
        assert_eq!(s.valence.irregular_interior, 0);
        assert_eq!(s.valence.regular_all_pct, Some(100.0), "corners (valence 2) count as regular");
        let strict = 100.0 * (interior + 2 * (nx - 1) + 2 * (ny - 1)) as f64 / v as f64;
        assert!(close(s.valence.regular_all_strict_pct.unwrap(), strict, 1e-12));
        assert_eq!(s.valence.boundary_corners_valence2, 4);
        assert_eq!((s.topology.boundary_loops, s.topology.components, s.topology.euler_characteristic), (1, 1, 1));
        assert_eq!(s.topology.genus, Some(0.0));
        assert_eq!(s.topology.boundary_edges, 2 * (nx + ny));
        let h = s.homeometry.all.unwrap();
        assert_eq!((h.min, h.max), (1.0, 1.0));
        assert!(h.var < 1e-24 && h.std < 1e-12);
        assert_eq!(h.n, s.counts.edges + 2 * s.counts.faces);
        assert_eq!(s.homeometry.mu, Some(1.0));
        let a = s.quad_angles.unwrap();
        assert!(a.max_abs_dev_deg < 1e-9);
        cases += 1;
    }
    assert_eq!(cases, 5);
}

#[test]
fn two_by_one_rectangles_closed_form() {
    let mut cases = 0;
    for (nx, ny) in [(1u32, 1u32), (4, 3), (7, 9)] {
        let s = stats(&grid(nx, ny, 2.0, 1.0));
        let (nx, ny) = (nx as f64, ny as f64);
        // mu = sqrt(2); horizontal edges 2/mu = sqrt2, vertical 1/mu, diagonals sqrt5/(sqrt2 mu)
        let (h, v, d) = (2f64.sqrt(), 1.0 / 2f64.sqrt(), 5f64.sqrt() / 2.0);
        let (nh, nv, nd) = (nx * (ny + 1.0), ny * (nx + 1.0), 2.0 * nx * ny);
        let n = nh + nv + nd;
        let mean = (nh * h + nv * v + nd * d) / n;
        let var = (nh * h * h + nv * v * v + nd * d * d) / n - mean * mean;
        let hm = s.homeometry.all.unwrap();
        assert!(close(s.homeometry.mu.unwrap(), 2f64.sqrt(), 1e-15));
        assert_eq!(hm.n as f64, n);
        assert!(close(hm.min, v, 1e-15) && close(hm.max, h, 1e-15), "{hm:?}");
        assert!(close(hm.mean, mean, 1e-12) && close(hm.var, var, 1e-12) && close(hm.std, var.sqrt(), 1e-12));
        let e = s.homeometry.edges.unwrap();
        assert!(close(e.min, v, 1e-15) && close(e.max, h, 1e-15));
        let dg = s.homeometry.diagonals.unwrap();
        assert!(close(dg.min, d, 1e-15) && close(dg.max, d, 1e-15) && dg.var < 1e-24);
        cases += 1;
    }
    assert_eq!(cases, 3);
}

#[test]
fn subdivided_cube() {
    let mut cases = 0;
    for n in 1..=7u32 {
        let s = stats(&cube(n));
        let n = n as usize;
        assert_eq!(s.counts.quads, 6 * n * n);
        assert_eq!(s.counts.vertices, 6 * n * n + 2);
        assert_eq!(s.counts.edges, 12 * n * n);
        assert_eq!(s.valence.histogram.get(&3), Some(&8), "exactly the 8 corners have valence 3");
        assert_eq!(s.valence.histogram.values().sum::<usize>(), 6 * n * n + 2);
        assert_eq!(s.valence.max, Some(if n == 1 { 3 } else { 4 }));
        assert!(close(
            s.valence.regular_interior_pct.unwrap(),
            100.0 * (6 * n * n - 6) as f64 / (6 * n * n + 2) as f64,
            1e-12
        ));
        assert_eq!((s.topology.euler_characteristic, s.topology.genus, s.topology.closed), (2, Some(0.0), true));
        assert_eq!((s.topology.boundary_loops, s.valence.boundary_vertices), (0, 0));
        let h = s.homeometry.all.unwrap();
        assert!(close(h.min, 1.0, 1e-12) && close(h.max, 1.0, 1e-12) && h.var < 1e-24);
        cases += 1;
    }
    assert_eq!(cases, 7);
}

#[test]
fn uv_sphere_counts_and_valences() {
    let mut cases = 0;
    for (nu, nv) in [(8u32, 5u32), (12, 7), (32, 16)] {
        let s = stats(&uv_sphere(nu, nv));
        let (nu, nv) = (nu as usize, nv as usize);
        let v = nu * (nv - 1) + 2;
        assert_eq!((s.counts.vertices, s.counts.faces, s.counts.edges), (v, nu * nv, nu * (2 * nv - 1)));
        assert_eq!((s.counts.triangles, s.counts.quads), (2 * nu, nu * (nv - 2)));
        assert_eq!(s.valence.histogram, BTreeMap::from([(4, v - 2), (nu, 2)]));
        assert_eq!(s.valence.max, Some(nu));
        assert!(close(s.valence.regular_interior_pct.unwrap(), 100.0 * (v - 2) as f64 / v as f64, 1e-12));
        assert_eq!((s.topology.genus, s.topology.euler_characteristic, s.topology.closed), (Some(0.0), 2, true));
        // area of an inscribed polyhedron is below the sphere's, approaching it
        assert!(s.homeometry.area < 4.0 * std::f64::consts::PI);
        cases += 1;
    }
    assert_eq!(cases, 3);
}

#[test]
fn torus_has_genus_one_and_is_regular() {
    let mut cases = 0;
    for (nu, nv) in [(3u32, 3u32), (16, 8), (40, 12)] {
        let s = stats(&torus(nu, nv, 1.0, 0.3));
        let n = (nu * nv) as usize;
        assert_eq!((s.counts.vertices, s.counts.faces, s.counts.edges), (n, n, 2 * n));
        assert_eq!((s.topology.euler_characteristic, s.topology.genus), (0, Some(1.0)));
        assert_eq!(s.valence.regular_interior_pct, Some(100.0));
        assert_eq!(s.valence.histogram, BTreeMap::from([(4, n)]));
        cases += 1;
    }
    assert_eq!(cases, 3);
    // two disjoint tori: genus is summed over components
    let a = torus(10, 6, 1.0, 0.3);
    let mut b = torus(10, 6, 1.0, 0.3);
    let off = a.positions.len() as u32;
    let mut faces: Vec<Vec<u32>> = a.faces().map(<[u32]>::to_vec).collect();
    faces.extend(b.faces().map(|f| f.iter().map(|v| v + off).collect::<Vec<_>>()));
    let mut p = a.positions.clone();
    p.append(&mut b.positions);
    let s = stats(&PolyMesh::from_faces(p, &faces));
    assert_eq!((s.topology.components, s.topology.genus), (2, Some(2.0)));
}

#[test]
fn meshes_with_holes() {
    // a closed cube with the centre quad of its top side removed: one border loop
    let s = stats(&cube_where(3, |side, i, j| !(side == 5 && i == 1 && j == 1)));
    assert_eq!(s.counts.faces, 53);
    assert_eq!((s.topology.boundary_edges, s.topology.boundary_loops), (4, 1));
    assert_eq!((s.topology.euler_characteristic, s.topology.genus, s.topology.closed), (1, Some(0.0), false));
    assert_eq!(s.valence.boundary_histogram, BTreeMap::from([(4, 4)]));
    // a sphere missing one quad
    let sphere = uv_sphere(12, 7);
    let faces: Vec<&[u32]> = sphere.faces().enumerate().filter(|&(f, _)| f != 30).map(|(_, f)| f).collect();
    let s = stats(&PolyMesh::from_faces(sphere.positions.clone(), &faces));
    assert_eq!((s.topology.boundary_loops, s.topology.boundary_edges, s.topology.genus), (1, 4, Some(0.0)));
    // a grid with an interior cell removed: outer border plus the hole
    let s = stats(&grid_where(5, 5, 1.0, 1.0, |i, j| (i, j) != (2, 2)));
    assert_eq!((s.topology.boundary_loops, s.topology.genus), (2, Some(0.0)));
    assert_eq!(s.topology.boundary_edges, 20 + 4);
    // two holes whose corners touch: the border touches itself at one vertex
    let s = stats(&grid_where(5, 5, 1.0, 1.0, |i, j| (i, j) != (1, 1) && (i, j) != (2, 2)));
    assert_eq!((s.topology.boundary_pinch_vertices, s.topology.nonmanifold_vertices), (1, 1));
    assert_eq!(s.topology.boundary_loops, 2, "the two touching holes form one loop, plus the outer one");
}

#[test]
fn mixed_and_triangle_meshes() {
    let s = stats(&triangulated(&torus(16, 8, 1.0, 0.3)));
    assert_eq!((s.counts.triangles, s.counts.quads), (256, 0));
    assert_eq!(s.homeometry.diagonals, None);
    assert_eq!(s.valence.interior_valence6_pct, Some(100.0));
    assert_eq!(s.topology.genus, Some(1.0));
    let s = stats(&uv_sphere(8, 5));
    assert_eq!(s.valence.interior_valence6_pct, None, "quad-dominant");
    assert_eq!(s.counts.arity_histogram, BTreeMap::from([(3, 16), (4, 24)]));
}

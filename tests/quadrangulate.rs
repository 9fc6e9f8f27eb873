//! Integration tests of `quadlod::quadrangulate` (issue 3): every conversion is checked
//! for exactly n/2 quads, the mesh invariants, unchanged topology, vertex provenance and
//! orientation.

#[allow(dead_code)]
pub mod shapes;

use glam::DVec3;
use proptest::prelude::*;
use quadlod::quadrangulate::{
    quadrangulate, quadrangulate_polygons, Options, QuadrangulateError, Quadrangulation, VertexOrigin,
};
use quadlod::{PolyMesh, RepairOptions, TriMesh, ValidMesh};
use shapes::Rng;
use std::collections::HashSet;
use std::path::Path;

/// The option sets every shape is converted with: the default, the paper's method (no
/// augmenting paths: everything step 1's greedy leaves is crawled) and a tiny budget.
fn option_sets() -> [Options; 3] {
    [Options::default(), Options { augment_budget: 0 }, Options { augment_budget: 4 }]
}

/// Converts `tri` and checks every claim of the issue; returns the result.
fn check(name: &str, tri: &TriMesh, opt: &Options) -> Quadrangulation {
    check_polygons(name, tri, &[], opt)
}

/// [`check`] of [`quadrangulate_polygons`] with `polygon` (empty: [`quadrangulate`]).
fn check_polygons(name: &str, tri: &TriMesh, polygon: &[u32], opt: &Options) -> Quadrangulation {
    let q = if polygon.is_empty() {
        quadrangulate(tri, opt, None)
    } else {
        quadrangulate_polygons(tri, polygon, opt, None)
    }
    .unwrap_or_else(|e| panic!("{name} ({opt:?}): {e}"));
    let m = &q.mesh;
    let ctx = format!("{name} (budget {})", opt.augment_budget);
    m.check_invariants().unwrap_or_else(|e| panic!("{ctx}: {e}"));
    let splits = q.border_splits.len();
    assert_eq!(2 * m.quad_count(), tri.triangle_count() + splits, "{ctx}: quad count");
    assert_eq!(q.report.quads_out, m.quad_count(), "{ctx}");
    assert_eq!(q.report.triangles_in, tri.triangle_count(), "{ctx}");
    // topology
    assert_eq!(m.euler_characteristic(), tri.euler_characteristic(), "{ctx}: Euler characteristic");
    let (tl, ql) = (tri.border_loops(), m.border_loops());
    assert_eq!(ql.len(), tl.len(), "{ctx}: border loops");
    let (comp, nc) = tri.face_components();
    assert_eq!(m.face_components().1, nc, "{ctx}: components");
    assert_eq!(m.genus(), tri.genus(), "{ctx}: genus");
    let mut size = vec![0usize; nc];
    for &c in &comp {
        size[c as usize] += 1;
    }
    assert_eq!(splits, size.iter().filter(|&&s| s % 2 == 1).count(), "{ctx}: one split per odd component");
    // vertices: the input's, same index and position, then border midpoints
    assert_eq!(m.vertex_count(), tri.vertex_count() + splits, "{ctx}");
    assert_eq!(q.input_vertex_count, tri.vertex_count());
    for v in 0..tri.vertex_count() as u32 {
        assert_eq!(m.position(v), tri.position(v), "{ctx}: vertex {v} moved");
        assert_eq!(q.vertex_origin(v), Some(VertexOrigin::Input(v)));
    }
    let border_in: HashSet<(u32, u32)> = (0..tri.halfedge_count() as u32)
        .filter(|&h| tri.is_border_halfedge(h))
        .map(|h| (tri.origin(h), tri.dest(h)))
        .collect();
    let mut border_expected = border_in.clone();
    for (i, s) in q.border_splits.iter().enumerate() {
        let v = (tri.vertex_count() + i) as u32;
        assert_eq!(s.vertex, v);
        assert!(border_in.contains(&(s.a, s.b)), "{ctx}: split edge {:?} is not an input border edge", (s.a, s.b));
        assert_eq!(m.position(v), (tri.position(s.a) + tri.position(s.b)) * 0.5, "{ctx}: midpoint");
        assert_eq!(q.vertex_origin(v), Some(VertexOrigin::BorderMidpoint { a: s.a, b: s.b }));
        border_expected.remove(&(s.a, s.b));
        border_expected.insert((s.a, v));
        border_expected.insert((v, s.b));
    }
    assert_eq!(q.vertex_origin(m.vertex_count() as u32), None);
    // orientation: the border is the input's, walked the same way; every quad that is two
    // input triangles (all but those the crawl rewrote) is made of them in their own
    // orientation, and none of the reversed triangles
    let border_out: HashSet<(u32, u32)> =
        (0..m.halfedge_count() as u32).filter(|&h| m.is_border_halfedge(h)).map(|h| (m.origin(h), m.dest(h))).collect();
    assert_eq!(border_out, border_expected, "{ctx}: border changed or reversed");
    let canon = |t: [u32; 3]| {
        let i = (0..3).min_by_key(|&i| t[i]).unwrap_or(0);
        [t[i], t[(i + 1) % 3], t[(i + 2) % 3]]
    };
    let mut tris: HashSet<[u32; 3]> = tri.faces().map(canon).collect();
    for s in &q.border_splits {
        // the split triangle (a, b, c) became (a, m, c) and (m, b, c)
        let h = (0..tri.halfedge_count() as u32).find(|&h| tri.origin(h) == s.a && tri.dest(h) == s.b).unwrap();
        let c = tri.origin(tri.prev(h));
        tris.remove(&canon([s.a, s.b, c]));
        tris.insert(canon([s.a, s.vertex, c]));
        tris.insert(canon([s.vertex, s.b, c]));
    }
    let (mut kept, mut reversed) = (0, 0);
    for [a, b, c, d] in m.faces() {
        let splits = [([a, b, c], [c, d, a]), ([b, c, d], [d, a, b])];
        let rev = |t: [u32; 3]| canon([t[2], t[1], t[0]]);
        if splits.iter().any(|(x, y)| tris.contains(&canon(*x)) && tris.contains(&canon(*y))) {
            kept += 1;
        } else if splits.iter().any(|(x, y)| tris.contains(&rev(*x)) && tris.contains(&rev(*y))) {
            reversed += 1;
        }
    }
    let r = &q.report;
    // a quad the crawl made may happen to use the vertices of two reversed input
    // triangles elsewhere on a small surface with handles; all others must be kept
    let rewritten = r.crawl_steps + r.crawled_triangles / 2;
    assert!(reversed <= rewritten, "{ctx}: {reversed} quads reversed");
    assert!(
        kept + rewritten >= m.quad_count(),
        "{ctx}: only {kept} of {} quads are input pairs ({r:?})",
        m.quad_count()
    );
    q
}

/// Checks a shape with every option set; returns the number of conversions checked.
fn check_all(name: &str, tri: &TriMesh) -> usize {
    let mut n = 0;
    for opt in option_sets() {
        check(name, tri, &opt);
        n += 1;
    }
    n
}

#[test]
fn closed_shapes_of_many_kinds() {
    let mut rng = Rng::new(7);
    let shapes: Vec<(&str, TriMesh)> = vec![
        ("icosahedron", shapes::icosphere(0)),
        ("icosphere3", shapes::icosphere(3)),
        ("uv_sphere", shapes::uv_sphere(24, 12)),
        ("uv_sphere_odd", shapes::uv_sphere(7, 5)),
        ("torus", shapes::torus(24, 12)),
        ("torus_coarse", shapes::torus(3, 3)),
        ("torus_4x3", shapes::torus(4, 3)),
        ("cube1", shapes::cube(1)),
        ("cube5", shapes::cube(5)),
        ("genus3", shapes::genus3(2, None)),
        ("genus3_random", shapes::genus3(3, Some(&mut rng))),
        ("bumpy", shapes::bumpy_sphere(3)),
        ("valence3", shapes::centroid_split(&shapes::icosphere(2))),
        ("valence3_torus", shapes::centroid_split(&shapes::torus(5, 4))),
    ];
    let mut n = 0;
    for (name, tri) in &shapes {
        n += check_all(name, tri);
    }
    assert_eq!(n, 3 * shapes.len());
}

#[test]
fn grid_structured_shapes_come_out_regular() {
    // split squares: every pair of right-isosceles triangles must be found again
    let cube = shapes::cube(6);
    let q = check("cube6", &cube, &Options::default());
    let irregular = (0..q.mesh.vertex_count() as u32).filter(|&v| q.mesh.valence(v) != 4).count();
    assert_eq!(irregular, 8, "only the cube corners may be irregular");
    let g = shapes::genus3(4, Some(&mut Rng::new(3)));
    let q = check("genus3", &g, &Options::default());
    assert_eq!(q.report.crawled_triangles, 0);
    let h = quadlod::metrics::mesh_stats(&q.mesh.to_poly()).unwrap().homeometry.all.unwrap();
    assert!(h.std < 1e-9, "all quads are unit squares: {h:?}");
}

#[test]
fn open_shapes_and_strips() {
    let mut n = 0;
    for len in 1..=40u32 {
        n += check_all(&format!("strip{len}"), &shapes::strip(len, false));
        n += check_all(&format!("adversarial_strip{len}"), &shapes::strip(len, true));
    }
    for (name, tri) in [
        ("thin_grid", shapes::thin_grid(20, 7, 200.0)),
        ("slivers", shapes::thin_grid(3, 41, 1e-4)),
        ("odd_grid", shapes::thin_grid(5, 3, 1.0)),
    ] {
        n += check_all(name, &tri);
    }
    assert_eq!(n, 3 * (80 + 3));
}

#[test]
fn adversarial_strip_crawls_end_to_end() {
    // greedy pairs (1,2), (3,4), ...: the two end triangles are left, 2k-1 faces apart
    let tri = shapes::strip(2000, true);
    let q = check("adversarial_strip2000", &tri, &Options { augment_budget: 0 });
    assert_eq!(q.report.crawled_triangles, 2);
    assert!(q.report.max_crawl_distance >= 999, "{:?}", q.report);
    let q = check("adversarial_strip2000", &tri, &Options { augment_budget: usize::MAX });
    assert_eq!(q.report.augmenting_paths, 1);
    assert_eq!(q.report.crawled_triangles, 0);
}

#[test]
fn many_components_each_converted() {
    // several disjoint meshes in one: each odd one gets its own split
    let parts = [
        shapes::strip(3, false),
        shapes::icosphere(1),
        shapes::strip(5, true),
        shapes::torus(4, 3),
        shapes::strip(1, false),
    ];
    let mut p: Vec<DVec3> = Vec::new();
    let mut f: Vec<[u32; 3]> = Vec::new();
    for (i, m) in parts.iter().enumerate() {
        let off = p.len() as u32;
        p.extend(m.positions().iter().map(|&x| x + DVec3::X * (10.0 * i as f64)));
        f.extend(m.faces().map(|t| t.map(|v| v + off)));
    }
    let tri = TriMesh::from_faces(p, &f).unwrap();
    for opt in option_sets() {
        let q = check("components", &tri, &opt);
        assert_eq!(q.border_splits.len(), 3);
        assert_eq!(q.report.components, 5);
    }
}

#[test]
fn pillow_is_a_clear_error() {
    let tri = TriMesh::from_faces(vec![DVec3::ZERO, DVec3::X, DVec3::Y], &[[0, 1, 2], [1, 0, 2]]).unwrap();
    let e = quadrangulate(&tri, &Options::default(), None).unwrap_err();
    assert!(e.to_string().contains("pillow"), "{e}");
    // a tetrahedron has 4 triangles: two quads sharing all four edges
    let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
    let tet = TriMesh::from_faces(p, &[[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]]).unwrap();
    assert_eq!(check_all("tetrahedron", &tet), 3);
}

/// A `w` x `h` grid of 60-degree rhombi (a triangular lattice: vertex `(i, j)`, numbered
/// `j * (w + 1) + i`, is at `(i + j / 2, j sqrt 3 / 2)`); cell `(i, j)` is
/// `[v(i,j), v(i+1,j), v(i+1,j+1), v(i,j+1)]`. Each cell splits into two equilateral
/// triangles, and every two neighbouring triangles make an equally square rhombus: squareness
/// alone cannot tell the cells from the pairs across them. The vertices are jittered by up to
/// 0.05 (so that ties do not fall to the half-edge order, which favours the cells).
fn grid_points(w: u32, h: u32) -> Vec<DVec3> {
    let s = 3f64.sqrt() / 2.0;
    let mut rng = Rng::new(u64::from(w * 1000 + h));
    let mut jitter = move || 0.1 * (rng.unit() - 0.5);
    let mut p = Vec::new();
    for j in 0..=h {
        for i in 0..=w {
            p.push(DVec3::new(i as f64 + 0.5 * j as f64 + jitter(), s * j as f64 + jitter(), jitter()));
        }
    }
    p
}

fn cell(w: u32, i: u32, j: u32) -> [u32; 4] {
    let v = |i: u32, j: u32| j * (w + 1) + i;
    [v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)]
}

/// The `w` x `h` grid of [`grid_points`] with cell (4, 3) fanned into four triangles around
/// its centre (a vertex appended to the points): `w * h - 1` quads and four triangles.
fn fanned_grid(w: u32, h: u32) -> (Vec<DVec3>, Vec<Vec<u32>>) {
    let mut p = grid_points(w, h);
    let c = cell(w, 4, 3);
    let centre = p.len() as u32;
    p.push(c.iter().map(|&x| p[x as usize]).sum::<DVec3>() / 4.0);
    let mut faces: Vec<Vec<u32>> = (0..h)
        .flat_map(|j| (0..w).map(move |i| (i, j)))
        .filter(|&ij| ij != (4, 3))
        .map(|(i, j)| cell(w, i, j).to_vec())
        .collect();
    faces.extend((0..4).map(|k| vec![c[k], c[(k + 1) % 4], centre]));
    (p, faces)
}

/// Validates `faces` (mixed arity: triangulated, with each triangle's polygon) and converts
/// it with the polygons; returns the result and how many of the input quads it kept.
fn convert_mixed(name: &str, p: Vec<DVec3>, faces: &[Vec<u32>], opt: &Options) -> (Quadrangulation, usize) {
    let v = quadlod::validate(&PolyMesh::from_faces(p, faces), &RepairOptions::default()).unwrap();
    let ValidMesh::Tri(t) = &v.mesh else { panic!("{name}: not triangulated") };
    let q = check_polygons(name, t, &v.face_origin, opt);
    // (input faces in output numbering)
    let want: HashSet<[u32; 4]> = faces
        .iter()
        .filter(|f| f.len() == 4)
        .map(|f| sorted([0, 1, 2, 3].map(|i| v.vertex_map[f[i] as usize])))
        .collect();
    let kept = q.mesh.faces().filter(|&f| want.contains(&sorted(f))).count();
    (q, kept)
}

#[test]
fn triangulated_quads_pair_back_into_themselves() {
    // every quad of a grid split in two (the pure-quad case of `--triangulate-quads`, but
    // with the polygons known): the pairing gives exactly the input back, whereas squareness
    // alone re-pairs the bent grid's squares across their edges as well
    let (w, h) = (12, 9);
    let faces: Vec<Vec<u32>> = (0..h).flat_map(|j| (0..w).map(move |i| cell(w, i, j).to_vec())).collect();
    let mut opts = RepairOptions::default();
    opts.triangulate_quads = true;
    let v = quadlod::validate(&PolyMesh::from_faces(grid_points(w, h), &faces), &opts).unwrap();
    let ValidMesh::Tri(t) = &v.mesh else { panic!("not triangulated") };
    for opt in option_sets() {
        let q = check_polygons("grid", t, &v.face_origin, &opt);
        let mut got: Vec<[u32; 4]> = q.mesh.faces().collect();
        let mut want: Vec<[u32; 4]> = faces.iter().map(|f| [f[0], f[1], f[2], f[3]]).collect();
        let canon = |q: &mut [u32; 4]| {
            let i = (0..4).min_by_key(|&i| q[i]).unwrap_or(0);
            q.rotate_left(i);
        };
        got.iter_mut().for_each(canon);
        want.iter_mut().for_each(canon);
        got.sort_unstable();
        want.sort_unstable();
        assert_eq!(got, want, "budget {}: not the input quads, in their orientation", opt.augment_budget);
    }
}

#[test]
fn mixed_input_keeps_its_quads() {
    let (w, h) = (10, 8);
    // (1) cell (4, 3) fanned into four triangles around its centre: the other 79 quads stay
    let (p, faces) = fanned_grid(w, h);
    for opt in option_sets() {
        let (q, kept) = convert_mixed("fan", p.clone(), &faces, &opt);
        assert_eq!(q.mesh.quad_count(), 81);
        assert_eq!(kept, 79, "budget {}: the fan's neighbours were re-paired", opt.augment_budget);
    }
    // (2) lone triangles (cell (1, 1) cut on a diagonal as two separate faces, cell (8, 6)
    // replaced by one of its halves: an odd component, one border split): with the polygons
    // every input quad stays
    let mut faces: Vec<Vec<u32>> = (0..h)
        .flat_map(|j| (0..w).map(move |i| (i, j)))
        .filter(|&ij| ij != (1, 1) && ij != (8, 6))
        .map(|(i, j)| cell(w, i, j).to_vec())
        .collect();
    let (a, b) = (cell(w, 1, 1), cell(w, 8, 6));
    faces.push(vec![a[0], a[1], a[2]]);
    faces.push(vec![a[0], a[2], a[3]]);
    faces.push(vec![b[0], b[1], b[2]]);
    let ValidMesh::Tri(t) =
        quadlod::validate(&PolyMesh::from_faces(grid_points(w, h), &faces), &RepairOptions::default()).unwrap().mesh
    else {
        panic!("not triangulated")
    };
    let input: HashSet<[u32; 4]> =
        faces.iter().filter(|f| f.len() == 4).map(|f| sorted([f[0], f[1], f[2], f[3]])).collect();
    assert_eq!(input.len(), 78);
    let mut fewer = 0;
    for opt in option_sets() {
        let (_, kept) = convert_mixed("lone triangles", grid_points(w, h), &faces, &opt);
        assert_eq!(kept, 78, "budget {}: input quads re-paired", opt.augment_budget);
        // (squareness alone pairs the jittered rhombi across the cells)
        let plain = check("lone triangles, no polygons", &t, &opt);
        fewer += usize::from(plain.mesh.faces().filter(|&f| input.contains(&sorted(f))).count() < 60);
    }
    assert!(fewer > 0, "squareness alone kept the cells too: the test shows nothing");
}

fn sorted(mut k: [u32; 4]) -> [u32; 4] {
    k.sort_unstable();
    k
}

#[test]
fn polygons_of_single_triangles_change_nothing() {
    // a pure triangle mesh (every triangle its own polygon) converts exactly as without them
    let mut rng = Rng::new(5);
    for tri in [shapes::flipped(&shapes::icosphere(3), 200, 0.02, &mut rng), shapes::thin_grid(9, 7, 3.0)] {
        let own: Vec<u32> = (0..tri.triangle_count() as u32).collect();
        for opt in option_sets() {
            let a = quadrangulate(&tri, &opt, None).unwrap();
            let b = quadrangulate_polygons(&tri, &own, &opt, None).unwrap();
            assert_eq!(a.mesh, b.mesh);
            assert_eq!(a.report, b.report);
        }
    }
    let tri = shapes::icosphere(1);
    let e = quadrangulate_polygons(&tri, &[0, 1], &Options::default(), None).unwrap_err();
    assert_eq!(e, QuadrangulateError::PolygonCount { entries: 2, triangles: 80 });
    assert_eq!(e.to_string(), "2 polygon entries for 80 triangles (one per triangle needed)");
}

#[test]
fn output_is_deterministic() {
    let mut rng = Rng::new(11);
    let tri = shapes::flipped(&shapes::icosphere(3), 300, 0.02, &mut rng);
    for opt in option_sets() {
        let a = quadrangulate(&tri, &opt, None).unwrap();
        let b = quadrangulate(&tri, &opt, None).unwrap();
        assert_eq!(a.mesh, b.mesh);
        assert_eq!(a.report, b.report);
    }
}

#[test]
fn progress_is_reported_and_ends_complete() {
    let tri = shapes::icosphere(3);
    let mut calls = Vec::new();
    let mut cb = |p: quadlod::quadrangulate::Progress| calls.push(p);
    quadrangulate(&tri, &Options::default(), Some(&mut cb)).unwrap();
    assert!(calls.len() >= 4);
    let last = calls.last().unwrap();
    assert_eq!(last.done, last.total);
    assert!(calls.iter().all(|p| p.done <= p.total));
}

/// Reads a shared mesh through the crate's reader and validation (with its repairs; quad
/// meshes are split into triangles so that every file is a conversion case).
fn read_shared(path: &Path) -> Result<TriMesh, String> {
    let poly = quadlod::io::read_mesh(path).map_err(|e| e.to_string())?;
    let mut repairs = quadlod::RepairOptions::default();
    repairs.triangulate_quads = true;
    match quadlod::validate(&poly, &repairs).map_err(|e| e.to_string())?.mesh {
        quadlod::ValidMesh::Tri(t) => Ok(t),
        quadlod::ValidMesh::Quad(_) => Err("validation kept quads".into()),
    }
}

#[test]
fn shared_meshes() {
    let Some(dir) = crate::common::shared_meshes() else {
        println!("quadrangulate::shared_meshes: ../shared/data/meshes is absent, skipped");
        return;
    };
    let mut files: Vec<_> = std::fs::read_dir(dir).unwrap().filter_map(|e| e.ok()).map(|e| e.path()).collect();
    files.retain(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("obj" | "off" | "ply")));
    files.sort();
    let mut checked = 0;
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let tri = read_shared(path).unwrap_or_else(|e| panic!("{name}: {e}"));
        for opt in [Options::default(), Options { augment_budget: 0 }] {
            let q = check(&name, &tri, &opt);
            if name == "bunny.obj" && opt == Options::default() {
                // the paper's conversion: ~35K quads, 88% regular, max valence 12, std 0.34
                let t = quadlod::metrics::mesh_stats(&q.mesh.to_poly()).unwrap().table1();
                assert_eq!(t.quads, 34_726);
                assert!(t.regular_pct.unwrap() >= 88.0, "{t:?}");
                assert!(t.homeometry_std.unwrap() <= 0.34, "{t:?}");
                assert!(t.max_valence.unwrap() <= 12, "{t:?}");
            }
            if ["amo.ply", "bunny.obj", "fertility.off", "moai.obj"].contains(&name.as_str())
                && opt == Options::default()
            {
                // step 2's crawl used to leave quads facing away from the input (bunny 13, amo
                // 12, fertility 7, moai 2): re-splits along a diagonal outside a non-convex
                // pentagon, now taken only when every progressing move does so
                let st = quadlod::metrics::stats(&q.mesh.to_poly(), Some(&tri.to_poly()), &Default::default(), None)
                    .unwrap();
                let flipped = st.reference_comparison.unwrap().flipped.unwrap();
                assert_eq!(flipped.flipped_faces, 0, "{name}: {flipped:?}");
            }
        }
        checked += 1;
    }
    assert_eq!(checked, files.len());
    assert!(checked >= 12, "only {checked} shared meshes checked");
}

/// Runs the `quadlod` binary; returns (exit code, stdout, stderr).
fn quadlod(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_quadlod")).args(args).output().unwrap();
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (out.status.code().unwrap_or(-1), text(&out.stdout), text(&out.stderr))
}

#[test]
fn cli_converts_reports_and_refuses() {
    let dir = std::env::temp_dir().join(format!("quadlod-quadrangulate-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let os = |p: &Path| p.as_os_str().to_owned();
    let s = |t: &str| std::ffi::OsString::from(t);
    // an odd open strip, written as OBJ
    let strip = shapes::strip(7, false);
    let input = dir.join("strip.obj");
    quadlod::io::write_mesh(&input, &strip.to_poly(), &Default::default()).unwrap();
    let out = dir.join("strip_quads.ply");
    let (code, stdout, stderr) = quadlod(&[&s("quadrangulate"), &os(&input), &os(&out)]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("7 triangles -> 4 quads"), "{stdout}");
    assert!(stdout.contains("1 border split"), "{stdout}");
    assert!(stdout.contains("regular"), "{stdout}");
    let back = quadlod::io::read_mesh(&out).unwrap();
    assert_eq!(back.arity_histogram(), vec![(4, 4)]);
    assert_eq!(back.vertex_count(), strip.vertex_count() + 1);
    // JSON
    let (code, stdout, stderr) = quadlod(&[&s("quadrangulate"), &os(&input), &os(&out), &s("--json"), &s("-q")]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["report"]["quads_out"], 4);
    assert_eq!(v["quality"]["quads"], 4);
    // a quad mesh is refused unless asked for; the output is never the input
    let quads = dir.join("quads.obj");
    quadlod::io::write_mesh(&quads, &out_mesh(&out), &Default::default()).unwrap();
    let (code, _, stderr) = quadlod(&[&s("quadrangulate"), &os(&quads), &os(&dir.join("x.obj"))]);
    assert_eq!(code, 1);
    assert!(stderr.contains("already a pure quad mesh"), "{stderr}");
    let (code, stdout, stderr) =
        quadlod(&[&s("quadrangulate"), &os(&quads), &os(&dir.join("x.obj")), &s("--triangulate-quads")]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("8 triangles -> 4 quads"), "{stdout}");
    let (code, _, stderr) = quadlod(&[&s("quadrangulate"), &os(&input), &os(&input)]);
    assert_eq!(code, 1);
    assert!(stderr.contains("refusing to overwrite"), "{stderr}");
    // a missing file and a bad extension are errors, not panics
    let (code, _, stderr) = quadlod(&[&s("quadrangulate"), &os(&dir.join("none.obj")), &os(&out)]);
    assert_eq!(code, 1, "{stderr}");
    let (code, _, _) = quadlod(&[&s("quadrangulate"), &os(&input), &os(&dir.join("out.stl"))]);
    assert_eq!(code, 1);
    let (code, stdout, _) = quadlod(&[&s("quadrangulate"), &s("--help")]);
    assert_eq!(code, 0);
    assert!(stdout.contains("--augment-budget") && stdout.contains("Sec. 6"), "{stdout}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn cli_keeps_the_quads_of_a_mixed_input() {
    let dir = crate::common::TempDir::new("quadrangulate-mixed");
    let os = |p: &Path| p.as_os_str().to_owned();
    let s = |t: &str| std::ffi::OsString::from(t);
    // the rhombus grid of `mixed_input_keeps_its_quads` with one cell fanned
    let (p, faces) = fanned_grid(10, 8);
    let input = dir.path("mixed.obj");
    quadlod::io::write_mesh(&input, &PolyMesh::from_faces(p, &faces), &Default::default()).unwrap();
    let out = dir.path("mixed_quads.obj");
    let (code, _, stderr) = quadlod(&[&s("quadrangulate"), &os(&input), &os(&out)]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("kept 79 of its 79 quads as they were"), "{stderr}");
    let back = out_mesh(&out);
    let got: HashSet<[u32; 4]> = back.faces().map(|f| sorted([f[0], f[1], f[2], f[3]])).collect();
    assert_eq!(got.len(), 81);
    assert!(faces.iter().filter(|f| f.len() == 4).all(|f| got.contains(&sorted([f[0], f[1], f[2], f[3]]))));
    let (code, stdout, stderr) = quadlod(&[&s("quadrangulate"), &os(&input), &os(&out), &s("--json"), &s("-q")]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!((v["input_quads"].as_u64(), v["input_quads_kept"].as_u64()), (Some(79), Some(79)), "{stdout}");
    // `simplify` converts the same way; asked to pair everything again, nothing is promised
    let (code, _, stderr) =
        quadlod(&[&s("simplify"), &os(&input), &s("--quads"), &s("40"), &s("-o"), &os(&dir.path("s.obj"))]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("kept 79 of its 79 quads"), "{stderr}");
    let (code, _, stderr) =
        quadlod(&[&s("quadrangulate"), &os(&input), &os(&out), &s("--triangulate-quads"), &s("-q")]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!stderr.contains("kept"), "{stderr}");
}

fn out_mesh(p: &Path) -> quadlod::PolyMesh {
    quadlod::io::read_mesh(p).unwrap()
}

/// A random closed triangulation: a perturbed icosphere with random edge flips.
fn random_closed(seed: u64, level: u32, flips: usize) -> TriMesh {
    let mut rng = Rng::new(seed);
    shapes::flipped(&shapes::icosphere(level), flips, 0.05, &mut rng)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_closed_triangulations(seed in any::<u64>(), level in 0u32..3, flips in 0usize..600) {
        let tri = random_closed(seed, level, flips);
        for opt in option_sets() {
            check("random_closed", &tri, &opt);
        }
    }

    #[test]
    fn random_tori_with_flips(seed in any::<u64>(), n in 3u32..9, m in 3u32..7, flips in 0usize..200) {
        let mut rng = Rng::new(seed);
        let tri = shapes::flipped(&shapes::torus(n, m), flips, 0.05, &mut rng);
        for opt in option_sets() {
            check("random_torus", &tri, &opt);
        }
    }

    #[test]
    fn random_open_patches(seed in any::<u64>(), level in 1u32..4, flips in 0usize..400, radius in 1usize..30) {
        let mut rng = Rng::new(seed);
        let base = shapes::flipped(&shapes::icosphere(level), flips, 0.05, &mut rng);
        if let Some(tri) = shapes::patch(&base, radius, &mut rng) {
            for opt in option_sets() {
                check("random_patch", &tri, &opt);
            }
        }
    }

    #[test]
    fn random_open_tori(seed in any::<u64>(), n in 3u32..8, m in 3u32..6, flips in 0usize..100, radius in 2usize..12) {
        // handles plus borders: the case the crawl cannot prove (see crawl.rs)
        let mut rng = Rng::new(seed);
        let base = shapes::flipped(&shapes::torus(n, m), flips, 0.05, &mut rng);
        if let Some(tri) = shapes::patch(&base, radius, &mut rng) {
            for opt in option_sets() {
                check("random_open_torus", &tri, &opt);
            }
        }
    }
}

#[test]
fn random_cases_run_in_bulk() {
    // the proptest blocks above cannot count; this loop guarantees a known number of
    // random cases, including open patches that are manifold
    let (mut closed, mut open) = (0, 0);
    for seed in 0..60u64 {
        let tri = random_closed(seed, (seed % 3) as u32, (seed as usize * 37) % 500);
        closed += check_all("bulk_closed", &tri);
        let mut rng = Rng::new(seed);
        let base = shapes::flipped(&shapes::torus(3 + (seed % 5) as u32, 3 + (seed % 3) as u32), 40, 0.05, &mut rng);
        if let Some(p) = shapes::patch(&base, 2 + (seed % 9) as usize, &mut rng) {
            open += check_all("bulk_open_torus", &p);
        }
    }
    assert_eq!(closed, 180);
    assert!(open >= 60, "only {open} open cases ran");
}

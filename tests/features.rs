//! Feature lines and variable density (paper Sec. 4, issue 6): each source of features, the
//! Fig. 5 heal, corners that never move, the table cloth's circle at 40 quads, a density map
//! that asks for 2x finer edges on half a sphere, and a property test that features never
//! break the mesh invariants.

use crate::common;
use glam::DVec3;
use proptest::prelude::*;
use quadlod::features::{FeatureLine, FeatureSource};
use quadlod::metrics::fidelity::{crease_segments, density_fidelity, feature_fidelity};
use quadlod::oplog::NullSink;
use quadlod::simplify::{DensitySpec, Guides, Options, Simplifier, Target};
use quadlod::{QuadMesh, TriMesh};

fn simplify(m0: &QuadMesh, reference: Option<&TriMesh>, opts: Options, guides: &Guides, n: usize) -> QuadMesh {
    let mut s = Simplifier::with_guides(m0, reference, opts, guides).unwrap();
    s.check_every_step(true);
    s.run(Target::Quads(n), &mut NullSink, None);
    let out = s.mesh();
    out.assert_invariants();
    out
}

fn no_creases() -> Options {
    Options { crease_angle_deg: None, ..Options::default() }
}

fn segments(lines: &[FeatureLine]) -> Vec<(DVec3, DVec3)> {
    lines.iter().flat_map(|l| l.points.windows(2).map(|w| (w[0], w[1]))).collect()
}

#[test]
fn box_creases_are_enforced_and_its_corners_never_move() {
    let m0 = common::cube(8, false);
    let creases = crease_segments(&m0.to_poly(), 40.0);
    assert_eq!(creases.len(), 12 * 8);
    // At 96 quads (4 per face side) the creases are mesh edges; at 60 (~2.5 per side) a quad
    // sometimes wraps around a box corner, taking a piece of its three creases (80 to 95 %
    // covered between 48 and 72 quads, depending on the run; issue 6's closing note has the
    // details). Without creases, under 10 %.
    let fine = simplify(&m0, None, Options::default(), &Guides::default(), 96);
    let f_fine = feature_fidelity(&fine.to_poly(), &creases, 0.02, 3f64.sqrt());
    assert!(f_fine.covered >= 0.9, "{f_fine:?}");
    let with = simplify(&m0, None, Options::default(), &Guides::default(), 60);
    let without = simplify(&m0, None, no_creases(), &Guides::default(), 60);
    let f_with = feature_fidelity(&with.to_poly(), &creases, 0.02, 3f64.sqrt());
    let f_without = feature_fidelity(&without.to_poly(), &creases, 0.02, 3f64.sqrt());
    assert!(f_with.covered >= 0.8, "{f_with:?}");
    assert!(f_without.covered < f_with.covered - 0.5, "{f_without:?} vs {f_with:?}");
    for x in [-0.5, 0.5] {
        for y in [-0.5, 0.5] {
            for z in [-0.5, 0.5] {
                let c = DVec3::new(x, y, z);
                for m in [&with, &fine] {
                    let v = m.positions().iter().position(|&p| p == c);
                    let v = v.unwrap_or_else(|| panic!("corner {c} moved")) as u32;
                    // a box corner keeps a face on each of its three sides: no collapse may
                    // leave it a doublet, which could not be removed (it would move the corner)
                    assert!(m.valence(v) >= 3, "corner {c} has {} faces", m.valence(v));
                }
            }
        }
    }
}

/// A flat table top of radius 0.5 with a cloth falling steeply around it out to radius 1:
/// a circular crease (dihedral angle 72 degrees) that no grid direction follows (the paper's
/// TableCloth, Fig. 6). Triangles on a polar grid; returns the triangles and their quads.
fn table_cloth() -> (TriMesh, QuadMesh) {
    let (segs, rings_in, rings_out) = (64u32, 8u32, 8u32);
    let mut p = vec![DVec3::ZERO];
    let height = |r: f64| if r <= 0.5 { 0.0 } else { -3.0 * (r - 0.5) };
    for k in 1..=rings_in + rings_out {
        let r = if k <= rings_in {
            0.5 * k as f64 / rings_in as f64
        } else {
            0.5 + 0.5 * (k - rings_in) as f64 / rings_out as f64
        };
        for s in 0..segs {
            // alternate rings are turned by half a step, so triangles stay well shaped
            let a = (s as f64 + 0.5 * (k % 2) as f64) / segs as f64 * std::f64::consts::TAU;
            p.push(DVec3::new(r * a.cos(), r * a.sin(), height(r)));
        }
    }
    let at = |k: u32, s: u32| if k == 0 { 0 } else { 1 + (k - 1) * segs + s % segs };
    let mut t = Vec::new();
    for s in 0..segs {
        t.push([0, at(1, s), at(1, s + 1)]);
    }
    for k in 1..rings_in + rings_out {
        for s in 0..segs {
            let (a, b, c, d) = (at(k, s), at(k, s + 1), at(k + 1, s), at(k + 1, s + 1));
            if k % 2 == 1 {
                t.push([a, c, d]);
                t.push([a, d, b]);
            } else {
                t.push([a, c, b]);
                t.push([b, c, d]);
            }
        }
    }
    let tri = TriMesh::from_faces(p, &t).unwrap();
    let quads = quadlod::quadrangulate::quadrangulate(&tri, &Default::default(), None).unwrap().mesh;
    (tri, quads)
}

#[test]
fn table_cloth_circle_still_reads_as_a_circle_at_40_quads() {
    let (tri, m0) = table_cloth();
    let out = simplify(&m0, Some(&tri), Options::default(), &Guides::default(), 40);
    assert!(out.quad_count() <= 40);
    // the vertices on the crease circle, by angle
    let mut angles: Vec<f64> = out
        .positions()
        .iter()
        .filter(|p| (p.truncate().length() - 0.5).abs() < 5e-3 && p.z.abs() < 5e-3)
        .map(|p| p.y.atan2(p.x))
        .collect();
    angles.sort_by(f64::total_cmp);
    assert!(angles.len() >= 8, "only {} vertices on the circle", angles.len());
    let mut gap: f64 = angles[0] + std::f64::consts::TAU - angles[angles.len() - 1];
    for w in angles.windows(2) {
        gap = gap.max(w[1] - w[0]);
    }
    assert!(gap.to_degrees() < 70.0, "a {:.0} degree stretch of the circle has no vertex on it", gap.to_degrees());
    // every vertex is on the input surface
    let tris: Vec<[u32; 3]> = tri.faces().collect();
    let bvh = quadlod::surface::TriangleBvh::new(tri.positions(), &tris).unwrap();
    for &p in out.positions() {
        assert!(bvh.closest(p).dist_sq < 1e-16, "vertex {p} is off the surface");
    }
    // without the crease the circle is lost
    let plain = simplify(&m0, Some(&tri), no_creases(), &Guides::default(), 40);
    let on =
        plain.positions().iter().filter(|p| (p.truncate().length() - 0.5).abs() < 5e-3 && p.z.abs() < 5e-3).count();
    assert!(on < angles.len(), "{on} vs {}", angles.len());
}

/// A user polyline from `a` to `b` in `pieces` equal segments.
fn straight_user_line(a: DVec3, b: DVec3, pieces: u32) -> FeatureLine {
    FeatureLine {
        points: (0..=pieces).map(|i| a.lerp(b, f64::from(i) / f64::from(pieces))).collect(),
        closed: false,
        source: FeatureSource::User,
    }
}

/// A user line along the diagonal of a flat grid: no edge follows it, every quad it crosses is
/// the Fig. 5 case (its diagonal lies on the line). It must end up covered by edges, and no
/// quad may straddle it with two opposite corners on it.
#[test]
fn a_user_line_across_a_grid_is_enforced_and_no_quad_straddles_it() {
    let m0 = common::grid(24, 24);
    let (a, b) = (DVec3::new(2.0, 2.0, 0.0), DVec3::new(22.0, 22.0, 0.0));
    let line = straight_user_line(a, b, 20);
    let guides = Guides { lines: vec![line.clone()], ..Guides::default() };
    let with = simplify(&m0, None, Options::default(), &guides, 80);
    let without = simplify(&m0, None, Options::default(), &Guides::default(), 80);
    let segs = segments(&[line]);
    let diag = 24.0 * 2f64.sqrt();
    let f_with = feature_fidelity(&with.to_poly(), &segs, 0.02, diag);
    let f_without = feature_fidelity(&without.to_poly(), &segs, 0.02, diag);
    assert!(f_with.covered >= 0.9, "{f_with:?}");
    assert!(f_without.covered < 0.5, "{f_without:?}");
    // the line's endpoints are corners: they stay where they are
    assert!(with.positions().contains(&a) && with.positions().contains(&b));
    // Fig. 5: a quad with two opposite corners on the line and the other two on either side
    let side = |p: DVec3| {
        let d = (p - a).truncate().perp_dot((b - a).truncate()) / (b - a).length();
        let t = (p - a).dot(b - a) / (b - a).length_squared();
        if (0.0..=1.0).contains(&t) && d.abs() < 1e-6 {
            0
        } else {
            d.signum() as i32
        }
    };
    for f in 0..with.quad_count() as u32 {
        let s = with.face_positions(f).map(side);
        for k in 0..2 {
            let across = s[k] == 0 && s[k + 2] == 0 && s[k + 1] * s[(k + 3) % 4] < 0;
            assert!(!across, "quad {f} straddles the line along its diagonal: sides {s:?}");
        }
    }
}

/// A user line of 3 grid edges: enforced while the mesh is fine (its ends stay as corners),
/// released once the edges are longer than half the line (`feature_min_length_rel_mu` 2), so
/// at a coarse level its ends are free to go; with 0 it is kept to the end.
#[test]
fn a_short_line_is_released_once_the_mesh_is_coarser_than_it() {
    let m0 = common::grid(24, 24);
    let (a, b) = (DVec3::new(10.0, 12.0, 0.0), DVec3::new(13.0, 12.0, 0.0));
    let line = straight_user_line(a, b, 3);
    let guides = Guides { lines: vec![line], ..Guides::default() };
    let keep = Options { feature_min_length_rel_mu: 0.0, ..Options::default() };
    // fine: mu ~ 1.3 < 3 / 2, the line is still enforced
    let fine = simplify(&m0, None, Options::default(), &guides, 340);
    assert!(fine.positions().contains(&a) && fine.positions().contains(&b));
    // coarse: mu ~ 4.8, released; kept when retirement is off
    let coarse = simplify(&m0, None, Options::default(), &guides, 25);
    assert!(!(coarse.positions().contains(&a) && coarse.positions().contains(&b)));
    let kept = simplify(&m0, None, keep, &guides, 25);
    assert!(kept.positions().contains(&a) && kept.positions().contains(&b));
}

/// Spot's control cage (186 quads after conversion) has sharp dihedral angles almost
/// everywhere, so the default crease angle makes a dense network of short lines. Before lines
/// retired, no collapse was legal below 88 quads; now 1/7 of the input is reached.
#[test]
fn a_coarse_cage_full_of_creases_still_reaches_its_target() {
    let Some((_, tri, m0)) = common::shared_tri_quads("spot_control.obj") else { return };
    let target = m0.quad_count() / 7;
    let out = simplify(&m0, Some(&tri), Options::default(), &Guides::default(), target);
    assert!(out.quad_count() <= target && out.quad_count() + 4 >= target, "{} for {target}", out.quad_count());
}

/// Fandisk (CAD, sharp creases) at 1/3, 1/7 and 1/10 of its quads: no face turned over
/// against the original, and creases followed far better than without features. (Thin
/// quads lying along a crease used to fold over it, keeping their vector area.)
#[test]
fn fandisk_keeps_its_creases_without_flipped_faces() {
    let Some((poly, tri, m0)) = common::shared_tri_quads("fandisk.obj") else { return };
    let creases = crease_segments(&poly, 60.0);
    let diag = m0.bbox_diagonal();
    // (without the per-step invariant checks of `simplify`, which make this minutes long)
    let run = |opts: Options, n: usize| {
        let mut s = Simplifier::with_guides(&m0, Some(&tri), opts, &Guides::default()).unwrap();
        s.run(Target::Quads(n), &mut NullSink, None);
        let out = s.mesh();
        out.assert_invariants();
        out.to_poly()
    };
    for div in [3, 7, 10] {
        let n = m0.quad_count() / div;
        let out = run(Options::default(), n);
        let st = quadlod::metrics::stats(&out, Some(&poly), &Default::default(), None).unwrap();
        let cmp = st.reference_comparison.as_ref().unwrap();
        assert_eq!(cmp.flipped.as_ref().unwrap().flipped_faces, 0, "1/{div}");
        if div == 3 {
            // Lines lose vertices as the mesh coarsens (`Simplifier::try_line_vertex`); when
            // they kept all they were given, their edges were the shortest elements: h max
            // 3.05 and std 0.193 here, h 0.340 at least (now 2.68, 0.156 and 0.390)
            let h = st.homeometry.all.as_ref().unwrap();
            assert!(h.max <= 3.0 && h.std <= 0.17 && h.min >= 0.36, "1/3: {h:?}");
        }
        let with = feature_fidelity(&out, &creases, 0.02, diag).covered;
        let plain = run(no_creases(), n);
        let without = feature_fidelity(&plain, &creases, 0.02, diag).covered;
        assert!(with > 0.8 && with > without + 0.3, "1/{div}: covered {with} with features, {without} without");
    }
}

#[test]
fn a_density_map_asking_for_2x_finer_edges_on_half_a_sphere_gets_about_2() {
    let m0 = common::cube(16, true);
    // lambda 1/2 on the upper half, 1 on the lower, with a smooth step across the equator
    let lambda: Vec<f64> = m0.positions().iter().map(|p| 0.75 - 0.25 * (p.z / 0.15).clamp(-1.0, 1.0)).collect();
    let guides = Guides { density: Some(DensitySpec::PerVertex(lambda.clone())), ..Guides::default() };
    let out = simplify(&m0, None, no_creases(), &guides, m0.quad_count() / 5);
    let tris: Vec<[u32; 3]> = m0.triangulate_shorter_diagonal();
    let d = density_fidelity(&out.to_poly(), m0.positions(), &tris, &lambda).unwrap();
    assert!(d.correlation > 0.6, "{d:?}");
    assert!((d.achieved_ratio / d.prescribed_ratio - 1.0).abs() <= 0.2, "{d:?}");
    // the halves away from the transition band: mean edge length below over above
    let halves = |m: &QuadMesh| {
        let (mut lo, mut hi) = ((0.0, 0usize), (0.0, 0usize));
        for f in 0..m.quad_count() as u32 {
            let q = m.face_positions(f);
            for k in 0..4 {
                let (a, b) = (q[k], q[(k + 1) % 4]);
                let z = 0.5 * (a.z + b.z);
                if z > 0.3 {
                    hi = (hi.0 + a.distance(b), hi.1 + 1);
                } else if z < -0.3 {
                    lo = (lo.0 + a.distance(b), lo.1 + 1);
                }
            }
        }
        (lo.0 / lo.1 as f64) / (hi.0 / hi.1 as f64)
    };
    let r = halves(&out);
    assert!((r - 2.0).abs() <= 0.4, "achieved ratio {r} (prescribed 2)");
    // uniform: the same measure says ~1
    let plain = simplify(&m0, None, no_creases(), &Guides::default(), m0.quad_count() / 5);
    let u = halves(&plain);
    assert!((u - 1.0).abs() < 0.15, "uniform ratio {u}");
}

#[test]
fn open_mesh_keeps_its_border_shape() {
    // a wavy open patch: the border polyline of the result stays on the input's border
    let m0 = common::wavy(20, 0.3);
    let border = crease_segments(&m0.to_poly(), 180.0); // border edges only
    assert!(!border.is_empty());
    let out = simplify(&m0, None, Options::default(), &Guides::default(), 60);
    for v in 0..out.vertex_count() as u32 {
        if out.is_border_vertex(v) {
            let p = out.position(v);
            let d = border
                .iter()
                .map(|&(a, b)| {
                    let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                    p.distance(a.lerp(b, t))
                })
                .fold(f64::INFINITY, f64::min);
            assert!(d < 1e-9, "border vertex {v} is {d} off the input border");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Random feature lines (user polylines crossing a jittered grid), random crease angles
    /// and random targets: every operation keeps the invariants (checked after each one).
    #[test]
    fn features_never_break_the_invariants(
        n in 8u32..16,
        jitter in 0.0f64..0.6,
        pts in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0), 2..6),
        angle in prop_oneof![Just(None), (20.0f64..90.0).prop_map(Some)],
        ratio in 0.05f64..0.6,
        density in any::<bool>(),
    ) {
        let m0 = common::wavy(n, jitter);
        let reference = m0.triangulate_shorter_diagonal();
        let tri = TriMesh::from_faces(m0.positions().to_vec(), &reference).unwrap();
        // project the random points onto the surface (closest vertex is enough for a line)
        let near = |x: f64, y: f64| {
            let q = DVec3::new(x * n as f64, y * n as f64, 0.0);
            *m0.positions().iter().min_by(|a, b| a.truncate().distance(q.truncate()).total_cmp(&b.truncate().distance(q.truncate()))).unwrap()
        };
        let mut points: Vec<DVec3> = pts.iter().map(|&(x, y)| near(x, y)).collect();
        points.dedup();
        let lines = if points.len() >= 2 { vec![FeatureLine { points, closed: false, source: FeatureSource::User }] } else { vec![] };
        let lambda = density.then(|| DensitySpec::PerVertex(m0.positions().iter().map(|p| 0.5 + p.x / n as f64).collect()));
        let guides = Guides { lines, density: lambda };
        let opts = Options { crease_angle_deg: angle, ..Options::default() };
        let target = ((m0.quad_count() as f64 * ratio) as usize).max(4);
        let out = simplify(&m0, Some(&tri), opts, &guides, target);
        prop_assert!(out.quad_count() >= 1);
    }
}

/// `simplify --features` and `--sizing` with malformed side files: exit 1, an error naming the
/// side file, the line and what is wrong, and no output; with good files the run succeeds.
#[test]
fn malformed_side_files_are_refused_by_name_and_line() {
    let dir = common::TempDir::new("side-files");
    let mesh = dir.path("grid.obj");
    let g = common::grid(4, 4);
    quadlod::io::write_mesh(&mesh, &g.to_poly(), &Default::default()).unwrap();
    let n = g.vertex_count();
    let side = dir.path("side.txt");
    let out = dir.path("out.obj");
    let run = |flag: &str, text: &str| {
        std::fs::write(&side, text).unwrap();
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_quadlod"))
            .args(["-q", "simplify"])
            .arg(&mesh)
            .args(["--quads", "4", flag])
            .arg(&side)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let ones = vec!["1"; n].join(" ");
    for (flag, text, want) in [
        ("--features", "0 1 2\n3 x\n".to_string(), "line 2: \"x\" is not a vertex index"),
        ("--features", format!("0 {n}\n"), &*format!("line 1: vertex {n} does not exist")),
        ("--features", "# c\n\n4 4\n".to_string(), "line 3: a polyline needs at least two vertices"),
        ("--sizing", format!("{ones} 1\n"), &*format!("density map has {} values, the mesh has {n} vertices", n + 1)),
        ("--sizing", "1 2\n-3".to_string(), "line 2: value 3 is -3 (must be a positive finite number)"),
        ("--sizing", "1 2 1e400x".to_string(), "line 1: value 3 (\"1e400x\") is not a number"),
    ] {
        let (code, err) = run(flag, &text);
        assert_eq!(code, Some(1), "{flag} {text:?}: {err}");
        assert!(err.contains("side.txt") && err.contains(want), "{flag} {text:?}: {err}");
        assert!(!out.exists(), "{flag} {text:?} wrote an output");
    }
    let (code, err) = run("--features", "0 1 2 3 # the bottom row\n");
    assert_eq!(code, Some(0), "{err}");
    std::fs::remove_file(&out).unwrap();
    let (code, err) = run("--sizing", &format!("# lambda\n{ones}\n"));
    assert_eq!(code, Some(0), "{err}");
    assert!(out.exists());
}

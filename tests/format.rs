//! The `.qlod` format: bake, then read back at every level both ways; exactness against the
//! simplifier's own levels; hostile files; streaming in pieces.

use crate::common;
use quadlod::format::{bake, bake_observed, BakeOptions, Baked};
use quadlod::lod::{Lod, LodStream};
use quadlod::oplog::{FaceState, OpLog, Record};
use quadlod::QuadMesh;

mod export;
mod hostile;
mod shared;
mod vectors;

pub fn fixtures() -> Vec<(&'static str, QuadMesh)> {
    vec![
        ("grid", common::grid(12, 9)),
        ("grid_with_hole", common::grid_with_hole(14, 4)),
        ("torus", common::torus(24, 10)),
        ("cylinder", common::cylinder(14, 8)),
        ("sphere", common::cube(6, true)),
        ("box", common::cube(4, false)),
        ("wavy", common::wavy(16, 0.6)),
        ("pillow", common::pillow(6)),
    ]
}

/// Bakes with a log of the simplifier's records alongside.
pub fn bake_logged(m0: &QuadMesh, opts: &BakeOptions) -> (Baked, OpLog) {
    let mut log = OpLog::default();
    let baked = bake_observed(m0, None, opts, Some(&mut log), None).unwrap();
    (baked, log)
}

/// A level as a reader shows it: quad count, quads, grid positions.
type Snapshot = (usize, Vec<[u32; 4]>, Vec<[i32; 3]>);

/// The exactness claims of issue 5 for one mesh, at every level (`every == 1`) or every
/// `every`-th level plus base and full:
/// - coarsening from the full level to n and refining from the base to n agree bit for bit;
/// - that level is the writer's own view of level n ([`Baked::view_digests`]);
/// - the faces of level n are the simplifier's faces at n (ids mapped), corners in order;
/// - every position is within the documented bound of the simplifier's position at n;
/// - the full level is M0 on the grid.
///
/// Returns the number of levels compared.
pub fn check_exact(name: &str, m0: &QuadMesh, baked: &Baked, log: &OpLog, tol: f64, every: usize) -> usize {
    let every = every.max(1);
    let mut lod = Lod::from_bytes(baked.bytes.clone()).unwrap_or_else(|e| panic!("{name}: {e}"));
    let (base, full) = (lod.base_quads(), lod.full_quads());
    assert_eq!(full, m0.quad_count(), "{name}");
    assert_eq!(baked.view_digests.len(), full - base + 1, "{name}");
    let vo = &baked.vertex_origin;
    let fo = &baked.face_origin;
    let digest = |lod: &Lod| quadlod::format::view_digest(lod.quads(), lod.positions_raw(), vo, fo);
    assert_eq!(digest(&lod), baked.view_digests[0], "{name}: the base is not the writer's base");
    lod.set_quad_count(full).unwrap_or_else(|e| panic!("{name}: refine to full: {e}"));
    let q = *lod.quant();
    // full level = M0 on the grid
    for (f, quad) in lod.quads().iter().enumerate() {
        assert_eq!(quad.map(|v| vo[v as usize]), m0.face(fo[f]), "{name}: full face {f}");
    }
    for (v, &p) in lod.positions_raw().iter().enumerate() {
        assert_eq!(p, q.quantize(m0.position(vo[v])), "{name}: full vertex {v}");
    }
    assert_eq!(lod.vertex_count(), m0.vertex_count(), "{name}");
    assert_eq!(digest(&lod), baked.view_digests[full - base], "{name}: full level");
    // the simplifier's levels, replayed from the log in coarsening order
    let area_quads: f64 = (0..m0.quad_count() as u32)
        .map(|f| {
            let [p0, p1, p2, p3] = m0.face_positions(f);
            0.25 * ((p1 - p0).cross(p2 - p0).length()
                + (p2 - p0).cross(p3 - p0).length()
                + (p1 - p0).cross(p3 - p0).length()
                + (p2 - p1).cross(p3 - p1).length())
        })
        .sum();
    let mut st = FaceState::from_quad_mesh(m0);
    let mut n = full;
    let mut snapshots: Vec<Snapshot> = vec![(full, lod.quads().to_vec(), lod.positions_raw().to_vec())];
    let recs = &log.records;
    let mut i = 0;
    let mut compared = 1;
    while n > base {
        // apply records until one makes the quad count n - 1, then the moves after it
        loop {
            let r = &recs[i];
            st.apply(i, r).unwrap();
            i += 1;
            if matches!(r, Record::Collapse(_)) {
                break;
            }
        }
        while i < recs.len() && matches!(recs[i], Record::Move(_)) {
            st.apply(i, &recs[i]).unwrap();
            i += 1;
        }
        n -= 1;
        lod.set_quad_count(n).unwrap_or_else(|e| panic!("{name}: coarsen to {n}: {e}"));
        if n == base || (full - n) % every == 0 {
            assert_eq!(digest(&lod), baked.view_digests[n - base], "{name} level {n}: not the writer's view");
            // rotations after the last collapse are not part of the base level; moves after
            // them still count for its positions
            let trailing_rot = n == base && recs[i..].iter().any(|r| matches!(r, Record::Rewrite(_)));
            let mut stb = st.clone();
            if n == base {
                for (j, r) in recs.iter().enumerate().skip(i) {
                    if let Record::Move(_) = r {
                        stb.apply(j, r).unwrap();
                    }
                }
            }
            for (f, quad) in lod.quads().iter().enumerate() {
                assert!(stb.face_alive[fo[f] as usize], "{name} level {n}: face {f} is dead in the log");
                if !trailing_rot {
                    assert_eq!(quad.map(|v| vo[v as usize]), stb.faces[fo[f] as usize], "{name} level {n}: face {f}");
                }
            }
            assert_eq!(lod.quad_count(), stb.quad_count(), "{name} level {n}");
            let mu = (area_quads / n as f64).sqrt();
            let s = quadlod::format::coarse_step(lod.header().step_full, full as u32, n as u32) as f64 * q.cell;
            let bound = (tol * mu).max(0.5 * 3f64.sqrt() * s) + q.cell;
            for (v, &p) in lod.positions_raw().iter().enumerate() {
                let d = q.dequantize(p).distance(stb.positions[vo[v] as usize]);
                assert!(d <= bound, "{name} level {n}: vertex {v} is {:.3} mu away (bound {:.3})", d / mu, bound / mu);
            }
            // no edge or diagonal shorter than 1 - 1.5 tol of the simplifier's, but for the
            // grid: the writer moves the ends of such an element to the grid points nearest
            // their true positions (each within half a coarse step per axis)
            let ratio = 1.0 - 1.5 * tol;
            let slack = 3f64.sqrt() * s + 2.0 * q.cell;
            for quad in lod.quads() {
                for (a, b) in [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3)].map(|(a, b)| (quad[a], quad[b])) {
                    let at = |v: u32| q.dequantize(lod.positions_raw()[v as usize]);
                    let truth = stb.positions[vo[a as usize] as usize].distance(stb.positions[vo[b as usize] as usize]);
                    let view = at(a).distance(at(b));
                    assert!(
                        ratio <= 0.0 || view >= ratio * truth - slack,
                        "{name} level {n}: {a}-{b} is {:.3} of the simplifier's length (tolerance {tol})",
                        view / truth
                    );
                }
            }
            snapshots.push((n, lod.quads().to_vec(), lod.positions_raw().to_vec()));
            compared += 1;
        }
    }
    // refining from the base gives the same bits
    let mut fresh = Lod::from_bytes(baked.bytes.clone()).unwrap();
    for (n, quads, pos) in snapshots.iter().rev() {
        fresh.set_quad_count(*n).unwrap();
        assert_eq!(fresh.quads(), &quads[..], "{name}: refined level {n} differs from coarsened");
        assert_eq!(fresh.positions_raw(), &pos[..], "{name}: refined level {n} positions differ");
    }
    compared
}

#[test]
fn every_level_is_exact_on_all_fixtures() {
    let mut levels = 0;
    for (name, m0) in fixtures() {
        let opts = BakeOptions { chunk_records: 64, ..BakeOptions::default() };
        let (baked, log) = bake_logged(&m0, &opts);
        assert!(baked.report.quads_base * 4 < baked.report.quads_full, "{name}: base {}", baked.report.quads_base);
        levels += check_exact(name, &m0, &baked, &log, opts.tolerance_rel_mu, 1);
    }
    assert!(levels > 1000, "only {levels} levels compared");
}

/// Jumps between levels in an order that mixes replays of visited levels with first visits
/// (which check records and need the reader's corner lists up to date after replays): every
/// level reached equals the same level refined from the base in one go.
#[test]
fn random_walks_between_levels_equal_direct_refinement() {
    for (name, m0) in fixtures() {
        let opts = BakeOptions { chunk_records: 64, ..BakeOptions::default() };
        let bytes = bake(&m0, None, &opts, None).unwrap().bytes;
        let mut lod = Lod::from_bytes(bytes.clone()).unwrap();
        let (base, full) = (lod.base_quads(), lod.full_quads());
        let mut direct = std::collections::HashMap::new();
        let mut seed = 0x9e37_79b9_7f4a_7c15u64 ^ name.len() as u64;
        let mut frontier = base;
        for i in 0..120 {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            let r = (seed >> 33) as usize;
            let n = if i % 3 == 0 {
                // a little past the finest level visited so far
                (frontier + 1 + r % 7).min(full)
            } else {
                base + r % (frontier - base + 1)
            };
            frontier = frontier.max(n);
            lod.set_quad_count(n).unwrap_or_else(|e| panic!("{name}: to {n}: {e}"));
            let want = direct.entry(n).or_insert_with(|| {
                let mut d = Lod::from_bytes(bytes.clone()).unwrap();
                d.set_quad_count(n).unwrap();
                (d.quads().to_vec(), d.positions_raw().to_vec())
            });
            assert_eq!(lod.quads(), &want.0[..], "{name}: level {n} (step {i}) quads");
            assert_eq!(lod.positions_raw(), &want.1[..], "{name}: level {n} (step {i}) positions");
        }
        lod.set_quad_count(full).unwrap();
        lod.set_quad_count(base).unwrap();
        lod.set_quad_count(full).unwrap();
    }
}

#[test]
fn bake_is_deterministic_and_base_quads_is_honoured() {
    let m0 = common::wavy(14, 0.5);
    let opts = BakeOptions { base_quads: Some(40), ..BakeOptions::default() };
    let a = bake(&m0, None, &opts, None).unwrap();
    let b = bake(&m0, None, &opts, None).unwrap();
    assert_eq!(a.bytes, b.bytes);
    // one thread (the passes in turn) and three (the first pass, the normals and the error
    // samples on threads of their own): the same bytes
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let c = pool.install(|| bake(&m0, None, &opts, None).unwrap());
        assert!(c.bytes == a.bytes, "{threads} threads");
    }
    assert!((38..=40).contains(&a.report.quads_base), "{}", a.report.quads_base);
    let lod = Lod::from_bytes(a.bytes).unwrap();
    assert_eq!(lod.base_quads(), a.report.quads_base);
}

#[test]
fn tolerance_bounds_the_deviation_and_trades_size() {
    let m0 = common::wavy(20, 0.6);
    let mut last = usize::MAX;
    let mut seen = 0;
    for tol in [0.05, 0.2, 0.8] {
        let opts = BakeOptions { tolerance_rel_mu: tol, ..BakeOptions::default() };
        let (baked, log) = bake_logged(&m0, &opts);
        assert!(
            baked.report.max_deviation_rel_mu <= tol.max(0.5) + 0.05,
            "tol {tol}: {}",
            baked.report.max_deviation_rel_mu
        );
        assert!(
            baked.report.file_bytes <= last,
            "tol {tol}: {} bytes, larger than at a smaller tolerance",
            baked.report.file_bytes
        );
        last = baked.report.file_bytes;
        seen += check_exact("wavy", &m0, &baked, &log, tol, 7);
    }
    assert!(seen > 100, "{seen}");
}

#[test]
fn stream_in_pieces_matches_from_bytes() {
    let m0 = common::torus(20, 8);
    let opts = BakeOptions { chunk_records: 40, ..BakeOptions::default() };
    let baked = bake(&m0, None, &opts, None).unwrap();
    let mut whole = Lod::from_bytes(baked.bytes.clone()).unwrap();
    whole.set_quad_count(whole.full_quads()).unwrap();
    let mut cases = 0;
    for piece in [1usize, 7, 100, 1000, baked.bytes.len()] {
        let mut s = LodStream::new();
        let mut base_seen_at = None;
        let mut avail = 0;
        for (i, p) in baked.bytes.chunks(piece).enumerate() {
            let a = s.push(p).unwrap();
            assert!(a >= avail, "available quads went down");
            avail = a;
            if base_seen_at.is_none() && s.lod().is_some() {
                base_seen_at = Some(i * piece);
                let l = s.lod().unwrap();
                assert!(l.quad_count() >= l.base_quads() && l.quad_count() == l.available_quads());
            }
        }
        assert!(base_seen_at.unwrap() < baked.bytes.len() / 2 || piece >= baked.bytes.len());
        let lod = s.finish().unwrap();
        assert_eq!(lod.quads(), whole.quads());
        assert_eq!(lod.positions_raw(), whole.positions_raw());
        cases += 1;
    }
    assert_eq!(cases, 5);
}

#[test]
fn level_for_error_is_monotone_and_triangles_use_the_shorter_diagonal() {
    let m0 = common::cube(6, true);
    let baked = bake(&m0, None, &BakeOptions::default(), None).unwrap();
    let mut lod = Lod::from_bytes(baked.bytes).unwrap();
    let levels = lod.levels().to_vec();
    assert!(levels.len() >= 3, "{levels:?}");
    assert_eq!(lod.level_for_error(0.0), lod.full_quads());
    assert_eq!(lod.level_for_error(f32::MAX), lod.base_quads());
    let mut prev = usize::MAX;
    for k in 0..20 {
        let e = levels[0].1 * k as f32 / 20.0;
        let n = lod.level_for_error(e);
        assert!(n <= prev);
        assert!(lod.error_at(n) <= e);
        prev = n;
    }
    lod.set_quad_count(50).unwrap();
    let tris = lod.triangles();
    assert_eq!(tris.len(), 100);
    let p = lod.positions_raw();
    let d2 = |a: u32, b: u32| (0..3).map(|i| (p[a as usize][i] as i64 - p[b as usize][i] as i64).pow(2)).sum::<i64>();
    for (f, q) in lod.quads().iter().enumerate() {
        let t = tris[2 * f];
        let diag = if d2(q[0], q[2]) <= d2(q[1], q[3]) { (q[0], q[2]) } else { (q[1], q[3]) };
        assert!(t.contains(&diag.0) && t.contains(&diag.1), "quad {f}");
    }
    let ch = lod.take_changes();
    assert_eq!(ch.faces, 0..50);
    lod.set_quad_count(52).unwrap();
    let ch = lod.take_changes();
    assert!(ch.faces.end == 52 && ch.faces.contains(&51), "{ch:?}");
    assert!(lod.take_changes().vertices.is_empty());
}

#[test]
fn open_maps_the_file() {
    let m0 = common::grid(8, 8);
    let dir = std::env::temp_dir().join(format!("qlod-open-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("grid.qlod");
    let report = quadlod::format::bake_to_file(&path, &m0, None, &BakeOptions::default(), None).unwrap();
    let mut lod = Lod::open(&path).unwrap();
    assert_eq!(std::fs::metadata(&path).unwrap().len() as usize, report.file_bytes);
    lod.set_quad_count(64).unwrap();
    assert_eq!(lod.to_quad_mesh().unwrap().quad_count(), 64);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `m` with every vertex moved by up to `amp` times the mean edge length, reproducibly.
fn jittered(m: &QuadMesh, amp: f64, seed: u64) -> QuadMesh {
    let edge: f64 = {
        let (mut sum, mut n) = (0.0, 0);
        for q in m.faces() {
            for i in 0..4 {
                sum += m.position(q[i]).distance(m.position(q[(i + 1) % 4]));
                n += 1;
            }
        }
        sum / n.max(1) as f64
    };
    let mut h = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut r = move || {
        h ^= h << 13;
        h ^= h >> 7;
        h ^= h << 17;
        (h % 2001) as f64 / 1000.0 - 1.0
    };
    let p: Vec<glam::DVec3> =
        m.positions().iter().map(|&p| p + glam::DVec3::new(r(), r(), r()) * (amp * edge)).collect();
    QuadMesh::from_faces(p, &m.faces().collect::<Vec<_>>()).unwrap()
}

fn random_mesh(kind: u8, a: u32, b: u32) -> QuadMesh {
    match kind % 8 {
        0 => common::grid(a + 1, b + 1),
        1 => common::grid_with_hole(2 * a.max(2) + 2, 2),
        2 => common::torus(a.max(3) + 3, b.max(3)),
        3 => common::cylinder(a.max(3), b.max(1)),
        4 => common::cube(a.clamp(1, 5), true),
        5 => common::cube(a.clamp(1, 5), false),
        6 => common::wavy(a + 3, 0.5),
        _ => common::pillow(a.clamp(2, 6)),
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 64, ..Default::default() })]

    /// Random small quad meshes and bake options: every level exact both ways.
    #[test]
    fn random_meshes_and_options_are_exact_at_every_level(
        kind in 0u8..8,
        a in 1u32..12,
        b in 1u32..10,
        amp in 0.0f64..0.2,
        seed in proptest::prelude::any::<u64>(),
        tol in 0.02f64..1.5,
        bits in 8u8..=24,
        chunk in 1u32..200,
        base in proptest::option::of(1usize..60),
    ) {
        let m0 = jittered(&random_mesh(kind, a, b), amp, seed);
        let opts = BakeOptions {
            tolerance_rel_mu: tol,
            bits_per_axis: bits,
            chunk_records: chunk,
            base_quads: base,
            zstd_level: 3,
            ..BakeOptions::default()
        };
        let (baked, log) = bake_logged(&m0, &opts);
        let levels = check_exact("random", &m0, &baked, &log, tol, 1);
        proptest::prop_assert_eq!(levels, baked.report.quads_full - baked.report.quads_base + 1);
    }
}

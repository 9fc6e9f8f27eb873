//! The `.qlod` format: bake, then read back at every level both ways; exactness against the
//! simplifier's own levels; hostile files; streaming in pieces.

use crate::common;
use quadlod::format::{bake, bake_observed, BakeOptions, Baked};
use quadlod::lod::{Lod, LodStream};
use quadlod::oplog::{FaceState, OpLog, Record};
use quadlod::QuadMesh;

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

/// The exactness claims of issue 5 for one mesh, at every level (`every == 1`) or every
/// `every`-th level plus base and full:
/// - coarsening from the full level to n and refining from the base to n agree bit for bit;
/// - the faces of level n are the simplifier's faces at n (ids mapped), corners in order;
/// - every position is within the documented bound of the simplifier's position at n;
/// - the full level is M0 on the grid.
///
/// Returns the number of levels compared.
pub fn check_exact(name: &str, m0: &QuadMesh, baked: &Baked, log: &OpLog, tol: f64, every: usize) -> usize {
    let mut lod = Lod::from_bytes(baked.bytes.clone()).unwrap_or_else(|e| panic!("{name}: {e}"));
    let (base, full) = (lod.base_quads(), lod.full_quads());
    assert_eq!(full, m0.quad_count(), "{name}");
    lod.set_quad_count(full).unwrap_or_else(|e| panic!("{name}: refine to full: {e}"));
    let q = *lod.quant();
    // full level = M0 on the grid
    let vo = &baked.vertex_origin;
    let fo = &baked.face_origin;
    for (f, quad) in lod.quads().iter().enumerate() {
        assert_eq!(quad.map(|v| vo[v as usize]), m0.face(fo[f]), "{name}: full face {f}");
    }
    for (v, &p) in lod.positions_raw().iter().enumerate() {
        assert_eq!(p, q.quantize(m0.position(vo[v])), "{name}: full vertex {v}");
    }
    // the simplifier's levels, replayed from the log in coarsening order
    let area: f64 = {
        let t = m0.triangulate_shorter_diagonal();
        t.iter()
            .map(|t| {
                0.5 * (m0.position(t[1]) - m0.position(t[0])).cross(m0.position(t[2]) - m0.position(t[0])).length()
            })
            .sum()
    };
    let area_quads: f64 = (0..m0.quad_count() as u32)
        .map(|f| {
            let [p0, p1, p2, p3] = m0.face_positions(f);
            0.25 * ((p1 - p0).cross(p2 - p0).length()
                + (p2 - p0).cross(p3 - p0).length()
                + (p1 - p0).cross(p3 - p0).length()
                + (p2 - p1).cross(p3 - p1).length())
        })
        .sum();
    let _ = area;
    let mut st = FaceState::from_quad_mesh(m0);
    let mut n = full;
    let mut snapshots: Vec<(usize, Vec<[u32; 4]>, Vec<[i32; 3]>)> = Vec::new();
    let recs = &log.records;
    let mut i = 0;
    let mut compared = 0;
    // records of the log up to the first collapse belong to the first transition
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
        while i < recs.len() && matches!(recs[i], Record::Move(_)) && (n - 1 > base || true) {
            // moves after the last collapse that follow trailing rotations are not part of
            // the base level's connectivity; positions still count (checked below only up to
            // the base, where trailing rotations are excluded)
            st.apply(i, &recs[i]).unwrap();
            i += 1;
        }
        n -= 1;
        lod.set_quad_count(n).unwrap_or_else(|e| panic!("{name}: coarsen to {n}: {e}"));
        if n == base || (full - n) % every == 0 {
            let trailing_rot = n == base && recs[i..].iter().any(|r| matches!(r, Record::Rewrite(_)));
            let mut stb = st.clone();
            if n == base {
                for j in i..recs.len() {
                    if let Record::Move(_) = recs[j] {
                        stb.apply(j, &recs[j]).unwrap();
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

#[test]
fn bake_is_deterministic_and_base_quads_is_honoured() {
    let m0 = common::wavy(14, 0.5);
    let opts = BakeOptions { base_quads: Some(40), ..BakeOptions::default() };
    let a = bake(&m0, None, &opts, None).unwrap();
    let b = bake(&m0, None, &opts, None).unwrap();
    assert_eq!(a.bytes, b.bytes);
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

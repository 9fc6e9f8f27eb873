//! The simplifier on generated shapes: invariants after every operation, topology, targets,
//! determinism, the operation log in both directions; and on the shared Stanford bunny.

use crate::common;
use quadlod::oplog::{FaceState, OpLog};
use quadlod::simplify::{Options, Simplifier, Target};
use quadlod::QuadMesh;

fn fixtures() -> Vec<(&'static str, QuadMesh)> {
    vec![
        ("grid", common::grid(14, 10)),
        ("grid_with_hole", common::grid_with_hole(16, 4)),
        ("torus", common::torus(28, 12)),
        ("cylinder", common::cylinder(16, 10)),
        ("sphere", common::cube(7, true)),
        ("box", common::cube(5, false)),
        ("wavy", common::wavy(18, 0.6)),
    ]
}

fn run(m0: &QuadMesh, target: Target, opts: Options) -> (Simplifier, OpLog) {
    let mut s = Simplifier::new(m0, None, opts).unwrap();
    s.check_every_step(true);
    let mut log = OpLog::default();
    s.run(target, &mut log, None);
    (s, log)
}

#[test]
fn every_operation_keeps_invariants_and_topology_down_to_the_coarsest() {
    let mut ops = 0;
    for (name, m0) in fixtures() {
        let (s, log) = run(&m0, Target::Coarsest, Options::default());
        let out = s.mesh();
        out.check_invariants().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(out.genus(), m0.genus(), "{name}: genus");
        assert_eq!(out.border_loops().len(), m0.border_loops().len(), "{name}: border loops");
        assert_eq!(out.face_components().1, 1, "{name}: components");
        assert!(out.quad_count() * 8 < m0.quad_count(), "{name}: only reached {} quads", out.quad_count());
        ops += log.records.iter().filter(|r| !matches!(r, quadlod::oplog::Record::Move(_))).count();
    }
    assert!(ops > 2000, "only {ops} operations checked");
}

#[test]
fn targets_are_met() {
    let m0 = common::wavy(20, 0.5);
    let (s, _) = run(&m0, Target::Quads(150), Options::default());
    assert!((147..=150).contains(&s.quad_count()), "{}", s.quad_count());
    let (s, _) = run(&m0, Target::Ratio(0.25), Options::default());
    assert!((97..=100).contains(&s.quad_count()), "{}", s.quad_count());
}

#[test]
fn log_replays_backward_to_m0_and_forward_to_the_result() {
    let mut checked = 0;
    for (name, m0) in fixtures() {
        let (s, log) = run(&m0, Target::Ratio(0.2), Options::default());
        let start = FaceState::from_quad_mesh(&m0);
        let mut st = start.clone();
        log.replay_forward(&mut st).unwrap_or_else(|e| panic!("{name}: {e}"));
        let end = st.clone();
        assert_eq!(st.quad_count(), s.quad_count(), "{name}");
        // the replayed live faces and positions are the simplifier's mesh
        let ids = s.vertex_ids();
        let out = s.mesh();
        let live: Vec<[u32; 4]> = (0..st.faces.len()).filter(|&f| st.face_alive[f]).map(|f| st.faces[f]).collect();
        let mine: Vec<[u32; 4]> = out.faces().map(|q| q.map(|v| ids[v as usize])).collect();
        assert_eq!(live, mine, "{name}: faces");
        for (k, &v) in ids.iter().enumerate() {
            assert_eq!(st.positions[v as usize], out.positions()[k], "{name}: vertex {v}");
        }
        log.replay_backward(&mut st).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(st, start, "{name}: back to M0");
        log.replay_forward(&mut st).unwrap();
        assert_eq!(st, end, "{name}: forward again");
        checked += 1;
    }
    assert_eq!(checked, 7);
}

#[test]
fn runs_are_deterministic() {
    let m0 = common::wavy(16, 0.7);
    let (a, la) = run(&m0, Target::Quads(60), Options::default());
    let (b, lb) = run(&m0, Target::Quads(60), Options::default());
    assert_eq!(la, lb);
    assert_eq!(a.mesh(), b.mesh());
}

#[test]
fn pillow_corner_doublets_are_kept_on_request() {
    // Fig. 4: the four corners of a pillow are doublets, a good configuration there.
    let m0 = common::pillow(8);
    let doublets = |m: &QuadMesh| (0..m.vertex_count() as u32).filter(|&v| m.valence(v) == 2).count();
    assert_eq!(doublets(&m0), 4);
    let keep = Options { keep_doublets: true, ..Options::default() };
    let (s, _) = run(&m0, Target::Quads(60), keep);
    assert_eq!(s.report().doublets_removed, 0);
    let out = s.mesh();
    // the four corners survive; kept doublets that the operations create stay as well
    assert!(doublets(&out) >= 4, "the corner doublets did not survive");
    // (they may slide along the seam: smoothing does not hold a doublet at the corner)
    // Without creases, nothing pins the corners and every doublet goes; with the default
    // crease detection the seam's corners are pinned feature corners, and stay doublets.
    let no_creases = Options { crease_angle_deg: None, ..Options::default() };
    let (t, _) = run(&m0, Target::Quads(60), no_creases);
    assert!(t.report().doublets_removed >= 4);
    assert_eq!(doublets(&t.mesh()), 0);
    let (t, _) = run(&m0, Target::Quads(60), Options::default());
    let out = t.mesh();
    // The four corners stay where they were, and a doublet is left only at them: doublet
    // removal never takes a pinned corner (it would move it), and every other doublet goes.
    // (Whether a corner is still a doublet at 60 quads depends on the run: a collapse of a
    // diagonal through the corner gives it the faces of the vertex merged into it.)
    let corners: Vec<u32> = (0..out.vertex_count() as u32)
        .filter(|&v| {
            let p = out.position(v);
            (p.x.abs() - 0.5).abs() < 1e-12 && (p.y.abs() - 0.5).abs() < 1e-12 && p.z == 0.0
        })
        .collect();
    assert_eq!(corners.len(), 4, "a pinned corner moved or went");
    let left: Vec<u32> = (0..out.vertex_count() as u32).filter(|&v| out.valence(v) == 2).collect();
    assert!(left.iter().all(|v| corners.contains(v)), "doublets {left:?} away from the corners {corners:?}");
}

#[test]
fn border_corners_stay_and_border_stays_on_the_border() {
    let m0 = common::grid(20, 12);
    let (s, _) = run(&m0, Target::Quads(40), Options::default());
    let out = s.mesh();
    for c in [[0.0, 0.0], [20.0, 0.0], [20.0, 12.0], [0.0, 12.0]] {
        assert!(out.positions().iter().any(|p| p.x == c[0] && p.y == c[1]), "corner {c:?} moved");
    }
    for v in 0..out.vertex_count() as u32 {
        let p = out.position(v);
        if out.is_border_vertex(v) {
            let on = p.x.abs() < 1e-9 || p.y.abs() < 1e-9 || (p.x - 20.0).abs() < 1e-9 || (p.y - 12.0).abs() < 1e-9;
            assert!(on, "border vertex {v} at {p} left the border");
        }
        assert!(p.z.abs() < 1e-12, "vertex {v} left the plane");
    }
}

/// The bunny's five holes are shorter than one edge at 40 quads: their border vertices slide
/// along them toward the pinned corners, but never onto them (a zero-length edge would make
/// a degenerate quad; this happened before the guard of `MIN_EDGE_REL_MU`).
#[test]
fn bunny_at_40_quads_has_no_degenerate_edge() {
    let Some((_, tri, m0)) = common::shared_tri_quads("bunny.obj") else { return };
    let mut s = Simplifier::new(&m0, Some(&tri), Options::default()).unwrap();
    s.run(Target::Quads(40), &mut quadlod::oplog::NullSink, None);
    let out = s.mesh();
    let mu = quadlod::metrics::mesh_stats(&out.to_poly()).unwrap().homeometry.mu.unwrap();
    for f in 0..out.quad_count() as u32 {
        let p = out.face_positions(f);
        for i in 0..4 {
            let d = p[i].distance(p[(i + 1) % 4]);
            assert!(d > 0.02 * mu, "face {f} has an edge of {d} (mu {mu})");
        }
    }
}

#[test]
fn bunny_meets_the_paper_at_5k_quads() {
    let Some((_, tri, m0)) = common::shared_tri_quads("bunny.obj") else { return };
    let mut s = Simplifier::new(&m0, Some(&tri), Options::default()).unwrap();
    s.run(Target::Quads(5000), &mut quadlod::oplog::NullSink, None);
    let out = s.mesh();
    let st = quadlod::metrics::mesh_stats(&out.to_poly()).unwrap();
    assert_eq!(out.genus(), 0);
    assert_eq!(out.border_loops().len(), 5);
    // the paper's Table 1 row for the bunny at 5K: 68% regular, homeometry 0.65 / 2.8 / 0.18
    let reg = st.valence.regular_interior_pct.unwrap();
    let h = st.homeometry.all.unwrap();
    assert!(reg > 68.0, "{reg}");
    assert!(h.min > 0.65 && h.max < 2.8 && h.std < 0.18, "{h:?}");
}

#[test]
fn over_relaxed_smoothing_needs_fewer_updates_for_the_same_quality() {
    // The default (relaxation 1.6, spread threshold 0.03) against the full step with the
    // finer threshold that gives the same quality: see `Options::relaxation`.
    let plain = Options { relaxation: 1.0, spread_threshold_rel_mu: 0.015, ..Options::default() };
    let (mut upd, mut reg, mut std) = ([0u64; 2], [0.0; 2], [0.0; 2]);
    for m0 in [common::wavy(24, 0.6), common::torus(40, 16), common::cube(10, true)] {
        for (i, opts) in [plain.clone(), Options::default()].into_iter().enumerate() {
            let (s, _) = run(&m0, Target::Ratio(0.2), opts);
            let st = quadlod::metrics::mesh_stats(&s.mesh().to_poly()).unwrap();
            upd[i] += s.report().smoothing_updates;
            reg[i] += st.valence.regular_interior_pct.unwrap();
            std[i] += st.homeometry.all.unwrap().std;
        }
    }
    assert!((upd[1] as f64) < 0.85 * upd[0] as f64, "updates {upd:?}");
    assert!(reg[1] > reg[0] - 3.0 * 3.0, "regular % (sum of three) {reg:?}");
    assert!(std[1] < std[0] + 3.0 * 0.01, "homeometry std (sum of three) {std:?}");
}

/// The valence term of the edge rotations' profit (`Options::valence_weight`): on shapes
/// without feature lines it gives more regular vertices with homeometry at most a little
/// worse (0.005 std per shape allowed), and the invariants hold after
/// every operation; 0 is the paper's rule.
#[test]
fn rotations_for_valence_make_more_vertices_regular() {
    let paper = Options { valence_weight: 0.0, ..Options::default() };
    let (mut reg, mut std, mut rot) = ([0.0; 2], [0.0; 2], [0usize; 2]);
    // (`common::wavy` and the torus and tube have no sharp creases: no feature lines)
    for m0 in [common::wavy(24, 0.6), common::torus(40, 16), common::cylinder(24, 16)] {
        for (i, opts) in [paper.clone(), Options::default()].into_iter().enumerate() {
            let (s, log) = run(&m0, Target::Ratio(0.25), opts);
            let out = s.mesh();
            assert_eq!((out.genus(), out.border_loops().len()), (m0.genus(), m0.border_loops().len()));
            let (start, mut st) = (FaceState::from_quad_mesh(&m0), FaceState::from_quad_mesh(&m0));
            log.replay_forward(&mut st).unwrap();
            log.replay_backward(&mut st).unwrap();
            assert_eq!(st, start, "the log undoes the run");
            let st = quadlod::metrics::mesh_stats(&out.to_poly()).unwrap();
            reg[i] += st.valence.regular_interior_pct.unwrap();
            std[i] += st.homeometry.all.unwrap().std;
            rot[i] += s.report().edge_rotations;
        }
    }
    assert!(rot[1] > rot[0], "rotations {rot:?}");
    assert!(reg[1] > reg[0] + 3.0 * 3.0, "regular % (sum of three) {reg:?}");
    assert!(std[1] < std[0] + 3.0 * 0.005, "homeometry std (sum of three) {std:?}");
}

/// On the bunny at 3K quads the valence term makes the mesh far more regular than the
/// paper's rule (66.9%) and lowers the homeometry deviation (0.122).
#[test]
fn bunny_at_3k_is_four_fifths_regular() {
    let Some((_, tri, m0)) = common::shared_tri_quads("bunny.obj") else { return };
    let mut s = Simplifier::new(&m0, Some(&tri), Options::default()).unwrap();
    s.run(Target::Quads(3000), &mut quadlod::oplog::NullSink, None);
    let st = quadlod::metrics::mesh_stats(&s.mesh().to_poly()).unwrap();
    let reg = st.valence.regular_interior_pct.unwrap();
    let h = st.homeometry.all.unwrap();
    assert!(reg > 77.0, "{reg}");
    assert!(h.min > 0.6 && h.max < 2.45 && h.std < 0.11, "{h:?}");
}

/// Spot's control cage (a mixed mesh, converted with its quads kept) down to 62 and 26
/// quads, checked after every operation: among them that no edge has come to length 0.
/// A vertex sliding along a crease used to stop exactly on the crease's corner, where
/// another vertex is pinned, and a later collapse joined the two (homeometry min 0).
#[test]
fn lines_keep_their_vertices_off_the_corners() {
    let Some((_, tri, m0)) = common::shared_tri_quads("spot_control.obj") else { return };
    for n in [62, 26] {
        let mut s = Simplifier::new(&m0, Some(&tri), Options::default()).unwrap();
        s.check_every_step(true);
        s.run(Target::Quads(n), &mut quadlod::oplog::NullSink, None);
        let h = quadlod::metrics::mesh_stats(&s.mesh().to_poly()).unwrap().homeometry.all.unwrap();
        assert!(h.min > 0.2, "{n} quads: {h:?}");
    }
}

/// Border vertices with three or more faces are removed by rotations and a collapse
/// (`Simplifier::try_border_vertex`): beetle calls it over a hundred times on the way to 1/10
/// of its quads, woody a few; every step keeps the invariants, the topology holds to the
/// coarsest level, and the log replays back to M0 exactly.
#[test]
fn small_shared_meshes_with_borders_keep_invariants_at_every_step() {
    for name in ["beetle.obj", "woody.obj"] {
        let Some((_, tri, m0)) = common::shared_tri_quads(name) else { return };
        let mut s = Simplifier::new(&m0, Some(&tri), Options::default()).unwrap();
        s.check_every_step(true);
        let mut log = quadlod::oplog::OpLog::default();
        s.run(Target::Coarsest, &mut log, None);
        let out = s.mesh();
        out.assert_invariants();
        assert_eq!(out.genus(), m0.genus(), "{name}: genus");
        assert_eq!(out.border_loops().len(), m0.border_loops().len(), "{name}: border loops");
        assert!(out.quad_count() * 4 < m0.quad_count(), "{name}: only reached {} quads", out.quad_count());
        let mut st = quadlod::oplog::FaceState::from_quad_mesh(&m0);
        log.replay_forward(&mut st).unwrap();
        assert_eq!(st.quad_count(), out.quad_count(), "{name}");
        log.replay_backward(&mut st).unwrap();
        assert_eq!(st, quadlod::oplog::FaceState::from_quad_mesh(&m0), "{name}: replay back to M0");
    }
}

#[test]
fn smoothing_options_out_of_range_are_errors() {
    let m0 = common::grid(6, 6);
    for opts in [
        Options { relaxation: 2.0, ..Options::default() },
        Options { relaxation: 0.0, ..Options::default() },
        Options { spread_threshold_rel_mu: -0.1, ..Options::default() },
        Options { spread_threshold_rel_mu: f64::NAN, ..Options::default() },
        Options { valence_weight: -0.1, ..Options::default() },
        Options { valence_weight: f64::NAN, ..Options::default() },
        Options { valence_weight: 11.0, ..Options::default() },
    ] {
        let e = Simplifier::new(&m0, None, opts).err().expect("an error");
        assert!(matches!(e, quadlod::simplify::SimplifyError::BadOption { .. }), "{e}");
    }
}

/// `simplify --valence-weight`: out of [0, 10] (or not a number) is a usage error that names
/// the option and writes nothing; 0 (the paper's rule) and the default both run.
#[test]
fn valence_weight_option_is_checked() {
    let dir = common::TempDir::new("valence-weight");
    let mesh = dir.path("torus.obj");
    let t = common::torus(16, 8);
    quadlod::io::write_mesh(&mesh, &t.to_poly(), &Default::default()).unwrap();
    let out = dir.path("out.obj");
    let run = |w: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_quadlod"))
            .args(["-q", "simplify"])
            .arg(&mesh)
            .args(["--quads", "40"])
            .args(w)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    for bad in ["-1", "10.5", "nan"] {
        let (code, err) = run(&["--valence-weight", bad]);
        assert_ne!(code, Some(0), "{bad}: {err}");
        assert!(err.contains("--valence-weight"), "{bad}: {err}");
        assert!(!out.exists(), "{bad} wrote an output");
    }
    for ok in [&["--valence-weight", "0"][..], &[]] {
        let (code, err) = run(ok);
        assert_eq!(code, Some(0), "{ok:?}: {err}");
        std::fs::remove_file(&out).unwrap();
    }
}

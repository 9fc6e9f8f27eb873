//! Property test of the six operations (issue 4): random sequences of legal operations on
//! random quad meshes keep every invariant, and the log of their records replays exactly
//! backwards to the start and forwards again to the end.

use super::diagonal_collapse::{check_collapse_diagonal, collapse_diagonal};
use super::doublet::{check_remove_doublet, is_doublet, remove_doublet};
use super::edge_collapse::{begin_collapse_edge, check_collapse_edge};
use super::edge_rotate::{check_rotate_edge, rotate_edge};
use super::singlet::{check_remove_singlet, remove_singlet};
use super::testutil::cube_n;
use super::vertex_rotate::{check_rotate_vertex, rotate_vertex};
use crate::mesh::QuadMesh;
use crate::oplog::{FaceState, OpLog, OpSink, Record, Spin};
use crate::simplify::work::WorkMesh;
use proptest::prelude::*;

/// The state a log replays on, read off the working mesh (slots are `M0` ids).
fn state_of(m: &WorkMesh, like: &FaceState) -> FaceState {
    let mut s = like.clone();
    for f in 0..m.face_slots() as u32 {
        s.face_alive[f as usize] = m.face_alive(f);
        if m.face_alive(f) {
            s.faces[f as usize] = m.quad(f);
        }
    }
    for v in 0..m.vertex_slots() as u32 {
        s.vertex_alive[v as usize] = m.vertex_alive(v);
        if m.vertex_alive(v) {
            s.positions[v as usize] = m.pos[v as usize];
        }
    }
    s
}

/// Live parts only: dead slots keep whatever they last held.
fn same_live(a: &FaceState, b: &FaceState) -> bool {
    a.face_alive == b.face_alive
        && a.vertex_alive == b.vertex_alive
        && (0..a.faces.len()).all(|f| !a.face_alive[f] || a.faces[f] == b.faces[f])
        && (0..a.positions.len()).all(|v| !a.vertex_alive[v] || a.positions[v] == b.positions[v])
}

fn mesh(kind: u8, n: u32) -> QuadMesh {
    match kind % 3 {
        0 => super::super::work::tests::grid(n + 2, n + 3),
        1 => cube_n(n.clamp(2, 5)),
        _ => {
            // a grid with its left and right sides glued: a cylinder (two border loops)
            let (w, h) = (n + 4, n + 2);
            let mut p = Vec::new();
            for j in 0..=h {
                for i in 0..w {
                    let a = i as f64 / w as f64 * std::f64::consts::TAU;
                    p.push(glam::DVec3::new(a.cos(), a.sin(), j as f64 * 0.7));
                }
            }
            let id = |i: u32, j: u32| j * w + i % w;
            let f: Vec<[u32; 4]> = (0..h)
                .flat_map(|j| (0..w).map(move |i| [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]))
                .collect();
            QuadMesh::from_faces(p, &f).unwrap()
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn random_operations_keep_invariants_and_the_log_undoes_them(
        kind in 0u8..3,
        n in 1u32..5,
        ops in proptest::collection::vec((0u8..7, any::<u32>(), any::<bool>()), 1..60),
    ) {
        let m0 = mesh(kind, n);
        let mut m = WorkMesh::from_quad_mesh(&m0);
        let start = FaceState::from_quad_mesh(&m0);
        let mut log = OpLog::default();
        let mut applied = 0;
        for (op, pick, flag) in ops {
            let (nh, nf, nv) = (4 * m.face_slots() as u32, m.face_slots() as u32, m.vertex_slots() as u32);
            let spin = if flag { Spin::Ccw } else { Spin::Cw };
            let rec: Vec<Record> = match op {
                0 => {
                    let h = pick % nh;
                    if !m.face_alive(h / 4) { continue }
                    let Ok(p) = check_collapse_diagonal(&m, h) else { continue };
                    let to = (m.pos[p.keep as usize] + m.pos[p.gone as usize]) * 0.5;
                    vec![Record::Collapse(collapse_diagonal(&mut m, &p, to))]
                }
                1 => {
                    let h = pick % nh;
                    if !m.face_alive(h / 4) || m.twin(h) == crate::mesh::INVALID { continue }
                    let Ok(rot) = check_collapse_edge(&m, h) else { continue };
                    let Ok((rw, plan)) = begin_collapse_edge(&mut m, h, &rot, |_, _| Ok(())) else { continue };
                    let to = m.pos[plan.keep as usize];
                    vec![Record::Rewrite(rw), Record::Collapse(collapse_diagonal(&mut m, &plan, to))]
                }
                2 => {
                    let h = pick % nh;
                    if !m.face_alive(h / 4) { continue }
                    let Ok(p) = check_rotate_edge(&m, h, spin) else { continue };
                    vec![Record::Rewrite(rotate_edge(&mut m, &p))]
                }
                3 => {
                    let v = pick % nv;
                    if !m.vertex_alive(v) { continue }
                    let Ok(p) = check_rotate_vertex(&m, v, flag) else { continue };
                    vec![Record::Rewrite(rotate_vertex(&mut m, &p))]
                }
                4 => {
                    let v = pick % nv;
                    if !m.vertex_alive(v) || !is_doublet(&m, v) { continue }
                    let Ok(p) = check_remove_doublet(&m, v) else { continue };
                    vec![Record::Collapse(remove_doublet(&mut m, &p))]
                }
                5 => {
                    let f = pick % nf;
                    let Ok(p) = check_remove_singlet(&m, f) else { continue };
                    vec![Record::Collapse(remove_singlet(&mut m, &p))]
                }
                _ => {
                    // a smoothing move of one vertex
                    let v = pick % nv;
                    if !m.vertex_alive(v) { continue }
                    let from = m.pos[v as usize];
                    let to = from + glam::DVec3::new(0.01, -0.02, 0.005) * f64::from(pick % 7);
                    m.pos[v as usize] = to;
                    vec![Record::Move(crate::oplog::Move { vertex: v, from, to })]
                }
            };
            // doublets may appear (the driver removes them next); everything else must hold
            if let Err(e) = m.check(true) {
                return Err(TestCaseError::fail(format!("after op {op}: {e}")));
            }
            for r in &rec {
                log.record(r);
            }
            applied += 1;
        }
        let end = state_of(&m, &start);
        let mut st = start.clone();
        log.replay_forward(&mut st).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(same_live(&st, &end), "forward replay differs from the mesh after {} ops", applied);
        log.replay_backward(&mut st).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(same_live(&st, &start), "backward replay does not reach M0");
        // and the working mesh itself is still a valid quad mesh with the input's topology
        let (q, _) = m.to_quad_mesh().map_err(|e| TestCaseError::fail(e.to_string()))?;
        q.assert_invariants();
        prop_assert_eq!(q.euler_characteristic(), m0.euler_characteristic());
        prop_assert_eq!(q.border_loops().len(), m0.border_loops().len());
    }
}

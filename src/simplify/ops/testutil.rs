//! Hand-built configurations for the operation tests.

use super::super::work::WorkMesh;
use crate::mesh::QuadMesh;
use glam::DVec3;

/// A grid of `n` x `m` unit quads.
pub(crate) fn work_grid(n: u32, m: u32) -> WorkMesh {
    WorkMesh::from_quad_mesh(&super::super::work::tests::grid(n, m))
}

/// A mesh from faces with vertices placed on a circle (for pure connectivity tests).
pub(crate) fn work_from(faces: &[[u32; 4]], nv: u32) -> WorkMesh {
    let p = (0..nv)
        .map(|i| {
            let t = i as f64 * std::f64::consts::TAU / nv as f64;
            DVec3::new(t.cos(), t.sin(), (i % 3) as f64 * 0.1)
        })
        .collect();
    WorkMesh::from_quad_mesh(&QuadMesh::from_faces(p, faces).expect("test mesh is valid"))
}

/// The unit cube, 6 outward quads.
pub(crate) fn cube() -> QuadMesh {
    let p = (0..8).map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64)).collect();
    let f = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    QuadMesh::from_faces(p, &f).expect("cube is valid")
}

/// The unit cube as a working mesh.
pub(crate) fn work_cube() -> WorkMesh {
    WorkMesh::from_quad_mesh(&cube())
}

/// The half-edge of face `f` that leaves vertex `v`.
pub(crate) fn he_from(m: &WorkMesh, f: u32, v: u32) -> u32 {
    (4 * f..4 * f + 4).find(|&h| m.origin(h) == v).expect("vertex is a corner of the face")
}

/// The cube with each face split into `n` x `n` quads (corners valence 3, the rest 4).
pub(crate) fn cube_n(n: u32) -> QuadMesh {
    use std::collections::HashMap;
    let mut idx: HashMap<[i64; 3], u32> = HashMap::new();
    let mut p = Vec::new();
    let mut faces = Vec::new();
    // each side: origin corner, two axis directions (right-handed so normals point out)
    let sides: [([i64; 3], [i64; 3], [i64; 3]); 6] = [
        ([0, 0, 0], [0, 1, 0], [1, 0, 0]),
        ([0, 0, 1], [1, 0, 0], [0, 1, 0]),
        ([0, 0, 0], [1, 0, 0], [0, 0, 1]),
        ([0, 1, 0], [0, 0, 1], [1, 0, 0]),
        ([0, 0, 0], [0, 0, 1], [0, 1, 0]),
        ([1, 0, 0], [0, 1, 0], [0, 0, 1]),
    ];
    let n = n as i64;
    for (o, u, v) in sides {
        let mut id = |i: i64, j: i64| {
            let k = [0, 1, 2].map(|a| o[a] * n + u[a] * i + v[a] * j);
            *idx.entry(k).or_insert_with(|| {
                p.push(DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64) / n as f64);
                (p.len() - 1) as u32
            })
        };
        for j in 0..n {
            for i in 0..n {
                faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    }
    QuadMesh::from_faces(p, &faces).expect("subdivided cube is valid")
}

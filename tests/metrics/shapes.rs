//! Generated meshes with known metrics. All are consistently oriented (outward for closed
//! ones); `tests` below checks that.

use glam::DVec3;
use quadlod::PolyMesh;
use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

/// `nx × ny` cells of size `sx × sy` in the plane z = 0.
pub fn grid(nx: u32, ny: u32, sx: f64, sy: f64) -> PolyMesh {
    grid_where(nx, ny, sx, sy, |_, _| true)
}

/// Like [`grid`], keeping only the cells `(i, j)` where `keep` holds (vertices stay).
pub fn grid_where(nx: u32, ny: u32, sx: f64, sy: f64, keep: impl Fn(u32, u32) -> bool) -> PolyMesh {
    let mut p = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            p.push(DVec3::new(i as f64 * sx, j as f64 * sy, 0.0));
        }
    }
    let mut f = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            if keep(i, j) {
                let a = j * (nx + 1) + i;
                f.push(vec![a, a + 1, a + nx + 2, a + nx + 1]);
            }
        }
    }
    PolyMesh::from_faces(p, &f)
}

/// The unit cube `[0, 1]³` with every side cut into `n × n` quads (shared vertices).
pub fn cube(n: u32) -> PolyMesh {
    cube_where(n, |_, _, _| true)
}

/// Like [`cube`], keeping only the quads `(side, i, j)` where `keep` holds; sides are
/// numbered `2 * axis + (0 for the low side, 1 for the high side)`.
pub fn cube_where(n: u32, keep: impl Fn(u32, u32, u32) -> bool) -> PolyMesh {
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    let mut p = Vec::new();
    let mut vid = |c: [u32; 3], p: &mut Vec<DVec3>| {
        *index.entry(c).or_insert_with(|| {
            p.push(DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) / n as f64);
            p.len() as u32 - 1
        })
    };
    let mut faces = Vec::new();
    for axis in 0..3usize {
        for high in [false, true] {
            // (u, v) with e_u × e_v = +e_axis on the high side, swapped on the low side
            let (mut u, mut v) = ((axis + 1) % 3, (axis + 2) % 3);
            if !high {
                std::mem::swap(&mut u, &mut v);
            }
            let side = 2 * axis as u32 + u32::from(high);
            for j in 0..n {
                for i in 0..n {
                    if !keep(side, i, j) {
                        continue;
                    }
                    let corner = |di: u32, dj: u32| {
                        let mut c = [0u32; 3];
                        c[axis] = if high { n } else { 0 };
                        c[u] = i + di;
                        c[v] = j + dj;
                        c
                    };
                    let q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                    faces.push(q.map(|c| vid(c, &mut p)).to_vec());
                }
            }
        }
    }
    PolyMesh::from_faces(p, &faces)
}

/// A UV sphere of radius 1: `nu` segments, `nv` stacks; quads, and triangle fans at the
/// poles.
pub fn uv_sphere(nu: u32, nv: u32) -> PolyMesh {
    let mut p = vec![DVec3::Z];
    for j in 1..nv {
        let t = PI * j as f64 / nv as f64;
        for i in 0..nu {
            let f = TAU * i as f64 / nu as f64;
            p.push(DVec3::new(t.sin() * f.cos(), t.sin() * f.sin(), t.cos()));
        }
    }
    p.push(-DVec3::Z);
    let south = p.len() as u32 - 1;
    let ring = |j: u32, i: u32| 1 + (j - 1) * nu + i % nu;
    let mut f = Vec::new();
    for i in 0..nu {
        f.push(vec![0, ring(1, i), ring(1, i + 1)]);
    }
    for j in 1..nv - 1 {
        for i in 0..nu {
            f.push(vec![ring(j, i), ring(j + 1, i), ring(j + 1, i + 1), ring(j, i + 1)]);
        }
    }
    for i in 0..nu {
        f.push(vec![ring(nv - 1, i), south, ring(nv - 1, i + 1)]);
    }
    PolyMesh::from_faces(p, &f)
}

/// A torus (major radius `r0`, minor `r1`) of `nu × nv` quads.
pub fn torus(nu: u32, nv: u32, r0: f64, r1: f64) -> PolyMesh {
    let mut p = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            let (u, v) = (TAU * i as f64 / nu as f64, TAU * j as f64 / nv as f64);
            p.push(DVec3::new((r0 + r1 * v.cos()) * u.cos(), (r0 + r1 * v.cos()) * u.sin(), r1 * v.sin()));
        }
    }
    let id = |i: u32, j: u32| (j % nv) * nu + i % nu;
    let mut f = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            f.push(vec![id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    PolyMesh::from_faces(p, &f)
}

/// An open prism of `n` planar quad sides inscribed in the unit cylinder, `z ∈ [0, h]` cut
/// into `nz` rows; vertices at angles `2πk/n`.
pub fn prism(n: u32, h: f64, nz: u32) -> PolyMesh {
    let mut p = Vec::new();
    for j in 0..=nz {
        for i in 0..n {
            let a = TAU * i as f64 / n as f64;
            p.push(DVec3::new(a.cos(), a.sin(), h * j as f64 / nz as f64));
        }
    }
    let id = |i: u32, j: u32| j * n + i % n;
    let mut f = Vec::new();
    for j in 0..nz {
        for i in 0..n {
            f.push(vec![id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    PolyMesh::from_faces(p, &f)
}

/// The regular octahedron with vertices `±e_i`.
pub fn octahedron() -> PolyMesh {
    let p = vec![DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z];
    let mut f = Vec::new();
    for (x, y, z) in [(0u32, 2u32, 4u32), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)] {
        f.push(vec![x, y, z]);
    }
    PolyMesh::from_faces(p, &f)
}

/// An icosahedron subdivided `level` times (4^level · 20 triangles), vertices on the unit
/// sphere (the generator of the quadrangulation tests).
pub fn icosphere(level: u32) -> PolyMesh {
    let (p, t) = crate::quadrangulate::shapes::icosphere_faces(level);
    PolyMesh::from_faces(p, &t)
}

/// Signed volume (positive for a closed, outward-oriented mesh).
pub fn signed_volume(m: &PolyMesh) -> f64 {
    let p = &m.positions;
    m.faces()
        .flat_map(|f| (1..f.len() - 1).map(move |i| [f[0], f[i], f[i + 1]]))
        .map(|[a, b, c]| p[a as usize].dot(p[b as usize].cross(p[c as usize])) / 6.0)
        .sum()
}

/// The mesh with every face reversed.
pub fn reversed(m: &PolyMesh) -> PolyMesh {
    let faces: Vec<Vec<u32>> = m.faces().map(|f| f.iter().rev().copied().collect()).collect();
    PolyMesh::from_faces(m.positions.clone(), &faces)
}

/// Every face split into triangles (fan from the first corner).
pub fn triangulated(m: &PolyMesh) -> PolyMesh {
    let faces: Vec<[u32; 3]> = m.faces().flat_map(|f| (1..f.len() - 1).map(move |i| [f[0], f[i], f[i + 1]])).collect();
    PolyMesh::from_faces(m.positions.clone(), &faces)
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadlod::metrics::mesh_stats;

    #[test]
    fn shapes_are_consistently_oriented_outwards() {
        let closed = [
            ("cube", cube(3)),
            ("sphere", uv_sphere(12, 7)),
            ("torus", torus(16, 8, 1.0, 0.3)),
            ("octahedron", octahedron()),
            ("icosphere", icosphere(2)),
        ];
        for (name, m) in &closed {
            let s = mesh_stats(m).unwrap();
            assert_eq!(s.topology.inconsistently_oriented_edges, 0, "{name}");
            assert!(s.topology.closed && s.topology.manifold, "{name}");
            assert!(signed_volume(m) > 0.0, "{name} is oriented inwards");
        }
        assert_eq!(closed.len(), 5);
        for m in [grid(3, 2, 1.0, 1.0), prism(8, 2.0, 3)] {
            assert_eq!(mesh_stats(&m).unwrap().topology.inconsistently_oriented_edges, 0);
        }
    }
}

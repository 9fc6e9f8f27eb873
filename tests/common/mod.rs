//! Generated fixtures shared by the integration tests.
#![allow(dead_code)]

use glam::DVec3;
use quadlod::QuadMesh;
use std::f64::consts::TAU;

/// An `n` x `m` grid of unit quads in the z = 0 plane (open, one border loop).
pub fn grid(n: u32, m: u32) -> QuadMesh {
    let mut p = Vec::new();
    for j in 0..=m {
        for i in 0..=n {
            p.push(DVec3::new(i as f64, j as f64, 0.0));
        }
    }
    let mut f = Vec::new();
    for j in 0..m {
        for i in 0..n {
            let a = j * (n + 1) + i;
            f.push([a, a + 1, a + n + 2, a + n + 1]);
        }
    }
    QuadMesh::from_faces(p, &f).unwrap()
}

/// A grid with its middle `h` x `h` quads removed (two border loops).
pub fn grid_with_hole(n: u32, h: u32) -> QuadMesh {
    let g = grid(n, n);
    let lo = (n - h) / 2;
    let faces: Vec<[u32; 4]> = g
        .faces()
        .enumerate()
        .filter(|(k, _)| {
            let (i, j) = (*k as u32 % n, *k as u32 / n);
            !(i >= lo && i < lo + h && j >= lo && j < lo + h)
        })
        .map(|(_, q)| q)
        .collect();
    compact(g.positions(), &faces)
}

/// A quad mesh from faces over `positions`, dropping the positions no face uses.
pub fn compact(positions: &[DVec3], faces: &[[u32; 4]]) -> QuadMesh {
    let mut map = vec![u32::MAX; positions.len()];
    let mut p = Vec::new();
    let faces: Vec<[u32; 4]> = faces
        .iter()
        .map(|q| {
            q.map(|v| {
                if map[v as usize] == u32::MAX {
                    map[v as usize] = p.len() as u32;
                    p.push(positions[v as usize]);
                }
                map[v as usize]
            })
        })
        .collect();
    QuadMesh::from_faces(p, &faces).unwrap()
}

/// A torus of `n` x `m` quads (closed, genus 1), radii 3 and 1.
pub fn torus(n: u32, m: u32) -> QuadMesh {
    let mut p = Vec::new();
    for j in 0..m {
        for i in 0..n {
            let (u, v) = (i as f64 * TAU / n as f64, j as f64 * TAU / m as f64);
            p.push(DVec3::new((3.0 + v.cos()) * u.cos(), (3.0 + v.cos()) * u.sin(), v.sin()));
        }
    }
    let id = |i: u32, j: u32| (j % m) * n + (i % n);
    let mut f = Vec::new();
    for j in 0..m {
        for i in 0..n {
            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    QuadMesh::from_faces(p, &f).unwrap()
}

/// An open cylinder of `n` x `m` quads (two border loops), radius 1, height `m * 2pi/n`.
pub fn cylinder(n: u32, m: u32) -> QuadMesh {
    let mut p = Vec::new();
    let dz = TAU / n as f64;
    for j in 0..=m {
        for i in 0..n {
            let u = i as f64 * TAU / n as f64;
            p.push(DVec3::new(u.cos(), u.sin(), j as f64 * dz));
        }
    }
    let id = |i: u32, j: u32| j * n + (i % n);
    let mut f = Vec::new();
    for j in 0..m {
        for i in 0..n {
            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    QuadMesh::from_faces(p, &f).unwrap()
}

/// The unit cube with each face split into `n` x `n` quads, vertices pushed out onto the
/// sphere of radius 1 when `round` (closed, genus 0).
pub fn cube(n: u32, round: bool) -> QuadMesh {
    use std::collections::HashMap;
    let mut idx: HashMap<[i64; 3], u32> = HashMap::new();
    let mut p = Vec::new();
    let mut faces = Vec::new();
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
                let q = DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64) / n as f64 - DVec3::splat(0.5);
                p.push(if round { q.normalize() } else { q });
                (p.len() - 1) as u32
            })
        };
        for j in 0..n {
            for i in 0..n {
                faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    }
    QuadMesh::from_faces(p, &faces).unwrap()
}

/// A wavy height field over a grid (open, curved, with an irregular tessellation after
/// jittering): a surface where the smoothing has work to do.
pub fn wavy(n: u32, jitter: f64) -> QuadMesh {
    let g = grid(n, n);
    let p: Vec<DVec3> = g
        .positions()
        .iter()
        .enumerate()
        .map(|(k, q)| {
            let h = ((k as u64).wrapping_mul(2654435761) % 1000) as f64 / 1000.0 - 0.5;
            let inner = q.x > 0.0 && q.y > 0.0 && q.x < n as f64 && q.y < n as f64;
            let (x, y) = if inner { (q.x + jitter * h, q.y - jitter * h) } else { (q.x, q.y) };
            DVec3::new(x, y, 0.15 * n as f64 * ((x / n as f64 * 3.0).sin() * (y / n as f64 * 2.0).cos()))
        })
        .collect();
    QuadMesh::from_faces(p, &g.faces().collect::<Vec<_>>()).unwrap()
}

/// Path of a mesh in the shared data set, if the data set is present.
pub fn shared_mesh(name: &str) -> Option<std::path::PathBuf> {
    let p = shared_meshes()?.join(name);
    p.exists().then_some(p)
}

/// `../shared/data/meshes`, if present.
pub fn shared_meshes() -> Option<std::path::PathBuf> {
    let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/meshes"));
    dir.is_dir().then(|| dir.to_path_buf())
}

/// A shared triangle mesh (mixed polygons are triangulated by validation) as read, as
/// validated triangles, and as the quads of the tri-to-quad conversion (with the input's
/// polygons, as the command line converts it: quads of a mixed input stay); `None`, after
/// printing that the test is skipped, when `../shared/data/meshes` does not hold it.
pub fn shared_tri_quads(name: &str) -> Option<(quadlod::PolyMesh, quadlod::TriMesh, QuadMesh)> {
    let Some(path) = shared_mesh(name) else {
        println!("skipped: ../shared/data/meshes/{name} not present");
        return None;
    };
    let poly = quadlod::io::read_mesh(&path).unwrap();
    let v = quadlod::validate(&poly, &quadlod::RepairOptions::default()).unwrap();
    let quadlod::ValidMesh::Tri(tri) = v.mesh else { panic!("{name} is not a triangle mesh") };
    let quads =
        quadlod::quadrangulate::quadrangulate_polygons(&tri, &v.face_origin, &Default::default(), None).unwrap().mesh;
    Some((poly, tri, quads))
}

/// A "pillow" (paper Fig. 4): two `n` x `n` grids sewn along their border and inflated; its
/// four corners are doublets (interior valence 2), a good configuration at such extreme
/// curvature.
pub fn pillow(n: u32) -> QuadMesh {
    use std::collections::HashMap;
    let mut idx: HashMap<(u32, u32, bool), u32> = HashMap::new();
    let mut p = Vec::new();
    let mut id = |i: u32, j: u32, top: bool| -> u32 {
        let border = i == 0 || j == 0 || i == n || j == n;
        let key = (i, j, top || border);
        *idx.entry(key).or_insert_with(|| {
            let (x, y) = (i as f64 / n as f64 - 0.5, j as f64 / n as f64 - 0.5);
            let bulge = 0.3 * (std::f64::consts::PI * (x + 0.5)).sin() * (std::f64::consts::PI * (y + 0.5)).sin();
            let z = if border {
                0.0
            } else if top {
                bulge
            } else {
                -bulge
            };
            p.push(DVec3::new(x, y, z));
            (p.len() - 1) as u32
        })
    };
    let mut f = Vec::new();
    for j in 0..n {
        for i in 0..n {
            f.push([id(i, j, true), id(i + 1, j, true), id(i + 1, j + 1, true), id(i, j + 1, true)]);
            f.push([id(i, j + 1, false), id(i + 1, j + 1, false), id(i + 1, j, false), id(i, j, false)]);
        }
    }
    QuadMesh::from_faces(p, &f).unwrap()
}

/// A fresh directory under the system temp dir, `quadlod-{tag}-{pid}`, removed on drop.
pub struct TempDir(pub std::path::PathBuf);

impl TempDir {
    /// Creates it empty (removing what an earlier run left).
    pub fn new(tag: &str) -> TempDir {
        let dir = std::env::temp_dir().join(format!("quadlod-{tag}-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    /// The path of `file` in it.
    pub fn path(&self, file: &str) -> std::path::PathBuf {
        self.0.join(file)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

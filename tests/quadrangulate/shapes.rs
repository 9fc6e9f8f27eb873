//! Triangle meshes generated in code for the quadrangulation tests and benchmark.
#![allow(dead_code)]

use glam::DVec3;
use quadlod::TriMesh;
use std::collections::HashMap;

/// A small deterministic PRNG (xorshift64*), so the shapes need no dependency.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

pub fn mesh(p: Vec<DVec3>, f: &[[u32; 3]]) -> TriMesh {
    TriMesh::from_faces(p, f).expect("generated mesh must be valid")
}

/// Icosahedron subdivided `level` times (1 → 4), projected on the unit sphere.
pub fn icosphere_faces(level: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut p: Vec<DVec3> = [
        (-1., t, 0.),
        (1., t, 0.),
        (-1., -t, 0.),
        (1., -t, 0.),
        (0., -1., t),
        (0., 1., t),
        (0., -1., -t),
        (0., 1., -t),
        (t, 0., -1.),
        (t, 0., 1.),
        (-t, 0., -1.),
        (-t, 0., 1.),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut nf = Vec::with_capacity(f.len() * 4);
        let mut m = |a: u32, b: u32, p: &mut Vec<DVec3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                p.push(((p[a as usize] + p[b as usize]) * 0.5).normalize());
                (p.len() - 1) as u32
            })
        };
        for &[a, b, c] in &f {
            let (ab, bc, ca) = (m(a, b, &mut p), m(b, c, &mut p), m(c, a, &mut p));
            nf.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = nf;
    }
    (p, f)
}

pub fn icosphere(level: u32) -> TriMesh {
    let (p, f) = icosphere_faces(level);
    mesh(p, &f)
}

/// An icosphere with radial bumps (for the benchmark: a scan-like, curved surface).
pub fn bumpy_sphere(level: u32) -> TriMesh {
    let (mut p, f) = icosphere_faces(level);
    for x in &mut p {
        let r = 1.0 + 0.08 * (7.0 * x.x).sin() * (5.0 * x.y).cos() + 0.05 * (11.0 * x.z).sin();
        *x *= r;
    }
    mesh(p, &f)
}

/// UV sphere: `nu` around, `nv` rings, with pole fans of valence `nu`.
pub fn uv_sphere(nu: u32, nv: u32) -> TriMesh {
    let mut p = vec![DVec3::Z, -DVec3::Z];
    for j in 1..nv {
        let th = std::f64::consts::PI * j as f64 / nv as f64;
        for i in 0..nu {
            let ph = 2.0 * std::f64::consts::PI * i as f64 / nu as f64;
            p.push(DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()));
        }
    }
    let ring = |j: u32, i: u32| 2 + (j - 1) * nu + i % nu;
    let mut f = Vec::new();
    for i in 0..nu {
        f.push([0, ring(1, i), ring(1, i + 1)]);
        f.push([1, ring(nv - 1, i + 1), ring(nv - 1, i)]);
    }
    for j in 1..nv - 1 {
        for i in 0..nu {
            let (a, b, c, d) = (ring(j, i), ring(j + 1, i), ring(j + 1, i + 1), ring(j, i + 1));
            f.push([a, b, c]);
            f.push([a, c, d]);
        }
    }
    mesh(p, &f)
}

/// Torus with `n` × `m` cells, each split into two triangles.
pub fn torus(n: u32, m: u32) -> TriMesh {
    let mut p = Vec::new();
    for j in 0..m {
        for i in 0..n {
            let (u, v) =
                (2.0 * std::f64::consts::PI * i as f64 / n as f64, 2.0 * std::f64::consts::PI * j as f64 / m as f64);
            p.push(DVec3::new((2.0 + v.cos()) * u.cos(), (2.0 + v.cos()) * u.sin(), v.sin()));
        }
    }
    let id = |i: u32, j: u32| (j % m) * n + i % n;
    let mut f = Vec::new();
    for j in 0..m {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            f.push([a, b, c]);
            f.push([a, c, d]);
        }
    }
    mesh(p, &f)
}

/// The surface of a union of unit voxels, each voxel face cut into `k` × `k` squares and
/// each square into two triangles (diagonal direction from `rng`, or alternating).
/// Voxels must not touch along an edge only (that would be non-manifold).
pub fn voxels(cells: &[(i32, i32, i32)], k: u32, rng: Option<&mut Rng>) -> TriMesh {
    let set: std::collections::HashSet<(i32, i32, i32)> = cells.iter().copied().collect();
    let mut index: HashMap<(i64, i64, i64), u32> = HashMap::new();
    let mut p = Vec::new();
    let mut f = Vec::new();
    let mut rng = rng;
    let k = k as i64;
    let mut vid = |q: (i64, i64, i64), p: &mut Vec<DVec3>| -> u32 {
        *index.entry(q).or_insert_with(|| {
            p.push(DVec3::new(q.0 as f64, q.1 as f64, q.2 as f64) / k as f64);
            (p.len() - 1) as u32
        })
    };
    let dirs: [(i32, i32, i32); 6] = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)];
    let mut sorted: Vec<_> = set.iter().copied().collect();
    sorted.sort();
    for &(x, y, z) in &sorted {
        for &(dx, dy, dz) in &dirs {
            if set.contains(&(x + dx, y + dy, z + dz)) {
                continue;
            }
            // face plane and two tangent axes with outward orientation
            let n = [dx as i64, dy as i64, dz as i64];
            let axis = n.iter().position(|&c| c != 0).unwrap_or(0);
            let (ua, va) = ((axis + 1) % 3, (axis + 2) % 3);
            let sign = n[axis];
            let mut base = [x as i64 * k, y as i64 * k, z as i64 * k];
            if sign > 0 {
                base[axis] += k;
            }
            for j in 0..k {
                for i in 0..k {
                    let corner = |di: i64, dj: i64| {
                        let mut q = base;
                        q[ua] += i + di;
                        q[va] += j + dj;
                        (q[0], q[1], q[2])
                    };
                    let mut quad = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                    if sign < 0 {
                        quad.reverse();
                    }
                    let v = quad.map(|q| vid(q, &mut p));
                    let flip = match rng.as_deref_mut() {
                        Some(r) => r.below(2) == 0,
                        None => (i + j) % 2 == 0,
                    };
                    if flip {
                        f.push([v[0], v[1], v[2]]);
                        f.push([v[0], v[2], v[3]]);
                    } else {
                        f.push([v[0], v[1], v[3]]);
                        f.push([v[1], v[2], v[3]]);
                    }
                }
            }
        }
    }
    mesh(p, &f)
}

/// A cube made of `k` × `k` cells per face.
pub fn cube(k: u32) -> TriMesh {
    voxels(&[(0, 0, 0)], k, None)
}

/// A plate of 7 × 3 voxels with three holes: genus 3.
pub fn genus3(k: u32, rng: Option<&mut Rng>) -> TriMesh {
    let mut cells = Vec::new();
    for x in 0..7 {
        for y in 0..3 {
            if y == 1 && x % 2 == 1 {
                continue;
            }
            cells.push((x, y, 0));
        }
    }
    voxels(&cells, k, rng)
}

/// An open strip of `n` triangles, one triangle wide. With `adversarial`, the squarest
/// pairs are the ones that leave the two end triangles unpaired, as far apart as possible.
pub fn strip(n: u32, adversarial: bool) -> TriMesh {
    let w = 1.0;
    let top = if adversarial { w } else { 0.0 };
    let mut p = Vec::new();
    for i in 0..n / 2 + 2 {
        p.push(DVec3::new(i as f64 * w, 0.0, 0.0));
        p.push(DVec3::new(i as f64 * w + top, 1.0, 0.0));
    }
    let mut f = Vec::new();
    for k in 0..n {
        let i = k / 2;
        let (a, b, c, d) = (2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1);
        f.push(if k % 2 == 0 { [a, b, d] } else { [b, c, d] });
    }
    p.truncate((n + 2) as usize);
    mesh(p, &f)
}

/// A flat grid of `n` × `m` cells split into triangles with long thin proportions
/// (`aspect` : 1).
pub fn thin_grid(n: u32, m: u32, aspect: f64) -> TriMesh {
    let mut p = Vec::new();
    for j in 0..=m {
        for i in 0..=n {
            p.push(DVec3::new(i as f64 * aspect, j as f64, 0.0));
        }
    }
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let mut f = Vec::new();
    for j in 0..m {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            f.push([a, b, c]);
            f.push([a, c, d]);
        }
    }
    mesh(p, &f)
}

/// Splits every triangle at its centroid (1 → 3): one valence-3 vertex per input triangle.
pub fn centroid_split(m: &TriMesh) -> TriMesh {
    let mut p = m.positions().to_vec();
    let mut f = Vec::new();
    for [a, b, c] in m.faces() {
        let g = (p[a as usize] + p[b as usize] + p[c as usize]) / 3.0;
        p.push(g);
        let x = (p.len() - 1) as u32;
        f.extend_from_slice(&[[a, b, x], [b, c, x], [c, a, x]]);
    }
    mesh(p, &f)
}

/// Faces of `m` with random edge flips (each valid: no edge created twice, no degenerate
/// triangle), and vertices moved by up to `jitter` (relative).
pub fn flipped(m: &TriMesh, flips: usize, jitter: f64, rng: &mut Rng) -> TriMesh {
    let mut p = m.positions().to_vec();
    let mut f: Vec<[u32; 3]> = m.faces().collect();
    let mut edges: HashMap<(u32, u32), [u32; 2]> = HashMap::new();
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    for (t, tri) in f.iter().enumerate() {
        for i in 0..3 {
            let e = edges.entry(key(tri[i], tri[(i + 1) % 3])).or_insert([u32::MAX; 2]);
            if e[0] == u32::MAX {
                e[0] = t as u32;
            } else {
                e[1] = t as u32;
            }
        }
    }
    let mut all: Vec<(u32, u32)> = edges.keys().copied().collect();
    all.sort();
    for _ in 0..flips {
        let (a, b) = all[rng.below(all.len())];
        let Some(&[t0, t1]) = edges.get(&(a, b)) else { continue };
        if t1 == u32::MAX {
            continue;
        }
        let apex = |t: u32| f[t as usize].iter().copied().find(|&v| v != a && v != b).unwrap_or(a);
        let (c, d) = (apex(t0), apex(t1));
        if c == d || edges.contains_key(&key(c, d)) {
            continue;
        }
        // orient: t0 contains a→b or b→a
        let tri0 = f[t0 as usize];
        let i = tri0.iter().position(|&v| v == a).unwrap_or(0);
        let (x, y) = if tri0[(i + 1) % 3] == b { (a, b) } else { (b, a) };
        // t0 = (x, y, c), t1 = (y, x, d) → (c, x, d), (d, y, c)
        let n0 = [c, x, d];
        let n1 = [d, y, c];
        let area =
            |t: [u32; 3]| (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize]).length();
        if area(n0) < 1e-9 || area(n1) < 1e-9 {
            continue;
        }
        f[t0 as usize] = n0;
        f[t1 as usize] = n1;
        edges.remove(&(a, b));
        all.retain(|&e| e != (a, b));
        edges.insert(key(c, d), [t0, t1]);
        all.push(key(c, d));
        for (t, tri) in [(t0, n0), (t1, n1)] {
            for i in 0..3 {
                let e = key(tri[i], tri[(i + 1) % 3]);
                if e == key(c, d) {
                    continue;
                }
                if let Some(s) = edges.get_mut(&e) {
                    for slot in s.iter_mut() {
                        if *slot == t0 || *slot == t1 {
                            // the other triangle of the pair held this edge before
                            *slot = t;
                        }
                    }
                }
            }
        }
    }
    for x in &mut p {
        *x += DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5) * jitter;
    }
    mesh(p, &f)
}

/// The faces within `radius` dual steps of a random seed face, with unused vertices
/// dropped, or `None` if that patch is not manifold (a bow-tie vertex).
pub fn patch(m: &TriMesh, radius: usize, rng: &mut Rng) -> Option<TriMesh> {
    let n = m.triangle_count();
    let seed = rng.below(n) as u32;
    let mut dist = vec![usize::MAX; n];
    dist[seed as usize] = 0;
    let mut q = std::collections::VecDeque::from([seed]);
    let mut keep = Vec::new();
    while let Some(t) = q.pop_front() {
        keep.push(t);
        if dist[t as usize] == radius {
            continue;
        }
        for h in 3 * t..3 * t + 3 {
            if let Some(o) = m.twin(h) {
                let g = o / 3;
                // skip some neighbours at random for ragged borders
                if dist[g as usize] == usize::MAX && rng.below(5) != 0 {
                    dist[g as usize] = dist[t as usize] + 1;
                    q.push_back(g);
                }
            }
        }
    }
    keep.sort();
    let mut remap = vec![u32::MAX; m.vertex_count()];
    let mut p = Vec::new();
    let mut f = Vec::new();
    for &t in &keep {
        let tri = m.face(t).map(|v| {
            if remap[v as usize] == u32::MAX {
                remap[v as usize] = p.len() as u32;
                p.push(m.position(v));
            }
            remap[v as usize]
        });
        f.push(tri);
    }
    TriMesh::from_faces(p, &f).ok()
}

/// Midpoint subdivision (1 → 4) of any triangle mesh, `times` times.
pub fn subdivide(m: &TriMesh, times: u32) -> TriMesh {
    let mut p = m.positions().to_vec();
    let mut f: Vec<[u32; 3]> = m.faces().collect();
    for _ in 0..times {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(f.len() * 2);
        let mut nf = Vec::with_capacity(f.len() * 4);
        for &[a, b, c] in &f {
            let mut m = |x: u32, y: u32| -> u32 {
                *mid.entry((x.min(y), x.max(y))).or_insert_with(|| {
                    p.push((p[x as usize] + p[y as usize]) * 0.5);
                    (p.len() - 1) as u32
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            nf.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = nf;
    }
    mesh(p, &f)
}

//! Combinatorial metrics of a [`PolyMesh`]: edges, valences, regularity, borders,
//! components, manifoldness, orientation, doublets/singlets and combinatorial degeneracies.
//!
//! Half-edge `h` is corner `h` of the flat corner array: it runs from `corners[h]` to the
//! next corner of the same face (cyclically). Everything is a sort or a union-find over
//! corners, so it is O(c log c) for c corners and deterministic.

use super::{Counts, MetricsError, Role, Topology, Valence};
use crate::PolyMesh;
use std::collections::BTreeMap;

/// The unique undirected edges and per-element facts the other metrics need.
pub(super) struct Analysis {
    pub counts: Counts,
    pub valence: Valence,
    pub topology: Topology,
    /// Unique undirected edges `(a, b)`, `a < b`, sorted.
    pub edges: Vec<[u32; 2]>,
    /// Vertex is used by at least one face corner.
    pub referenced: Vec<bool>,
    pub self_loop_halfedges: usize,
    pub edges_used_twice_by_one_face: usize,
    pub repeated_vertex_faces: usize,
    pub duplicate_faces: usize,
}

/// Checks the CSR structure and indices so that later code may index freely.
pub(super) fn check_structure(m: &PolyMesh, role: Role) -> Result<(), MetricsError> {
    let nc = m.corners.len();
    if m.positions.len() >= u32::MAX as usize {
        return Err(MetricsError::TooLarge {
            role,
            what: "vertex",
            count: m.positions.len(),
            max: u32::MAX as usize - 1,
        });
    }
    if nc >= u32::MAX as usize {
        return Err(MetricsError::TooLarge { role, what: "corner", count: nc, max: u32::MAX as usize - 1 });
    }
    if m.starts.is_empty() {
        return if nc == 0 { Ok(()) } else { Err(MetricsError::BadFaceOffsets { role, face: 0 }) };
    }
    if m.starts[0] != 0 || *m.starts.last().unwrap_or(&0) as usize != nc {
        return Err(MetricsError::BadFaceOffsets { role, face: 0 });
    }
    if let Some(f) = m.starts.windows(2).position(|w| w[0] > w[1]) {
        return Err(MetricsError::BadFaceOffsets { role, face: f });
    }
    for f in 0..m.face_count() {
        for &v in m.face(f) {
            if v as usize >= m.positions.len() {
                return Err(MetricsError::IndexOutOfRange { role, face: f, index: v, vertex_count: m.positions.len() });
            }
        }
    }
    Ok(())
}

/// Union-find with path halving; the root of a set is its smallest element, so the
/// structure (and anything counted from it) does not depend on union order.
struct UnionFind(Vec<u32>);

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind((0..n as u32).collect())
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let p = self.0[x as usize];
            self.0[x as usize] = self.0[p as usize];
            x = p;
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.0[hi as usize] = lo;
        }
    }
}

fn pct(a: usize, b: usize) -> Option<f64> {
    (b > 0).then(|| 100.0 * a as f64 / b as f64)
}

fn histogram(values: impl Iterator<Item = usize>) -> BTreeMap<usize, usize> {
    let mut h = BTreeMap::new();
    for v in values {
        *h.entry(v).or_insert(0) += 1;
    }
    h
}

/// Runs all combinatorial metrics. `m` must have passed [`check_structure`].
pub(super) fn analyze(m: &PolyMesh) -> Analysis {
    let nv = m.positions.len();
    let nf = m.face_count();
    let corners = &m.corners;
    let nc = corners.len();
    // next corner of each corner and face of each corner
    let mut next = vec![0u32; nc];
    let mut face_of = vec![0u32; nc];
    for f in 0..nf {
        let (s, e) = (m.starts[f] as usize, m.starts[f + 1] as usize);
        for h in s..e {
            next[h] = if h + 1 < e { h as u32 + 1 } else { s as u32 };
            face_of[h] = f as u32;
        }
    }
    let mut referenced = vec![false; nv];
    for &v in corners {
        referenced[v as usize] = true;
    }
    // real half-edges keyed by their undirected edge, sorted: groups are the edges
    let mut keyed: Vec<(u64, u32)> = Vec::with_capacity(nc);
    for h in 0..nc {
        let (u, v) = (corners[h], corners[next[h] as usize]);
        if u != v {
            keyed.push(((u64::from(u.min(v)) << 32) | u64::from(u.max(v)), h as u32));
        }
    }
    keyed.sort_unstable();
    let self_loop_halfedges = nc - keyed.len();

    let mut edges = Vec::new();
    let mut valence = vec![0u32; nv];
    let mut boundary = vec![false; nv];
    let mut boundary_degree = vec![0u32; nv];
    let mut corner_uf = UnionFind::new(nc);
    let mut vertex_uf = UnionFind::new(nv);
    let mut border_uf = UnionFind::new(nv);
    let (mut boundary_edges, mut nonmanifold_edges, mut inconsistent, mut used_twice) = (0, 0, 0, 0);
    let corner_at = |h: u32, x: u32| if corners[h as usize] == x { h } else { next[h as usize] };
    let mut i = 0;
    while i < keyed.len() {
        let key = keyed[i].0;
        let mut j = i + 1;
        while j < keyed.len() && keyed[j].0 == key {
            j += 1;
        }
        let (a, b) = ((key >> 32) as u32, key as u32);
        let group = &keyed[i..j];
        let count = group.len();
        edges.push([a, b]);
        valence[a as usize] += 1;
        valence[b as usize] += 1;
        vertex_uf.union(a, b);
        match count {
            1 => {
                boundary_edges += 1;
                boundary[a as usize] = true;
                boundary[b as usize] = true;
                boundary_degree[a as usize] += 1;
                boundary_degree[b as usize] += 1;
                border_uf.union(a, b);
            }
            2 => {
                let forward = group.iter().filter(|&&(_, h)| corners[h as usize] == a).count();
                if forward != 1 {
                    inconsistent += 1;
                }
            }
            _ => nonmanifold_edges += 1,
        }
        // faces appear in non-decreasing order within a group (corners are face-ordered)
        let mut k = 0;
        while k < count {
            let f = face_of[group[k].1 as usize];
            let mut l = k + 1;
            while l < count && face_of[group[l].1 as usize] == f {
                l += 1;
            }
            if l - k > 1 {
                used_twice += 1;
            }
            k = l;
        }
        // corners of faces across this edge belong to the same fan at each endpoint
        let h0 = group[0].1;
        let (ca, cb) = (corner_at(h0, a), corner_at(h0, b));
        for &(_, h) in &group[1..] {
            corner_uf.union(corner_at(h, a), ca);
            corner_uf.union(corner_at(h, b), cb);
        }
        i = j;
    }

    // fans per vertex = distinct corner sets among its corners
    let mut fan_pairs: Vec<(u32, u32)> = (0..nc as u32).map(|c| (corners[c as usize], corner_uf.find(c))).collect();
    fan_pairs.sort_unstable();
    fan_pairs.dedup();
    let mut fans = vec![0u32; nv];
    for &(v, _) in &fan_pairs {
        fans[v as usize] += 1;
    }
    let nonmanifold_vertices = fans.iter().filter(|&&k| k > 1).count();
    let boundary_pinch_vertices = boundary_degree.iter().filter(|&&k| k > 2).count();

    let mut roots: Vec<u32> = (0..nv as u32).filter(|&v| referenced[v as usize]).map(|v| vertex_uf.find(v)).collect();
    roots.sort_unstable();
    roots.dedup();
    let components = roots.len();
    let mut broots: Vec<u32> = (0..nv as u32).filter(|&v| boundary[v as usize]).map(|v| border_uf.find(v)).collect();
    broots.sort_unstable();
    broots.dedup();
    let boundary_loops = broots.len();

    // repeated vertices and duplicates, on per-face sorted corner lists
    let mut sorted = corners.clone();
    let mut repeated_vertex_faces = 0;
    for f in 0..nf {
        let s = &mut sorted[m.starts[f] as usize..m.starts[f + 1] as usize];
        s.sort_unstable();
        if s.windows(2).any(|w| w[0] == w[1]) {
            repeated_vertex_faces += 1;
        }
    }
    let key = |f: usize| &sorted[m.starts[f] as usize..m.starts[f + 1] as usize];
    let mut order: Vec<usize> = (0..nf).filter(|&f| m.starts[f] != m.starts[f + 1]).collect();
    order.sort_unstable_by(|&x, &y| key(x).len().cmp(&key(y).len()).then_with(|| key(x).cmp(key(y))).then(x.cmp(&y)));
    let duplicate_faces = order.windows(2).filter(|w| key(w[0]) == key(w[1])).count();

    // counts
    let arity = histogram((0..nf).map(|f| (m.starts[f + 1] - m.starts[f]) as usize));
    let quads = arity.get(&4).copied().unwrap_or(0);
    let triangles = arity.get(&3).copied().unwrap_or(0);
    let nref = referenced.iter().filter(|&&r| r).count();
    let counts = Counts {
        faces: nf,
        quads,
        triangles,
        polygons_gt4: arity.range(5..).map(|(_, &c)| c).sum(),
        faces_lt3: arity.range(..3).map(|(_, &c)| c).sum(),
        pure_quad: nf > 0 && quads == nf,
        quad_pct: pct(quads, nf),
        arity_histogram: arity,
        vertices: nv,
        vertices_referenced: nref,
        isolated_vertices: nv - nref,
        edges: edges.len(),
    };

    // valence and regularity
    let is_int = |v: usize| referenced[v] && !boundary[v];
    let val = |v: usize| valence[v] as usize;
    let count_if = |pred: &dyn Fn(usize) -> bool| (0..nv).filter(|&v| pred(v)).count();
    let n_int = count_if(&is_int);
    let n_bnd = count_if(&|v| boundary[v]);
    let reg_int = count_if(&|v| is_int(v) && val(v) == 4);
    let reg_b3 = count_if(&|v| boundary[v] && val(v) == 3);
    let reg_b2 = count_if(&|v| boundary[v] && val(v) == 2);
    let valence = Valence {
        max: (0..nv).filter(|&v| referenced[v]).map(val).max(),
        min: (0..nv).filter(|&v| referenced[v]).map(val).min(),
        histogram: histogram((0..nv).filter(|&v| referenced[v]).map(val)),
        interior_histogram: histogram((0..nv).filter(|&v| is_int(v)).map(val)),
        boundary_histogram: histogram((0..nv).filter(|&v| boundary[v]).map(val)),
        interior_vertices: n_int,
        boundary_vertices: n_bnd,
        regular_interior_pct: pct(reg_int, n_int),
        regular_all_pct: pct(reg_int + reg_b3 + reg_b2, nref),
        regular_all_strict_pct: pct(reg_int + reg_b3, nref),
        irregular_interior: n_int - reg_int,
        doublets: count_if(&|v| is_int(v) && val(v) == 2),
        singlets: count_if(&|v| referenced[v] && val(v) == 1),
        boundary_corners_valence2: reg_b2,
        interior_valence6_pct: (triangles > quads)
            .then(|| pct(count_if(&|v| is_int(v) && val(v) == 6), n_int))
            .flatten(),
    };

    let chi = nref as i64 - edges.len() as i64 + nf as i64;
    let manifold = nonmanifold_edges == 0 && nonmanifold_vertices == 0;
    let genus_formula_value = (2 * components as i64 - chi - boundary_loops as i64) as f64 / 2.0;
    let topology = Topology {
        components,
        euler_characteristic: chi,
        genus: manifold.then_some(genus_formula_value),
        genus_formula_value,
        boundary_edges,
        boundary_loops,
        closed: boundary_edges == 0,
        nonmanifold_edges,
        nonmanifold_vertices,
        boundary_pinch_vertices,
        inconsistently_oriented_edges: inconsistent,
        manifold,
        bbox_diagonal: None,
    };
    Analysis {
        counts,
        valence,
        topology,
        edges,
        referenced,
        self_loop_halfedges,
        edges_used_twice_by_one_face: used_twice,
        repeated_vertex_faces,
        duplicate_faces,
    }
}

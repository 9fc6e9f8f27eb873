//! Orientation and manifoldness of a pure `n`-gon face list.
//!
//! 1. Half-edges are grouped by undirected edge (one sort). An edge with two half-edges links
//!    its faces; an edge with three or more is non-manifold: the mesh is *cut* along it (none
//!    of its faces stay linked across it), so no face is lost.
//! 2. Orientation: a breadth-first search over linked faces gives each face a parity relative
//!    to its component's first face; a conflict means the component is not orientable (an
//!    error, never repaired). Per component, the minority parity is flipped (ties keep the
//!    first face), so one stray face is fixed rather than the whole component.
//! 3. Vertex fans: union-find over face corners joined through linked edges. A vertex whose
//!    corners form several fans (a bowtie, or the ends of a cut edge) keeps its first fan
//!    (the one with the lowest corner) and gets a new copy of itself for each further fan.
//!
//! Afterwards every edge has one or two faces traversing it in opposite directions and
//! every vertex has one fan, which is what [`crate::mesh::NGonMesh`] requires: a fan is a
//! path or cycle of corners (each corner has two edges at its vertex, each linked to at most
//! one other face), so at most two faces of a cut edge share both its (new) endpoints, and
//! those two traverse it in opposite directions. O(n log n) in the corner count.

use super::report::RepairReport;
use super::RepairOptions;
use crate::mesh::INVALID;
use crate::MeshError;

/// Corners with vertex ids extended past the input's (`nv + i` is a copy of
/// `copy_origin[i]`).
pub(crate) struct Fixed {
    pub(crate) corners: Vec<u32>,
    pub(crate) copy_origin: Vec<u32>,
    /// The twin of each half-edge of `corners` (`INVALID` on the border).
    pub(crate) twin: Vec<u32>,
}

/// Two faces linked across the edge `a`-`b`.
struct Link {
    f: u32,
    g: u32,
    a: u32,
    b: u32,
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize]; // path halving
        x = p;
    }
    x
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        // the lower root wins, so the result does not depend on the order of unions
        let (lo, hi) = (ra.min(rb), ra.max(rb));
        parent[hi as usize] = lo;
    }
}

/// Makes orientation consistent and splits non-manifold edges and vertices (each step only
/// if `opts` allows it; otherwise the first problem is an error). `face_origin` gives the
/// input face of each face, for errors and the report.
pub(crate) fn orient_and_split(
    mut corners: Vec<u32>,
    n: usize,
    nv: usize,
    face_origin: &[u32],
    opts: &RepairOptions,
    report: &mut RepairReport,
) -> Result<Fixed, MeshError> {
    let nf = corners.len() / n;
    let next = |h: usize| h - h % n + (h % n + 1) % n;
    let key = |c: &[u32], h: usize| {
        let (a, b) = (c[h], c[next(h)]);
        (u64::from(a.min(b)) << 32) | u64::from(a.max(b))
    };
    // (edge key, half-edge) pairs sorted once: cache-friendly, unlike a sort by a key
    // recomputed from `corners` at every comparison
    let mut keyed: Vec<(u64, u32)> = (0..corners.len()).map(|h| (key(&corners, h), h as u32)).collect();
    keyed.sort_unstable();

    // 1. link faces across manifold edges, cut the others
    let mut twin = vec![INVALID; corners.len()];
    let mut links = Vec::with_capacity(corners.len() / 2);
    for group in keyed.chunk_by(|x, y| x.0 == y.0) {
        let k = group[0].0;
        let (a, b) = ((k >> 32) as u32, k as u32);
        if let [(_, h), (_, t)] = *group {
            twin[h as usize] = t;
            twin[t as usize] = h;
            links.push(Link { f: h / n as u32, g: t / n as u32, a, b });
        } else if group.len() > 2 {
            if !opts.split_non_manifold {
                let first_face = group.iter().map(|&(_, h)| face_origin[h as usize / n]).min().unwrap_or(0);
                return Err(MeshError::NonManifoldEdge { a, b, count: group.len(), first_face });
            }
            report.non_manifold_edges.add([a, b]);
        }
    }

    // 2. orientation
    let same_dir = |c: &[u32], h: u32, t: u32| c[h as usize] == c[t as usize];
    let mut reversed = vec![false; nf];
    if !opts.fix_orientation {
        for &(_, h) in &keyed {
            let t = twin[h as usize];
            if t != INVALID && h < t && same_dir(&corners, h, t) {
                return Err(MeshError::InconsistentOrientation {
                    a: corners[h as usize],
                    b: corners[next(h as usize)],
                    face_a: face_origin[h as usize / n],
                    face_b: face_origin[t as usize / n],
                });
            }
        }
    } else {
        const UNSET: u8 = 2;
        let mut flip = vec![UNSET; nf];
        let mut comp = Vec::new();
        let mut stack = Vec::new();
        for f0 in 0..nf {
            if flip[f0] != UNSET {
                continue;
            }
            flip[f0] = 0;
            comp.clear();
            stack.push(f0);
            while let Some(f) = stack.pop() {
                comp.push(f);
                for (h, &t) in twin.iter().enumerate().skip(f * n).take(n) {
                    if t == INVALID {
                        continue;
                    }
                    let g = t as usize / n;
                    let need = flip[f] ^ u8::from(same_dir(&corners, h as u32, t));
                    if flip[g] == UNSET {
                        flip[g] = need;
                        stack.push(g);
                    } else if flip[g] != need {
                        return Err(MeshError::NonOrientable { face: face_origin[g] });
                    }
                }
            }
            let flipped = comp.iter().filter(|&&f| flip[f] == 1).count();
            if 2 * flipped > comp.len() {
                for &f in &comp {
                    flip[f] ^= 1;
                }
            }
        }
        for f in 0..nf {
            if flip[f] == 1 {
                corners[f * n + 1..f * n + n].reverse();
                reversed[f] = true;
                report.flipped_faces.add(face_origin[f]);
            }
        }
    }

    // 3. one fan per vertex
    let slot = |c: &[u32], f: u32, v: u32| {
        let base = f as usize * n;
        (base + c[base..base + n].iter().position(|&x| x == v).unwrap_or(0)) as u32
    };
    let mut parent: Vec<u32> = (0..corners.len() as u32).collect();
    for l in &links {
        union(&mut parent, slot(&corners, l.f, l.a), slot(&corners, l.g, l.a));
        union(&mut parent, slot(&corners, l.f, l.b), slot(&corners, l.g, l.b));
    }
    // corner slots grouped by vertex, in increasing slot order (counting sort)
    let mut start = vec![0u32; nv + 1];
    for &v in &corners {
        start[v as usize + 1] += 1;
    }
    for v in 0..nv {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut by_vertex = vec![0u32; corners.len()];
    for (s, &v) in corners.iter().enumerate() {
        by_vertex[fill[v as usize] as usize] = s as u32;
        fill[v as usize] += 1;
    }
    // Every set of the union-find holds corners of one vertex, so its root is a corner of
    // that vertex and one array maps roots to vertex ids for all vertices at once.
    let mut id_of_root = vec![INVALID; corners.len()];
    let mut copy_origin = Vec::new();
    for v in 0..nv {
        let slots = &by_vertex[start[v] as usize..start[v + 1] as usize];
        let mut fans = 0usize;
        for &s in slots {
            let r = find(&mut parent, s) as usize;
            if id_of_root[r] == INVALID {
                id_of_root[r] = if fans == 0 {
                    v as u32
                } else {
                    if !opts.split_non_manifold {
                        return Err(MeshError::NonManifoldVertex { vertex: v as u32, corners: slots.len() });
                    }
                    report.split_vertices.add(v as u32);
                    copy_origin.push(v as u32);
                    (nv + copy_origin.len() - 1) as u32
                };
                fans += 1;
            }
            corners[s as usize] = id_of_root[r];
        }
    }
    if nv + copy_origin.len() >= INVALID as usize {
        return Err(MeshError::TooLarge { what: "vertex", count: nv + copy_origin.len(), max: INVALID as usize - 1 });
    }

    // 4. Final twins, without another sort: the final edges refine the groups of step 1
    // (split vertices only rename), so linked pairs stay twins and only the half-edges of a
    // cut edge need regrouping by their new endpoints. Reversing face f = (v0 v1 .. vk-1)
    // into (v0 vk-1 .. v1) turns its half-edge i into half-edge n-1-i.
    let moved = |h: u32| {
        let (f, i) = (h as usize / n, h as usize % n);
        (if reversed[f] { f * n + n - 1 - i } else { h as usize }) as u32
    };
    let mut final_twin = vec![INVALID; corners.len()];
    let mut cut = Vec::new();
    for group in keyed.chunk_by(|x, y| x.0 == y.0) {
        if let [(_, h), (_, t)] = *group {
            let (h, t) = (moved(h), moved(t));
            final_twin[h as usize] = t;
            final_twin[t as usize] = h;
        } else if group.len() > 2 {
            cut.clear();
            cut.extend(group.iter().map(|&(_, h)| {
                let h = moved(h);
                let (a, b) = (corners[h as usize], corners[next(h as usize)]);
                ((a.min(b), a.max(b)), h)
            }));
            cut.sort_unstable();
            for pair in cut.chunk_by(|x, y| x.0 == y.0) {
                // two faces of one fan on both ends: opposite directions (module docs)
                if let [(_, h), (_, t)] = *pair {
                    if corners[h as usize] != corners[t as usize] {
                        final_twin[h as usize] = t;
                        final_twin[t as usize] = h;
                    }
                }
            }
        }
    }
    Ok(Fixed { corners, copy_origin, twin: final_twin })
}

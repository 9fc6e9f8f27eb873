//! Feature lines and density maps for the simplifier (paper Sec. 4).
//!
//! **Feature lines** (Sec. 4.2) are polylines on the original surface that the simplified
//! mesh should follow with its edges. They come from three sources:
//! - sharp creases, found by a dihedral-angle threshold ([`creases`]);
//! - the borders of open meshes (always; the simplifier adds them itself);
//! - the user: a text file of polylines given as vertex indices of the input mesh
//!   ([`parse_polylines`]), or the `edge` element of a PLY file ([`chain_edges`]).
//!
//! The text format: one polyline per line, as whitespace-separated 0-based indices of the
//! input file's vertices (as they appear in the file, before any repair); a polyline whose
//! last index equals its first is closed; `#` starts a comment; blank lines are ignored.
//!
//! ```text
//! # two creases of a box: an open line and a closed loop
//! 0 1 2 3
//! 4 5 6 7 4
//! ```
//!
//! The simplifier enforces a line while the mesh can follow it: once the line (between its
//! corners) is shorter than `feature_min_length_rel_mu` (default 2) current edge lengths, it
//! retires and its corners are released (`Options::feature_min_length_rel_mu`); borders
//! never retire. Without this, short lines of scans and coarse cages pin short edges and,
//! on a coarse cage, can leave no legal collapse long before the target. Likewise corners
//! nearer each other than `corner_cluster_rel_mu` (default 0.75) current edge lengths are
//! released but one, where the most lines meet (`Options::corner_cluster_rel_mu`); corners
//! on borders stay.
//!
//! **Density maps** (Sec. 4.1) give the prescribed ratio `lambda` between the local edge
//! length and the mean edge length: `lambda = 0.5` asks for edges half as long as average.
//! [`Density::normalized`] rescales a map so that the area-weighted mean of `1 / lambda^2`
//! over the surface is 1, which keeps the quad count meaning what it says. A map can be read
//! from a text file of one number per input vertex ([`parse_density`]).

mod density;

pub use density::{curvature_density, parse_density, Density, DensityError};

use crate::mesh::TriMesh;
use glam::DVec3;
use std::collections::BTreeMap;

/// Where a feature line came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FeatureSource {
    /// A border of the mesh.
    Border,
    /// A sharp crease found by the dihedral-angle threshold.
    Crease,
    /// Given by the user.
    User,
}

/// A polyline on the surface.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureLine {
    /// Its points, in order.
    pub points: Vec<DVec3>,
    /// True if the last point connects back to the first.
    pub closed: bool,
    /// Where it came from.
    pub source: FeatureSource,
}

impl FeatureLine {
    /// Total length.
    #[must_use]
    pub fn length(&self) -> f64 {
        let n = self.points.len();
        let mut l: f64 = self.points.windows(2).map(|w| w[0].distance(w[1])).sum();
        if self.closed && n > 2 {
            l += self.points[n - 1].distance(self.points[0]);
        }
        l
    }
}

/// A malformed feature-line file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FeatureError {
    /// A token is not a vertex index.
    #[error("line {line}: {token:?} is not a vertex index")]
    BadIndex {
        /// 1-based line number.
        line: usize,
        /// The token (at most 40 characters of it).
        token: String,
    },
    /// An index names no vertex.
    #[error("line {line}: vertex {index} does not exist (the mesh has {vertex_count} vertices)")]
    OutOfRange {
        /// 1-based line number.
        line: usize,
        /// The index.
        index: u64,
        /// Vertices in the mesh.
        vertex_count: usize,
    },
    /// A polyline has fewer than two distinct points.
    #[error("line {line}: a polyline needs at least two vertices")]
    TooShort {
        /// 1-based line number.
        line: usize,
    },
}

/// Parses the text format of the [module docs](self) against the input's vertex positions.
///
/// # Errors
/// [`FeatureError`] naming the line.
pub fn parse_polylines(text: &str, positions: &[DVec3]) -> Result<Vec<FeatureLine>, FeatureError> {
    let mut out = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let body = raw.split('#').next().unwrap_or("");
        let mut ids = Vec::new();
        for tok in body.split_whitespace() {
            let i: u64 =
                tok.parse().map_err(|_| FeatureError::BadIndex { line, token: tok.chars().take(40).collect() })?;
            if i as usize >= positions.len() {
                return Err(FeatureError::OutOfRange { line, index: i, vertex_count: positions.len() });
            }
            ids.push(i as usize);
        }
        if ids.is_empty() {
            continue;
        }
        let mut closed = ids.len() > 2 && ids[0] == ids[ids.len() - 1];
        ids.dedup();
        // (a closed line lists its first vertex once: `0 1 2 0 0` is the loop 0 1 2)
        while closed && ids.len() > 1 && ids[0] == ids[ids.len() - 1] {
            ids.pop();
        }
        if ids.len() < 2 {
            return Err(FeatureError::TooShort { line });
        }
        // a loop needs three vertices: `0 1 0` is the segment 0 1
        closed &= ids.len() > 2;
        out.push(FeatureLine {
            points: ids.iter().map(|&i| positions[i]).collect(),
            closed,
            source: FeatureSource::User,
        });
    }
    Ok(out)
}

/// Chains edges (vertex pairs) into polylines: a chain runs between vertices where the
/// number of incident edges is not 2 (ends and junctions); what is left are closed loops.
/// Duplicate edges and edges from a vertex to itself are ignored. Deterministic: chains start
/// at the lowest vertex id.
#[must_use]
pub fn chain_edges(positions: &[DVec3], edges: &[[u32; 2]], source: FeatureSource) -> Vec<FeatureLine> {
    let mut adj: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
    let mut seen = std::collections::BTreeSet::new();
    for &[a, b] in edges {
        if a == b
            || a as usize >= positions.len()
            || b as usize >= positions.len()
            || !seen.insert((a.min(b), a.max(b)))
        {
            continue;
        }
        adj.entry(a).or_default().push(b);
        adj.entry(b).or_default().push(a);
    }
    for l in adj.values_mut() {
        l.sort_unstable();
    }
    let mut used = std::collections::BTreeSet::new();
    let mut lines = Vec::new();
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    let walk = |start: u32, first: u32, used: &mut std::collections::BTreeSet<(u32, u32)>| -> (Vec<u32>, bool) {
        let mut ids = vec![start];
        let (mut prev, mut cur) = (start, first);
        used.insert(key(start, first));
        loop {
            ids.push(cur);
            let nb = &adj[&cur];
            if nb.len() != 2 || cur == start {
                break;
            }
            let next = if nb[0] == prev { nb[1] } else { nb[0] };
            if used.contains(&key(cur, next)) {
                break;
            }
            used.insert(key(cur, next));
            (prev, cur) = (cur, next);
        }
        let closed = ids.len() > 2 && ids[0] == ids[ids.len() - 1];
        if closed {
            ids.pop();
        }
        (ids, closed)
    };
    let nodes: Vec<u32> = adj.iter().filter(|(_, l)| l.len() != 2).map(|(&v, _)| v).collect();
    for &s in &nodes {
        for &n in &adj[&s].clone() {
            if !used.contains(&key(s, n)) {
                let (ids, closed) = walk(s, n, &mut used);
                lines.push((ids, closed));
            }
        }
    }
    let rest: Vec<u32> = adj.keys().copied().collect();
    for s in rest {
        let n = adj[&s][0];
        if !used.contains(&key(s, n)) {
            let (ids, closed) = walk(s, n, &mut used);
            lines.push((ids, closed));
        }
    }
    lines
        .into_iter()
        .map(|(ids, closed)| FeatureLine {
            points: ids.iter().map(|&i| positions[i as usize]).collect(),
            closed,
            source,
        })
        .collect()
}

/// Sharp creases of `mesh`: interior edges whose two triangles' normals differ by more than
/// `angle_deg` degrees, chained into polylines. Connected crease networks whose total length
/// is below `min_length` (in mesh units) are dropped as spurious: scan noise makes short
/// isolated sharp bits, while the pieces of a real crease network between its junctions may
/// each be short and must stay.
#[must_use]
pub fn creases(mesh: &TriMesh, angle_deg: f64, min_length: f64) -> Vec<FeatureLine> {
    let normal = |f: u32| {
        let [a, b, c] = mesh.face_positions(f);
        (b - a).cross(c - a).normalize_or_zero()
    };
    let cos_max = angle_deg.to_radians().cos();
    let mut edges = Vec::new();
    for h in mesh.edges() {
        let Some(t) = mesh.twin(h) else { continue };
        let (n0, n1) = (normal(mesh.face_of(h)), normal(mesh.face_of(t)));
        if n0 != DVec3::ZERO && n1 != DVec3::ZERO && n0.dot(n1) < cos_max {
            edges.push([mesh.origin(h), mesh.dest(h)]);
        }
    }
    let chains = chain_edges(mesh.positions(), &edges, FeatureSource::Crease);
    // networks: chains sharing an end point (exact positions: they are mesh vertices)
    let key = |p: DVec3| p.to_array().map(f64::to_bits);
    let mut parent: Vec<usize> = (0..chains.len()).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let mut at: BTreeMap<[u64; 3], usize> = BTreeMap::new();
    for (i, c) in chains.iter().enumerate() {
        for p in [c.points[0], c.points[c.points.len() - 1]] {
            if let Some(&j) = at.get(&key(p)) {
                let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                parent[a] = b;
            } else {
                at.insert(key(p), i);
            }
        }
    }
    let mut total: BTreeMap<usize, f64> = BTreeMap::new();
    for (i, c) in chains.iter().enumerate() {
        *total.entry(root(&mut parent, i)).or_default() += c.length();
    }
    chains
        .into_iter()
        .enumerate()
        .filter(|(i, _)| total[&root(&mut parent, *i)] >= min_length)
        .map(|(_, c)| c)
        .collect()
}

/// Mean edge length of a triangle mesh (0 for an empty one).
#[must_use]
pub fn mean_edge_length(mesh: &TriMesh) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for h in mesh.edges() {
        s += mesh.position(mesh.origin(h)).distance(mesh.position(mesh.dest(h)));
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

/// Border loops of `mesh` as closed feature lines.
#[must_use]
pub fn borders(mesh: &TriMesh) -> Vec<FeatureLine> {
    mesh.border_loops()
        .into_iter()
        .map(|l| FeatureLine {
            points: l.into_iter().map(|v| mesh.position(v)).collect(),
            closed: true,
            source: FeatureSource::Border,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(n: usize) -> Vec<DVec3> {
        (0..n).map(|i| DVec3::new(i as f64, (i * i) as f64, 0.0)).collect()
    }

    #[test]
    fn parses_open_and_closed_lines_with_comments() {
        let p = pts(8);
        let l = parse_polylines("# c\n0 1 2 3\n\n4 5 6 7 4  # loop\n", &p).unwrap();
        assert_eq!(l.len(), 2);
        assert!(!l[0].closed && l[0].points.len() == 4);
        assert!(l[1].closed && l[1].points.len() == 4);
        assert_eq!(parse_polylines("0 9", &p), Err(FeatureError::OutOfRange { line: 1, index: 9, vertex_count: 8 }));
        assert!(matches!(parse_polylines("1 x", &p), Err(FeatureError::BadIndex { line: 1, .. })));
        assert_eq!(parse_polylines("\n3 3", &p), Err(FeatureError::TooShort { line: 2 }));
        // a loop lists its first vertex once, and needs three
        let l = parse_polylines("0 1 2 0 0\n0 0 1 2 0\n1 2 1\n1 2 1 1", &p).unwrap();
        assert_eq!(
            l.iter().map(|x| (x.closed, x.points.len())).collect::<Vec<_>>(),
            [(true, 3), (true, 3), (false, 2), (false, 2)]
        );
        assert_eq!(parse_polylines("1 1 1", &p), Err(FeatureError::TooShort { line: 1 }));
        match parse_polylines(&"7".repeat(100), &p) {
            Err(FeatureError::BadIndex { token, .. }) => assert_eq!(token.len(), 40),
            other => panic!("{other:?}"),
        }
    }

    proptest::proptest! {
        /// Written polylines (any spacing, comments, blank lines) parse back to their points,
        /// written density values to the same bits, and any text parses or fails naming a line.
        #[test]
        fn side_files_round_trip_and_never_panic(
            lines in proptest::collection::vec(proptest::collection::vec(0usize..12, 2..7), 0..6),
            values in proptest::collection::vec(1e-300f64..1e300, 0..20),
            sep in "[ \t]{1,3}",
            junk in "[0-9# \n.eE+-x]{0,40}",
        ) {
            let p = pts(12);
            let mut text = String::from("# user lines\n");
            let mut want = Vec::new();
            for l in &lines {
                let mut ids = l.clone();
                ids.dedup();
                let distinct = ids.len() >= 2 && ids[0] != ids[ids.len() - 1];
                if !distinct {
                    continue;
                }
                text += &ids.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(&sep);
                text += "  # comment\n\n";
                want.push(ids.iter().map(|&i| p[i]).collect::<Vec<_>>());
            }
            let got = parse_polylines(&text, &p).unwrap();
            proptest::prop_assert_eq!(got.iter().map(|l| l.points.clone()).collect::<Vec<_>>(), want);
            proptest::prop_assert!(got.iter().all(|l| !l.closed));

            let printed: String = values.iter().map(|x| format!("{x:?}{sep}")).collect();
            let back = parse_density(&printed, values.len()).unwrap();
            proptest::prop_assert_eq!(
                back.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                values.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );

            if let Err(e) = parse_polylines(&junk, &p) {
                proptest::prop_assert!(e.to_string().starts_with("line "));
            }
            let _ = parse_density(&junk, 3);
        }
    }

    #[test]
    fn chains_split_at_junctions_and_keep_loops() {
        let p = pts(10);
        // a T: 0-1-2 with 1-3, and a separate triangle loop 5-6-7
        let e = [[0, 1], [1, 2], [1, 3], [5, 6], [6, 7], [7, 5], [1, 0]];
        let l = chain_edges(&p, &e, FeatureSource::User);
        assert_eq!(l.len(), 4);
        assert_eq!(l.iter().filter(|x| x.closed).count(), 1);
        assert_eq!(l.iter().filter(|x| !x.closed).map(|x| x.points.len()).sum::<usize>(), 6);
    }
}

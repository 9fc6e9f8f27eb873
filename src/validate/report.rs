//! What [`super::validate`] changed, with counts and a few example indices.

use std::fmt;

/// How many example indices a [`Repair`] keeps.
pub const MAX_EXAMPLES: usize = 5;

/// One kind of repair: how often it was applied and the first few distinct elements it
/// touched (indices in the *input* mesh, in order of discovery).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Repair<T = u32> {
    /// How many elements were changed.
    pub count: usize,
    /// Up to [`MAX_EXAMPLES`] of them.
    pub examples: Vec<T>,
}

impl<T: PartialEq> Repair<T> {
    /// Records one change; the element becomes an example unless it repeats the last one
    /// (a vertex split into several copies, a polygon cut into several triangles).
    pub(crate) fn add(&mut self, example: T) {
        self.count += 1;
        if self.examples.len() < MAX_EXAMPLES && self.examples.last() != Some(&example) {
            self.examples.push(example);
        }
    }
}

impl<T> Repair<T> {
    /// True if nothing was changed.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }
}

/// Everything [`super::validate`] did to turn the input into a checked mesh. Examples are
/// input indices (faces and vertices of the [`crate::PolyMesh`] given).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct RepairReport {
    /// Vertices merged into an earlier vertex at exactly the same position.
    pub merged_vertices: Repair,
    /// Faces dropped because they have fewer than 3 distinct vertices (after merging),
    /// repeat a vertex non-consecutively, or have zero area.
    pub degenerate_faces: Repair,
    /// Faces kept after removing consecutive repeated corners (zero-length edges), e.g. a
    /// quad `a b b c` that became the triangle `a b c`.
    pub shortened_faces: Repair,
    /// Faces dropped because an earlier face has the same vertex set.
    pub duplicate_faces: Repair,
    /// Vertices dropped because no face uses them.
    pub unreferenced_vertices: Repair,
    /// Faces whose corner order was reversed to make orientation consistent (per connected
    /// component, the minority orientation is flipped).
    pub flipped_faces: Repair,
    /// Edges with more than two faces; the mesh was cut along them (examples: vertex pairs).
    pub non_manifold_edges: Repair<[u32; 2]>,
    /// Vertices whose faces formed several fans (after cutting non-manifold edges); each
    /// extra fan got a copy of the vertex. `count` is the number of copies added.
    pub split_vertices: Repair,
    /// Non-triangle faces split into triangles because the arity was mixed, a face had more
    /// than 4 corners, or triangles were requested.
    pub triangulated_faces: Repair,
    /// Triangles produced by triangulating those faces.
    pub triangles_from_polygons: usize,
    /// Explicit edges ([`crate::PolyMesh::edges`]) dropped because an end vertex was dropped or
    /// both ends were merged into one vertex.
    pub dropped_edges: Repair,
}

/// `1234567` as `"1,234,567"`.
fn thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::with_capacity(s.len() + s.len() / 3);
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn examples<T: fmt::Debug>(r: &Repair<T>, what: &str) -> String {
    let list: Vec<String> = r.examples.iter().map(|e| format!("{e:?}")).collect();
    let more = if r.count > r.examples.len() { ", ..." } else { "" };
    format!(" ({what} {}{more})", list.join(", "))
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{} {}", thousands(n), if n == 1 { one } else { many })
}

impl RepairReport {
    /// True if the input was already a valid mesh of the output type.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.lines().is_empty()
    }

    /// One line per repair applied, e.g. `"merged 1,113 duplicate vertices (e.g. vertex
    /// 12, 40, ...)"`; empty if nothing was changed.
    #[must_use]
    pub fn lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut line = |r: &Repair, verb: &str, one: &str, many: &str, what: &str| {
            if !r.is_empty() {
                out.push(format!("{verb} {}{}", plural(r.count, one, many), examples(r, what)));
            }
        };
        line(&self.merged_vertices, "merged", "duplicate vertex", "duplicate vertices", "e.g. vertex");
        line(&self.shortened_faces, "removed repeated corners from", "face", "faces", "e.g. face");
        line(&self.degenerate_faces, "dropped", "degenerate face", "degenerate faces", "e.g. face");
        line(&self.duplicate_faces, "dropped", "duplicate face", "duplicate faces", "e.g. face");
        line(&self.unreferenced_vertices, "dropped", "unreferenced vertex", "unreferenced vertices", "e.g. vertex");
        if !self.triangulated_faces.is_empty() {
            out.push(format!(
                "triangulated {} into {}{}",
                plural(self.triangulated_faces.count, "polygon", "polygons"),
                plural(self.triangles_from_polygons, "triangle", "triangles"),
                examples(&self.triangulated_faces, "e.g. face")
            ));
        }
        if !self.non_manifold_edges.is_empty() {
            out.push(format!(
                "cut the mesh along {}{}",
                plural(self.non_manifold_edges.count, "non-manifold edge", "non-manifold edges"),
                examples(&self.non_manifold_edges, "e.g. vertices")
            ));
        }
        let mut line = |r: &Repair, verb: &str, one: &str, many: &str, what: &str| {
            if !r.is_empty() {
                out.push(format!("{verb} {}{}", plural(r.count, one, many), examples(r, what)));
            }
        };
        line(&self.split_vertices, "split non-manifold vertices into", "extra copy", "extra copies", "e.g. vertex");
        line(&self.flipped_faces, "flipped", "face", "faces", "e.g. face");
        line(&self.dropped_edges, "dropped", "explicit edge", "explicit edges", "e.g. edge");
        out
    }
}

impl fmt::Display for RepairReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let lines = self.lines();
        if lines.is_empty() {
            return f.write_str("no repairs");
        }
        f.write_str(&lines.join("\n"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thousands_separators() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(1000), "1,000");
        assert_eq!(thousands(1_113), "1,113");
        assert_eq!(thousands(1_234_567), "1,234,567");
    }

    #[test]
    fn lines_name_counts_and_examples() {
        let mut r = RepairReport::default();
        assert!(r.is_empty());
        assert_eq!(r.to_string(), "no repairs");
        for v in 0..1113 {
            r.merged_vertices.add(v);
        }
        r.non_manifold_edges.add([3, 9]);
        let lines = r.lines();
        assert_eq!(lines[0], "merged 1,113 duplicate vertices (e.g. vertex 0, 1, 2, 3, 4, ...)");
        assert_eq!(lines[1], "cut the mesh along 1 non-manifold edge (e.g. vertices [3, 9])");
        assert!(!r.is_empty());
    }
}

//! Wavefront OBJ: polygons of any arity, read and written as they are.
//!
//! Read: `v x y z [w]` (extra values such as `w` or vertex colours are ignored), `f`/`fo`
//! with `v`, `v/vt`, `v/vt/vn` or `v//vn` corners, positive (1-based, may point forward) or
//! negative (relative to the vertices read so far) indices, and `l` polylines, whose
//! consecutive vertex pairs go to [`PolyMesh::edges`]. Every other statement (`vt`, `vn`,
//! `o`, `g`, `s`, `usemtl`, `mtllib`, `p`, free-form geometry, unknown keywords) is skipped.
//! All faces index the one global position list: objects and groups never split or
//! renumber vertices. `#` starts a comment anywhere on a line. Line continuation with `\`
//! is not supported.
//!
//! Written: one `v` line per vertex, one `f` line per face, one `l` line per edge.
//! Vertex scalars are not written (OBJ has no place for them).

use super::error::{shown, Location, ReadErrorKind, LIMIT};
use super::text::{parse_f64, parse_i64, push_f32, push_f64, push_u64, Sink};
use super::{Precision, WriteOptions};
use crate::PolyMesh;
use glam::DVec3;
use std::io::{self, Write};

/// A positive index that pointed past the vertices read so far; checked at the end.
struct ForwardRef {
    line: u64,
    element: &'static str,
    item: u64,
    written: i64,
}

struct Reader {
    mesh: PolyMesh,
    forward: Vec<ForwardRef>,
    corner_buf: Vec<u32>,
}

/// Reads an OBJ file.
pub(crate) fn read(data: &[u8]) -> Result<PolyMesh, ReadErrorKind> {
    let mut r = Reader { mesh: PolyMesh::new(), forward: Vec::new(), corner_buf: Vec::new() };
    for (i, raw) in data.split(|&b| b == b'\n').enumerate() {
        let line_no = i as u64 + 1;
        let line = match raw.iter().position(|&b| b == b'#') {
            Some(p) => &raw[..p],
            None => raw,
        };
        let mut toks = line.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty());
        let Some(kw) = toks.next() else { continue };
        match kw {
            b"v" => r.vertex(line_no, &mut toks)?,
            b"f" | b"fo" => r.face(line_no, &mut toks)?,
            b"l" => r.polyline(line_no, &mut toks)?,
            _ => {}
        }
    }
    if r.mesh.positions.is_empty() && r.mesh.face_count() == 0 && r.mesh.edges.is_empty() {
        // Nothing read: an empty or comment-only file is an empty mesh, but control bytes
        // (NUL, ...) mean binary data, which no OBJ file has: say so rather than return an
        // empty mesh.
        if let Some(at) = data.iter().position(|&b| is_binary(b)) {
            let line = data[..at].iter().filter(|&&b| b == b'\n').count() as u64 + 1;
            return Err(ReadErrorKind::NotText { at: Location::Line(line), byte: data[at], format: "OBJ" });
        }
    }
    let n = r.mesh.positions.len() as u64;
    // Forward references are recorded in file order, so the first failure is the earliest.
    if let Some(f) = r.forward.iter().find(|f| f.written as u64 > n) {
        return Err(ReadErrorKind::IndexOutOfRange {
            at: Location::Line(f.line),
            element: f.element,
            item: f.item,
            index: f.written,
            vertex_count: n,
        });
    }
    Ok(r.mesh)
}

/// A control byte that text files do not contain (whitespace, form feed, vertical tab and
/// the DOS end-of-file mark 0x1a excepted).
fn is_binary(b: u8) -> bool {
    (b < 0x20 && !matches!(b, b'\t' | b'\n' | 0x0b | 0x0c | b'\r' | 0x1a)) || b == 0x7f
}

impl Reader {
    fn vertex<'a>(&mut self, line: u64, toks: &mut impl Iterator<Item = &'a [u8]>) -> Result<(), ReadErrorKind> {
        let mut c = [0.0f64; 3];
        for v in &mut c {
            let t = toks.next().ok_or_else(|| ReadErrorKind::BadNumber {
                at: Location::Line(line),
                expected: "vertex coordinate",
                found: "end of line".into(),
            })?;
            *v = parse_f64(t).ok_or_else(|| ReadErrorKind::BadNumber {
                at: Location::Line(line),
                expected: "vertex coordinate",
                found: shown(t),
            })?;
        }
        let vertex = self.mesh.positions.len() as u64;
        if let Some(&value) = c.iter().find(|x| !x.is_finite()) {
            return Err(ReadErrorKind::NonFiniteCoordinate { at: Location::Line(line), vertex, value });
        }
        if vertex >= u64::from(u32::MAX) {
            return Err(ReadErrorKind::ExceedsLimit {
                at: Location::Line(line),
                what: "vertex",
                count: vertex + 1,
                max: LIMIT,
            });
        }
        self.mesh.positions.push(DVec3::from_array(c));
        Ok(())
    }

    /// Resolves one `v[/vt[/vn]]` reference to a 0-based vertex index.
    fn index(&mut self, line: u64, element: &'static str, item: u64, tok: &[u8]) -> Result<u32, ReadErrorKind> {
        let v = tok.split(|&b| b == b'/').next().unwrap_or(tok);
        let written = parse_i64(v).ok_or_else(|| ReadErrorKind::BadNumber {
            at: Location::Line(line),
            expected: "vertex index",
            found: shown(tok),
        })?;
        let n = self.mesh.positions.len() as i64;
        let out_of_range = || ReadErrorKind::IndexOutOfRange {
            at: Location::Line(line),
            element,
            item,
            index: written,
            vertex_count: n as u64,
        };
        let resolved = if written > 0 {
            if written > n {
                if written >= i64::from(u32::MAX) {
                    return Err(out_of_range());
                }
                self.forward.push(ForwardRef { line, element, item, written });
            }
            written - 1
        } else if written < 0 && n + written >= 0 {
            n + written
        } else {
            return Err(out_of_range());
        };
        // 0 <= resolved < u32::MAX - 1 by the checks above
        Ok(resolved as u32)
    }

    fn refs<'a>(
        &mut self,
        line: u64,
        element: &'static str,
        item: u64,
        toks: &mut impl Iterator<Item = &'a [u8]>,
    ) -> Result<(), ReadErrorKind> {
        self.corner_buf.clear();
        for t in toks {
            let v = self.index(line, element, item, t)?;
            self.corner_buf.push(v);
        }
        Ok(())
    }

    fn face<'a>(&mut self, line: u64, toks: &mut impl Iterator<Item = &'a [u8]>) -> Result<(), ReadErrorKind> {
        let item = self.mesh.face_count() as u64;
        self.refs(line, "face", item, toks)?;
        if self.corner_buf.is_empty() {
            return Err(ReadErrorKind::BadNumber {
                at: Location::Line(line),
                expected: "vertex index",
                found: "end of line".into(),
            });
        }
        let total = self.mesh.corners.len() as u64 + self.corner_buf.len() as u64;
        if total >= u64::from(u32::MAX) {
            return Err(ReadErrorKind::ExceedsLimit {
                at: Location::Line(line),
                what: "face corner",
                count: total,
                max: LIMIT,
            });
        }
        self.mesh.corners.extend_from_slice(&self.corner_buf);
        self.mesh.starts.push(self.mesh.corners.len() as u32);
        Ok(())
    }

    fn polyline<'a>(&mut self, line: u64, toks: &mut impl Iterator<Item = &'a [u8]>) -> Result<(), ReadErrorKind> {
        let item = self.mesh.edges.len() as u64;
        self.refs(line, "polyline", item, toks)?;
        for w in self.corner_buf.windows(2) {
            self.mesh.edges.push([w[0], w[1]]);
        }
        Ok(())
    }
}

/// Writes an OBJ file. The mesh must have passed [`super::check_writable`]; faces need at
/// least one corner (checked there too).
pub(crate) fn write(mesh: &PolyMesh, w: &mut dyn Write, opts: &WriteOptions) -> io::Result<()> {
    let mut s = Sink::new(w);
    writeln!(
        s.buf,
        "# written by quadlod: {} vertices, {} faces, {} edges",
        mesh.vertex_count(),
        mesh.face_count(),
        mesh.edges.len()
    )?;
    let f32_text = opts.precision == Precision::F32;
    for p in &mesh.positions {
        s.buf.push(b'v');
        for c in p.to_array() {
            s.buf.push(b' ');
            if f32_text {
                push_f32(&mut s.buf, c as f32);
            } else {
                push_f64(&mut s.buf, c);
            }
        }
        s.buf.push(b'\n');
        s.maybe_flush()?;
    }
    for face in mesh.faces() {
        s.buf.push(b'f');
        for &v in face {
            s.buf.push(b' ');
            push_u64(&mut s.buf, u64::from(v) + 1);
        }
        s.buf.push(b'\n');
        s.maybe_flush()?;
    }
    for &[a, b] in &mesh.edges {
        s.buf.extend_from_slice(b"l ");
        push_u64(&mut s.buf, u64::from(a) + 1);
        s.buf.push(b' ');
        push_u64(&mut s.buf, u64::from(b) + 1);
        s.buf.push(b'\n');
        s.maybe_flush()?;
    }
    s.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_str(s: &str) -> Result<PolyMesh, ReadErrorKind> {
        read(s.as_bytes())
    }

    #[test]
    fn keeps_polygons_and_resolves_all_index_forms() {
        let src = "# c\nmtllib a.mtl\no one\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 1.0\nvt 0 0\nvn 0 0 1\n\
                   g grp\nusemtl m\ns 1\nf 1/1/1 2/1/1 3//1 4\nv 2 0 0\nf -4 -1 2 # trailing comment\n\
                   l 1 2 3\nf 1 2 3 4 5\n";
        let m = read_str(src).unwrap();
        assert_eq!(m.vertex_count(), 5);
        assert_eq!(m.face(0), &[0, 1, 2, 3]);
        assert_eq!(m.face(1), &[1, 4, 1]);
        assert_eq!(m.face(2), &[0, 1, 2, 3, 4]);
        assert_eq!(m.edges, vec![[0, 1], [1, 2]]);
    }

    #[test]
    fn forward_references_are_allowed_and_checked_at_the_end() {
        let m = read_str("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
        assert_eq!(m.face(0), &[0, 1, 2]);
        let e = read_str("f 1 2 4\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap_err();
        assert!(
            matches!(e, ReadErrorKind::IndexOutOfRange { at: Location::Line(1), index: 4, vertex_count: 3, .. }),
            "{e}"
        );
    }

    #[test]
    fn rejects_bad_indices_and_coordinates_with_lines() {
        let e = read_str("v 0 0 0\nf 0 1 1\n").unwrap_err();
        assert!(matches!(e, ReadErrorKind::IndexOutOfRange { at: Location::Line(2), index: 0, .. }), "{e}");
        let e = read_str("v 0 0 0\nv 1 0 0\nf -3 1 2\n").unwrap_err();
        assert!(matches!(e, ReadErrorKind::IndexOutOfRange { index: -3, vertex_count: 2, .. }), "{e}");
        let e = read_str("v 0 0 0\nv 1 nan 0\n").unwrap_err();
        assert!(matches!(e, ReadErrorKind::NonFiniteCoordinate { at: Location::Line(2), vertex: 1, .. }), "{e}");
        let e = read_str("v 0 0 1e999\n").unwrap_err();
        assert!(matches!(e, ReadErrorKind::NonFiniteCoordinate { .. }), "{e}");
        let e = read_str("v 0 0\n").unwrap_err();
        assert!(matches!(e, ReadErrorKind::BadNumber { at: Location::Line(1), .. }), "{e}");
        let e = read_str("v 0 0 0\nf a b c\n").unwrap_err();
        assert!(matches!(e, ReadErrorKind::BadNumber { at: Location::Line(2), .. }), "{e}");
        let e = read_str("v 0 0 0\nf\n").unwrap_err();
        assert!(matches!(e, ReadErrorKind::BadNumber { .. }), "{e}");
        let e = read_str("v 0 0 0\nf 1 99999999999999\n").unwrap_err();
        assert!(matches!(e, ReadErrorKind::IndexOutOfRange { .. }), "{e}");
    }

    #[test]
    fn binary_data_without_statements_is_not_an_empty_mesh() {
        let e = read(b"# a comment\n\x00\x01\x02garbage\n").unwrap_err();
        assert!(matches!(e, ReadErrorKind::NotText { at: Location::Line(2), byte: 0, format: "OBJ" }), "{e}");
        assert!(e.to_string().contains("is this an OBJ file?"), "{e}");
        // comments, unknown statements and Latin-1 text are still an empty mesh
        let m = read(b"# caf\xe9\nmtllib x.mtl\nfoo bar\n\x1a").unwrap();
        assert_eq!((m.vertex_count(), m.face_count()), (0, 0));
        // binary bytes in a file with vertices are skipped as before
        let m = read(b"v 0 0 0\n\x00\x01\n").unwrap();
        assert_eq!(m.vertex_count(), 1);
    }

    #[test]
    fn write_then_read_is_identity() {
        let mut m = PolyMesh::from_faces(
            vec![DVec3::new(0.1, -2.5e-7, 3.0), DVec3::X, DVec3::Y, DVec3::new(1e300, 1.0 / 3.0, -0.0)],
            &[vec![0, 1, 2], vec![0, 2, 1, 3]],
        );
        m.edges = vec![[0, 3], [2, 1]];
        let mut out = Vec::new();
        write(&m, &mut out, &WriteOptions::default()).unwrap();
        let back = read(&out).unwrap();
        assert_eq!(back.positions.len(), 4);
        for (a, b) in m.positions.iter().zip(&back.positions) {
            assert_eq!(a.to_array().map(f64::to_bits), b.to_array().map(f64::to_bits));
        }
        assert_eq!(back, m);
    }
}

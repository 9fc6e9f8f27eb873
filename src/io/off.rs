//! Object File Format (OFF, Geomview / Princeton).
//!
//! Read: an optional `[ST][C][N]OFF` keyword (`OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF`, ...;
//! a file may also start directly with the counts), the counts `nv nf [ne]` on the keyword's
//! line or the next, then one vertex per line (the first three numbers are the position; the
//! rest of the line - normal, colour, texture coordinate - is ignored) and one face per line
//! (`n i0 .. i(n-1)`, 0-based; the rest of the line, an optional colour, is ignored). `#`
//! starts a comment. Tokens other than comments after the last face are an error
//! ([`ReadErrorKind::TrailingData`]): the header counts must describe the whole file.
//!
//! **Not supported**, each a [`ReadErrorKind::Unsupported`] error: `OFF BINARY` (its byte
//! order and face layout differ between writers - Geomview writes big-endian with a colour
//! count per face, pmp-library native-endian without - so it cannot be read unambiguously;
//! convert it to PLY), `4OFF` (homogeneous coordinates) and `nOFF` (other dimensions).
//!
//! Written: `OFF`, the counts (edge count 0, as most writers do), one vertex and one face
//! per line. Vertex scalars and edges are not written.

use super::error::{shown, Location, ReadErrorKind, LIMIT};
use super::text::{parse_f64, parse_i64, parse_u64, push_f32, push_f64, push_u64, Sink, Tokens};
use super::{Precision, WriteOptions};
use crate::PolyMesh;
use glam::DVec3;
use std::io::{self, Write};

/// Minimum bytes of one vertex line ("0 0 0" plus a separator) and one face ("0" plus one).
const MIN_VERTEX_BYTES: u64 = 6;
const MIN_FACE_BYTES: u64 = 2;
/// Minimum bytes per face index (a digit plus a separator).
const MIN_INDEX_BYTES: u64 = 2;

fn eof(t: &Tokens<'_>, expected: &'static str) -> ReadErrorKind {
    ReadErrorKind::UnexpectedEof { at: Location::Line(t.line()), expected }
}

fn count(t: &mut Tokens<'_>, tok: Option<&[u8]>, expected: &'static str) -> Result<u64, ReadErrorKind> {
    let tok = tok.ok_or_else(|| eof(t, expected))?;
    parse_u64(tok).ok_or_else(|| ReadErrorKind::BadNumber { at: Location::Line(t.line()), expected, found: shown(tok) })
}

/// Reads an OFF file.
pub(crate) fn read(data: &[u8]) -> Result<PolyMesh, ReadErrorKind> {
    let mut t = Tokens::new(data, 0, 1, Some(b'#'));
    let first = t.next_token().ok_or_else(|| eof(&t, "OFF header"))?;
    let nv = if let Some(prefix) = first.strip_suffix(b"OFF") {
        let rest = prefix.strip_prefix(b"ST").unwrap_or(prefix);
        let rest = rest.strip_prefix(b"C").unwrap_or(rest);
        let rest = rest.strip_prefix(b"N").unwrap_or(rest);
        if !rest.is_empty() {
            return Err(ReadErrorKind::Unsupported {
                at: Location::Line(t.line()),
                what: "OFF variant",
                found: shown(first),
            });
        }
        let tok = t.next_token();
        if tok == Some(&b"BINARY"[..]) {
            return Err(ReadErrorKind::Unsupported {
                at: Location::Line(t.line()),
                what: "OFF variant",
                found: format!("{} BINARY", shown(first)),
            });
        }
        count(&mut t, tok, "vertex count")?
    } else if first.first().is_some_and(u8::is_ascii_digit) {
        count(&mut t, Some(first), "vertex count")?
    } else {
        return Err(ReadErrorKind::BadMagic { expected: "OFF", found: shown(first) });
    };
    let tok = t.next_token();
    let nf = count(&mut t, tok, "face count")?;
    if let Some(tok) = t.next_on_line() {
        count(&mut t, Some(tok), "edge count")?; // value unused, but must be a count
    }
    t.skip_line();

    let needed = nv.saturating_mul(MIN_VERTEX_BYTES).saturating_add(nf.saturating_mul(MIN_FACE_BYTES));
    // The last line may lack its newline.
    if needed > t.left() + 1 {
        return Err(ReadErrorKind::CountsTooLarge {
            at: Location::Line(t.line()),
            vertices: nv,
            faces: nf,
            needed,
            left: t.left(),
        });
    }
    if nv >= u64::from(u32::MAX) {
        return Err(ReadErrorKind::ExceedsLimit {
            at: Location::Line(t.line()),
            what: "vertex",
            count: nv,
            max: LIMIT,
        });
    }
    // Both counts are now bounded by the file size.
    let mut mesh = PolyMesh::new();
    mesh.positions.reserve(nv as usize);
    mesh.starts.reserve(nf as usize);
    for vertex in 0..nv {
        let mut c = [0.0f64; 3];
        for x in &mut c {
            let tok = t.next_token().ok_or_else(|| eof(&t, "vertex coordinate"))?;
            *x = parse_f64(tok).ok_or_else(|| ReadErrorKind::BadNumber {
                at: Location::Line(t.line()),
                expected: "vertex coordinate",
                found: shown(tok),
            })?;
        }
        if let Some(&value) = c.iter().find(|x| !x.is_finite()) {
            return Err(ReadErrorKind::NonFiniteCoordinate { at: Location::Line(t.line()), vertex, value });
        }
        mesh.positions.push(DVec3::from_array(c));
        t.skip_line();
    }
    for face in 0..nf {
        let tok = t.next_token();
        let n = count(&mut t, tok, "face vertex count")?;
        let needed = n.saturating_mul(MIN_INDEX_BYTES);
        if needed > t.left() + 1 {
            return Err(ReadErrorKind::TooLarge {
                at: Location::Line(t.line()),
                what: "face vertex",
                count: n,
                needed,
                left: t.left(),
            });
        }
        if mesh.corners.len() as u64 + n >= u64::from(u32::MAX) {
            return Err(ReadErrorKind::ExceedsLimit {
                at: Location::Line(t.line()),
                what: "face corner",
                count: mesh.corners.len() as u64 + n,
                max: LIMIT,
            });
        }
        for _ in 0..n {
            let tok = t.next_token().ok_or_else(|| eof(&t, "face vertex index"))?;
            let index = parse_i64(tok).ok_or_else(|| ReadErrorKind::BadNumber {
                at: Location::Line(t.line()),
                expected: "face vertex index",
                found: shown(tok),
            })?;
            if index < 0 || index as u64 >= nv {
                return Err(ReadErrorKind::IndexOutOfRange {
                    at: Location::Line(t.line()),
                    element: "face",
                    item: face,
                    index,
                    vertex_count: nv,
                });
            }
            mesh.corners.push(index as u32);
        }
        mesh.starts.push(mesh.corners.len() as u32);
        t.skip_line(); // optional face colour
    }
    if t.next_token().is_some() {
        return Err(ReadErrorKind::TrailingData { at: Location::Line(t.line()), bytes: t.left() + 1 });
    }
    Ok(mesh)
}

/// Writes an OFF file. The mesh must have passed [`super::check_writable`].
pub(crate) fn write(mesh: &PolyMesh, w: &mut dyn Write, opts: &WriteOptions) -> io::Result<()> {
    let mut s = Sink::new(w);
    writeln!(s.buf, "OFF\n{} {} 0", mesh.vertex_count(), mesh.face_count())?;
    let f32_text = opts.precision == Precision::F32;
    for p in &mesh.positions {
        for (i, c) in p.to_array().into_iter().enumerate() {
            if i > 0 {
                s.buf.push(b' ');
            }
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
        push_u64(&mut s.buf, face.len() as u64);
        for &v in face {
            s.buf.push(b' ');
            push_u64(&mut s.buf, u64::from(v));
        }
        s.buf.push(b'\n');
        s.maybe_flush()?;
    }
    s.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_headers_comments_and_colours() {
        let src = "# comment\nCOFF\n# another\n4 2 5\n0 0 0 255 0 0 255\n1 0 0 255 0 0 255\n\
                   1 1 0 1 1 1 1\n0 1 0 1 1 1 1\n3 0 1 2 0.5 0.5 0.5\n3 0 2 3\n";
        let m = read(src.as_bytes()).unwrap();
        assert_eq!(m.vertex_count(), 4);
        assert_eq!(m.face(0), &[0, 1, 2]);
        assert_eq!(m.face(1), &[0, 2, 3]);
        let m2 = read(b"OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2").unwrap();
        assert_eq!(m2.face_count(), 1);
        let m3 = read(b"3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
        assert_eq!(m3.face_count(), 1);
        assert!(read(b"NOFF\n1 0 0\n0 0 0 0 0 1\n").is_ok());
    }

    #[test]
    fn rejects_malformed_files_with_the_right_kind() {
        let e = |s: &[u8]| read(s).unwrap_err();
        assert!(matches!(e(b"OFF BINARY\n"), ReadErrorKind::Unsupported { .. }));
        assert!(matches!(e(b"4OFF\n"), ReadErrorKind::Unsupported { .. }));
        assert!(matches!(e(b"PLY\n"), ReadErrorKind::BadMagic { .. }));
        assert!(matches!(e(b""), ReadErrorKind::UnexpectedEof { .. }));
        assert!(matches!(
            e(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
            ReadErrorKind::IndexOutOfRange { index: 3, .. }
        ));
        assert!(matches!(
            e(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n"),
            ReadErrorKind::IndexOutOfRange { index: -1, .. }
        ));
        assert!(matches!(
            e(b"OFF\n3 1 0\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n"),
            ReadErrorKind::NonFiniteCoordinate { vertex: 1, at: Location::Line(4), .. }
        ));
        assert!(matches!(
            e(b"OFF\n3 1 0\n0 0 0\n1 0 0\n"),
            ReadErrorKind::CountsTooLarge { .. } | ReadErrorKind::UnexpectedEof { .. }
        ));
        assert!(matches!(e(b"OFF\n99999999999 1 0\n0 0 0\n"), ReadErrorKind::CountsTooLarge { .. }));
        assert!(matches!(e(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n"), ReadErrorKind::TooLarge { .. }));
        assert!(matches!(
            e(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n"),
            ReadErrorKind::TrailingData { .. }
        ));
        assert!(matches!(e(b"OFF\n3 x 0\n"), ReadErrorKind::BadNumber { .. }));
    }

    #[test]
    fn counts_past_the_end_name_both_counts() {
        let e = read(b"OFF\n49 3 0\n0 0 0\n").unwrap_err();
        assert!(matches!(e, ReadErrorKind::CountsTooLarge { vertices: 49, faces: 3, needed: 300, left: 6, .. }), "{e}");
        assert_eq!(
            e.to_string(),
            "line 3: 49 vertices and 3 faces need at least 300 bytes but only 6 remain (truncated?)"
        );
    }

    #[test]
    fn write_then_read_is_identity() {
        let m = PolyMesh::from_faces(
            vec![DVec3::new(0.1, 0.2, 0.3), DVec3::new(1.0 / 3.0, 0.0, 7e-9), DVec3::Y, DVec3::Z],
            &[vec![0, 1, 2, 3], vec![3, 2, 1]],
        );
        let mut out = Vec::new();
        write(&m, &mut out, &WriteOptions::default()).unwrap();
        assert_eq!(read(&out).unwrap(), m);
    }
}

//! The base mesh encoding (spec §7): faces in order, each corner either a new vertex (with
//! its position as a residual against a prediction) or a back reference.

use super::bytes::{put_svarint, put_varint, Cursor};
use super::error::{DecodeError, DecodeErrorKind};
use super::mesh::LevelMesh;

/// The prediction of a new vertex at corner `i` of a face whose corners `0..i` are `q`.
fn predict(mesh_pos: &[[i32; 3]], q: &[u32; 4], i: usize, last: [i32; 3]) -> [i64; 3] {
    let p = |v: u32| {
        let x = mesh_pos[v as usize];
        [x[0] as i64, x[1] as i64, x[2] as i64]
    };
    match i {
        0 => [last[0] as i64, last[1] as i64, last[2] as i64],
        3 => {
            let (a, b, c) = (p(q[0]), p(q[1]), p(q[2]));
            [a[0] + c[0] - b[0], a[1] + c[1] - b[1], a[2] + c[2] - b[2]]
        }
        _ => p(q[i - 1]),
    }
}

/// Encodes `faces` over `pos`; vertices must be numbered in order of first appearance.
///
/// # Panics
/// If they are not (a caller bug).
pub(crate) fn encode(faces: &[[u32; 4]], pos: &[[i32; 3]]) -> Vec<u8> {
    let mut out = Vec::with_capacity(faces.len() * 8);
    let mut next = 0u32;
    let mut last = [0i32; 3];
    for q in faces {
        for i in 0..4 {
            let v = q[i];
            if v == next {
                put_varint(&mut out, 0);
                let pr = predict(pos, q, i, last);
                for a in 0..3 {
                    put_svarint(&mut out, pos[v as usize][a] as i64 - pr[a]);
                }
                last = pos[v as usize];
                next += 1;
            } else {
                assert!(v < next, "base vertices must be numbered in order of first appearance");
                put_varint(&mut out, (next - v) as u64);
            }
        }
    }
    out
}

/// Decodes a base mesh of `faces` quads and `vertices` vertices into `m` (empty) and checks
/// that it is a valid quad mesh. `at` is the section's file offset (for errors).
///
/// # Errors
/// Malformed bytes, a reference to a vertex not yet defined, counts that differ, trailing
/// bytes, positions off the grid, or an invalid mesh.
pub(crate) fn decode(data: &[u8], at: u64, faces: u32, vertices: u32, m: &mut LevelMesh) -> Result<(), DecodeError> {
    let mut c = Cursor::new(data, at);
    let mut last = [0i32; 3];
    m.reserve(vertices, faces);
    for _ in 0..faces {
        let mut q = [0u32; 4];
        for i in 0..4 {
            let next = m.vertex_count();
            let code = c.varint_max("base corner", next as u64)? as u32;
            if code == 0 {
                if next >= vertices {
                    return Err(c.err(DecodeErrorKind::OutOfRange {
                        what: "base vertex count",
                        value: next as u64 + 1,
                        max: vertices as u64,
                    }));
                }
                q[i] = next;
                let pr = predict(&m.pos, &q, i, last);
                let mut p = [0i32; 3];
                for a in 0..3 {
                    let x = pr[a] + c.svarint("base position")? as i64;
                    if x < 0 || x > m.grid_max as i64 {
                        return Err(c.err(DecodeErrorKind::OutOfRange {
                            what: "base coordinate",
                            value: x.max(0) as u64,
                            max: m.grid_max as u64,
                        }));
                    }
                    p[a] = x as i32;
                }
                m.push_vertex(p);
                last = p;
            } else {
                q[i] = next - code;
            }
        }
        for i in 0..4 {
            for j in i + 1..4 {
                if q[i] == q[j] {
                    return Err(c.err(DecodeErrorKind::BadBase(super::error::RecordFault::RepeatedCorner {
                        face: m.face_count(),
                        vertex: q[i],
                    })));
                }
            }
        }
        m.push_face(q);
    }
    if m.vertex_count() != vertices {
        return Err(c.err(DecodeErrorKind::Mismatch {
            what: "base vertices",
            found: m.vertex_count() as u64,
            expected: vertices as u64,
        }));
    }
    if c.remaining() > 0 {
        return Err(c.err(DecodeErrorKind::TrailingBytes { what: "base mesh", count: c.remaining() as u64 }));
    }
    for v in 0..vertices {
        m.check_vertex(v).map_err(|f| DecodeError { offset: at, kind: DecodeErrorKind::BadBase(f) })?;
    }
    Ok(())
}

/// [`decode`] for the readers.
///
/// # Errors
/// See [`decode`].
pub(crate) fn decode_pub(
    data: &[u8],
    at: u64,
    faces: u32,
    vertices: u32,
    m: &mut LevelMesh,
) -> Result<(), DecodeError> {
    decode(data, at, faces, vertices, m)
}

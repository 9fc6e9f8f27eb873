use super::*;
use crate::io::{PlyEncoding, Precision, WriteOptions};
use crate::PolyMesh;
use glam::DVec3;

const ASCII: &str = "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info x\r\n\
element vertex 4\r\nproperty float x\r\nproperty float y\r\nproperty double z\r\nproperty uchar quality\r\n\
property list uchar float uvs\r\nproperty float nz\r\n\
element material 2\r\nproperty list int int ids\r\nproperty float shine\r\n\
element face 2\r\nproperty int flags\r\nproperty list uchar uint vertex_indices\r\nproperty list uchar float texcoord\r\n\
element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\nproperty uchar red\r\n\
end_header\r\n\
0 0 0 1 2 0.5 0.5 1\r\n1 0 0 2 0 1\r\n1 1 0 3 1 9 1\r\n0 1 0.1 4 0 1\r\n\
3 1 2 3 0.5\r\n0 1.5\r\n\
7 3 0 1 2 0\r\n7 4 0 2 3 1 2 0 0\r\n\
0 3 255\r\n";

fn expected() -> PolyMesh {
    let mut m = PolyMesh::from_faces(
        vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::new(0.0, 1.0, 0.1)],
        &[vec![0, 1, 2], vec![0, 2, 3, 1]],
    );
    m.vertex_scalars.insert("quality".into(), vec![1.0, 2.0, 3.0, 4.0]);
    m.vertex_scalars.insert("nz".into(), vec![1.0, 1.0, 1.0, 1.0]);
    m.edges = vec![[0, 3]];
    m
}

/// The same file in a binary encoding, written value by value.
fn binary(big: bool) -> Vec<u8> {
    let header = ASCII.split("end_header\r\n").next().unwrap().replace(
        "format ascii 1.0",
        if big { "format binary_big_endian 1.0" } else { "format binary_little_endian 1.0" },
    );
    let mut out = header.into_bytes();
    out.extend_from_slice(b"end_header\n");
    macro_rules! put {
        ($v:expr) => {
            if big {
                out.extend_from_slice(&$v.to_be_bytes())
            } else {
                out.extend_from_slice(&$v.to_le_bytes())
            }
        };
    }
    type Row = ([f32; 2], f64, u8, &'static [f32], f32);
    let verts: [Row; 4] = [
        ([0.0, 0.0], 0.0, 1, &[0.5, 0.5], 1.0),
        ([1.0, 0.0], 0.0, 2, &[], 1.0),
        ([1.0, 1.0], 0.0, 3, &[9.0], 1.0),
        ([0.0, 1.0], 0.1, 4, &[], 1.0),
    ];
    for (xy, z, q, uvs, nz) in verts {
        put!(xy[0]);
        put!(xy[1]);
        put!(z);
        out.push(q);
        out.push(uvs.len() as u8);
        for u in uvs {
            put!(*u);
        }
        put!(nz);
    }
    put!(3i32);
    for i in [1i32, 2, 3] {
        put!(i);
    }
    put!(0.5f32);
    put!(0i32);
    put!(1.5f32);
    for (flags, idx, tex) in [(7i32, &[0u32, 1, 2][..], &[][..]), (7, &[0, 2, 3, 1][..], &[2.0f32, 0.0][..])] {
        put!(flags);
        out.push(idx.len() as u8);
        for i in idx {
            put!(*i);
        }
        out.push(tex.len() as u8);
        for t in tex {
            put!(*t);
        }
    }
    put!(0i32);
    put!(3i32);
    out.push(255);
    out
}

#[test]
fn ascii_reads_all_properties_and_skips_other_elements() {
    assert_eq!(read(ASCII.as_bytes()).unwrap(), expected());
}

#[test]
fn binary_little_and_big_endian_read_the_same_mesh() {
    assert_eq!(read(&binary(false)).unwrap(), expected());
    assert_eq!(read(&binary(true)).unwrap(), expected());
    // a trailing newline after binary data is tolerated
    let mut b = binary(false);
    b.push(b'\n');
    assert_eq!(read(&b).unwrap(), expected());
}

#[test]
fn every_truncation_of_a_binary_file_is_an_error() {
    let b = binary(true);
    let mut checked = 0;
    for n in 0..b.len() {
        assert!(read(&b[..n]).is_err(), "accepted {n}-byte prefix");
        checked += 1;
    }
    assert!(checked > 200, "only {checked} prefixes");
}

fn err(s: &str) -> ReadErrorKind {
    read(s.as_bytes()).unwrap_err()
}

const HEAD: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n";

#[test]
fn malformed_headers_give_typed_errors() {
    assert!(matches!(err("plx\n"), ReadErrorKind::BadMagic { .. }));
    assert!(matches!(err("ply\nelement vertex 0\nend_header\n"), ReadErrorKind::BadHeader { .. }));
    assert!(matches!(err("ply\nformat binary_middle_endian 1.0\n"), ReadErrorKind::Unsupported { .. }));
    assert!(matches!(err("ply\nformat ascii 2.0\n"), ReadErrorKind::Unsupported { .. }));
    assert!(matches!(
        err("ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\n"),
        ReadErrorKind::Unsupported { .. }
    ));
    assert!(matches!(
        err("ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\n"),
        ReadErrorKind::Unsupported { .. }
    ));
    assert!(matches!(err("ply\nformat ascii 1.0\nproperty float x\n"), ReadErrorKind::BadHeader { .. }));
    assert!(matches!(
        err("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"),
        ReadErrorKind::UnexpectedEof { .. }
    ));
    assert!(matches!(
        err("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n"),
        ReadErrorKind::BadHeader { .. }
    ));
    assert!(matches!(err("ply\nformat ascii 1.0\nelement vertex -1\n"), ReadErrorKind::BadHeader { .. }));
    assert!(matches!(err("ply\nformat ascii 1.0\nbogus\n"), ReadErrorKind::BadHeader { .. }));
    assert!(matches!(err(&format!("{HEAD}property float x\n")), ReadErrorKind::BadHeader { .. }));
    let no_list = format!("{HEAD}element face 1\nproperty int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n1\n");
    assert!(matches!(err(&no_list), ReadErrorKind::BadHeader { .. }));
}

#[test]
fn malformed_bodies_give_typed_errors() {
    let body = |faces: &str| {
        format!(
            "{HEAD}element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n{faces}"
        )
    };
    assert!(read(body("3 0 1 2\n").as_bytes()).is_ok());
    assert!(matches!(
        err(&body("3 0 1 3\n")),
        ReadErrorKind::IndexOutOfRange { index: 3, vertex_count: 3, at: Location::Line(13), .. }
    ));
    assert!(matches!(err(&body("3 0 1 -1\n")), ReadErrorKind::IndexOutOfRange { index: -1, .. }));
    assert!(matches!(err(&body("300 0 1 2\n")), ReadErrorKind::BadNumber { .. }));
    assert!(matches!(err(&body("3 0 1\n")), ReadErrorKind::UnexpectedEof { .. } | ReadErrorKind::TooLarge { .. }));
    assert!(matches!(err(&body("3 0 1 2\n3 0 1 2\n")), ReadErrorKind::TrailingData { .. }));
    assert!(matches!(err(&body("3 0 x 2\n")), ReadErrorKind::BadNumber { .. }));
    let nan = format!("{HEAD}end_header\n0 0 0\n1 nan 0\n0 1 0\n");
    assert!(matches!(err(&nan), ReadErrorKind::NonFiniteCoordinate { vertex: 1, at: Location::Line(9), .. }));
    // other vertex scalars are data: NaN and infinities are kept
    let inf = format!("{HEAD}property float q\nend_header\n0 0 0 0\n1 0 0 inf\n0 1 0 nan\n");
    let q = &read(inf.as_bytes()).unwrap().vertex_scalars["q"];
    assert_eq!(q[..2], [0.0, f64::INFINITY]);
    assert!(q[2].is_nan());
    let nan_x = format!("{HEAD}property float q\nend_header\n0 0 0 0\nnan 0 0 1\n0 1 0 0\n");
    assert!(matches!(err(&nan_x), ReadErrorKind::NonFiniteCoordinate { vertex: 1, .. }));
    let huge = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    assert!(matches!(err(huge), ReadErrorKind::TooLarge { count: 4_000_000_000, .. }));
    let huge_list = b"ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n\
                     element face 1\nproperty list uint int vertex_indices\nend_header\n\xff\xff\xff\xff";
    assert!(matches!(read(huge_list).unwrap_err(), ReadErrorKind::TooLarge { .. }));
    // zero-property elements with absurd counts are skipped without looping
    let empty_el = format!("{HEAD}element nothing 18446744073709551615\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
    assert_eq!(read(empty_el.as_bytes()).unwrap().vertex_count(), 3);
}

#[test]
fn writers_round_trip_exactly_in_both_encodings_and_precisions() {
    let mut m = expected();
    m.positions[1] = DVec3::new(1.0 / 3.0, 1e-300, -0.0); // not f32-exact
    m.vertex_scalars.insert("density".into(), vec![0.1, 0.2, 0.3, 1e10]);
    let mut n = 0;
    for enc in [PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian] {
        for precision in [Precision::Auto, Precision::F64] {
            let opts = WriteOptions { ply_encoding: enc, precision };
            let mut out = Vec::new();
            write(&m, &mut out, &opts).unwrap();
            let back = read(&out).unwrap();
            assert_eq!(back, m, "{opts:?}");
            for (a, b) in m.positions.iter().zip(&back.positions) {
                assert_eq!(a.to_array().map(f64::to_bits), b.to_array().map(f64::to_bits), "{opts:?}");
            }
            n += 1;
        }
    }
    assert_eq!(n, 4);
    // Auto writes f32-exact columns as float, others as double
    let mut out = Vec::new();
    write(&m, &mut out, &WriteOptions::default()).unwrap();
    let text = String::from_utf8_lossy(&out[..300]);
    assert!(text.contains("property double x") && text.contains("property float quality"), "{text}");
    // F32 rounds once; rewriting the result is then exact
    let opts = WriteOptions { precision: Precision::F32, ..WriteOptions::ascii() };
    let mut out = Vec::new();
    write(&m, &mut out, &opts).unwrap();
    let once = read(&out).unwrap();
    let mut out2 = Vec::new();
    write(&once, &mut out2, &opts).unwrap();
    assert_eq!(out, out2);
}

#[test]
fn non_finite_scalars_round_trip_through_every_encoding() {
    let mut m = expected();
    let values = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0];
    m.vertex_scalars.insert("quality".into(), values.clone());
    // a double column too: a NaN with a payload that f32 cannot hold
    let payload = f64::from_bits(0x7ff8_0000_dead_beef);
    m.vertex_scalars.insert("wide".into(), vec![payload, 1.0 / 3.0, f64::NAN, 1.0]);
    crate::io::check_writable(&m, crate::io::Format::Ply).unwrap();
    for enc in [PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian] {
        for precision in [Precision::Auto, Precision::F64] {
            let opts = WriteOptions { ply_encoding: enc, precision };
            let mut out = Vec::new();
            write(&m, &mut out, &opts).unwrap();
            let back = read(&out).unwrap_or_else(|e| panic!("{opts:?}: {e}"));
            for (name, want) in &m.vertex_scalars {
                let got = &back.vertex_scalars[name];
                for (a, b) in want.iter().zip(got) {
                    // binary keeps the bits; text keeps the value (NaN's payload and sign
                    // have no text form)
                    let same = a.to_bits() == b.to_bits() || enc == PlyEncoding::Ascii && a.is_nan() && b.is_nan();
                    assert!(same, "{opts:?} {name}: {a} ({:#x}) read back as {b} ({:#x})", a.to_bits(), b.to_bits());
                }
            }
            let mut again = Vec::new();
            write(&back, &mut again, &opts).unwrap();
            assert!(again == out, "{opts:?}: second write differs");
        }
    }
}

#[test]
fn a_file_ending_inside_the_header_says_so() {
    for src in ["ply", "ply\r", "pl", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x"] {
        let e = err(src);
        assert!(matches!(e, ReadErrorKind::UnexpectedEof { .. }), "{src:?}: {e}");
        assert!(e.to_string().contains("end_header") && e.to_string().contains("truncated"), "{src:?}: {e}");
    }
    assert!(matches!(err("plyx\n"), ReadErrorKind::BadMagic { .. }));
    assert!(matches!(err(""), ReadErrorKind::BadMagic { .. }));
}

//! The properties every parser target checks (shared by the targets through `#[path]`).
//!
//! 1. Reading arbitrary bytes never panics (libFuzzer reports panics and sanitizer faults).
//! 2. If the bytes parse, validation with default repairs and with none never panics; a
//!    validated mesh satisfies its invariants, its maps are consistent, and validating its
//!    output again with no repairs succeeds and changes nothing.
//! 3. If the bytes parse, every writer that accepts the mesh produces bytes that read back
//!    to the same mesh (positions bit for bit, faces, and the edges and scalars the format
//!    carries), and writing those again gives the same bytes.

use quadlod::io::{self, Format, PlyEncoding, Precision, WriteOptions};
use quadlod::{validate, PolyMesh, RepairOptions, ValidMesh};

fn same(a: &PolyMesh, b: &PolyMesh, format: Format, label: &str) {
    assert_eq!(a.positions.len(), b.positions.len(), "{label}: vertex count");
    for (i, (p, q)) in a.positions.iter().zip(&b.positions).enumerate() {
        assert_eq!(p.to_array().map(f64::to_bits), q.to_array().map(f64::to_bits), "{label}: vertex {i}");
    }
    assert_eq!(a.corners, b.corners, "{label}: corners");
    assert_eq!(a.face_count(), b.face_count(), "{label}: faces");
    assert!(a.faces().eq(b.faces()), "{label}: faces");
    if format != Format::Off {
        assert_eq!(a.edges, b.edges, "{label}: edges");
    }
    if format == Format::Ply {
        // Scalars may be NaN (they are data): compare bit patterns, except that ASCII text
        // keeps a NaN but not its sign or payload.
        let same_value = |x: f64, y: f64| x.to_bits() == y.to_bits() || x.is_nan() && y.is_nan() && label.contains("ascii");
        assert!(a.vertex_scalars.keys().eq(b.vertex_scalars.keys()), "{label}: scalar names");
        for ((name, x), y) in a.vertex_scalars.iter().zip(b.vertex_scalars.values()) {
            assert_eq!(x.len(), y.len(), "{label}: scalar {name:?} length");
            for (v, (&p, &q)) in x.iter().zip(y).enumerate() {
                assert!(same_value(p, q), "{label}: scalar {name:?} of vertex {v}: {p} ({:#x}) became {q} ({:#x})", p.to_bits(), q.to_bits());
            }
        }
    }
}

pub fn check(data: &[u8], format: Format) {
    let Ok(m) = io::read_mesh_bytes(data, format, "fuzz") else { return };
    let _ = validate(&m, &RepairOptions::none());
    if let Ok(v) = validate(&m, &RepairOptions::default()) {
        match &v.mesh {
            ValidMesh::Tri(t) => t.assert_invariants(),
            ValidMesh::Quad(q) => q.assert_invariants(),
        }
        assert_eq!(v.vertex_origin.len(), v.mesh.vertex_count());
        for (o, &i) in v.vertex_origin.iter().enumerate() {
            assert_eq!(v.mesh.positions()[o], m.positions[i as usize]);
        }
        let again = validate(&v.mesh.to_poly(), &RepairOptions::none()).expect("validated output must validate again");
        assert!(again.report.is_empty(), "second pass repaired: {}", again.report);
        assert_eq!(again.mesh, v.mesh);
    }
    let writers = [
        (Format::Obj, WriteOptions::default(), "obj"),
        (Format::Off, WriteOptions::default(), "off"),
        (Format::Ply, WriteOptions::ascii(), "ply-ascii"),
        (Format::Ply, WriteOptions::default(), "ply-binary"),
        (Format::Ply, WriteOptions::default().with_ply_encoding(PlyEncoding::Ascii).with_precision(Precision::F64), "ply-ascii-f64"),
    ];
    for (wf, opts, label) in writers {
        let mut out = Vec::new();
        if io::write_mesh_to(&mut out, &m, wf, &opts).is_err() {
            continue;
        }
        let back = io::read_mesh_bytes(&out, wf, label).unwrap_or_else(|e| panic!("{label}: own output unreadable: {e}"));
        same(&m, &back, wf, label);
        let mut again = Vec::new();
        io::write_mesh_to(&mut again, &back, wf, &opts).expect("rewrite");
        assert!(again == out, "{label}: second write differs");
    }
}

//! Readers and writers on committed fixtures, the malformed corpus, round trips, random
//! mutations, the shared real meshes, and the `convert` command.

use crate::common::shared_meshes;
use glam::DVec3;
use proptest::prelude::*;
use quadlod::io::{self, Format, PlyEncoding, Precision, ReadErrorKind, WriteErrorKind, WriteOptions};
use quadlod::{validate, MeshError, PolyMesh, RepairOptions};
use std::path::{Path, PathBuf};

pub fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

fn read(name: &str) -> PolyMesh {
    io::read_mesh(data(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// The variant name of a read error, for table-driven tests.
fn read_kind(e: &ReadErrorKind) -> &'static str {
    match e {
        ReadErrorKind::Io { .. } => "Io",
        ReadErrorKind::UnknownExtension { .. } => "UnknownExtension",
        ReadErrorKind::BadMagic { .. } => "BadMagic",
        ReadErrorKind::BadHeader { .. } => "BadHeader",
        ReadErrorKind::UnexpectedEof { .. } => "UnexpectedEof",
        ReadErrorKind::BadNumber { .. } => "BadNumber",
        ReadErrorKind::IndexOutOfRange { .. } => "IndexOutOfRange",
        ReadErrorKind::NonFiniteCoordinate { .. } => "NonFiniteCoordinate",
        ReadErrorKind::Unsupported { .. } => "Unsupported",
        ReadErrorKind::TooLarge { .. } => "TooLarge",
        ReadErrorKind::TrailingData { .. } => "TrailingData",
        ReadErrorKind::Gltf { .. } => "Gltf",
        ReadErrorKind::GltfData { .. } => "GltfData",
        ReadErrorKind::CountsTooLarge { .. } => "CountsTooLarge",
        ReadErrorKind::NotText { .. } => "NotText",
        ReadErrorKind::NotGlb { .. } => "NotGlb",
        ReadErrorKind::GlbLength { .. } => "GlbLength",
        ReadErrorKind::GlbChunk { .. } => "GlbChunk",
        ReadErrorKind::GltfPrimitive { .. } => "GltfPrimitive",
        ReadErrorKind::NoTrianglePrimitives { .. } => "NoTrianglePrimitives",
        _ => "other",
    }
}

/// The variant name of a mesh error.
pub fn mesh_kind(e: &MeshError) -> &'static str {
    match e {
        MeshError::Empty { .. } => "Empty",
        MeshError::NonFiniteCoordinate { .. } => "NonFiniteCoordinate",
        MeshError::IndexOutOfRange { .. } => "IndexOutOfRange",
        MeshError::TooFewCorners { .. } => "TooFewCorners",
        MeshError::RepeatedVertex { .. } => "RepeatedVertex",
        MeshError::NonManifoldEdge { .. } => "NonManifoldEdge",
        MeshError::InconsistentOrientation { .. } => "InconsistentOrientation",
        MeshError::NonManifoldVertex { .. } => "NonManifoldVertex",
        MeshError::IsolatedVertex { .. } => "IsolatedVertex",
        MeshError::ZeroAreaFace { .. } => "ZeroAreaFace",
        MeshError::DuplicateFace { .. } => "DuplicateFace",
        MeshError::NonOrientable { .. } => "NonOrientable",
        _ => "other",
    }
}

fn assert_same_positions(a: &PolyMesh, b: &PolyMesh, what: &str) {
    assert_eq!(a.positions.len(), b.positions.len(), "{what}: vertex count");
    for (i, (p, q)) in a.positions.iter().zip(&b.positions).enumerate() {
        assert_eq!(p.to_array().map(f64::to_bits), q.to_array().map(f64::to_bits), "{what}: vertex {i}");
    }
}

#[test]
fn cube_reads_the_same_from_every_format() {
    let obj = read("cube.obj");
    assert_eq!(obj.vertex_count(), 8);
    assert_eq!(obj.arity_histogram(), vec![(4, 6)]);
    assert_eq!(obj.edges, vec![[0, 1], [1, 2], [2, 6]]);
    let off = read("cube.off");
    assert_eq!((&off.positions, &off.starts, &off.corners), (&obj.positions, &obj.starts, &obj.corners));
    let ascii = read("cube_ascii.ply");
    assert_eq!((&ascii.positions, &ascii.corners, &ascii.edges), (&obj.positions, &obj.corners, &obj.edges));
    let names: Vec<&str> = ascii.vertex_scalars.keys().map(String::as_str).collect();
    assert_eq!(names, ["nx", "ny", "nz", "quality"]);
    assert_eq!(ascii.vertex_scalars["quality"], (0..8).map(|i| f64::from(i * 10)).collect::<Vec<_>>());
    assert_eq!(read("cube_le.ply"), ascii);
    assert_eq!(read("cube_be.ply"), ascii);
}

#[test]
fn mixed_polygons_keep_their_arity() {
    let m = read("mixed.obj");
    assert_eq!(m.arity_histogram(), vec![(3, 1), (4, 1), (5, 1)]);
    assert_eq!(m.face(0), &[0, 1, 2, 3, 4]);
}

#[test]
fn gltf_scene_applies_node_transforms_and_keeps_orientation() {
    let text = read("scene.gltf");
    let glb = read("scene.glb");
    assert_eq!(text, glb);
    // node 1: mesh 0 (4 + 3 vertices, 3 triangles; the LINES primitive is skipped) moved
    // by +10 x; node 2: mesh 0 rotated 90 degrees about z and scaled 2; node 3: the strip
    // (4 vertices, 2 triangles) mirrored in x
    assert_eq!(text.vertex_count(), 7 + 7 + 4);
    assert_eq!(text.arity_histogram(), vec![(3, 8)]);
    assert_eq!(text.positions[0].to_array(), [10.0, 0.0, 0.0]);
    let rotated = text.positions[8]; // (1, 0, 0) of the second instance
    assert!((rotated - glam::DVec3::new(0.0, 2.0, 0.0)).length() < 1e-6, "{rotated}");
    assert_eq!(text.positions[15].to_array(), [-1.0, 0.0, 2.0]);
    // every triangle faces +z: the mirror's winding was reversed
    for (f, t) in text.faces().enumerate() {
        let p = |i: usize| text.positions[t[i] as usize];
        let n = (p(1) - p(0)).cross(p(2) - p(0));
        assert!(n.z > 0.0, "triangle {f} faces {n}");
    }
    assert!(io::read_mesh_bytes(&std::fs::read(data("scene.glb")).unwrap(), Format::Glb, "x.glb").is_ok());
}

/// What reading (or validating) a malformed file must give.
enum Expect {
    /// `read_mesh` fails with this kind.
    Read(&'static str),
    /// Reading works; `validate` with default repairs fails with this kind.
    Default(&'static str),
    /// Reading and default validation work; `validate` with no repairs fails with this kind.
    Strict(&'static str),
}

const CORPUS: &[(&str, Expect)] = &[
    ("truncated_vertex.obj", Expect::Read("BadNumber")),
    ("nan.obj", Expect::Read("NonFiniteCoordinate")),
    ("inf.obj", Expect::Read("NonFiniteCoordinate")),
    ("index_out_of_range.obj", Expect::Read("IndexOutOfRange")),
    ("index_zero.obj", Expect::Read("IndexOutOfRange")),
    ("negative_past_start.obj", Expect::Read("IndexOutOfRange")),
    ("bad_number.obj", Expect::Read("BadNumber")),
    ("empty.obj", Expect::Default("Empty")),
    ("only_comments.obj", Expect::Default("Empty")),
    ("binary_garbage.obj", Expect::Read("NotText")),
    ("moebius.obj", Expect::Default("NonOrientable")),
    ("nonmanifold.obj", Expect::Strict("NonManifoldEdge")),
    ("degenerate.obj", Expect::Strict("ZeroAreaFace")),
    ("truncated_le.ply", Expect::Read("TooLarge")),
    ("truncated_header.ply", Expect::Read("UnexpectedEof")),
    ("bad_magic.ply", Expect::Read("BadMagic")),
    ("missing_format.ply", Expect::Read("BadHeader")),
    ("unsupported_format.ply", Expect::Read("Unsupported")),
    ("unsupported_type.ply", Expect::Read("Unsupported")),
    ("nan.ply", Expect::Read("NonFiniteCoordinate")),
    ("index_out_of_range.ply", Expect::Read("IndexOutOfRange")),
    ("negative_index.ply", Expect::Read("IndexOutOfRange")),
    ("count_too_small.ply", Expect::Read("TrailingData")),
    ("count_too_large.ply", Expect::Read("IndexOutOfRange")),
    ("huge_vertex_count.ply", Expect::Read("TooLarge")),
    ("huge_list_count.ply", Expect::Read("TooLarge")),
    ("empty_header_only.ply", Expect::Default("Empty")),
    ("bad_uchar.ply", Expect::Read("BadNumber")),
    ("off_binary.off", Expect::Read("Unsupported")),
    ("bad_magic.off", Expect::Read("BadMagic")),
    ("truncated.off", Expect::Read("UnexpectedEof")),
    ("counts_past_end.off", Expect::Read("CountsTooLarge")),
    ("huge_count.off", Expect::Read("CountsTooLarge")),
    ("index_out_of_range.off", Expect::Read("IndexOutOfRange")),
    ("nan.off", Expect::Read("NonFiniteCoordinate")),
    ("trailing.off", Expect::Read("TrailingData")),
    ("empty.off", Expect::Default("Empty")),
    ("bowtie_strict.off", Expect::Strict("NonManifoldVertex")),
    ("oob_accessor.gltf", Expect::Read("GltfData")),
    ("bad_position_accessor.gltf", Expect::Read("GltfData")),
    ("node_cycle.gltf", Expect::Read("GltfData")),
    ("bad_base64.gltf", Expect::Read("GltfData")),
    ("bad_uri.gltf", Expect::Read("GltfData")),
    ("draco_required.gltf", Expect::Read("Unsupported")),
    ("not_json.gltf", Expect::Read("Gltf")),
    ("truncated.glb", Expect::Read("GlbLength")),
    ("bad_version.glb", Expect::Read("Unsupported")),
    ("short_length.glb", Expect::Read("BadHeader")),
    ("bad_index.glb", Expect::Read("GltfData")),
];

#[test]
fn every_malformed_file_gives_the_expected_error() {
    let dir = data("malformed");
    let mut on_disk: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    on_disk.sort();
    let mut listed: Vec<String> = CORPUS.iter().map(|(n, _)| n.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed, "tests/data/malformed and the CORPUS table disagree");
    let mut checked = 0;
    let mut wrong = Vec::new();
    for (name, expect) in CORPUS {
        let read = io::read_mesh(dir.join(name));
        let got = match (&read, expect) {
            (Err(e), Expect::Read(_)) => read_kind(&e.kind),
            (Err(e), _) => panic!("{name}: unexpected read error {e}"),
            (Ok(_), Expect::Read(want)) => panic!("{name}: read succeeded, expected {want}"),
            (Ok(m), Expect::Default(_)) => match validate(m, &RepairOptions::default()) {
                Err(e) => mesh_kind(&e),
                Ok(_) => panic!("{name}: validation succeeded"),
            },
            (Ok(m), Expect::Strict(_)) => {
                validate(m, &RepairOptions::default())
                    .unwrap_or_else(|e| panic!("{name}: default repairs failed: {e}"));
                match validate(m, &RepairOptions::none()) {
                    Err(e) => mesh_kind(&e),
                    Ok(_) => panic!("{name}: strict validation succeeded"),
                }
            }
        };
        let (Expect::Read(want) | Expect::Default(want) | Expect::Strict(want)) = expect;
        if got != *want {
            let mut msg = String::new();
            let mut e: Option<&dyn std::error::Error> = read.as_ref().err().map(|e| e as _);
            while let Some(x) = e {
                msg += &format!("{x}; ");
                e = x.source();
            }
            wrong.push(format!("{name}: got {got}, want {want} ({msg})"));
        }
        checked += 1;
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert_eq!(checked, 49);
}

#[test]
fn read_errors_name_the_file_and_the_place() {
    let e = io::read_mesh(data("malformed/nan.obj")).unwrap_err();
    let s = e.to_string();
    assert!(s.contains("nan.obj") && s.contains("line 2") && s.contains("vertex 1"), "{s}");
    let e = io::read_mesh(data("malformed/nan.ply")).unwrap_err();
    assert!(e.to_string().contains("byte ") && e.to_string().contains("vertex 0"), "{e}");
    let e = io::read_mesh(data("cube.stl")).unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::UnknownExtension { .. }), "{e}");
    let e = io::read_mesh(data("no-such-file.obj")).unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::Io { .. }), "{e}");
}

/// Every writable format and option set.
fn writers() -> Vec<(Format, WriteOptions, &'static str)> {
    let ply = |enc, precision| WriteOptions::default().with_ply_encoding(enc).with_precision(precision);
    vec![
        (Format::Obj, WriteOptions::default(), "obj"),
        (Format::Off, WriteOptions::default(), "off"),
        (Format::Ply, ply(PlyEncoding::Ascii, Precision::Auto), "ply-ascii"),
        (Format::Ply, ply(PlyEncoding::BinaryLittleEndian, Precision::Auto), "ply-binary"),
        (Format::Ply, ply(PlyEncoding::BinaryLittleEndian, Precision::F64), "ply-binary-f64"),
        (Format::Ply, ply(PlyEncoding::Ascii, Precision::F64), "ply-ascii-f64"),
    ]
}

/// Writes and reads back; checks what the format carries is identical.
fn assert_round_trip(m: &PolyMesh, what: &str) -> usize {
    let mut n = 0;
    for (format, opts, label) in writers() {
        let mut bytes = Vec::new();
        io::write_mesh_to(&mut bytes, m, format, &opts).unwrap_or_else(|e| panic!("{what} -> {label}: {e}"));
        let back = io::read_mesh_bytes(&bytes, format, label).unwrap_or_else(|e| panic!("{what} -> {label}: {e}"));
        assert_same_positions(m, &back, &format!("{what} -> {label}"));
        assert_eq!((&back.starts, &back.corners), (&m.starts, &m.corners), "{what} -> {label}: faces");
        if format != Format::Off {
            assert_eq!(back.edges, m.edges, "{what} -> {label}: edges");
        }
        if format == Format::Ply {
            assert_eq!(back.vertex_scalars, m.vertex_scalars, "{what} -> {label}: scalars");
        } else {
            assert!(back.vertex_scalars.is_empty());
        }
        // a second round trip gives the same bytes (the writers are deterministic)
        let mut again = Vec::new();
        io::write_mesh_to(&mut again, &back, format, &opts).unwrap();
        assert_eq!(again, bytes, "{what} -> {label}: second write differs");
        n += 1;
    }
    n
}

const VALID: &[(&str, Format)] = &[
    ("cube.obj", Format::Obj),
    ("mixed.obj", Format::Obj),
    ("torus.obj", Format::Obj),
    ("cube.off", Format::Off),
    ("cube_ascii.ply", Format::Ply),
    ("cube_le.ply", Format::Ply),
    ("cube_be.ply", Format::Ply),
    ("scene.gltf", Format::Gltf),
    ("scene.glb", Format::Glb),
    ("fin.obj", Format::Obj),
    ("bowtie.off", Format::Off),
];

#[test]
fn read_write_read_is_the_identity_for_every_fixture_and_writer() {
    let mut n = 0;
    for (name, _) in VALID {
        n += assert_round_trip(&read(name), name);
    }
    assert_eq!(n, VALID.len() * writers().len());
}

#[test]
fn write_mesh_picks_the_format_from_the_extension_and_replaces_atomically() {
    let dir = std::env::temp_dir().join(format!("quadlod-io-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let m = read("cube_le.ply");
    for ext in ["OBJ", "off", "Ply"] {
        let p = dir.join(format!("out.{ext}"));
        io::write_mesh(&p, &m, &WriteOptions::default()).unwrap();
        let back = io::read_mesh(&p).unwrap();
        assert_eq!(back.corners, m.corners, "{ext}");
    }
    let e = io::write_mesh(dir.join("out.gltf"), &m, &WriteOptions::default()).unwrap_err();
    assert!(matches!(e.kind, io::WriteErrorKind::UnknownExtension { .. }), "{e}");
    let mut bad = m.clone();
    bad.corners[0] = 99;
    let p = dir.join("out.OBJ");
    let before = std::fs::read(&p).unwrap();
    let e = io::write_mesh(&p, &bad, &WriteOptions::default()).unwrap_err();
    assert!(matches!(e.kind, io::WriteErrorKind::InvalidMesh { .. }), "{e}");
    assert_eq!(std::fs::read(&p).unwrap(), before, "a failed write changed the file");
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 3, "temporary files left behind: {left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn valid_bytes() -> Vec<(Vec<u8>, Format)> {
    VALID.iter().map(|(n, f)| (std::fs::read(data(n)).unwrap(), *f)).collect()
}

/// Reads mutated bytes; whatever parses must validate or fail cleanly and round-trip.
fn check_mutant(bytes: &[u8], format: Format) {
    let Ok(m) = io::read_mesh_bytes(bytes, format, "mutant") else { return };
    if let Ok(v) = validate(&m, &RepairOptions::default()) {
        assert_eq!(v.vertex_origin.len(), v.mesh.vertex_count());
    }
    let _ = validate(&m, &RepairOptions::none());
    for (wf, opts, label) in writers() {
        let mut out = Vec::new();
        if io::write_mesh_to(&mut out, &m, wf, &opts).is_err() {
            continue; // e.g. an OBJ face with no corners read from a PLY
        }
        let back =
            io::read_mesh_bytes(&out, wf, label).unwrap_or_else(|e| panic!("{label}: own output unreadable: {e}"));
        assert_same_positions(&m, &back, label);
        assert_eq!(back.corners, m.corners, "{label}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn random_byte_mutations_never_panic(
        which in 0usize..11,
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
    ) {
        let files = valid_bytes();
        prop_assert_eq!(files.len(), 11);
        let (mut bytes, format) = files[which].clone();
        for (at, b) in &edits {
            let i = at.index(bytes.len());
            bytes[i] = *b;
        }
        if truncate {
            bytes.truncate(cut.index(bytes.len() + 1));
        }
        check_mutant(&bytes, format);
    }
}

#[test]
fn every_prefix_of_every_fixture_reads_or_fails_cleanly() {
    let mut n = 0;
    for (bytes, format) in valid_bytes() {
        for len in 0..bytes.len() {
            check_mutant(&bytes[..len], format);
            n += 1;
        }
    }
    assert!(n > 9000, "only {n} prefixes");
}

/// `(file, vertices, faces, arity histogram)` from `../shared/data/meshes/MANIFEST.md`.
type ManifestRow = (&'static str, usize, usize, &'static [(usize, usize)]);
const MANIFEST: &[ManifestRow] = &[
    ("bunny.obj", 35_947, 69_451, &[(3, 69_451)]),
    ("fertility.off", 4_994, 10_000, &[(3, 10_000)]),
    ("fandisk.obj", 6_475, 12_946, &[(3, 12_946)]),
    ("fandisk_quad.off", 766, 764, &[(4, 764)]),
    ("moai.obj", 17_385, 34_766, &[(3, 34_766)]),
    ("demosthenes.obj", 8_394, 16_719, &[(3, 16_719)]),
    ("spot_quad.obj", 2_930, 2_928, &[(4, 2_928)]),
    ("spot_control.obj", 188, 180, &[(3, 4), (4, 160), (5, 16)]),
    ("amo.ply", 90_112, 180_220, &[(3, 180_220)]),
    ("knight.off", 502, 1_000, &[(3, 1_000)]),
    ("woody.obj", 694, 1_267, &[(3, 1_267)]),
    ("beetle.obj", 1_148, 2_053, &[(3, 2_053)]),
];

#[test]
fn shared_meshes_match_the_manifest_and_validate() {
    let Some(dir) = shared_meshes() else {
        println!("skipped: ../shared/data/meshes not found");
        return;
    };
    let mut checked = 0;
    for &(name, nv, nf, arity) in MANIFEST {
        let m = io::read_mesh(dir.join(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((m.vertex_count(), m.face_count()), (nv, nf), "{name}");
        assert_eq!(m.arity_histogram(), arity, "{name}");
        let v = validate(&m, &RepairOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let r = &v.report;
        match name {
            "bunny.obj" => {
                assert_eq!(r.unreferenced_vertices.count, 1_113);
                assert_eq!(v.mesh.vertex_count(), 34_834);
            }
            "beetle.obj" => {
                assert_eq!(r.non_manifold_edges.count, 47, "{r}");
                assert_eq!(v.mesh.face_count(), 2_053, "no face may be lost");
            }
            "spot_control.obj" => {
                assert_eq!(r.triangulated_faces.count, 176);
                assert_eq!(v.mesh.face_count(), 4 + 160 * 2 + 16 * 3);
            }
            _ => assert!(r.is_empty(), "{name}: {r}"),
        }
        let want_arity = if arity == [(4, nf)] { 4 } else { 3 };
        assert_eq!(v.mesh.arity(), want_arity, "{name}");
        checked += 1;
    }
    assert_eq!(checked, MANIFEST.len());
}

#[test]
fn small_shared_meshes_round_trip_through_every_writer() {
    let Some(dir) = shared_meshes() else {
        println!("skipped: ../shared/data/meshes not found");
        return;
    };
    let mut n = 0;
    for name in ["knight.off", "spot_control.obj", "fandisk_quad.off", "beetle.obj", "spot_quad.obj"] {
        n += assert_round_trip(&io::read_mesh(dir.join(name)).unwrap(), name);
    }
    assert_eq!(n, 5 * writers().len());
}

/// Runs the `quadlod` binary; returns (exit code, stderr).
fn quadlod(args: &[&std::ffi::OsStr]) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_quadlod")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn convert_writes_repairs_reports_and_refuses_bad_input() {
    let dir = std::env::temp_dir().join(format!("quadlod-convert-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let os = |p: &Path| p.as_os_str().to_owned();
    let s = |t: &str| std::ffi::OsString::from(t);

    // a clean quad mesh: converted silently except the summary, stays quads
    let out = dir.join("cube.ply");
    let (code, err) = quadlod(&[&s("convert"), &os(&data("cube.obj")), &os(&out)]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(err.trim(), format!("wrote {}: 8 vertices, 6 quads", out.display()));
    let back = io::read_mesh(&out).unwrap();
    assert_eq!(back.arity_histogram(), vec![(4, 6)]);
    assert_eq!(back.edges.len(), 3, "explicit edges are kept");

    // repairs are reported, ASCII PLY on request
    let out = dir.join("fin.ply");
    let (code, err) = quadlod(&[&s("convert"), &s("--ascii"), &os(&data("fin.obj")), &os(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("fin.obj: cut the mesh along 1 non-manifold edge"), "{err}");
    assert!(std::fs::read(&out).unwrap().starts_with(b"ply\nformat ascii 1.0\n"));

    // no repairs: the defect is an error naming the file, and nothing is written
    let out = dir.join("fin-strict.off");
    let (code, err) = quadlod(&[&s("convert"), &s("--no-repair"), &os(&data("fin.obj")), &os(&out)]);
    assert_eq!(code, 1);
    assert!(err.contains("fin.obj") && err.contains("shared by 3 faces"), "{err}");
    assert!(!out.exists());

    // unreadable input: the error names the file and the line
    let (code, err) = quadlod(&[&s("convert"), &os(&data("malformed/nan.obj")), &os(&dir.join("x.obj"))]);
    assert_eq!(code, 1);
    assert!(err.contains("nan.obj: line 2: vertex 1 has a non-finite coordinate"), "{err}");

    // never overwrite the input, also when spelled differently
    let input = dir.join("in.off");
    std::fs::copy(data("bowtie.off"), &input).unwrap();
    let alias = dir.join(".").join("in.off");
    let (code, err) = quadlod(&[&s("convert"), &os(&input), &os(&alias)]);
    assert_eq!(code, 1);
    assert!(err.contains("refusing to overwrite"), "{err}");
    assert_eq!(std::fs::read(&input).unwrap(), std::fs::read(data("bowtie.off")).unwrap());

    // unknown output format
    let (code, err) = quadlod(&[&s("convert"), &os(&input), &os(&dir.join("x.stl"))]);
    assert_eq!(code, 1);
    assert!(err.contains("obj, ply, off or glb"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gltf_without_a_default_scene_reads_all_scenes_and_without_scenes_all_meshes() {
    let text = std::fs::read_to_string(data("scene.gltf")).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let read_json = |v: &serde_json::Value| io::read_mesh_bytes(v.to_string().as_bytes(), Format::Gltf, "edited.gltf");
    let full = read_json(&doc).unwrap();

    let mut no_default = doc.clone();
    no_default.as_object_mut().unwrap().remove("scene");
    assert_eq!(read_json(&no_default).unwrap(), full, "scene 1 is empty, so all scenes = scene 0");

    let mut no_scenes = no_default.clone();
    no_scenes.as_object_mut().unwrap().remove("scenes");
    let meshes = read_json(&no_scenes).unwrap();
    assert_eq!((meshes.vertex_count(), meshes.face_count()), (7 + 4, 3 + 2), "each mesh once");
    assert_eq!(meshes.positions[0].to_array(), [0.0, 0.0, 0.0], "untransformed");

    // required extensions that leave the geometry alone are accepted
    let mut unlit = doc.clone();
    unlit["extensionsUsed"] = serde_json::json!(["KHR_materials_unlit", "KHR_mesh_quantization"]);
    unlit["extensionsRequired"] = serde_json::json!(["KHR_materials_unlit", "KHR_mesh_quantization"]);
    assert_eq!(read_json(&unlit).unwrap(), full);
    let mut meshopt = doc;
    meshopt["extensionsUsed"] = serde_json::json!(["EXT_meshopt_compression"]);
    meshopt["extensionsRequired"] = serde_json::json!(["EXT_meshopt_compression"]);
    let e = read_json(&meshopt).unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::Unsupported { .. }), "{e}");
}

/// A command whose stdout is a closed pipe (`quadlod info F | head` after `head` has
/// exited) ends quietly with success: no panic message, no failure.
#[test]
fn a_closed_stdout_is_not_a_failure() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("format-spec/vectors/hole12.qlod");
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_quadlod"))
        .arg("info")
        .arg(&file)
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && stderr.is_empty(), "{:?}: {stderr}", out.status);
}

/// A closed stderr cuts the command short: exit code 1 (not a panic's 101), and the output
/// it was writing is not left behind.
#[test]
fn a_closed_stderr_fails_cleanly() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("format-spec/vectors/hole12.qlod");
    let dir = std::env::temp_dir().join(format!("quadlod-closed-stderr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("level.obj");
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_quadlod"))
        .arg("extract")
        .arg(&file)
        .arg("-o")
        .arg(&out)
        .stderr(writer)
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(1));
    // (the level is written before the summary line that fails, so it is there and whole)
    let entries: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(entries.iter().all(|n| !n.to_string_lossy().ends_with(".tmp")), "{entries:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// GLB output keeps the mesh as triangles: triangles as they are, quads on their shorter
/// diagonal, larger polygons fanned; positions rounded to `f32`; it reads back to exactly
/// that.
#[test]
fn glb_output_is_the_mesh_triangulated() {
    let mut m = PolyMesh::new();
    m.positions = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(2.0, 1.0, 0.0),
        DVec3::new(0.0, 1.0, 0.1),
        DVec3::new(3.0, 0.5, 0.0),
        DVec3::new(1.0, 2.0, 0.0),
        DVec3::new(0.1, 1.0 / 3.0, 0.0),
        DVec3::new(-1.0, 2.0, 0.0),
    ];
    m.push_face(&[0, 1, 2, 3]); // diagonals 0-2 (5) and 1-3 (5.01): 0-2
    m.push_face(&[1, 4, 2]);
    m.push_face(&[3, 2, 5, 7, 6]);
    let dir = std::env::temp_dir().join(format!("quadlod-glb-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("m.glb");
    io::write_mesh(&path, &m, &WriteOptions::default()).unwrap();
    let back = io::read_mesh(&path).unwrap();
    let tris: Vec<&[u32]> = back.faces().collect();
    assert_eq!(tris, [&[0, 1, 2][..], &[0, 2, 3], &[1, 4, 2], &[3, 2, 5], &[3, 5, 7], &[3, 7, 6]]);
    let want: Vec<DVec3> = m.positions.iter().map(|p| p.as_vec3().as_dvec3()).collect();
    assert_eq!(back.positions, want);
    assert_ne!(back.positions[6], m.positions[6], "rounded to f32");
    // faces of fewer than three corners cannot be written; nothing is
    let mut bad = m.clone();
    bad.push_face(&[0, 1]);
    let out = dir.join("bad.glb");
    let e = io::write_mesh(&out, &bad, &WriteOptions::default()).unwrap_err();
    assert!(matches!(e.kind, WriteErrorKind::InvalidMesh { .. }), "{e}");
    assert!(e.to_string().contains("bad.glb"), "{e}");
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Standard base64 with padding (for data URIs in test documents).
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in bytes.chunks(3) {
        let n =
            (u32::from(c[0]) << 16) | (u32::from(*c.get(1).unwrap_or(&0)) << 8) | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            out.push(if k <= c.len() { A[(n >> (18 - 6 * k) & 63) as usize] as char } else { '=' });
        }
    }
    out
}

/// A glTF document with one mesh of one primitive of `mode`: `positions` as FLOAT VEC3
/// and, if given, `indices` as UNSIGNED_SHORT, both in buffer 0 (embedded as a data URI),
/// and the buffer's bytes.
fn gltf_doc(positions: &[[f32; 3]], indices: Option<&[u16]>, mode: u32) -> (serde_json::Value, Vec<u8>) {
    let mut buf: Vec<u8> = positions.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
    let pos_len = buf.len();
    let mut accessors = vec![serde_json::json!({
        "bufferView": 0, "componentType": 5126, "count": positions.len(), "type": "VEC3",
        "min": [-1e9, -1e9, -1e9], "max": [1e9, 1e9, 1e9],
    })];
    let mut views = vec![serde_json::json!({"buffer": 0, "byteOffset": 0, "byteLength": pos_len})];
    let mut prim = serde_json::json!({"attributes": {"POSITION": 0}, "mode": mode});
    if let Some(ix) = indices {
        buf.extend(ix.iter().flat_map(|i| i.to_le_bytes()));
        views.push(serde_json::json!({"buffer": 0, "byteOffset": pos_len, "byteLength": 2 * ix.len()}));
        accessors
            .push(serde_json::json!({"bufferView": 1, "componentType": 5123, "count": ix.len(), "type": "SCALAR"}));
        prim["indices"] = serde_json::json!(1);
    }
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": buf.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&buf))}],
        "bufferViews": views,
        "accessors": accessors,
        "meshes": [{"primitives": [prim]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    });
    (doc, buf)
}

const SQUARE: [[f32; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];

fn read_gltf(doc: &serde_json::Value) -> Result<PolyMesh, io::ReadError> {
    io::read_mesh_bytes(doc.to_string().as_bytes(), Format::Gltf, "t.gltf")
}

/// Runs `f` on another thread and waits at most `secs` for it: a reader that blocks (a
/// FIFO) or never ends (`/dev/zero`) fails the test instead of hanging it.
fn within<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || tx.send(f()).ok());
    rx.recv_timeout(std::time::Duration::from_secs(secs)).expect("the reader did not return in time")
}

#[test]
fn gltf_external_buffers_are_regular_files_read_up_to_byte_length() {
    let dir = crate::common::TempDir::new("gltf-ext");
    std::fs::create_dir_all(dir.path("sub")).unwrap();
    let (mut doc, buf) = gltf_doc(&SQUARE, Some(&[0, 1, 2, 0, 2, 3]), 4);
    let want = read_gltf(&doc).unwrap();
    // the file has more bytes than byteLength: only byteLength are read
    let mut long = buf.clone();
    long.extend_from_slice(&[0xAB; 4096]);
    std::fs::write(dir.path("long.bin"), &long).unwrap();
    std::fs::write(dir.path("short.bin"), &buf[..buf.len() - 1]).unwrap();
    let write = |name: &str, uri: &str, doc: &mut serde_json::Value| {
        doc["buffers"][0]["uri"] = serde_json::json!(uri);
        let path = dir.path(name);
        std::fs::write(&path, doc.to_string()).unwrap();
        path
    };
    // relative to the document's directory, wherever the process runs
    let path = write("sub/m.gltf", "../long.bin", &mut doc);
    assert_eq!(io::read_mesh(&path).unwrap(), want);
    // bytes past byteLength are not part of the buffer: a view reaching into them is an error
    let mut past = doc.clone();
    past["bufferViews"][1]["byteLength"] = serde_json::json!(12 + 64);
    let path = write("past.gltf", "long.bin", &mut past);
    let e = io::read_mesh(&path).unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::GltfData { what: "bufferView", .. }), "{e}");
    // a shorter file is an error naming it and byteLength
    let path = write("short.gltf", "short.bin", &mut doc);
    let e = io::read_mesh(&path).unwrap_err().to_string();
    assert!(e.contains("short.bin has 59 bytes, byteLength is 60"), "{e}");
    // a directory, and a rooted path (not relative to the document)
    let path = write("dir.gltf", "sub", &mut doc);
    let e = io::read_mesh(&path).unwrap_err().to_string();
    assert!(e.contains("expected a regular file") && e.contains("a directory"), "{e}");
    let path = write("abs.gltf", &dir.path("long.bin").to_string_lossy(), &mut doc);
    let e = io::read_mesh(&path).unwrap_err().to_string();
    assert!(e.contains("a relative path"), "{e}");
    // control characters from the document are escaped in the message
    let path = write("esc.gltf", "%1B%5B31mRED%0Afake", &mut doc);
    let e = io::read_mesh(&path).unwrap_err().to_string();
    assert!(!e.chars().any(char::is_control) && e.contains("\\u{1b}[31mRED\\nfake"), "{e}");
    #[cfg(unix)]
    {
        // /dev/zero never ends, a FIFO blocks: both are refused before they are opened
        let up = "../".repeat(dir.0.components().count() + 2);
        let path = write("zero.gltf", &format!("{up}dev/zero"), &mut doc);
        let e = within(20, move || io::read_mesh(&path).unwrap_err().to_string());
        assert!(
            e.contains("zero.gltf") && e.contains("expected a regular file") && e.contains("character device"),
            "{e}"
        );
        let fifo = dir.path("fifo.bin");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let path = write("fifo.gltf", "fifo.bin", &mut doc);
            let e = within(20, move || io::read_mesh(&path).unwrap_err().to_string());
            assert!(e.contains("a FIFO"), "{e}");
        }
    }
}

#[test]
fn gltf_embedded_buffers_are_cut_to_byte_length() {
    // a data URI longer than byteLength: the extra bytes are not part of the buffer
    let (mut doc, buf) = gltf_doc(&SQUARE, Some(&[0, 1, 2, 0, 2, 3]), 4);
    assert!(read_gltf(&doc).is_ok());
    doc["buffers"][0]["byteLength"] = serde_json::json!(buf.len() - 2);
    let e = read_gltf(&doc).unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::GltfData { what: "bufferView", index: 1, .. }), "{e}");
    doc["buffers"][0]["byteLength"] = serde_json::json!(buf.len() + 1);
    let e = read_gltf(&doc).unwrap_err().to_string();
    assert!(e.contains("the data URI has 60 bytes, byteLength is 61"), "{e}");
}

#[test]
fn gltf_primitives_must_make_whole_triangles() {
    let msg = |doc: &serde_json::Value| read_gltf(doc).unwrap_err().to_string();
    // TRIANGLES: 7 indices, or 4 vertices without indices
    let (doc, _) = gltf_doc(&SQUARE, Some(&[0, 1, 2, 0, 2, 3, 1]), 4);
    assert_eq!(msg(&doc), "t.gltf: glTF mesh 0 primitive 0: 7 indices is not a multiple of 3");
    let (doc, _) = gltf_doc(&SQUARE, None, 4);
    assert_eq!(msg(&doc), "t.gltf: glTF mesh 0 primitive 0: 4 vertices (no indices) is not a multiple of 3");
    // strips and fans need 3
    let (doc, _) = gltf_doc(&SQUARE, Some(&[0, 1]), 5);
    assert_eq!(
        msg(&doc),
        "t.gltf: glTF mesh 0 primitive 0: TRIANGLE_STRIP with 2 indices has no triangle (needs at least 3)"
    );
    let (doc, _) = gltf_doc(&SQUARE, Some(&[0, 1]), 6);
    assert!(msg(&doc).contains("TRIANGLE_FAN with 2 indices"), "{}", msg(&doc));
    let (doc, _) = gltf_doc(&SQUARE, None, 5);
    assert_eq!(read_gltf(&doc).unwrap().face_count(), 2);
    // nothing but points and lines is an error, not an empty mesh
    let (doc, _) = gltf_doc(&SQUARE, None, 1);
    assert_eq!(msg(&doc), "t.gltf: no triangle primitives (mode LINES is not supported)");
    let (mut doc, _) = gltf_doc(&SQUARE, None, 0);
    let lines = serde_json::json!({"attributes": {"POSITION": 0}, "mode": 3});
    doc["meshes"][0]["primitives"].as_array_mut().unwrap().push(lines);
    assert_eq!(msg(&doc), "t.gltf: no triangle primitives (modes POINTS, LINE_STRIP are not supported)");
    // a GLB with a bad index count, as the CLI sees it
    let dir = crate::common::TempDir::new("gltf-prim");
    let (doc, buf) = gltf_doc(&SQUARE, Some(&[0, 1, 2, 0, 2, 3, 1]), 4);
    let path = dir.path("bad.glb");
    std::fs::write(&path, glb(&doc, &buf)).unwrap();
    let (code, err) =
        quadlod(&["convert".as_ref(), "--no-repair".as_ref(), path.as_os_str(), dir.path("o.obj").as_os_str()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("bad.glb: glTF mesh 0 primitive 0: 7 indices is not a multiple of 3"), "{err}");
}

#[test]
fn gltf_positions_are_float_vec3_unless_quantized() {
    let (mut doc, _) = gltf_doc(&SQUARE, Some(&[0, 1, 2, 0, 2, 3]), 4);
    // the same 48 bytes as 16 UNSIGNED_BYTE VEC3 (and a byte left over)
    doc["accessors"][0]["componentType"] = serde_json::json!(5121);
    doc["accessors"][0]["count"] = serde_json::json!(4);
    let e = read_gltf(&doc).unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::GltfPrimitive { mesh: 0, primitive: 0, .. }), "{e}");
    assert!(e.to_string().contains("POSITION accessor 0 is VEC3 UNSIGNED_BYTE, expected FLOAT VEC3"), "{e}");
    doc["extensionsUsed"] = serde_json::json!(["KHR_mesh_quantization"]);
    assert_eq!(read_gltf(&doc).unwrap().vertex_count(), 4);
    let (mut doc, _) = gltf_doc(&SQUARE, Some(&[0, 1, 2, 0, 2, 3]), 4);
    doc["accessors"][0]["type"] = serde_json::json!("VEC2");
    let e = read_gltf(&doc).unwrap_err().to_string();
    assert!(e.contains("POSITION accessor 0 is VEC2 FLOAT"), "{e}");
}

/// A GLB file of a JSON document and a BIN chunk.
fn glb(doc: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
    let mut doc = doc.clone();
    doc["buffers"][0].as_object_mut().unwrap().remove("uri");
    let mut json = doc.to_string().into_bytes();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = b"glTF".to_vec();
    for x in [2, total, json.len(), 0x4E4F_534A] {
        out.extend_from_slice(&(x as u32).to_le_bytes());
    }
    out.extend_from_slice(&json);
    for x in [bin.len(), 0x004E_4942] {
        out.extend_from_slice(&(x as u32).to_le_bytes());
    }
    out.extend_from_slice(&bin);
    out
}

#[test]
fn glb_container_errors_say_what_is_wrong() {
    let (doc, buf) = gltf_doc(&SQUARE, Some(&[0, 1, 2, 0, 2, 3]), 4);
    let bytes = glb(&doc, &buf);
    let read = |b: &[u8]| io::read_mesh_bytes(b, Format::Glb, "m.glb");
    assert_eq!(read(&bytes).unwrap(), read_gltf(&doc).unwrap());
    let e = read(&bytes[..bytes.len() - 10]).unwrap_err().to_string();
    assert_eq!(
        e,
        format!("m.glb: file is {} bytes but its GLB header declares {} (truncated?)", bytes.len() - 10, bytes.len())
    );
    let mut bad = bytes.clone();
    bad[1] = b'L';
    let e = read(&bad).unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::NotGlb { .. }), "{e}");
    assert_eq!(e.to_string(), "m.glb: not a GLB file (magic \"gLTF\", expected \"glTF\")");
    // a BIN chunk shorter than byteLength
    let mut doc2 = doc.clone();
    doc2["buffers"][0]["byteLength"] = serde_json::json!(buf.len() + 8);
    let e = read(&glb(&doc2, &buf)).unwrap_err().to_string();
    assert!(e.contains("the BIN chunk has 60 bytes, byteLength is 68"), "{e}");
    // a chunk that runs past the GLB's declared length names both numbers
    let mut cut = bytes.clone();
    let short = (bytes.len() - 8) as u32;
    cut[8..12].copy_from_slice(&short.to_le_bytes());
    let e = read(&cut[..short as usize]).unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::GlbChunk { .. }), "{e}");
    let json_len = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
    let bin_at = 20 + json_len;
    assert_eq!(
        e.to_string(),
        format!(
            "m.glb: GLB chunk at byte {bin_at}: its {} bytes run past the {short} bytes the GLB header declares \
             ({} left; truncated?)",
            buf.len(),
            short as usize - bin_at - 8
        )
    );
    // byteLength is required (and at least 1): a buffer without it is an error, not empty
    let mut doc3 = doc.clone();
    doc3["buffers"][0].as_object_mut().unwrap().remove("byteLength");
    let e = read(&glb(&doc3, &buf)).unwrap_err().to_string();
    assert!(e.contains("byteLength"), "{e}");
    doc3["buffers"][0]["byteLength"] = serde_json::json!(0);
    let e = read(&glb(&doc3, &buf)).unwrap_err().to_string();
    assert!(e.contains("buffer 0") && e.contains("byteLength of at least 1"), "{e}");
    // a glTF JSON document named .glb is still read (nothing is lost); as .gltf, a broken
    // document is a JSON error
    assert!(io::read_mesh_bytes(doc.to_string().as_bytes(), Format::Glb, "m.glb").is_ok());
    let e = io::read_mesh_bytes(&bad, Format::Gltf, "m.gltf").unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::Gltf { .. }), "{e}");
}

/// PLY vertex scalars other than x/y/z are data: NaN and infinities are read, kept and
/// written back by every PLY writer.
#[test]
fn ply_keeps_non_finite_scalars() {
    let src = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
               property float quality\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
               0 0 0 0.5\n1 0 0 nan\n1 1 0 inf\n0 1 0 -inf\n4 0 1 2 3\n";
    let m = io::read_mesh_bytes(src.as_bytes(), Format::Ply, "q.ply").unwrap_or_else(|e| panic!("{e}"));
    let q = &m.vertex_scalars["quality"];
    assert!(q[0] == 0.5 && q[1].is_nan() && q[2] == f64::INFINITY && q[3] == f64::NEG_INFINITY, "{q:?}");
    for (format, opts, label) in writers() {
        let mut out = Vec::new();
        io::write_mesh_to(&mut out, &m, format, &opts).unwrap_or_else(|e| panic!("{label}: {e}"));
        let back = io::read_mesh_bytes(&out, format, label).unwrap_or_else(|e| panic!("{label}: {e}"));
        assert_same_positions(&m, &back, label);
        if format == Format::Ply {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&back.vertex_scalars["quality"]), bits(q), "{label}");
        }
    }
    // coordinates stay checked
    let bad = src.replace("1 0 0 nan", "nan 0 0 1");
    let e = io::read_mesh_bytes(bad.as_bytes(), Format::Ply, "q.ply").unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::NonFiniteCoordinate { vertex: 1, .. }), "{e}");
}

#[test]
fn truncated_and_foreign_files_get_clear_messages() {
    let msg = |b: &[u8], f: Format, name: &str| io::read_mesh_bytes(b, f, name).unwrap_err().to_string();
    // a PLY file that ends inside its header
    assert_eq!(
        msg(b"ply", Format::Ply, "t.ply"),
        "t.ply: line 1: unexpected end of file, expected \"end_header\" (the header is truncated)"
    );
    let e = msg(b"ply\nformat ascii 1.0\nelement vertex 3\n", Format::Ply, "t.ply");
    assert!(e.contains("line 4") && e.contains("the header is truncated"), "{e}");
    // OFF counts that the file cannot hold
    assert_eq!(
        msg(b"OFF\n49 3 0\n0 0 0\n1 0 0\n", Format::Off, "t.off"),
        "t.off: line 3: 49 vertices and 3 faces need at least 300 bytes but only 12 remain (truncated?)"
    );
    // binary data read as OBJ
    let e = msg(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", Format::Obj, "t.obj");
    assert_eq!(e, "t.obj: line 3: binary data (byte 0x00) and no vertex or face statements (is this an OBJ file?)");
}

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
        ReadErrorKind::NonFiniteProperty { .. } => "NonFiniteProperty",
        ReadErrorKind::Unsupported { .. } => "Unsupported",
        ReadErrorKind::TooLarge { .. } => "TooLarge",
        ReadErrorKind::TrailingData { .. } => "TrailingData",
        ReadErrorKind::Gltf { .. } => "Gltf",
        ReadErrorKind::GltfData { .. } => "GltfData",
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
    ("binary_garbage.obj", Expect::Default("Empty")),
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
    ("counts_past_end.off", Expect::Read("TooLarge")),
    ("huge_count.off", Expect::Read("TooLarge")),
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
    ("truncated.glb", Expect::Read("UnexpectedEof")),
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

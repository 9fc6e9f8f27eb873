//! `quadlod export` and `io::glb`: a chain of levels of a `.qlod` file as one GLB, linked by
//! `MSFT_lod`, read back with the `gltf` crate.

use crate::common::{self, TempDir};
use quadlod::format::{bake, BakeOptions};
use quadlod::io::{self, glb};
use quadlod::lod::Lod;
use quadlod::QuadMesh;
use std::ffi::OsString;
use std::path::{Path, PathBuf};

/// Runs the `quadlod` binary; returns (exit code, stderr).
fn quadlod(args: &[OsString]) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_quadlod")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn args(a: &[&dyn AsRef<std::ffi::OsStr>]) -> Vec<OsString> {
    a.iter().map(|x| x.as_ref().to_owned()).collect()
}

/// One level as the GLB holds it.
struct Read {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    triangles: Vec<[u32; 3]>,
}

/// The JSON document and every node's level, through the `gltf` crate.
fn read_glb(path: &Path) -> (serde_json::Value, Vec<Read>) {
    let bytes = std::fs::read(path).unwrap();
    let g = gltf::Gltf::from_slice(&bytes).unwrap();
    let blob = g.blob.as_deref().unwrap();
    let levels = g
        .nodes()
        .map(|n| {
            let prim = n.mesh().unwrap().primitives().next().unwrap();
            let r = prim.reader(|_| Some(blob));
            let idx: Vec<u32> = r.read_indices().unwrap().into_u32().collect();
            Read {
                positions: r.read_positions().unwrap().collect(),
                normals: r.read_normals().unwrap().collect(),
                triangles: idx.chunks(3).map(|t| [t[0], t[1], t[2]]).collect(),
            }
        })
        .collect();
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    (serde_json::from_slice(&bytes[20..20 + json_len]).unwrap(), levels)
}

fn baked(dir: &TempDir, m0: &QuadMesh) -> PathBuf {
    let path = dir.path("m.qlod");
    std::fs::write(&path, bake(m0, None, &BakeOptions::default(), None).unwrap().bytes).unwrap();
    path
}

#[test]
fn an_exported_chain_is_the_levels_linked_by_msft_lod() {
    let dir = TempDir::new("export-chain");
    let file = baked(&dir, &common::wavy(16, 0.6));
    let mut lod = Lod::open(&file).unwrap();
    let (full, base) = (lod.full_quads(), lod.base_quads());
    let out = dir.path("m.glb");
    let quads = format!("{},{},{}", base, full / 3, full);
    let (code, err) = quadlod(&args(&[&"export", &file, &"-o", &out, &"--quads", &quads]));
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("3 levels linked by MSFT_lod"), "{err}");
    let (doc, levels) = read_glb(&out);
    assert_eq!(doc["scenes"][0]["nodes"], serde_json::json!([0]), "only the finest level is in the scene");
    assert_eq!(doc["nodes"][0]["extensions"]["MSFT_lod"]["ids"], serde_json::json!([1, 2]));
    assert_eq!(doc["extensionsUsed"], serde_json::json!(["MSFT_lod"]));
    assert!(doc.get("extensionsRequired").is_none());
    let cov: Vec<f64> = doc["nodes"][0]["extras"]["MSFT_screencoverage"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_f64().unwrap())
        .collect();
    assert_eq!(cov.len(), 3);
    assert!(cov[0] > cov[1] && cov[1] > cov[2] && cov[2] == 0.0, "{cov:?}");
    // finest first; each level is the reader's level, two triangles per quad
    for (i, (n, got)) in [full, full / 3, base].into_iter().zip(&levels).enumerate() {
        let want = lod.glb_level(n, "x").unwrap();
        assert_eq!(doc["nodes"][i]["extras"]["quads"], n, "level {i}");
        assert_eq!(got.positions, want.positions, "level {i}");
        assert_eq!(got.triangles, want.triangles, "level {i}");
        assert_eq!(got.triangles.len(), 2 * n, "level {i}");
        assert_eq!(want.positions, lod.positions_f32());
        for v in &got.normals {
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            assert!((l - 1.0).abs() < 1e-5, "level {i}: normal {v:?}");
        }
        // the wavy grid faces +z: so do its normals, on the whole
        let up = got.normals.iter().filter(|v| v[2] > 0.0).count();
        assert!(up > 9 * got.normals.len() / 10, "level {i}: {up} of {} normals up", got.normals.len());
    }
    // a reader without MSFT_lod (this crate's) sees the finest level only
    let back = io::read_mesh(&out).unwrap();
    assert_eq!(back.face_count(), 2 * full);
}

/// A mesh input is baked first, as `quadlod bake` would: the same file results.
#[test]
fn a_mesh_input_is_baked_first() {
    let dir = TempDir::new("export-mesh");
    let m0 = common::wavy(10, 0.5);
    let file = baked(&dir, &m0);
    let obj = dir.path("m.obj");
    io::write_mesh(&obj, &m0.to_poly(), &Default::default()).unwrap();
    let (a, b) = (dir.path("a.glb"), dir.path("b.glb"));
    for (input, out) in [(&file, &a), (&obj, &b)] {
        let (code, err) = quadlod(&args(&[&"-q", &"export", input, &"-o", out]));
        assert_eq!(code, 0, "{err}");
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn the_default_chain_quarters_the_quads_and_one_level_is_a_plain_mesh() {
    let dir = TempDir::new("export-default");
    let file = baked(&dir, &common::cube(8, true));
    let lod = Lod::open(&file).unwrap();
    let want = lod.chain_quads(4, 0.25);
    assert_eq!(want[0], lod.full_quads());
    assert!(want.windows(2).all(|w| w[1] < w[0] && w[1] as f64 >= 0.2 * w[0] as f64), "{want:?}");
    let out = dir.path("d.glb");
    let (code, err) = quadlod(&args(&[&"export", &file, &"-o", &out]));
    assert_eq!(code, 0, "{err}");
    let (doc, levels) = read_glb(&out);
    let got: Vec<usize> = levels.iter().map(|l| l.triangles.len() / 2).collect();
    // levels that would never show are dropped; the others are the chain's
    assert!(got.iter().all(|n| want.contains(n)) && got[0] == want[0], "{got:?} of {want:?}");
    let errors: Vec<f32> =
        (0..got.len()).map(|i| doc["nodes"][i]["extras"]["error"].as_f64().unwrap() as f32).collect();
    assert!(errors.windows(2).all(|w| w[1] > w[0]), "{errors:?}");

    let one = dir.path("one.glb");
    let (code, err) = quadlod(&args(&[&"export", &file, &"-o", &one, &"--quads", &"40"]));
    assert_eq!(code, 0, "{err}");
    let (doc, levels) = read_glb(&one);
    assert_eq!(levels.len(), 1);
    assert_eq!(levels[0].triangles.len(), 2 * 40.max(lod.base_quads()).min(lod.full_quads()));
    assert!(doc.get("extensionsUsed").is_none() && doc["nodes"][0].get("extensions").is_none());
}

/// Screen coverages follow the documented pixel model: the switch to a level comes when
/// its error shows as the given pixels.
#[test]
fn screen_coverage_is_where_the_next_error_shows_as_the_pixel_error() {
    let (r, px, h, aspect) = (2.0, 1.5, 1000.0, 1.5);
    let e = [0.0f32, 0.004, 0.02, 0.1];
    let c = glb::screen_coverage(&e, r, px, h, aspect);
    assert_eq!(c.len(), 4);
    assert_eq!(*c.last().unwrap(), 0.0);
    for i in 0..3 {
        // the sphere's diameter in pixels at that coverage, and the error it shows there
        let d = (c[i] as f64 * 4.0 * aspect * h * h / std::f64::consts::PI).sqrt();
        let shown = e[i + 1] as f64 * d / (2.0 * r);
        if c[i] < 1.0 {
            assert!((shown - px).abs() < 1e-4 * px, "level {}: {shown} px", i + 1);
        }
    }
}

/// A vertex of two faces (a doublet, lifted off its quad so that both quads' shorter
/// diagonals are the same edge) gets its quads split through it: no triangle twice.
#[test]
fn a_doublet_is_not_folded() {
    let n = 4u32;
    let mut p: Vec<glam::DVec3> =
        (0..=n).flat_map(|j| (0..=n).map(move |i| glam::DVec3::new(i as f64, j as f64, 0.0))).collect();
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let mut f = Vec::new();
    for j in 0..n {
        for i in 0..n {
            if (i, j) != (1, 1) {
                f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    }
    p.push(glam::DVec3::new(1.5, 1.5, 2.0));
    let v = (p.len() - 1) as u32;
    let (a, b, c, d) = (id(1, 1), id(2, 1), id(2, 2), id(1, 2));
    f.push([a, b, c, v]);
    f.push([a, v, c, d]);
    let m0 = QuadMesh::from_faces(p, &f).unwrap();
    let dir = TempDir::new("export-doublet");
    let file = baked(&dir, &m0);
    let mut lod = Lod::open(&file).unwrap();
    lod.set_quad_count(lod.full_quads()).unwrap();
    let twice = |t: &[[u32; 3]]| {
        let mut sets: Vec<[u32; 3]> = t
            .iter()
            .map(|t| {
                let mut s = *t;
                s.sort_unstable();
                s
            })
            .collect();
        sets.sort_unstable();
        sets.windows(2).any(|w| w[0] == w[1])
    };
    assert!(twice(&lod.triangles()), "the fixture folds on the shorter diagonals");
    let l = lod.glb_level(lod.full_quads(), "full").unwrap();
    assert!(!twice(&l.triangles));
    assert_eq!(l.triangles.len(), 2 * lod.full_quads());
}

#[test]
fn bad_exports_fail_naming_the_problem_and_write_nothing() {
    let dir = TempDir::new("export-bad");
    let file = baked(&dir, &common::grid(6, 5));
    let out = dir.path("x.glb");
    let cases: Vec<(Vec<OsString>, &str)> = vec![
        (args(&[&"export", &file, &"-o", &dir.path("x.obj")]), "must be .glb"),
        (args(&[&"export", &file, &"-o", &out, &"--ratio", &"1.5"]), "--ratio"),
        (args(&[&"export", &file, &"-o", &out, &"--pixel-error", &"0"]), "--pixel-error"),
        (args(&[&"export", &file, &"-o", &out, &"--quads", &"30,10", &"--coverage", &"0.5"]), "screen coverages"),
        (args(&[&"export", &file, &"-o", &out, &"--quads", &"30,10", &"--coverage", &"0.5,0.1"]), "must be 0"),
        (args(&[&"export", &dir.path("none.qlod"), &"-o", &out]), "none.qlod"),
    ];
    for (a, want) in cases {
        let (code, err) = quadlod(&a);
        assert_eq!(code, 1, "{a:?}: {err}");
        assert!(err.contains(want), "{a:?}: {err}");
        assert!(!out.exists(), "{a:?}");
    }
    // a broken mesh input: an error naming it and the line
    let nan = dir.path("nan.obj");
    std::fs::write(&nan, "v 0 0 0\nv 1 nan 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
    let (code, err) = quadlod(&args(&[&"export", &nan, &"-o", &out]));
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("nan.obj: line 2"), "{err}");
    assert!(!out.exists());
    // never over the input, even one named .glb
    let odd = dir.path("q.glb");
    std::fs::copy(&file, &odd).unwrap();
    let (code, err) = quadlod(&args(&[&"export", &odd, &"-o", &dir.path(".").join("q.glb")]));
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("refusing to overwrite"), "{err}");
    assert_eq!(std::fs::read(&odd).unwrap(), std::fs::read(&file).unwrap());
    // a truncated file: an error naming it, no output, and the old output kept
    let cut = dir.path("cut.qlod");
    let bytes = std::fs::read(&file).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    std::fs::write(&out, b"old").unwrap();
    let (code, err) = quadlod(&args(&[&"export", &cut, &"-o", &out]));
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("cut.qlod"), "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), b"old");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 24, ..Default::default() })]

    /// Random meshes and chains: every level of the GLB is the reader's level, each quad as
    /// two triangles on one of its diagonals with its orientation, with the coverages the
    /// model gives, decreasing to 0.
    #[test]
    fn random_chains_hold_the_levels(
        kind in 0u8..8,
        a in 1u32..10,
        b in 1u32..8,
        amp in 0.0f64..0.2,
        seed in proptest::prelude::any::<u64>(),
        picks in proptest::collection::vec(0.0f64..1.0, 1..5),
    ) {
        let m0 = super::jittered(&super::random_mesh(kind, a, b), amp, seed);
        let baked = bake(&m0, None, &BakeOptions::default(), None).unwrap();
        let mut lod = Lod::from_bytes(baked.bytes).unwrap();
        let (lo, hi) = (lod.base_quads(), lod.full_quads());
        let mut quads: Vec<usize> = picks.iter().map(|t| lo + (t * (hi - lo) as f64) as usize).collect();
        quads.push(hi);
        quads.sort_unstable_by(|x, y| y.cmp(x));
        quads.dedup();
        let mut levels = Vec::new();
        for (i, &n) in quads.iter().enumerate() {
            lod.set_quad_count(n).unwrap();
            let want_quads = lod.quads().to_vec();
            let l = lod.glb_level(n, format!("L{i}")).unwrap();
            proptest::prop_assert_eq!(l.triangles.len(), 2 * n);
            for (q, t) in want_quads.iter().zip(l.triangles.chunks(2)) {
                let on02 = t == [[q[0], q[1], q[2]], [q[0], q[2], q[3]]];
                let on13 = t == [[q[0], q[1], q[3]], [q[1], q[2], q[3]]];
                proptest::prop_assert!(on02 || on13, "quad {:?} as {:?}", q, t);
            }
            levels.push(l);
        }
        let n = levels.len();
        let (cov, dropped) = glb::chain_coverage(&mut levels, 1.0, 1080.0, 16.0 / 9.0);
        proptest::prop_assert_eq!(levels.len() + dropped.len(), n);
        proptest::prop_assert!(cov.is_empty() || cov.len() == levels.len() && cov.last() == Some(&0.0));
        proptest::prop_assert!(cov.windows(2).all(|w| w[1] < w[0]), "{:?}", cov);
        let bytes = glb::encode(&levels, &cov).unwrap();
        let g = gltf::Gltf::from_slice(&bytes).unwrap();
        let blob = g.blob.as_deref().unwrap();
        proptest::prop_assert_eq!(g.nodes().count(), levels.len());
        for (node, l) in g.nodes().zip(&levels) {
            let prim = node.mesh().unwrap().primitives().next().unwrap();
            let r = prim.reader(|_| Some(blob));
            let idx: Vec<u32> = r.read_indices().unwrap().into_u32().collect();
            proptest::prop_assert_eq!(idx, l.triangles.iter().flatten().copied().collect::<Vec<_>>());
            let pos: Vec<[f32; 3]> = r.read_positions().unwrap().collect();
            proptest::prop_assert_eq!(&pos, &l.positions);
        }
    }
}

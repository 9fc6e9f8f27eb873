//! `quadlod stats` end to end on generated OBJ files.

use super::shapes::{cube, torus};
use quadlod::PolyMesh;
use std::path::PathBuf;
use std::process::Command;

fn write_obj(name: &str, m: &PolyMesh) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadlod-metrics-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let mut s = String::new();
    for p in &m.positions {
        s += &format!("v {:?} {:?} {:?}\n", p.x, p.y, p.z);
    }
    for f in m.faces() {
        s += "f";
        for v in f {
            s += &format!(" {}", v + 1);
        }
        s += "\n";
    }
    std::fs::write(&path, s).unwrap();
    path
}

fn stats(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_quadlod")).arg("stats").args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn stats_json_and_table() {
    let c = write_obj("cube.obj", &cube(4));
    let t = write_obj("torus.obj", &torus(24, 12, 1.0, 0.3));
    let (code, out, err) = stats(&[c.as_os_str(), "--json".as_ref(), "-r".as_ref(), c.as_os_str()]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["counts"]["quads"], 96);
    assert_eq!(j["valence"]["histogram"]["3"], 8);
    assert_eq!(j["topology"]["genus"], 0.0);
    assert_eq!(j["reference_comparison"]["topology_matches_reference"], true);
    assert!(j["reference_comparison"]["hausdorff"]["max"].as_f64().unwrap() < 1e-12);
    assert!(j["timing_s"]["total"].as_f64().is_some());
    let (code, out, err) =
        stats(&[t.as_os_str(), "--reference".as_ref(), c.as_os_str(), "--samples".as_ref(), "1000".as_ref()]);
    assert_eq!(code, 0, "{err}");
    for line in [
        "#quads                             288 of 288 faces",
        "% regular (interior, valence 4)    100",
        "topology matches reference         false",
    ] {
        assert!(out.contains(line), "missing {line:?} in\n{out}");
    }
}

#[test]
fn stats_errors_have_exit_codes() {
    let missing = std::env::temp_dir().join("quadlod-metrics-cli-does-not-exist.obj");
    let (code, _, err) = stats(&[missing.as_os_str()]);
    assert_eq!(code, 1);
    assert!(err.contains("does-not-exist"), "{err}");
    let (code, _, _) = stats(&[]);
    assert_eq!(code, 2, "usage error");
}

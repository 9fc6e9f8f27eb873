//! Pictures end to end: the public render API writing real files, and `quadlod render`.

use crate::common::TempDir;
use glam::DVec3;
use quadlod::render::{render, render_sheet, Image, RenderOptions, View};
use quadlod::PolyMesh;
use std::path::Path;
use std::process::Command;

/// A fresh directory under the system temp dir, removed on drop.
/// A quad sphere: the six faces of a cube, each an `n × n` grid, projected to the sphere.
fn quad_sphere(n: u32) -> PolyMesh {
    let mut pos = Vec::new();
    let mut faces = Vec::new();
    let axes = [DVec3::X, DVec3::Y, DVec3::Z];
    for (k, &normal) in axes.iter().enumerate() {
        for sign in [1.0, -1.0] {
            let (u, v) = (axes[(k + 1) % 3] * sign, axes[(k + 2) % 3]);
            let base = pos.len() as u32;
            for j in 0..=n {
                for i in 0..=n {
                    let (s, t) = (2.0 * i as f64 / n as f64 - 1.0, 2.0 * j as f64 / n as f64 - 1.0);
                    pos.push((normal * sign + u * s + v * t).normalize());
                }
            }
            let id = |i: u32, j: u32| base + j * (n + 1) + i;
            for j in 0..n {
                for i in 0..n {
                    faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
                }
            }
        }
    }
    // The seams are not welded: fine for pictures (each face grid is drawn with its edges).
    PolyMesh::from_faces(pos, &faces)
}

fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file)).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let rgba = match info.color_type {
        png::ColorType::Rgb => buf.chunks_exact(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect(),
        png::ColorType::Rgba => buf,
        other => panic!("unexpected colour type {other:?}"),
    };
    (info.width, info.height, rgba)
}

fn write_obj(path: &Path, m: &PolyMesh) {
    let mut s = String::new();
    for p in &m.positions {
        s += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for f in m.faces() {
        s += "f";
        for v in f {
            s += &format!(" {}", v + 1);
        }
        s += "\n";
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn written_png_decodes_to_the_rendered_pixels() {
    let dir = TempDir::new("render-png");
    let opts = RenderOptions { width: 200, height: 150, valence: true, ..RenderOptions::default() };
    let img = render(&quad_sphere(6), &opts).unwrap();
    let path = dir.path("sphere.png");
    img.write_png(&path).unwrap();
    assert_eq!(decode(&path), (200, 150, img.as_rgba().to_vec()));
    assert_eq!(std::fs::read(&path).unwrap(), img.encode_png());
}

#[test]
fn lod_sheet_is_deterministic_and_cells_are_comparable() {
    let lods: Vec<PolyMesh> = [2, 4, 8, 16].map(quad_sphere).into();
    let items: Vec<(String, &PolyMesh)> = lods.iter().map(|m| (format!("{} quads", m.face_count()), m)).collect();
    let opts = RenderOptions {
        width: 120,
        height: 120,
        view: View { azimuth_deg: -40.0, elevation_deg: 25.0 },
        ..RenderOptions::default()
    };
    let a = render_sheet(&items, &opts, 2).unwrap();
    let b = render_sheet(&items, &opts, 2).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.width(), 240);
    let cell_h = a.height() / 2;
    // Same camera: the silhouettes of the four levels cover about the same pixels.
    let covered = |cx: u32, cy: u32| -> Vec<bool> {
        (0..120)
            .flat_map(|y| (0..120).map(move |x| (x, y)))
            .map(|(x, y)| a.pixel(cx * 120 + x, cy * cell_h + y) != [255; 4])
            .collect()
    };
    let (finest, coarse) = (covered(1, 1), covered(1, 0));
    let differ = finest.iter().zip(&coarse).filter(|(p, q)| p != q).count();
    let area = finest.iter().filter(|&&c| c).count();
    assert!(area > 4000 && differ * 20 < area, "area {area}, silhouettes differ in {differ} pixels");
}

fn quadlod() -> Command {
    Command::new(env!("CARGO_BIN_EXE_quadlod"))
}

#[test]
fn cli_renders_one_mesh_and_a_sheet() {
    let dir = TempDir::new("render-cli");
    let (a, b) = (dir.path("a.obj"), dir.path("b.obj"));
    write_obj(&a, &quad_sphere(3));
    write_obj(&b, &quad_sphere(6));
    let out = dir.path("one.png");
    let status = quadlod()
        .args(["-q", "render"])
        .arg(&a)
        .arg("-o")
        .arg(&out)
        .args(["--size", "64x48", "--view", "-30,10", "--valence"])
        .status()
        .unwrap();
    assert!(status.success());
    let (w, h, px) = decode(&out);
    assert_eq!((w, h), (64, 48));
    let lib = render(
        &quad_sphere(3),
        &RenderOptions {
            width: 64,
            height: 48,
            view: View { azimuth_deg: -30.0, elevation_deg: 10.0 },
            valence: true,
            ..RenderOptions::default()
        },
    )
    .unwrap();
    assert_eq!(px, lib.as_rgba(), "the CLI and the library disagree");

    let sheet = dir.path("sheet.png");
    let status = quadlod()
        .args(["-q", "render"])
        .args([&a, &b])
        .arg("-o")
        .arg(&sheet)
        .args(["--size", "50x40", "--no-edges", "--columns", "1"])
        .status()
        .unwrap();
    assert!(status.success());
    let (w, h, _) = decode(&sheet);
    assert_eq!(w, 50);
    assert!(h > 80 && h < 120, "two cells of 40 px plus label bands: {h}");
}

#[test]
fn cli_reports_usage_and_input_errors() {
    let dir = TempDir::new("render-cli-errors");
    let out = dir.path("x.png");
    let run = |args: &[&str]| quadlod().args(args).output().unwrap();
    let usage = run(&["render", "m.obj", "-o", out.to_str().unwrap(), "--size", "0x5"]);
    assert_eq!(usage.status.code(), Some(2), "{}", String::from_utf8_lossy(&usage.stderr));
    let missing = run(&["render", dir.path("nope.obj").to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("nope.obj"));
    assert!(!out.exists());
    // never over an input, never anything but a PNG, never a blank picture of a non-mesh
    let mesh = dir.path("m.obj");
    write_obj(&mesh, &quad_sphere(2));
    let before = std::fs::read(&mesh).unwrap();
    let m = mesh.to_str().unwrap();
    for (output, want) in [(m, "the output of render is a PNG"), (&*dir.path("m.qlod").to_string_lossy(), "PNG")] {
        let o = run(&["render", m, "-o", output]);
        assert_eq!(o.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&o.stderr).contains(want), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let png = dir.path("in.png");
    std::fs::write(&png, b"not really").unwrap();
    let o = run(&["render", png.to_str().unwrap(), "-o", png.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("refusing to overwrite the input"));
    assert_eq!(std::fs::read(&png).unwrap(), b"not really");
    assert_eq!(std::fs::read(&mesh).unwrap(), before);
    let empty = dir.path("empty.obj");
    std::fs::write(&empty, b"# nothing\nvn 0 0 1\n").unwrap();
    let o = run(&["render", empty.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("empty.obj: no faces to draw"));
    assert!(!out.exists());
    let o = quadlod().arg("stats").arg(&empty).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("empty.obj: no faces to measure"));
    let help = String::from_utf8(run(&["render", "--help"]).stdout).unwrap();
    for flag in ["--output", "--view", "--size", "--no-edges", "--valence", "--columns", "AZ,EL", "WxH"] {
        assert!(help.contains(flag), "--help lacks {flag}:\n{help}");
    }
}

#[test]
fn image_api_basics() {
    let img = Image::new(3, 2, [1, 2, 3, 4]);
    assert_eq!((img.width(), img.height(), img.pixel(2, 1)), (3, 2, [1, 2, 3, 4]));
    assert_eq!(img.as_rgba().len(), 24);
}

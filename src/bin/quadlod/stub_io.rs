//! TEMPORARY stand-in for `quadlod::io::read_mesh` until the io branch lands; delete this
//! file and switch the `use` in `render.rs` then.
//!
//! Reads just enough for pictures: OBJ (`v`, `f` with `v/vt/vn` corners, negative indices),
//! ASCII OFF, and PLY with `binary_little_endian` or `ascii` float/double `x y z` vertices
//! and a `list uchar|int int|uint vertex_indices` face element. No validation beyond
//! parsing: the renderer skips faces it cannot draw.

use anyhow::{bail, Context, Result};
use glam::DVec3;
use quadlod::PolyMesh;
use std::path::Path;

/// Reads a mesh by file extension. The error is a plain `std::error::Error` naming the
/// file, like `io::ReadError`, so callers convert it the same way.
pub fn read_mesh(path: &Path) -> std::io::Result<PolyMesh> {
    read_any(path).map_err(|e| std::io::Error::other(format!("{e:#}")))
}

fn read_any(path: &Path) -> Result<PolyMesh> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "obj" => obj(&String::from_utf8_lossy(&bytes)),
        "off" => off(&String::from_utf8_lossy(&bytes)),
        "ply" => ply(&bytes),
        _ => bail!("unsupported mesh extension {ext:?} (this stand-in reads obj, off, ply)"),
    }
    .with_context(|| format!("cannot parse {}", path.display()))
}

fn obj(text: &str) -> Result<PolyMesh> {
    let mut m = PolyMesh::new();
    let mut face = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).map(str::parse).collect::<Result<_, _>>()?;
                if c.len() != 3 {
                    bail!("vertex with {} coordinates", c.len());
                }
                m.positions.push(DVec3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                face.clear();
                for corner in it {
                    let i: i64 = corner.split('/').next().unwrap_or("").parse()?;
                    let n = m.positions.len() as i64;
                    let idx = if i < 0 { n + i } else { i - 1 };
                    face.push(u32::try_from(idx).context("face index out of range")?);
                }
                m.push_face(&face);
            }
            _ => {}
        }
    }
    Ok(m)
}

fn off(text: &str) -> Result<PolyMesh> {
    let mut tok = text.lines().map(|l| l.split('#').next().unwrap_or("")).flat_map(str::split_whitespace);
    if tok.next() != Some("OFF") {
        bail!("missing OFF header");
    }
    let mut next = || tok.next().context("unexpected end of file");
    let nv: usize = next()?.parse()?;
    let nf: usize = next()?.parse()?;
    let _ne: usize = next()?.parse()?;
    let mut m = PolyMesh::new();
    for _ in 0..nv {
        let c = [next()?.parse()?, next()?.parse()?, next()?.parse()?];
        m.positions.push(DVec3::from_array(c));
    }
    let mut face = Vec::new();
    for _ in 0..nf {
        let k: usize = next()?.parse()?;
        face.clear();
        for _ in 0..k {
            face.push(next()?.parse()?);
        }
        m.push_face(&face);
    }
    Ok(m)
}

fn ply(bytes: &[u8]) -> Result<PolyMesh> {
    let end = bytes.windows(11).position(|w| w == b"end_header\n").context("no end_header")? + 11;
    let header = std::str::from_utf8(&bytes[..end])?;
    let (mut nv, mut nf, mut binary, mut vprops, mut double) = (0usize, 0usize, false, 0usize, false);
    let (mut count_ty, mut index_ty) = ("uchar", "int");
    let mut element = "";
    for line in header.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.as_slice() {
            ["format", f, ..] => binary = *f == "binary_little_endian",
            ["element", "vertex", n] => (element, nv) = ("vertex", n.parse()?),
            ["element", "face", n] => (element, nf) = ("face", n.parse()?),
            ["element", ..] => element = "other",
            ["property", "list", c, i, _] if element == "face" => (count_ty, index_ty) = (c, i),
            ["property", ty, _] if element == "vertex" => {
                vprops += 1;
                double = *ty == "double";
            }
            _ => {}
        }
    }
    if vprops != 3 {
        bail!("this stand-in reads only x y z vertices, found {vprops} properties");
    }
    let mut m = PolyMesh::new();
    let mut face = Vec::new();
    if !binary {
        let text = std::str::from_utf8(&bytes[end..])?;
        let mut tok = text.split_whitespace();
        let mut next = || tok.next().context("unexpected end of file");
        for _ in 0..nv {
            m.positions.push(DVec3::new(next()?.parse()?, next()?.parse()?, next()?.parse()?));
        }
        for _ in 0..nf {
            let k: usize = next()?.parse()?;
            face.clear();
            for _ in 0..k {
                face.push(next()?.parse()?);
            }
            m.push_face(&face);
        }
        return Ok(m);
    }
    let mut r = &bytes[end..];
    let mut take = |n: usize| -> Result<&[u8]> {
        if r.len() < n {
            bail!("file too short");
        }
        let (a, b) = r.split_at(n);
        r = b;
        Ok(a)
    };
    for _ in 0..nv {
        let p = if double {
            let b = take(24)?;
            let f = |i: usize| f64::from_le_bytes(b[i..i + 8].try_into().unwrap());
            DVec3::new(f(0), f(8), f(16))
        } else {
            let b = take(12)?;
            let f = |i: usize| f64::from(f32::from_le_bytes(b[i..i + 4].try_into().unwrap()));
            DVec3::new(f(0), f(4), f(8))
        };
        m.positions.push(p);
    }
    let int = |ty: &str, b: &[u8]| -> u32 {
        match ty {
            "uchar" | "uint8" | "char" | "int8" => u32::from(b[0]),
            "ushort" | "short" | "uint16" | "int16" => u32::from(u16::from_le_bytes([b[0], b[1]])),
            _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        }
    };
    let size = |ty: &str| match ty {
        "uchar" | "uint8" | "char" | "int8" => 1,
        "ushort" | "short" | "uint16" | "int16" => 2,
        _ => 4,
    };
    for _ in 0..nf {
        let k = int(count_ty, take(size(count_ty))?) as usize;
        face.clear();
        for _ in 0..k {
            face.push(int(index_ty, take(size(index_ty))?));
        }
        m.push_face(&face);
    }
    Ok(m)
}

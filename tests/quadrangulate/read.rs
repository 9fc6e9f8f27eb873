//! A minimal OBJ / OFF / PLY reader for the shared test meshes, used until the crate's
//! `io` module lands. It trusts its input (these are known files), fan-triangulates
//! polygons and drops unused vertices. Not a model for the real reader.
#![allow(dead_code)]

use glam::DVec3;
use quadlod::TriMesh;
use std::path::Path;

/// Positions and polygon faces as stored.
pub fn read_polys(path: &Path) -> Result<(Vec<DVec3>, Vec<Vec<u32>>), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "obj" => Ok(obj(&String::from_utf8_lossy(&bytes))),
        "off" => off(&String::from_utf8_lossy(&bytes)),
        "ply" => ply(&bytes),
        _ => Err(format!("unknown extension {ext}")),
    }
}

fn obj(s: &str) -> (Vec<DVec3>, Vec<Vec<u32>>) {
    let mut p = Vec::new();
    let mut f = Vec::new();
    for line in s.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).filter_map(|x| x.parse().ok()).collect();
                if c.len() == 3 {
                    p.push(DVec3::new(c[0], c[1], c[2]));
                }
            }
            Some("f") => {
                let n = p.len() as i64;
                let face: Vec<u32> = it
                    .filter_map(|tok| tok.split('/').next()?.parse::<i64>().ok())
                    .map(|i| if i < 0 { (n + i) as u32 } else { (i - 1) as u32 })
                    .collect();
                f.push(face);
            }
            _ => {}
        }
    }
    (p, f)
}

fn off(s: &str) -> Result<(Vec<DVec3>, Vec<Vec<u32>>), String> {
    let mut toks = s.lines().map(|l| l.split('#').next().unwrap_or("")).flat_map(str::split_whitespace);
    let head = toks.next().ok_or("empty OFF")?;
    if !head.ends_with("OFF") {
        return Err("not an OFF file".into());
    }
    let mut num =
        || -> Result<f64, String> { toks.next().ok_or("truncated OFF")?.parse::<f64>().map_err(|e| e.to_string()) };
    let (nv, nf, _) = (num()? as usize, num()? as usize, num()?);
    let mut p = Vec::with_capacity(nv);
    for _ in 0..nv {
        p.push(DVec3::new(num()?, num()?, num()?));
    }
    let mut f = Vec::with_capacity(nf);
    for _ in 0..nf {
        let k = num()? as usize;
        let mut face = Vec::with_capacity(k);
        for _ in 0..k {
            face.push(num()? as u32);
        }
        f.push(face);
    }
    Ok((p, f))
}

fn ply(b: &[u8]) -> Result<(Vec<DVec3>, Vec<Vec<u32>>), String> {
    let end = b.windows(11).position(|w| w == b"end_header\n").ok_or("no end_header")? + 11;
    let header = String::from_utf8_lossy(&b[..end]);
    let binary = header.contains("binary_little_endian");
    let mut elems: Vec<(String, usize, Vec<Vec<String>>)> = Vec::new();
    for line in header.lines() {
        let w: Vec<String> = line.split_whitespace().map(str::to_string).collect();
        match w.first().map(String::as_str) {
            Some("element") => elems.push((w[1].clone(), w[2].parse().map_err(|_| "bad count")?, Vec::new())),
            Some("property") => elems.last_mut().ok_or("property before element")?.2.push(w[1..].to_vec()),
            _ => {}
        }
    }
    let size = |t: &str| match t {
        "char" | "uchar" | "int8" | "uint8" => 1,
        "short" | "ushort" | "int16" | "uint16" => 2,
        "int" | "uint" | "float" | "int32" | "uint32" | "float32" => 4,
        _ => 8,
    };
    let mut pos = end;
    let mut text = String::from_utf8_lossy(&b[end..]).into_owned();
    if binary {
        text.clear();
    }
    let mut words = text.split_whitespace();
    let mut read = |t: &str, pos: &mut usize| -> f64 {
        if !binary {
            return words.next().and_then(|x| x.parse().ok()).unwrap_or(0.0);
        }
        let s = &b[*pos..*pos + size(t)];
        *pos += size(t);
        match t {
            "char" | "int8" => s[0] as i8 as f64,
            "uchar" | "uint8" => s[0] as f64,
            "short" | "int16" => i16::from_le_bytes([s[0], s[1]]) as f64,
            "ushort" | "uint16" => u16::from_le_bytes([s[0], s[1]]) as f64,
            "int" | "int32" => i32::from_le_bytes([s[0], s[1], s[2], s[3]]) as f64,
            "uint" | "uint32" => u32::from_le_bytes([s[0], s[1], s[2], s[3]]) as f64,
            "float" | "float32" => f32::from_le_bytes([s[0], s[1], s[2], s[3]]) as f64,
            _ => f64::from_le_bytes(s.try_into().unwrap_or([0; 8])),
        }
    };
    let mut p = Vec::new();
    let mut f = Vec::new();
    for (name, count, props) in &elems {
        for _ in 0..*count {
            let mut xyz = [0.0; 3];
            for pr in props {
                if pr[0] == "list" {
                    let k = read(&pr[1], &mut pos) as usize;
                    let face: Vec<u32> = (0..k).map(|_| read(&pr[2], &mut pos) as u32).collect();
                    if name == "face" {
                        f.push(face);
                    }
                } else {
                    let v = read(&pr[0], &mut pos);
                    if let Some(i) = ["x", "y", "z"].iter().position(|&a| a == pr[1]) {
                        xyz[i] = v;
                    }
                }
            }
            if name == "vertex" {
                p.push(DVec3::from_array(xyz));
            }
        }
    }
    Ok((p, f))
}

/// Fan-triangulates the polygons and drops unused vertices.
pub fn triangulate(p: &[DVec3], f: &[Vec<u32>]) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut remap = vec![u32::MAX; p.len()];
    let mut pos = Vec::new();
    let mut tris = Vec::new();
    for face in f {
        let v: Vec<u32> = face
            .iter()
            .map(|&x| {
                if remap[x as usize] == u32::MAX {
                    remap[x as usize] = pos.len() as u32;
                    pos.push(p[x as usize]);
                }
                remap[x as usize]
            })
            .collect();
        for i in 1..v.len().saturating_sub(1) {
            tris.push([v[0], v[i], v[i + 1]]);
        }
    }
    (pos, tris)
}

/// Reads a mesh file as a checked triangle mesh (polygons fan-triangulated).
pub fn read_tri(path: &Path) -> Result<TriMesh, String> {
    let (p, f) = read_polys(path)?;
    let (p, t) = triangulate(&p, &f);
    TriMesh::from_faces(p, &t).map_err(|e| e.to_string())
}

//! PLY writer (ASCII or binary little-endian).

use crate::io::text::{push_f64, push_u64, Sink};
use crate::io::{PlyEncoding, Precision, WriteOptions};
use crate::PolyMesh;
use std::io::{self, Write};

/// True if every value is exactly an `f32` (bit for bit after widening).
fn exact_f32(mut values: impl Iterator<Item = f64>) -> bool {
    values.all(|x| f64::from(x as f32).to_bits() == x.to_bits())
}

fn use_f32(precision: Precision, values: impl Iterator<Item = f64>) -> bool {
    match precision {
        Precision::F32 => true,
        Precision::F64 => false,
        Precision::Auto => exact_f32(values),
    }
}

/// A column of vertex values and whether it is written as `float`.
struct Column<'a> {
    name: &'a str,
    f32: bool,
}

/// Writes a PLY file. The mesh must have passed [`crate::io::check_writable`] for PLY
/// (indices in range, finite coordinates, valid property names). Scalars may be NaN or
/// infinite: binary keeps their bits, ASCII writes `NaN`, `inf` or `-inf`.
pub(crate) fn write(mesh: &PolyMesh, w: &mut dyn Write, opts: &WriteOptions) -> io::Result<()> {
    let binary = opts.ply_encoding == PlyEncoding::BinaryLittleEndian;
    let pos_f32 = use_f32(opts.precision, mesh.positions.iter().flat_map(|p| p.to_array()));
    let scalars: Vec<(Column<'_>, &[f64])> = mesh
        .vertex_scalars
        .iter()
        .map(|(name, v)| (Column { name, f32: use_f32(opts.precision, v.iter().copied()) }, v.as_slice()))
        .collect();
    let max_arity = mesh.faces().map(<[u32]>::len).max().unwrap_or(0);
    let count_ty = if max_arity <= usize::from(u8::MAX) { "uchar" } else { "uint" };
    let wide_index = mesh.vertex_count() > i32::MAX as usize;
    let index_ty = if wide_index { "uint" } else { "int" };

    let mut s = Sink::new(w);
    let fmt = if binary { "binary_little_endian" } else { "ascii" };
    let ty = |f32: bool| if f32 { "float" } else { "double" };
    writeln!(s.buf, "ply\nformat {fmt} 1.0\ncomment written by quadlod")?;
    writeln!(s.buf, "element vertex {}", mesh.vertex_count())?;
    for axis in ["x", "y", "z"] {
        writeln!(s.buf, "property {} {axis}", ty(pos_f32))?;
    }
    for (c, _) in &scalars {
        writeln!(s.buf, "property {} {}", ty(c.f32), c.name)?;
    }
    writeln!(s.buf, "element face {}", mesh.face_count())?;
    writeln!(s.buf, "property list {count_ty} {index_ty} vertex_indices")?;
    if !mesh.edges.is_empty() {
        writeln!(s.buf, "element edge {}", mesh.edges.len())?;
        writeln!(s.buf, "property {index_ty} vertex1\nproperty {index_ty} vertex2")?;
    }
    s.buf.extend_from_slice(b"end_header\n");

    let value = |buf: &mut Vec<u8>, x: f64, f32: bool, first: bool| {
        if binary {
            if f32 {
                buf.extend_from_slice(&(x as f32).to_le_bytes());
            } else {
                buf.extend_from_slice(&x.to_le_bytes());
            }
        } else {
            if !first {
                buf.push(b' ');
            }
            // Text of the (rounded) value that parses back exactly both as f64 and, rounded
            // to the declared type, as f32: readers that ignore the declared `float` type
            // (and parse every number as a double) still get the value written.
            push_f64(buf, if f32 { f64::from(x as f32) } else { x });
        }
    };
    // Indices fit the declared type: check_writable bounds them by the vertex count.
    let index = |buf: &mut Vec<u8>, v: u32, first: bool| {
        if binary {
            buf.extend_from_slice(&v.to_le_bytes());
        } else {
            if !first {
                buf.push(b' ');
            }
            push_u64(buf, u64::from(v));
        }
    };
    for (i, p) in mesh.positions.iter().enumerate() {
        let [x, y, z] = p.to_array();
        value(&mut s.buf, x, pos_f32, true);
        value(&mut s.buf, y, pos_f32, false);
        value(&mut s.buf, z, pos_f32, false);
        for (c, v) in &scalars {
            value(&mut s.buf, v.get(i).copied().unwrap_or(0.0), c.f32, false);
        }
        if !binary {
            s.buf.push(b'\n');
        }
        s.maybe_flush()?;
    }
    for face in mesh.faces() {
        let n = face.len() as u32;
        if binary {
            if count_ty == "uchar" {
                s.buf.push(n as u8);
            } else {
                s.buf.extend_from_slice(&n.to_le_bytes());
            }
        } else {
            push_u64(&mut s.buf, u64::from(n));
        }
        for &v in face {
            index(&mut s.buf, v, false);
        }
        if !binary {
            s.buf.push(b'\n');
        }
        s.maybe_flush()?;
    }
    for &[a, b] in &mesh.edges {
        index(&mut s.buf, a, true);
        index(&mut s.buf, b, false);
        if !binary {
            s.buf.push(b'\n');
        }
        s.maybe_flush()?;
    }
    s.finish()
}

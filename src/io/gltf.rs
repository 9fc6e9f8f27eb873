//! glTF 2.0 (`.gltf` JSON and `.glb` binary) through the `gltf` crate's document model.
//!
//! Read: every triangle primitive (`TRIANGLES`, `TRIANGLE_STRIP`, `TRIANGLE_FAN`; points and
//! lines are skipped, but a scene with nothing else is an error) of every mesh instance in
//! the default scene, or in all scenes if none is marked default, or of every mesh once,
//! untransformed, if there are no scenes. Node
//! transforms are applied in `f64`; a transform with negative determinant reverses the
//! winding, as the glTF specification says, so orientation is kept. Each primitive instance
//! brings its own vertices: nothing is merged (see [`crate::validate()`] for welding).
//! Positions may be `FLOAT` or, with `KHR_mesh_quantization`, (normalized) integers.
//! Instancing is bounded: the corners read may not exceed 64 per byte of buffer data (at
//! least 2^20), so a small document cannot expand into gigabytes.
//!
//! A `TRIANGLES` primitive must have a multiple of 3 indices (or vertices, without indices),
//! a strip or fan at least 3; positions are `FLOAT` `VEC3` unless `KHR_mesh_quantization`
//! is used. Buffers are exactly `byteLength` bytes: an external buffer is a file relative
//! to the document's directory, and must be a regular file (not a device, FIFO or
//! directory), of which only `byteLength` bytes are read.
//!
//! Not supported (errors): sparse accessors and accessors without a buffer view,
//! required extensions that change geometry storage (Draco, meshopt compression: any
//! required extension not known to leave positions and indices alone), and external
//! buffers when reading from bytes without a path. Required material, texture and light
//! extensions are accepted (they do not change the geometry).
//!
//! Why not the `gltf` crate's loaders: `Glb::from_slice` computes `header.length - 12`
//! unchecked (a panic in debug builds for a short length), `import_buffers` unwraps a
//! percent-decoding result (a panic on `%FF` in a URI), the accessor reader slices buffers
//! without checking view bounds, and the validator indexes `accessors[POSITION]` before
//! checking the index. So the GLB container, buffer loading and accessor decoding are done
//! here with checked arithmetic, the POSITION indices are checked before validation, and
//! the crate parses and validates the JSON document.

use super::error::{shown, Location, ReadErrorKind, LIMIT};
use crate::PolyMesh;
use glam::{DMat4, DQuat, DVec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use std::path::Path;

/// GLB chunk types.
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// Node instancing may repeat a mesh, but the triangles read may not exceed this many corners
/// per stored buffer byte (a 1 MB file may expand to 64M corners): a few kilobytes of JSON
/// must not make the reader allocate gigabytes.
const MAX_INSTANCING: u64 = 64;
/// The corner limit for tiny files.
const MIN_CORNER_LIMIT: u64 = 1 << 20;

/// Required extensions that do not change how positions and indices are stored.
fn harmless_extension(name: &str) -> bool {
    name == "KHR_mesh_quantization"
        || name.starts_with("KHR_materials_")
        || name.starts_with("KHR_texture_")
        || name == "KHR_lights_punctual"
        || name.starts_with("EXT_texture_")
}

fn data_err(what: &'static str, index: usize, expected: &'static str, found: impl Into<String>) -> ReadErrorKind {
    ReadErrorKind::GltfData { what, index, expected, found: found.into() }
}

fn le_u32(data: &[u8], at: usize) -> Result<u32, ReadErrorKind> {
    let b = data.get(at..at.saturating_add(4)).ok_or(ReadErrorKind::UnexpectedEof {
        at: Location::Byte(at as u64),
        expected: "GLB header or chunk header",
    })?;
    Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Splits a GLB file into its JSON chunk and optional BIN chunk; unknown chunks are skipped.
fn split_glb(data: &[u8]) -> Result<(&[u8], Option<&[u8]>), ReadErrorKind> {
    let version = le_u32(data, 4)?;
    if version != 2 {
        return Err(ReadErrorKind::Unsupported {
            at: Location::Byte(4),
            what: "GLB version",
            found: version.to_string(),
        });
    }
    let length = le_u32(data, 8)? as usize;
    if length > data.len() {
        return Err(ReadErrorKind::GlbLength { actual: data.len() as u64, declared: length as u64 });
    }
    let data = &data[..length];
    let mut at = 12usize;
    let mut json = None;
    let mut bin = None;
    while at < data.len() {
        let len = le_u32(data, at)? as usize;
        let ty = le_u32(data, at + 4)?;
        let start = at + 8;
        let end = start.checked_add(len).filter(|&e| e <= data.len()).ok_or(ReadErrorKind::GlbChunk {
            at: at as u64,
            len: len as u64,
            declared: length as u64,
            left: length.saturating_sub(start) as u64,
        })?;
        let chunk = &data[start..end];
        match ty {
            CHUNK_JSON if json.is_none() && at == 12 => json = Some(chunk),
            CHUNK_BIN if bin.is_none() && json.is_some() => bin = Some(chunk),
            CHUNK_JSON | CHUNK_BIN => {
                return Err(ReadErrorKind::BadHeader {
                    at: Location::Byte(at as u64),
                    expected: "one JSON chunk first, then at most one BIN chunk",
                    found: format!("chunk type {ty:#010x}"),
                })
            }
            _ => {} // readers MUST ignore chunks of unknown type
        }
        // chunks are 4-byte aligned; `end` <= length < usize::MAX
        at = end + (4 - end % 4) % 4;
    }
    let json = json.ok_or(ReadErrorKind::BadHeader {
        at: Location::Byte(12),
        expected: "a JSON chunk",
        found: "none".into(),
    })?;
    Ok((json, bin))
}

/// Decodes standard base64 (padding optional, no whitespace).
fn base64(s: &[u8]) -> Option<Vec<u8>> {
    let s = s.strip_suffix(b"==").or_else(|| s.strip_suffix(b"=")).unwrap_or(s);
    let val = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    if s.len() % 4 == 1 {
        return None;
    }
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 2);
    for chunk in s.chunks(4) {
        let mut acc = 0u32;
        for (i, &c) in chunk.iter().enumerate() {
            acc |= val(c)? << (18 - 6 * i);
        }
        let bytes = acc.to_be_bytes();
        out.extend_from_slice(&bytes[1..chunk.len()]);
    }
    Some(out)
}

/// Percent-decodes a relative URI into a path string.
fn percent_decode(uri: &str) -> Option<String> {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Reads an external buffer: at most `len` bytes of a regular file.
///
/// The file is checked to be a regular file before it is opened (a FIFO would block the
/// open, a device such as `/dev/zero` never ends) and again after; only `len` bytes are
/// read, so a large file is not read in full. (A path swapped for a FIFO between the check
/// and the open could still block the open; memory stays bounded.)
fn read_external(i: usize, path: &Path, len: usize) -> Result<Vec<u8>, ReadErrorKind> {
    use std::io::Read;
    // (the path comes from the document: its control characters are escaped)
    let shown_path = super::error::printable(&path.display().to_string());
    let unreadable = |e: std::io::Error| data_err("buffer", i, "a readable file", format!("{shown_path}: {e}"));
    let not_regular = |ty: std::fs::FileType| {
        data_err("buffer", i, "a regular file", format!("{shown_path}, which is {}", file_type_name(ty)))
    };
    let meta = std::fs::metadata(path).map_err(unreadable)?;
    if !meta.is_file() {
        return Err(not_regular(meta.file_type()));
    }
    let file = std::fs::File::open(path).map_err(unreadable)?;
    let meta = file.metadata().map_err(unreadable)?; // the path may have changed since
    if !meta.is_file() {
        return Err(not_regular(meta.file_type()));
    }
    let mut data = Vec::with_capacity(len.min(usize::try_from(meta.len()).unwrap_or(usize::MAX)));
    file.take(len as u64).read_to_end(&mut data).map_err(unreadable)?;
    if data.len() < len {
        return Err(data_err(
            "buffer",
            i,
            "at least byteLength bytes",
            format!("{shown_path} has {} bytes, byteLength is {len}", data.len()),
        ));
    }
    Ok(data)
}

/// What a non-regular file is, for an error message.
fn file_type_name(ty: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ty.is_fifo() {
            return "a FIFO";
        }
        if ty.is_char_device() {
            return "a character device";
        }
        if ty.is_block_device() {
            return "a block device";
        }
        if ty.is_socket() {
            return "a socket";
        }
    }
    if ty.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

/// Loads every buffer, each exactly `byteLength` bytes: a GLB BIN chunk or data URI may be
/// longer (padding), an external file is read only that far; anything shorter is an error.
fn load_buffers(doc: &gltf::Document, bin: Option<&[u8]>, base: Option<&Path>) -> Result<Vec<Vec<u8>>, ReadErrorKind> {
    let mut out = Vec::new();
    for buffer in doc.buffers() {
        let i = buffer.index();
        let len = buffer.length();
        if len == 0 {
            // glTF 2.0: byteLength is required and at least 1 (the gltf crate reads a missing
            // one as 0, which would make every view of the buffer look out of range)
            return Err(data_err("buffer", i, "a byteLength of at least 1", "0 or none"));
        }
        let short = |what: &str, have: usize| {
            data_err("buffer", i, "at least byteLength bytes", format!("{what} has {have} bytes, byteLength is {len}"))
        };
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => {
                let bin = bin.ok_or_else(|| data_err("buffer", i, "a GLB BIN chunk", "none"))?;
                bin.get(..len).ok_or_else(|| short("the BIN chunk", bin.len()))?.to_vec()
            }
            gltf::buffer::Source::Uri(uri) => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let (_, payload) = rest
                        .split_once(";base64,")
                        .ok_or_else(|| data_err("buffer", i, "a base64 data URI", shown(uri.as_bytes())))?;
                    let mut data = base64(payload.as_bytes())
                        .ok_or_else(|| data_err("buffer", i, "valid base64", "invalid characters"))?;
                    if data.len() < len {
                        return Err(short("the data URI", data.len()));
                    }
                    data.truncate(len);
                    data
                } else if uri.contains(':') {
                    return Err(data_err("buffer", i, "a data URI or a relative path", shown(uri.as_bytes())));
                } else {
                    let base = base.ok_or_else(|| {
                        data_err("buffer", i, "an embedded buffer (reading from bytes)", shown(uri.as_bytes()))
                    })?;
                    let rel = percent_decode(uri)
                        .ok_or_else(|| data_err("buffer", i, "a valid percent-encoded path", shown(uri.as_bytes())))?;
                    // Relative to the document's directory: a rooted path (or, on Windows, a
                    // drive prefix such as `C:` from `C%3A`) would replace it.
                    let rooted = Path::new(&rel)
                        .components()
                        .any(|c| matches!(c, std::path::Component::Prefix(_) | std::path::Component::RootDir));
                    if rooted {
                        return Err(data_err("buffer", i, "a data URI or a relative path", shown(uri.as_bytes())));
                    }
                    read_external(i, &base.join(rel), len)?
                }
            }
        };
        out.push(data);
    }
    Ok(out)
}

/// The bytes of each element of an accessor: `(data, first offset, stride, element size)`,
/// with every element checked to lie inside its view and buffer.
fn accessor_bytes<'b>(
    acc: &gltf::Accessor<'_>,
    buffers: &'b [Vec<u8>],
) -> Result<(&'b [u8], usize, usize, usize), ReadErrorKind> {
    let i = acc.index();
    if acc.sparse().is_some() {
        return Err(ReadErrorKind::Unsupported {
            at: Location::File,
            what: "glTF sparse accessor",
            found: format!("accessor {i}"),
        });
    }
    let view = acc.view().ok_or_else(|| data_err("accessor", i, "a bufferView", "none"))?;
    let buf = buffers
        .get(view.buffer().index())
        .ok_or_else(|| data_err("bufferView", view.index(), "a loaded buffer", "none"))?;
    let view_end = view.offset().checked_add(view.length()).filter(|&e| e <= buf.len()).ok_or_else(|| {
        data_err(
            "bufferView",
            view.index(),
            "a range inside its buffer",
            format!("{}+{} > {}", view.offset(), view.length(), buf.len()),
        )
    })?;
    let data = &buf[view.offset()..view_end];
    let elem = acc.size();
    let stride = view.stride().unwrap_or(elem);
    if stride < elem {
        return Err(data_err("bufferView", view.index(), "byteStride >= element size", stride.to_string()));
    }
    let count = acc.count();
    if count > 0 {
        let last = (count - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(acc.offset()))
            .and_then(|x| x.checked_add(elem))
            .filter(|&end| end <= data.len());
        if last.is_none() {
            return Err(data_err(
                "accessor",
                i,
                "all elements inside its bufferView",
                format!("{count} elements of {elem} bytes, stride {stride}, view {} bytes", data.len()),
            ));
        }
    }
    Ok((data, acc.offset(), stride, elem))
}

fn component(b: &[u8], ty: DataType, normalized: bool) -> f64 {
    // b has exactly ty.size() bytes (checked by the caller's slicing)
    let f = |n: usize| -> [u8; 4] {
        let mut a = [0u8; 4];
        a[..n].copy_from_slice(&b[..n]);
        a
    };
    match ty {
        DataType::F32 => f64::from(f32::from_le_bytes(f(4))),
        DataType::U32 => f64::from(u32::from_le_bytes(f(4))) / if normalized { f64::from(u32::MAX) } else { 1.0 },
        DataType::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])) / if normalized { 65535.0 } else { 1.0 },
        DataType::I16 => {
            let v = f64::from(i16::from_le_bytes([b[0], b[1]]));
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U8 => f64::from(b[0]) / if normalized { 255.0 } else { 1.0 },
        DataType::I8 => {
            let v = f64::from(b[0] as i8);
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
    }
}

fn read_positions(acc: &gltf::Accessor<'_>, buffers: &[Vec<u8>]) -> Result<Vec<DVec3>, ReadErrorKind> {
    if acc.dimensions() != Dimensions::Vec3 {
        return Err(data_err("accessor", acc.index(), "VEC3 positions", format!("{:?}", acc.dimensions())));
    }
    let (data, offset, stride, _) = accessor_bytes(acc, buffers)?;
    let ty = acc.data_type();
    let cs = ty.size();
    let (norm, count) = (acc.normalized(), acc.count());
    let mut out = Vec::with_capacity(count); // count * elem <= view length, checked
    for k in 0..count {
        let at = offset + k * stride;
        let e = &data[at..at + 3 * cs];
        out.push(DVec3::new(
            component(&e[..cs], ty, norm),
            component(&e[cs..2 * cs], ty, norm),
            component(&e[2 * cs..], ty, norm),
        ));
    }
    Ok(out)
}

fn read_indices(acc: &gltf::Accessor<'_>, buffers: &[Vec<u8>], vertex_count: usize) -> Result<Vec<u32>, ReadErrorKind> {
    let ty = acc.data_type();
    if acc.dimensions() != Dimensions::Scalar || !matches!(ty, DataType::U8 | DataType::U16 | DataType::U32) {
        return Err(data_err(
            "accessor",
            acc.index(),
            "SCALAR unsigned byte/short/int indices",
            format!("{:?} {:?}", acc.dimensions(), ty),
        ));
    }
    let (data, offset, stride, cs) = accessor_bytes(acc, buffers)?;
    let mut out = Vec::with_capacity(acc.count());
    for k in 0..acc.count() {
        let at = offset + k * stride;
        let v = component(&data[at..at + cs], ty, false) as u64;
        if v >= vertex_count as u64 {
            return Err(data_err(
                "accessor",
                acc.index(),
                "indices below the POSITION count",
                format!("index {v} of {vertex_count} at element {k}"),
            ));
        }
        out.push(v as u32);
    }
    Ok(out)
}

fn node_matrix(node: &gltf::Node<'_>) -> DMat4 {
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from))),
        gltf::scene::Transform::Decomposed { translation: t, rotation: r, scale: s } => {
            let q = DQuat::from_xyzw(r[0].into(), r[1].into(), r[2].into(), r[3].into());
            let q = if q.length_squared() > 0.0 { q.normalize() } else { DQuat::IDENTITY };
            DMat4::from_scale_rotation_translation(
                DVec3::from_array(s.map(f64::from)),
                q,
                DVec3::from_array(t.map(f64::from)),
            )
        }
    }
}

/// The glTF name of a primitive mode.
fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Points => "POINTS",
        Mode::Lines => "LINES",
        Mode::LineLoop => "LINE_LOOP",
        Mode::LineStrip => "LINE_STRIP",
        Mode::Triangles => "TRIANGLES",
        Mode::TriangleStrip => "TRIANGLE_STRIP",
        Mode::TriangleFan => "TRIANGLE_FAN",
    }
}

/// The glTF name of a component type.
fn type_name(ty: DataType) -> &'static str {
    match ty {
        DataType::I8 => "BYTE",
        DataType::U8 => "UNSIGNED_BYTE",
        DataType::I16 => "SHORT",
        DataType::U16 => "UNSIGNED_SHORT",
        DataType::U32 => "UNSIGNED_INT",
        DataType::F32 => "FLOAT",
    }
}

/// The glTF name of an accessor type.
fn dims_name(dims: Dimensions) -> &'static str {
    match dims {
        Dimensions::Scalar => "SCALAR",
        Dimensions::Vec2 => "VEC2",
        Dimensions::Vec3 => "VEC3",
        Dimensions::Vec4 => "VEC4",
        Dimensions::Mat2 => "MAT2",
        Dimensions::Mat3 => "MAT3",
        Dimensions::Mat4 => "MAT4",
    }
}

/// The shared state of one document's traversal.
struct Reading<'b> {
    buffers: &'b [Vec<u8>],
    /// The instancing bound on corners.
    max_corners: u64,
    /// `KHR_mesh_quantization` is used: positions may be integers.
    quantized: bool,
    /// Triangle primitives with positions read so far.
    triangle_primitives: usize,
    /// Modes of the primitives skipped as not triangles, in order of first appearance.
    skipped_modes: Vec<&'static str>,
    /// Triangle primitives skipped for lack of a POSITION attribute.
    without_positions: usize,
}

impl Reading<'_> {
    /// The error for a scene that had primitives but no readable triangles, if so.
    fn nothing_read(&self) -> Option<ReadErrorKind> {
        if self.triangle_primitives > 0 {
            return None;
        }
        let mut reasons = Vec::new();
        match self.skipped_modes.as_slice() {
            [] => {}
            [one] => reasons.push(format!("mode {one} is not supported")),
            many => reasons.push(format!("modes {} are not supported", many.join(", "))),
        }
        if self.without_positions > 0 {
            reasons.push(format!("{} without a POSITION attribute", self.without_positions));
        }
        (!reasons.is_empty()).then(|| ReadErrorKind::NoTrianglePrimitives { reason: reasons.join("; ") })
    }
}

/// Appends one mesh instance, transformed by `m`.
fn add_mesh(out: &mut PolyMesh, mesh: &gltf::Mesh<'_>, m: DMat4, r: &mut Reading<'_>) -> Result<(), ReadErrorKind> {
    let flip = m.determinant() < 0.0;
    for prim in mesh.primitives() {
        let mode = prim.mode();
        let prim_err =
            |problem: String| ReadErrorKind::GltfPrimitive { mesh: mesh.index(), primitive: prim.index(), problem };
        if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            let name = mode_name(mode);
            if !r.skipped_modes.contains(&name) {
                r.skipped_modes.push(name);
            }
            continue;
        }
        let Some(pos_acc) = prim.get(&gltf::Semantic::Positions) else {
            r.without_positions += 1;
            continue;
        };
        let (dims, ty) = (pos_acc.dimensions(), pos_acc.data_type());
        if dims != Dimensions::Vec3 || (ty != DataType::F32 && !r.quantized) {
            let need = if r.quantized { "VEC3" } else { "FLOAT VEC3 (integers need KHR_mesh_quantization)" };
            return Err(prim_err(format!(
                "POSITION accessor {} is {} {}, expected {need}",
                pos_acc.index(),
                dims_name(dims),
                type_name(ty)
            )));
        }
        // Instancing multiplies stored geometry; bound the product before decoding it.
        let stored = prim.indices().map_or(pos_acc.count(), |a| a.count()) as u64;
        let total = out.corners.len() as u64 + stored;
        if total > r.max_corners {
            return Err(ReadErrorKind::ExceedsLimit {
                at: Location::File,
                what: "instanced face corner",
                count: total,
                max: r.max_corners,
            });
        }
        let local = read_positions(&pos_acc, r.buffers)?;
        let (indices, what) = match prim.indices() {
            Some(acc) => (read_indices(&acc, r.buffers, local.len())?, "indices"),
            None => ((0..local.len() as u32).collect(), "vertices (no indices)"),
        };
        // The index (or, without indices, vertex) count must make whole triangles: nothing
        // is dropped silently.
        let n = indices.len();
        match mode {
            Mode::Triangles if n % 3 != 0 => {
                return Err(prim_err(format!("{n} {what} is not a multiple of 3")));
            }
            Mode::TriangleStrip | Mode::TriangleFan if n < 3 => {
                return Err(prim_err(format!(
                    "{} with {n} {what} has no triangle (needs at least 3)",
                    mode_name(mode)
                )));
            }
            _ => {}
        }
        r.triangle_primitives += 1;
        let base = out.positions.len();
        if base + local.len() >= u32::MAX as usize {
            return Err(ReadErrorKind::ExceedsLimit {
                at: Location::File,
                what: "vertex",
                count: (base + local.len()) as u64,
                max: LIMIT,
            });
        }
        for (k, p) in local.iter().enumerate() {
            let q = m.transform_point3(*p);
            if let Some(&value) = q.to_array().iter().find(|c| !c.is_finite()) {
                return Err(ReadErrorKind::NonFiniteCoordinate {
                    at: Location::File,
                    vertex: (base + k) as u64,
                    value,
                });
            }
            out.positions.push(q);
        }
        let tri_count = match mode {
            Mode::Triangles => n / 3,
            _ => n.saturating_sub(2),
        };
        if out.corners.len() + 3 * tri_count >= u32::MAX as usize {
            return Err(ReadErrorKind::ExceedsLimit {
                at: Location::File,
                what: "face corner",
                count: (out.corners.len() + 3 * tri_count) as u64,
                max: LIMIT,
            });
        }
        out.corners.reserve(3 * tri_count);
        for t in 0..tri_count {
            let [a, b, c] = match mode {
                Mode::Triangles => [3 * t, 3 * t + 1, 3 * t + 2],
                // spec: p_i = {v_i, v_(i+(1+i%2)), v_(i+(2-i%2))}
                Mode::TriangleStrip => [t, t + 1 + t % 2, t + 2 - t % 2],
                // spec: p_i = {v_(i+1), v_(i+2), v_0}
                _ => [t + 1, t + 2, 0],
            };
            let tri = [indices[a], indices[b], indices[c]].map(|v| v + base as u32);
            if flip {
                out.corners.extend_from_slice(&[tri[0], tri[2], tri[1]]);
            } else {
                out.corners.extend_from_slice(&tri);
            }
            out.starts.push(out.corners.len() as u32);
        }
    }
    Ok(())
}

/// Reads a glTF or GLB file; external buffers are resolved against `base` if given.
///
/// The content decides: bytes starting with the GLB magic are read as GLB, others as glTF
/// JSON. With `glb` (the file is named `.glb`), bytes that are neither give
/// [`ReadErrorKind::NotGlb`] rather than a JSON syntax error.
pub(crate) fn read(data: &[u8], base: Option<&Path>, glb: bool) -> Result<PolyMesh, ReadErrorKind> {
    let is_glb = data.starts_with(b"glTF");
    let (json, bin) = if is_glb { split_glb(data)? } else { (data, None) };
    let de = |e| ReadErrorKind::Gltf { source: gltf::Error::Deserialize(e) };
    let mut value: gltf::json::Value = match gltf::json::deserialize::from_slice(json) {
        Ok(v) => v,
        Err(_) if glb && !is_glb => {
            return Err(ReadErrorKind::NotGlb {
                magic: String::from_utf8_lossy(&data[..data.len().min(4)]).into_owned(),
            })
        }
        Err(e) => return Err(de(e)),
    };
    // `scene.nodes` is optional in the specification but required by gltf-json: a scene
    // without nodes is an empty scene.
    if let Some(scenes) = value.get_mut("scenes").and_then(|s| s.as_array_mut()) {
        for scene in scenes.iter_mut().filter_map(|s| s.as_object_mut()) {
            scene.entry("nodes").or_insert_with(|| gltf::json::Value::Array(Vec::new()));
        }
    }
    let root: gltf::json::Root = gltf::json::deserialize::from_value(value).map_err(de)?;
    // The crate's validator indexes accessors[POSITION] before checking the index.
    for (mi, mesh) in root.meshes.iter().enumerate() {
        for prim in &mesh.primitives {
            for acc in prim.attributes.values() {
                if acc.value() >= root.accessors.len() {
                    return Err(data_err(
                        "mesh",
                        mi,
                        "attribute accessors that exist",
                        format!("accessor {}", acc.value()),
                    ));
                }
            }
        }
    }
    // The crate's validator refuses every required extension it does not implement, even
    // those that only concern materials; only the ones that change geometry storage matter
    // here, so those are refused with their name and the others are accepted.
    let mut root = root;
    if let Some(ext) = root.extensions_required.iter().find(|e| !harmless_extension(e)) {
        return Err(ReadErrorKind::Unsupported {
            at: Location::File,
            what: "required glTF extension",
            found: ext.clone(),
        });
    }
    let quantized = root.extensions_used.iter().chain(&root.extensions_required).any(|e| e == "KHR_mesh_quantization");
    root.extensions_required.clear();
    let doc = gltf::Document::from_json(root).map_err(|source| ReadErrorKind::Gltf { source })?;
    let buffers = load_buffers(&doc, bin, base)?;
    let stored: u64 = buffers.iter().map(|b| b.len() as u64).sum();
    let max_corners = stored.saturating_mul(MAX_INSTANCING).clamp(MIN_CORNER_LIMIT, LIMIT);
    let mut r = Reading {
        buffers: &buffers,
        max_corners,
        quantized,
        triangle_primitives: 0,
        skipped_modes: Vec::new(),
        without_positions: 0,
    };
    let mut out = PolyMesh::new();
    let scenes: Vec<gltf::Scene<'_>> = match doc.default_scene() {
        Some(s) => vec![s],
        None => doc.scenes().collect(),
    };
    if scenes.is_empty() {
        for mesh in doc.meshes() {
            add_mesh(&mut out, &mesh, DMat4::IDENTITY, &mut r)?;
        }
        return r.nothing_read().map_or(Ok(out), Err);
    }
    let node_count = doc.nodes().count();
    for scene in scenes {
        // In a valid file the node hierarchy is a forest, so each node is reached at most
        // once per scene; a repeat means a cycle or a shared child and is refused (it could
        // otherwise loop forever or blow up exponentially).
        let mut seen = vec![false; node_count];
        let mut stack: Vec<(gltf::Node<'_>, DMat4)> = scene.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
        stack.reverse();
        while let Some((node, parent)) = stack.pop() {
            let i = node.index();
            if std::mem::replace(&mut seen[i], true) {
                return Err(data_err("node", i, "a node hierarchy that is a tree", "a node reached twice"));
            }
            let m = parent * node_matrix(&node);
            if let Some(mesh) = node.mesh() {
                add_mesh(&mut out, &mesh, m, &mut r)?;
            }
            let children: Vec<_> = node.children().collect();
            stack.extend(children.into_iter().rev().map(|c| (c, m)));
        }
    }
    r.nothing_read().map_or(Ok(out), Err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_decodes_with_and_without_padding() {
        assert_eq!(base64(b"TWFu").unwrap(), b"Man");
        assert_eq!(base64(b"TWE=").unwrap(), b"Ma");
        assert_eq!(base64(b"TQ==").unwrap(), b"M");
        assert_eq!(base64(b"TQ").unwrap(), b"M");
        assert_eq!(base64(b"").unwrap(), b"");
        assert!(base64(b"T").is_none());
        assert!(base64(b"T!==").is_none());
    }

    #[test]
    fn percent_decoding_rejects_bad_escapes() {
        assert_eq!(percent_decode("a%20b.bin").unwrap(), "a b.bin");
        assert!(percent_decode("%FF").is_none());
        assert!(percent_decode("%4").is_none());
    }

    fn read_glb(data: &[u8], base: Option<&Path>) -> Result<PolyMesh, ReadErrorKind> {
        read(data, base, true)
    }

    #[test]
    fn glb_container_is_checked() {
        let e = read_glb(b"glTF\x02\0\0\0\x04\0\0\0", None).unwrap_err();
        assert!(matches!(e, ReadErrorKind::BadHeader { .. }), "{e}");
        let e = read_glb(b"glTF\x02\0\0\0\xff\0\0\0", None).unwrap_err();
        assert!(matches!(e, ReadErrorKind::GlbLength { actual: 12, declared: 255 }), "{e}");
        assert_eq!(e.to_string(), "file is 12 bytes but its GLB header declares 255 (truncated?)");
        let e = read_glb(b"glTF\x01\0\0\0\x0c\0\0\0", None).unwrap_err();
        assert!(matches!(e, ReadErrorKind::Unsupported { .. }), "{e}");
        let e = read_glb(b"glTF\x02\0\0\0\x14\0\0\0\xff\xff\xff\xffJSON", None).unwrap_err();
        assert!(matches!(e, ReadErrorKind::GlbChunk { at: 12, len: 0xffff_ffff, declared: 20, left: 0 }), "{e}");
        // a chunk header cut off by the declared length
        let e = read_glb(b"glTF\x02\0\0\0\x10\0\0\0\x04\0\0\0JSON", None).unwrap_err();
        assert!(matches!(e, ReadErrorKind::UnexpectedEof { .. }), "{e}");
    }
}

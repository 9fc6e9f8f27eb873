//! Stanford PLY: `ascii`, `binary_little_endian` and `binary_big_endian`.
//!
//! Read: every element and property the header declares, in file order. The `vertex` element
//! needs scalar `x`, `y`, `z` (any numeric type); every *other scalar* vertex property goes
//! into [`PolyMesh::vertex_scalars`](crate::mesh::PolyMesh::vertex_scalars) under its name
//! (normals, colours, `quality`, ...), as it is (NaN and infinities included: only
//! coordinates must be finite), vertex list properties are skipped. The `face` element
//! needs a list property `vertex_indices` or `vertex_index` (any integer count and index
//! types); other face properties (flags, colours, texture-coordinate lists) are skipped. An
//! `edge` element with scalar integer `vertex1` and `vertex2` goes into
//! [`PolyMesh::edges`](crate::mesh::PolyMesh::edges). Any other element (`material`,
//! `tristrips`, ...) is skipped, list properties included. ASCII values are parsed as their
//! declared type (a `float` is rounded to `f32`), so every type reads back exactly what a
//! writer of that type meant.
//!
//! Untrusted input: each element's count is checked against the bytes left (each row needs
//! at least the sum of its fixed sizes in binary, two bytes per value in ASCII) before
//! anything is allocated; integer values are range-checked against their declared type in
//! ASCII; data after the last element is an error, except whitespace (some writers end
//! binary files with a newline).
//!
//! Written: `x y z` (`float` or `double`, see [`super::Precision`]), every vertex scalar,
//! `face` with `list uchar int vertex_indices` (`uint` count when a face has more than 255
//! corners, `uint` indices beyond `i32::MAX` vertices), and `edge` with `int vertex1,
//! vertex2` when there are edges.

mod read;
mod write;

pub(crate) use read::read;
pub(crate) use write::write;

use super::error::{shown, Location, ReadErrorKind};

/// A PLY scalar type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &[u8]) -> Option<Self> {
        Some(match name {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// Size in bytes in the binary encodings.
    pub(crate) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    pub(crate) fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// Range of an integer type.
    pub(crate) fn int_range(self) -> (i64, i64) {
        match self {
            Scalar::I8 => (i8::MIN.into(), i8::MAX.into()),
            Scalar::U8 => (0, u8::MAX.into()),
            Scalar::I16 => (i16::MIN.into(), i16::MAX.into()),
            Scalar::U16 => (0, u16::MAX.into()),
            Scalar::I32 => (i32::MIN.into(), i32::MAX.into()),
            Scalar::U32 => (0, u32::MAX.into()),
            Scalar::F32 | Scalar::F64 => (i64::MIN, i64::MAX),
        }
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            Scalar::I8 => "char",
            Scalar::U8 => "uchar",
            Scalar::I16 => "short",
            Scalar::U16 => "ushort",
            Scalar::I32 => "int",
            Scalar::U32 => "uint",
            Scalar::F32 => "float",
            Scalar::F64 => "double",
        }
    }
}

/// A property: a scalar, or a list with an integer count type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
pub(crate) struct Property {
    pub(crate) name: String,
    pub(crate) kind: Kind,
}

#[derive(Debug, Clone)]
pub(crate) struct Element {
    pub(crate) name: String,
    pub(crate) count: u64,
    pub(crate) props: Vec<Property>,
    /// Header line of the `element` statement.
    pub(crate) line: u64,
}

impl Element {
    pub(crate) fn find(&self, name: &str) -> Option<(usize, &Property)> {
        self.props.iter().enumerate().find(|(_, p)| p.name == name)
    }

    /// Minimum bytes of one row in binary (lists may be empty).
    pub(crate) fn min_binary_row(&self) -> u64 {
        self.props
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => s.size() as u64,
                Kind::List { count, .. } => count.size() as u64,
            })
            .sum()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Encoding {
    Ascii,
    BinaryLe,
    BinaryBe,
}

#[derive(Debug, Clone)]
pub(crate) struct Header {
    pub(crate) encoding: Encoding,
    pub(crate) elements: Vec<Element>,
    /// Byte offset of the first body byte.
    pub(crate) body: usize,
    /// Line number of the first body line (for ASCII).
    pub(crate) body_line: u64,
}

fn bad(line: u64, expected: &'static str, found: &[u8]) -> ReadErrorKind {
    ReadErrorKind::BadHeader { at: Location::Line(line), expected, found: shown(found) }
}

/// The file ends inside the header, at `line`.
fn truncated_header(line: u64) -> ReadErrorKind {
    ReadErrorKind::UnexpectedEof { at: Location::Line(line), expected: "\"end_header\" (the header is truncated)" }
}

/// Parses the header up to and including `end_header`.
pub(crate) fn parse_header(data: &[u8]) -> Result<Header, ReadErrorKind> {
    let magic_ok = data.starts_with(b"ply\n") || data.starts_with(b"ply\r\n");
    if !magic_ok && !data.is_empty() && (b"ply\n".starts_with(data) || b"ply\r\n".starts_with(data)) {
        return Err(truncated_header(1));
    }
    if !magic_ok {
        return Err(ReadErrorKind::BadMagic { expected: "\"ply\" line", found: shown(&data[..data.len().min(16)]) });
    }
    let mut pos = 0usize;
    let mut line_no = 0u64;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let rest = &data[pos..];
        let Some(nl) = rest.iter().position(|&b| b == b'\n') else {
            return Err(truncated_header(line_no + 1));
        };
        let raw = &rest[..nl];
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        pos += nl + 1;
        line_no += 1;
        if line_no == 1 {
            continue; // "ply"
        }
        let toks: Vec<&[u8]> = line.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty()).collect();
        match toks.first().copied() {
            None => continue,
            Some(b"comment" | b"obj_info") => continue,
            Some(b"format") => {
                if encoding.is_some() {
                    return Err(bad(line_no, "a single format line", line));
                }
                let [_, enc, ver] = toks[..] else { return Err(bad(line_no, "format <encoding> 1.0", line)) };
                if ver != b"1.0" && ver != b"1" {
                    return Err(ReadErrorKind::Unsupported {
                        at: Location::Line(line_no),
                        what: "PLY version",
                        found: shown(ver),
                    });
                }
                encoding = Some(match enc {
                    b"ascii" => Encoding::Ascii,
                    b"binary_little_endian" => Encoding::BinaryLe,
                    b"binary_big_endian" => Encoding::BinaryBe,
                    _ => {
                        return Err(ReadErrorKind::Unsupported {
                            at: Location::Line(line_no),
                            what: "PLY format",
                            found: shown(enc),
                        })
                    }
                });
            }
            Some(b"element") => {
                let [_, name, count] = toks[..] else { return Err(bad(line_no, "element <name> <count>", line)) };
                let count = super::text::parse_u64(count).ok_or_else(|| bad(line_no, "element count", count))?;
                let name = String::from_utf8_lossy(name).into_owned();
                if elements.iter().any(|e| e.name == name) {
                    return Err(bad(line_no, "distinct element names", line));
                }
                elements.push(Element { name, count, props: Vec::new(), line: line_no });
            }
            Some(b"property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(bad(line_no, "\"element\" before \"property\"", line));
                };
                let ty = |t: &[u8]| {
                    Scalar::parse(t).ok_or_else(|| ReadErrorKind::Unsupported {
                        at: Location::Line(line_no),
                        what: "PLY property type",
                        found: shown(t),
                    })
                };
                let (name, kind) = match toks[..] {
                    [_, b"list", c, i, name] => {
                        let count = ty(c)?;
                        if count.is_float() {
                            return Err(ReadErrorKind::Unsupported {
                                at: Location::Line(line_no),
                                what: "PLY list count type",
                                found: shown(c),
                            });
                        }
                        (name, Kind::List { count, item: ty(i)? })
                    }
                    [_, t, name] if t != b"list" => (name, Kind::Scalar(ty(t)?)),
                    _ => {
                        return Err(bad(line_no, "property <type> <name> or property list <type> <type> <name>", line))
                    }
                };
                let name = String::from_utf8_lossy(name).into_owned();
                if el.find(&name).is_some() {
                    return Err(bad(line_no, "distinct property names", line));
                }
                el.props.push(Property { name, kind });
            }
            Some(b"end_header") => {
                let encoding = encoding.ok_or_else(|| bad(line_no, "a format line before end_header", line))?;
                return Ok(Header { encoding, elements, body: pos, body_line: line_no + 1 });
            }
            Some(other) => return Err(bad(line_no, "format, element, property, comment or end_header", other)),
        }
    }
}

#[cfg(test)]
mod tests;

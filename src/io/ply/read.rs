//! PLY bodies: one generic element reader over an ASCII or a binary value source.

use super::{parse_header, Element, Encoding, Kind, Scalar};
use crate::io::error::{shown, Location, ReadErrorKind, LIMIT};
use crate::io::text::{parse_f32, parse_f64, parse_i64, Tokens};
use crate::PolyMesh;
use glam::DVec3;

/// A stream of PLY values.
trait Values {
    /// Where the next value starts.
    fn at(&mut self) -> Location;
    /// Bytes left.
    fn left(&self) -> u64;
    /// Minimum bytes a value (scalar or list entry) of this type occupies.
    fn min_value_bytes(&self, ty: Scalar) -> u64;
    /// Minimum bytes of one row of `el`.
    fn min_row_bytes(&self, el: &Element) -> u64;
    fn float(&mut self, ty: Scalar, what: &'static str) -> Result<f64, ReadErrorKind>;
    fn int(&mut self, ty: Scalar, what: &'static str) -> Result<i64, ReadErrorKind>;
    fn skip(&mut self, ty: Scalar, n: u64) -> Result<(), ReadErrorKind>;
    /// Checks that nothing but whitespace follows.
    fn finish(self) -> Result<(), ReadErrorKind>;
}

struct Ascii<'a>(Tokens<'a>);

impl<'a> Ascii<'a> {
    fn token(&mut self, what: &'static str) -> Result<&'a [u8], ReadErrorKind> {
        self.0.next_token().ok_or(ReadErrorKind::UnexpectedEof { at: Location::Line(self.0.line()), expected: what })
    }
}

impl Values for Ascii<'_> {
    fn at(&mut self) -> Location {
        Location::Line(self.0.peek_line())
    }
    fn left(&self) -> u64 {
        self.0.left()
    }
    fn min_value_bytes(&self, _: Scalar) -> u64 {
        2 // a digit and a separator
    }
    fn min_row_bytes(&self, el: &Element) -> u64 {
        2 * el.props.len() as u64
    }
    fn float(&mut self, ty: Scalar, what: &'static str) -> Result<f64, ReadErrorKind> {
        if !ty.is_float() {
            return self.int(ty, what).map(|v| v as f64);
        }
        let tok = self.token(what)?;
        let v = if ty == Scalar::F32 { parse_f32(tok).map(f64::from) } else { parse_f64(tok) };
        v.ok_or_else(|| ReadErrorKind::BadNumber {
            at: Location::Line(self.0.line()),
            expected: ty.name(),
            found: shown(tok),
        })
    }
    fn int(&mut self, ty: Scalar, what: &'static str) -> Result<i64, ReadErrorKind> {
        let tok = self.token(what)?;
        let (lo, hi) = ty.int_range();
        match parse_i64(tok) {
            Some(v) if !ty.is_float() && (lo..=hi).contains(&v) => Ok(v),
            _ => Err(ReadErrorKind::BadNumber {
                at: Location::Line(self.0.line()),
                expected: ty.name(),
                found: shown(tok),
            }),
        }
    }
    fn skip(&mut self, _: Scalar, n: u64) -> Result<(), ReadErrorKind> {
        for _ in 0..n {
            self.token("property value")?;
        }
        Ok(())
    }
    fn finish(mut self) -> Result<(), ReadErrorKind> {
        match self.0.next_token() {
            Some(_) => Err(ReadErrorKind::TrailingData { at: Location::Line(self.0.line()), bytes: self.0.left() + 1 }),
            None => Ok(()),
        }
    }
}

struct Binary<'a> {
    data: &'a [u8],
    pos: usize,
    big: bool,
}

impl Binary<'_> {
    fn take<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], ReadErrorKind> {
        let bytes = self
            .data
            .get(self.pos..self.pos.saturating_add(N))
            .ok_or(ReadErrorKind::UnexpectedEof { at: Location::Byte(self.pos as u64), expected: what })?;
        let mut out = [0u8; N];
        out.copy_from_slice(bytes);
        self.pos += N;
        Ok(out)
    }
}

macro_rules! num {
    ($self:ident, $t:ty, $what:ident) => {{
        let b = $self.take::<{ std::mem::size_of::<$t>() }>($what)?;
        if $self.big {
            <$t>::from_be_bytes(b)
        } else {
            <$t>::from_le_bytes(b)
        }
    }};
}

impl Values for Binary<'_> {
    fn at(&mut self) -> Location {
        Location::Byte(self.pos as u64)
    }
    fn left(&self) -> u64 {
        (self.data.len() - self.pos) as u64
    }
    fn min_value_bytes(&self, ty: Scalar) -> u64 {
        ty.size() as u64
    }
    fn min_row_bytes(&self, el: &Element) -> u64 {
        el.min_binary_row()
    }
    fn float(&mut self, ty: Scalar, what: &'static str) -> Result<f64, ReadErrorKind> {
        Ok(match ty {
            Scalar::F32 => f64::from(num!(self, f32, what)),
            Scalar::F64 => num!(self, f64, what),
            _ => self.int(ty, what)? as f64,
        })
    }
    fn int(&mut self, ty: Scalar, what: &'static str) -> Result<i64, ReadErrorKind> {
        Ok(match ty {
            Scalar::I8 => i64::from(num!(self, i8, what)),
            Scalar::U8 => i64::from(num!(self, u8, what)),
            Scalar::I16 => i64::from(num!(self, i16, what)),
            Scalar::U16 => i64::from(num!(self, u16, what)),
            Scalar::I32 => i64::from(num!(self, i32, what)),
            Scalar::U32 => i64::from(num!(self, u32, what)),
            // The header check refuses float counts and indices; read them as a float if
            // a caller asks anyway.
            Scalar::F32 | Scalar::F64 => self.float(ty, what)? as i64,
        })
    }
    fn skip(&mut self, ty: Scalar, n: u64) -> Result<(), ReadErrorKind> {
        let bytes = n.saturating_mul(ty.size() as u64);
        if bytes > self.left() {
            return Err(ReadErrorKind::UnexpectedEof {
                at: Location::Byte(self.pos as u64),
                expected: "property values",
            });
        }
        self.pos += bytes as usize;
        Ok(())
    }
    fn finish(self) -> Result<(), ReadErrorKind> {
        let rest = &self.data[self.pos..];
        if rest.iter().all(u8::is_ascii_whitespace) {
            Ok(())
        } else {
            Err(ReadErrorKind::TrailingData { at: Location::Byte(self.pos as u64), bytes: rest.len() as u64 })
        }
    }
}

/// Reads a PLY file.
pub(crate) fn read(data: &[u8]) -> Result<PolyMesh, ReadErrorKind> {
    let h = parse_header(data)?;
    match h.encoding {
        Encoding::Ascii => read_body(&h, Ascii(Tokens::new(data, h.body, h.body_line, None))),
        Encoding::BinaryLe => read_body(&h, Binary { data, pos: h.body, big: false }),
        Encoding::BinaryBe => read_body(&h, Binary { data, pos: h.body, big: true }),
    }
}

fn read_body<V: Values>(h: &super::Header, mut src: V) -> Result<PolyMesh, ReadErrorKind> {
    let nv = h.elements.iter().find(|e| e.name == "vertex").map_or(0, |e| e.count);
    let mut mesh = PolyMesh::new();
    for el in &h.elements {
        if el.props.is_empty() {
            continue; // rows of nothing: skip without looping over an untrusted count
        }
        let needed = el.count.saturating_mul(src.min_row_bytes(el));
        // An ASCII file may lack the final separator.
        let slack = u64::from(h.encoding == Encoding::Ascii);
        if needed > src.left() + slack {
            return Err(ReadErrorKind::TooLarge {
                at: Location::Line(el.line),
                what: "element",
                count: el.count,
                needed,
                left: src.left(),
            });
        }
        match el.name.as_str() {
            "vertex" => read_vertices(&mut src, el, &mut mesh)?,
            "face" => read_faces(&mut src, el, nv, &mut mesh)?,
            "edge" if edge_slots(el).is_some() => read_edges(&mut src, el, nv, &mut mesh)?,
            _ => {
                for _ in 0..el.count {
                    for p in &el.props {
                        skip_prop(&mut src, p.kind)?;
                    }
                }
            }
        }
    }
    src.finish()?;
    Ok(mesh)
}

/// Skips one property value (a scalar, or a whole list).
fn skip_prop<V: Values>(src: &mut V, kind: Kind) -> Result<(), ReadErrorKind> {
    match kind {
        Kind::Scalar(s) => src.skip(s, 1),
        Kind::List { count, item } => {
            let n = src.int(count, "list count")?;
            if n < 0 {
                return Err(ReadErrorKind::BadNumber { at: src.at(), expected: "list count", found: n.to_string() });
            }
            src.skip(item, n as u64)
        }
    }
}

fn read_vertices<V: Values>(src: &mut V, el: &Element, mesh: &mut PolyMesh) -> Result<(), ReadErrorKind> {
    #[derive(Clone, Copy)]
    enum Slot {
        Coord(usize),
        Value(usize),
        Skip(Kind),
    }
    if el.count >= u64::from(u32::MAX) {
        return Err(ReadErrorKind::ExceedsLimit {
            at: Location::Line(el.line),
            what: "vertex",
            count: el.count,
            max: LIMIT,
        });
    }
    let mut names = Vec::new();
    let mut found = [false; 3];
    let slots: Vec<(Slot, Scalar)> = el
        .props
        .iter()
        .map(|p| match (p.name.as_str(), p.kind) {
            ("x" | "y" | "z", Kind::Scalar(s)) => {
                let axis = usize::from(p.name != "x") + usize::from(p.name == "z");
                found[axis] = true;
                (Slot::Coord(axis), s)
            }
            (_, Kind::Scalar(s)) => {
                names.push(p.name.clone());
                (Slot::Value(names.len() - 1), s)
            }
            (_, k @ Kind::List { .. }) => (Slot::Skip(k), Scalar::U8),
        })
        .collect();
    if found != [true; 3] {
        let have: Vec<&str> = el.props.iter().map(|p| p.name.as_str()).collect();
        return Err(ReadErrorKind::BadHeader {
            at: Location::Line(el.line),
            expected: "scalar vertex properties x, y and z",
            found: have.join(" "),
        });
    }
    // count <= bytes left / row size, checked by the caller
    let n = el.count as usize;
    let mut values: Vec<Vec<f64>> = names.iter().map(|_| Vec::with_capacity(n)).collect();
    mesh.positions.reserve(n);
    for vertex in 0..el.count {
        let at = src.at();
        let mut c = [0.0f64; 3];
        for &(slot, ty) in &slots {
            match slot {
                Slot::Coord(axis) => c[axis] = src.float(ty, "vertex coordinate")?,
                // Other scalars are data, NaN and infinities included: kept as they are
                // (a user of one, such as `--sizing`, checks the values it needs).
                Slot::Value(i) => values[i].push(src.float(ty, "vertex property")?),
                Slot::Skip(k) => skip_prop(src, k)?,
            }
        }
        if let Some(&value) = c.iter().find(|x| !x.is_finite()) {
            return Err(ReadErrorKind::NonFiniteCoordinate { at, vertex, value });
        }
        mesh.positions.push(DVec3::from_array(c));
    }
    mesh.vertex_scalars.extend(names.into_iter().zip(values));
    Ok(())
}

fn index_list(el: &Element) -> Option<(usize, Scalar, Scalar)> {
    ["vertex_indices", "vertex_index"].iter().find_map(|name| match el.find(name) {
        Some((i, p)) => match p.kind {
            Kind::List { count, item } => Some((i, count, item)),
            Kind::Scalar(_) => None,
        },
        None => None,
    })
}

fn check_index(at: Location, element: &'static str, item: u64, index: i64, nv: u64) -> Result<u32, ReadErrorKind> {
    if index < 0 || index as u64 >= nv {
        return Err(ReadErrorKind::IndexOutOfRange { at, element, item, index, vertex_count: nv });
    }
    // nv < u32::MAX is checked with the vertex element
    Ok(index as u32)
}

fn read_faces<V: Values>(src: &mut V, el: &Element, nv: u64, mesh: &mut PolyMesh) -> Result<(), ReadErrorKind> {
    let Some((list, count_ty, item_ty)) = index_list(el) else {
        if el.count == 0 {
            return Ok(());
        }
        let have: Vec<&str> = el.props.iter().map(|p| p.name.as_str()).collect();
        return Err(ReadErrorKind::BadHeader {
            at: Location::Line(el.line),
            expected: "a face list property vertex_indices or vertex_index",
            found: have.join(" "),
        });
    };
    if item_ty.is_float() {
        return Err(ReadErrorKind::Unsupported {
            at: Location::Line(el.line),
            what: "PLY face index type",
            found: item_ty.name().into(),
        });
    }
    let n = el.count as usize; // bounded by the caller's size check
    mesh.starts.reserve(n);
    mesh.corners.reserve(n.saturating_mul(3).min(src.left() as usize));
    for face in 0..el.count {
        for (i, p) in el.props.iter().enumerate() {
            if i != list {
                skip_prop(src, p.kind)?;
                continue;
            }
            let len = src.int(count_ty, "face vertex count")?;
            if len < 0 {
                return Err(ReadErrorKind::BadNumber {
                    at: src.at(),
                    expected: "face vertex count",
                    found: len.to_string(),
                });
            }
            let len = len as u64;
            let needed = len.saturating_mul(src.min_value_bytes(item_ty));
            if needed > src.left() + 1 {
                return Err(ReadErrorKind::TooLarge {
                    at: src.at(),
                    what: "face vertex",
                    count: len,
                    needed,
                    left: src.left(),
                });
            }
            let total = mesh.corners.len() as u64 + len;
            if total >= u64::from(u32::MAX) {
                return Err(ReadErrorKind::ExceedsLimit {
                    at: src.at(),
                    what: "face corner",
                    count: total,
                    max: LIMIT,
                });
            }
            for _ in 0..len {
                let at = src.at();
                let v = src.int(item_ty, "face vertex index")?;
                let v = check_index(at, "face", face, v, nv)?;
                mesh.corners.push(v);
            }
        }
        mesh.starts.push(mesh.corners.len() as u32);
    }
    Ok(())
}

/// Property positions and types of `vertex1` and `vertex2`, if both are integer scalars.
fn edge_slots(el: &Element) -> Option<[(usize, Scalar); 2]> {
    let slot = |name| {
        let (i, p) = el.find(name)?;
        match p.kind {
            Kind::Scalar(s) if !s.is_float() => Some((i, s)),
            _ => None,
        }
    };
    Some([slot("vertex1")?, slot("vertex2")?])
}

fn read_edges<V: Values>(src: &mut V, el: &Element, nv: u64, mesh: &mut PolyMesh) -> Result<(), ReadErrorKind> {
    let Some([(i1, t1), (i2, t2)]) = edge_slots(el) else { return Ok(()) };
    mesh.edges.reserve(el.count as usize);
    for edge in 0..el.count {
        let mut e = [0u32; 2];
        for (i, p) in el.props.iter().enumerate() {
            let end = if i == i1 {
                0
            } else if i == i2 {
                1
            } else {
                skip_prop(src, p.kind)?;
                continue;
            };
            let at = src.at();
            let v = src.int(if end == 0 { t1 } else { t2 }, "edge vertex index")?;
            e[end] = check_index(at, "edge", edge, v, nv)?;
        }
        mesh.edges.push(e);
    }
    Ok(())
}

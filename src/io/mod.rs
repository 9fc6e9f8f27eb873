//! Reading and writing mesh files: OBJ, PLY and OFF (read and write), glTF/GLB (read; GLB
//! triangle meshes and LOD chains are written by [`glb`]).
//!
//! Every reader returns a [`PolyMesh`] exactly as stored: polygons keep their arity, vertices
//! are neither welded nor reordered, and nothing is repaired (that is [`crate::validate()`]'s
//! job). Every reader takes untrusted bytes: a bad file gives a [`ReadError`] naming the file
//! and the line (text) or byte offset (binary), never a panic, and no count from a header is
//! used to allocate before it has been checked against the bytes left. NaN and infinite
//! coordinates are read errors; other vertex values (PLY scalars) are data and are kept as
//! they are, NaN included.
//!
//! Writers of OBJ, PLY and OFF produce files that read back to the same mesh (GLB output
//! triangulates and rounds to `f32`): coordinates are written as the
//! shortest decimal text that parses back to the same `f64` (or `f32`, see [`Precision`]),
//! binary PLY stores them bit for bit. [`write_mesh`] writes through [`write_atomic`], so a
//! failed write leaves the old file in place.
//!
//! # Why hand-written
//! The crates were checked against what this library needs and none is faithful:
//! - `tobj` splits the vertex array per object/group and reindexes each model, so a file
//!   with `o`/`g` statements comes back as several meshes whose shared vertices are
//!   duplicated; that changes the topology (seams become borders).
//! - The PLY crates (`ply-rs` and others) allocate vectors from the header counts before
//!   reading the data (a 20-byte file can ask for terabytes) and read every property into
//!   a per-row hash map, which is also slow.
//! - There is no maintained OFF crate.
//! - glTF: the `gltf` crate parses and validates the JSON document here, but its GLB and
//!   buffer loaders can panic on hostile input (see the `gltf` module notes), so the
//!   container and accessors are decoded here.
//!
//! # Formats at a glance
//! | format | read | write | notes |
//! |---|---|---|---|
//! | OBJ | polygons, `l` polylines as edges | yes | `vt`/`vn`/groups ignored, one vertex list |
//! | PLY | ascii, binary LE/BE | ascii, binary LE | vertex scalars by name, `edge` element |
//! | OFF | `[ST][C][N]OFF` | yes | `OFF BINARY` is refused |
//! | glTF/GLB | triangle primitives | GLB: triangles, `f32` ([`glb`]) | node transforms applied; `MSFT_lod` LOD chains written |

mod atomic;
mod error;
pub mod glb;
mod gltf;
mod obj;
mod off;
mod ply;
mod text;

pub use atomic::write_atomic;
pub use error::{Location, ReadError, ReadErrorKind, WriteError, WriteErrorKind};

use crate::{MeshError, PolyMesh};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Format {
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY (ASCII or binary).
    Ply,
    /// Object File Format.
    Off,
    /// glTF 2.0 JSON (`.gltf`; buffers embedded as data URIs or in files next to it).
    Gltf,
    /// glTF 2.0 binary (`.glb`).
    Glb,
}

impl Format {
    /// The format for a file extension (without the dot, case-insensitive), if known.
    #[must_use]
    pub fn from_extension(ext: &str) -> Option<Format> {
        Some(match ext.to_ascii_lowercase().as_str() {
            "obj" => Format::Obj,
            "ply" => Format::Ply,
            "off" => Format::Off,
            "gltf" => Format::Gltf,
            "glb" => Format::Glb,
            _ => return None,
        })
    }

    /// The format of a path, from its extension.
    #[must_use]
    pub fn from_path(path: &Path) -> Option<Format> {
        path.extension().and_then(|e| e.to_str()).and_then(Format::from_extension)
    }

    /// The usual extension, lowercase, without the dot.
    #[must_use]
    pub fn extension(self) -> &'static str {
        match self {
            Format::Obj => "obj",
            Format::Ply => "ply",
            Format::Off => "off",
            Format::Gltf => "gltf",
            Format::Glb => "glb",
        }
    }

    /// True if [`write_mesh`] can write this format (all but `.gltf`: glTF is written as
    /// `.glb`).
    #[must_use]
    pub fn is_writable(self) -> bool {
        matches!(self, Format::Obj | Format::Ply | Format::Off | Format::Glb)
    }
}

/// How PLY files are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum PlyEncoding {
    /// `binary_little_endian` (the default: compact and exact).
    #[default]
    BinaryLittleEndian,
    /// `ascii`.
    Ascii,
}

/// Precision of written coordinates and vertex scalars.
///
/// ASCII PLY always gets the shortest text that parses back to the same `f64`, also in
/// `float` columns: readers that round to the declared `float` and readers that parse every
/// number as a double then get the same value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Precision {
    /// Exact: PLY columns whose values are all exactly `f32` are written as `float`, others
    /// as `double`; OBJ and OFF get the shortest text that parses back to the same `f64`.
    /// The default: a read-write-read round trip gives the same values bit for bit.
    #[default]
    Auto,
    /// Round to `f32`: PLY `float`, and OBJ/OFF text that parses back to the same `f32`
    /// (shorter files; a reader that parses that text as `f64` gets the decimal, not the
    /// `f32`). Lossy once; rewriting the result is then exact.
    F32,
    /// PLY `double`, and OBJ/OFF text that parses back to the same `f64`.
    F64,
}

/// Options for [`write_mesh`]. `WriteOptions::default()` is exact and compact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct WriteOptions {
    /// PLY encoding (ignored for other formats).
    pub ply_encoding: PlyEncoding,
    /// Coordinate precision.
    pub precision: Precision,
}

impl WriteOptions {
    /// Default options with ASCII PLY.
    #[must_use]
    pub fn ascii() -> Self {
        WriteOptions { ply_encoding: PlyEncoding::Ascii, ..Self::default() }
    }

    /// These options with another PLY encoding.
    #[must_use]
    pub fn with_ply_encoding(mut self, ply_encoding: PlyEncoding) -> Self {
        self.ply_encoding = ply_encoding;
        self
    }

    /// These options with another precision.
    #[must_use]
    pub fn with_precision(mut self, precision: Precision) -> Self {
        self.precision = precision;
        self
    }
}

/// Reads a mesh file; the format comes from the extension (`obj`, `ply`, `off`, `gltf`,
/// `glb`, case-insensitive). glTF buffers stored in separate files are read relative to the
/// file's directory.
///
/// O(file size) time and memory.
///
/// # Errors
/// [`ReadErrorKind::UnknownExtension`], [`ReadErrorKind::Io`] if the file cannot be read,
/// or any parse error of [`read_mesh_bytes`]; the error carries `path`.
pub fn read_mesh(path: impl AsRef<Path>) -> Result<PolyMesh, ReadError> {
    let path = path.as_ref();
    let err = |kind| ReadError { path: path.to_path_buf(), kind };
    let format = Format::from_path(path).ok_or_else(|| {
        err(ReadErrorKind::UnknownExtension {
            extension: path.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default(),
        })
    })?;
    let bytes = std::fs::read(path).map_err(|source| err(ReadErrorKind::Io { source }))?;
    let base = path.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p });
    read_with_base(&bytes, format, base).map_err(err)
}

/// Reads a mesh from bytes in the given format; `name` is only used in errors. A glTF file
/// whose buffers are separate files cannot be read this way (use [`read_mesh`]).
///
/// O(input size) time and memory.
///
/// # Errors
/// [`ReadError`] with `path = name` and the [`ReadErrorKind`] saying what is wrong and
/// where.
///
/// # Example
/// ```
/// use quadlod::io::{read_mesh_bytes, Format};
/// let obj = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
/// let mesh = read_mesh_bytes(obj, Format::Obj, "square.obj")?;
/// assert_eq!(mesh.face(0), &[0, 1, 2, 3]);
/// # Ok::<(), quadlod::io::ReadError>(())
/// ```
pub fn read_mesh_bytes(bytes: &[u8], format: Format, name: impl Into<PathBuf>) -> Result<PolyMesh, ReadError> {
    read_with_base(bytes, format, None).map_err(|kind| ReadError { path: name.into(), kind })
}

fn read_with_base(bytes: &[u8], format: Format, base: Option<&Path>) -> Result<PolyMesh, ReadErrorKind> {
    match format {
        Format::Obj => obj::read(bytes),
        Format::Ply => ply::read(bytes),
        Format::Off => off::read(bytes),
        Format::Gltf => gltf::read(bytes, base, false),
        Format::Glb => gltf::read(bytes, base, true),
    }
}

/// Writes `mesh` to `path` atomically (see [`write_atomic`]); the format comes from the
/// extension (`obj`, `ply`, `off`, `glb`, case-insensitive).
///
/// OBJ keeps positions, faces and edges (as `l` lines); OFF keeps positions and faces; PLY
/// keeps everything, vertex scalars included. GLB (glTF has no quads) keeps triangles, with
/// positions rounded to `f32`: see [`glb`]. O(mesh size).
///
/// # Errors
/// [`WriteErrorKind::UnknownExtension`] for other extensions;
/// [`WriteErrorKind::InvalidMesh`] if the mesh cannot be written faithfully (see
/// [`write_mesh_to`]); [`WriteErrorKind::Io`] if the file cannot be written. The target is
/// unchanged on error.
pub fn write_mesh(path: impl AsRef<Path>, mesh: &PolyMesh, options: &WriteOptions) -> Result<(), WriteError> {
    let path = path.as_ref();
    let err = |kind| WriteError { path: path.to_path_buf(), kind };
    let format = Format::from_path(path).filter(|f| f.is_writable()).ok_or_else(|| {
        err(WriteErrorKind::UnknownExtension {
            extension: path.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default(),
        })
    })?;
    check_writable(mesh, format).map_err(err)?;
    let glb = glb_bytes(mesh, format, path).map_err(err)?;
    write_atomic(path, |w: &mut dyn Write| match &glb {
        Some(b) => w.write_all(b),
        None => write_unchecked(w, mesh, format, options),
    })
    .map_err(|source| err(WriteErrorKind::Io { source }))
}

/// The GLB file of `mesh` when `format` is GLB (named after `path`'s stem).
fn glb_bytes(mesh: &PolyMesh, format: Format, path: &Path) -> Result<Option<Vec<u8>>, WriteErrorKind> {
    if format != Format::Glb {
        return Ok(None);
    }
    let name = path.file_stem().map_or("mesh".into(), |s| s.to_string_lossy().into_owned());
    glb::encode(&[glb::poly_level(mesh, &name)?], &[]).map(Some)
}

/// Writes `mesh` in `format` to any writer (not atomic; use [`write_mesh`] for files).
///
/// # Errors
/// [`WriteErrorKind::UnknownExtension`] if `format` is not writable;
/// [`WriteErrorKind::InvalidMesh`] with the [`MeshError`] naming the element if face
/// offsets are inconsistent, an index or edge is out of range, a coordinate is not finite,
/// a scalar array has the wrong length, or (OBJ) a face has no corners (NaN or infinite
/// vertex scalars are written as they are);
/// [`WriteErrorKind::BadPropertyName`] (PLY) for a scalar name that is empty, contains
/// whitespace or is `x`, `y` or `z`; [`WriteErrorKind::Io`] from `w`.
pub fn write_mesh_to(
    w: &mut dyn Write,
    mesh: &PolyMesh,
    format: Format,
    options: &WriteOptions,
) -> Result<(), WriteErrorKind> {
    if !format.is_writable() {
        return Err(WriteErrorKind::UnknownExtension { extension: format.extension().into() });
    }
    check_writable(mesh, format)?;
    match glb_bytes(mesh, format, Path::new("mesh"))? {
        Some(b) => w.write_all(&b),
        None => write_unchecked(w, mesh, format, options),
    }
    .map_err(|source| WriteErrorKind::Io { source })
}

fn write_unchecked(w: &mut dyn Write, mesh: &PolyMesh, format: Format, options: &WriteOptions) -> std::io::Result<()> {
    match format {
        Format::Obj => obj::write(mesh, w, options),
        Format::Off => off::write(mesh, w, options),
        _ => ply::write(mesh, w, options),
    }
}

/// Checks everything a writer relies on, so that writers cannot panic or write a file that
/// does not read back.
pub(crate) fn check_writable(mesh: &PolyMesh, format: Format) -> Result<(), WriteErrorKind> {
    let invalid = |source| WriteErrorKind::InvalidMesh { source };
    let nv = mesh.positions.len();
    if nv >= u32::MAX as usize || mesh.corners.len() >= u32::MAX as usize {
        return Err(invalid(MeshError::TooLarge {
            what: "vertex or corner",
            count: nv.max(mesh.corners.len()),
            max: u32::MAX as usize - 1,
        }));
    }
    crate::validate::check_offsets(mesh).map_err(invalid)?;
    for (f, face) in mesh.faces().enumerate() {
        if let Some(&index) = face.iter().find(|&&v| v as usize >= nv) {
            return Err(invalid(MeshError::IndexOutOfRange { face: f as u32, index, vertex_count: nv }));
        }
        if face.is_empty() && format == Format::Obj || face.len() < 3 && format == Format::Glb {
            return Err(invalid(MeshError::TooFewCorners { face: f as u32, arity: face.len() }));
        }
    }
    // finite coordinates, edges in range, one value per vertex for each scalar (which may
    // be NaN or infinite: PLY writes them as they are, the other formats store no scalars)
    crate::validate::check_values(mesh).map_err(invalid)?;
    if format == Format::Ply {
        for name in mesh.vertex_scalars.keys() {
            let bad = name.is_empty()
                || name.bytes().any(|b| !b.is_ascii_graphic())
                || matches!(name.as_str(), "x" | "y" | "z");
            if bad {
                return Err(WriteErrorKind::BadPropertyName { name: name.clone() });
            }
        }
    }
    Ok(())
}

//! Typed read and write errors. Every variant that comes from file contents says *where*
//! ([`Location`]: a line for text, a byte offset for binary data) and what was expected or
//! found.

use crate::MeshError;
use std::fmt;
use std::path::PathBuf;

/// Where in a file a problem was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Location {
    /// A 1-based line number of a text file (or of a PLY header).
    Line(u64),
    /// A 0-based byte offset into a binary file (or the binary part of a PLY/GLB file).
    Byte(u64),
    /// The document as a whole (a glTF file, whose JSON has no useful line).
    File,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(l) => write!(f, "line {l}"),
            Location::Byte(b) => write!(f, "byte {b}"),
            Location::File => f.write_str("document"),
        }
    }
}

/// A mesh file could not be read: the file and what went wrong.
#[derive(Debug)]
pub struct ReadError {
    /// The file (or the name given to [`crate::io::read_mesh_bytes`]).
    pub path: PathBuf,
    /// What went wrong, and where.
    pub kind: ReadErrorKind,
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.kind)
    }
}

impl std::error::Error for ReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        // The kind is part of our own message; its cause (an I/O or glTF error) is next.
        std::error::Error::source(&self.kind)
    }
}

/// What went wrong while reading a mesh file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReadErrorKind {
    /// The file could not be opened or read.
    #[error("cannot read the file")]
    Io {
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The file name has no extension this library reads.
    #[error("unknown mesh file extension {extension:?} (expected obj, ply, off, gltf or glb)")]
    UnknownExtension {
        /// The extension found (empty if none).
        extension: String,
    },
    /// The file does not start with the format's signature.
    #[error("bad magic: expected {expected}, found {found:?}")]
    BadMagic {
        /// The expected signature.
        expected: &'static str,
        /// The first bytes found (at most 16, lossily decoded).
        found: String,
    },
    /// A header line or field is malformed.
    #[error("{at}: bad header: expected {expected}, found {found:?}")]
    BadHeader {
        /// Where.
        at: Location,
        /// What the reader expected.
        expected: &'static str,
        /// What it found (truncated to 40 characters).
        found: String,
    },
    /// The file ends before the data its header or syntax promises.
    #[error("{at}: unexpected end of file, expected {expected}")]
    UnexpectedEof {
        /// Where the file ended.
        at: Location,
        /// What was still expected.
        expected: &'static str,
    },
    /// A token is not a valid number of the needed kind.
    #[error("{at}: expected {expected}, found {found:?}")]
    BadNumber {
        /// Where.
        at: Location,
        /// What kind of number was expected.
        expected: &'static str,
        /// The token found (truncated to 40 characters; "end of line" if missing).
        found: String,
    },
    /// A face or edge refers to a vertex that does not exist.
    #[error("{at}: {element} {item} refers to vertex {index} (as written), but there are {vertex_count} vertices")]
    IndexOutOfRange {
        /// Where.
        at: Location,
        /// "face", "edge" or "polyline".
        element: &'static str,
        /// 0-based index of the face or edge.
        item: u64,
        /// The index as written in the file (1-based or negative for OBJ, 0-based elsewhere).
        index: i64,
        /// Number of vertices available to it.
        vertex_count: u64,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("{at}: vertex {vertex} has a non-finite coordinate ({value})")]
    NonFiniteCoordinate {
        /// Where.
        at: Location,
        /// 0-based vertex index.
        vertex: u64,
        /// The value.
        value: f64,
    },
    /// The file uses a variant of its format that this reader does not support.
    #[error("{at}: unsupported {what}: {found:?}")]
    Unsupported {
        /// Where.
        at: Location,
        /// What is unsupported ("PLY format", "property type", "OFF variant", ...).
        what: &'static str,
        /// The value found.
        found: String,
    },
    /// A count in the header needs more bytes than the file has left (checked before any
    /// allocation).
    #[error("{at}: {what} count {count} needs at least {needed} bytes but only {left} remain (truncated?)")]
    TooLarge {
        /// Where.
        at: Location,
        /// What was counted.
        what: &'static str,
        /// The declared count.
        count: u64,
        /// Minimum bytes the count needs.
        needed: u64,
        /// Bytes left in the file.
        left: u64,
    },
    /// The vertex and face counts of an OFF header need more bytes than the file has left
    /// (checked before any allocation).
    #[error(
        "{at}: {vertices} vertices and {faces} faces need at least {needed} bytes but only {left} remain (truncated?)"
    )]
    CountsTooLarge {
        /// Where the counts are.
        at: Location,
        /// The declared vertex count.
        vertices: u64,
        /// The declared face count.
        faces: u64,
        /// Minimum bytes the counts need.
        needed: u64,
        /// Bytes left in the file.
        left: u64,
    },
    /// A text-format file has none of the format's statements and contains binary data (a
    /// NUL or another control byte): most likely not a file of this format at all.
    #[error("{at}: binary data (byte {byte:#04x}) and no vertex or face statements (is this an {format} file?)")]
    NotText {
        /// Where the first binary byte is.
        at: Location,
        /// The byte.
        byte: u8,
        /// The format the file was read as ("OBJ").
        format: &'static str,
    },
    /// More vertices or face corners than this library indexes (`u32` indices).
    #[error("{at}: {what} count {count} exceeds the limit {max}")]
    ExceedsLimit {
        /// Where.
        at: Location,
        /// "vertex" or "face corner".
        what: &'static str,
        /// The count.
        count: u64,
        /// The largest supported count.
        max: u64,
    },
    /// Data follows the last element the header declares (the header's counts are too
    /// small; counts that are too large give [`ReadErrorKind::TooLarge`] or
    /// [`ReadErrorKind::UnexpectedEof`]).
    #[error("{at}: {bytes} bytes of data after the last declared element")]
    TrailingData {
        /// Where the extra data starts.
        at: Location,
        /// How many bytes remain.
        bytes: u64,
    },
    /// The glTF document could not be parsed or failed the `gltf` crate's validation.
    #[error("invalid glTF document")]
    Gltf {
        /// The `gltf` crate's error.
        #[source]
        source: gltf::Error,
    },
    /// A `.glb` file does not start with the GLB magic (and is not a glTF JSON document
    /// either).
    #[error("not a GLB file (magic {magic:?}, expected \"glTF\")")]
    NotGlb {
        /// The first (at most 4) bytes, lossily decoded.
        magic: String,
    },
    /// The GLB header declares more bytes than the file has.
    #[error("file is {actual} bytes but its GLB header declares {declared} (truncated?)")]
    GlbLength {
        /// The file's size.
        actual: u64,
        /// The length in the GLB header.
        declared: u64,
    },
    /// A GLB chunk runs past the length the GLB header declares.
    #[error("GLB chunk at byte {at}: its {len} bytes run past the {declared} bytes the GLB header declares ({left} left; truncated?)")]
    GlbChunk {
        /// Offset of the chunk header.
        at: u64,
        /// The chunk's declared data length.
        len: u64,
        /// The length in the GLB header.
        declared: u64,
        /// Bytes from the chunk's data to the declared end.
        left: u64,
    },
    /// A glTF mesh primitive cannot be read as triangles (index count, POSITION type, ...).
    #[error("glTF mesh {mesh} primitive {primitive}: {problem}")]
    GltfPrimitive {
        /// The mesh's index in the document.
        mesh: usize,
        /// The primitive's index in the mesh.
        primitive: usize,
        /// What is wrong.
        problem: String,
    },
    /// The glTF scene has mesh primitives, but none of them is a triangle primitive with
    /// positions (points and lines are not read).
    #[error("no triangle primitives ({reason})")]
    NoTrianglePrimitives {
        /// What was found instead ("mode LINES is not supported", ...).
        reason: String,
    },
    /// A glTF accessor, buffer view or buffer is unusable.
    #[error("glTF {what} {index}: expected {expected}, found {found}")]
    GltfData {
        /// "accessor", "bufferView", "buffer", "node", ...
        what: &'static str,
        /// Its index in the document.
        index: usize,
        /// What was expected.
        expected: &'static str,
        /// What was found.
        found: String,
    },
}

/// A mesh file could not be written: the file and what went wrong. The target file is
/// unchanged (see [`crate::io::write_atomic`]).
#[derive(Debug)]
pub struct WriteError {
    /// The target file.
    pub path: PathBuf,
    /// What went wrong.
    pub kind: WriteErrorKind,
}

impl fmt::Display for WriteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.kind)
    }
}

impl std::error::Error for WriteError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        std::error::Error::source(&self.kind)
    }
}

/// What went wrong while writing a mesh file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WriteErrorKind {
    /// Creating, writing, syncing or renaming the file failed.
    #[error("cannot write the file")]
    Io {
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The file name has no extension this library writes.
    #[error("unknown or unwritable mesh file extension {extension:?} (expected obj, ply, off or glb)")]
    UnknownExtension {
        /// The extension found (empty if none).
        extension: String,
    },
    /// The mesh cannot be written faithfully: bad indices, non-finite positions,
    /// inconsistent face offsets, or something the format cannot express.
    #[error("mesh cannot be written")]
    InvalidMesh {
        /// The problem, naming the element.
        #[source]
        source: MeshError,
    },
    /// A coordinate is finite but too large for the `f32` positions of the format (GLB).
    #[error("vertex {vertex} has a coordinate ({value}) outside the range of the format's f32 positions")]
    F32Range {
        /// The vertex.
        vertex: u32,
        /// The coordinate.
        value: f64,
    },
    /// A GLB level chain cannot be written as asked (see [`super::glb::encode`]).
    #[error("cannot write the level chain: {detail}")]
    BadLodChain {
        /// What is wrong.
        detail: String,
    },
    /// A vertex property name cannot be written as a PLY property name.
    #[error("vertex property name {name:?} cannot be written to PLY (empty, whitespace, or x/y/z)")]
    BadPropertyName {
        /// The name.
        name: String,
    },
}

/// The largest vertex or corner count (indices are `u32`, and `u32::MAX` marks "none").
pub(crate) const LIMIT: u64 = u32::MAX as u64 - 1;

/// Truncates a found token for an error message (and escapes its control characters, see
/// [`printable`]).
pub(crate) fn shown(bytes: &[u8]) -> String {
    const MAX: usize = 40;
    let s = printable(&String::from_utf8_lossy(&bytes[..bytes.len().min(MAX)]));
    if bytes.len() > MAX {
        s + "..."
    } else {
        s
    }
}

/// `s` with its control characters escaped (`\u{1b}`, `\n`), so that text taken from a file
/// cannot move the cursor, recolour the terminal or fake a line of output in an error.
pub(crate) fn printable(s: &str) -> String {
    if !s.chars().any(char::is_control) {
        return s.to_string();
    }
    s.chars().map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() }).collect()
}

//! Errors of the `.qlod` encoder and decoder.

/// Why a `.qlod` file (or a prefix of one) cannot be read: where and what.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("byte {offset}: {kind}")]
#[non_exhaustive]
pub struct DecodeError {
    /// File offset of the offending field (for chunk contents: the offset of the chunk).
    pub offset: u64,
    /// What is wrong.
    pub kind: DecodeErrorKind,
}

/// What is wrong with a `.qlod` file. Each variant names the field and carries the values.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DecodeErrorKind {
    /// The file does not start with `QLOD`.
    #[error("bad magic {found:02x?}, expected \"QLOD\"")]
    BadMagic {
        /// The first four bytes.
        found: [u8; 4],
    },
    /// The major version is not one this reader knows.
    #[error("format version {major}.{minor} is not supported (this reader reads 1.x to {supported}.x)")]
    UnsupportedVersion {
        /// Major version in the file.
        major: u16,
        /// Minor version in the file.
        minor: u16,
        /// The newest major version this reader reads.
        supported: u16,
    },
    /// The data ends before a field.
    #[error("{what}: needs {needed} bytes but only {left} remain")]
    Truncated {
        /// The field.
        what: &'static str,
        /// Bytes needed.
        needed: u64,
        /// Bytes left.
        left: u64,
    },
    /// A varint is over-long or does not fit in 64 bits.
    #[error("{what}: malformed varint")]
    BadVarint {
        /// The field.
        what: &'static str,
    },
    /// A value is out of its allowed range.
    #[error("{what} = {value} is out of range (max {max})")]
    OutOfRange {
        /// The field.
        what: &'static str,
        /// Its value.
        value: u64,
        /// The largest allowed value.
        max: u64,
    },
    /// A floating-point field is NaN or infinite.
    #[error("{what} is not finite")]
    NotFinite {
        /// The field.
        what: &'static str,
    },
    /// A header field breaks a rule of the spec other than a plain range.
    #[error("{what} = {value}: must be {rule}")]
    Invalid {
        /// The field.
        what: &'static str,
        /// Its value, as text.
        value: String,
        /// The rule, e.g. "> 0" or "between vertices_base + steps and vertices_base + 2 * steps".
        rule: String,
    },
    /// A reserved bit or field is not zero.
    #[error("{what}: reserved bits {value:#x} are set")]
    Reserved {
        /// The field.
        what: &'static str,
        /// Its value.
        value: u64,
    },
    /// Two fields disagree.
    #[error("{what}: {found} != {expected}")]
    Mismatch {
        /// What is compared.
        what: &'static str,
        /// The value found.
        found: u64,
        /// The value the other field implies.
        expected: u64,
    },
    /// A count exceeds a [`DecodeLimits`](crate::format::DecodeLimits) value.
    #[error("{what} = {value} exceeds the limit {limit}")]
    LimitExceeded {
        /// The count.
        what: &'static str,
        /// Its value.
        value: u64,
        /// The limit.
        limit: u64,
    },
    /// A section or chunk checksum does not match its bytes.
    #[error("{what}: checksum mismatch, the data is corrupt (crc32 {found:#010x}, stored {expected:#010x})")]
    ChecksumMismatch {
        /// The section or chunk.
        what: String,
        /// CRC-32 of the bytes.
        found: u32,
        /// CRC-32 the file declares.
        expected: u32,
    },
    /// A required section is missing, repeated or out of order, or an unknown section is
    /// marked required.
    #[error("section {kind}: {problem}")]
    BadSection {
        /// Section kind.
        kind: u32,
        /// What is wrong.
        problem: &'static str,
    },
    /// A zstd frame does not decompress to exactly its declared size.
    #[error("{what}: zstd frame invalid or not {expected} bytes ({detail})")]
    Decompress {
        /// The section or chunk.
        what: String,
        /// Declared decompressed size.
        expected: u64,
        /// What zstd said or what was found.
        detail: String,
    },
    /// The base mesh is not a valid quad mesh.
    #[error("base mesh: {0}")]
    BadBase(RecordFault),
    /// A record does not apply, or would leave an invalid mesh.
    #[error("chunk {chunk}, record {record}: {fault}")]
    BadRecord {
        /// Chunk index.
        chunk: u32,
        /// Record index within the chunk.
        record: u32,
        /// What is wrong.
        fault: RecordFault,
    },
    /// Bytes remain after the last section, or inside a section after its contents.
    #[error("{what}: {count} unexpected trailing bytes")]
    TrailingBytes {
        /// Where.
        what: &'static str,
        /// How many.
        count: u64,
    },
}

/// Why a record cannot be applied to the mesh it meets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum RecordFault {
    /// An unknown record kind or split form.
    #[error("unknown opcode {0:#04x}")]
    UnknownOpcode(u8),
    /// A vertex id is not a live vertex.
    #[error("vertex {vertex} does not exist (vertex count {count})")]
    NoSuchVertex {
        /// The id.
        vertex: u32,
        /// Live vertices.
        count: u32,
    },
    /// A face id is not a live face.
    #[error("face {face} does not exist (face count {count})")]
    NoSuchFace {
        /// The id.
        face: u32,
        /// Live faces.
        count: u32,
    },
    /// The face selector of a split is past the vertex's faces.
    #[error("vertex {vertex} has {faces} faces, the record selects face {index} and walks {count}")]
    BadFan {
        /// The vertex.
        vertex: u32,
        /// Its face count.
        faces: u32,
        /// Selected face index.
        index: u32,
        /// Faces to walk.
        count: u32,
    },
    /// The split's walk around the vertex leaves its fan (hits the border or wraps around).
    #[error("the walk around vertex {vertex} is not inside its fan")]
    BadWalk {
        /// The vertex.
        vertex: u32,
    },
    /// A border operation on an interior vertex, or the other way round.
    #[error("vertex {vertex} is not on the border as the record requires (or is, when it must not be)")]
    Border {
        /// The vertex.
        vertex: u32,
    },
    /// An edge rotation names a border edge.
    #[error("face {face} corner {corner}: the edge has no opposite face")]
    BorderEdge {
        /// The face.
        face: u32,
        /// The corner.
        corner: u8,
    },
    /// A position leaves the quantization grid.
    #[error("vertex {vertex}: coordinate {value} is outside the grid [0, {max}]")]
    OffGrid {
        /// The vertex.
        vertex: u32,
        /// The coordinate.
        value: i64,
        /// Largest grid coordinate.
        max: u32,
    },
    /// Moves of one batch are not in increasing vertex order.
    #[error("move batch: vertex {vertex} after {previous}")]
    MoveOrder {
        /// This vertex.
        vertex: u32,
        /// The previous one.
        previous: u32,
    },
    /// The record leaves a face with a repeated corner.
    #[error("face {face} would repeat vertex {vertex}")]
    RepeatedCorner {
        /// The face.
        face: u32,
        /// The vertex.
        vertex: u32,
    },
    /// The record leaves a vertex whose faces do not form one fan (non-manifold), that
    /// repeats an edge, or that has no face.
    #[error("vertex {vertex} would not be manifold")]
    NonManifold {
        /// The vertex.
        vertex: u32,
    },
    /// A vertex would have more faces than the limit.
    #[error("vertex {vertex} would have {valence} faces (limit {limit})")]
    Valence {
        /// The vertex.
        vertex: u32,
        /// Its face count.
        valence: u32,
        /// The limit.
        limit: u32,
    },
    /// A move batch names a vertex near its split by an index past the vertices there
    /// (spec §8.2).
    #[error("move batch: no vertex {index} near vertex {vertex} (it has {count})")]
    NoSuchNear {
        /// The split's vertex.
        vertex: u32,
        /// The index.
        index: u32,
        /// Vertices near it.
        count: u32,
    },
    /// A move batch names a vertex twice.
    #[error("move batch: vertex {vertex} moves twice")]
    RepeatedMove {
        /// The vertex.
        vertex: u32,
    },
    /// The chunk's records do not end at the quad or vertex count its index entry declares,
    /// or a transition does not start with a move batch or a split.
    #[error("records do not match the chunk index (quads {quads}, vertices {vertices})")]
    CountMismatch {
        /// Quads reached.
        quads: u32,
        /// Vertices reached.
        vertices: u32,
    },
}

/// Why a bake failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BakeError {
    /// The simplifier could not start.
    #[error(transparent)]
    Simplify(#[from] crate::simplify::SimplifyError),
    /// A bake option is out of range.
    #[error("option {name} = {value} is out of range ({range})")]
    BadOption {
        /// Option name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Allowed range.
        range: &'static str,
    },
    /// The input mesh has no quads, too many elements, or coordinates that are not finite.
    #[error("input mesh: {0}")]
    Input(String),
    /// The simplifier produced a record the format does not carry (a singlet: our collapses
    /// never create one).
    #[error("record {record}: the format cannot carry a {what}")]
    Unsupported {
        /// Index of the record in the log.
        record: u64,
        /// What.
        what: &'static str,
    },
    /// The encoder's own check failed: the decoded file would not reproduce the log (a bug).
    #[error("internal check failed at level {quads}: {detail}")]
    Internal {
        /// Quad count of the level.
        quads: u32,
        /// What differed.
        detail: String,
    },
    /// Writing the file failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

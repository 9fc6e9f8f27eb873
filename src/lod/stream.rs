//! [`LodStream`]: a `.qlod` file read as its bytes arrive.

use super::scan::Scan;
use super::{Lod, Source};
use crate::format::header::DecodeLimits;
use crate::format::{DecodeError, DecodeErrorKind};

/// Reads a `.qlod` file from bytes pushed in pieces of any size (one byte at a time
/// included). The mesh is available as soon as the base section has arrived
/// ([`Self::lod`]), and each push refines it through the chunks that are complete.
///
/// ```
/// # let grid = quadlod::simplify::doc_grid(6);
/// # let bytes = quadlod::format::bake(&grid, None, &Default::default(), None)?.bytes;
/// let mut s = quadlod::lod::LodStream::new();
/// for piece in bytes.chunks(100) {
///     s.push(piece)?;
///     if let Some(lod) = s.lod() {
///         assert!(lod.quad_count() >= lod.base_quads());
///     }
/// }
/// let lod = s.finish()?;
/// assert_eq!(lod.quad_count(), 36);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Default)]
pub struct LodStream {
    buf: Vec<u8>,
    scan: Scan,
    lod: Option<Lod>,
    limits: DecodeLimits,
    /// Refine to the newest complete chunk after each push.
    hold: bool,
}

impl LodStream {
    /// A stream with default limits that refines as chunks complete.
    #[must_use]
    pub fn new() -> LodStream {
        LodStream::default()
    }

    /// A stream with explicit limits.
    #[must_use]
    pub fn with_limits(limits: DecodeLimits) -> LodStream {
        LodStream { limits, ..LodStream::default() }
    }

    /// Stop (or resume) refining automatically; while held, [`Self::lod_mut`] chooses the
    /// level among those available.
    pub fn hold(&mut self, hold: bool) {
        self.hold = hold;
    }

    /// Appends bytes and reads as far as they allow. Returns the finest available quad
    /// count (0 before the base mesh has arrived).
    ///
    /// # Errors
    /// The first problem in the bytes; the stream is then unusable.
    pub fn push(&mut self, bytes: &[u8]) -> Result<usize, DecodeError> {
        // The bytes live in one buffer that only grows: the stream's until the base has
        // arrived, then the reader's own (so a completed chunk costs no copy of the file).
        match self.lod.as_mut().map(|l| &mut l.data) {
            Some(Source::Owned(v)) => v.extend_from_slice(bytes),
            _ => self.buf.extend_from_slice(bytes),
        }
        if self.scan.seen < 4 {
            let buf: &[u8] = match &self.lod {
                Some(l) => &l.data,
                None => &self.buf,
            };
            self.scan.advance(buf, false, &self.limits)?;
        }
        if self.lod.is_none() && self.scan.base.is_some() {
            let sc = std::mem::take(&mut self.scan);
            let mut lod = Lod::from_scan(Source::Owned(Vec::new()), sc.clone())?;
            self.scan = sc;
            self.scan.base = None;
            lod.available = 0;
            lod.data = Source::Owned(std::mem::take(&mut self.buf));
            self.lod = Some(lod);
        }
        let Some(lod) = self.lod.as_mut() else { return Ok(0) };
        if self.scan.seen == 4 {
            // chunks complete so far
            let have = lod.data.len() as u64;
            let mut a = lod.available;
            while a < lod.index.len()
                && self.scan.chunks_at + lod.index[a].offset + lod.index[a].compressed_len as u64 <= have
            {
                a += 1;
            }
            if a > lod.available {
                lod.chunks_at = self.scan.chunks_at;
                lod.available = a;
                if !self.hold {
                    lod.set_quad_count(lod.available_quads())?;
                }
            }
        }
        Ok(lod.available_quads())
    }

    /// The mesh read so far, once the base has arrived.
    #[must_use]
    pub fn lod(&self) -> Option<&Lod> {
        self.lod.as_ref()
    }

    /// Mutable access (to choose a level up to [`Lod::available_quads`]).
    pub fn lod_mut(&mut self) -> Option<&mut Lod> {
        self.lod.as_mut()
    }

    /// Ends the stream: the bytes must be a complete, valid file. Returns the reader at the
    /// level it is at.
    ///
    /// # Errors
    /// A truncated file, trailing bytes, or any problem [`Lod::from_bytes`] reports.
    pub fn finish(mut self) -> Result<Lod, DecodeError> {
        let mut sc = std::mem::take(&mut self.scan);
        let buf: &[u8] = match &self.lod {
            Some(l) => &l.data,
            None => &self.buf,
        };
        let len = buf.len() as u64;
        sc.advance(buf, true, &self.limits)?;
        match self.lod {
            Some(mut lod) if sc.complete => {
                let n = lod.quad_count();
                lod.chunks_at = sc.chunks_at;
                lod.available = lod.index.len();
                if !self.hold {
                    lod.set_quad_count(lod.full_quads())?;
                } else {
                    lod.set_quad_count(n)?;
                }
                Ok(lod)
            }
            _ => {
                Err(DecodeError { offset: len, kind: DecodeErrorKind::Truncated { what: "file", needed: 1, left: 0 } })
            }
        }
    }
}

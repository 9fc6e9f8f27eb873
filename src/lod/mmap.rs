//! The crate's one `unsafe` block: mapping a file into memory.

use std::fs::File;

/// A read-only memory map of a whole file.
#[derive(Debug)]
pub(crate) struct Mapped(memmap2::Mmap);

impl Mapped {
    /// Maps `file`.
    ///
    /// # Errors
    /// If the system cannot map it.
    #[allow(unsafe_code)]
    pub fn new(file: &File) -> std::io::Result<Mapped> {
        // SAFETY: memmap2 requires that the file is not modified (truncated or written) while
        // it is mapped; otherwise reads through the map are undefined behaviour. We cannot
        // enforce that. `Lod::open` documents it as the caller's obligation, exactly as
        // ripgrep's `MmapChoice::auto` does; readers who cannot promise it use
        // `Lod::from_bytes(std::fs::read(path)?)`. Everything read through the map is
        // treated as untrusted input, so a file that is merely *different* from what it
        // was is an error, never a panic.
        let m = unsafe { memmap2::Mmap::map(file)? };
        Ok(Mapped(m))
    }
}

impl std::ops::Deref for Mapped {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        &self.0
    }
}

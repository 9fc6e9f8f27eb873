//! Loading a mesh for any command: read, validate with the chosen repairs, and tell the user
//! what was repaired.

use anyhow::Context;
use quadlod::{io, validate, RepairOptions, Validated};
use std::path::Path;

/// Reads `path` (format from the extension), validates it with `repairs` and prints one
/// line per repair to stderr (`"bunny.obj: dropped 1,113 unreferenced vertices (...)"`)
/// unless `quiet`.
///
/// # Errors
/// A read error (it names the file and the line or byte offset) or a validation error,
/// with the file name as context.
pub fn load_mesh(path: &Path, repairs: &RepairOptions, quiet: bool) -> anyhow::Result<Validated> {
    let poly = io::read_mesh(path)?;
    let checked = validate(&poly, repairs).with_context(|| format!("{}: invalid mesh", path.display()))?;
    if !quiet {
        for line in checked.report.lines() {
            eprintln!("{}: {line}", path.display());
        }
    }
    Ok(checked)
}

//! Output files of any command: checked before any work starts, so a long run never ends in
//! "cannot write".

use anyhow::bail;
use quadlod::io::{Format, PlyEncoding};
use std::path::{Path, PathBuf};

/// The file `p` names, resolved as far as it exists (the file itself may not).
pub fn resolved(p: &Path) -> Option<PathBuf> {
    if let Ok(c) = p.canonicalize() {
        return Some(c);
    }
    let parent = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    Some(parent.canonicalize().ok()?.join(p.file_name()?))
}

/// Fails unless `output` has a writable mesh extension and is not the input file.
pub fn check_output(input: &Path, output: &Path) -> anyhow::Result<()> {
    if Format::from_path(output).is_none_or(|f| !f.is_writable()) {
        bail!("cannot write {}: the output extension must be obj, ply, off or glb", output.display());
    }
    check_distinct(input, output)
}

/// Fails if `output` is the file `input`.
pub fn check_distinct(input: &Path, output: &Path) -> anyhow::Result<()> {
    if resolved(input).is_some_and(|i| Some(i) == resolved(output)) {
        bail!("refusing to overwrite the input file {} (choose another output)", input.display());
    }
    Ok(())
}

/// PLY encoding from the `--ascii` flag.
pub fn ply_encoding(ascii: bool) -> PlyEncoding {
    if ascii {
        PlyEncoding::Ascii
    } else {
        PlyEncoding::BinaryLittleEndian
    }
}

/// `34834` as `"34,834"`.
pub fn thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

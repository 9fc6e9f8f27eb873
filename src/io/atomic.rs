//! Atomic file replacement: write a temporary file next to the target, flush and fsync it,
//! then rename it over the target.

use std::fs::{self, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes temporary files of concurrent writes from one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Removes the temporary file unless the write was committed (also on panic).
struct TempGuard {
    path: Option<PathBuf>,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if let Some(p) = self.path.take() {
            let _ = fs::remove_file(p); // best effort: the write already failed
        }
    }
}

/// Writes `path` atomically: `write` fills a buffered temporary file in the same directory,
/// which is then flushed, fsynced and renamed over `path` (and the directory is fsynced on
/// Unix). Readers of `path` see either the old contents or the complete new contents, never
/// a partial file.
///
/// The temporary file is named `.<file name>.<pid>.<n>.tmp` (with at most the first 100
/// bytes of the file name). If the target exists, its
/// permissions are copied to the new file. On any error, and if `write` panics, the
/// temporary file is removed and `path` is left untouched.
///
/// # Errors
/// The first error from `write`, or an [`io::Error`] (converted with `From`) from creating,
/// flushing, syncing or renaming the file. A `path` without a file name is an
/// [`io::ErrorKind::InvalidInput`] error.
///
/// # Example
/// ```no_run
/// use std::io::Write;
/// quadlod::io::write_atomic("out.txt", |w: &mut dyn Write| -> std::io::Result<()> {
///     writeln!(w, "hello")
/// })?;
/// # Ok::<(), std::io::Error>(())
/// ```
pub fn write_atomic<P, E, F>(path: P, write: F) -> Result<(), E>
where
    P: AsRef<Path>,
    E: From<io::Error>,
    F: FnOnce(&mut dyn Write) -> Result<(), E>,
{
    let path = path.as_ref();
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, format!("{} has no file name", path.display())))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    // (at most 100 bytes of the name, so a target name near the file system's limit of
    // 255 still has a temporary file)
    let mut short = String::new();
    for c in name.to_string_lossy().chars() {
        if short.len() + c.len_utf8() > 100 {
            break;
        }
        short.push(c);
    }
    let tmp = dir.join(format!(".{short}.{}.{n}.tmp", std::process::id()));

    let file = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
    let mut guard = TempGuard { path: Some(tmp.clone()) };
    let mut w = BufWriter::new(file);
    write(&mut w)?;
    let file = w.into_inner().map_err(|e| e.into_error())?;
    if let Ok(meta) = fs::metadata(path) {
        // Keep the target's permissions; failing to copy them is not worth failing the write.
        let _ = fs::set_permissions(&tmp, meta.permissions());
    }
    file.sync_all()?;
    drop(file);
    fs::rename(&tmp, path)?;
    guard.path = None;
    sync_dir(&dir);
    Ok(())
}

/// Makes the rename durable. Errors are ignored: the data is already in place and some
/// file systems refuse to sync directories.
fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = fs::File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("quadlod-atomic-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(d: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn replaces_the_target_and_leaves_no_temp_file() {
        let d = scratch("ok");
        let p = d.join("a.txt");
        fs::write(&p, "old").unwrap();
        write_atomic(&p, |w: &mut dyn Write| w.write_all(b"new")).unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "new");
        assert_eq!(entries(&d), vec!["a.txt"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_name_near_the_length_limit_still_gets_a_temporary_file() {
        let d = scratch("long");
        let name = format!("{}é.obj", "x".repeat(245));
        let p = d.join(&name);
        write_atomic(&p, |w: &mut dyn Write| w.write_all(b"new")).unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "new");
        assert_eq!(entries(&d), vec![name]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn an_error_leaves_the_target_untouched_and_removes_the_temp_file() {
        let d = scratch("err");
        let p = d.join("a.txt");
        fs::write(&p, "old").unwrap();
        let r = write_atomic(&p, |w: &mut dyn Write| {
            w.write_all(&[b'x'; 100_000])?;
            Err(io::Error::other("boom"))
        });
        assert_eq!(r.unwrap_err().to_string(), "boom");
        assert_eq!(fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(entries(&d), vec!["a.txt"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_panic_removes_the_temp_file() {
        let d = scratch("panic");
        let p = d.join("a.txt");
        let r = std::panic::catch_unwind(|| {
            let _ = write_atomic(&p, |_: &mut dyn Write| -> io::Result<()> { panic!("inside writer") });
        });
        assert!(r.is_err());
        assert!(entries(&d).is_empty());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_missing_directory_is_an_error() {
        let d = scratch("missing");
        let p = d.join("no/such/dir/a.txt");
        assert!(write_atomic(&p, |w: &mut dyn Write| w.write_all(b"x")).is_err());
        fs::remove_dir_all(&d).unwrap();
    }
}

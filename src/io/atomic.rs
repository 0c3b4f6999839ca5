//! Atomic file replacement: write beside the target, flush, then rename over it.

use std::io::Write;
use std::path::Path;

use super::error::FileError;

/// Writes `contents` to `path` through a temporary file in the same directory and a rename,
/// so readers see either the old file or the complete new one, never a partial file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), FileError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let fail = |what: &str, e: std::io::Error| FileError::new(path, format!("cannot {what}: {e}"));
    let mut builder = tempfile::Builder::new();
    builder.prefix(".hexcal-").suffix(".tmp");
    // A temporary file is private (0600); the result should have the permissions of the
    // file it replaces, or those of an ordinary new file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(path).map_or(0o644, |m| m.permissions().mode() & 0o777);
        builder.permissions(std::fs::Permissions::from_mode(mode));
    }
    let mut tmp = builder
        .tempfile_in(dir)
        .map_err(|e| fail("create a file in this directory", e))?;
    tmp.write_all(contents).map_err(|e| fail("write", e))?;
    tmp.as_file().sync_all().map_err(|e| fail("write", e))?;
    tmp.persist(path)
        .map_err(|e| fail("replace the file", e.error))?;
    Ok(())
}

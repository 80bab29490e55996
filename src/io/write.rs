//! Atomic JSON output: a temporary file in the target's directory, flushed and fsynced, then
//! renamed over the target, so that a crash or kill leaves either the old file or the complete
//! new one, never a truncated one.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;
use thiserror::Error;

/// Why a result file could not be written. The target is left as it was.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum IoError {
    /// The temporary file could not be created (missing directory, no permission, disk full).
    #[error("{}: cannot create a temporary file in {}: {source}", target.display(), dir.display())]
    Create {
        /// The file that was to be written.
        target: PathBuf,
        /// The directory of the temporary file.
        dir: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The value could not be serialized (for example a map with non-string keys).
    #[error("{}: cannot serialize the result as JSON: {source}", target.display())]
    Serialize {
        /// The file that was to be written.
        target: PathBuf,
        /// serde_json's reason.
        source: serde_json::Error,
    },
    /// Writing, syncing or renaming failed.
    #[error("{}: cannot write the result: {source}", target.display())]
    Write {
        /// The file that was to be written.
        target: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// Writes `value` as pretty-printed JSON (with a final newline) to `path`, atomically.
///
/// The temporary file lives in `path`'s directory (a rename is atomic only within one file
/// system); it is fsynced before the rename, and the directory after it, so that the new
/// name survives a power loss. On error the temporary file is removed and `path` is untouched.
///
/// # Errors
/// [`IoError`] when the directory is not writable, serialization fails or the disk does.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("solution.json");
/// effopt::io::write_json_atomic(&path, &serde_json::json!({"status": "solved"})).unwrap();
/// let back: serde_json::Value =
///     serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
/// assert_eq!(back["status"], "solved");
/// ```
pub fn write_json_atomic<T: Serialize + ?Sized>(
    path: impl AsRef<Path>,
    value: &T,
) -> Result<(), IoError> {
    let target = path.as_ref();
    // Serialize first: a value that cannot be serialized never touches the disk.
    let mut bytes = serde_json::to_vec_pretty(value).map_err(|source| IoError::Serialize {
        target: target.to_owned(),
        source,
    })?;
    bytes.push(b'\n');
    write_bytes_atomic(target, &bytes)
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, flushed and
/// synced, then renamed over the target (so a crash leaves the old file or the new one,
/// never a part), then the folder synced. The file is made readable by all (`0644`), as a
/// plain write would make it under the usual umask (temporary files start private).
///
/// # Errors
/// [`IoError::Create`] when the folder does not take a temporary file, [`IoError::Write`]
/// when writing or renaming fails.
pub fn write_bytes_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), IoError> {
    let target = path.as_ref();
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
        _ => PathBuf::from("."),
    };
    let write_err = |source| IoError::Write {
        target: target.to_owned(),
        source,
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".effopt-")
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map_err(|source| IoError::Create {
            target: target.to_owned(),
            dir: dir.clone(),
            source,
        })?;
    tmp.write_all(bytes).map_err(write_err)?;
    tmp.flush().map_err(write_err)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(write_err)?;
    }
    tmp.as_file().sync_all().map_err(write_err)?;
    tmp.persist(target).map_err(|e| write_err(e.error))?;
    // Make the rename durable; a directory that cannot be opened or synced (some file
    // systems) does not undo the completed, atomic rename, so that is not an error.
    if let Ok(d) = std::fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn written_files_are_readable_by_all() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("figure.svg");
        write_bytes_atomic(&path, b"<svg/>").unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode();
        assert_eq!(mode & 0o644, 0o644, "mode {mode:o}");
    }

    #[test]
    fn replaces_an_existing_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        std::fs::write(&path, "old").unwrap();
        write_json_atomic(&path, &vec![1, 2, 3]).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "[\n  1,\n  2,\n  3\n]\n"
        );
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn a_missing_directory_is_an_error_and_writes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("missing").join("out.json");
        let e = write_json_atomic(&path, &1).unwrap_err();
        assert!(matches!(e, IoError::Create { .. }), "{e}");
        assert!(!path.exists());
    }

    #[test]
    fn an_unserializable_value_leaves_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        std::fs::write(&path, "old").unwrap();
        let mut bad = std::collections::HashMap::new();
        bad.insert(vec![1u8], 1);
        let e = write_json_atomic(&path, &bad).unwrap_err();
        assert!(matches!(e, IoError::Serialize { .. }), "{e}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
    }
}

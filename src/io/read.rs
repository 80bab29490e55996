//! Reading a problem file's bytes: once, within the size limit, refusing devices.

use std::path::Path;

use super::error::LoadError;

/// Reads a problem file's text, opening it once and reading it once: a FIFO (a named pipe, a
/// shell's `<(...)`) is read to its end like a file, and its text is all there is, so a caller
/// that needs the bytes again (the CLI's problem copy) keeps this text instead of reopening the
/// path. Character and block devices and sockets are refused before any byte is read.
///
/// The size limit is checked from the metadata before reading (a regular file) and again while
/// reading: at most `limits.max_file_bytes + 1` bytes are read, in case the file grows or has no
/// size (a FIFO).
///
/// # Errors
/// [`LoadError::Read`] for a missing, unreadable, non-UTF-8 or device file;
/// [`LoadError::FileTooLarge`] over the limit.
pub fn read_problem_text(path: &Path, limits: &super::Limits) -> Result<String, LoadError> {
    use std::io::Read;
    let read_err = |source| LoadError::Read {
        file: path.to_owned(),
        source,
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        // Refused before opening: opening some devices has effects (a tape rewinds, a
        // terminal becomes the controlling one).
        if let Ok(m) = std::fs::metadata(path) {
            let t = m.file_type();
            if t.is_char_device() || t.is_block_device() || t.is_socket() {
                return Err(read_err(std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    "not a regular file (a device or a socket); pass a problem file",
                )));
            }
        }
    }
    let file = std::fs::File::open(path).map_err(read_err)?;
    let limit = limits.max_file_bytes;
    let metadata = file.metadata().map_err(read_err)?;
    let too_large = |size| LoadError::FileTooLarge {
        file: path.to_owned(),
        size,
        limit,
    };
    let size = if metadata.is_file() {
        metadata.len()
    } else {
        0
    };
    if size > limit {
        return Err(too_large(size));
    }
    let mut bytes = Vec::with_capacity(size as usize);
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(read_err)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| {
        read_err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("the file is not UTF-8 text ({e})"),
        ))
    })
}

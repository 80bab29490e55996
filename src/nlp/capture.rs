//! Keeps what Ipopt prints while options are set off the process's standard output.
//!
//! Ipopt 3.11 reports a rejected option ("Tried to set Option: ...", "Setting: ... is not a
//! valid setting", with the option's documentation) through its console journal, which writes
//! to C's `stdout` at its default level before `print_level` is applied, and the C interface
//! gives no way to reach that journal. So while [`crate::nlp::Solver::solve`] sets options
//! (under the solve lock, a few microseconds) file descriptor 1 is pointed at an unnamed
//! temporary file; what Ipopt wrote there comes back as text and goes into the returned error
//! instead of onto the caller's stdout (which may carry a protocol, as the grasp workers' does).
//!
//! The cost of this: anything another thread of the process writes to fd 1 during that window
//! goes into the capture too (and is then dropped). The window covers only the option setters,
//! never the solve. On platforms other than Unix nothing is captured.

use std::io::{Read, Seek, SeekFrom};

#[cfg(unix)]
mod ffi {
    use std::os::raw::{c_int, c_void};
    extern "C" {
        pub fn dup(fd: c_int) -> c_int;
        pub fn dup2(from: c_int, to: c_int) -> c_int;
        pub fn close(fd: c_int) -> c_int;
        pub fn fflush(stream: *mut c_void) -> c_int;
    }
}

/// fd 1 redirected into a temporary file until [`StdoutCapture::finish`] (or drop).
pub(crate) struct StdoutCapture {
    #[cfg(unix)]
    saved: std::os::raw::c_int,
    file: Option<std::fs::File>,
}

impl StdoutCapture {
    /// Starts capturing; when the redirection cannot be set up nothing is captured (and the
    /// text then goes to stdout as before).
    pub(crate) fn start() -> Self {
        #[cfg(unix)]
        {
            use std::os::fd::AsRawFd;
            let Ok(file) = tempfile::tempfile() else {
                return Self {
                    saved: -1,
                    file: None,
                };
            };
            // SAFETY: fflush(NULL) flushes every C output stream, so that text written before
            // the capture leaves through the real stdout; dup/dup2 act on descriptors only, and
            // `file` stays open until `finish`, after fd 1 is restored.
            unsafe {
                ffi::fflush(std::ptr::null_mut());
                let saved = ffi::dup(1);
                if saved < 0 {
                    return Self {
                        saved: -1,
                        file: None,
                    };
                }
                if ffi::dup2(file.as_raw_fd(), 1) < 0 {
                    ffi::close(saved);
                    return Self {
                        saved: -1,
                        file: None,
                    };
                }
                Self {
                    saved,
                    file: Some(file),
                }
            }
        }
        #[cfg(not(unix))]
        Self { file: None }
    }

    /// Restores fd 1 and returns what was written to it meanwhile.
    pub(crate) fn finish(mut self) -> String {
        self.restore();
        let mut text = String::new();
        if let Some(mut file) = self.file.take() {
            let _ = file.seek(SeekFrom::Start(0));
            let mut bytes = Vec::new();
            let _ = file.read_to_end(&mut bytes);
            text = String::from_utf8_lossy(&bytes).into_owned();
        }
        text
    }

    fn restore(&mut self) {
        #[cfg(unix)]
        if self.saved >= 0 {
            // SAFETY: flushes C's buffered stdout into the capture file (fd 1 still points
            // there), then puts the saved descriptor back on fd 1 and closes the copy.
            unsafe {
                ffi::fflush(std::ptr::null_mut());
                ffi::dup2(self.saved, 1);
                ffi::close(self.saved);
            }
            self.saved = -1;
        }
    }
}

impl Drop for StdoutCapture {
    fn drop(&mut self) {
        self.restore();
    }
}

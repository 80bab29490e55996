//! Keeps what Ipopt prints off the process's standard output.
//!
//! # While options are set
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
//!
//! # During a solve
//! At `print_level 0` (the default) Ipopt 3.11 writes nothing to the console during
//! `IpoptSolve`, and fd 1 is left alone. At a higher print level (for example
//! [`crate::nlp::SolverOptions::verbose`]) the banner and the iteration table would go to C's
//! `stdout`; so for the whole solve fd 1 is pointed at a pipe, a thread reads it, and each line
//! goes to the [`LogSink`] the caller chose (per solver with
//! [`crate::nlp::Solver::with_log_sink`], or process-wide with [`set_log_sink`]), or nowhere
//! when none was chosen. The same cost as above applies, for longer: while such a solve runs,
//! what other threads of the process write to fd 1 goes to the sink too.

use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::sync::{Arc, RwLock};

#[cfg(unix)]
mod ffi {
    use std::os::raw::{c_int, c_void};
    extern "C" {
        pub(crate) fn dup(fd: c_int) -> c_int;
        pub(crate) fn dup2(from: c_int, to: c_int) -> c_int;
        pub fn close(fd: c_int) -> c_int;
        pub(crate) fn fflush(stream: *mut c_void) -> c_int;
        #[cfg(target_os = "linux")]
        pub(crate) fn pipe2(fds: *mut c_int, flags: c_int) -> c_int;
        #[cfg(not(target_os = "linux"))]
        pub fn pipe(fds: *mut c_int) -> c_int;
    }

    /// Linux's `O_CLOEXEC`: a process spawned while the pipe is open must not inherit its
    /// ends (a copy of the write end would keep the reader waiting for that process).
    #[cfg(target_os = "linux")]
    const O_CLOEXEC: c_int = 0o2_000_000;

    /// A pipe whose descriptors are closed on exec where the platform allows it.
    ///
    /// # Safety
    /// `fds` must point to two writable `c_int`s.
    pub unsafe fn cloexec_pipe(fds: *mut c_int) -> c_int {
        // SAFETY: guaranteed by the caller.
        #[cfg(target_os = "linux")]
        unsafe {
            pipe2(fds, O_CLOEXEC)
        }
        // SAFETY: guaranteed by the caller.
        #[cfg(not(target_os = "linux"))]
        unsafe {
            pipe(fds)
        }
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

/// Where the text Ipopt prints during a solve goes, one line at a time (without its newline).
pub type LogSink = Arc<dyn Fn(&str) + Send + Sync>;

/// The process-wide sink, used by solvers that were given none.
static LOG_SINK: RwLock<Option<LogSink>> = RwLock::new(None);

/// Sets (or, with `None`, clears) the process-wide [`LogSink`]: the text of every later solve
/// that prints (a `print_level` above 0) and whose [`crate::nlp::Solver`] has no sink of its
/// own goes there. Without any sink that text is dropped; it never reaches stdout.
///
/// ```
/// use std::sync::Arc;
/// effopt::nlp::set_log_sink(Some(Arc::new(|line: &str| eprintln!("ipopt: {line}"))));
/// effopt::nlp::set_log_sink(None);
/// ```
pub fn set_log_sink(sink: Option<LogSink>) {
    *LOG_SINK.write().unwrap_or_else(|e| e.into_inner()) = sink;
}

/// The process-wide sink, if one is set.
pub(crate) fn global_log_sink() -> Option<LogSink> {
    LOG_SINK.read().unwrap_or_else(|e| e.into_inner()).clone()
}

/// fd 1 redirected into a pipe whose lines a thread forwards to a sink, until
/// [`SolveCapture::finish`] (or drop).
pub(crate) struct SolveCapture {
    #[cfg(unix)]
    saved: std::os::raw::c_int,
    reader: Option<std::thread::JoinHandle<()>>,
}

impl SolveCapture {
    /// Starts capturing into `sink` (dropping the text when `None`). When the redirection
    /// cannot be set up nothing is captured.
    pub(crate) fn start(sink: Option<LogSink>) -> Self {
        #[cfg(unix)]
        {
            use std::os::fd::FromRawFd;
            let none = Self {
                saved: -1,
                reader: None,
            };
            let mut fds = [-1; 2];
            // SAFETY: the pipe call writes two descriptors into the array of two; the read end is
            // owned by the `File` from here on (and closed by it).
            let read_end = unsafe {
                if ffi::cloexec_pipe(fds.as_mut_ptr()) != 0 {
                    return none;
                }
                std::fs::File::from_raw_fd(fds[0])
            };
            // The reader runs before fd 1 is redirected: without it a full pipe would block
            // Ipopt's next write for ever.
            let reader = std::thread::Builder::new()
                .name("effopt-ipopt-output".into())
                .spawn(move || forward(read_end, sink));
            // SAFETY: fflush(NULL) sends text buffered before the capture out through the real
            // stdout; dup/dup2/close act on descriptors only. The write end lives on as fd 1
            // only, until `restore`; on every failure it is closed, which ends the reader.
            unsafe {
                let Ok(reader) = reader else {
                    ffi::close(fds[1]);
                    return none;
                };
                ffi::fflush(std::ptr::null_mut());
                let saved = ffi::dup(1);
                if saved < 0 || ffi::dup2(fds[1], 1) < 0 {
                    if saved >= 0 {
                        ffi::close(saved);
                    }
                    ffi::close(fds[1]);
                    let _ = reader.join();
                    return none;
                }
                ffi::close(fds[1]);
                Self {
                    saved,
                    reader: Some(reader),
                }
            }
        }
        #[cfg(not(unix))]
        {
            let _ = sink;
            Self { reader: None }
        }
    }

    /// Restores fd 1 and waits until every captured line has reached the sink.
    pub(crate) fn finish(mut self) {
        self.restore();
    }

    fn restore(&mut self) {
        #[cfg(unix)]
        if self.saved >= 0 {
            // SAFETY: flushes C's buffered stdout into the pipe (fd 1 still points there), then
            // puts the saved descriptor back on fd 1, which closes the pipe's last write end so
            // that the reader sees the end of the text.
            unsafe {
                ffi::fflush(std::ptr::null_mut());
                ffi::dup2(self.saved, 1);
                ffi::close(self.saved);
            }
            self.saved = -1;
        }
        if let Some(reader) = self.reader.take() {
            let _ = reader.join();
        }
    }
}

impl Drop for SolveCapture {
    fn drop(&mut self) {
        self.restore();
    }
}

/// Reads `pipe` to its end, handing each line to `sink`.
fn forward(pipe: std::fs::File, sink: Option<LogSink>) {
    let mut reader = BufReader::new(pipe);
    let mut line = Vec::new();
    loop {
        line.clear();
        match reader.read_until(b'\n', &mut line) {
            Ok(0) | Err(_) => return,
            Ok(_) => {
                if let Some(sink) = &sink {
                    let text = String::from_utf8_lossy(&line);
                    sink(text.trim_end_matches(['\n', '\r']));
                }
            }
        }
    }
}

//! The worker side of the grasp multi-start: `effopt worker PROBLEM` (hidden), and the parent's
//! handle on one worker process.
//!
//! The protocol runs on its own channel, not on the worker's stdout: the worker's stdin is one
//! end of a Unix socket pair (`UnixStream::pair`), the parent holds the other. The parent
//! writes one run index per line into it; the worker answers on the same socket (fd 0, which is
//! bidirectional) with one JSON `RunOutcome` per line after the tag [`TAG`]. A reader thread
//! per worker forwards the answers to the parent's channel, and `None` when the socket's
//! stream ends (the worker died or was closed) or a line is not a tagged outcome. The worker's
//! stdout carries nothing of the protocol: whatever is printed there (text a library might
//! print) is read by a second thread and shown on the parent's stderr, and cannot break the
//! exchange.

use std::io::{BufRead, BufReader, Write};
use std::net::Shutdown;
use std::os::fd::{AsFd, OwnedFd};
use std::os::unix::net::UnixStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;

use effopt::grasp::multistart::RunOutcome;

use super::grasp::{load_grasp_problem, run_guarded, settings};
use super::Outcome;

/// A worker process and the run it is doing.
pub(super) struct Worker {
    child: Child,
    /// The parent's end of the protocol socket (`None` once closed).
    channel: Option<UnixStream>,
    pub(super) current: Option<usize>,
}

impl Worker {
    pub(super) fn spawn(
        exe: &Path,
        problem: &Path,
        [jaw_keepout, hold_active_set]: [bool; 2],
        id: usize,
        tx: mpsc::Sender<(usize, Option<RunOutcome>)>,
    ) -> Result<Self, String> {
        let cannot = |e: std::io::Error| format!("cannot start a worker process: {e}");
        let (channel, worker_end) = UnixStream::pair().map_err(cannot)?;
        let answers = channel.try_clone().map_err(cannot)?;
        // The worker's end is moved into the command and closed here once the child has it,
        // so that the parent sees the stream end when the worker dies.
        let mut child = Command::new(exe)
            .arg("worker")
            .arg(problem)
            .args(jaw_keepout.then_some("--jaw-keepout"))
            .args(hold_active_set.then_some("--hold-active-set"))
            .stdin(Stdio::from(OwnedFd::from(worker_end)))
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(cannot)?;
        let stdout = child.stdout.take().ok_or("a worker has no stdout")?;
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                eprintln!("worker {id} printed: {}", super::terminal_safe(&line));
            }
        });
        std::thread::spawn(move || {
            for line in BufReader::new(answers).lines() {
                let outcome = line.ok().and_then(|l| read_answer(&l));
                let dead = outcome.is_none();
                if tx.send((id, outcome)).is_err() || dead {
                    return;
                }
            }
            let _ = tx.send((id, None));
        });
        Ok(Self {
            child,
            channel: Some(channel),
            current: None,
        })
    }

    /// Hands `run` to the worker. A failed write means the worker has died: its reader thread
    /// then reports the death, and the run is counted failed there.
    pub(super) fn assign(&mut self, run: usize) {
        self.current = Some(run);
        if let Some(channel) = self.channel.as_mut() {
            let _ = writeln!(channel, "{run}").and_then(|_| channel.flush());
        }
    }

    /// Ends the worker's input (the reader thread holds a clone of the socket, so the write
    /// side is shut down rather than merely dropped) and waits for it to exit.
    fn end_input(&mut self) {
        if let Some(channel) = self.channel.take() {
            let _ = channel.shutdown(Shutdown::Write);
        }
    }

    pub(super) fn close(&mut self) {
        self.end_input();
        let _ = self.child.wait();
    }

    pub(super) fn reap(&mut self) {
        self.end_input();
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The tag before every answer on the protocol socket.
pub(super) const TAG: &str = "effopt-run-outcome ";

/// One line of the protocol socket, read: `None` when it is not a tagged outcome (the
/// exchange is broken).
fn read_answer(line: &str) -> Option<RunOutcome> {
    serde_json::from_str::<RunOutcome>(line.strip_prefix(TAG)?).ok()
}

/// `effopt worker PROBLEM`: reads run indices from the protocol socket on its stdin and
/// answers one tagged JSON outcome per line on the same socket.
pub fn worker(problem: &Path, jaw_keepout: bool, hold_active_set: bool) -> Outcome {
    let channel = std::io::stdin()
        .as_fd()
        .try_clone_to_owned()
        .map(UnixStream::from)
        .ok()
        .filter(|s| s.peer_addr().is_ok());
    let Some(mut channel) = channel else {
        eprintln!("error: `effopt worker` is started by `effopt solve --jobs N`, with a socket on its stdin");
        return Outcome::Error;
    };
    let problem = match load_grasp_problem(problem, "a worker runs grasp design problems only") {
        Ok(p) => p,
        Err(outcome) => return outcome,
    };
    // A worker ignores Ctrl-C: the parent stops handing out runs and lets the current ones end.
    super::observe::interrupt_flag();
    let settings = settings(jaw_keepout, hold_active_set);
    let Ok(input) = channel.try_clone() else {
        return Outcome::Error;
    };
    for line in BufReader::new(input).lines() {
        let Ok(line) = line else { break };
        let Ok(run) = line.trim().parse::<usize>() else {
            continue;
        };
        let outcome = run_guarded(&problem, run, &settings);
        let Ok(text) = serde_json::to_string(&outcome) else {
            return Outcome::Error;
        };
        if writeln!(channel, "{TAG}{text}")
            .and_then(|_| channel.flush())
            .is_err()
        {
            return Outcome::Error;
        }
    }
    Outcome::Success
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grasp_problem() -> effopt::grasp::problem::GraspProblem {
        let text = include_str!("../../problems/grasp-torque.toml");
        let Ok(effopt::io::Problem::Grasp(problem)) =
            effopt::io::parse_str(text, effopt::io::Format::Toml, "g.toml".as_ref())
        else {
            panic!("problems/grasp-torque.toml is a grasp problem");
        };
        problem
    }

    #[test]
    fn only_a_tagged_outcome_is_an_answer() {
        let o = RunOutcome::failed(&grasp_problem(), 3, "a reason");
        let json = serde_json::to_string(&o).unwrap();
        assert!(matches!(read_answer(&format!("{TAG}{json}")), Some(a) if a.run == 3));
        assert!(read_answer(&json).is_none());
        assert!(read_answer(&format!("{TAG}{{not json")).is_none());
    }

    /// A "worker" (a shell script standing in for `effopt worker`) that prints junk on its
    /// stdout, among it a tagged line that does not parse, before and after answering on the
    /// protocol socket: the answer arrives, and the junk does not break the exchange.
    #[test]
    fn a_worker_printing_junk_on_stdout_still_answers() {
        let o = RunOutcome::failed(&grasp_problem(), 7, "a reason");
        let json = serde_json::to_string(&o).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let script = dir.path().join("worker.sh");
        std::fs::write(
            &script,
            format!(
                "#!/bin/sh\n\
                 echo 'Tried to set Option: junk'\n\
                 echo '{TAG}{{not json'\n\
                 read run\n\
                 echo \"junk for run $run\"\n\
                 printf '%s\\n' '{TAG}{json}' >&0\n\
                 echo 'more junk'\n\
                 read end\n"
            ),
        )
        .unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
        let (tx, rx) = mpsc::channel();
        let mut w = Worker::spawn(&script, "unused.toml".as_ref(), [false; 2], 4, tx).unwrap();
        w.assign(7);
        let (id, answer) = rx.recv_timeout(std::time::Duration::from_secs(30)).unwrap();
        assert_eq!(id, 4);
        let answer = answer.expect("the answer arrives despite the junk");
        assert_eq!(answer.run, 7);
        assert_eq!(answer, o);
        // Closing ends the script's last `read`; the stream's end is then reported.
        w.close();
        let (_, end) = rx.recv_timeout(std::time::Duration::from_secs(30)).unwrap();
        assert!(end.is_none());
    }
}

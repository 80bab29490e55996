//! The worker side of the grasp multi-start: `effopt worker PROBLEM` (hidden), and the parent's
//! handle on one worker process. The parent writes one run index per line on the worker's
//! stdin; the worker answers one JSON `RunOutcome` per line on its stdout. A reader thread per
//! worker forwards the answers to the parent's channel, and `None` when the worker's output
//! ends (it died or was closed).

use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc;

use effopt::grasp::multistart::RunOutcome;

use super::grasp::{load_grasp_problem, run_guarded, settings};
use super::Outcome;

/// A worker process and the run it is doing.
pub(super) struct Worker {
    child: Child,
    stdin: Option<ChildStdin>,
    pub(super) current: Option<usize>,
}

impl Worker {
    pub(super) fn spawn(
        exe: &Path,
        problem: &Path,
        jaw_keepout: bool,
        id: usize,
        tx: mpsc::Sender<(usize, Option<RunOutcome>)>,
    ) -> Result<Self, String> {
        let mut child = Command::new(exe)
            .arg("worker")
            .arg(problem)
            .args(jaw_keepout.then_some("--jaw-keepout"))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| format!("cannot start a worker process: {e}"))?;
        let stdout = child.stdout.take().ok_or("a worker has no stdout")?;
        let stdin = child.stdin.take();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                let outcome = serde_json::from_str::<RunOutcome>(&line).ok();
                let dead = outcome.is_none();
                if tx.send((id, outcome)).is_err() || dead {
                    return;
                }
            }
            let _ = tx.send((id, None));
        });
        Ok(Self {
            child,
            stdin,
            current: None,
        })
    }

    /// Hands `run` to the worker. A failed write means the worker has died: its reader thread
    /// then reports the death, and the run is counted failed there.
    pub(super) fn assign(&mut self, run: usize) {
        self.current = Some(run);
        if let Some(stdin) = self.stdin.as_mut() {
            let _ = writeln!(stdin, "{run}").and_then(|_| stdin.flush());
        }
    }

    pub(super) fn close(&mut self) {
        self.stdin = None;
        let _ = self.child.wait();
    }

    pub(super) fn reap(&mut self) {
        self.stdin = None;
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `effopt worker PROBLEM`: reads run indices on stdin, writes one JSON outcome per line.
pub fn worker(problem: &Path, jaw_keepout: bool) -> Outcome {
    let problem = match load_grasp_problem(problem, "a worker runs grasp design problems only") {
        Ok(p) => p,
        Err(outcome) => return outcome,
    };
    // A worker ignores Ctrl-C: the parent stops handing out runs and lets the current ones end.
    super::observe::interrupt_flag();
    let settings = settings(jaw_keepout);
    let stdin = std::io::stdin();
    let mut stdout = std::io::stdout().lock();
    for line in stdin.lock().lines() {
        let Ok(line) = line else { break };
        let Ok(run) = line.trim().parse::<usize>() else {
            continue;
        };
        let outcome = run_guarded(&problem, run, &settings);
        let Ok(text) = serde_json::to_string(&outcome) else {
            return Outcome::Error;
        };
        if writeln!(stdout, "{text}")
            .and_then(|_| stdout.flush())
            .is_err()
        {
            return Outcome::Error;
        }
    }
    Outcome::Success
}

//! The worker side of the grasp multi-start: `effopt worker PROBLEM` (hidden), and the parent's
//! handle on one worker process. The parent writes one run index per line on the worker's
//! stdin; the worker answers one JSON `RunOutcome` per line on its stdout, after the tag
//! [`TAG`]. A reader thread per worker forwards the answers to the parent's channel, and `None`
//! when the worker's output ends (it died or was closed) or a tagged line does not parse.
//! Anything else on the worker's stdout (text a library might print there) is not the protocol:
//! it is shown on stderr and does not break the exchange, even when it precedes a tagged
//! answer on the same line.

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
                let outcome = match read_answer(&line) {
                    Answer::Outcome(o) => Some(*o),
                    Answer::Stray(text) => {
                        eprintln!("worker {id} printed: {}", super::terminal_safe(text));
                        continue;
                    }
                    Answer::Broken => None,
                };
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

/// The tag before every answer on a worker's stdout.
pub(super) const TAG: &str = "effopt-run-outcome ";

/// One line of a worker's stdout, read.
enum Answer<'a> {
    /// A tagged answer.
    Outcome(Box<RunOutcome>),
    /// Text without the tag (with any text before a tag, shown and skipped).
    Stray(&'a str),
    /// A tagged line that does not parse: the exchange is broken.
    Broken,
}

fn read_answer(line: &str) -> Answer<'_> {
    match line.find(TAG) {
        Some(i) if i > 0 => {
            // Stray text before the answer on the same line: the answer still counts.
            match serde_json::from_str::<RunOutcome>(&line[i + TAG.len()..]) {
                Ok(o) => Answer::Outcome(Box::new(o)),
                Err(_) => Answer::Broken,
            }
        }
        Some(_) => match serde_json::from_str::<RunOutcome>(&line[TAG.len()..]) {
            Ok(o) => Answer::Outcome(Box::new(o)),
            Err(_) => Answer::Broken,
        },
        None => Answer::Stray(line),
    }
}

/// `effopt worker PROBLEM`: reads run indices on stdin, writes one tagged JSON outcome per
/// line.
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
        if writeln!(stdout, "{TAG}{text}")
            .and_then(|_| stdout.flush())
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

    #[test]
    fn stray_text_on_a_workers_stdout_does_not_break_the_exchange() {
        let text = include_str!("../../problems/grasp-torque.toml");
        let Ok(effopt::io::Problem::Grasp(problem)) =
            effopt::io::parse_str(text, effopt::io::Format::Toml, "g.toml".as_ref())
        else {
            panic!("problems/grasp-torque.toml is a grasp problem");
        };
        let o = RunOutcome::failed(&problem, 3, "a reason");
        let json = serde_json::to_string(&o).unwrap();
        assert!(matches!(read_answer(&format!("{TAG}{json}")), Answer::Outcome(a) if a.run == 3));
        assert!(matches!(
            read_answer(&format!("Tried to set Option: x{TAG}{json}")),
            Answer::Outcome(a) if a.run == 3
        ));
        assert!(matches!(
            read_answer("Tried to set Option: x"),
            Answer::Stray(_)
        ));
        assert!(matches!(read_answer(&json), Answer::Stray(_)));
        assert!(matches!(
            read_answer(&format!("{TAG}{{not json")),
            Answer::Broken
        ));
    }
}

//! The CLI's solve observer: Ctrl-C, `--time-limit` and the terminal progress line.
//!
//! The first SIGINT, SIGTERM or SIGHUP sets a flag that the observer sees at the next Ipopt
//! iteration: the solve stops cleanly and its best iterate is written with status
//! `interrupted`. A second one of them exits at once (status 128 + the signal's number: 130
//! for SIGINT, 143 for SIGTERM, 129 for SIGHUP), through signal-hook's conditional shutdown.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use effopt::nlp::{IterationInfo, Observer, ObserverAction};
use indicatif::{ProgressBar, ProgressStyle};

/// Set by the first SIGINT, SIGTERM or SIGHUP.
static INTERRUPTED: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// The signals that stop a solve cleanly, with the exit status of a second one.
const STOP_SIGNALS: [(i32, i32); 3] = [
    (signal_hook::consts::SIGINT, 130),
    (signal_hook::consts::SIGTERM, 143),
    (signal_hook::consts::SIGHUP, 129),
];

/// Installs the SIGINT, SIGTERM and SIGHUP handlers (once per process) and returns the flag.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    INTERRUPTED
        .get_or_init(|| {
            let flag = Arc::new(AtomicBool::new(false));
            for (signal, status) in STOP_SIGNALS {
                // Order matters: the conditional shutdown runs first and exits when the flag
                // is already set (a second signal); then the flag is set.
                let _ = signal_hook::flag::register_conditional_shutdown(
                    signal,
                    status,
                    Arc::clone(&flag),
                );
                let _ = signal_hook::flag::register(signal, Arc::clone(&flag));
            }
            flag
        })
        .clone()
}

/// True once SIGINT, SIGTERM or SIGHUP was received.
pub fn interrupted() -> bool {
    INTERRUPTED.get().is_some_and(|f| f.load(Ordering::SeqCst))
}

/// Why an observer stopped a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// Ctrl-C, SIGTERM or SIGHUP.
    Interrupted,
    /// `--time-limit`.
    TimeLimit,
}

/// Whether progress goes to the terminal.
pub fn show_progress(quiet: bool) -> bool {
    !quiet && std::io::stderr().is_terminal()
}

/// Watches one solve: stops it on Ctrl-C or at the time limit, and draws a progress line.
pub struct SolveObserver {
    deadline: Option<Instant>,
    flag: Arc<AtomicBool>,
    stopped: Option<StopReason>,
    bar: Option<ProgressBar>,
}

impl SolveObserver {
    /// An observer for a solve that started at `started`.
    pub fn new(
        label: &str,
        started: Instant,
        time_limit: Option<Duration>,
        progress: bool,
    ) -> Self {
        let bar = progress.then(|| {
            let bar = ProgressBar::new_spinner();
            bar.set_style(
                ProgressStyle::with_template("{spinner} {prefix} {elapsed_precise} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            bar.set_prefix(label.to_owned());
            bar
        });
        Self {
            deadline: time_limit.map(|t| started + t),
            flag: interrupt_flag(),
            stopped: None,
            bar,
        }
    }

    /// Why the observer stopped the solve, if it did.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.stopped
    }

    /// Removes the progress line.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

impl Observer for SolveObserver {
    fn on_iteration(&mut self, info: &IterationInfo) -> ObserverAction {
        if let Some(bar) = &self.bar {
            bar.set_message(format!(
                "iter {:>4}  objective {:>13.6e}  inf_pr {:>9.2e}  inf_du {:>9.2e}{}",
                info.iteration,
                info.objective,
                info.inf_pr,
                info.inf_du,
                if info.restoration {
                    "  (restoration)"
                } else {
                    ""
                }
            ));
            bar.tick();
        }
        if self.flag.load(Ordering::SeqCst) {
            self.stopped = Some(StopReason::Interrupted);
            return ObserverAction::Stop;
        }
        if self.deadline.is_some_and(|d| Instant::now() >= d) {
            self.stopped = Some(StopReason::TimeLimit);
            return ObserverAction::Stop;
        }
        ObserverAction::Continue
    }
}

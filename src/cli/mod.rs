//! The `effopt` command line: parsing (clap), then one module per command. This is the only
//! place that prints, exits, or shows progress; the library reports through return values and
//! observers.
//!
//! Exit statuses (also in docs/limits.md): 0 success; 1 an error outside the problem (an output
//! file or figure that cannot be written or made, an output folder in use by another effopt, a
//! worker that died); 2 invalid input (nothing written; the message names the file, the field
//! and the reason); 3 a solve ended without a usable solution (the solution file is still
//! written, with its status), or `export` of a solution that is not usable.

/// `println!` on stdout without the panic of a closed stdout (`effopt verify ... | head`):
/// see [`write_stdout`].
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::effopt_cli::write_stdout(format_args!("{}\n", format_args!($($arg)*)))
    };
}

mod check;
mod expand;
mod figures;
mod grasp;
mod input;
mod observe;
mod outdir;
mod quality;
mod robustness;
mod shard;
mod solve;
mod verify;
mod worker;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::process::ExitCode;

/// `effopt --version`: the crate's version and the Ipopt version pkg-config reported when the
/// binary was built (the library it links; Ipopt 3.11's C interface has no run-time query).
const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (Ipopt ",
    env!("EFFOPT_IPOPT_VERSION"),
    ")"
);

/// Co-design the shape and motion of planar robot effectors by nonlinear programming.
#[derive(Debug, Parser)]
#[command(name = "effopt", version = VERSION, about, long_about = None)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Reads and validates problem files without solving them.
    Check(check::Args),
    /// Prints a problem file in the canonical form (shorthands expanded) on stdout.
    Expand(expand::Args),
    /// Solves problem files and writes solution.json per problem.
    Solve(solve::Args),
    /// Recomputes every constraint of a solution and prints each family's worst violation.
    Verify(verify::Args),
    /// Renders the SVG figures of an existing solution.
    Render(figures::RenderArgs),
    /// Exports a manufacturable effector profile (STL, DXF or SVG), checked against the object.
    Export(figures::ExportArgs),
    /// Merges the outputs of `effopt solve --shard I/N` into the single-machine result.
    Merge(grasp::MergeArgs),
    /// Runs grasp multi-start runs handed over on stdin (started by `effopt solve --jobs`).
    #[command(hide = true)]
    Worker {
        /// The grasp problem file.
        problem: std::path::PathBuf,
        /// Jaw-jaw keep-outs (Sec. 3.5.3), as `effopt solve --jaw-keepout`.
        #[arg(long)]
        jaw_keepout: bool,
        /// The held re-solve, as `effopt solve --hold-active-set`.
        #[arg(long)]
        hold_active_set: bool,
    },
    /// Evaluates grasp quality (the QP of thesis Sec. 3.2) and prints JSON on stdout.
    GraspQuality(quality::Args),
    /// Monte Carlo robustness of a gripper design (perturbed objects, poses and jaws) or of a
    /// contact effector (perturbed object and poses).
    Robustness(robustness::Args),
}

/// How a command ended, mapped onto the process's exit status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Everything asked for was done (exit 0).
    Success,
    /// An error outside the problem itself (exit 1).
    Error,
    /// Invalid input (exit 2).
    InvalidInput,
    /// A solve ended without a solution (exit 3).
    NoSolution,
}

impl From<Outcome> for ExitCode {
    fn from(o: Outcome) -> Self {
        ExitCode::from(match o {
            Outcome::Success => 0,
            Outcome::Error => 1,
            Outcome::InvalidInput => 2,
            Outcome::NoSolution => 3,
        })
    }
}

/// `s` with every control character shown escaped (`\u{1b}`, `\n`, ...), so that a problem's
/// `name` cannot move the cursor, clear the screen or fake lines on a terminal.
pub fn terminal_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// Set once a write to stdout failed (a reader that left, a full disk).
static STDOUT_FAILED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Writes `args` to stdout. The first failure is reported once on stderr (`error: cannot
/// write to stdout: ...`) and later writes are skipped, so that the command still finishes
/// its work (files written, locks released); it then exits with status 1 (an output that
/// cannot be written) unless it had a worse status of its own.
pub fn write_stdout(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    use std::sync::atomic::Ordering;
    if STDOUT_FAILED.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.flush()) {
        STDOUT_FAILED.store(true, Ordering::Relaxed);
        eprintln!("error: cannot write to stdout: {e}");
    }
}

/// The variable through which `effopt solve --linear-solver` reaches its worker processes.
const LINEAR_SOLVER_VAR: &str = "EFFOPT_LINEAR_SOLVER";

/// Makes `choice` the process's linear solver and hands it to worker processes; with `tell`,
/// says once when the LDLᵀ library cannot be loaded and MUMPS is used instead, and where the
/// library is looked for.
fn use_linear_solver(choice: effopt::nlp::linear_solver::Choice, tell: bool) {
    effopt::nlp::linear_solver::set_default(choice);
    std::env::set_var(LINEAR_SOLVER_VAR, choice.name());
    if tell {
        if let Some(note) = effopt::nlp::linear_solver::fallback_note(choice) {
            eprintln!(
                "note: {note} (it is looked for as deps/libhsl.so or libhsl.so beside the \
                 executable or its folder, or where EFFOPT_LIBHSL names it; cargo builds it \
                 as target/release/deps/libhsl.so)"
            );
        }
    }
}

/// The flags among `ids` (argument ids, `jaw_shape` for `--jaw-shape`) that subcommand `sub`
/// was given on the command line, as `--jaw-shape`.
fn given_flags(matches: &clap::ArgMatches, sub: &str, ids: &[&str]) -> Vec<String> {
    let Some(m) = matches.subcommand_matches(sub) else {
        return Vec::new();
    };
    ids.iter()
        .filter(|id| m.value_source(id) == Some(clap::parser::ValueSource::CommandLine))
        .map(|id| format!("--{}", id.replace('_', "-")))
        .collect()
}

/// Parses the arguments and runs the command; returns the process's exit status.
pub fn run() -> ExitCode {
    let matches = Cli::command().get_matches();
    let mut cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    // The flags with a default that were given on the command line, for the commands that
    // refuse a flag that does not apply to the problem's kind.
    match &mut cli.command {
        Command::Robustness(args) => {
            args.given = given_flags(&matches, "robustness", robustness::GRASP_ONLY);
        }
        Command::Export(args) => {
            args.given = given_flags(&matches, "export", figures::EXPORT_GRASP_ONLY);
        }
        _ => {}
    }
    if let Some(choice) = std::env::var(LINEAR_SOLVER_VAR)
        .ok()
        .and_then(|v| v.parse().ok())
    {
        effopt::nlp::linear_solver::set_default(choice);
    }
    let outcome = match cli.command {
        Command::Check(args) => check::run(&args),
        Command::Expand(args) => expand::run(&args),
        Command::GraspQuality(args) => quality::run(&args),
        Command::Robustness(args) => robustness::run(&args),
        Command::Solve(args) => solve::run(&args),
        Command::Verify(args) => verify::run(&args),
        Command::Merge(args) => grasp::merge(&args),
        Command::Render(args) => figures::render_command(&args),
        Command::Export(args) => figures::export_command(&args),
        Command::Worker {
            problem,
            jaw_keepout,
            hold_active_set,
        } => worker::worker(&problem, jaw_keepout, hold_active_set),
    };
    if STDOUT_FAILED.load(std::sync::atomic::Ordering::Relaxed) && outcome == Outcome::Success {
        return Outcome::Error.into();
    }
    outcome.into()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_are_shown_escaped_and_the_rest_kept() {
        assert_eq!(terminal_safe("cam\u{1b}[2J\n<é>"), "cam\\u{1b}[2J\\n<é>");
        assert_eq!(terminal_safe("plain name"), "plain name");
    }
}

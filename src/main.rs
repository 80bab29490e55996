//! The `effopt` command line: the only place that prints, exits, or shows progress.

fn main() -> std::process::ExitCode {
    effopt_cli::run()
}

#[path = "cli/mod.rs"]
mod effopt_cli;

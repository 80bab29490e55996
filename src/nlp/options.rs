//! Typed Ipopt options with effopt's defaults, and the reading of an option file.

use std::sync::Arc;

use crate::nlp::solver::SolverError;

use crate::nlp::linear_solver::Choice;

/// A stop request the solver polls before every evaluation and at every iteration
/// ([`SolverOptions::stop_when`]). Two polls are equal when they are the same closure.
#[derive(Clone)]
pub struct StopPoll(Arc<dyn Fn() -> bool + Send + Sync>);

impl StopPoll {
    /// Whether to stop now.
    pub(crate) fn requested(&self) -> bool {
        (self.0)()
    }
}

impl std::fmt::Debug for StopPoll {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("StopPoll")
    }
}

impl PartialEq for StopPoll {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// One option value, passed to Ipopt's typed setter.
#[derive(Debug, Clone, PartialEq)]
pub enum OptionValue {
    /// A string option (`AddIpoptStrOption`).
    Str(String),
    /// A numeric option (`AddIpoptNumOption`).
    Num(f64),
    /// An integer option (`AddIpoptIntOption`).
    Int(i32),
}

/// Ipopt options, built fluently. Anything Ipopt 3.11 accepts can be set with
/// [`SolverOptions::string`], [`SolverOptions::number`] and [`SolverOptions::integer`]; an
/// unknown option or a bad value makes the solve fail with an error that names it.
///
/// Defaults (set before the user's options, so the user's win):
/// - `option_file_name = ""`: Ipopt never reads an option file on its own (3.11 would read
///   `ipopt.opt` from the working directory); [`SolverOptions::option_file`] names one on
///   purpose;
/// - `print_level = 0` and `sb = yes`: Ipopt prints nothing unless asked
///   ([`SolverOptions::verbose`]); what it says about a rejected option is captured and comes
///   back in the error, never on stdout;
/// - `hessian_approximation = limited-memory` when the problem gives no Hessian;
/// - `perturb_always_cd = yes` and `mumps_pivot_order = 6` (QAMD) from
///   [`ALWAYS_REGULARIZE_ROWS`] KKT rows on.
///
/// ```
/// use effopt::nlp::SolverOptions;
/// let opts = SolverOptions::default().max_iterations(500).tolerance(1e-9);
/// assert_eq!(opts.entries().len(), 2);
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SolverOptions {
    entries: Vec<(String, OptionValue)>,
    verbose: bool,
    option_file: Option<std::path::PathBuf>,
    linear_solver: Option<Choice>,
    stop: Option<StopPoll>,
}

impl SolverOptions {
    /// Sets a string option.
    pub fn string(mut self, name: &str, value: &str) -> Self {
        self.entries
            .push((name.to_owned(), OptionValue::Str(value.to_owned())));
        self
    }

    /// Sets a numeric option.
    pub fn number(mut self, name: &str, value: f64) -> Self {
        self.entries
            .push((name.to_owned(), OptionValue::Num(value)));
        self
    }

    /// Sets an integer option.
    pub fn integer(mut self, name: &str, value: i32) -> Self {
        self.entries
            .push((name.to_owned(), OptionValue::Int(value)));
        self
    }

    /// `max_iter`.
    pub fn max_iterations(self, n: usize) -> Self {
        self.integer("max_iter", i32::try_from(n).unwrap_or(i32::MAX))
    }

    /// `tol`, Ipopt's convergence tolerance.
    pub fn tolerance(self, tol: f64) -> Self {
        self.number("tol", tol)
    }

    /// Stops at a *stalled feasible point*: Ipopt's acceptable-point test set so that it ends
    /// (status `Solved_To_Acceptable_Level`) once, for `iterations` consecutive iterations, the
    /// constraint violation is within `constraint_tolerance`, complementarity within
    /// `complementarity` and the relative objective change below `objective_change`, whatever
    /// the dual infeasibility. For NLPs whose functions are not differentiable everywhere
    /// (signed distances on ridges, QP values at active-set changes), where the KKT conditions
    /// cannot be met tightly and the dual infeasibility stalls while the iterate stops moving.
    /// Callers still check their own constraint violation before calling a point solved.
    pub(crate) fn stall_acceptance(
        self,
        constraint_tolerance: f64,
        complementarity: f64,
        objective_change: f64,
        iterations: usize,
    ) -> Self {
        self.number("acceptable_tol", 1e20)
            .number("acceptable_dual_inf_tol", 1e20)
            .number("acceptable_constr_viol_tol", constraint_tolerance)
            .number("acceptable_compl_inf_tol", complementarity)
            .number("acceptable_obj_change_tol", objective_change)
            .integer(
                "acceptable_iter",
                i32::try_from(iterations).unwrap_or(i32::MAX),
            )
    }

    /// Lets Ipopt print its iteration table to C's stdout (`print_level = 5`): the only case
    /// in which Ipopt writes to the process's standard output.
    pub fn verbose(mut self, on: bool) -> Self {
        self.verbose = on;
        self
    }

    /// Reads Ipopt options from `path` at every solve, in Ipopt's option-file format (one
    /// `name value` pair per line, `#` starts a comment). The file is read by effopt, not by
    /// Ipopt: its options are set after every other option (so they win), each value as an
    /// integer, a number or a string, whichever Ipopt accepts; a missing file or a rejected
    /// line fails the solve with an error naming the file and the line.
    pub fn option_file(mut self, path: impl Into<std::path::PathBuf>) -> Self {
        self.option_file = Some(path.into());
        self
    }

    /// The option file named by [`SolverOptions::option_file`].
    pub(crate) fn option_file_path(&self) -> Option<&std::path::Path> {
        self.option_file.as_deref()
    }

    /// Whether Ipopt's console output is on.
    pub(crate) fn is_verbose(&self) -> bool {
        self.verbose
    }

    /// The linear solver (see [`crate::nlp::linear_solver`]); without it, the process-wide
    /// [`crate::nlp::linear_solver::default_choice`].
    pub fn linear_solver(mut self, choice: Choice) -> Self {
        self.linear_solver = Some(choice);
        self
    }

    /// The linear solver chosen with [`SolverOptions::linear_solver`], if any.
    pub fn linear_solver_choice(&self) -> Option<Choice> {
        self.linear_solver
    }

    /// Polls `stop` before every evaluation callback and at every iteration: once it returns
    /// true, every later callback fails at once and the solve ends with
    /// [`crate::nlp::IpoptStatus::UserRequestedStop`], also before the first iteration (while
    /// Ipopt evaluates the starting point) and inside a line search, where an observer, called
    /// once per iteration, cannot act. With the LDLᵀ library the poll is also handed to its
    /// factorization, which polls it before each pivot step and ends at once on a stop
    /// ([`crate::nlp::linear_solver`]); a MUMPS factorization cannot be interrupted and runs
    /// to its end first.
    pub fn stop_when(mut self, stop: impl Fn() -> bool + Send + Sync + 'static) -> Self {
        self.stop = Some(StopPoll(Arc::new(stop)));
        self
    }

    /// The poll set by [`SolverOptions::stop_when`], if any.
    pub(crate) fn stop_poll(&self) -> Option<&StopPoll> {
        self.stop.as_ref()
    }

    /// The user's options in the order they were set.
    pub fn entries(&self) -> &[(String, OptionValue)] {
        &self.entries
    }
}

/// KKT rows (`n + 2 m`, [`crate::nlp::linear_solver::kkt_rows`]) from which every solve sets
/// `perturb_always_cd = yes` (Ipopt regularizes the constraint block at every factorization).
///
/// Measured on 2026-12-16 (docs/contact-solver.md, "Scaling in N_t"): on the square slide at
/// `N_t = 1 000` (119 050 KKT rows) MUMPS's factorization went from about 1 s to over 8 s of
/// CPU per iteration after the sixth iteration (delayed pivots: the pair rows of coinciding
/// snapshots are nearly dependent), and `perturb_always_cd = yes` kept it near 0.8 s. On the
/// Chapter-2 examples (at most 2 062 rows, the square slide's) the same option changed
/// iteration counts both ways (the square slide 195 -> 147, pickup 2 373 -> 1 874), so small
/// problems keep Ipopt's default.
pub const ALWAYS_REGULARIZE_ROWS: usize = 20_000;

/// Ipopt options that depend on the KKT system's size, set after the linear solver's options
/// and before the caller's (which win): from [`ALWAYS_REGULARIZE_ROWS`] rows on,
/// `perturb_always_cd = yes` (Ipopt adds its small Jacobian regularization `delta_c` at every
/// factorization, so that nearly dependent constraint rows do not make MUMPS delay pivots into
/// dense fronts) and `mumps_pivot_order = 6` (MUMPS's QAMD ordering instead of its automatic
/// choice, which took AMF: measured on 2026-12-17, load 10-13, on the square slide's first 10
/// iterations, CPU per iteration 0.47 -> 0.25 s at `N_t = 400`, 0.92 -> 0.54 s at 1 000 and
/// 1.45 -> 0.80 s at 2 000; AMD 0.37 and PORD 0.30 at 400; docs/benchmarks.md); nothing below.
/// The ordering is MUMPS's only: the LDLᵀ ignores it.
pub(crate) fn size_defaults(kkt_rows: usize) -> Vec<(String, OptionValue)> {
    if kkt_rows >= ALWAYS_REGULARIZE_ROWS {
        vec![
            ("perturb_always_cd".into(), OptionValue::Str("yes".into())),
            ("mumps_pivot_order".into(), OptionValue::Int(6)),
        ]
    } else {
        Vec::new()
    }
}

/// One line of an option file: the name, the values to try in order (an integer, a number, a
/// string: the file does not say the type, Ipopt accepts one), and `FILE:LINE`.
#[derive(Debug)]
pub(crate) struct FileOption {
    pub(crate) name: String,
    pub(crate) candidates: Vec<OptionValue>,
    pub(crate) origin: String,
}

/// The value the option file at `path` gives `name` last (Ipopt applies the file's lines in
/// order, so the last one wins), without quotes; `None` when no line names it.
///
/// # Errors
/// [`SolverError::OptionFile`] when the file cannot be read or a line is not `name value`.
pub fn option_file_value(
    path: &std::path::Path,
    name: &str,
) -> Result<Option<String>, SolverError> {
    Ok(read_option_file(path)?
        .into_iter()
        .rev()
        .find(|o| o.name == name)
        .and_then(|o| {
            o.candidates.into_iter().find_map(|c| match c {
                OptionValue::Str(s) => Some(s),
                _ => None,
            })
        }))
}

/// Reads an option file in Ipopt's format: `name value` per line, `#` to the end of a line is
/// a comment, blank lines are skipped.
pub(crate) fn read_option_file(path: &std::path::Path) -> Result<Vec<FileOption>, SolverError> {
    let text = std::fs::read_to_string(path).map_err(|e| SolverError::OptionFile {
        path: path.to_owned(),
        reason: format!("cannot read the Ipopt option file: {e}"),
    })?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut words = line.split_whitespace();
        let (Some(name), Some(value), None) = (words.next(), words.next(), words.next()) else {
            return Err(SolverError::OptionFile {
                path: path.to_owned(),
                reason: format!("line {}: expected `name value`, got `{line}`", i + 1),
            });
        };
        let value = value.trim_matches('"');
        let mut candidates = Vec::new();
        if let Ok(v) = value.parse::<i32>() {
            candidates.push(OptionValue::Int(v));
        }
        if let Ok(v) = value.parse::<f64>() {
            candidates.push(OptionValue::Num(v));
        }
        candidates.push(OptionValue::Str(value.to_owned()));
        out.push(FileOption {
            name: name.to_owned(),
            candidates,
            origin: format!("{}:{}", path.display(), i + 1),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_line_naming_an_option_gives_its_value() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("o.opt");
        std::fs::write(
            &path,
            "hessian_approximation exact\ntol 1e-9\nhessian_approximation \"limited-memory\" # x\n",
        )
        .unwrap();
        assert_eq!(
            option_file_value(&path, "hessian_approximation").unwrap(),
            Some("limited-memory".to_owned())
        );
        assert_eq!(option_file_value(&path, "max_iter").unwrap(), None);
        assert!(option_file_value(&dir.path().join("missing.opt"), "tol").is_err());
    }

    #[test]
    fn large_kkt_systems_always_regularize_the_constraint_block() {
        assert!(size_defaults(ALWAYS_REGULARIZE_ROWS - 1).is_empty());
        assert_eq!(
            size_defaults(ALWAYS_REGULARIZE_ROWS),
            [
                (
                    "perturb_always_cd".to_owned(),
                    OptionValue::Str("yes".into())
                ),
                ("mumps_pivot_order".to_owned(), OptionValue::Int(6)),
            ]
        );
    }

    #[test]
    fn an_option_file_gives_each_value_as_integer_number_and_string_with_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("o.opt");
        std::fs::write(
            &path,
            "# comment\n\nmax_iter 5   # trailing\ntol 1e-9\nmu_strategy \"adaptive\"\n",
        )
        .unwrap();
        let got = read_option_file(&path).unwrap();
        assert_eq!(got.len(), 3);
        assert_eq!(got[0].name, "max_iter");
        assert_eq!(
            got[0].candidates,
            [
                OptionValue::Int(5),
                OptionValue::Num(5.0),
                OptionValue::Str("5".into())
            ]
        );
        assert!(got[0].origin.ends_with("o.opt:3"), "{}", got[0].origin);
        assert_eq!(
            got[1].candidates,
            [OptionValue::Num(1e-9), OptionValue::Str("1e-9".into())]
        );
        assert_eq!(got[2].candidates, [OptionValue::Str("adaptive".into())]);
        std::fs::write(&path, "max_iter\n").unwrap();
        let e = read_option_file(&path).unwrap_err();
        assert!(e.to_string().contains("line 1"), "{e}");
        assert!(read_option_file(&dir.path().join("missing.opt")).is_err());
    }
}

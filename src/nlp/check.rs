//! A finite-difference derivative checker: compares analytic gradients and sparse Jacobians
//! against central differences, reports the worst entries, and finds entries that are non-zero
//! but missing from the declared sparsity structure.
//!
//! ```
//! use effopt::nlp::check::{check_gradient, CheckOptions};
//! let x = [1.0, 2.0];
//! let report = check_gradient(
//!     &x,
//!     |x| x[0] * x[0] + 3.0 * x[0] * x[1],
//!     |x, g| {
//!         g[0] = 2.0 * x[0] + 3.0 * x[1];
//!         g[1] = 3.0 * x[0];
//!     },
//!     &CheckOptions::default(),
//! );
//! assert!(report.passed(), "{report}");
//! ```

use std::collections::HashSet;
use std::fmt;

use crate::nlp::problem::NlpProblem;

/// Settings of the derivative checker.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckOptions {
    /// Central-difference step, scaled by `max(1, |x_j|)`. Default `1e-6`.
    pub step: f64,
    /// Relative tolerance on an entry's error, relative to `max(|analytic|, |numeric|)`.
    /// Default `1e-4`.
    pub rel_tol: f64,
    /// Absolute tolerance on an entry's error; an entry passes when its error is within either
    /// tolerance. Default `1e-6`.
    pub abs_tol: f64,
    /// How many of the worst entries the report keeps. Default 10.
    pub worst: usize,
}

impl Default for CheckOptions {
    fn default() -> Self {
        Self {
            step: 1e-6,
            rel_tol: 1e-4,
            abs_tol: 1e-6,
            worst: 10,
        }
    }
}

/// One compared derivative entry `d out[row] / d x[col]`.
#[derive(Debug, Clone, PartialEq)]
pub struct EntryError {
    /// Output index (0 for a gradient).
    pub row: usize,
    /// Variable index.
    pub col: usize,
    /// The analytic value (0 for an entry missing from the structure).
    pub analytic: f64,
    /// The central-difference value.
    pub numeric: f64,
    /// `|analytic - numeric|`.
    pub error: f64,
    /// True when the entry is not in the declared structure.
    pub missing_from_structure: bool,
}

impl EntryError {
    fn fails(&self, opts: &CheckOptions) -> bool {
        let scale = self.analytic.abs().max(self.numeric.abs());
        !(self.error <= opts.abs_tol || self.error <= opts.rel_tol * scale)
    }
}

/// The outcome of a derivative check.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivativeReport {
    /// Number of entries compared (declared entries plus undeclared ones found non-zero).
    pub compared: usize,
    /// The entries outside tolerance, worst first (at most `worst` of them).
    pub failures: Vec<EntryError>,
    /// The number of entries outside tolerance (may exceed `failures.len()`).
    pub failure_count: usize,
    /// The largest error seen over all entries.
    pub max_error: f64,
    /// Entries that are non-zero by finite differences but missing from the structure.
    pub missing: Vec<EntryError>,
    /// Tolerances used.
    pub options: CheckOptions,
}

impl DerivativeReport {
    /// True when every entry is within tolerance and none is missing from the structure.
    pub fn passed(&self) -> bool {
        self.failure_count == 0 && self.missing.is_empty()
    }
}

impl fmt::Display for DerivativeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} entries compared, {} outside tolerance (rel {:e}, abs {:e}), {} missing from the structure, max error {:e}",
            self.compared,
            self.failure_count,
            self.options.rel_tol,
            self.options.abs_tol,
            self.missing.len(),
            self.max_error
        )?;
        for e in self.failures.iter().chain(self.missing.iter()) {
            writeln!(
                f,
                "  [{}, {}] analytic {:.10e} numeric {:.10e} error {:.3e}{}",
                e.row,
                e.col,
                e.analytic,
                e.numeric,
                e.error,
                if e.missing_from_structure {
                    " (not in structure)"
                } else {
                    ""
                }
            )?;
        }
        Ok(())
    }
}

/// Checks a gradient `grad` of a scalar function `f` at `x` against central differences.
pub fn check_gradient(
    x: &[f64],
    mut f: impl FnMut(&[f64]) -> f64,
    mut grad: impl FnMut(&[f64], &mut [f64]),
    opts: &CheckOptions,
) -> DerivativeReport {
    let n = x.len();
    let structure: Vec<(usize, usize)> = (0..n).map(|j| (0, j)).collect();
    check_jacobian(
        x,
        1,
        |x, out| out[0] = f(x),
        &structure,
        |x, vals| grad(x, vals),
        opts,
    )
}

/// Checks a sparse Jacobian of `g: R^n -> R^m` at `x`: `jac` writes the values of the entries of
/// `structure` in its order (duplicated entries are summed, as Ipopt does). Every column is
/// differenced, so entries missing from the structure are found as well.
pub fn check_jacobian(
    x: &[f64],
    m: usize,
    mut g: impl FnMut(&[f64], &mut [f64]),
    structure: &[(usize, usize)],
    mut jac: impl FnMut(&[f64], &mut [f64]),
    opts: &CheckOptions,
) -> DerivativeReport {
    let mut values = vec![0.0; structure.len()];
    jac(x, &mut values);
    // Sum duplicates into a map keyed by (row, col).
    let mut analytic = std::collections::HashMap::<(usize, usize), f64>::new();
    for (&(r, c), v) in structure.iter().zip(&values) {
        *analytic.entry((r, c)).or_insert(0.0) += v;
    }
    let declared: HashSet<(usize, usize)> = structure.iter().copied().collect();

    let mut xp = x.to_vec();
    let mut gp = vec![0.0; m];
    let mut gm = vec![0.0; m];
    let mut column = vec![0.0; m];
    let mut half = vec![0.0; m];
    let mut all = Vec::new();
    let mut missing = Vec::new();
    let mut compared = 0;
    for (j, &xj) in x.iter().enumerate() {
        let hj = opts.step * xj.abs().max(1.0);
        central_difference(&mut g, &mut xp, j, hj, &mut gp, &mut gm, &mut column);
        // A strongly curved but smooth function (a rounded corner of a swept outline, say) can
        // put the plain central difference's O(h^2) error above the tolerance. Where an entry of
        // the column disagrees, the column is refined by one Richardson step,
        // (4 D(h/2) - D(h)) / 3, whose error is O(h^4): a wrong derivative still disagrees with it.
        let disagrees = (0..m).any(|i| {
            let a = analytic.get(&(i, j)).copied().unwrap_or(0.0);
            let scale = a.abs().max(column[i].abs());
            let err = (a - column[i]).abs();
            !(err <= opts.abs_tol || err <= opts.rel_tol * scale)
        });
        if disagrees {
            central_difference(&mut g, &mut xp, j, 0.5 * hj, &mut gp, &mut gm, &mut half);
            for (d, &d_half) in column.iter_mut().zip(&half) {
                *d = (4.0 * d_half - *d) / 3.0;
            }
        }
        for (i, &numeric) in column.iter().enumerate() {
            let in_structure = declared.contains(&(i, j));
            let a = analytic.get(&(i, j)).copied().unwrap_or(0.0);
            let e = EntryError {
                row: i,
                col: j,
                analytic: a,
                numeric,
                error: (a - numeric).abs(),
                missing_from_structure: !in_structure,
            };
            if in_structure {
                compared += 1;
                all.push(e);
            } else if e.fails(opts) {
                compared += 1;
                missing.push(e);
            }
        }
    }
    let max_error = all
        .iter()
        .chain(&missing)
        .map(|e| e.error)
        .fold(0.0, f64::max);
    let mut failures: Vec<EntryError> = all.into_iter().filter(|e| e.fails(opts)).collect();
    failures.sort_by(|a, b| b.error.total_cmp(&a.error));
    let failure_count = failures.len();
    failures.truncate(opts.worst);
    missing.sort_by(|a, b| b.error.total_cmp(&a.error));
    DerivativeReport {
        compared,
        failures,
        failure_count,
        max_error,
        missing,
        options: opts.clone(),
    }
}

/// Central differences of `g` in variable `j` with step `h`, into `out` (`xp` equals `x` on entry
/// and on return; `gp`, `gm` are scratch).
fn central_difference(
    g: &mut impl FnMut(&[f64], &mut [f64]),
    xp: &mut [f64],
    j: usize,
    h: f64,
    gp: &mut [f64],
    gm: &mut [f64],
    out: &mut [f64],
) {
    let xj = xp[j];
    xp[j] = xj + h;
    g(xp, gp);
    xp[j] = xj - h;
    g(xp, gm);
    xp[j] = xj;
    for ((o, p), m) in out.iter_mut().zip(gp.iter()).zip(gm.iter()) {
        *o = (p - m) / (2.0 * h);
    }
}

/// The derivative check of a whole [`NlpProblem`] at `x`: objective gradient and constraint
/// Jacobian. An evaluation failure counts as NaN (and so as a failed entry).
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemReport {
    /// The objective gradient's check.
    pub gradient: DerivativeReport,
    /// The constraint Jacobian's check.
    pub jacobian: DerivativeReport,
}

impl ProblemReport {
    /// True when both checks passed.
    pub fn passed(&self) -> bool {
        self.gradient.passed() && self.jacobian.passed()
    }
}

impl fmt::Display for ProblemReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "gradient: {}jacobian: {}", self.gradient, self.jacobian)
    }
}

/// Checks the gradient and the Jacobian of `problem` at `x`.
pub fn check_problem<P: NlpProblem + ?Sized>(
    problem: &mut P,
    x: &[f64],
    opts: &CheckOptions,
) -> ProblemReport {
    let m = problem.num_constraints();
    let structure = problem.jacobian_structure();
    let cell = std::cell::RefCell::new(problem);
    let gradient = check_gradient(
        x,
        |x| cell.borrow_mut().objective(x).unwrap_or(f64::NAN),
        |x, out| {
            if cell.borrow_mut().gradient(x, out).is_err() {
                out.fill(f64::NAN);
            }
        },
        opts,
    );
    let jacobian = check_jacobian(
        x,
        m,
        |x, out| {
            if cell.borrow_mut().constraints(x, out).is_err() {
                out.fill(f64::NAN);
            }
        },
        &structure,
        |x, vals| {
            if cell.borrow_mut().jacobian_values(x, vals).is_err() {
                vals.fill(f64::NAN);
            }
        },
        opts,
    );
    ProblemReport { gradient, jacobian }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g(x: &[f64], out: &mut [f64]) {
        out[0] = x[0] * x[1];
        out[1] = x[1].sin() + x[2] * x[2];
    }

    #[test]
    fn correct_jacobian_passes() {
        let x = [0.5, 1.5, -2.0];
        let s = [(0, 0), (0, 1), (1, 1), (1, 2)];
        let rep = check_jacobian(
            &x,
            2,
            g,
            &s,
            |x, v| {
                v[0] = x[1];
                v[1] = x[0];
                v[2] = x[1].cos();
                v[3] = 2.0 * x[2];
            },
            &CheckOptions::default(),
        );
        assert!(rep.passed(), "{rep}");
        assert_eq!(rep.compared, 4);
    }

    /// `exp(k x)` with a large `k`: the plain central difference at the default step is off by
    /// `k^2 h^2 / 6` relative (about 2e-4 here), the Richardson refinement is not; a derivative
    /// wrong by 1e-3 relative is still caught.
    #[test]
    fn curvature_is_refined_and_wrong_derivatives_still_fail() {
        let k = 40000.0;
        let x = [1e-4];
        let f = |x: &[f64]| (k * x[0]).exp();
        let plain = (f(&[x[0] + 1e-6]) - f(&[x[0] - 1e-6])) / 2e-6;
        let exact = k * f(&x);
        assert!(
            (plain - exact).abs() > 1e-4 * exact,
            "the case must need refining"
        );
        let ok = check_gradient(
            &x,
            f,
            |x, g| g[0] = k * (k * x[0]).exp(),
            &CheckOptions::default(),
        );
        assert!(ok.passed(), "{ok}");
        let wrong = check_gradient(
            &x,
            f,
            |x, g| g[0] = 1.001 * k * (k * x[0]).exp(),
            &CheckOptions::default(),
        );
        assert!(!wrong.passed(), "{wrong}");
    }

    #[test]
    fn wrong_entry_and_missing_entry_are_caught() {
        let x = [0.5, 1.5, -2.0];
        let wrong = check_jacobian(
            &x,
            2,
            g,
            &[(0, 0), (0, 1), (1, 1), (1, 2)],
            |x, v| {
                v[0] = x[1];
                v[1] = x[0] + 0.1; // wrong
                v[2] = x[1].cos();
                v[3] = 2.0 * x[2];
            },
            &CheckOptions::default(),
        );
        assert!(!wrong.passed());
        assert_eq!(wrong.failure_count, 1);
        assert_eq!((wrong.failures[0].row, wrong.failures[0].col), (0, 1));

        let missing = check_jacobian(
            &x,
            2,
            g,
            &[(0, 0), (0, 1), (1, 1)],
            |x, v| {
                v[0] = x[1];
                v[1] = x[0];
                v[2] = x[1].cos();
            },
            &CheckOptions::default(),
        );
        assert!(!missing.passed());
        assert_eq!(missing.missing.len(), 1);
        assert_eq!((missing.missing[0].row, missing.missing[0].col), (1, 2));
    }
}

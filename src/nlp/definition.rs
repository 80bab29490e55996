//! An [`NlpProblem`]'s sizes, bounds, starting point and sparsity structures, read once and
//! checked before anything reaches `CreateIpoptProblem` (which answers a bad definition with a
//! bare NULL, and reads out of range on a bad structure).

use std::os::raw::c_int;

use crate::nlp::error::{BoundKind, ProblemError};
use crate::nlp::problem::NlpProblem;

/// A problem definition that passed every check of [`ProblemError`].
pub(crate) struct Definition {
    pub(crate) n: c_int,
    pub(crate) m: c_int,
    pub(crate) x_l: Vec<f64>,
    pub(crate) x_u: Vec<f64>,
    pub(crate) g_l: Vec<f64>,
    pub(crate) g_u: Vec<f64>,
    pub(crate) x: Vec<f64>,
    pub(crate) jacobian_structure: Vec<(c_int, c_int)>,
    /// `None` when the problem gives no Hessian (limited-memory quasi-Newton).
    pub(crate) hessian_structure: Option<Vec<(c_int, c_int)>>,
}

fn index(what: &'static str, count: usize) -> Result<c_int, ProblemError> {
    c_int::try_from(count).map_err(|_| ProblemError::TooLarge { what, count })
}

fn check_bounds(kind: BoundKind, lower: &[f64], upper: &[f64]) -> Result<(), ProblemError> {
    for (index, (&l, &u)) in lower.iter().zip(upper).enumerate() {
        // -inf / +inf mean "no bound"; +inf below or -inf above bounds nothing Ipopt can meet.
        if l.is_nan() || l == f64::INFINITY {
            return Err(ProblemError::NonFiniteBound {
                kind,
                index,
                lower: true,
                value: l,
            });
        }
        if u.is_nan() || u == f64::NEG_INFINITY {
            return Err(ProblemError::NonFiniteBound {
                kind,
                index,
                lower: false,
                value: u,
            });
        }
        if l > u {
            return Err(ProblemError::CrossedBounds {
                kind,
                index,
                lower: l,
                upper: u,
            });
        }
    }
    Ok(())
}

impl Definition {
    /// Reads `problem`'s definition and checks it.
    pub(crate) fn read<P: NlpProblem + ?Sized>(problem: &P) -> Result<Self, ProblemError> {
        let n = problem.num_variables();
        let m = problem.num_constraints();
        if n == 0 {
            return Err(ProblemError::NoVariables);
        }
        let n_c = index("variable count", n)?;
        let m_c = index("constraint count", m)?;
        let mut x_l = vec![0.0; n];
        let mut x_u = vec![0.0; n];
        problem.variable_bounds(&mut x_l, &mut x_u);
        check_bounds(BoundKind::Variable, &x_l, &x_u)?;
        let mut g_l = vec![0.0; m];
        let mut g_u = vec![0.0; m];
        problem.constraint_bounds(&mut g_l, &mut g_u);
        check_bounds(BoundKind::Constraint, &g_l, &g_u)?;
        let mut x = vec![0.0; n];
        problem.initial_point(&mut x);
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ProblemError::NonFiniteStart { index, value });
        }

        let jacobian = problem.jacobian_structure();
        if m > 0 && jacobian.is_empty() {
            return Err(ProblemError::EmptyJacobian { constraints: m });
        }
        index("Jacobian's entry count", jacobian.len())?;
        if let Some((entry, &(row, col))) = jacobian
            .iter()
            .enumerate()
            .find(|(_, &(r, c))| r >= m || c >= n)
        {
            return Err(ProblemError::JacobianEntryOutOfRange {
                entry,
                row,
                col,
                rows: m,
                cols: n,
            });
        }
        let hessian = problem.hessian_structure();
        if let Some(h) = &hessian {
            index("Hessian's entry count", h.len())?;
            if let Some((entry, &(row, col))) =
                h.iter().enumerate().find(|(_, &(r, c))| r >= n || c > r)
            {
                return Err(ProblemError::HessianEntryOutOfRange { entry, row, col, n });
            }
        }
        // Every index is below n or m, which fit a c_int: the casts are exact.
        let narrow = |s: Vec<(usize, usize)>| -> Vec<(c_int, c_int)> {
            s.into_iter()
                .map(|(r, c)| (r as c_int, c as c_int))
                .collect()
        };
        Ok(Self {
            n: n_c,
            m: m_c,
            x_l,
            x_u,
            g_l,
            g_u,
            x,
            jacobian_structure: narrow(jacobian),
            hessian_structure: hessian.map(narrow),
        })
    }

    /// The number of Jacobian entries (fits a `c_int`, checked in [`Definition::read`]).
    pub(crate) fn nele_jac(&self) -> c_int {
        self.jacobian_structure.len() as c_int
    }

    /// The number of Hessian entries, 0 without a Hessian.
    pub(crate) fn nele_hess(&self) -> c_int {
        self.hessian_structure
            .as_ref()
            .map_or(0, |h| h.len() as c_int)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nlp::EvalResult;

    /// A configurable problem: only the definition matters here.
    struct Shape {
        n: usize,
        m: usize,
        x_l: f64,
        x_u: f64,
        start: f64,
        jacobian: Vec<(usize, usize)>,
        hessian: Option<Vec<(usize, usize)>>,
    }

    impl NlpProblem for Shape {
        fn num_variables(&self) -> usize {
            self.n
        }
        fn num_constraints(&self) -> usize {
            self.m
        }
        fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
            l.fill(self.x_l);
            u.fill(self.x_u);
        }
        fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
            l.fill(0.0);
            u.fill(1.0);
        }
        fn initial_point(&self, x: &mut [f64]) {
            x.fill(self.start);
        }
        fn objective(&mut self, _: &[f64]) -> EvalResult<f64> {
            Ok(0.0)
        }
        fn gradient(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult<()> {
            Ok(())
        }
        fn constraints(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult<()> {
            Ok(())
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            self.jacobian.clone()
        }
        fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult<()> {
            Ok(())
        }
        fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
            self.hessian.clone()
        }
    }

    fn good() -> Shape {
        Shape {
            n: 2,
            m: 1,
            x_l: f64::NEG_INFINITY,
            x_u: 1.0,
            start: 0.5,
            jacobian: vec![(0, 0), (0, 1)],
            hessian: Some(vec![(0, 0), (1, 0), (1, 1)]),
        }
    }

    #[test]
    fn a_consistent_definition_is_read_with_its_counts() {
        let d = Definition::read(&good()).unwrap();
        assert_eq!((d.n, d.m, d.nele_jac(), d.nele_hess()), (2, 1, 2, 3));
        assert_eq!(d.jacobian_structure, vec![(0, 0), (0, 1)]);
    }

    #[test]
    fn each_inconsistency_is_its_own_error() {
        let err = |s: Shape| Definition::read(&s).err().unwrap();
        assert_eq!(err(Shape { n: 0, ..good() }), ProblemError::NoVariables);
        assert_eq!(
            err(Shape {
                jacobian: vec![],
                ..good()
            }),
            ProblemError::EmptyJacobian { constraints: 1 }
        );
        assert!(matches!(
            err(Shape {
                jacobian: vec![(0, 0), (0, 2)],
                ..good()
            }),
            ProblemError::JacobianEntryOutOfRange {
                entry: 1,
                col: 2,
                ..
            }
        ));
        assert!(matches!(
            err(Shape {
                hessian: Some(vec![(0, 1)]),
                ..good()
            }),
            ProblemError::HessianEntryOutOfRange { entry: 0, .. }
        ));
        assert!(matches!(
            err(Shape {
                x_l: f64::NAN,
                ..good()
            }),
            ProblemError::NonFiniteBound {
                kind: BoundKind::Variable,
                lower: true,
                ..
            }
        ));
        assert!(matches!(
            err(Shape {
                x_u: f64::NEG_INFINITY,
                ..good()
            }),
            ProblemError::NonFiniteBound { lower: false, .. }
        ));
        assert!(matches!(
            err(Shape { x_l: 2.0, ..good() }),
            ProblemError::CrossedBounds { index: 0, .. }
        ));
        assert!(matches!(
            err(Shape {
                start: f64::INFINITY,
                ..good()
            }),
            ProblemError::NonFiniteStart { index: 0, .. }
        ));
    }
}

//! The KKT residuals of an NLP at a reported point (the `residuals` of a solution file),
//! recomputed from the problem's own callbacks, in the NLP's unscaled units.
//!
//! With Ipopt's sign convention (Lagrangian `f + lambda' g - z_L'(x - x_L) + z_U'(x - x_U)`,
//! `z_L, z_U >= 0`; `lambda_i > 0` on an upper bound of `g_i`, `< 0` on a lower one):
//! - `primal`: the largest violation of a constraint or variable bound,
//!   `max(g_L - g, g - g_U, x_L - x, x - x_U, 0)`;
//! - `dual`: `|grad f + J' lambda - z_L + z_U|_inf`;
//! - `complementarity`: the largest product of a multiplier and its slack: `z_L (x - x_L)`,
//!   `z_U (x_U - x)`, `lambda+ (g_U - g)`, `lambda- (g - g_L)` (an infinite bound contributes
//!   the multiplier itself, which should be 0 there).
//!
//! The dual and complementarity residuals need the multipliers of the point: they are known
//! for Ipopt's last iterate only. For any other point (a cheaper feasible point evaluated on
//! the way) they are `null` and `note` says why ([`Residuals::primal_only`]).

use serde::{Deserialize, Serialize};

use crate::nlp::problem::NlpProblem;

/// Primal, dual and complementarity residuals at a reported point (module docs).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Residuals {
    /// The largest constraint or bound violation; `null` when the constraints could not be
    /// evaluated.
    pub primal: Option<f64>,
    /// The largest entry of the Lagrangian's gradient; `null` with a `note` when unknown.
    pub dual: Option<f64>,
    /// The largest multiplier-slack product; `null` with a `note` when unknown.
    pub complementarity: Option<f64>,
    /// Why a residual is `null`, when one is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// Ipopt's multipliers of a point: of the constraints, the lower and the upper bounds.
#[derive(Debug, Clone, Copy)]
pub struct Multipliers<'a> {
    /// `lambda`, one per constraint.
    pub lambda: &'a [f64],
    /// `z_L`, one per variable.
    pub z_lower: &'a [f64],
    /// `z_U`, one per variable.
    pub z_upper: &'a [f64],
}

impl Residuals {
    /// All three residuals of `problem` at `x` with Ipopt's multipliers of that point.
    pub(crate) fn kkt<P: NlpProblem + ?Sized>(
        problem: &mut P,
        x: &[f64],
        m: Multipliers<'_>,
    ) -> Self {
        let mut r = Self::primal_only(problem, x, "");
        r.note = None;
        let (n, rows) = (problem.num_variables(), problem.num_constraints());
        if m.lambda.len() != rows || m.z_lower.len() != n || m.z_upper.len() != n {
            r.note = Some("the multipliers do not fit the problem".to_owned());
            return r;
        }
        let mut grad = vec![0.0; n];
        let structure = problem.jacobian_structure();
        let mut values = vec![0.0; structure.len()];
        let evaluated = problem.gradient(x, &mut grad).is_ok()
            && problem.jacobian_values(x, &mut values).is_ok();
        if evaluated {
            for (&(row, col), v) in structure.iter().zip(&values) {
                grad[col] += v * m.lambda[row];
            }
            let dual = grad
                .iter()
                .zip(m.z_lower.iter().zip(m.z_upper))
                .map(|(g, (zl, zu))| (g - zl + zu).abs())
                .fold(0.0, f64::max);
            r.dual = Some(dual);
        } else {
            r.note = Some("the gradient could not be evaluated at the reported point".to_owned());
        }
        let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
        problem.variable_bounds(&mut xl, &mut xu);
        let (mut gl, mut gu) = (vec![0.0; rows], vec![0.0; rows]);
        problem.constraint_bounds(&mut gl, &mut gu);
        let mut g = vec![0.0; rows];
        let mut compl: f64 = 0.0;
        let product = |mult: f64, slack: f64| {
            if mult <= 0.0 {
                0.0
            } else if slack.is_finite() {
                mult * slack.max(0.0)
            } else {
                mult
            }
        };
        for j in 0..n {
            compl = compl
                .max(product(m.z_lower[j], x[j] - xl[j]))
                .max(product(m.z_upper[j], xu[j] - x[j]));
        }
        if problem.constraints(x, &mut g).is_ok() {
            for i in 0..rows {
                if gl[i] == gu[i] {
                    continue;
                }
                compl = compl
                    .max(product(m.lambda[i], gu[i] - g[i]))
                    .max(product(-m.lambda[i], g[i] - gl[i]));
            }
            r.complementarity = Some(compl);
        }
        if r.dual.is_some_and(|d| !d.is_finite())
            || r.complementarity.is_some_and(|c| !c.is_finite())
        {
            r.dual = r.dual.filter(|d| d.is_finite());
            r.complementarity = r.complementarity.filter(|c| c.is_finite());
            r.note = Some("a residual overflowed at the reported point".to_owned());
        }
        r
    }

    /// The primal residual of `problem` at `x`; dual and complementarity `null` for `why`.
    pub fn primal_only<P: NlpProblem + ?Sized>(problem: &mut P, x: &[f64], why: &str) -> Self {
        let (n, rows) = (problem.num_variables(), problem.num_constraints());
        let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
        problem.variable_bounds(&mut xl, &mut xu);
        let (mut gl, mut gu) = (vec![0.0; rows], vec![0.0; rows]);
        problem.constraint_bounds(&mut gl, &mut gu);
        let mut g = vec![0.0; rows];
        let primal = problem.constraints(x, &mut g).is_ok().then(|| {
            let rows = g
                .iter()
                .zip(gl.iter().zip(&gu))
                .map(|(g, (l, u))| (l - g).max(g - u));
            let bounds = x
                .iter()
                .zip(xl.iter().zip(&xu))
                .map(|(x, (l, u))| (l - x).max(x - u));
            rows.chain(bounds).fold(0.0, f64::max)
        });
        Self {
            primal: primal.filter(|p| p.is_finite()),
            dual: None,
            complementarity: None,
            note: Some(why.to_owned()),
        }
    }

    /// No point was evaluated: every residual `null`, for `why`.
    pub fn unknown(why: impl Into<String>) -> Self {
        Self {
            note: Some(why.into()),
            ..Self::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nlp::EvalResult;

    /// min (x - 3)^2 s.t. x <= 1 (as a constraint row), x >= 0.
    struct Capped;
    impl NlpProblem for Capped {
        fn num_variables(&self) -> usize {
            1
        }
        fn num_constraints(&self) -> usize {
            1
        }
        fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
            l[0] = 0.0;
            u[0] = f64::INFINITY;
        }
        fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
            l[0] = f64::NEG_INFINITY;
            u[0] = 1.0;
        }
        fn initial_point(&self, x: &mut [f64]) {
            x[0] = 0.5;
        }
        fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
            Ok((x[0] - 3.0).powi(2))
        }
        fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
            g[0] = 2.0 * (x[0] - 3.0);
            Ok(())
        }
        fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
            g[0] = x[0];
            Ok(())
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0)]
        }
        fn jacobian_values(&mut self, _: &[f64], v: &mut [f64]) -> EvalResult<()> {
            v[0] = 1.0;
            Ok(())
        }
    }

    #[test]
    fn the_kkt_point_has_zero_residuals_and_a_perturbed_one_does_not() {
        // At x = 1: grad f = -4, so lambda = 4 on the upper bound of g.
        let m = Multipliers {
            lambda: &[4.0],
            z_lower: &[0.0],
            z_upper: &[0.0],
        };
        let r = Residuals::kkt(&mut Capped, &[1.0], m);
        assert_eq!(r.primal, Some(0.0));
        assert_eq!(r.dual, Some(0.0));
        assert_eq!(r.complementarity, Some(0.0));
        assert_eq!(r.note, None);
        let r = Residuals::kkt(&mut Capped, &[1.5], m);
        assert_eq!(r.primal, Some(0.5));
        assert!((r.dual.unwrap() - 1.0).abs() < 1e-12);
        let r = Residuals::kkt(&mut Capped, &[0.5], m);
        assert!((r.complementarity.unwrap() - 2.0).abs() < 1e-12);
        let r = Residuals::primal_only(&mut Capped, &[2.0], "not the last iterate");
        assert_eq!((r.primal, r.dual), (Some(1.0), None));
        assert_eq!(r.note.as_deref(), Some("not the last iterate"));
    }
}

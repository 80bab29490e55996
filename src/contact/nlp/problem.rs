//! [`ContactNlp`] as Ipopt sees it: bounds, the start, and the callbacks, each reading the
//! evaluation cache of [`ContactNlp::evaluate`].

use super::ContactNlp;
use crate::contact::costs::{CostContext, StateGradient};
use crate::nlp::{EvalFailure, EvalResult, NlpProblem};

impl NlpProblem for ContactNlp<'_> {
    fn num_variables(&self) -> usize {
        self.n_layout + self.n_epi
    }

    fn num_constraints(&self) -> usize {
        self.constraints.len()
    }

    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
        lower[self.n_layout..].fill(0.0);
    }

    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.constraints.bounds(lower, upper);
    }

    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x0);
    }

    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        self.evaluate(x)?;
        Ok(self.cost_at(None))
    }

    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult<()> {
        self.evaluate(x)?;
        self.grad_z.fill(0.0);
        let n_t = self.problem.num_intervals();
        {
            let ctx = CostContext::new(self.problem, self.layout.state(), &self.constraints);
            for (w, t) in &self.costs {
                t.gradient(&ctx, &mut StateGradient::new(&mut self.grad_z, n_t, *w));
            }
            for (w, t) in &self.extra {
                t.gradient(&ctx, &mut StateGradient::new(&mut self.grad_z, n_t, *w));
            }
        }
        let (gl, ge) = grad.split_at_mut(self.n_layout);
        self.layout.pullback(&self.grad_z, gl);
        ge.fill(-self.epi_weight);
        Ok(())
    }

    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        self.evaluate(x)?;
        g.copy_from_slice(&self.constraints.values);
        Ok(())
    }

    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = Vec::with_capacity(self.cols.len());
        for r in 0..self.constraints.len() {
            for &c in &self.cols[self.row_start[r]..self.row_start[r + 1]] {
                s.push((r, c));
            }
        }
        s
    }

    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult<()> {
        self.evaluate(x)?;
        for r in 0..self.constraints.len() {
            let (a, b) = (self.row_start[r], self.row_start[r + 1]);
            let cols = &self.cols[a..b];
            for &c in cols {
                self.row_buf[c] = 0.0;
            }
            let layout = &self.layout;
            let buf = &mut self.row_buf;
            let p = &self.constraints.partials[r];
            p.for_each(|z, v| layout.add_z(z, v, buf));
            if let Some(ki) = p.epi {
                buf[self.n_layout + ki] = -1.0;
            }
            for (out, &c) in values[a..b].iter_mut().zip(cols) {
                *out = self.row_buf[c];
            }
        }
        Ok(())
    }

    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.hessian.as_ref().map(|h| h.structure())
    }

    fn hessian_values(
        &mut self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> EvalResult<()> {
        self.evaluate(x)?;
        let Some(h) = self.hessian.as_ref() else {
            return Err(EvalFailure::new("this problem provides no Hessian"));
        };
        h.values(
            &self.constraints,
            self.layout.state(),
            sigma,
            lambda,
            values,
        );
        Ok(())
    }
}

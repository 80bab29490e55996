//! The grasp-metric part of the cost of Problem (3.4), Eq. (3.4a): every object's QP
//! workspaces solved at `x`, the metrics summed and their envelope gradients placed, cached
//! per `x` (`GraspNlp::eval_cost`).

use std::time::Instant;

use super::points::contact_points;
use super::GraspNlp;
use crate::grasp::cost::CostContext;
use crate::nlp::{EvalFailure, EvalResult};

impl GraspNlp<'_> {
    pub(super) fn eval_cost(&mut self, x: &[f64]) -> EvalResult<f64> {
        if self.cost_x.as_slice() == x {
            return self.cost_value.clone();
        }
        self.cost_x.clear();
        self.cost_x.extend_from_slice(x);
        // Keyed to `x` before computing: if the computation panics, the cache says so.
        self.cost_value = Err(EvalFailure::new("the evaluation did not finish"));
        self.cost_value = self.compute_cost(x);
        self.cost_value.clone()
    }

    fn compute_cost(&mut self, x: &[f64]) -> EvalResult<f64> {
        self.stats.cost_evaluations += 1;
        self.cost_grad.fill(0.0);
        let clock = Instant::now();
        // The object whose QP failed at the last failed evaluation is solved first: a trial
        // point the line search rejects for an infeasible grasp (Sec. 3.4) usually fails at
        // the same object again, and then no other object's QP is solved for nothing. The
        // order changes no number: each object writes only its own gradient entries, and
        // the metrics are summed in object order below.
        let first = self.first_object;
        let rest = (0..self.qps.len()).filter(|&k| k != first);
        for k in std::iter::once(first).chain(rest) {
            if let Err(e) = self.object_cost(k, x) {
                self.first_object = k;
                self.stats.failed_cost_evaluations += 1;
                return Err(e);
            }
        }
        // Eq. (3.4a): the sum over objects (and torque directions) in object order.
        let mut total = 0.0;
        for v in self.metrics.iter().flatten() {
            total += v;
        }
        self.stats.qp_seconds += clock.elapsed().as_secs_f64();
        if !self.terms.is_empty() {
            contact_points(self.problem, &self.layout, x, &mut self.points);
            let ctx = CostContext {
                x,
                layout: &self.layout,
                points: &self.points,
                objects: self.problem.objects.len(),
            };
            let w = self.problem.cost_weight;
            let g = &mut self.term_grad;
            g.fill(0.0);
            for term in &self.terms {
                total += w * term.value(&ctx);
                term.add_gradient(&ctx, g);
            }
            for (a, b) in self.cost_grad.iter_mut().zip(g.iter()) {
                *a += w * b;
            }
        }
        Ok(total)
    }

    /// Solves object `k`'s QP workspaces at `x`, stores their metrics in `metrics[k]` and adds
    /// their gradients to `cost_grad` (only object `k`'s entries: `theta_E[k]` and its `t`).
    fn object_cost(&mut self, k: usize, x: &[f64]) -> EvalResult<()> {
        let theta = x[self.layout.theta(k)] - self.problem.objects[k].pose.theta;
        let nc = self.layout.contacts(k);
        let t0 = self.layout.t(k, 0);
        for (w, qp) in self.qps[k].iter_mut().enumerate() {
            let grad = &mut self.qp_grad[..nc + 1];
            let t = &x[t0..t0 + nc];
            let v = match &self.held {
                None => qp.metric_and_gradient(theta, t, grad),
                Some(held) => qp
                    .solve_fixed(theta, t, &held[k][w])
                    .and_then(|s| qp.gradient(grad).map(|()| s.metric)),
            }
            .map_err(|e| EvalFailure::new(format!("grasp QP of object {k}: {e}")))?;
            if v > self.max_metric {
                return Err(EvalFailure::new(format!(
                    "grasp metric of object {k} is {v:e}, above the cap"
                )));
            }
            self.metrics[k][w] = v;
            // d/dtheta_E = d/dtheta (theta = theta_E - theta_O), Eq. (3.4a).
            self.cost_grad[self.layout.theta(k)] += grad[0];
            for i in 0..nc {
                self.cost_grad[t0 + i] += grad[1 + i];
            }
        }
        Ok(())
    }
}

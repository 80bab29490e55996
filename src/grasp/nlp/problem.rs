//! Problem (3.4) as Ipopt sees it ([`NlpProblem`] for [`GraspNlp`]): the variable bounds of
//! (3.4), the rows (non-penetration (3.3)/(3.4b) in the split form of [`super::nonpen`],
//! own-edge visibility, own-object occlusion) and their sparse Jacobian.

use super::points::POSE_VARS;
use super::GraspNlp;
use crate::nlp::{EvalResult, NlpProblem};

impl NlpProblem for GraspNlp<'_> {
    fn num_variables(&self) -> usize {
        self.layout.len()
    }

    /// `m` non-penetration rows (one per contact, or `K - 1` per contact with
    /// [`super::GraspSettings::member_rows`]), `m` own-edge visibility rows, then `m` own-object
    /// occlusion rows (see [`super::nonpen`]); while active sets are held with the validity
    /// rows on, those after them (`super::validity`).
    fn num_constraints(&self) -> usize {
        self.con_g.len() + 2 * self.own_g.len() + self.valid_g.len()
    }

    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
        // 0 <= t <= 1 of (3.4), tightened to [f, 1 - f] by the problem's edge margin f.
        let (t_lo, t_hi) = self.problem.t_bounds();
        for k in 0..self.layout.objects() {
            lower[self.layout.gamma(k)] = 0.0;
            for i in 0..self.layout.contacts(k) {
                lower[self.layout.t(k, i)] = t_lo;
                upper[self.layout.t(k, i)] = t_hi;
            }
        }
        if self.fix_gauge {
            for v in self.fixed() {
                lower[v] = self.start[v];
                upper[v] = self.start[v];
            }
        }
    }

    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        // phi >= 0 and visibility >= 0.
        lower.fill(0.0);
        upper.fill(f64::INFINITY);
    }

    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.start);
    }

    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        let value = self.eval_cost(x);
        self.record_if_best(x);
        value
    }

    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult<()> {
        self.eval_cost(x)?;
        grad.copy_from_slice(&self.cost_grad);
        Ok(())
    }

    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        self.eval_constraints(x)?;
        let rows = self.con_g.len();
        g[..rows].copy_from_slice(&self.con_g);
        for (r, (vis, _)) in self.visibility(x).enumerate() {
            g[rows + r] = vis;
        }
        let m = self.own_g.len();
        g[rows + m..rows + 2 * m].copy_from_slice(&self.own_g);
        g[rows + 2 * m..].copy_from_slice(&self.valid_g);
        self.record_if_best(x);
        Ok(())
    }

    /// Row of contact `(k, i)` (each of its rows with member rows): the four configuration
    /// variables of every object (the closest swept feature may belong to any object), then
    /// `t_i[k]`.
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = Vec::with_capacity(self.con_rows.len());
        let mut r = 0;
        for k in 0..self.layout.objects() {
            for i in 0..self.layout.contacts(k) {
                let contact = r / self.rows_per_contact;
                for _ in 0..self.rows_per_contact {
                    for m in 0..self.layout.objects() {
                        for c in 0..POSE_VARS {
                            s.push((r, self.layout.pose(m) + c));
                        }
                    }
                    s.push((r, self.layout.t(k, i)));
                    for &g in &self.opposite[contact] {
                        s.push((r, self.t_of_global[g]));
                    }
                    r += 1;
                }
            }
        }
        for k in 0..self.layout.objects() {
            for _ in 0..self.layout.contacts(k) {
                s.push((r, self.layout.theta(k)));
                r += 1;
            }
        }
        for k in 0..self.layout.objects() {
            for i in 0..self.layout.contacts(k) {
                for c in 0..POSE_VARS {
                    s.push((r, self.layout.pose(k) + c));
                }
                s.push((r, self.layout.t(k, i)));
                r += 1;
            }
        }
        self.validity_structure(r, &mut s);
        s
    }

    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult<()> {
        self.eval_constraints(x)?;
        let n = self.con_rows.len();
        values[..n].copy_from_slice(&self.con_rows);
        let m = self.own_g.len();
        for (r, (_, d)) in self.visibility(x).enumerate() {
            values[n + r] = d;
        }
        values[n + m..n + 6 * m].copy_from_slice(&self.own_rows);
        values[n + 6 * m..].copy_from_slice(&self.valid_rows);
        Ok(())
    }
}

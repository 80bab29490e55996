//! The held problem's validity rows ([`GraspNlp::set_held_validity`]): while the QPs' active
//! sets are held ([`GraspNlp::hold_active_sets`]), one row per friction-cone row (3.1f) of
//! every QP, `>= 0` where the held system is the QP's own solution (the held rows' multipliers,
//! the left-out rows' slacks: [`crate::grasp::qp::GraspQp::held_conditions`]), so that Ipopt
//! cannot leave the region where the held metric equals `J_G*` of Problem (3.1)/(3.5).

use super::GraspNlp;
use crate::nlp::{EvalFailure, EvalResult};

impl GraspNlp<'_> {
    /// With `on`, the held problem carries the validity rows (module docs), after the rows of
    /// Problem (3.4); they exist only while active sets are held. For the next solve: Ipopt
    /// reads the row count anew. The cached constraint evaluation is forgotten.
    pub fn set_held_validity(&mut self, on: bool) {
        self.held_validity = on;
        let at = self.start.clone();
        self.resize_validity(&at);
    }

    /// Sizes the validity rows for the current held state and takes each QP's own solution
    /// at `at` as the reference of its held system
    /// ([`crate::grasp::qp::GraspQp::held_conditions`]; none where the QP fails there).
    pub(super) fn resize_validity(&mut self, at: &[f64]) {
        self.held_reference = (0..self.qps.len())
            .map(|k| {
                let theta = at[self.layout.theta(k)] - self.problem.objects[k].pose.theta;
                let t0 = self.layout.t(k, 0);
                let t = &at[t0..t0 + self.layout.contacts(k)];
                let held = self.held.is_some();
                self.qps[k]
                    .iter_mut()
                    .map(|qp| {
                        (held && qp.solve(theta, t).is_ok())
                            .then(|| qp.primal_dual())
                            .flatten()
                    })
                    .collect()
            })
            .collect();
        let rows = self.validity_rows();
        let width: usize = self
            .qps
            .iter()
            .enumerate()
            .map(|(k, q)| {
                q.iter().map(|qp| qp.cone_rows()).sum::<usize>() * (self.layout.contacts(k) + 1)
            })
            .sum();
        self.valid_g = vec![0.0; rows];
        self.valid_rows = vec![0.0; if rows > 0 { width } else { 0 }];
        self.con_x.clear();
    }

    /// The number of validity rows now: every QP's cone rows while active sets are held with
    /// the validity rows on, else 0.
    pub fn validity_rows(&self) -> usize {
        if self.held.is_some() && self.held_validity {
            self.qps.iter().flatten().map(|qp| qp.cone_rows()).sum()
        } else {
            0
        }
    }

    /// For each validity row (in row order): its object, QP workspace and cone row.
    pub fn validity_row_owners(&self) -> Vec<(usize, usize, usize)> {
        let mut out = Vec::with_capacity(self.valid_g.len());
        for (k, q) in self.qps.iter().enumerate() {
            for (w, qp) in q.iter().enumerate() {
                out.extend((0..qp.cone_rows()).map(|i| (k, w, i)));
            }
        }
        out
    }

    /// Evaluates the validity rows and their Jacobian at `x` (no-op without them).
    pub(super) fn compute_validity(&mut self, x: &[f64]) -> EvalResult<()> {
        let Some(held) = self.held.as_ref().filter(|_| self.held_validity) else {
            return Ok(());
        };
        let (mut row, mut at) = (0, 0);
        for k in 0..self.qps.len() {
            let theta = x[self.layout.theta(k)] - self.problem.objects[k].pose.theta;
            let nc = self.layout.contacts(k);
            let t0 = self.layout.t(k, 0);
            let t = &x[t0..t0 + nc];
            for (w, qp) in self.qps[k].iter_mut().enumerate() {
                let m = qp.cone_rows();
                let width = m * (nc + 1);
                let reference = self.held_reference[k][w].as_deref();
                qp.held_conditions(
                    theta,
                    t,
                    &held[k][w],
                    reference,
                    &mut self.valid_g[row..row + m],
                    &mut self.valid_rows[at..at + width],
                )
                .map_err(|e| EvalFailure::new(format!("held QP of object {k}: {e}")))?;
                row += m;
                at += width;
            }
        }
        Ok(())
    }

    /// The Jacobian structure of the validity rows, numbered from `first`: per row, `theta_E`
    /// of its object, then the object's `t` (d/dtheta_E = d/dtheta, Eq. (3.4a)).
    pub(super) fn validity_structure(&self, first: usize, s: &mut Vec<(usize, usize)>) {
        if self.validity_rows() == 0 {
            return;
        }
        let mut r = first;
        for (k, q) in self.qps.iter().enumerate() {
            for qp in q {
                for _ in 0..qp.cone_rows() {
                    s.push((r, self.layout.theta(k)));
                    for i in 0..self.layout.contacts(k) {
                        s.push((r, self.layout.t(k, i)));
                    }
                    r += 1;
                }
            }
        }
    }
}

impl GraspNlp<'_> {
    /// The validity rows that bind at `x` with Ipopt's multipliers `lambda` of every row (the
    /// validity rows last): those whose multiplier times the largest entry of their gradient
    /// exceeds `tolerance`, as `(object, workspace, cone row)`. Without validity rows, none.
    ///
    /// # Errors
    /// The constraint evaluation's failure at `x`.
    pub fn binding_validity_rows(
        &mut self,
        x: &[f64],
        lambda: &[f64],
        tolerance: f64,
    ) -> EvalResult<Vec<(usize, usize, usize)>> {
        let rows = self.validity_rows();
        if rows == 0 {
            return Ok(Vec::new());
        }
        self.eval_constraints(x)?;
        let lambda = &lambda[lambda.len() - rows..];
        let owners = self.validity_row_owners();
        let mut out = Vec::new();
        let mut at = 0;
        for (r, &(k, _, _)) in owners.iter().enumerate() {
            let width = self.layout.contacts(k) + 1;
            let largest = self.valid_rows[at..at + width]
                .iter()
                .fold(0.0_f64, |m, v| m.max(v.abs()));
            at += width;
            if (lambda[r].abs() * largest).is_nan() || lambda[r].abs() * largest > tolerance {
                out.push(owners[r]);
            }
        }
        Ok(out)
    }
}

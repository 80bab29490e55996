//! Where the held system describes the QP: the conditions of `fixed`'s module docs as smooth
//! functions of `(theta, t)`, with their Jacobian by the implicit-function derivative of the
//! held KKT system.
//!
//! One condition per friction-cone row (3.1f), in row order: for a held (active) row its
//! multiplier `z_i(theta, t) >= 0`, for a left-out row its slack
//! `s_i(theta, t) = b_i - A_i(theta, t) x(theta, t) >= 0`. Where all of them hold the held
//! solution is the QP's own solution (convexity), so the held metric is `J_G*`.
//!
//! With `K = [P A_E'; A_E 0]`, `r = [0; b_E]`, `K^+` the pseudo-inverse with `fixed`'s cutoff
//! and `N = I - K^+ K` the projector onto `K`'s null space, the held solution is
//! `y = K^+ r + N y_ref`: where `K` is regular, `K^{-1} r`; where it is singular (tangential
//! forces statically indeterminate, e.g. two contacts on each of two parallel faces) the forces
//! and multipliers are not unique, and the solution taken is the one nearest to a reference
//! `y_ref`, the QP's own solution where the active set was held (so that at that point the
//! conditions are those of the QP's solution: the minimum-norm one may leave a friction cone
//! where the QP's does not). Only `A` depends on the parameters
//! (`Layout::parameter_derivative`), so with `dK` the derivative of `K` along a parameter, `K`
//! symmetric and its rank constant, `y_0 = K^+ r`,
//!
//! ```text
//! d(K^+) r = -K^+ dK y_0 + K^+ K^+ dK (r - K y_0) + N dK K^+ y_0
//! dN y_ref = -(N dK K^+ + K^+ dK N) y_ref
//! dy       = d(K^+) r + dN y_ref
//! ```
//!
//! (`-K^{-1} dK y` where `K` is regular). Then `dz_i` is an entry of `dy` and
//! `ds_i = -dA_i x - A_i dx`.

use nalgebra::{DMatrix, DVector};

use super::fixed::HELD_CUTOFF;
use super::{GraspQp, QpError};

impl GraspQp {
    /// The number of friction-cone rows (3.1f) (the non-negative cone): one validity condition
    /// each ([`GraspQp::held_conditions`]).
    pub fn cone_rows(&self) -> usize {
        self.layout.m_in
    }

    /// The primal solution `[r, q, c]` and the multipliers of every row of the last solve of
    /// the QP itself ([`GraspQp::solve`]), one vector: the reference of
    /// [`GraspQp::held_conditions`]. `None` before a successful solve or when the last one
    /// held an active set.
    pub fn primal_dual(&self) -> Option<Vec<f64>> {
        (self.solved && !self.last_fixed).then(|| [self.x.as_slice(), &self.z].concat())
    }

    /// The validity conditions of the held system at `(theta, t)` with the cone rows in
    /// `active` held (module docs), one per cone row into `g`, and their Jacobian with respect
    /// to `[theta, t_0, ..., t_{N-1}]` row by row into `jac` (`cone_rows * (1 + N)` entries).
    /// `reference` ([`GraspQp::primal_dual`], or `None` for zero) picks the solution where the
    /// held system is singular.
    /// The workspace's stored solution is left unsolved (the next [`GraspQp::solve`] solves).
    ///
    /// # Errors
    /// As [`GraspQp::solve_fixed`]; also [`QpError::WrongContactCount`] for wrong `g`, `jac`
    /// lengths.
    pub fn held_conditions(
        &mut self,
        theta: f64,
        t: &[f64],
        active: &[bool],
        reference: Option<&[f64]>,
        g: &mut [f64],
        jac: &mut [f64],
    ) -> Result<(), QpError> {
        let n = self.contacts.len();
        let m_in = self.layout.m_in;
        if t.len() != n || active.len() != m_in || g.len() != m_in || jac.len() != m_in * (n + 1) {
            return Err(QpError::WrongContactCount {
                expected: n,
                got: t.len(),
            });
        }
        // `held_system` checks that the parameters are finite.
        let system = self.held_system(theta, t, active)?;
        // The stored solution no longer describes the values of `A`.
        self.solved = false;
        let (nv, m_eq) = (self.layout.n_variables(), self.layout.m_eq);
        let rows = self.layout.n_rows();
        let k = &system.kkt;
        let svd = k.clone().svd(true, true);
        let cutoff = HELD_CUTOFF * svd.singular_values.max();
        let k_plus = svd
            .pseudo_inverse(cutoff)
            .map_err(|e| QpError::SolverFailed(format!("held active set: {e}")))?;
        let y0 = &k_plus * &system.rhs;
        let dim = k.nrows();
        let null_projector = DMatrix::<f64>::identity(dim, dim) - &k_plus * k;
        let mut y_ref = DVector::<f64>::zeros(dim);
        if let Some(r) = reference.filter(|r| r.len() == nv + rows) {
            y_ref.rows_mut(0, nv).copy_from_slice(&r[..nv]);
            for (j, &row) in system.held.iter().enumerate() {
                y_ref[nv + j] = r[nv + row];
            }
        }
        let y = &y0 + &null_projector * &y_ref;
        if y.iter().any(|v| !v.is_finite()) {
            return Err(QpError::SolverFailed(
                "held active set: no finite solution".into(),
            ));
        }
        let residual = &system.rhs - k * &y0;
        let k_plus_y0 = &k_plus * &y0;
        let k_plus_ref = &k_plus * &y_ref;
        let null_ref = &null_projector * &y_ref;
        let x = y.rows(0, nv).into_owned();
        let ax = &system.a * &x;
        // Position of each held row in `y`'s multiplier part.
        let mut position = vec![None; rows];
        for (j, &row) in system.held.iter().enumerate() {
            position[row] = Some(nv + j);
        }
        for (i, gi) in g.iter_mut().enumerate() {
            let row = m_eq + i;
            *gi = match position[row] {
                Some(p) => y[p],
                None => self.b[row] - ax[row],
            };
        }
        let mut d_values = vec![0.0; self.layout.values.len()];
        let width = n + 1;
        for j in 0..width {
            self.layout
                .parameter_derivative(&self.contacts, self.axis, j, &mut d_values);
            let d_a = self.dense(&d_values, rows);
            let mut d_k = DMatrix::<f64>::zeros(dim, dim);
            for (h, &row) in system.held.iter().enumerate() {
                for col in 0..nv {
                    d_k[(nv + h, col)] = d_a[(row, col)];
                    d_k[(col, nv + h)] = d_a[(row, col)];
                }
            }
            let dy: DVector<f64> = -(&k_plus * (&d_k * &y0))
                + &k_plus * (&k_plus * (&d_k * &residual))
                + &null_projector * (&d_k * &k_plus_y0)
                - &null_projector * (&d_k * &k_plus_ref)
                - &k_plus * (&d_k * &null_ref);
            let dx = dy.rows(0, nv);
            let d_ax = &d_a * &x + &system.a * dx;
            for i in 0..m_in {
                let row = m_eq + i;
                jac[i * width + j] = match position[row] {
                    Some(p) => dy[p],
                    None => -d_ax[row],
                };
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::geometry::Polygon;
    use crate::grasp::problem::{EdgeContact, GraspObject, Jaw};
    use crate::grasp::qp::{GraspQp, Preload, QpSettings};
    use nalgebra::Point2;

    /// A hexagon held by two contacts per jaw on two parallel faces (singular held system when
    /// no cone is active) or on faces at an angle.
    fn hexagon(edges: [(usize, f64, Jaw); 4]) -> GraspObject {
        let v: Vec<Point2<f64>> = (0..6)
            .map(|k| {
                let a = std::f64::consts::PI / 3.0 * k as f64 + 0.1;
                Point2::new(1.3 * a.cos() + 0.2, a.sin())
            })
            .collect();
        GraspObject {
            polygon: Polygon::new(v.clone()).unwrap(),
            vertices_as_written: v,
            contacts: edges
                .iter()
                .map(|&(edge, t, jaw)| EdgeContact { edge, t, jaw })
                .collect(),
        }
    }

    /// Central differences of the conditions agree with their Jacobian, with the active set
    /// of the QP at the point held and with one cone row's activity flipped (where some
    /// condition is negative: the Jacobian holds there too). Held sets far from the QP's own
    /// (e.g. every cone row left out) can make the held system change its rank along a
    /// parameter, where the pseudo-inverse has no derivative; the re-solve never holds them.
    fn check_jacobian(
        object: &GraspObject,
        preload: Preload,
        wrench: [f64; 3],
        theta: f64,
        t: &[f64],
    ) -> usize {
        let mut qp = GraspQp::new(object, 0.3, preload, wrench, &QpSettings::default()).unwrap();
        qp.solve(theta, t).unwrap();
        let own = qp.active_set().unwrap().to_vec();
        let reference = qp.primal_dual().unwrap();
        let m = qp.cone_rows();
        let n = t.len();
        let mut flipped = own.clone();
        flipped[0] = !flipped[0];
        let sets = [own.clone(), flipped];
        let mut checked = 0;
        for active in &sets {
            let (mut g, mut jac) = (vec![0.0; m], vec![0.0; m * (n + 1)]);
            qp.held_conditions(theta, t, active, Some(&reference), &mut g, &mut jac)
                .unwrap();
            if active == &own {
                // The QP's own active set: every condition holds (to the QP's tolerance).
                assert!(g.iter().all(|&v| v > -1e-6), "{g:?}");
            }
            let h = 1e-6;
            for j in 0..=n {
                let (mut p, mut q) = ((theta, t.to_vec()), (theta, t.to_vec()));
                if j == 0 {
                    p.0 += h;
                    q.0 -= h;
                } else {
                    p.1[j - 1] += h;
                    q.1[j - 1] -= h;
                }
                let (mut gp, mut gq) = (vec![0.0; m], vec![0.0; m]);
                let mut scratch = vec![0.0; m * (n + 1)];
                qp.held_conditions(p.0, &p.1, active, Some(&reference), &mut gp, &mut scratch)
                    .unwrap();
                qp.held_conditions(q.0, &q.1, active, Some(&reference), &mut gq, &mut scratch)
                    .unwrap();
                for i in 0..m {
                    let fd = (gp[i] - gq[i]) / (2.0 * h);
                    let an = jac[i * (n + 1) + j];
                    assert!(
                        (fd - an).abs() <= 1e-5 * (1.0 + an.abs()),
                        "set {active:?} row {i} parameter {j}: central difference {fd}, Jacobian {an}"
                    );
                    checked += 1;
                }
            }
        }
        checked
    }

    #[test]
    fn the_conditions_jacobian_matches_central_differences() {
        // Faces at an angle, fixed preload.
        let angled = hexagon([
            (0, 0.3, Jaw::Zero),
            (1, 0.6, Jaw::Zero),
            (3, 0.4, Jaw::One),
            (4, 0.7, Jaw::One),
        ]);
        let t = [0.3, 0.6, 0.4, 0.7];
        assert!(check_jacobian(&angled, Preload::Fixed(1.0), [0.0; 3], 0.2, &t) > 0);
        // Free preload (Problem (3.5)) against a unit torque.
        assert!(check_jacobian(&angled, Preload::Free, [0.0, 0.0, 1.0], 0.2, &t) > 0);
        // Two contacts on each of two parallel faces: tangential forces indeterminate, the
        // held system singular where no cone is active.
        let parallel = hexagon([
            (0, 0.3, Jaw::Zero),
            (0, 0.7, Jaw::Zero),
            (3, 0.3, Jaw::One),
            (3, 0.7, Jaw::One),
        ]);
        let t = [0.3, 0.7, 0.3, 0.7];
        let mut qp = GraspQp::new(
            &parallel,
            0.3,
            Preload::Fixed(1.0),
            [0.0; 3],
            &QpSettings::default(),
        )
        .unwrap();
        // The first orientation (0.05 apart) where the QP is feasible.
        let theta = (0..126)
            .map(|k| 0.05 * k as f64)
            .find(|&th| qp.solve(th, &t).is_ok())
            .unwrap();
        assert!(check_jacobian(&parallel, Preload::Fixed(1.0), [0.0; 3], theta, &t) > 0);
    }
}

//! Cost terms (thesis Sec. 2.5) and the trait a library user implements to add their own.
//!
//! A term is a function of the state — the effector poses `E[k]` and the path lengths
//! `s_i[k]` — and may also read the non-penetration signed distances `phi[k](p_i^E[k])`
//! (whose derivatives it can add with [`CostContext::add_phi_gradient`]). It writes its
//! gradient with respect to the state into a [`StateGradient`]; the solver maps that to the
//! NLP's variables for either parameterization.
//!
//! ```
//! use effopt::contact::costs::{CostContext, CostFunction, StateGradient};
//! /// Keeps the effector near theta = 0: sum_k theta_E[k]^2.
//! struct Upright;
//! impl CostFunction for Upright {
//!     fn value(&self, ctx: &CostContext<'_>) -> f64 {
//!         ctx.poses().iter().map(|p| p.theta * p.theta).sum()
//!     }
//!     fn gradient(&self, ctx: &CostContext<'_>, grad: &mut StateGradient<'_>) {
//!         for (k, p) in ctx.poses().iter().enumerate() {
//!             grad.add_pose(k, [0.0, 0.0, 2.0 * p.theta]);
//!         }
//!     }
//! }
//! ```

use nalgebra::Vector2;

use crate::contact::constraints::Constraints;
use crate::contact::layout::{pose_z, s_z, State};
use crate::contact::problem::{ContactProblem, CostKind};
use crate::geometry::Pose;

/// What a cost term can read at the current point.
pub struct CostContext<'a> {
    problem: &'a ContactProblem,
    state: &'a State,
    constraints: &'a Constraints,
    exact_phi: Option<&'a [f64]>,
}

impl<'a> CostContext<'a> {
    pub(crate) fn new(
        problem: &'a ContactProblem,
        state: &'a State,
        constraints: &'a Constraints,
    ) -> Self {
        Self {
            problem,
            state,
            constraints,
            exact_phi: None,
        }
    }

    /// The same context reading `phi` from `exact` (`k * N_c + i`, the exact union values of
    /// the point being reported) instead of the NLP's rows; gradients are not available then.
    pub(crate) fn with_exact_phi(mut self, exact: &'a [f64]) -> Self {
        self.exact_phi = Some(exact);
        self
    }

    /// The problem being solved.
    pub fn problem(&self) -> &ContactProblem {
        self.problem
    }

    /// `N_t`.
    pub fn num_intervals(&self) -> usize {
        self.state.num_intervals()
    }

    /// `N_c`.
    pub fn num_contacts(&self) -> usize {
        self.state.num_contacts()
    }

    /// The effector poses `E[k]`, `k = 0..=N_t` (world frame).
    pub fn poses(&self) -> &[Pose] {
        &self.state.poses
    }

    /// The path length `s_i[k]`, `k = 1..=N_t`.
    pub fn path_length(&self, i: usize, k: usize) -> f64 {
        self.state.s(i, k)
    }

    /// `phi[k](p_i^E[k])`, the signed distance of contact `i`'s point at step `k` to the
    /// composite of the other steps' object snapshots (Eq. (2.2)). During a solve it is the
    /// smallest signed distance to the snapshots the NLP has rows for (equal to the union's
    /// wherever the point is outside and its nearest snapshot has a row); for the reported
    /// point it is the exact union value.
    pub fn phi(&self, i: usize, k: usize) -> f64 {
        match self.exact_phi {
            Some(phi) => phi[k * self.num_contacts() + i],
            None => self.constraints.phi(i, k),
        }
    }

    /// Adds `coeff * d phi[k](p_i^E[k]) / d state` to `grad`: the derivative of the nearest
    /// member's signed distance (where two members are equally near, one of them: a one-sided
    /// derivative).
    pub fn add_phi_gradient(&self, i: usize, k: usize, coeff: f64, grad: &mut StateGradient<'_>) {
        if let Some(p) = self.constraints.phi_partials(i, k) {
            p.for_each(|z, v| grad.buf[z] += grad.scale * coeff * v);
        }
    }
}

/// The gradient of a cost term with respect to the state (poses and path lengths).
pub struct StateGradient<'a> {
    buf: &'a mut [f64],
    n_t: usize,
    scale: f64,
}

impl<'a> StateGradient<'a> {
    /// A gradient accumulator over `buf` (laid out as the state) that scales what is added by
    /// `scale` (the term's weight).
    pub(crate) fn new(buf: &'a mut [f64], n_t: usize, scale: f64) -> Self {
        Self { buf, n_t, scale }
    }

    /// Adds `d J / d (x, y, theta)` of `E[k]`. Entries of DOFs that do not move are ignored.
    #[inline]
    pub fn add_pose(&mut self, k: usize, g: [f64; 3]) {
        for (c, v) in g.iter().enumerate() {
            self.buf[pose_z(k, c)] += self.scale * v;
        }
    }

    /// Adds `d J / d s_i[k]`, `k >= 1`.
    #[inline]
    pub(crate) fn add_path_length(&mut self, i: usize, k: usize, g: f64) {
        self.buf[s_z(self.n_t, i, k)] += self.scale * g;
    }
}

/// A cost term over the state. Implement it to add a term of your own (see the module docs).
pub trait CostFunction: Send {
    /// The term's value (unweighted).
    fn value(&self, ctx: &CostContext<'_>) -> f64;
    /// Adds the term's gradient (unweighted) with respect to the state.
    fn gradient(&self, ctx: &CostContext<'_>, grad: &mut StateGradient<'_>);
}

/// `J_d = -sum_i sum_k phi[k](p_i^E[k])` (Sec. 2.5.2): pushes the contact points away from the
/// composite shapes.
#[derive(Debug, Clone, Copy, Default)]
pub struct Proximity;

impl CostFunction for Proximity {
    fn value(&self, ctx: &CostContext<'_>) -> f64 {
        let mut v = 0.0;
        for k in 0..=ctx.num_intervals() {
            for i in 0..ctx.num_contacts() {
                v -= ctx.phi(i, k);
            }
        }
        v
    }

    fn gradient(&self, ctx: &CostContext<'_>, grad: &mut StateGradient<'_>) {
        for k in 0..=ctx.num_intervals() {
            for i in 0..ctx.num_contacts() {
                ctx.add_phi_gradient(i, k, -1.0, grad);
            }
        }
    }
}

/// `J_y = sum_k ((p_E[k] - p_E[k-1]) . direction)^2` (Sec. 2.5.3).
#[derive(Debug, Clone, Copy)]
pub struct Motion {
    /// The penalized direction, world frame (unit).
    pub direction: Vector2<f64>,
}

impl CostFunction for Motion {
    fn value(&self, ctx: &CostContext<'_>) -> f64 {
        ctx.poses()
            .windows(2)
            .map(|w| {
                (w[1].translation() - w[0].translation())
                    .dot(&self.direction)
                    .powi(2)
            })
            .sum()
    }

    fn gradient(&self, ctx: &CostContext<'_>, grad: &mut StateGradient<'_>) {
        let d = self.direction;
        for (k, w) in ctx.poses().windows(2).enumerate() {
            let a = 2.0 * (w[1].translation() - w[0].translation()).dot(&d);
            grad.add_pose(k + 1, [a * d.x, a * d.y, 0.0]);
            grad.add_pose(k, [-a * d.x, -a * d.y, 0.0]);
        }
    }
}

/// `J_s = sum_{i in contacts} sum_k s_i[k]^2` (Eq. (2.4); `J_s0` with `contacts = [0]`).
#[derive(Debug, Clone, Default)]
pub struct PathLength {
    /// The contacts that count; `None` means all.
    pub contacts: Option<Vec<usize>>,
}

impl PathLength {
    fn each(&self, n_c: usize, mut f: impl FnMut(usize)) {
        match &self.contacts {
            Some(list) => list.iter().copied().filter(|&i| i < n_c).for_each(&mut f),
            None => (0..n_c).for_each(f),
        }
    }
}

impl CostFunction for PathLength {
    fn value(&self, ctx: &CostContext<'_>) -> f64 {
        let mut v = 0.0;
        self.each(ctx.num_contacts(), |i| {
            for k in 1..=ctx.num_intervals() {
                v += ctx.path_length(i, k).powi(2);
            }
        });
        v
    }

    fn gradient(&self, ctx: &CostContext<'_>, grad: &mut StateGradient<'_>) {
        self.each(ctx.num_contacts(), |i| {
            for k in 1..=ctx.num_intervals() {
                grad.add_path_length(i, k, 2.0 * ctx.path_length(i, k));
            }
        });
    }
}

/// `J_const = 1` (Sec. 2.5.5): the solver seeks feasibility only.
#[derive(Debug, Clone, Copy, Default)]
pub struct Constant;

impl CostFunction for Constant {
    fn value(&self, _ctx: &CostContext<'_>) -> f64 {
        1.0
    }

    fn gradient(&self, _ctx: &CostContext<'_>, _grad: &mut StateGradient<'_>) {}
}

/// The built-in term of a problem's cost entry.
pub fn builtin(kind: &CostKind) -> Box<dyn CostFunction> {
    match kind {
        CostKind::Proximity => Box::new(Proximity),
        CostKind::Motion { direction } => Box::new(Motion {
            direction: *direction,
        }),
        CostKind::PathLength { contacts } => Box::new(PathLength {
            contacts: contacts.clone(),
        }),
        CostKind::Constant => Box::new(Constant),
    }
}

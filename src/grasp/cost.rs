//! The placement cost `J_P` of Problem (3.4a) and the compact-gripper cost `J_PC` (Sec. 3.5.1).
//!
//! A `J_P` term sees the NLP variables and every contact point in its jaw's frame with the
//! point's derivatives ([`CostContext`]); library users implement [`PlacementCost`] for their
//! own terms and pass them to [`crate::grasp::nlp::GraspNlp::with_cost_terms`].

use crate::grasp::nlp::points::{ContactPoint, VariableLayout};
use crate::grasp::problem::{GraspProblem, GripperCost};

/// The `J_P` terms of the problem file's `cost`: `compact` gives [`CompactCost`], `none` none.
pub fn file_cost_terms(problem: &GraspProblem) -> Vec<Box<dyn PlacementCost>> {
    match problem.cost {
        GripperCost::Compact => vec![Box::new(CompactCost)],
        GripperCost::None => Vec::new(),
    }
}

/// What a `J_P` term may look at: the variables, their layout, and the contact points
/// `p_i^{E_j}[k]` with their derivatives.
#[derive(Debug, Clone, Copy)]
pub struct CostContext<'a> {
    /// The variable vector.
    pub x: &'a [f64],
    /// Where each object's variables are.
    pub layout: &'a VariableLayout,
    /// Every contact in its jaw's frame (object order, then contact order).
    pub points: &'a [ContactPoint],
    /// Number of objects `N_t + 1`.
    pub objects: usize,
}

impl CostContext<'_> {
    /// Adds `g . dp/dvars` of contact point `c` to `grad` (chain rule helper for terms that are
    /// functions of the contact points; `g` is `dJ/dp`).
    pub(crate) fn add_point_gradient(&self, c: &ContactPoint, g: [f64; 2], grad: &mut [f64]) {
        let o = self.layout.pose(c.object);
        for col in 0..4 {
            grad[o + col] += g[0] * c.d_pose[(0, col)] + g[1] * c.d_pose[(1, col)];
        }
        grad[self.layout.t(c.object, c.contact)] += g[0] * c.d_t.x + g[1] * c.d_t.y;
    }
}

/// A user-specified placement cost `J_P(P, Theta, Gamma, T)` (Problem (3.4a)); it is weighted
/// by the problem's `cost_weight` `w`. Implementations must be smooth where they are used and
/// give the exact gradient (test it with `effopt::nlp::check`).
pub trait PlacementCost: Send {
    /// The value `J_P` at the context's variables.
    fn value(&self, ctx: &CostContext<'_>) -> f64;

    /// Adds `dJ_P / dx` (unweighted) to `grad` (length `n`).
    fn add_gradient(&self, ctx: &CostContext<'_>, grad: &mut [f64]);
}

/// The compact-gripper cost of Sec. 3.5.1, exactly as the thesis writes it:
/// `J_PC = sum_j sum_k sum_{i in M_j[k]} |p_i^{E_j}[k] - pbar_j|^2` with
/// `pbar_j = 1/(N_t + 1) sum_k sum_{i in M_j[k]} p_i^{E_j}[k]` (divided by the number of
/// objects, not of points, as in the thesis).
#[derive(Debug, Clone, Copy, Default)]
pub struct CompactCost;

impl CompactCost {
    fn centroids(ctx: &CostContext<'_>) -> [[f64; 2]; 2] {
        let mut c = [[0.0; 2]; 2];
        for p in ctx.points {
            c[p.jaw][0] += p.p.x;
            c[p.jaw][1] += p.p.y;
        }
        let s = 1.0 / ctx.objects as f64;
        c.map(|v| [v[0] * s, v[1] * s])
    }
}

impl PlacementCost for CompactCost {
    fn value(&self, ctx: &CostContext<'_>) -> f64 {
        let c = Self::centroids(ctx);
        ctx.points
            .iter()
            .map(|p| (p.p.x - c[p.jaw][0]).powi(2) + (p.p.y - c[p.jaw][1]).powi(2))
            .sum()
    }

    fn add_gradient(&self, ctx: &CostContext<'_>, grad: &mut [f64]) {
        let c = Self::centroids(ctx);
        // dJ/dp_m = 2 (p_m - pbar_j) - (2 / (N_t + 1)) sum_{i in jaw j} (p_i - pbar_j).
        let mut sum = [[0.0; 2]; 2];
        for p in ctx.points {
            sum[p.jaw][0] += p.p.x - c[p.jaw][0];
            sum[p.jaw][1] += p.p.y - c[p.jaw][1];
        }
        let s = 2.0 / ctx.objects as f64;
        for p in ctx.points {
            let g = [
                2.0 * (p.p.x - c[p.jaw][0]) - s * sum[p.jaw][0],
                2.0 * (p.p.y - c[p.jaw][1]) - s * sum[p.jaw][1],
            ];
            ctx.add_point_gradient(p, g, grad);
        }
    }
}

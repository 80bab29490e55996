//! The exact Hessian of the Lagrangian `sigma grad^2 J + sum_r lambda_r grad^2 g_r` in the full
//! parameterization (whose variables are state entries, so no chain rule through the layout).
//!
//! Per row family, over the state entries the row depends on:
//! - continuity (Eq. (2.1)): [`crate::contact::kinematics::continuity_hessian`], 7 x 7 over
//!   `E[k-1], E[k], s_i[k]`;
//! - a (point, member) pair: the 6 x 6 of `crate::contact::pairs::pair_eval` over
//!   `E[j], E[k]` (`J_y^T H_phi J_y + sum_c d phi/d y_c d^2 y_c`);
//! - speed (Eq. (2.3e), squared): the constant `2 [[I, -I], [-I, I]]` over the translations;
//!   turn rate and the epigraph variables: linear, none;
//! - costs: `J_y` the constant `2 [[D, -D], [-D, D]]`, `D = d d^T`; `J_s` the constant
//!   `2 I` over its path lengths; `J_d` is linear in the epigraph variables; `J_const` none.
//!
//! The sparsity structure (lower triangle) and every row's slots into it are fixed at
//! construction; evaluation allocates nothing.

use std::collections::HashMap;

use crate::contact::constraints::{Constraints, Row};
use crate::contact::kinematics::continuity_hessian;
use crate::contact::layout::{pose_z, s_z, FullLayout, State};
use crate::contact::pairs::pair_eval;
use crate::contact::problem::{ContactProblem, CostKind};

const NONE: u32 = u32::MAX;

/// The Hessian's structure and each row's slots.
#[derive(Debug, Clone)]
pub(crate) struct HessianMap {
    entries: Vec<(usize, usize)>,
    /// Per row, the offset of its slots in `slots` (lower triangle of its local z-list,
    /// row-major: `(a, b)` with `b <= a`).
    row_off: Vec<usize>,
    slots: Vec<u32>,
    /// The costs' constant entries, weighted.
    cost: Vec<(u32, f64)>,
}

/// The state entries row `row` depends on, in the order of its local Hessian.
fn local_z(row: &Row, constraints: &Constraints, n_t: usize, out: &mut Vec<usize>) {
    out.clear();
    match *row {
        Row::Continuity { k, i, .. } => {
            out.extend((0..3).map(|c| pose_z(k - 1, c)));
            out.extend((0..3).map(|c| pose_z(k, c)));
            out.push(s_z(n_t, i, k));
        }
        Row::Pair { pair, .. } => {
            let j = constraints.members[pair.m as usize].step;
            out.extend((0..3).map(|c| pose_z(j, c)));
            out.extend((0..3).map(|c| pose_z(pair.k as usize, c)));
        }
        Row::Speed { k } => {
            out.extend([
                pose_z(k - 1, 0),
                pose_z(k - 1, 1),
                pose_z(k, 0),
                pose_z(k, 1),
            ]);
        }
        Row::Turn { .. } | Row::Union { .. } => {}
    }
}

#[inline]
fn tri(a: usize, b: usize) -> usize {
    a * (a + 1) / 2 + b
}

struct Builder<'a> {
    layout: &'a FullLayout,
    index: HashMap<(usize, usize), u32>,
    entries: Vec<(usize, usize)>,
}

impl Builder<'_> {
    /// The slot of state entries `(za, zb)`, created on first use; `NONE` when either is not
    /// a variable.
    fn slot(&mut self, za: usize, zb: usize) -> u32 {
        let (Some(xa), Some(xb)) = (self.layout.column_of(za), self.layout.column_of(zb)) else {
            return NONE;
        };
        let key = (xa.max(xb), xa.min(xb));
        let n = self.entries.len() as u32;
        *self.index.entry(key).or_insert_with(|| {
            self.entries.push(key);
            n
        })
    }
}

impl HessianMap {
    /// The structure of `problem`'s Lagrangian with the rows of `constraints`.
    pub fn new(problem: &ContactProblem, constraints: &Constraints, layout: &FullLayout) -> Self {
        let n_t = problem.num_intervals();
        let n_c = problem.num_contacts();
        let mut b = Builder {
            layout,
            index: HashMap::new(),
            entries: Vec::new(),
        };
        let mut row_off = Vec::with_capacity(constraints.len() + 1);
        let mut slots = Vec::new();
        let mut z = Vec::with_capacity(7);
        for row in &constraints.rows {
            row_off.push(slots.len());
            local_z(row, constraints, n_t, &mut z);
            for a in 0..z.len() {
                for c in 0..=a {
                    let s = b.slot(z[a], z[c]);
                    slots.push(s);
                }
            }
        }
        row_off.push(slots.len());
        let mut cost = Vec::new();
        for term in &problem.cost {
            let w = term.weight;
            match &term.kind {
                CostKind::Motion { direction: d } => {
                    for k in 1..=n_t {
                        let zs = [
                            pose_z(k - 1, 0),
                            pose_z(k - 1, 1),
                            pose_z(k, 0),
                            pose_z(k, 1),
                        ];
                        for a in 0..4 {
                            for c in 0..=a {
                                let sign = if (a < 2) == (c < 2) { 1.0 } else { -1.0 };
                                let v = 2.0 * w * sign * d[a % 2] * d[c % 2];
                                let s = b.slot(zs[a], zs[c]);
                                if s != NONE && v != 0.0 {
                                    cost.push((s, v));
                                }
                            }
                        }
                    }
                }
                CostKind::PathLength { contacts } => {
                    let list: Vec<usize> = match contacts {
                        Some(l) => l.iter().copied().filter(|&i| i < n_c).collect(),
                        None => (0..n_c).collect(),
                    };
                    for i in list {
                        for k in 1..=n_t {
                            let zi = s_z(n_t, i, k);
                            let s = b.slot(zi, zi);
                            if s != NONE {
                                cost.push((s, 2.0 * w));
                            }
                        }
                    }
                }
                CostKind::Proximity | CostKind::Constant => {}
            }
        }
        Self {
            entries: b.entries,
            row_off,
            slots,
            cost,
        }
    }

    /// The lower triangle's entries.
    pub fn structure(&self) -> Vec<(usize, usize)> {
        self.entries.clone()
    }

    /// The Hessian of the Lagrangian at the last evaluation of `constraints` (at `state`).
    pub fn values(
        &self,
        constraints: &Constraints,
        state: &State,
        sigma: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) {
        values.fill(0.0);
        for &(s, v) in &self.cost {
            values[s as usize] += sigma * v;
        }
        let kin = &*constraints.kin;
        for (r, row) in constraints.rows.iter().enumerate() {
            let l = lambda[r];
            if l == 0.0 {
                continue;
            }
            let slots = &self.slots[self.row_off[r]..self.row_off[r + 1]];
            let mut add = |a: usize, c: usize, v: f64| {
                let s = slots[tri(a, c)];
                if s != NONE {
                    values[s as usize] += l * v;
                }
            };
            match *row {
                Row::Continuity { k, i, r: comp } => {
                    let h = continuity_hessian(
                        kin,
                        &state.poses[k - 1],
                        &state.poses[k],
                        state.s(i, k),
                        i,
                        k,
                    );
                    for (a, ha) in h.iter().enumerate() {
                        for (c, hac) in ha.iter().enumerate().take(a + 1) {
                            let v = hac[comp];
                            if v != 0.0 {
                                add(a, c, v);
                            }
                        }
                    }
                }
                Row::Pair { pair, .. } => {
                    let member = &constraints.members[pair.m as usize];
                    let ev = pair_eval(kin, member, pair, &state.poses, true);
                    for a in 0..6 {
                        for c in 0..=a {
                            let v = ev.hessian[a][c];
                            if v != 0.0 {
                                add(a, c, v);
                            }
                        }
                    }
                }
                Row::Speed { .. } => {
                    for a in 0..4 {
                        for c in 0..=a {
                            if a % 2 == c % 2 {
                                add(a, c, if (a < 2) == (c < 2) { 2.0 } else { -2.0 });
                            }
                        }
                    }
                }
                Row::Turn { .. } | Row::Union { .. } => {}
            }
        }
    }
}

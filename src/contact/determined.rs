//! Whether continuity (Eq. (2.1), (2.3b)) alone determines the whole motion.
//!
//! With the start fixed and at least as many contacts as DOFs (`N_c >= N_d`), continuity at
//! step `k` is, given `E[k-1]`, a small system in the step's DOFs. Each contact's path length
//! `s_i[k]` enters linearly and is eliminated: written in the world frame (both sides turned
//! by `R(theta_E[k])`), with `phi = theta_E[k] - theta_E[k-1]`,
//! `a_i = (R(phi) delta_i[k-1] + delta_i[k]) / 2`, `u_i = w_i[k-1] - p_E[k-1]` and
//! `v_i = w_i[k] - p_E[k] - R(phi) u_i`, the residual of Eq. (2.1) minimized over `s_i[k]` has
//! length `|g_i| / |a_i|` with `g_i = a_i x v_i` (the 2-D cross product), reached at
//! `s_i[k] = a_i . v_i / |a_i|^2`. Since `|a_i| <= 1`, `|g_i|` is a lower bound on that
//! residual. `g_i` also vanishes where the two tangents are opposite (`a_i = 0`), which meets
//! no continuity unless the point stands still; with `b_i = (delta_i[k] - R(phi)
//! delta_i[k-1]) / 2`, orthogonal to `a_i` and `|a_i|^2 + |b_i|^2 = 1`, the residual is also
//! `|f_i| / |b_i|` with `f_i = b_i . v_i`, so `|f_i|` is a second lower bound, which does not
//! vanish there. With `theta` the test uses both rows `g_i`, `f_i` (every point meeting
//! continuity is a root of both).
//!
//! Per step the test decides one of three facts:
//! - without `theta` among the DOFs every `g_i` is affine in the translation: a linear least
//!   squares problem, unique when its (unit-row) matrix has full column rank;
//! - with `theta`, a branch-and-bound over the step's box (`theta` within the turn-rate limit,
//!   else within `pi`; `x`, `y` within the speed limit) discards every sub-box where some
//!   `|g_i|` is above the tolerance by its Lipschitz bound; Gauss-Newton from the survivors
//!   gives the root, and the root is unique when the column-scaled Jacobian's smallest singular
//!   value exceeds the bound on its change over the survivors' hull (then `g` is injective
//!   there: `|g(q) - g(q*)| >= (sigma - E) |q - q*|`).
//!
//! The chain of unique roots from `E[0]` is the only motion that meets continuity (within the
//! tolerance, up to `2 tol / (sigma - E)` per step from its predecessor); when no point of a
//! step's box survives, no motion meets continuity within the rate limits at that step. When
//! a step has several roots, a continuum, or an unbounded box, the test says nothing.

use nalgebra::{DMatrix, DVector, Point2, Vector2};

use crate::contact::kinematics::Kinematics;
use crate::contact::layout::{coord, set_coord, State};
use crate::contact::problem::ContactProblem;
use crate::contact::ContactError;
use crate::geometry::{perp, rotation, Pose};

/// The smallest singular value, relative to the largest, of a step's column-scaled continuity
/// Jacobian below which its rank counts as deficient (dimensionless: the rows are `g_i`, whose
/// translation columns have entries of unit tangents and whose `theta` column is divided by a
/// length of the step's own, [`theta_length`]).
pub(crate) const RANK_TOLERANCE: f64 = 1e-8;

/// How many tolerances a violation must exceed for a verdict: a determined motion's (then the
/// problem is infeasible), a partial chain's in the search over several roots (then the chain
/// is cut), an inconsistent step's residual. The chain is certified root by root from its
/// exact predecessor, and a motion meeting continuity within the tolerance may drift from it
/// by a few tolerances per step; a violation within this margin decides nothing.
pub const VERDICT_MARGIN: f64 = 1e4;

/// The most bisection levels of a step's branch-and-bound.
const MAX_LEVELS: usize = 48;

/// The most surviving boxes of a level: more means a continuum or many roots.
const MAX_BOXES: usize = 8192;

/// The most survivors grouped into clusters (a quadratic pass) at one level.
const MAX_CLUSTERED: usize = 256;

/// What continuity says about the motion.
#[derive(Debug, Clone, PartialEq)]
pub enum Determination {
    /// The only motion (poses and path lengths) that meets continuity from the fixed start.
    Determined(State),
    /// The test says nothing; why.
    Underdetermined(String),
    /// No motion meets continuity at `step` (within the rate limits): every point of the
    /// step's box, from the determined `E[step - 1]`, leaves some contact's residual of
    /// Eq. (2.1) at least `residual` (above the tolerance).
    Inconsistent {
        /// The step `k`.
        step: usize,
        /// A lower bound on the smallest worst residual at that step.
        residual: f64,
    },
    /// Some step has several roots, and every chain of roots from the fixed start ends in a
    /// violation of Problem (2.3) that no later step can undo (`search.rs`): a contact point
    /// inside another step's object (Eq. (2.2)), a speed excess, or a step without a root.
    NoMotion {
        /// The deepest step any chain reached before its violation.
        step: usize,
        /// How many partial chains were examined.
        chains: usize,
        /// The deepest chain's violation, in words (lengths in the problem's units).
        why: String,
    },
}

/// The world-frame data of continuity between steps `k - 1` and `k` from the pose `prev`.
struct StepSystem {
    prev: Pose,
    /// `u_i = w_i[k-1] - p_E[k-1]`.
    u: Vec<Vector2<f64>>,
    /// `w_i[k]`.
    w: Vec<Point2<f64>>,
    /// `delta_i[k-1]`, `delta_i[k]`.
    d_prev: Vec<Vector2<f64>>,
    d: Vec<Vector2<f64>>,
    /// The pose coordinates that move (0 = x, 1 = y, 2 = theta).
    free: Vec<usize>,
}

/// One contact's `g_i`, `a_i`, `v_i` and the gradient of `g_i` in `(x, y, theta)`.
struct Eval {
    g: f64,
    a: Vector2<f64>,
    v: Vector2<f64>,
    grad: [f64; 3],
    /// `f_i = b_i . v_i` with `b_i = (delta_i[k] - R(phi) delta_i[k-1]) / 2`, and its gradient.
    f: f64,
    b: Vector2<f64>,
    grad_f: [f64; 3],
}

impl StepSystem {
    fn new(kin: &Kinematics, prev: Pose, k: usize, free: Vec<usize>) -> Self {
        let n_c = kin.n_c;
        let p_prev = Vector2::new(prev.x, prev.y);
        Self {
            prev,
            u: (0..n_c)
                .map(|i| kin.w[(k - 1) * n_c + i].coords - p_prev)
                .collect(),
            w: (0..n_c).map(|i| kin.w[k * n_c + i]).collect(),
            d_prev: (0..n_c).map(|i| kin.delta[(k - 1) * n_c + i]).collect(),
            d: (0..n_c).map(|i| kin.delta[k * n_c + i]).collect(),
            free,
        }
    }

    fn eval(&self, e: &Pose, i: usize) -> Eval {
        let r = rotation(e.theta - self.prev.theta);
        let rd = r * self.d_prev[i];
        let ru = r * self.u[i];
        let a = 0.5 * (rd + self.d[i]);
        let v = self.w[i].coords - Vector2::new(e.x, e.y) - ru;
        let cross = |p: &Vector2<f64>, q: &Vector2<f64>| p.x * q.y - p.y * q.x;
        // d a / d phi = perp(R d_prev) / 2, d v / d phi = -perp(R u).
        let g_theta = cross(&(0.5 * perp(&rd)), &v) + cross(&a, &(-perp(&ru)));
        // d b / d phi = -perp(R d_prev) / 2.
        let b = 0.5 * (self.d[i] - rd);
        let f_theta = (-0.5 * perp(&rd)).dot(&v) + b.dot(&(-perp(&ru)));
        Eval {
            g: cross(&a, &v),
            a,
            v,
            grad: [a.y, -a.x, g_theta],
            f: b.dot(&v),
            b,
            grad_f: [-b.x, -b.y, f_theta],
        }
    }

    /// Bounds over the box `c +- hw` of `|d g_i / d q_c|` and of the second derivatives
    /// `(theta, x)`, `(theta, y)`, `(theta, theta)` (the others vanish: `g_i` is affine in the
    /// translation); the same bounds hold for `f_i` (`|b|, |b'|, |b''| <= 1, 1/2, 1/2` as for
    /// `a`).
    fn bounds(&self, c: &Pose, hw: &[f64; 3], i: usize) -> ([f64; 3], [f64; 3]) {
        let u = self.u[i].norm();
        let big_v = (self.w[i].coords - Vector2::new(c.x, c.y)).norm() + hw[0].hypot(hw[1]) + u;
        (
            [1.0, 1.0, 0.5 * big_v + u],
            [0.5, 0.5, 0.5 * big_v + 2.0 * u],
        )
    }

    /// The length `theta` is scaled by in the Jacobian's column.
    fn theta_length(&self) -> f64 {
        self.u
            .iter()
            .map(|u| u.norm())
            .chain(
                self.w
                    .iter()
                    .map(|w| (w.coords - Vector2::new(self.prev.x, self.prev.y)).norm()),
            )
            .fold(0.0, f64::max)
    }

    /// The path lengths at `e`, `s_i[k] = a_i . v_i / |a_i|^2`, and the worst residual
    /// `|g_i| / |a_i|` of Eq. (2.1) over `s_i[k]`.
    fn path_lengths(&self, e: &Pose) -> (Vec<f64>, f64) {
        let mut worst = 0.0f64;
        let s = (0..self.u.len())
            .map(|i| {
                let ev = self.eval(e, i);
                let a2 = ev.a.norm_squared();
                if a2 == 0.0 {
                    worst = worst.max(ev.v.norm());
                    return 0.0;
                }
                // |a|^2 + |b|^2 = 1: the residual by the larger of the two.
                let (a, b) = (a2.sqrt(), ev.b.norm());
                worst = worst.max(if a >= b {
                    ev.g.abs() / a
                } else {
                    ev.f.abs() / b
                });
                ev.a.dot(&ev.v) / a2
            })
            .collect();
        (s, worst)
    }
}

/// What continuity says about `problem` (module docs), in the file's units: the test runs on
/// the problem in internal units ([`crate::contact::scale`]), whose tolerance is the one
/// `solve` checks, and the determined motion's lengths and the residual are mapped back (the
/// words of [`Determination::NoMotion`] keep internal lengths: object radii).
///
/// # Errors
/// [`ContactError`] when the problem cannot be put in internal units.
pub fn continuity_determination(problem: &ContactProblem) -> Result<Determination, ContactError> {
    let scale = crate::contact::scale::ContactScale::of(problem);
    let internal = scale.to_internal(problem)?;
    let kin = Kinematics::new(&internal);
    let l = scale.length;
    Ok(match determine(&internal, &kin) {
        Determination::Determined(mut state) => {
            for e in &mut state.poses {
                e.x *= l;
                e.y *= l;
            }
            for s in &mut state.s {
                *s *= l;
            }
            Determination::Determined(state)
        }
        Determination::Inconsistent { step, residual } => Determination::Inconsistent {
            step,
            residual: residual * l,
        },
        other => other,
    })
}

/// [`determine_until`] without a stop.
pub(crate) fn determine(problem: &ContactProblem, kin: &Kinematics) -> Determination {
    determine_until(problem, kin, &mut || false)
        .unwrap_or_else(|| unreachable!("a poll that never stops stopped the test"))
}

/// Whether continuity determines the motion (module docs), polling `stop` at every step:
/// `None` when it returned true.
pub(crate) fn determine_until(
    problem: &ContactProblem,
    kin: &Kinematics,
    stop: &mut dyn FnMut() -> bool,
) -> Option<Determination> {
    let dofs = problem.effector.dofs;
    let (n_c, n_d) = (problem.num_contacts(), dofs.count());
    if !problem.effector.fix_start {
        return Some(Determination::Underdetermined(
            "the start pose is free (fix_start = false)".into(),
        ));
    }
    if n_d == 0 || n_c < n_d {
        return Some(Determination::Underdetermined(format!(
            "continuity leaves N_d - N_c = {} free DOFs per step",
            n_d.saturating_sub(n_c)
        )));
    }
    let free: Vec<usize> = (0..3).filter(|&c| dofs.allows(c)).collect();
    if dofs.theta && problem.effector.max_speed.is_none() && (dofs.x || dofs.y) {
        return Some(Determination::Underdetermined(
            "a translation DOF without max_speed leaves each step's box unbounded".into(),
        ));
    }
    // First the chain of unique roots; where a step has several, the search over every chain.
    let mut poses = vec![problem.effector.start];
    for k in 1..=problem.num_intervals() {
        if stop() {
            return None;
        }
        match step_roots(problem, kin, &free, poses[k - 1], k) {
            Err(d) => return Some(d),
            Ok(roots) if roots.len() == 1 => poses.push(roots[0]),
            Ok(_) => return search::every_chain(problem, kin, &free, stop),
        }
    }
    Some(Determination::Determined(state_of(
        problem, kin, &free, poses,
    )))
}

/// The state of a chain of poses, with the path lengths of [`StepSystem::path_lengths`].
fn state_of(problem: &ContactProblem, kin: &Kinematics, free: &[usize], poses: Vec<Pose>) -> State {
    let n_c = problem.num_contacts();
    let mut state = State::new(poses, n_c);
    for k in 1..=problem.num_intervals() {
        let sys = StepSystem::new(kin, state.poses[k - 1], k, free.to_vec());
        let (s, _) = sys.path_lengths(&state.poses[k]);
        for (i, v) in s.into_iter().enumerate() {
            state.set_s(i, k, v);
        }
    }
    state
}

/// Every pose at step `k` that meets continuity from `prev` (each the certified unique root of
/// its part of the step's box), or why the test says nothing, or
/// [`Determination::Inconsistent`] when there is none.
fn step_roots(
    problem: &ContactProblem,
    kin: &Kinematics,
    free: &[usize],
    prev: Pose,
    k: usize,
) -> Result<Vec<Pose>, Determination> {
    let dofs = problem.effector.dofs;
    let tol = problem.solver.tolerance;
    let sys = StepSystem::new(kin, prev, k, free.to_vec());
    if !dofs.theta {
        return linear_root(&sys, tol, k).map(|e| vec![e]);
    }
    let h = problem.steps[k].h;
    let turn = problem
        .effector
        .max_turn_rate
        .map_or(std::f64::consts::PI, |w| (h * w).min(std::f64::consts::PI));
    let reach = problem.effector.max_speed.map_or(0.0, |v| h * v);
    let hw = [
        if dofs.x { reach } else { 0.0 },
        if dofs.y { reach } else { 0.0 },
        turn,
    ];
    branch_and_bound(&sys, hw, tol, k)
}

/// The step's pose at the free coordinates `q`.
fn pose_at(sys: &StepSystem, q: &[f64]) -> Pose {
    let mut e = sys.prev;
    for (j, &c) in sys.free.iter().enumerate() {
        set_coord(&mut e, c, q[j]);
    }
    e
}

/// The column-scaled Jacobian of `g` at `e` (rows contacts, columns the free coordinates;
/// `theta` multiplied by `1 / ell`) and `g`.
/// With `with_f`, the rows `f_i` follow (module docs).
fn jacobian(sys: &StepSystem, e: &Pose, ell: f64, with_f: bool) -> (DMatrix<f64>, DVector<f64>) {
    let n_c = sys.u.len();
    let rows = if with_f { 2 * n_c } else { n_c };
    let mut j = DMatrix::zeros(rows, sys.free.len());
    let mut g = DVector::zeros(rows);
    for i in 0..n_c {
        let ev = sys.eval(e, i);
        g[i] = ev.g;
        if with_f {
            g[n_c + i] = ev.f;
        }
        for (col, &c) in sys.free.iter().enumerate() {
            let s = if c == 2 { 1.0 / ell } else { 1.0 };
            j[(i, col)] = ev.grad[c] * s;
            if with_f {
                j[(n_c + i, col)] = ev.grad_f[c] * s;
            }
        }
    }
    (j, g)
}

/// Without `theta`: `g` is affine in the translation, `g = J (q - q_prev) + g(q_prev)`, each
/// row of `J` a unit normal once divided by `|a_i|`.
fn linear_root(sys: &StepSystem, tol: f64, k: usize) -> Result<Pose, Determination> {
    let n_c = sys.u.len();
    let (mut j, mut g) = jacobian(sys, &sys.prev, 1.0, false);
    for i in 0..n_c {
        let a = sys.eval(&sys.prev, i).a.norm();
        if a == 0.0 {
            return Err(Determination::Underdetermined(format!(
                "contact {i}'s tangents are opposite at steps {} and {k}",
                k - 1
            )));
        }
        j.row_mut(i).scale_mut(1.0 / a);
        g[i] /= a;
    }
    let svd = j.clone().svd(true, true);
    let (smax, smin) = singular_range(&svd.singular_values);
    if smin <= RANK_TOLERANCE * smax {
        return Err(rank_deficient(k));
    }
    let dq = svd.solve(&(-&g), 0.0).map_err(|_| rank_deficient(k))?;
    let residual = (&j * &dq + &g).norm() / (n_c as f64).sqrt();
    // The least-squares residual bounds every point's: max_i |r_i| >= |r| / sqrt(N_c).
    if residual > tol {
        return Err(Determination::Inconsistent { step: k, residual });
    }
    let q: Vec<f64> = sys
        .free
        .iter()
        .enumerate()
        .map(|(col, &c)| coord(&sys.prev, c) + dq[col])
        .collect();
    Ok(pose_at(sys, &q))
}

fn singular_range(s: &DVector<f64>) -> (f64, f64) {
    (s.max(), s.min())
}

fn rank_deficient(k: usize) -> Determination {
    Determination::Underdetermined(format!(
        "continuity's Jacobian at step {k} has rank below N_d"
    ))
}

/// A box of the branch-and-bound: centre and half-widths in `(x, y, theta)`.
#[derive(Clone, Copy)]
struct Cell {
    c: Pose,
    hw: [f64; 3],
}

/// The module docs' branch-and-bound over the step's box `prev +- hw`.
fn branch_and_bound(
    sys: &StepSystem,
    hw: [f64; 3],
    tol: f64,
    k: usize,
) -> Result<Vec<Pose>, Determination> {
    let n_c = sys.u.len();
    let ell = {
        let l = sys.theta_length();
        if l > 0.0 {
            l
        } else {
            1.0
        }
    };
    let scale = [1.0, 1.0, ell];
    let mut cells = vec![Cell { c: sys.prev, hw }];
    let mut lower = f64::INFINITY;
    for _ in 0..MAX_LEVELS {
        let mut survivors = Vec::new();
        for cell in cells.drain(..) {
            // The largest lower bound over contacts of |g_i| on the cell.
            let mut lb = 0.0f64;
            for i in 0..n_c {
                let ev = sys.eval(&cell.c, i);
                let (d1, _) = sys.bounds(&cell.c, &cell.hw, i);
                let spread: f64 = (0..3).map(|c| d1[c] * cell.hw[c]).sum();
                lb = lb.max(ev.g.abs().max(ev.f.abs()) - spread);
            }
            if lb > tol {
                lower = lower.min(lb);
            } else {
                survivors.push(cell);
            }
        }
        if survivors.is_empty() {
            return Err(Determination::Inconsistent {
                step: k,
                residual: lower,
            });
        }
        if survivors.len() > MAX_BOXES {
            break;
        }
        // One root for all survivors first; else, among few survivors, one per cluster.
        if let Some(root) = unique_root(sys, &survivors, ell, &scale, tol) {
            return Ok(vec![root]);
        }
        if survivors.len() <= MAX_CLUSTERED {
            let groups = clusters(&survivors, &scale);
            if groups.len() > 1 {
                let roots: Option<Vec<Pose>> = groups
                    .iter()
                    .map(|g| unique_root(sys, g, ell, &scale, tol))
                    .collect();
                if let Some(roots) = roots {
                    return Ok(roots);
                }
            }
        }
        for cell in survivors {
            let widest = (0..3)
                .max_by(|&a, &b| (cell.hw[a] * scale[a]).total_cmp(&(cell.hw[b] * scale[b])))
                .unwrap_or(2);
            let mut half = cell.hw;
            half[widest] *= 0.5;
            for side in [-1.0, 1.0] {
                let mut c = cell.c;
                set_coord(&mut c, widest, coord(&cell.c, widest) + side * half[widest]);
                cells.push(Cell { c, hw: half });
            }
        }
    }
    Err(Determination::Underdetermined(format!(
        "several motions (or a continuum) meet continuity at step {k}"
    )))
}

/// The survivors grouped by contact (boxes that touch or overlap, transitively), each group
/// sorted; the groups in order of their first box.
fn clusters(cells: &[Cell], scale: &[f64; 3]) -> Vec<Vec<Cell>> {
    let n = cells.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    for a in 0..n {
        for b in a + 1..n {
            let touch = (0..3).all(|c| {
                let gap = (coord(&cells[a].c, c) - coord(&cells[b].c, c)).abs();
                gap <= (cells[a].hw[c] + cells[b].hw[c]) * (1.0 + 1e-9) + 1e-300 * scale[c]
            });
            if touch {
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                parent[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    let mut groups: Vec<(usize, Vec<Cell>)> = Vec::new();
    for (a, cell) in cells.iter().enumerate() {
        let r = find(&mut parent, a);
        match groups.iter_mut().find(|(root, _)| *root == r) {
            Some((_, g)) => g.push(*cell),
            None => groups.push((r, vec![*cell])),
        }
    }
    groups.into_iter().map(|(_, g)| g).collect()
}

/// Gauss-Newton from the best survivor; the root when it meets continuity within `tol` and is
/// the only one in the survivors' hull (module docs).
fn unique_root(
    sys: &StepSystem,
    survivors: &[Cell],
    ell: f64,
    scale: &[f64; 3],
    tol: f64,
) -> Option<Pose> {
    let worst = |e: &Pose| {
        (0..sys.u.len())
            .map(|i| {
                let ev = sys.eval(e, i);
                ev.g.abs().max(ev.f.abs())
            })
            .fold(0.0, f64::max)
    };
    let start = survivors
        .iter()
        .min_by(|a, b| worst(&a.c).total_cmp(&worst(&b.c)))?
        .c;
    let mut q: Vec<f64> = sys.free.iter().map(|&c| coord(&start, c)).collect();
    for _ in 0..50 {
        let (j, g) = jacobian(sys, &pose_at(sys, &q), ell, true);
        let dz = j.svd(true, true).solve(&(-&g), 0.0).ok()?;
        let mut step = 0.0f64;
        for (col, &c) in sys.free.iter().enumerate() {
            q[col] += dz[col] / scale[c];
            step = step.max(dz[col].abs());
        }
        if step <= 1e-15 * ell {
            break;
        }
    }
    let root = pose_at(sys, &q);
    if sys.path_lengths(&root).1 > tol {
        return None;
    }
    // The survivors' hull with the root: the largest scaled distance from the root per
    // coordinate.
    let mut dz = [0.0f64; 3];
    for cell in survivors {
        for (c, z) in dz.iter_mut().enumerate() {
            let d = (coord(&cell.c, c) - coord(&root, c)).abs() + cell.hw[c];
            *z = z.max(d);
        }
    }
    let (j, _) = jacobian(sys, &root, ell, true);
    let sv = j.svd(false, false).singular_values;
    let (smax, smin) = singular_range(&sv);
    if smin <= RANK_TOLERANCE * smax {
        return None;
    }
    // ||J(q) - J(q*)||_F over the hull, from the second-derivative bounds.
    let hw = [dz[0], dz[1], dz[2]];
    let mut change2 = 0.0;
    for i in 0..sys.u.len() {
        let (_, d2) = sys.bounds(&root, &hw, i);
        for &c in &sys.free {
            let row = match c {
                // d/dq_c of the translation columns: only through theta.
                0 | 1 => d2[c] * dz[2],
                _ => d2[0] * dz[0] + d2[1] * dz[1] + d2[2] * dz[2],
            } / scale[c];
            // The rows g_i and f_i, with the same bounds.
            change2 += 2.0 * row * row;
        }
    }
    (change2.sqrt() < smin).then_some(root)
}

mod search;

#[cfg(test)]
#[path = "determined_tests.rs"]
mod tests;

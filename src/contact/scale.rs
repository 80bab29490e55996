//! The internal units of a contact-trajectory problem (Problem (2.3)): lengths in units of the
//! problem's characteristic length `l`, the objective in units of its largest weighted term.
//!
//! Units are arbitrary, but Ipopt's tolerances are absolute: a convergence tolerance of `1e-8`
//! is a different demand on a problem in metres and on the same problem in millimetres, and
//! so are the smoothing radius, the dual infeasibility of an objective that grows as `l` (J_d)
//! or `l^2` (J_y, J_s), and every step-length safeguard. [`crate::contact::solve`] therefore
//! solves [`ContactScale::to_internal`] of the problem, whose object has radius 1, and maps the
//! solution back ([`ContactScale::solution_to_file`]). Multiplying every length of a file by
//! 10 gives the same internal problem up to rounding, hence the same design scaled by 10, the
//! same status and the same iterations.
//!
//! # The characteristic length
//! `l` is the object's radius: half the largest vertex-to-vertex distance of its polygon (the
//! largest over the steps when the polygon changes). The object is the one length every
//! problem has and that is never zero (a motion may be a pure rotation, an effector may have no
//! rate limit, obstacles are optional), and the contact points, the signed distances and a
//! smoothing radius all live on its scale. The thesis's examples have objects of size about 1,
//! so they keep the balance of their own units.
//!
//! # The grid
//! Internal lengths are rounded to a grid of `2^-36` (a relative `1.5e-11` of the object, far
//! below every tolerance). `1000 x / (1000 l)` and `x / l` differ in their last bits, which on
//! these non-smooth NLPs is enough to send Ipopt elsewhere; on the grid they are the same number
//! (unless they straddle a grid midpoint), so a problem and its scaled copy run the same
//! iterations. `l` itself is not rounded to a power of two: that would give the millimetre and
//! the metre copies internal problems that differ by `1000 / 1024`.
//!
//! # The objective
//! A term of Sec. 2.5 scales as a power `p` of length: `J_d` as `l`, `J_y` and `J_s` as `l^2`,
//! `J_const` as 1. Internally a length-dependent term's weight is `w l^p / S`, with `S` the
//! largest `w l^p` over those terms (1 when there is none); `J_const` keeps its weight `C`, so
//! that the internal objective does not depend on the unit either. The internal objective is
//! `(J - C) / S + C` of the file's `J`, with the same minimizers, and a single-term problem
//! has internal weight 1 in every unit. The reported objective is in the file's units
//! (`S (J_internal - C) + C`): `J_d` a length, `J_y` a squared length.
//!
//! The grid is also why the written point, checked against the file's own problem (whose data
//! are not on it), shows violations that differ from the written `max_violation` by about
//! `1e-11 l`: four orders below the tolerance.
//!
//! # Tolerances
//! `max_violation` is a length in the file's units: the internal value times `l`. An angle
//! (a turn-rate excess, a fixed `theta` that moved) counts as the arc it sweeps at radius `l`,
//! in the internal check as in [`crate::contact::verify`]. The exact check passes when
//! `max_violation <= tolerance * l` ([`ContactScale::tolerance`]).
//!
//! # What stays internal
//! The KKT residuals of the solution describe the internal NLP (its multipliers belong to it).
//! A user [`crate::contact::costs::CostFunction`] given to [`crate::contact::solve_with_costs`]
//! is evaluated on the internal problem and state (its [`crate::contact::costs::CostContext`]
//! reads internal lengths: [`ContactScale::of`] the file's problem gives `l`), its weighted
//! value is added to the internal objective as is, and the reported objective carries it times
//! `S` ([`ContactScale::objective_to_file`]). Mapping a user term's inputs and derivatives to the
//! file's units would need the term's own power of length, which the trait does not declare.

use std::collections::HashMap;
use std::sync::Arc;

use nalgebra::Point2;

use crate::contact::problem::{ContactProblem, CostKind};
use crate::contact::solution::ContactSolution;
use crate::contact::ContactError;
use crate::geometry::composite::Smoothing;
use crate::geometry::snap_to_grid as snap;
use crate::geometry::{Polygon, Pose};

/// The characteristic length and objective scale of a contact problem (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactScale {
    /// The characteristic length `l`: the object's radius.
    pub length: f64,
    /// The objective scale `S`: the largest `w l^p` over the length-dependent cost terms.
    pub objective: f64,
    /// `C`, the summed weights of the constant terms (kept as they are).
    pub constant: f64,
}

/// The power of length of a cost term's value (module docs).
fn power(kind: &CostKind) -> i32 {
    match kind {
        CostKind::Proximity => 1,
        CostKind::Motion { .. } | CostKind::PathLength { .. } => 2,
        CostKind::Constant => 0,
    }
}

/// Half the largest vertex-to-vertex distance of `polygon`.
fn radius(polygon: &Polygon) -> f64 {
    let v = polygon.vertices();
    let mut d: f64 = 0.0;
    for (n, a) in v.iter().enumerate() {
        for b in &v[n + 1..] {
            d = d.max((a - b).norm());
        }
    }
    0.5 * d
}

/// `v` positive and finite, else 1.
fn usable(v: f64) -> f64 {
    if v.is_finite() && v > 0.0 {
        v
    } else {
        1.0
    }
}

impl ContactScale {
    /// The scale of `problem` (module docs); `l` and `S` are 1 where they would not be positive
    /// and finite (validation lets no such problem through).
    pub fn of(problem: &ContactProblem) -> Self {
        let mut seen: Vec<*const Polygon> = Vec::new();
        let mut l: f64 = 0.0;
        for step in &problem.steps {
            let ptr = Arc::as_ptr(&step.object);
            if seen.last() != Some(&ptr) {
                seen.push(ptr);
                l = l.max(radius(&step.object));
            }
        }
        let l = usable(l);
        let s = problem
            .cost
            .iter()
            .filter(|t| power(&t.kind) > 0)
            .map(|t| t.weight * l.powi(power(&t.kind)))
            .fold(0.0, f64::max);
        let constant = problem
            .cost
            .iter()
            .filter(|t| power(&t.kind) == 0)
            .map(|t| t.weight)
            .sum();
        Self {
            length: l,
            objective: usable(s),
            constant,
        }
    }

    /// The file's exact-check tolerance: `problem.solver.tolerance * l` (module docs).
    pub fn tolerance(problem: &ContactProblem) -> f64 {
        problem.solver.tolerance * Self::of(problem).length
    }

    /// A length from file to internal units, on the grid.
    pub fn length_to_internal(&self, v: f64) -> f64 {
        snap(v / self.length)
    }

    /// A pose from file to internal units (the angle unchanged).
    fn pose_to_internal(&self, p: &Pose) -> Pose {
        Pose::new(
            self.length_to_internal(p.x),
            self.length_to_internal(p.y),
            p.theta,
        )
    }

    /// A polygon from file to internal units.
    fn polygon_to_internal(&self, p: &Polygon) -> Result<Polygon, ContactError> {
        let v = p
            .vertices()
            .iter()
            .map(|q| Point2::new(self.length_to_internal(q.x), self.length_to_internal(q.y)))
            .collect();
        Polygon::new(v).map_err(|e| ContactError::Scale {
            reason: format!("a polygon in internal units: {e}"),
        })
    }

    /// The problem in internal units (module docs): every length divided by `l` and put on
    /// the grid, the cost weights `w l^p / S`; times, angles, tangents and the tolerance as
    /// they are. Steps that share a polygon still share it.
    ///
    /// # Errors
    /// [`ContactError::Scale`] when a polygon is no longer simple on the grid (a polygon whose
    /// features are below `1.5e-11` of the object).
    pub fn to_internal(&self, problem: &ContactProblem) -> Result<ContactProblem, ContactError> {
        let mut p = problem.clone();
        let mut polygons: HashMap<*const Polygon, Arc<Polygon>> = HashMap::new();
        for step in &mut p.steps {
            let key = Arc::as_ptr(&step.object);
            let object = match polygons.get(&key) {
                Some(o) => o.clone(),
                None => {
                    let o = Arc::new(self.polygon_to_internal(&step.object)?);
                    polygons.insert(key, o.clone());
                    o
                }
            };
            step.object = object;
            step.pose = self.pose_to_internal(&step.pose);
            for c in &mut step.contacts {
                c.point_o = Point2::new(
                    self.length_to_internal(c.point_o.x),
                    self.length_to_internal(c.point_o.y),
                );
            }
        }
        p.obstacles = problem
            .obstacles
            .iter()
            .map(|o| self.polygon_to_internal(o))
            .collect::<Result<_, _>>()?;
        let e = &mut p.effector;
        e.start = self.pose_to_internal(&problem.effector.start);
        e.max_speed = problem
            .effector
            .max_speed
            .map(|v| self.length_to_internal(v));
        for t in p.cost.iter_mut().filter(|t| power(&t.kind) > 0) {
            t.weight = t.weight * self.length.powi(power(&t.kind)) / self.objective;
        }
        p.solver.initial_guess = problem
            .solver
            .initial_guess
            .as_ref()
            .map(|g| g.iter().map(|q| self.pose_to_internal(q)).collect());
        p.solver.smoothing = problem.solver.smoothing.map(|r| self.length_to_internal(r));
        Ok(p)
    }

    /// A smoothing of the signed distances from file to internal units.
    pub fn smoothing_to_internal(&self, s: Smoothing) -> Smoothing {
        match s {
            Smoothing::None => Smoothing::None,
            Smoothing::SoftMin { radius } => Smoothing::SoftMin {
                radius: self.length_to_internal(radius),
            },
            Smoothing::Rounded { radius } => Smoothing::Rounded {
                radius: self.length_to_internal(radius),
            },
        }
    }

    /// An objective from internal to file units: `S (J_internal - C) + C`.
    pub fn objective_to_file(&self, internal: f64) -> f64 {
        (internal - self.constant) * self.objective + self.constant
    }

    /// A solution of the internal problem in the file's units: poses, path lengths, surfaces
    /// and `max_violation` times `l`, the objective by [`ContactScale::objective_to_file`];
    /// the status, termination, residuals and the reason's words as they are.
    pub fn solution_to_file(&self, s: &ContactSolution) -> ContactSolution {
        let l = self.length;
        let mut f = s.clone();
        f.effector = s
            .effector
            .iter()
            .map(|p| Pose::new(p.x * l, p.y * l, p.theta))
            .collect();
        f.path_length = s
            .path_length
            .iter()
            .map(|c| c.iter().map(|v| v * l).collect())
            .collect();
        f.surfaces = s
            .surfaces
            .iter()
            .map(|c| c.iter().map(|p| Point2::new(p.x * l, p.y * l)).collect())
            .collect();
        f.max_violation = s.max_violation * l;
        f.objective = self.objective_to_file(s.objective);
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::problem::{Contact, CostTerm, DofSet, EffectorSpec, SolverSpec, Step};
    use nalgebra::Vector2;

    /// A 2 x 1 box (radius `sqrt(5) / 2`) times `a` sliding right, one contact, a motion cost.
    fn slide(a: f64) -> ContactProblem {
        let box_ = Arc::new(
            Polygon::new(vec![
                Point2::new(-a, -0.5 * a),
                Point2::new(a, -0.5 * a),
                Point2::new(a, 0.5 * a),
                Point2::new(-a, 0.5 * a),
            ])
            .unwrap(),
        );
        let steps = (0..=4)
            .map(|k| Step {
                object: box_.clone(),
                pose: Pose::new(0.3 * a * k as f64, 0.0, 0.1 * k as f64),
                h: 1.0,
                contacts: vec![Contact {
                    point_o: Point2::new(-a, 0.1 * a),
                    tangent_o: Vector2::new(0.0, 1.0),
                }],
            })
            .collect();
        ContactProblem {
            name: None,
            effector: EffectorSpec {
                dofs: DofSet::ALL,
                start: Pose::new(-1.7 * a, 0.2 * a, 0.0),
                fix_start: true,
                max_speed: Some(0.7 * a),
                max_turn_rate: Some(0.3),
            },
            steps,
            obstacles: vec![],
            cost: vec![
                CostTerm {
                    weight: 2.0,
                    kind: CostKind::Motion {
                        direction: Vector2::new(0.0, 1.0),
                    },
                },
                CostTerm {
                    weight: 5.0,
                    kind: CostKind::Constant,
                },
            ],
            solver: SolverSpec {
                smoothing: Some(0.05 * a),
                ..SolverSpec::default()
            },
        }
    }

    #[test]
    fn the_length_is_the_object_radius_and_the_objective_its_largest_term() {
        let s = ContactScale::of(&slide(1.0));
        assert!((s.length - 5f64.sqrt() / 2.0).abs() < 1e-15);
        assert!((s.objective - 2.0 * 1.25).abs() < 1e-14);
        let t = ContactScale::of(&slide(1000.0));
        assert!((t.length / s.length - 1000.0).abs() < 1e-9);
        assert!((ContactScale::tolerance(&slide(1000.0)) - 1e-8 * t.length).abs() < 1e-20);
    }

    #[test]
    fn scaled_copies_are_the_same_internal_problem() {
        let base = slide(1.0);
        let internal = ContactScale::of(&base).to_internal(&base).unwrap();
        for a in [1e-3, 25.4, 1000.0, 1024.0] {
            let p = slide(a);
            let q = ContactScale::of(&p).to_internal(&p).unwrap();
            assert_eq!(q, internal, "x {a}");
        }
        // The single length-dependent term has internal weight 1; the constant one its own.
        assert_eq!(internal.cost[0].weight, 1.0);
        assert_eq!(internal.cost[1].weight, 5.0);
        // Shared polygons stay shared.
        assert!(Arc::ptr_eq(
            &internal.steps[0].object,
            &internal.steps[4].object
        ));
    }

    #[test]
    fn solutions_map_back_to_the_file_units() {
        let s = ContactScale {
            length: 4.0,
            objective: 16.0,
            constant: 0.25,
        };
        let mut internal = ContactSolution {
            kind: Default::default(),
            status: crate::nlp::Status::Solved,
            termination: crate::nlp::Termination::not_run(),
            residuals: crate::nlp::Residuals::unknown("test"),
            parameterization: None,
            reason: None,
            objective: 0.5,
            iterations: 3,
            linear_solver: None,
            seconds: 0.0,
            max_violation: 1e-9,
            effector: vec![Pose::new(1.0, -2.0, 0.25)],
            path_length: vec![vec![0.5]],
            surfaces: vec![vec![Point2::new(0.25, 1.0)]],
        };
        let file = s.solution_to_file(&internal);
        assert_eq!(file.effector, vec![Pose::new(4.0, -8.0, 0.25)]);
        assert_eq!(file.path_length, vec![vec![2.0]]);
        assert_eq!(file.surfaces, vec![vec![Point2::new(1.0, 4.0)]]);
        assert_eq!(file.objective, 16.0 * 0.25 + 0.25);
        assert_eq!(file.max_violation, 4e-9);
        internal.effector.clear();
        assert!(s.solution_to_file(&internal).effector.is_empty());
    }
}

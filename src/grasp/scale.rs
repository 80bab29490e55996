//! The internal units of the gripper design: lengths in units of the problem's characteristic
//! length `l` (the mean object radius: the mean over the objects of half their diameter),
//! forces in units of the preload `F`.
//!
//! Units are arbitrary, and Problem (3.1)'s metric `(r'r + q'q) / L^2` with a unit spring
//! constant mixes rotations and translations, and forces and lengths, so it is not invariant
//! under a change of units by itself: the same three parts in mm and in cm would give different
//! grippers. The NLP, the grasp QPs, the jaw construction and the verification therefore all
//! work on the [`Scale::to_internal`] problem, whose objects have mean radius 1 and whose
//! preload is 1 (a wrench `[fx, fy, tau]` becomes `[fx / F, fy / F, tau / (F l)]`; the
//! torque-robust Problem (3.5) at `w = [0, 0, +-1]` is the unit torque `F l` in the file's
//! units). Multiplying every length by 10, or the preload and the wrench by 25, gives the same
//! internal problem up to rounding, hence the same design scaled, the same statuses and costs.
//!
//! Internal coordinates are rounded to a grid of `2^-36` (a relative `1.5e-11` of the
//! largest object, far below every tolerance): `10 x / (10 l)` and `x / l` differ in their
//! last bits, which on these non-smooth NLPs is enough to send a run elsewhere; on the grid
//! they are the same number (unless they straddle a grid midpoint), so a problem and its
//! scaled copy run the same iterations.
//!
//! Why the mean radius: the metric's translations and rotations, and the torque-robust unit
//! torque, weigh against `J_PC` by powers of `l`; objects of radius about 1 (the thesis's
//! examples) then keep the balance of their own units.
//!
//! What is written: poses, openings, jaw polygons and `max_violation` in the file's units (the
//! internal values times `l`); `t` as is; `quality` and `cost` are the internal (dimensionless)
//! values: `J_G*` of each object computed in internal units, and `J_PC` of the internal contact
//! points, i.e. `J_PC / l^2` in the file's units.

use nalgebra::Point2;

use crate::geometry::snap_to_grid as snap;
use crate::geometry::{Polygon, Pose};
use crate::grasp::config::ObjectGrasp;
use crate::grasp::problem::GraspProblem;

/// The characteristic length and force of a problem (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// The characteristic length `l`: the mean object radius.
    pub length: f64,
    /// The characteristic force: the preload `F`.
    pub force: f64,
}

impl Scale {
    /// The scale of `problem`: `l` its mean object radius, `F` its preload (each 1 when not
    /// positive and finite, which validation does not let through).
    pub fn of(problem: &GraspProblem) -> Self {
        let usable = |v: f64| if v.is_finite() && v > 0.0 { v } else { 1.0 };
        let radius = |o: &crate::grasp::problem::DesignObject| {
            let v = o.object.polygon.vertices();
            let mut d: f64 = 0.0;
            for a in v {
                for b in v {
                    d = d.max((a - b).norm());
                }
            }
            0.5 * d
        };
        let n = problem.objects.len().max(1) as f64;
        let mean = problem.objects.iter().map(radius).sum::<f64>() / n;
        Self {
            length: usable(mean),
            force: usable(problem.preload),
        }
    }

    /// The problem in internal units (module docs). A polygon that cannot be rebuilt scaled
    /// (it cannot happen for a valid one: scaling keeps simplicity) keeps the file's.
    pub fn to_internal(&self, problem: &GraspProblem) -> GraspProblem {
        let l = self.length;
        let mut p = problem.clone();
        p.preload = snap(problem.preload / self.force);
        p.wrench = [
            snap(problem.wrench[0] / self.force),
            snap(problem.wrench[1] / self.force),
            snap(problem.wrench[2] / (self.force * l)),
        ];
        for o in &mut p.objects {
            let scale = |v: &Point2<f64>| Point2::new(snap(v.x / l), snap(v.y / l));
            o.object.vertices_as_written = o.object.vertices_as_written.iter().map(scale).collect();
            let stored: Vec<Point2<f64>> = o.object.polygon.vertices().iter().map(scale).collect();
            if let Ok(polygon) = Polygon::new(o.object.vertices_as_written.clone()) {
                o.object.polygon = polygon;
            } else if let Ok(polygon) = Polygon::new(stored) {
                o.object.polygon = polygon;
            }
            o.pose = Pose::new(snap(o.pose.x / l), snap(o.pose.y / l), o.pose.theta);
        }
        p
    }

    /// A grasp from internal to file units.
    pub fn grasp_to_file(&self, g: &ObjectGrasp) -> ObjectGrasp {
        let l = self.length;
        ObjectGrasp {
            effector: Pose::new(g.effector.x * l, g.effector.y * l, g.effector.theta),
            opening: g.opening * l,
            t: g.t.clone(),
        }
    }

    /// A grasp from file to internal units.
    pub(crate) fn grasp_to_internal(&self, g: &ObjectGrasp) -> ObjectGrasp {
        let l = self.length;
        ObjectGrasp {
            effector: Pose::new(g.effector.x / l, g.effector.y / l, g.effector.theta),
            opening: g.opening / l,
            t: g.t.clone(),
        }
    }

    /// Polygon vertices from internal to file units.
    pub(crate) fn points_to_file(&self, v: &[[f64; 2]]) -> Vec<[f64; 2]> {
        v.iter()
            .map(|p| [p[0] * self.length, p[1] * self.length])
            .collect()
    }

    /// Polygon vertices as points from file to internal units.
    pub(crate) fn vertices_to_internal(&self, v: &[Point2<f64>]) -> Vec<Point2<f64>> {
        v.iter().map(|p| p / self.length).collect()
    }

    /// A length from internal to file units.
    pub(crate) fn length_to_file(&self, v: f64) -> f64 {
        v * self.length
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::nlp::max_diameter;
    use crate::io::{parse_str, Format, Problem};

    fn problem(side: f64, preload: f64) -> GraspProblem {
        let text = format!(
            r#"
kind = "grasp"
preload = {preload}
wrench = [0.0, {w}, {tau}]
[[objects]]
polygon = [[0.0, 0.0], [{side}, 0.0], [{side}, {side}], [0.0, {side}]]
pose = [{x}, 0.0, 0.5]
contacts = [{{ edge = 3, jaw = 0 }}, {{ edge = 1, jaw = 1 }}]
"#,
            w = 0.1 * preload,
            tau = 0.01 * preload * side,
            x = 3.0 * side,
        );
        match parse_str(&text, Format::Toml, "t.toml".as_ref()).unwrap() {
            Problem::Grasp(p) => p,
            _ => unreachable!(),
        }
    }

    #[test]
    fn scaled_problems_have_the_same_internal_form() {
        let a = problem(1.0, 1.0);
        let b = problem(10.0, 25.0);
        let (sa, sb) = (Scale::of(&a), Scale::of(&b));
        assert!((sb.length / sa.length - 10.0).abs() < 1e-12);
        assert_eq!(sb.force, 25.0);
        let (ia, ib) = (sa.to_internal(&a), sb.to_internal(&b));
        assert!((ia.preload - ib.preload).abs() < 1e-15);
        for c in 0..3 {
            assert!((ia.wrench[c] - ib.wrench[c]).abs() < 1e-12, "{c}");
        }
        let (va, vb) = (
            ia.objects[0].object.polygon.vertices(),
            ib.objects[0].object.polygon.vertices(),
        );
        // On the internal grid the two are the same numbers, bit for bit.
        assert_eq!(va, vb);
        assert_eq!(ia.objects[0].pose, ib.objects[0].pose);
        assert_eq!(ia.wrench, ib.wrench);
        // One object: its radius is the unit.
        assert!((max_diameter(&ia) - 2.0).abs() < 1e-9);
        let g = ObjectGrasp {
            effector: Pose::new(1.0, 2.0, 0.3),
            opening: 0.5,
            t: vec![0.25],
        };
        let back = sb.grasp_to_internal(&sb.grasp_to_file(&g));
        assert!((back.effector.x - 1.0).abs() < 1e-12 && (back.opening - 0.5).abs() < 1e-12);
    }
}

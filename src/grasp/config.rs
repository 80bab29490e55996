//! A gripper configuration per object and the frames it defines (thesis Sec. 3.1.1).
//!
//! For object `k` the effector frame `E` has world pose `effector` and the jaws are `opening`
//! (`gamma[k]`) apart: jaw 0's frame `E_0` is `E` moved by `-gamma/2` along `E`'s x axis, jaw
//! 1's frame `E_1` by `+gamma/2` (the file contract). Jaw 0 closes along `+x`, jaw 1 along `-x`.
//! The jaw shapes are the same for every object; only the configuration differs.

use nalgebra::Point2;

use crate::geometry::Pose;
use crate::grasp::problem::{DesignObject, Jaw};

/// The configuration of the gripper grasping one object.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectGrasp {
    /// The effector frame's pose in the world, `(p_E^W[k], theta_E[k])`.
    pub effector: Pose,
    /// The jaw opening `gamma[k]`.
    pub opening: f64,
    /// The contacts' edge positions `t_i[k]` in `[0, 1]`, in the object's contact order.
    pub t: Vec<f64>,
}

/// The world pose of jaw `jaw`'s frame: `E` moved by `-gamma/2` (jaw 0) or `+gamma/2` (jaw 1)
/// along `E`'s own x axis.
pub(crate) fn jaw_frame(effector: &Pose, opening: f64, jaw: Jaw) -> Pose {
    let offset = -jaw.closing_sign() * 0.5 * opening;
    effector.compose(&Pose::new(offset, 0.0, 0.0))
}

/// The pose of the object's frame in jaw `jaw`'s frame: `E_j^{-1} * O`.
pub fn object_pose_in_jaw(object: &DesignObject, grasp: &ObjectGrasp, jaw: Jaw) -> Pose {
    jaw_frame(&grasp.effector, grasp.opening, jaw)
        .inverse()
        .compose(&object.pose)
}

/// Contact `i`'s point `p_i^{E_j}[k]` in the frame of the jaw it belongs to.
pub fn contact_in_jaw(object: &DesignObject, grasp: &ObjectGrasp, i: usize) -> Point2<f64> {
    let c = &object.object.contacts[i];
    let p_o = object.object.contact_point(c.edge, grasp.t[i]);
    object_pose_in_jaw(object, grasp, c.jaw).transform_point(&p_o)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Polygon;
    use crate::grasp::problem::{EdgeContact, GraspObject};

    #[test]
    fn jaw_frames_straddle_the_effector() {
        let e = Pose::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
        let j0 = jaw_frame(&e, 2.0, Jaw::Zero);
        let j1 = jaw_frame(&e, 2.0, Jaw::One);
        // E's x axis points along world +y: jaw 0 sits one unit below, jaw 1 one above.
        assert!((j0.x - 1.0).abs() < 1e-12 && (j0.y - 1.0).abs() < 1e-12);
        assert!((j1.x - 1.0).abs() < 1e-12 && (j1.y - 3.0).abs() < 1e-12);
    }

    #[test]
    fn square_contacts_land_on_the_jaw_origins() {
        let v: Vec<Point2<f64>> = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
            .iter()
            .map(|p| Point2::new(p[0], p[1]))
            .collect();
        let object = DesignObject {
            object: GraspObject {
                polygon: Polygon::new(v.clone()).unwrap(),
                vertices_as_written: v,
                contacts: vec![
                    EdgeContact {
                        edge: 3,
                        t: 0.5,
                        jaw: Jaw::Zero,
                    },
                    EdgeContact {
                        edge: 1,
                        t: 0.5,
                        jaw: Jaw::One,
                    },
                ],
            },
            pose: Pose::new(5.0, 0.0, 0.0),
            t_given: vec![true, true],
            auto: None,
        };
        let grasp = ObjectGrasp {
            effector: Pose::new(5.0, 0.0, 0.0),
            opening: 2.0,
            t: vec![0.5, 0.5],
        };
        let p0 = contact_in_jaw(&object, &grasp, 0);
        let p1 = contact_in_jaw(&object, &grasp, 1);
        assert!(p0.coords.norm() < 1e-12, "{p0}");
        assert!(p1.coords.norm() < 1e-12, "{p1}");
    }
}

//! Rigid planar poses and the derivatives of transformed points with respect to them.
//!
//! Convention (the file contract): a pose `[x, y, theta]` maps a point `l` of its own frame to
//! `R(theta) l + [x, y]` in the parent (usually world) frame. The inverse maps a parent point `w`
//! to `R(-theta) (w - [x, y])`.

use nalgebra::{Matrix2, Matrix2x3, Point2, Vector2};
use serde::{Deserialize, Serialize};

/// A rigid planar pose: position `(x, y)` and orientation `theta` (radians) of a frame in its
/// parent frame. Serialized as the array `[x, y, theta]` (the file contract's form).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(from = "[f64; 3]", into = "[f64; 3]")]
pub struct Pose {
    /// Position of the frame's origin along the parent's x axis.
    pub x: f64,
    /// Position of the frame's origin along the parent's y axis.
    pub y: f64,
    /// Orientation of the frame in the parent, radians, counter-clockwise.
    pub theta: f64,
}

impl From<[f64; 3]> for Pose {
    fn from(a: [f64; 3]) -> Self {
        Self::from_array(a)
    }
}

impl From<Pose> for [f64; 3] {
    fn from(p: Pose) -> Self {
        p.to_array()
    }
}

impl Pose {
    /// A pose from its three coordinates.
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// The identity pose (the frame coincides with its parent).
    pub const fn identity() -> Self {
        Self::new(0.0, 0.0, 0.0)
    }

    /// A pose from `[x, y, theta]`.
    pub(crate) const fn from_array(a: [f64; 3]) -> Self {
        Self::new(a[0], a[1], a[2])
    }

    /// The pose as `[x, y, theta]`.
    pub const fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.theta]
    }

    /// The frame's origin in the parent frame.
    pub fn translation(&self) -> Vector2<f64> {
        Vector2::new(self.x, self.y)
    }

    /// The rotation matrix `R(theta)`.
    pub fn rotation(&self) -> Matrix2<f64> {
        rotation(self.theta)
    }

    /// Maps a point of this frame into the parent: `R(theta) l + p`.
    pub fn transform_point(&self, l: &Point2<f64>) -> Point2<f64> {
        Point2::from(self.rotation() * l.coords + self.translation())
    }

    /// Maps a direction of this frame into the parent: `R(theta) d`.
    pub fn transform_vector(&self, d: &Vector2<f64>) -> Vector2<f64> {
        self.rotation() * d
    }

    /// Maps a parent point into this frame: `R(-theta) (w - p)`.
    pub fn inverse_transform_point(&self, w: &Point2<f64>) -> Point2<f64> {
        Point2::from(self.rotation().transpose() * (w.coords - self.translation()))
    }

    /// Maps a parent direction into this frame: `R(-theta) d`.
    pub fn inverse_transform_vector(&self, d: &Vector2<f64>) -> Vector2<f64> {
        self.rotation().transpose() * d
    }

    /// The composition `self * other`: first `other`, then `self` (a point of `other`'s frame
    /// mapped to `self`'s parent).
    pub fn compose(&self, other: &Pose) -> Pose {
        let p = self.transform_point(&Point2::new(other.x, other.y));
        Pose::new(p.x, p.y, self.theta + other.theta)
    }

    /// The inverse pose: the parent as seen from this frame.
    pub fn inverse(&self) -> Pose {
        let p = self.rotation().transpose() * (-self.translation());
        Pose::new(p.x, p.y, -self.theta)
    }

    /// The derivative of `transform_point(l)` with respect to `(x, y, theta)`, a 2x3 matrix:
    /// `[I | R'(theta) l]` with `R'(theta) l = R(theta) [-l_y, l_x]`.
    pub(crate) fn transform_point_jacobian(&self, l: &Point2<f64>) -> Matrix2x3<f64> {
        let rl = self.rotation() * l.coords;
        Matrix2x3::new(1.0, 0.0, -rl.y, 0.0, 1.0, rl.x)
    }

    /// The derivative of `inverse_transform_point(w)` with respect to the pose `(x, y, theta)`,
    /// a 2x3 matrix: `[-R(-theta) | d/dtheta R(-theta) (w - p)]`; the derivative with respect to
    /// `w` itself is `R(-theta)` (see [`Pose::inverse_transform_vector`]).
    pub(crate) fn inverse_transform_point_jacobian(&self, w: &Point2<f64>) -> Matrix2x3<f64> {
        let rt = self.rotation().transpose();
        let local = rt * (w.coords - self.translation());
        // d/dtheta of R(-theta) v = -J R(-theta) v with J the +90 degree turn, i.e. [l_y, -l_x].
        Matrix2x3::new(
            -rt[(0, 0)],
            -rt[(0, 1)],
            local.y,
            -rt[(1, 0)],
            -rt[(1, 1)],
            -local.x,
        )
    }
}

/// The rotation matrix of angle `theta` (radians, counter-clockwise).
pub fn rotation(theta: f64) -> Matrix2<f64> {
    let (s, c) = theta.sin_cos();
    Matrix2::new(c, -s, s, c)
}

/// The vector turned by +90 degrees: `[-v_y, v_x]`.
pub fn perp(v: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn serializes_as_the_contract_array() {
        let p = Pose::new(0.1, -2.0, 1.0 / 3.0);
        let text = serde_json::to_string(&p).unwrap();
        assert_eq!(text, serde_json::to_string(&p.to_array()).unwrap());
        assert_eq!(serde_json::from_str::<Pose>(&text).unwrap(), p);
        assert!(serde_json::from_str::<Pose>("[1.0, 2.0]").is_err());
    }

    #[test]
    fn inverse_round_trips() {
        let pose = Pose::new(0.3, -1.2, 0.7);
        let l = Point2::new(0.5, 2.0);
        let w = pose.transform_point(&l);
        // nalgebra implements approx 0.5's traits, the crate's dev-dependency is approx 0.7:
        // compare distances.
        assert!((pose.inverse_transform_point(&w) - l).norm() < 1e-12);
        assert!((pose.inverse().transform_point(&w) - l).norm() < 1e-12);
        let id = pose.compose(&pose.inverse());
        assert_relative_eq!(id.x, 0.0, epsilon = 1e-12);
        assert_relative_eq!(id.y, 0.0, epsilon = 1e-12);
        assert_relative_eq!(id.theta, 0.0, epsilon = 1e-12);
    }

    #[test]
    fn jacobians_match_central_differences() {
        let pose = Pose::new(0.3, -1.2, 0.7);
        let l = Point2::new(0.5, 2.0);
        let jt = pose.transform_point_jacobian(&l);
        let ji = pose.inverse_transform_point_jacobian(&l);
        let h = 1e-6;
        for c in 0..3 {
            let mut a = pose.to_array();
            let mut b = pose.to_array();
            a[c] += h;
            b[c] -= h;
            let (pa, pb) = (Pose::from_array(a), Pose::from_array(b));
            let dt = (pa.transform_point(&l) - pb.transform_point(&l)) / (2.0 * h);
            let di = (pa.inverse_transform_point(&l) - pb.inverse_transform_point(&l)) / (2.0 * h);
            for r in 0..2 {
                assert_relative_eq!(jt[(r, c)], dt[r], epsilon = 1e-8);
                assert_relative_eq!(ji[(r, c)], di[r], epsilon = 1e-8);
            }
        }
    }
}

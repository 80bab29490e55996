//! The result of a signed-distance query against a [`Composite`] and its derivatives.

use super::smooth::Blend;
use super::Composite;
use nalgebra::{Point2, Vector2};

/// The closest boundary feature of a member's polygon (indices in the stored counter-clockwise
/// order of [`Polygon::vertices`](crate::geometry::Polygon::vertices)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feature {
    /// The interior of edge `e` (from vertex `e` to vertex `e + 1`).
    Edge(usize),
    /// Vertex `v`.
    Vertex(usize),
}

/// A second member involved in the closest point: the closest point of the union's boundary is
/// where an edge of [`SdfQuery::member`] crosses edge `edge` of this member (a corner of the
/// union that no single member has; only inside queries can land there). The distance then
/// depends on both members' poses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Index of the crossing member in the composite.
    pub member: usize,
    /// Its owner tag.
    pub owner: usize,
    /// The crossing edge of its polygon.
    pub edge: usize,
    /// The crossing point in that member's own frame.
    pub closest_local: Point2<f64>,
    /// `w_B n_B`: the part of the point gradient carried by this edge's normal (see
    /// [`SdfQuery::pose_gradients`]).
    pub(super) coef: Vector2<f64>,
}

/// The result of one signed-distance query.
///
/// Derivatives. Away from ridges (points with two or more closest boundary points, Appendix A)
/// the distance is differentiable:
/// - with respect to the query point, [`SdfQuery::gradient_point`], a unit vector pointing away
///   from the union (towards increasing distance);
/// - with respect to the pose `(x, y, theta)` of the member owning the closest feature,
///   [`SdfQuery::gradient_member_pose`]; at a [`Crossing`] also of the crossing member
///   ([`SdfQuery::pose_gradients`] gives both). No other member's pose affects the distance
///   locally.
///
/// On ridges the returned derivatives are those of one of the closest features (a one-sided
/// derivative); on the boundary itself (the point within `1e-12` times the coordinates'
/// magnitude of its closest point) the gradient is taken as the outward normal of the closest
/// edge (at a vertex, the normalized mean of its two edges' normals). At a crossing of nearly
/// parallel edges (`|det| <= 1e-9` of their unit normals) no [`Crossing`] is reported: the
/// derivatives are the one-sided ones of this member's edge.
///
/// Smoothed queries ([`Smoothing::SoftMin`](super::Smoothing::SoftMin)): `distance` is the smoothed value, the gradients are
/// exact for it, and it can depend on the poses of several members (up to
/// [`MAX_BLEND_FEATURES`](super::MAX_BLEND_FEATURES) features, two members each): use [`SdfQuery::pose_gradients_all`] or
/// [`SdfQuery::for_each_pose_gradient`]. `member`, `feature`, `closest_local`, `closest` and
/// `crossing` still describe the single nearest feature; [`SdfQuery::exact_distance`] is the
/// exact SDF. With [`Smoothing::Rounded`](super::Smoothing::Rounded), `distance` is the exact value minus the radius and
/// every derivative is the exact one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SdfQuery {
    /// Signed distance: `< 0` inside the union, `> 0` outside, `|distance|` the distance to the
    /// union's boundary. `+inf` when every member is excluded (then the other fields are
    /// meaningless: `member == usize::MAX`, gradients zero).
    pub distance: f64,
    /// Index (in the composite) of the member owning the closest boundary feature.
    pub member: usize,
    /// That member's owner tag.
    pub owner: usize,
    /// The closest feature of that member's polygon.
    pub feature: Feature,
    /// The closest boundary point in that member's own frame.
    pub closest_local: Point2<f64>,
    /// The closest boundary point in the composite frame.
    pub closest: Point2<f64>,
    /// When the closest point is a crossing of two members' edges, the other member.
    pub crossing: Option<Crossing>,
    pub(super) gradient: Vector2<f64>,
    /// `w_A n_A`: the covector whose pairing with the member point's velocity gives the
    /// distance's change (equal to the point gradient except at crossings).
    pub(super) coef: Vector2<f64>,
    /// The exact signed distance (equal to `distance` without smoothing).
    pub(super) exact: f64,
    /// Smoothed queries blending several features: every member's share of the pose
    /// derivative (empty otherwise; then `coef` and `crossing` give it).
    pub(super) blend: Blend,
}

impl SdfQuery {
    pub(super) fn empty() -> Self {
        Self {
            distance: f64::INFINITY,
            member: usize::MAX,
            owner: usize::MAX,
            feature: Feature::Vertex(0),
            closest_local: Point2::origin(),
            closest: Point2::origin(),
            crossing: None,
            gradient: Vector2::zeros(),
            coef: Vector2::zeros(),
            exact: f64::INFINITY,
            blend: Blend::EMPTY,
        }
    }

    /// The exact signed distance (equals [`SdfQuery::distance`] without smoothing).
    pub fn exact_distance(&self) -> f64 {
        self.exact
    }

    /// How many boundary features the value blends: 1 for exact queries and wherever the
    /// smoothed value equals the exact one, 0 when every member is excluded.
    pub fn blended_features(&self) -> usize {
        if !self.is_finite() {
            0
        } else if self.blend.len == 0 {
            1
        } else {
            self.blend.features as usize
        }
    }

    /// True unless every member was excluded.
    pub fn is_finite(&self) -> bool {
        self.distance.is_finite()
    }

    /// `d distance / d p` (composite frame): unit, pointing away from the union. Undefined on
    /// ridges (a one-sided value is returned) and on the boundary (the edge normal is returned).
    pub fn gradient_point(&self) -> Vector2<f64> {
        self.gradient
    }

    /// `d distance / d (x, y, theta)` of the pose of [`SdfQuery::member`], from
    /// `-c^T (d closest / d pose)` with the closest point held fixed in the member's frame and
    /// `c` the point gradient (at a crossing, its component along this member's edge normal).
    /// For a smoothed query blending several features, the sum of this member's shares (other
    /// members' poses matter too: see [`SdfQuery::pose_gradients_all`]).
    pub fn gradient_member_pose(&self, composite: &Composite) -> [f64; 3] {
        if !self.is_finite() {
            return [0.0; 3];
        }
        if self.blend.len > 0 {
            return self.blend_gradient(composite, self.member as u32, 0);
        }
        pose_gradient(composite, self.member, &self.closest_local, &self.coef)
    }

    /// The sum of member `m`'s contributions from index `from` on.
    fn blend_gradient(&self, composite: &Composite, m: u32, from: usize) -> [f64; 3] {
        let mut g = [0.0; 3];
        for c in &self.blend.as_slice()[from..] {
            if c.member == m {
                let gi = pose_gradient(composite, m as usize, &c.local, &c.coef);
                for k in 0..3 {
                    g[k] += gi[k];
                }
            }
        }
        g
    }

    /// Calls `f(member index, d distance / d (x, y, theta))` once for every member whose pose
    /// the distance depends on locally (exact queries: one or two, see
    /// [`SdfQuery::pose_gradients`]; smoothed queries: every member owning a blended feature).
    /// No allocation.
    pub fn for_each_pose_gradient(
        &self,
        composite: &Composite,
        mut f: impl FnMut(usize, [f64; 3]),
    ) {
        if !self.is_finite() {
            return;
        }
        if self.blend.len == 0 {
            for (m, g) in self.pose_gradients(composite).into_iter().flatten() {
                f(m, g);
            }
            return;
        }
        let items = self.blend.as_slice();
        for (i, c) in items.iter().enumerate() {
            if items[..i].iter().all(|o| o.member != c.member) {
                f(
                    c.member as usize,
                    self.blend_gradient(composite, c.member, i),
                );
            }
        }
    }

    /// Every `(member index, d distance / d (x, y, theta))` the distance depends on locally,
    /// into `out` (cleared first; no allocation once `out` has capacity for
    /// `2 * MAX_BLEND_FEATURES` entries). Complete for exact and smoothed queries alike.
    pub fn pose_gradients_all(&self, composite: &Composite, out: &mut Vec<(usize, [f64; 3])>) {
        out.clear();
        self.for_each_pose_gradient(composite, |m, g| out.push((m, g)));
    }

    /// Every pose that the distance depends on locally, as `(member index, d distance /
    /// d (x, y, theta))`: the owning member and, at a crossing, the crossing member.
    ///
    /// At a crossing `x` of edge lines `n_A . x = a`, `n_B . x = b`, write the point gradient
    /// `g = w_A n_A + w_B n_B`; moving member `A`'s pose moves its line by `n_A . v_A` (the
    /// velocity of the material point at `x`), so `d distance = -w_A n_A . v_A - w_B n_B . v_B`.
    ///
    /// For a smoothed query blending several features this lists only the first two members
    /// involved and is incomplete when more are: smoothed callers use
    /// [`SdfQuery::pose_gradients_all`] or [`SdfQuery::for_each_pose_gradient`].
    pub fn pose_gradients(&self, composite: &Composite) -> [Option<(usize, [f64; 3])>; 2] {
        if !self.is_finite() {
            return [None, None];
        }
        if self.blend.len > 0 {
            let mut out = [None, None];
            let mut n = 0;
            self.for_each_pose_gradient(composite, |m, g| {
                if n < 2 {
                    out[n] = Some((m, g));
                    n += 1;
                }
            });
            return out;
        }
        let first = Some((self.member, self.gradient_member_pose(composite)));
        let second = self.crossing.map(|c| {
            (
                c.member,
                pose_gradient(composite, c.member, &c.closest_local, &c.coef),
            )
        });
        [first, second]
    }
}

fn pose_gradient(
    c: &Composite,
    member: usize,
    local: &Point2<f64>,
    coef: &Vector2<f64>,
) -> [f64; 3] {
    let j = c.members[member].pose.transform_point_jacobian(local);
    let g = -(coef.transpose() * j);
    [g[0], g[1], g[2]]
}

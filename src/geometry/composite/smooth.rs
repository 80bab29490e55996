//! Optional smoothing of the composite's signed distance (thesis Sec. 2.7 and Appendix A: the
//! SDF has ridges, manifolds of points with two or more closest boundary points, where its
//! gradient jumps; they trouble the NLP solver).
//!
//! # Soft minimum ([`Smoothing::SoftMin`])
//!
//! Write `u(p) = |phi(p)| = min_i d_i(p)`, where the `d_i` are the distances to the boundary
//! *features* on `p`'s side: outside the union, the member edges (segments) of the non-excluded
//! members; inside, the pieces of the union's boundary. Each `d_i` is smooth wherever `p` is not
//! on segment `i`, so the only non-smoothness of `u` off the boundary is the `min` (the ridges).
//! It is replaced by the value `s` defined implicitly by
//!
//! ```text
//! sum_i psi((s - d_i) / h(d_i)) = 1,   psi(t) = (1 + t)^2 for t > -1, 0 for t <= -1,
//! h(d) = d r / (d + r)                 (r: the radius)
//! ```
//!
//! and the smoothed signed distance is `sign(phi) s`. Properties (proofs are one line each):
//! - A single feature gives `s = d` (`psi(0) = 1`). Feature `i` contributes only while
//!   `d_i - h(d_i) < s`, so features farther than `d* = (u + sqrt(u^2 + 4 u r)) / 2` never do: a
//!   window search in the existing hierarchy finds them all, and `s` equals the exact distance
//!   wherever only one feature is in the window, in particular on a neighbourhood of the boundary
//!   away from the union's corners.
//! - Bias: `u - min(r, u) < u - h(u) < s <= u`, i.e. `0 <= |phi| - |s| < min(r, |phi|)`. So the sign
//!   is exact everywhere and the smoothed function is zero exactly where `phi` is (the zero set,
//!   the shape itself, is unchanged); outside, `s <= phi`, so a point feasible for the smoothed
//!   non-penetration constraint `s >= 0` is feasible for the exact one.
//! - Smoothness: `psi` is C1 (also at `t = -1`, where features enter the window with zero
//!   weight), `d(psi)/ds > 0` on the active features, so by the implicit function theorem `s` is
//!   C1 in the `d_i`, hence in the point and in every member pose, away from the boundary. Across
//!   the boundary it is C1 along the interior of the union's edges (one feature on both sides).
//!   It is *not* differentiable at the union's corners themselves: no C1 function with a
//!   non-vanishing gradient has a zero set with a corner, and the zero set is kept exact.
//!   Near a corner the blending window is wide (`h(d) ~ d`), far from the boundary it is `~ r`
//!   wide: ridges become smooth bends of width about `min(r, distance to the corner)`.
//! - Derivatives (exact for `s`): `ds/dd_i = w_i = psi'_i (1 + t_i h'_i) / h_i / sum_j psi'_j /
//!   h_j` with `t_i = (s - d_i) / h_i`, `h'(d) = r^2 / (d + r)^2`; the gradient with respect to
//!   the point and each pose is the `w_i`-weighted sum of the features' exact gradients, so a
//!   query can depend on several members' poses (see `SdfQuery::pose_gradients_all`).
//! - Given the active set, the equation is a quadratic in `s`, solved in closed form; the active
//!   set is found like a simplex projection (sorted features, admitted while they contribute).
//!
//! Limits: the features are segments, so where two features have the same closest point (the
//! two edges at a member's convex vertex, two collinear pieces of one union edge) the blend
//! lowers `|s|` although the exact SDF is smooth there (still C1, still within the bound). At
//! most [`MAX_BLEND_FEATURES`] features are blended (the nearest ones); beyond that, which no
//! radius small relative to the features makes likely, the farthest are dropped and the value
//! can jump by less than their (small) weight times the radius. Outside, hidden member edges
//! (inside other members) are features too; they only add to the (bounded) bias.
//!
//! # Rounding ([`Smoothing::Rounded`])
//!
//! `phi - r`: the signed distance to the union grown by `r` outside (exact there, a lower bound
//! of its magnitude inside), with exactly the exact derivatives. It rounds the zero set's
//! *convex* corners (arcs of radius `r`) and puts the interior ridges that start at those corners
//! at depth `>= r`, but the function has the same ridges as `phi`: the ridges that start at the
//! union's *concave* corners (the zig-zag corners of a discretized sweep, Fig. A-2) still cross
//! the new zero set. It is a clearance margin more than a smoothing; for the contact NLP, whose
//! active constraints sit at the boundary from outside near those concave corners, use
//! `SoftMin`.

use super::frame::Frame;
use super::{Composite, SdfQuery};
use nalgebra::{Point2, Vector2};

/// Settings of a composite's signed-distance queries.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SdfSettings {
    /// Optional smoothing of the distance (default [`Smoothing::None`]: the exact SDF).
    pub smoothing: Smoothing,
}

/// How (whether) to smooth the signed distance's ridges (Appendix A). A radius that is not
/// finite and positive means no smoothing.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Smoothing {
    /// The exact signed distance (the default).
    #[default]
    None,
    /// A compact-support soft minimum over the boundary features within a window (module docs):
    /// C1 across ridges, same sign and same zero set as the exact SDF, magnitude lower by less
    /// than `min(radius, |exact|)`.
    SoftMin {
        /// The blending radius `r` (composite-frame length units): far from the boundary,
        /// features within about `r` of the nearest are blended.
        radius: f64,
    },
    /// The exact SDF minus `radius` (module docs): rounds convex corners of the zero set,
    /// removes no ridge of the function.
    Rounded {
        /// The rounding radius (length units).
        radius: f64,
    },
}

/// The most boundary features one smoothed query blends (the nearest ones are kept).
pub const MAX_BLEND_FEATURES: usize = 8;

/// Contributions: one per feature, two at a union corner where two members' edges cross.
pub(crate) const MAX_CONTRIBUTIONS: usize = 2 * MAX_BLEND_FEATURES;

/// One member's share of a smoothed query's pose derivative: `-coef^T d x / d pose` at the
/// member-frame point `local`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Contribution {
    pub member: u32,
    pub local: Point2<f64>,
    pub coef: Vector2<f64>,
}

/// The contributions of a smoothed query (empty: the query is exact, or one feature only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Blend {
    pub len: u8,
    pub features: u8,
    pub items: [Contribution; MAX_CONTRIBUTIONS],
}

impl Blend {
    pub const EMPTY: Blend = Blend {
        len: 0,
        features: 0,
        items: [Contribution {
            member: 0,
            local: Point2::new(0.0, 0.0),
            coef: Vector2::new(0.0, 0.0),
        }; MAX_CONTRIBUTIONS],
    };

    #[inline]
    pub fn push(&mut self, member: usize, local: Point2<f64>, coef: Vector2<f64>) {
        if (self.len as usize) < MAX_CONTRIBUTIONS {
            self.items[self.len as usize] = Contribution {
                member: member as u32,
                local,
                coef,
            };
            self.len += 1;
        }
    }

    pub fn as_slice(&self) -> &[Contribution] {
        &self.items[..self.len as usize]
    }
}

/// The features found in a query's window, sorted by distance (fixed capacity, no allocation).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Window {
    pub len: usize,
    /// `(squared distance, feature index, parameter along the feature)`.
    pub items: [(f64, u32, f64); MAX_BLEND_FEATURES],
    reach2: f64,
}

impl Window {
    pub fn new(reach: f64) -> Self {
        Self {
            len: 0,
            items: [(0.0, 0, 0.0); MAX_BLEND_FEATURES],
            reach2: reach * reach,
        }
    }

    /// The current search bound (squared): the window, or the farthest kept item when full.
    #[inline]
    pub fn bound(&self) -> f64 {
        if self.len == MAX_BLEND_FEATURES {
            self.items[MAX_BLEND_FEATURES - 1].0.min(self.reach2)
        } else {
            self.reach2
        }
    }

    /// Offers an item; returns the new search bound. Ties keep the earlier item.
    #[inline]
    pub fn offer(&mut self, d2: f64, index: u32, t: f64) -> f64 {
        if d2 < self.bound() {
            let mut i = self.len.min(MAX_BLEND_FEATURES - 1);
            if self.len < MAX_BLEND_FEATURES {
                self.len += 1;
            }
            // Insertion into the sorted prefix, dropping the farthest when full.
            while i > 0 && self.items[i - 1].0 > d2 {
                self.items[i] = self.items[i - 1];
                i -= 1;
            }
            self.items[i] = (d2, index, t);
        }
        self.bound()
    }
}

/// `d*`: features at distance `>= d*` never contribute when the nearest is at `u` (radius `r`).
#[inline]
pub(crate) fn window_reach(u: f64, r: f64) -> f64 {
    0.5 * (u + (u * u + 4.0 * u * r).sqrt())
}

/// The feature's blending width `h(d) = d r / (d + r)` and its derivative.
#[inline]
fn width(d: f64, r: f64) -> (f64, f64) {
    let q = d + r;
    (d * r / q, r * r / (q * q))
}

/// The soft minimum `s` of the sorted distances `d` (all `> 0`, `d[0]` the least) with radius
/// `r`, and `ds / dd_i` in `weights` (zero for the features that do not contribute).
pub(crate) fn soft_min(d: &[f64], r: f64, weights: &mut [f64]) -> f64 {
    let n = d.len();
    let d0 = d[0];
    let (h0, _) = width(d0, r);
    // In x = (s - d0) / h0: term_i = 1 + (x h0 - e_i) / h_i = a_i x + b_i, with
    // a_i = h0 / h_i, b_i = 1 - e_i / h_i, e_i = d_i - d0.
    let (mut sa, mut sb, mut sc) = (0.0, 0.0, 0.0);
    let mut m = 0;
    let mut x = 0.0;
    while m < n {
        let (h, _) = width(d[m], r);
        let e = d[m] - d0;
        // Admit feature m only if it contributes at the current root (its term is positive).
        if m > 0 && x * h0 <= e - h {
            break;
        }
        let (a, b) = (h0 / h, 1.0 - e / h);
        sa += a * a;
        sb += a * b;
        sc += b * b;
        // Larger root of sa x^2 + 2 sb x + (sc - 1) = 0, in the cancellation-free form
        // (sb > 0 since b_0 = 1 and every admitted b_i > 0).
        let disc = (sb * sb - sa * (sc - 1.0)).max(0.0);
        x = -(sc - 1.0) / (sb + disc.sqrt());
        m += 1;
    }
    let s = d0 + x * h0;
    let mut den = 0.0;
    for (i, w) in weights.iter_mut().enumerate().take(n) {
        *w = 0.0;
        if i < m {
            let (h, dh) = width(d[i], r);
            let t = (s - d[i]) / h;
            let dpsi = 2.0 * (1.0 + t).max(0.0);
            den += dpsi / h;
            *w = dpsi * (1.0 + t * dh) / h;
        }
    }
    for w in weights.iter_mut().take(m) {
        *w /= den;
    }
    s
}

/// `radius` as a usable smoothing radius, or `None` (no smoothing).
#[inline]
fn usable(radius: f64) -> Option<f64> {
    (radius.is_finite() && radius > 0.0).then_some(radius)
}

/// [`Smoothing::Rounded`]: the exact query shifted by `-radius`.
pub(crate) fn rounded(mut q: SdfQuery, radius: f64) -> SdfQuery {
    if let Some(r) = usable(radius) {
        q.distance -= r;
    }
    q
}

impl Composite {
    /// [`Smoothing::SoftMin`]: blends the features within the window around `p`, starting from
    /// the exact query `q` (its nearest feature).
    pub(super) fn soft_min_query(
        &self,
        frame: &Frame,
        p: &Point2<f64>,
        exclude: Option<usize>,
        inside: bool,
        q: SdfQuery,
        radius: f64,
    ) -> SdfQuery {
        let Some(r) = usable(radius) else {
            return q;
        };
        let u = q.distance.abs();
        // On the boundary the value is exact (0); a lone feature gives the exact distance too.
        if !q.is_finite() || u == 0.0 {
            return q;
        }
        let mut win = Window::new(window_reach(u, r));
        let boundary = inside.then(|| self.boundary());
        match boundary {
            Some(b) => b.pieces_within(p, exclude, &mut win),
            None => frame.edges_within(p, exclude, &mut win),
        }
        if win.len <= 1 {
            return q;
        }
        let mut d = [0.0; MAX_BLEND_FEATURES];
        for (di, it) in d.iter_mut().zip(&win.items[..win.len]) {
            *di = it.0.sqrt();
        }
        // The window's nearest is the exact query's feature up to ties; use the exact distance
        // so that the value is continuous with the exact one where one feature remains.
        d[0] = u;
        let mut w = [0.0; MAX_BLEND_FEATURES];
        let s = soft_min(&d[..win.len], r, &mut w);
        let sign = if inside { -1.0 } else { 1.0 };
        let mut out = q;
        out.distance = sign * s;
        out.gradient = Vector2::zeros();
        out.blend = Blend::EMPTY;
        let mut features = 0;
        for (k, &(d2, index, t)) in win.items[..win.len].iter().enumerate() {
            if w[k] <= 0.0 {
                continue;
            }
            let f = match boundary {
                Some(b) => self.piece_feature(frame, b, p, d2, index as usize, t),
                None => self.edge_feature(frame, p, d2, index as usize, t),
            };
            // d s_signed / d x = sum_i w_i d phi_i / d x, each phi_i the feature's exact
            // signed distance (same sign on this side).
            out.gradient += f.gradient * w[k];
            out.blend.push(f.member, f.closest_local, f.coef * w[k]);
            if let Some(c) = f.crossing {
                out.blend.push(c.member, c.closest_local, c.coef * w[k]);
            }
            features += 1;
        }
        out.blend.features = features;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn psi_sum(d: &[f64], r: f64, s: f64) -> f64 {
        d.iter()
            .map(|&di| {
                let (h, _) = width(di, r);
                let t = (s - di) / h;
                if t > -1.0 {
                    (1.0 + t) * (1.0 + t)
                } else {
                    0.0
                }
            })
            .sum()
    }

    #[test]
    fn soft_min_solves_its_equation_within_the_bound() {
        let mut w = [0.0; 8];
        for (d, r) in [
            (vec![1.0], 0.3),
            (vec![1.0, 1.0], 0.3),
            (vec![1.0, 1.05, 1.1, 2.0], 0.3),
            (vec![0.01, 0.02, 0.5], 0.3),
            (vec![1e-9, 2e-9], 1.0),
            (vec![5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0], 0.1),
        ] {
            let s = soft_min(&d, r, &mut w);
            assert!((psi_sum(&d, r, s) - 1.0).abs() < 1e-9, "{d:?}: s = {s}");
            let (h, _) = width(d[0], r);
            assert!(s <= d[0] && s > d[0] - h, "{d:?}: s = {s}");
            // ds/dd_i against central differences.
            for i in 0..d.len() {
                let step = 1e-7 * d[0];
                let mut dp = d.clone();
                dp[i] += step;
                let mut dm = d.clone();
                dm[i] -= step;
                let sorted = |v: &mut Vec<f64>| {
                    v.sort_by(f64::total_cmp);
                    soft_min(v, r, &mut [0.0; 8])
                };
                let fd = (sorted(&mut dp) - sorted(&mut dm)) / (2.0 * step);
                assert!((fd - w[i]).abs() < 1e-5, "{d:?} i {i}: fd {fd} vs {}", w[i]);
            }
        }
        // One feature: exactly the distance.
        assert_eq!(soft_min(&[0.7], 0.2, &mut w), 0.7);
    }

    #[test]
    fn window_keeps_the_nearest() {
        let mut win = Window::new(10.0);
        for i in 0..20u32 {
            win.offer(((i * 7) % 20) as f64, i, 0.0);
        }
        assert_eq!(win.len, MAX_BLEND_FEATURES);
        let ds: Vec<f64> = win.items.iter().map(|x| x.0).collect();
        assert_eq!(ds, (0..8).map(f64::from).collect::<Vec<_>>());
        // reach^2 = 100 bounds the window.
        let mut win = Window::new(1.0);
        win.offer(1.0, 0, 0.0);
        win.offer(0.5, 1, 0.0);
        assert_eq!(win.len, 1);
    }
}

//! The swept objects of Eq. (3.3) in a jaw's frame, with the derivative of every outline vertex
//! with respect to the object's effector configuration.
//!
//! In jaw `j`'s frame `E_j` the object `Psi^{E_j}[k]` arrives along the jaw's closing path: jaw 0
//! closes along `+x`, so relative to it the object comes from `+x`; the sweep therefore goes
//! along `u_j = s_j e_x` (`s_0 = +1`, `s_1 = -1`) by the sweep length `L_s` (Sec. 3.3).
//!
//! The swept region of a simple polygon `P` along `L_s u` is bounded by pieces of `3n`
//! *generator* segments: the edges of `P`, the edges of `P + L_s u`, and the sweep lines
//! `[v, v + L_s u]` of the vertices. The outline's topology comes from the geometry kernel's
//! sweep (`i_overlay`, holes filled); its vertices are then recomputed *exactly* from the
//! generators (an original vertex, or the crossing of two generator lines), so values and
//! derivatives are consistent to rounding. Each outline vertex carries its velocity, the 2 x 4
//! derivative with respect to `(x_E, y_E, theta_E, gamma)` of object `k`.
//!
//! Velocities: every material point of `P` in `E_j` is `v = R(-theta_E)(w - p_E) + s_j gamma/2
//! e_x` with `w` its world position, so `dv/dx_E = (-cos, sin)`, `dv/dy_E = (-sin, -cos)`,
//! `dv/dtheta_E = (e_y, -e_x)` with `e = R(-theta_E)(w - p_E)`, `dv/dgamma = (s_j / 2, 0)`.
//! A point of `P + L_s u` moves like its preimage in `P`; a vertex's sweep line translates with
//! the vertex. Along a generator the material velocity interpolates its ends' velocities. A
//! crossing `V` of generator lines `A`, `B` moves so that it stays on both:
//! `n_A . dV = n_A . v_A(V)`, `n_B . dV = n_B . v_B(V)`.
//!
//! Where the outline's topology changes (an edge parallel to the sweep, two crossings meeting)
//! the distance is not differentiable; the returned derivative is that of the current topology.

use nalgebra::{Matrix2, Matrix2x4, Point2, Vector2};

use crate::geometry::{sweep, Polygon};

/// The derivative of a jaw-frame point with respect to `(x_E, y_E, theta_E, gamma)` of its
/// object's configuration.
pub type Velocity = Matrix2x4<f64>;

/// One swept object in one jaw frame: the exact outline and its vertex velocities.
#[derive(Debug, Clone)]
pub struct SweptOutline {
    /// The outline (counter-clockwise), jaw frame.
    pub polygon: Polygon,
    /// The velocity of each vertex of `polygon` (same order).
    pub velocity: Vec<Velocity>,
}

/// A generator segment of the swept outline.
#[derive(Clone, Copy)]
struct Generator {
    a: Point2<f64>,
    b: Point2<f64>,
    va: Velocity,
    vb: Velocity,
}

/// Why the outline could not be formed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SweptError {
    /// The geometry kernel's sweep failed.
    #[error("sweep failed: {0}")]
    Sweep(String),
    /// An outline edge matched no generator (a topology the reconstruction cannot place).
    #[error("outline edge {0} matches no generator")]
    Unmatched(usize),
}

/// Builds the exact swept outline from the object's jaw-frame vertices `v` (counter-clockwise)
/// and their velocities, swept along `s_j e_x` by `length`.
pub fn swept_outline(
    v: &[Point2<f64>],
    vel: &[Velocity],
    sign: f64,
    length: f64,
) -> Result<SweptOutline, SweptError> {
    let n = v.len();
    let shift = Vector2::new(sign * length, 0.0);
    let poly = Polygon::new(v.to_vec()).map_err(|e| SweptError::Sweep(e.to_string()))?;
    let rough = sweep::sweep(&poly, &Vector2::new(sign, 0.0), length)
        .map_err(|e| SweptError::Sweep(e.to_string()))?;
    let mut gens = Vec::with_capacity(3 * n);
    for i in 0..n {
        let j = (i + 1) % n;
        gens.push(Generator {
            a: v[i],
            b: v[j],
            va: vel[i],
            vb: vel[j],
        });
        gens.push(Generator {
            a: v[i] + shift,
            b: v[j] + shift,
            va: vel[i],
            vb: vel[j],
        });
        gens.push(Generator {
            a: v[i],
            b: v[i] + shift,
            va: vel[i],
            vb: vel[i],
        });
    }
    let scale = v
        .iter()
        .map(|p| p.x.abs().max(p.y.abs()))
        .fold(length, f64::max)
        .max(1.0);
    let tol = 1e-7 * scale;
    let rv = rough.vertices();
    let m = rv.len();
    // The generator of each rough outline edge.
    let mut edge_gen = Vec::with_capacity(m);
    for e in 0..m {
        let (a, b) = (rv[e], rv[(e + 1) % m]);
        let best = gens
            .iter()
            .enumerate()
            .map(|(g, s)| (g, seg_dist(&a, s).max(seg_dist(&b, s))))
            .min_by(|x, y| x.1.total_cmp(&y.1));
        match best {
            Some((g, d)) if d <= tol => edge_gen.push(g),
            _ => return Err(SweptError::Unmatched(e)),
        }
    }
    let mut out_v = Vec::with_capacity(m);
    let mut out_vel = Vec::with_capacity(m);
    for i in 0..m {
        let p = rv[i];
        // An original vertex (of P or of its translate) when one is within tolerance.
        let orig = (0..n)
            .flat_map(|k| [(v[k], vel[k]), (v[k] + shift, vel[k])])
            .map(|(q, d)| ((q - p).norm(), q, d))
            .min_by(|x, y| x.0.total_cmp(&y.0));
        if let Some((d, q, dv)) = orig {
            if d <= tol {
                out_v.push(q);
                out_vel.push(dv);
                continue;
            }
        }
        let ga = &gens[edge_gen[(i + m - 1) % m]];
        let gb = &gens[edge_gen[i]];
        match crossing(ga, gb) {
            Some((q, dv)) => {
                out_v.push(q);
                out_vel.push(dv);
            }
            None => {
                // Parallel generators meeting: the point lies on both lines; keep the rough
                // point projected on the first and its material velocity.
                let (q, tau) = project(&p, ga);
                out_v.push(q);
                out_vel.push(ga.va * (1.0 - tau) + ga.vb * tau);
            }
        }
    }
    let polygon = Polygon::new(out_v.clone()).map_err(|e| SweptError::Sweep(e.to_string()))?;
    if polygon.was_reversed() {
        out_vel.reverse();
    }
    Ok(SweptOutline {
        polygon,
        velocity: out_vel,
    })
}

/// Distance from `p` to the segment of `g`.
fn seg_dist(p: &Point2<f64>, g: &Generator) -> f64 {
    let (q, _) = project(p, g);
    (p - q).norm()
}

/// Closest point of `g`'s segment to `p` and its parameter.
fn project(p: &Point2<f64>, g: &Generator) -> (Point2<f64>, f64) {
    let d = g.b - g.a;
    let l2 = d.norm_squared();
    let tau = if l2 > 0.0 {
        ((p - g.a).dot(&d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (g.a + d * tau, tau)
}

/// The crossing of the lines of `a` and `b` and its velocity (`None` for parallel lines).
fn crossing(a: &Generator, b: &Generator) -> Option<(Point2<f64>, Velocity)> {
    let da = a.b - a.a;
    let db = b.b - b.a;
    let det = da.x * db.y - da.y * db.x;
    if det.abs() <= 1e-12 * da.norm() * db.norm() {
        return None;
    }
    let w = b.a - a.a;
    let ta = (w.x * db.y - w.y * db.x) / det;
    let tb = (w.x * da.y - w.y * da.x) / det;
    let q = a.a + da * ta;
    let na = Vector2::new(-da.y, da.x);
    let nb = Vector2::new(-db.y, db.x);
    let vel_a = a.va * (1.0 - ta) + a.vb * ta;
    let vel_b = b.va * (1.0 - tb) + b.vb * tb;
    let mat = Matrix2::new(na.x, na.y, nb.x, nb.y);
    let inv = mat.try_inverse()?;
    let rhs_a = na.transpose() * vel_a;
    let rhs_b = nb.transpose() * vel_b;
    let mut dv = Velocity::zeros();
    for c in 0..4 {
        let s = inv * Vector2::new(rhs_a[c], rhs_b[c]);
        dv[(0, c)] = s.x;
        dv[(1, c)] = s.y;
    }
    Some((q, dv))
}

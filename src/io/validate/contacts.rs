//! A contact of a contact-trajectory file in any of its forms, resolved against the step's object
//! into a point and a unit tangent (object frame), then checked as in thesis Sec. 2.1.1:
//!
//! - `{ point = [x, y], tangent = [dx, dy] }`, the canonical form;
//! - `{ edge = e, t = 0.75 }`: the point `(1 - t) v_e + t v_{e+1}` of edge `e` as written
//!   (vertex `e` to vertex `(e + 1) mod n`), tangent the edge's direction `v_{e+1} - v_e`;
//!   `reverse = true` flips it;
//! - `{ vertex = i }`: the point `v_i`; the tangent is `tangent` when given, else the bisector
//!   direction `unit(unit(v_i - v_{i-1}) + unit(v_{i+1} - v_i))`, the direction of travel along
//!   the boundary as written averaged over the two edges (perpendicular to the bisector of the
//!   vertex's angle, so it never points into a convex corner); `reverse = true` flips it.

use nalgebra::{Point2, Vector2};

use super::shape::unit;
use super::{finite_all, int_in};
use crate::contact::validate::check_contact;
use crate::contact::Contact;
use crate::geometry::Polygon;
use crate::io::error::{FieldPath, Issue};
use crate::io::raw::{RawContact, RawT};
use crate::io::Tolerances;

const FORMS: &str = "{ point = [x, y], tangent = [dx, dy] }, { edge = e, t = 0.5 } or \
                     { vertex = i }";

/// The object a contact is resolved against: the validated polygon and its vertices as
/// written (edge and vertex indices refer to that order).
pub(super) struct Object<'a> {
    pub(super) polygon: &'a Polygon,
    pub(super) written: &'a [Point2<f64>],
    pub(super) name: &'a str,
}

/// Resolves and checks one contact; `path` is the contact's own path.
pub(super) fn contact(
    raw: &RawContact,
    object: &Object<'_>,
    tol: &Tolerances,
    path: &FieldPath,
) -> Result<Contact, Issue> {
    let not_with = |field: &str, form: &str, why: &str| {
        Issue::new(
            &path.key(field),
            format!("`{field}` does not go with `{form}`"),
            format!("a contact in one form only ({why}): {FORMS}"),
        )
    };
    let given = |field: &str| match field {
        "point" => raw.point.is_some(),
        "tangent" => raw.tangent.is_some(),
        "edge" => raw.edge.is_some(),
        "t" => raw.t.is_some(),
        "vertex" => raw.vertex.is_some(),
        "reverse" => raw.reverse.is_some(),
        _ => false,
    };
    let n = object.written.len();
    let (point, tangent, tangent_path) = if let Some(p) = raw.point {
        for f in ["edge", "t", "vertex", "reverse"] {
            if given(f) {
                return Err(not_with(
                    f,
                    "point",
                    "a contact by `point` gives its `tangent` itself",
                ));
            }
        }
        let tpath = path.key("tangent");
        let Some(t) = raw.tangent else {
            return Err(Issue::new(
                &tpath,
                "the required field `tangent` is missing",
                format!("tangent = [dx, dy] with `point`; or a contact by edge or vertex: {FORMS}"),
            ));
        };
        let point = finite_all(p, &path.key("point"))?;
        let t = finite_all(t, &tpath)?;
        let Some(t) = unit(t) else {
            return Err(zero_tangent(&tpath));
        };
        (Point2::new(point[0], point[1]), t, tpath)
    } else if let Some(e) = raw.edge {
        for (f, why) in [
            ("vertex", "a contact is on an edge or at a vertex"),
            (
                "tangent",
                "the tangent of an edge contact is the edge's direction (vertex e to e + 1); \
                 `reverse = true` flips it",
            ),
        ] {
            if given(f) {
                return Err(not_with(f, "edge", why));
            }
        }
        let epath = path.key("edge");
        let e = int_in(e, 0, n as i64 - 1, &epath, "edge index")? as usize;
        let tpath = path.key("t");
        let t = match raw.t {
            None => {
                return Err(Issue::new(
                    &tpath,
                    "the required field `t` is missing",
                    "t = the position along the edge, from 0 (vertex e) to 1 (vertex e + 1)",
                ))
            }
            Some(RawT::At(t)) => t,
            Some(RawT::Slide(_)) => {
                return Err(Issue::new(
                    &tpath,
                    "a sliding `t = { from, to }` is only for the motion shorthand's \
                     [[contacts]]",
                    "a number t in [0, 1] at each step",
                ))
            }
        };
        if !(0.0..=1.0).contains(&t) {
            return Err(Issue::new(
                &tpath,
                format!("t = {t} is outside the edge"),
                "a position t from 0 (vertex e) to 1 (vertex e + 1)",
            ));
        }
        let (a, b) = (object.written[e], object.written[(e + 1) % n]);
        let point = Point2::from(a.coords * (1.0 - t) + b.coords * t);
        let dir = unit([b.x - a.x, b.y - a.y]).expect("polygon edges have non-zero length");
        (point, flip(dir, raw.reverse), tpath)
    } else if let Some(i) = raw.vertex {
        if given("t") {
            return Err(not_with("t", "vertex", "`t` places a contact on an `edge`"));
        }
        let vpath = path.key("vertex");
        let i = int_in(i, 0, n as i64 - 1, &vpath, "vertex index")? as usize;
        let v = object.written[i];
        let (tangent, tpath) = match raw.tangent {
            Some(t) => {
                let tpath = path.key("tangent");
                let t = finite_all(t, &tpath)?;
                (unit(t).ok_or_else(|| zero_tangent(&tpath))?, tpath)
            }
            None => (bisector(object.written, i), vpath),
        };
        (v, flip(tangent, raw.reverse), tpath)
    } else {
        return Err(Issue::new(
            path,
            "the contact gives neither `point`, `edge` nor `vertex`",
            format!("one of {FORMS}"),
        ));
    };
    check_contact(
        object.polygon,
        object.written,
        &point,
        &tangent,
        tol,
        &path.key("point"),
        &tangent_path,
        object.name,
    )?;
    Ok(Contact {
        point_o: point,
        tangent_o: tangent,
    })
}

fn zero_tangent(path: &FieldPath) -> Issue {
    Issue::new(
        path,
        "the tangent has zero length",
        "a non-zero direction [dx, dy] (it is normalized on read)",
    )
}

fn flip(d: Vector2<f64>, reverse: Option<bool>) -> Vector2<f64> {
    if reverse == Some(true) {
        -d
    } else {
        d
    }
}

/// The default tangent at vertex `i` of the polygon as written: the mean of the directions of
/// travel along its two edges.
fn bisector(written: &[Point2<f64>], i: usize) -> Vector2<f64> {
    let n = written.len();
    let (prev, v, next) = (written[(i + n - 1) % n], written[i], written[(i + 1) % n]);
    let din = (v - prev).normalize();
    let dout = (next - v).normalize();
    let s = din + dout;
    // The two edges cannot fold back onto each other in a valid polygon, so s is not zero.
    unit([s.x, s.y]).unwrap_or(dout)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::raw::RawSlide;

    fn square() -> (Polygon, Vec<Point2<f64>>) {
        let w = vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(0.0, 1.0),
        ];
        (Polygon::new(w.clone()).unwrap(), w)
    }

    fn resolve(raw: RawContact) -> Result<Contact, Issue> {
        let (p, w) = square();
        let o = Object {
            polygon: &p,
            written: &w,
            name: "the object",
        };
        contact(&raw, &o, &Tolerances::default(), &FieldPath::root())
    }

    #[test]
    fn edge_contacts_follow_the_written_edge() {
        let c = resolve(RawContact {
            edge: Some(1),
            t: Some(RawT::At(0.25)),
            ..Default::default()
        })
        .unwrap();
        assert_eq!(c.point_o, Point2::new(1.0, 0.25));
        assert_eq!(c.tangent_o, Vector2::new(0.0, 1.0));
        let r = resolve(RawContact {
            edge: Some(1),
            t: Some(RawT::At(0.25)),
            reverse: Some(true),
            ..Default::default()
        })
        .unwrap();
        assert_eq!(r.tangent_o, Vector2::new(0.0, -1.0));
    }

    #[test]
    fn vertex_contacts_default_to_the_bisector_direction() {
        let c = resolve(RawContact {
            vertex: Some(1),
            ..Default::default()
        })
        .unwrap();
        assert_eq!(c.point_o, Point2::new(1.0, 0.0));
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!((c.tangent_o - Vector2::new(s, s)).norm() < 1e-15);
    }

    #[test]
    fn mixed_or_incomplete_forms_are_refused() {
        let e = resolve(RawContact {
            point: Some([0.5, 0.0]),
            edge: Some(0),
            tangent: Some([1.0, 0.0]),
            ..Default::default()
        })
        .unwrap_err();
        assert_eq!(e.field.to_string(), "edge");
        let e = resolve(RawContact {
            edge: Some(4),
            t: Some(RawT::At(0.5)),
            ..Default::default()
        })
        .unwrap_err();
        assert_eq!(e.field.to_string(), "edge");
        let e = resolve(RawContact {
            edge: Some(0),
            t: Some(RawT::Slide(RawSlide { from: 0.0, to: 1.0 })),
            ..Default::default()
        })
        .unwrap_err();
        assert!(e.problem.contains("sliding"), "{e:?}");
        assert!(resolve(RawContact::default()).is_err());
    }

    #[test]
    fn a_point_off_the_boundary_names_the_nearest_edge() {
        let e = resolve(RawContact {
            point: Some([0.3, -0.01]),
            tangent: Some([-1.0, 0.0]),
            ..Default::default()
        })
        .unwrap_err();
        let all = format!("{} {}", e.problem, e.expected);
        assert!(all.contains("edge = 0, t = 0.3"), "{all}");
        assert!(all.contains("reverse = true"), "{all}");
        assert!(all.contains("1.000e-2"), "{all}");
    }
}

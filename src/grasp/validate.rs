//! The invariants of a gripper design problem (Problem (3.4), Secs. 3.1-3.4), checked on the
//! typed problem with the file loader's messages: [`GraspProblem::validate`].

use crate::grasp::problem::{AutoContacts, GraspObject, GraspProblem, Jaw};
use crate::problem::{count_in, non_negative, numbers, positive, FieldPath, ProblemError};

/// The edge margin `f` of `[robustness] margin`: a finite `0 <= f < 0.5` (at `0.5` the bounds
/// `[f, 1 - f]` of every `t` would leave only the edge's middle).
pub(crate) fn edge_margin(f: f64, path: &FieldPath) -> Result<f64, ProblemError> {
    if f.is_finite() && (0.0..0.5).contains(&f) {
        Ok(f)
    } else {
        Err(ProblemError::new(
            path,
            format!("edge margin is {f}"),
            "an edge margin f with 0 <= f < 0.5 (every contact's t is kept in [f, 1 - f])",
        ))
    }
}

/// The largest `restarts` [`GraspProblem::validate`] accepts: the file loader's default
/// `Limits::max_restarts`.
fn max_restarts() -> usize {
    crate::io::Limits::default().max_restarts
}

impl GraspProblem {
    /// Checks every invariant the solver relies on, with the message the file loader gives for
    /// the same fault: `friction >= 0`, `preload > 0`, a finite wrench and finite poses,
    /// `cost_weight >= 0`, an edge margin `0 <= margin < 0.5`, `1 <= restarts <= Limits::max_restarts` (default), `1 <= keep <=
    /// restarts`, at least one object, and per object: the written vertices are the polygon's
    /// (in the written order), every contact on an existing edge with `t` in `[0, 1]`,
    /// contacts on both jaws, one `t_given` flag per contact. (The loader's size limits
    /// beyond these are about files, not problems.)
    ///
    /// # Errors
    /// The first violated invariant, as [`ProblemError`].
    pub fn validate(&self) -> Result<(), ProblemError> {
        let root = FieldPath::root();
        non_negative(self.friction, &root.key("friction"), "friction coefficient")?;
        positive(self.preload, &root.key("preload"), "preload")?;
        numbers(self.wrench, &root.key("wrench"))?;
        non_negative(self.cost_weight, &root.key("cost_weight"), "cost weight")?;
        edge_margin(self.margin, &root.key("robustness").key("margin"))?;
        count_in(
            self.restarts,
            1,
            max_restarts(),
            &root.key("restarts"),
            "restart count",
        )?;
        count_in(
            self.keep,
            1,
            self.restarts,
            &root.key("keep"),
            "number of kept solutions (at most `restarts`)",
        )?;
        let opath = root.key("objects");
        if self.objects.is_empty() {
            return Err(ProblemError::new(
                &opath,
                "there are no objects",
                "at least one [[objects]] entry with a polygon and contacts",
            ));
        }
        for (i, o) in self.objects.iter().enumerate() {
            let path = opath.index(i);
            numbers(o.pose.to_array(), &path.key("pose"))?;
            match o.auto {
                // Contacts left to the program (`contacts = "auto"`): chosen per run by
                // `grasp::auto`, so only the counts per jaw are given here.
                Some(auto) => {
                    validate_polygon(&o.object, &path)?;
                    for (j, &n) in auto.per_jaw.iter().enumerate() {
                        count_in(
                            n,
                            1,
                            AutoContacts::MAX_PER_JAW,
                            &path.key("contacts").key("auto").index(j),
                            "contacts on the jaw",
                        )?;
                    }
                }
                None => validate_object(&o.object, &path)?,
            }
            if o.t_given.len() != o.object.contacts.len() {
                return Err(ProblemError::new(
                    &path.key("contacts"),
                    format!(
                        "{} contacts but {} `t_given` flags",
                        o.object.contacts.len(),
                        o.t_given.len()
                    ),
                    "one `t_given` flag per contact",
                ));
            }
        }
        Ok(())
    }
}

/// An object's written vertices are its polygon's.
fn validate_polygon(object: &GraspObject, path: &FieldPath) -> Result<(), ProblemError> {
    let stored = object.polygon.vertices();
    let written_is_polygon = object.vertices_as_written.len() == stored.len()
        && if object.polygon.was_reversed() {
            object.vertices_as_written.iter().eq(stored.iter().rev())
        } else {
            object.vertices_as_written.iter().eq(stored.iter())
        };
    if !written_is_polygon {
        return Err(ProblemError::new(
            &path.key("polygon"),
            "`vertices_as_written` are not the polygon's vertices",
            "the polygon's vertices in the order given to `Polygon::new`",
        ));
    }
    Ok(())
}

/// An object's written vertices and its edge contacts (shared with grasp-quality problems).
pub(crate) fn validate_object(object: &GraspObject, path: &FieldPath) -> Result<(), ProblemError> {
    validate_polygon(object, path)?;
    let stored = object.polygon.vertices();
    let cpath = path.key("contacts");
    let n = stored.len();
    let mut on_jaw = [false; 2];
    for (i, c) in object.contacts.iter().enumerate() {
        let p = cpath.index(i);
        count_in(c.edge, 0, n - 1, &p.key("edge"), "edge index")?;
        if !(0.0..=1.0).contains(&c.t) {
            return Err(ProblemError::new(
                &p.key("t"),
                format!("t = {} is outside the edge", c.t),
                "a position along the edge t in [0, 1] (0 at vertex `edge`, 1 at the next)",
            ));
        }
        on_jaw[match c.jaw {
            Jaw::Zero => 0,
            Jaw::One => 1,
        }] = true;
    }
    for (j, has) in on_jaw.iter().enumerate() {
        if !has {
            return Err(ProblemError::new(
                &cpath,
                format!("no contact is on jaw {j}"),
                "contacts on both jaws (jaw = 0 and jaw = 1) for every object: a parallel-jaw \
                 grasp needs both",
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::{parse_str, Format, Problem};

    fn problem() -> GraspProblem {
        let text = include_str!("../../problems/grasp-torque.toml");
        match parse_str(text, Format::Toml, "g.toml".as_ref()) {
            Ok(Problem::Grasp(p)) => p,
            other => panic!("a grasp problem: {other:?}"),
        }
    }

    #[test]
    fn a_loaded_problem_is_valid_and_each_fault_is_named_as_the_loader_names_it() {
        let p = problem();
        assert_eq!(p.validate(), Ok(()));
        let mut bad = p.clone();
        bad.friction = -0.1;
        let e = bad.validate().unwrap_err();
        assert_eq!(
            e.to_string(),
            "friction: friction coefficient is -0.1; expected a friction coefficient >= 0"
        );
        let mut bad = p.clone();
        bad.objects[0].pose.theta = f64::NAN;
        assert_eq!(
            bad.validate().unwrap_err().field.to_string(),
            "objects[0].pose[2]"
        );
        let mut bad = p.clone();
        bad.keep = bad.restarts + 1;
        assert_eq!(bad.validate().unwrap_err().field.to_string(), "keep");
        let mut bad = p.clone();
        bad.objects[0].object.contacts[0].t = 1.5;
        assert_eq!(
            bad.validate().unwrap_err().field.to_string(),
            "objects[0].contacts[0].t"
        );
        let mut bad = p.clone();
        bad.objects[0].object.vertices_as_written.pop();
        assert_eq!(
            bad.validate().unwrap_err().field.to_string(),
            "objects[0].polygon"
        );
        // The edge margin: the loader's message for `[robustness] margin = 0.5`.
        let mut bad = p;
        bad.margin = 0.5;
        let text = format!(
            "{}\n[robustness]\nmargin = 0.5\n",
            include_str!("../../problems/grasp-torque.toml")
        );
        let loaded = match parse_str(&text, Format::Toml, "g.toml".as_ref()) {
            Err(crate::io::LoadError::Invalid {
                field,
                problem,
                expected,
                ..
            }) => (field.to_string(), problem, expected),
            other => panic!("a margin of 0.5 is refused: {other:?}"),
        };
        let e = bad.validate().unwrap_err();
        assert_eq!((e.field.to_string(), e.problem, e.expected), loaded);
        bad.margin = f64::NAN;
        assert!(bad.validate().is_err());
        bad.margin = 0.49;
        assert_eq!(bad.validate(), Ok(()));
    }

    proptest::proptest! {
        /// Any accepted margin gives non-empty bounds inside [0, 1], and clamping lands in them.
        #[test]
        fn an_accepted_margin_bounds_t_within_the_edge(f in -1.0f64..1.0, t in -2.0f64..3.0) {
            let mut p = problem();
            p.margin = f;
            if p.validate().is_ok() {
                let (lo, hi) = p.t_bounds();
                proptest::prop_assert!(0.0 <= lo && lo < hi && hi <= 1.0);
                let c = p.clamp_t(t);
                proptest::prop_assert!(lo <= c && c <= hi);
                if (lo..=hi).contains(&t) {
                    proptest::prop_assert_eq!(c, t);
                }
            } else {
                proptest::prop_assert!(!(0.0..0.5).contains(&f));
            }
        }
    }
}

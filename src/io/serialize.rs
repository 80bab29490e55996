//! Problems written out in the canonical file form ([`write_problem`]), so that a problem built
//! in Rust, or a file in a shorthand ([`expand_problem`]), can be saved and then solved, verified
//! or rendered with the command line.
//!
//! The output is what `docs/problem-format.md` documents as canonical: contact problems as
//! `[[steps]]` with `point` and `tangent` contacts (an object is written at step 0 and where it
//! changes; a step that shares the previous step's object leaves it out); polygons as vertex
//! lists in the order they were written (so grasp edge indices keep their meaning); every
//! field with its value, defaults included. Numbers are written with the shortest decimal
//! form that reads back to the same `f64`, so [`super::parse_str`] of the output gives a
//! problem equal to the one written, with one exception: tangents are normalized on read, which
//! may move a tangent computed in code (not by the loader) by a unit in the last place.

use std::path::Path;
use std::sync::Arc;

use nalgebra::Point2;
use serde::ser::{SerializeMap, SerializeSeq, Serializer};
use serde::Serialize;
use thiserror::Error;

use super::{load_problem_with, Format, LoadError, LoadOptions, Problem};
use crate::contact::{ContactProblem, CostKind, Parameterization, Step};
use crate::geometry::Polygon;
use crate::grasp::problem::{GraspObject, GraspProblem, GraspQualityProblem, GripperCost};

/// Why a problem could not be written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum WriteProblemError {
    /// A number of the problem is NaN or infinite, which no problem file may hold.
    #[error("the problem holds a non-finite number at {field}; a problem file holds finite numbers only")]
    NonFinite {
        /// The field's path in the file form, e.g. `steps[3].pose[2]`.
        field: String,
    },
    /// The JSON serializer refused the problem (not expected: the tree holds only strings,
    /// numbers, booleans, lists and tables).
    #[error("the problem cannot be written as {format}: {message}")]
    Serialize {
        /// `"TOML"` or `"JSON"`.
        format: &'static str,
        /// The serializer's message.
        message: String,
    },
}

/// Why `expand_problem` failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ExpandError {
    /// The file could not be loaded.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// The loaded problem could not be written.
    #[error(transparent)]
    Write(#[from] WriteProblemError),
}

/// The problem in the canonical file form of `format` (TOML or pretty JSON, ending in a
/// newline). The same tree is what `Problem`'s (and each problem type's) `Serialize` writes.
///
/// ```
/// use effopt::contact::samples;
/// use effopt::io::{parse_str, write_problem, Format, Problem};
/// let cam = Problem::Contact(samples::cam(4));
/// let text = write_problem(&cam, Format::Toml).unwrap();
/// assert!(text.starts_with("kind = \"contact\""));
/// assert_eq!(parse_str(&text, Format::Toml, "cam.toml".as_ref()).unwrap(), cam);
/// ```
///
/// # Errors
/// [`WriteProblemError::NonFinite`] when a number is NaN or infinite (possible only for a
/// problem built in code, not for one read from a file).
pub fn write_problem(problem: &Problem, format: Format) -> Result<String, WriteProblemError> {
    let out = to_out(problem);
    if let Some(field) = out.first_non_finite(String::new()) {
        return Err(WriteProblemError::NonFinite { field });
    }
    match format {
        Format::Toml => Ok(toml_document(&out)),
        Format::Json => serde_json::to_string_pretty(&out)
            .map(|s| s + "\n")
            .map_err(|e| WriteProblemError::Serialize {
                format: "JSON",
                message: e.to_string(),
            }),
    }
}

/// Loads a problem file (in any accepted form, shorthands included) and writes it in the
/// canonical form of `format`.
///
/// # Errors
/// [`ExpandError::Load`] for a file that cannot be loaded (its message says where and why).
pub fn expand_problem(
    path: impl AsRef<Path>,
    format: Format,
    options: &LoadOptions,
) -> Result<String, ExpandError> {
    let problem = load_problem_with(path, options)?;
    Ok(write_problem(&problem, format)?)
}

/// The file form of a problem: an ordered tree, written as TOML or JSON.
#[derive(Debug, Clone, PartialEq)]
enum Out {
    Str(String),
    Bool(bool),
    Int(u64),
    Num(f64),
    List(Vec<Out>),
    Table(Vec<(&'static str, Out)>),
}

impl Out {
    fn nums<const N: usize>(v: [f64; N]) -> Out {
        Out::List(v.iter().map(|x| Out::Num(*x)).collect())
    }

    fn points(v: impl IntoIterator<Item = [f64; 2]>) -> Out {
        Out::List(v.into_iter().map(Out::nums).collect())
    }

    fn first_non_finite(&self, path: String) -> Option<String> {
        match self {
            Out::Num(x) if !x.is_finite() => Some(path),
            Out::List(v) => v
                .iter()
                .enumerate()
                .find_map(|(i, x)| x.first_non_finite(format!("{path}[{i}]"))),
            Out::Table(t) => t.iter().find_map(|(k, x)| {
                let p = if path.is_empty() {
                    (*k).to_owned()
                } else {
                    format!("{path}.{k}")
                };
                x.first_non_finite(p)
            }),
            _ => None,
        }
    }

    /// A `[table]` or an array of `[[tables]]` at the top of a TOML document.
    fn is_section(&self) -> bool {
        match self {
            Out::Table(_) => true,
            Out::List(v) => !v.is_empty() && v.iter().all(|x| matches!(x, Out::Table(_))),
            _ => false,
        }
    }

    /// The TOML inline form.
    fn inline(&self) -> String {
        match self {
            Out::Str(s) => toml::Value::String(s.clone()).to_string(),
            Out::Bool(b) => b.to_string(),
            Out::Int(i) => i.to_string(),
            // Rust's shortest round-trip form, with an exponent for very large or small
            // magnitudes (`1e-8`); always a valid TOML float.
            Out::Num(x) => format!("{x:?}"),
            Out::List(v) => format!(
                "[{}]",
                v.iter().map(Out::inline).collect::<Vec<_>>().join(", ")
            ),
            Out::Table(t) => format!(
                "{{ {} }}",
                t.iter()
                    .map(|(k, v)| format!("{k} = {}", v.inline()))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

impl Serialize for Out {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Out::Str(x) => s.serialize_str(x),
            Out::Bool(b) => s.serialize_bool(*b),
            Out::Int(i) => s.serialize_u64(*i),
            Out::Num(x) => s.serialize_f64(*x),
            Out::List(v) => {
                let mut seq = s.serialize_seq(Some(v.len()))?;
                for x in v {
                    seq.serialize_element(x)?;
                }
                seq.end()
            }
            Out::Table(t) => {
                let mut map = s.serialize_map(Some(t.len()))?;
                for (k, v) in t {
                    map.serialize_entry(k, v)?;
                }
                map.end()
            }
        }
    }
}

/// A TOML document: the top level's plain values first, then its `[tables]` and
/// `[[arrays of tables]]`, each with plain and inline values only.
fn toml_document(out: &Out) -> String {
    let Out::Table(top) = out else {
        return out.inline() + "\n";
    };
    let mut doc = String::new();
    for (k, v) in top.iter().filter(|(_, v)| !v.is_section()) {
        doc += &format!("{k} = {}\n", v.inline());
    }
    for (k, v) in top.iter().filter(|(_, v)| v.is_section()) {
        let entries: Vec<&Out> = match v {
            Out::List(items) => items.iter().collect(),
            other => vec![other],
        };
        let header = if matches!(v, Out::List(_)) {
            format!("[[{k}]]")
        } else {
            format!("[{k}]")
        };
        for e in entries {
            doc += &format!("\n{header}\n");
            if let Out::Table(fields) = e {
                for (fk, fv) in fields {
                    doc += &format!("{fk} = {}\n", fv.inline());
                }
            }
        }
    }
    doc
}

/// A polygon's vertices in the order they were written (the stored order is counter-clockwise;
/// a clockwise input was reversed).
fn as_written(p: &Polygon) -> Out {
    let mut v: Vec<[f64; 2]> = p.vertices().iter().map(|q| [q.x, q.y]).collect();
    if p.was_reversed() {
        v.reverse();
    }
    Out::points(v)
}

fn vertices(v: &[Point2<f64>]) -> Out {
    Out::points(v.iter().map(|q| [q.x, q.y]))
}

impl Serialize for Problem {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        to_out(self).serialize(s)
    }
}

impl Serialize for ContactProblem {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        contact_out(self).serialize(s)
    }
}

impl Serialize for GraspQualityProblem {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        quality_out(self).serialize(s)
    }
}

impl Serialize for GraspProblem {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        grasp_out(self).serialize(s)
    }
}

fn to_out(problem: &Problem) -> Out {
    match problem {
        Problem::Contact(p) => contact_out(p),
        Problem::GraspQuality(p) => quality_out(p),
        Problem::Grasp(p) => grasp_out(p),
    }
}

fn contact_out(p: &ContactProblem) -> Out {
    let mut top = vec![("kind", Out::Str("contact".into()))];
    if let Some(n) = &p.name {
        top.push(("name", Out::Str(n.clone())));
    }
    let e = &p.effector;
    let dofs = [("x", e.dofs.x), ("y", e.dofs.y), ("theta", e.dofs.theta)]
        .iter()
        .filter(|(_, on)| *on)
        .map(|(d, _)| Out::Str((*d).into()))
        .collect();
    let mut effector = vec![
        ("dofs", Out::List(dofs)),
        ("start", Out::nums(e.start.to_array())),
        ("fix_start", Out::Bool(e.fix_start)),
    ];
    if let Some(v) = e.max_speed {
        effector.push(("max_speed", Out::Num(v)));
    }
    if let Some(v) = e.max_turn_rate {
        effector.push(("max_turn_rate", Out::Num(v)));
    }
    top.push(("effector", Out::Table(effector)));
    let steps = p
        .steps
        .iter()
        .enumerate()
        .map(|(k, st)| step_out(st, k.checked_sub(1).map(|j| &p.steps[j])))
        .collect();
    top.push(("steps", Out::List(steps)));
    if !p.obstacles.is_empty() {
        let obstacles = p
            .obstacles
            .iter()
            .map(|o| Out::Table(vec![("polygon", as_written(o))]))
            .collect();
        top.push(("obstacles", Out::List(obstacles)));
    }
    if !p.cost.is_empty() {
        let cost = p
            .cost
            .iter()
            .map(|c| {
                let term = match &c.kind {
                    CostKind::Proximity => "proximity",
                    CostKind::Motion { .. } => "motion",
                    CostKind::PathLength { .. } => "path_length",
                    CostKind::Constant => "constant",
                };
                let mut t = vec![
                    ("term", Out::Str(term.into())),
                    ("weight", Out::Num(c.weight)),
                ];
                match &c.kind {
                    CostKind::Motion { direction } => {
                        t.push(("direction", Out::nums([direction.x, direction.y])))
                    }
                    CostKind::PathLength {
                        contacts: Some(list),
                    } => t.push((
                        "contacts",
                        Out::List(list.iter().map(|i| Out::Int(*i as u64)).collect()),
                    )),
                    _ => {}
                }
                Out::Table(t)
            })
            .collect();
        top.push(("cost", Out::List(cost)));
    }
    let sv = &p.solver;
    let mut solver = vec![
        (
            "parameterization",
            Out::Str(
                match sv.parameterization {
                    Parameterization::Full => "full",
                    Parameterization::Reduced => "reduced",
                    Parameterization::Auto => "auto",
                }
                .into(),
            ),
        ),
        ("max_iterations", Out::Int(sv.max_iterations as u64)),
        ("tolerance", Out::Num(sv.tolerance)),
    ];
    if let Some(g) = &sv.initial_guess {
        solver.push((
            "initial_guess",
            Out::List(g.iter().map(|q| Out::nums(q.to_array())).collect()),
        ));
    }
    if let Some(r) = sv.smoothing {
        solver.push(("smoothing", Out::Num(r)));
    }
    top.push(("solver", Out::Table(solver)));
    Out::Table(top)
}

fn step_out(st: &Step, previous: Option<&Step>) -> Out {
    let shared =
        previous.is_some_and(|p| Arc::ptr_eq(&p.object, &st.object) || p.object == st.object);
    let mut t = Vec::with_capacity(4);
    if !shared {
        t.push(("object", as_written(&st.object)));
    }
    t.push(("pose", Out::nums(st.pose.to_array())));
    t.push(("h", Out::Num(st.h)));
    let contacts = st
        .contacts
        .iter()
        .map(|c| {
            Out::Table(vec![
                ("point", Out::nums([c.point_o.x, c.point_o.y])),
                ("tangent", Out::nums([c.tangent_o.x, c.tangent_o.y])),
            ])
        })
        .collect();
    t.push(("contacts", Out::List(contacts)));
    Out::Table(t)
}

/// A grasp object's contacts; `t_given` leaves out the `t` a design file did not give.
fn edge_contacts(o: &GraspObject, t_given: Option<&[bool]>) -> Out {
    Out::List(
        o.contacts
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let mut t = vec![("edge", Out::Int(c.edge as u64))];
                if t_given.is_none_or(|g| g[i]) {
                    t.push(("t", Out::Num(c.t)));
                }
                t.push(("jaw", Out::Int(c.jaw.index() as u64)));
                Out::Table(t)
            })
            .collect(),
    )
}

/// A design object's contacts: the list, or `"auto"` / `{ auto = [n_0, n_1] }`.
fn design_contacts(o: &crate::grasp::problem::DesignObject) -> Out {
    match o.auto {
        None => edge_contacts(&o.object, Some(&o.t_given)),
        Some(a) if a == crate::grasp::problem::AutoContacts::DEFAULT => Out::Str("auto".into()),
        Some(a) => Out::Table(vec![(
            "auto",
            Out::List(a.per_jaw.iter().map(|&n| Out::Int(n as u64)).collect()),
        )]),
    }
}

fn quality_out(p: &GraspQualityProblem) -> Out {
    let objects = p
        .objects
        .iter()
        .map(|o| {
            Out::Table(vec![
                ("polygon", vertices(&o.object.vertices_as_written)),
                ("theta", Out::Num(o.theta)),
                ("contacts", edge_contacts(&o.object, None)),
            ])
        })
        .collect();
    Out::Table(vec![
        ("kind", Out::Str("grasp-quality".into())),
        ("friction", Out::Num(p.friction)),
        ("preload", Out::Num(p.preload)),
        ("wrench", Out::nums(p.wrench)),
        ("free_preload", Out::Bool(p.free_preload)),
        ("objects", Out::List(objects)),
    ])
}

fn grasp_out(p: &GraspProblem) -> Out {
    let mut top = vec![("kind", Out::Str("grasp".into()))];
    if let Some(n) = &p.name {
        top.push(("name", Out::Str(n.clone())));
    }
    let objects = p
        .objects
        .iter()
        .map(|o| {
            Out::Table(vec![
                ("polygon", vertices(&o.object.vertices_as_written)),
                ("pose", Out::nums(o.pose.to_array())),
                ("contacts", design_contacts(o)),
            ])
        })
        .collect();
    top.extend([
        ("friction", Out::Num(p.friction)),
        ("preload", Out::Num(p.preload)),
        ("torque_robust", Out::Bool(p.torque_robust)),
        ("wrench", Out::nums(p.wrench)),
        (
            "cost",
            Out::Str(
                match p.cost {
                    GripperCost::Compact => "compact",
                    GripperCost::None => "none",
                }
                .into(),
            ),
        ),
        ("cost_weight", Out::Num(p.cost_weight)),
        ("restarts", Out::Int(p.restarts as u64)),
        ("keep", Out::Int(p.keep as u64)),
        ("seed", Out::Int(p.seed)),
    ]);
    if p.margin > 0.0 {
        // The copies of `[robustness] variations` are among the objects already.
        top.push((
            "robustness",
            Out::Table(vec![("margin", Out::Num(p.margin))]),
        ));
    }
    top.push(("objects", Out::List(objects)));
    Out::Table(top)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::samples;
    use crate::io::parse_str;

    fn round_trip(p: &Problem) {
        for format in [Format::Toml, Format::Json] {
            let text = write_problem(p, format).unwrap();
            let back = parse_str(&text, format, "written".as_ref()).unwrap();
            assert_eq!(&back, p, "{format:?}:\n{text}");
        }
    }

    #[test]
    fn the_samples_round_trip_in_both_formats() {
        // Their tangents are exact unit vectors, which normalizing on read keeps.
        round_trip(&Problem::Contact(samples::cam(6)));
        round_trip(&Problem::Contact(samples::square_slide(5)));
    }

    #[test]
    fn a_shared_object_is_written_once() {
        let text = write_problem(&Problem::Contact(samples::cam(3)), Format::Toml).unwrap();
        assert_eq!(text.matches("object = ").count(), 1, "{text}");
    }

    #[test]
    fn toml_output_is_the_documented_form() {
        let text =
            write_problem(&Problem::Contact(samples::square_slide(2)), Format::Toml).unwrap();
        assert!(
            text.contains(
                "\n[[steps]]\nobject = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]\n"
            ),
            "{text}"
        );
        assert!(
            text.contains("contacts = [{ point = [1.0, 0.0], tangent = [-1.0, 0.0] }, "),
            "{text}"
        );
        assert!(text.contains("tolerance = 1e-8\n"), "{text}");
        assert!(!text.contains("obstacles"), "{text}");
    }

    #[test]
    fn non_finite_numbers_are_refused_with_their_field() {
        let mut p = samples::cam(2);
        p.steps[1].pose.theta = f64::NAN;
        let e = write_problem(&Problem::Contact(p), Format::Json).unwrap_err();
        assert!(e.to_string().contains("steps[1].pose[2]"), "{e}");
    }
}

//! Raw serde types: the problem files exactly as written, before validation.
//!
//! Every struct denies unknown fields (the loader turns serde's message into a "did you mean"
//! hint). Optional fields are `Option` so that validation applies the documented defaults and
//! can tell "absent" from "given". Integers that must be indices or counts are read as `i64` so
//! that a negative value gets a clear range message instead of a type error.

use std::fmt;

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;

/// The top of any problem file, read first to dispatch on `kind` (other fields ignored).
#[derive(Debug, Deserialize)]
pub(crate) struct KindProbe {
    #[serde(default)]
    pub(crate) kind: Option<serde_json::Value>,
}

/// `kind = "contact"` (thesis Chapter 2).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawContactFile {
    #[allow(dead_code)] // checked by the kind probe before this type is read
    pub(crate) kind: String,
    pub(crate) name: Option<String>,
    pub(crate) effector: RawEffector,
    /// The canonical steps; absent when the motion shorthand (`object`, `motion`,
    /// `contacts`) is used instead.
    pub(crate) steps: Option<Vec<RawStep>>,
    /// Shorthand: the object, fixed in its own frame at every step.
    pub(crate) object: Option<RawObject>,
    /// Shorthand: the object's motion, expanded into the steps' poses and time steps.
    pub(crate) motion: Option<RawMotion>,
    /// Shorthand: the contacts, fixed on the object (or sliding along an edge) at every step.
    pub(crate) contacts: Option<Vec<RawContact>>,
    #[serde(default)]
    pub(crate) obstacles: Vec<RawObstacle>,
    #[serde(default)]
    pub(crate) cost: Vec<RawCost>,
    pub(crate) solver: Option<RawSolver>,
}

/// The `[effector]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawEffector {
    pub(crate) dofs: Vec<String>,
    pub(crate) start: Option<[f64; 3]>,
    pub(crate) fix_start: Option<bool>,
    pub(crate) max_speed: Option<f64>,
    pub(crate) max_turn_rate: Option<f64>,
}

/// One `[[steps]]` entry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawStep {
    pub(crate) object: Option<RawPolygon>,
    pub(crate) pose: [f64; 3],
    pub(crate) h: Option<f64>,
    pub(crate) contacts: Vec<RawContact>,
}

/// A contact: `{ point = [x, y], tangent = [dx, dy] }`, `{ edge = e, t = 0.5 }` (with an
/// optional `reverse`) or `{ vertex = i }` (with an optional `tangent` or `reverse`); which
/// fields go together is checked in validation.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawContact {
    pub(crate) point: Option<[f64; 2]>,
    pub(crate) tangent: Option<[f64; 2]>,
    pub(crate) edge: Option<i64>,
    pub(crate) t: Option<RawT>,
    pub(crate) vertex: Option<i64>,
    pub(crate) reverse: Option<bool>,
}

/// A contact's position along its edge: a number, or (shorthand only) `{ from, to }`, linear
/// in the step index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum RawT {
    /// `t = 0.75`.
    At(f64),
    /// `t = { from = 0.2, to = 0.8 }`.
    Slide(RawSlide),
}

/// `{ from = a, to = b }`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSlide {
    pub(crate) from: f64,
    pub(crate) to: f64,
}

/// The shorthand's `[object]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawObject {
    pub(crate) polygon: RawPolygon,
}

/// The shorthand's `[motion]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMotion {
    pub(crate) steps: i64,
    pub(crate) h: Option<RawH>,
    pub(crate) keyframes: Option<Vec<RawKeyframe>>,
    pub(crate) interpolation: Option<String>,
    pub(crate) rotate: Option<RawRotate>,
    pub(crate) start: Option<[f64; 3]>,
}

/// `h = 1.0` or `h = [h_1, ..., h_N_t]`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum RawH {
    /// The same time step for every interval.
    Every(f64),
    /// One time step per interval `k = 1..N_t`.
    List(Vec<f64>),
}

/// `{ step = k, pose = [x, y, theta] }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawKeyframe {
    pub(crate) step: i64,
    pub(crate) pose: [f64; 3],
}

/// `rotate = { pivot = [x, y], angle = a }` (pivot in the world frame).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRotate {
    pub(crate) pivot: [f64; 2],
    pub(crate) angle: f64,
}

/// One `[[obstacles]]` entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawObstacle {
    pub(crate) polygon: RawPolygon,
}

/// One `[[cost]]` entry; `term` selects which of the optional fields apply.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCost {
    pub(crate) term: String,
    pub(crate) weight: Option<f64>,
    pub(crate) direction: Option<[f64; 2]>,
    pub(crate) contacts: Option<Vec<i64>>,
}

/// The `[solver]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSolver {
    pub(crate) parameterization: Option<String>,
    pub(crate) max_iterations: Option<i64>,
    pub(crate) tolerance: Option<f64>,
    pub(crate) initial_guess: Option<Vec<[f64; 3]>>,
    pub(crate) smoothing: Option<f64>,
}

/// `kind = "grasp-quality"` (thesis Sec. 3.2).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGraspQualityFile {
    #[allow(dead_code)] // checked by the kind probe
    pub(crate) kind: String,
    pub(crate) friction: Option<f64>,
    pub(crate) preload: Option<f64>,
    pub(crate) wrench: Option<[f64; 3]>,
    pub(crate) free_preload: Option<bool>,
    pub(crate) objects: Vec<RawQualityObject>,
}

/// One object of a grasp-quality file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawQualityObject {
    pub(crate) polygon: RawPolygon,
    pub(crate) theta: Option<f64>,
    pub(crate) contacts: Vec<RawEdgeContact>,
}

/// `{ edge = 0, t = 0.5, jaw = 0 }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawEdgeContact {
    pub(crate) edge: i64,
    pub(crate) t: Option<f64>,
    pub(crate) jaw: i64,
}

/// `kind = "grasp"` (thesis Chapter 3).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGraspFile {
    #[allow(dead_code)] // checked by the kind probe
    pub(crate) kind: String,
    pub(crate) name: Option<String>,
    pub(crate) friction: Option<f64>,
    pub(crate) preload: Option<f64>,
    pub(crate) torque_robust: Option<bool>,
    pub(crate) wrench: Option<[f64; 3]>,
    pub(crate) cost: Option<String>,
    pub(crate) cost_weight: Option<f64>,
    pub(crate) restarts: Option<i64>,
    pub(crate) keep: Option<i64>,
    pub(crate) seed: Option<i64>,
    pub(crate) objects: Vec<RawDesignObject>,
    /// Designing for robustness (`[robustness]`).
    pub(crate) robustness: Option<RawRobustness>,
}

/// `[robustness]` of a grasp design file: perturbed copies of every object, an edge margin.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRobustness {
    pub(crate) variations: Option<i64>,
    pub(crate) margin: Option<f64>,
    pub(crate) shape: Option<f64>,
    pub(crate) seed: Option<i64>,
}

/// One object of a grasp design file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDesignObject {
    pub(crate) polygon: RawPolygon,
    pub(crate) pose: Option<[f64; 3]>,
    pub(crate) contacts: RawDesignContacts,
}

/// A design object's `contacts`: the list, `"auto"`, or `{ auto = [n_left, n_right] }`.
#[derive(Debug)]
pub(crate) enum RawDesignContacts {
    /// `[{ edge = 0, jaw = 0 }, ...]`.
    List(Vec<RawEdgeContact>),
    /// `"auto"` (the string is checked by validation).
    Auto(String),
    /// `{ auto = [n_0, n_1] }`.
    AutoCounts(RawAutoCounts),
}

/// `{ auto = [n_0, n_1] }`: contacts per jaw, chosen by the program.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAutoCounts {
    pub(crate) auto: [i64; 2],
}

impl<'de> Deserialize<'de> for RawDesignContacts {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawDesignContacts;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a list of { edge, t, jaw } contacts, \"auto\", or { auto = [n_0, n_1] }",
                )
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut v = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1024));
                while let Some(c) = seq.next_element::<RawEdgeContact>()? {
                    v.push(c);
                }
                Ok(RawDesignContacts::List(v))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                Ok(RawDesignContacts::Auto(v.to_owned()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                RawAutoCounts::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(RawDesignContacts::AutoCounts)
            }
        }
        d.deserialize_any(V)
    }
}

/// A polygon: the canonical vertex list, or a named shape (a shorthand).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum RawPolygon {
    /// `[[x, y], ...]`.
    Vertices(Vec<[f64; 2]>),
    /// `{ regular = n, radius = r, ... }` or `{ rectangle = [w, h], ... }`.
    Shape(RawShape),
}

/// The named-shape shorthand (see docs/problem-format.md).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawShape {
    pub(crate) regular: Option<i64>,
    pub(crate) radius: Option<f64>,
    pub(crate) rectangle: Option<[f64; 2]>,
    pub(crate) center: Option<[f64; 2]>,
    pub(crate) rotation: Option<f64>,
}

// A hand-written Deserialize (rather than `#[serde(untagged)]`) keeps the inner errors: an
// untagged enum would only say "data did not match any variant" and lose the field path.
impl<'de> Deserialize<'de> for RawPolygon {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawPolygon;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a list of [x, y] vertices, or a shape such as { regular = 24, radius = 1.0 }",
                )
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawPolygon, A::Error> {
                // Do not trust size_hint for preallocation beyond a small bound.
                let mut v = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1024));
                while let Some(p) = seq.next_element::<[f64; 2]>()? {
                    v.push(p);
                }
                Ok(RawPolygon::Vertices(v))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RawPolygon, A::Error> {
                RawShape::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(RawPolygon::Shape)
            }
        }
        d.deserialize_any(V)
    }
}

/// A number for `t` or `h`, as the visitors below accept it (TOML and JSON integers too).
macro_rules! number_visits {
    ($value:ty, $wrap:expr) => {
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<$value, E> {
            Ok($wrap(v))
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<$value, E> {
            Ok($wrap(v as f64))
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<$value, E> {
            Ok($wrap(v as f64))
        }
    };
}

impl<'de> Deserialize<'de> for RawT {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawT;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a position t along the edge, or { from = t0, to = t1 }")
            }
            number_visits!(RawT, RawT::At);
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RawT, A::Error> {
                RawSlide::deserialize(de::value::MapAccessDeserializer::new(map)).map(RawT::Slide)
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for RawH {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawH;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a time step h, or a list of N_t time steps")
            }
            number_visits!(RawH, RawH::Every);
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawH, A::Error> {
                let mut v = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1024));
                while let Some(h) = seq.next_element::<f64>()? {
                    v.push(h);
                }
                Ok(RawH::List(v))
            }
        }
        d.deserialize_any(V)
    }
}

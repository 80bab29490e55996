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
    pub(crate) steps: Vec<RawStep>,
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
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawStep {
    pub(crate) object: Option<RawPolygon>,
    pub(crate) pose: [f64; 3],
    pub(crate) h: Option<f64>,
    pub(crate) contacts: Vec<RawContact>,
}

/// `{ point = [x, y], tangent = [dx, dy] }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawContact {
    pub(crate) point: [f64; 2],
    pub(crate) tangent: [f64; 2],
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
}

/// One object of a grasp design file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDesignObject {
    pub(crate) polygon: RawPolygon,
    pub(crate) pose: Option<[f64; 3]>,
    pub(crate) contacts: Vec<RawEdgeContact>,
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

//! Serde forms of point lists as the file contract writes them: a point is the array `[x, y]`.
//!
//! nalgebra's `Point2` has no serde implementation without its `serde-serialize` feature, so
//! the solution types that hold points name one of these modules in `#[serde(with = ...)]`.
//! Each writes exactly what the same field as `[f64; 2]` arrays wrote.

use nalgebra::Point2;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Points as `[x, y]` arrays.
pub(crate) fn arrays_from_points(l: &[Point2<f64>]) -> Vec<[f64; 2]> {
    l.iter().map(|p| [p.x, p.y]).collect()
}

/// `[x, y]` arrays as points.
pub(crate) fn points_from_arrays(l: &[[f64; 2]]) -> Vec<Point2<f64>> {
    l.iter().map(|&[x, y]| Point2::new(x, y)).collect()
}

/// A number that may be not known: NaN in memory, `null` in the file (the contract's
/// `max_violation` and `objective` of a point whose exact check a stop cut short). A finite
/// value reads and writes as itself; `null` reads as NaN.
pub(crate) mod unknown_as_null {
    use super::*;

    pub(crate) fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        v.is_finite().then_some(*v).serialize(s)
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// `Vec<Vec<Point2<f64>>>` as `[[[x, y], ...], ...]` (polylines, one per contact).
pub(crate) mod polylines {
    use super::*;

    pub(crate) fn serialize<S: Serializer>(
        v: &[Vec<Point2<f64>>],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        let arrays: Vec<Vec<[f64; 2]>> = v.iter().map(|l| arrays_from_points(l)).collect();
        arrays.serialize(s)
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Vec<Vec<Point2<f64>>>, D::Error> {
        let arrays = Vec::<Vec<[f64; 2]>>::deserialize(d)?;
        Ok(arrays.into_iter().map(|l| points_from_arrays(&l)).collect())
    }
}

/// Two polygons' vertices (the jaws).
type JawPair = [Vec<Point2<f64>>; 2];

/// `Option<[Vec<Point2<f64>>; 2]>` as `null` or `[[[x, y], ...], [[x, y], ...]]` (two jaws).
pub(crate) mod jaw_pair {
    use super::*;

    pub(crate) fn serialize<S: Serializer>(v: &Option<JawPair>, s: S) -> Result<S::Ok, S::Error> {
        let arrays: Option<[Vec<[f64; 2]>; 2]> = v
            .as_ref()
            .map(|[a, b]| [arrays_from_points(a), arrays_from_points(b)]);
        arrays.serialize(s)
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<JawPair>, D::Error> {
        let arrays = Option::<[Vec<[f64; 2]>; 2]>::deserialize(d)?;
        Ok(arrays.map(|[a, b]| [points_from_arrays(&a), points_from_arrays(&b)]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Points {
        #[serde(with = "polylines")]
        lines: Vec<Vec<Point2<f64>>>,
        #[serde(default, with = "jaw_pair", skip_serializing_if = "Option::is_none")]
        jaws: Option<[Vec<Point2<f64>>; 2]>,
    }

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Arrays {
        lines: Vec<Vec<[f64; 2]>>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        jaws: Option<[Vec<[f64; 2]>; 2]>,
    }

    #[test]
    fn points_write_what_arrays_wrote_and_read_back() {
        let arrays = Arrays {
            lines: vec![vec![[0.1, -2.5e-17], [1.0 / 3.0, 7.0]], vec![]],
            jaws: Some([vec![[1.0, 2.0]], vec![[-0.0, 1e300], [3.5, 4.25]]]),
        };
        let text = serde_json::to_string_pretty(&arrays).unwrap();
        let points: Points = serde_json::from_str(&text).unwrap();
        assert_eq!(points.lines[0][1], Point2::new(1.0 / 3.0, 7.0));
        assert_eq!(serde_json::to_string_pretty(&points).unwrap(), text);
        let none = Points {
            lines: vec![],
            jaws: None,
        };
        let text = serde_json::to_string(&none).unwrap();
        assert_eq!(text, r#"{"lines":[]}"#);
        assert_eq!(serde_json::from_str::<Points>(&text).unwrap(), none);
    }
}

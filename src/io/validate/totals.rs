//! The size pre-pass of `Limits::max_total_vertices`: the vertex count of every distinct
//! polygon of a problem is known from the raw file (a list's length, a shorthand's `regular =
//! n` or the rectangle's 4), so the total is summed and refused before any polygon is built or
//! validated. Validating a simple polygon costs time quadratic in its vertex count, so summing
//! polygon by polygon as they are validated let a file over the total spend seconds first.
//!
//! The counting rule is the one validation uses (see [`super::shape`]'s `vertices`, which keeps
//! the same sum as a backstop): polygons are taken in validation order (contact: the step
//! objects, then the obstacles; grasp kinds: the objects); a step object that is left out or
//! written equal to the previous step's given object shares it and is not counted again; every
//! other polygon counts the vertices it stands for. A polygon refused on its own (a bad
//! shorthand, more than `Limits::max_vertices`) counts nothing here: validation reports it when
//! it reaches it, after polygons whose total is within the limit.

use super::shape::{own_vertex_count, too_many_vertices_in_all};
use crate::io::error::{FieldPath, Issue};
use crate::io::raw::{RawObstacle, RawPolygon, RawStep};
use crate::io::shorthand::Layout;
use crate::io::Limits;

/// The running total, refused at the polygon that takes it over the limit.
struct Tally<'a> {
    limits: &'a Limits,
    total: usize,
}

impl<'a> Tally<'a> {
    fn new(limits: &'a Limits) -> Self {
        Self { limits, total: 0 }
    }

    fn add(&mut self, raw: &RawPolygon, path: &FieldPath) -> Result<(), Issue> {
        let n = own_vertex_count(raw, path, self.limits.max_vertices).unwrap_or(0);
        self.total = self.total.saturating_add(n);
        if self.total > self.limits.max_total_vertices {
            return Err(too_many_vertices_in_all(
                path,
                self.limits.max_total_vertices,
            ));
        }
        Ok(())
    }
}

/// The vertices of a contact problem's distinct polygons (step objects, then obstacles), or the
/// refusal at the polygon where they pass `Limits::max_total_vertices`.
pub(super) fn contact_vertices(
    steps: &[RawStep],
    layout: Layout,
    obstacles: &[RawObstacle],
    limits: &Limits,
) -> Result<usize, Issue> {
    let mut tally = Tally::new(limits);
    // As in the step loop of validation: compared with the last object given, not with the
    // last distinct one.
    let mut previous: Option<&RawPolygon> = None;
    for (k, s) in steps.iter().enumerate() {
        if let Some(r) = &s.object {
            if previous != Some(r) {
                tally.add(r, &layout.object(k))?;
            }
            previous = Some(r);
        }
    }
    let path = FieldPath::root().key("obstacles");
    for (i, o) in obstacles.iter().enumerate() {
        tally.add(&o.polygon, &path.index(i).key("polygon"))?;
    }
    Ok(tally.total)
}

/// The vertices of the objects' polygons of a grasp or grasp-quality file (`objects[i].polygon`,
/// each counted), or the refusal at the polygon where they pass `Limits::max_total_vertices`.
pub(super) fn object_vertices<'r>(
    polygons: impl IntoIterator<Item = &'r RawPolygon>,
    limits: &Limits,
) -> Result<usize, Issue> {
    let mut tally = Tally::new(limits);
    let objects = FieldPath::root().key("objects");
    for (i, p) in polygons.into_iter().enumerate() {
        tally.add(p, &objects.index(i).key("polygon"))?;
    }
    Ok(tally.total)
}

#[cfg(test)]
mod tests {
    use super::super::{contact_problem, grasp_problem, grasp_quality_problem, Ctx};
    use super::*;
    use crate::io::raw::RawContactFile;

    fn steps_vertices(raw: &RawContactFile, limits: &Limits) -> Result<usize, Issue> {
        contact_vertices(
            raw.steps.as_deref().unwrap(),
            Layout::Steps,
            &raw.obstacles,
            limits,
        )
    }
    use crate::io::raw::{RawGraspFile, RawGraspQualityFile};
    use crate::io::Tolerances;

    const A: &str = "{ rectangle = [2.0, 2.0] }";
    const B: &str = "[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]";
    const C: &str = "{ regular = 4, radius = 1.4142135623730951, rotation = 0.7853981633974483 }";

    fn contact_text(objects: &[Option<&str>], obstacles: &[&str]) -> String {
        let mut s = String::from("kind = \"contact\"\n[effector]\ndofs = [\"theta\"]\n");
        for o in objects {
            s.push_str("[[steps]]\n");
            if let Some(o) = o {
                s.push_str(&format!("object = {o}\n"));
            }
            s.push_str("pose = [0, 0, 0]\ncontacts = [ { point = [-1, 0], tangent = [0, 1] } ]\n");
        }
        for o in obstacles {
            s.push_str(&format!("[[obstacles]]\npolygon = {o}\n"));
        }
        s
    }

    /// The pre-pass and the backstop sum of a complete validation agree.
    #[test]
    fn pre_pass_counts_as_validation_does() {
        let obstacle = "{ regular = 12, radius = 1.0, center = [10.0, 0.0] }";
        // A, left out, A again (shared), B, left out, B again (shared), A (differs from the
        // previous given object B, so counted again), C: 4 + 4 + 4 + 4, and the 12-gon.
        let text = contact_text(
            &[
                Some(A),
                None,
                Some(A),
                Some(B),
                None,
                Some(B),
                Some(A),
                Some(C),
            ],
            &[obstacle],
        );
        let raw: RawContactFile = toml::from_str(&text).unwrap();
        let limits = Limits::default();
        let tol = Tolerances::default();
        assert_eq!(steps_vertices(&raw, &limits).unwrap(), 28);
        let mut ctx = Ctx::new(&limits, &tol);
        contact_problem(&raw, &mut ctx).unwrap();
        assert_eq!(ctx.total_vertices, 28);

        let grasp = "kind = \"grasp\"\n\
            [[objects]]\npolygon = { rectangle = [1, 1] }\n\
            contacts = [ { edge = 3, jaw = 0 }, { edge = 1, jaw = 1 } ]\n\
            [[objects]]\npolygon = { rectangle = [1, 1] }\n\
            contacts = [ { edge = 3, jaw = 0 }, { edge = 1, jaw = 1 } ]\n\
            [[objects]]\npolygon = { regular = 6, radius = 1 }\n\
            contacts = [ { edge = 3, jaw = 0 }, { edge = 0, jaw = 1 } ]\n";
        let raw: RawGraspFile = toml::from_str(grasp).unwrap();
        // Equal objects are separate objects: each counts.
        assert_eq!(
            object_vertices(raw.objects.iter().map(|o| &o.polygon), &limits),
            Ok(14)
        );
        let mut ctx = Ctx::new(&limits, &tol);
        grasp_problem(&raw, &mut ctx).unwrap();
        assert_eq!(ctx.total_vertices, 14);

        let quality = grasp
            .replace("\"grasp\"", "\"grasp-quality\"")
            .replace("jaw", "t = 0.5, jaw");
        let raw: RawGraspQualityFile = toml::from_str(&quality).unwrap();
        assert_eq!(
            object_vertices(raw.objects.iter().map(|o| &o.polygon), &limits),
            Ok(14)
        );
        let mut ctx = Ctx::new(&limits, &tol);
        grasp_quality_problem(&raw, &mut ctx).unwrap();
        assert_eq!(ctx.total_vertices, 14);
    }

    #[test]
    fn refused_at_the_polygon_that_passes_the_limit() {
        let text = contact_text(&[Some(A), Some(A), Some(B)], &[A, C]);
        let raw: RawContactFile = toml::from_str(&text).unwrap();
        let limits = Limits {
            max_total_vertices: 11,
            ..Limits::default()
        };
        let e = steps_vertices(&raw, &limits).unwrap_err();
        assert_eq!(e.field.to_string(), "obstacles[0].polygon");
        let limits = Limits {
            max_total_vertices: 16,
            ..limits
        };
        assert_eq!(steps_vertices(&raw, &limits), Ok(16));
    }

    #[test]
    fn polygons_refused_on_their_own_count_nothing() {
        let huge = "{ regular = 1000000000000, radius = 1.0 }";
        let negative = "{ regular = 9000, radius = -1.0 }";
        let text = contact_text(&[Some(A), None], &[huge, negative, C]);
        let raw: RawContactFile = toml::from_str(&text).unwrap();
        assert_eq!(steps_vertices(&raw, &Limits::default()), Ok(8));
        // Validation then reports the polygon's own error.
        let (limits, tol) = (Limits::default(), Tolerances::default());
        let e = contact_problem(&raw, &mut Ctx::new(&limits, &tol)).unwrap_err();
        assert_eq!(e.field.to_string(), "obstacles[0].polygon.regular");
    }
}

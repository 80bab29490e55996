//! Gripper design figures (thesis Figs. 3-4 to 3-18, 3-21, 3-22) and jaw profiles.
//!
//! Frames: the effector frame E of object `o`'s grasp has pose `grasps[o].effector` in the
//! world; jaw 0's frame E0 is E moved by `-gamma/2` along E's x axis, jaw 1's frame E1 by
//! `+gamma/2`, so a point `p_E` is `p_E + [gamma/2, 0]` in E0 and `p_E - [gamma/2, 0]` in E1.
//! Jaw 0 closes along +x, so in E0 the object comes from +x: its sweep runs towards +x (and in
//! E1 towards -x), as in Sec. 3.3.

use nalgebra::{Point2, Vector2};

use super::contact::size_of;
use super::geom::posed;
use super::profile::{check_against, Profile, ProfileReport};
use super::svg::{compose, palette, Figure, Item, Panel, Rgb, Swatch};
use super::{title_of, FigureOptions, GraspDesign, RenderError};
use crate::geometry::boolean::union_regions;
use crate::geometry::sweep::{sweep, sweep_region};
use crate::geometry::{Polygon, Pose};
use crate::grasp::problem::{GraspProblem, Jaw};

fn jaw_colour(jaw: usize) -> Rgb {
    if jaw == 0 {
        palette::RED
    } else {
        palette::ORANGE
    }
}

/// Object colour in grasp figures: light blue to blue over the object index (never white, so
/// the first object stays visible on the page).
/// Up to this many objects the legend names each one's shade.
const LEGEND_OBJECTS: usize = 5;

fn object_shade(o: usize, n: usize) -> Rgb {
    let s = if n <= 1 {
        1.0
    } else {
        o as f64 / (n - 1) as f64
    };
    palette::OBJECT_START.lerp(palette::OBJECT_END, 0.45 + 0.55 * s)
}

/// Checks the design's counts against the problem.
fn validate(problem: &GraspProblem, design: &GraspDesign) -> Result<(), RenderError> {
    if design.grasps.len() != problem.objects.len() {
        return Err(RenderError::Mismatch(format!(
            "{} grasps for {} objects",
            design.grasps.len(),
            problem.objects.len()
        )));
    }
    for (o, (g, obj)) in design.grasps.iter().zip(&problem.objects).enumerate() {
        if g.t.len() != obj.object.contacts.len() {
            return Err(RenderError::Mismatch(format!(
                "object {o}: {} contact positions for {} contacts",
                g.t.len(),
                obj.object.contacts.len()
            )));
        }
    }
    Ok(())
}

/// An object polygon and its contact points with their jaw index, in one frame.
type PlacedObject = (Vec<Point2<f64>>, Vec<(Point2<f64>, usize)>);

/// Object `o` and its contact points (with their jaw) in the effector frame E of its grasp.
fn object_in_effector(problem: &GraspProblem, design: &GraspDesign, o: usize) -> PlacedObject {
    let obj = &problem.objects[o];
    let g = &design.grasps[o];
    let pose = g.effector.inverse().compose(&obj.pose);
    let poly = posed(&obj.object.polygon, &pose);
    let contacts = obj
        .object
        .contacts
        .iter()
        .zip(&g.t)
        .map(|(c, t)| {
            let jaw = match c.jaw {
                Jaw::Zero => 0,
                Jaw::One => 1,
            };
            (
                pose.transform_point(&obj.object.contact_point(c.edge, *t)),
                jaw,
            )
        })
        .collect();
    (poly, contacts)
}

/// The figure of kept solution number `rank` (0 = best): one panel per object held by the two
/// jaws (effector frame; jaw 0 red, jaw 1 orange, contact points coloured by jaw), then the
/// swept objects and their composite in jaw 0's frame and in jaw 1's frame.
///
/// # Errors
/// [`RenderError::Mismatch`] when the design does not match the problem.
pub fn grasp_figure(
    problem: &GraspProblem,
    design: &GraspDesign,
    rank: usize,
    options: &FigureOptions,
) -> Result<Figure, RenderError> {
    validate(problem, design)?;
    let n = problem.objects.len();
    let placed: Vec<_> = (0..n)
        .map(|o| object_in_effector(problem, design, o))
        .collect();
    let objects: Vec<Vec<Point2<f64>>> = placed.iter().map(|(p, _)| p.clone()).collect();
    let mut core = objects.clone();
    core.extend(design.jaws.iter().cloned());
    let size = size_of(&core);
    let unit = 0.01 * size;
    let jaw_offset = |jaw: usize, gamma: f64| -> Vector2<f64> {
        // Jaw frame origin in E.
        Vector2::new(if jaw == 0 { -0.5 * gamma } else { 0.5 * gamma }, 0.0)
    };
    let jaw_item = |jaw: usize, shift: Vector2<f64>| -> Option<Item> {
        let pts = &design.jaws[jaw];
        (pts.len() >= 3).then(|| {
            Item::polygon(
                pts.iter().map(|p| p + shift).collect(),
                Some((jaw_colour(jaw), 0.85)),
                Some(jaw_colour(jaw).lerp(palette::BLACK, 0.3)),
                0.25,
            )
        })
    };
    let mut panels = Vec::new();
    for (o, (poly, contacts)) in placed.iter().enumerate() {
        let gamma = design.grasps[o].opening;
        let mut items = vec![Item::polygon(
            poly.clone(),
            Some((object_shade(o, n), 1.0)),
            Some(palette::OBJECT_STROKE),
            0.25,
        )];
        for jaw in 0..2 {
            items.extend(jaw_item(jaw, jaw_offset(jaw, gamma)));
        }
        // Contacts chosen by the program (auto mode): their edges, in their jaw's colour.
        let obj = &problem.objects[o];
        if obj.auto.is_some() {
            let pose = design.grasps[o].effector.inverse().compose(&obj.pose);
            for c in &obj.object.contacts {
                let (a, b) = obj.object.edge_points(c.edge);
                items.push(Item::Line {
                    points: vec![pose.transform_point(&a), pose.transform_point(&b)],
                    stroke: jaw_colour(c.jaw.index()),
                    width: 0.9,
                    dashed: false,
                });
            }
        }
        for (p, jaw) in contacts {
            items.push(Item::Dot {
                center: *p,
                r: 1.2 * unit,
                fill: jaw_colour(*jaw).lerp(palette::BLACK, 0.15),
            });
        }
        items.push(Item::Axes {
            pose: Pose::identity(),
            len: 0.1 * size,
            width: 0.35,
        });
        panels.push(Panel {
            title: format!("object {o}, gamma = {gamma:.3}"),
            items,
        });
    }
    let sweep = options.sweep_length * size_of(&objects);
    for jaw in 0..2 {
        let dir = Vector2::new(if jaw == 0 { 1.0 } else { -1.0 }, 0.0);
        let mut items = Vec::new();
        let mut all = Vec::new();
        let mut dots = Vec::new();
        for (o, (poly, contacts)) in placed.iter().enumerate() {
            let shift = -jaw_offset(jaw, design.grasps[o].opening);
            let local: Vec<_> = poly.iter().map(|p| p + shift).collect();
            // Object polygons are simple (validated), and so are their rigid images.
            let swept = Polygon::new(local)
                .ok()
                .and_then(|p| sweep_region(&p, &dir, sweep).ok())
                .unwrap_or_default();
            for r in &swept {
                items.push(Item::Shape {
                    region: r.clone(),
                    fill: Some((object_shade(o, n), 0.7)),
                    stroke: None,
                    width: 0.0,
                });
            }
            all.extend(swept);
            dots.extend(
                contacts
                    .iter()
                    .filter(|(_, j)| *j == jaw)
                    .map(|(p, _)| p + shift),
            );
        }
        for r in union_regions(&all) {
            items.push(Item::Shape {
                region: r,
                fill: None,
                stroke: Some(palette::DARK_GREY),
                width: 0.4,
            });
        }
        items.extend(jaw_item(jaw, Vector2::zeros()));
        for p in dots {
            items.push(Item::Dot {
                center: p,
                r: 1.2 * unit,
                fill: jaw_colour(jaw).lerp(palette::BLACK, 0.15),
            });
        }
        items.push(Item::Axes {
            pose: Pose::identity(),
            len: 0.1 * size,
            width: 0.35,
        });
        panels.push(Panel {
            title: format!("jaw {jaw} frame: swept composite"),
            items,
        });
    }
    let mut title = format!(
        "{}: solution {}",
        title_of(&problem.name, "grasp problem"),
        rank + 1
    );
    if let Some(c) = design.cost {
        title.push_str(&format!(" (cost {c:.4})"));
    }
    // Every object's shade up to LEGEND_OBJECTS objects; beyond, the two ends of the ramp,
    // marked as such so that no object between them looks missing.
    let mut legend: Vec<(Swatch, String)> = if n <= LEGEND_OBJECTS {
        (0..n)
            .map(|o| (Swatch::Fill(object_shade(o, n)), format!("object {o}")))
            .collect()
    } else {
        vec![
            (
                Swatch::Fill(object_shade(0, n)),
                "object 0 (first)".to_string(),
            ),
            (
                Swatch::Fill(object_shade(n - 1, n)),
                format!("object {} (last)", n - 1),
            ),
        ]
    };
    legend.extend([
        (Swatch::Fill(palette::RED), "jaw 0 (left)".to_string()),
        (Swatch::Fill(palette::ORANGE), "jaw 1 (right)".to_string()),
        (
            Swatch::Line(palette::DARK_GREY),
            "swept composite".to_string(),
        ),
        (Swatch::Line(palette::BLACK), "effector frame".to_string()),
    ]);
    Ok(compose(&title, &panels, &legend, &|_, _, _| {}))
}

/// The two jaw polygons as profiles (jaw frames), ready for export.
///
/// # Errors
/// [`RenderError::InvalidPolygon`] when a jaw is not a simple polygon.
pub fn jaw_profiles(design: &GraspDesign) -> Result<[Profile; 2], RenderError> {
    let one = |j: usize| {
        Polygon::new(design.jaws[j].clone())
            .map(|p| Profile::from_polygon(&p))
            .map_err(|e| RenderError::InvalidPolygon(format!("jaw {j}: {e}")))
    };
    Ok([one(0)?, one(1)?])
}

/// Checks each jaw polygon against the objects swept along its closing direction in its own
/// frame (thesis Sec. 3.3: the jaws approach on a straight line, so the jaw must clear every
/// object's sweep, the filled outline of `geometry::sweep::sweep`) and that it touches each of
/// its contact points. Sweeps run four scene sizes, past any jaw. In the reports,
/// `worst_step` is the object index and `worst_contact` is `(contact, object)` (and
/// `index_name` is `"object"`). `tolerance`
/// defaults (`None`) to `1e-6` of the scene size.
///
/// # Errors
/// [`RenderError::Mismatch`] when the design does not match the problem;
/// [`RenderError::InvalidPolygon`] when a jaw (or a swept object) is not a simple polygon;
/// [`RenderError::BadParameter`] for a non-positive tolerance.
pub fn check_jaws(
    problem: &GraspProblem,
    design: &GraspDesign,
    tolerance: Option<f64>,
    edge_samples: usize,
) -> Result<[ProfileReport; 2], RenderError> {
    validate(problem, design)?;
    let jaws = jaw_profiles(design)?;
    let n = problem.objects.len();
    let placed: Vec<_> = (0..n)
        .map(|o| object_in_effector(problem, design, o))
        .collect();
    let mut core: Vec<Vec<Point2<f64>>> = placed.iter().map(|(p, _)| p.clone()).collect();
    core.extend(design.jaws.iter().cloned());
    let size = size_of(&core);
    let tol = tolerance.unwrap_or(1e-6 * size);
    if !(tol > 0.0 && tol.is_finite()) {
        return Err(RenderError::BadParameter {
            name: "tolerance",
            value: tol,
        });
    }
    let one = |jaw: usize| -> Result<ProfileReport, RenderError> {
        let dir = Vector2::new(if jaw == 0 { 1.0 } else { -1.0 }, 0.0);
        let mut shapes = Vec::with_capacity(n);
        let mut contacts = Vec::new();
        for (o, (poly, cs)) in placed.iter().enumerate() {
            let g = design.grasps[o].opening;
            // A point p_E is p_E + [gamma/2, 0] in E0 and p_E - [gamma/2, 0] in E1.
            let shift = Vector2::new(if jaw == 0 { 0.5 * g } else { -0.5 * g }, 0.0);
            let local = Polygon::new(poly.iter().map(|p| p + shift).collect())
                .map_err(|e| RenderError::InvalidPolygon(format!("object {o}: {e}")))?;
            let swept = sweep(&local, &dir, 4.0 * size)
                .map_err(|e| RenderError::InvalidPolygon(format!("sweep of object {o}: {e}")))?;
            shapes.push(swept.vertices().to_vec());
            contacts.extend(
                cs.iter()
                    .enumerate()
                    .filter(|(_, (_, j))| *j == jaw)
                    .map(|(i, (p, _))| (i, o, p + shift)),
            );
        }
        Ok(check_against(
            &jaws[jaw],
            &shapes,
            contacts.into_iter(),
            tol,
            edge_samples,
            "object",
        ))
    };
    Ok([one(0)?, one(1)?])
}

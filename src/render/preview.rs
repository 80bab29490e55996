//! Previews of problems before any solve (`effopt check FILE --figure OUT.svg`): what the file
//! says, drawn so that edge and vertex indices can be read off it.
//!
//! - Contact problems (thesis Chapter 2): the object at the first, the last and a few steps
//!   between (shaded white to blue over time, each labelled `k = ...`), its vertices `v0, v1,
//!   ...` and edges `e0, e1, ...` numbered on the first step (edge `e` runs from vertex `e` to
//!   vertex `e + 1`, in the order written), the contacts `c0, c1, ...` with their tangents at
//!   the steps shown and each contact's path over all steps (dashed), and the obstacles.
//! - Grasp problems (thesis Chapter 3): one panel per object at its pose in the world, its
//!   vertices and edges numbered, and the contacts coloured by jaw (jaw 0 red, jaw 1 orange)
//!   with arrows along the edge's inward normal (the direction the jaw pushes).

use nalgebra::{Point2, Vector2};
use std::fmt::Write as _;

use super::contact::{contact_world, obstacle_items, shade, size_of, snapshot_world, spaced};
use super::geom::winds_around;
use super::svg::{
    compose, escape, palette, text, Figure, Item, Num, Panel, PanelFrame, Rgb, Swatch,
};
use super::{title_of, FigureOptions};
use crate::contact::ContactProblem;
use crate::geometry::{Polygon, Pose};
use crate::grasp::problem::{GraspProblem, Jaw};

/// How many steps a contact preview draws (the first and the last among them).
pub const PREVIEW_STEPS: usize = 5;

/// A text label at a point of a panel.
#[derive(Debug, Clone)]
struct Label {
    panel: usize,
    at: Point2<f64>,
    text: String,
    colour: Rgb,
}

/// The vertices in the order the file wrote them (a clockwise polygon is stored reversed).
fn as_written(polygon: &Polygon) -> Vec<Point2<f64>> {
    let mut v = polygon.vertices().to_vec();
    if polygon.was_reversed() {
        v.reverse();
    }
    v
}

/// Labels `v0, v1, ...` outside each vertex and `e0, e1, ...` outside each edge's midpoint of
/// the posed loop `l` (as written), `gap` away from the boundary.
fn number_loop(panel: usize, l: &[Point2<f64>], gap: f64, labels: &mut Vec<Label>) {
    let n = l.len();
    let ccw = crate::geometry::polygon::signed_area2(l) > 0.0;
    let outward = |d: Vector2<f64>| {
        let left = Vector2::new(-d.y, d.x);
        if ccw {
            -left
        } else {
            left
        }
    };
    for i in 0..n {
        let (a, b) = (l[i], l[(i + 1) % n]);
        let d = (b - a).try_normalize(0.0).unwrap_or_else(Vector2::x);
        labels.push(Label {
            panel,
            at: Point2::from((a.coords + b.coords) / 2.0) + outward(d) * gap,
            text: format!("e{i}"),
            colour: Rgb(60, 60, 60),
        });
        let prev = l[(i + n - 1) % n];
        let d_in = (a - prev).try_normalize(0.0).unwrap_or_else(Vector2::x);
        let bisector = (outward(d_in) + outward(d))
            .try_normalize(1e-9)
            .unwrap_or_else(|| outward(d));
        labels.push(Label {
            panel,
            at: a + bisector * gap,
            text: format!("v{i}"),
            colour: palette::BLACK,
        });
    }
}

/// Widens each panel to hold its labels (text extends about `half` around its anchor).
fn label_bounds(labels: &[Label], panel: usize, half: f64) -> Item {
    Item::Bounds(
        labels
            .iter()
            .filter(|l| l.panel == panel)
            .flat_map(|l| {
                [
                    l.at + Vector2::new(half, half),
                    l.at - Vector2::new(half, half),
                ]
            })
            .collect(),
    )
}

/// Writes the labels as SVG text, `font` tall, centred on their anchors.
fn write_labels(s: &mut String, labels: &[Label], frames: &[PanelFrame], font: f64, num: Num) {
    for l in labels {
        let o = frames[l.panel].offset;
        let attrs = format!(
            r##"text-anchor="middle" dominant-baseline="middle" fill="{}""##,
            l.colour.hex()
        );
        let at = [l.at.x + o.x, -l.at.y + o.y];
        let _ = writeln!(s, "{}", text(num, at, font, &attrs, &escape(&l.text)));
    }
}

/// The preview of a contact problem: see the module docs.
pub fn contact_preview(problem: &ContactProblem, options: &FigureOptions) -> Figure {
    let n = problem.steps.len();
    let shown = spaced(n, PREVIEW_STEPS);
    let first = shown[0];
    let snaps: Vec<_> = shown.iter().map(|&k| snapshot_world(problem, k)).collect();
    let paths: Vec<Vec<Point2<f64>>> = (0..problem.num_contacts())
        .map(|i| (0..n).map(|k| contact_world(problem, k, i).0).collect())
        .collect();
    let mut core = snaps.clone();
    core.extend(paths.iter().cloned());
    let size = size_of(&core);
    let unit = 0.01 * size;
    let gap = 3.5 * unit;
    let mut items = obstacle_items(problem, &core, size);
    for (j, (&k, s)) in shown.iter().zip(&snaps).enumerate() {
        items.push(Item::polygon(
            s.clone(),
            Some((shade(k, n), if j == 0 { 0.75 } else { 0.45 })),
            Some(palette::OBJECT_STROKE),
            if j == 0 { 0.35 } else { 0.2 },
        ));
    }
    // The numbered step's outline again, over the later steps that cover it.
    items.push(Item::polygon(
        snaps[0].clone(),
        None,
        Some(palette::OBJECT_STROKE),
        0.35,
    ));
    for path in &paths {
        items.push(Item::Line {
            points: path.clone(),
            stroke: palette::ORANGE,
            width: 0.3,
            dashed: true,
        });
    }
    let tangent = options.tangent_length * size;
    for &k in &shown {
        for i in 0..problem.num_contacts() {
            let (p, d) = contact_world(problem, k, i);
            items.push(Item::Arrow {
                from: p,
                vector: d * tangent,
                stroke: palette::ORANGE,
                width: 0.35,
            });
            items.push(Item::Dot {
                center: p,
                r: 0.9 * unit,
                fill: palette::ORANGE,
            });
        }
    }
    let mut labels = Vec::new();
    let step = &problem.steps[first];
    let written: Vec<_> = as_written(&step.object)
        .iter()
        .map(|p| step.pose.transform_point(p))
        .collect();
    number_loop(0, &written, gap, &mut labels);
    for (&k, s) in shown.iter().zip(&snaps) {
        let c = s.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / s.len() as f64;
        labels.push(Label {
            panel: 0,
            at: Point2::from(c),
            text: format!("k = {k}"),
            colour: palette::OBJECT_STROKE,
        });
    }
    for i in 0..problem.num_contacts() {
        let (p, d) = contact_world(problem, first, i);
        // Inside the object, off the edge and vertex labels outside the boundary.
        let side = Vector2::new(d.y, -d.x) * gap;
        let at = if winds_around(&snaps[0], &(p + side)) {
            p + side
        } else {
            p - side
        };
        labels.push(Label {
            panel: 0,
            at,
            text: format!("c{i}"),
            colour: palette::ORANGE.lerp(palette::BLACK, 0.35),
        });
    }
    items.push(label_bounds(&labels, 0, gap));
    let mut legend = vec![
        (
            Swatch::Fill(shade(first, n)),
            format!("object, k = {first} (numbered)"),
        ),
        (
            Swatch::Fill(shade(n - 1, n)),
            format!("object, k = {}", n - 1),
        ),
        (
            Swatch::Dot(palette::ORANGE),
            "contacts c0, c1, ...".to_string(),
        ),
        (
            Swatch::Line(palette::ORANGE),
            "tangents; paths dashed".to_string(),
        ),
        (
            Swatch::Line(palette::BLACK),
            "v: vertices, e: edges (e from v_e to v_e+1)".to_string(),
        ),
    ];
    if !problem.obstacles.is_empty() {
        legend.push((Swatch::Fill(palette::OBSTACLE), "obstacles".to_string()));
    }
    let panel = Panel {
        title: format!("world frame, {} of {n} steps", shown.len()),
        items,
    };
    compose(
        &format!("{} (preview)", title_of(&problem.name, "contact problem")),
        &[panel],
        &legend,
        &|s, m, frames| write_labels(s, &labels, frames, 0.55 * m.font, m.num),
    )
}

/// The colour of a jaw's contacts (thesis Sec. 1.4: jaw 0 red, jaw 1 orange).
fn jaw_colour(jaw: Jaw) -> Rgb {
    match jaw {
        Jaw::Zero => palette::RED,
        Jaw::One => palette::ORANGE,
    }
}

/// The preview of a grasp design problem: see the module docs.
pub fn grasp_preview(problem: &GraspProblem, options: &FigureOptions) -> Figure {
    let count = problem.objects.len();
    let mut panels = Vec::with_capacity(count);
    let mut labels = Vec::new();
    for (j, d) in problem.objects.iter().enumerate() {
        let o = &d.object;
        let pose: &Pose = &d.pose;
        let written: Vec<_> = o
            .vertices_as_written
            .iter()
            .map(|p| pose.transform_point(p))
            .collect();
        let size = size_of(std::slice::from_ref(&written));
        let unit = 0.01 * size;
        let gap = 4.0 * unit;
        let mut items = vec![Item::polygon(
            written.clone(),
            Some((shade(j, count.max(2)).lerp(palette::OBJECT_START, 0.4), 0.8)),
            Some(palette::OBJECT_STROKE),
            0.35,
        )];
        let mut own = Vec::new();
        number_loop(j, &written, gap, &mut own);
        for (i, c) in o.contacts.iter().enumerate() {
            let p = pose.transform_point(&o.contact_point(c.edge, c.t));
            let normal = pose.transform_vector(&o.inward_normal(c.edge));
            let colour = jaw_colour(c.jaw);
            items.push(Item::Arrow {
                from: p - normal * (options.tangent_length * size * 1.5),
                vector: normal * (options.tangent_length * size * 1.5),
                stroke: colour,
                width: 0.45,
            });
            items.push(Item::Dot {
                center: p,
                r: if d.t_given[i] { 1.1 } else { 0.7 } * unit,
                fill: colour,
            });
            own.push(Label {
                panel: j,
                at: p - normal * (options.tangent_length * size * 1.5 + gap),
                text: format!("c{i}"),
                colour: colour.lerp(palette::BLACK, 0.3),
            });
        }
        items.push(label_bounds(&own, j, gap));
        labels.extend(own);
        panels.push(Panel {
            title: format!("object {j}"),
            items,
        });
    }
    let legend = vec![
        (
            Swatch::Dot(palette::RED),
            "jaw 0 (left) contacts".to_string(),
        ),
        (
            Swatch::Dot(palette::ORANGE),
            "jaw 1 (right) contacts".to_string(),
        ),
        (
            Swatch::Line(palette::BLACK),
            "v: vertices, e: edges (e from v_e to v_e+1)".to_string(),
        ),
        (
            Swatch::Fill(palette::OBJECT_END),
            "objects at their poses (world)".to_string(),
        ),
    ];
    compose(
        &format!("{} (preview)", title_of(&problem.name, "grasp problem")),
        &panels,
        &legend,
        &|s, m, frames| write_labels(s, &labels, frames, 0.55 * m.font, m.num),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::samples;

    #[test]
    fn a_contact_preview_numbers_every_vertex_and_edge_and_each_contact() {
        let p = samples::square_slide(8);
        let f = contact_preview(&p, &FigureOptions::default());
        for label in ["v0", "v3", "e0", "e3", "c0", "c1", "k = 0", "k = 8"] {
            assert!(f.svg.contains(&format!(">{label}<")), "{label}");
        }
        assert!(!f.svg.contains(">v4<"), "a square has four vertices");
    }

    #[test]
    fn spaced_steps_include_the_first_and_the_last() {
        let p = samples::cam(10);
        let f = contact_preview(&p, &FigureOptions::default());
        assert!(f.svg.contains(">k = 0<") && f.svg.contains(">k = 10<"));
        assert_eq!(f.svg.matches(">k = ").count(), PREVIEW_STEPS);
    }
}
